"""The planned, stacked reduction gives bit for bit what the plain per-sensor reduction gives.

The reference below is the reduction as it was written before the segmentation plan: the
driver sensors looked up in the sensors table row by row with pandas filters, each group's
curves summed sensor by sensor from :func:`moving_std`, boolean-mask indexing of the samples.
"""

from dataclasses import fields, replace

import numpy as np
import pytest

from analysis.layout import load_study
from analysis.method.calibration import CalibrationError, reduce_repetition
from analysis.method.segmentation import close_mask, moving_std, segmentation_drivers
from analysis.protocol import segmentation_window_samples
from analysis.simulate.box import generate_box_study
from analysis.simulate.cohort import SimulationOptions, generate_study
from analysis.study.reduce import (
    SegmentationPlan,
    SegmentationSettings,
    reduce_recording,
    reduce_study,
    segmentation_plan,
    sensor_masks,
)

# --------------------------------------------------------------------------- the plain reference


def _reference_curves(gyros, rate, window_s):
    window = segmentation_window_samples(window_s, rate)
    modulus = np.zeros(gyros[0].shape[0])
    movstd = np.zeros(gyros[0].shape[0])
    for gyr in gyros:
        std = moving_std(gyr, window)
        for total, curve in ((modulus, np.einsum("ij,ij->i", gyr, gyr)), (movstd, np.einsum("ij,ij->i", std, std))):
            if curve.max() > 0:
                total += curve / curve.max()
    return modulus / len(gyros), movstd / len(gyros)


def _reference_masks(recording, sensors, settings):
    by_drivers, masks = {}, {}
    for row in sensors.itertuples(index=False):
        drivers = segmentation_drivers(recording.test, row.side, rules=settings.rules)
        if drivers not in by_drivers:
            gyros = [recording.gyr[sensor_id] for segment, side in drivers
                     for sensor_id in sensors.loc[(sensors["segment"] == segment) & (sensors["side"] == side),
                                                  "sensor_id"]]
            modulus, movstd = _reference_curves(gyros, recording.sampling_rate_hz, settings.window_s)
            above = {"or": (modulus > settings.threshold) | (movstd > settings.threshold),
                     "and": (modulus > settings.threshold) & (movstd > settings.threshold),
                     "modulus": modulus > settings.threshold, "movstd": movstd > settings.threshold}
            by_drivers[drivers] = close_mask(above[settings.combine],
                                             round(settings.closing_s * recording.sampling_rate_hz))
        masks[row.sensor_id] = by_drivers[drivers]
    return masks


def _reference_reduction(recording, sensors, settings):
    moments, fractions = {}, {}
    for sensor_id, mask in _reference_masks(recording, sensors, settings).items():
        key = (recording.subject_id, sensor_id, recording.test, int(recording.repetition))
        moments[key] = reduce_repetition(recording.acc[sensor_id][mask], recording.gyr[sensor_id][mask],
                                         sampling_rate_hz=recording.sampling_rate_hz)
        fractions[key] = float(mask.mean())
    return moments, fractions


def _identical(a, b) -> bool:
    if isinstance(a, (list, tuple)):
        return type(a) is type(b) and len(a) == len(b) and all(map(_identical, a, b))
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b)
    return type(a) is type(b) and a == b


def _same_moments(a, b) -> bool:
    return all(_identical(getattr(a, f.name), getattr(b, f.name)) for f in fields(a))


# --------------------------------------------------------------------------- studies


@pytest.fixture(scope="module")
def cohort(tmp_path_factory):
    """Two sets of sensors, every driver rule of the paper (chest; one shank; both shanks averaged)."""
    root = generate_study(tmp_path_factory.mktemp("plan") / "cohort",
                          SimulationOptions(n_subjects=1, repetitions=2, tests=("T1", "T4", "T5", "T6")))
    return load_study(root)


@pytest.fixture(scope="module")
def box(tmp_path_factory):
    """Every sensor on the box drives the segmentation of every sensor: one group, many sensors averaged."""
    return load_study(generate_box_study(tmp_path_factory.mktemp("plan") / "box", SimulationOptions(repetitions=2)))


def _motion_recordings(study):
    return [study.load_recording(r.subject_id, r.test, r.repetition)
            for r in study.recordings.itertuples() if r.test != "T0"]


SETTINGS = [SegmentationSettings(), SegmentationSettings(combine="and", threshold=0.05, closing_s=0.3),
            SegmentationSettings(combine="movstd", window_s=0.35), SegmentationSettings(combine="modulus")]


@pytest.mark.parametrize("settings", SETTINGS, ids=lambda s: f"{s.combine}-{s.threshold}-{s.window_s}")
@pytest.mark.parametrize("name", ["cohort", "box"])
def test_masks_moments_and_fractions_are_bit_identical_to_the_plain_reduction(name, settings, request):
    study = request.getfixturevalue(name)
    recordings = _motion_recordings(study)
    assert recordings
    for recording in recordings:
        expected = _reference_masks(recording, study.sensors, settings)
        masks = sensor_masks(recording, study.sensors, settings=settings)
        assert list(masks) == list(expected)  # table order
        for sensor_id, mask in expected.items():
            assert masks[sensor_id].dtype == bool and np.array_equal(masks[sensor_id], mask), sensor_id
        moments, fractions = _reference_reduction(recording, study.sensors, settings)
        reduced = reduce_recording(recording, study.sensors, settings=settings)
        assert list(reduced.moments) == list(moments) and reduced.active_fraction == fractions
        assert all(_same_moments(reduced.moments[key], moments[key]) for key in moments)


def test_sensors_with_the_same_drivers_share_one_mask(cohort):
    recording = next(r for r in _motion_recordings(cohort) if r.test == "T4")
    masks = sensor_masks(recording, cohort.sensors)
    sides = dict(zip(cohort.sensors["sensor_id"], cohort.sensors["side"]))
    by_side = {side: {id(masks[i]) for i in masks if sides[i] == side} for side in set(sides.values())}
    assert all(len(ids) == 1 for ids in by_side.values())  # T4: one mask per side
    assert len(set().union(*by_side.values())) == 3


def test_reduce_study_gives_what_reduce_recording_gives_one_by_one(cohort):
    whole = reduce_study(cohort)
    for recording in _motion_recordings(cohort):
        part = reduce_recording(recording, cohort.sensors)
        assert all(_same_moments(whole.moments[key], m) for key, m in part.moments.items())
        assert all(whole.active_fraction[key] == f for key, f in part.active_fraction.items())


# --------------------------------------------------------------------------- the plan


def test_the_plan_resolves_the_rules_to_sensor_ids_and_groups(cohort):
    plan = segmentation_plan(cohort.sensors)
    sensors = cohort.sensors
    shanks = {side: tuple(sensors.loc[(sensors.segment == "shank") & (sensors.side == side), "sensor_id"])
              for side in ("left", "right")}
    assert all(len(ids) == 2 for ids in shanks.values())  # two sets
    t6 = plan.for_test("T6")
    assert len(t6.groups) == 1 and t6.groups[0].sensor_ids == tuple(sensors["sensor_id"])
    assert tuple(t6.driver_ids[i] for i in t6.groups[0].rows) == shanks["left"] + shanks["right"]
    t4 = {group.drivers: group for group in plan.for_test("T4").groups}
    assert tuple(plan.for_test("T4").driver_ids[i] for i in t4[(("shank", "right"),)].rows) == shanks["right"]
    assert set(t4[(("shank", "right"),)].sensor_ids) == set(sensors.loc[sensors.side == "right", "sensor_id"])
    assert len(plan.for_test("T4").driver_ids) == 4  # each driver sensor once for the three groups


def test_the_plan_is_cached_by_the_content_of_the_table_and_the_settings(cohort):
    plan = segmentation_plan(cohort.sensors)
    assert segmentation_plan(cohort.sensors.copy()) is plan
    assert segmentation_plan(cohort.sensors, SegmentationSettings(threshold=0.2)) is not plan
    rules = {test: dict(by_side) for test, by_side in SegmentationSettings().rules.items()}
    assert segmentation_plan(cohort.sensors, SegmentationSettings(rules=rules)).rows == plan.rows
    changed = cohort.sensors.copy()
    changed.loc[changed["sensor_id"] == changed["sensor_id"].iloc[0], "side"] = "left"
    assert segmentation_plan(changed) is not plan
    assert segmentation_plan(changed).rows != plan.rows


def test_a_table_changed_in_place_is_segmented_by_its_new_content(cohort):
    recording = next(r for r in _motion_recordings(cohort) if r.test == "T4")
    sensors = cohort.sensors.copy()
    before = sensor_masks(recording, sensors)
    right = sensors.index[sensors["side"] == "right"]
    sensors.loc[right, "side"] = "left"  # every right sensor now follows the left shank
    after = sensor_masks(recording, sensors)
    expected = _reference_masks(recording, sensors, SegmentationSettings())
    assert all(np.array_equal(after[i], expected[i]) for i in expected)
    moved = cohort.sensors.loc[right, "sensor_id"]
    assert any(not np.array_equal(before[i], after[i]) for i in moved)


def test_rules_changed_after_the_plan_was_built_do_not_change_it(cohort):
    rules = {test: dict(by_side) for test, by_side in SegmentationSettings().rules.items()}
    plan = SegmentationPlan(segmentation_plan(cohort.sensors).rows, SegmentationSettings(rules=rules))
    rules["T4"]["left"] = (("chest", "none"),)
    assert {group.drivers for group in plan.for_test("T4").groups} == {
        (("shank", "left"),), (("shank", "right"),), (("shank", "left"), ("shank", "right"))}


def test_a_plan_passed_for_other_settings_is_refused(cohort):
    recording = _motion_recordings(cohort)[0]
    plan = segmentation_plan(cohort.sensors)
    with pytest.raises(ValueError, match="plan was built for other settings"):
        reduce_recording(recording, cohort.sensors, settings=SegmentationSettings(threshold=0.2), plan=plan)
    equal = replace(SegmentationSettings())
    assert sensor_masks(recording, cohort.sensors, settings=equal, plan=plan).keys() == set(cohort.sensor_ids)


# --------------------------------------------------------------------------- errors


def test_no_driver_sensor_names_the_file_and_the_drivers(cohort):
    recording = next(r for r in _motion_recordings(cohort) if r.test == "T1")
    sensors = cohort.sensors[cohort.sensors["segment"] != "chest"]
    with pytest.raises(CalibrationError, match=rf"{recording.file.name}: no sensor on \[\('chest', 'none'\)\] to "
                                                r"segment test 'T1'"):
        reduce_recording(recording, sensors)


def test_no_movement_names_the_file_and_the_first_sensor_of_the_group(cohort):
    recording = next(r for r in _motion_recordings(cohort) if r.test == "T1")
    still = replace(recording, gyr={i: np.zeros_like(g) for i, g in recording.gyr.items()})
    first = cohort.sensors["sensor_id"].iloc[0]
    with pytest.raises(CalibrationError, match=rf"{recording.file.name}: sensor '{first}': no movement found by "
                                                r"the segmentation \(drivers \[\('chest', 'none'\)\]\)"):
        sensor_masks(still, cohort.sensors)


def test_a_side_without_a_rule_is_a_value_error(cohort):
    recording = next(r for r in _motion_recordings(cohort) if r.test == "T1")
    rules = {"T1": {"none": (("chest", "none"),)}}
    with pytest.raises(ValueError, match="no segmentation rule for side"):
        sensor_masks(recording, cohort.sensors, settings=SegmentationSettings(rules=rules))


def test_an_empty_sensors_table_has_no_masks(cohort):
    recording = _motion_recordings(cohort)[0]
    assert sensor_masks(recording, cohort.sensors.iloc[:0]) == {}
