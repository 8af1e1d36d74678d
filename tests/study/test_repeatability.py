"""Tests for analysis.study.repeatability on small frames with known answers and on a simulated study."""

from __future__ import annotations

import pandas as pd
import pytest

from analysis.errors import InputError
from analysis.layout import load_study
from analysis.simulate.cohort import SimulationOptions, generate_study
from analysis.study.objectives import calibrate_study, convergence_table
from analysis.study.reduce import reduce_study
from analysis.study.repeatability import (
    REPEATABILITY_COLUMNS,
    meeting_requirements,
    repeatability_vs_accuracy,
    requirement_flags,
)
from analysis.study.truth import accuracy_table, read_true_calibrations

FLAGS = pd.DataFrame({"subject_id": ["S1", "S1", "S1", "S2"], "sensor_id": ["a", "a", "b", "a"],
                      "tex": ["T1", "T2", "T1", "T1"], "meets_requirements": [True, False, True, True]})


def test_table9_rows_kept_only_where_their_calibration_meets_the_requirements():
    retest = pd.DataFrame({"subject_id": ["S1", "S1", "S1", "S2", "S3"], "sensor_id": ["a", "a", "b", "a", "a"],
                           "tex": ["T1", "T2", "T1", "T1", "T1"], "angle_deg": [1.0, 2.0, 3.0, 4.0, 5.0]})
    kept = meeting_requirements(retest, FLAGS)
    assert kept["angle_deg"].tolist() == [1.0, 3.0, 4.0]  # T2 fails; S3 has no calibration at all


def test_table11_rows_need_both_tests_to_meet_the_requirements():
    cross = pd.DataFrame({"subject_id": ["S1", "S1", "S2"], "sensor_id": ["a", "b", "a"],
                          "tex_pair": ["T1-T2", "T1-T3", "T1-T1"], "angle_deg": [1.0, 2.0, 3.0]})
    assert meeting_requirements(cross, FLAGS)["angle_deg"].tolist() == [3.0]
    with pytest.raises(InputError, match="tex"):
        meeting_requirements(cross.drop(columns="tex_pair"), FLAGS)


def test_repeatability_vs_accuracy_medians_on_a_known_frame():
    retest = pd.DataFrame({"segment": ["waist"] * 3 + ["head"], "tex": ["T2"] * 3 + ["T1"],
                           "angle_deg": [0.1, 0.3, 0.2, 1.0]})
    accuracy = pd.DataFrame({"subject_id": ["S1", "S2", "S1"], "sensor_id": ["w", "w", "h"],
                             "segment": ["waist", "waist", "head"], "tex": ["T2", "T2", "T1"],
                             "angle_deg": [4.0, 5.0, 1.5]})
    flags = pd.DataFrame({"subject_id": ["S1", "S2", "S1"], "sensor_id": ["w", "w", "h"],
                          "tex": ["T2", "T2", "T1"], "meets_requirements": [False, False, True]})
    table = repeatability_vs_accuracy(retest, accuracy, flags).set_index(["segment", "tex"])
    assert list(table.reset_index().columns) == list(REPEATABILITY_COLUMNS)
    assert table.loc[("waist", "T2"), "median_retest_angle_deg"] == pytest.approx(0.2)
    assert table.loc[("waist", "T2"), "median_error_deg"] == pytest.approx(4.5)
    assert table.loc[("waist", "T2"), "share_meeting_requirements"] == 0.0 and table.loc[("waist", "T2"), "n"] == 2
    assert table.loc[("head", "T1"), "share_meeting_requirements"] == 1.0


@pytest.mark.slow
def test_on_a_simulated_study_the_flags_are_the_calibrations_own(tmp_path):
    root = generate_study(tmp_path / "sim", SimulationOptions(n_subjects=1, repetitions=4, tests=("T1", "T2")))
    study = load_study(root)
    calibrations = calibrate_study(study, reduce_study(study))
    flags = requirement_flags(calibrations)
    assert len(flags) == sum(calibrations.full(*key) is not None for key in calibrations.subsets)
    for row in flags.itertuples():
        assert row.meets_requirements == calibrations.full(row.subject_id, row.sensor_id, row.tex).meets_requirements
    retest = convergence_table(calibrations, "retest")
    kept = meeting_requirements(retest, flags)
    assert 0 < len(kept) <= len(retest)
    table = repeatability_vs_accuracy(retest, accuracy_table(calibrations, read_true_calibrations(root)), flags)
    assert set(table["tex"]) <= {"T1", "T2"} and (table["n"] > 0).all()


def test_repeatability_headline_names_the_extremes():
    from analysis.study.repeatability import repeatability_headline

    table = pd.DataFrame({"segment": ["waist", "thigh", "head"], "tex": ["T2", "T3", "T1"], "n": [10, 20, 10],
                          "share_meeting_requirements": [0.0, 1.0, 1.0],
                          "median_retest_angle_deg": [0.03, 1.8, 1.1], "median_error_deg": [2.9, 12.5, 0.9]})
    text = repeatability_headline(table)
    assert text.startswith("most repeatable: waist from T2 (test-retest 0.03 deg, 0% meet the requirements) is 2.90")
    assert "least accurate: thigh from T3, 12.5 deg off with a test-retest angle of 1.80 deg" in text
    assert text.endswith("in 2 of 3 site-test pairs")
    with pytest.raises(InputError, match="comparison"):
        repeatability_headline(table.iloc[:0])
