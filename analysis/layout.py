"""The raw-recording study layout, its loader :func:`load_study` and :class:`StudyError`.

A *study* is a folder holding three metadata tables and one data file per recording::

    <study>/
        subjects.csv      subject_id, age, height_cm, weight_kg
        sensors.csv       sensor_id, set, segment, side, right_axis,
                          acc_unit, gyr_unit, acc_range_g, gyr_range_dps
        recordings.csv    subject_id, test, repetition, file, sampling_rate_hz
        <file>            one Parquet (.parquet) or CSV (.csv) file per recording, with
                          the columns ``time_s`` and ``<sensor_id>.acc_x`` ...
                          ``<sensor_id>.gyr_z`` for *every* sensor of sensors.csv

The layout is documented for users in ``data/README.md``; this module is its reference
implementation.  Design decisions:

* Every recording file contains every sensor of ``sensors.csv`` (the sensors are the same
  for every subject of a study); a missing sensor column is an error, as is a column
  that belongs to no known sensor.
* Data must be complete: any NaN (or infinite) value is an error.  Gaps are reported per
  column (number of NaNs, start time and length in samples of the first gap) so they
  can be fixed upstream; the loader never interpolates.
* Values are converted on load to m/s^2 (accelerometer, specific force: a sensor at
  rest reads about +9.81 m/s^2 pointing *up*) and rad/s (gyroscope), using the
  conversion factors of :mod:`analysis.frames`.  Implausible magnitudes (data that looks
  like it is in another unit than declared, or that exceeds the declared range) are
  errors; these and the other per-sensor signal checks (impossible, stuck, flat-lined,
  clipped, the gyroscope unit from the data, dropped samples) live in :mod:`analysis.faults`
  with their thresholds (flags in :attr:`Recording.faults`).
* Saturation: a sample of a sensor is saturated if any axis reaches
  :data:`SATURATION_LEVEL_FRACTION` of the declared range.  Saturated samples are
  counted and flagged per sensor and recording (:attr:`Recording.saturation`); more than
  :data:`MAX_SATURATED_FRACTION` of the samples saturated is an error for the
  accelerometer, more than :data:`MAX_GYR_SATURATED_FRACTION` for the gyroscope.
* Loading never modifies anything on disk: files are only opened read-only.  Converted
  arrays are new float64 arrays marked read-only, so data cached in a :class:`Study`
  cannot be corrupted by a caller.
* Every problem raises :class:`StudyError` with a message naming the file, the row
  and/or column or sensor, and what is wrong.
"""

from __future__ import annotations

import csv
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from analysis import faults
from analysis.atomic import atomic_write
from analysis.errors import AnalysisError, StudyError

# The per-sensor signal checks and their thresholds live in analysis.faults (issue 12); the
# threshold names stay importable from here.
from analysis.faults import (
    ACC_MEDIAN_NORM_MAX_G,
    ACC_MEDIAN_NORM_MIN_G,
    ACC_WRONG_UNIT_BAND_G,
    FAULT_COLUMNS,
    GYR_RAD_S_MAX_PERCENTILE_RAD_S,
    GYR_RAD_S_PERCENTILE,
    MAX_GYR_SATURATED_FRACTION,
    MAX_SATURATED_FRACTION,
    RANGE_TOLERANCE_FRACTION,
    SATURATION_LEVEL_FRACTION,
    STUCK_MIN_ROTATION_RAD_S,
    STUCK_MIN_SAMPLES,
)
from analysis.frames import (
    ACC_UNIT_TO_M_S2,
    GYR_UNIT_TO_RAD_S,
    SENSOR_AXES,
    parse_axis,
)

__all__ = [
    "ACC_MEDIAN_NORM_MAX_G",
    "ACC_MEDIAN_NORM_MIN_G",
    "ACC_WRONG_UNIT_BAND_G",
    "ALLOWED_SIDES",
    "CHANNELS",
    "GYR_RAD_S_MAX_PERCENTILE_RAD_S",
    "GYR_RAD_S_PERCENTILE",
    "MAX_GYR_SATURATED_FRACTION",
    "MAX_SATURATED_FRACTION",
    "STUCK_MIN_ROTATION_RAD_S",
    "STUCK_MIN_SAMPLES",
    "MIN_SAMPLES",
    "RANGE_TOLERANCE_FRACTION",
    "RECORDINGS_FILE",
    "RECORDING_COLUMNS",
    "SAMPLING_RATE_TOLERANCE_FRACTION",
    "SATURATION_LEVEL_FRACTION",
    "SENSORS_FILE",
    "SENSOR_COLUMNS",
    "SUBJECTS_FILE",
    "SUBJECT_COLUMNS",
    "SUPPORTED_EXTENSIONS",
    "TIME_COLUMN",
    "Recording",
    "RecordingKey",
    "Study",
    "StudyError",
    "load_study",
    "read_recording",
    "write_recording",
    "output_study_folder",
    "write_metadata_table",
]

# --------------------------------------------------------------------------------------
# Layout
# --------------------------------------------------------------------------------------

#: Name of the subjects table inside a study folder.
SUBJECTS_FILE: str = "subjects.csv"
#: Name of the sensors table inside a study folder.
SENSORS_FILE: str = "sensors.csv"
#: Name of the recordings (index) table inside a study folder.
RECORDINGS_FILE: str = "recordings.csv"

#: Required columns of ``subjects.csv`` (further columns are kept, unvalidated).
SUBJECT_COLUMNS: tuple[str, ...] = ("subject_id", "age", "height_cm", "weight_kg")
#: Required columns of ``sensors.csv`` (further columns are kept, unvalidated).
SENSOR_COLUMNS: tuple[str, ...] = (
    "sensor_id",
    "set",
    "segment",
    "side",
    "right_axis",
    "acc_unit",
    "gyr_unit",
    "acc_range_g",
    "gyr_range_dps",
)
#: Required columns of ``recordings.csv`` (further columns are kept, unvalidated).
RECORDING_COLUMNS: tuple[str, ...] = (
    "subject_id",
    "test",
    "repetition",
    "file",
    "sampling_rate_hz",
)
#: The columns of ``sensors.csv`` that :func:`read_recording` needs.
_READ_SENSOR_COLUMNS: tuple[str, ...] = (
    "sensor_id",
    "acc_unit",
    "gyr_unit",
    "acc_range_g",
    "gyr_range_dps",
)

#: Allowed values of ``sensors.csv`` column ``side``.
ALLOWED_SIDES: tuple[str, ...] = ("left", "right", "none")

#: Name of the time column of a recording file, seconds.
TIME_COLUMN: str = "time_s"
#: Per-sensor channel suffixes of a recording file: column ``<sensor_id>.<channel>``.
CHANNELS: tuple[str, ...] = tuple(
    f"{quantity}_{axis}" for quantity in ("acc", "gyr") for axis in SENSOR_AXES
)
_ACC_CHANNELS: tuple[str, ...] = CHANNELS[:3]
_GYR_CHANNELS: tuple[str, ...] = CHANNELS[3:]

#: Supported recording file extensions (lower-case; matched case-insensitively).
SUPPORTED_EXTENSIONS: tuple[str, ...] = (".parquet", ".csv")

#: Sensor ids: letters, digits, ``_`` and ``-`` (the ``.`` separates id and channel).
_SENSOR_ID_CHARS = r"^[A-Za-z0-9_-]+$"

# --------------------------------------------------------------------------------------
# Validation thresholds
# --------------------------------------------------------------------------------------

#: A recording needs at least this many samples (to check time and sampling rate).
MIN_SAMPLES: int = 2

#: Largest allowed relative difference between the median of ``diff(time_s)`` and
#: ``1 / sampling_rate_hz`` (dimensionless; 0.02 = 2 %).
SAMPLING_RATE_TOLERANCE_FRACTION: float = 0.02

# The signal-check thresholds (units, ranges, saturation, stuck, flat-lined, clipping, gaps, the
# gyroscope unit) are constants of analysis.faults, imported above.

#: ``(subject_id, test, repetition)``: the key of a recording in a study.
RecordingKey = tuple[str, str, int]

_SATURATION_COLUMNS: tuple[str, ...] = (
    "sensor_id",
    "acc_saturated_samples",
    "gyr_saturated_samples",
    "n_samples",
    "acc_saturated_fraction",
    "gyr_saturated_fraction",
    "flagged",
)


# --------------------------------------------------------------------------------------
# Data classes
# --------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Recording:
    """One recording of one subject: time, converted IMU data and saturation counts.

    Attributes
    ----------
    subject_id, test, repetition
        Key of the recording in ``recordings.csv`` (``None`` if read standalone
        without them).
    file
        Path of the data file that was read.
    sampling_rate_hz
        Declared sampling rate, Hz (checked against ``time_s``).
    time_s
        Sample times, s, shape (N,), strictly increasing, read-only float64.
    acc
        Sensor id -> specific force in the sensor frame, m/s^2, shape (N, 3), columns
        x, y, z; read-only float64 (converted from the declared ``acc_unit``).
    gyr
        Sensor id -> angular velocity in the sensor frame, rad/s, shape (N, 3);
        read-only float64 (converted from the declared ``gyr_unit``).
    saturation
        One row per sensor: ``sensor_id``, ``acc_saturated_samples``,
        ``gyr_saturated_samples``, ``n_samples``, ``acc_saturated_fraction``,
        ``gyr_saturated_fraction``, ``flagged`` (any saturated sample).  See
        :data:`SATURATION_LEVEL_FRACTION`.
    faults
        One row per sensor, the flags of the signal checks (:data:`analysis.faults.FAULT_COLUMNS`):
        clipping runs and the samples in them per instrument (:func:`analysis.faults.clipping`), the
        gyroscope unit judged from the data (``gyr_unit_verdict`` ``"consistent"`` or ``"no verdict"``
        with ``gyr_unit_note`` saying why; ``gyr_unit_ratio``, the gyroscope's tilt change over the
        accelerometer's; :func:`analysis.faults.gyr_unit_check`), the recording's dropped samples
        (``dropped_gaps``, ``dropped_samples``, ``longest_gap_s``; :func:`analysis.faults.time_gaps`)
        and ``flagged`` (any clipping run or gap).
    """

    subject_id: str | None
    test: str | None
    repetition: int | None
    file: Path
    sampling_rate_hz: float
    time_s: np.ndarray
    acc: dict[str, np.ndarray]
    gyr: dict[str, np.ndarray]
    saturation: pd.DataFrame
    faults: pd.DataFrame = field(default_factory=lambda: pd.DataFrame(columns=list(FAULT_COLUMNS)))

    @property
    def n_samples(self) -> int:
        """Number of samples (rows) N."""
        return int(self.time_s.shape[0])

    @property
    def duration_s(self) -> float:
        """Time spanned by the samples, ``time_s[-1] - time_s[0]``, s."""
        return float(self.time_s[-1] - self.time_s[0])

    @property
    def sensor_ids(self) -> tuple[str, ...]:
        """Sensor ids, in ``sensors.csv`` order."""
        return tuple(self.acc)

    @property
    def key(self) -> tuple[str | None, str | None, int | None]:
        """``(subject_id, test, repetition)``."""
        return (self.subject_id, self.test, self.repetition)

    def __repr__(self) -> str:
        return (
            f"Recording(subject_id={self.subject_id!r}, test={self.test!r}, "
            f"repetition={self.repetition!r}, file={str(self.file)!r}, "
            f"sampling_rate_hz={self.sampling_rate_hz!r}, n_samples={self.n_samples}, "
            f"sensors={list(self.sensor_ids)!r}, "
            f"flagged={self.saturation.loc[self.saturation['flagged'], 'sensor_id'].tolist()!r})"
        )

    def _fresh_copy(self) -> Recording:
        """Same read-only arrays, new containers (so the caller cannot alter a cache)."""
        return replace(
            self, acc=dict(self.acc), gyr=dict(self.gyr), saturation=self.saturation.copy(),
            faults=self.faults.copy(),
        )


@dataclass(frozen=True, eq=False)
class Study:
    """A validated study folder.

    Create it with :func:`load_study`.  The tables are validated copies of the CSV
    files (strings stripped; ``segment`` and ``side`` lower-cased; numbers as float64,
    ``repetition`` as int64); treat them as read-only.

    Attributes
    ----------
    root
        The study folder.
    name
        The study name (the folder's name).
    subjects
        ``subjects.csv``: ``subject_id`` (str), ``age``, ``height_cm``, ``weight_kg``
        (float64, NaN where left blank).
    sensors
        ``sensors.csv``: ``sensor_id``, ``set``, ``segment``, ``side``, ``right_axis``
        (kept as the string, see :meth:`right_axis_vector`), ``acc_unit``,
        ``gyr_unit``, ``acc_range_g``, ``gyr_range_dps``.
    recordings
        ``recordings.csv``: ``subject_id``, ``test``, ``repetition``, ``file``
        (relative to ``root``, as written), ``sampling_rate_hz``; in file order.
    loaded_recordings
        Recordings read by ``load_study(..., load_recordings=True)``, keyed by
        ``(subject_id, test, repetition)``; empty for a lazily loaded study.
    """

    root: Path
    name: str
    subjects: pd.DataFrame
    sensors: pd.DataFrame
    recordings: pd.DataFrame
    loaded_recordings: Mapping[RecordingKey, Recording] = field(
        default_factory=lambda: MappingProxyType({})
    )

    def __repr__(self) -> str:
        return (
            f"Study(name={self.name!r}, root={str(self.root)!r}, "
            f"subjects={len(self.subjects)}, sensors={list(self.sensor_ids)!r}, "
            f"recordings={len(self.recordings)}, loaded={len(self.loaded_recordings)})"
        )

    @property
    def sensor_ids(self) -> tuple[str, ...]:
        """Sensor ids, in ``sensors.csv`` order."""
        return tuple(self.sensors["sensor_id"])

    @property
    def recording_keys(self) -> list[RecordingKey]:
        """``(subject_id, test, repetition)`` of every recording, in table order."""
        table = self.recordings
        return list(
            zip(table["subject_id"], table["test"], (int(r) for r in table["repetition"]))
        )

    def right_axis_vector(self, sensor_id: str) -> np.ndarray:
        """The sensor axis roughly pointing to the subject's right, as a unit vector.

        Parameters
        ----------
        sensor_id
            A sensor of ``sensors.csv``.

        Returns
        -------
        numpy.ndarray
            Signed unit vector in the sensor frame, shape (3,) (e.g. ``-z`` ->
            ``[0, 0, -1]``), parsed with :func:`analysis.frames.parse_axis`.

        Raises
        ------
        StudyError
            If ``sensor_id`` is not in the study.
        """
        row = self._sensor_row(sensor_id)
        return parse_axis(row["right_axis"])

    def sensors_of(
        self,
        segment: str | None = None,
        side: str | None = None,
        set: str | None = None,  # noqa: A002 - the column is called "set"
    ) -> pd.DataFrame:
        """The rows of :attr:`sensors` matching every given criterion.

        Parameters
        ----------
        segment, side
            Compared case-insensitively (both are stored lower-case).
        set
            The sensor set (e.g. ``"frontal"``), compared exactly.

        Returns
        -------
        pandas.DataFrame
            A new frame (possibly empty), in ``sensors.csv`` order, index reset.
        """
        table = self.sensors
        mask = np.ones(len(table), dtype=bool)
        if segment is not None:
            mask &= (table["segment"] == str(segment).strip().lower()).to_numpy()
        if side is not None:
            mask &= (table["side"] == str(side).strip().lower()).to_numpy()
        if set is not None:
            mask &= (table["set"] == str(set).strip()).to_numpy()
        return table.loc[mask].reset_index(drop=True)

    def load_recording(self, subject_id: str, test: str, repetition: int) -> Recording:
        """Read and validate one recording (or return the one loaded with the study).

        A lazily loaded study (``load_study(..., load_recordings=False)``) reads the
        file on every call and does not keep it, so a large cohort can be streamed one
        recording at a time.

        Parameters
        ----------
        subject_id, test, repetition
            The key of the recording in ``recordings.csv``.

        Returns
        -------
        Recording
            Its arrays are read-only; its containers are new for every call.

        Raises
        ------
        StudyError
            If the key is not in ``recordings.csv`` or the file is invalid.
        """
        key = (str(subject_id), str(test), repetition)
        cached = self.loaded_recordings.get(key)
        if cached is not None:
            return cached._fresh_copy()
        table = self.recordings
        mask = (
            (table["subject_id"] == key[0])
            & (table["test"] == key[1])
            & (table["repetition"] == repetition)
        )
        if not mask.any():
            raise StudyError(
                f"{self.root / RECORDINGS_FILE}: no recording with subject_id {key[0]!r}, "
                f"test {key[1]!r}, repetition {repetition!r}"
            )
        row = table.loc[mask].iloc[0]
        return read_recording(
            self.root / row["file"],
            self.sensors,
            float(row["sampling_rate_hz"]),
            subject_id=row["subject_id"],
            test=row["test"],
            repetition=int(row["repetition"]),
        )

    def iter_recordings(self) -> Iterator[Recording]:
        """Yield every recording, in ``recordings.csv`` order (see :meth:`load_recording`)."""
        for subject_id, test, repetition in self.recording_keys:
            yield self.load_recording(subject_id, test, repetition)

    def saturation_report(self) -> pd.DataFrame:
        """Per-recording, per-sensor saturation counts of the whole study.

        Recordings not loaded with the study are read (one at a time, not kept).

        Returns
        -------
        pandas.DataFrame
            Columns ``subject_id``, ``test``, ``repetition``, ``file`` followed by the
            columns of :attr:`Recording.saturation`; one row per recording and sensor.
        """
        parts = []
        for recording in self.iter_recordings():
            part = recording.saturation.copy()
            part.insert(0, "file", str(recording.file))
            part.insert(0, "repetition", recording.repetition)
            part.insert(0, "test", recording.test)
            part.insert(0, "subject_id", recording.subject_id)
            parts.append(part)
        return pd.concat(parts, ignore_index=True)

    def _sensor_row(self, sensor_id: str) -> pd.Series:
        rows = self.sensors.loc[self.sensors["sensor_id"] == sensor_id]
        if rows.empty:
            raise StudyError(
                f"{self.root / SENSORS_FILE}: unknown sensor {sensor_id!r} "
                f"(known: {', '.join(self.sensor_ids)})"
            )
        return rows.iloc[0]


# --------------------------------------------------------------------------------------
# Metadata tables
# --------------------------------------------------------------------------------------


def _read_metadata_csv(path: Path, required: Sequence[str]) -> pd.DataFrame:
    """Read a metadata CSV as stripped strings; check required columns and rows."""
    if not path.is_file():
        raise StudyError(f"{path}: file not found (required by the study layout)")
    try:
        with path.open("r", encoding="utf-8-sig", newline="") as handle:
            header = next(csv.reader(handle), None)
            if header is None:
                raise StudyError(f"{path}: file is empty (no header line)")
            handle.seek(0)
            frame = pd.read_csv(
                handle, dtype=str, keep_default_na=False, na_filter=False, encoding="utf-8-sig"
            )
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise StudyError(f"{path}: cannot be read as CSV: {exc}") from exc
    names = [name.strip() for name in header]
    duplicated = sorted({name for name in names if names.count(name) > 1})
    if duplicated:
        raise StudyError(f"{path}: duplicate column(s) {', '.join(map(repr, duplicated))}")
    frame.columns = names
    missing = [name for name in required if name not in frame.columns]
    if missing:
        raise StudyError(
            f"{path}: missing required column(s) {', '.join(map(repr, missing))} "
            f"(required: {', '.join(required)})"
        )
    if frame.empty:
        raise StudyError(f"{path}: has a header but no data rows")
    return frame.apply(lambda column: column.str.strip())


def _rows_text(frame: pd.DataFrame, positions: np.ndarray, id_column: str | None) -> str:
    """``"row 2 (sensor_id 'a'), row 5 (sensor_id 'b')"`` for 0-based row positions."""
    labels = []
    for position in positions[:5]:
        label = f"row {int(position) + 1}"
        if id_column is not None and id_column in frame.columns:
            label += f" ({id_column} {frame[id_column].iloc[int(position)]!r})"
        labels.append(label)
    if len(positions) > 5:
        labels.append(f"... ({len(positions)} rows in all)")
    return ", ".join(labels)


def _as_text(column: pd.Series) -> pd.Series:
    """A column as stripped strings, missing values as ``""``."""
    return column.astype(object).where(column.notna(), "").astype(str).str.strip()


def _require_text(
    frame: pd.DataFrame, column: str, source: object, id_column: str | None
) -> pd.Series:
    values = _as_text(frame[column])
    bad = np.flatnonzero((values == "").to_numpy())
    if bad.size:
        raise StudyError(
            f"{source}: {_rows_text(frame, bad, id_column)}, column {column!r}: "
            "empty value (required)"
        )
    return values


def _require_number(
    frame: pd.DataFrame,
    column: str,
    source: object,
    id_column: str | None,
    *,
    allow_missing: bool = False,
) -> pd.Series:
    """A column as float64; values must be finite and > 0 (blank allowed if asked)."""
    raw = frame[column]
    text = _as_text(raw)
    numbers = pd.to_numeric(raw if pd.api.types.is_numeric_dtype(raw) else text, errors="coerce")
    numbers = numbers.astype("float64")
    blank = (text == "") | (text.str.lower() == "nan")
    if not allow_missing:
        bad = np.flatnonzero(blank.to_numpy())
        if bad.size:
            raise StudyError(
                f"{source}: {_rows_text(frame, bad, id_column)}, column {column!r}: "
                "empty value (a positive number is required)"
            )
    not_number = (numbers.isna() & ~blank).to_numpy()
    bad = np.flatnonzero(not_number)
    if bad.size:
        raise StudyError(
            f"{source}: {_rows_text(frame, bad, id_column)}, column {column!r}: "
            f"{text.iloc[bad[0]]!r} is not a number"
        )
    present = numbers.notna().to_numpy()
    values = numbers.to_numpy()
    bad = np.flatnonzero(present & ~(np.isfinite(values) & (values > 0)))
    if bad.size:
        raise StudyError(
            f"{source}: {_rows_text(frame, bad, id_column)}, column {column!r}: "
            f"{text.iloc[bad[0]]!r} is not a positive finite number"
        )
    return numbers


def _require_allowed(
    values: pd.Series,
    frame: pd.DataFrame,
    column: str,
    allowed: Sequence[str],
    source: object,
    id_column: str | None,
) -> None:
    bad = np.flatnonzero((~values.isin(list(allowed))).to_numpy())
    if bad.size:
        raise StudyError(
            f"{source}: {_rows_text(frame, bad, id_column)}, column {column!r}: "
            f"{values.iloc[bad[0]]!r} is not allowed (use one of "
            f"{', '.join(map(repr, allowed))})"
        )


def _scalar(value: object) -> object:
    """A numpy scalar as the Python one (for messages)."""
    return value.item() if isinstance(value, np.generic) else value


def _require_unique(frame: pd.DataFrame, columns: Sequence[str], source: object) -> None:
    duplicated = frame.duplicated(subset=list(columns), keep=False).to_numpy()
    bad = np.flatnonzero(duplicated)
    if bad.size:
        first = frame.iloc[bad[0]]
        value = ", ".join(f"{column} {_scalar(first[column])!r}" for column in columns)
        raise StudyError(
            f"{source}: rows {', '.join(str(int(i) + 1) for i in bad[:10])}: duplicate "
            f"{'/'.join(columns)} ({value}); each must appear once"
        )


def _validate_subjects(frame: pd.DataFrame, source: object) -> pd.DataFrame:
    out = frame.copy()
    out["subject_id"] = _require_text(frame, "subject_id", source, None)
    _require_unique(out, ["subject_id"], source)
    for column in ("age", "height_cm", "weight_kg"):
        out[column] = _require_number(frame, column, source, "subject_id", allow_missing=True)
    return out.reset_index(drop=True)


def _validate_sensors(
    frame: pd.DataFrame, source: object, columns: Sequence[str] = SENSOR_COLUMNS
) -> pd.DataFrame:
    """Validate a sensors table (strings from CSV or already typed); return a new one."""
    missing = [name for name in columns if name not in frame.columns]
    if missing:
        raise StudyError(
            f"{source}: missing required column(s) {', '.join(map(repr, missing))}"
        )
    if len(frame) == 0:
        raise StudyError(f"{source}: no sensors")
    out = frame.copy().reset_index(drop=True)
    frame = out.copy()
    ids = _require_text(frame, "sensor_id", source, None)
    bad = np.flatnonzero((~ids.str.match(_SENSOR_ID_CHARS)).to_numpy())
    if bad.size:
        raise StudyError(
            f"{source}: {_rows_text(frame, bad, 'sensor_id')}, column 'sensor_id': "
            "use only letters, digits, '_' and '-' (the '.' separates sensor id and "
            "channel in recording columns)"
        )
    out["sensor_id"] = ids
    _require_unique(out, ["sensor_id"], source)
    for column in ("set", "segment", "side", "right_axis"):
        if column in columns:
            out[column] = _require_text(frame, column, source, "sensor_id")
    if "segment" in columns:
        out["segment"] = out["segment"].str.lower()
    if "side" in columns:
        out["side"] = out["side"].str.lower()
        _require_allowed(out["side"], out, "side", ALLOWED_SIDES, source, "sensor_id")
    if "right_axis" in columns:
        for position, spec in enumerate(out["right_axis"]):  # one per sensor
            try:
                parse_axis(spec)
            except ValueError as exc:
                raise StudyError(
                    f"{source}: {_rows_text(out, np.array([position]), 'sensor_id')}, "
                    f"column 'right_axis': {exc}"
                ) from exc
    out["acc_unit"] = _require_text(frame, "acc_unit", source, "sensor_id")
    _require_allowed(out["acc_unit"], out, "acc_unit", tuple(ACC_UNIT_TO_M_S2), source, "sensor_id")
    out["gyr_unit"] = _require_text(frame, "gyr_unit", source, "sensor_id")
    _require_allowed(out["gyr_unit"], out, "gyr_unit", tuple(GYR_UNIT_TO_RAD_S), source, "sensor_id")
    out["acc_range_g"] = _require_number(frame, "acc_range_g", source, "sensor_id")
    out["gyr_range_dps"] = _require_number(frame, "gyr_range_dps", source, "sensor_id")
    return out


def _validate_recordings(
    frame: pd.DataFrame, source: Path, root: Path, subject_ids: pd.Series
) -> pd.DataFrame:
    out = frame.copy()
    for column in ("subject_id", "test", "file"):
        out[column] = _require_text(frame, column, source, None)
    unknown = np.flatnonzero((~out["subject_id"].isin(subject_ids)).to_numpy())
    if unknown.size:
        raise StudyError(
            f"{source}: {_rows_text(out, unknown, 'subject_id')}, column 'subject_id': "
            f"unknown subject {out['subject_id'].iloc[unknown[0]]!r} (not in {SUBJECTS_FILE})"
        )
    repetition = _require_text(frame, "repetition", source, None)
    not_integer = np.flatnonzero((~repetition.str.fullmatch(r"\+?[0-9]+")).to_numpy())
    if not_integer.size:
        raise StudyError(
            f"{source}: {_rows_text(out, not_integer, None)}, column 'repetition': "
            f"{repetition.iloc[not_integer[0]]!r} is not a positive integer"
        )
    repetition = repetition.astype("int64")
    not_positive = np.flatnonzero((repetition <= 0).to_numpy())
    if not_positive.size:
        raise StudyError(
            f"{source}: {_rows_text(out, not_positive, None)}, column 'repetition': "
            f"{int(repetition.iloc[not_positive[0]])} is not a positive integer"
        )
    out["repetition"] = repetition
    _require_unique(out, ["subject_id", "test", "repetition"], source)
    out["sampling_rate_hz"] = _require_number(frame, "sampling_rate_hz", source, None)
    for position, name in enumerate(out["file"]):  # one per recording, not per sample
        where = f"{source}: {_rows_text(out, np.array([position]), None)}, column 'file'"
        relative = Path(name)
        if relative.is_absolute():
            raise StudyError(f"{where}: {name!r} must be relative to the study folder")
        if relative.suffix.lower() not in SUPPORTED_EXTENSIONS:
            raise StudyError(
                f"{where}: {name!r} has unsupported extension {relative.suffix!r} "
                f"(use {', '.join(SUPPORTED_EXTENSIONS)})"
            )
        if not (root / relative).is_file():
            raise StudyError(f"{where}: recording file {root / relative} does not exist")
    return out.reset_index(drop=True)


# --------------------------------------------------------------------------------------
# Recording files
# --------------------------------------------------------------------------------------


def _read_frame(path: Path, where: str) -> pd.DataFrame:
    """Read a recording file, read-only, into a DataFrame; check header and rows."""
    suffix = path.suffix.lower()
    try:
        if suffix == ".csv":
            with path.open("r", encoding="utf-8-sig", newline="") as handle:
                header = next(csv.reader(handle), None)
                if header is None:
                    raise StudyError(f"{where}: file is empty (no header line)")
                handle.seek(0)
                frame = pd.read_csv(handle)
            names = [name.strip() for name in header]
        else:
            with path.open("rb") as handle:
                table = pq.read_table(handle)
            names = list(table.column_names)
            frame = table.to_pandas()
    except StudyError:
        raise
    except (
        pd.errors.ParserError,
        pd.errors.EmptyDataError,
        UnicodeDecodeError,
        pa.ArrowException,
        OSError,
    ) as exc:
        raise StudyError(f"{where}: cannot be read as {suffix[1:].upper()}: {exc}") from exc
    duplicated = sorted({name for name in names if names.count(name) > 1})
    if duplicated:
        raise StudyError(f"{where}: duplicate column(s) {', '.join(map(repr, duplicated))}")
    frame.columns = names
    if len(frame) == 0:
        raise StudyError(f"{where}: file has no data rows (zero samples)")
    if len(frame) < MIN_SAMPLES:
        raise StudyError(
            f"{where}: file has {len(frame)} data row(s); at least {MIN_SAMPLES} are needed"
        )
    return frame


def _check_columns(frame: pd.DataFrame, sensor_ids: Sequence[str], where: str) -> list[str]:
    """Return the expected columns in order; raise on missing or extra columns."""
    present = set(frame.columns)
    problems = []
    if TIME_COLUMN not in present:
        problems.append(f"missing column {TIME_COLUMN!r}")
    missing_by_sensor = []
    for sensor_id in sensor_ids:  # per sensor, not per sample
        missing = [ch for ch in CHANNELS if f"{sensor_id}.{ch}" not in present]
        if missing:
            missing_by_sensor.append(f"sensor {sensor_id!r}: {', '.join(missing)}")
    if missing_by_sensor:
        problems.append(
            "missing columns (every file must contain every sensor of sensors.csv) - "
            + "; ".join(missing_by_sensor)
        )
    expected = [TIME_COLUMN] + [f"{s}.{ch}" for s in sensor_ids for ch in CHANNELS]
    known_sensors = set(sensor_ids)
    extra = []
    for name in frame.columns:
        if name in expected:
            continue
        prefix, dot, channel = str(name).rpartition(".")
        if dot and channel in CHANNELS and prefix not in known_sensors:
            extra.append(f"column {name!r} of unknown sensor {prefix!r} (not in sensors.csv)")
        else:
            extra.append(f"unknown column {name!r}")
    if extra:
        problems.append("; ".join(extra))
    if problems:
        raise StudyError(f"{where}: " + "; ".join(problems))
    return expected


def _check_numeric(frame: pd.DataFrame, columns: Sequence[str], where: str) -> np.ndarray:
    """The columns as one (N, M) float64 array; raise on non-numeric columns."""
    problems = []
    for name in columns:  # per column
        column = frame[name]
        if pd.api.types.is_bool_dtype(column) or not pd.api.types.is_numeric_dtype(column):
            converted = pd.to_numeric(column.astype(object), errors="coerce")
            bad = np.flatnonzero((converted.isna() & column.notna()).to_numpy())
            detail = f" (row {int(bad[0])}: {column.iloc[bad[0]]!r})" if bad.size else ""
            problems.append(f"column {name!r} is not numeric, dtype {column.dtype}{detail}")
    if problems:
        raise StudyError(f"{where}: " + "; ".join(problems))
    return frame[list(columns)].to_numpy(dtype=np.float64, copy=True)


def _check_complete(values: np.ndarray, columns: Sequence[str], where: str) -> None:
    """Raise if any value is NaN or infinite, describing the first gap per column."""
    nan = np.isnan(values)
    inf = np.isinf(values)
    if not (nan.any() or inf.any()):
        return
    time = values[:, 0]
    problems = []
    for index in np.flatnonzero(nan.any(axis=0)):  # per column
        mask = nan[:, index]
        start = int(np.argmax(mask))
        ends = np.flatnonzero(~mask[start:])
        length = int(ends[0]) if ends.size else int(mask.size - start)
        problems.append(
            f"column {columns[index]!r} has {int(mask.sum())} NaN value(s), first gap "
            f"starts at row {start} (time_s={time[start]:.6g}) and lasts {length} sample(s)"
        )
    for index in np.flatnonzero(inf.any(axis=0)):
        mask = inf[:, index]
        start = int(np.argmax(mask))
        problems.append(
            f"column {columns[index]!r} has {int(mask.sum())} infinite value(s), first at "
            f"row {start} (time_s={time[start]:.6g})"
        )
    raise StudyError(
        f"{where}: incomplete data (the layout requires complete data, no NaN): "
        + "; ".join(problems)
    )


def _check_time(time_s: np.ndarray, sampling_rate_hz: float, where: str) -> None:
    steps = np.diff(time_s)
    bad = np.flatnonzero(steps <= 0)
    if bad.size:
        row = int(bad[0]) + 1
        raise StudyError(
            f"{where}: column {TIME_COLUMN!r} is not strictly increasing: row {row} "
            f"(time_s={time_s[row]:.6g}) is not after row {row - 1} "
            f"(time_s={time_s[row - 1]:.6g})"
        )
    median_step_s = float(np.median(steps))
    expected_step_s = 1.0 / sampling_rate_hz
    relative = abs(median_step_s - expected_step_s) / expected_step_s
    if relative > SAMPLING_RATE_TOLERANCE_FRACTION:
        raise StudyError(
            f"{where}: column {TIME_COLUMN!r}: median time step {median_step_s:.6g} s "
            f"({1.0 / median_step_s:.6g} Hz) disagrees with the declared sampling_rate_hz "
            f"{sampling_rate_hz:.6g} (step {expected_step_s:.6g} s) by {relative:.1%} "
            f"(> {SAMPLING_RATE_TOLERANCE_FRACTION:.0%})"
        )


def read_recording(
    path: str | Path,
    sensors: pd.DataFrame,
    sampling_rate_hz: float,
    *,
    subject_id: str | None = None,
    test: str | None = None,
    repetition: int | None = None,
) -> Recording:
    """Read, validate and convert one recording file.

    Parameters
    ----------
    path
        A ``.parquet`` or ``.csv`` file with the columns ``time_s`` and
        ``<sensor_id>.acc_x`` ... ``<sensor_id>.gyr_z`` for every sensor of ``sensors``
        (and no other column).  It is opened read-only and never modified.
    sensors
        The sensors table (e.g. :attr:`Study.sensors`); needs ``sensor_id``,
        ``acc_unit``, ``gyr_unit``, ``acc_range_g`` and ``gyr_range_dps``.
    sampling_rate_hz
        Declared sampling rate, Hz; the median time step must agree within
        :data:`SAMPLING_RATE_TOLERANCE_FRACTION`.
    subject_id, test, repetition
        Stored in the returned :class:`Recording` and quoted in error messages.

    Returns
    -------
    Recording
        Time in s, accelerometer in m/s^2, gyroscope in rad/s (read-only float64
        arrays), the per-sensor saturation counts and the flags of the signal checks
        (:attr:`Recording.faults`).

    Raises
    ------
    StudyError
        Naming the file and the column or sensor, for: an unsupported extension; a
        missing, unreadable or empty file (zero rows); missing ``time_s``; missing
        sensor columns; columns of unknown sensors or other unknown columns;
        non-numeric columns; NaN or infinite values; ``time_s`` not strictly
        increasing; a sampling rate disagreeing with ``time_s``; and every per-sensor signal
        check of :mod:`analysis.faults` (:func:`analysis.faults.sensor_checks`, in its order):
        magnitudes beyond any IMU, a stuck accelerometer or gyroscope, magnitudes implausible
        for the declared unit (:data:`ACC_MEDIAN_NORM_MIN_G`, :data:`ACC_MEDIAN_NORM_MAX_G`,
        :data:`ACC_WRONG_UNIT_BAND_G`, :data:`GYR_RAD_S_MAX_PERCENTILE_RAD_S`), values beyond the
        declared range by more than :data:`RANGE_TOLERANCE_FRACTION`, a flat-lined channel,
        more than :data:`MAX_SATURATED_FRACTION` of a sensor's accelerometer samples, or
        :data:`MAX_GYR_SATURATED_FRACTION` of its gyroscope samples, saturated or clipped, a
        gyroscope whose rotation disagrees with the accelerometer's tilt by the deg/s <-> rad/s
        factor, and more than :data:`analysis.faults.MAX_MISSING_FRACTION` of the samples missing
        in gaps of ``time_s``.
    """
    path = Path(path)
    where = str(path)
    if subject_id is not None or test is not None or repetition is not None:
        where += f" (subject_id {subject_id!r}, test {test!r}, repetition {repetition!r})"
    try:
        rate = float(sampling_rate_hz)
    except (TypeError, ValueError) as exc:
        raise StudyError(f"{where}: sampling_rate_hz {sampling_rate_hz!r} is not a number") from exc
    if not (np.isfinite(rate) and rate > 0):
        raise StudyError(f"{where}: sampling_rate_hz {sampling_rate_hz!r} must be positive")
    table = _validate_sensors(sensors, "sensors table", _READ_SENSOR_COLUMNS)
    if path.suffix.lower() not in SUPPORTED_EXTENSIONS:
        raise StudyError(
            f"{where}: unsupported extension {path.suffix!r} "
            f"(use {', '.join(SUPPORTED_EXTENSIONS)})"
        )
    if not path.is_file():
        raise StudyError(f"{where}: recording file does not exist")

    frame = _read_frame(path, where)
    sensor_ids = list(table["sensor_id"])
    columns = _check_columns(frame, sensor_ids, where)
    values = _check_numeric(frame, columns, where)
    del frame
    _check_complete(values, columns, where)
    time_s = np.ascontiguousarray(values[:, 0])
    _check_time(time_s, rate, where)

    n_samples = values.shape[0]
    acc: dict[str, np.ndarray] = {}
    gyr: dict[str, np.ndarray] = {}
    gaps = faults.time_gaps(time_s, rate)
    problems: list[str] = faults.gap_problems(gaps, n_samples, time_s, TIME_COLUMN)
    saturation_rows, fault_rows = [], []
    for position, sensor in enumerate(table.itertuples(index=False)):  # per sensor
        first = 1 + position * len(CHANNELS)
        acc_raw = values[:, first : first + 3]
        gyr_raw = values[:, first + 3 : first + 6]
        acc_m_s2 = np.ascontiguousarray(acc_raw * ACC_UNIT_TO_M_S2[sensor.acc_unit])  # new arrays
        gyr_rad_s = np.ascontiguousarray(gyr_raw * GYR_UNIT_TO_RAD_S[sensor.gyr_unit])
        found = faults.sensor_checks(
            sensor.sensor_id, acc_unit=sensor.acc_unit, gyr_unit=sensor.gyr_unit,
            acc_range_g=sensor.acc_range_g, gyr_range_dps=sensor.gyr_range_dps, acc_raw=acc_raw,
            gyr_raw=gyr_raw, acc_m_s2=acc_m_s2, gyr_rad_s=gyr_rad_s, time_s=time_s,
            sampling_rate_hz=rate, gaps=gaps,
        )
        problems += found.problems
        acc_m_s2.setflags(write=False)
        gyr_rad_s.setflags(write=False)
        acc[sensor.sensor_id] = acc_m_s2
        gyr[sensor.sensor_id] = gyr_rad_s
        saturation_rows.append(
            (
                sensor.sensor_id,
                found.acc_saturated,
                found.gyr_saturated,
                n_samples,
                found.acc_saturated / n_samples,
                found.gyr_saturated / n_samples,
                bool(found.acc_saturated or found.gyr_saturated),
            )
        )
        fault_rows.append(found.faults)
    if problems:
        raise StudyError(f"{where}: " + "; ".join(problems))

    time_s.setflags(write=False)
    saturation = pd.DataFrame(saturation_rows, columns=list(_SATURATION_COLUMNS))
    return Recording(
        subject_id=subject_id,
        test=test,
        repetition=repetition,
        file=path,
        sampling_rate_hz=rate,
        time_s=time_s,
        acc=acc,
        gyr=gyr,
        saturation=saturation,
        faults=pd.DataFrame(fault_rows, columns=list(FAULT_COLUMNS)),
    )


# --------------------------------------------------------------------------------------
# Study
# --------------------------------------------------------------------------------------


def load_study(path: str | Path, *, load_recordings: bool = True) -> Study:
    """Read and validate a study folder.

    Parameters
    ----------
    path
        The study folder (``subjects.csv``, ``sensors.csv``, ``recordings.csv`` and
        the recording files).  Nothing in it is modified.
    load_recordings
        If true (the default), also read and validate every recording file, so that
        every error surfaces now, and keep them in :attr:`Study.loaded_recordings`.
        If false, only the metadata tables are validated (including that every
        recording file exists); read recordings with :meth:`Study.load_recording` or
        :meth:`Study.iter_recordings`.

    Returns
    -------
    Study

    Raises
    ------
    StudyError
        For the first problem found, naming the file and the row/column or sensor.
        Metadata checks: required columns present; ids non-empty and unique
        (``subject_id``; ``sensor_id``; ``(subject_id, test, repetition)``); numbers
        positive (``age``, ``height_cm``, ``weight_kg`` may be left blank);
        ``acc_unit`` in ``m/s^2``, ``g``; ``gyr_unit`` in ``rad/s``, ``deg/s``;
        ``side`` in ``left``, ``right``, ``none``; ``right_axis`` parseable by
        :func:`analysis.frames.parse_axis`; ``repetition`` a positive integer;
        ``subject_id`` of every recording in ``subjects.csv``; every ``file``
        relative, with a supported extension, and existing.  Recording checks: see
        :func:`read_recording`.
    """
    root = Path(path)
    if not root.is_dir():
        raise StudyError(f"{root}: study folder does not exist (or is not a folder)")
    subjects_path = root / SUBJECTS_FILE
    sensors_path = root / SENSORS_FILE
    recordings_path = root / RECORDINGS_FILE
    subjects = _validate_subjects(_read_metadata_csv(subjects_path, SUBJECT_COLUMNS), subjects_path)
    sensors = _validate_sensors(_read_metadata_csv(sensors_path, SENSOR_COLUMNS), sensors_path)
    recordings = _validate_recordings(
        _read_metadata_csv(recordings_path, RECORDING_COLUMNS),
        recordings_path,
        root,
        subjects["subject_id"],
    )
    study = Study(
        root=root,
        name=root.name or root.resolve().name,
        subjects=subjects,
        sensors=sensors,
        recordings=recordings,
    )
    if not load_recordings:
        return study
    loaded = {key: study.load_recording(*key) for key in study.recording_keys}
    return replace(study, loaded_recordings=MappingProxyType(loaded))


# --------------------------------------------------------------------------------------
# Writing (atomic: a failed write leaves any previous file intact)
# --------------------------------------------------------------------------------------


def output_study_folder(out_dir: str | Path, *, replace: bool, flag: str = "replace=True",
                        error: type[AnalysisError] = StudyError, prefix: str = "") -> Path:
    """The resolved folder a study may be written to: a new one, or with ``replace`` a study folder.

    Parameters
    ----------
    out_dir : str or Path
        The folder to write.
    replace : bool
        Whether an existing folder may be replaced; it must then be a study (it holds
        ``recordings.csv``) or empty, so that no other folder is ever replaced by a study.
    flag : str
        How the caller spells "replace" (e.g. ``--force``), for the message.
    error : type
        The :class:`~analysis.errors.AnalysisError` subclass to raise.
    prefix : str
        Put before the message (e.g. ``"to_study: "``).

    Returns
    -------
    Path
        ``out_dir`` resolved.
    """
    target = Path(out_dir).resolve()
    if target.exists():
        if not replace:
            raise error(f"{prefix}{out_dir} exists (pass {flag} to replace it)")
        if not target.is_dir() or (any(target.iterdir()) and not (target / RECORDINGS_FILE).is_file()):
            raise error(f"{prefix}{out_dir} exists and is not a study folder; not replaced")
    return target


def write_metadata_table(path: str | Path, frame: pd.DataFrame) -> None:
    r"""Write a metadata table as CSV (no index, ``\n`` line ends), atomically."""
    atomic_write(Path(path), lambda tmp: frame.to_csv(tmp, index=False, lineterminator="\n"))


def write_recording(path: str | Path, columns: Mapping[str, np.ndarray]) -> None:
    """Write one recording file (``.parquet`` or ``.csv``) in the layout, atomically.

    Parameters
    ----------
    path
        Destination; the extension chooses the format.
    columns
        ``time_s`` and ``<sensor_id>.<channel>`` columns, in the sensor's declared units,
        in the order to write.  Parquet is written without statistics and with zstd
        compression, so equal inputs give byte-identical files for a given pyarrow.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in SUPPORTED_EXTENSIONS:
        raise StudyError(f"{path}: unsupported extension {path.suffix!r}")
    if TIME_COLUMN not in columns:
        raise StudyError(f"{path}: no {TIME_COLUMN!r} column to write")
    if suffix == ".parquet":
        table = pa.table({name: pa.array(np.asarray(v, dtype=float), pa.float64()) for name, v in columns.items()})
        atomic_write(path, lambda tmp: pq.write_table(table, tmp, compression="zstd", write_statistics=False))
    else:
        frame = pd.DataFrame({name: np.asarray(v, dtype=float) for name, v in columns.items()})
        atomic_write(path, lambda tmp: frame.to_csv(tmp, index=False, lineterminator="\n", float_format="%.9g"))
