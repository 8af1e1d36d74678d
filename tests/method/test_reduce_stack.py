"""reduce_repetitions: a stack of sensors with one mask reduced at once, each sensor as alone."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from analysis.method.calibration import CalibrationError, reduce_repetition, reduce_repetitions

RATE_HZ = 100.0
FIELDS = ("acc_second_moment", "n_samples", "directions", "gyr_second_moment", "n_repetitions", "acc_sum",
          "gyr_third_moment")


def _stack(seed: int, n_sensors: int = 5, n_samples: int = 777):
    rng = np.random.default_rng(seed)
    t = np.arange(n_samples) / RATE_HZ
    swing = np.stack([0.3 * np.sin(2 * np.pi * 0.8 * t), 2.0 * np.cos(2 * np.pi * 0.8 * t), 0.1 * t], axis=1)
    mountings = Rotation.random(n_sensors, random_state=seed).as_matrix()
    gyr = np.einsum("sij,nj->sni", mountings, swing) + rng.normal(scale=0.05, size=(n_sensors, n_samples, 3))
    acc = np.einsum("sij,j->si", mountings, [0.0, 0.0, -9.81])[:, None, :] + rng.normal(size=(n_sensors, n_samples, 3))
    return acc, gyr


def _same(a, b):
    for name in FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        if x is None or y is None:
            assert x is None and y is None, name
        else:
            np.testing.assert_array_equal(x, y, err_msg=name)
    assert len(a.rotation_paths) == len(b.rotation_paths)
    for x, y in zip(a.rotation_paths, b.rotation_paths):
        np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("compact", ["directions", "hull", "none"])
@pytest.mark.parametrize("with_rate", [True, False])
def test_each_sensor_of_a_stack_is_reduced_as_alone(compact, with_rate):
    acc, gyr = _stack(1)
    rate = RATE_HZ if with_rate else None
    together = reduce_repetitions(acc, gyr, sampling_rate_hz=rate, compact=compact)
    assert len(together) == acc.shape[0]
    for sensor_acc, sensor_gyr, moments in zip(acc, gyr, together):
        _same(moments, reduce_repetition(sensor_acc, sensor_gyr, sampling_rate_hz=rate, compact=compact))


def test_without_gyroscope_and_with_few_samples():
    acc, _ = _stack(2, n_sensors=3, n_samples=3)
    for sensor_acc, moments in zip(acc, reduce_repetitions(acc)):
        _same(moments, reduce_repetition(sensor_acc))
        assert moments.gyr_second_moment is None and moments.rotation_paths == ()
        np.testing.assert_allclose(moments.acc_second_moment, sensor_acc.T @ sensor_acc, rtol=1e-15)


def test_a_bad_sensor_is_named_by_its_position():
    acc, gyr = _stack(3, n_sensors=4)
    acc = acc.copy()
    acc[2, 10, 1] = np.nan
    with pytest.raises(CalibrationError, match=r"motion_acc\[2\]: 1 samples with NaN"):
        reduce_repetitions(acc, gyr, sampling_rate_hz=RATE_HZ)
    with pytest.raises(CalibrationError, match="expected an"):
        reduce_repetitions(acc[0], gyr, sampling_rate_hz=RATE_HZ)
    with pytest.raises(CalibrationError, match="2 sensors, motion_acc has 3"):
        reduce_repetitions(acc[[0, 1, 3]], gyr[:2], sampling_rate_hz=RATE_HZ)
    with pytest.raises(CalibrationError, match=r"fewer than the 5000 needed"):
        reduce_repetitions(acc[:2], gyr[:2], min_samples=5000)
    with pytest.raises(CalibrationError, match="positive"):
        reduce_repetitions(acc[:1, :5], gyr[:1, :5], sampling_rate_hz=0.0)


# --- the verticals of a quiet-stance recording, stacked -----------------------------------


@pytest.mark.parametrize("estimator", ["median", "mean", "geometric_median"])
@pytest.mark.parametrize("n_samples", [100, 101])  # an even count: the median is the mean of two middle values
def test_stacked_verticals_are_each_sensors_own_to_the_bit(estimator, n_samples):
    from analysis.method.calibration import estimate_vertical, estimate_verticals

    rng = np.random.default_rng(n_samples)
    down = Rotation.random(6, random_state=3).apply([0.0, 0.0, 1.0])  # i_z0 in each sensor's frame
    stance = -9.81 * down[:, None, :] + 0.2 * rng.normal(size=(6, n_samples, 3))  # reads +g up
    stacked = estimate_verticals(stance, estimator=estimator)
    for sensor, vertical in zip(stance, stacked):
        np.testing.assert_array_equal(vertical, estimate_vertical(sensor, estimator=estimator))
    np.testing.assert_allclose(stacked, down, atol=0.02)  # pointing down: opposite the specific force


def test_a_stacked_vertical_refusal_names_the_sensor():
    from analysis.method.calibration import estimate_verticals

    stance = np.tile([0.0, 0.0, -9.81], (3, 200, 1))
    stance[1] /= 9.81  # in g, not m/s^2
    with pytest.raises(CalibrationError, match=r"static_acc\[1\]: the median specific force has norm 1 m/s\^2"):
        estimate_verticals(stance)
    stance[1] = np.nan
    with pytest.raises(CalibrationError, match=r"static_acc\[1\]"):
        estimate_verticals(stance)
    with pytest.raises(CalibrationError, match=r"expected an \(S, M, 3\) array"):
        estimate_verticals(stance[0])
