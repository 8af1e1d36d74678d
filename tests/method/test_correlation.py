"""Tests for analysis.method.correlation (paper eqs. 7-10: alignment and correlation)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import ndimage

from analysis.frames import STANDARD_GRAVITY_M_S2
from analysis.method.correlation import MIN_SAMPLES, CorrelationResult, align, correlate_calibrated, estimate_lag

GRAVITY_SPECIFIC_FORCE = np.array([0.0, 0.0, -STANDARD_GRAVITY_M_S2])  # body frame, at rest


def band_limited(n, k=3, *, seed=0, sigma=4.0, scale=(1.0, 2.0, 0.5)):
    """Smoothed white noise, shape (n, k): a broadband but band-limited random signal."""
    rng = np.random.default_rng(seed)
    x = ndimage.gaussian_filter1d(rng.normal(size=(n, k)), sigma, axis=0)
    return x / x.std(axis=0) * np.asarray(scale[:k])


def rot_z(theta):
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def per_axis_centred(x):
    return x - x.mean(axis=0)


def pooled_reference(a, b):
    """Independent formula: np.corrcoef of the flattened per-axis-centred signals."""
    return np.corrcoef(per_axis_centred(a).ravel(), per_axis_centred(b).ravel())[0, 1]


def naive_global(a, b):
    """The naive coefficient: flatten first, then centre on the global mean."""
    return np.corrcoef(np.asarray(a).ravel(), np.asarray(b).ravel())[0, 1]


# --------------------------------------------------------------------------- correlation


def test_identical_signals():
    a = band_limited(500) + GRAVITY_SPECIFIC_FORCE
    result = correlate_calibrated(a, a)
    assert isinstance(result, CorrelationResult)
    assert result.pooled == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(result.per_axis, 1.0, atol=1e-12)
    assert result.per_axis.shape == (3,)
    assert result.lag_samples == 0 and result.n_samples == 500


def test_result_is_frozen_and_read_only():
    a = band_limited(100)
    result = correlate_calibrated(a, a)
    with pytest.raises(dataclasses.FrozenInstanceError):
        result.pooled = 0.0  # type: ignore[misc]
    with pytest.raises(ValueError):
        result.per_axis[0] = 0.0


def test_inputs_not_mutated():
    a = band_limited(200, seed=1)
    b = band_limited(200, seed=2)
    a0, b0 = a.copy(), b.copy()
    correlate_calibrated(a, b, max_lag_samples=20)
    estimate_lag(a, b, max_lag_samples=20)
    align(a, b, 5)
    np.testing.assert_array_equal(a, a0)
    np.testing.assert_array_equal(b, b0)


@pytest.mark.parametrize("theta_deg", [0.5, 3.0, 10.0, 45.0])
def test_small_rotation_about_z_analytic(theta_deg):
    theta = np.deg2rad(theta_deg)
    a = band_limited(800, seed=3) + GRAVITY_SPECIFIC_FORCE
    b = a @ rot_z(theta).T
    result = correlate_calibrated(a, b)
    # <a', R a'> = cos(theta) (x'^2 + y'^2) + z'^2 exactly (the sin terms cancel), and a
    # rotation preserves the centred sum of squares, so:
    ac = per_axis_centred(a)
    sxx, syy, szz = (ac**2).sum(axis=0)
    expected = (np.cos(theta) * (sxx + syy) + szz) / (sxx + syy + szz)
    assert result.pooled == pytest.approx(expected, abs=1e-12)
    assert result.pooled == pytest.approx(pooled_reference(a, b), abs=1e-12)
    assert result.per_axis[2] == pytest.approx(1.0, abs=1e-12)  # z untouched
    assert result.pooled < 1.0 or theta_deg == 0.0


def test_rotation_of_planar_motion_gives_cosine():
    theta = np.deg2rad(20.0)
    a = band_limited(600, seed=4)
    a[:, 2] = -STANDARD_GRAVITY_M_S2  # motion only in the rotation plane, gravity on z
    result = correlate_calibrated(a, a @ rot_z(theta).T)
    assert result.pooled == pytest.approx(np.cos(theta), abs=1e-12)
    assert np.isnan(result.per_axis[2])  # constant axis


def test_pooled_matches_independent_formula_on_random_data():
    rng = np.random.default_rng(5)
    for seed in range(5):
        a = band_limited(300, seed=seed) + rng.normal(size=3) * 5
        b = 0.7 * a @ rot_z(0.3).T + rng.normal(scale=0.5, size=a.shape) + rng.normal(size=3)
        result = correlate_calibrated(a, b)
        assert result.pooled == pytest.approx(pooled_reference(a, b), abs=1e-12)
        expected_axes = [np.corrcoef(a[:, j], b[:, j])[0, 1] for j in range(3)]
        np.testing.assert_allclose(result.per_axis, expected_axes, atol=1e-12)


def test_pooled_invariant_to_per_axis_offsets_naive_is_not():
    a = band_limited(1000, seed=6)
    b = band_limited(1000, seed=7)  # unrelated movement
    r0 = correlate_calibrated(a, b).pooled
    assert abs(r0) < 0.2
    a_g = a + GRAVITY_SPECIFIC_FORCE
    b_g = b + GRAVITY_SPECIFIC_FORCE + [0.3, -0.2, 0.1]  # plus a small sensor bias
    assert correlate_calibrated(a_g, b_g).pooled == pytest.approx(r0, abs=1e-12)
    np.testing.assert_allclose(correlate_calibrated(a_g, b_g).per_axis, correlate_calibrated(a, b).per_axis)
    # the naive flattened, globally-centred coefficient is dominated by gravity
    assert naive_global(a, b) == pytest.approx(r0, abs=0.05)
    assert naive_global(a_g, b_g) > 0.9


def test_scaling_invariance():
    a = band_limited(400, seed=8)
    b = a @ rot_z(0.2).T + 0.3 * band_limited(400, seed=9)
    r = correlate_calibrated(a, b)
    for scale in (1e-3, 2.0, 1e4):
        scaled = correlate_calibrated(scale * a, b)
        assert scaled.pooled == pytest.approx(r.pooled, abs=1e-12)
        np.testing.assert_allclose(scaled.per_axis, r.per_axis, atol=1e-12)
    # per-axis coefficients are invariant to per-axis positive scale factors as well
    np.testing.assert_allclose(correlate_calibrated(a * [1.0, 5.0, 0.1], b).per_axis, r.per_axis, atol=1e-12)


def test_anti_correlated():
    a = band_limited(300, seed=10)
    result = correlate_calibrated(a, -2.0 * a + [0.0, 0.0, -9.81])
    assert result.pooled == pytest.approx(-1.0, abs=1e-12)
    np.testing.assert_allclose(result.per_axis, -1.0, atol=1e-12)


def test_one_dimensional_input():
    a = band_limited(200, k=1, seed=11)[:, 0]
    result = correlate_calibrated(a, 3.0 * a + 1.0)
    assert result.per_axis.shape == (1,)
    assert result.pooled == pytest.approx(1.0, abs=1e-12)


def test_constant_axis_gives_nan_per_axis_but_finite_pooled():
    a = band_limited(200, seed=12)
    b = a.copy()
    b[:, 1] = 4.0
    result = correlate_calibrated(a, b)
    assert np.isnan(result.per_axis[1])
    np.testing.assert_allclose(result.per_axis[[0, 2]], 1.0)
    ss = (per_axis_centred(a) ** 2).sum(axis=0)
    assert result.pooled == pytest.approx((ss[0] + ss[2]) / np.sqrt(ss.sum() * (ss[0] + ss[2])))


# --------------------------------------------------------------------------- lag


def shifted_pair(n, shift, seed=13):
    """``b[t] = a[t - shift]`` (b late by ``shift`` samples), both of length n."""
    s = band_limited(n + abs(shift), seed=seed)
    if shift >= 0:
        return s[shift:], s[: n]
    return s[:n], s[-shift:]


@pytest.mark.parametrize("shift", [7, -7, 0, 1, -1, 23])
def test_known_lag_is_recovered_with_documented_sign(shift):
    a, b = shifted_pair(600, shift)
    # documented convention: a[t] == b[t + L]
    t = np.arange(max(0, -shift), min(600, 600 - shift))
    np.testing.assert_array_equal(a[t], b[t + shift])
    assert estimate_lag(a, b, max_lag_samples=30) == shift
    result = correlate_calibrated(a, b, max_lag_samples=30)
    assert result.lag_samples == shift
    assert result.n_samples == 600 - abs(shift)
    assert result.pooled == pytest.approx(1.0, abs=1e-12)
    a_al, b_al = align(a, b, shift)
    np.testing.assert_array_equal(a_al, b_al)


def test_delayed_copy_has_positive_lag():
    a = band_limited(300, seed=14)
    b = np.vstack([np.zeros((7, 3)), a[:-7]])  # b[t] = a[t - 7]: b is late
    assert estimate_lag(a, b, max_lag_samples=20) == 7
    assert estimate_lag(b, a, max_lag_samples=20) == -7


def test_lag_with_noise_and_gravity():
    rng = np.random.default_rng(15)
    a, b = shifted_pair(1000, 7, seed=16)
    a = a + GRAVITY_SPECIFIC_FORCE + rng.normal(scale=0.05, size=a.shape)
    b = b @ rot_z(np.deg2rad(2.0)).T + GRAVITY_SPECIFIC_FORCE + rng.normal(scale=0.05, size=b.shape)
    before = correlate_calibrated(a, b)
    after = correlate_calibrated(a, b, max_lag_samples=50)
    assert after.lag_samples == 7
    assert after.pooled > 0.99
    assert after.pooled > before.pooled + 0.05


def test_lag_outside_search_range_is_not_found():
    a, b = shifted_pair(600, 20)
    lag = estimate_lag(a, b, max_lag_samples=5)
    assert abs(lag) <= 5
    assert estimate_lag(a, b, max_lag_samples=0) == 0
    assert correlate_calibrated(a, b).lag_samples == 0


def test_different_lengths():
    s = band_limited(700, seed=17)
    a = s[100:600]  # a[t] = s[t + 100]
    b = s[90:700]  # b[u] = s[u + 90]: a[t] = b[t + 10]
    assert estimate_lag(a, b, max_lag_samples=40) == 10
    assert estimate_lag(b, a, max_lag_samples=40) == -10
    result = correlate_calibrated(a, b, max_lag_samples=40)
    assert result.lag_samples == 10 and result.n_samples == 500
    assert result.pooled == pytest.approx(1.0, abs=1e-12)


def test_one_dimensional_lag():
    a, b = shifted_pair(400, -4, seed=18)
    assert estimate_lag(a[:, 0], b[:, 0], max_lag_samples=10) == -4


@settings(max_examples=60, deadline=None)
@given(shift=st.integers(-25, 25), seed=st.integers(0, 10_000))
def test_lag_recovery_property(shift, seed):
    a, b = shifted_pair(400, shift, seed=seed)
    assert estimate_lag(a, b, max_lag_samples=30) == shift


# --------------------------------------------------------------------------- align


def test_align_known():
    a = np.arange(10)
    b = np.arange(100, 108)
    a_al, b_al = align(a, b, 3)  # a[t] with b[t + 3]
    np.testing.assert_array_equal(a_al, np.arange(0, 5))
    np.testing.assert_array_equal(b_al, np.arange(103, 108))
    a_al, b_al = align(a, b, -2)  # a[t] with b[t - 2]
    np.testing.assert_array_equal(a_al, np.arange(2, 10))
    np.testing.assert_array_equal(b_al, np.arange(100, 108))
    a_al, b_al = align(a, b, 0)
    assert a_al.shape == b_al.shape == (8,)
    a_al[0] = -1
    assert a[0] == 0  # copies


def test_align_2d_and_errors():
    a = np.zeros((10, 3))
    a_al, b_al = align(a, np.ones((10, 3)), 4)
    assert a_al.shape == b_al.shape == (6, 3)
    with pytest.raises(ValueError):
        align(a, a, 10)
    with pytest.raises(ValueError):
        align(a, a, -10)
    with pytest.raises(ValueError):
        align(a, a, 1.5)
    with pytest.raises(ValueError):
        align(np.float64(1.0), a, 0)


# --------------------------------------------------------------------------- errors


@pytest.mark.parametrize(
    "a,b,kwargs",
    [
        (np.zeros((10, 3)) + np.arange(10)[:, None], np.full((10, 3), np.nan), {}),
        (np.arange(30.0).reshape(10, 3), np.arange(20.0).reshape(10, 2), {}),
        (np.arange(30.0).reshape(10, 3), np.arange(30.0).reshape(10, 3, 1), {}),
        (np.arange(6.0).reshape(2, 3), np.arange(6.0).reshape(2, 3), {}),  # too few samples
        (np.full((10, 3), 1.0), np.full((10, 3), 2.0), {}),  # both constant
        (np.arange(30.0).reshape(10, 3), np.full((10, 3), 2.0), {}),  # one constant
        (np.arange(30.0).reshape(10, 3), np.arange(30.0).reshape(10, 3), {"max_lag_samples": -1}),
        (np.arange(30.0).reshape(10, 3), np.arange(30.0).reshape(10, 3), {"max_lag_samples": 2.0}),
        (np.arange(30.0).reshape(10, 3), np.arange(30.0).reshape(10, 3), {"max_lag_samples": True}),
        (np.zeros((10, 0)), np.zeros((10, 0)), {}),
    ],
)
def test_correlate_invalid(a, b, kwargs):
    with pytest.raises(ValueError):
        correlate_calibrated(a, b, **kwargs)


def test_estimate_lag_invalid():
    a = band_limited(50)
    with pytest.raises(ValueError):
        estimate_lag(a, np.full((50, 3), 9.81), max_lag_samples=5)  # lag undefined
    with pytest.raises(ValueError):
        estimate_lag(a, a[:, :2], max_lag_samples=5)
    with pytest.raises(ValueError):
        estimate_lag(a, a, max_lag_samples=-1)
    a_nan = a.copy()
    a_nan[3, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        estimate_lag(a_nan, a, max_lag_samples=5)
    with pytest.raises(TypeError):
        estimate_lag(a, a, 5)  # max_lag_samples is keyword-only


def test_only_lags_with_min_overlap_are_searched():
    assert MIN_SAMPLES == 3
    a = band_limited(3, seed=19)
    b = band_limited(3, seed=20)
    # with 3 samples each only lag 0 leaves 3 overlapping samples
    for normalise in (True, False):
        assert estimate_lag(a, b, max_lag_samples=1000, normalise=normalise) == 0


@pytest.mark.parametrize("seed", range(5))
def test_normalised_lag_maximises_pooled_correlation_on_overlap(seed):
    """Brute force: the normalised score of each lag is the pooled r of the aligned overlap."""
    rng = np.random.default_rng(seed)
    a = band_limited(150, seed=seed) + GRAVITY_SPECIFIC_FORCE
    b = np.roll(a, 5, axis=0) @ rot_z(0.4).T + rng.normal(scale=0.8, size=a.shape) + [1.0, 0.0, 0.0]
    max_lag = 15
    scores = {lag: correlate_calibrated(*align(a, b, lag)).pooled for lag in range(-max_lag, max_lag + 1)}
    assert estimate_lag(a, b, max_lag_samples=max_lag) == max(scores, key=scores.get)


@pytest.mark.parametrize("seed", range(3))
def test_raw_lag_maximises_summed_cross_correlation(seed):
    a = band_limited(120, seed=seed)
    b = np.roll(a, -3, axis=0) + np.random.default_rng(seed).normal(scale=0.5, size=a.shape)
    ac, bc = per_axis_centred(a), per_axis_centred(b)
    max_lag = 10
    raw = {}
    for lag in range(-max_lag, max_lag + 1):
        x, y = align(ac, bc, lag)
        raw[lag] = float((x * y).sum())
    assert estimate_lag(a, b, max_lag_samples=max_lag, normalise=False) == max(raw, key=raw.get)


def test_normalised_lag_is_exact_where_raw_is_off_by_one():
    a, b = shifted_pair(400, 2, seed=452)  # found by hypothesis with the raw score
    assert estimate_lag(a, b, max_lag_samples=30) == 2
    assert estimate_lag(a, b, max_lag_samples=30, normalise=False) == 1


def test_flattened_coefficient_is_corr2_and_rewards_gravity_offsets():
    rng = np.random.default_rng(5)
    a = rng.normal(size=(400, 3)) + [0.0, 0.0, -9.81]
    b = rng.normal(size=(400, 3)) + [0.0, 0.0, -9.81]  # unrelated motion, same gravity
    result = correlate_calibrated(a, b)
    fa, fb = a.ravel() - a.mean(), b.ravel() - b.mean()
    assert result.flattened == pytest.approx(fa @ fb / np.sqrt((fa @ fa) * (fb @ fb)))
    assert result.flattened > 0.9  # the offset between axes, not the motion
    assert abs(result.pooled) < 0.15


def _rotation_x(theta_rad):
    c, s = np.cos(theta_rad), np.sin(theta_rad)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def test_rms_difference_of_a_tilted_gravity_is_the_chord():
    """Two calibrations theta apart about x (forward): the difference is gravity's chord, 2 g sin(theta/2)."""
    t = np.linspace(0.0, 4.0, 400)
    # body frame x forward, y right, z down: at rest a sensor reads specific force up, i.e. -g on z
    a = np.column_stack([np.sin(2.0 * np.pi * t), np.zeros_like(t), np.full_like(t, -STANDARD_GRAVITY_M_S2)])
    theta = np.deg2rad(5.0)
    b = a @ _rotation_x(theta).T  # the x motion is unchanged, gravity tilts into y
    result = correlate_calibrated(a, b)
    assert result.rms_difference == pytest.approx(2.0 * STANDARD_GRAVITY_M_S2 * np.sin(theta / 2.0), rel=1e-12)
    assert correlate_calibrated(a, a).rms_difference == 0.0


def test_rms_difference_is_uncentred_and_after_alignment():
    rng = np.random.default_rng(3)
    a = rng.normal(size=(300, 3))
    offset = np.array([0.3, -0.4, 0.0])  # |offset| = 0.5: invisible to the correlation, not to the RMS
    result = correlate_calibrated(a, a + offset)
    assert result.pooled == pytest.approx(1.0) and result.rms_difference == pytest.approx(0.5, rel=1e-12)
    late = np.vstack([rng.normal(size=(7, 3)), a])[:300]  # b[t] = a[t - 7]
    aligned = correlate_calibrated(a, late, max_lag_samples=10)
    assert aligned.lag_samples == 7 and aligned.rms_difference == pytest.approx(0.0, abs=1e-12)
