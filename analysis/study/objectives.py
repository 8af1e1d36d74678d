"""The paper's five objectives, computed on any study in the layout (section 2.4.2).

Data flow: :func:`calibrate_study` turns the per-repetition moments of
:mod:`analysis.study.reduce` into calibrations of every sensor from every extraction test
(``Tex``) and from any subset of its repetitions; the objectives then compare them:

* Objective 1 — :func:`correlation_table` with ``kind="sets"``: frontal vs lateral sensor
  on the same segment, each calibrated by its own ``Tex`` matrix and applied to every test
  ``Tap`` (eqs. 7-8; Figure 6, Table 3; Tables 4-5 on the box);
* Objective 2 — ``kind="segments"``: head vs chest and thigh vs shank of one set (eqs. 9-10;
  Figure 8, Tables 6-7);
* Objective 3 — :func:`convergence_table`: "incremental" and "to last" angles (eqs. 11-14;
  Figures 9-10, Table 8);
* Objective 4 — the same, ``kind="retest"``: every pair of 3-of-5 subsets (eq. 15; Tables 9-10);
* Objective 5 — :func:`cross_test_table`: angles between tests (eq. 16; Table 11).

Sensors are identified by their *site* ``(segment, side)`` and their ``set``; a study
needs no paper-specific sensor names.  Which tests may calibrate which site
(``extraction``) is either the paper's Table 2 or what the data meet
(:func:`measured_extraction`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from itertools import combinations

import numpy as np
import pandas as pd

from analysis.errors import StudyError
from analysis.layout import Study
from analysis.method.batch import comparison_angles, sensor_subset_matrices
from analysis.method.calibration import Calibration, CalibrationError
from analysis.method.correlation import CorrelationResult, correlate_calibrated
from analysis.method.rotations import (
    SubsetCalibrations,
    angle_between,
    incremental_angles,
    retest_angles,
    to_last_angles,
)
from analysis.method.segmentation import trim_span
from analysis.protocol import SEGMENT_PAIRS, STATIC_TEST, paper_extraction
from analysis.study.reduce import ReducedStudy, SegmentationSettings, sensor_masks
from analysis.study.stats import ALPHA, mixed_model_effect, paired_t_test

_UNDEFINED = CorrelationResult(pooled=float("nan"), per_axis=np.full(3, np.nan), lag_samples=0, n_samples=0)

#: Largest clock offset searched when aligning two sensors, s.
MAX_LAG_S = 0.1

#: Objective 4 compares calibrations from subsets of this many repetitions (the paper's 3 of 5).
RETEST_SUBSET_SIZE = 3
#: The repetitions of one test a sensor needs for Objective 4 (two different subsets of
#: :data:`RETEST_SUBSET_SIZE`) and for Objective 3 (a subset and one more repetition).
MIN_REPETITIONS: dict[str, int] = {"retest": RETEST_SUBSET_SIZE + 1, "incremental": 2, "to_last": 2}
#: The comparison's own columns of each kind of :func:`convergence_table` (those of
#: :mod:`analysis.method.rotations`).
ANGLE_COLUMNS: dict[str, tuple[str, ...]] = {
    "incremental": ("k", "subset", "superset", "added", "angle_deg"),
    "to_last": ("k", "subset", "angle_deg"),
    "retest": ("subset_a", "subset_b", "shared", "angle_deg"),
}
_SENSOR_COLUMNS = ["subject_id", "sensor_id", "set", "segment", "side"]

@dataclass
class StudyCalibrations:
    """Calibrations of every (subject, sensor, Tex), and of any subset of repetitions.

    Attributes
    ----------
    study, reduced
        What they were computed from.
    extraction
        ``(segment, side) -> tests`` allowed to calibrate that site.
    subsets
        ``(subject_id, sensor_id, test) -> SubsetCalibrations`` for every allowed test.
    failures
        ``(subject_id, sensor_id, test) -> reason`` where no calibration could be made.
    """

    study: Study
    reduced: ReducedStudy
    extraction: Mapping[tuple[str, str], tuple[str, ...]]
    subsets: dict = field(default_factory=dict)
    failures: dict = field(default_factory=dict)

    def full(self, subject_id: str, sensor_id: str, test: str) -> Calibration | None:
        """The calibration from all repetitions (``0_i R_Tj``), or ``None`` if it failed."""
        key = (subject_id, sensor_id, test)
        if key in self.failures or key not in self.subsets:
            return None
        try:
            return self.subsets[key].full
        except CalibrationError as error:
            self.failures[key] = str(error)
            return None

    def sensors(self) -> pd.DataFrame:
        """The study's sensor table (``study.sensors``: ``sensor_id``, ``set``, ``segment``, ``side``, ...)."""
        return self.study.sensors


def _site(row) -> tuple[str, str]:
    return (row.segment, row.side)


def calibrate_study(study: Study, reduced: ReducedStudy, *,
                    extraction: Mapping[tuple[str, str], Iterable[str]] | None = None) -> StudyCalibrations:
    """Set up the calibrations of every sensor from every test its site may be reset by.

    Parameters
    ----------
    extraction
        ``(segment, side) -> tests``; default the paper's Table 2 (:func:`analysis.protocol.paper_extraction`).
    """
    extraction = {k: tuple(v) for k, v in (paper_extraction() if extraction is None else extraction).items()}
    require_quiet_stance(study, reduced)
    result = StudyCalibrations(study=study, reduced=reduced, extraction=extraction)
    tests_present = set(study.recordings["test"])
    right_axes = study.right_axis_vectors()
    sensor_rows = list(study.sensors.itertuples(index=False))
    for subject in study.subjects["subject_id"]:
        for row in sensor_rows:
            vertical = reduced.verticals.get((subject, row.sensor_id))
            for test in extraction.get(_site(row), ()):
                key = (subject, row.sensor_id, test)
                if test not in tests_present:
                    continue
                if vertical is None:
                    result.failures[key] = "no quiet-stance vertical"
                    continue
                moments = reduced.repetitions(subject, row.sensor_id, test)
                if not moments:
                    result.failures[key] = "no repetitions"
                    continue
                result.subsets[key] = SubsetCalibrations(vertical, moments, right_axis=right_axes[row.sensor_id])
    return result


def require_quiet_stance(study: Study, reduced: ReducedStudy, static_test: str = STATIC_TEST) -> None:
    """Refuse a study in which a recorded subject has no quiet-stance vertical (the paper's calibration needs one).

    The paper's eq. 2 takes every sensor's vertical from its subject's quiet stance
    (``T0``); the loader accepts a study without it (the automatic pipeline finds quiet
    stance in the other recordings), so this is checked where the paper's pipeline first
    needs it (:func:`calibrate_study`, :func:`quality_table`).

    Parameters
    ----------
    study : Study
        The study.
    reduced : ReducedStudy
        Its reduction (:func:`analysis.study.reduce.reduce_study`).
    static_test : str
        The quiet-stance test.

    Raises
    ------
    StudyError
        Naming the study, the subjects with recordings but without a vertical and the sensor
        sets concerned, and pointing to ``imu-calib calibrate --auto``.
    """
    recorded = list(dict.fromkeys(study.recordings["subject_id"]))
    missing: dict[str, list[str]] = {}
    sets_of_sensors = [(name, list(group["sensor_id"])) for name, group in study.sensors.groupby("set", sort=True)]
    for subject in recorded:
        sets = [name for name, sensors in sets_of_sensors
                if any((subject, sensor) not in reduced.verticals for sensor in sensors)]
        if sets:
            missing[subject] = sets
    if not missing:
        return
    listed = "; ".join(f"{subject} (set{'s' if len(sets) > 1 else ''} {', '.join(sets)})"
                       for subject, sets in missing.items())
    raise StudyError(
        f"{study.root}: no quiet stance ({static_test}) for {len(missing)} of {len(recorded)} subject(s): {listed}. "
        f"The paper's calibration takes every sensor's vertical from its subject's {static_test} recording "
        f"(recordings.csv has no {static_test} row for them). Record {static_test}, or calibrate these recordings "
        f"with the automatic pipeline (imu-calib calibrate --auto), which finds quiet stance in the other recordings."
    )


def quality_table(study: Study, reduced: ReducedStudy, tests: Iterable[str] | None = None) -> pd.DataFrame:
    """Quality figures of every (subject, sensor, test) calibration from all repetitions.

    Every sensor is tried on every motion test (not only the allowed ones), so the table
    says which test can reset which sensor on these data (the measured Table 2).  Without
    a motion test the table has no row (but its identifying columns, ``calibrated``,
    ``meets_requirements`` and ``reason``).

    Raises
    ------
    StudyError
        A recorded subject has no quiet stance (:func:`require_quiet_stance`).
    """
    require_quiet_stance(study, reduced)
    tests = sorted(set(study.recordings["test"]) - {STATIC_TEST}) if tests is None else list(tests)
    rows = []
    for subject in study.subjects["subject_id"]:
        for row in study.sensors.itertuples(index=False):
            vertical = reduced.verticals.get((subject, row.sensor_id))
            for test in tests:
                base = {"subject_id": subject, "sensor_id": row.sensor_id, "set": row.set,
                        "segment": row.segment, "side": row.side, "test": test}
                moments = reduced.repetitions(subject, row.sensor_id, test)
                if vertical is None or not moments:
                    continue
                try:
                    calibration = SubsetCalibrations(vertical, moments,
                                                     right_axis=study.right_axis_vector(row.sensor_id)).full
                except CalibrationError as error:
                    rows.append({**base, "calibrated": False, "meets_requirements": False, "reason": str(error)})
                    continue
                rows.append({**base, "calibrated": True, **calibration.quality(), "reason": ""})
    if not rows:
        return pd.DataFrame(columns=[*_SENSOR_COLUMNS, "test", "calibrated", "meets_requirements", "reason"])
    return pd.DataFrame(rows)


def measured_extraction(quality: pd.DataFrame, *, min_share: float = 0.5) -> dict[tuple[str, str], tuple[str, ...]]:
    """The data's own Table 2: the tests that may calibrate each site.

    A test is allowed for a site when it meets the paper's requirements in at least
    ``min_share`` of the site's (subject, set) calibrations.

    Parameters
    ----------
    quality : pandas.DataFrame
        One row per calibration, with ``segment``, ``side``, ``test`` and the boolean
        ``meets_requirements``.
    min_share : float
        The least share (0-1) of calibrations that must meet the requirements.

    Returns
    -------
    dict
        ``(segment, side) -> tests`` (sorted tuple); sites with no allowed test are absent.
    """
    share = (quality.assign(ok=quality["meets_requirements"].astype(bool))
             .groupby(["segment", "side", "test"])["ok"].mean())
    allowed: dict[tuple[str, str], list[str]] = {}
    for (segment, side, test), value in share.items():
        if value >= min_share:
            allowed.setdefault((segment, side), []).append(test)
    return {k: tuple(sorted(v)) for k, v in allowed.items()}


def resettable_table(quality: pd.DataFrame) -> pd.DataFrame:
    """Share of calibrations meeting the requirements per test and site (measured Table 2)."""
    frame = quality.assign(ok=quality["meets_requirements"].astype(bool))
    return (frame.groupby(["test", "segment", "side"], sort=True)["ok"]
            .agg(share="mean", n="count").reset_index())


# --- Objectives 1 and 2: correlations of calibrated signals ------------------------------


def _pairs(study: Study, kind: str, pair_key: tuple[str, ...] = ("segment", "side")) -> list[dict]:
    """Sensor pairs: ``sets`` (same site, frontal vs lateral) or ``segments`` (Objective 2).

    ``pair_key`` are the ``sensors.csv`` columns that identify "the same place" across sets
    (``("imu",)`` for the box experiment, where every sensor is on one segment).
    """
    sensors = study.sensors
    pairs = []
    if kind == "sets":
        sets = sorted(sensors["set"].unique())
        if len(sets) < 2:
            return []
        first, second = ("frontal", "lateral") if {"frontal", "lateral"} <= set(sets) else sets[:2]
        for key, group in sensors.groupby(list(pair_key), sort=True):
            key = key if isinstance(key, tuple) else (key,)
            a = group[group["set"] == first]
            b = group[group["set"] == second]
            if len(a) and len(b):
                name = a.segment.iloc[0] if tuple(pair_key) == ("segment", "side") else \
                    "-".join(f"{k}{v}" for k, v in zip(pair_key, key))
                pairs.append({"name": name, "segment": name, "side": a.side.iloc[0], "set": f"{first}-{second}",
                              "a": a.sensor_id.iloc[0], "b": b.sensor_id.iloc[0], "taps": None})
    elif kind == "segments":
        for name, (seg_a, seg_b, taps) in SEGMENT_PAIRS.items():
            for (set_name, side), group in sensors.groupby(["set", "side"], sort=True):
                a = group[group["segment"] == seg_a]
                b = group[group["segment"] == seg_b]
                if len(a) and len(b):
                    pairs.append({"name": name, "segment": name, "side": side, "set": set_name,
                                  "a": a.sensor_id.iloc[0], "b": b.sensor_id.iloc[0], "taps": taps})
    else:
        raise ValueError(f"kind must be 'sets' or 'segments', got {kind!r}")
    return pairs


def sensor_pairs(study: Study, kind: str) -> list[dict]:
    """The sensor pairs the correlation objectives compare on a study.

    Parameters
    ----------
    study : Study
        The study.
    kind : str
        ``"sets"`` (Objective 1: one sensor of each of two sets on one site) or ``"segments"``
        (Objective 2: head-chest and thigh-shank of one set and side,
        :data:`analysis.protocol.SEGMENT_PAIRS`).

    Returns
    -------
    list of dict
        ``name``, ``segment``, ``side``, ``set``, ``a``, ``b`` (sensor ids) and ``taps`` (the
        tests applied, ``None``: every test), as :func:`correlation_table` uses them.
    """
    return _pairs(study, kind)


def _sensor_meta(study: Study) -> dict[str, dict]:
    """``sensor_id -> {"sensor_id", "set", "segment", "side"}``, built once per study."""
    names = ("sensor_id", "set", "segment", "side")
    return {row[0]: dict(zip(names, row)) for row in zip(*(study.sensors[name].tolist() for name in names))}


def correlation_table(calibrations: StudyCalibrations, *, kind: str = "sets",
                      quantities: Iterable[str] = ("acc",),
                      settings: SegmentationSettings = SegmentationSettings(),
                      tex_tests: Iterable[str] | None = None,
                      pair_key: tuple[str, ...] = ("segment", "side")) -> pd.DataFrame:
    """Correlation of two calibrated sensors for every subject, Tex, Tap and repetition.

    Each sensor is rotated by its own calibration from ``Tex`` (eq. 7 / 9); the two signals
    are cut to the active span of the ``Tap`` repetition (Figure 5 "trimmed data", the
    first sensor's drivers), aligned by cross-correlation (±:data:`MAX_LAG_S`) and
    correlated with :func:`analysis.method.correlation.correlate_calibrated` (pooled over the three
    axes after per-axis centring; per-axis values in ``r_x``, ``r_y``, ``r_z``).

    Parameters
    ----------
    kind
        ``"sets"`` (Objective 1) or ``"segments"`` (Objective 2).
    quantities
        ``"acc"`` and/or ``"gyr"``.
    tex_tests
        Restrict the extraction tests (e.g. ``["B1"]`` for the box).
    pair_key
        Columns identifying the same place across the two sets (``kind="sets"``).

    Returns
    -------
    pandas.DataFrame
        subject_id, pair, segment, side, set, tex, tap, repetition, quantity, r (pooled,
        per-axis centred), r_x, r_y, r_z, r_flattened (globally centred, MATLAB ``corr2``
        style, for comparison with the paper), rms_difference (the paper's RMS difference of
        the two calibrated signals: m/s^2 for ``acc``, rad/s for ``gyr``), lag_samples, n_samples.
    """
    study = calibrations.study
    pairs = _pairs(study, kind, tuple(pair_key))
    meta = _sensor_meta(study)
    wanted_tex = None if tex_tests is None else set(tex_tests)
    rows = []
    for rec_row in study.recordings.itertuples(index=False):
        if rec_row.test == STATIC_TEST:
            continue
        relevant = [p for p in pairs if p["taps"] is None or rec_row.test in p["taps"]]
        if not relevant:
            continue
        recording = study.load_recording(rec_row.subject_id, rec_row.test, rec_row.repetition)
        masks = sensor_masks(recording, study.sensors, settings=settings)
        max_lag = int(round(MAX_LAG_S * recording.sampling_rate_hz))
        for pair in relevant:
            site_a = (meta[pair["a"]]["segment"], meta[pair["a"]]["side"])
            site_b = (meta[pair["b"]]["segment"], meta[pair["b"]]["side"])
            tex_a = set(calibrations.extraction.get(site_a, ()))
            tex_b = set(calibrations.extraction.get(site_b, ()))
            span = trim_span(masks[pair["a"]])
            for tex in sorted(tex_a & tex_b):
                if wanted_tex is not None and tex not in wanted_tex:
                    continue
                cal_a = calibrations.full(rec_row.subject_id, pair["a"], tex)
                cal_b = calibrations.full(rec_row.subject_id, pair["b"], tex)
                if cal_a is None or cal_b is None:
                    continue
                for quantity in quantities:
                    data = recording.acc if quantity == "acc" else recording.gyr
                    try:
                        result = correlate_calibrated(cal_a.apply(data[pair["a"]][span]),
                                                      cal_b.apply(data[pair["b"]][span]), max_lag_samples=max_lag)
                    except ValueError:  # a signal constant on every axis (noise-free data): undefined
                        result = _UNDEFINED
                    rows.append({
                        "subject_id": rec_row.subject_id, "pair": pair["name"], "segment": pair["segment"],
                        "side": pair["side"], "set": pair["set"], "tex": tex, "tap": rec_row.test,
                        "repetition": int(rec_row.repetition), "quantity": quantity, "r": result.pooled,
                        "r_x": float(result.per_axis[0]), "r_y": float(result.per_axis[1]),
                        "r_z": float(result.per_axis[2]), "r_flattened": result.flattened,
                        "rms_difference": result.rms_difference, "lag_samples": result.lag_samples,
                        "n_samples": result.n_samples,
                    })
    columns = ["subject_id", "pair", "segment", "side", "set", "tex", "tap", "repetition", "quantity", "r",
               "r_x", "r_y", "r_z", "r_flattened", "rms_difference", "lag_samples", "n_samples"]
    return pd.DataFrame(rows, columns=columns).sort_values(
        ["quantity", "pair", "side", "set", "subject_id", "tex", "tap", "repetition"], ignore_index=True)


# --- Objectives 3, 4 and 5: angles between calibrations ----------------------------------


def convergence_table(calibrations: StudyCalibrations, kind: str) -> pd.DataFrame:
    """Angles between calibrations from subsets of repetitions of one test.

    Batched (:func:`analysis.method.batch.comparison_angles`: the sensors with the same
    repetitions at once, one eigen-decomposition for all their subsets); a sensor the batch
    finds refused in any subset goes through the per-call functions of
    :mod:`analysis.method.rotations`, which give its rows or its refusal.  The numbers are the
    per-call path's to the last bit (``tests/study/test_objectives.py``).

    Parameters
    ----------
    kind
        ``"incremental"`` (eq. 11, every ``A_k`` vs ``A_k ∪ {a}``), ``"to_last"`` (eq. 13,
        every subset vs all repetitions) or ``"retest"`` (eq. 15, every pair of distinct
        :data:`RETEST_SUBSET_SIZE`-subsets).  A calibration with fewer than
        :data:`MIN_REPETITIONS` repetitions of its test gives no row.

    Returns
    -------
    pandas.DataFrame
        subject_id, sensor_id, set, segment, side, tex, then the comparison's own columns
        (:data:`ANGLE_COLUMNS`: ``k``, ``subset``, ... and ``angle_deg``); these columns and no
        row when nothing compares.
    """
    functions = {"incremental": incremental_angles, "to_last": to_last_angles,
                 "retest": lambda subsets: retest_angles(subsets, RETEST_SUBSET_SIZE)}
    if kind not in functions:
        raise ValueError(f"kind must be one of {sorted(functions)}, got {kind!r}")
    lead = [*_SENSOR_COLUMNS, "tex"]
    keys = [key for key, subsets in sorted(calibrations.subsets.items())
            if key not in calibrations.failures and len(subsets.labels) >= MIN_REPETITIONS[kind]]
    # the others compare nothing, but their full calibration is judged all the same (a refusal is recorded)
    compared = set(keys)
    _full_matrices(calibrations, [key for key in sorted(calibrations.subsets) if key not in compared])
    by_labels: dict[tuple, list] = {}
    for key in keys:
        by_labels.setdefault(calibrations.subsets[key].labels, []).append(key)
    results: dict[tuple, tuple[dict, np.ndarray]] = {}  # key -> (comparison columns, angles)
    for group in by_labels.values():
        columns, angles, accepted = comparison_angles([calibrations.subsets[key] for key in group], kind,
                                                      RETEST_SUBSET_SIZE)
        for key, row, ok in zip(group, angles, accepted):
            if ok:
                results[key] = (columns, row)
                continue
            if calibrations.full(*key) is None:  # the per-call path: the refusal and its reason
                continue
            try:
                frame = functions[kind](calibrations.subsets[key])
            except CalibrationError as error:
                calibrations.failures[(*key, kind)] = str(error)
                continue
            results[key] = ({name: frame[name].tolist() for name in ANGLE_COLUMNS[kind][:-1]},
                            frame["angle_deg"].to_numpy(dtype=float))
    if not results:
        return pd.DataFrame(columns=[*lead, *ANGLE_COLUMNS[kind]])
    sensor_meta = _sensor_meta(calibrations.study)
    ordered = [key for key in keys if key in results]
    sizes = [len(results[key][1]) for key in ordered]
    each_key = np.repeat(np.arange(len(ordered)), sizes)
    table = {name: _taken(values, each_key) for name, values in zip(
        lead, zip(*((subject, *(sensor_meta[sensor][c] for c in _SENSOR_COLUMNS[1:]), tex)
                    for subject, sensor, tex in ordered)))}
    # the comparison's own columns: one per group of sensors (the same object), taken once per key
    distinct = {id(results[key][0]): results[key][0] for key in ordered}
    start = dict(zip(distinct, np.cumsum([0, *(len(next(iter(columns.values()))) for columns in distinct.values())])))
    positions = np.concatenate([start[id(results[key][0])] + np.arange(size) for key, size in zip(ordered, sizes)])
    for name in ANGLE_COLUMNS[kind][:-1]:
        table[name] = _taken([value for columns in distinct.values() for value in columns[name]], positions)
    table["angle_deg"] = np.concatenate([results[key][1] for key in ordered])
    return pd.DataFrame(table, columns=[*lead, *ANGLE_COLUMNS[kind]])


def _taken(values: list, positions: np.ndarray):
    """The column ``[values[p] for p in positions]``, typed as pandas types ``values`` (strings: one Arrow take)."""
    return pd.Series(values).take(positions).array


def _full_matrices(calibrations: StudyCalibrations, keys: Iterable[tuple]) -> dict[tuple, np.ndarray]:
    """``key -> 0_i R_Tj`` (all repetitions) for the keys that calibrate, batched by repetition labels.

    A key the batch finds refused goes through :meth:`StudyCalibrations.full` (which records the reason).
    """
    keys = [key for key in dict.fromkeys(keys) if key in calibrations.subsets and key not in calibrations.failures]
    by_labels: dict[tuple, list] = {}
    for key in keys:
        by_labels.setdefault(calibrations.subsets[key].labels, []).append(key)
    matrices = {}
    for labels, group in by_labels.items():
        stacked, accepted = sensor_subset_matrices([calibrations.subsets[key] for key in group], [labels])
        for key, matrix, ok in zip(group, stacked[:, 0], accepted[:, 0]):
            if ok:
                matrices[key] = matrix
            elif (calibration := calibrations.full(*key)) is not None:
                matrices[key] = calibration.matrix
    return matrices


def cross_test_table(calibrations: StudyCalibrations) -> pd.DataFrame:
    """Eq. 16: angle between the calibrations of one sensor from every pair of its tests.

    The matrices are batched (:func:`analysis.method.batch.sensor_subset_matrices`) and the
    angles computed on one stack; the same numbers as :func:`analysis.method.rotations.cross_test_angles`.
    """
    study = calibrations.study
    sensor_meta = _sensor_meta(study)
    sensor_rows = list(study.sensors.itertuples(index=False))
    wanted = [(subject, row.sensor_id, test) for subject in study.subjects["subject_id"]
              for row in sensor_rows for test in calibrations.extraction.get(_site(row), ())]
    matrices = _full_matrices(calibrations, wanted)
    rows, first, second = [], [], []
    for subject in study.subjects["subject_id"]:
        for row in sensor_rows:
            available = sorted(test for test in calibrations.extraction.get(_site(row), ())
                               if (subject, row.sensor_id, test) in matrices)
            for test_a, test_b in combinations(available, 2):
                rows.append((subject, *(sensor_meta[row.sensor_id][c] for c in _SENSOR_COLUMNS[1:]),
                             f"{test_a}-{test_b}"))
                first.append(matrices[(subject, row.sensor_id, test_a)])
                second.append(matrices[(subject, row.sensor_id, test_b)])
    columns = ["subject_id", "sensor_id", "set", "segment", "side", "tex_pair", "angle_deg"]
    if not rows:
        return pd.DataFrame(columns=columns)
    angles = np.atleast_1d(angle_between(np.stack(first), np.stack(second)))
    return pd.DataFrame([(*row, float(angle)) for row, angle in zip(rows, angles)], columns=columns)


def set_comparison(frame: pd.DataFrame, *, value: str, pair_on: Iterable[str],
                   by: Iterable[str] = ("segment",), first: str = "frontal", second: str = "lateral") -> pd.DataFrame:
    """Paired t-test between the two sets per group (Tables 7, 8, 10).

    Rows are paired when equal on ``pair_on`` (e.g. subject, side, tex, subset).
    """
    by, pair_on = list(by), list(pair_on)
    rows = []
    for key, group in frame.groupby(by, sort=True):
        key = key if isinstance(key, tuple) else (key,)
        result = paired_t_test(group, pair_on=pair_on, condition="set", value=value, first=first,
                               second=second)
        rows.append({**dict(zip(by, key)), **result})
    if not rows:  # no group: the columns of one, no row
        empty = paired_t_test(frame, pair_on=pair_on, condition="set", value=value, first=first, second=second)
        return pd.DataFrame(columns=[*by, *empty])
    return pd.DataFrame(rows)


def set_comparison_models(frame: pd.DataFrame, *, value: str, pair_on: Iterable[str], nested: Iterable = (),
                          by: Iterable[str] = ("segment",), first: str = "frontal",
                          second: str = "lateral") -> pd.DataFrame:
    """The paired t-test and the mixed model side by side, per group (Tables 7, 8, 10).

    Both compare the same pairs (rows equal on ``pair_on``); the mixed model
    (:func:`analysis.study.stats.mixed_model_effect`: subject random effect, a variance
    component per ``nested`` level, t on ``n_subjects - 1`` df) respects that the pairs come
    from a few subjects.

    Returns
    -------
    pandas.DataFrame
        One row per group: ``t_``-prefixed columns of :func:`analysis.study.stats.paired_t_test`
        (``t_n``, ``t_effect`` = mean difference first - second, ``t_ci_low``, ``t_ci_high``,
        ``t_p_value``, ...), ``mixed_``-prefixed columns of the mixed model (``mixed_effect``,
        ``mixed_ci_low``, ``mixed_ci_high``, ``mixed_p_value``, ``mixed_n_subjects``,
        ``mixed_components``, ``mixed_converged``, ``mixed_warnings``, ``mixed_reason``, ...) and
        ``conclusion_differs`` (significant at 0.05 in one and not the other; False when either
        is not computable).
    """
    by, pair_on = list(by), list(pair_on)
    rows = []
    for key, group in frame.groupby(by, sort=True):
        key = key if isinstance(key, tuple) else (key,)
        t_test = paired_t_test(group, pair_on=pair_on, condition="set", value=value, first=first, second=second)
        t_test["effect"] = t_test.pop("mean_difference")
        mixed = mixed_model_effect(group, pair_on=pair_on, condition="set", value=value, first=first,
                                   second=second, nested=nested)
        rows.append({**dict(zip(by, key)), **{f"t_{k}": v for k, v in t_test.items()},
                     **{f"mixed_{k}": v for k, v in mixed.items()}})
    if not rows:  # no group: the columns of one, no row
        t_test = paired_t_test(frame, pair_on=pair_on, condition="set", value=value, first=first, second=second)
        t_test["effect"] = t_test.pop("mean_difference")
        mixed = mixed_model_effect(frame, pair_on=pair_on, condition="set", value=value, first=first,
                                   second=second, nested=nested)
        return pd.DataFrame(columns=[*by, *(f"t_{k}" for k in t_test), *(f"mixed_{k}" for k in mixed),
                                     "conclusion_differs"])
    table = pd.DataFrame(rows)
    both = table["t_p_value"].notna() & table["mixed_p_value"].notna()  # a test not computable concludes nothing
    table["conclusion_differs"] = both & ((table["t_p_value"] < ALPHA) != (table["mixed_p_value"] < ALPHA))
    return table


__all__ = [
    "ANGLE_COLUMNS",
    "MAX_LAG_S",
    "MIN_REPETITIONS",
    "RETEST_SUBSET_SIZE",
    "StudyCalibrations",
    "calibrate_study",
    "convergence_table",
    "correlation_table",
    "cross_test_table",
    "measured_extraction",
    "quality_table",
    "require_quiet_stance",
    "resettable_table",
    "sensor_pairs",
    "set_comparison",
    "set_comparison_models",
]
