"""The published values of Kong et al. 2016, typed in once, as reference data.

Source
------
Weisheng Kong, Salvatore Sessa, Massimiliano Zecca and Atsuo Takanishi, *Anatomical
Calibration through Post-Processing of Standard Motion Tests Data*, Sensors 2016, 16(12),
2011.  DOI `10.3390/s16122011 <https://doi.org/10.3390/s16122011>`_.

Every number below was transcribed **by hand** from the published Tables 1-11, read in
the text extracted from the paper (:data:`SOURCE_TEXT`, ``<shared>/seeds/000_26d82d0d697a5043.txt``),
and the qualitative findings from its Results (section 3), Discussion (4) and
Conclusions (5).  Each printed table row is stored once, *as printed* (the string that
appears in the text, e.g. ``"T6 0.986± 0.013 ..."``), and parsed; :func:`printed_rows`
returns those strings with their table and row so that the transcription can be checked
against the text verbatim, and :func:`reference_values` returns every cell in long form
(table, printed row, printed column, statistic, value, printed string).

Nothing here is computed from data.  The tidy tables are built by functions, so every call
returns a fresh, independent :class:`pandas.DataFrame`.

Conventions
-----------
* Segments use the singular names of the study layout (``data/README.md``):
  :data:`SEGMENTS`.  The paper's "Thighs" (IMU4,7), "Shanks" (IMU5,8) and "Feet" (IMU6,9)
  columns pool both legs: ``thigh``, ``shank``, ``foot``.
* IMU numbers 1-9 are the paper's: upper body IMU1-3 (head, chest, waist), right leg
  IMU4-6, left leg IMU7-9 (Table 2 header "Upper Body / Right Leg / Left Leg"); see
  :data:`IMU_SEGMENT` and :data:`IMU_SIDE`.  In Tables 4-5 (aluminium box) the IMU numbers
  only name the nine frontal/lateral sensor pairs; they were on a box, not on segments.
* Sensor sets: ``frontal`` (the paper's "Frontal/back Set") and ``lateral``
  ("Lateral Set"), as in ``sensors.csv``.
* ``tap`` is the test the calibration matrix is applied to, ``tex`` the test it is
  extracted from (the paper's Definitions 3-4); ``test`` is used where the paper's column
  is a plain test list (Table 2 header "Tex", Tables 4-5 "Tap" for the two box tests).
* Correlations are dimensionless; error angles (Tables 8-11) are in degrees.
* ``mean`` and ``sd`` are the printed "mean ± SD".  Table 1's SD is the sample SD (n - 1):
  it reproduces the printed values from the five subjects, the population SD does not.

Ambiguities in the extracted text (and how they were resolved)
---------------------------------------------------------------
* **Table 1**: the Mean/SD columns are kept apart from the subjects:
  :func:`table1` has the five subjects, :func:`table1_summary` the Mean and SD rows.
  The printed BMI mean 25.0 is the mean of the unrounded BMIs (24.95); the mean of the
  five printed BMIs is 24.94.  Each printed BMI matches weight / height^2 within 0.05.
* **Table 6** has a 2 x 3 layout (Head-Chest, Thighs-Shanks x T1, T2, T5) but only three
  values are printed.  They are placed, as Objective 2 and Table 2 imply, at Head-Chest in
  T1 (0.956 ± 0.037) and T2 (0.979 ± 0.015) and Thighs-Shanks in T5 (0.977 ± 0.020): the
  upper body moved as one rigid body only in T1-T2, the lower limbs in T4-T5, and T4 is
  excluded from Objective 2.  Only the three published cells are returned.  The header
  does not say whether T1/T2/T5 are Tap or Tex; in Objective 2 each matrix is applied to
  its own test (eqs. 9-10) and, as for Table 3, the column is taken as ``tap``.
* **Table 7**'s p-value row reads ``** 0.682``: Head-Chest p < 0.01 (legend "** p < 0.01"),
  Thighs-Shanks p = 0.682.  :func:`table7_p` has ``p_label`` as printed, ``p_value``
  (0.682, or NaN when only a bound is printed) and ``p_upper`` (0.01, or NaN).
* **Tables 8 and 10**: every p value is printed ``***`` (legend "p < 0.001"):
  ``p_value`` NaN, ``p_upper`` 0.001 (:func:`table8_p`, :func:`table10_p`).
* **Tables 9 and 11** are sparse: a row holds only the segments its test(s) can reset
  (Table 2).  The cells were placed accordingly (e.g. Table 9 T3 = head, chest, waist,
  thigh; T4 = shank, foot; Table 11 T3-T5 and T3-T6 = thigh only; T4-T5 and T4-T6 =
  shank, foot) and only published cells are returned.  Every placement agrees with the
  Results text (e.g. "the thighs bore large difference (over 10 degrees) between T3 and
  T5 or T6", "T5 and the feet had averaged difference larger than 1 degree").
* **Grey backgrounds** (Table 3 "< 0.95", Tables 8/10 "the smaller of the two sets",
  Table 9 "over 1°", Table 11 "larger than 5 degrees") are not in the extracted text; they
  are not transcribed.  Whether Table 3's T4 waist, printed 0.950, is grey cannot be told
  (the legend says "lower than 0.95", section 3.1 "less than or equal to 0.95").
* Row labels are printed inconsistently ("Frontal/back Set" in Table 7, "Frontal/back set"
  in Tables 8 and 10); the printed forms are kept in :func:`printed_rows`.
* Table 3 prints an SD of ``0.000`` (T1 shanks); it is kept as 0.0.
* Text/table tensions are recorded in the ``note`` column of :func:`findings` (e.g. the
  head is "over 0.995" although T3 is printed 0.995, "in maximum lower than 5.12 degree"
  although the maximum is 5.12, "over 97% (cos(15°))" although cos 15° = 0.966).

Public API
----------
``SEGMENTS``, ``SEGMENT_REGION``, ``IMU_SEGMENT``, ``IMU_SIDE``, ``TESTS``, ``SETS``,
``SEGMENT_PAIRS``, ``BOX_TESTS``, ``CITATION``, ``DOI``, ``SOURCE_TEXT``;
``table1``, ``table1_summary``, ``table2`` ... ``table11``, ``table7_p``, ``table8_p``,
``table10_p``, ``printed_rows``, ``reference_values``, ``findings``.
"""

from __future__ import annotations

import copy
import functools
import math
import re

import numpy as np
import pandas as pd

from analysis.paths import SHARED_DIR

__all__ = [
    "CITATION",
    "DOI",
    "SOURCE_TEXT",
    "SEGMENTS",
    "SEGMENT_REGION",
    "IMU_SEGMENT",
    "IMU_SIDE",
    "TESTS",
    "SETS",
    "SEGMENT_PAIRS",
    "BOX_TESTS",
    "table1",
    "table1_summary",
    "table2",
    "table3",
    "table4",
    "table5",
    "table6",
    "table7",
    "table7_p",
    "table8",
    "table8_p",
    "table9",
    "table10",
    "table10_p",
    "table11",
    "printed_rows",
    "reference_values",
    "findings",
]

CITATION = (
    "Kong, W.; Sessa, S.; Zecca, M.; Takanishi, A. Anatomical Calibration through "
    "Post-Processing of Standard Motion Tests Data. Sensors 2016, 16(12), 2011."
)
DOI = "10.3390/s16122011"
#: The extracted text the values were transcribed from (outside the repository).
SOURCE_TEXT = SHARED_DIR / "seeds" / "000_26d82d0d697a5043.txt"

#: Body segments, in the paper's column order (Tables 3, 8-11).
SEGMENTS: tuple[str, ...] = ("head", "chest", "waist", "thigh", "shank", "foot")
#: The paper's "Upper Body" / "Lower Body" column groups.
SEGMENT_REGION: dict[str, str] = {
    "head": "upper_body",
    "chest": "upper_body",
    "waist": "upper_body",
    "thigh": "lower_body",
    "shank": "lower_body",
    "foot": "lower_body",
}
#: Segment of each IMU number (1-9) of one sensor set.
IMU_SEGMENT: dict[int, str] = {
    1: "head", 2: "chest", 3: "waist",
    4: "thigh", 5: "shank", 6: "foot",
    7: "thigh", 8: "shank", 9: "foot",
}
#: Side of each IMU number: upper body IMU1-3, right leg IMU4-6, left leg IMU7-9.
IMU_SIDE: dict[int, str] = {
    1: "none", 2: "none", 3: "none",
    4: "right", 5: "right", 6: "right",
    7: "left", 8: "left", 9: "left",
}
#: Motion tests T1-T6 (T0, quiet standing, gives only the vertical).
TESTS: tuple[str, ...] = ("T1", "T2", "T3", "T4", "T5", "T6")
#: Sensor sets: the paper's "Frontal/back Set" and "Lateral Set".
SETS: tuple[str, ...] = ("frontal", "lateral")
#: Segment pairs of Objective 2 (Tables 6-7).
SEGMENT_PAIRS: tuple[str, ...] = ("head-chest", "thighs-shanks")
#: The two aluminium-box tests (Tables 4-5).
BOX_TESTS: tuple[str, ...] = ("around_one_edge", "random_rotation")

# --------------------------------------------------------------------------------------
# The published rows, as printed.  This is the only place the numbers are typed in.
# --------------------------------------------------------------------------------------

_SEGMENT_LABEL = {
    "head": "Head", "chest": "Chest", "waist": "Waist",
    "thigh": "Thighs", "shank": "Shanks", "foot": "Feet",
}
_PAIR_LABEL = {"head-chest": "Head-Chest", "thighs-shanks": "Thighs-Shanks"}
_IMU_LABEL = {imu: f"IMU{imu}" for imu in range(1, 10)}
_P_ROW = "p value"
#: p-value legends: "** p < 0.01" (Table 7), "*** p < 0.001" (Tables 8 and 10).
_P_STARS = {"**": 0.01, "***": 0.001}

# Table 1. Anthropometric information of experimental subjects.
_T1_SUBJECTS = ("S1", "S2", "S3", "S4", "S5")
_T1_COLUMNS = _T1_SUBJECTS + ("Mean", "SD")
_T1_ROWS = (  # (printed label, column name, printed values)
    ("Age", "age", "27 23 23 22 26 24.2 2.2"),
    ("Height (cm)", "height_cm", "174 173 166 169 187 173.8 8.0"),
    ("Weight (kg)", "weight_kg", "90 80 68 56 84 75.6 13.6"),
    ("BMI", "bmi", "29.7 26.7 24.7 19.6 24.0 25.0 3.7"),
)

# Table 2. Body segments of which coordinates frames can be reset.
_T2_ROWS = (  # (Tex, printed cells for IMU1..IMU9)
    ("T1", "Yes Yes Yes No No No No No No"),
    ("T2", "Yes Yes Yes No No No No No No"),
    ("T3", "Yes Yes Yes Yes No No Yes No No"),
    ("T4", "No No No No Yes Yes No Yes Yes"),
    ("T5", "No No No Yes Yes Yes Yes Yes Yes"),
    ("T6", "No No No Yes Yes Yes Yes Yes Yes"),
)

# Table 3. Averaged correlation between sensors on frontal/back and lateral side of the
# body (averaged over Tex).  Columns: Head, Chest, Waist, Thighs, Shanks, Feet.
_T3_ROWS = (  # (Tap, printed cells)
    ("T1", "0.997± 0.002 0.990± 0.008 0.981± 0.017 0.998± 0.001 0.999± 0.000 0.999± 0.001"),
    ("T2", "0.998± 0.002 0.980± 0.011 0.841± 0.287 0.962± 0.028 0.974± 0.024 0.998± 0.002"),
    ("T3", "0.995± 0.003 0.967± 0.022 0.902± 0.146 0.966± 0.014 0.979± 0.018 0.996± 0.005"),
    ("T4", "0.999± 0.001 0.984± 0.007 0.950± 0.087 0.972± 0.016 0.985± 0.012 0.993± 0.006"),
    ("T5", "0.998± 0.001 0.992± 0.003 0.969± 0.020 0.986± 0.013 0.994± 0.003 0.988± 0.010"),
    ("T6", "0.986± 0.013 0.968± 0.013 0.928± 0.042 0.896± 0.044 0.920± 0.032 0.803± 0.069"),
)

# Tables 4 and 5. Acceleration / angular velocity correlation, aluminium box.
_T4_ROWS = (  # (printed label, test, printed cells for IMU1..IMU9)
    ("Around one edge", "around_one_edge", "0.998 0.999 0.999 0.998 0.998 0.999 0.998 0.999 0.998"),
    ("Random rotation", "random_rotation", "0.976 0.962 0.976 0.969 0.976 0.956 0.957 0.975 0.947"),
)
_T5_ROWS = (
    ("Around one edge", "around_one_edge", "0.997 0.999 0.999 0.997 0.996 0.999 0.997 0.998 0.999"),
    ("Random rotation", "random_rotation", "0.998 0.996 0.998 0.996 0.997 0.988 0.993 0.996 0.989"),
)

# Table 6. Acceleration correlation between body segments (sparse: 3 of 6 cells).
_T6_COLUMNS = ("T1", "T2", "T5")
_T6_ROWS = (  # (segment pair, the columns its printed cells belong to, printed cells)
    ("head-chest", ("T1", "T2"), "0.956± 0.037 0.979± 0.015"),
    ("thighs-shanks", ("T5",), "0.977± 0.020"),
)

# Table 7. Paired t-test on acceleration correlation between IMUs placed on different
# sides of body segments.  Columns: Head-Chest, Thighs-Shanks.
_T7_ROWS = (  # (printed label, set, printed cells)
    ("Frontal/back Set", "frontal", "0.966± 0.028 0.977± 0.019"),
    ("Lateral set", "lateral", "0.970± 0.033 0.977± 0.021"),
)
_T7_P = "** 0.682"

# Tables 8 and 10. Paired t-tests on error angles (deg), Objective 3 ("incremental") and
# Objective 4.  Columns: Head, Chest, Waist, Thighs, Shanks, Feet.
_T8_ROWS = (
    ("Frontal/back set", "frontal", "0.372 0.227 0.290 0.734 0.883 1.280"),
    ("Lateral set", "lateral", "0.390 0.430 0.833 0.629 0.658 1.080"),
)
_T8_P = "*** *** *** *** *** ***"
_T10_ROWS = (
    ("Frontal/back set", "frontal", "0.472 0.273 0.349 0.868 1.011 1.547"),
    ("Lateral set", "lateral", "0.499 0.529 1.137 0.762 0.748 1.305"),
)
_T10_P = "*** *** *** *** *** ***"

# Table 9. Error angle (deg) between different subsets of three repetitions (sparse).
_T9_ROWS = (  # (Tex, segments its printed cells belong to, printed cells)
    ("T1", ("head", "chest", "waist"), "0.345± 0.355 0.315± 0.290 0.621± 0.911"),
    ("T2", ("head", "chest", "waist"), "0.397± 0.288 0.464± 0.403 0.920± 1.449"),
    ("T3", ("head", "chest", "waist", "thigh"), "0.715± 0.842 0.425± 0.392 0.686± 0.719 0.384± 0.397"),
    ("T4", ("shank", "foot"), "0.770± 0.627 1.520± 1.691"),
    ("T5", ("thigh", "shank", "foot"), "1.325± 1.536 1.437± 1.681 1.635± 2.689"),
    ("T6", ("thigh", "shank", "foot"), "0.737± 0.708 0.431± 0.446 1.124± 1.099"),
)

# Table 11. Averaged error angle (deg) between matrices estimated from different tests.
_T11_ROWS = (  # (Tex pair, segments its printed cells belong to, printed cells)
    ("T1-T2", ("head", "chest", "waist"), "1.17± 0.72 2.89± 2.22 4.67± 6.23"),
    ("T1-T3", ("head", "chest", "waist"), "1.62± 0.94 3.37± 2.59 5.39± 5.75"),
    ("T2-T3", ("head", "chest", "waist"), "1.87± 1.48 3.77± 4.61 3.05± 2.08"),
    ("T3-T5", ("thigh",), "13.66± 5.50"),
    ("T3-T6", ("thigh",), "10.24± 5.75"),
    ("T4-T5", ("shank", "foot"), "4.30± 3.37 8.80± 6.60"),
    ("T4-T6", ("shank", "foot"), "3.69± 2.06 9.84± 7.35"),
    ("T5-T6", ("thigh", "shank", "foot"), "4.46± 3.97 5.12± 4.61 8.90± 7.76"),
)

# --------------------------------------------------------------------------------------
# Parsing of the printed rows
# --------------------------------------------------------------------------------------

_PM = re.compile(r"(\d+(?:\.\d+)?)±\s*(\d+(?:\.\d+)?)")


def _pm_cells(text: str, n: int) -> list[tuple[str, str]]:
    """The ``n`` printed "mean± sd" cells of a row, as strings; strict."""
    cells = _PM.findall(text)
    if len(cells) != n or _PM.sub("", text).strip():
        raise ValueError(f"expected {n} 'mean± sd' cells in {text!r}")
    return cells


def _tokens(text: str, n: int) -> list[str]:
    tokens = text.split()
    if len(tokens) != n:
        raise ValueError(f"expected {n} cells in {text!r}")
    return tokens


def _p_value(token: str) -> tuple[float, float]:
    """(exact p or NaN, upper bound or NaN) of a printed p cell."""
    if token in _P_STARS:
        return math.nan, _P_STARS[token]
    return float(token), math.nan


def _p_frame(key: str, keys: tuple[str, ...], printed: str) -> pd.DataFrame:
    rows = []
    for k, token in zip(keys, _tokens(printed, len(keys)), strict=True):
        p_value, p_upper = _p_value(token)
        rows.append({key: k, "p_label": token, "p_value": p_value, "p_upper": p_upper})
    return pd.DataFrame(rows, columns=[key, "p_label", "p_value", "p_upper"])


def _pm_frame(key: str, rows, column_key: str, columns: tuple[str, ...] | None) -> pd.DataFrame:
    """Tidy frame from rows of mean ± sd cells.

    ``rows`` are ``(row_key, cells)`` (dense, one cell per ``columns``) or
    ``(row_key, cell_columns, cells)`` (sparse).
    """
    out = []
    for row in rows:
        if len(row) == 2:
            row_key, printed = row
            cell_columns = columns
        else:
            row_key, cell_columns, printed = row
        for col, (mean, sd) in zip(cell_columns, _pm_cells(printed, len(cell_columns)), strict=True):
            out.append({key: row_key, column_key: col, "mean": float(mean), "sd": float(sd)})
    return pd.DataFrame(out, columns=[key, column_key, "mean", "sd"])


def _angle_frame(rows) -> pd.DataFrame:
    out = []
    for _label, set_name, printed in rows:
        for segment, token in zip(SEGMENTS, _tokens(printed, len(SEGMENTS)), strict=True):
            out.append({"segment": segment, "set": set_name, "mean_angle_deg": float(token)})
    return pd.DataFrame(out, columns=["segment", "set", "mean_angle_deg"])


# --------------------------------------------------------------------------------------
# Tables
# --------------------------------------------------------------------------------------


def table1() -> pd.DataFrame:
    """Table 1, the five subjects: ``subject``, ``age``, ``height_cm``, ``weight_kg``, ``bmi``.

    The Mean and SD columns of the printed table are in :func:`table1_summary`.
    """
    data: dict[str, list] = {"subject": list(_T1_SUBJECTS)}
    for _label, column, printed in _T1_ROWS:
        values = _tokens(printed, len(_T1_COLUMNS))[: len(_T1_SUBJECTS)]
        data[column] = [int(v) if column == "age" else float(v) for v in values]
    return pd.DataFrame(data)


def table1_summary() -> pd.DataFrame:
    """Table 1, the printed Mean and SD (sample SD, n - 1): ``statistic`` ("mean", "sd"),
    ``age``, ``height_cm``, ``weight_kg``, ``bmi``."""
    data: dict[str, list] = {"statistic": ["mean", "sd"]}
    for _label, column, printed in _T1_ROWS:
        data[column] = [float(v) for v in _tokens(printed, len(_T1_COLUMNS))[len(_T1_SUBJECTS) :]]
    return pd.DataFrame(data)


def table2() -> pd.DataFrame:
    """Table 2, which IMU can be reset by which test: one row per (test, imu), 54 rows.

    Columns ``test`` (T1-T6, the paper's Tex), ``imu`` (1-9), ``segment``, ``side``
    ("none", "right", "left") and ``resettable`` (bool, the printed Yes/No).
    """
    rows = []
    for test, printed in _T2_ROWS:
        for imu, token in zip(range(1, 10), _tokens(printed, 9), strict=True):
            if token not in ("Yes", "No"):
                raise ValueError(f"Table 2 cell {token!r}")
            rows.append({
                "test": test,
                "imu": imu,
                "segment": IMU_SEGMENT[imu],
                "side": IMU_SIDE[imu],
                "resettable": token == "Yes",
            })
    return pd.DataFrame(rows, columns=["test", "imu", "segment", "side", "resettable"])


def table3() -> pd.DataFrame:
    """Table 3, frontal/lateral acceleration correlation per Tap and segment (averaged over
    Tex): ``tap``, ``segment``, ``mean``, ``sd``; 36 rows."""
    return _pm_frame("tap", _T3_ROWS, "segment", SEGMENTS)


def _box_frame(rows) -> pd.DataFrame:
    out = []
    for _label, test, printed in rows:
        for imu, token in zip(range(1, 10), _tokens(printed, 9), strict=True):
            out.append({"test": test, "imu": imu, "correlation": float(token)})
    return pd.DataFrame(out, columns=["test", "imu", "correlation"])


def table4() -> pd.DataFrame:
    """Table 4, acceleration correlation of the sensor pairs on the aluminium box:
    ``test`` ("around_one_edge", "random_rotation"), ``imu`` (1-9), ``correlation``."""
    return _box_frame(_T4_ROWS)


def table5() -> pd.DataFrame:
    """Table 5, angular velocity correlation on the aluminium box; columns as :func:`table4`."""
    return _box_frame(_T5_ROWS)


def table6() -> pd.DataFrame:
    """Table 6, acceleration correlation between body segments: ``segment_pair``, ``tap``,
    ``mean``, ``sd``; only the three published cells (head-chest T1, T2; thighs-shanks T5)."""
    return _pm_frame("segment_pair", _T6_ROWS, "tap", None)


def table7() -> pd.DataFrame:
    """Table 7, correlation per segment pair and sensor set: ``segment_pair``, ``set``
    ("frontal", "lateral"), ``mean``, ``sd``; p values in :func:`table7_p`."""
    out = []
    for _label, set_name, printed in _T7_ROWS:
        for pair, (mean, sd) in zip(SEGMENT_PAIRS, _pm_cells(printed, 2), strict=True):
            out.append({"segment_pair": pair, "set": set_name, "mean": float(mean), "sd": float(sd)})
    return pd.DataFrame(out, columns=["segment_pair", "set", "mean", "sd"])


def table7_p() -> pd.DataFrame:
    """Table 7, paired t-test frontal vs lateral: ``segment_pair``, ``p_label`` (as printed:
    "**", "0.682"), ``p_value`` (0.682 or NaN), ``p_upper`` (0.01 for "**", else NaN)."""
    return _p_frame("segment_pair", SEGMENT_PAIRS, _T7_P)


def table8() -> pd.DataFrame:
    """Table 8, averaged "incremental" error angle (Objective 3) per segment and set:
    ``segment``, ``set``, ``mean_angle_deg``; p values in :func:`table8_p`."""
    return _angle_frame(_T8_ROWS)


def table8_p() -> pd.DataFrame:
    """Table 8 p values: ``segment``, ``p_label`` ("***"), ``p_value`` (NaN), ``p_upper`` (0.001)."""
    return _p_frame("segment", SEGMENTS, _T8_P)


def table9() -> pd.DataFrame:
    """Table 9, error angle (deg) between different subsets of three repetitions (Objective 4):
    ``tex``, ``segment``, ``mean``, ``sd``; only the 18 published cells."""
    return _pm_frame("tex", _T9_ROWS, "segment", None)


def table10() -> pd.DataFrame:
    """Table 10, averaged error angle of Objective 4 per segment and set: ``segment``,
    ``set``, ``mean_angle_deg``; p values in :func:`table10_p`."""
    return _angle_frame(_T10_ROWS)


def table10_p() -> pd.DataFrame:
    """Table 10 p values; columns as :func:`table8_p`."""
    return _p_frame("segment", SEGMENTS, _T10_P)


def table11() -> pd.DataFrame:
    """Table 11, averaged error angle (deg) between matrices from different tests
    (Objective 5): ``tex_pair`` (e.g. "T1-T2"), ``tex_a``, ``tex_b``, ``segment``, ``mean``,
    ``sd``; only the 18 published cells."""
    frame = _pm_frame("tex_pair", _T11_ROWS, "segment", None)
    pairs = frame["tex_pair"].str.split("-", expand=True)
    frame.insert(1, "tex_a", pairs[0])
    frame.insert(2, "tex_b", pairs[1])
    return frame


# --------------------------------------------------------------------------------------
# Provenance: printed rows and every cell in long form
# --------------------------------------------------------------------------------------


def _printed_row_specs():
    """(table, printed row label, printed cells, printed column labels, kind) for every row."""
    seg_cols = tuple(_SEGMENT_LABEL[s] for s in SEGMENTS)
    imu_cols = tuple(_IMU_LABEL[i] for i in range(1, 10))
    for label, _col, printed in _T1_ROWS:
        yield 1, label, printed, _T1_COLUMNS, "value"
    for test, printed in _T2_ROWS:
        yield 2, test, printed, imu_cols, "yes_no"
    for tap, printed in _T3_ROWS:
        yield 3, tap, printed, seg_cols, "pm"
    for table, rows in ((4, _T4_ROWS), (5, _T5_ROWS)):
        for label, _test, printed in rows:
            yield table, label, printed, imu_cols, "value"
    for pair, cols, printed in _T6_ROWS:
        yield 6, _PAIR_LABEL[pair], printed, cols, "pm"
    pair_cols = tuple(_PAIR_LABEL[p] for p in SEGMENT_PAIRS)
    for label, _set, printed in _T7_ROWS:
        yield 7, label, printed, pair_cols, "pm"
    yield 7, _P_ROW, _T7_P, pair_cols, "p"
    for label, _set, printed in _T8_ROWS:
        yield 8, label, printed, seg_cols, "value"
    yield 8, _P_ROW, _T8_P, seg_cols, "p"
    for tex, segs, printed in _T9_ROWS:
        yield 9, tex, printed, tuple(_SEGMENT_LABEL[s] for s in segs), "pm"
    for label, _set, printed in _T10_ROWS:
        yield 10, label, printed, seg_cols, "value"
    yield 10, _P_ROW, _T10_P, seg_cols, "p"
    for pair, segs, printed in _T11_ROWS:
        yield 11, pair, printed, tuple(_SEGMENT_LABEL[s] for s in segs), "pm"


def printed_rows() -> pd.DataFrame:
    """Every transcribed table row as printed: ``table`` (1-11), ``row`` (printed row
    label) and ``text`` (the label and the cells, as they read in the extracted text)."""
    rows = [
        {"table": table, "row": label, "text": f"{label} {printed}"}
        for table, label, printed, _cols, _kind in _printed_row_specs()
    ]
    return pd.DataFrame(rows, columns=["table", "row", "text"])


def reference_values() -> pd.DataFrame:
    """Every published cell in long form, with the table, row and column it comes from.

    Columns ``table`` (1-11), ``row`` and ``column`` (the printed labels, e.g. "T6" and
    "Feet", or "Lateral set" and "Chest"), ``statistic`` ("value", "mean", "sd", "p" or
    "resettable"), ``value`` (float; Yes/No as 1.0/0.0; a p printed as stars is NaN) and
    ``printed`` (the cell's text, e.g. "0.803", "0.000", "**", "Yes").
    """
    out = []
    for table, label, printed, cols, kind in _printed_row_specs():
        base = {"table": table, "row": label}
        if kind == "pm":
            for col, (mean, sd) in zip(cols, _pm_cells(printed, len(cols)), strict=True):
                out.append({**base, "column": col, "statistic": "mean", "value": float(mean), "printed": mean})
                out.append({**base, "column": col, "statistic": "sd", "value": float(sd), "printed": sd})
            continue
        for col, token in zip(cols, _tokens(printed, len(cols)), strict=True):
            if kind == "yes_no":
                out.append({**base, "column": col, "statistic": "resettable",
                            "value": float(token == "Yes"), "printed": token})
            elif kind == "p":
                out.append({**base, "column": col, "statistic": "p",
                            "value": _p_value(token)[0], "printed": token})
            else:
                out.append({**base, "column": col, "statistic": "value", "value": float(token), "printed": token})
    return pd.DataFrame(out, columns=["table", "row", "column", "statistic", "value", "printed"])


# --------------------------------------------------------------------------------------
# Findings
# --------------------------------------------------------------------------------------


def _cell(frame: pd.DataFrame, value: str = "mean", **keys) -> float:
    mask = np.ones(len(frame), dtype=bool)
    for k, v in keys.items():
        mask &= (frame[k] == v).to_numpy()
    selected = frame.loc[mask, value]
    if len(selected) != 1:
        raise KeyError(f"{keys} selects {len(selected)} rows")
    return float(selected.iloc[0])


def _segment_means(frame: pd.DataFrame) -> pd.Series:
    return frame.groupby("segment")["mean"].mean()


def _tap_means(frame: pd.DataFrame) -> pd.Series:
    return frame.groupby("tap")["mean"].mean()


def _sets_split(frame: pd.DataFrame) -> bool:
    """Frontal smaller angle for the upper body, lateral smaller for the lower body."""
    wide = frame.pivot(index="segment", columns="set", values="mean_angle_deg")
    for segment in SEGMENTS:
        frontal, lateral = wide.loc[segment, "frontal"], wide.loc[segment, "lateral"]
        better = frontal < lateral if SEGMENT_REGION[segment] == "upper_body" else lateral < frontal
        if not better:
            return False
    return True


def _all_p_below(frame: pd.DataFrame, bound: float) -> bool:
    return bool((frame["p_upper"] <= bound).all())


# Checks: zero-argument callables returning True when the transcribed tables bear the
# finding out.  Only findings that the tables can decide have one.


def _chk_obj1_high() -> bool:
    return bool((table3()["mean"] > 0.95).mean() > 0.5)


def _chk_obj1_minimum() -> bool:
    t3 = table3()
    low = t3.loc[t3["mean"].idxmin()]
    return low["tap"] == "T6" and low["segment"] == "foot" and abs(low["mean"] - 0.8) < 0.05


def _chk_obj1_head() -> bool:
    t3 = table3()
    head = t3[t3["segment"] == "head"].set_index("tap")["mean"]
    return bool(
        (head.drop("T6") >= 0.995).all()
        and head["T6"] == 0.986
        and _segment_means(t3).idxmax() == "head"
    )


def _chk_obj1_waist_fast_tests() -> bool:
    t3 = table3()
    taps = _tap_means(t3)
    return bool(
        _segment_means(t3).idxmin() == "waist"
        and taps.idxmin() == "T6"
        and all(taps["T3"] < taps[t] for t in ("T1", "T4", "T5"))
    )


def _chk_obj1_waist_sitting() -> bool:
    waist = table3().query("segment == 'waist'").set_index("tap")["mean"]
    sitting = waist[["T2", "T3", "T4"]]
    return bool((sitting <= 0.95).all() and (sitting.max() < waist[["T1", "T5"]].min()))


def _chk_obj1_lower_t6() -> bool:
    t3 = table3()
    for segment in ("thigh", "shank", "foot"):
        by_tap = t3[t3["segment"] == segment].set_index("tap")["mean"]
        if not (by_tap["T6"] < 0.95 and by_tap.idxmin() == "T6"):
            return False
    return True


def _chk_obj1_box_edge() -> bool:
    return bool((table4().query("test == 'around_one_edge'")["correlation"] >= 0.998).all())


def _chk_obj1_box_random() -> bool:
    t4 = table4()
    random = t4.query("test == 'random_rotation'")["correlation"]
    edge = t4.query("test == 'around_one_edge'")["correlation"]
    return bool(abs(random.mean() - 0.97) < 0.01 and random.max() < edge.min())


def _chk_obj1_box_gyro() -> bool:
    acc = table4().query("test == 'random_rotation'").set_index("imu")["correlation"]
    gyr = table5().query("test == 'random_rotation'").set_index("imu")["correlation"]
    return bool((gyr > acc).all())


def _chk_obj2_similar() -> bool:
    wide = table7().pivot(index="segment_pair", columns="set", values="mean")
    return bool(((wide["lateral"] - wide["frontal"]).abs() <= 0.005).all())


def _chk_obj2_head_chest() -> bool:
    wide = table7().pivot(index="segment_pair", columns="set", values="mean")
    p = table7_p().set_index("segment_pair")
    hc = wide.loc["head-chest"]
    return bool(
        hc["lateral"] > hc["frontal"]
        and hc["lateral"] - hc["frontal"] < 0.01
        and p.loc["head-chest", "p_label"] == "**"
        and p.loc["head-chest", "p_upper"] == 0.01
        and p.loc["thighs-shanks", "p_value"] == 0.682
    )


def _chk_obj3_sets() -> bool:
    return _sets_split(table8()) and _all_p_below(table8_p(), 0.001)


def _chk_obj4_over_1() -> bool:
    t9 = table9()
    over = set(zip(*(t9.loc[t9["mean"] > 1.0, k] for k in ("tex", "segment"))))
    t5_or_feet = (t9["tex"] == "T5") | (t9["segment"] == "foot")
    expected = set(zip(*(t9.loc[t5_or_feet, k] for k in ("tex", "segment"))))
    return len(expected) == 5 and over == expected


def _chk_obj4_sets() -> bool:
    return _sets_split(table10()) and _all_p_below(table10_p(), 0.001)


def _chk_obj5_higher() -> bool:
    t11 = _segment_means(table11())
    t9 = _segment_means(table9())
    t8 = table8().groupby("segment")["mean_angle_deg"].max()
    return bool(all(t11[s] > t9[s] and t11[s] > t8[s] for s in SEGMENTS))


def _t11(tex_pair: str, segment: str) -> float:
    return _cell(table11(), tex_pair=tex_pair, segment=segment)


def _chk_obj5_head_chest_small() -> bool:
    t11 = table11()
    return bool((t11[t11["segment"].isin(["head", "chest"])]["mean"] < 5.0).all())


def _chk_obj5_waist() -> bool:
    return _t11("T1-T2", "waist") > _t11("T2-T3", "waist") and _t11("T1-T3", "waist") > _t11("T2-T3", "waist")


def _chk_obj5_thighs_t3() -> bool:
    return _t11("T3-T5", "thigh") > 10 and _t11("T3-T6", "thigh") > 10


def _chk_obj5_thighs_t5_t6() -> bool:
    return _t11("T5-T6", "thigh") < 5


def _chk_obj5_shanks() -> bool:
    return _t11("T4-T5", "shank") < 5 and _t11("T4-T6", "shank") < 5 and _t11("T5-T6", "shank") >= 5


def _chk_obj5_feet_range() -> bool:
    feet = table11().query("segment == 'foot'")
    return sorted(feet["tex_pair"]) == ["T4-T5", "T4-T6", "T5-T6"] and bool(feet["mean"].between(8, 10).all())


def _chk_obj5_feet_8_5() -> bool:
    return bool((table11().query("segment == 'foot'")["mean"] > 8.5).all())


def _chk_obj5_t3_upper() -> bool:
    t11 = table11()
    upper = t11[t11["tex_pair"].isin(["T1-T3", "T2-T3"]) & t11["segment"].isin(["head", "chest", "waist"])]
    return len(upper) == 6 and upper["mean"].max() == 5.39


def _chk_obj5_t6_lower() -> bool:
    t11 = table11()
    lower = t11[t11["tex_pair"].isin(["T4-T6", "T5-T6"]) & t11["segment"].isin(["thigh", "shank"])]
    return len(lower) == 3 and lower["mean"].max() == 5.12


def _chk_obj5_t3_thighs() -> bool:
    top_two = table11().nlargest(2, "mean")
    return sorted(top_two["tex_pair"]) == ["T3-T5", "T3-T6"] and bool((top_two["segment"] == "thigh").all())


def _recommended_cells() -> pd.DataFrame:
    t11 = table11()
    upper = t11["tex_pair"].isin(["T1-T3", "T2-T3"]) & t11["segment"].isin(["head", "chest", "waist"])
    lower = t11["tex_pair"].isin(["T4-T6", "T5-T6"]) & t11["segment"].isin(["thigh", "shank"])
    return t11[upper | lower]


def _chk_obj5_recommendation() -> bool:
    cells = _recommended_cells()
    return len(cells) == 9 and cells["mean"].max() <= 5.5 and cells["mean"].mean() < 5


def _chk_obj5_projection() -> bool:
    angle = math.radians(15)
    return abs(math.cos(angle) - 0.97) < 0.005 and abs(math.sin(angle) - 0.26) < 0.005


def _chk_disc_correlation() -> bool:
    lowest_two = set(_segment_means(table3()).nsmallest(2).index)
    between_segments = pd.concat([table6()["mean"], table7()["mean"]])
    return lowest_two == {"waist", "foot"} and bool((between_segments > 0.95).all())


def _chk_disc_sets() -> bool:
    return _sets_split(table8()) and _sets_split(table10())


def _chk_disc_obj4() -> bool:
    t9 = table9()
    rest = t9[(t9["tex"] != "T5") & (t9["segment"] != "foot")]
    return t9["mean"].max() < 2.1 and rest["mean"].max() < 1.0


def _chk_disc_natural() -> bool:
    t9 = table9().set_index(["tex", "segment"])["mean"]
    for segment in ("thigh", "shank", "foot"):
        natural = [t9[(t, segment)] for t in ("T3", "T6") if (t, segment) in t9.index]
        designed = [t9[(t, segment)] for t in ("T4", "T5") if (t, segment) in t9.index]
        if not natural or not designed or max(natural) >= min(designed):
            return False
    return True


def _chk_disc_obj5() -> bool:
    t11 = table11()
    t3_thighs = t11["tex_pair"].isin(["T3-T5", "T3-T6"]) & (t11["segment"] == "thigh")
    rest = t11[(t11["segment"] != "foot") & ~t3_thighs]
    return rest["mean"].max() <= 5.5 and t11["mean"].max() <= 15


def _chk_conclusion() -> bool:
    return _chk_obj5_recommendation() and _chk_obj5_feet_8_5()


# (id, objectives, section, text, evidence, claim, check, note)
_FINDINGS: tuple[tuple, ...] = (
    # ---- Objective 1 (section 3.1) ----
    ("obj1_high_correlation", (1,), "3.1",
     "under most circumstances, the correlation is high (over 0.95) between the two sensors "
     "placed on the frontal and lateral sides of the same body segment",
     "Figure 6; Table 3",
     {"quantity": "frontal-lateral acceleration correlation", "relation": ">", "value": 0.95,
      "scope": "most Tex, Tap and segments"},
     _chk_obj1_high,
     "check: more than half of Table 3's (Tex-averaged) cells are over 0.95 (29 of 36)"),
    ("obj1_minimum_about_0_8", (1,), "3.1",
     "In some of the cases, however, the correlation is relative lower (less than or equal to "
     "0.95) and the minimum is at around 0.8",
     "Figure 6; Table 3",
     {"quantity": "frontal-lateral acceleration correlation", "relation": "min ~", "value": 0.8,
      "where": {"tap": "T6", "segment": "foot"}},
     _chk_obj1_minimum,
     "Figure 6 has per-Tex values; the Tex-averaged minimum of Table 3 is 0.803 (T6, feet)"),
    ("obj1_tap_segment_not_tex", (1,), "3.1",
     "the correlation and averaged RMS difference are not related with Tex but highly related "
     "with Tap and body segment",
     "Figure 6", None, None,
     "not decidable from Table 3, which is averaged over Tex"),
    ("obj1_head_highest", (1,), "3.1",
     "The head, which is the most rigid body segment in our experiment, achieves that highest "
     "correlation (all over 0.995, except 0.986 in T6)",
     "Table 3",
     {"quantity": "frontal-lateral acceleration correlation", "where": {"segment": "head"},
      "relation": ">=", "value": 0.995, "except": {"tap": "T6", "value": 0.986}},
     _chk_obj1_head,
     "Table 3 prints T3 head as 0.995, so 'over' means >= 0.995.  The head has the highest "
     "Tap-averaged correlation but is not the highest in every Tap (T1: thighs 0.998, "
     "shanks and feet 0.999; T3: feet 0.996)"),
    ("obj1_waist_and_fast_tests_lower", (1,), "3.1",
     "the correlation is relatively lower for segments prone to soft tissue artifacts for "
     "example the waist, or during the tests having fast movement for example sit-to-stand "
     "(T3) and walking (T6)",
     "Figure 6; Table 3", None, _chk_obj1_waist_fast_tests,
     "check: waist has the lowest Tap-averaged mean, T6 the lowest segment-averaged mean, T3 "
     "is below T1, T4, T5; T2 (waist 0.841) averages below T3"),
    ("obj1_waist_sitting", (1,), "3.1",
     "The waist in T2, T3, T4 is affected by the artifact of soft tissue underneath the "
     "lateral sensor when sitting on/onto a chair",
     "Table 3", None, _chk_obj1_waist_sitting,
     "check: waist T2, T3, T4 (0.841, 0.902, 0.950) <= 0.95 and below waist T1, T5"),
    ("obj1_lower_limbs_t6", (1,), "3.1",
     "the lower limbs in T6 are affected by soft tissue artifacts because of muscle "
     "contraction under the sensors",
     "Table 3", None, _chk_obj1_lower_t6,
     "check: thighs, shanks, feet in T6 are below 0.95 and their lowest Tap"),
    ("obj1_box_around_one_edge", (1,), "3.1",
     "The results (Table 4) show high correlation between the frontal lateral sensor pairs, "
     "especially when rotation around one axis (correlation larger or equal to 0.998)",
     "Table 4",
     {"quantity": "box acceleration correlation", "where": {"test": "around_one_edge"},
      "relation": ">=", "value": 0.998},
     _chk_obj1_box_edge, None),
    ("obj1_box_random_rotation", (1,), "3.1",
     "The lower acceleration correlation (around 0.97) in the random rotation is due to "
     "centrifugal acceleration",
     "Table 4",
     {"quantity": "box acceleration correlation", "where": {"test": "random_rotation"},
      "relation": "~", "value": 0.97},
     _chk_obj1_box_random,
     "Table 4 random rotation: 0.947-0.976, mean 0.966"),
    ("obj1_box_gyro_higher", (1,), "3.1",
     "This can be seen from the high correlation on angular velocity in Table 5",
     "Tables 4-5", None, _chk_obj1_box_gyro,
     "read as: in random rotation the angular velocity correlation (Table 5) is higher than "
     "the acceleration correlation (Table 4) for every IMU; around one edge Table 5 is not "
     "uniformly higher (e.g. IMU5 0.996 vs 0.998)"),
    # ---- Objective 2 (section 3.2) ----
    ("obj2_tap_segment_not_tex", (2,), "3.2",
     "correlation is related strongly with Tap and body segment but not with Tex",
     "Figure 8; Table 6", None, None, "not decidable from the Tex-averaged Table 6"),
    ("obj2_sets_similar", (2,), "3.2",
     "The results suggest that the two sets have similar performance on correlation.",
     "Table 7", None, _chk_obj2_similar,
     "check: the two sets' mean correlations differ by at most 0.005 for both pairs"),
    ("obj2_head_chest_lateral_better", (2,), "3.2",
     "for head-chest body segment pair the Lateral Set is significantly better than the "
     "Frontal/back Set in the paired t-test, the difference in averaged correlation value is "
     "marginal",
     "Table 7",
     {"quantity": "head-chest correlation, lateral - frontal", "relation": ">", "value": 0.0,
      "p_upper": 0.01},
     _chk_obj2_head_chest,
     "0.970 vs 0.966, p < 0.01 (**); thighs-shanks 0.977 vs 0.977, p = 0.682"),
    # ---- Objective 3 (section 3.3) ----
    ("obj3_incremental_converges", (3,), "3.3",
     "the rotation matrix R is gradually converging to zero, and the change in R decreases as "
     "increase of the number of repetitions",
     "Figure 9",
     {"quantity": "averaged incremental error angle (deg)", "relation": "decreasing",
      "with": "number of repetitions"},
     None, "Figure 9 is not transcribed"),
    ("obj3_incremental_max_2_5", (3,), "3.3",
     "The maximum of averaged error angle is less than 2.5° for all the Tex and body segments",
     "Figure 9",
     {"quantity": "averaged incremental error angle (deg)", "relation": "max <", "value": 2.5,
      "scope": "all Tex and segments"},
     None, "Figure 9 is not transcribed; Table 8's pooled means (max 1.280) are consistent"),
    ("obj3_incremental_below_1_after_3", (3,), "3.3",
     "after including three repetitions the change caused by adding one more repetition in R "
     "is less than one degree",
     "Figure 9; Discussion",
     {"quantity": "averaged incremental error angle (deg)", "relation": "<", "value": 1.0,
      "scope": "from 3 to 4 and 4 to 5 repetitions"},
     None, "Figure 9 is not transcribed; the Discussion repeats it"),
    ("obj3_to_last_lower_limbs_larger", (3,), "3.3",
     "the lower limbs (thighs, shanks and feet) showed relatively larger change compared with "
     "the upper body, although the maximum change for all segments is still less than 3 degrees",
     "Figure 10",
     {"quantity": "averaged 'to last' error angle (deg)", "relation": "max <", "value": 3.0,
      "and": "lower limbs > upper body"},
     None, "Figure 10 is not transcribed"),
    ("obj3_to_last_waist_feet_highest", (3,), "3.3",
     "The waist and feet have the highest change within the upper body and the lower limbs, "
     "respectively.",
     "Figure 10",
     {"quantity": "averaged 'to last' error angle (deg)", "relation": "argmax",
      "value": {"upper_body": "waist", "lower_body": "foot"}},
     None, "Figure 10 is not transcribed"),
    ("obj3_t6_smaller_than_t5", (3,), "3.3",
     "for all the segments in lower limbs, T6 (7 m walking) has much smaller change compared "
     "with T5 (standing and swing legs), when increasing the number of repetitions from 1 to 5",
     "Figure 10",
     {"quantity": "averaged 'to last' error angle (deg)", "relation": "T6 < T5",
      "scope": ["thigh", "shank", "foot"]},
     None, "Figure 10 is not transcribed"),
    ("obj3_frontal_upper_lateral_lower", (3,), "3.3",
     "The results showed that the Frontal/back Set is better for the upper body, having higher "
     "correlation, while the Lateral Set is better for the lower limbs.",
     "Table 8", None, _chk_obj3_sets,
     "Table 8 reports error angles (smaller is better) although the text says 'higher "
     "correlation'; all p < 0.001"),
    ("obj3_thighs_t3_exception", (3,), "3.3",
     "The exceptions, however, are the thighs calibrated in T3 (chair standing), for which the "
     "Frontal/back Set is significantly better (p value less than 0.001) than the Lateral Set.",
     "text only",
     {"quantity": "incremental error angle, thigh, Tex T3", "relation": "frontal < lateral",
      "p_upper": 0.001},
     None, "Table 8 pools all Tex, where lateral thighs are better (0.629 vs 0.734)"),
    # ---- Objective 4 (section 3.4) ----
    ("obj4_t5_and_feet_over_1", (4,), "3.4",
     "we find that the T5 and the feet had averaged difference larger than 1 degree",
     "Table 9",
     {"quantity": "error angle between 3-repetition subsets (deg)", "relation": ">", "value": 1.0,
      "exactly_where": "tex T5 or segment foot"},
     _chk_obj4_over_1,
     "check: the cells over 1 degree are exactly T5 (all) and the feet (T4, T5, T6)"),
    ("obj4_frontal_upper_lateral_lower", (4,), "3.4",
     "The Frontal/back Set is more reliable for the upper body, while the Lateral Set is more "
     "reliable for the lower body except the thighs in T3, see Table 10.",
     "Table 10", None, _chk_obj4_sets,
     "the T3 thighs exception is not visible in Table 10, which pools all Tex"),
    # ---- Objective 5 (section 3.5) ----
    ("obj5_higher_than_obj3_obj4", (5,), "3.5",
     "in general the error angles between R estimated from different Tex are higher than the "
     "ones we obtained in Objective 3 and Objective 4",
     "Tables 8, 9, 11", None, _chk_obj5_higher,
     "check: per segment, the mean of Table 11 exceeds the mean of Table 9 and both sets of Table 8"),
    ("obj5_head_chest_small", (5,), "3.5",
     "For the upper body, especially for the head and chest, the difference between the R "
     "generated from different tests are small.",
     "Table 11", None, _chk_obj5_head_chest_small,
     "check: head and chest all below 5 degrees (1.17-3.77)"),
    ("obj5_waist_t1", (5,), "3.5",
     "The waist shows slightly larger difference between T1 and T2 or T3, which is because T2 "
     "and T3 includes sitting while T1 is standing.",
     "Table 11", None, _chk_obj5_waist,
     "check: waist T1-T2 (4.67) and T1-T3 (5.39) above T2-T3 (3.05)"),
    ("obj5_thighs_t3_over_10", (5,), "3.5",
     "the thighs bore large difference (over 10 degrees) between T3 and T5 or T6",
     "Table 11",
     {"quantity": "error angle between tests (deg)", "where": {"segment": "thigh",
      "tex_pair": ["T3-T5", "T3-T6"]}, "relation": ">", "value": 10.0},
     _chk_obj5_thighs_t3, None),
    ("obj5_thighs_t5_t6_below_5", (5,), "3.5",
     "while the difference between T5 and T6 is relatively low (less than 5 degrees)",
     "Table 11",
     {"quantity": "error angle between tests (deg)", "where": {"segment": "thigh",
      "tex_pair": "T5-T6"}, "relation": "<", "value": 5.0},
     _chk_obj5_thighs_t5_t6, None),
    ("obj5_shanks_below_5_except_t5_t6", (5,), "3.5",
     "The shanks have better results, having all the differences lower than 5 degrees except "
     "between T5 and T6.",
     "Table 11",
     {"quantity": "error angle between tests (deg)", "where": {"segment": "shank"},
      "relation": "<", "value": 5.0, "except": {"tex_pair": "T5-T6"}},
     _chk_obj5_shanks, "T5-T6 shanks is 5.12"),
    ("obj5_feet_8_to_10", (5,), "3.5",
     "The feet, however, has the differences are ranging from 8 to 10 degrees for all the test "
     "pairs (T4-T5, T4-T6, T5-T6)",
     "Table 11",
     {"quantity": "error angle between tests (deg)", "where": {"segment": "foot"},
      "relation": "between", "value": (8.0, 10.0)},
     _chk_obj5_feet_range, None),
    ("obj5_feet_over_8_5", (5,), "3.5",
     "for feet, the error angles are in average larger than 8.5 degree between all the pairs "
     "of T4, T5 and T6",
     "Table 11",
     {"quantity": "error angle between tests (deg)", "where": {"segment": "foot"},
      "relation": ">", "value": 8.5},
     _chk_obj5_feet_8_5, None),
    ("obj5_t3_upper_max_5_39", (5,), "3.5",
     "For upper body (head, chest, waist), T3 can be competitive with T1 and T2, with the "
     "averaged error angle in maximum 5.39 degree.",
     "Table 11",
     {"quantity": "error angle between tests (deg)", "where": {"tex_pair": ["T1-T3", "T2-T3"],
      "segment": ["head", "chest", "waist"]}, "relation": "max ==", "value": 5.39},
     _chk_obj5_t3_upper, None),
    ("obj5_t6_lower_max_5_12", (5,), "3.5",
     "For thighs and shanks, T6 can be competitive with T4 and T5, with the averaged error "
     "angle in maximum lower than 5.12 degree.",
     "Table 11",
     {"quantity": "error angle between tests (deg)", "where": {"tex_pair": ["T4-T6", "T5-T6"],
      "segment": ["thigh", "shank"]}, "relation": "max ==", "value": 5.12},
     _chk_obj5_t6_lower,
     "printed 'in maximum lower than 5.12' but the maximum (T5-T6 shanks) is 5.12; the check "
     "takes max == 5.12"),
    ("obj5_t3_thighs_not_desirable", (5,), "3.5",
     "However, it seems to be not desirable to use T3 for thighs' anatomical calibration.",
     "Table 11", None, _chk_obj5_t3_thighs,
     "check: T3-T5 and T3-T6 thighs (13.66, 10.24) are the two largest cells of Table 11"),
    ("obj5_recommendation", (5,), "3.5",
     "we recommend to use StS test (T3) for anatomical calibration of head, chest and waist, "
     "and use walking test (T6) for anatomical calibration of thighs and shanks. In such cases, "
     "the error angle would be around and less than 5 degrees in average compared with the "
     "tests designed for anatomical calibration.",
     "Table 11",
     {"recommended_tex": {"head": "T3", "chest": "T3", "waist": "T3", "thigh": "T6", "shank": "T6"},
      "quantity": "error angle to the designed tests (deg)", "relation": "around or <", "value": 5.0},
     _chk_obj5_recommendation,
     "check: the 9 cells (T1-T3, T2-T3 upper body; T4-T6, T5-T6 thighs and shanks) are at most "
     "5.5 (max 5.39) and average below 5; no foot recommendation"),
    ("obj5_projection_example", (5,), "3.5",
     "the error angle between the sagittal plane and the estimated x0-z0 plane is 15 degree "
     "... over 97% (cos(15°)) of the motion amplitude on sagittal plane will still remain on "
     "the estimated x0-z0 plane ... at maximum about 26% (sin(15°)) of the predominant "
     "movements on sagittal plane is projected to the estimated y0-z0 plane",
     "text (arithmetic)",
     {"angle_deg": 15.0, "cos": 0.97, "sin": 0.26}, _chk_obj5_projection,
     "cos(15°) = 0.966, i.e. about 97% but not 'over 97%'; sin(15°) = 0.259"),
    # ---- Discussion (section 4) ----
    ("disc_correlation_high_except_waist_feet", (1, 2), "4",
     "the correlations are overall high between sensors on different sides of the same body "
     "segment, and between the sensors on the different body segments when they are moving "
     "together, except for the waist and the feet",
     "Tables 3, 6, 7", None, _chk_disc_correlation,
     "check: waist and feet have the two lowest Tap-averaged means in Table 3 (feet 0.9628 "
     "vs thighs 0.9633, a near tie); Tables 6-7 all over 0.95"),
    ("disc_frontal_upper_lateral_lower", (2, 3, 4, 5), "4",
     "Concerning the sensor placement on different sides of the same body segment, we find "
     "(Objective 2 to Objective 5) that in general the Frontal/back Set is better for the upper "
     "body, while the Lateral Set is better for the lower body.",
     "Tables 8, 10", None, _chk_disc_sets,
     "holds for Tables 8 and 10; in Table 7 (Objective 2) the Lateral Set is the better one "
     "for head-chest (0.970 vs 0.966, p < 0.01) and the sets tie for thighs-shanks"),
    ("disc_obj4_below_2_1", (4,), "4",
     "the averaged difference between the matrices generated from different combinations of "
     "three repetitions are less than 2.1 degrees and even less than 1 degree excluding T5 and "
     "both feet (Objective 4)",
     "Table 9",
     {"quantity": "error angle between 3-repetition subsets (deg)", "relation": "<", "value": 2.1,
      "and": {"excluding": "T5 and feet", "relation": "<", "value": 1.0}},
     _chk_disc_obj4, "Table 9's maximum is 1.635 (T5 feet)"),
    ("disc_natural_motions_fewer_repetitions", (3, 4), "4",
     "in more natural movements, such as sit-to-stand (T3) and walking (T6), while the "
     "distribution of the accelerations is not a single neat plane, the repeatability of these "
     "motions are high. Therefore, fewer repetitions are needed to stabilize the alignment "
     "matrix compared with less disperse but more unnatural motions, such as lifting shank in "
     "T4 and swinging leg in T5.",
     "Figures 9-10; Table 9", None, _chk_disc_natural,
     "check (Table 9): for thighs, shanks and feet every published T3/T6 value is below every "
     "published T4/T5 value"),
    ("disc_obj5_close_to_5", (5,), "4",
     "From Objective 5 we know that this difference is close to or less than 5 degree, in "
     "exception of the ones related with feet or T3 thighs. Including them, in the extreme case "
     "the difference between matrices can be in average as large as 15 degrees.",
     "Table 11",
     {"quantity": "error angle between tests (deg)", "relation": "<=~", "value": 5.0,
      "excluding": "feet and T3 thighs", "extreme": 15.0},
     _chk_disc_obj5,
     "Table 11's largest cell is 13.66 (T3-T5 thighs), not 15"),
    # ---- Conclusions (section 5) ----
    ("concl_motion_tests_similar_except_feet", (5,), "5",
     "the anatomical calibrations performed with motion tests (StS and walking) are similar to "
     "the ones obtained with movements specifically designed for upper and lower body "
     "anatomical calibration respectively, except for feet",
     "Table 11", None, _chk_conclusion,
     "same check as obj5_recommendation plus obj5_feet_over_8_5"),
)


def _as_bool(check):
    """``check`` with its result coerced to a plain :class:`bool` (numpy bools included)."""
    if check is None:
        return None

    @functools.wraps(check)
    def wrapped() -> bool:
        return bool(check())

    return wrapped


#: The checks, coerced to return plain bools, by finding id.
_CHECKS = {row[0]: _as_bool(row[6]) for row in _FINDINGS}
if len(_CHECKS) != len(_FINDINGS):
    raise ValueError("duplicate finding ids")


def findings() -> pd.DataFrame:
    """The paper's qualitative findings, one row each.

    Columns
    -------
    id
        Short stable identifier, e.g. ``"obj5_thighs_t3_over_10"``.
    objective
        The (first) objective, 1-5.
    objectives
        All objectives the statement is about, a tuple of ints.
    section
        Section of the paper: "3.1"-"3.5" (Results), "4" (Discussion), "5" (Conclusions).
    text
        The statement, quoted from the paper (``R`` stands for the printed ``0_i R``;
        elisions are marked "...").
    evidence
        Where the paper supports it (table, figure, or text only).
    claim
        A machine-readable form of the numeric content (dict) or None.  Figure-based claims
        (Figures 6, 8-10 are not transcribed) are kept here for checking a reproduction.
    check
        A zero-argument callable that returns True when the transcribed tables bear the
        finding out, or None when the tables cannot decide it.
    note
        What the check tests, or where the text and the tables disagree, or None.
    """
    rows = [
        {
            "id": fid,
            "objective": objectives[0],
            "objectives": objectives,
            "section": section,
            "text": text,
            "evidence": evidence,
            "claim": copy.deepcopy(claim),
            "check": _CHECKS[fid],
            "note": note,
        }
        for fid, objectives, section, text, evidence, claim, check, note in _FINDINGS
    ]
    return pd.DataFrame(
        rows,
        columns=["id", "objective", "objectives", "section", "text", "evidence", "claim", "check", "note"],
    )
