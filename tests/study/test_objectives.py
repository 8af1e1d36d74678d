"""The five objectives on simulated studies with known answers."""

import numpy as np
import pandas as pd
import pytest
import scipy.stats as sps

from analysis.layout import load_study
from analysis.protocol import paper_extraction
from analysis.simulate.cohort import SimulationOptions, generate_study
from analysis.study.objectives import (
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
