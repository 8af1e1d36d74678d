"""Stacked driver sensors: every sensor's curves, and a group's mean, bit for bit the per-sensor sums."""

import numpy as np
import pytest

from analysis.method.segmentation import (
    COMBINE_MODES,
    ActivityCurves,
    activity_curves,
    activity_mask,
    curves_mask,
    moving_std,
    sensor_activity_curves,
)

FS = 100.0
WINDOW = 20  # 0.2 s at 100 Hz


def _sensor(rng, n, kind):
    if kind == "still":
        return np.zeros((n, 3))
    if kind == "constant":  # a modulus, no moving std
        return np.tile(rng.normal(size=3), (n, 1))
    t = np.arange(n) / FS
    burst = (t > t[-1] * rng.uniform(0.1, 0.4)) & (t < t[-1] * rng.uniform(0.6, 0.9))
    return (rng.normal(size=(n, 3)) * 0.05 + burst[:, None] * np.sin(2 * np.pi * rng.uniform(0.3, 2) * t)[:, None]
            * rng.normal(size=3)) * 10 ** rng.uniform(-2, 2)


def _stacks():
    rng = np.random.default_rng(13)
    for n_sensors in range(1, 9):
        n = int(rng.integers(WINDOW, 1500))
        kinds = ["moving"] * n_sensors
        if n_sensors >= 3:
            kinds[1], kinds[2] = "still", "constant"
        yield [_sensor(rng, n, kind) for kind in kinds]


def _one_by_one(gyros):
    """The curves summed sensor by sensor, in the given order, then divided by their number."""
    modulus, movstd = np.zeros(gyros[0].shape[0]), np.zeros(gyros[0].shape[0])
    for gyr in gyros:
        std = moving_std(gyr, WINDOW)
        for total, curve in ((modulus, np.einsum("ij,ij->i", gyr, gyr)), (movstd, np.einsum("ij,ij->i", std, std))):
            if curve.max() > 0:
                total += curve / curve.max()
    return modulus / len(gyros), movstd / len(gyros)


@pytest.mark.parametrize("gyros", list(_stacks()), ids=lambda g: f"{len(g)}sensors")
def test_each_row_is_the_sensor_alone_and_the_mean_is_the_sum_in_order(gyros):
    per_sensor = sensor_activity_curves(gyros, FS)
    assert per_sensor.squared_modulus.shape == (len(gyros), gyros[0].shape[0])
    for row, gyr in enumerate(gyros):
        alone = activity_curves(gyr, FS)
        assert np.array_equal(per_sensor.squared_modulus[row], alone.squared_modulus)
        assert np.array_equal(per_sensor.squared_moving_std[row], alone.squared_moving_std)
    for order in (list(range(len(gyros))), list(range(len(gyros)))[::-1], list(range(0, len(gyros), 2))):
        modulus, movstd = _one_by_one([gyros[i] for i in order])
        mean = per_sensor.averaged(order)
        assert np.array_equal(mean.squared_modulus, modulus) and np.array_equal(mean.squared_moving_std, movstd)
    together = activity_curves(np.stack(gyros), FS)
    modulus, movstd = _one_by_one(gyros)
    assert np.array_equal(together.squared_modulus, modulus)
    assert np.array_equal(together.squared_moving_std, movstd)


def test_a_still_sensor_has_zero_curves_and_the_arrays_are_read_only():
    rng = np.random.default_rng(1)
    curves = sensor_activity_curves([np.zeros((300, 3)), _sensor(rng, 300, "moving")], FS)
    assert not curves.squared_modulus[0].any() and not curves.squared_moving_std[0].any()
    assert curves.squared_modulus[1].max() == 1.0 and curves.squared_moving_std[1].max() == 1.0
    for array in (curves.squared_modulus, curves.averaged().squared_moving_std):
        with pytest.raises(ValueError, match="read-only"):
            array[0] = 1.0


@pytest.mark.parametrize("combine", COMBINE_MODES)
def test_curves_mask_is_activity_mask_after_its_curves(combine):
    gyros = next(g for g in _stacks() if len(g) == 4)
    for closing_s in (0.0, 0.3, 1.0):
        expected = activity_mask(gyros, FS, threshold=0.12, closing_s=closing_s, combine=combine)
        mask = curves_mask(activity_curves(gyros, FS), FS, threshold=0.12, closing_s=closing_s, combine=combine)
        assert mask.dtype == bool and np.array_equal(mask, expected)


def test_averaged_needs_per_sensor_curves_and_a_sensor():
    curves = sensor_activity_curves(np.zeros((50, 3)), FS)
    with pytest.raises(ValueError, match="at least one sensor"):
        curves.averaged([])
    with pytest.raises(ValueError, match=r"shape \(S, N\)"):
        curves.averaged().averaged()
    assert isinstance(curves.averaged([0, 0]), ActivityCurves)


def test_curves_mask_checks_its_parameters():
    curves = activity_curves(np.zeros((50, 3)), FS)
    with pytest.raises(ValueError, match="combine must be one of"):
        curves_mask(curves, FS, combine="xor")
    with pytest.raises(ValueError, match="threshold must be"):
        curves_mask(curves, FS, threshold=-1.0)
    assert not curves_mask(curves, FS).any()


def test_a_bad_driver_in_a_list_is_named_as_before():
    rng = np.random.default_rng(5)
    good = [_sensor(rng, 300, "moving") for _ in range(3)]
    bad = [good[0], good[1].copy(), good[2]]
    bad[1][10, 2] = np.nan
    with pytest.raises(ValueError, match=r"gyr\[1\]"):
        sensor_activity_curves(bad, FS)
    with pytest.raises(ValueError, match="same number of samples"):
        sensor_activity_curves([good[0], good[1][:200]], FS)
    ints = [np.round(g).astype(int) for g in good]  # not float64: converted as before
    np.testing.assert_array_equal(sensor_activity_curves(ints, FS).squared_modulus,
                                  sensor_activity_curves([g.astype(float) for g in ints], FS).squared_modulus)
