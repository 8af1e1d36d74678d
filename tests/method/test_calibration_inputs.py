"""What :func:`analysis.method.calibration.calibrate` does with bad input: a named error, never an internal one.

Axis specs as ``sensors.csv`` writes them, sequences of repetitions, the signal checks of
:mod:`analysis.faults` ("before every calibration") and a sweep of malformed arguments.
"""

import warnings

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from analysis import faults
from analysis.errors import AnalysisError, CalibrationError, InputError
from analysis.method.calibration import (
    CalibrationOptions,
    MotionMoments,
    calibrate,
    calibrate_from_moments,
    estimate_vertical,
    reduce_repetition,
)
from analysis.simulate.rigid import at_rest, hinge_swing, imu_signals

FS = 100.0
MOUNTING = Rotation.from_euler("xyz", [10.0, -20.0, 35.0], degrees=True).as_matrix()


def recording(seed=0, repetitions=3):
    """Quiet stance and ``repetitions`` swings about the body's right axis, noisy, in the sensor frame."""
    rng = np.random.default_rng(seed)
    static, _ = imu_signals(at_rest(3.0, FS), lever_arm_m=(0.0, 0.0, 0.3), mounting=MOUNTING)
    accs, gyrs = [], []
    for index in range(repetitions):
        swing = hinge_swing([0, 1, 0], amplitude_deg=25.0 + 3 * index, frequency_hz=0.8, duration_s=2.5,
                            sampling_rate_hz=FS)
        acc, gyr = imu_signals(swing, lever_arm_m=(0.0, 0.0, 0.3), mounting=MOUNTING)
        accs.append(acc + rng.normal(0.0, 0.01, acc.shape))
        gyrs.append(gyr + rng.normal(0.0, 0.002, gyr.shape))
    return static + rng.normal(0.0, 0.01, static.shape), accs, gyrs


STATIC, ACCS, GYRS = recording()
RIGHT = MOUNTING[1]  # the sensor-frame direction of the body's right axis


def sensor_axis_nearest(vector) -> str:
    index = int(np.argmax(np.abs(vector)))
    return ("+" if vector[index] > 0 else "-") + "xyz"[index]


# --- right_axis as sensors.csv writes it -----------------------------------------------


def test_right_axis_as_written_in_sensors_csv():
    spec = sensor_axis_nearest(RIGHT)
    vector = np.zeros(3)
    vector["xyz".index(spec[1])] = 1.0 if spec[0] == "+" else -1.0
    by_name = calibrate(STATIC, ACCS, right_axis=spec)
    by_vector = calibrate(STATIC, ACCS, right_axis=vector)
    np.testing.assert_array_equal(by_name.matrix, by_vector.matrix)
    np.testing.assert_allclose(by_name.matrix, MOUNTING, atol=0.02)  # the true mounting
    flipped = calibrate(STATIC, ACCS, right_axis=("-" if spec[0] == "+" else "+") + spec[1])
    np.testing.assert_allclose(flipped.matrix[:2], -by_name.matrix[:2])  # x0 and y0 reversed
    assert calibrate(STATIC, ACCS, right_axis=f" {spec[1].upper()} " if spec[0] == "+" else spec).sign_resolved
    moments = [reduce_repetition(acc) for acc in ACCS]
    from_moments = calibrate_from_moments(estimate_vertical(STATIC), moments, right_axis=spec)
    np.testing.assert_array_equal(from_moments.matrix, by_name.matrix)


@pytest.mark.parametrize("bad", ["+w", "up", "", "++y", [0, 0, 0], [1, 2], [np.nan, 1, 0], {"y": 1}, object()])
def test_bad_right_axis_is_named(bad):
    with pytest.raises(CalibrationError, match="right_axis"):
        calibrate(STATIC, ACCS, right_axis=bad)


def test_right_axis_far_from_the_normal_is_quoted_as_given():
    angles = np.degrees(np.arccos(np.abs(np.eye(3) @ RIGHT)))
    far = "xyz"[int(np.argmax(angles))]
    assert angles.max() > 60.0  # the sensor's z axis for this mounting
    with pytest.raises(CalibrationError, match=rf"right_axis -{far} is {angles.max():.1f} deg from the plane normal"):
        calibrate(STATIC, ACCS, right_axis=f"-{far}")


# --- sequences of repetitions -----------------------------------------------------------


def test_repetitions_as_list_tuple_or_three_d_array():
    same = [acc[:200] for acc in ACCS]
    listed = calibrate(STATIC, same, right_axis=RIGHT)
    stacked = calibrate(STATIC, np.stack(same), right_axis=RIGHT)
    tupled = calibrate(STATIC, tuple(same), right_axis=RIGHT)
    np.testing.assert_array_equal(listed.matrix, stacked.matrix)
    np.testing.assert_array_equal(listed.matrix, tupled.matrix)
    assert listed.n_repetitions == 3
    rows = calibrate(STATIC, ACCS[0].tolist(), right_axis=RIGHT)  # one repetition as a list of rows
    np.testing.assert_array_equal(rows.matrix, calibrate(STATIC, ACCS[0], right_axis=RIGHT).matrix)


def test_ragged_repetitions_name_the_repetition_and_shape():
    with pytest.raises(CalibrationError, match=r"motion_acc\[1\]: expected an \(N, 3\) array, got shape \(250, 2\)"):
        calibrate(STATIC, [ACCS[0], ACCS[1][:, :2], ACCS[2]], right_axis=RIGHT)
    ragged_rows = ACCS[2].tolist()
    ragged_rows[7] = ragged_rows[7][:2]
    with pytest.raises(CalibrationError, match=r"motion_acc\[2\]: not an array: its rows have different lengths"):
        calibrate(STATIC, [ACCS[0], ACCS[1], ragged_rows], right_axis=RIGHT)
    with pytest.raises(CalibrationError, match=r"motion_acc\[1\]: expected an \(N, 3\) array, got shape \(3,\)"):
        calibrate(STATIC, [ACCS[0], [0.0, 0.0, 9.8]], right_axis=RIGHT)
    with pytest.raises(CalibrationError, match="motion_acc: no repetitions given"):
        calibrate(STATIC, [], right_axis=RIGHT)
    with pytest.raises(CalibrationError, match=r"motion_acc\[0\]: expected an \(N, 3\) array, got shape \(250, 4\)"):
        calibrate(STATIC, np.zeros((2, 250, 4)), right_axis=RIGHT)


def test_gyroscope_structure_must_match():
    with pytest.raises(CalibrationError, match=r"motion_gyr has 1 repetition\(s\), motion_acc 3"):
        calibrate(STATIC, ACCS, motion_gyr=GYRS[0], right_axis=RIGHT)
    with pytest.raises(CalibrationError, match=r"motion_gyr\[1\]: expected an \(N, 3\) array, got shape \(250, 2\)"):
        calibrate(STATIC, ACCS, motion_gyr=[GYRS[0], GYRS[1][:, :2], GYRS[2]], right_axis=RIGHT)
    with pytest.raises(CalibrationError, match=r"motion_gyr\[2\]: 1 samples with NaN"):
        bad = GYRS[2].copy()
        bad[5, 0] = np.nan
        calibrate(STATIC, ACCS, motion_gyr=[GYRS[0], GYRS[1], bad], right_axis=RIGHT)


# --- the signal checks before every calibration ----------------------------------------


def test_values_near_1e200_are_refused_without_overflow():
    motion = [acc.copy() for acc in ACCS]
    motion[1][40, 1] = 1e200
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(CalibrationError, match=r"motion_acc\[1\] \(axis y\): \|value\| reaches 1\.02e\+199 g at "
                                                   r"row 41 .*beyond the full scale of any IMU"):
            calibrate(STATIC, motion, right_axis=RIGHT)
        static = STATIC.copy()
        static[3, 0] = -1e200
        with pytest.raises(CalibrationError, match=r"static_acc \(axis x\): \|value\| reaches"):
            calibrate(static, ACCS, right_axis=RIGHT)
        gyrs = [gyr.copy() for gyr in GYRS]
        gyrs[0][0, 2] = 1e200
        with pytest.raises(CalibrationError, match=r"motion_gyr\[0\] \(axis z\): \|value\| reaches .* deg/s"):
            calibrate(STATIC, ACCS, motion_gyr=gyrs, right_axis=RIGHT)


def test_overflowing_moments_are_refused():
    huge = ACCS[0] * 1e200
    with np.errstate(over="ignore"):
        moments = reduce_repetition(huge)
    with pytest.raises(CalibrationError, match="infinite or NaN values .* beyond any IMU's range"):
        calibrate_from_moments(estimate_vertical(STATIC), moments)
    with pytest.raises(CalibrationError, match=r"moments\[1\] is a ndarray, not MotionMoments"):
        calibrate_from_moments(estimate_vertical(STATIC), [reduce_repetition(ACCS[0]), ACCS[1]])
    with pytest.raises(CalibrationError, match="moments must be MotionMoments"):
        calibrate_from_moments(estimate_vertical(STATIC), 3.0)


def test_stuck_and_flat_lined_inputs_are_refused():
    frozen = [ACCS[0], np.tile(ACCS[1][0], (ACCS[1].shape[0], 1)), ACCS[2]]
    with pytest.raises(CalibrationError, match=r"motion_acc\[1\] \(all axes\): accelerometer stuck"):
        calibrate(STATIC, frozen, motion_gyr=GYRS, right_axis=RIGHT)
    # a slow bow: the accelerometer tilts with the segment (a fast swing's centripetal and tangential
    # accelerations keep its direction within a few degrees, so a frozen gyroscope there is not judged)
    bow = hinge_swing([0, 1, 0], amplitude_deg=30.0, frequency_hz=0.25, duration_s=4.0, sampling_rate_hz=FS)
    bow_acc, bow_gyr = imu_signals(bow, lever_arm_m=(0.0, 0.0, 0.3), mounting=MOUNTING)
    still_gyr = [GYRS[0], GYRS[1], np.tile(bow_gyr[0], (bow_gyr.shape[0], 1))]
    with pytest.raises(CalibrationError, match=r"motion_gyr\[2\] \(all axes\): gyroscope stuck: every one of the 400 "
                                               r"samples .* moves up to 2\d\.\d deg from its mean"):
        calibrate(STATIC, [ACCS[0], ACCS[1], bow_acc], motion_gyr=still_gyr, right_axis=RIGHT)
    flat = [acc.copy() for acc in ACCS]
    flat[0][100:100 + faults.FLATLINE_MIN_SAMPLES, 2] = flat[0][100, 2]
    with pytest.raises(CalibrationError, match=rf"motion_acc\[0\] \(axis z\): flat-lined: holds .* for "
                                               rf"{faults.FLATLINE_MIN_SAMPLES} samples from row 101"):
        calibrate(STATIC, flat, right_axis=RIGHT)
    # without its gyroscope a frozen accelerometer cannot be told from a still one (all three axes
    # hold, none moves): the repetition only adds its one direction to the plane fit
    assert calibrate(STATIC, frozen, right_axis=RIGHT).n_repetitions == 3


def test_noise_free_aligned_swings_still_calibrate():
    # a sensor aligned with the segment swinging about its own y axis: acc_y and gyr_x, gyr_z are
    # exactly 0 (not flat-lined: exact zeros are spared), and the answer is the identity
    static, _ = imu_signals(at_rest(2.0, FS), lever_arm_m=(0.0, 0.0, 0.3), mounting=np.eye(3))
    swing = hinge_swing([0, 1, 0], amplitude_deg=30.0, frequency_hz=0.5, duration_s=6.0, sampling_rate_hz=FS)
    acc, gyr = imu_signals(swing, lever_arm_m=(0.0, 0.0, 0.3), mounting=np.eye(3))
    cal = calibrate(static, acc, motion_gyr=gyr, sampling_rate_hz=FS, right_axis="+y")
    np.testing.assert_allclose(cal.matrix, np.eye(3), atol=1e-9)


# --- every malformed argument gets a named error ---------------------------------------


BAD_CALLS = {
    "static not an array": lambda: calibrate("static", ACCS),
    "static of shape (N, 2)": lambda: calibrate(STATIC[:, :2], ACCS),
    "static too short": lambda: calibrate(STATIC[:3], ACCS),
    "static ragged": lambda: calibrate([[0, 0, 9.8], [0, 9.8]], ACCS),
    "static NaN": lambda: calibrate(np.where(np.arange(3) == 1, np.nan, STATIC), ACCS),
    "motion None-like": lambda: calibrate(STATIC, None),
    "motion scalar": lambda: calibrate(STATIC, 5.0),
    "motion strings": lambda: calibrate(STATIC, ["a", "b"]),
    "motion dict": lambda: calibrate(STATIC, {"rep": ACCS[0]}),
    "motion complex": lambda: calibrate(STATIC, ACCS[0] * 1j),
    "motion of 4-D": lambda: calibrate(STATIC, np.zeros((2, 2, 10, 3))),
    "motion infinite": lambda: calibrate(STATIC, [np.full((20, 3), np.inf)]),
    "gyr ragged": lambda: calibrate(STATIC, ACCS[0], motion_gyr=[[0, 0, 0], [0, 0]]),
    "sampling rate text": lambda: calibrate(STATIC, ACCS, motion_gyr=GYRS, sampling_rate_hz="fast"),
    "sampling rate negative": lambda: calibrate(STATIC, ACCS, motion_gyr=GYRS, sampling_rate_hz=-100.0),
    "sampling rate NaN": lambda: calibrate(STATIC, ACCS, motion_gyr=GYRS, sampling_rate_hz=float("nan")),
    "options not options": lambda: calibrate(STATIC, ACCS, options={"static_estimator": "mean"}),
    "unknown option": lambda: calibrate(STATIC, ACCS, colour="red"),
    "bad estimator": lambda: calibrate(STATIC, ACCS, static_estimator=3),
    "bad plane source": lambda: calibrate(STATIC, ACCS, plane_source=None),
    "bad min samples": lambda: calibrate(STATIC, ACCS, min_static_samples="10"),
    "moments vertical text": lambda: calibrate_from_moments("down", [reduce_repetition(ACCS[0])]),
    "moments vertical zero": lambda: calibrate_from_moments([0, 0, 0], [reduce_repetition(ACCS[0])]),
    "moments empty": lambda: calibrate_from_moments([0, 0, 1], []),
    "moments strings": lambda: calibrate_from_moments([0, 0, 1], "moments"),
}


@pytest.mark.parametrize("case", sorted(BAD_CALLS))
def test_bad_input_gets_a_named_error(case):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(AnalysisError) as caught:
            BAD_CALLS[case]()
    assert isinstance(caught.value, (CalibrationError, InputError))
    assert str(caught.value)  # a message


def test_options_record_is_type_checked():
    with pytest.raises(InputError, match="options must be a CalibrationOptions or None, got dict"):
        CalibrationOptions.resolve({"plane_source": "gyr"}, {})
    assert isinstance(MotionMoments, type)
