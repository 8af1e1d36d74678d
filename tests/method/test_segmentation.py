"""Tests for analysis.method.segmentation (paper Figure 5)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy import ndimage

from analysis.method import segmentation as seg
from analysis.method.segmentation import (
    DEFAULT_CLOSING_S,
    DEFAULT_THRESHOLD,
    DEFAULT_WINDOW_S,
    active_runs,
    activity_curves,
    activity_mask,
    close_mask,
    moving_std,
    segmentation_drivers,
    trim_span,
)
from analysis.protocol import PAPER_SEGMENTATION_DRIVERS

FS = 100.0  # Hz
WINDOW = round(DEFAULT_WINDOW_S * FS)  # samples


def burst_gyro(segments, *, fs=FS, freq_hz=1.0, amplitude=2.0):
    """Gyro (N, 3): ``segments`` is a list of (duration_s, moving) pairs.

    Moving parts are ``amplitude * sin(2 pi f t')`` (t' from the start of the burst) on x
    and a half-amplitude copy on z, so |w|^2 dips to 0 at every zero crossing.
    Returns the gyro and the list of [start, stop) sample indices of the bursts.
    """
    parts, bursts, n = [], [], 0
    for duration_s, moving in segments:
        m = round(duration_s * fs)
        t = np.arange(m) / fs
        part = np.zeros((m, 3))
        if moving:
            s = amplitude * np.sin(2 * np.pi * freq_hz * t)
            part[:, 0] = s
            part[:, 2] = 0.5 * s
            bursts.append((n, n + m))
        parts.append(part)
        n += m
    return np.concatenate(parts), bursts


def brute_moving_std(x, w, pad_mode):
    x = np.asarray(x, dtype=float)
    x2 = x[:, None] if x.ndim == 1 else x
    before, after = w // 2, w - 1 - w // 2
    padded = np.pad(x2, ((before, after), (0, 0)), mode=pad_mode)
    out = np.empty_like(x2)
    for i in range(x2.shape[0]):  # the loop is only in the test
        out[i] = padded[i : i + w].std(axis=0)
    return out.reshape(x.shape)


def brute_close(mask, length):
    """Fill False gaps shorter than ``length`` between True samples, one gap at a time."""
    out = np.array(mask, dtype=bool)
    true_idx = np.flatnonzero(out)
    for left, right in zip(true_idx[:-1], true_idx[1:]):
        gap = right - left - 1
        if 0 < gap < length:
            out[left + 1 : right] = True
    return out


# --------------------------------------------------------------------------- constants


def test_paper_constants():
    assert DEFAULT_WINDOW_S == 0.2
    assert DEFAULT_THRESHOLD == 0.1
    assert DEFAULT_CLOSING_S == 1.0


# --------------------------------------------------------------------------- moving_std


@pytest.mark.parametrize("window", [1, 2, 5, 8, 20, 21])
@pytest.mark.parametrize("mode,pad_mode", [("reflect", "symmetric"), ("nearest", "edge")])
def test_moving_std_matches_brute_force(window, mode, pad_mode):
    rng = np.random.default_rng(window)
    x = rng.normal(size=(57, 3)) * [1.0, 10.0, 0.1] + [0.0, 100.0, -9.81]
    expected = brute_moving_std(x, window, pad_mode)
    np.testing.assert_allclose(moving_std(x, window, mode=mode), expected, rtol=1e-7, atol=1e-8)


def test_moving_std_1d_and_known_values():
    x = np.array([0.0, 0.0, 2.0, 0.0, 0.0, 0.0])
    out = moving_std(x, 3)
    assert out.shape == (6,)
    # windows {0,0,2} -> std of [0, 0, 2] = sqrt(8/9); window of 1 -> zeros
    np.testing.assert_allclose(out[1:4], np.sqrt(8.0 / 9.0))
    np.testing.assert_allclose(out[[0, 4, 5]], 0.0, atol=1e-12)
    np.testing.assert_array_equal(moving_std(x, 1), np.zeros(6))


def test_moving_std_constant_is_zero_and_does_not_mutate():
    x = np.full((30, 3), 9.81)
    copy = x.copy()
    out = moving_std(x, 7)
    np.testing.assert_array_equal(out, 0.0)
    np.testing.assert_array_equal(x, copy)


@pytest.mark.parametrize(
    "x,window,mode",
    [
        (np.zeros((10, 3)), 0, "reflect"),
        (np.zeros((10, 3)), 11, "reflect"),
        (np.zeros((10, 3)), 2.0, "reflect"),
        (np.zeros((10, 3)), 3, "wrap"),
        (np.zeros((0, 3)), 1, "reflect"),
        (np.zeros((4, 3, 2)), 2, "reflect"),
        (np.array([[0.0, np.nan, 0.0]] * 5), 2, "reflect"),
    ],
)
def test_moving_std_invalid(x, window, mode):
    with pytest.raises(ValueError):
        moving_std(x, window, mode=mode)


# --------------------------------------------------------------------------- curves


def test_activity_curves_known_values():
    gyr = np.zeros((50, 3))
    gyr[10] = [3.0, 0.0, 4.0]  # |w|^2 = 25
    gyr[20] = [0.0, 1.0, 0.0]  # |w|^2 = 1
    curves = activity_curves(gyr, FS)
    assert curves.squared_modulus.shape == curves.squared_moving_std.shape == (50,)
    assert curves.squared_modulus[10] == 1.0
    assert curves.squared_modulus[20] == pytest.approx(1.0 / 25.0)
    assert curves.squared_modulus.max() == 1.0
    assert curves.squared_moving_std.max() == pytest.approx(1.0)
    assert np.all(curves.squared_moving_std >= 0)


def test_activity_curves_moving_std_definition():
    rng = np.random.default_rng(1)
    gyr = rng.normal(size=(200, 3))
    curves = activity_curves(gyr, FS, window_s=0.1)
    std = brute_moving_std(gyr, 10, "symmetric")
    expected = (std**2).sum(axis=1)
    np.testing.assert_allclose(curves.squared_moving_std, expected / expected.max(), atol=1e-12)
    modulus = (gyr**2).sum(axis=1)
    np.testing.assert_allclose(curves.squared_modulus, modulus / modulus.max())


def test_activity_curves_are_rotation_invariant():
    gyr, _ = burst_gyro([(1.0, False), (2.0, True), (1.0, False)])
    gyr = gyr + np.random.default_rng(2).normal(scale=0.05, size=gyr.shape)
    c, s = np.cos(0.7), np.sin(0.7)
    rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    a = activity_curves(gyr, FS)
    b = activity_curves(gyr @ rot.T, FS)
    np.testing.assert_allclose(a.squared_modulus, b.squared_modulus, atol=1e-12)
    np.testing.assert_allclose(a.squared_moving_std, b.squared_moving_std, atol=1e-12)


def test_no_motion_gives_zero_curves_and_empty_mask():
    gyr = np.zeros((300, 3))
    curves = activity_curves(gyr, FS)
    np.testing.assert_array_equal(curves.squared_modulus, 0.0)
    np.testing.assert_array_equal(curves.squared_moving_std, 0.0)
    for combine in seg.COMBINE_MODES:
        mask = activity_mask(gyr, FS, combine=combine)
        assert mask.dtype == bool and mask.shape == (300,) and not mask.any()
    with pytest.raises(ValueError, match="no active sample"):
        trim_span(activity_mask(gyr, FS))


def test_constant_rotation_has_no_moving_std():
    gyr = np.tile([0.0, 0.0, 1.0], (300, 1))  # constant rate: modulus 1, moving std 0
    curves = activity_curves(gyr, FS)
    np.testing.assert_allclose(curves.squared_modulus, 1.0)
    np.testing.assert_array_equal(curves.squared_moving_std, 0.0)
    assert activity_mask(gyr, FS).all()
    assert not activity_mask(gyr, FS, combine="and").any()
    assert not activity_mask(gyr, FS, combine="movstd").any()


def test_averaging_two_sensors_halves_the_moving_one():
    moving, _ = burst_gyro([(1.0, False), (2.0, True), (1.0, False)])
    still = np.zeros_like(moving)
    single = activity_curves(moving, FS)
    for gyr in ([moving, still], (still, moving), np.stack([moving, still])):
        both = activity_curves(gyr, FS)
        np.testing.assert_allclose(both.squared_modulus, single.squared_modulus / 2)
        np.testing.assert_allclose(both.squared_moving_std, single.squared_moving_std / 2)
    # thresholding the average at 0.1 == thresholding the moving sensor at 0.2
    np.testing.assert_array_equal(
        activity_mask([moving, still], FS, threshold=0.1), activity_mask(moving, FS, threshold=0.2)
    )


def test_averaging_normalises_each_sensor_first():
    a, _ = burst_gyro([(1.0, False), (2.0, True), (1.0, False)])
    both = activity_curves([a, 10.0 * a], FS)  # same shape, 10x the amplitude
    single = activity_curves(a, FS)
    np.testing.assert_allclose(both.squared_modulus, single.squared_modulus)
    # atol: uniform_filter1d is a running sum, which leaves ~eps residuals after a burst
    np.testing.assert_allclose(both.squared_moving_std, single.squared_moving_std, atol=1e-12)


def test_inputs_not_mutated_and_outputs_read_only():
    gyr, _ = burst_gyro([(1.0, False), (2.0, True), (1.0, False)])
    copy = gyr.copy()
    curves = activity_curves(gyr, FS)
    activity_mask(gyr, FS)
    np.testing.assert_array_equal(gyr, copy)
    with pytest.raises(ValueError):
        curves.squared_modulus[0] = 1.0


@pytest.mark.parametrize(
    "gyr,rate,kwargs",
    [
        (np.zeros((100, 2)), FS, {}),
        (np.zeros(100), FS, {}),
        (np.zeros((100, 3, 2, 1)), FS, {}),
        (np.full((100, 3), np.nan), FS, {}),
        (np.zeros((100, 3)), 0.0, {}),
        (np.zeros((100, 3)), -100.0, {}),
        (np.zeros((100, 3)), np.nan, {}),
        (np.zeros((100, 3)), FS, {"window_s": 0.0}),
        (np.zeros((100, 3)), FS, {"window_s": np.inf}),
        (np.zeros((10, 3)), FS, {}),  # shorter than the 20-sample window
        ([np.zeros((100, 3)), np.zeros((90, 3))], FS, {}),  # different lengths
        ([], FS, {}),
    ],
)
def test_activity_curves_invalid(gyr, rate, kwargs):
    with pytest.raises(ValueError):
        activity_curves(gyr, rate, **kwargs)


def test_nan_in_second_sensor_raises():
    bad = np.zeros((100, 3))
    bad[5, 1] = np.nan
    with pytest.raises(ValueError, match=r"gyr\[1\]"):
        activity_mask([np.zeros((100, 3)), bad], FS)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"combine": "xor"},
        {"threshold": -0.1},
        {"threshold": np.nan},
        {"closing_s": -1.0},
        {"closing_s": np.nan},
    ],
)
def test_activity_mask_invalid_options(kwargs):
    with pytest.raises(ValueError):
        activity_mask(np.zeros((100, 3)), FS, **kwargs)


def test_activity_mask_accepts_list_of_rows():
    gyr, _ = burst_gyro([(1.0, False), (2.0, True), (1.0, False)])
    np.testing.assert_array_equal(activity_mask(gyr.tolist(), FS), activity_mask(gyr, FS))


# --------------------------------------------------------------------------- masks: known answers


@pytest.mark.parametrize("combine", seg.COMBINE_MODES)
def test_single_burst_is_found(combine):
    gyr, [(start, stop)] = burst_gyro([(3.0, False), (2.0, True), (3.0, False)])
    mask = activity_mask(gyr, FS, combine=combine)
    runs = active_runs(mask)
    assert runs.shape == (1, 2)
    span = trim_span(mask)
    assert span == slice(int(runs[0, 0]), int(runs[0, 1]))
    assert abs(span.start - start) <= WINDOW
    assert abs(span.stop - stop) <= WINDOW
    assert mask[start + WINDOW : stop - WINDOW].all()


def test_trim_span_of_real_burst_at_other_rate():
    fs = 250.0
    gyr, [(start, stop)] = burst_gyro([(1.5, False), (2.0, True), (0.7, False)], fs=fs)
    span = trim_span(activity_mask(gyr, fs))
    window = round(DEFAULT_WINDOW_S * fs)
    assert abs(span.start - start) <= window and abs(span.stop - stop) <= window


def test_bursts_with_short_gap_are_merged():
    gyr, bursts = burst_gyro([(2.0, False), (2.0, True), (0.5, False), (2.0, True), (2.0, False)])
    # without closing they are two runs ...
    assert active_runs(activity_mask(gyr, FS, closing_s=0.0)).shape[0] == 2
    # ... which a 1 s closing merges into one
    runs = active_runs(activity_mask(gyr, FS))
    assert runs.shape[0] == 1
    assert abs(runs[0, 0] - bursts[0][0]) <= WINDOW and abs(runs[0, 1] - bursts[1][1]) <= WINDOW


def test_bursts_with_long_gap_are_not_merged():
    gyr, bursts = burst_gyro([(2.0, False), (2.0, True), (2.0, False), (2.0, True), (2.0, False)])
    runs = active_runs(activity_mask(gyr, FS))
    assert runs.shape[0] == 2
    for (start, stop), (b_start, b_stop) in zip(runs, bursts):
        assert abs(start - b_start) <= WINDOW and abs(stop - b_stop) <= WINDOW
    # trimmed data still spans both bursts
    span = trim_span(activity_mask(gyr, FS))
    assert span == slice(int(runs[0, 0]), int(runs[1, 1]))


def test_dip_at_zero_crossing_is_filled():
    gyr, [(start, stop)] = burst_gyro([(2.0, False), (2.0, True), (2.0, False)])
    curves = activity_curves(gyr, FS)
    raw = curves.squared_modulus > DEFAULT_THRESHOLD
    inner = slice(start + WINDOW, stop - WINDOW)
    assert not raw[inner].all()  # |w|^2 ~ sin^2 dips below 0.1 around each zero crossing
    # a dip lasts 2 asin(sqrt(0.1)) / (2 pi f) ~ 0.1 s at 1 Hz: filled by the 1 s closing
    dip_runs = active_runs(~raw[inner])
    assert np.all(dip_runs[:, 1] - dip_runs[:, 0] <= 0.12 * FS)
    mask = activity_mask(gyr, FS, combine="modulus")
    assert mask[inner].all()
    assert active_runs(mask).shape[0] == 1


@pytest.mark.parametrize("combine", seg.COMBINE_MODES)
def test_threshold_monotonicity(combine):
    rng = np.random.default_rng(3)
    gyr, _ = burst_gyro([(1.0, False), (2.0, True), (0.3, False), (1.5, True), (1.0, False)])
    gyr = gyr * rng.uniform(0.2, 1.0, size=(gyr.shape[0], 1)) + rng.normal(scale=0.05, size=gyr.shape)
    previous = None
    for threshold in np.linspace(0.0, 1.0, 21):
        mask = activity_mask(gyr, FS, threshold=threshold, combine=combine)
        if previous is not None:
            assert np.all(mask <= previous)  # higher threshold: subset
        previous = mask
    assert not previous.any()  # nothing is above the maximum of a normalised curve


def test_combine_modes_relations():
    rng = np.random.default_rng(4)
    gyr, _ = burst_gyro([(1.0, False), (2.0, True), (1.0, False)])
    gyr = gyr + rng.normal(scale=0.2, size=gyr.shape)
    kw = {"closing_s": 0.0}
    m_or = activity_mask(gyr, FS, **kw)
    m_and = activity_mask(gyr, FS, combine="and", **kw)
    m_mod = activity_mask(gyr, FS, combine="modulus", **kw)
    m_std = activity_mask(gyr, FS, combine="movstd", **kw)
    np.testing.assert_array_equal(m_or, m_mod | m_std)
    np.testing.assert_array_equal(m_and, m_mod & m_std)
    curves = activity_curves(gyr, FS)
    np.testing.assert_array_equal(m_mod, curves.squared_modulus > 0.1)
    np.testing.assert_array_equal(m_std, curves.squared_moving_std > 0.1)


# --------------------------------------------------------------------------- close_mask / runs


def mask_from(text):
    return np.array([c == "1" for c in text])


@pytest.mark.parametrize(
    "text,length,expected",
    [
        ("0011000110000", 4, "0011111110000"),  # gap 3 < 4: filled
        ("0011000110000", 3, "0011000110000"),  # gap 3 not < 3
        ("1100011", 4, "1111111"),
        ("000", 10, "000"),
        ("1", 10, "1"),
        ("0001000", 10, "0001000"),  # borders never grow
        ("1010001", 2, "1110001"),
        ("1010001", 4, "1111111"),
        ("1010001", 0, "1010001"),
        ("1010001", 1, "1010001"),
        ("", 5, ""),
    ],
)
def test_close_mask_known(text, length, expected):
    np.testing.assert_array_equal(close_mask(mask_from(text), length), mask_from(expected))


@pytest.mark.parametrize("length", [1, 2, 3, 4, 5, 8, 13])
def test_close_mask_equals_true_closing_on_interior(length):
    rng = np.random.default_rng(length)
    for _ in range(20):
        core = rng.random(60) < rng.uniform(0.2, 0.8)
        pad = 3 * length + 5  # far from the borders: no border artefacts in scipy's closing
        padded = np.concatenate([np.zeros(pad, bool), core, np.zeros(pad, bool)])
        expected = ndimage.binary_closing(padded, structure=np.ones(length, bool))
        np.testing.assert_array_equal(close_mask(padded, length), expected)


def test_scipy_closing_has_border_artefacts_that_close_mask_avoids():
    mask = mask_from("1100000000011")
    assert not ndimage.binary_closing(mask, structure=np.ones(5, bool))[:2].all()  # shrinks
    np.testing.assert_array_equal(close_mask(mask, 5), mask)


def test_close_mask_accepts_int_and_does_not_mutate():
    mask = np.array([1, 0, 1, 0, 0, 0, 1])
    copy = mask.copy()
    out = close_mask(mask, 2)
    assert out.dtype == bool
    np.testing.assert_array_equal(out, [1, 1, 1, 0, 0, 0, 1])
    np.testing.assert_array_equal(mask, copy)


@pytest.mark.parametrize(
    "mask,length",
    [
        (np.zeros((3, 3), bool), 2),
        (np.array([0, 2, 1]), 2),
        (np.array([0.5, 1.0]), 2),
        (np.zeros(5, bool), -1),
        (np.zeros(5, bool), 2.5),
    ],
)
def test_close_mask_invalid(mask, length):
    with pytest.raises(ValueError):
        close_mask(mask, length)


masks = arrays(bool, st.integers(0, 200))


@settings(max_examples=300, deadline=None)
@given(mask=masks, length=st.integers(0, 40))
def test_close_mask_properties(mask, length):
    closed = close_mask(mask, length)
    assert closed.shape == mask.shape and closed.dtype == bool
    assert np.all(closed >= mask)  # extensive
    np.testing.assert_array_equal(close_mask(closed, length), closed)  # idempotent
    np.testing.assert_array_equal(closed, brute_close(mask, length))
    if mask.any():
        assert trim_span(closed) == trim_span(mask)  # nothing added before first / after last
    else:
        assert not closed.any()


@settings(max_examples=200, deadline=None)
@given(mask=masks, length=st.integers(0, 40), data=st.data())
def test_close_mask_is_increasing(mask, length, data):
    extra = data.draw(arrays(bool, mask.shape))
    bigger = mask | extra
    assert np.all(close_mask(mask, length) <= close_mask(bigger, length))


@settings(max_examples=200, deadline=None)
@given(mask=masks)
def test_active_runs_roundtrip(mask):
    runs = active_runs(mask)
    assert runs.ndim == 2 and runs.shape[1] == 2
    rebuilt = np.zeros(mask.shape, bool)
    for start, stop in runs:
        assert stop > start
        rebuilt[start:stop] = True
    np.testing.assert_array_equal(rebuilt, mask)
    if runs.shape[0] > 1:
        assert np.all(runs[1:, 0] > runs[:-1, 1])  # separated by at least one False


def test_active_runs_and_trim_span_known():
    mask = mask_from("0011100101")
    np.testing.assert_array_equal(active_runs(mask), [[2, 5], [7, 8], [9, 10]])
    assert trim_span(mask) == slice(2, 10)
    assert active_runs(np.zeros(4, bool)).shape == (0, 2)
    assert trim_span(mask_from("1")) == slice(0, 1)
    with pytest.raises(ValueError):
        trim_span(np.zeros(4, bool))
    with pytest.raises(ValueError):
        trim_span(np.zeros((2, 2), bool))


# --------------------------------------------------------------------------- drivers


@pytest.mark.parametrize("test", ["T1", "T2", "T3"])
@pytest.mark.parametrize("side", ["left", "right", "none"])
def test_drivers_chest_tests(test, side):
    assert segmentation_drivers(test, side) == (("chest", "none"),)


@pytest.mark.parametrize("test", ["T4", "T5"])
def test_drivers_single_leg_tests(test):
    assert segmentation_drivers(test, "left") == (("shank", "left"),)
    assert segmentation_drivers(test, "right") == (("shank", "right"),)
    assert segmentation_drivers(test, "none") == (("shank", "left"), ("shank", "right"))


@pytest.mark.parametrize("side", ["left", "right", "none"])
def test_drivers_t6_both_shanks(side):
    assert segmentation_drivers("T6", side) == (("shank", "left"), ("shank", "right"))


@pytest.mark.parametrize("test", ["T0", "T7", "walk"])
def test_drivers_unknown_test_raises_naming_it(test):
    with pytest.raises(ValueError, match=test):
        segmentation_drivers(test, "left")


def test_drivers_unknown_side_raises():
    with pytest.raises(ValueError, match="middle"):
        segmentation_drivers("T4", "middle")


def test_drivers_custom_rules_and_paper_rules_read_only():
    rules = {"T0": {"none": [("pelvis", "none")]}, "T9": {"left": []}}
    assert segmentation_drivers("T0", "none", rules=rules) == (("pelvis", "none"),)
    with pytest.raises(ValueError, match="T1"):
        segmentation_drivers("T1", "none", rules=rules)
    with pytest.raises(ValueError):
        segmentation_drivers("T9", "left", rules=rules)
    assert set(PAPER_SEGMENTATION_DRIVERS) == {"T1", "T2", "T3", "T4", "T5", "T6"}
    with pytest.raises(TypeError):
        PAPER_SEGMENTATION_DRIVERS["T0"] = {}  # type: ignore[index]
    with pytest.raises(TypeError):
        PAPER_SEGMENTATION_DRIVERS["T1"]["left"] = ()  # type: ignore[index]
    custom = {test: dict(by_side) for test, by_side in PAPER_SEGMENTATION_DRIVERS.items()}
    custom["T0"] = {"none": (("chest", "none"),)}
    assert segmentation_drivers("T0", "none", rules=custom) == (("chest", "none"),)


def test_drivers_feed_activity_mask():
    """End to end: T6 averages both shanks; a still left shank halves the curves."""
    right, _ = burst_gyro([(1.0, False), (2.0, True), (1.0, False)])
    recordings = {("shank", "right"): right, ("shank", "left"): np.zeros_like(right)}
    drivers = segmentation_drivers("T6", "none")
    mask = activity_mask([recordings[d] for d in drivers], FS)
    np.testing.assert_array_equal(mask, activity_mask(right, FS, threshold=0.2))
