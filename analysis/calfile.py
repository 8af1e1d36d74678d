"""The calibration file: every sensor's ``0_i R`` of a study, as JSON, with its provenance.

Written by ``imu-calib calibrate`` (:mod:`analysis.cli`) and read by ``imu-calib apply`` and
``imu-calib report``.  The format is documented by the JSON Schema
``schemas/calibration.schema.json`` (draft 2020-12); :func:`read_calibration_file` checks
the same rules without needing a schema validator at run time::

    {
      "format": "imu-calibration", "format_version": 1,
      "software": {"name": "analysis", "version": "0.1.0", "git_commit": "<sha>" | null},
      "created": "2024-01-01T00:00:00Z",
      "study": {"name": ..., "path": ...},
      "inputs": [{"path": "sensors.csv", "sha256": ..., "bytes": ...}, ...],
      "options": {"calibration": {...CalibrationOptions...}, "static_test": "T0",
                  "motion_tests": ["T5"], "repetitions": null | [...], ...},
      "calibrations": [
        {"subject_id": "S1", "sensor_id": "shank_l", "segment": ..., "side": ...,
         "status": "calibrated" | "refused", "reason": null | "...",
         "matrix": [[x0], [y0], [z0]] | null,        # rows: body axes in the sensor frame
         "uncertainty_deg": {"heading": null, "total": null, "reason": "...",
                             "model": null, "accuracy_heading": null, "accuracy_total": null},
         "sign_rule": ..., "sign_resolved": ..., "tests_used": [...],
         "repetitions_used": [{"test": "T5", "repetition": 1}, ...],
         "quality": {...}, "requirements": {...}, "notes": [...]}
      ]
    }

``matrix`` maps sensor-frame vectors to the body frame (x forward, y right, z down):
``d_body = matrix @ d_sensor`` (eq. 6 of the paper).  Given the same inputs and options the
file is byte-identical except ``created``.  Non-finite numbers are written as ``null``
(JSON has no NaN).
"""

from __future__ import annotations

import hashlib
import json
import math
import subprocess
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from analysis.atomic import atomic_write
from analysis.errors import InputError

__all__ = [
    "FORMAT",
    "FORMAT_VERSION",
    "QUALITY_FIELDS",
    "REQUIREMENT_FIELDS",
    "ROTATION_TOLERANCE",
    "UNCERTAINTY_NOT_COMPUTED",
    "CalibrationFile",
    "calibration_entry",
    "file_record",
    "read_calibration_file",
    "refused_entry",
    "software_record",
    "write_calibration_file",
]

#: Value of the top-level ``format`` field.
FORMAT = "imu-calibration"
#: Value of the top-level ``format_version`` field (incremented on incompatible changes).
FORMAT_VERSION = 1
#: A calibrated ``matrix`` must satisfy ``|R R^T - I| <= ROTATION_TOLERANCE`` and ``det R > 0``.
ROTATION_TOLERANCE = 1e-6
#: Keys of :meth:`analysis.method.calibration.Calibration.quality` kept under ``quality``.
QUALITY_FIELDS: tuple[str, ...] = (
    "eigenvalue_1",
    "eigenvalue_2",
    "eigenvalue_3",
    "planarity_ratio",
    "sagittal_fraction",
    "normal_vertical_angle_deg",
    "range_of_motion_deg",
    "range_of_motion_source",
    "pitch_fraction",
    "n_samples",
    "n_repetitions",
    "plane_source",
    "sign_confidence",
    "gyr_axis_ratio",
    "plane_agreement_deg",
)
#: Keys of :meth:`~analysis.method.calibration.Calibration.quality` kept under ``requirements``.
REQUIREMENT_FIELDS: tuple[str, ...] = ("meets_sagittal", "meets_pitch", "meets_range_of_motion", "meets_requirements")
#: Why ``uncertainty_deg`` is empty when the caller gives no uncertainty.
UNCERTAINTY_NOT_COMPUTED = "not computed: no uncertainty was given for this calibration"

_TOP_KEYS = ("format", "format_version", "software", "created", "study", "inputs", "options", "calibrations")
_STATUSES = ("calibrated", "refused")
_ENTRY_KEYS = ("subject_id", "sensor_id", "status", "reason", "matrix", "uncertainty_deg", "sign_rule",
               "sign_resolved", "tests_used", "repetitions_used", "quality", "requirements", "notes")


# --------------------------------------------------------------------------------------
# Building the records
# --------------------------------------------------------------------------------------


def _json_value(value):
    """``value`` as plain JSON types: numpy scalars/arrays unwrapped, non-finite floats -> None."""
    if isinstance(value, np.ndarray):
        return [_json_value(v) for v in value.tolist()]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Mapping):
        return {str(k): _json_value(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_value(v) for v in value]
    return value


def file_record(path: str | Path, root: str | Path) -> dict:
    """``{"path", "sha256", "bytes"}`` of one input file, its path relative to ``root`` (POSIX).

    Parameters
    ----------
    path : str or Path
        The file (read in blocks, never modified).
    root : str or Path
        The folder the recorded path is relative to (the study folder).

    Returns
    -------
    dict
        The record for ``inputs``.
    """
    path = Path(path)
    digest = hashlib.sha256()
    with path.open("rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    try:
        relative = path.resolve().relative_to(Path(root).resolve()).as_posix()
    except ValueError:
        relative = path.resolve().as_posix()
    return {"path": relative, "sha256": digest.hexdigest(), "bytes": path.stat().st_size}


def software_record() -> dict:
    """``{"name", "version", "git_commit"}`` of this package; the commit is ``None`` outside a git checkout."""
    from analysis import __version__

    package_dir = Path(__file__).resolve().parent
    commit = None
    try:
        top = subprocess.run(["git", "rev-parse", "--show-toplevel"], cwd=package_dir, capture_output=True,
                             text=True, timeout=10, check=True).stdout.strip()
        if top and package_dir.parent == Path(top).resolve():
            commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=package_dir, capture_output=True,
                                    text=True, timeout=10, check=True).stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        commit = None
    return {"name": "analysis", "version": __version__, "git_commit": commit}


#: The optional accuracy figures of ``uncertainty_deg`` (:mod:`analysis.method.uncertainty`: the model
#: term and the precision and model term in quadrature), degrees or ``null``.
_ACCURACY_KEYS = ("model", "accuracy_heading", "accuracy_total")


def _uncertainty(uncertainty) -> dict:
    if uncertainty is None:
        return {"heading": None, "total": None, "reason": UNCERTAINTY_NOT_COMPUTED}
    if hasattr(uncertainty, "heading_deg"):  # an analysis.method.uncertainty.CalibrationUncertainty
        uncertainty = {"heading": uncertainty.heading_deg, "total": uncertainty.total_deg,
                       "reason": uncertainty.reason or None, "n_units": uncertainty.n_units,
                       "units_to_halve": uncertainty.units_to_halve, "model": uncertainty.model_deg,
                       "accuracy_heading": uncertainty.accuracy_heading_deg,
                       "accuracy_total": uncertainty.accuracy_total_deg}
    return {"heading": _json_value(uncertainty.get("heading")), "total": _json_value(uncertainty.get("total")),
            "reason": uncertainty.get("reason"), "n_units": uncertainty.get("n_units"),
            "units_to_halve": uncertainty.get("units_to_halve"),
            **{key: _json_value(uncertainty.get(key)) for key in _ACCURACY_KEYS}}


def _repetitions(repetitions: Sequence[tuple[str, int]]) -> list[dict]:
    return [{"test": str(test), "repetition": int(rep)} for test, rep in repetitions]


def _identity(subject_id: str, sensor_id: str, sensor: Mapping | None) -> dict:
    sensor = {} if sensor is None else sensor
    return {"subject_id": str(subject_id), "sensor_id": str(sensor_id),
            "segment": sensor.get("segment"), "side": sensor.get("side"), "right_axis": sensor.get("right_axis")}


def calibration_entry(subject_id: str, sensor_id: str, calibration, *, repetitions: Sequence[tuple[str, int]],
                      sensor: Mapping | None = None, uncertainty=None, notes: Sequence[str] = ()) -> dict:
    """The ``calibrations`` entry of a sensor that was calibrated.

    Parameters
    ----------
    subject_id, sensor_id : str
        Which sensor of which subject.
    calibration : analysis.method.calibration.Calibration
        Its calibration.
    repetitions : sequence of (str, int)
        ``(test, repetition)`` of every repetition whose moments went into it.
    sensor : mapping, optional
        The sensor's ``sensors.csv`` row (``segment``, ``side``, ``right_axis`` are copied).
    uncertainty : CalibrationUncertainty or mapping, optional
        The bootstrap of :func:`analysis.method.uncertainty.calibration_uncertainty`, or a mapping
        ``{"heading", "total"}`` of 95 % bounds in degrees (and ``reason``, ``n_units``,
        ``units_to_halve``); default: not computed.
    notes : sequence of str
        Remarks (e.g. repetitions that could not be reduced).

    Returns
    -------
    dict
        The entry, in plain JSON types.
    """
    quality = calibration.quality()
    return _calibrated(subject_id, sensor_id, sensor, calibration.matrix, _uncertainty(uncertainty),
                       quality["sign_rule"], quality["sign_resolved"], repetitions,
                       {key: _json_value(quality[key]) for key in QUALITY_FIELDS},
                       {key: _json_value(quality[key]) for key in REQUIREMENT_FIELDS}, notes)


def _calibrated(subject_id, sensor_id, sensor, matrix, uncertainty: dict, sign_rule, sign_resolved, repetitions,
                quality: dict, requirements: dict, notes) -> dict:
    """The entry of a calibrated sensor from its parts (one layout for every method)."""
    return {
        **_identity(subject_id, sensor_id, sensor),
        "status": "calibrated",
        "reason": None,
        "matrix": _json_value(np.asarray(matrix, dtype=float)),
        "uncertainty_deg": uncertainty,
        "sign_rule": str(sign_rule),
        "sign_resolved": bool(sign_resolved),
        "tests_used": sorted({str(test) for test, _ in repetitions}),
        "repetitions_used": _repetitions(repetitions),
        "quality": quality,
        "requirements": requirements,
        "notes": [str(n) for n in notes],
    }


def direction_entry(subject_id: str, sensor_id: str, direction, *, repetitions: Sequence[tuple[str, int]],
                    sensor: Mapping | None = None, notes: Sequence[str] = ()) -> dict:
    """The entry of a sensor calibrated from its direction of travel (rules 6 and 7 of :mod:`analysis.method.auto`).

    Its forward axis is not a plane normal: the plane figures and the paper's requirements do
    not apply (``null``); ``quality.plane_source`` names the method (``"walking direction"``,
    ``"foot travel"``) and ``uncertainty_deg`` is the strides' bootstrap bound.

    Parameters
    ----------
    subject_id, sensor_id : str
        Which sensor of which subject.
    direction : analysis.method.travel.TravelDirection
        The result.
    repetitions : sequence of (str, int)
        ``(test, repetition)`` of the recordings whose strides went into it.
    sensor : mapping, optional
        The sensor's ``sensors.csv`` row.
    notes : sequence of str
        Remarks.

    Returns
    -------
    dict
        The entry, in plain JSON types.
    """
    quality = dict.fromkeys(QUALITY_FIELDS)
    quality.update(n_samples=0, n_repetitions=int(direction.n_units), plane_source=str(direction.method))
    bound = direction.bound_deg
    uncertainty = {"heading": _json_value(bound), "total": _json_value(bound),
                   "reason": None if bound is not None else "one stride: no bootstrap",
                   "n_units": int(direction.n_units), "units_to_halve": 4 * int(direction.n_units)}
    return _calibrated(subject_id, sensor_id, sensor, direction.matrix, uncertainty, direction.sign_rule,
                       direction.sign_resolved, repetitions, quality, dict.fromkeys(REQUIREMENT_FIELDS), notes)


def refused_entry(subject_id: str, sensor_id: str, reason: str, *, repetitions: Sequence[tuple[str, int]] = (),
                  sensor: Mapping | None = None, notes: Sequence[str] = ()) -> dict:
    """The ``calibrations`` entry of a sensor that could not be calibrated (``reason`` says why).

    Parameters
    ----------
    subject_id, sensor_id : str
        Which sensor of which subject.
    reason : str
        Why (the :class:`~analysis.errors.CalibrationError` message); must not be empty.
    repetitions : sequence of (str, int)
        The repetitions that were available.
    sensor : mapping, optional
        The sensor's ``sensors.csv`` row.
    notes : sequence of str
        Remarks.

    Returns
    -------
    dict
        The entry, in plain JSON types.
    """
    if not str(reason).strip():
        raise InputError("refused_entry: reason must not be empty")
    return {
        **_identity(subject_id, sensor_id, sensor),
        "status": "refused",
        "reason": str(reason),
        "matrix": None,
        "uncertainty_deg": {"heading": None, "total": None, "reason": "no calibration"},
        "sign_rule": None,
        "sign_resolved": None,
        "tests_used": sorted({str(test) for test, _ in repetitions}),
        "repetitions_used": _repetitions(repetitions),
        "quality": None,
        "requirements": None,
        "notes": [str(n) for n in notes],
    }


# --------------------------------------------------------------------------------------
# Writing and reading
# --------------------------------------------------------------------------------------


def write_calibration_file(path: str | Path, *, study: Mapping, inputs: Sequence[Mapping], options: Mapping,
                           calibrations: Sequence[Mapping], created: datetime | None = None,
                           software: Mapping | None = None) -> Path:
    """Write a calibration file atomically, after validating it as :func:`read_calibration_file` does.

    Parameters
    ----------
    path : str or Path
        The ``.json`` file to write.
    study : mapping
        ``{"name", "path"}`` of the study the calibrations come from.
    inputs : sequence of mapping
        :func:`file_record` of every file read.
    options : mapping
        The calibration options and the tests, repetitions, subjects and sensors chosen.
    calibrations : sequence of mapping
        :func:`calibration_entry` / :func:`refused_entry` records, in the order to write.
    created : datetime, optional
        Creation time (default now); written as ISO 8601 UTC to the second.
    software : mapping, optional
        Default :func:`software_record`.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    InputError
        The document breaks a rule of the format (see :func:`read_calibration_file`).
    """
    created = datetime.now(UTC) if created is None else created.astimezone(UTC)
    document = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "software": dict(software_record() if software is None else software),
        "created": created.strftime("%Y-%m-%dT%H:%M:%SZ"),
        "study": _json_value(dict(study)),
        "inputs": _json_value(list(inputs)),
        "options": _json_value(dict(options)),
        "calibrations": _json_value(list(calibrations)),
    }
    _validate(document, str(path))
    text = json.dumps(document, indent=1, allow_nan=False) + "\n"
    return atomic_write(Path(path), lambda tmp: tmp.write_text(text, encoding="utf-8"))


@dataclass(frozen=True)
class CalibrationFile:
    """A validated calibration file.

    Attributes
    ----------
    path
        Where it was read from.
    document
        The whole JSON document (plain dicts and lists).
    """

    path: Path
    document: dict

    @property
    def calibrations(self) -> list[dict]:
        """The ``calibrations`` entries, in file order."""
        return self.document["calibrations"]

    def entry(self, subject_id: str, sensor_id: str) -> dict | None:
        """The entry of one sensor of one subject, or ``None`` if the file has none."""
        for item in self.calibrations:
            if item["subject_id"] == subject_id and item["sensor_id"] == sensor_id:
                return item
        return None

    def matrix(self, subject_id: str, sensor_id: str) -> np.ndarray | None:
        """``0_i R`` (3, 3) of a calibrated sensor; ``None`` if refused or absent."""
        item = self.entry(subject_id, sensor_id)
        if item is None or item["status"] != "calibrated":
            return None
        return np.array(item["matrix"], dtype=float)


def read_calibration_file(path: str | Path) -> CalibrationFile:
    """Read and validate a calibration file.

    Parameters
    ----------
    path : str or Path
        The JSON file (read-only).

    Returns
    -------
    CalibrationFile

    Raises
    ------
    InputError
        Naming the file and the JSON location of the first problem: not readable or not
        JSON; another ``format``/``format_version``; a missing or mistyped field; a
        ``status`` other than ``calibrated``/``refused``; a duplicate (subject, sensor); a
        calibrated entry whose ``matrix`` is not a finite 3x3 proper rotation (within
        :data:`ROTATION_TOLERANCE`); a refused entry without a ``reason`` or with a matrix;
        a negative uncertainty.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"{path}: cannot read the calibration file ({exc.strerror or exc})") from None
    try:
        document = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: not JSON ({exc.msg} at line {exc.lineno}, column {exc.colno})") from None
    _validate(document, str(path))
    return CalibrationFile(path=path, document=document)


def _fail(where: str, location: str, problem: str):
    raise InputError(f"{where}: {location}: {problem}")


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _check_type(value, kinds: tuple, where: str, location: str, nullable: bool = False) -> None:
    if value is None and nullable:
        return
    ok = any(_is_number(value) if kind is float else
             (isinstance(value, int) and not isinstance(value, bool)) if kind is int else
             isinstance(value, kind) for kind in kinds)
    if not ok:
        names = "/".join("number" if k is float else "integer" if k is int else k.__name__ for k in kinds)
        _fail(where, location, f"must be {names}{' or null' if nullable else ''}, got {value!r}")


def _require(mapping: dict, keys: Sequence[str], where: str, location: str) -> None:
    if not isinstance(mapping, dict):
        _fail(where, location, f"must be an object, got {type(mapping).__name__}")
    missing = [k for k in keys if k not in mapping]
    if missing:
        _fail(where, location, f"missing field(s) {missing}")


def _validate(document, where: str) -> None:
    """Every rule of the format (the schema's, plus what JSON Schema cannot say: rotations, uniqueness)."""
    _require(document, _TOP_KEYS, where, "top level")
    if document["format"] != FORMAT:
        _fail(where, "format", f"must be {FORMAT!r}, got {document['format']!r}")
    if document["format_version"] != FORMAT_VERSION:
        _fail(where, "format_version", f"must be {FORMAT_VERSION}, got {document['format_version']!r}")
    software = document["software"]
    _require(software, ("name", "version", "git_commit"), where, "software")
    _check_type(software["name"], (str,), where, "software.name")
    _check_type(software["version"], (str,), where, "software.version")
    _check_type(software["git_commit"], (str,), where, "software.git_commit", nullable=True)
    created = document["created"]
    _check_type(created, (str,), where, "created")
    try:
        parsed = datetime.fromisoformat(created.replace("Z", "+00:00"))
    except ValueError:
        _fail(where, "created", f"not an ISO 8601 time: {created!r}")
    if parsed.utcoffset() is None or parsed.utcoffset().total_seconds() != 0:
        _fail(where, "created", f"must be in UTC (ending in 'Z'), got {created!r}")
    _require(document["study"], ("name", "path"), where, "study")
    for key in ("name", "path"):
        _check_type(document["study"][key], (str,), where, f"study.{key}")
    _check_type(document["inputs"], (list,), where, "inputs")
    for i, item in enumerate(document["inputs"]):
        location = f"inputs[{i}]"
        _require(item, ("path", "sha256", "bytes"), where, location)
        _check_type(item["path"], (str,), where, f"{location}.path")
        sha = item["sha256"]
        if not (isinstance(sha, str) and len(sha) == 64 and all(c in "0123456789abcdef" for c in sha)):
            _fail(where, f"{location}.sha256", f"must be 64 lower-case hex digits, got {sha!r}")
    _require(document["options"], ("calibration", "static_test", "motion_tests"), where, "options")
    calibrations = document["calibrations"]
    _check_type(calibrations, (list,), where, "calibrations")
    seen: set[tuple[str, str]] = set()
    for i, item in enumerate(calibrations):
        _validate_entry(item, where, f"calibrations[{i}]")
        key = (item["subject_id"], item["sensor_id"])
        if key in seen:
            _fail(where, f"calibrations[{i}]", f"duplicate subject_id {key[0]!r}, sensor_id {key[1]!r}")
        seen.add(key)


def _validate_entry(item, where: str, location: str) -> None:
    _require(item, _ENTRY_KEYS, where, location)
    for key in ("subject_id", "sensor_id"):
        if not (isinstance(item[key], str) and item[key]):
            _fail(where, f"{location}.{key}", f"must be a non-empty string, got {item[key]!r}")
    location = f"{location} ({item['subject_id']}, {item['sensor_id']})"
    if item["status"] not in _STATUSES:
        _fail(where, f"{location}.status", f"must be one of {list(_STATUSES)}, got {item['status']!r}")
    _check_type(item["reason"], (str,), where, f"{location}.reason", nullable=True)
    uncertainty = item["uncertainty_deg"]
    _require(uncertainty, ("heading", "total"), where, f"{location}.uncertainty_deg")
    for key in ("heading", "total", *(k for k in _ACCURACY_KEYS if k in uncertainty)):
        value = uncertainty[key]
        _check_type(value, (float,), where, f"{location}.uncertainty_deg.{key}", nullable=True)
        if value is not None and not value >= 0:
            _fail(where, f"{location}.uncertainty_deg.{key}", f"must be >= 0 degrees, got {value!r}")
    _check_type(item["tests_used"], (list,), where, f"{location}.tests_used")
    _check_type(item["repetitions_used"], (list,), where, f"{location}.repetitions_used")
    for j, rep in enumerate(item["repetitions_used"]):
        _require(rep, ("test", "repetition"), where, f"{location}.repetitions_used[{j}]")
        _check_type(rep["repetition"], (int,), where, f"{location}.repetitions_used[{j}].repetition")
    _check_type(item["notes"], (list,), where, f"{location}.notes")
    if item["status"] == "refused":
        if not (isinstance(item["reason"], str) and item["reason"].strip()):
            _fail(where, f"{location}.reason", "a refused calibration must say why")
        if item["matrix"] is not None:
            _fail(where, f"{location}.matrix", "a refused calibration has no matrix (must be null)")
        return
    matrix = item["matrix"]
    if not (isinstance(matrix, list) and len(matrix) == 3
            and all(isinstance(row, list) and len(row) == 3 and all(_is_number(v) for v in row) for row in matrix)):
        _fail(where, f"{location}.matrix", f"must be a 3x3 array of numbers, got {matrix!r}")
    array = np.array(matrix, dtype=float)
    if not np.all(np.isfinite(array)):
        _fail(where, f"{location}.matrix", "has non-finite values")
    error = float(np.max(np.abs(array @ array.T - np.eye(3))))
    if error > ROTATION_TOLERANCE or np.linalg.det(array) <= 0:
        _fail(where, f"{location}.matrix", f"is not a proper rotation (|R R^T - I| = {error:.2e}, "
              f"det = {np.linalg.det(array):.6f})")
    _check_type(item["sign_rule"], (str,), where, f"{location}.sign_rule")
    _check_type(item["sign_resolved"], (bool,), where, f"{location}.sign_resolved")
    _require(item["quality"], QUALITY_FIELDS, where, f"{location}.quality")
    _require(item["requirements"], REQUIREMENT_FIELDS, where, f"{location}.requirements")
