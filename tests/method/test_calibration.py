"""Calibration (paper eqs. 1-6) against cases with known answers."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from analysis.frames import STANDARD_GRAVITY_M_S2 as G
from analysis.method.calibration import (
    MAX_HINT_ANGLE_DEG,
    Calibration,
    CalibrationError,
    calibrate,
    calibrate_from_moments,
    combine,
    estimate_vertical,
    fit_plane,
    reduce_repetition,
)
from analysis.method.rotations import angle_between
from analysis.simulate.rigid import at_rest, hinge_swing, imu_signals

FS = 100.0
Y_RIGHT = np.array([0.0, 1.0, 0.0])


def mounting_from_seed(seed: int) -> np.ndarray:
    return Rotation.random(random_state=seed).as_matrix()


def swing_recording(mounting, *, amplitude_deg=15.0, lever_arm_m=(0.05, 0.03, 0.25), axis=Y_RIGHT,
                    noise_m_s2=0.0, seed=0, duration_s=10.0, frequency_hz=0.5):
    """Static then swing of a rigid segment about ``axis`` through a pivot, in the sensor frame."""
    rng = np.random.default_rng(seed)
    static_acc, _ = imu_signals(at_rest(5.0, FS), lever_arm_m=lever_arm_m, mounting=mounting)
    swing = hinge_swing(axis, amplitude_deg=amplitude_deg, frequency_hz=frequency_hz,
                        duration_s=duration_s, sampling_rate_hz=FS)
    acc, gyr = imu_signals(swing, lever_arm_m=lever_arm_m, mounting=mounting)
    static_acc = static_acc + rng.normal(0.0, noise_m_s2, static_acc.shape)
    acc = acc + rng.normal(0.0, noise_m_s2, acc.shape)
    return static_acc, acc, gyr


# --- the conventions -----------------------------------------------------------------


def test_sensor_aligned_with_body_gives_identity():
    static, acc, gyr = swing_recording(np.eye(3))
    cal = calibrate(static, acc, right_axis=[0, 1, 0], motion_gyr=gyr)
    np.testing.assert_allclose(cal.matrix, np.eye(3), atol=1e-9)


def test_specific_force_sign_of_the_vertical():
    # At rest a sensor reads +9.81 up; the body's down axis is the opposite of the reading.
    reading_up_along_sensor_x = np.tile([G, 0.0, 0.0], (50, 1))
    np.testing.assert_allclose(estimate_vertical(reading_up_along_sensor_x), [-1.0, 0.0, 0.0])


def test_matrix_maps_sensor_data_to_body_frame():
    mounting = mounting_from_seed(3)
    static, acc, _ = swing_recording(mounting)
    cal = calibrate(static, acc, right_axis=mounting[1])
    # at rest the body-frame specific force is +g up, i.e. (0, 0, -g) with z down
    np.testing.assert_allclose(cal.apply(static).mean(axis=0), [0.0, 0.0, -G], atol=1e-9)
    np.testing.assert_allclose(cal.apply(static[:1])[0], cal.matrix @ static[0])
    np.testing.assert_allclose(cal.matrix, mounting, atol=1e-9)


def test_rows_are_body_axes_in_sensor_frame_and_proper():
    cal = calibrate(*swing_recording(mounting_from_seed(5))[:2], right_axis=mounting_from_seed(5)[1])
    np.testing.assert_allclose(cal.matrix @ cal.matrix.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(cal.matrix) == pytest.approx(1.0)
    np.testing.assert_allclose(np.cross(cal.matrix[0], cal.matrix[1]), cal.matrix[2], atol=1e-12)
    np.testing.assert_allclose(cal.matrix[2], cal.vertical)


# --- the acceptance case of the issue ------------------------------------------------


@pytest.mark.parametrize("seed", range(5))
def test_noisy_rigid_swing_of_30_degrees_recovers_mounting_within_0p2_deg(seed):
    """A rigid segment swinging 30 deg (±15) about the medial-lateral axis, with a lever arm,
    gravity and accelerometer noise of 0.05 m/s^2 (white, per axis), recovers the mounting."""
    mounting = mounting_from_seed(100 + seed)
    static, acc, gyr = swing_recording(mounting, amplitude_deg=15.0, noise_m_s2=0.05, seed=seed)
    cal = calibrate(static, acc, right_axis=mounting[1], motion_gyr=gyr, sampling_rate_hz=FS)
    assert angle_between(cal.matrix, mounting) < 0.2
    assert cal.meets_sagittal and cal.meets_pitch  # 30 deg is the range requirement's boundary
    assert cal.range_of_motion_source == "gyroscope"
    assert cal.range_of_motion_deg == pytest.approx(30.0, abs=0.1)
    assert cal.pitch_fraction == pytest.approx(1.0)


def test_error_grows_with_noise_so_the_accuracy_test_can_fail():
    mounting = mounting_from_seed(7)
    static, acc, _ = swing_recording(mounting, amplitude_deg=15.0, noise_m_s2=3.0, seed=1, duration_s=2.0)
    cal = calibrate(static, acc, right_axis=mounting[1])
    assert angle_between(cal.matrix, mounting) > 0.2


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), amplitude=st.floats(10.0, 60.0),
       lever=st.tuples(st.floats(-0.3, 0.3), st.floats(-0.3, 0.3), st.floats(-0.5, 0.5)))
def test_noise_free_swing_recovers_any_mounting_exactly(seed, amplitude, lever):
    mounting = mounting_from_seed(seed)
    static, acc, _ = swing_recording(mounting, amplitude_deg=amplitude, lever_arm_m=lever, duration_s=4.0)
    hint = mounting[1] + 0.3 * np.random.default_rng(seed).normal(size=3) / np.sqrt(3)
    cal = calibrate(static, acc, right_axis=hint)
    assert angle_between(cal.matrix, mounting) < 1e-6


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_calibration_is_rotation_equivariant(seed):
    """Re-mounting the sensor by Q (d' = Q d) changes the calibration to matrix @ Q^T."""
    mounting = mounting_from_seed(seed)
    q = Rotation.random(random_state=seed + 1).as_matrix()
    static, acc, _ = swing_recording(mounting, noise_m_s2=0.1, seed=seed, duration_s=3.0)
    # the coordinate-wise median of eq. 2 is not rotation-equivariant; the mean is
    cal = calibrate(static, acc, right_axis=mounting[1], static_estimator="mean")
    cal_q = calibrate(static @ q.T, acc @ q.T, right_axis=q @ mounting[1], static_estimator="mean")
    np.testing.assert_allclose(cal_q.matrix, cal.matrix @ q.T, atol=1e-9)
    moments_q = reduce_repetition(acc).rotated(q)
    np.testing.assert_allclose(
        calibrate_from_moments(q @ cal.vertical, moments_q, right_axis=q @ mounting[1]).matrix,
        cal_q.matrix, atol=1e-9,
    )


def test_coordinatewise_median_is_only_approximately_equivariant():
    mounting = mounting_from_seed(41)
    q = Rotation.from_rotvec([0.4, -0.9, 0.3]).as_matrix()
    static, acc, _ = swing_recording(mounting, noise_m_s2=0.3, seed=4, duration_s=3.0)
    cal = calibrate(static, acc, right_axis=mounting[1])
    cal_q = calibrate(static @ q.T, acc @ q.T, right_axis=q @ mounting[1])
    off_deg = angle_between(cal_q.matrix, cal.matrix @ q.T)
    assert 1e-6 < off_deg < 0.1


# --- sign of the medial-lateral axis -------------------------------------------------


def test_right_axis_hint_fixes_the_sign():
    mounting = mounting_from_seed(11)
    static, acc, _ = swing_recording(mounting)
    right = calibrate(static, acc, right_axis=mounting[1])
    left = calibrate(static, acc, right_axis=-mounting[1])
    assert right.sign_resolved and left.sign_resolved
    np.testing.assert_allclose(left.matrix[0], -right.matrix[0], atol=1e-12)
    np.testing.assert_allclose(left.matrix[1], -right.matrix[1], atol=1e-12)
    np.testing.assert_allclose(left.matrix[2], right.matrix[2], atol=1e-12)
    assert np.linalg.det(left.matrix) == pytest.approx(1.0)
    assert angle_between(left.matrix, right.matrix) == pytest.approx(180.0)


def test_without_hint_the_sign_is_flagged_unresolved():
    mounting = mounting_from_seed(12)
    static, acc, _ = swing_recording(mounting)
    cal = calibrate(static, acc)
    assert not cal.sign_resolved
    assert angle_between(cal.matrix, mounting) == pytest.approx(0.0, abs=1e-6) or \
        angle_between(cal.matrix, mounting) == pytest.approx(180.0, abs=1e-6)


def test_hint_perpendicular_to_the_normal_is_refused():
    mounting = mounting_from_seed(13)
    static, acc, _ = swing_recording(mounting)
    tilt = np.radians(MAX_HINT_ANGLE_DEG + 5)
    hint = np.cos(tilt) * mounting[1] + np.sin(tilt) * mounting[0]
    with pytest.raises(CalibrationError, match="ambiguous"):
        calibrate(static, acc, right_axis=hint)


# --- PCA on {a, -a} is the eigen-decomposition of sum(a a^T) ---------------------------


def test_pca_with_origin_symmetric_samples_equals_second_moment_eigendecomposition():
    rng = np.random.default_rng(0)
    samples = rng.normal(size=(500, 3)) @ np.diag([3.0, 1.0, 0.2]) + [0.5, -1.0, 2.0]
    augmented = np.vstack([samples, -samples])
    centred = augmented - augmented.mean(axis=0)
    _, singular, vt = np.linalg.svd(centred, full_matrices=False)
    pca_variances = singular**2 / augmented.shape[0]
    values, vectors = fit_plane(samples.T @ samples / samples.shape[0])
    np.testing.assert_allclose(values, pca_variances, rtol=1e-10)
    for k in range(3):
        assert abs(np.dot(vectors[:, k], vt[k])) == pytest.approx(1.0, abs=1e-10)


def test_plane_through_origin_not_through_the_centroid():
    """Figure 2: without the symmetric copies the plane of an offset cloud is wrong."""
    rng = np.random.default_rng(1)
    true_normal = np.array([0.0, 1.0, 0.0])
    # accelerations on the plane y = 0 spanning an arc around "up", plus an offset cloud
    angle = rng.uniform(-0.5, 0.5, 400)
    samples = G * np.c_[np.sin(angle), np.zeros_like(angle), -np.cos(angle)]
    values, vectors = fit_plane(samples.T @ samples)
    assert abs(vectors[:, 2] @ true_normal) == pytest.approx(1.0)


def test_moments_are_additive_over_repetitions():
    mounting = mounting_from_seed(21)
    static, acc, gyr = swing_recording(mounting, noise_m_s2=0.2, seed=2)
    parts = np.array_split(np.arange(acc.shape[0]), 4)
    reps = [acc[p] for p in parts]
    gyrs = [gyr[p] for p in parts]
    by_list = calibrate(static, reps, right_axis=mounting[1], motion_gyr=gyrs)
    whole = calibrate(static, acc, right_axis=mounting[1], motion_gyr=gyr)
    np.testing.assert_allclose(by_list.matrix, whole.matrix, atol=1e-12)
    assert by_list.n_repetitions == 4 and whole.n_repetitions == 1
    assert by_list.n_samples == whole.n_samples == acc.shape[0]
    total = combine(reduce_repetition(a) for a in reps)
    np.testing.assert_allclose(total.acc_second_moment, acc.T @ acc, rtol=1e-12)


# --- quality figures -----------------------------------------------------------------


def test_quality_figures_of_a_pure_pitch():
    mounting = mounting_from_seed(31)
    static, acc, gyr = swing_recording(mounting, amplitude_deg=25.0)
    cal = calibrate(static, acc, right_axis=mounting[1], motion_gyr=gyr, sampling_rate_hz=FS)
    assert cal.planarity_ratio < 1e-12
    assert cal.sagittal_fraction == pytest.approx(1.0)
    assert cal.normal_vertical_angle_deg == pytest.approx(90.0)
    assert cal.range_of_motion_deg == pytest.approx(50.0, abs=0.1)
    assert np.all(np.diff(cal.eigenvalues) <= 0)
    row = cal.quality()
    assert row["meets_requirements"] is True and row["n_samples"] == acc.shape[0]


def test_small_range_of_motion_is_flagged():
    mounting = mounting_from_seed(32)
    static, acc, gyr = swing_recording(mounting, amplitude_deg=5.0)
    cal = calibrate(static, acc, right_axis=mounting[1], motion_gyr=gyr, sampling_rate_hz=FS)
    assert cal.range_of_motion_deg == pytest.approx(10.0, abs=0.05)
    assert not cal.meets_range_of_motion and not cal.meets_requirements


def test_out_of_plane_rotation_lowers_pitch_and_sagittal_figures():
    mounting = mounting_from_seed(33)
    tilted_axis = np.array([0.7, 0.7, 0.0])  # half pitch, half roll
    static, acc, gyr = swing_recording(mounting, amplitude_deg=20.0, axis=tilted_axis)
    cal = calibrate(static, acc, right_axis=mounting[1], motion_gyr=gyr)
    # the motion is still planar (a hinge), so the plane is found, but it is not sagittal:
    assert cal.pitch_fraction == pytest.approx(1.0)  # pitch about the *fitted* y axis
    assert angle_between(cal.matrix, mounting) == pytest.approx(45.0, abs=0.5)
    # a yaw component on top of a pitch is seen by the gyroscope figure
    swing = hinge_swing(Y_RIGHT, amplitude_deg=20.0, frequency_hz=0.5, duration_s=10.0, sampling_rate_hz=FS)
    yaw = hinge_swing([0, 0, 1], amplitude_deg=40.0, frequency_hz=0.7, duration_s=10.0, sampling_rate_hz=FS)
    gyr_mixed = (swing.angular_velocity_rad_s + yaw.angular_velocity_rad_s) @ mounting
    cal_mixed = calibrate(static, acc, right_axis=mounting[1], motion_gyr=gyr_mixed)
    assert cal_mixed.pitch_fraction < 0.8 and cal_mixed.meets_pitch is False


def test_pitch_is_not_judged_without_gyroscope():
    mounting = mounting_from_seed(34)
    static, acc, _ = swing_recording(mounting, amplitude_deg=30.0, lever_arm_m=(0, 0, 0))
    cal = calibrate(static, acc, right_axis=mounting[1])
    assert cal.pitch_fraction is None and cal.meets_pitch is None
    assert cal.range_of_motion_source == "accelerometer"
    assert cal.range_of_motion_deg == pytest.approx(60.0, abs=0.5)  # no lever arm: exact
    assert cal.meets_requirements


def test_accelerometer_range_of_motion_is_biased_by_dynamics():
    # with a 25 cm lever arm at 0.5 Hz the tangential acceleration shrinks the apparent swing,
    # which is why the gyroscope figure is preferred when it is available
    mounting = mounting_from_seed(35)
    static, acc, gyr = swing_recording(mounting, amplitude_deg=15.0)
    by_acc = calibrate(static, acc, right_axis=mounting[1])
    by_gyr = calibrate(static, acc, right_axis=mounting[1], motion_gyr=gyr, sampling_rate_hz=FS)
    assert by_acc.range_of_motion_deg < 27.0
    assert by_gyr.range_of_motion_deg == pytest.approx(30.0, abs=0.1)


# --- degenerate input ----------------------------------------------------------------


def _static():
    return np.tile([0.0, 0.0, -G], (100, 1))


def test_no_motion_is_refused():
    with pytest.raises(CalibrationError, match="too little motion"):
        calibrate(_static(), _static())


def test_plane_normal_parallel_to_gravity_is_refused():
    rng = np.random.default_rng(0)
    horizontal = np.c_[rng.normal(0, 3.0, 300), rng.normal(0, 3.0, 300), rng.normal(0, 0.01, 300)]
    with pytest.raises(CalibrationError, match="from the vertical"):
        calibrate(_static(), horizontal, right_axis=[0, 1, 0])


def test_isotropic_motion_has_no_plane():
    rng = np.random.default_rng(1)
    with pytest.raises(CalibrationError, match="no predominant plane"):
        calibrate(_static(), rng.normal(size=(2000, 3)), right_axis=[0, 1, 0])


@pytest.mark.parametrize("which", ["static", "motion"])
def test_nan_is_refused(which):
    static, acc, _ = swing_recording(np.eye(3))
    if which == "static":
        static = static.copy()
        static[3, 1] = np.nan
    else:
        acc = acc.copy()
        acc[7, 0] = np.nan
    with pytest.raises(CalibrationError, match="NaN"):
        calibrate(static, acc, right_axis=[0, 1, 0])


def test_too_few_samples_are_refused():
    static, acc, _ = swing_recording(np.eye(3))
    with pytest.raises(CalibrationError, match="fewer than"):
        calibrate(static[:3], acc, right_axis=[0, 1, 0])
    with pytest.raises(CalibrationError, match="fewer than"):
        calibrate(static, acc[:5], right_axis=[0, 1, 0])


def test_static_in_wrong_unit_is_refused():
    static, acc, _ = swing_recording(np.eye(3))
    with pytest.raises(CalibrationError, match="wrong unit"):
        calibrate(static / G, acc, right_axis=[0, 1, 0])


@pytest.mark.parametrize("bad", [np.zeros((10, 2)), np.zeros(30), [[1, 2, 3, 4]] * 20])
def test_wrong_shape_is_refused(bad):
    with pytest.raises(CalibrationError, match="expected an"):
        calibrate(bad, _static())


def test_empty_repetition_list_is_refused():
    with pytest.raises(CalibrationError, match="no repetitions"):
        calibrate(_static(), [])


def test_calibration_is_immutable():
    static, acc, _ = swing_recording(np.eye(3))
    cal = calibrate(static, acc, right_axis=[0, 1, 0])
    assert isinstance(cal, Calibration)
    with pytest.raises(AttributeError):
        cal.matrix = np.eye(3)


# --- equivariant vertical, gyroscope plane, sign rules, refusal (issue 5) ------------------

from analysis.method.calibration import geometric_median  # noqa: E402


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1))
def test_geometric_median_vertical_is_rotation_equivariant(seed):
    rng = np.random.default_rng(seed)
    static = np.array([0.3, -0.2, -G]) + rng.normal(0.0, 0.3, (200, 3))
    static[:5] += 5.0  # a few moving samples: robustness
    q = Rotation.random(random_state=seed).as_matrix()
    z = estimate_vertical(static, estimator="geometric_median")
    zq = estimate_vertical(static @ q.T, estimator="geometric_median")
    np.testing.assert_allclose(zq, q @ z, atol=1e-8)


def test_geometric_median_of_known_points():
    points = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [100, 100, 100]])
    # the outlier barely moves it, unlike the mean
    assert np.linalg.norm(geometric_median(points)) < 0.6
    np.testing.assert_allclose(geometric_median(np.tile([1.0, 2.0, 3.0], (7, 1))), [1.0, 2.0, 3.0])


def test_gyroscope_plane_recovers_the_mounting_and_agrees_with_the_accelerometer():
    mounting = mounting_from_seed(51)
    static, acc, gyr = swing_recording(mounting, amplitude_deg=20.0)
    by_gyr = calibrate(static, acc, right_axis=mounting[1], motion_gyr=gyr, plane_source="gyr")
    by_acc = calibrate(static, acc, right_axis=mounting[1], motion_gyr=gyr)
    assert angle_between(by_gyr.matrix, mounting) < 1e-6
    assert by_gyr.plane_source == "gyr" and by_acc.plane_agreement_deg < 1e-4
    assert by_acc.gyr_axis_ratio < 1e-9


def test_gyroscope_plane_needs_a_dominant_axis():
    rng = np.random.default_rng(2)
    static, acc, _ = swing_recording(np.eye(3))
    with pytest.raises(CalibrationError, match="no dominant rotation axis"):
        calibrate(static, acc, right_axis=[0, 1, 0], motion_gyr=rng.normal(size=acc.shape), plane_source="gyr")


def _lean_forward_recording(mounting, amplitude_deg=30.0):
    """A bow: pitch forward (negative about +y) and back, never backward."""
    swing = hinge_swing(Y_RIGHT, amplitude_deg=amplitude_deg / 2, frequency_hz=0.5, duration_s=4.0,
                        sampling_rate_hz=FS, offset_deg=-amplitude_deg / 2)
    acc, gyr = imu_signals(swing, lever_arm_m=(0, 0, -0.3), mounting=mounting)
    static, _ = imu_signals(at_rest(2.0, FS), lever_arm_m=(0, 0, -0.3), mounting=mounting)
    return static, acc, gyr


@pytest.mark.parametrize("seed", range(4))
def test_forward_lean_rule_resolves_the_sign_without_a_hint(seed):
    mounting = mounting_from_seed(60 + seed)
    static, acc, gyr = _lean_forward_recording(mounting)
    cal = calibrate(static, acc, motion_gyr=gyr, sign_rule="forward_lean")
    assert cal.sign_resolved and cal.sign_rule == "forward_lean"
    assert angle_between(cal.matrix, mounting) < 1e-6
    assert cal.sign_confidence == pytest.approx(np.sin(np.radians(15.0)), rel=0.2)


def test_forward_swing_rule_uses_the_skewness_of_the_pitch_rate():
    mounting = mounting_from_seed(70)
    t = np.arange(0, 6, 1 / FS)
    # fast forward swings (positive about +y), slow returns: a skewed rate, like a shank in gait
    rate = np.where(np.sin(2 * np.pi * t) > 0, 3.0, -1.0) * np.abs(np.sin(2 * np.pi * t))
    gyr_body = np.c_[np.zeros_like(t), rate, np.zeros_like(t)]
    static, acc, _ = swing_recording(mounting)
    gyr = gyr_body[: acc.shape[0]] @ mounting
    cal = calibrate(static, acc, motion_gyr=gyr, sign_rule="forward_swing")
    assert angle_between(cal.matrix, mounting) < 1e-6
    flipped = calibrate(static, acc, motion_gyr=-gyr, sign_rule="forward_swing")
    assert angle_between(flipped.matrix, mounting) == pytest.approx(180.0)


def test_sign_rules_refuse_when_ambiguous():
    static, acc, gyr = swing_recording(np.eye(3))  # symmetric sinusoid: no lean, no skew
    with pytest.raises(CalibrationError, match="ambiguous"):
        calibrate(static, acc, motion_gyr=gyr, sign_rule="forward_swing")
    with pytest.raises(CalibrationError, match="ambiguous"):
        calibrate(static, acc, motion_gyr=gyr, sign_rule="forward_lean")


def test_non_sagittal_motion_is_refused_on_request():
    mounting = mounting_from_seed(80)
    static, acc, gyr = swing_recording(mounting, amplitude_deg=20.0)
    yaw = hinge_swing([0, 0, 1], amplitude_deg=40.0, frequency_hz=0.7, duration_s=10.0, sampling_rate_hz=FS)
    gyr_mixed = gyr + yaw.angular_velocity_rad_s @ mounting
    flagged = calibrate(static, acc, right_axis=mounting[1], motion_gyr=gyr_mixed)
    assert not flagged.meets_requirements
    with pytest.raises(CalibrationError, match="fails the paper's requirements.*80 % pitch"):
        calibrate(static, acc, right_axis=mounting[1], motion_gyr=gyr_mixed, require_requirements=True)


# --------------------------------------------------------------------------- options and steps


def test_calibration_options_are_one_frozen_record():
    import dataclasses

    from analysis.errors import InputError
    from analysis.method.calibration import CalibrationOptions

    default = CalibrationOptions()
    assert default.static_estimator == "median" and default.plane_source == "acc" and default.sign_rule is None
    with pytest.raises(dataclasses.FrozenInstanceError):
        default.plane_source = "gyr"  # type: ignore[misc]
    with pytest.raises(InputError, match="plane_source"):
        CalibrationOptions(plane_source="mag")
    with pytest.raises(InputError, match="sign_rule"):
        CalibrationOptions(sign_rule="backward")
    with pytest.raises(InputError, match="static_estimator"):
        CalibrationOptions(static_estimator="mode")
    with pytest.raises(InputError, match=r"unknown calibration option\(s\) \['plane'\]"):
        CalibrationOptions.resolve(None, {"plane": "gyr"})
    assert CalibrationOptions.resolve(default, {}) is default
    assert CalibrationOptions.resolve(default, {"sign_rule": "forward_lean"}).sign_rule == "forward_lean"


def test_options_object_and_keywords_give_the_same_calibration():
    from analysis.method.calibration import CalibrationOptions

    rng = np.random.default_rng(7)
    mounting = Rotation.random(random_state=rng).as_matrix()
    static, acc, gyr = _lean_forward_recording(mounting)
    by_keyword = calibrate(static, acc, right_axis=mounting[1], motion_gyr=gyr, static_estimator="mean")
    by_object = calibrate(static, acc, right_axis=mounting[1], motion_gyr=gyr,
                          options=CalibrationOptions(static_estimator="mean"))
    np.testing.assert_array_equal(by_keyword.matrix, by_object.matrix)
    with pytest.raises(ValueError, match="unknown calibration option"):
        calibrate(static, acc, right_axis=mounting[1], min_samples=3)


def test_body_axes_eqs_4_5_1_known_answer():
    from analysis.method.calibration import body_axes

    # sensor frame = body frame: normal +y (right), vertical +z (down) -> identity
    np.testing.assert_allclose(body_axes([0.0, 1.0, 0.0], [0.0, 0.0, 1.0]), np.eye(3), atol=1e-15)
    # a normal that is not perpendicular to the vertical: x0 = unit(n x z0), y0 = z0 x x0
    matrix = body_axes([0.0, 1.0, 0.5], [0.0, 0.0, 1.0])
    np.testing.assert_allclose(matrix, np.eye(3), atol=1e-15)
    # the sensor's x axis points right, its y axis back: rows are body axes in the sensor frame
    matrix = body_axes([1.0, 0.0, 0.0], [0.0, 0.0, 1.0])
    np.testing.assert_allclose(matrix, [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-15)
    assert np.linalg.det(matrix) == pytest.approx(1.0)
