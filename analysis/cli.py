"""The command line: check a study, calibrate it, apply the calibrations, report them.

Usage (``imu-calib`` is installed by the package; ``python -m analysis`` is the same)::

    imu-calib check STUDY
    imu-calib calibrate STUDY --out cal.json --static T0 --motion T5 [T6 ...]
                        [--subject S ...] [--sensor ID ...] [--repetitions N ...] [--scheduler ADDRESS|local]
    imu-calib calibrate STUDY --auto --out cal.json [--subject S ...] [--sensor ID ...]
    imu-calib apply STUDY cal.json --out OUT_DIR [--force]
    imu-calib report cal.json
    imu-calib simulate OUT_DIR [--subjects N] [--seed S] [--repetitions N] [--tests T1 T4]
    imu-calib import {opensense,gaitmap,mobilised} SRC --out STUDY
    imu-calib import csv SRC --map map.json --out STUDY

Exit status: 0 when the run completed (refused calibrations are results, not failures);
1 when the input is bad (a one-line reason on stderr, no traceback) or ``check`` found
problems; 2 for bad command-line arguments (argparse) and for what is not yet available;
130 when stopped with Ctrl-C (nothing half written); 70 for an internal error, a bug of this
package: a one-line summary and where to look (``IMU_CALIB_TRACEBACK=1`` shows the traceback).
Nothing in an input folder is ever written; every output appears whole or not at all
(:mod:`analysis.atomic`).
"""

from __future__ import annotations

import argparse
import functools
import os
import sys
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path

import numpy as np

from analysis.errors import AnalysisError, CalibrationError, InputError, StudyError

__all__ = ["main"]

#: Exit status of a completed run.
EXIT_OK = 0
#: Exit status for bad input (and for ``check`` finding problems).
EXIT_PROBLEM = 1
#: Exit status for bad arguments and for a feature that is not yet available.
EXIT_USAGE = 2
#: Exit status when stopped by Ctrl-C (128 + SIGINT).
EXIT_INTERRUPTED = 130
#: Exit status for an internal error (a bug, not the input; sysexits' EX_SOFTWARE).
EXIT_INTERNAL = 70

_APPLIED_FILE = "applied_calibration.json"
#: A body-frame component of a vector within a per-axis range r is within sqrt(3) r.
_BODY_RANGE_FACTOR = float(np.sqrt(3.0))


def _say(message: str) -> None:
    """Progress and notes: stderr, so stdout stays the command's result."""
    print(message, file=sys.stderr, flush=True)


def _one_line(text: object) -> str:
    return " ".join(str(text).split())


def _checked_output(out: Path, inputs: Sequence[Path], *, force: bool) -> Path:
    """The resolved output folder: never an input, inside one or holding one; replaced only with ``force``."""
    target = out.resolve()
    for source in inputs:
        source = source.resolve()
        if target == source or target.is_relative_to(source) or source.is_relative_to(target):
            raise InputError(f"--out {out} would overwrite or contain the input {source}; "
                             "choose a folder outside it")
    from analysis.layout import output_study_folder

    return output_study_folder(out, replace=force, flag="--force", error=InputError)


# --------------------------------------------------------------------------------------
# check
# --------------------------------------------------------------------------------------


def _cmd_check(args: argparse.Namespace) -> int:
    """Every problem of the study, one per line on stdout, then a summary line (:func:`analysis.layout.check_study`)."""
    from analysis.layout import check_study

    def progress(number: int, total: int, what: str) -> None:
        _say(f"check {number}/{total}: {what}")

    result = check_study(args.study, progress=None if args.quiet else progress)
    for problem in result.problems:
        print(f"problem: {_one_line(problem)}")
    for note in result.not_checked:
        print(f"not checked: {note}")
    for note in result.notes:
        print(f"note: {_one_line(note)}")
    name = Path(args.study).resolve().name or str(args.study)
    read = f"{result.recordings_checked} of {result.recordings_listed} recording file(s) read"
    if result.ok:
        print(f"{name}: no problems (3 metadata tables, {read})")
        return EXIT_OK
    count = len(result.problems)
    print(f"{name}: {count} problem(s) in {len(result.files)} file(s); {read}")
    return EXIT_PROBLEM


# --------------------------------------------------------------------------------------
# calibrate
# --------------------------------------------------------------------------------------


def _chosen(values, known: Sequence[str], what: str, where: str) -> list[str]:
    """``values`` (all of ``known`` when ``None``), each checked to be in ``known``."""
    if values is None:
        return list(known)
    unknown = [v for v in values if v not in known]
    if unknown:
        raise InputError(f"{what} {unknown} not in {where} (known: {', '.join(known)})")
    return list(dict.fromkeys(values))


def _selection(args: argparse.Namespace, study):
    """The subjects, sensors, static recordings and motion recordings chosen by the arguments."""
    from analysis.layout import RECORDINGS_FILE, SENSORS_FILE, SUBJECTS_FILE
    from analysis.protocol import DEFAULT_SEGMENTATION_DRIVERS

    recordings = study.recordings
    tests_present = sorted(set(recordings["test"]))
    where = study.root / RECORDINGS_FILE
    if args.static not in tests_present:
        raise InputError(f"--static {args.static}: no such test in {where} (tests: {', '.join(tests_present)})")
    for test in args.motion:
        if test == args.static:
            raise InputError(f"--motion {test}: the static test cannot also be a motion test")
        if test not in tests_present:
            raise InputError(f"--motion {test}: no such test in {where} (tests: {', '.join(tests_present)})")
        if test not in DEFAULT_SEGMENTATION_DRIVERS:
            raise InputError(f"--motion {test}: no segmentation rule for this test (known: "
                             f"{', '.join(DEFAULT_SEGMENTATION_DRIVERS)}); unlabelled recordings need --auto")
    if args.repetitions is not None and any(r < 1 for r in args.repetitions):
        raise InputError(f"--repetitions {args.repetitions}: repetitions are positive integers")
    subjects = _chosen(args.subject, list(study.subjects["subject_id"]), "--subject", study.root / SUBJECTS_FILE)
    sensors = _chosen(args.sensor, list(study.sensor_ids), "--sensor", study.root / SENSORS_FILE)
    static, motion = {}, []
    for subject in subjects:
        rows = recordings[(recordings["subject_id"] == subject) & (recordings["test"] == args.static)]
        if len(rows):
            static[subject] = int(rows["repetition"].min())
        chosen = recordings[(recordings["subject_id"] == subject) & recordings["test"].isin(args.motion)]
        if args.repetitions is not None:
            chosen = chosen[chosen["repetition"].isin(args.repetitions)]
        motion.extend((subject, row.test, int(row.repetition)) for row in chosen.itertuples(index=False))
    if not motion:
        raise InputError(f"no recording of test(s) {args.motion} (repetitions {args.repetitions or 'all'}) for "
                         f"subject(s) {subjects} in {where}")
    return subjects, sensors, static, motion


def _calibration_out(out: str, study) -> Path:
    """``--out`` of ``calibrate``: the calibration file, never inside the input study."""
    path = Path(out)
    if path.resolve().is_relative_to(study.root.resolve()):
        raise InputError(f"--out {path} is inside the input study {study.root}; write it elsewhere")
    return path


def _metadata_inputs(study) -> list[dict]:
    """The calibration file's ``inputs`` records of the study's three tables."""
    from analysis import calfile
    from analysis.layout import RECORDINGS_FILE, SENSORS_FILE, SUBJECTS_FILE

    names = (SUBJECTS_FILE, SENSORS_FILE, RECORDINGS_FILE)
    return [calfile.file_record(study.root / name, study.root) for name in names]


def _write_calibrations(out: Path, study, inputs, run_options: dict, entries: list[dict], what: str) -> int:
    """Write the calibration file and say how many sensors were calibrated and refused."""
    from analysis import calfile

    calfile.write_calibration_file(out, study={"name": study.name, "path": study.root.resolve().as_posix()},
                                   inputs=inputs, options=run_options, calibrations=entries)
    calibrated = sum(entry["status"] == "calibrated" for entry in entries)
    _say(f"wrote {out}: {calibrated} calibrated, {len(entries) - calibrated} refused ({what})")
    return EXIT_OK


def _calibration_options(args: argparse.Namespace, **fields):
    """The :class:`~analysis.method.calibration.CalibrationOptions` of ``calibrate``'s flags (and ``fields``)."""
    from analysis.method.calibration import CalibrationOptions

    return CalibrationOptions(static_estimator=args.static_estimator, plane_source=args.plane_source,
                              sign_rule=args.sign_rule, repetition_weighting=args.repetition_weighting,
                              requirements=args.requirements, **fields)


def _calibration_job(study, sensors: Sequence[str], options, static_test: str, key: tuple[str, str, int]) -> tuple:
    """One recording of ``calibrate`` (labelled tests), here or in a Dask worker (``--scheduler``).

    Parameters
    ----------
    study : Study
        The study (lazily loaded: the recording is read here).
    sensors : sequence of str
        The chosen sensors (verticals are estimated for these).
    options : CalibrationOptions
        The calibration options (the static estimator and its minimum of samples).
    static_test : str
        The quiet-stance test.
    key : tuple
        ``(subject_id, test, repetition)``.

    Returns
    -------
    tuple
        ``(file record, verticals, vertical failures, moments, note)``: the calibration file's
        ``inputs`` record of the recording; for the static test ``(subject, sensor) -> i_z0`` and
        ``(subject, sensor) -> reason``; for a motion test the reduction's moments, or a note
        saying why the repetition is not used (``None`` when it is).

    Raises
    ------
    StudyError
        The recording is invalid.
    """
    from analysis import calfile
    from analysis.method.calibration import estimate_vertical
    from analysis.study.reduce import reduce_recording

    subject, test, repetition = key
    recording = study.load_recording(subject, test, repetition)
    record = calfile.file_record(recording.file, study.root)
    if test == static_test:
        verticals, failures = {}, {}
        for sensor_id in sensors:
            try:
                verticals[(subject, sensor_id)] = estimate_vertical(
                    recording.acc[sensor_id], estimator=options.static_estimator,
                    min_samples=options.min_static_samples)
            except CalibrationError as error:
                failures[(subject, sensor_id)] = f"{recording.file}: static test {test}: {error}"
        return record, verticals, failures, {}, None
    try:
        reduced = reduce_recording(recording, study.sensors, static_test=static_test)
    except CalibrationError as error:
        return record, {}, {}, {}, f"{test} repetition {repetition} not used: {_one_line(error)}"
    return record, {}, {}, dict(reduced.moments), None


def _cmd_calibrate(args: argparse.Namespace) -> int:
    if args.auto:
        return _cmd_calibrate_auto(args)
    from analysis import calfile
    from analysis.layout import load_study
    from analysis.method.uncertainty import calibration_uncertainty
    from analysis.study.reduce import SegmentationSettings

    options = _calibration_options(args, require_requirements=args.require_requirements)
    study = load_study(args.study, load_recordings=False)
    out = _calibration_out(args.out, study)
    subjects, sensors, static, motion = _selection(args, study)
    inputs = _metadata_inputs(study)
    jobs = [(s, args.static, static[s]) for s in subjects if s in static] + motion
    verticals: dict[tuple[str, str], np.ndarray] = {}
    vertical_failures: dict[tuple[str, str], str] = {}
    moments: dict[tuple[str, str], dict] = {}
    notes: dict[str, list[str]] = {s: [] for s in subjects}
    job = functools.partial(_calibration_job, study, tuple(sensors), options, args.static)
    if args.scheduler:  # one task per recording on Dask workers, which read the files; results in job order
        from analysis.study.parallel import map_over_workers

        if not args.quiet:
            _say(f"calibrate: {len(jobs)} recording(s) on {args.scheduler} (Dask)")
        results = map_over_workers(job, jobs, scheduler=args.scheduler)
    else:
        results = []
        for number, key in enumerate(jobs, start=1):
            if not args.quiet:
                _say(f"calibrate {number}/{len(jobs)}: {key[0]} {key[1]} repetition {key[2]}")
            results.append(job(key))
    for (subject, _, _), (record, found, failures, reduced, note) in zip(jobs, results):
        inputs.append(record)
        verticals.update(found)
        vertical_failures.update(failures)
        if note:
            notes[subject].append(note)
        for (subj, sensor_id, test_, rep), moment in reduced.items():
            moments.setdefault((subj, sensor_id), {})[(test_, rep)] = moment

    entries = []
    rows = study.sensors.set_index("sensor_id")
    for subject in subjects:
        for sensor_id in sensors:
            sensor = rows.loc[sensor_id].to_dict()
            reps = moments.get((subject, sensor_id), {})
            labels = sorted(reps)
            common = dict(repetitions=labels, sensor=sensor, notes=notes[subject])
            reason = None
            if subject not in static:
                reason = f"no {args.static} (static) recording for subject {subject!r}"
            elif (subject, sensor_id) in vertical_failures:
                reason = vertical_failures[(subject, sensor_id)]
            elif not reps:
                reason = f"no usable repetition of {', '.join(args.motion)}"
            if reason is None:
                hint = None if args.sign_rule else study.right_axis_vector(sensor_id)
                try:  # the calibration from all the repetitions, and its bootstrap over them
                    spread = calibration_uncertainty(verticals[(subject, sensor_id)], [reps[k] for k in labels],
                                                     right_axis=hint, options=options, seed=0)
                except CalibrationError as error:
                    reason = _one_line(error)
            if reason is None:
                entries.append(calfile.calibration_entry(subject, sensor_id, spread.calibration, uncertainty=spread,
                                                         **common))
            else:
                entries.append(calfile.refused_entry(subject, sensor_id, reason, **common))
    segmentation = SegmentationSettings()
    run_options = {
        "calibration": asdict(options),
        "static_test": args.static,
        "static_repetition": {s: static[s] for s in subjects if s in static},
        "motion_tests": list(args.motion),
        "repetitions": args.repetitions,
        "subjects": args.subject,
        "sensors": args.sensor,
        "right_axis_hint": None if args.sign_rule else "sensors.csv right_axis",
        "segmentation": {"window_s": segmentation.window_s, "threshold": segmentation.threshold,
                         "closing_s": segmentation.closing_s, "combine": segmentation.combine,
                         "rules": "analysis.protocol.DEFAULT_SEGMENTATION_DRIVERS"},
    }
    return _write_calibrations(out, study, inputs, run_options, entries,
                               f"{len(subjects)} subject(s) x {len(sensors)} sensor(s)")


def _cmd_calibrate_auto(args: argparse.Namespace) -> int:
    """``calibrate --auto``: every recording searched as unlabelled (:mod:`analysis.study.auto`)."""
    from analysis import calfile
    from analysis.layout import load_study
    from analysis.method.auto import (
        MAX_UNCERTAINTY_DEG,
        STANCE_MAX_ANGLE_FROM_WALKING_DEG,
        AutoOptions,
    )
    from analysis.study.auto import calibrate_study_auto

    if args.motion or args.repetitions or args.static != "T0":
        raise InputError("calibrate --auto searches every recording as unlabelled: --static, --motion and "
                         "--repetitions do not apply")
    options = AutoOptions(calibration=_calibration_options(args),
        walking_direction=args.walking_direction, foot_travel=args.foot_travel, quiet_window_s=args.quiet_window_s)
    study = load_study(args.study, load_recordings=False)
    out = _calibration_out(args.out, study)
    sign = "rules" if args.sign_rule else "hint"
    result = calibrate_study_auto(study, options=options, sign=sign, subjects=args.subject, sensors=args.sensor,
                                  progress=not args.quiet, synchronous=not args.per_sensor, hinge=args.hinge)
    table = study.recordings
    by_file = {str(row.file): (row.test, int(row.repetition)) for row in table.itertuples(index=False)}
    chosen = table[table["subject_id"].isin(list(result.recordings))]
    inputs = _metadata_inputs(study)
    inputs += [calfile.file_record(study.root / row.file, study.root) for row in chosen.itertuples(index=False)]
    rows = study.sensors.set_index("sensor_id")
    entries = []
    for (subject, sensor_id), auto in result.calibrations.items():
        sensor = rows.loc[sensor_id].to_dict()
        units = auto.units
        used = auto.used if len(units) else units
        vertical = units[(units["role"] == "vertical") & (units["accepted"] == True)] if len(units) else units  # noqa: E712
        notes = [f"unit used: {u.kind} {u.recording} [{u.start_s:.2f}, {u.stop_s:.2f}) s" for u in used.itertuples()]
        notes += [f"quiet stance used: {u.recording} [{u.start_s:.2f}, {u.stop_s:.2f}) s"
                  for u in vertical.itertuples()]
        n_rejected = int(((units["role"] == "motion") & (units["accepted"] != True)).sum()) if len(units) else 0  # noqa: E712
        notes += [f"{n_rejected} candidate unit(s) not used (failed the requirements; see the units table)",
                  f"sign: {auto.sign_note}" if auto.sign_note else "sign: -", *auto.notes]
        repetitions = sorted({by_file[r] for r in used["recording"]}) if len(used) else []
        if auto.calibrated and auto.walking is not None:  # rules 6 and 7: the direction of travel
            entries.append(calfile.direction_entry(subject, sensor_id, auto.walking, repetitions=repetitions,
                                                   sensor=sensor, notes=notes))
        elif auto.calibrated:
            entries.append(calfile.calibration_entry(subject, sensor_id, auto.calibration, repetitions=repetitions,
                                                     sensor=sensor, uncertainty=auto.uncertainty, notes=notes))
        else:
            entries.append(calfile.refused_entry(subject, sensor_id, _one_line(auto.reason), repetitions=repetitions,
                                                 sensor=sensor, notes=notes))
    run_options = {
        "mode": "auto",
        "calibration": asdict(options.calibration),
        "static_test": "auto: quiet stance found in the recordings",
        "motion_tests": sorted(set(chosen["test"])),
        "repetitions": None,
        "subjects": args.subject,
        "sensors": args.sensor,
        "right_axis_hint": None if args.sign_rule else "sensors.csv right_axis",
        "auto": {"requirements": list(options.requirements), "max_uncertainty_deg": MAX_UNCERTAINTY_DEG,
                 "stance_max_angle_from_walking_deg": STANCE_MAX_ANGLE_FROM_WALKING_DEG,
                 "transitions": options.transitions, "n_resamples": options.n_resamples,
                 "synchronous": not args.per_sensor, "hinge": args.hinge,
                 "walking_direction": options.walking_direction, "foot_travel": options.foot_travel,
                 "quiet_window_s": options.quiet_window_s,
                 "confidence": options.confidence, "seed": options.seed,
                 "rules": "analysis.method.auto (module docstring)"},
    }
    return _write_calibrations(out, study, inputs, run_options, entries,
                               f"{len(result.recordings)} subject(s), every recording searched as unlabelled")


# --------------------------------------------------------------------------------------
# apply
# --------------------------------------------------------------------------------------


def _body_sensors_table(sensors, kept: Sequence[str]):
    """``sensors.csv`` of the calibrated study: body axes, SI units, per-axis ranges widened by sqrt(3)."""
    table = sensors.set_index("sensor_id").loc[list(kept)].reset_index()
    table["sensor_right_axis"] = table["right_axis"]
    table["right_axis"] = "+y"  # body y points right
    table["device_acc_unit"], table["device_gyr_unit"] = table["acc_unit"], table["gyr_unit"]
    table["acc_unit"], table["gyr_unit"] = "m/s^2", "rad/s"
    table["device_acc_range_g"] = table["acc_range_g"]
    table["device_gyr_range_dps"] = table["gyr_range_dps"]
    table["acc_range_g"] = table["acc_range_g"] * _BODY_RANGE_FACTOR
    table["gyr_range_dps"] = table["gyr_range_dps"] * _BODY_RANGE_FACTOR
    table["frame"] = "body (x forward, y right, z down)"
    return table


def _cmd_apply(args: argparse.Namespace) -> int:
    import json

    from analysis import calfile
    from analysis.atomic import staged_folder
    from analysis.layout import (
        CHANNELS,
        RECORDINGS_FILE,
        SENSORS_FILE,
        SUBJECTS_FILE,
        TIME_COLUMN,
        load_study,
        write_metadata_table,
        write_recording,
    )

    cal = calfile.read_calibration_file(args.calibration)
    study = load_study(args.study, load_recordings=False)
    out = Path(args.out)
    target = _checked_output(out, [study.root, Path(args.calibration)], force=args.force)
    recorded = {item["path"]: item["sha256"] for item in cal.document["inputs"]}
    current = calfile.file_record(study.root / SENSORS_FILE, study.root)["sha256"]
    if recorded.get(SENSORS_FILE) not in (None, current):
        _say(f"apply: note: {study.root / SENSORS_FILE} differs from the one the calibrations were made from")
    subjects = [s for s in study.subjects["subject_id"] if any(item["subject_id"] == s for item in cal.calibrations)]
    if not subjects:
        raise InputError(f"{args.calibration} has no calibration for any subject of {study.root}")
    kept, dropped = [], {}
    for sensor_id in study.sensor_ids:
        missing = [s for s in subjects if cal.matrix(s, sensor_id) is None]
        if missing:
            dropped[sensor_id] = f"not calibrated for subject(s) {missing}"
        else:
            kept.append(sensor_id)
    for sensor_id, why in dropped.items():
        _say(f"apply: sensor {sensor_id!r} left out: {why}")
    skipped = sorted(set(study.subjects["subject_id"]) - set(subjects))
    if skipped:
        _say(f"apply: subject(s) {skipped} left out: not in {args.calibration}")
    if not kept:
        raise InputError(f"no sensor is calibrated for every subject {subjects} in {args.calibration}")
    recordings = study.recordings[study.recordings["subject_id"].isin(subjects)]
    axes = ("x", "y", "z")
    with staged_folder(target) as staging:
        write_metadata_table(staging / SUBJECTS_FILE, study.subjects[study.subjects["subject_id"].isin(subjects)])
        write_metadata_table(staging / SENSORS_FILE, _body_sensors_table(study.sensors, kept))
        write_metadata_table(staging / RECORDINGS_FILE, recordings)
        for number, row in enumerate(recordings.itertuples(index=False), start=1):
            if not args.quiet:
                _say(f"apply {number}/{len(recordings)}: {row.subject_id} {row.test} repetition {row.repetition}")
            recording = study.load_recording(row.subject_id, row.test, int(row.repetition))
            columns = {TIME_COLUMN: recording.time_s}
            for sensor_id in kept:
                matrix = cal.matrix(row.subject_id, sensor_id)
                body = {"acc": recording.acc[sensor_id] @ matrix.T, "gyr": recording.gyr[sensor_id] @ matrix.T}
                for channel in CHANNELS:  # d_body = R d_sensor (eq. 6)
                    quantity, axis = channel.split("_")
                    columns[f"{sensor_id}.{channel}"] = body[quantity][:, axes.index(axis)]
            write_recording(staging / row.file, columns)
        provenance = {"calibration_file": calfile.file_record(args.calibration, Path(args.calibration).parent),
                      "study": study.root.resolve().as_posix(), "subjects": subjects, "sensors": kept,
                      "left_out": dropped, "convention": "d_body = R d_sensor; R rows x0, y0, z0 (body <- sensor)"}
        (staging / _APPLIED_FILE).write_text(json.dumps(provenance, indent=1) + "\n", encoding="utf-8")
        try:
            load_study(staging, load_recordings=False)
        except StudyError as error:
            raise StudyError(f"the calibrated study does not load: {error}") from None
    _say(f"wrote {out}: {len(recordings)} recording(s), {len(kept)} sensor(s) in the body frame")
    return EXIT_OK


# --------------------------------------------------------------------------------------
# report
# --------------------------------------------------------------------------------------


def _text(value, digits: int = 2) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def _cmd_report(args: argparse.Namespace) -> int:
    from analysis.calfile import read_calibration_file

    cal = read_calibration_file(args.calibration)
    doc = cal.document
    options = doc["options"]
    software = doc["software"]
    print(f"calibration file {cal.path}")
    print(f"study {doc['study']['name']} ({doc['study']['path']}), created {doc['created']} by "
          f"{software['name']} {software['version']} (commit {software['git_commit'] or 'unknown'})")
    print(f"static test {options['static_test']}, motion test(s) {', '.join(options['motion_tests'])}")
    header = ("subject", "sensor", "status", "heading_deg", "total_deg", "accuracy_deg", "sign_rule", "reason")
    rows = [(item["subject_id"], item["sensor_id"], item["status"], _text(item["uncertainty_deg"]["heading"]),
             _text(item["uncertainty_deg"]["total"]), _text(item["uncertainty_deg"].get("accuracy_total")),
             _text(item["sign_rule"]), _text(item["reason"]))
            for item in cal.calibrations]
    widths = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(header)]
    for line in (header, tuple("-" * w for w in widths), *rows):
        print("  ".join(cell.ljust(width) for cell, width in zip(line[:-1], widths[:-1])) + "  " + line[-1])
    calibrated = sum(item["status"] == "calibrated" for item in cal.calibrations)
    print(f"{calibrated} calibrated, {len(rows) - calibrated} refused")
    reasons = {item["uncertainty_deg"].get("reason") for item in cal.calibrations
               if item["status"] == "calibrated" and item["uncertainty_deg"]["heading"] is None}
    for reason in sorted(r for r in reasons if r):
        print(f"uncertainty: {reason}")
    return EXIT_OK


# --------------------------------------------------------------------------------------
# simulate, import
# --------------------------------------------------------------------------------------


def _cmd_simulate(args: argparse.Namespace) -> int:
    from analysis.simulate.cohort import TEST_BUILDERS, SimulationOptions, generate_study

    if args.subjects < 1 or args.repetitions < 1:
        raise InputError("--subjects and --repetitions must be at least 1")
    tests = tuple(args.tests) if args.tests else tuple(TEST_BUILDERS)
    unknown = [t for t in tests if t not in TEST_BUILDERS]
    if unknown:
        raise InputError(f"--tests {unknown} unknown (known: {', '.join(TEST_BUILDERS)})")
    out = Path(args.out_dir)
    _checked_output(out, [], force=args.force)
    kwargs = {} if args.seed is None else {"seed": args.seed}
    options = SimulationOptions(n_subjects=args.subjects, repetitions=args.repetitions, tests=tests, **kwargs)
    generate_study(out, options, progress=not args.quiet)
    _say(f"wrote {out}: {args.subjects} subject(s), tests T0 {' '.join(tests)}, {args.repetitions} repetition(s)")
    return EXIT_OK


def _cmd_import(args: argparse.Namespace) -> int:
    from analysis import real

    source = Path(args.src)
    if not source.exists():
        raise InputError(f"{source} does not exist")
    if args.format == "opensense":
        recordings = real.read_opensense(source)
    elif args.format == "gaitmap":
        recordings = real.read_gaitmap(source, rotated=args.rotated)
    elif args.format == "csv":
        if args.map is None:
            raise InputError("import csv: --map MAP.json is required (the column map, analysis.real.generic_csv)")
        files = sorted(source.glob("*.csv")) if source.is_dir() else [source]
        if not files:
            raise InputError(f"no *.csv file in {source}")
        recordings = [real.read_csv_recording(path, args.map) for path in files]
    else:
        files = real.mobgap_files(source) if source.is_dir() else [source]
        if not files:
            raise InputError(f"no *.csv file in {source}")
        recordings = [real.read_mobgap(path) for path in files]
    real.to_study(recordings, args.out, overwrite=args.force, allow_inside_repository=args.allow_inside_repository)
    _say(f"wrote {args.out} from {args.format} {source}")
    return EXIT_OK


# --------------------------------------------------------------------------------------
# the parser
# --------------------------------------------------------------------------------------


def build_parser(prog: str = "imu-calib") -> argparse.ArgumentParser:
    """The argument parser with every subcommand (``--help`` on each).

    Parameters
    ----------
    prog : str
        The program name shown in usage lines.

    Returns
    -------
    argparse.ArgumentParser
        Each subcommand sets ``handler``.
    """
    from analysis.method.bouts import QUIET_WINDOW_S
    from analysis.method.calibration import PLANE_SOURCES, REPETITION_WEIGHTINGS, REQUIREMENT_SETS
    from analysis.study.auto import HINGE_MODES  # the one list of modes (the package is imported anyway)

    parser = argparse.ArgumentParser(
        prog=prog, description="Anatomical calibration of body-worn IMUs (Kong et al., Sensors 2016).",
        epilog="Exit status: 0 done (refusals are results), 1 bad input or problems found, 2 bad arguments.")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def command(name: str, help_text: str) -> argparse.ArgumentParser:
        sub = commands.add_parser(name, help=help_text, description=help_text)
        sub.add_argument("--quiet", action="store_true", help="no progress messages on stderr")
        return sub

    check = command("check", "Validate a study folder and list every problem (exit 1 if any).")
    check.add_argument("study", type=Path, help="the study folder (data/README.md layout)")
    check.set_defaults(handler=_cmd_check)

    cal = command("calibrate", "Calibrate every sensor of every subject from labelled tests; write a calibration "
                  "file (refused sensors are listed with the reason).")
    cal.add_argument("study", type=Path, help="the study folder")
    cal.add_argument("--out", type=Path, help="the calibration file to write (.json)")
    cal.add_argument("--static", default="T0", help="the quiet-stance test (default T0)")
    cal.add_argument("--motion", nargs="+", metavar="TEST", help="motion test(s) whose repetitions are pooled")
    cal.add_argument("--subject", nargs="+", metavar="ID", help="only these subjects (default all)")
    cal.add_argument("--sensor", nargs="+", metavar="ID", help="only these sensors (default all)")
    cal.add_argument("--repetitions", nargs="+", type=int, metavar="N",
                     help="only these repetitions of each motion test (default all)")
    cal.add_argument("--static-estimator", default="median", choices=("median", "mean", "geometric_median"),
                     help="vertical from quiet stance (default the paper's coordinate-wise median)")
    cal.add_argument("--plane-source", default="acc", choices=PLANE_SOURCES,
                     help="plane normal from the accelerations and their negatives (acc: the paper), the centred "
                          "accelerations (acc_centred), the gyroscope's rotation axis (gyr) or both weighted by "
                          "their quality (combined); analysis.method.calibration.CalibrationOptions")
    cal.add_argument("--repetition-weighting", default="equal", choices=REPETITION_WEIGHTINGS,
                     help="every repetition alike (equal: the paper) or repetitions leaving the plane "
                          "down-weighted (robust)")
    cal.add_argument("--sign-rule", choices=("forward_lean", "forward_swing"),
                     help="fix the sign of the right axis by this rule instead of the sensors.csv right_axis hint")
    cal.add_argument("--require-requirements", action="store_true",
                     help="refuse calibrations failing the three requirements (default: flag them)")
    cal.add_argument("--requirements", default="paper", choices=list(REQUIREMENT_SETS),
                     help="the requirements' thresholds (sagittal share, pitch share, range of motion in deg): "
                          "the paper's or those that kept the error under 2 deg on the simulated cohort; "
                          + "; ".join(f"{name}: {sagittal:g}, {pitch:g}, {range_deg:g}"
                                      for name, (sagittal, pitch, range_deg) in REQUIREMENT_SETS.items()))
    cal.add_argument("--auto", action="store_true",
                     help="treat every recording as unlabelled: find quiet stance, strides and sit-to-stand "
                          "transitions, keep the units meeting the paper's requirements (analysis.method.auto)")
    cal.add_argument("--hinge", choices=HINGE_MODES, default="thigh",
                     help="with --auto: which thigh and shank sensors take the knee's hinge axis identified from "
                          "both gyroscopes (analysis.study.auto module notes; default thigh)")
    cal.add_argument("--walking-direction", action="store_true",
                     help="with --auto: a trunk sensor whose strides all fail the requirements takes its forward "
                          "axis from the stride harmonics (rule 6 of analysis.method.auto, flagged 'walking "
                          "direction'; off by default: not within its bound on every simulated trunk sensor)")
    cal.add_argument("--foot-travel", action="store_true",
                     help="with --auto: a foot's forward axis from its travel per stride (strapdown, zero-velocity "
                          "updates; rule 7, flagged 'foot travel'): the walking direction instead of the foot's "
                          "motion plane")
    cal.add_argument("--quiet-window-s", type=float, default=QUIET_WINDOW_S, metavar="S",
                     help=f"with --auto: shortest quiet-stance window, s (default {QUIET_WINDOW_S:g}; shorter for "
                          "recordings whose only standing is brief)")
    cal.add_argument("--per-sensor", action="store_true",
                     help="with --auto: treat every sensor alone, instead of sharing what the synchronous sensors "
                          "of a set show (strides cut on a shank, kept where the pelvis walks straight; a quiet "
                          "stance lent to a sensor never still alone: analysis.study.synchronous)")
    cal.add_argument("--scheduler", metavar="ADDRESS|local",
                     help="labelled tests: read and reduce the recordings on Dask workers, 'local' for a local "
                          "cluster of one worker process per core, else a scheduler's address (tcp://host:8786; "
                          "its workers must see the study at the same path); the same calibrations as without")
    cal.set_defaults(handler=_cmd_calibrate)

    app = command("apply", "Write the study rotated into the body frame (d_body = R d_sensor) in the same layout.")
    app.add_argument("study", type=Path, help="the study folder the calibrations are for")
    app.add_argument("calibration", type=Path, help="the calibration file (from calibrate)")
    app.add_argument("--out", type=Path, required=True, help="the calibrated study folder to write")
    app.add_argument("--force", action="store_true", help="replace an existing output study folder")
    app.set_defaults(handler=_cmd_apply)

    rep = command("report", "Print a calibration file as a table.")
    rep.add_argument("calibration", type=Path, help="the calibration file")
    rep.set_defaults(handler=_cmd_report)

    sim = command("simulate", "Write a simulated study with ground truth (analysis.simulate).")
    sim.add_argument("out_dir", type=Path, help="the study folder to write")
    sim.add_argument("--subjects", type=int, default=5, help="number of subjects (default 5)")
    sim.add_argument("--repetitions", type=int, default=5, help="repetitions of each motion test (default 5)")
    sim.add_argument("--tests", nargs="+", metavar="TEST", help="motion tests (default T1-T6)")
    sim.add_argument("--seed", type=int, help="random seed (default the package's)")
    sim.add_argument("--force", action="store_true", help="replace an existing study folder")
    sim.set_defaults(handler=_cmd_simulate)

    imp = command("import", "Read third-party exports into a study folder (analysis.real).")
    imp.add_argument("format", choices=("opensense", "gaitmap", "mobilised", "csv"), help="the export format")
    imp.add_argument("src", type=Path, help="the export folder (mobilised, csv: a folder of CSV files or one file)")
    imp.add_argument("--map", type=Path, help="csv: the column map (JSON; see analysis.real.generic_csv)")
    imp.add_argument("--out", type=Path, required=True, help="the study folder to write")
    imp.add_argument("--rotated", action="store_true", help="gaitmap: the rotated (foot-frame) file")
    imp.add_argument("--force", action="store_true", help="replace an existing study folder")
    imp.add_argument("--allow-inside-repository", action="store_true",
                     help="allow writing inside this repository (refused by default)")
    imp.set_defaults(handler=_cmd_import)
    return parser


def main(argv: Sequence[str] | None = None, *, prog: str = "imu-calib") -> int:
    """Run the command line.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments (default ``sys.argv[1:]``).
    prog : str
        The program name shown in usage lines.

    Returns
    -------
    int
        The exit status (see the module docstring).
    """
    parser = build_parser(prog)
    args = parser.parse_args(argv)
    if args.command == "calibrate":
        needed = (("--out", args.out),) if args.auto else (("--motion", args.motion), ("--out", args.out))
        missing = [flag for flag, value in needed if not value]
        if missing:
            parser.error(f"calibrate: {' and '.join(missing)} required (e.g. --out cal.json --motion T5 T6)")
        if args.auto and args.scheduler:
            parser.error("calibrate: --scheduler applies to labelled tests (the reduction), not to --auto")
    try:
        return args.handler(args)
    except BrokenPipeError:  # the reader of our output went away (e.g. `imu-calib report cal.json | head`)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no second error at exit
        return 0
    except AnalysisError as error:
        print(f"{prog} {args.command}: error: {_one_line(error)}", file=sys.stderr)
        return EXIT_PROBLEM
    except OSError as error:
        print(f"{prog} {args.command}: error: {_one_line(error)}", file=sys.stderr)
        return EXIT_PROBLEM
    except KeyboardInterrupt:
        print(f"{prog} {args.command}: stopped; every output is whole or was not written", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as error:  # a bug of the package, not of the input: said so, in one line
        if os.environ.get("IMU_CALIB_TRACEBACK"):
            raise
        print(f"{prog} {args.command}: internal error (a bug of this package, please report it with the "
              f"command): {type(error).__name__}: {_one_line(error)}; IMU_CALIB_TRACEBACK=1 shows the traceback",
              file=sys.stderr)
        return EXIT_INTERNAL
