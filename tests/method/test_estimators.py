"""The estimators of issue 11 (plane_source, repetition_weighting): known mountings recovered, equivariance.

Every estimator is run on the same simulated sensors with a known mounting (rigid segments,
:mod:`analysis.simulate.rigid`): exact recovery without noise, within 0.2 deg with realistic
device noise, and ``R' = R Q^T`` when the sensor frame is rotated by ``Q``.
"""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from analysis.errors import InputError
from analysis.method.calibration import (
    PLANE_SOURCES,
    REPETITION_WEIGHTINGS,
    ROBUST_CUTOFF,
    CalibrationError,
    CalibrationOptions,
    calibrate,
    calibrate_from_moments,
    reduce_repetition,
)
from analysis.method.rotations import angle_between
from analysis.simulate.rigid import at_rest, hinge_swing, imu_signals

RATE_HZ = 100.0
#: The sagittal swing axis: the body's right (y, x forward, z down).
RIGHT = np.array([0.0, 1.0, 0.0])
ESTIMATORS = [(source, weighting) for source in PLANE_SOURCES for weighting in REPETITION_WEIGHTINGS]


def _swings(mounting, *, repetitions=5, noise=None, seed=0, roll_deg=0.0):
    """Quiet stance and ``repetitions`` sagittal swings of one sensor (some with a roll about x if asked)."""
    rng = np.random.default_rng(seed)
    lever = np.array([0.05, 0.08, 0.3])
    static_acc, _ = imu_signals(at_rest(2.0, RATE_HZ), lever_arm_m=lever, mounting=mounting)
    accs, gyrs = [], []
    for repetition in range(repetitions):
        axis = RIGHT if repetition >= repetitions - 1 or not roll_deg else \
            Rotation.from_euler("x", roll_deg, degrees=True).apply(RIGHT)
        motion = hinge_swing(axis, amplitude_deg=30.0 + 3 * repetition, frequency_hz=0.7 + 0.05 * repetition,
                             duration_s=3.0, sampling_rate_hz=RATE_HZ, offset_deg=-5.0)
        acc, gyr = imu_signals(motion, lever_arm_m=lever, mounting=mounting)
        if noise is not None:
            acc = acc + rng.normal(scale=noise[0], size=acc.shape)
            gyr = gyr + rng.normal(scale=noise[1], size=gyr.shape)
        accs.append(acc)
        gyrs.append(gyr)
    if noise is not None:
        static_acc = static_acc + rng.normal(scale=noise[0], size=static_acc.shape)
    return static_acc, accs, gyrs


def _calibrate(mounting, static_acc, accs, gyrs, source, weighting, right=None):
    right = mounting.T @ RIGHT if right is None else right
    return calibrate(static_acc, accs, motion_gyr=gyrs, sampling_rate_hz=RATE_HZ, right_axis=right,
                     plane_source=source, repetition_weighting=weighting)


@pytest.mark.parametrize(("source", "weighting"), ESTIMATORS)
@pytest.mark.parametrize("seed", range(3))
def test_a_rigid_mounting_is_recovered_exactly(source, weighting, seed):
    mounting = Rotation.random(random_state=100 + seed).as_matrix()
    static_acc, accs, gyrs = _swings(mounting)
    calibration = _calibrate(mounting, static_acc, accs, gyrs, source, weighting)
    assert calibration.plane_source == source
    assert float(angle_between(calibration.matrix, mounting)) < 1e-6


@pytest.mark.parametrize(("source", "weighting"), ESTIMATORS)
def test_with_device_noise_within_0_2_deg(source, weighting):
    errors = []
    for seed in range(4):
        mounting = Rotation.random(random_state=200 + seed).as_matrix()
        # a consumer IMU's white noise at 100 Hz: 0.05 m/s^2 and 0.01 rad/s per sample
        static_acc, accs, gyrs = _swings(mounting, noise=(0.05, 0.01), seed=seed)
        errors.append(float(angle_between(_calibrate(mounting, static_acc, accs, gyrs, source, weighting).matrix,
                                          mounting)))
    assert max(errors) < 0.2, errors


@pytest.mark.parametrize(("source", "weighting"), ESTIMATORS)
def test_equivariant_under_a_rotation_of_the_sensor_frame(source, weighting):
    mounting = Rotation.random(random_state=7).as_matrix()
    static_acc, accs, gyrs = _swings(mounting, noise=(0.2, 0.05), seed=3, roll_deg=8.0)
    q = Rotation.random(random_state=8).as_matrix()  # d' = q d: the same data in another sensor frame
    # the quiet stance by its mean (rotation-equivariant; the paper's coordinate-wise median is not)
    base = _calibrate_mean(mounting, static_acc, accs, gyrs, source, weighting)
    turned = _calibrate_mean(mounting, static_acc, accs, gyrs, source, weighting, q=q)
    np.testing.assert_allclose(turned.matrix, base.matrix @ q.T, atol=1e-10)
    assert abs(float(angle_between(base.matrix, mounting))) < 3.0  # a real calibration, not a degenerate one


def _calibrate_mean(mounting, static_acc, accs, gyrs, source, weighting, q=None):
    q = np.eye(3) if q is None else q
    return calibrate(static_acc @ q.T, [a @ q.T for a in accs], motion_gyr=[g @ q.T for g in gyrs],
                     sampling_rate_hz=RATE_HZ, right_axis=q @ (mounting.T @ RIGHT), plane_source=source,
                     repetition_weighting=weighting, static_estimator="mean")


def test_the_robust_weighting_discounts_repetitions_that_leave_the_plane():
    mounting = Rotation.random(random_state=11).as_matrix()
    static_acc, accs, gyrs = _swings(mounting, repetitions=6, noise=(0.05, 0.01), seed=4)
    # two of six repetitions swing about an axis rolled 25 deg (out-of-plane bursts)
    rolled = Rotation.from_euler("x", 25.0, degrees=True).apply(RIGHT)
    lever = np.array([0.05, 0.08, 0.3])
    for number in (1, 4):
        motion = hinge_swing(rolled, amplitude_deg=40.0, frequency_hz=0.8, duration_s=3.0, sampling_rate_hz=RATE_HZ)
        accs[number], gyrs[number] = imu_signals(motion, lever_arm_m=lever, mounting=mounting)
    equal = _calibrate(mounting, static_acc, accs, gyrs, "acc", "equal")
    robust = _calibrate(mounting, static_acc, accs, gyrs, "acc", "robust")
    error_equal = float(angle_between(equal.matrix, mounting))
    error_robust = float(angle_between(robust.matrix, mounting))
    assert error_equal > 3.0  # the bursts tilt the paper's plane
    assert error_robust < 0.25 * error_equal


def test_robust_weights_follow_the_rule():
    """A known answer for the weights: energies 0.1, 0.1, 0.1, 0.5 -> median 0.1, the fourth weighted 2 * 0.1 / 0.5."""
    from analysis.method.calibration import _robust_plane

    mounting = np.eye(3)
    _, accs, gyrs = _swings(mounting, repetitions=4)
    parts = [reduce_repetition(a, g, sampling_rate_hz=RATE_HZ) for a, g in zip(accs, gyrs)]
    # add an out-of-plane energy along y (the normal) of 0.1, 0.1, 0.1, 0.5 (m/s^2)^2 per sample (the swings'
    # own is 0; their smaller in-plane eigenvalue is 0.9, so y stays the normal)
    extra = [0.1, 0.1, 0.1, 0.5]
    parts = [type(p)(**{**p.__dict__, "acc_second_moment": p.acc_second_moment + e * p.n_samples * np.diag([0, 1, 0])})
             for p, e in zip(parts, extra)]
    from analysis.method.calibration import combine

    plane, weights = _robust_plane(parts, combine(parts), "acc")
    np.testing.assert_allclose(weights, [1.0, 1.0, 1.0, ROBUST_CUTOFF * 0.1 / 0.5], rtol=1e-9)
    assert abs(abs(plane.normal[1]) - 1.0) < 1e-12


def test_combined_follows_the_better_plane():
    """Out-of-plane linear accelerations spoil the accelerometer's plane, not the rotation axis."""
    mounting = Rotation.random(random_state=12).as_matrix()
    static_acc, accs, gyrs = _swings(mounting, repetitions=5, seed=5)
    # a lateral acceleration with the forward one (body frame: a_y += 0.1 a_x; the segment sways as it swings),
    # which tilts the accelerations' plane about z, and lateral jolts (0.5 m/s^2) that thicken it (planarity
    # ratio about 0.3); the gyroscope's hinge stays clean (ratio 0), so the combination follows it.  In the
    # sensor frame: rows d_body @ mounting.
    rng = np.random.default_rng(6)
    spoiled = []
    for a in accs:
        body = a @ mounting.T
        lateral = 0.1 * body[:, :1] + rng.normal(scale=0.5, size=(len(a), 1))
        spoiled.append((body + lateral * RIGHT[None, :]) @ mounting)
    errors = {source: float(angle_between(_calibrate(mounting, static_acc, spoiled, gyrs, source, "equal").matrix,
                                          mounting)) for source in ("acc", "gyr", "combined")}
    assert errors["gyr"] < 1e-6  # the gyroscope sees a pure hinge
    assert errors["combined"] < 0.5 * errors["acc"]


def test_centred_pca_is_the_plane_of_the_centred_accelerations():
    mounting = Rotation.random(random_state=13).as_matrix()
    _, accs, gyrs = _swings(mounting, noise=(0.3, 0.05), seed=7, roll_deg=6.0)
    samples = np.concatenate(accs)
    centred = samples - samples.mean(axis=0)
    expected = np.linalg.eigh(centred.T @ centred)[1][:, 0]
    moments = [reduce_repetition(a, g, sampling_rate_hz=RATE_HZ) for a, g in zip(accs, gyrs)]
    vertical = mounting.T @ np.array([0.0, 0.0, 1.0])
    calibration = calibrate_from_moments(vertical, moments, right_axis=mounting.T @ RIGHT, plane_source="acc_centred")
    assert abs(abs(float(calibration.normal @ expected)) - 1.0) < 1e-10


def test_unknown_options_and_missing_gyroscope_are_refused():
    with pytest.raises(InputError, match="repetition_weighting"):
        CalibrationOptions(repetition_weighting="huber")
    with pytest.raises(InputError, match="plane_source"):
        CalibrationOptions(plane_source="magnetometer")
    mounting = np.eye(3)
    static_acc, accs, _ = _swings(mounting, repetitions=3)
    with pytest.raises(CalibrationError, match="needs gyroscope data"):
        calibrate(static_acc, accs, right_axis=RIGHT, plane_source="gyr")
    # combined without a gyroscope: the accelerometer's plane alone
    alone = calibrate(static_acc, accs, right_axis=RIGHT, plane_source="combined")
    assert float(angle_between(alone.matrix, mounting)) < 1e-6


def test_the_accuracy_requirements_are_stricter_than_the_papers():
    from analysis.method.calibration import ACCURACY_PITCH_FRACTION, ACCURACY_SAGITTAL_FRACTION, REQUIREMENT_SETS

    mounting = Rotation.random(random_state=21).as_matrix()
    static_acc, accs, gyrs = _swings(mounting, noise=(0.2, 0.05), seed=9, roll_deg=20.0)  # pitch share 0.91
    paper = _calibrate(mounting, static_acc, accs, gyrs, "acc", "equal")
    accurate = calibrate(static_acc, accs, motion_gyr=gyrs, sampling_rate_hz=RATE_HZ, right_axis=mounting.T @ RIGHT,
                         requirements="accuracy")
    np.testing.assert_array_equal(paper.matrix, accurate.matrix)  # the same calibration, judged otherwise
    assert (paper.requirements, accurate.requirements) == ("paper", "accuracy")
    assert REQUIREMENT_SETS["accuracy"] == (ACCURACY_SAGITTAL_FRACTION, ACCURACY_PITCH_FRACTION, 30.0)
    share = paper.pitch_fraction
    assert 0.8 <= share < ACCURACY_PITCH_FRACTION, share  # rolled swings: between the two thresholds
    assert paper.meets_pitch and not accurate.meets_pitch
    with pytest.raises(CalibrationError, match=r"fails the 'accuracy' requirements \(96 % sagittal, 94 % pitch\)"):
        calibrate(static_acc, accs, motion_gyr=gyrs, sampling_rate_hz=RATE_HZ, right_axis=mounting.T @ RIGHT,
                  requirements="accuracy", require_requirements=True)
    with pytest.raises(InputError, match="requirements must be one of"):
        CalibrationOptions(requirements="strict")
