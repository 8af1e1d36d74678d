"""Tests for analysis.paper.published (the published values of Kong et al. 2016, Tables 1-11).

The values are checked against the paper's text (``paper.SOURCE_TEXT``), read again here with
this file's own parsing and column labels, independently of the module's transcription; those
tests skip, with the reason, where the text is not available.
"""

from __future__ import annotations

import math
import re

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


# ---- the paper's text, read again here ---------------------------------------------------

#: The text's column labels, mapped by this file (independently of the module's own labels).
SEGMENT_OF_LABEL = {"Head": "head", "Chest": "chest", "Waist": "waist", "Thighs": "thigh", "Shanks": "shank",
                    "Feet": "foot"}
PM = re.compile(r"(\d+\.\d+)±\s*(\d+\.\d+)")


def source_lines():
    if not paper.SOURCE_TEXT.is_file():
        pytest.skip(f"source text not available at {paper.SOURCE_TEXT}")
    return [line.strip() for line in paper.SOURCE_TEXT.read_text(encoding="utf-8").splitlines()]


def text_table(number, labels):
    """The rest of the first line starting with each label after the caption "Table <number>."."""
    lines = source_lines()
    start = next(i for i, line in enumerate(lines) if line.startswith(f"Table {number}. "))
    out = {}
    for label in labels:
        line = next(line for line in lines[start:] if line.startswith(label + " "))
        out[label] = line[len(label) + 1:]
    return out


def pm_cells(text):
    cells = [(float(m), float(s)) for m, s in PM.findall(text)]
    assert cells and not PM.sub("", text).strip(), text
    return cells


def text_legend(number):
    """The p-value legend after Table <number>: {"**": 0.01} for "** p < 0.01"."""
    lines = source_lines()
    start = next(i for i, line in enumerate(lines) if line.startswith(f"Table {number}. "))
    line = next(line for line in lines[start:] if re.match(r"^\*+ p < ", line))
    stars, bound = re.match(r"^(\*+) p < (\d\.\d+)", line).groups()
    return {stars: float(bound)}


def test_imu_segments_as_in_the_header_of_table_3():
    header = text_table(3, ["Head", "Tap"])
    segments = [SEGMENT_OF_LABEL[label] for label in ("Head " + header["Head"]).split()]
    imus = header["Tap"].split()
    mapping = {int(i): segment for group, segment in zip(imus, segments, strict=True)
               for i in group.removeprefix("IMU").split(",")}
    assert mapping == paper.IMU_SEGMENT
    assert list(segments) == list(paper.SEGMENTS)


def test_table1_as_in_the_text():
    rows = text_table(1, ["Subject", "Age", "Height (cm)", "Weight (kg)", "BMI"])
    assert rows["Subject"].split() == ["S1", "S2", "S3", "S4", "S5", "Mean", "SD"]
    t1 = paper.table1().set_index("subject")
    summary = paper.table1_summary().set_index("statistic")
    for label, column in (("Age", "age"), ("Height (cm)", "height_cm"), ("Weight (kg)", "weight_kg"), ("BMI", "bmi")):
        values = [float(v) for v in rows[label].split()]
        assert list(t1[column]) == values[:5], label
        assert [summary.loc["mean", column], summary.loc["sd", column]] == values[5:], label


def test_table1_bmi_consistent_with_height_and_weight():
    t1 = paper.table1()
    bmi = t1["weight_kg"] / (t1["height_cm"] / 100.0) ** 2
    assert (bmi - t1["bmi"]).abs().max() <= 0.1


def test_table1_summary_is_sample_mean_and_sd():
    t1 = paper.table1()
    summary = paper.table1_summary().set_index("statistic")
    # BMI from the unrounded height and weight: the mean of the five printed BMIs is 24.94,
    # the printed mean 25.0 is the rounded mean of the unrounded BMIs (24.95).
    values = t1.assign(bmi=t1["weight_kg"] / (t1["height_cm"] / 100.0) ** 2)
    for column in ("age", "height_cm", "weight_kg", "bmi"):
        assert abs(values[column].mean() - summary.loc["mean", column]) <= 0.05 + 1e-9, column
        assert abs(values[column].std(ddof=1) - summary.loc["sd", column]) <= 0.05 + 1e-9, column
        # The population SD (n) would not reproduce the printed SD.
        assert abs(values[column].std(ddof=0) - summary.loc["sd", column]) > 0.05, column


def test_table2_as_in_the_text():
    rows = text_table(2, ["Tex", *paper.TESTS])
    assert rows["Tex"].split() == [f"IMU{i}" for i in range(1, 10)]
    t2 = paper.table2().set_index(["test", "imu"])["resettable"]
    assert t2.dtype == bool
    for test in paper.TESTS:
        cells = rows[test].split()
        assert len(cells) == 9 and set(cells) <= {"Yes", "No"}
        assert [t2[(test, imu)] for imu in range(1, 10)] == [c == "Yes" for c in cells], test


def test_table2_segments_and_sides():
    t2 = paper.table2()
    assert all(t2["segment"] == t2["imu"].map(paper.IMU_SEGMENT))
    assert all(t2["side"] == t2["imu"].map(paper.IMU_SIDE))
    # "Upper Body Right Leg Left Leg" over IMU1-3, IMU4-6, IMU7-9
    assert set(t2.loc[t2["side"] == "right", "imu"]) == {4, 5, 6}
    assert set(t2.loc[t2["side"] == "left", "imu"]) == {7, 8, 9}


@pytest.mark.parametrize("name,column", [
    ("table3", "mean"), ("table4", "correlation"), ("table5", "correlation"),
    ("table6", "mean"), ("table7", "mean"),
])
def test_correlations_in_unit_interval(name, column):
    values = TABLE_FUNCTIONS[name]()[column]
    assert values.between(0.0, 1.0).all()


def test_table3_as_in_the_text():
    rows = text_table(3, ["Head", *paper.TESTS])
    segments = [SEGMENT_OF_LABEL[label] for label in ("Head " + rows["Head"]).split()]
    t3 = paper.table3().set_index(["tap", "segment"])
    compared = 0
    for tap in paper.TESTS:
        for segment, (mean, sd) in zip(segments, pm_cells(rows[tap]), strict=True):
            assert (t3.loc[(tap, segment), "mean"], t3.loc[(tap, segment), "sd"]) == (mean, sd), (tap, segment)
            compared += 1
    assert compared == len(t3) == 36
    assert (t3["sd"] >= 0).all()


def test_tables_4_and_5_as_in_the_text():
    for number, table in ((4, paper.table4()), (5, paper.table5())):
        rows = text_table(number, ["Tap", "Around one edge", "Random rotation"])
        assert rows["Tap"].split() == [f"IMU{i}" for i in range(1, 10)]
        values = table.set_index(["test", "imu"])["correlation"]
        for label, test in (("Around one edge", "around_one_edge"), ("Random rotation", "random_rotation")):
            cells = [float(v) for v in rows[label].split()]
            assert [values[(test, imu)] for imu in range(1, 10)] == cells, (number, label)
        assert len(values) == 18


def test_table6_as_in_the_text():
    rows = text_table(6, ["Segments Pair", "Head-Chest", "Thighs-Shanks"])
    assert rows["Segments Pair"].split() == ["T1", "T2", "T5"]
    t6 = paper.table6()
    # The placement of the three printed cells (module docstring): head-chest T1, T2; thighs-shanks T5.
    assert set(zip(t6["segment_pair"], t6["tap"])) == {
        ("head-chest", "T1"), ("head-chest", "T2"), ("thighs-shanks", "T5")
    }
    for label, pair in (("Head-Chest", "head-chest"), ("Thighs-Shanks", "thighs-shanks")):
        cells = t6[t6["segment_pair"] == pair].sort_values("tap")
        assert list(zip(cells["mean"], cells["sd"])) == pm_cells(rows[label]), label


def test_table7_as_in_the_text():
    rows = text_table(7, ["Type", "Frontal/back Set", "Lateral set", "p value"])
    pairs = {"Head-Chest": "head-chest", "Thighs-Shanks": "thighs-shanks"}
    columns = [pairs[label] for label in rows["Type"].split()]
    t7 = paper.table7().set_index(["segment_pair", "set"])
    for label, set_name in (("Frontal/back Set", "frontal"), ("Lateral set", "lateral")):
        for pair, (mean, sd) in zip(columns, pm_cells(rows[label]), strict=True):
            assert (t7.loc[(pair, set_name), "mean"], t7.loc[(pair, set_name), "sd"]) == (mean, sd)
    legend = text_legend(7)
    p = paper.table7_p().set_index("segment_pair")
    for pair, token in zip(columns, rows["p value"].split(), strict=True):
        assert p.loc[pair, "p_label"] == token
        if token in legend:
            assert math.isnan(p.loc[pair, "p_value"]) and p.loc[pair, "p_upper"] == legend[token]
        else:
            assert p.loc[pair, "p_value"] == float(token) and math.isnan(p.loc[pair, "p_upper"])


def test_tables_8_and_10_as_in_the_text():
    for number, table, p in ((8, paper.table8(), paper.table8_p()), (10, paper.table10(), paper.table10_p())):
        rows = text_table(number, ["Head", "Frontal/back set", "Lateral set", "p value"])
        segments = [SEGMENT_OF_LABEL[label] for label in ("Head " + rows["Head"]).split()]
        values = table.set_index(["segment", "set"])["mean_angle_deg"]
        for label, set_name in (("Frontal/back set", "frontal"), ("Lateral set", "lateral")):
            cells = [float(v) for v in rows[label].split()]
            assert [values[(s, set_name)] for s in segments] == cells, (number, label)
        legend = text_legend(number)
        p = p.set_index("segment")
        for segment, token in zip(segments, rows["p value"].split(), strict=True):
            assert p.loc[segment, "p_label"] == token and p.loc[segment, "p_upper"] == legend[token]
            assert math.isnan(p.loc[segment, "p_value"])


def sparse_as_in_the_text(number, table, key, labels):
    """A sparse table's printed cells, in the text's order, are the tidy cells of the row in
    the paper's column order (which columns they fill is checked against Table 2)."""
    rows = text_table(number, labels)
    order = {s: i for i, s in enumerate(paper.SEGMENTS)}
    for label in labels:
        cells = table[table[key] == label].sort_values("segment", key=lambda s: s.map(order))
        assert list(zip(cells["mean"], cells["sd"])) == pm_cells(rows[label]), label
    assert sorted(table[key].unique()) == sorted(labels)


def test_table9_as_in_the_text_and_layout():
    t9 = paper.table9()
    sparse_as_in_the_text(9, t9, "tex", list(paper.TESTS))
    # Each test's cells are the segments it can reset (Table 2).
    t2 = paper.table2()
    for tex, group in t9.groupby("tex"):
        resettable = set(t2.loc[(t2["test"] == tex) & t2["resettable"], "segment"])
        assert set(group["segment"]) == resettable, tex


def test_table11_as_in_the_text_and_layout():
    t11 = paper.table11()
    pairs = ["T1-T2", "T1-T3", "T2-T3", "T3-T5", "T3-T6", "T4-T5", "T4-T6", "T5-T6"]
    sparse_as_in_the_text(11, t11, "tex_pair", pairs)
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
