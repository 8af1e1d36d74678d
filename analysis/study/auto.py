"""The automatic calibration of a whole study: every recording treated as unlabelled (issue 9).

:func:`calibrate_study_auto` runs :mod:`analysis.method.auto` on every sensor of every subject
of a study: each of the subject's recordings is searched for quiet stance, walking and
transitions without using its test label (:func:`analysis.method.auto.find_candidates`); all
of a sensor's candidates are judged together (one vertical from the quiet stance found in
any of them, every accepted unit summed).  What *is* used from the metadata is what a real
study knows of a sensor: its segment (the sign rule) and, by default, its ``right_axis``
hint from ``sensors.csv``.

Knee hinge (``hinge=``, :data:`HINGE_MODES`).  The thigh and shank sensors of one side and one
set (``sensors.csv`` ``segment``, ``side``, ``set``) share the knee's axis
(:mod:`analysis.method.hinge`): over the shank's strides (the windows of its stride units,
taken from both synchronous sensors), the axis is identified from the two gyroscopes and
used as the medial-lateral axis of both, with each sensor's own vertical (rule 1 of
:mod:`analysis.method.auto`) and sign (its hint, else ``forward_swing``).  ``"refused"``: only
for a thigh or shank the single-sensor rule refused; ``"always"``: both, whenever the hinge
calibrates (else the single-sensor result stays); ``"thigh"``: the thigh always, the shank
where refused; ``"off"`` (default) leaves the paper's method alone.  Measured (right-axis
hints; median / max error to the truth over 20 sensors per segment, deg; plane fit -> knee
hinge ``"always"``):

* default study (5 subjects x 5 repetitions of T0-T6): thighs 7.76 / 16.2 -> 1.08 / 5.7,
  shanks 2.07 / 3.3 -> 3.08 / 5.0 (all 40 calibrated either way);
* walking only (5 subjects x 3 repetitions of T6, ``SimulationOptions(tests=("T6",))``):
  thighs 3.12 / 5.4 over the 10 of 20 calibrated -> 2.01 / 11.3 over 20 of 20, shanks
  7.87 / 13.7 -> 2.66 / 5.4.

("hinge": ``"always"``; with ``"refused"`` the walking-only thighs are 1.44 / 5.4 over the
20.)  So the hinge is the more accurate for thighs in both, and for shanks when only walking
is recorded; the plane fit is better for shanks when the seated shank lifts (T4) are pooled
with the strides: ``"thigh"`` is the most accurate on the paper's protocol, ``"always"`` on
walking alone.  Without hints (``sign="rules"``) the hinge resolves 20 of 20 thigh signs of
the default study instead of 10, none wrong.  Part of the hinge's error is a difference of
definition, not of estimation: the hinge finds the knee axis, the truth is the body's
medial-lateral axis at quiet stance, and the simulated standing posture turns the right leg
by 5.7 deg and the left by 1.5 deg about the vertical (on rigid segments the hinge's axis is
the knee axis to 0.1 deg: ``tests/study/test_auto.py``).

The ankle (shank-foot) is not offered here: on the default simulated study its hinge axis is
23 deg (median) from the foot's true medial-lateral axis (the simulated ankle has a subtalar
joint too), against 2.3 deg for the paper's plane fit.

:func:`auto_accuracy` compares the result with a simulated study's truth (coverage and
error per segment) beside the labelled-test calibrations of
:func:`analysis.study.objectives.calibrate_study` on the same study.
"""

from __future__ import annotations

import sys
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd

from analysis.errors import InputError
from analysis.layout import Study
from analysis.method.auto import AutoCalibration, AutoOptions, calibrate_candidates, find_candidates
from analysis.method.bouts import QUIET_WINDOW_S
from analysis.method.hinge import JOINTS, calibrate_pair, pair_units
from analysis.method.rotations import angle_between
from analysis.study.synchronous import borrow_quiet_stance, synchronous_candidates

__all__ = [
    "SIGN_SOURCES",
    "HINGE_MODES",
    "AUTO_COLUMNS",
    "ACCURACY_SUMMARY_COLUMNS",
    "StudyAutoCalibrations",
    "calibrate_study_auto",
    "knee_pairs",
    "auto_accuracy",
    "REQUIREMENT_RULES",
    "requirement_rules_table",
]

#: Where the sign comes from: ``"hint"`` (``sensors.csv`` ``right_axis``, then nothing else is
#: needed) or ``"rules"`` (no hint: the segment's sign rule of :mod:`analysis.method.auto`).
SIGN_SOURCES: tuple[str, ...] = ("hint", "rules")
#: When the knee hinge calibrates a thigh or shank: never, only where the single-sensor rule
#: refused, the thigh always and the shank where refused (the most accurate on the default
#: simulated study, module notes), or both always (where the hinge calibrates).
HINGE_MODES: tuple[str, ...] = ("off", "refused", "thigh", "always")
#: Leading columns of :attr:`StudyAutoCalibrations.table`.
AUTO_COLUMNS: tuple[str, ...] = ("subject_id", "sensor_id", "set", "segment", "side", "n_recordings")
#: Columns of the summary of :func:`auto_accuracy`.
ACCURACY_SUMMARY_COLUMNS: tuple[str, ...] = (
    "segment", "method", "n", "n_calibrated", "coverage", "n_sign_resolved", "median_error_deg",
    "max_error_deg", "median_axis_error_deg", "n_bounded", "n_error_within_bound",
    "n_accuracy_bounded", "n_error_within_accuracy_bound", "median_accuracy_bound_deg",
)
_FLIP = np.diag([-1.0, -1.0, 1.0])  # the other sign of the medial-lateral axis: x0, y0 reversed


@dataclass(frozen=True, eq=False)
class StudyAutoCalibrations:
    """The automatic calibrations of a study.

    Attributes
    ----------
    study
        The study.
    options
        The :class:`~analysis.method.auto.AutoOptions` used.
    sign
        One of :data:`SIGN_SOURCES`.
    calibrations
        ``(subject_id, sensor_id) -> AutoCalibration``.
    recordings
        ``subject_id -> ((test, repetition), ...)`` of every recording searched (the labels
        only identify the files; they are not used to find anything).
    table
        One row per (subject, sensor): :data:`AUTO_COLUMNS` then
        :meth:`~analysis.method.auto.AutoCalibration.as_row`.
    """

    study: Study
    options: AutoOptions
    sign: str
    calibrations: Mapping[tuple[str, str], AutoCalibration]
    recordings: Mapping[str, tuple] = field(default_factory=dict)
    table: pd.DataFrame = field(default_factory=pd.DataFrame)


def _chosen(values, known: list[str], what: str) -> list[str]:
    if values is None:
        return list(known)
    values = list(values)
    unknown = [v for v in values if v not in known]
    if unknown:
        raise InputError(f"{what} {unknown} not in the study (known: {', '.join(known)})")
    return list(dict.fromkeys(values))


def calibrate_study_auto(
    study: Study,
    *,
    options: AutoOptions | None = None,
    sign: str = "hint",
    subjects: Iterable[str] | None = None,
    sensors: Iterable[str] | None = None,
    progress: bool = False,
    synchronous: bool = True,
    hinge: str = "thigh",
) -> StudyAutoCalibrations:
    """Calibrate every sensor of every subject from all its recordings, as unlabelled.

    Parameters
    ----------
    study
        From :func:`analysis.layout.load_study` (lazy is best: one recording is read at a time).
    options
        :class:`~analysis.method.auto.AutoOptions`.
    sign
        ``"hint"`` (default: the ``right_axis`` of ``sensors.csv``) or ``"rules"`` (the
        segment's sign rule, no hint).
    subjects, sensors
        Only these (default all).
    progress
        Report each recording on stderr.
    synchronous
        Share what the synchronous sensors of a set show (straight strides cut on a shank and
        judged on the pelvis, a quiet stance lent to a sensor never still alone:
        :mod:`analysis.study.synchronous`; default).  ``False`` treats every sensor alone.
        Measured: on the OpenSense example 4 of 8 sensors calibrated instead of 1; on the
        default simulated study the same sensors calibrated and median errors within
        0.35 deg of the sensors alone (feet 1.35 vs 1.50, thighs 8.10 vs 7.76 deg).
    hinge
        One of :data:`HINGE_MODES` (module notes): thighs and shanks from the knee's hinge axis.
        Default ``"thigh"``: the most accurate on the paper's protocol (free-living thighs
        median 1.1 deg from the truth instead of 7.8; a thigh the hinge refuses keeps its
        single-sensor calibration).

    Returns
    -------
    StudyAutoCalibrations
        Every (subject, sensor), calibrated or refused with the reason.

    Raises
    ------
    InputError
        An unknown subject, sensor, ``sign`` or ``hinge``.
    StudyError
        A recording does not load (:meth:`analysis.layout.Study.load_recording`).
    """
    opts = AutoOptions() if options is None else options
    if sign not in SIGN_SOURCES:
        raise InputError(f"sign must be one of {SIGN_SOURCES}, got {sign!r}")
    if hinge not in HINGE_MODES:
        raise InputError(f"hinge must be one of {HINGE_MODES}, got {hinge!r}")
    subject_ids = _chosen(subjects, list(study.subjects["subject_id"]), "subject(s)")
    sensor_ids = _chosen(sensors, list(study.sensor_ids), "sensor(s)")
    pairs = knee_pairs(study, sensor_ids) if hinge != "off" else []
    found, keys, paired = _find_study_candidates(study, subject_ids, sensor_ids, transitions=opts.transitions,
                                                 progress=progress, synchronous=synchronous, pairs=pairs,
                                                 quiet_window_s=opts.quiet_window_s)
    autos = _judge_study(study, found, keys, opts, sign)
    return _with_hinge(autos, paired, hinge, sign) if pairs else autos


def knee_pairs(study: Study, sensor_ids: Iterable[str] | None = None) -> list[tuple[str, str]]:
    """``(thigh, shank)`` sensor ids of one side and one set, among ``sensor_ids`` (default all).

    Parameters
    ----------
    study
        The study (its ``sensors.csv``).
    sensor_ids
        The sensors to pair (default all).

    Returns
    -------
    list of tuple
        One pair per (set, side) with exactly one thigh and one shank sensor.
    """
    proximal, distal = JOINTS["knee"]
    table = study.sensors
    if sensor_ids is not None:
        table = table[table["sensor_id"].isin(list(sensor_ids))]
    pairs = []
    for _, group in table.groupby(["set", "side"], sort=True):
        thigh = group[group["segment"] == proximal]["sensor_id"].tolist()
        shank = group[group["segment"] == distal]["sensor_id"].tolist()
        if len(thigh) == 1 and len(shank) == 1:
            pairs.append((thigh[0], shank[0]))
    return pairs


def _find_study_candidates(study: Study, subject_ids: list[str], sensor_ids: list[str], *, transitions: bool,
                           progress: bool, synchronous: bool = True, pairs: list[tuple[str, str]] = (),
                           quiet_window_s: float = QUIET_WINDOW_S) -> tuple[dict, dict, dict]:
    """Every recording read once: the candidates of every (subject, sensor), nothing judged yet.

    For each ``(thigh, shank)`` of ``pairs``, also both sensors' samples over the shank's strides.
    """
    meta = study.sensors.set_index("sensor_id")
    segments = meta["segment"].to_dict()
    groups = [[s for s in sensor_ids if meta.loc[s, "set"] == name]
              for name in dict.fromkeys(meta.loc[sensor_ids, "set"])]
    found: dict[tuple[str, str], list] = {(s, i): [] for s in subject_ids for i in sensor_ids}
    lent: dict[tuple[str, str], list] = {(s, i): [] for s in subject_ids for i in sensor_ids}
    paired: dict[tuple[str, str, str], list] = {(s, a, b): [] for s in subject_ids for a, b in pairs}
    keys: dict[str, list] = {s: [] for s in subject_ids}
    rows = study.recordings[study.recordings["subject_id"].isin(subject_ids)]
    for number, row in enumerate(rows.itertuples(index=False), start=1):  # one recording at a time
        if progress:
            print(f"auto {number}/{len(rows)}: {row.subject_id} {row.file}", file=sys.stderr, flush=True)
        recording = study.load_recording(row.subject_id, row.test, int(row.repetition))
        keys[row.subject_id].append((row.test, int(row.repetition)))
        if synchronous:  # one clock per set of sensors (sensors.csv "set")
            candidates = {}
            for members in groups:
                found_here, given, _ = synchronous_candidates(
                    recording.acc, recording.gyr, recording.sampling_rate_hz, {s: segments[s] for s in members},
                    recording=str(row.file), transitions=transitions, quiet_window_s=quiet_window_s)
                candidates.update(found_here)
                for sensor_id in members:
                    lent[(row.subject_id, sensor_id)].append(given.get(sensor_id, ()))
        else:
            candidates = {sensor_id: find_candidates(
                recording.acc[sensor_id], recording.gyr[sensor_id], recording.sampling_rate_hz,
                recording=str(row.file), transitions=transitions, quiet_window_s=quiet_window_s)
                for sensor_id in sensor_ids}
        for sensor_id in sensor_ids:
            found[(row.subject_id, sensor_id)].append(candidates[sensor_id])
        for a, b in pairs:  # the shank's strides, on both sensors of the pair
            windows = [(u.bout.start, u.bout.stop) for u in found[(row.subject_id, b)][-1].units if u.kind == "stride"]
            if windows:
                paired[(row.subject_id, a, b)].append(pair_units(
                    recording.acc[a], recording.gyr[a], recording.acc[b], recording.gyr[b],
                    recording.sampling_rate_hz, windows, recording=str(row.file)))
    if synchronous:  # rule 1's last resort: a sensor never still borrows the quiet stance
        found = {key: borrow_quiet_stance(value, lent[key]) for key, value in found.items()}
    return found, keys, paired


def _with_hinge(autos: StudyAutoCalibrations, paired: dict, mode: str, sign: str) -> StudyAutoCalibrations:
    """The knee hinge for the pairs of :func:`_find_study_candidates` (module notes)."""
    results = dict(autos.calibrations)
    opts, study = autos.options, autos.study
    for (subject_id, a, b), units in paired.items():
        single = (results[(subject_id, a)], results[(subject_id, b)])
        keep = {a: mode in ("refused",), b: mode in ("refused", "thigh")}  # keep a calibrated single-sensor result
        if all(r.calibrated and keep[sid] for sid, r in zip((a, b), single)):
            continue
        hints = [study.right_axis_vector(sid) if sign == "hint" else None for sid in (a, b)]
        hinged = calibrate_pair(units, *single, joint="knee", right_axis_a=hints[0], right_axis_b=hints[1],
                                names=(a, b), max_uncertainty_deg=opts.max_uncertainty_deg,
                                n_resamples=opts.n_resamples, confidence=opts.confidence, seed=opts.seed)
        for sensor_id, before, after in zip((a, b), single, hinged):
            if keep[sensor_id] and before.calibrated:
                continue
            if after.calibrated:
                results[(subject_id, sensor_id)] = after
            elif not before.calibrated:
                results[(subject_id, sensor_id)] = replace(before, reason=f"{before.reason}; {after.reason}")
            else:  # the hinge refused: the single-sensor calibration stays, and says so
                results[(subject_id, sensor_id)] = replace(before, notes=before.notes + (f"tried: {after.reason}",))
    table = []
    for row, (key, result) in zip(autos.table.to_dict("records"), results.items()):
        changed = result is not autos.calibrations[key]
        table.append({**{name: row[name] for name in AUTO_COLUMNS}, **result.as_row()} if changed else row)
    return replace(autos, calibrations=results, table=pd.DataFrame(table))


def _judge_study(study: Study, found: dict, keys: dict, opts: AutoOptions, sign: str) -> StudyAutoCalibrations:
    """Judge and calibrate the candidates found by :func:`_find_study_candidates`."""
    meta = study.sensors.set_index("sensor_id")
    results, table = {}, []
    for subject_id, sensor_id in found:
        sensor = meta.loc[sensor_id]
        hint = study.right_axis_vector(sensor_id) if sign == "hint" else None
        candidates = found[(subject_id, sensor_id)]
        if candidates:
            result = calibrate_candidates(candidates, right_axis=hint, segment=sensor["segment"], options=opts)
        else:
            result = AutoCalibration("refused", f"no recording of subject {subject_id!r}", None, None, None,
                                     pd.DataFrame(), segment=sensor["segment"])
        results[(subject_id, sensor_id)] = result
        row = result.as_row() if candidates else {"status": "refused", "reason": result.reason}
        table.append({"subject_id": subject_id, "sensor_id": sensor_id, "set": sensor["set"],
                      "segment": sensor["segment"], "side": sensor["side"],
                      "n_recordings": len(candidates), **row})
    return StudyAutoCalibrations(study, opts, sign, results, {s: tuple(v) for s, v in keys.items()},
                                 pd.DataFrame(table))


def _errors(auto: StudyAutoCalibrations, truth: Mapping[tuple[str, str], np.ndarray]) -> pd.DataFrame:
    rows = []
    for (subject_id, sensor_id), result in auto.calibrations.items():
        if (subject_id, sensor_id) not in truth:
            raise InputError(f"no true rotation for subject {subject_id!r}, sensor {sensor_id!r}")
        true = truth[(subject_id, sensor_id)]
        row = {"subject_id": subject_id, "sensor_id": sensor_id, "calibrated": result.calibrated,
               "sign_resolved": None, "error_deg": np.nan, "axis_error_deg": np.nan, "bound_deg": np.nan,
               "accuracy_bound_deg": np.nan}
        if result.calibrated:
            error = float(angle_between(result.matrix, true))
            row.update(sign_resolved=bool(result.sign_resolved), error_deg=error,
                       axis_error_deg=min(error, float(angle_between(_FLIP @ result.matrix, true))))
            spread = result.uncertainty
            if spread is not None and spread.total_deg is not None:
                row["bound_deg"] = float(spread.total_deg)
            if spread is not None and spread.accuracy_total_deg is not None:
                row["accuracy_bound_deg"] = float(spread.accuracy_total_deg)
        rows.append(row)
    return pd.DataFrame(rows)


def _summary(errors: pd.DataFrame, method: str) -> list[dict]:
    out = []
    for segment, group in errors.groupby("segment", sort=False):
        calibrated = group[group["calibrated"]]
        resolved = calibrated[calibrated["sign_resolved"] == True]  # noqa: E712 (object column)
        bounded = calibrated[calibrated["bound_deg"].notna()]
        accurate = calibrated[calibrated["accuracy_bound_deg"].notna()]
        out.append({
            "segment": segment, "method": method, "n": len(group), "n_calibrated": len(calibrated),
            "coverage": len(calibrated) / len(group), "n_sign_resolved": len(resolved),
            "median_error_deg": float(resolved["error_deg"].median()) if len(resolved) else np.nan,
            "max_error_deg": float(resolved["error_deg"].max()) if len(resolved) else np.nan,
            "median_axis_error_deg": float(calibrated["axis_error_deg"].median()) if len(calibrated) else np.nan,
            "n_bounded": len(bounded),
            "n_error_within_bound": int((bounded["error_deg"] <= bounded["bound_deg"]).sum()),
            "n_accuracy_bounded": len(accurate),
            "n_error_within_accuracy_bound": int((accurate["error_deg"] <= accurate["accuracy_bound_deg"]).sum()),
            "median_accuracy_bound_deg": float(accurate["accuracy_bound_deg"].median()) if len(accurate) else np.nan,
        })
    return out


def auto_accuracy(
    autos: Iterable[StudyAutoCalibrations],
    truth: Mapping[tuple[str, str], np.ndarray],
    *,
    labelled: bool = True,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Coverage and error against the truth, per segment, of automatic and labelled calibrations.

    Parameters
    ----------
    autos
        Results of :func:`calibrate_study_auto` on one study (e.g. ``sign="hint"`` and
        ``sign="rules"``); each is a ``method`` ``"auto (<sign>)"``.
    truth
        ``(subject_id, sensor_id) -> 0_iR`` (:func:`analysis.study.truth.read_true_calibrations`).
    labelled
        Also the labelled tests of the paper's Table 2 (:func:`analysis.study.objectives.calibrate_study`
        on :func:`analysis.study.reduce.reduce_study`, right-axis hints), one ``method``
        ``"labelled <test>"`` per test.

    Returns
    -------
    summary : pandas.DataFrame
        :data:`ACCURACY_SUMMARY_COLUMNS`, one row per (segment, method).  ``median_error_deg``
        and ``max_error_deg`` are the angle (eq. 14) to the truth over the calibrations whose
        sign was resolved; ``median_axis_error_deg`` over all calibrated, the sign ignored
        (the smaller angle of the two signs of the medial-lateral axis); ``n_error_within_bound``
        counts the errors within the stated 95 % bound (a precision: see
        :mod:`analysis.method.uncertainty`), ``n_error_within_accuracy_bound`` those within the
        accuracy bound (precision and model term).
    errors : pandas.DataFrame
        One row per (method, subject, sensor): ``calibrated``, ``sign_resolved``,
        ``error_deg``, ``axis_error_deg``, ``bound_deg``, ``accuracy_bound_deg`` (auto only).
    """
    autos = list(autos)
    if not autos:
        raise InputError("autos: give at least one StudyAutoCalibrations")
    study = autos[0].study
    segments = study.sensors.set_index("sensor_id")["segment"]
    frames, summary = [], []
    for auto in autos:
        errors = _errors(auto, truth).assign(method=f"auto ({auto.sign})")
        errors["segment"] = errors["sensor_id"].map(segments)
        frames.append(errors)
        summary += _summary(errors, f"auto ({auto.sign})")
    if labelled:
        from analysis.study.objectives import calibrate_study
        from analysis.study.reduce import reduce_study

        calibrations = calibrate_study(study, reduce_study(study))
        rows = []
        for (subject_id, sensor_id, test), _ in sorted(calibrations.subsets.items()):
            calibration = calibrations.full(subject_id, sensor_id, test)
            row = {"subject_id": subject_id, "sensor_id": sensor_id, "method": f"labelled {test}",
                   "segment": segments[sensor_id], "calibrated": calibration is not None,
                   "sign_resolved": None, "error_deg": np.nan, "axis_error_deg": np.nan, "bound_deg": np.nan,
                   "accuracy_bound_deg": np.nan}
            if calibration is not None:
                error = float(angle_between(calibration.matrix, truth[(subject_id, sensor_id)]))
                row.update(sign_resolved=bool(calibration.sign_resolved), error_deg=error,
                           axis_error_deg=min(error, float(angle_between(_FLIP @ calibration.matrix,
                                                                         truth[(subject_id, sensor_id)]))))
            rows.append(row)
        for (subject_id, sensor_id, test), _ in sorted(calibrations.failures.items()):
            if (subject_id, sensor_id, test) not in calibrations.subsets:
                rows.append({"subject_id": subject_id, "sensor_id": sensor_id, "method": f"labelled {test}",
                             "segment": segments[sensor_id], "calibrated": False, "sign_resolved": None,
                             "error_deg": np.nan, "axis_error_deg": np.nan, "bound_deg": np.nan,
                             "accuracy_bound_deg": np.nan})
        labelled_errors = pd.DataFrame(rows)
        frames.append(labelled_errors)
        for method, group in labelled_errors.groupby("method", sort=True):
            summary += _summary(group, method)
    order = {name: k for k, name in enumerate(dict.fromkeys(segments))}
    table = pd.DataFrame(summary, columns=list(ACCURACY_SUMMARY_COLUMNS))
    table = table.sort_values(["segment", "method"], key=lambda c: c.map(order) if c.name == "segment" else c,
                              kind="stable").reset_index(drop=True)
    return table, pd.concat(frames, ignore_index=True)


#: The requirement rules compared by :func:`requirement_rules_table`: which of the paper's three
#: requirements a unit (stride or transition) must meet to be pooled.
REQUIREMENT_RULES: Mapping[str, tuple[str, ...]] = {
    "all three (paper)": ("sagittal", "pitch", "range_of_motion"),
    "sagittal + pitch": ("sagittal", "pitch"),
    "sagittal only": ("sagittal",),
    "none": (),
}


def requirement_rules_table(
    study: Study,
    truth: Mapping[tuple[str, str], np.ndarray],
    *,
    rules: Mapping[str, tuple[str, ...]] | None = None,
    options: AutoOptions | None = None,
    sign: str = "hint",
) -> pd.DataFrame:
    """Which requirement rule gives the lowest error at which coverage, against the truth.

    The same automatic calibration (:func:`calibrate_study_auto`) is run once per rule, each rule
    being the set of the paper's requirements a unit must meet to be pooled
    (:attr:`analysis.method.auto.AutoOptions.requirements`); everything else is unchanged.

    Parameters
    ----------
    study : Study
        A simulated study (its recordings are treated as unlabelled).
    truth : Mapping
        ``(subject_id, sensor_id) -> 0_iR`` (:func:`analysis.study.truth.read_true_calibrations`).
    rules : Mapping, optional
        ``name -> requirements``; default :data:`REQUIREMENT_RULES`.
    options : AutoOptions, optional
        The other options (default :class:`~analysis.method.auto.AutoOptions`).
    sign : str
        As in :func:`calibrate_study_auto`.

    Returns
    -------
    pandas.DataFrame
        :data:`ACCURACY_SUMMARY_COLUMNS` with ``method`` the rule's name, one row per (segment, rule).
    """
    rules = REQUIREMENT_RULES if rules is None else rules
    base = AutoOptions() if options is None else options
    if sign not in SIGN_SOURCES:
        raise InputError(f"sign must be one of {SIGN_SOURCES}, got {sign!r}")
    subject_ids, sensor_ids = list(study.subjects["subject_id"]), list(study.sensor_ids)
    # the candidates do not depend on the requirements: found once, judged once per rule
    found, keys, _ = _find_study_candidates(study, subject_ids, sensor_ids, transitions=base.transitions,
                                            progress=False, quiet_window_s=base.quiet_window_s)
    tables = []
    for name, requirements in rules.items():  # loop over a handful of rules
        autos = _judge_study(study, found, keys, replace(base, requirements=tuple(requirements)), sign)
        summary, _ = auto_accuracy([autos], truth, labelled=False)
        tables.append(summary.assign(method=name))
    return pd.concat(tables, ignore_index=True)[list(ACCURACY_SUMMARY_COLUMNS)]


def main(argv: Sequence[str] | None = None) -> int:
    """Print the free-living accuracy of a simulated study: ``python -m analysis.study.auto STUDY``.

    Every recording calibrated as unlabelled with the defaults (hints from ``sensors.csv``),
    against the truth, beside the labelled tests; the numbers of the README's free-living table.

    Parameters
    ----------
    argv
        ``[study folder]``.

    Returns
    -------
    int
        0.
    """
    from analysis.layout import load_study
    from analysis.study.truth import read_true_calibrations

    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) != 1:
        raise SystemExit("usage: python -m analysis.study.auto STUDY")
    study = load_study(args[0], load_recordings=False)
    truth = read_true_calibrations(study.root)
    if truth is None:
        raise SystemExit(f"{study.root}: not a simulated study (no truth/sensors.csv)")
    table, _ = auto_accuracy([calibrate_study_auto(study)], truth)
    with pd.option_context("display.width", 200, "display.max_columns", 30, "display.max_rows", 200):
        print(table.round(2).to_string(index=False))
    auto = table[table["method"].str.startswith("auto")]
    n, k = int(auto["n_accuracy_bounded"].sum()), int(auto["n_error_within_accuracy_bound"].sum())
    print(f"auto: accuracy bound covers the true error in {k} of {n} calibrations ({k / max(n, 1):.1%}); "
          f"precision bound {int(auto['n_error_within_bound'].sum())} of {int(auto['n_bounded'].sum())}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
