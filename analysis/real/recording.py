"""What every real-data reader returns, and :func:`to_study` to write it in the study layout.

A reader (:mod:`analysis.real.opensense`, :mod:`analysis.real.gaitmap`,
:mod:`analysis.real.mobilised`) returns a :class:`RealRecording` in the project's
conventions (time s, accelerometer m/s^2 specific force, gyroscope rad/s, sensor frame as
recorded) with a ``sensors`` table in the ``sensors.csv`` layout plus provenance columns;
:func:`to_study` writes one or more of them as a study folder that
:func:`analysis.layout.load_study` loads.  A file that does not have the expected format
raises :class:`ReaderError` naming the file and the problem.

The real recordings live beside the repository in ``../shared/datasets``
(:data:`analysis.paths.SHARED_DATASETS`; provenance and licences in its ``README.md``).
They are read from there and never copied into the repository: :func:`to_study` refuses
to write inside it unless asked.

The helpers :func:`frozen`, :func:`sensor_table`, :func:`read_csv_table` and
:func:`numeric_block` are shared by the readers.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.atomic import staged_folder
from analysis.errors import ReaderError, StudyError
from analysis.frames import SENSOR_AXES
from analysis.layout import (
    RECORDINGS_FILE,
    SENSOR_COLUMNS,
    SENSORS_FILE,
    SUBJECTS_FILE,
    TIME_COLUMN,
    load_study,
    output_study_folder,
    write_metadata_table,
    write_recording,
)
from analysis.paths import ROOT

__all__ = [
    "PROVENANCE_FILE",
    "ReaderError",
    "RealRecording",
    "SensorInfo",
    "frozen",
    "numeric_block",
    "read_csv_table",
    "sensor_table",
    "to_study",
]

#: Provenance written by :func:`to_study` beside the three tables (not read by the loader).
PROVENANCE_FILE: str = "provenance.json"

_SAFE_NAME = re.compile(r"[^A-Za-z0-9_-]+")
_FILE_FORMATS = ("parquet", "csv")


# --------------------------------------------------------------------------------------
# Sensor metadata and the recording
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SensorInfo:
    """What is known about one sensor of a data set (one row of ``sensors.csv``).

    Attributes
    ----------
    segment, side
        The project's segment (``head``, ``chest``, ``waist``, ``thigh``, ``shank``,
        ``foot``) and side (``left``, ``right``, ``none``).
    placement
        The segment as the data set names it (e.g. ``"right femur"``).
    right_axis
        Sensor axis roughly to the subject's right (``+y``, ``-z`` ...).
    right_axis_source
        How ``right_axis`` was chosen (documentation, data, or a placeholder).
    """

    segment: str
    side: str
    placement: str
    right_axis: str
    right_axis_source: str


@dataclass(frozen=True, eq=False)
class RealRecording:
    """One real recording, in the project's units, with its provenance.

    Attributes
    ----------
    name
        A short name (used for file names by :func:`to_study`).
    source
        Where it was read from (folder or file) and the data set.
    sampling_rate_hz
        Nominal sampling rate, Hz.
    time_s
        Sample times, s, shape (N,), strictly increasing.
    acc
        Sensor id -> specific force in the sensor frame, m/s^2, shape (N, 3).
    gyr
        Sensor id -> angular velocity in the sensor frame, rad/s, shape (N, 3).
        Derived from the orientation for OpenSense (``sensors["gyr_source"]``,
        :attr:`notes`).
    orientation
        Sensor id -> sensor-to-global rotation matrices, shape (N, 3, 3), global ``z``
        up (OpenSense); ``None`` for formats without orientation.
    sensors
        One row per sensor in the ``sensors.csv`` layout (``sensor_id``, ``set``,
        ``segment``, ``side``, ``right_axis``, ``acc_unit`` ``m/s^2``, ``gyr_unit``
        ``rad/s``, ``acc_range_g``, ``gyr_range_dps``) plus ``device``, ``placement``,
        ``right_axis_source``, ``range_source`` and ``gyr_source``.
    subject_id, test
        Default keys for :func:`to_study`.
    notes
        Everything done to the data and every assumption (gaps, derived gyroscope ...).
    interpolated
        Sensor id -> (N,) bool, true where a sample was interpolated (dropped packet).
    packets
        OpenSense only: per-sensor counter report (``sensor_id``, ``file``, ``rows``,
        ``first_counter``, ``last_counter``, ``counter_wraps``, ``missing_packets``,
        ``longest_gap``, ``interpolated_samples``, ``trimmed_start``,
        ``trimmed_end``); ``None`` otherwise.

    All arrays are float64 (``interpolated`` bool) and read-only.
    """

    name: str
    source: str
    sampling_rate_hz: float
    time_s: np.ndarray
    acc: Mapping[str, np.ndarray]
    gyr: Mapping[str, np.ndarray]
    orientation: Mapping[str, np.ndarray] | None
    sensors: pd.DataFrame
    subject_id: str
    test: str
    notes: tuple[str, ...] = ()
    interpolated: Mapping[str, np.ndarray] = field(default_factory=dict)
    packets: pd.DataFrame | None = None

    def __post_init__(self) -> None:
        n = int(np.asarray(self.time_s).shape[0])
        ids = list(self.sensors["sensor_id"])
        for what, arrays, shape in (
            ("acc", self.acc, (n, 3)),
            ("gyr", self.gyr, (n, 3)),
            ("orientation", self.orientation or {}, (n, 3, 3)),
            ("interpolated", self.interpolated, (n,)),
        ):
            for sensor_id, array in arrays.items():
                if sensor_id not in ids or np.shape(array) != shape:
                    raise ValueError(
                        f"RealRecording {self.name!r}: {what}[{sensor_id!r}] has shape "
                        f"{np.shape(array)} (expected {shape} for a sensor of the table)"
                    )
        if list(self.acc) != ids or list(self.gyr) != ids:
            raise ValueError(f"RealRecording {self.name!r}: acc/gyr keys differ from sensors")

    @property
    def n_samples(self) -> int:
        """Number of samples N."""
        return int(self.time_s.shape[0])

    @property
    def sensor_ids(self) -> tuple[str, ...]:
        """Sensor ids, in table order."""
        return tuple(self.sensors["sensor_id"])

    def columns(self) -> dict[str, np.ndarray]:
        """The recording-file columns of the study layout (m/s^2, rad/s)."""
        out = {TIME_COLUMN: self.time_s}
        for sensor_id in self.sensor_ids:
            for index, axis in enumerate(SENSOR_AXES):
                out[f"{sensor_id}.acc_{axis}"] = self.acc[sensor_id][:, index]
            for index, axis in enumerate(SENSOR_AXES):
                out[f"{sensor_id}.gyr_{axis}"] = self.gyr[sensor_id][:, index]
        return out

    def __repr__(self) -> str:
        return (
            f"RealRecording(name={self.name!r}, source={self.source!r}, "
            f"sampling_rate_hz={self.sampling_rate_hz!r}, n_samples={self.n_samples}, "
            f"sensors={list(self.sensor_ids)!r}, notes={len(self.notes)})"
        )


# --------------------------------------------------------------------------------------
# Helpers shared by the readers
# --------------------------------------------------------------------------------------


def frozen(array, dtype=np.float64) -> np.ndarray:
    """A read-only, contiguous copy of ``array`` as ``dtype`` (the arrays of a recording).

    Parameters
    ----------
    array
        Anything :func:`numpy.ascontiguousarray` takes.
    dtype
        float64 by default (``bool`` for the interpolation flags).

    Returns
    -------
    numpy.ndarray
        A copy with ``flags.writeable`` false.
    """
    out = np.ascontiguousarray(array, dtype=dtype).copy()
    out.setflags(write=False)
    return out


def sensor_table(
    rows: Sequence[tuple[str, SensorInfo]],
    *,
    set_name: str,
    device: str,
    ranges: tuple[float, float],
    range_source: str,
    gyr_source: str,
) -> pd.DataFrame:
    """The ``sensors`` table of a :class:`RealRecording` (units m/s^2 and rad/s).

    Parameters
    ----------
    rows
        ``(sensor_id, SensorInfo)`` per sensor, in table order.
    set_name, device
        The sensor set's name (``set`` column) and the device (``device`` column).
    ranges
        Full scale ``(acc g, gyr deg/s)``.
    range_source, gyr_source
        Where the ranges come from; whether the gyroscope is measured or derived.

    Returns
    -------
    pandas.DataFrame
        One row per sensor: the ``sensors.csv`` columns plus ``device``, ``placement``,
        ``right_axis_source``, ``range_source`` and ``gyr_source``.
    """
    records = [
        {
            "sensor_id": sensor_id,
            "set": set_name,
            "segment": info.segment,
            "side": info.side,
            "right_axis": info.right_axis,
            "acc_unit": "m/s^2",
            "gyr_unit": "rad/s",
            "acc_range_g": float(ranges[0]),
            "gyr_range_dps": float(ranges[1]),
            "device": device,
            "placement": info.placement,
            "right_axis_source": info.right_axis_source,
            "range_source": range_source,
            "gyr_source": gyr_source,
        }
        for sensor_id, info in rows
    ]
    return pd.DataFrame.from_records(records)


def read_csv_table(path: Path, what: str) -> pd.DataFrame:
    """Read a CSV with one header row; column names stripped.

    Parameters
    ----------
    path
        The file.
    what
        What the file should be (for the message when it is missing).

    Returns
    -------
    pandas.DataFrame
        The table as pandas reads it.

    Raises
    ------
    ReaderError
        The file does not exist (``what`` says which file was expected) or is not CSV.
    """
    if not path.is_file():
        raise ReaderError(f"{path}: file not found ({what})")
    try:
        frame = pd.read_csv(path)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise ReaderError(f"{path}: cannot be read as CSV: {exc}") from exc
    frame.columns = [str(c).strip() for c in frame.columns]
    return frame


def numeric_block(frame: pd.DataFrame, columns: list, path: Path, allow_nan: bool) -> np.ndarray:
    """The given columns as a float array; text that is not a number raises.

    Parameters
    ----------
    frame
        The table as read.
    columns
        The columns to convert, in order.
    path
        The file (for the messages).
    allow_nan
        Whether empty cells (NaN) are allowed.

    Returns
    -------
    numpy.ndarray
        (rows, len(columns)) float64.

    Raises
    ------
    ReaderError
        A cell is not a number, or (unless ``allow_nan``) a value is missing or infinite;
        the message names the file, the data row and the column.
    """
    block = frame[columns]
    converted = block.apply(pd.to_numeric, errors="coerce")
    bad = converted.isna() & block.notna()
    if bad.to_numpy().any():
        row, col = np.argwhere(bad.to_numpy())[0]
        raise ReaderError(
            f"{path}: data row {row + 1}, column {columns[col]}: {block.iat[row, col]!r} "
            "is not a number"
        )
    values = converted.to_numpy(dtype=float)
    if not allow_nan and not np.isfinite(values).all():
        row, col = np.argwhere(~np.isfinite(values))[0]
        raise ReaderError(
            f"{path}: data row {row + 1}, column {columns[col]}: missing or infinite value "
            f"({int((~np.isfinite(values)).sum())} in all); the readers do not interpolate here"
        )
    return values


# --------------------------------------------------------------------------------------
# Study export
# --------------------------------------------------------------------------------------


def to_study(
    recordings: RealRecording | Sequence[RealRecording] | Mapping[str, RealRecording],
    out_dir: str | Path,
    *,
    subject_id: str | Mapping[str, str] | None = None,
    tests: str | Mapping[str, str] | None = None,
    overwrite: bool = False,
    allow_inside_repository: bool = False,
    file_format: str = "parquet",
) -> Path:
    """Write recordings as a study folder in the layout of ``data/README.md``, atomically.

    The folder gets ``subjects.csv`` (anthropometry left blank), ``sensors.csv`` (the
    recordings' common sensor table, with its extra provenance columns),
    ``recordings.csv`` (plus a ``source`` column), one file per recording under
    ``recordings/`` (m/s^2, rad/s) and ``provenance.json`` (sources, notes, packet
    reports).  Everything is written to a temporary sibling folder, loaded with
    :func:`analysis.layout.load_study` (so every layout check passes), then renamed onto
    ``out_dir``.  Orientation matrices and interpolation flags are not part of the
    layout and are not written (the notes are).

    Parameters
    ----------
    recordings
        One recording, a sequence, or a mapping name -> recording (the name replaces
        :attr:`RealRecording.name`).  All must have the same sensors (ids, units,
        ranges, axes): a study has the same sensors in every recording.
    out_dir
        The study folder to create; its name is the study name.
    subject_id, tests
        A value for all recordings or a mapping name -> value; default each recording's
        :attr:`~RealRecording.subject_id` / :attr:`~RealRecording.test`.  Repetitions
        are numbered 1, 2, ... per (subject, test) in the given order.
    overwrite
        Replace an existing study folder (one holding ``recordings.csv``, or empty).
    allow_inside_repository
        Writing inside the repository (:data:`analysis.paths.ROOT`) is refused unless
        true: the shared data are not to be copied into it.
    file_format
        ``"parquet"`` (default) or ``"csv"``.

    Returns
    -------
    pathlib.Path
        ``out_dir``.

    Raises
    ------
    ReaderError
        No recordings; duplicate names; different sensors; ``out_dir`` exists (without
        ``overwrite``, or not a study) or is inside the repository; the written study
        fails to load (the :class:`~analysis.layout.StudyError` message is included).
    """
    items = _named_recordings(recordings)
    if file_format not in _FILE_FORMATS:
        raise ReaderError(f"to_study: file_format must be 'parquet' or 'csv', not {file_format!r}")
    out_dir = Path(out_dir)
    target = _checked_target(out_dir, overwrite=overwrite, allow_inside_repository=allow_inside_repository)
    _check_same_sensors(items)
    names = [name for name, _ in items]
    subjects = _per_recording(subject_id, names, [r.subject_id for _, r in items], "subject_id")
    test_names = _per_recording(tests, names, [r.test for _, r in items], "tests")
    index_rows = _recordings_index(items, subjects, test_names, file_format)
    provenance = {
        "recordings": [_provenance(name, row["file"], recording)
                       for (name, recording), row in zip(items, index_rows)]
    }

    def write(folder: Path) -> None:
        write_metadata_table(
            folder / SUBJECTS_FILE,
            pd.DataFrame(
                {
                    "subject_id": list(dict.fromkeys(subjects)),
                    "age": "",
                    "height_cm": "",
                    "weight_kg": "",
                }
            ),
        )
        write_metadata_table(folder / SENSORS_FILE, items[0][1].sensors)
        write_metadata_table(folder / RECORDINGS_FILE, pd.DataFrame.from_records(index_rows))
        for row, (_, recording) in zip(index_rows, items):
            write_recording(folder / row["file"], recording.columns())
        (folder / PROVENANCE_FILE).write_text(
            json.dumps(provenance, indent=1, default=str) + "\n", encoding="utf-8"
        )

    _write_study_atomically(target, write)
    return out_dir


def _named_recordings(recordings) -> list[tuple[str, RealRecording]]:
    """``(name, recording)`` pairs, at least one, with unique names."""
    if isinstance(recordings, RealRecording):
        items = [(recordings.name, recordings)]
    elif isinstance(recordings, Mapping):
        items = [(str(k), v) for k, v in recordings.items()]
    else:
        items = [(r.name, r) for r in recordings]
    if not items:
        raise ReaderError("to_study: no recordings given")
    names = [name for name, _ in items]
    if len(set(names)) != len(names):
        raise ReaderError(f"to_study: duplicate recording names {names}")
    return items


def _checked_target(out_dir: Path, *, overwrite: bool, allow_inside_repository: bool) -> Path:
    """The resolved study folder, refused inside the repository or over a non-study."""
    target = out_dir.resolve()
    if target.is_relative_to(ROOT.resolve()) and not allow_inside_repository:
        raise ReaderError(
            f"to_study: {out_dir} is inside the repository ({ROOT}); the shared data must not "
            "be copied into it (pass allow_inside_repository=True to do it anyway)"
        )
    return output_study_folder(out_dir, replace=overwrite, flag="overwrite=True", error=ReaderError,
                               prefix="to_study: ")


def _check_same_sensors(items: Sequence[tuple[str, RealRecording]]) -> None:
    """A study has the same sensors (ids, units, ranges, axes) in every recording."""
    first_name, first = items[0]
    reference = first.sensors[list(SENSOR_COLUMNS)].reset_index(drop=True)
    for name, recording in items[1:]:
        other = recording.sensors[list(SENSOR_COLUMNS)].reset_index(drop=True)
        if not reference.equals(other):
            raise ReaderError(
                f"to_study: recordings {first_name!r} and {name!r} have different sensors "
                f"({list(first.sensor_ids)} vs {list(recording.sensor_ids)}, or different "
                "units, ranges or axes); a study has the same sensors in every recording: "
                "write separate studies"
            )


def _per_recording(value, names: list[str], default: list[str], what: str) -> list[str]:
    if value is None:
        return default
    if isinstance(value, str):
        return [value] * len(names)
    if isinstance(value, Mapping):
        unknown = sorted(set(value) - set(names))
        if unknown:
            raise ReaderError(f"to_study: {what} given for unknown recording(s) {unknown}")
        return [str(value.get(name, d)) for name, d in zip(names, default)]
    raise ReaderError(f"to_study: {what} must be a string or a mapping name -> value")


def _safe(text: str) -> str:
    return _SAFE_NAME.sub("-", str(text)).strip("-") or "x"


def _recordings_index(items, subjects: list[str], tests: list[str], file_format: str) -> list[dict]:
    """The ``recordings.csv`` rows: repetitions numbered per (subject, test) in order."""
    counts: dict[tuple[str, str], int] = {}
    rows = []
    for (_, recording), subject, test in zip(items, subjects, tests):
        repetition = counts.get((subject, test), 0) + 1
        counts[(subject, test)] = repetition
        rows.append(
            {
                "subject_id": subject,
                "test": test,
                "repetition": repetition,
                "file": f"recordings/{_safe(subject)}_{_safe(test)}_r{repetition}.{file_format}",
                "sampling_rate_hz": recording.sampling_rate_hz,
                "source": recording.source,
            }
        )
    return rows


def _provenance(name: str, relative: str, recording: RealRecording) -> dict:
    """One recording's entry of ``provenance.json``."""
    return {
        "name": name,
        "file": relative,
        "source": recording.source,
        "notes": list(recording.notes),
        "interpolated_samples": {
            s: int(np.count_nonzero(m)) for s, m in recording.interpolated.items()
        },
        "packets": None
        if recording.packets is None
        else recording.packets.to_dict(orient="records"),
    }


def _write_study_atomically(target: Path, write: Callable[[Path], None]) -> None:
    """``write`` into a staging folder, check it loads, then swap it onto ``target``."""
    with staged_folder(target) as staging:
        write(staging)
        try:
            load_study(staging)
        except StudyError as exc:
            raise ReaderError(f"to_study: the written study does not load: {exc}") from exc
