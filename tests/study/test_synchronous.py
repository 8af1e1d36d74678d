"""Tests for analysis.study.synchronous: bouts of one set of synchronous sensors shared."""

from __future__ import annotations

import numpy as np
import pytest

from analysis.layout import load_study
from analysis.method import bouts as bt
from analysis.method.auto import Candidates
from analysis.method.rotations import angle_between, vector_angle_deg
from analysis.simulate.cohort import SimulationOptions, generate_study
from analysis.study.auto import calibrate_study_auto
from analysis.study.synchronous import _activity_spans, borrow_quiet_stance, synchronous_candidates
from analysis.study.truth import read_true_calibrations

FRONTAL = ["fb_waist", "fb_chest", "fb_thigh_r", "fb_shank_r", "fb_foot_r"]


@pytest.fixture(scope="module")
def sagittal_study(tmp_path_factory):
    options = SimulationOptions(n_subjects=1, repetitions=2, tests=("T3", "T6")).sagittal()
    return generate_study(tmp_path_factory.mktemp("sync") / "sim", options)


def _bout(kind, start, stop, **figures):
    return bt.Bout(kind, start, stop, start / 100.0, stop / 100.0, figures, "test")


def test_activity_spans_merge_across_turn_margins_and_need_walking_or_a_turn():
    gap = int(2 * bt.TURN_MARGIN_S * 100)
    found = [_bout("rejected", 0, 100, candidate="walking"),  # periodic alone: leg swings, not walking
             _bout("turn", 300, 500), _bout("rejected", 500 + gap, 700, candidate="walking"),  # one activity
             _bout("rejected", 700 + gap + 1, 900, candidate="walking"),  # one sample too far: alone, dropped
             _bout("walking", 1100, 1400), _bout("transition", 1400, 1500)]
    assert _activity_spans(found, 100.0) == [(300, 700), (1100, 1400)]


def test_strides_are_cut_once_on_the_shank_and_shared_by_the_set(sagittal_study):
    study = load_study(sagittal_study)
    row = study.recordings[study.recordings["test"] == "T6"].iloc[0]
    recording = study.load_recording(row.subject_id, row.test, int(row.repetition))
    segments = study.sensors.set_index("sensor_id").loc[FRONTAL, "segment"].to_dict()
    found, lent, strides = synchronous_candidates(recording.acc, recording.gyr, recording.sampling_rate_hz, segments)
    assert strides.turn_reference == "fb_waist" and strides.stride_reference == "fb_shank_r"
    assert len(strides.table) >= 4 and strides.table["kept"].all()  # straight walking: every stride kept
    assert (strides.table["heading_change_deg"].abs() <= bt.WALK_MAX_HEADING_CHANGE_DEG).all()
    for sensor_id, candidates in found.items():
        windows = [(u.bout.start, u.bout.stop) for u in candidates.units if u.kind == "stride"]
        assert windows == list(strides.windows), sensor_id  # the same windows, no stride counted twice
    assert lent == {}  # the walk has no still moment on any sensor: nothing to lend
    row = study.recordings[study.recordings["test"] == "T0"].iloc[0]
    stance = study.load_recording(row.subject_id, row.test, int(row.repetition))
    found, lent, _ = synchronous_candidates(stance.acc, stance.gyr, stance.sampling_rate_hz, segments)
    lender = max(FRONTAL, key=lambda s: sum(b.n_samples for b, _ in found[s].quiet))
    assert set(lent) == set(FRONTAL) - {lender}
    for sensor_id, given in lent.items():  # the lender's windows, this sensor's samples and vertical
        for bout, samples in given:
            np.testing.assert_array_equal(samples, np.asarray(stance.acc[sensor_id])[bout.slice])
            down = -samples.mean(axis=0) / np.linalg.norm(samples.mean(axis=0))
            assert vector_angle_deg(down, np.asarray(bout.figures["vertical"])) < 1.0


def test_synchronous_study_recovers_the_truth_like_the_sensors_alone(sagittal_study):
    study = load_study(sagittal_study, load_recordings=False)
    legs = ["fb_thigh_r", "fb_shank_r", "lat_shank_l", "lat_thigh_l", "fb_waist", "lat_waist"]
    result = calibrate_study_auto(study, sensors=legs, synchronous=True)
    truth = read_true_calibrations(sagittal_study)
    for sensor_id in ("fb_thigh_r", "fb_shank_r", "lat_shank_l", "lat_thigh_l"):
        auto = result.calibrations[("S1", sensor_id)]
        assert auto.calibrated, (sensor_id, auto.reason)
        assert angle_between(auto.matrix, truth[("S1", sensor_id)]) < 0.1
        assert (auto.used["kind"] == "stride").sum() >= 4


def test_quiet_stance_is_borrowed_only_by_a_sensor_never_still():
    quiet = (_bout("quiet_stance", 0, 200, vertical=[0.0, 0.0, 1.0]), np.zeros((200, 3)))
    still = Candidates("a", 100.0, quiet=(quiet,))
    moving = Candidates("b", 100.0)
    lent = [(quiet,), (quiet,)]
    assert borrow_quiet_stance([still, moving], lent) == [still, moving]  # still once: keeps its own
    borrowed = borrow_quiet_stance([moving, moving], lent)
    assert all(c.quiet == (quiet,) for c in borrowed)
    assert borrow_quiet_stance([moving], [()])[0].quiet == ()  # nothing lent: nothing borrowed
