"""Tests of :mod:`analysis.real.checks` on constructed data with known answers."""

import numpy as np
import pandas as pd
import pytest
from scipy.spatial.transform import Rotation

from analysis.method.calibration import CalibrationError, reduce_repetition
from analysis.real.checks import (
    equivariance,
    heading_deg,
    heading_spread,
    split_half,
    vertical_agreement,
)
from analysis.simulate.rigid import at_rest, hinge_swing, imu_signals


def _recording(seed=0, noise=0.2):
    rng = np.random.default_rng(seed)
    mounting = Rotation.random(random_state=seed).as_matrix()
    static, _ = imu_signals(at_rest(3.0, 100.0), lever_arm_m=(0, 0, 0.2), mounting=mounting)
    swing = hinge_swing([0, 1, 0], amplitude_deg=20, frequency_hz=0.5, duration_s=8, sampling_rate_hz=100.0)
    acc, gyr = imu_signals(swing, lever_arm_m=(0, 0, 0.2), mounting=mounting)
    return (static + rng.normal(0, noise, static.shape), acc + rng.normal(0, noise, acc.shape), gyr, mounting)


def test_equivariance_is_exact_for_mean_and_geometric_median_not_for_the_median():
    static, acc, gyr, mounting = _recording()
    table = equivariance(static, reduce_repetition(acc, gyr), right_axis=mounting[1], n_rotations=10,
                         rng=np.random.default_rng(1))
    worst = table.groupby("estimator")["angle_deg"].max()
    assert worst["mean"] < 1e-8 and worst["geometric_median"] < 1e-6
    assert worst["median"] > 1e-4  # the coordinate-wise median depends on the axes


def test_split_half_of_identical_bouts_is_zero_and_needs_two_bouts():
    static, acc, gyr, mounting = _recording(noise=0.0)
    parts = [reduce_repetition(a, g) for a, g in zip(np.array_split(acc, 4), np.array_split(gyr, 4))]
    from analysis.method.calibration import estimate_vertical

    result = split_half(estimate_vertical(static), parts, right_axis=mounting[1])
    assert result["angle_deg"] < 1e-6 and result["bouts_first"] == 2
    with pytest.raises(CalibrationError):
        split_half(estimate_vertical(static), parts[:1], right_axis=mounting[1])


def test_vertical_agreement_and_headings():
    table = vertical_agreement({"a": np.array([0, 0, 1.0])}, {"a": np.array([0, np.sin(0.1), np.cos(0.1)])})
    assert table.angle_deg.iloc[0] == pytest.approx(np.degrees(0.1))
    assert heading_deg(np.array([0.0, 1.0, 0.3])) == pytest.approx(90.0)
    turn = Rotation.from_euler("z", [[10], [-20]], degrees=True).as_matrix()
    spread = heading_spread({"a": np.array([1.0, 0, 0]), "b": np.array([1.0, 0, 0])}, {"a": turn[0], "b": turn[1]})
    assert isinstance(spread, pd.DataFrame)
    assert spread.deviation_deg.tolist() == pytest.approx([15.0, -15.0])
