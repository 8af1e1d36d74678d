"""Walking detection of analysis.method.bouts on slow walkers, with start and stop, and
without false walking in the other tests of the protocol (issue 9).

The slow walker is the simulator's own T6 with the subject's ``gait_speed`` factor set to
0.45: the gait template's cycle lasts ``1 / 0.45`` times longer (stride period about 2.4 s,
cadence about 0.83 steps/s) and the coordinates keep exact derivatives, so the
accelerations and angular rates are those of the slower motion (not a resampled signal).
"""

from __future__ import annotations

from dataclasses import replace
from functools import cache

import numpy as np
import pytest

from analysis.method import bouts as B
from analysis.simulate.cohort import SimulationOptions, make_subject, simulate_recording, subject_table
from analysis.simulate.protocol import STILL_AFTER_S, STILL_BEFORE_S

OPTIONS = SimulationOptions(n_subjects=1, repetitions=1)
FS = OPTIONS.sampling_rate_hz
SLOW_GAIT_SPEED = 0.45
SENSORS = ("fb_waist", "fb_chest", "fb_thigh_r", "fb_shank_r", "fb_foot_r")


@cache
def _subject(gait_speed: float | None = None):
    subject = make_subject(subject_table(OPTIONS)[0], 0, OPTIONS)
    if gait_speed is not None:
        subject = replace(subject, style=replace(subject.style, gait_speed=gait_speed))
    return subject


@cache
def _recording(test: str, gait_speed: float | None = None):
    columns, plan, _ = simulate_recording(_subject(gait_speed), test, 1, OPTIONS)
    return columns, plan


def sensor(test: str, sensor_id: str, gait_speed: float | None = None):
    columns, plan = _recording(test, gait_speed)
    acc = np.column_stack([columns[f"{sensor_id}.acc_{axis}"] for axis in "xyz"])
    gyr = np.column_stack([columns[f"{sensor_id}.gyr_{axis}"] for axis in "xyz"])
    return acc, gyr, plan


@pytest.mark.slow
@pytest.mark.parametrize("sensor_id", SENSORS)
def test_a_slow_walker_is_found_with_its_cadence(sensor_id):
    acc, gyr, plan = sensor("T6", sensor_id, SLOW_GAIT_SPEED)
    stride_s = plan.description["stride_period_s"]
    assert 2.0 / stride_s < 0.9  # the simulated cadence, steps/s: below the old 1.4 Hz floor
    (walk,) = B.walking_bouts(acc, gyr, FS, include_rejected=True, include_turns=True)
    assert walk.kind == "walking" and walk.accepted is None
    # the stride, not a step (half) nor two strides
    assert walk.figures["stride_period_s"] == pytest.approx(stride_s, rel=0.05)
    assert walk.figures["stride_regularity"] >= B.WALK_MIN_REGULARITY
    assert abs(walk.start_s - STILL_BEFORE_S) < stride_s
    assert abs(walk.stop_s - (plan.duration_s - STILL_AFTER_S)) < stride_s
    # the former range (1.4-2.6 steps/s) misses it or measures a wrong stride (its lags end at 1.43 s)
    (old,) = B.walking_bouts(acc, gyr, FS, step_frequency_hz=(1.4, 2.6), include_rejected=True,
                             include_not_walking=True)
    if old.kind == "rejected":
        assert old.accepted is False and old.reason.startswith("not walking")
    else:
        assert old.figures["stride_period_s"] < 0.6 * stride_s


@pytest.mark.parametrize("sensor_id", SENSORS)
def test_the_stride_is_not_mistaken_for_two_strides_or_a_step(sensor_id):
    acc, gyr, plan = sensor("T6", sensor_id)
    (walk,) = B.walking_bouts(acc, gyr, FS)
    stride_s = plan.description["stride_period_s"]
    assert 2 * stride_s < 2.0 / B.STEP_FREQUENCY_RANGE_HZ[0]  # two strides lie in the lag range
    assert walk.figures["stride_period_s"] == pytest.approx(stride_s, rel=0.03)
    # the regularity of the whole run (with start and stop) is recorded beside the one used
    assert walk.figures["stride_regularity"] >= walk.figures["stride_regularity_whole"]
    assert walk.start_s <= walk.figures["steady_start_s"] < walk.figures["steady_stop_s"] <= walk.stop_s


@pytest.mark.slow
@pytest.mark.parametrize("test", ["T0", "T1", "T2", "T3", "T4", "T5"])
def test_no_walking_in_stance_bows_sit_to_stand_or_leg_swings(test):
    for sensor_id in (*SENSORS, "fb_head", "fb_shank_l"):
        acc, gyr, _ = sensor(test, sensor_id)
        found = B.walking_bouts(acc, gyr, FS, include_rejected=True, include_not_walking=True)
        assert not [b for b in found if b.kind == "walking"], (test, sensor_id)
        for bout in found:  # every other candidate is reported, with why it is not walking
            assert bout.kind == "rejected" and bout.accepted is False
            assert bout.reason.startswith("not walking") and bout.figures["candidate"] == "walking"


def test_a_non_periodic_run_is_reported_with_its_figure():
    rng = np.random.default_rng(7)
    n = int(6 * FS)
    still = np.tile([0.0, 0.0, -9.81], (n, 1)) + rng.normal(0.0, 0.012, (n, 3))
    shake = still.copy()
    shake[200:500] += rng.normal(0.0, 2.0, (300, 3))  # 3 s of random shaking
    gyr = rng.normal(0.0, 0.3, (n, 3))
    found = B.find_bouts(shake, gyr, FS)
    rejected = [b for b in found if b.kind == "rejected"]
    assert len(rejected) == 1 and not [b for b in found if b.kind == "walking"]
    (bout,) = rejected
    assert bout.start <= 200 and bout.stop >= 500
    regularity = bout.figures["stride_regularity"]
    assert not regularity >= B.WALK_MIN_REGULARITY
    assert ("stride_regularity=" in bout.reason) == np.isfinite(bout.figures["stride_period_s"])
    assert B.bout_table(found)["kind"].tolist().count("rejected") == 1
