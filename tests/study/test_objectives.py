"""The five objectives on simulated studies with known answers."""

import numpy as np
import pandas as pd
import pytest
import scipy.stats as sps

from analysis.frames import STANDARD_GRAVITY_M_S2 as G
from analysis.layout import load_study
from analysis.method.calibration import CalibrationError, MotionMoments, calibrate_from_moments
from analysis.method.rotations import (
    SubsetCalibrations,
    cross_test_angles,
    incremental_angles,
    retest_angles,
    to_last_angles,
)
from analysis.protocol import paper_extraction
from analysis.simulate.cohort import SimulationOptions, generate_study
from analysis.study.objectives import (
    MIN_REPETITIONS,
    RETEST_SUBSET_SIZE,
    calibrate_study,
    convergence_table,
    correlation_table,
    cross_test_table,
    measured_extraction,
    quality_table,
    resettable_table,
    set_comparison,
)
from analysis.study.reduce import reduce_study
from analysis.study.stats import format_mean_sd, mean_sd, significance_label, summarise, to_markdown


@pytest.fixture(scope="module")
def sagittal(tmp_path_factory):
    """Noise-free, artefact-free, purely sagittal: every comparison has a known answer."""
    options = SimulationOptions(n_subjects=1, repetitions=4, tests=("T1", "T5", "T6")).sagittal()
    study = load_study(generate_study(tmp_path_factory.mktemp("obj") / "s", options), load_recordings=False)
    reduced = reduce_study(study)
    return study, reduced, calibrate_study(study, reduced)


@pytest.fixture(scope="module")
def realistic(tmp_path_factory):
    options = SimulationOptions(n_subjects=1, repetitions=4, tests=("T1", "T5", "T6"))
    study = load_study(generate_study(tmp_path_factory.mktemp("obj") / "r", options), load_recordings=False)
    reduced = reduce_study(study)
    return study, reduced, calibrate_study(study, reduced)


def test_exact_data_give_zero_angles_between_subsets_and_tests(sagittal):
    _, _, cals = sagittal
    for kind in ("incremental", "to_last", "retest"):
        frame = convergence_table(cals, kind)
        assert len(frame) > 0
        assert frame["angle_deg"].max() < 1e-6
    cross = cross_test_table(cals)
    assert len(cross) > 0 and cross["angle_deg"].max() < 1e-6


def test_realistic_data_give_small_nonzero_angles_that_shrink_with_repetitions(realistic):
    _, _, cals = realistic
    inc = convergence_table(cals, "incremental")
    by_k = inc.groupby("k")["angle_deg"].mean()
    assert by_k.iloc[0] > 0.05 and by_k.is_monotonic_decreasing
    retest = convergence_table(cals, "retest")
    assert set(retest["shared"]) == {2}  # 3-of-4 subsets share two repetitions
    assert len(retest) == retest.groupby(["sensor_id", "tex"]).ngroups * 6  # C(C(4,3), 2)


def test_rigid_segments_correlate_perfectly_across_sets_after_calibration(sagittal):
    _, _, cals = sagittal
    table = correlation_table(cals, kind="sets")
    moving = table[((table.tap == "T1") & table.segment.isin(["head", "chest"]))
                   | ((table.tap == "T6") & table.segment.isin(["thigh", "shank"]))]
    assert len(moving) > 0
    # different lever arms on one rigid segment: correlation near, not exactly, 1
    assert moving["r"].min() > 0.95
    assert (moving["lag_samples"] == 0).all()  # no clock offset in the rigid variant


def test_clock_offsets_are_found_by_the_alignment(realistic):
    study, _, cals = realistic
    table = correlation_table(cals, kind="sets")
    offsets = pd.read_csv(study.root / "truth" / "clock_offsets.csv")
    merged = table[table.segment == "head"].merge(offsets, left_on=["tap", "repetition"],
                                                  right_on=["test", "repetition"])
    expected = np.round(merged["lateral_clock_offset_s"] * 100.0)
    # frontal (a) paired with lateral (b) at t + lag; lateral sample k is at t_k + offset
    assert np.mean(np.abs(merged["lag_samples"] + expected) <= 1) > 0.9


def test_segment_pairs_and_set_comparison(realistic):
    _, _, cals = realistic
    table = correlation_table(cals, kind="segments")
    # both of Objective 2's pairs, each applied to exactly its tests (T1, T2 not simulated here)
    assert set(table["pair"]) == {"head-chest", "thighs-shanks"}
    assert set(table.loc[table.pair == "head-chest", "tap"]) == {"T1"}
    assert set(table.loc[table.pair == "thighs-shanks", "tap"]) == {"T5"}
    assert set(table["set"]) == {"frontal", "lateral"}
    assert table["r"].between(-1.0, 1.0).all()
    # head and chest bow together in T1 (the paper's Table 6: 0.956 ± 0.037); the thigh and
    # shank swing together in T5, less tightly in this simulation (README: 0.76-0.82)
    assert table.loc[table.pair == "head-chest", "r"].median() > 0.9
    assert table.loc[table.pair == "thighs-shanks", "r"].min() > 0.5
    pair_on = ["subject_id", "side", "tex", "tap", "repetition"]
    # one subject: the t-test would test that subject's sensors, not the sets
    alone = set_comparison(table, value="r", pair_on=pair_on, by=["pair"])
    assert alone["label"].eq("not computable").all() and alone["p_value"].isna().all()
    assert alone["reason"].str.startswith("pairs from 1 subject (S1)").all()
    # a second subject (the same pairs, shifted by a seeded noise): the t-test of both
    rng = np.random.default_rng(3)
    table = pd.concat([table, table.assign(subject_id="S2", r=table["r"] + rng.normal(0.0, 0.01, len(table)))],
                      ignore_index=True)
    result = set_comparison(table, value="r", pair_on=pair_on, by=["pair"])
    assert result["pair"].tolist() == ["head-chest", "thighs-shanks"] and result["reason"].eq("").all()
    for row in result.itertuples():
        # the same paired t-test computed here directly
        group = table[table.pair == row.pair]
        wide = group.pivot_table(index=pair_on, columns="set", values="r", aggfunc="mean").dropna()
        expected = sps.ttest_rel(wide["frontal"], wide["lateral"])
        assert row.n == len(wide) >= 2
        assert row.t == pytest.approx(expected.statistic)
        assert row.p_value == pytest.approx(expected.pvalue)
        assert row.mean_frontal == pytest.approx(wide["frontal"].mean())


def test_quality_and_measured_table2(realistic):
    study, reduced, _ = realistic
    quality = quality_table(study, reduced)
    share = resettable_table(quality)
    assert share["share"].between(0, 1).all()
    allowed = measured_extraction(quality)
    assert "T1" in allowed[("head", "none")]
    assert "T1" not in allowed.get(("foot", "left"), ())
    assert set(paper_extraction()[("head", "none")]) == {"T1", "T2", "T3"}


def test_stats_helpers():
    assert mean_sd([1.0, 2.0, 3.0]) == (2.0, 1.0, 3)
    assert format_mean_sd(0.9971, 0.0021) == "0.997 ± 0.002"
    assert significance_label(0.0005) == "***" and significance_label(0.682) == "0.682"
    frame = pd.DataFrame({"g": ["a", "a", "b"], "v": [1.0, 3.0, 5.0]})
    summary = summarise(frame, ["g"], "v", decimals=1)
    assert summary["formatted"].tolist() == ["2.0 ± 1.4", "5.0"]
    assert to_markdown(summary).splitlines()[0] == "| g | mean | sd | n | formatted |"


# --- the batched tables are the per-call path's ---------------------------------------


def reference_convergence_table(calibrations, kind):
    """The per-call path (one calibrate_from_moments per subset, one frame per sensor): the reference."""
    functions = {"incremental": incremental_angles, "to_last": to_last_angles,
                 "retest": lambda subsets: retest_angles(subsets, RETEST_SUBSET_SIZE)}
    lead = ["subject_id", "sensor_id", "set", "segment", "side", "tex"]
    meta = calibrations.study.sensors.set_index("sensor_id")
    frames = []
    for (subject, sensor_id, tex), subsets in sorted(calibrations.subsets.items()):
        if calibrations.full(subject, sensor_id, tex) is None or len(subsets.labels) < MIN_REPETITIONS[kind]:
            continue
        try:
            angles = functions[kind](subsets)
        except CalibrationError as error:
            calibrations.failures[(subject, sensor_id, tex, kind)] = str(error)
            continue
        frames.append(angles.assign(subject_id=subject, sensor_id=sensor_id, set=meta.at[sensor_id, "set"],
                                    segment=meta.at[sensor_id, "segment"], side=meta.at[sensor_id, "side"], tex=tex))
    frame = pd.concat(frames, ignore_index=True)
    return frame[lead + [c for c in frame.columns if c not in lead]]


def reference_cross_test_table(calibrations):
    study = calibrations.study
    rows = []
    for subject in study.subjects["subject_id"]:
        for row in study.sensors.itertuples(index=False):
            available = {test: cal for test in calibrations.extraction.get((row.segment, row.side), ())
                         if (cal := calibrations.full(subject, row.sensor_id, test)) is not None}
            if len(available) < 2:
                continue
            for item in cross_test_angles(available).itertuples(index=False):
                rows.append({"subject_id": subject, "sensor_id": row.sensor_id, "set": row.set,
                             "segment": row.segment, "side": row.side, "tex_pair": f"{item.test_a}-{item.test_b}",
                             "angle_deg": item.angle_deg})
    return pd.DataFrame(rows, columns=["subject_id", "sensor_id", "set", "segment", "side", "tex_pair", "angle_deg"])


def assert_same_table(batched, reference):
    """Same columns, order, dtypes and labels; every angle within 1e-9 deg (in fact equal to the bit)."""
    assert list(batched.columns) == list(reference.columns) and len(batched) == len(reference) > 0
    assert batched.dtypes.to_dict() == reference.dtypes.to_dict()
    labels = [c for c in reference.columns if c != "angle_deg"]
    pd.testing.assert_frame_equal(batched[labels], reference[labels], check_exact=True)
    np.testing.assert_allclose(batched["angle_deg"], reference["angle_deg"], rtol=0, atol=1e-9)
    np.testing.assert_array_equal(batched["angle_deg"], reference["angle_deg"])  # make paper stays byte-identical


def fresh(study, reduced):
    return calibrate_study(study, reduced)


@pytest.mark.parametrize("kind", ["incremental", "to_last", "retest"])
def test_batched_convergence_tables_equal_the_per_call_path(realistic, kind):
    study, reduced, _ = realistic
    batched, reference = fresh(study, reduced), fresh(study, reduced)
    assert_same_table(convergence_table(batched, kind), reference_convergence_table(reference, kind))
    assert batched.failures == reference.failures


def test_batched_cross_test_table_equals_the_per_call_path(realistic):
    study, reduced, _ = realistic
    batched, reference = fresh(study, reduced), fresh(study, reduced)
    assert_same_table(cross_test_table(batched), reference_cross_test_table(reference))


def spoil(calibrations):
    """Refusals the batch leaves to the per-call path: one repetition without motion, one sensor's
    every repetition without motion, one sensor with a custom calibrate function."""
    keys = sorted(calibrations.subsets)
    still = MotionMoments(acc_second_moment=300 * G**2 * np.diag([0.0, 0.0, 1.0]), n_samples=300,
                          directions=np.array([[0.0, 0.0, 1.0]]), acc_sum=np.array([0.0, 0.0, 300 * G]))
    one, every, custom = keys[0], keys[3], keys[5]
    sensor = calibrations.subsets[one]
    calibrations.subsets[one] = SubsetCalibrations(sensor.vertical, {**sensor.moments, sensor.labels[1]: still},
                                                   right_axis=sensor.right_axis)
    sensor = calibrations.subsets[every]
    calibrations.subsets[every] = SubsetCalibrations(sensor.vertical, dict.fromkeys(sensor.labels, still),
                                                     right_axis=sensor.right_axis)
    sensor = calibrations.subsets[custom]
    calibrations.subsets[custom] = SubsetCalibrations(
        sensor.vertical, sensor.moments, right_axis=sensor.right_axis,
        calibrate=lambda v, m, right_axis: calibrate_from_moments(v, m, right_axis=right_axis, min_motion_samples=0))
    return calibrations


@pytest.mark.parametrize("kind", ["incremental", "to_last", "retest"])
def test_refused_sensors_give_the_per_call_paths_rows_and_reasons(realistic, kind):
    study, reduced, _ = realistic
    batched, reference = spoil(fresh(study, reduced)), spoil(fresh(study, reduced))
    table = convergence_table(batched, kind)
    assert_same_table(table, reference_convergence_table(reference, kind))
    assert batched.failures == reference.failures
    keys = sorted(batched.subsets)
    assert keys[3] in batched.failures and "too little motion" in batched.failures[keys[3]]  # no full calibration
    assert not ((table.sensor_id == keys[3][1]) & (table.tex == keys[3][2])).any()
    if kind != "retest":  # a 3-of-4 subset always holds a moving repetition
        assert "too little motion" in batched.failures[(*keys[0], kind)]
    assert ((table.sensor_id == keys[5][1]) & (table.tex == keys[5][2])).any()  # the custom calibrate's rows
    assert_same_table(cross_test_table(batched), reference_cross_test_table(reference))
