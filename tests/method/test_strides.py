"""Tests for analysis.method.bouts.split_strides and find_bouts on a loaded study.

Known stride times: the simulator's T6 walks at a constant stride period between its
ramps (``stride_period_s`` in the trial's description, truth/trials.json), so every stride
that lies inside the steady part lasts exactly one period (to a sample).
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from analysis.errors import InputError
from analysis.layout import load_study
from analysis.method import bouts as B
from analysis.method.calibration import combine, reduce_repetition
from analysis.simulate.cohort import SimulationOptions, generate_study, make_subject, simulate_recording, subject_table
from analysis.simulate.protocol import STILL_AFTER_S, STILL_BEFORE_S

OPTIONS = SimulationOptions(n_subjects=1, repetitions=1)
FS = OPTIONS.sampling_rate_hz


@cache
def _walk():
    subject = make_subject(subject_table(OPTIONS)[0], 0, OPTIONS)
    return simulate_recording(subject, "T6", 1, OPTIONS)[:2]


def _signals(sensor_id: str):
    columns, _ = _walk()
    acc = np.column_stack([columns[f"{sensor_id}.acc_{axis}"] for axis in "xyz"])
    gyr = np.column_stack([columns[f"{sensor_id}.gyr_{axis}"] for axis in "xyz"])
    return acc, gyr


def _steady_s():
    _, plan = _walk()
    period = plan.description["stride_period_s"]
    return period, STILL_BEFORE_S + period, plan.duration_s - STILL_AFTER_S - period


@pytest.mark.parametrize("sensor_id", ["fb_shank_r", "lat_shank_l", "fb_thigh_r", "fb_foot_r"])
def test_strides_of_the_limbs_last_one_known_period(sensor_id):
    acc, gyr = _signals(sensor_id)
    period, steady_from, steady_to = _steady_s()
    (bout,) = B.walking_bouts(acc, gyr, FS)
    strides = B.split_strides(acc, gyr, FS, bout)
    assert len(strides) >= 3
    assert all(a.stop == b.start for a, b in zip(strides[:-1], strides[1:]))  # contiguous
    assert bout.start <= strides[0].start and strides[-1].stop <= bout.stop
    steady = [s for s in strides if s.start_s >= steady_from and s.stop_s <= steady_to]
    assert len(steady) >= 2
    np.testing.assert_allclose([s.duration_s for s in steady], period, atol=1.5 / FS)


@pytest.mark.parametrize("sensor_id", ["fb_chest", "fb_waist", "lat_head"])
def test_strides_of_the_trunk_have_the_known_median_period(sensor_id):
    acc, gyr = _signals(sensor_id)
    period, _, _ = _steady_s()
    strides = B.split_strides(acc, gyr, FS, B.walking_bouts(acc, gyr, FS)[0])
    assert np.median([s.duration_s for s in strides]) == pytest.approx(period, abs=1.5 / FS)


def test_stride_moments_are_the_strides_samples():
    acc, gyr = _signals("fb_shank_r")
    strides = B.split_strides(acc, gyr, FS, stride_period_s=_steady_s()[0])  # the whole recording
    assert strides and all(s.moments.n_samples == s.stop - s.start for s in strides)
    span = slice(strides[0].start, strides[-1].stop)
    np.testing.assert_allclose(combine([s.moments for s in strides]).acc_second_moment,
                               reduce_repetition(acc[span]).acc_second_moment, rtol=1e-12)


def test_split_strides_rejects_bad_input():
    acc, gyr = _signals("fb_shank_r")
    with pytest.raises(InputError, match="event"):
        B.split_strides(acc, gyr, FS, event="mag")
    with pytest.raises(InputError, match="outside the recording"):
        B.split_strides(acc, gyr, FS, B.Bout("walking", 0, acc.shape[0] + 5, 0.0, 1.0, {}, ""))
    still = np.tile([0.0, 0.0, -9.81], (600, 1))
    with pytest.raises(InputError, match="no stride period"):
        B.split_strides(still, np.zeros((600, 3)), FS)
    assert B.split_strides(acc[:150], gyr[:150], FS, stride_period_s=1.1) == []


def test_find_bouts_on_a_loaded_recording(tmp_path):
    """Regression: the loader's arrays are read-only, scipy's Rotation.apply refused them."""
    study = load_study(generate_study(tmp_path / "sim", SimulationOptions(n_subjects=1, repetitions=1,
                                                                          tests=("T6",))))
    recording = study.load_recording(study.subjects.subject_id.iloc[0], "T6", 1)
    acc, gyr = recording.acc["fb_shank_r"], recording.gyr["fb_shank_r"]
    assert not acc.flags.writeable
    bouts = B.find_bouts(acc, gyr, recording.sampling_rate_hz)
    assert [b.kind for b in bouts if b.accepted is not False] == ["walking"]
    assert not acc.flags.writeable  # the caller's array is untouched
