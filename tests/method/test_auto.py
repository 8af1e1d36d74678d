"""Tests for analysis.method.auto: one sensor calibrated from unlabelled recordings.

Known answers: in the ``.sagittal()`` simulated cohort every segment moves in planes parallel
to the body's sagittal plane and the sensors are rigid, so the paper's method recovers the
true ``0_iR`` exactly; the only residual is the quiet-stance vertical (postural sway, in the
sagittal plane, a few hundredths of a degree), hence :data:`TOLERANCE_DEG`.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from analysis.errors import InputError
from analysis.method import auto as A
from analysis.method.rotations import angle_between
from analysis.simulate.cohort import (
    SimulationOptions,
    make_subject,
    simulate_recording,
    subject_table,
    true_calibrations,
)

FS = 100.0
#: The sagittal cohort's residual: the sway of the quiet-stance vertical (measured 0.03 deg).
TOLERANCE_DEG = 0.1


@cache
def _cohort(kind: str):
    options = SimulationOptions(n_subjects=1, repetitions=1)
    options = options.sagittal() if kind == "sagittal" else options
    subject = make_subject(subject_table(options)[0], 0, options)
    return subject, options, true_calibrations(subject, options)[0]


@cache
def _columns(kind: str, test: str):
    subject, options, _ = _cohort(kind)
    return simulate_recording(subject, test, 1, options)[0]


def signals(kind: str, sensor_id: str, *tests: str):
    """(acc, gyr) of one sensor, the tests' recordings one after the other (one unlabelled recording)."""
    parts = [_columns(kind, t) for t in tests]
    acc = np.concatenate([np.column_stack([c[f"{sensor_id}.acc_{a}"] for a in "xyz"]) for c in parts])
    gyr = np.concatenate([np.column_stack([c[f"{sensor_id}.gyr_{a}"] for a in "xyz"]) for c in parts])
    return acc, gyr


def truth(kind: str, sensor_id: str) -> np.ndarray:
    table = _cohort(kind)[2]
    row = table[table.sensor_id == sensor_id].iloc[0]
    return row[[f"r{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3)]].to_numpy(float).reshape(3, 3)


@pytest.mark.parametrize("sensor_id, segment, tests, kind", [
    ("fb_shank_r", "shank", ("T0", "T6"), "stride"),
    ("lat_thigh_l", "thigh", ("T0", "T6"), "stride"),
    ("lat_waist", "waist", ("T0", "T3"), "transition"),
    ("fb_chest", "chest", ("T0", "T3"), "transition"),
])
def test_known_mounting_is_recovered_with_the_segment_sign_rule(sensor_id, segment, tests, kind):
    acc, gyr = signals("sagittal", sensor_id, *tests)
    result = A.calibrate_recording(acc, gyr, FS, segment=segment)
    assert result.status == "calibrated", result.reason
    assert result.calibration.sign_resolved and result.calibration.sign_rule in ("forward_swing", "forward_lean")
    assert angle_between(result.matrix, truth("sagittal", sensor_id)) < TOLERANCE_DEG
    used = result.used
    assert len(used) >= 1
    assert set(used["kind"]) <= ({"stride"} if kind == "stride" else set(A.TRANSITION_KINDS))
    assert (result.units["role"] == "vertical").any()


def test_a_hint_and_the_rule_agree():
    acc, gyr = signals("sagittal", "fb_shank_r", "T0", "T6")
    ruled = A.calibrate_recording(acc, gyr, FS, segment="shank")
    hinted = A.calibrate_recording(acc, gyr, FS, right_axis=-ruled.matrix[1])  # the wrong way round
    assert hinted.calibrated and hinted.sign_note == "right_axis hint"
    # a hint follows the caller: the opposite hint gives the opposite medial-lateral axis
    np.testing.assert_allclose(hinted.matrix[1], -ruled.matrix[1], atol=1e-9)
    np.testing.assert_allclose(hinted.matrix[2], ruled.matrix[2], atol=1e-12)


def test_without_hint_or_rule_the_sign_is_unresolved_not_guessed():
    acc, gyr = signals("sagittal", "fb_head", "T0", "T3")
    result = A.calibrate_recording(acc, gyr, FS, segment="head")
    assert result.calibrated
    assert not result.calibration.sign_resolved and result.calibration.sign_rule == "none"
    assert result.sign_note.startswith("unresolved") and "head" in result.sign_note
    # the plane is right: only the sign of x0 and y0 is open
    flipped = np.diag([-1.0, -1.0, 1.0]) @ result.matrix
    error = min(angle_between(result.matrix, truth("sagittal", "fb_head")),
                angle_between(flipped, truth("sagittal", "fb_head")))
    assert error < TOLERANCE_DEG


def test_a_recording_without_motion_is_refused_with_the_reason():
    acc, gyr = signals("sagittal", "fb_shank_r", "T0")
    result = A.calibrate_recording(acc, gyr, FS, segment="shank")
    assert result.status == "refused" and result.matrix is None
    assert "no candidate motion" in result.reason
    assert list(result.units["kind"]) == ["quiet_stance"] and result.vertical is not None


def test_without_quiet_stance_it_is_refused_with_the_reason():
    acc, gyr = signals("sagittal", "fb_shank_r", "T6")  # 1.5 s still at each end: shorter than a window
    result = A.calibrate_recording(acc, gyr, FS, segment="shank")
    assert result.status == "refused" and "no quiet stance" in result.reason
    motion = result.units[result.units["role"] == "motion"]
    assert len(motion) >= 3 and (motion["reason"] == "not judged: no vertical").all()


def test_failing_strides_are_kept_with_their_reason_and_do_not_refuse_the_sensor():
    """The chest barely pitches in walking (a few degrees): its strides fail requirement 3,
    its sit-to-stand transitions pass."""
    acc, gyr = signals("full", "fb_chest", "T0", "T3", "T6")
    result = A.calibrate_recording(acc, gyr, FS, segment="chest")
    assert result.calibrated, result.reason
    strides = result.units[result.units["kind"] == "stride"]
    assert len(strides) >= 3
    assert not strides["accepted"].any()
    assert strides["reason"].str.contains("range_of_motion_deg=.* fails requirement 3").all()
    assert (strides["range_of_motion_deg"] < 30).all()
    assert set(result.used["kind"]) <= set(A.TRANSITION_KINDS)
    assert angle_between(result.matrix, truth("full", "fb_chest")) < 10.0  # the labelled T3's range


def test_an_uncertainty_over_the_limit_refuses_and_keeps_the_calibration():
    acc, gyr = signals("full", "fb_shank_r", "T0", "T6")
    loose = A.calibrate_recording(acc, gyr, FS, segment="shank")
    assert loose.calibrated and loose.uncertainty.total_deg > 0
    strict = A.calibrate_recording(acc, gyr, FS, segment="shank",
                                   options=A.AutoOptions(max_uncertainty_deg=loose.uncertainty.total_deg / 2))
    assert strict.status == "refused" and "exceeds" in strict.reason
    assert strict.calibration is not None and strict.matrix is None
    assert loose.uncertainty.n_units == loose.n_units == len(loose.used)


def test_a_given_vertical_is_used():
    acc, gyr = signals("sagittal", "fb_shank_r", "T6")
    result = A.calibrate_recording(acc, gyr, FS, segment="shank", vertical=truth("sagittal", "fb_shank_r")[2])
    assert result.calibrated
    assert angle_between(result.matrix, truth("sagittal", "fb_shank_r")) < TOLERANCE_DEG


def test_bad_input_names_the_argument():
    acc, gyr = signals("sagittal", "fb_shank_r", "T0")
    with pytest.raises(InputError, match="same shape"):
        A.calibrate_recording(acc, gyr[:-1], FS)
    with pytest.raises(InputError, match="right_axis"):
        A.calibrate_recording(acc, gyr, FS, right_axis=[0.0, 0.0, 0.0])
    with pytest.raises(InputError, match="requirements"):
        A.AutoOptions(requirements=("beauty",))
    with pytest.raises(InputError, match="max_uncertainty_deg"):
        A.AutoOptions(max_uncertainty_deg=-1.0)


# --- rule 6: the walking direction of a trunk sensor (off by default) ----------------------


def _trunk_strides(mounting: np.ndarray, n_strides: int = 6, fore_aft: float = 1.5, lateral: float = 0.6):
    """Specific force (sensor frame) of a trunk walking straight: fore-aft at twice, lateral at
    once the stride frequency, vertical bounce, gravity; body x forward, y right, z down."""
    t = np.arange(int(n_strides * 1.1 * FS)) / FS
    phase = 2 * np.pi * t / 1.1
    body = np.column_stack([fore_aft * np.sin(2 * phase), lateral * np.sin(phase + 0.3),
                            -9.81 + 1.0 * np.cos(2 * phase)])
    acc = body @ mounting  # rows of mounting: body axes in the sensor frame (d_body = R d_sensor)
    cut = np.linspace(0, len(t), n_strides + 1).astype(int)
    from analysis.method.travel import stride_harmonics
    return [stride_harmonics(acc[a:b]) for a, b in zip(cut[:-1], cut[1:])]


def test_walking_direction_recovers_a_known_mounting_and_its_sign_from_the_hint():
    from scipy.spatial.transform import Rotation
    mounting = Rotation.from_euler("zyx", [130.0, 20.0, -35.0], degrees=True).as_matrix()
    strides = _trunk_strides(mounting)
    found = A.walking_direction(mounting[2], strides, right_axis=mounting[1] + 0.3 * mounting[2])
    assert found.sign_resolved and found.sign_note.startswith("right_axis hint")
    np.testing.assert_allclose(found.forward, mounting[0], atol=1e-9)
    np.testing.assert_allclose(found.matrix, mounting, atol=1e-9)
    # fore-aft power all even, lateral all odd: the contrast is 1
    assert found.contrast == pytest.approx(1.0, abs=1e-9)
    # identical strides: no spread
    assert found.bound_deg == pytest.approx(0.0, abs=1e-4)  # arccos near 1: sqrt(eps) resolution
    # the opposite hint gives the opposite forward and right axes; no hint leaves the sign open
    flipped = A.walking_direction(mounting[2], strides, right_axis=-mounting[1])
    np.testing.assert_allclose(flipped.forward, -mounting[0], atol=1e-9)
    open_sign = A.walking_direction(mounting[2], strides, pendulum=False)
    assert not open_sign.sign_resolved and open_sign.sign_note.startswith("unresolved")
    assert abs(open_sign.forward @ mounting[0]) == pytest.approx(1.0, abs=1e-9)


def test_walking_direction_holds_when_lateral_sway_dominates():
    """A larger lateral sway (the old principal-variance premise failing) still gives the fore-aft axis."""
    mounting = np.eye(3)
    found = A.walking_direction(mounting[2], _trunk_strides(mounting, fore_aft=0.5, lateral=1.5))
    assert abs(found.forward @ mounting[0]) == pytest.approx(1.0, abs=1e-9)
    assert found.contrast == pytest.approx(1.0, abs=1e-9)


def test_walking_direction_with_noise_has_a_bound_that_covers_its_error():
    mounting = np.eye(3)
    rng = np.random.default_rng(4)
    strides = []
    from analysis.method.travel import stride_harmonics
    for _ in range(12):  # 12 strides, each with its own lateral leak into fore-aft
        t = np.arange(110) / FS
        leak = rng.normal(0, 0.15)
        ap = 1.5 * np.sin(4 * np.pi * t / 1.1)
        ml = 0.6 * np.sin(2 * np.pi * t / 1.1) + leak * ap
        strides.append(stride_harmonics(np.column_stack([ap, ml, -9.81 + 0 * t])))
    found = A.walking_direction(mounting[2], strides, right_axis=mounting[1])
    error = np.degrees(np.arccos(found.forward @ mounting[0]))
    assert 0 < error <= found.bound_deg < 15


def test_rule_6_is_off_by_default_and_flagged_when_on():
    acc, gyr = signals("sagittal", "lat_waist", "T0", "T6")
    hint = truth("sagittal", "lat_waist")[1]
    default = A.calibrate_recording(acc, gyr, FS, segment="waist", right_axis=hint)
    assert default.status == "refused" and default.method == A.METHOD_SAGITTAL and default.walking is None
    on = A.calibrate_recording(acc, gyr, FS, segment="waist", right_axis=hint,
                               options=A.AutoOptions(walking_direction=True))
    assert on.calibrated and on.method == A.METHOD_WALKING_DIRECTION and on.calibration is None
    assert on.as_row()["method"] == "walking direction" and on.sign_resolved
    # the sagittal cohort's trunk moves in its sagittal plane only: the axis is exact
    assert angle_between(on.matrix, truth("sagittal", "lat_waist")) < TOLERANCE_DEG
    assert (on.used["kind"] == "stride").all() and on.n_units == on.walking.n_units >= 3
    with pytest.raises(InputError, match="harmonics"):
        A.walking_direction([0, 0, 1], [])


def test_given_strides_are_units_and_are_checked():
    acc, gyr = signals("sagittal", "fb_shank_r", "T0", "T6")
    found = A.calibrate_recording(acc, gyr, FS, segment="shank")
    strides = [(int(r.start), int(r.stop)) for r in found.used.itertuples()]
    quiet = [b for b, _ in A.find_candidates(acc, gyr, FS).quiet]
    given = A.calibrate_recording(acc, gyr, FS, segment="shank", bouts=quiet, strides=strides)
    assert given.calibrated and given.n_units == len(strides)
    np.testing.assert_allclose(given.matrix, found.matrix, atol=1e-9)  # the same windows, the same answer
    with pytest.raises(InputError, match="stride .* not within"):
        A.calibrate_recording(acc, gyr, FS, strides=[(0, len(acc) + 1)])
