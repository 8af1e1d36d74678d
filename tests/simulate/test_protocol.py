"""The protocol T0-T6: exact derivatives of every coordinate and context signal, and
physiologically sensible motion.

Plans are those of the default cohort (``cohort.trial_plan`` for subject 0,
``SimulationOptions()``), evaluated on a 2 kHz grid over the whole recording.  Rates are
checked against central differences of the values (error O(dt²)); accelerations against
central differences of the rates, allowing the O(dt) error at the joins of quintic ramps
(``dt/2 · max|jerk|``); both also by integration (cumulative trapezoid).
"""

from functools import cache, lru_cache

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid

from analysis.simulate.body import COORDINATE_NAMES, CoordinateTrajectories, forward_kinematics
from analysis.simulate.cohort import SimulationOptions, make_subject, subject_table, trial_plan
from analysis.simulate.protocol import (
    FEET_PLANTED_TESTS,
    SEATED_LOAD,
    STILL_AFTER_S,
    STILL_BEFORE_S,
    WALK_DISTANCE_M,
    _bump_shape,
    _ramped_phase,
    _smooth_indicator,
    _swing_shape,
    plant_feet,
    seated_posture,
    standing_posture,
)
from analysis.simulate.trajectory import Signal, phase_warp, smoothstep, sum_of_sines
from tests.simulate.derivative_checks import DT, FS, assert_derivative

SIDES = ("right", "left")
SUFFIX = {"right": "_r", "left": "_l"}
MOVEMENT_TESTS = ("T1", "T2", "T3", "T4", "T5", "T6")
CASES = [("T0", 1)] + [(test, rep) for test in MOVEMENT_TESTS for rep in (1, 2)]


def assert_exact_signal(signal: Signal, *, name=""):
    for array in signal.as_tuple():
        assert np.all(np.isfinite(array)), name
    assert_derivative(signal.value, signal.rate, rtol=1e-3, name=f"{name} rate")
    assert_derivative(signal.rate, signal.accel, rtol=3e-3, name=f"{name} accel", kinks=True)


OPTIONS = SimulationOptions()


@lru_cache(maxsize=1)
def subject():
    return make_subject(subject_table(OPTIONS)[0], 0, OPTIONS)


@cache
def evaluated(test: str, repetition: int, fs: float = FS):
    plan = trial_plan(subject(), test, repetition, OPTIONS)
    time_s = np.arange(int(round(plan.duration_s * fs))) / fs
    coords, context = plan.coordinates(time_s)
    return plan, time_s, coords, context


def deg(x):
    return np.degrees(x)


# --- exact derivatives -----------------------------------------------------------------------


@pytest.mark.parametrize("test, repetition", CASES)
def test_every_coordinate_has_exact_derivatives(test, repetition):
    plan, time_s, coords, _ = evaluated(test, repetition)
    assert plan.test == test
    assert time_s[-1] > plan.duration_s - 2 * DT
    assert set(coords) <= set(COORDINATE_NAMES)
    assert {"pelvis_tilt", "hip_flexion_r", "hip_flexion_l", "knee_angle_r", "knee_angle_l"} <= set(coords)
    for name, signal in coords.items():
        assert signal.value.shape == (time_s.size,), name
        assert_exact_signal(signal, name=f"{test} r{repetition} {name}")


@pytest.mark.parametrize("test, repetition", CASES)
def test_tissue_context_signals_have_exact_derivatives(test, repetition):
    _, time_s, coords, context = evaluated(test, repetition)
    for side in SIDES:
        # the context's joint angles are the coordinates themselves
        for signal, name in ((context.knee_flexion[side], "knee_angle"), (context.hip_flexion[side], "hip_flexion")):
            np.testing.assert_array_equal(signal.value, coords[f"{name}{SUFFIX[side]}"].value)
            np.testing.assert_array_equal(signal.rate, coords[f"{name}{SUFFIX[side]}"].rate)
            np.testing.assert_array_equal(signal.accel, coords[f"{name}{SUFFIX[side]}"].accel)
        load = context.load[side]
        assert load.value.shape == (time_s.size,)
        assert load.value.min() >= -1e-12 and load.value.max() <= 1.0 + 1e-12
        if np.abs(load.rate).max() > 0:
            assert_exact_signal(load, name=f"{test} r{repetition} load {side}")
    seated = context.seated
    assert seated.value.shape == (time_s.size,)
    assert seated.value.min() >= -1e-12 and seated.value.max() <= 1.0 + 1e-12
    if np.abs(seated.rate).max() > 0:
        assert_exact_signal(seated, name=f"{test} r{repetition} seated")


def test_helper_shapes_have_exact_derivatives():
    t = np.arange(0.0, 3.0, DT)
    phase = phase_warp(t, 0.5, 1.6)
    swing = _swing_shape(phase, 0.5, 0.25)
    bump = _bump_shape(phase)
    x = sum_of_sines(t, [0.6, 0.2], [0.4, 1.1], [0.0, 1.0]) + 0.9
    indicator = _smooth_indicator(x, 0.8, 1.2)
    for name, s in (("swing", swing), ("bump", bump), ("indicator", indicator)):
        assert_exact_signal(s, name=name)
    # the indicator is the quintic smoothstep of the signal, its derivatives by the chain rule
    np.testing.assert_allclose(indicator.value, smoothstep(x.value, 0.8, 0.4).value)
    assert indicator.value.min() == 0.0 and indicator.value.max() == 1.0
    # swing: F at a quarter of the phase, -E at three quarters, rest to rest
    for phi, expected in ((0.25, 0.5), (0.75, -0.25), (0.0, 0.0), (1.0, 0.0), (0.5, 0.0)):
        p = Signal(np.array([phi]), np.array([1.0]), np.array([0.0]))
        assert _swing_shape(p, 0.5, 0.25).value[0] == pytest.approx(expected, abs=1e-12)
    assert swing.value.max() == pytest.approx(0.5, abs=1e-6) and swing.value.min() == pytest.approx(-0.25, abs=1e-6)
    assert bump.value.max() == pytest.approx(1.0, abs=1e-6) and bump.value.min() == pytest.approx(0.0, abs=1e-12)
    for s in (swing, bump):
        assert s.rate[0] == s.rate[-1] == s.accel[0] == s.accel[-1] == 0.0


# --- the ramped gait phase ------------------------------------------------------------------------


@pytest.mark.parametrize("start, ramp, steady, period", [
    (1.5, 1.1, 4.0, 1.1),  # walking: the ramp is one stride
    (1.5, 0.3, 2.4, 2.7),  # sit-to-stand: one cycle eased in and out
    (0.2, 0.5, 0.0, 0.8),  # no steady part
])
def test_ramped_phase_is_the_integral_of_its_rate(start, ramp, steady, period):
    t = np.arange(0.0, start + 2 * ramp + steady + 1.0, DT)
    phase, envelope = _ramped_phase(t, start, ramp, steady, period)
    np.testing.assert_allclose(phase.rate, envelope.value / period)
    np.testing.assert_allclose(phase.accel, envelope.rate / period)
    integral = cumulative_trapezoid(phase.rate, t, initial=0.0)
    np.testing.assert_allclose(integral, phase.value - phase.value[0], atol=1e-6 * (ramp + steady) / period)
    assert_exact_signal(phase, name="phase")
    assert_exact_signal(envelope, name="envelope")
    before, after = t <= start, t >= start + 2 * ramp + steady
    np.testing.assert_array_equal(phase.value[before], 0.0)
    np.testing.assert_allclose(phase.value[after], (ramp + steady) / period, rtol=1e-12)
    np.testing.assert_array_equal(phase.rate[before | after], 0.0)
    assert np.all(np.diff(phase.value) >= -1e-12)  # non-decreasing (up to rounding)
    steady_part = (t >= start + ramp) & (t <= start + ramp + steady)
    np.testing.assert_allclose(envelope.value[steady_part], 1.0)
    np.testing.assert_allclose(phase.rate[steady_part], 1.0 / period)


@pytest.mark.parametrize("repetition", [1, 2])
def test_walking_phase_totals_the_ramps_and_steady_strides_and_covers_7_m(repetition):
    plan, t, coords, _ = evaluated("T6", repetition)
    period = plan.description["stride_period_s"]
    stride = plan.description["stride_length_m"]
    ramp = period
    steady = plan.duration_s - STILL_BEFORE_S - STILL_AFTER_S - 2 * ramp
    phase, envelope = _ramped_phase(t, STILL_BEFORE_S, ramp, steady, period)
    assert phase.value[0] == 0.0
    assert phase.value[-1] == pytest.approx((ramp + steady) / period, rel=1e-12)
    still_end = t >= plan.duration_s - STILL_AFTER_S
    np.testing.assert_allclose(phase.value[still_end], phase.value[-1], rtol=1e-12)
    travel = coords["pelvis_tx"].value[-1] - coords["pelvis_tx"].value[0]
    assert travel == pytest.approx(stride * phase.value[-1], abs=1e-9)
    assert travel == pytest.approx(WALK_DISTANCE_M, abs=1e-6)
    assert 6.0 <= travel <= 8.0
    # forward progression never reverses and the speed is that of normal walking
    speed = coords["pelvis_tx"].rate
    steady_part = (t > STILL_BEFORE_S + ramp) & (t < STILL_BEFORE_S + ramp + steady)
    assert 0.9 <= np.mean(speed[steady_part]) <= 1.7
    assert speed.min() > -0.05


# --- still periods ------------------------------------------------------------------------------


@pytest.mark.parametrize("test, repetition", [(test, rep) for test in MOVEMENT_TESTS for rep in (1, 2)])
def test_movement_trials_start_and_end_still(test, repetition):
    plan, t, coords, context = evaluated(test, repetition)
    for window in (t < 1.0, t > plan.duration_s - 1.0):
        for name, s in coords.items():
            assert np.abs(s.rate[window]).max() < 1e-9, name
            assert np.abs(s.accel[window]).max() < 1e-9, name
            assert np.ptp(s.value[window]) < 1e-9, name
        assert np.ptp(context.seated.value[window]) < 1e-12
    # the motion itself lies between the still periods and is not small
    moving = max(np.abs(s.rate).max() for name, s in coords.items()
                 if name not in ("pelvis_tx", "pelvis_ty", "pelvis_tz"))
    assert moving > np.radians(20.0)


# --- physiological sanity ------------------------------------------------------------------------


def test_T0_quiet_stance_sways_by_a_fraction_of_a_degree():
    plan, t, coords, context = evaluated("T0", 1)
    assert plan.duration_s == pytest.approx(20.0)
    lean = -(coords["pelvis_tilt"].value - standing_posture()["pelvis_tilt"])
    assert 0.05 <= deg(np.std(lean)) <= 1.0
    assert deg(np.abs(lean).max()) < 3.0
    assert deg(max(np.abs(s.rate).max() for n, s in coords.items() if not n.startswith("pelvis_t"))) < 10.0
    np.testing.assert_array_equal(context.seated.value, 0.0)


@pytest.mark.parametrize("repetition", [1, 2])
def test_T1_standing_bow_is_mostly_hip_flexion(repetition):
    plan, t, coords, context = evaluated("T1", repetition)
    for side in SIDES:
        hip = deg(coords[f"hip_flexion{SUFFIX[side]}"].value)
        assert 25.0 <= hip.max() <= 65.0
        knee = f"knee_angle{SUFFIX[side]}"
        np.testing.assert_allclose(coords[knee].value, standing_posture()[knee])
    trunk = -deg(coords["pelvis_tilt"].value + coords["lumbar_extension"].value
                 - standing_posture()["pelvis_tilt"] - standing_posture()["lumbar_extension"])
    assert 30.0 <= trunk.max() <= 65.0  # trunk inclination of the bow
    np.testing.assert_array_equal(context.seated.value, 0.0)  # a bow is not sitting
    for side in SIDES:
        np.testing.assert_allclose(context.load[side].value, 1.0)


@pytest.mark.parametrize("repetition", [1, 2])
def test_T2_seated_bow_leans_the_trunk_forward_on_the_chair(repetition):
    plan, t, coords, context = evaluated("T2", repetition)
    seated = seated_posture()
    lean = -deg(coords["pelvis_tilt"].value + coords["lumbar_extension"].value
                - seated["pelvis_tilt"] - seated["lumbar_extension"])
    assert 20.0 <= lean.max() <= 45.0
    for side in SIDES:
        knee = deg(coords[f"knee_angle{SUFFIX[side]}"].value)
        assert 80.0 <= knee.min() and knee.max() <= 100.0
    np.testing.assert_array_equal(context.seated.value, 1.0)
    for side in SIDES:
        np.testing.assert_allclose(context.load[side].value, SEATED_LOAD)


@pytest.mark.parametrize("repetition", [1, 2])
def test_T3_sit_to_stand_goes_from_seated_to_standing_and_back(repetition):
    plan, t, coords, context = evaluated("T3", repetition)
    rest = (t < 1.0) | (t > plan.duration_s - 1.0)
    for side in SIDES:
        knee = deg(coords[f"knee_angle{SUFFIX[side]}"].value)
        assert np.all((80.0 <= knee[rest]) & (knee[rest] <= 105.0))  # seated, about 90 deg
        assert knee.min() < 20.0  # standing
        hip = deg(coords[f"hip_flexion{SUFFIX[side]}"].value)
        assert 90.0 <= hip.max() <= 125.0  # forward lean before seat-off
        assert hip.min() < 20.0
    standing = deg(np.maximum(coords["knee_angle_r"].value, coords["knee_angle_l"].value)) < 20.0
    assert standing.sum() > 0.3 * FS
    # seated (and so the seated tissue deformation) in the seated rests, not while standing
    np.testing.assert_allclose(context.seated.value[rest], 1.0, atol=1e-12)
    np.testing.assert_allclose(context.seated.value[standing], 0.0, atol=1e-12)
    for side in SIDES:
        np.testing.assert_allclose(context.load[side].value[rest], SEATED_LOAD, atol=1e-12)
        np.testing.assert_allclose(context.load[side].value[standing], 1.0, atol=1e-12)


@pytest.mark.parametrize("repetition", [1, 2])
def test_T4_seated_shank_lift_extends_the_knee_of_each_leg_in_turn(repetition):
    plan, t, coords, context = evaluated("T4", repetition)
    lowest = {}
    for side in SIDES:
        knee = deg(coords[f"knee_angle{SUFFIX[side]}"].value)
        assert 80.0 <= knee[0] <= 100.0 and knee[-1] == pytest.approx(knee[0])
        assert 0.0 <= knee.min() <= 60.0  # lifted: 10-30 deg target, at least 30 deg of extension
        assert knee[0] - knee.min() >= 30.0 - 1e-9
        lowest[side] = t[np.argmin(knee)]
        hip = deg(coords[f"hip_flexion{SUFFIX[side]}"].value)
        assert np.ptp(hip) < 10.0  # the thigh stays on the chair
    assert lowest["left"] < lowest["right"]  # the left shank first
    # one leg at a time
    lifted = {side: deg(coords[f"knee_angle{SUFFIX[side]}"].value) < 70.0 for side in SIDES}
    assert not np.any(lifted["left"] & lifted["right"])
    np.testing.assert_array_equal(context.seated.value, 1.0)


@pytest.mark.parametrize("repetition", [1, 2])
def test_T5_standing_leg_swing_flexes_and_extends_the_hip(repetition):
    plan, t, coords, context = evaluated("T5", repetition)
    posture = standing_posture()
    peak = {}
    for side in SIDES:
        name = f"hip_flexion{SUFFIX[side]}"
        delta = deg(coords[name].value - posture[name])
        assert 20.0 <= delta.max() <= 40.0
        assert -20.0 <= delta.min() <= -8.0
        assert t[np.argmax(delta)] < t[np.argmin(delta)]  # forward, then back
        peak[side] = t[np.argmax(delta)]
        knee = deg(coords[f"knee_angle{SUFFIX[side]}"].value)
        assert knee.max() < 15.0  # nearly straight
    assert peak["left"] < peak["right"]  # the left leg first
    swinging = {side: np.abs(coords[f"hip_flexion{SUFFIX[side]}"].rate) > 1e-9 for side in SIDES}
    assert not np.any(swinging["left"] & swinging["right"])
    np.testing.assert_array_equal(context.seated.value, 0.0)
    for side in SIDES:  # the swinging leg is unloaded
        assert context.load[side].value.min() < 0.05


@pytest.mark.parametrize("repetition", [1, 2])
def test_T6_walking_has_normal_knee_swing_flexion(repetition):
    plan, t, coords, context = evaluated("T6", repetition)
    period = plan.description["stride_period_s"]
    steady = (t > STILL_BEFORE_S + period) & (t < plan.duration_s - STILL_AFTER_S - period)
    for side in SIDES:
        knee = deg(coords[f"knee_angle{SUFFIX[side]}"].value)
        assert 50.0 <= knee[steady].max() <= 75.0
        assert knee[steady].min() < 20.0
        hip = deg(coords[f"hip_flexion{SUFFIX[side]}"].value)
        assert 15.0 <= hip[steady].max() <= 45.0 and -25.0 <= hip[steady].min() <= -5.0
        load = context.load[side].value
        assert load[steady].min() < 0.05 and load[steady].max() > 0.95  # stance and swing alternate
    # the knee flexion peak falls in swing (unloaded), not in stance
    for side in SIDES:
        knee = coords[f"knee_angle{SUFFIX[side]}"].value
        i = np.flatnonzero(steady)[np.argmax(knee[steady])]
        assert context.load[side].value[i] < 0.5
    np.testing.assert_array_equal(context.seated.value, 0.0)
    assert 0.8 <= period <= 1.4


# --- known modelling limitations (see the report; not fixed here) ----------------------------------


def _foot_excursion_mm(test, repetition):
    plan, t, coords, _ = evaluated(test, repetition, 100.0)
    if test in FEET_PLANTED_TESTS:  # as the cohort simulates them
        coords = plant_feet(plan, coords, t, subject().anthropometry)
    trajectories = CoordinateTrajectories.from_dict(t, {k: v.as_tuple() for k, v in coords.items()})
    kinematics = forward_kinematics(subject().anthropometry, trajectories)
    return max(np.ptp(kinematics[f"foot{SUFFIX[s]}"].pivot_position_m, axis=0).max() for s in SIDES) * 1000.0


def test_feet_stay_put_in_the_seated_bow():
    assert _foot_excursion_mm("T2", 1) < 1.0


def test_feet_stay_put_in_quiet_stance():
    # the sway is an inverted pendulum about the ankles (AP and, since this fix, ML: the feet
    # used to slide 10 mm); what is left (about 2.4 mm, mostly vertical) is the linearised
    # pelvis shift with the hip width and the bent posture, at sway frequencies below 1 Hz
    assert _foot_excursion_mm("T0", 1) < 3.0


@pytest.mark.parametrize("test", FEET_PLANTED_TESTS)
def test_planting_holds_the_mean_ankle_still_exactly(test):
    plan, t, coords, _ = evaluated(test, 1)  # the 2 kHz grid of the derivative checks
    planted = plant_feet(plan, coords, t, subject().anthropometry)
    trajectories = CoordinateTrajectories.from_dict(t, {k: v.as_tuple() for k, v in planted.items()})
    kinematics = forward_kinematics(subject().anthropometry, trajectories)
    mean = 0.5 * (kinematics["foot_r"].pivot_position_m + kinematics["foot_l"].pivot_position_m)
    assert np.ptp(mean, axis=0).max() < 1e-9
    velocity = 0.5 * (kinematics["foot_r"].pivot_velocity_m_s + kinematics["foot_l"].pivot_velocity_m_s)
    assert np.abs(velocity).max() < 1e-9
    for name in ("pelvis_tx", "pelvis_ty", "pelvis_tz"):
        assert_exact_signal(planted[name], name=name)


@pytest.mark.xfail(strict=True, reason="T3: with the mean ankle held still, the two ankles still move relative to "
                                       "each other (15 cm sideways for the mean template): the source's hip and "
                                       "knee angles do not fit the idealised joint axes of the body model")
def test_feet_stay_put_in_sit_to_stand():
    assert _foot_excursion_mm("T3", 1) < 20.0
