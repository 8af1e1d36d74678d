"""Repeatability is not accuracy: Tables 9 and 11 on the requirement-meeting calibrations, and the two side by side.

The paper's Tables 9 (test-retest angle, eq. 15) and 11 (cross-test angle, eq. 16) measure
how much two calibrations of one sensor *agree*.  Its Table 2 decides which test calibrates
which site, so calibrations whose motion fails the paper's own three requirements stay in
them (e.g. the simulated waist in T2: no calibration meets them, test-retest 0.04 deg, 4.3 deg
from the truth).  Here, stated once:

* A calibration *meets the requirements* when its pooled motion (all repetitions of one
  test) does: :attr:`analysis.method.calibration.Calibration.meets_requirements` (sagittal
  share >= 0.8, pitch share >= 0.8 where it can be judged, range of motion > 30 deg).
* :func:`meeting_requirements` keeps the rows of a Table 9 frame whose ``(subject, sensor,
  tex)`` calibration meets them, and the rows of a Table 11 frame whose *both* tests' do.
* :func:`repeatability_vs_accuracy`: per site (segment) and test, the median test-retest
  angle beside the median error against the simulated truth and the share of calibrations
  meeting the requirements; drawn by :func:`analysis.study.figures.figure_repeatability_vs_accuracy`.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from analysis.errors import InputError
from analysis.study.objectives import StudyCalibrations

__all__ = [
    "REQUIREMENT_COLUMNS",
    "REPEATABILITY_COLUMNS",
    "requirement_flags",
    "meeting_requirements",
    "repeatability_vs_accuracy",
    "repeatability_headline",
]

#: Columns of :func:`requirement_flags`.
REQUIREMENT_COLUMNS: tuple[str, ...] = ("subject_id", "sensor_id", "tex", "meets_requirements")
#: Columns of :func:`repeatability_vs_accuracy`.
REPEATABILITY_COLUMNS: tuple[str, ...] = (
    "segment", "tex", "n", "share_meeting_requirements", "median_retest_angle_deg", "median_error_deg",
)


def requirement_flags(calibrations: StudyCalibrations) -> pd.DataFrame:
    """Whether each calibration from all repetitions of one test meets the paper's requirements.

    Parameters
    ----------
    calibrations
        From :func:`analysis.study.objectives.calibrate_study`.

    Returns
    -------
    pandas.DataFrame
        :data:`REQUIREMENT_COLUMNS`, one row per ``(subject_id, sensor_id, tex)`` that calibrated.
    """
    rows = []
    for subject_id, sensor_id, tex in sorted(calibrations.subsets):
        calibration = calibrations.full(subject_id, sensor_id, tex)
        if calibration is not None:
            rows.append((subject_id, sensor_id, tex, bool(calibration.meets_requirements)))
    return pd.DataFrame(rows, columns=list(REQUIREMENT_COLUMNS))


def meeting_requirements(frame: pd.DataFrame, flags: pd.DataFrame) -> pd.DataFrame:
    """The rows of a Table 9 or Table 11 frame whose calibration(s) meet the requirements.

    Parameters
    ----------
    frame
        With ``subject_id``, ``sensor_id`` and either ``tex`` (Table 9:
        :func:`~analysis.study.objectives.convergence_table`) or ``tex_pair`` (Table 11:
        :func:`~analysis.study.objectives.cross_test_table`, ``"Ta-Tb"``: both must meet them).
    flags
        From :func:`requirement_flags`.

    Returns
    -------
    pandas.DataFrame
        The kept rows, same columns, index reset.

    Raises
    ------
    InputError
        ``frame`` has neither ``tex`` nor ``tex_pair``, or lacks ``subject_id`` / ``sensor_id``.
    """
    missing = [c for c in ("subject_id", "sensor_id") if c not in frame.columns]
    if missing or not ({"tex", "tex_pair"} & set(frame.columns)):
        raise InputError(f"frame: needs subject_id, sensor_id and tex or tex_pair; missing {missing or 'tex'}")
    meets = flags.set_index(["subject_id", "sensor_id", "tex"])["meets_requirements"]

    def ok(subject, sensor, tests) -> bool:
        return all(bool(meets.get((subject, sensor, test), False)) for test in tests)

    if "tex" in frame.columns:
        keep = [ok(s, i, (t,)) for s, i, t in zip(frame["subject_id"], frame["sensor_id"], frame["tex"])]
    else:
        keep = [ok(s, i, str(p).split("-")) for s, i, p in zip(frame["subject_id"], frame["sensor_id"],
                                                                  frame["tex_pair"])]
    return frame[np.asarray(keep, dtype=bool)].reset_index(drop=True)


def repeatability_vs_accuracy(retest: pd.DataFrame, accuracy: pd.DataFrame, flags: pd.DataFrame) -> pd.DataFrame:
    """Per segment and test: how repeatable (test-retest) against how accurate (vs the truth).

    Parameters
    ----------
    retest
        Table 9's frame (:func:`~analysis.study.objectives.convergence_table` ``"retest"``).
    accuracy
        :func:`analysis.study.truth.accuracy_table` (one row per calibration).
    flags
        :func:`requirement_flags`.

    Returns
    -------
    pandas.DataFrame
        :data:`REPEATABILITY_COLUMNS`: ``n`` calibrations (subject x sensor) of the site and
        test, the share of them meeting the requirements, the median test-retest angle and
        the median error against the truth; only (segment, test) with both.
    """
    retest_by = retest.groupby(["segment", "tex"])["angle_deg"].median().rename("median_retest_angle_deg")
    error_by = accuracy.groupby(["segment", "tex"])["angle_deg"].agg(["median", "size"])
    error_by.columns = ["median_error_deg", "n"]
    segments = accuracy.drop_duplicates("sensor_id").set_index("sensor_id")["segment"]
    share = flags.assign(segment=flags["sensor_id"].map(segments)).groupby(["segment", "tex"])[
        "meets_requirements"].mean().rename("share_meeting_requirements")
    table = error_by.join(share, how="left").join(retest_by, how="inner").reset_index()
    order = {name: k for k, name in enumerate(dict.fromkeys(accuracy["segment"]))}
    table = table.sort_values(["segment", "tex"], key=lambda c: c.map(order) if c.name == "segment" else c)
    return table[list(REPEATABILITY_COLUMNS)].reset_index(drop=True)


def repeatability_headline(comparison: pd.DataFrame) -> str:
    """One sentence on a :func:`repeatability_vs_accuracy` table: the most repeatable site-test and its error.

    Parameters
    ----------
    comparison
        :func:`repeatability_vs_accuracy` (at least one row).

    Returns
    -------
    str
        The most repeatable (segment, test) and how far it is from the truth, the least accurate
        and its test-retest angle, and in how many pairs the error exceeds the test-retest angle.
    """
    if not len(comparison):
        raise InputError("comparison: no (segment, test) with both a test-retest angle and an error")
    steady = comparison.loc[comparison["median_retest_angle_deg"].idxmin()]
    worst = comparison.loc[comparison["median_error_deg"].idxmax()]
    above = int((comparison["median_error_deg"] > comparison["median_retest_angle_deg"]).sum())
    return (f"most repeatable: {steady.segment} from {steady.tex} (test-retest {steady.median_retest_angle_deg:.2f} "
            f"deg, {steady.share_meeting_requirements:.0%} meet the requirements) is {steady.median_error_deg:.2f} "
            f"deg from the truth; least accurate: {worst.segment} from {worst.tex}, {worst.median_error_deg:.1f} deg "
            f"off with a test-retest angle of {worst.median_retest_angle_deg:.2f} deg; the error exceeds the "
            f"test-retest angle in {above} of {len(comparison)} site-test pairs")
