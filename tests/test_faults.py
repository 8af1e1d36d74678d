"""The sensor-fault checks of :mod:`analysis.faults`: each rule against the corruption it targets.

Physically consistent recordings come from :mod:`analysis.simulate.rigid` (a rigid segment tilted
and held, with noise); each test corrupts one thing and checks that the rule fires with a message
naming the sensor, the column and the problem, and that it stays silent on the clean recording.
The rules' silence on every real and simulated data set is tested in
:mod:`tests.test_faults_datasets`.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.spatial.transform import Rotation

from analysis import faults
from analysis.errors import StudyError
from analysis.frames import STANDARD_GRAVITY_M_S2 as G
from analysis.frames import attitude_quaternions, interval_quaternions
from analysis.layout import Recording, read_recording, write_recording
from analysis.simulate.rigid import SegmentMotion, at_rest, hinge_swing, imu_signals

FS = 100.0
MOUNTING = Rotation.from_euler("xyz", [20.0, -35.0, 50.0], degrees=True).as_matrix()
LEVER_ARM_M = (0.02, 0.01, 0.2)


def tilt_and_hold(angles_deg=(0.0, 30.0, 0.0), *, hold_s=2.0, ramp_s=1.5, axis=(0.0, 1.0, 0.0)) -> SegmentMotion:
    """Holds at each angle, joined by raised-cosine ramps about a world axis (analytic derivatives)."""
    axis = np.asarray(axis) / np.linalg.norm(axis)
    pieces_theta, pieces_rate, pieces_accel = [], [], []
    n_hold, n_ramp = int(hold_s * FS), int(ramp_s * FS)
    tau = np.arange(n_ramp) / FS
    for index, angle in enumerate(angles_deg):
        pieces_theta.append(np.full(n_hold, np.radians(angle)))
        pieces_rate.append(np.zeros(n_hold))
        pieces_accel.append(np.zeros(n_hold))
        if index + 1 < len(angles_deg):
            step = np.radians(angles_deg[index + 1] - angle)
            phase = np.pi * tau / ramp_s
            pieces_theta.append(np.radians(angle) + 0.5 * step * (1.0 - np.cos(phase)))
            pieces_rate.append(0.5 * step * np.pi / ramp_s * np.sin(phase))
            pieces_accel.append(0.5 * step * (np.pi / ramp_s) ** 2 * np.cos(phase))
    theta, rate, accel = (np.concatenate(p) for p in (pieces_theta, pieces_rate, pieces_accel))
    return SegmentMotion(
        time_s=np.arange(theta.size) / FS,
        orientation=Rotation.from_rotvec(theta[:, None] * axis),
        angular_velocity_rad_s=rate[:, None] * axis,
        angular_acceleration_rad_s2=accel[:, None] * axis,
        pivot_acceleration_m_s2=np.zeros((theta.size, 3)),
    )


def signals(motion: SegmentMotion, *, seed: int = 0, acc_noise_m_s2: float = 0.01, gyr_noise_rad_s: float = 0.002):
    """Noisy accelerometer (m/s^2) and gyroscope (rad/s) of the sensor on the segment."""
    rng = np.random.default_rng(seed)
    acc, gyr = imu_signals(motion, lever_arm_m=LEVER_ARM_M, mounting=MOUNTING)
    return acc + rng.normal(0.0, acc_noise_m_s2, acc.shape), gyr + rng.normal(0.0, gyr_noise_rad_s, gyr.shape)


def sensors_table(*, acc_unit="m/s^2", gyr_unit="rad/s", acc_range_g=16.0, gyr_range_dps=2000.0) -> pd.DataFrame:
    return pd.DataFrame([{"sensor_id": "imu", "set": "s", "segment": "thigh", "side": "left", "right_axis": "+y",
                          "acc_unit": acc_unit, "gyr_unit": gyr_unit, "acc_range_g": acc_range_g,
                          "gyr_range_dps": gyr_range_dps}])


def write(path: Path, acc: np.ndarray, gyr: np.ndarray, time_s: np.ndarray | None = None) -> Path:
    time_s = np.arange(acc.shape[0]) / FS if time_s is None else time_s
    columns = {"time_s": time_s}
    columns.update({f"imu.acc_{a}": acc[:, i] for i, a in enumerate("xyz")})
    columns.update({f"imu.gyr_{a}": gyr[:, i] for i, a in enumerate("xyz")})
    write_recording(path, columns)
    return path


def load(tmp_path: Path, acc: np.ndarray, gyr: np.ndarray, *, time_s=None, name="rec.parquet", **units) -> Recording:
    return read_recording(write(tmp_path / name, acc, gyr, time_s), sensors_table(**units), FS)


@pytest.fixture(scope="module")
def tilted():
    """A thigh-like segment tilted by 30 deg and back, held 2 s at each angle."""
    return signals(tilt_and_hold())


# --------------------------------------------------------------------------------------
# the gyroscope-integrated attitude (the sign convention the unit check relies on)
# --------------------------------------------------------------------------------------


def test_attitude_turns_gravity_by_v_cross_omega():
    # a quarter turn about sensor x at constant rate: a world-fixed vector seen along +z moves to +y
    n = 101
    gyr = np.tile([np.pi / 2, 0.0, 0.0], (n, 1))  # 90 deg/s for 1 s
    attitude = Rotation.from_quat(attitude_quaternions(gyr, n - 1.0))
    up_then = np.array([0.0, 0.0, 1.0])
    up_now = (attitude[0].inv() * attitude[-1]).inv().apply(up_then)
    np.testing.assert_allclose(up_now, [0.0, 1.0, 0.0], atol=1e-12)
    # against the step-by-step product of scipy rotations (the definition, one sample at a time)
    rng = np.random.default_rng(3)
    rates = rng.normal(0.0, 2.0, (777, 3))
    steps = Rotation.from_rotvec(0.5 * (rates[:-1] + rates[1:]) / FS)
    sequential = [Rotation.identity()]
    for step in steps:  # the reference: a loop over samples, in the test only
        sequential.append(sequential[-1] * step)
    mine = Rotation.from_quat(attitude_quaternions(rates, FS))
    assert (mine.inv() * Rotation.concatenate(sequential)).magnitude().max() < 1e-11


@pytest.mark.parametrize("n", [1, 2, 3, 64, 65, 300])
def test_attitude_of_a_stack_is_each_recordings_own(n):
    # (..., N, 3) stacks are integrated at once: every row is the attitude of its recording alone, bit for bit,
    # whatever the length (powers of two and not) and the lead shape
    rng = np.random.default_rng(n)
    rates = rng.normal(0.0, 2.0, (3, 2, n, 3))
    stacked = attitude_quaternions(rates, FS)
    assert stacked.shape == (3, 2, n, 4)
    for index in np.ndindex(3, 2):
        np.testing.assert_array_equal(stacked[index], attitude_quaternions(rates[index], FS))
    assert np.array_equal(stacked[..., 0, :], np.broadcast_to([0.0, 0.0, 0.0, 1.0], (3, 2, 4)))  # C(0) = identity
    np.testing.assert_allclose(np.linalg.norm(stacked, axis=-1), 1.0, atol=1e-15)


def test_interval_rotation_is_the_attitudes_turn_between_its_ends():
    # C(0)^-1 C(k) of the attitude, formed as a pairwise product of the steps inside only
    rng = np.random.default_rng(11)
    rates = rng.normal(0.0, 2.0, (6, 300, 3))
    steps = np.array([0, 1, 2, 127, 128, 299])
    turns = interval_quaternions(rates, steps, FS)
    attitude = attitude_quaternions(rates, FS)
    for window, k in enumerate(steps):
        expected = Rotation.from_quat(attitude[window, 0]).inv() * Rotation.from_quat(attitude[window, k])
        assert (expected.inv() * Rotation.from_quat(turns[window])).magnitude() < 1e-13
    np.testing.assert_array_equal(turns[0], [0.0, 0.0, 0.0, 1.0])  # no step: the identity
    # the samples after a window's steps are not used: the same bits however far it is padded
    padded = np.concatenate([rates, rng.normal(0.0, 5.0, (6, 77, 3))], axis=1)
    np.testing.assert_array_equal(interval_quaternions(padded, steps, FS), turns)
    np.testing.assert_array_equal(interval_quaternions(rates[:, :131], np.minimum(steps, 130), FS)[:5], turns[:5])
    # a leading axis (the unit check's three scales) broadcast against the steps
    scales = np.array([1.0, 57.3, 1 / 57.3])
    stacked = interval_quaternions(rates * scales[:, None, None, None], steps, FS)
    assert stacked.shape == (3, 6, 4)
    np.testing.assert_array_equal(stacked[0], turns)
    np.testing.assert_array_equal(interval_quaternions(rates[:, :1], np.zeros(6, dtype=int), FS),
                                  np.tile([0.0, 0.0, 0.0, 1.0], (6, 1)))  # one sample: nothing to integrate
    for wrong in ([-1, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 300]):  # before the first sample, beyond the last
        with pytest.raises(ValueError, match=r"steps must be in \[0, M - 1 = 299\]"):
            interval_quaternions(rates, np.array(wrong), FS)


def test_pair_turns_in_chunks_are_one_calls_to_the_bit(monkeypatch):
    # the unit check integrates its pairs shortest first in chunks of bounded padded size (a long recording's
    # many short pairs beside a long one): the same turns as one call over all pairs
    rng = np.random.default_rng(21)
    gyr = rng.normal(0.0, 2.0, (3, 2000, 3))
    sensor = rng.integers(0, 3, 40)
    start = rng.integers(0, 1000, 40)
    stop = start + rng.choice([1, 5, 50, 999], 40)
    scales = np.array([1.0, 57.3, 1 / 57.3])
    samples = np.minimum(start[:, None] + np.arange(int((stop - start).max()) + 1), 1999)
    whole = interval_quaternions(gyr[sensor[:, None], samples] * scales[:, None, None, None], stop - start, FS)
    for chunk_samples in (1, 100, 5000, 1 << 30):  # one pair per chunk ... all in one
        monkeypatch.setattr(faults, "UNIT_CHUNK_SAMPLES", chunk_samples)
        np.testing.assert_array_equal(faults._pair_turns(gyr, sensor, start, stop, scales, FS), whole)


def test_attitude_follows_a_simulated_segment(tilted):
    acc, gyr = signals(tilt_and_hold(), acc_noise_m_s2=0.0, gyr_noise_rad_s=0.0)
    attitude = Rotation.from_quat(attitude_quaternions(gyr, FS))
    first, held = slice(0, 200), slice(350, 550)  # the two holds (0 and 30 deg)
    up0 = acc[first].mean(axis=0) / np.linalg.norm(acc[first].mean(axis=0))
    up1 = acc[held].mean(axis=0) / np.linalg.norm(acc[held].mean(axis=0))
    predicted = (attitude[100].inv() * attitude[450]).inv().apply(up0)
    assert np.degrees(np.arccos(np.clip(up0 @ up1, -1, 1))) == pytest.approx(30.0, abs=1e-6)
    assert np.degrees(np.arccos(np.clip(predicted @ up1, -1, 1))) < 0.05  # mid-point integration at 100 Hz


# --------------------------------------------------------------------------------------
# the gyroscope unit from the data
# --------------------------------------------------------------------------------------


def test_unit_check_fits_the_declared_unit(tilted):
    acc, gyr = tilted
    check = faults.gyr_unit_check(acc, gyr, FS)
    assert check.verdict == "consistent" and not check.wrong
    assert check.pairs == 2  # into the 30 deg hold and back
    assert check.ratio == pytest.approx(1.0, abs=0.02)
    assert check.errors_deg["declared"] < 0.5
    assert check.errors_deg["/57.3"] > 20.0 and check.errors_deg["x57.3"] > 20.0


@pytest.mark.parametrize(("scale", "verdict", "ratio"),
                         [(np.pi / 180.0, "x57.3", 1 / 57.3), (180.0 / np.pi, "/57.3", None)])
def test_unit_check_finds_the_deg_rad_mix_ups(tilted, scale, verdict, ratio):
    acc, gyr = tilted
    check = faults.gyr_unit_check(acc, gyr * scale, FS)
    assert check.verdict == verdict and check.wrong
    assert check.errors_deg[verdict] < 0.5
    if ratio is not None:  # read 57.3 times too small, the gyroscope sees 1/57.3 of the tilt
        assert check.ratio == pytest.approx(ratio, rel=0.05)


def test_unit_check_gives_no_verdict_without_rotation():
    acc, gyr = signals(at_rest(10.0, FS))
    check = faults.gyr_unit_check(acc, gyr, FS)
    assert check.verdict == "no verdict" and not check.wrong
    assert check.note.startswith("too little rotation")
    # continuous motion: no still moment at all
    swing = hinge_swing([0, 1, 0], amplitude_deg=30.0, frequency_hz=1.0, duration_s=10.0, sampling_rate_hz=FS)
    acc, gyr = signals(swing)
    assert faults.gyr_unit_check(acc, gyr, FS).note.startswith("fewer than 2 still moments")


def test_unit_check_is_not_fooled_by_a_reversed_gyroscope(tilted):
    # a gyroscope of the wrong sign predicts twice the tilt: no scale fits clearly, so no verdict
    acc, gyr = tilted
    check = faults.gyr_unit_check(acc, -gyr, FS)
    assert check.verdict == "no verdict" and check.note.startswith("inconclusive")


def test_loader_refuses_a_gyroscope_in_rad_s_declared_deg_s(tmp_path, tilted):
    acc, gyr = tilted
    with pytest.raises(StudyError, match=r"rec\.parquet: sensor 'imu' \(columns imu\.gyr_x, imu\.gyr_y, imu\.gyr_z\): "
                                         r"gyr_unit is 'deg/s' but the data looks like rad/s: between 2 pair\(s\)"):
        load(tmp_path, acc, gyr, gyr_unit="deg/s")


def test_loader_refuses_a_slow_gyroscope_in_deg_s_declared_rad_s(tmp_path):
    # slow enough (10 deg/s) that the magnitude and range checks cannot see it
    acc, gyr = signals(tilt_and_hold((0.0, 20.0, 0.0), ramp_s=3.0))
    raw = np.rad2deg(gyr)
    assert np.abs(raw).max() < faults.GYR_RAD_S_MAX_PERCENTILE_RAD_S
    with pytest.raises(StudyError, match=r"gyr_unit is 'rad/s' but the data looks like deg/s"):
        load(tmp_path, acc, raw)
    recording = load(tmp_path, acc, raw, gyr_unit="deg/s", name="right.parquet")
    row = recording.faults.iloc[0]
    assert row["gyr_unit_verdict"] == "consistent" and row["gyr_unit_ratio"] == pytest.approx(1.0, abs=0.05)


def test_loader_flags_the_unit_verdict(tmp_path, tilted):
    recording = load(tmp_path, *tilted)
    assert list(recording.faults.columns) == list(faults.FAULT_COLUMNS)
    row = recording.faults.iloc[0]
    assert row["gyr_unit_verdict"] == "consistent" and row["gyr_unit_pairs"] == 2
    assert not row["flagged"]
    quiet = load(tmp_path, *signals(at_rest(6.0, FS)), name="quiet.parquet").faults.iloc[0]
    assert quiet["gyr_unit_verdict"] == "no verdict" and quiet["gyr_unit_note"].startswith("too little rotation")
    assert pd.isna(quiet["gyr_unit_ratio"])


# --------------------------------------------------------------------------------------
# impossible magnitudes
# --------------------------------------------------------------------------------------


def test_impossible_magnitudes_at_the_limit():
    values = np.zeros((5, 3))
    values[3, 1] = 0.999 * faults.MAX_PHYSICAL_ACC_G * G
    assert faults.impossible_problems(values, "acc", "a", ("x", "y", "z")) == []
    values[3, 1] = 1.001 * faults.MAX_PHYSICAL_ACC_G * G
    (problem,) = faults.impossible_problems(values, "acc", "sensor 'a'", ("col x", "col y", "col z"))
    assert problem.startswith("sensor 'a' (col y): |value| reaches 1001 g at row 4")
    assert "beyond the full scale" in problem
    gyr = np.zeros((5, 3))
    gyr[0, 2] = -np.deg2rad(1.001 * faults.MAX_PHYSICAL_GYR_DPS)
    assert "1.001e+04 deg/s at row 1" in faults.impossible_problems(gyr, "gyr", "g", ("x", "y", "z"))[0]


def test_loader_refuses_1e200_without_overflow(tmp_path, tilted):
    acc, gyr = (a.copy() for a in tilted)
    acc[123, 2] = 1e200
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no overflow warning on the way
        with pytest.raises(StudyError, match=r"rec\.parquet: sensor 'imu' \(column imu\.acc_z\): \|value\| reaches "
                                             r"1\.02e\+199 g at row 124 \(time_s=1\.23\).*beyond the full scale "
                                             r"of any IMU"):
            load(tmp_path, acc, gyr)


# --------------------------------------------------------------------------------------
# stuck and flat-lined
# --------------------------------------------------------------------------------------


def test_stuck_gyroscope_while_the_accelerometer_tilts(tmp_path, tilted):
    acc, gyr = tilted
    frozen = np.tile(gyr[0], (gyr.shape[0], 1))
    with pytest.raises(StudyError, match=r"sensor 'imu' \(columns imu\.gyr_x, imu\.gyr_y, imu\.gyr_z\): gyroscope "
                                         r"stuck: every one of the 900 samples is .* direction moves up to "
                                         r"1\d\.\d deg from its mean"):
        load(tmp_path, acc, frozen)
    # at rest a noise-free gyroscope legitimately reads one value
    still_acc, _ = signals(at_rest(5.0, FS))
    assert load(tmp_path, still_acc, np.zeros_like(still_acc), name="rest.parquet").n_samples == 500


def test_stuck_accelerometer_while_the_gyroscope_turns(tilted):
    acc, gyr = tilted
    frozen = np.tile(acc[0], (acc.shape[0], 1))
    (problem,) = faults.array_problems(frozen, gyr, "motion_acc", "motion_gyr")
    assert problem.startswith("motion_acc (all axes): accelerometer stuck")


def test_flat_lined_axis_while_the_others_move(tmp_path, tilted):
    acc, gyr = (a.copy() for a in tilted)
    start = 250  # during the ramp to 30 deg
    acc[start:start + faults.FLATLINE_MIN_SAMPLES, 0] = acc[start, 0]
    with pytest.raises(StudyError, match=rf"sensor 'imu' \(column imu\.acc_x\): flat-lined: holds .* for "
                                         rf"{faults.FLATLINE_MIN_SAMPLES} samples from row {start + 1} "
                                         r"\(time_s=2\.5\)"):
        load(tmp_path, acc, gyr)
    # one sample shorter passes; so does a gyroscope axis, flat-lined the same way, one shorter
    acc[start + faults.FLATLINE_MIN_SAMPLES - 1, 0] += 0.01
    gyr[start:start + faults.FLATLINE_MIN_SAMPLES - 1, 1] = gyr[start, 1]
    assert load(tmp_path, acc, gyr, name="short.parquet").n_samples == acc.shape[0]
    gyr[start:start + faults.FLATLINE_MIN_SAMPLES + 20, 1] = gyr[start, 1]
    with pytest.raises(StudyError, match=r"column imu\.gyr_y\): flat-lined: holds .* for 70 samples"):
        load(tmp_path, acc, gyr, name="gyr.parquet")


def test_flat_line_needs_another_axis_moving_and_spares_exact_zeros():
    values = np.random.default_rng(0).normal(0.0, 0.01, (300, 3))
    values[:, 0] = 1.0  # held, but the other axes only carry noise (a sensor at rest)
    assert faults.flatline_problems(values, "acc", "a", ("x", "y", "z")) == []
    values[:, 1] += np.linspace(0.0, 5.0, 300)  # now another axis moves
    (problem,) = faults.flatline_problems(values, "acc", "a", ("x", "y", "z"))
    assert problem.startswith("a (x): flat-lined: holds 1 for 300 samples from row 1")
    values[:, 0] = 0.0  # an axis exactly perpendicular to a noise-free planar motion reads exactly 0
    assert faults.flatline_problems(values, "acc", "a", ("x", "y", "z")) == []


# --------------------------------------------------------------------------------------
# clipping and saturation
# --------------------------------------------------------------------------------------


def swinging():
    """A fast swing whose accelerometer reaches 2.7 g (median norm 2 g) and gyroscope 424 deg/s."""
    motion = hinge_swing([0, 1, 0], amplitude_deg=45.0, frequency_hz=1.5, duration_s=6.0, sampling_rate_hz=FS)
    rng = np.random.default_rng(5)
    acc, gyr = imu_signals(motion, lever_arm_m=(0.0, 0.0, 0.3), mounting=np.eye(3))
    return acc + rng.normal(0.0, 0.01, acc.shape), gyr + rng.normal(0.0, 0.002, gyr.shape)


def test_clipping_below_the_declared_range_is_counted(tmp_path):
    acc, gyr = swinging()
    assert faults.clipping(acc, "acc").runs == 0 and faults.clipping(gyr, "gyr").runs == 0
    level = 2.2 * G  # a ±2.2 g device declared ±16 g
    clipped = np.clip(acc, -level, level)
    found = faults.clipping(clipped, "acc")
    assert found.runs > 0 and found.level == pytest.approx(level)
    assert found.samples.sum() == np.count_nonzero((np.abs(clipped) == level).any(axis=1))
    # flagged while the clipped share is small (1 %, the accelerometer's saturation limit): one impact
    slow_acc, slow_gyr = signals(tilt_and_hold())
    impact = 5.0 * G * np.exp(-0.5 * ((np.arange(slow_acc.shape[0]) - 300) / 3.0) ** 2)
    few = slow_acc + impact[:, None] * np.array([0.0, 0.0, 1.0])
    few[:, 2] = np.minimum(few[:, 2], 2.5 * G)  # a ±2.5 g device
    rows = int(faults.clipping(few, "acc").samples.sum())
    assert 3 <= rows <= faults.MAX_SATURATED_FRACTION * few.shape[0]
    row = load(tmp_path, few, slow_gyr).faults.iloc[0]
    assert (row["acc_clipped_runs"], row["acc_clipped_samples"], row["flagged"]) == (1, rows, True)
    # ... an error beyond it
    with pytest.raises(StudyError, match=r"sensor 'imu': accelerometer clipped: \d+ run\(s\) of 3 or more samples at "
                                         r"one extreme value \(up to 2\.2 g, below the declared range\)"):
        load(tmp_path, clipped, gyr, name="clipped.parquet")


def test_clipping_needs_a_run_at_a_large_extreme():
    values = np.zeros((50, 3))
    values[:, 0] = np.linspace(-1.0, 1.0, 50)
    values[20:22, 0] = 3.0 * G  # 2 samples at the maximum: a quantised slow peak, not clipping
    assert faults.clipping(values, "acc").runs == 0
    values[20:23, 0] = 3.0 * G
    assert faults.clipping(values, "acc").runs == 1
    values[20:23, 0] = 1.5 * G  # held at the maximum, but no accelerometer range is that small
    assert faults.clipping(values, "acc").runs == 0


def test_held_runs_of_a_stack_are_each_sensors_own():
    # (S, N, 3) at once: rows 3 * sensor + axis, the runs and extremes of each sensor alone; a repeated
    # infinite value is no held run (its step is NaN), a repeated finite one is
    rng = np.random.default_rng(4)
    stack = rng.normal(0.0, 1.0, (3, 40, 3))
    stack[0, 5:12, 1] = 4.0 * G  # a run at the channel's maximum: extreme
    stack[1, 0:6, 2] = 0.25  # a run inside the channel's range: not extreme
    stack[2, 10:20, 0] = np.inf
    with np.errstate(invalid="ignore"):  # inf - inf
        found, extreme = faults._held_runs_stacked(stack, 3, "acc")
        singles = [faults._held_runs(stack[sensor], 3, "acc") for sensor in range(3)]
    np.testing.assert_array_equal(found, [[1, 5, 12], [5, 0, 6]])
    np.testing.assert_array_equal(extreme, [True, False])
    for sensor, (own, own_extreme) in enumerate(singles):
        mine = found[:, 0] // 3 == sensor
        np.testing.assert_array_equal(own[:, 0], found[mine, 0] % 3)
        np.testing.assert_array_equal(own[:, 1:], found[mine, 1:])
        np.testing.assert_array_equal(own_extreme, extreme[mine])


def test_gyroscope_clipped_at_its_true_range(tmp_path):
    acc, gyr = swinging()
    level = np.deg2rad(400.0)  # a ±400 deg/s device declared ±2000
    clipped = np.clip(gyr, -level, level)
    found = faults.clipping(clipped, "gyr")
    assert found.runs > 0 and np.rad2deg(found.level) == pytest.approx(400.0)
    share = found.samples.mean()
    row = load(tmp_path, acc, clipped).faults.iloc[0]  # 25 % allowed for the gyroscope
    assert share <= faults.MAX_GYR_SATURATED_FRACTION and row["gyr_clipped_samples"] == found.samples.sum()


# --------------------------------------------------------------------------------------
# dropped samples
# --------------------------------------------------------------------------------------


def test_time_gaps_count_the_missing_samples():
    time_s = np.arange(1000) / FS
    kept = np.delete(time_s, np.r_[100:105, 500])  # a burst of 5 and a single dropped sample
    gaps = faults.time_gaps(kept, FS)
    assert (gaps.gaps, gaps.missing_samples, gaps.first_row) == (2, 6, 100)
    assert gaps.longest_s == pytest.approx(0.06)
    assert faults.time_gaps(time_s, FS).gaps == 0
    jitter = time_s + np.random.default_rng(0).uniform(-0.2, 0.2, time_s.size) / FS  # ±20 % of a period
    assert faults.time_gaps(jitter, FS).gaps == 0


def test_loader_flags_gaps_and_refuses_too_many(tmp_path, tilted):
    acc, gyr = tilted
    time_s = np.arange(acc.shape[0]) / FS
    keep = np.ones(acc.shape[0], dtype=bool)
    keep[300:305] = False  # 5 of 900: flagged
    row = load(tmp_path, acc[keep], gyr[keep], time_s=time_s[keep]).faults.iloc[0]
    assert (row["dropped_gaps"], row["dropped_samples"], row["flagged"]) == (1, 5, True)
    keep[600:620] = False  # 25 of 900 (2.8 %): an error
    with pytest.raises(StudyError, match=r"column 'time_s': 25 of 900 samples missing \(2\.78% > 1% allowed\) in 2 "
                                         r"gap\(s\).* the first before row 301 \(time_s=3\.05\)"):
        load(tmp_path, acc[keep], gyr[keep], time_s=time_s[keep], name="gaps.parquet")


def test_flag_notes_name_each_flagged_sensor_in_the_users_terms(tmp_path, tilted):
    acc, gyr = tilted
    time_s = np.arange(acc.shape[0]) / FS
    keep = np.ones(acc.shape[0], dtype=bool)
    clean = load(tmp_path, acc, gyr, name="clean.parquet")
    assert faults.flag_notes(clean.faults) == []  # nothing flagged, nothing said
    keep[300:305] = False
    gapped = load(tmp_path, acc[keep], gyr[keep], time_s=time_s[keep], name="gapped.parquet")
    (note,) = faults.flag_notes(gapped.faults)
    assert note.startswith("sensor 'imu': 1 dropped-sample gap(s) (5 samples missing, the longest 0.06 s)")


def test_recording_copies_keep_their_flags(tmp_path, tilted):
    recording = load(tmp_path, *tilted)
    copy = recording._fresh_copy()
    copy.faults.loc[0, "flagged"] = True
    assert not recording.faults.loc[0, "flagged"]


def test_the_automatic_pipeline_runs_the_array_checks(tilted):
    from analysis.errors import CalibrationError
    from analysis.method.auto import find_candidates

    acc, gyr = (a.copy() for a in tilted)
    assert find_candidates(acc, gyr, FS, recording="T1").recording == "T1"
    acc[250:250 + faults.FLATLINE_MIN_SAMPLES, 1] = acc[250, 1]
    with pytest.raises(CalibrationError, match=r"T1: acc \(axis y\): flat-lined"):
        find_candidates(acc, gyr, FS, recording="T1")
