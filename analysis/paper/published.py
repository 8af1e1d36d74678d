"""The published values of Kong et al. 2016, typed in once, as reference data.

Source
------
Weisheng Kong, Salvatore Sessa, Massimiliano Zecca and Atsuo Takanishi, *Anatomical
Calibration through Post-Processing of Standard Motion Tests Data*, Sensors 2016, 16(12),
2011.  DOI `10.3390/s16122011 <https://doi.org/10.3390/s16122011>`_.

Every number below was transcribed **by hand** from the published Tables 1-11, read in
the text extracted from the paper (:data:`SOURCE_TEXT`, ``<shared>/seeds/000_26d82d0d697a5043.txt``).
The paper's qualitative findings, with the checks that decide them on these (or on
reproduced) tables, are in :mod:`analysis.paper.findings`.  Each printed table row is
stored once, *as printed* (the string that appears in the text, e.g.
``"T6 0.986± 0.013 ..."``), and parsed; :func:`printed_rows` returns those strings with
their table and row so that the transcription can be checked against the text verbatim,
and :func:`reference_values` returns every cell in long form (table, printed row, printed
column, statistic, value, printed string).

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
* Text/table tensions are recorded in the notes of :mod:`analysis.paper.findings` (e.g. the
  head is "over 0.995" although T3 is printed 0.995, "in maximum lower than 5.12 degree"
  although the maximum is 5.12, "over 97% (cos(15°))" although cos 15° = 0.966).

Public API
----------
``SEGMENTS``, ``SEGMENT_REGION``, ``IMU_SEGMENT``, ``IMU_SIDE``, ``TESTS``, ``SETS``,
``SEGMENT_PAIRS``, ``BOX_TESTS``, ``CITATION``, ``DOI``, ``SOURCE_TEXT``;
``table1``, ``table1_summary``, ``table2`` ... ``table11``, ``table7_p``, ``table8_p``,
``table10_p``, ``printed_rows``, ``reference_values``.
"""

from __future__ import annotations

import math
import re

import pandas as pd

from analysis import protocol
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
]

CITATION = (
    "Kong, W.; Sessa, S.; Zecca, M.; Takanishi, A. Anatomical Calibration through "
    "Post-Processing of Standard Motion Tests Data. Sensors 2016, 16(12), 2011."
)
DOI = "10.3390/s16122011"
#: The extracted text the values were transcribed from (outside the repository).
SOURCE_TEXT = SHARED_DIR / "seeds" / "000_26d82d0d697a5043.txt"

#: Body segments, in the paper's column order (Tables 3, 8-11): :data:`analysis.protocol.SEGMENTS`.
SEGMENTS: tuple[str, ...] = protocol.SEGMENTS
#: The paper's "Upper Body" / "Lower Body" column groups.
SEGMENT_REGION: dict[str, str] = {s: "upper_body" if s in protocol.UPPER_BODY else "lower_body" for s in SEGMENTS}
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
TESTS: tuple[str, ...] = protocol.MOTION_TESTS
#: Sensor sets: the paper's "Frontal/back Set" and "Lateral Set".
SETS: tuple[str, ...] = protocol.SETS
#: Segment pairs of Objective 2 (Tables 6-7).
SEGMENT_PAIRS: tuple[str, ...] = tuple(protocol.SEGMENT_PAIRS)
#: The two aluminium-box tests (Tables 4-5), as keys of the published tables.
BOX_TESTS: tuple[str, ...] = tuple(label.replace(" ", "_") for label in protocol.BOX_TESTS.values())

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
    """Table 1, the printed Mean and SD (sample SD, n - 1).

    Columns ``statistic`` ("mean", "sd"), ``age``, ``height_cm``, ``weight_kg``, ``bmi``.
    """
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
    """Table 3, frontal/lateral acceleration correlation per Tap and segment (averaged over Tex).

    Columns ``tap``, ``segment``, ``mean``, ``sd``; 36 rows.
    """
    return _pm_frame("tap", _T3_ROWS, "segment", SEGMENTS)


def _box_frame(rows) -> pd.DataFrame:
    out = []
    for _label, test, printed in rows:
        for imu, token in zip(range(1, 10), _tokens(printed, 9), strict=True):
            out.append({"test": test, "imu": imu, "correlation": float(token)})
    return pd.DataFrame(out, columns=["test", "imu", "correlation"])


def table4() -> pd.DataFrame:
    """Table 4, acceleration correlation of the sensor pairs on the aluminium box.

    Columns ``test`` ("around_one_edge", "random_rotation"), ``imu`` (1-9), ``correlation``.
    """
    return _box_frame(_T4_ROWS)


def table5() -> pd.DataFrame:
    """Table 5, angular velocity correlation on the aluminium box; columns as :func:`table4`."""
    return _box_frame(_T5_ROWS)


def table6() -> pd.DataFrame:
    """Table 6, acceleration correlation between body segments.

    Columns ``segment_pair``, ``tap``, ``mean``, ``sd``; only the three published cells
    (head-chest T1, T2; thighs-shanks T5).
    """
    return _pm_frame("segment_pair", _T6_ROWS, "tap", None)


def table7() -> pd.DataFrame:
    """Table 7, correlation per segment pair and sensor set.

    Columns ``segment_pair``, ``set`` ("frontal", "lateral"), ``mean``, ``sd``; p values in
    :func:`table7_p`.
    """
    out = []
    for _label, set_name, printed in _T7_ROWS:
        for pair, (mean, sd) in zip(SEGMENT_PAIRS, _pm_cells(printed, 2), strict=True):
            out.append({"segment_pair": pair, "set": set_name, "mean": float(mean), "sd": float(sd)})
    return pd.DataFrame(out, columns=["segment_pair", "set", "mean", "sd"])


def table7_p() -> pd.DataFrame:
    """Table 7, paired t-test frontal vs lateral.

    Columns ``segment_pair``, ``p_label`` (as printed: "**", "0.682"), ``p_value`` (0.682 or
    NaN), ``p_upper`` (0.01 for "**", else NaN).
    """
    return _p_frame("segment_pair", SEGMENT_PAIRS, _T7_P)


def table8() -> pd.DataFrame:
    """Table 8, averaged "incremental" error angle (Objective 3) per segment and set.

    Columns ``segment``, ``set``, ``mean_angle_deg``; p values in :func:`table8_p`.
    """
    return _angle_frame(_T8_ROWS)


def table8_p() -> pd.DataFrame:
    """Table 8 p values: ``segment``, ``p_label`` ("***"), ``p_value`` (NaN), ``p_upper`` (0.001)."""
    return _p_frame("segment", SEGMENTS, _T8_P)


def table9() -> pd.DataFrame:
    """Table 9, error angle (deg) between different subsets of three repetitions (Objective 4).

    Columns ``tex``, ``segment``, ``mean``, ``sd``; only the 18 published cells.
    """
    return _pm_frame("tex", _T9_ROWS, "segment", None)


def table10() -> pd.DataFrame:
    """Table 10, averaged error angle of Objective 4 per segment and set.

    Columns ``segment``, ``set``, ``mean_angle_deg``; p values in :func:`table10_p`.
    """
    return _angle_frame(_T10_ROWS)


def table10_p() -> pd.DataFrame:
    """Table 10 p values; columns as :func:`table8_p`."""
    return _p_frame("segment", SEGMENTS, _T10_P)


def table11() -> pd.DataFrame:
    """Table 11, averaged error angle (deg) between matrices from different tests (Objective 5).

    Columns ``tex_pair`` (e.g. "T1-T2"), ``tex_a``, ``tex_b``, ``segment``, ``mean``, ``sd``;
    only the 18 published cells.
    """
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
    """Every transcribed table row as printed.

    Columns ``table`` (1-11), ``row`` (printed row label) and ``text`` (the label and the
    cells, as they read in the extracted text).
    """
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
