"""Trajectory primitives: every Signal's rate and accel are the exact derivatives of its value.

Checked against central differences on a fine grid (2 kHz).  Away from the joins of a
quintic (where its third derivative jumps) the central-difference error is O(dt²); at a
join the accel check sees an O(dt) error bounded by ``dt/2 · max|jerk|``, allowed for
explicitly.  The cumulative trapezoid of the derivative must also give back the value.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from analysis.simulate.trajectory import (
    Signal,
    compose,
    linear_phase,
    phase_warp,
    pulse,
    smoothstep,
    sum_of_sines,
)
from tests.simulate.derivative_checks import DT, assert_derivative


def assert_exact_signal(signal: Signal, dt=DT, *, name="", rate_rtol=1e-3, accel_rtol=3e-3):
    assert signal.value.shape == signal.rate.shape == signal.accel.shape
    assert np.all(np.isfinite(signal.value)) and np.all(np.isfinite(signal.rate)) and np.all(np.isfinite(signal.accel))
    assert_derivative(signal.value, signal.rate, dt, rtol=rate_rtol, name=f"{name} rate")
    assert_derivative(signal.rate, signal.accel, dt, rtol=accel_rtol, name=f"{name} accel", kinks=True)


def grid(start=-0.5, stop=3.0):
    return np.arange(start, stop, DT)


# --- the checker itself ---------------------------------------------------------------------


def test_checker_rejects_inconsistent_derivatives():
    t = grid()
    s = smoothstep(t, 0.3, 1.2)
    assert_exact_signal(s, name="smoothstep")
    with pytest.raises(AssertionError):
        assert_exact_signal(Signal(s.value, 1.01 * s.rate, s.accel))
    with pytest.raises(AssertionError):
        assert_exact_signal(Signal(s.value, s.rate, 1.02 * s.accel))
    with pytest.raises(AssertionError):  # chain rule without the d²φ/dt² term
        warp = phase_warp(t, 0.2, 1.5) * (2 * np.pi)
        good = compose(lambda x, d: [np.sin(x), np.cos(x), -np.sin(x)][d], warp)
        assert_exact_signal(Signal(good.value, good.rate, -np.sin(warp.value) * warp.rate**2))


# --- smoothstep, phase_warp, pulse ---------------------------------------------------------------


def test_smoothstep_is_zero_before_one_after_and_joins_with_zero_rate_and_accel():
    t = grid()
    start, duration = 0.4, 1.3
    s = smoothstep(t, start, duration)
    before, after = t <= start, t >= start + duration
    np.testing.assert_array_equal(s.value[before], 0.0)
    np.testing.assert_array_equal(s.value[after], 1.0)
    for derivative in (s.rate, s.accel):
        np.testing.assert_array_equal(derivative[before | after], 0.0)
    # C² joins: rate and accel go to zero continuously at both ends
    near = (np.abs(t - start) < 5 * DT) | (np.abs(t - start - duration) < 5 * DT)
    u = 5 * DT / duration  # |rate| <= 30 u² / T and |accel| <= 60 u / T² within u of a join
    assert np.abs(s.rate[near]).max() <= 30.0 * u**2 / duration
    assert np.abs(s.accel[near]).max() <= 60.0 * u / duration**2
    inside = ~(before | after)
    assert np.all(np.diff(s.value) >= 0.0)
    assert np.all(s.rate[inside] > 0.0)
    mid = smoothstep(np.array([start + duration / 2]), start, duration)
    assert mid.value[0] == pytest.approx(0.5)
    assert mid.rate[0] == pytest.approx(1.875 / duration)  # 30/16 at u = 1/2
    assert mid.accel[0] == pytest.approx(0.0, abs=1e-12)
    u = np.linspace(-0.2, 1.2, 57)  # the ramp is point-symmetric about its middle
    a, b = smoothstep(start + duration * u, start, duration), smoothstep(start + duration * (1 - u), start, duration)
    np.testing.assert_allclose(a.value + b.value, 1.0, atol=1e-12)
    np.testing.assert_allclose(a.rate, b.rate, atol=1e-12)
    np.testing.assert_allclose(a.accel, -b.accel, atol=1e-12)
    assert_exact_signal(s, name="smoothstep")


@settings(max_examples=30, deadline=None)
@given(start=st.floats(-0.3, 1.0), duration=st.floats(0.05, 2.0))
def test_smoothstep_derivatives_are_exact(start, duration):
    s = smoothstep(grid(-0.5, 3.2), start, duration)
    assert_exact_signal(s, name=f"smoothstep({start:.3f}, {duration:.3f})")
    assert s.rate.max() == pytest.approx(1.875 / duration, rel=1e-3)


@pytest.mark.parametrize("duration", [0.0, -1.0])
def test_smoothstep_rejects_non_positive_duration(duration):
    with pytest.raises(ValueError):
        smoothstep(grid(), 0.0, duration)


def test_phase_warp_runs_zero_to_one_from_rest_to_rest():
    t = grid()
    w = phase_warp(t, 0.5, 1.7)
    assert w.value[0] == 0.0 and w.value[-1] == 1.0
    assert w.rate[0] == w.rate[-1] == w.accel[0] == w.accel[-1] == 0.0
    assert_exact_signal(w, name="phase_warp")


#: How far the pulse may leave [0, 1] by rounding: it is the difference of two quintics of about ten
#: floating-point operations each, so a few eps; 3000 random pulses reach 6 eps (-1.33e-15), where the
#: earlier bound of 1e-15 (4.5 eps) failed for one of them.
PULSE_ROUNDOFF = 16 * np.finfo(float).eps


@settings(max_examples=30, deadline=None)
@given(rise=st.floats(0.1, 1.5), hold=st.floats(0.0, 1.0), fall=st.floats(0.1, 1.5))
def test_pulse_is_a_plateau_with_exact_derivatives(rise, hold, fall):
    start = 0.3
    t = grid(0.0, start + rise + hold + fall + 0.5)
    p = pulse(t, start, rise, hold, fall)
    assert_exact_signal(p, name="pulse")
    outside = (t <= start) | (t >= start + rise + hold + fall)
    np.testing.assert_allclose(p.value[outside], 0.0, atol=PULSE_ROUNDOFF)
    np.testing.assert_allclose(p.rate[outside], 0.0, atol=1e-12)
    plateau = (t >= start + rise) & (t <= start + rise + hold)
    np.testing.assert_allclose(p.value[plateau], 1.0, atol=PULSE_ROUNDOFF)
    assert p.value.min() >= -PULSE_ROUNDOFF and p.value.max() <= 1.0 + PULSE_ROUNDOFF


def test_linear_phase_is_exact():
    t = grid()
    p = linear_phase(t, 0.25, 0.8)
    np.testing.assert_allclose(p.value, (t - 0.25) / 0.8)
    np.testing.assert_array_equal(p.rate, 1.0 / 0.8)
    np.testing.assert_array_equal(p.accel, 0.0)
    assert_exact_signal(p, name="linear_phase")


# --- sums of sines, arithmetic, composition ------------------------------------------------------

amplitudes = st.lists(st.floats(-2.0, 2.0), min_size=1, max_size=5)


@settings(max_examples=30, deadline=None)
@given(data=st.data(), amps=amplitudes)
def test_sum_of_sines_derivatives_are_exact(data, amps):
    k = len(amps)
    freqs = data.draw(st.lists(st.floats(0.05, 5.0), min_size=k, max_size=k))
    phases = data.draw(st.lists(st.floats(0.0, 2 * np.pi), min_size=k, max_size=k))
    t = grid(0.0, 3.0)
    s = sum_of_sines(t, amps, freqs, phases)
    expected = sum(a * np.sin(2 * np.pi * f * t + p) for a, f, p in zip(amps, freqs, phases))
    np.testing.assert_allclose(s.value, expected, atol=1e-12)
    if np.abs(s.rate).max() > 1e-9:
        assert_exact_signal(s, name="sum_of_sines")


def _random_signal(draw, t):
    a, f, p = draw(st.floats(0.1, 2.0)), draw(st.floats(0.1, 3.0)), draw(st.floats(0.0, 6.3))
    offset = draw(st.floats(-1.0, 1.0))
    return sum_of_sines(t, [a], [f], [p]) + offset + smoothstep(t, draw(st.floats(0.2, 1.0)), draw(st.floats(0.3, 1.5)))


@settings(max_examples=30, deadline=None)
@given(data=st.data(), c=st.floats(-3.0, 3.0).filter(lambda x: abs(x) > 1e-3))
def test_signal_arithmetic_keeps_derivatives_exact(data, c):
    t = grid(0.0, 3.0)
    x, y = _random_signal(data.draw, t), _random_signal(data.draw, t)
    cases = {
        "x + y": (x + y, x.value + y.value),
        "x - y": (x - y, x.value - y.value),
        "-x": (-x, -x.value),
        "c + x": (c + x, c + x.value),
        "x + c": (x + c, x.value + c),
        "c - x": (c - x, c - x.value),
        "x - c": (x - c, x.value - c),
        "c * x": (c * x, c * x.value),
        "x * c": (x * c, x.value * c),
        "x * y": (x * y, x.value * y.value),
        "x * y * x": (x * y * x, x.value**2 * y.value),
        "np scalar * x": (np.float64(c) * x, c * x.value),
    }
    for name, (signal, value) in cases.items():
        assert isinstance(signal, Signal), name
        np.testing.assert_allclose(signal.value, value, atol=1e-12, err_msg=name)
        assert_exact_signal(signal, name=name)


def test_product_rule_against_closed_form():
    t = grid(0.0, 2.0)
    x = sum_of_sines(t, [1.0], [0.7], [0.2])
    y = linear_phase(t, 0.0, 0.5)  # 2t
    p = x * y
    w = 2 * np.pi * 0.7
    arg = w * t + 0.2
    np.testing.assert_allclose(p.rate, 2 * np.sin(arg) + 2 * t * w * np.cos(arg), atol=1e-12)
    np.testing.assert_allclose(p.accel, 4 * w * np.cos(arg) - 2 * t * w**2 * np.sin(arg), atol=1e-10)


def _poly(coefficients):
    c = np.polynomial.Polynomial(coefficients)

    def f(phi, derivative):
        return c.deriv(derivative)(phi) if derivative else c(phi)

    return f


def _sine(k):
    def f(phi, derivative):
        w = 2 * np.pi * k
        return [np.sin(w * phi), w * np.cos(w * phi), -(w**2) * np.sin(w * phi)][derivative]

    return f


@settings(max_examples=30, deadline=None)
@given(data=st.data(), k=st.integers(1, 4),
       coefficients=st.lists(st.floats(-2.0, 2.0), min_size=1, max_size=5))
def test_compose_applies_the_chain_rule(data, k, coefficients):
    t = grid(-0.3, 3.0)
    warps = {
        "phase_warp": phase_warp(t, data.draw(st.floats(0.0, 0.5)), data.draw(st.floats(0.5, 2.0))),
        "linear_phase": linear_phase(t, 0.0, data.draw(st.floats(0.5, 2.0))),
        "wobbly": linear_phase(t, 0.0, 1.5) + sum_of_sines(t, [0.05], [data.draw(st.floats(0.2, 1.0))], [0.3]),
    }
    for warp_name, warp in warps.items():
        for f_name, f in (("sine", _sine(k)), ("poly", _poly(coefficients))):
            s = compose(f, warp)
            np.testing.assert_allclose(s.value, f(warp.value, 0), atol=1e-12)
            if np.abs(s.rate).max() > 1e-9:
                assert_exact_signal(s, name=f"{f_name}∘{warp_name}")


def test_compose_of_identity_is_the_warp():
    t = grid()
    warp = phase_warp(t, 0.2, 1.1) * 3.0 + 0.5
    s = compose(lambda phi, d: [phi, np.ones_like(phi), np.zeros_like(phi)][d], warp)
    for a, b in zip(s.as_tuple(), warp.as_tuple()):
        np.testing.assert_allclose(a, b, atol=1e-12)


def test_constant_signal():
    s = Signal.constant(2.5, 7)
    np.testing.assert_array_equal(s.value, 2.5)
    np.testing.assert_array_equal(s.rate, 0.0)
    np.testing.assert_array_equal(s.accel, 0.0)
    assert s.as_tuple()[0] is s.value
