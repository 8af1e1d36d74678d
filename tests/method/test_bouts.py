"""Tests for analysis.method.bouts: calibration bouts found in unlabelled recordings.

Known bouts come from the simulated cohort (T0 quiet stance, T3 sit-to-stand, T6 walking
with still periods before and after) and from constructed motions (a 180-degree turn
between two simulated walks, hinge and cone motions for the gating).
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from analysis.method import bouts as B
from analysis.method.calibration import estimate_vertical
from analysis.simulate.cohort import SimulationOptions, make_subject, simulate_recording, subject_table
from analysis.simulate.protocol import STILL_AFTER_S, STILL_BEFORE_S
from analysis.simulate.rigid import GRAVITY_WORLD_M_S2, SegmentMotion, imu_signals
from analysis.simulate.trajectory import smoothstep

OPTIONS = SimulationOptions(n_subjects=1, repetitions=1)
FS = OPTIONS.sampling_rate_hz
E_Z = np.array([0.0, 0.0, 1.0])  # world down


@cache
def _subject():
    return make_subject(subject_table(OPTIONS)[0], 0, OPTIONS)


@cache
def _recording(test: str, repetition: int = 1):
    columns, plan, _ = simulate_recording(_subject(), test, repetition, OPTIONS)
    return columns, plan


def sensor(test: str, sensor_id: str, repetition: int = 1):
    """(acc, gyr, plan) of one simulated sensor."""
    columns, plan = _recording(test, repetition)
    acc = np.column_stack([columns[f"{sensor_id}.acc_{axis}"] for axis in "xyz"])
    gyr = np.column_stack([columns[f"{sensor_id}.gyr_{axis}"] for axis in "xyz"])
    return acc, gyr, plan


def frame_with_down(down: np.ndarray) -> np.ndarray:
    """A sensor-to-world rotation whose world z (down) is ``down`` in the sensor frame."""
    down = down / np.linalg.norm(down)
    helper = np.array([1.0, 0.0, 0.0]) if abs(down[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    first = np.cross(down, helper)
    first /= np.linalg.norm(first)
    matrix = np.vstack([first, np.cross(down, first), down])  # rows: world axes in the sensor frame
    assert np.linalg.det(matrix) > 0
    return matrix


def turn_signals(down, gyr_bias, *, angle_rad=np.pi, duration_s=2.0, bounce_m_s2=1.5, seed=0):
    """A rigid sensor turning about the vertical by ``angle_rad`` (to the right for > 0)
    over ``duration_s`` (quintic profile: mean rate angle/duration, e.g. pi/2 rad/s),
    bouncing vertically at 2 Hz; exact gyroscope, device-like noise."""
    n = int(round(duration_s * FS))
    time_s = np.arange(n) / FS
    heading = smoothstep(time_s, 0.0, duration_s)
    orientation = Rotation.from_rotvec(angle_rad * heading.value[:, None] * E_Z) * Rotation.from_matrix(
        frame_with_down(np.asarray(down, dtype=float))
    )
    bounce = bounce_m_s2 * np.sin(2.0 * np.pi * 2.0 * time_s)
    motion = SegmentMotion(
        time_s, orientation, angle_rad * heading.rate[:, None] * E_Z, angle_rad * heading.accel[:, None] * E_Z,
        bounce[:, None] * E_Z,
    )
    acc, gyr = imu_signals(motion, lever_arm_m=np.zeros(3), mounting=np.eye(3))
    rng = np.random.default_rng(seed)
    return acc + rng.normal(0.0, 0.012, acc.shape), gyr + gyr_bias + rng.normal(0.0, 0.0017, gyr.shape)


@cache
def walk_turn_walk(sensor_id: str):
    """Walk (T6 r1 up to the end of its ramp-down), a 180-deg turn, walk (T6 r2 from its
    ramp-up): the activity never stops, only the turn separates the two walks.
    Returns (acc, gyr, turn_start, turn_stop)."""
    acc1, gyr1, plan1 = sensor("T6", sensor_id, 1)
    acc2, gyr2, _ = sensor("T6", sensor_id, 2)
    cut1 = int(round((plan1.duration_s - STILL_AFTER_S) * FS))
    cut2 = int(round(STILL_BEFORE_S * FS))
    still = slice(0, int(STILL_BEFORE_S * FS) - 10)
    acc_t, gyr_t = turn_signals(-acc1[still].mean(axis=0), np.median(gyr1[still], axis=0))
    acc = np.vstack([acc1[:cut1], acc_t, acc2[cut2:]])
    gyr = np.vstack([gyr1[:cut1], gyr_t, gyr2[cut2:]])
    return acc, gyr, cut1, cut1 + acc_t.shape[0]


def hinge_and_roll(*, pitch_deg: float, roll_deg: float, duration_s: float = 6.0):
    """Zero-lever-arm sensor: pitch about world y at 0.5 Hz times roll about x at 0.7 Hz.

    ``R = Ry(p) Rx(r)``: ``ω_world = p' e_y + Ry(p) r' e_x``; the sensor frame is the world
    frame at rest, so the down vertical is +z."""
    time_s = np.arange(int(round(duration_s * FS))) / FS
    pitch = np.radians(pitch_deg) * np.sin(2 * np.pi * 0.5 * time_s)
    pitch_rate = np.radians(pitch_deg) * 2 * np.pi * 0.5 * np.cos(2 * np.pi * 0.5 * time_s)
    roll = np.radians(roll_deg) * np.sin(2 * np.pi * 0.7 * time_s)
    roll_rate = np.radians(roll_deg) * 2 * np.pi * 0.7 * np.cos(2 * np.pi * 0.7 * time_s)
    ry = Rotation.from_rotvec(pitch[:, None] * np.array([0.0, 1.0, 0.0]))
    orientation = ry * Rotation.from_rotvec(roll[:, None] * np.array([1.0, 0.0, 0.0]))
    omega = pitch_rate[:, None] * np.array([0.0, 1.0, 0.0]) + ry.apply(roll_rate[:, None] * np.array([1.0, 0.0, 0.0]))
    zeros = np.zeros_like(omega)
    motion = SegmentMotion(time_s, orientation, omega, zeros, zeros)
    return imu_signals(motion, lever_arm_m=np.zeros(3), mounting=np.eye(3))


# --------------------------------------------------------------------------- the bout


def test_bout_is_frozen_validated_and_read_only():
    bout = B.Bout("walking", 10, 30, 0.1, 0.3, {"n_steps": np.float64(4.0), "vertical": np.array([0, 0, 1.0])}, "r")
    assert bout.duration_s == pytest.approx(0.2)
    assert bout.n_samples == 20 and bout.slice == slice(10, 30)
    assert type(bout.figures["n_steps"]) is float and bout.figures["vertical"] == (0.0, 0.0, 1.0)
    with pytest.raises(TypeError):
        bout.figures["n_steps"] = 5.0
    with pytest.raises(AttributeError):
        bout.start = 3
    assert bout.with_figures(extra=1).figures["extra"] == 1 and "extra" not in bout.figures
    with pytest.raises(ValueError, match="kind"):
        B.Bout("running", 0, 1, 0.0, 0.01)
    with pytest.raises(ValueError, match="start < stop"):
        B.Bout("walking", 5, 5, 0.05, 0.05)


# --------------------------------------------------------------------------- attitude and vertical


def test_attitude_integrates_a_constant_rate_exactly():
    rate = np.array([0.3, -1.1, 0.7])
    n = 500
    attitude = B.attitude(np.tile(rate, (n, 1)), FS)
    expected = Rotation.from_rotvec(np.arange(n)[:, None] / FS * rate)
    assert (attitude.inv() * expected).magnitude().max() < 1e-9


def test_vertical_rate_is_positive_for_a_right_turn_about_the_down_axis():
    # sensor tilted arbitrarily on the body; the body turns right (about +z down) at 0.8 rad/s
    n = 400
    mounting = Rotation.from_euler("xyz", [30.0, -50.0, 120.0], degrees=True)
    orientation = Rotation.from_rotvec(0.8 * np.arange(n)[:, None] / FS * E_Z) * mounting
    motion = SegmentMotion(np.arange(n) / FS, orientation, np.tile(0.8 * E_Z, (n, 1)), np.zeros((n, 3)),
                           np.zeros((n, 3)))
    acc, gyr = imu_signals(motion, lever_arm_m=np.zeros(3), mounting=np.eye(3))
    for method in ("gyro-aided", "low-pass"):
        down = B.gravity_direction(acc, gyr, FS, method=method)
        np.testing.assert_allclose(down, orientation.inv().apply(E_Z), atol=1e-9)
        np.testing.assert_allclose(B.vertical_rate(gyr, acc, FS, method=method), 0.8, atol=1e-9)
    change = B.heading_change(acc, gyr, FS)
    assert change[200] == pytest.approx(np.degrees(0.8 * 2.0), abs=0.5)  # 2 s window, right turn > 0


def test_gyro_aided_vertical_follows_a_swinging_foot_and_the_heading_does_not_drift():
    acc, gyr, _ = sensor("T6", "fb_foot_r")
    yaw_integral_deg = np.degrees(np.cumsum(B.vertical_rate(gyr, acc, FS)) / FS)
    change = B.heading_change(acc, gyr, FS)
    # coning of the swing: the integrated yaw rate drifts although the walk is straight
    assert abs(yaw_integral_deg[-1]) > 40.0
    assert np.abs(change).max() < 15.0 < B.TURN_MIN_HEADING_CHANGE_DEG


# --------------------------------------------------------------------------- quiet stance


@pytest.mark.parametrize("sensor_id", ["fb_waist", "fb_shank_r", "fb_chest"])
def test_quiet_stance_recording_is_one_quiet_bout(sensor_id):
    acc, gyr, plan = sensor("T0", sensor_id)
    bouts = B.quiet_stance_windows(acc, gyr, FS)
    assert len(bouts) == 1
    (bout,) = bouts
    assert (bout.kind, bout.start, bout.stop) == ("quiet_stance", 0, acc.shape[0])
    assert bout.stop_s == pytest.approx(plan.duration_s)
    np.testing.assert_allclose(bout.figures["vertical"], estimate_vertical(acc, estimator="geometric_median"),
                               atol=1e-9)
    assert np.degrees(np.arccos(bout.figures["vertical"] @ estimate_vertical(acc))) < 0.1  # the paper's median
    assert bout.figures["acc_norm_sd_m_s2"] < B.QUIET_MAX_ACC_SD_M_S2
    assert "quiet stance" in bout.rule and f"{B.QUIET_MAX_ACC_SD_M_S2:g} m/s^2" in bout.rule


@pytest.mark.parametrize("sensor_id", ["fb_waist", "fb_shank_r", "fb_chest"])
def test_quiet_windows_of_a_walking_trial_lie_in_its_still_parts(sensor_id):
    acc, gyr, plan = sensor("T6", sensor_id)
    bouts = B.quiet_stance_windows(acc, gyr, FS, window_s=1.0, order="time")
    slack = 0.3  # the gait ramps up from rest smoothly
    before = [b for b in bouts if b.stop_s <= STILL_BEFORE_S + slack]
    after = [b for b in bouts if b.start_s >= plan.duration_s - STILL_AFTER_S - slack]
    assert len(before) == 1 and len(after) == 1 and len(bouts) == 2
    assert before[0].start == 0 and after[0].stop == acc.shape[0]


def test_quiet_stance_reference_vertical_and_ordering():
    acc, gyr, _ = sensor("T0", "fb_waist")
    vertical = estimate_vertical(acc)
    assert len(B.quiet_stance_windows(acc, gyr, FS, reference_vertical=vertical)) == 1
    across = np.cross(vertical, [1.0, 0.0, 0.0]) + np.cross(vertical, [0.0, 1.0, 0.0])
    lying = Rotation.from_rotvec(np.pi / 2 * across / np.linalg.norm(across)).as_matrix()  # tipped by 90 deg
    assert B.quiet_stance_windows(acc @ lying.T, gyr @ lying.T, FS, reference_vertical=vertical) == []
    # two still stretches of different quality, separated by a shake
    rng = np.random.default_rng(3)
    quiet, noisy = acc[:600], acc[600:1200] + rng.normal(0.0, 0.04, (600, 3))
    shake = acc[:300] + np.sin(np.arange(300) / FS * 2 * np.pi * 2.0)[:, None] * np.array([3.0, 0.0, 0.0])
    acc2 = np.vstack([noisy, shake, quiet])
    gyr2 = np.vstack([gyr[:600], gyr[:300], gyr[:600]])
    by_stillness = B.quiet_stance_windows(acc2, gyr2, FS)
    by_time = B.quiet_stance_windows(acc2, gyr2, FS, order="time")
    assert len(by_time) == 2 and by_time[0].start == 0 and by_stillness[0].start > 600
    assert [b.start for b in by_stillness] == [b.start for b in by_time][::-1]
    assert len(B.quiet_stance_windows(acc2, gyr2, FS, max_count=1)) == 1


# --------------------------------------------------------------------------- walking


@pytest.mark.parametrize("sensor_id", ["fb_waist", "fb_shank_r", "fb_chest", "fb_foot_r"])
def test_walking_bout_covers_the_simulated_walk(sensor_id):
    acc, gyr, plan = sensor("T6", sensor_id)
    bouts = B.walking_bouts(acc, gyr, FS, include_rejected=True, include_turns=True)
    assert [b.kind for b in bouts] == ["walking"]
    (walk,) = bouts
    assert walk.accepted is None and walk.reason == ""
    assert abs(walk.start_s - STILL_BEFORE_S) < 1.0
    assert abs(walk.stop_s - (plan.duration_s - STILL_AFTER_S)) < 1.0
    stride_s = plan.description["stride_period_s"]
    assert walk.figures["stride_period_s"] == pytest.approx(stride_s, rel=0.03)
    assert walk.figures["step_frequency_hz"] == pytest.approx(2.0 / stride_s, rel=0.03)
    assert walk.figures["n_steps"] == pytest.approx(2.0 * walk.duration_s / stride_s, rel=0.05)
    assert abs(walk.figures["heading_change_deg"]) < 12.0
    assert walk.figures["max_window_heading_change_deg"] < B.TURN_MIN_HEADING_CHANGE_DEG
    assert "walking" in walk.rule and "deg" in walk.rule


def test_no_walking_in_quiet_stance_or_sit_to_stand():
    for test in ("T0", "T3"):
        acc, gyr, _ = sensor(test, "fb_waist")
        assert B.walking_bouts(acc, gyr, FS, include_rejected=True, include_turns=True) == []


@pytest.mark.parametrize("sensor_id", ["fb_waist", "fb_shank_r", "fb_foot_r"])
def test_a_turn_splits_walking_into_two_straight_bouts(sensor_id):
    acc, gyr, turn_start, turn_stop = walk_turn_walk(sensor_id)
    bouts = B.walking_bouts(acc, gyr, FS, include_rejected=True, include_turns=True)
    assert [b.kind for b in bouts] == ["walking", "turn", "walking"]
    first, turn, second = bouts
    assert turn.accepted is False and "turn" in turn.reason
    assert 150.0 < turn.figures["heading_change_deg"] < 200.0  # to the right, about 180
    assert turn.start <= turn_start and turn.stop >= turn_stop  # the turn is excluded entirely
    margin = round(B.TURN_MARGIN_S * FS)
    assert first.stop <= turn.start - margin and second.start >= turn.stop + margin
    for walk in (first, second):
        assert walk.accepted is None
        assert abs(walk.figures["heading_change_deg"]) < 10.0
        assert walk.figures["n_steps"] >= 8
    assert B.turns(acc, gyr, FS) == [turn]
    # the activity is continuous: without the turn split it is one walk, not straight
    (joined,) = B.walking_bouts(acc, gyr, FS, include_rejected=True, turn_heading_change_deg=1e9)
    assert joined.start < turn_start and joined.stop > turn_stop
    assert joined.accepted is False and "not straight" in joined.reason
    assert abs(joined.figures["heading_change_deg"]) > 150.0


# --------------------------------------------------------------------------- sit-to-stand


@pytest.mark.parametrize("repetition", [1, 2, 3])
@pytest.mark.parametrize("sensor_id", ["fb_chest", "fb_waist"])
def test_one_transition_pair_per_sit_to_stand_repetition(sensor_id, repetition):
    acc, gyr, plan = sensor("T3", sensor_id, repetition)
    transitions = B.sit_to_stand_transitions(acc, gyr, FS)
    assert [b.kind for b in transitions] == ["sit_to_stand", "stand_to_sit"]
    rise, sit = transitions
    assert rise.stop <= sit.start + 1
    assert rise.start_s > STILL_BEFORE_S - 0.5 and sit.stop_s < plan.duration_s - STILL_AFTER_S + 0.5
    for bout in transitions:
        assert B.STS_DURATION_RANGE_S[0] <= bout.duration_s <= B.STS_DURATION_RANGE_S[1]
        assert bout.figures["tilt_excursion_deg"] >= B.STS_MIN_TILT_DEG
        assert "heuristic" in bout.rule
    assert rise.figures["vertical_displacement_m"] > B.STS_MIN_RISE_M
    assert sit.figures["vertical_displacement_m"] < -B.STS_MIN_RISE_M


def test_no_transitions_in_quiet_stance_or_walking():
    for test, sensor_id in (("T0", "fb_chest"), ("T6", "fb_chest"), ("T6", "fb_waist")):
        acc, gyr, _ = sensor(test, sensor_id)
        assert B.sit_to_stand_transitions(acc, gyr, FS) == []


# --------------------------------------------------------------------------- mounting invariance


@cache
def _mixed_recording():
    """Quiet stance, sit-to-stand, walk-turn-walk of the waist sensor, concatenated."""
    parts = [sensor("T0", "fb_waist")[:2], sensor("T3", "fb_waist")[:2], walk_turn_walk("fb_waist")[:2]]
    return np.vstack([p[0] for p in parts]), np.vstack([p[1] for p in parts])


def _scalar_figures(bout):
    return {k: v for k, v in bout.figures.items() if isinstance(v, float)}


@settings(max_examples=20, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4).filter(lambda q: np.linalg.norm(q) > 0.1))
def test_bouts_do_not_depend_on_the_sensor_mounting(quaternion):
    acc, gyr = _mixed_recording()
    rotation = Rotation.from_quat(quaternion).as_matrix()
    reference = B.find_bouts(acc, gyr, FS)
    rotated = B.find_bouts(acc @ rotation.T, gyr @ rotation.T, FS)
    assert [(b.kind, b.start, b.stop) for b in rotated] == [(b.kind, b.start, b.stop) for b in reference]
    kinds = {b.kind for b in reference}
    assert {"quiet_stance", "sit_to_stand", "stand_to_sit", "walking", "turn"} <= kinds
    for one, other in zip(reference, rotated):
        expected = _scalar_figures(one)
        assert _scalar_figures(other) == pytest.approx(expected, rel=1e-6, abs=1e-6)
        if one.kind == "quiet_stance":
            np.testing.assert_allclose(other.figures["vertical"], rotation @ one.figures["vertical"], atol=1e-9)


# --------------------------------------------------------------------------- gating


def wobble(*, tilt_deg: float = 30.0, frequency_hz: float = 0.5, duration_s: float = 6.0):
    """Zero-lever-arm sensor tilted by ``tilt_deg`` about a horizontal axis that circles
    the vertical (precession): its gravity direction traces a cone, no plane is preferred.
    The angular velocity is from central differences of the orientation (a test input)."""
    time_s = np.arange(int(round(duration_s * FS)) + 2) / FS - 1.0 / FS
    azimuth = 2 * np.pi * frequency_hz * time_s
    axes = np.column_stack([np.cos(azimuth), np.sin(azimuth), np.zeros_like(azimuth)])
    orientation = Rotation.from_rotvec(np.radians(tilt_deg) * axes)
    omega = (orientation[2:] * orientation[:-2].inv()).as_rotvec() * FS / 2.0  # world frame
    zeros = np.zeros_like(omega)
    motion = SegmentMotion(time_s[1:-1], orientation[1:-1], omega, zeros, zeros)
    return imu_signals(motion, lever_arm_m=np.zeros(3), mounting=np.eye(3))


def _motion_bout(acc):
    return B.Bout("walking", 0, acc.shape[0], 0.0, acc.shape[0] / FS, {}, "constructed")


def test_gate_accepts_a_planar_hinge_motion():
    acc, gyr = hinge_and_roll(pitch_deg=40.0, roll_deg=0.0)
    gated = B.gate(_motion_bout(acc), acc, gyr, FS, E_Z)
    assert gated.accepted is True and gated.reason == ""
    assert gated.figures["sagittal_fraction"] > 0.99 and gated.figures["meets_requirements"] is True
    matrix = np.reshape(gated.figures["calibration_matrix"], (3, 3))
    np.testing.assert_allclose(np.abs(matrix @ np.array([0.0, 1.0, 0.0])), [0.0, 1.0, 0.0], atol=1e-6)


def test_gate_rejects_a_motion_that_is_not_planar_naming_the_requirement():
    acc, gyr = hinge_and_roll(pitch_deg=40.0, roll_deg=25.0)
    gated = B.gate(_motion_bout(acc), acc, gyr, FS, E_Z)
    assert gated.accepted is False
    assert gated.figures["sagittal_fraction"] < 0.8 and gated.figures["meets_sagittal"] is False
    assert "sagittal_fraction" in gated.reason and "requirement 1" in gated.reason
    # the requirement can be waived
    waived = B.gate(_motion_bout(acc), acc, gyr, FS, E_Z, requirements=("range_of_motion",))
    assert waived.accepted is True
    # a cone: no plane at all, the calibration itself refuses
    acc, gyr = wobble()
    refused = B.gate(_motion_bout(acc), acc, gyr, FS, E_Z)
    assert refused.accepted is False and refused.reason.startswith("calibration failed")
    assert "plane" in refused.reason


def test_gate_keeps_a_turn_rejected_and_walking_shank_bout_accepted():
    acc, gyr, turn_start, turn_stop = walk_turn_walk("fb_shank_r")
    vertical = estimate_vertical(acc[:100])
    bouts = B.walking_bouts(acc, gyr, FS, include_turns=True)
    gated = [B.gate(b, acc, gyr, FS, vertical) for b in bouts]
    assert [g.kind for g in gated] == ["walking", "turn", "walking"]
    assert gated[0].accepted is True and gated[2].accepted is True
    assert gated[1].accepted is False and gated[1].reason.startswith("turn")
    assert gated[0].figures["n_steps"] == bouts[0].figures["n_steps"]  # detection figures kept


def test_bout_table_is_tidy():
    acc, gyr, _ = sensor("T6", "fb_shank_r")
    bouts = B.find_bouts(acc, gyr, FS, quiet_window_s=1.0)
    vertical = np.array(bouts[0].figures["vertical"])
    gated = [B.gate(b, acc, gyr, FS, vertical) if b.kind == "walking" else b for b in bouts]
    table = B.bout_table(gated)
    assert isinstance(table, pd.DataFrame) and len(table) == len(gated) == 3
    assert list(table.columns[:9]) == ["kind", "start", "stop", "start_s", "stop_s", "duration_s",
                                       "accepted", "reason", "rule"]
    assert list(table["kind"]) == ["quiet_stance", "walking", "quiet_stance"]
    assert {"vertical_x", "vertical_y", "vertical_z", "n_steps", "heading_change_deg",
            "sagittal_fraction", "calibration_matrix_8"} <= set(table.columns)
    np.testing.assert_allclose(table["duration_s"], table["stop_s"] - table["start_s"])
    walking = table[table["kind"] == "walking"].iloc[0]
    assert walking["accepted"] == True and np.isnan(table["n_steps"].iloc[0])  # noqa: E712
    assert list(B.bout_table([]).columns[:3]) == ["kind", "start", "stop"]


def test_invalid_input_is_refused():
    acc, gyr, _ = sensor("T0", "fb_waist")
    with pytest.raises(ValueError, match="same shape"):
        B.walking_bouts(acc, gyr[:-1], FS)
    with pytest.raises(ValueError, match="sampling_rate_hz"):
        B.turns(acc, gyr, 0.0)
    bad = acc.copy()
    bad[5, 1] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        B.quiet_stance_windows(bad, gyr, FS)
    with pytest.raises(ValueError, match="order"):
        B.quiet_stance_windows(acc, gyr, FS, order="random")
    with pytest.raises(ValueError, match="requirements"):
        B.gate_calibration(B.Bout("walking", 0, 10, 0.0, 0.1), None, requirements=("speed",))
    assert np.allclose(GRAVITY_WORLD_M_S2, 9.80665 * E_Z)
