"""Accuracy beyond the paper (issue 11): which estimator and which test give the smallest error to the truth.

The paper could only measure agreement between calibrations; a simulated cohort has the true
``0_iR`` of every sensor (:mod:`analysis.study.truth`), so the error of a calibration is the
angle (eq. 14) between it and the truth.  This module computes, on the same reduced moments and
the same truth:

* every **estimator** of :data:`ESTIMATORS` (options of
  :func:`analysis.method.calibration.calibrate_from_moments`: the paper's, the centred PCA, the
  gyroscope's principal axis, both planes combined, the robust reweighting of repetitions) from
  every test the paper's Table 2 allows for the sensor's site, and from the tests of
  :data:`POOLED_TESTS` pooled (one calibration from the repetitions of several tests);
* the **hinge** estimators (:func:`hinge_errors`): the knee's axis (thigh and shank) and the
  ankle's (shank and foot), identified from the two gyroscopes (:mod:`analysis.method.hinge`,
  Seel et al. 2014) as the medial-lateral axis of both sensors;
* per calibration its error, whether it was made (or the refusal's reason), the paper's three
  requirement figures, and a **split-half** angle (the calibrations from the odd and from the
  even repetitions, eq. 14 between them: the repeatability);
* the **error floor** (:data:`VARIANTS`): the same on cohorts that differ only in what is
  simulated (device errors off; rigid segments without soft tissue; motion in sagittal planes
  only), so that each estimator is judged against what is reachable;
* the summaries: mean over subjects with a 95 % t interval (:func:`segment_summary`), the floor
  table, the requirement maps and the thresholds that keep the error under
  :data:`ERROR_TARGET_DEG` (:func:`requirement_thresholds`), and the test recommended for each
  segment by accuracy (:func:`recommendation`).

The slow part (generating the cohorts, minutes) is :func:`main` (``make accuracy``), which writes
the per-calibration rows to ``results/accuracy/`` (committed); the notebook
``12_accuracy_estimators`` reads them and writes the tables and the figure to ``figures/``.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Iterable, Mapping
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from analysis import paths
from analysis.atomic import atomic_write
from analysis.errors import AnalysisError, CalibrationError, InputError
from analysis.layout import Study, load_study
from analysis.method.calibration import (
    MIN_PITCH_FRACTION,
    MIN_RANGE_OF_MOTION_DEG,
    MIN_SAGITTAL_FRACTION,
    CalibrationOptions,
    MotionMoments,
    calibrate_from_moments,
    combine,
)
from analysis.method.rotations import angle_between
from analysis.protocol import MOTION_TESTS, SEGMENTS, paper_extraction
from analysis.study.reduce import ReducedStudy, reduce_study, sensor_masks
from analysis.study.stats import ALPHA
from analysis.study.truth import read_true_calibrations

#: The estimators compared, by name: the fields of :class:`~analysis.method.calibration.CalibrationOptions`
#: that differ from the paper's method.
ESTIMATORS: dict[str, dict] = {
    "paper": {},
    "centred PCA": {"plane_source": "acc_centred"},
    "gyroscope axis": {"plane_source": "gyr"},
    "combined": {"plane_source": "combined"},
    "robust": {"repetition_weighting": "robust"},
    "combined robust": {"plane_source": "combined", "repetition_weighting": "robust"},
}
def all_estimators() -> list[str]:
    """Every estimator's name, in the order of the tables: single-sensor, two-sensor, hinges."""
    return [*ESTIMATORS, *TWO_SENSOR_ESTIMATORS, *HINGE_ESTIMATORS]


#: The hinge estimators (:func:`hinge_errors`), by name: the joint of :data:`analysis.method.hinge.JOINTS`.
HINGE_ESTIMATORS: dict[str, str] = {"knee hinge": "knee", "ankle hinge": "ankle"}
#: Tests pooled into one calibration, by the segments they are pooled for (each site pools the
#: tests of these that Table 2 allows it): the upper body's standing tests, the legs' tests.
POOLED_TESTS: dict[tuple[str, ...], tuple[str, ...]] = {
    ("head", "chest", "waist"): ("T1", "T2", "T3"),
    ("thigh", "shank", "foot"): ("T4", "T5", "T6"),
}
#: The cohorts of the error floor: name -> how the options differ from the full simulation.
VARIANTS: dict[str, str] = {
    "full": "soft tissue, device errors and clock offsets (the default study's simulation)",
    "no device errors": "soft tissue only (no noise, bias, misalignment of the axes, quantisation)",
    "rigid": "rigid segments: no soft tissue, no device errors (the motion's own out-of-plane part)",
    "sagittal": "rigid, every segment moving in sagittal planes only (the method must be exact)",
}
#: The error the requirement thresholds must keep the calibrations under (issue 11), deg.
ERROR_TARGET_DEG = 2.0
#: The paper's thresholds (section 2.3; the constants of :mod:`analysis.method.calibration`): sagittal
#: share, pitch share, range of motion (deg).  The maps accept a figure at or above a threshold.
PAPER_THRESHOLDS = {"sagittal_fraction": MIN_SAGITTAL_FRACTION, "pitch_fraction": MIN_PITCH_FRACTION,
                    "range_of_motion_deg": MIN_RANGE_OF_MOTION_DEG}
#: The threshold grids of the requirement maps.
THRESHOLD_GRID = {"sagittal_fraction": np.round(np.arange(0.5, 1.0001, 0.02), 2),
                  "pitch_fraction": np.round(np.arange(0.5, 1.0001, 0.02), 2),
                  "range_of_motion_deg": np.arange(0.0, 91.0, 5.0)}
#: A (segment, test) cell is recommended only where at least this share of its calibrations was made.
MIN_SUCCESS_SHARE = 0.9
#: Confidence of the intervals over subjects: the project's one level (:data:`analysis.study.stats.ALPHA`).
CONFIDENCE = 1.0 - ALPHA
#: Where ``make accuracy`` writes its rows (committed) and keeps its cohorts.
RESULTS_DIR = paths.ROOT / "results" / "accuracy"
COHORT_DIR = paths.ROOT / "build" / "accuracy-cohorts"
#: The cohort size of the accuracy results (the paper-sized five-subject study stays the default study).
DEFAULT_SUBJECTS = 20

#: Columns of :func:`calibration_errors` and :func:`hinge_errors`.
ERROR_COLUMNS = ("estimator", "tex", "subject_id", "sensor_id", "set", "segment", "side", "n_repetitions",
                 "calibrated", "error_deg", "split_half_deg", "sagittal_fraction", "pitch_fraction",
                 "range_of_motion_deg", "meets_requirements", "reason")


def variant_options(variant: str, n_subjects: int, *, repetitions: int | None = None):
    """The :class:`~analysis.simulate.cohort.SimulationOptions` of one cohort of :data:`VARIANTS`.

    Parameters
    ----------
    variant : str
        A key of :data:`VARIANTS`.
    n_subjects : int
        Subjects (the same seed: the same subjects and motions in every variant).
    repetitions : int, optional
        Repetitions of each test (default the simulator's, the paper's 5).

    Returns
    -------
    SimulationOptions
    """
    from analysis.simulate.cohort import SimulationOptions

    base = SimulationOptions(n_subjects=n_subjects, **({} if repetitions is None else {"repetitions": repetitions}))
    if variant == "full":
        return base
    if variant == "no device errors":
        return replace(base, device_errors=False)
    if variant == "rigid":
        return base.rigid()
    if variant == "sagittal":
        return base.sagittal()
    raise InputError(f"variant must be one of {list(VARIANTS)}, got {variant!r}")


def _sites(study: Study, extraction: Mapping) -> list[tuple]:
    """``(sensor_id, set, segment, side, tests, pooled tests)`` of every sensor the extraction allows."""
    rows = []
    for row in study.sensors.itertuples(index=False):
        tests = tuple(extraction.get((row.segment, row.side), ()))
        pooled = ()
        for segments, pool in POOLED_TESTS.items():
            if row.segment in segments:
                pooled = tuple(t for t in pool if t in tests)
        rows.append((row.sensor_id, row.set, row.segment, row.side, tests, pooled if len(pooled) > 1 else ()))
    return rows


def _figures(calibration) -> dict:
    return {"sagittal_fraction": calibration.sagittal_fraction, "pitch_fraction": calibration.pitch_fraction,
            "range_of_motion_deg": calibration.range_of_motion_deg,
            "meets_requirements": bool(calibration.meets_requirements)}


_NO_FIGURES = {"sagittal_fraction": np.nan, "pitch_fraction": np.nan, "range_of_motion_deg": np.nan,
               "meets_requirements": False}


def _split_half(vertical, parts: list[MotionMoments], hint, options: CalibrationOptions) -> float:
    """Eq. 14 between the calibrations from the odd and the even repetitions (NaN below 2 or on a refusal)."""
    if len(parts) < 2:
        return float("nan")
    try:
        odd = calibrate_from_moments(vertical, parts[0::2], right_axis=hint, options=options)
        even = calibrate_from_moments(vertical, parts[1::2], right_axis=hint, options=options)
    except CalibrationError:
        return float("nan")
    return float(angle_between(odd.matrix, even.matrix))


def calibration_errors(study: Study, reduced: ReducedStudy, truth: Mapping[tuple[str, str], np.ndarray], *,
                       estimators: Mapping[str, dict] = ESTIMATORS, pooled: bool = True,
                       extraction: Mapping | None = None) -> pd.DataFrame:
    """The error against the truth of every estimator, sensor and test (and pooled tests), one row each.

    Parameters
    ----------
    study : Study
        The (simulated) study.
    reduced : ReducedStudy
        Its reduction (:func:`analysis.study.reduce.reduce_study`).
    truth : mapping
        ``(subject_id, sensor_id) -> 0_iR`` (:func:`analysis.study.truth.read_true_calibrations`).
    estimators : mapping
        Name -> overrides of :class:`CalibrationOptions` (default :data:`ESTIMATORS`).
    pooled : bool
        Also the pooled tests of :data:`POOLED_TESTS` (``tex`` such as ``"T4+T5+T6"``).
    extraction : mapping, optional
        ``(segment, side) -> tests`` (default the paper's Table 2).

    Returns
    -------
    pandas.DataFrame
        :data:`ERROR_COLUMNS`; a refused calibration has ``calibrated`` False, NaN error and its
        reason (kept, not dropped).
    """
    extraction = paper_extraction() if extraction is None else extraction
    options = {name: CalibrationOptions.resolve(None, dict(fields)) for name, fields in estimators.items()}
    hints = study.right_axis_vectors()
    rows = []
    for subject in study.subjects["subject_id"]:
        for sensor_id, sensor_set, segment, side, tests, pool in _sites(study, extraction):
            vertical = reduced.verticals.get((subject, sensor_id))
            true = truth.get((subject, sensor_id))
            if vertical is None or true is None:
                continue
            by_test = {test: reduced.repetitions(subject, sensor_id, test) for test in tests}
            sets = [(test, [by_test[test]]) for test in tests]
            present = [test for test in pool if by_test.get(test)]  # the pooled tests this subject has
            if pooled and len(present) > 1:
                sets.append(("+".join(present), [by_test[test] for test in present]))
            for tex, parts_by_test in sets:
                parts = [by_label[label] for by_label in parts_by_test for label in sorted(by_label)]
                if not parts:
                    continue
                for name, option in options.items():
                    row = {"estimator": name, "tex": tex, "subject_id": subject, "sensor_id": sensor_id,
                           "set": sensor_set, "segment": segment, "side": side, "n_repetitions": len(parts)}
                    try:
                        calibration = calibrate_from_moments(vertical, parts, right_axis=hints[sensor_id],
                                                             options=option)
                    except CalibrationError as error:
                        rows.append({**row, "calibrated": False, "error_deg": np.nan, "split_half_deg": np.nan,
                                     **_NO_FIGURES, "reason": str(error)})
                        continue
                    rows.append({**row, "calibrated": True,
                                 "error_deg": float(angle_between(calibration.matrix, true)),
                                 "split_half_deg": _split_half(vertical, parts, hints[sensor_id], option),
                                 **_figures(calibration), "reason": ""})
    return _typed(pd.DataFrame(rows, columns=list(ERROR_COLUMNS)))


_FLOAT_COLUMNS = ("error_deg", "split_half_deg", "sagittal_fraction", "pitch_fraction", "range_of_motion_deg")


def _typed(frame: pd.DataFrame) -> pd.DataFrame:
    """The rows with the dtypes of :data:`ERROR_COLUMNS` (an empty frame or a concatenation keeps them)."""
    frame = frame.copy()
    for column in ("calibrated", "meets_requirements"):
        frame[column] = frame[column].astype(bool)
    for column in _FLOAT_COLUMNS:
        frame[column] = frame[column].astype(float)
    frame["n_repetitions"] = frame["n_repetitions"].astype(np.int64)
    return frame


def hinge_errors(study: Study, reduced: ReducedStudy, truth: Mapping[tuple[str, str], np.ndarray], *,
                 tests: Iterable[str] = ("T4", "T5", "T6"), extraction: Mapping | None = None) -> pd.DataFrame:
    """The hinge estimators' errors: each joint's axis from two adjacent sensors of one set and leg.

    For every subject, set, side and joint (:data:`HINGE_ESTIMATORS`) and every test both sensors
    may be calibrated from (Table 2), the samples both sensors' Figure 5 masks keep are taken from
    each repetition (one unit per repetition), the joint axis is identified in both sensor frames
    (:func:`analysis.method.hinge.joint_axis`), signed by each sensor's right-axis hint and used
    as its medial-lateral axis with its quiet-stance vertical
    (:func:`analysis.method.hinge.hinge_calibration`).  The split-half angle comes from the axes of
    the odd and of the even repetitions.

    Parameters
    ----------
    study, reduced, truth, extraction
        As :func:`calibration_errors`.
    tests : iterable of str
        Motion tests tried.

    Returns
    -------
    pandas.DataFrame
        :data:`ERROR_COLUMNS`, one row per sensor of each pair (a refused axis refuses both, with
        its reason); the requirement figures are those of the hinge's ``i_y0``.
    """
    from analysis.method.hinge import JOINTS, hinge_calibration, joint_axis

    extraction = paper_extraction() if extraction is None else extraction
    hints = study.right_axis_vectors()
    sensors = study.sensors
    pairs = []  # (estimator, set, side, sensor a, sensor b, tests)
    for name, joint in HINGE_ESTIMATORS.items():
        proximal, distal = JOINTS[joint]
        for (sensor_set, side), group in sensors.groupby(["set", "side"], sort=True):
            a = group[group["segment"] == proximal]["sensor_id"].tolist()
            b = group[group["segment"] == distal]["sensor_id"].tolist()
            if len(a) == 1 and len(b) == 1:
                allowed = [t for t in tests if t in extraction.get((proximal, side), ())
                           and t in extraction.get((distal, side), ())]
                pairs.append((name, sensor_set, side, a[0], b[0], allowed))
    segment_of = dict(zip(sensors["sensor_id"], sensors["segment"]))
    recordings = study.recordings
    rows = []
    for subject in study.subjects["subject_id"]:
        for test in dict.fromkeys(t for *_, allowed in pairs for t in allowed):
            keys = recordings[(recordings["subject_id"] == subject) & (recordings["test"] == test)]
            units: dict[tuple[str, str], list] = {}
            for key in keys.sort_values("repetition").itertuples(index=False):
                recording = study.load_recording(key.subject_id, key.test, key.repetition)
                masks = sensor_masks(recording, sensors)
                for *_, a, b, allowed in pairs:
                    if test in allowed:
                        both = masks[a] & masks[b]
                        units.setdefault((a, b), []).append((recording.gyr[a][both], recording.gyr[b][both]))
            for name, sensor_set, side, a, b, allowed in pairs:
                if test not in allowed or not units.get((a, b)):
                    continue
                rows += _hinge_rows(name, test, subject, sensor_set, side, (a, b), units[(a, b)], reduced, truth,
                                    hints, segment_of, joint_axis, hinge_calibration)
    return _typed(pd.DataFrame(rows, columns=list(ERROR_COLUMNS)))


#: The two-sensor estimators (:func:`two_sensor_errors`): each sensor's moments pooled with those of the
#: other sensor of its segment (other set), rotated into its frame by their relative rotation, estimated
#: from the gyroscopes or known (the truth's: two sensors on one rigid plate would know it).
TWO_SENSOR_ESTIMATORS: dict[str, tuple[str, dict]] = {
    "two sensors": ("estimated", {}),
    "two sensors combined": ("estimated", {"plane_source": "combined"}),
    "two sensors, known rotation": ("true", {}),
    "two sensors combined, known rotation": ("true", {"plane_source": "combined"}),
}
#: Estimators that use the truth (the relative rotation of two sensors, known): an upper bound of what
#: pooling gives, not a calibration made from recordings alone, so they do not compete in
#: :func:`recommendation` and :func:`targets_table`.
ORACLE_ESTIMATORS: frozenset[str] = frozenset(
    name for name, (kind, _) in TWO_SENSOR_ESTIMATORS.items() if kind == "true")
#: Below this ratio of the second to the first singular value of ``sum(w_a w_b^T)`` the relative
#: rotation is refused: measured (2 simulated subjects, 18 pairs, 2026-12-22) 0.03-0.52 in the full
#: simulation, where the estimate was 0.7-6.9 deg from the truth, and 0.0005 or less for motion in
#: sagittal planes, where it was 10-63 deg off (one rotation axis leaves the rotation about it free).
MIN_RELATIVE_EXCITATION = 0.01
#: The largest clock offset searched between the two sets' recordings (the sets are not synchronised), s.
MAX_SET_LAG_S = 0.1
#: Labels of the other sensor's repetitions in a pooled calibration: its repetition plus this.
_PARTNER_LABEL = 1000


def _lag_samples(a: np.ndarray, b: np.ndarray, max_lag: int) -> int:
    """The shift ``k`` (|k| <= max_lag) maximising the correlation of ``|a(t)|`` and ``|b(t + k)|``."""
    x, y = np.linalg.norm(a, axis=1), np.linalg.norm(b, axis=1)
    x, y = x - x.mean(), y - y.mean()
    best, best_score = 0, -np.inf
    n = len(x)
    for k in range(-max_lag, max_lag + 1):  # a loop over lags (21 at 100 Hz), not samples
        if k >= 0:
            score = float(x[: n - k] @ y[k:]) / max(1, n - k)
        else:
            score = float(x[-k:] @ y[: n + k]) / max(1, n + k)
        if score > best_score:
            best, best_score = k, score
    return best


def relative_rotation(gyr_a: list[np.ndarray], gyr_b: list[np.ndarray], sampling_rate_hz: float, *,
                      max_lag_s: float = MAX_SET_LAG_S) -> np.ndarray:
    """The rotation ``R`` with ``d_a = R d_b`` between two sensors on one rigid segment, from their gyroscopes.

    Both sensors measure the segment's angular velocity (soft tissue aside), each in its own frame:
    ``w_a = R w_b``.  Each recording's clock offset between the two (different sets are not
    synchronised) is found first, as the shift within ``max_lag_s`` that best correlates the norms;
    then ``R`` solves Wahba's problem on the shifted samples of every recording together (Kabsch:
    the SVD of ``sum(w_a w_b^T)``, with the sign fixed to a proper rotation).

    Parameters
    ----------
    gyr_a, gyr_b : list of numpy.ndarray
        One (N_k, 3) array per recording for each sensor (the same samples, rad/s).
    sampling_rate_hz : float
        Of the recordings.
    max_lag_s : float
        Largest clock offset searched.

    Returns
    -------
    numpy.ndarray
        (3, 3) proper rotation.

    Raises
    ------
    CalibrationError
        Fewer than 3 rotations' worth of excitation (the cross moment has rank below 2).
    """
    cross = np.zeros((3, 3))
    max_lag = int(round(max_lag_s * sampling_rate_hz))
    for a, b in zip(gyr_a, gyr_b):
        if len(a) <= 2 * max_lag + 1:
            continue
        k = _lag_samples(a, b, max_lag)
        a, b = (a[: len(a) - k], b[k:]) if k >= 0 else (a[-k:], b[: len(b) + k])
        cross += a.T @ b
    u, singular, vt = np.linalg.svd(cross)
    ratio = float(singular[1] / singular[0]) if singular[0] > 0 else 0.0
    if ratio < MIN_RELATIVE_EXCITATION:
        raise CalibrationError(f"two sensors: their rotations do not fix the relative rotation (second singular "
                               f"value {ratio:.4f} of the first < {MIN_RELATIVE_EXCITATION}: about one axis only)")
    sign = np.sign(np.linalg.det(u @ vt))
    return u @ np.diag([1.0, 1.0, sign]) @ vt


def two_sensor_errors(study: Study, reduced: ReducedStudy, truth: Mapping[tuple[str, str], np.ndarray], *,
                      estimators: Mapping[str, tuple[str, dict]] = TWO_SENSOR_ESTIMATORS,
                      extraction: Mapping | None = None) -> pd.DataFrame:
    """Each sensor calibrated from its own repetitions and those of the other sensor of its segment.

    For every subject, segment and side worn by two sensors (of different sets), their relative
    rotation is estimated from the gyroscopes of every motion recording of the subject
    (:func:`relative_rotation`, on the samples both sensors' Figure 5 masks keep), or taken from the
    truth (``R_a^T R_b``: an upper bound of what pooling gives when the rotation is known); the partner's
    moments are rotated into the sensor's frame (:meth:`MotionMoments.rotated`) and summed with its
    own, and the vertical is the mean of both (the partner's rotated).  The rows are those of
    :func:`calibration_errors` on these pooled moments.

    Parameters
    ----------
    study, reduced, truth, extraction
        As :func:`calibration_errors`.
    estimators : mapping
        Name -> (``"estimated"`` or ``"true"`` relative rotation, options overrides); default
        :data:`TWO_SENSOR_ESTIMATORS`.

    Returns
    -------
    pandas.DataFrame
        :data:`ERROR_COLUMNS` (``n_repetitions`` counts both sensors' repetitions); a pair whose
        relative rotation cannot be estimated has no row.
    """
    sensors = study.sensors
    pairs = []
    for _site, group in sensors.groupby(["segment", "side"], sort=False):
        if len(group) == 2 and group["set"].nunique() == 2:
            pairs.append(tuple(group["sensor_id"]))
    recordings = study.recordings
    kinds = {kind for kind, _ in estimators.values()}
    pooled = {kind: ({}, {}) for kind in kinds}  # kind -> (verticals, moments)
    refused: dict[str, dict] = {kind: {} for kind in kinds}  # kind -> (subject, sensor) -> why no rotation
    for subject in study.subjects["subject_id"]:
        gyr = {pair: ([], []) for pair in pairs}
        rate = None
        if "estimated" in kinds:
            for key in recordings[(recordings["subject_id"] == subject)].itertuples(index=False):
                if key.test not in MOTION_TESTS:
                    continue
                recording = study.load_recording(key.subject_id, key.test, key.repetition)
                rate = recording.sampling_rate_hz
                masks = sensor_masks(recording, sensors)
                for a, b in pairs:
                    both = masks[a] & masks[b]
                    gyr[(a, b)][0].append(recording.gyr[a][both])
                    gyr[(a, b)][1].append(recording.gyr[b][both])
        for a, b in pairs:
            va, vb = reduced.verticals.get((subject, a)), reduced.verticals.get((subject, b))
            if va is None or vb is None:
                continue
            for kind in kinds:
                if kind == "true":
                    if (subject, a) not in truth or (subject, b) not in truth:
                        continue
                    rotation = truth[(subject, a)].T @ truth[(subject, b)]  # d_a = R_a^T R_b d_b
                else:
                    try:
                        if rate is None:
                            raise CalibrationError("two sensors: no motion recording to estimate their rotation")
                        rotation = relative_rotation(*gyr[(a, b)], rate)  # d_a = rotation d_b
                    except CalibrationError as error:
                        refused[kind].update({(subject, a): str(error), (subject, b): str(error)})
                        continue
                _pool_pair(pooled[kind], reduced, subject, (a, b), (va, vb), rotation)
    frames = []
    for name, (kind, fields) in estimators.items():
        verticals, moments = pooled[kind]
        both = ReducedStudy(verticals=verticals, moments=moments, active_fraction=dict.fromkeys(moments, 1.0))
        frames.append(calibration_errors(study, both, truth, estimators={name: fields}, extraction=extraction))
        # a pair without a relative rotation: kept as refusals (one per test its own moments allow), with the reason
        reasons = refused[kind]
        if reasons:
            own = calibration_errors(study, reduced, truth, estimators={name: fields}, pooled=False,
                                     extraction=extraction)
            own = own[[(s_, sensor) in reasons for s_, sensor in zip(own["subject_id"], own["sensor_id"])]].copy()
            own["calibrated"], own["error_deg"], own["split_half_deg"] = False, np.nan, np.nan
            for column, value in _NO_FIGURES.items():
                own[column] = value
            own["reason"] = [reasons[(s_, sensor)] for s_, sensor in zip(own["subject_id"], own["sensor_id"])]
            frames.append(own)
    return _typed(pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=list(ERROR_COLUMNS)))


def _pool_pair(into: tuple[dict, dict], reduced: ReducedStudy, subject: str, pair: tuple[str, str],
               downs: tuple[np.ndarray, np.ndarray], rotation: np.ndarray) -> None:
    """Each sensor of a pair with its partner's moments rotated into its frame and the mean vertical."""
    verticals, moments = into
    (a, b), (va, vb) = pair, downs
    for own, other, turn, down, far in ((a, b, rotation, va, vb), (b, a, rotation.T, vb, va)):
        partner = turn @ far
        mean = down / np.linalg.norm(down) + partner / np.linalg.norm(partner)
        verticals[(subject, own)] = mean / np.linalg.norm(mean)
        for (s, sensor, test, repetition), item in reduced.moments.items():
            if s == subject and sensor == own:
                moments[(subject, own, test, repetition)] = item
            elif s == subject and sensor == other:
                moments[(subject, own, test, _PARTNER_LABEL + repetition)] = item.rotated(turn)


def _hinge_axes(units: list, joint_axis) -> tuple:
    axis = joint_axis([u[0] for u in units], [u[1] for u in units], n_resamples=0)
    if not axis.identifiable or not axis.hinge_like:
        raise CalibrationError(f"hinge: {axis.reason}")
    return axis.axis_a, axis.axis_b


def _hinge_rows(name, test, subject, sensor_set, side, pair, units, reduced, truth, hints, segment_of,
                joint_axis, hinge_calibration) -> list[dict]:
    rows = []
    try:
        axes = _hinge_axes(units, joint_axis)
    except (CalibrationError, InputError) as error:
        axes, reason = None, str(error)
    halves = None
    if axes is not None and len(units) >= 2:
        try:
            halves = (_hinge_axes(units[0::2], joint_axis), _hinge_axes(units[1::2], joint_axis))
        except (CalibrationError, InputError):
            halves = None
    for position, sensor_id in enumerate(pair):
        row = {"estimator": name, "tex": test, "subject_id": subject, "sensor_id": sensor_id, "set": sensor_set,
               "segment": segment_of[sensor_id], "side": side, "n_repetitions": len(units)}
        vertical, true = reduced.verticals.get((subject, sensor_id)), truth.get((subject, sensor_id))
        if vertical is None or true is None:
            continue
        if axes is None:
            rows.append({**row, "calibrated": False, "error_deg": np.nan, "split_half_deg": np.nan, **_NO_FIGURES,
                         "reason": reason})
            continue

        def signed(axis, sensor_id=sensor_id):
            return axis if float(axis @ hints[sensor_id]) >= 0 else -axis

        parts = list(reduced.repetitions(subject, sensor_id, test).values())
        moments = combine(parts) if parts else None  # the requirement figures about the hinge's y axis
        try:
            calibration, _ = hinge_calibration(vertical, signed(axes[position]), moments=moments, sign_resolved=True,
                                               sign_rule="right_axis")
        except (CalibrationError, InputError) as error:
            rows.append({**row, "calibrated": False, "error_deg": np.nan, "split_half_deg": np.nan, **_NO_FIGURES,
                         "reason": str(error)})
            continue
        split = np.nan
        if halves is not None:
            try:
                first, _ = hinge_calibration(vertical, signed(halves[0][position]), sign_resolved=True)
                second, _ = hinge_calibration(vertical, signed(halves[1][position]), sign_resolved=True)
                split = float(angle_between(first.matrix, second.matrix))
            except (CalibrationError, InputError):
                split = np.nan
        rows.append({**row, "calibrated": True, "error_deg": float(angle_between(calibration.matrix, true)),
                     "split_half_deg": split, **_figures(calibration), "reason": ""})
    return rows


def out_of_plane_spread(study: Study, reduced: ReducedStudy) -> pd.DataFrame:
    """Each repetition's out-of-plane energy over its calibration's median (the rule of ``"robust"``).

    For every (subject, sensor, test) the paper's estimator calibrates, the mean energy of each
    repetition along the fitted plane's normal (``n^T S_k n / n_k``) divided by the median over the
    calibration's repetitions: where :data:`analysis.method.calibration.ROBUST_CUTOFF` comes from.

    Parameters
    ----------
    study, reduced
        A study and its reduction.

    Returns
    -------
    pandas.DataFrame
        ``subject_id``, ``sensor_id``, ``tex``, ``repetition``, ``energy_over_median``.
    """
    from analysis.method.calibration import _out_of_plane_energy  # the robust rule's own energy, written once

    hints = study.right_axis_vectors()
    groups: dict[tuple, list] = {}
    for subject, sensor_id, test, repetition in reduced.moments:
        groups.setdefault((subject, sensor_id, test), []).append(repetition)
    rows = []
    for (subject, sensor_id, test), repetitions in sorted(groups.items()):
        vertical = reduced.verticals.get((subject, sensor_id))
        parts = [reduced.moments[(subject, sensor_id, test, r)] for r in sorted(repetitions)]
        try:
            calibration = calibrate_from_moments(vertical, parts, right_axis=hints[sensor_id])
        except CalibrationError:
            continue
        energy = _out_of_plane_energy(parts, calibration.normal, "acc")
        for repetition, value in zip(sorted(repetitions), energy / np.median(energy)):
            rows.append({"subject_id": subject, "sensor_id": sensor_id, "tex": test, "repetition": repetition,
                         "energy_over_median": float(value)})
    return pd.DataFrame(rows, columns=["subject_id", "sensor_id", "tex", "repetition", "energy_over_median"])


# --- summaries ------------------------------------------------------------------------------


def _interval(values: np.ndarray) -> tuple[float, float, float]:
    """Mean and the :data:`CONFIDENCE` t interval of per-subject values (NaN bounds with one value)."""
    values = values[np.isfinite(values)]
    if values.size == 0:
        return np.nan, np.nan, np.nan
    mean = float(values.mean())
    if values.size < 2:
        return mean, np.nan, np.nan
    low, high = stats.ttest_1samp(values, 0.0).confidence_interval(CONFIDENCE)  # as stats.paired_t_test does
    return mean, float(low), float(high)


def segment_summary(errors: pd.DataFrame, by: Iterable[str] = ("variant", "estimator", "tex", "segment")
                    ) -> pd.DataFrame:
    """Error, repeatability and success per estimator, test and segment: subject means, then over subjects.

    Each subject's error for a segment is the mean over that segment's sensors (sides and sets)
    that were calibrated; the table gives the mean over subjects with its :data:`CONFIDENCE` t
    interval, the median and 90th percentile over calibrations, the median split-half angle and
    the share of calibrations made.

    Parameters
    ----------
    errors : pandas.DataFrame
        Rows of :func:`calibration_errors` / :func:`hinge_errors` (with a ``variant`` column when
        ``by`` names it).
    by : iterable of str
        The grouping columns.

    Returns
    -------
    pandas.DataFrame
        ``by`` columns, then ``subjects``, ``calibrations``, ``success_share``, ``mean_deg``,
        ``ci_low_deg``, ``ci_high_deg``, ``median_deg``, ``p90_deg``, ``split_half_median_deg``,
        ``meets_requirements_share``.
    """
    by = [column for column in by if column in errors.columns]
    rows = []
    for key, group in errors.groupby(by, sort=False):
        made = group[group["calibrated"]]
        per_subject = made.groupby("subject_id")["error_deg"].mean().to_numpy(dtype=float)
        mean, low, high = _interval(per_subject)
        rows.append({**dict(zip(by, key if isinstance(key, tuple) else (key,))),
                     "subjects": int(made["subject_id"].nunique()), "calibrations": int(len(group)),
                     "success_share": float(group["calibrated"].mean()), "mean_deg": mean, "ci_low_deg": low,
                     "ci_high_deg": high,
                     "median_deg": float(made["error_deg"].median()) if len(made) else np.nan,
                     "p90_deg": float(made["error_deg"].quantile(0.9)) if len(made) else np.nan,
                     "split_half_median_deg": float(made["split_half_deg"].median()) if len(made) else np.nan,
                     "meets_requirements_share": float(made["meets_requirements"].mean()) if len(made) else np.nan})
    return _ordered(pd.DataFrame(rows))


def _tex_order(tex: str) -> tuple:
    parts = tex.split("+")
    return (len(parts), [MOTION_TESTS.index(p) if p in MOTION_TESTS else 99 for p in parts])


def _ordered(frame: pd.DataFrame) -> pd.DataFrame:
    """Rows in the order variant, estimator, segment, test of the module's constants."""
    if frame.empty:
        return frame
    keys = []
    estimators = all_estimators()
    for row in frame.itertuples(index=False):
        item = row._asdict()
        keys.append((list(VARIANTS).index(item["variant"]) if item.get("variant") in VARIANTS else 0,
                     estimators.index(item["estimator"]) if item.get("estimator") in estimators else 99,
                     SEGMENTS.index(item["segment"]) if item.get("segment") in SEGMENTS else 99,
                     _tex_order(str(item.get("tex", "")))))
    order = sorted(range(len(frame)), key=lambda i: keys[i])
    return frame.iloc[order].reset_index(drop=True)


def floor_table(summary: pd.DataFrame, estimator: str = "paper") -> pd.DataFrame:
    """The error floor: one estimator's mean error per segment and test, one column per variant.

    Parameters
    ----------
    summary : pandas.DataFrame
        :func:`segment_summary` with ``variant``.
    estimator : str
        Whose errors (default the paper's).

    Returns
    -------
    pandas.DataFrame
        ``segment``, ``tex``, then the mean error (deg) of each variant of :data:`VARIANTS`
        present, and ``soft_tissue_share``: the share of the full error that remains without
        device errors (the soft tissue's and the motion's), where both exist.
    """
    part = summary[summary["estimator"] == estimator]
    wide = part.pivot_table(index=["segment", "tex"], columns="variant", values="mean_deg", sort=False).reset_index()
    wide.columns.name = None
    present = [v for v in VARIANTS if v in wide.columns]
    wide = wide[["segment", "tex", *present]]
    if {"full", "no device errors"} <= set(present):
        wide["soft_tissue_share"] = wide["no device errors"] / wide["full"]
    order = sorted(range(len(wide)), key=lambda i: (SEGMENTS.index(wide["segment"].iloc[i]),
                                                    _tex_order(wide["tex"].iloc[i])))
    return wide.iloc[order].reset_index(drop=True)


def estimator_table(summary: pd.DataFrame, variant: str = "full", *, costs: Mapping[str, float] | None = None
                    ) -> pd.DataFrame:
    """Every estimator side by side: mean error (CI), success share, split-half and cost per segment and test.

    Parameters
    ----------
    summary : pandas.DataFrame
        :func:`segment_summary` with ``variant``.
    variant : str
        Which cohort (default the full simulation).
    costs : mapping, optional
        Estimator -> ms per calibration (:func:`estimator_costs`, the stamp's
        ``cost_ms_per_calibration``): a ``cost_ms_per_calibration`` column.

    Returns
    -------
    pandas.DataFrame
        The summary rows of that variant, with ``floor_deg`` (the paper's estimator without
        device errors for the same segment and test, where that variant exists) and
        ``above_floor`` (mean over floor).
    """
    part = summary[summary["variant"] == variant].drop(columns="variant")
    floor = summary[(summary["variant"] == "no device errors") & (summary["estimator"] == "paper")]
    floor = floor[["segment", "tex", "mean_deg"]].rename(columns={"mean_deg": "floor_deg"})
    merged = part.merge(floor, on=["segment", "tex"], how="left")
    merged["above_floor"] = merged["mean_deg"] / merged["floor_deg"]
    if costs is not None:
        merged["cost_ms_per_calibration"] = merged["estimator"].map(
            {name: value for name, value in costs.items() if isinstance(value, (int, float))})
    return _ordered(merged)


def estimator_overview(table: pd.DataFrame) -> pd.DataFrame:
    """One row per estimator of :func:`estimator_table`: its cells' medians and its cost.

    Parameters
    ----------
    table : pandas.DataFrame
        :func:`estimator_table`.

    Returns
    -------
    pandas.DataFrame
        ``estimator``, ``cells`` (segment and test cells it was tried on), ``median_mean_deg``,
        ``median_above_floor``, ``median_success_share``, ``median_split_half_deg``, and
        ``cost_ms_per_calibration`` when the table has it.
    """
    groups = table.groupby("estimator", sort=False)
    overview = pd.DataFrame({"cells": groups.size(), "median_mean_deg": groups["mean_deg"].median(),
                             "median_above_floor": groups["above_floor"].median(),
                             "median_success_share": groups["success_share"].median(),
                             "median_split_half_deg": groups["split_half_median_deg"].median()})
    if "cost_ms_per_calibration" in table.columns:
        overview["cost_ms_per_calibration"] = groups["cost_ms_per_calibration"].first()
    return overview.reset_index()


def recommendation(summary: pd.DataFrame, variant: str = "full", *, estimators: Iterable[str] | None = None
                   ) -> pd.DataFrame:
    """The test (single or pooled) and estimator of least mean error for each segment.

    Only cells where at least :data:`MIN_SUCCESS_SHARE` of the calibrations were made compete, and no
    estimator of :data:`ORACLE_ESTIMATORS`.

    Parameters
    ----------
    summary : pandas.DataFrame
        :func:`segment_summary` with ``variant``.
    variant : str
        Which cohort.
    estimators : iterable of str, optional
        Which estimators compete (default all); ``["paper"]`` gives the best test for the paper's method.

    Returns
    -------
    pandas.DataFrame
        One row per segment: ``segment``, ``estimator``, ``tex``, ``mean_deg``, ``ci_low_deg``,
        ``ci_high_deg``, ``success_share``, ``split_half_median_deg``.
    """
    part = summary[(summary["variant"] == variant) & (summary["success_share"] >= MIN_SUCCESS_SHARE)
                   & ~summary["estimator"].isin(ORACLE_ESTIMATORS)]
    if estimators is not None:
        part = part[part["estimator"].isin(list(estimators))]
    rows = []
    for segment in SEGMENTS:
        cells = part[(part["segment"] == segment) & part["mean_deg"].notna()]
        if len(cells):
            best = cells.sort_values(["mean_deg", "estimator", "tex"], kind="mergesort").iloc[0]
            rows.append({name: best[name] for name in ("segment", "estimator", "tex", "mean_deg", "ci_low_deg",
                                                       "ci_high_deg", "success_share", "split_half_median_deg")})
    return pd.DataFrame(rows)


def recommendation_comparison(summary: pd.DataFrame, variant: str = "full") -> pd.DataFrame:
    """Per segment: the best by accuracy, the paper's estimator's best test, and the paper's recommendation.

    Parameters
    ----------
    summary : pandas.DataFrame
        :func:`segment_summary` with ``variant``.
    variant : str
        Which cohort.

    Returns
    -------
    pandas.DataFrame
        One row per segment: ``best_estimator``, ``best_tex``, ``best_deg`` (:func:`recommendation`
        over every estimator), ``paper_best_tex``, ``paper_best_deg`` (the paper's estimator only),
        ``paper_recommended_tex`` (section 3.5, :data:`analysis.paper.findings.RECOMMENDED_TEX`; empty
        for the feet, which it does not recommend) and ``paper_recommended_deg`` (the paper's estimator
        from that test).
    """
    from analysis.paper.findings import RECOMMENDED_TEX

    best = recommendation(summary, variant).set_index("segment")
    paper_best = recommendation(summary, variant, estimators=["paper"]).set_index("segment")
    part = summary[(summary["variant"] == variant) & (summary["estimator"] == "paper")]
    rows = []
    for segment in SEGMENTS:
        recommended = RECOMMENDED_TEX.get(segment, "")
        cell = part[(part["segment"] == segment) & (part["tex"] == recommended)]["mean_deg"]
        rows.append({"segment": segment,
                     "best_estimator": best["estimator"].get(segment, ""), "best_tex": best["tex"].get(segment, ""),
                     "best_deg": best["mean_deg"].get(segment, np.nan),
                     "paper_best_tex": paper_best["tex"].get(segment, ""),
                     "paper_best_deg": paper_best["mean_deg"].get(segment, np.nan),
                     "paper_recommended_tex": recommended,
                     "paper_recommended_deg": float(cell.iloc[0]) if len(cell) else np.nan})
    return pd.DataFrame(rows)


#: Issue 11's targets: (segment, test) -> the mean error the best estimator must stay under, deg ...
ISSUE_TARGETS: dict[tuple[str, str], float] = {("head", "T3"): 1.0, ("chest", "T3"): 1.0,
                                               ("thigh", "T6"): 2.0, ("shank", "T6"): 2.0}
#: ... or within this factor of the soft-tissue floor where the floor is higher than the target.
FLOOR_MARGIN = 1.2


def targets_table(table: pd.DataFrame, summary: pd.DataFrame | None = None) -> pd.DataFrame:
    """The best estimator of each target cell of :data:`ISSUE_TARGETS` against its target.

    Parameters
    ----------
    table : pandas.DataFrame
        :func:`estimator_table` (one variant, with ``floor_deg``).
    summary : pandas.DataFrame, optional
        :func:`segment_summary` of every variant: adds ``best_no_device_errors_deg`` and
        ``best_rigid_deg``, the best estimator's own mean error on those cohorts (what it can reach
        without noise, and without soft tissue).

    Returns
    -------
    pandas.DataFrame
        One row per target cell: ``segment``, ``tex``, ``target_deg``, ``floor_deg``, ``paper_deg``
        (the paper's estimator), ``best_estimator`` (least mean error among the cells with at least
        :data:`MIN_SUCCESS_SHARE` calibrated, none of :data:`ORACLE_ESTIMATORS`), ``best_deg``,
        ``best_ci_low_deg``, ``best_ci_high_deg``,
        ``met`` (``best_deg <= target_deg``, or ``<= FLOOR_MARGIN * floor_deg`` where the floor is above
        the target) and ``how``.
    """
    rows = []
    for (segment, tex), target in ISSUE_TARGETS.items():
        cells = table[(table["segment"] == segment) & (table["tex"] == tex)]
        competing = cells[(cells["success_share"] >= MIN_SUCCESS_SHARE) & cells["mean_deg"].notna()
                          & ~cells["estimator"].isin(ORACLE_ESTIMATORS)]
        paper = cells[cells["estimator"] == "paper"]["mean_deg"]
        floor = float(cells["floor_deg"].iloc[0]) if len(cells) else np.nan
        row = {"segment": segment, "tex": tex, "target_deg": target, "floor_deg": floor,
               "paper_deg": float(paper.iloc[0]) if len(paper) else np.nan}
        if competing.empty:
            rows.append({**row, "best_estimator": "", "best_deg": np.nan, "best_ci_low_deg": np.nan,
                         "best_ci_high_deg": np.nan, "met": False, "how": "no estimator calibrates this cell"})
            continue
        best = competing.sort_values(["mean_deg", "estimator"], kind="mergesort").iloc[0]
        value = float(best["mean_deg"])
        if value <= target:
            met, how = True, f"{value:.2f} <= {target:g} deg"
        elif np.isfinite(floor) and floor > target and value <= FLOOR_MARGIN * floor:
            met, how = True, f"{value:.2f} deg within {FLOOR_MARGIN:g}x the floor {floor:.2f} deg (above the target)"
        else:
            met, how = False, f"{value:.2f} > {target:g} deg" + (
                f" and > {FLOOR_MARGIN:g}x the floor {floor:.2f}" if np.isfinite(floor) else "")
        own = {}
        if summary is not None:
            for variant in ("no device errors", "rigid"):
                cell = summary[(summary["variant"] == variant) & (summary["estimator"] == best["estimator"])
                               & (summary["segment"] == segment) & (summary["tex"] == tex)]["mean_deg"]
                own[f"best_{variant.replace(' ', '_')}_deg"] = float(cell.iloc[0]) if len(cell) else np.nan
        rows.append({**row, "best_estimator": best["estimator"], "best_deg": value,
                     "best_ci_low_deg": float(best["ci_low_deg"]), "best_ci_high_deg": float(best["ci_high_deg"]),
                     **own, "met": met, "how": how})
    return pd.DataFrame(rows)


def requirement_map(errors: pd.DataFrame, *, estimator: str = "paper", x: str = "sagittal_fraction",
                    y: str = "pitch_fraction", min_range_deg: float = 0.0, single_tests: bool = True
                    ) -> pd.DataFrame:
    """Mean error of the calibrations accepted by every pair of thresholds on two requirement figures.

    Parameters
    ----------
    errors : pandas.DataFrame
        Rows of :func:`calibration_errors` (one variant).
    estimator : str
        Whose calibrations.
    x, y : str
        Two of ``sagittal_fraction``, ``pitch_fraction``, ``range_of_motion_deg``.
    min_range_deg : float
        A fixed range-of-motion threshold applied as well.
    single_tests : bool
        Only calibrations from one test (not pooled).

    Returns
    -------
    pandas.DataFrame
        ``x``, ``y`` (the thresholds, :data:`THRESHOLD_GRID`), ``accepted`` (calibrations at or
        above both), ``accepted_share``, ``mean_deg``, ``p90_deg`` of the accepted.
    """
    made = errors[(errors["estimator"] == estimator) & errors["calibrated"]]
    if single_tests:
        made = made[~made["tex"].str.contains("+", regex=False)]
    made = made[made["range_of_motion_deg"] >= min_range_deg]
    fx, fy, error = (made[c].to_numpy(dtype=float) for c in (x, y, "error_deg"))
    rows = []
    for tx in THRESHOLD_GRID[x]:
        for ty in THRESHOLD_GRID[y]:
            keep = (fx >= tx) & (fy >= ty)
            kept = error[keep]
            rows.append({x: float(tx), y: float(ty), "accepted": int(keep.sum()),
                         "accepted_share": float(keep.mean()) if keep.size else np.nan,
                         "mean_deg": float(kept.mean()) if kept.size else np.nan,
                         "p90_deg": float(np.quantile(kept, 0.9)) if kept.size else np.nan})
    return pd.DataFrame(rows)


def requirement_thresholds_by_estimator(errors: pd.DataFrame, *, target_deg: float = ERROR_TARGET_DEG
                                        ) -> pd.DataFrame:
    """:func:`requirement_thresholds` of every estimator in the rows, one block each.

    Parameters
    ----------
    errors : pandas.DataFrame
        Rows of one variant.
    target_deg : float
        The error to stay under, deg.

    Returns
    -------
    pandas.DataFrame
        ``estimator`` then the columns of :func:`requirement_thresholds`.
    """
    names = [name for name in all_estimators() if name in set(errors["estimator"])]
    return pd.concat([requirement_thresholds(errors, estimator=name, target_deg=target_deg).assign(estimator=name)
                      for name in names], ignore_index=True).pipe(lambda f: f[["estimator", *f.columns[:-1]]])


def requirement_thresholds(errors: pd.DataFrame, *, estimator: str = "paper", target_deg: float = ERROR_TARGET_DEG
                           ) -> pd.DataFrame:
    """For each requirement figure alone, the loosest threshold whose accepted calibrations stay under the target.

    A threshold ``t`` on a figure accepts the calibrations whose figure is at least ``t``; the
    chosen one is the smallest grid value (:data:`THRESHOLD_GRID`) at which the accepted
    calibrations' mean error and that of every stricter grid value are at most ``target_deg``
    (so that tightening it never breaks the target).  Beside it: the paper's threshold and the
    mean error and share accepted at each.

    Parameters
    ----------
    errors : pandas.DataFrame
        Rows of :func:`calibration_errors` (one variant; single tests are used).
    estimator : str
        Whose calibrations.
    target_deg : float
        The error to stay under (mean of the accepted), deg.

    Returns
    -------
    pandas.DataFrame
        One row per figure: ``figure``, ``paper_threshold``, ``paper_mean_deg``,
        ``paper_accepted_share``, ``threshold`` (NaN where no grid value keeps the target),
        ``mean_deg``, ``accepted_share``.
    """
    made = errors[(errors["estimator"] == estimator) & errors["calibrated"]
                  & ~errors["tex"].str.contains("+", regex=False)]
    error = made["error_deg"].to_numpy(dtype=float)
    rows = []
    for figure, grid in THRESHOLD_GRID.items():
        values = made[figure].to_numpy(dtype=float)

        def at(threshold, values=values):
            keep = values >= threshold
            return (float(error[keep].mean()) if keep.any() else np.nan), float(keep.mean()) if keep.size else np.nan

        means = np.array([at(t)[0] for t in grid])
        # the loosest threshold that accepts some calibration and from which on no stricter one breaks the
        # target (a threshold accepting nothing breaks nothing)
        unbroken = np.logical_and.accumulate(~(means > target_deg)[::-1])[::-1]
        good = np.flatnonzero(unbroken & np.isfinite(means))
        chosen = float(grid[good[0]]) if good.size else np.nan
        paper_mean, paper_share = at(PAPER_THRESHOLDS[figure])
        mean, share = at(chosen) if good.size else (np.nan, np.nan)
        rows.append({"figure": figure, "paper_threshold": PAPER_THRESHOLDS[figure], "paper_mean_deg": paper_mean,
                     "paper_accepted_share": paper_share, "threshold": chosen, "mean_deg": mean,
                     "accepted_share": share})
    return pd.DataFrame(rows)


# --- the slow part: cohorts, reduction, rows (make accuracy) --------------------------------

#: The files of :func:`write_results` inside the results folder.
ERRORS_FILE = "calibration_errors.csv"
STAMP_FILE = "stamp.json"


def variant_errors(study_dir: Path, *, hinge: bool = True, progress: bool = False) -> pd.DataFrame:
    """Every estimator's rows on one simulated study (calibration, two-sensor and hinge errors).

    Parameters
    ----------
    study_dir : Path
        A simulated study (with ``truth/``).
    hinge : bool
        Also the hinge estimators (they read the recordings again).
    progress : bool
        Show the reduction's progress bar.

    Returns
    -------
    pandas.DataFrame
        :data:`ERROR_COLUMNS`.

    Raises
    ------
    StudyError
        The study has no truth.
    """
    study = load_study(study_dir, load_recordings=False)
    truth = read_true_calibrations(study.root)
    if truth is None:
        from analysis.errors import StudyError

        raise StudyError(f"{study.root}: no truth/ folder; the accuracy needs a simulated study")
    reduced = reduce_study(study, progress=progress)
    frames = [calibration_errors(study, reduced, truth), two_sensor_errors(study, reduced, truth)]
    if hinge:
        frames.append(hinge_errors(study, reduced, truth))
    return pd.concat(frames, ignore_index=True)


def _cohort_prefix(variant: str) -> str:
    return f"accuracy-{variant.replace(' ', '-')}-"


def _variant_job(job: tuple) -> pd.DataFrame:
    from analysis.simulate.kept import generated_cohort

    variant, n_subjects, repetitions, cohort_dir = job
    study_dir = generated_cohort(Path(cohort_dir), variant_options(variant, n_subjects, repetitions=repetitions),
                                 prefix=_cohort_prefix(variant))
    return variant_errors(study_dir).assign(variant=variant)


def accuracy_rows(n_subjects: int = DEFAULT_SUBJECTS, *, variants: Iterable[str] = tuple(VARIANTS),
                  repetitions: int | None = None, cohort_dir: Path = COHORT_DIR, workers: int = 2) -> pd.DataFrame:
    """The rows of every variant: cohorts generated (or reused) and analysed, ``workers`` at a time.

    Parameters
    ----------
    n_subjects : int
        Subjects per cohort.
    variants : iterable of str
        Keys of :data:`VARIANTS`.
    repetitions : int, optional
        Repetitions per test (default the paper's 5).
    cohort_dir : Path
        Where the cohorts are kept (:mod:`analysis.simulate.kept`).
    workers : int
        Processes (one variant each); 1 runs in this process.

    Returns
    -------
    pandas.DataFrame
        ``variant`` then :data:`ERROR_COLUMNS`, variants in the order given.
    """
    jobs = [(variant, n_subjects, repetitions, str(cohort_dir)) for variant in variants]
    if workers <= 1 or len(jobs) == 1:
        frames = [_variant_job(job) for job in jobs]
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            frames = list(pool.map(_variant_job, jobs))
    rows = pd.concat(frames, ignore_index=True)
    return rows[["variant", *ERROR_COLUMNS]]


def estimator_costs(study_dir: Path, *, subjects: int = 5, repeat: int = 3) -> dict[str, float]:
    """Milliseconds per calibration of each estimator on one study, from its reduced moments (best of ``repeat``).

    The time of :func:`calibration_errors` with that estimator alone on the first ``subjects``
    subjects, split-half calibrations included, over the calibrations it attempted; the hinges'
    is one run of :func:`hinge_errors` (re-reading the recordings, the joint-axis fits) over its rows.  Measured once by
    ``make accuracy`` and kept in the stamp (a benchmark, never asserted).

    Parameters
    ----------
    study_dir : Path
        A simulated study.
    subjects : int
        How many of its subjects.
    repeat : int
        Best of this many runs.

    Returns
    -------
    dict of str to float
        Estimator -> ms per calibration.
    """
    import time

    study = load_study(study_dir, load_recordings=False)
    study = study.of_subjects(list(study.subjects["subject_id"])[:subjects])
    truth = read_true_calibrations(study.root)
    reduced = reduce_study(study)
    costs = {}
    for name, fields in ESTIMATORS.items():
        best, count = float("inf"), 1
        for _ in range(repeat):
            start = time.perf_counter()
            frame = calibration_errors(study, reduced, truth, estimators={name: fields})
            best, count = min(best, time.perf_counter() - start), max(1, len(frame))
        costs[name] = 1000.0 * best / count
    for kind in ("estimated", "true"):  # the two-sensor pooling once per kind of relative rotation
        names = {name: value for name, value in TWO_SENSOR_ESTIMATORS.items() if value[0] == kind}
        start = time.perf_counter()
        frame = two_sensor_errors(study, reduced, truth, estimators=names)
        costs.update(dict.fromkeys(names, 1000.0 * (time.perf_counter() - start) / max(1, len(frame))))
    start = time.perf_counter()  # the hinges once (seconds per run): both joints' rows share the time
    frame = hinge_errors(study, reduced, truth)
    per_row = 1000.0 * (time.perf_counter() - start) / max(1, len(frame))
    costs.update(dict.fromkeys(HINGE_ESTIMATORS, per_row))
    return costs


#: Decimals of the angles and figures written to the results (far below any difference discussed).
RESULT_DECIMALS = 6


def write_results(rows: pd.DataFrame, folder: Path, stamp: dict) -> list[Path]:
    """Write the rows (CSV, rounded to :data:`RESULT_DECIMALS`) and the stamp, each atomically.

    Parameters
    ----------
    rows : pandas.DataFrame
        :func:`accuracy_rows`.
    folder : Path
        The results folder (:data:`RESULTS_DIR` by default in :func:`main`).
    stamp : dict
        What produced them (options, versions), written as ``stamp.json``.

    Returns
    -------
    list of Path
        The files written.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    table = rows.copy()
    numeric = table.select_dtypes("number").columns.difference(["n_repetitions"])
    table[numeric] = table[numeric].round(RESULT_DECIMALS)
    errors_path, stamp_path = folder / ERRORS_FILE, folder / STAMP_FILE
    atomic_write(errors_path, lambda tmp: table.to_csv(tmp, index=False, lineterminator="\n"))
    text = json.dumps(stamp, indent=2, sort_keys=True) + "\n"
    atomic_write(stamp_path, lambda tmp: tmp.write_text(text, encoding="utf-8"))
    return [errors_path, stamp_path]


def read_results(folder: Path = RESULTS_DIR) -> tuple[pd.DataFrame, dict]:
    """The rows and stamp :func:`write_results` wrote.

    Parameters
    ----------
    folder : Path
        The results folder.

    Returns
    -------
    rows : pandas.DataFrame
        ``variant`` then :data:`ERROR_COLUMNS` (``reason`` empty where calibrated).
    stamp : dict
        What produced them.

    Raises
    ------
    InputError
        No results there (run ``make accuracy``).
    """
    folder = Path(folder)
    errors_path = folder / ERRORS_FILE
    if not errors_path.is_file():
        raise InputError(f"{errors_path}: no accuracy results; run `make accuracy`")
    rows = pd.read_csv(errors_path, keep_default_na=False, na_values=[""],
                       dtype={"reason": str, "subject_id": str, "sensor_id": str, "tex": str})
    rows["reason"] = rows["reason"].fillna("")
    rows["calibrated"] = rows["calibrated"].astype(bool)
    rows["meets_requirements"] = rows["meets_requirements"].astype(bool)
    stamp = json.loads((folder / STAMP_FILE).read_text(encoding="utf-8"))
    return rows, stamp


def main(argv: list[str] | None = None) -> int:
    """``python -m analysis.study.accuracy``: generate the cohorts, analyse them, write the results.

    Parameters
    ----------
    argv : list of str, optional
        ``--subjects N`` (default :data:`DEFAULT_SUBJECTS`), ``--repetitions R``, ``--variants a,b``,
        ``--out DIR`` (default ``results/accuracy``), ``--cohort-dir DIR``, ``--workers N``.

    Returns
    -------
    int
        Exit status (0 on success, 1 on an analysis error, whose message is printed).
    """
    parser = argparse.ArgumentParser(prog="python -m analysis.study.accuracy", description=__doc__.splitlines()[0])
    parser.add_argument("--subjects", type=int, default=DEFAULT_SUBJECTS)
    parser.add_argument("--repetitions", type=int, default=None)
    parser.add_argument("--variants", default=",".join(VARIANTS), help="comma-separated keys of VARIANTS")
    parser.add_argument("--out", type=Path, default=RESULTS_DIR)
    parser.add_argument("--cohort-dir", type=Path, default=COHORT_DIR)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    variants = [v.strip() for v in args.variants.split(",") if v.strip()]
    try:
        for variant in variants:
            variant_options(variant, args.subjects)  # unknown names before minutes of work
        rows = accuracy_rows(args.subjects, variants=variants, repetitions=args.repetitions,
                             cohort_dir=args.cohort_dir, workers=args.workers)
    except AnalysisError as error:
        print(f"accuracy: {error}", file=sys.stderr)
        return 1
    from analysis.simulate.kept import generated_cohort, simulator_version

    first = "full" if "full" in variants else variants[0]
    study_dir = generated_cohort(args.cohort_dir, variant_options(first, args.subjects, repetitions=args.repetitions),
                                 prefix=_cohort_prefix(first))
    stamp = {"subjects": args.subjects, "repetitions": args.repetitions, "variants": variants,
             "cost_ms_per_calibration": {"cohort": first, **estimator_costs(study_dir)},
             "estimators": ESTIMATORS, "hinge_estimators": HINGE_ESTIMATORS,
             "two_sensor_estimators": {name: list(value) for name, value in TWO_SENSOR_ESTIMATORS.items()},
             "pooled_tests": {"+".join(k): list(v) for k, v in POOLED_TESTS.items()},
             "simulator_version": simulator_version(),
             "options": {v: asdict(variant_options(v, args.subjects, repetitions=args.repetitions)) for v in variants}}
    for path in write_results(rows, args.out, stamp):
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
