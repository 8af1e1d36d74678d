"""Tests for analysis.paper.published (the published values of Kong et al. 2016, Tables 1-11).

Spot values below are read again from the paper's text, independently of the module.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pandas as pd
import pytest

from analysis.paper import published as paper
TABLE_FUNCTIONS = {
    "table1": paper.table1,
    "table1_summary": paper.table1_summary,
    "table2": paper.table2,
    "table3": paper.table3,
    "table4": paper.table4,
    "table5": paper.table5,
    "table6": paper.table6,
    "table7": paper.table7,
    "table7_p": paper.table7_p,
    "table8": paper.table8,
    "table8_p": paper.table8_p,
    "table9": paper.table9,
    "table10": paper.table10,
    "table10_p": paper.table10_p,
    "table11": paper.table11,
    "printed_rows": paper.printed_rows,
    "reference_values": paper.reference_values,
    "findings": paper.findings,
}

SHAPES = {
    "table1": (5, 5),
    "table1_summary": (2, 5),
    "table2": (54, 5),
    "table3": (36, 4),
    "table4": (18, 3),
    "table5": (18, 3),
    "table6": (3, 4),
    "table7": (4, 4),
    "table7_p": (2, 4),
    "table8": (12, 3),
    "table8_p": (6, 4),
    "table9": (18, 4),
    "table10": (12, 3),
    "table10_p": (6, 4),
    "table11": (18, 6),
}

COLUMNS = {
    "table1": ["subject", "age", "height_cm", "weight_kg", "bmi"],
    "table1_summary": ["statistic", "age", "height_cm", "weight_kg", "bmi"],
    "table2": ["test", "imu", "segment", "side", "resettable"],
    "table3": ["tap", "segment", "mean", "sd"],
    "table4": ["test", "imu", "correlation"],
    "table5": ["test", "imu", "correlation"],
    "table6": ["segment_pair", "tap", "mean", "sd"],
    "table7": ["segment_pair", "set", "mean", "sd"],
    "table7_p": ["segment_pair", "p_label", "p_value", "p_upper"],
    "table8": ["segment", "set", "mean_angle_deg"],
    "table8_p": ["segment", "p_label", "p_value", "p_upper"],
    "table9": ["tex", "segment", "mean", "sd"],
    "table10": ["segment", "set", "mean_angle_deg"],
    "table10_p": ["segment", "p_label", "p_value", "p_upper"],
    "table11": ["tex_pair", "tex_a", "tex_b", "segment", "mean", "sd"],
}


def cell(frame, value="mean", **keys):
    mask = np.ones(len(frame), dtype=bool)
    for k, v in keys.items():
        mask &= (frame[k] == v).to_numpy()
    selected = frame.loc[mask, value]
    assert len(selected) == 1, keys
    return selected.iloc[0]


# ---- constants ------------------------------------------------------------------------


def test_constants():
    assert paper.SEGMENTS == ("head", "chest", "waist", "thigh", "shank", "foot")
    assert paper.IMU_SEGMENT == {
        1: "head", 2: "chest", 3: "waist", 4: "thigh", 5: "shank", 6: "foot",
        7: "thigh", 8: "shank", 9: "foot",
    }
    assert paper.IMU_SIDE == {i: "none" for i in (1, 2, 3)} | {i: "right" for i in (4, 5, 6)} | {
        i: "left" for i in (7, 8, 9)
    }
    assert paper.DOI == "10.3390/s16122011"
    assert "10.3390/s16122011" in paper.__doc__
    assert "by hand" in paper.__doc__


# ---- shapes, columns, copies ----------------------------------------------------------


@pytest.mark.parametrize("name", sorted(SHAPES))
def test_shape_and_columns(name):
    frame = TABLE_FUNCTIONS[name]()
    assert isinstance(frame, pd.DataFrame)
    assert frame.shape == SHAPES[name]
    assert list(frame.columns) == COLUMNS[name]


@pytest.mark.parametrize("name", sorted(TABLE_FUNCTIONS))
def test_returned_frames_are_independent_copies(name):
    make = TABLE_FUNCTIONS[name]
    first = make()
    reference = make()
    for column in (first.columns[0], first.columns[-1]):
        first[column] = "mutated"
    again = make()
    assert again is not first and again is not reference
    pd.testing.assert_frame_equal(again, reference)


def test_findings_claims_are_independent():
    first = paper.findings()
    claim = next(c for c in first["claim"] if isinstance(c, dict) and "where" in c)
    claim["where"]["segment"] = "mutated"
    claim["value"] = -1
    assert all(
        c is None or (c.get("value") != -1 and c.get("where", {}).get("segment") != "mutated")
        for c in paper.findings()["claim"]
    )


def test_tidy_keys_are_unique():
    keys = {
        "table2": ["test", "imu"],
        "table3": ["tap", "segment"],
        "table4": ["test", "imu"],
        "table5": ["test", "imu"],
        "table6": ["segment_pair", "tap"],
        "table7": ["segment_pair", "set"],
        "table8": ["segment", "set"],
        "table9": ["tex", "segment"],
        "table10": ["segment", "set"],
        "table11": ["tex_pair", "segment"],
    }
    for name, cols in keys.items():
        frame = TABLE_FUNCTIONS[name]()
        assert not frame.duplicated(cols).any(), name


def test_vocabularies():
    for name in ("table3", "table8", "table9", "table10", "table11"):
        assert set(TABLE_FUNCTIONS[name]()["segment"]) <= set(paper.SEGMENTS)
    assert set(paper.table3()["tap"]) == set(paper.TESTS)
    assert set(paper.table9()["tex"]) == set(paper.TESTS)
    for name in ("table7", "table8", "table10"):
        assert set(TABLE_FUNCTIONS[name]()["set"]) == {"frontal", "lateral"}
    assert set(paper.table4()["test"]) == set(paper.BOX_TESTS) == {"around_one_edge", "random_rotation"}


# ---- Table 1 --------------------------------------------------------------------------


def test_table1_values():
    t1 = paper.table1().set_index("subject")
    assert list(t1.index) == ["S1", "S2", "S3", "S4", "S5"]
    assert list(t1["age"]) == [27, 23, 23, 22, 26]
    assert list(t1["height_cm"]) == [174, 173, 166, 169, 187]
    assert list(t1["weight_kg"]) == [90, 80, 68, 56, 84]
    assert t1.loc["S4", "bmi"] == 19.6


def test_table1_bmi_consistent_with_height_and_weight():
    t1 = paper.table1()
    bmi = t1["weight_kg"] / (t1["height_cm"] / 100.0) ** 2
    assert (bmi - t1["bmi"]).abs().max() <= 0.1


def test_table1_summary_is_sample_mean_and_sd():
    t1 = paper.table1()
    summary = paper.table1_summary().set_index("statistic")
    assert summary.loc["mean", "age"] == 24.2
    assert summary.loc["sd", "weight_kg"] == 13.6
    # BMI from the unrounded height and weight: the mean of the five printed BMIs is 24.94,
    # the printed mean 25.0 is the rounded mean of the unrounded BMIs (24.95).
    values = t1.assign(bmi=t1["weight_kg"] / (t1["height_cm"] / 100.0) ** 2)
    for column in ("age", "height_cm", "weight_kg", "bmi"):
        assert abs(values[column].mean() - summary.loc["mean", column]) <= 0.05 + 1e-9, column
        assert abs(values[column].std(ddof=1) - summary.loc["sd", column]) <= 0.05 + 1e-9, column
        # The population SD (n) would not reproduce the printed SD.
        assert abs(values[column].std(ddof=0) - summary.loc["sd", column]) > 0.05, column


# ---- Table 2 --------------------------------------------------------------------------


def test_table2_yes_cells_exactly_as_published():
    t2 = paper.table2()
    yes = {(r.test, r.imu) for r in t2.itertuples() if r.resettable}
    expected = (
        {("T1", i) for i in (1, 2, 3)}
        | {("T2", i) for i in (1, 2, 3)}
        | {("T3", i) for i in (1, 2, 3, 4, 7)}
        | {("T4", i) for i in (5, 6, 8, 9)}
        | {("T5", i) for i in range(4, 10)}
        | {("T6", i) for i in range(4, 10)}
    )
    assert yes == expected
    assert t2["resettable"].dtype == bool


def test_table2_segments_and_sides():
    t2 = paper.table2()
    assert all(t2["segment"] == t2["imu"].map(paper.IMU_SEGMENT))
    assert all(t2["side"] == t2["imu"].map(paper.IMU_SIDE))
    assert set(t2.loc[t2["side"] == "right", "imu"]) == {4, 5, 6}
    assert set(t2.loc[t2["side"] == "left", "imu"]) == {7, 8, 9}


# ---- correlation tables ---------------------------------------------------------------


@pytest.mark.parametrize("name,column", [
    ("table3", "mean"), ("table4", "correlation"), ("table5", "correlation"),
    ("table6", "mean"), ("table7", "mean"),
])
def test_correlations_in_unit_interval(name, column):
    values = TABLE_FUNCTIONS[name]()[column]
    assert values.between(0.0, 1.0).all()


def test_table3_spot_values():
    t3 = paper.table3()
    assert cell(t3, tap="T6", segment="foot") == 0.803
    assert cell(t3, "sd", tap="T6", segment="foot") == 0.069
    assert cell(t3, tap="T2", segment="waist") == 0.841
    assert cell(t3, "sd", tap="T2", segment="waist") == 0.287
    assert cell(t3, tap="T6", segment="head") == 0.986
    assert cell(t3, tap="T4", segment="waist") == 0.950
    assert cell(t3, "sd", tap="T1", segment="shank") == 0.0
    assert (t3["sd"] >= 0).all()


def test_table4_and_5_spot_values():
    t4, t5 = paper.table4(), paper.table5()
    assert cell(t4, "correlation", test="random_rotation", imu=9) == 0.947
    assert cell(t4, "correlation", test="around_one_edge", imu=2) == 0.999
    assert cell(t5, "correlation", test="random_rotation", imu=6) == 0.988
    assert cell(t5, "correlation", test="around_one_edge", imu=5) == 0.996
    assert sorted(t4["imu"].unique()) == list(range(1, 10))


def test_table6_only_the_three_published_cells():
    t6 = paper.table6()
    assert set(zip(t6["segment_pair"], t6["tap"])) == {
        ("head-chest", "T1"), ("head-chest", "T2"), ("thighs-shanks", "T5")
    }
    assert cell(t6, segment_pair="head-chest", tap="T1") == 0.956
    assert cell(t6, "sd", segment_pair="head-chest", tap="T2") == 0.015
    assert cell(t6, segment_pair="thighs-shanks", tap="T5") == 0.977


def test_table7_values_and_p():
    t7 = paper.table7()
    assert cell(t7, segment_pair="head-chest", set="frontal") == 0.966
    assert cell(t7, "sd", segment_pair="head-chest", set="lateral") == 0.033
    assert cell(t7, "sd", segment_pair="thighs-shanks", set="lateral") == 0.021
    p = paper.table7_p().set_index("segment_pair")
    assert p.loc["head-chest", "p_label"] == "**"
    assert math.isnan(p.loc["head-chest", "p_value"])
    assert p.loc["head-chest", "p_upper"] == 0.01
    assert p.loc["thighs-shanks", "p_label"] == "0.682"
    assert p.loc["thighs-shanks", "p_value"] == 0.682
    assert math.isnan(p.loc["thighs-shanks", "p_upper"])


# ---- angle tables ---------------------------------------------------------------------


def test_tables_8_and_10_spot_values_and_p():
    t8, t10 = paper.table8(), paper.table10()
    assert cell(t8, "mean_angle_deg", segment="foot", set="frontal") == 1.280
    assert cell(t8, "mean_angle_deg", segment="waist", set="lateral") == 0.833
    assert cell(t10, "mean_angle_deg", segment="shank", set="frontal") == 1.011
    assert cell(t10, "mean_angle_deg", segment="waist", set="lateral") == 1.137
    for p in (paper.table8_p(), paper.table10_p()):
        assert list(p["segment"]) == list(paper.SEGMENTS)
        assert (p["p_label"] == "***").all()
        assert p["p_value"].isna().all()
        assert (p["p_upper"] == 0.001).all()


def test_table9_spot_values_and_layout():
    t9 = paper.table9()
    assert cell(t9, tex="T5", segment="foot") == 1.635
    assert cell(t9, "sd", tex="T5", segment="foot") == 2.689
    assert cell(t9, tex="T3", segment="thigh") == 0.384
    assert cell(t9, tex="T4", segment="shank") == 0.770
    # Each test's cells are the segments it can reset (Table 2).
    t2 = paper.table2()
    for tex, group in t9.groupby("tex"):
        resettable = set(t2.loc[(t2["test"] == tex) & t2["resettable"], "segment"])
        assert set(group["segment"]) == resettable, tex


def test_table11_spot_values_and_layout():
    t11 = paper.table11()
    assert cell(t11, tex_pair="T3-T5", segment="thigh") == 13.66
    assert cell(t11, "sd", tex_pair="T3-T5", segment="thigh") == 5.50
    assert cell(t11, tex_pair="T5-T6", segment="shank") == 5.12
    assert cell(t11, tex_pair="T4-T6", segment="foot") == 9.84
    assert cell(t11, tex_pair="T1-T3", segment="waist") == 5.39
    assert (t11["tex_pair"] == t11["tex_a"] + "-" + t11["tex_b"]).all()
    # A segment appears in a pair only if both tests can reset it (Table 2).
    t2 = paper.table2()
    can = {t: set(t2.loc[(t2["test"] == t) & t2["resettable"], "segment"]) for t in paper.TESTS}
    for row in t11.itertuples():
        assert row.segment in can[row.tex_a] & can[row.tex_b], row


@pytest.mark.parametrize("name", ["table8", "table9", "table10", "table11"])
def test_angles_are_non_negative(name):
    frame = TABLE_FUNCTIONS[name]()
    column = "mean_angle_deg" if "mean_angle_deg" in frame else "mean"
    assert (frame[column] >= 0).all()


# ---- provenance -----------------------------------------------------------------------


def test_reference_values_cover_every_tidy_cell():
    ref = paper.reference_values()
    assert set(ref["table"]) == set(range(1, 12))
    counts = ref.groupby("table").size()
    # Tables 3, 6, 7, 9, 11 carry mean and sd per cell; Table 1 has 4 rows x 7 columns.
    assert counts[1] == 28
    assert counts[2] == 54
    assert counts[3] == 72
    assert counts[6] == 6
    assert counts[7] == 10
    assert counts[8] == 18
    assert counts[9] == 36
    assert counts[11] == 36
    row = ref[(ref["table"] == 3) & (ref["row"] == "T6") & (ref["column"] == "Feet") & (ref["statistic"] == "sd")]
    assert list(row["printed"]) == ["0.069"] and list(row["value"]) == [0.069]
    parsed = ref.dropna(subset=["value"])
    numeric = parsed[~parsed["printed"].isin(["Yes", "No"])]
    assert all(float(p) == v for p, v in zip(numeric["printed"], numeric["value"]))


def test_printed_rows_appear_verbatim_in_the_source_text():
    if not paper.SOURCE_TEXT.is_file():
        pytest.skip(f"source text not available at {paper.SOURCE_TEXT}")
    text = re.sub(r"\s+", " ", paper.SOURCE_TEXT.read_text(encoding="utf-8"))
    rows = paper.printed_rows()
    assert len(rows) == 45
    missing = [r.text for r in rows.itertuples() if r.text not in text]
    assert not missing


# ---- findings -------------------------------------------------------------------------


REQUIRED_FINDINGS = {
    "obj1_high_correlation",
    "obj1_minimum_about_0_8",
    "obj1_tap_segment_not_tex",
    "obj1_head_highest",
    "obj1_waist_and_fast_tests_lower",
    "obj1_box_around_one_edge",
    "obj1_box_random_rotation",
    "obj1_box_gyro_higher",
    "obj2_head_chest_lateral_better",
    "obj3_incremental_max_2_5",
    "obj3_incremental_below_1_after_3",
    "obj3_to_last_lower_limbs_larger",
    "obj3_to_last_waist_feet_highest",
    "obj3_t6_smaller_than_t5",
    "obj3_frontal_upper_lateral_lower",
    "obj3_thighs_t3_exception",
    "obj4_t5_and_feet_over_1",
    "obj5_head_chest_small",
    "obj5_thighs_t3_over_10",
    "obj5_thighs_t5_t6_below_5",
    "obj5_shanks_below_5_except_t5_t6",
    "obj5_feet_8_to_10",
    "obj5_recommendation",
}


def test_findings_structure():
    f = paper.findings()
    assert list(f.columns) == [
        "id", "objective", "objectives", "section", "text", "evidence", "claim", "check", "note"
    ]
    assert f["id"].is_unique
    assert REQUIRED_FINDINGS <= set(f["id"])
    assert set(f["objective"]) == {1, 2, 3, 4, 5}
    assert all(o == os[0] and set(os) <= {1, 2, 3, 4, 5} for o, os in zip(f["objective"], f["objectives"]))
    assert set(f["section"]) <= {"3.1", "3.2", "3.3", "3.4", "3.5", "4", "5"}
    assert all(isinstance(t, str) and t for t in f["text"])
    assert all(c is None or callable(c) for c in f["check"])


def test_every_checkable_finding_holds_on_the_tables():
    f = paper.findings()
    checkable = f[f["check"].notna()]
    assert len(checkable) >= 25
    failed = [fid for fid, check in zip(checkable["id"], checkable["check"]) if check() is not True]
    assert not failed


def test_findings_numbers_are_quoted_as_printed():
    text = paper.findings().set_index("id")["text"]
    assert "over 0.95" in text["obj1_high_correlation"]
    assert "0.986 in T6" in text["obj1_head_highest"]
    assert "larger or equal to 0.998" in text["obj1_box_around_one_edge"]
    assert "around 0.97" in text["obj1_box_random_rotation"]
    assert "2.5°" in text["obj3_incremental_max_2_5"]
    assert "less than 3 degrees" in text["obj3_to_last_lower_limbs_larger"]
    assert "over 10 degrees" in text["obj5_thighs_t3_over_10"]
    assert "8 to 10 degrees" in text["obj5_feet_8_to_10"]
    assert "(T3)" in text["obj5_recommendation"] and "(T6)" in text["obj5_recommendation"]


def test_finding_texts_are_quotes_from_the_source_text():
    if not paper.SOURCE_TEXT.is_file():
        pytest.skip(f"source text not available at {paper.SOURCE_TEXT}")
    source = re.sub(r"\s+", " ", paper.SOURCE_TEXT.read_text(encoding="utf-8"))
    # Extraction artefacts: the text prints 0_i R over two lines ("0 i R"), vectors as
    # "~x0", the degree sign as "\u25e6" and a curly apostrophe; the findings write "R",
    # "x0", "\u00b0" and "'".
    source = re.sub(r"0 i R", "R", source)
    source = source.replace("~", "").replace("\u25e6", "\u00b0").replace("\u2019", "'")
    missing = []
    for fid, text in zip(paper.findings()["id"], paper.findings()["text"]):
        for part in text.split(" ... "):
            if part.strip() not in source:
                missing.append((fid, part))
    assert not missing
