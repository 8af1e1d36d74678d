"""Tests of analysis.method.hinge: two rigid segments joined by an exact hinge with random
mountings (known axes), degenerate motions that do not identify the axis, a ball joint, noise,
the calibration's signs and bad input."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy.spatial.transform import Rotation

from analysis.errors import InputError
from analysis.method.auto import METHOD_KNEE_HINGE, UNIT_COLUMNS, AutoCalibration
from analysis.method.calibration import reduce_repetition
from analysis.method.hinge import (
    MAX_RESIDUAL_RATIO,
    MIN_EXCITATION,
    calibrate_pair,
    hinge_calibration,
    joint_axis,
    pair_units,
)
from analysis.method.rotations import angle_between, vector_angle_deg

FS = 100.0
STRIDE_S = 1.1
Y = np.array([0.0, 1.0, 0.0])  # the knee axis in both segment frames (body y, right)


def _gait(n_strides=6, *, knee=True, off_axis=True, ball=0.0):
    """Segment-frame angular velocities (rad/s) of a thigh and a shank joined by a hinge about y.

    The thigh swings about y (forward swing faster than the return: positive skewness) and
    rolls and yaws a little; the shank adds the knee rate about y (exact hinge; it swings
    forward faster still, as in gait), plus an off-axis rotation of amplitude ``ball`` (a
    ball joint).
    """
    n = int(n_strides * STRIDE_S * FS)
    t = np.arange(n) / FS
    w = 2 * np.pi / STRIDE_S
    roll_yaw = 1.0 if off_axis else 0.0
    thigh = np.stack([roll_yaw * (0.3 * np.sin(w * t + 0.4) + 0.1 * np.sin(2 * w * t)),
                      2.0 * np.cos(w * t) + 0.6 * np.cos(2 * w * t),
                      roll_yaw * 0.4 * np.sin(w * t + 1.3)], axis=1)
    angle = 0.4 * (np.sin(w * t) + 0.15 * np.sin(2 * w * t)) if knee else np.zeros(n)
    rate = 0.4 * w * (np.cos(w * t) + 0.3 * np.cos(2 * w * t)) if knee else np.zeros(n)
    shank = Rotation.from_rotvec(angle[:, None] * Y).inv().apply(thigh) + rate[:, None] * Y
    shank = shank + ball * np.stack([np.sin(1.7 * w * t), np.zeros(n), np.cos(2.3 * w * t)], axis=1)
    return thigh, shank


def _mounted(seed, **kwargs):
    """Gyroscopes of randomly mounted sensors, split in strides, and the true axes in both frames."""
    rng = np.random.default_rng(seed)
    thigh, shank = _gait(**kwargs)
    mount_a, mount_b = (Rotation.random(random_state=int(seed)) for seed in rng.integers(2**31, size=2))
    ga, gb = mount_a.apply(thigh), mount_b.apply(shank)
    split = np.array_split(np.arange(len(ga)), kwargs.get("n_strides", 6))
    return [ga[i] for i in split], [gb[i] for i in split], mount_a, mount_b


@pytest.mark.parametrize("seed", range(4))
def test_exact_hinge_recovers_both_axes_noise_free(seed):
    ga, gb, mount_a, mount_b = _mounted(seed)
    found = joint_axis(ga, gb)
    assert vector_angle_deg(found.axis_a, mount_a.apply(Y), sign_free=True) < 0.1
    assert vector_angle_deg(found.axis_b, mount_b.apply(Y), sign_free=True) < 0.1
    assert found.identifiable and found.hinge_like and found.excitation >= MIN_EXCITATION
    assert found.residual_ratio < 1e-6 and found.n_units == 6 and found.n_samples == sum(len(g) for g in ga)
    # the relative sign: both axes the same physical direction (positive correlation)
    assert np.sign(found.axis_a @ mount_a.apply(Y)) == np.sign(found.axis_b @ mount_b.apply(Y))
    assert found.bound_a_deg < 0.1 and found.bound_b_deg < 0.1


def test_turning_one_sensor_turns_only_its_axis():
    """Equivariance: a sensor turned in its frame gives its axis turned, the other unchanged."""
    ga, gb, mount_a, mount_b = _mounted(7)
    flip = Rotation.from_rotvec([np.pi, 0, 0])  # y -> -y in sensor b's frame
    found = joint_axis(ga, gb)
    flipped = joint_axis(ga, [flip.apply(g) for g in gb])
    assert vector_angle_deg(flipped.axis_b, flip.apply(found.axis_b), sign_free=True) < 1e-6
    assert vector_angle_deg(flipped.axis_a, found.axis_a, sign_free=True) < 1e-6


@pytest.mark.parametrize("kwargs, what", [
    ({"knee": False}, "rigidly joined"),
    ({"off_axis": False}, "about one axis"),
])
def test_motions_that_do_not_identify_the_axis_are_flagged(kwargs, what):
    ga, gb, _, _ = _mounted(3, **kwargs)
    found = joint_axis(ga, gb)
    assert not found.identifiable and found.excitation < MIN_EXCITATION, what
    assert "not identifiable" in found.reason


def test_a_ball_joint_is_not_a_hinge_and_is_refused():
    ga, gb, _, _ = _mounted(5, ball=2.0)
    found = joint_axis(ga, gb)
    assert not found.hinge_like and found.residual_ratio > MAX_RESIDUAL_RATIO
    thigh, shank = _result([0.0, 0.0, 1.0], "thigh"), _result([0.0, 0.0, 1.0], "shank")
    units = _pair(ga, gb)
    a, b = calibrate_pair([units], thigh, shank, names=("thigh", "shank"))
    assert a.status == b.status == "refused" and "not a hinge" in a.reason and a.method == METHOD_KNEE_HINGE


def test_noise_gives_a_bound_and_a_small_error():
    ga, gb, mount_a, mount_b = _mounted(11, n_strides=10)
    rng = np.random.default_rng(0)
    noisy_a = [g + 0.05 * rng.normal(size=g.shape) for g in ga]
    noisy_b = [g + 0.05 * rng.normal(size=g.shape) for g in gb]
    found = joint_axis(noisy_a, noisy_b)
    error_a = vector_angle_deg(found.axis_a, mount_a.apply(Y), sign_free=True)
    assert found.hinge_like and 0.0 < found.bound_a_deg and error_a < 1.0
    assert found.residual_rms_rad_s == pytest.approx(0.05 * np.sqrt(2), rel=0.3)


def _result(vertical, segment):
    """A single-sensor result refused by the plane fit, with its quiet-stance vertical."""
    return AutoCalibration("refused", "plane fit refused", None, None, np.asarray(vertical, float),
                           pd.DataFrame(columns=list(UNIT_COLUMNS)), segment=segment)


def _pair(ga, gb):
    acc_a = np.tile([0.0, 0.0, -9.81], (sum(len(g) for g in ga), 1))
    bounds = np.cumsum([0] + [len(g) for g in ga])
    return pair_units(acc_a, np.concatenate(ga), acc_a, np.concatenate(gb), FS, list(zip(bounds[:-1], bounds[1:])))


@pytest.mark.parametrize("upside_down", [False, True])
def test_calibration_from_the_hinge_recovers_the_mounting_with_either_sign(upside_down):
    """Sensors mounted with their right axis either way; the hint and forward_swing both fix the sign."""
    ga, gb, mount_a, mount_b = _mounted(21)
    if upside_down:  # sensor b turned 180 deg about its own x: its right axis is reversed
        turn = Rotation.from_rotvec([np.pi, 0, 0])
        mount_b = turn * mount_b
        gb = [turn.apply(g) for g in gb]
    # true calibrations: rows = body axes in the sensor frame (segment frame = body frame at rest)
    true_a, true_b = mount_a.as_matrix().T, mount_b.as_matrix().T
    thigh, shank = _result(true_a[2], "thigh"), _result(true_b[2], "shank")
    units = _pair(ga, gb)
    with_hints = calibrate_pair([units], thigh, shank, right_axis_a=true_a[1] + 0.3, right_axis_b=true_b[1] - 0.3)
    with_rules = calibrate_pair([units], thigh, shank)
    for (a, b) in (with_hints, with_rules):
        assert a.calibrated and b.calibrated and a.method == METHOD_KNEE_HINGE, (a.reason, b.reason)
        assert angle_between(a.matrix, true_a) < 0.1 and angle_between(b.matrix, true_b) < 0.1
        assert a.calibration.plane_source == "hinge" and a.sign_resolved and b.sign_resolved
        assert a.n_units == 6 and a.joint.n_units == 6
    assert with_hints[0].calibration.sign_rule == "right_axis"
    assert with_rules[0].calibration.sign_rule == with_rules[1].calibration.sign_rule == "forward_swing"


def test_a_foot_without_hint_stays_unresolved():
    ga, gb, mount_a, mount_b = _mounted(4)
    true_b = mount_b.as_matrix().T
    shank, foot = _result(mount_a.as_matrix().T[2], "shank"), _result(true_b[2], "foot")
    _, b = calibrate_pair([_pair(ga, gb)], shank, foot, joint="ankle")
    assert b.calibrated and not b.sign_resolved and b.sign_note.startswith("unresolved")
    assert min(angle_between(b.matrix, true_b), angle_between(np.diag([-1.0, -1.0, 1.0]) @ b.matrix, true_b)) < 0.1


def test_hinge_calibration_refuses_an_axis_near_the_vertical():
    from analysis.errors import CalibrationError

    with pytest.raises(CalibrationError, match="from the vertical"):
        hinge_calibration([0.0, 0.0, 1.0], [0.1, 0.0, 1.0])


def test_bad_input_names_the_argument():
    ga, gb, _, _ = _mounted(1)
    with pytest.raises(InputError, match="same units"):
        joint_axis(ga, gb[:-1])
    with pytest.raises(InputError, match="gyr_a"):
        joint_axis(np.full((10, 3), np.nan), np.ones((10, 3)))
    with pytest.raises(InputError, match="does not rotate"):
        joint_axis(np.zeros((10, 3)), np.ones((10, 3)))
    thigh, shank = _result([0.0, 0.0, 1.0], "thigh"), _result([0.0, 0.0, 1.0], "shank")
    with pytest.raises(InputError, match="joint"):
        calibrate_pair([], thigh, shank, joint="elbow")
    with pytest.raises(InputError, match="not within"):
        pair_units(np.ones((5, 3)), np.ones((5, 3)), np.ones((5, 3)), np.ones((5, 3)), FS, [(0, 9)])


def test_model_term_is_the_angle_between_the_hinge_axis_and_the_own_rotation_axis():
    down = np.array([0.0, 0.0, 1.0])
    hinge = np.array([0.0, 1.0, 0.0])
    own = Rotation.from_euler("z", 10.0, degrees=True).apply(hinge)  # the segment swings 10 deg off the knee axis
    t = np.linspace(0.0, 4.0 * np.pi, 400)
    gyr = np.outer(np.sin(t), own) + 0.01 * np.outer(np.cos(t), down)
    acc = 9.81 * np.column_stack([np.sin(0.3 * np.sin(t)), np.zeros_like(t), -np.cos(0.3 * np.sin(t))])
    moments = reduce_repetition(acc, gyr, sampling_rate_hz=100.0)
    resampled = Rotation.from_euler("z", np.linspace(-2.0, 2.0, 50)[:, None], degrees=True).apply(hinge)
    _, spread = hinge_calibration(down, hinge, moments=moments, resampled=resampled, n_units=10)
    assert spread.model_deg == pytest.approx(10.0, abs=0.05)
    assert spread.accuracy_total_deg == pytest.approx(np.hypot(spread.total_deg, spread.model_deg))
    _, alone = hinge_calibration(down, hinge, moments=reduce_repetition(acc), resampled=resampled, n_units=10)
    assert alone.model_deg is None and alone.accuracy_total_deg is None  # no gyroscope moments: unknown
