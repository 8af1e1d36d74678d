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
  and/or column or sensor, and what is wrong.  Rows are counted one way in every message:
  ``row N`` is the N-th data row, counting from 1 (the header is not a row; see
  :func:`_row`).  :func:`check_study` lists every problem of a study (each a
  :class:`Problem`) with the same checks :func:`load_study` raises the first file's problems of.
* Files are read column by column from their Arrow table (Parquet, and CSV through
  ``pyarrow.csv``), never through pandas' index handling: a CSV row with more or fewer fields
  than the header (a trailing comma) is refused naming the row, and a saved pandas index of a
  Parquet file is not data (see :func:`_parquet_table`).
"""

from __future__ import annotations

import codecs
import csv
import json
from collections import Counter
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType
from typing import NamedTuple

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.csv as pacsv
import pyarrow.parquet as pq

from analysis import checks, faults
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
from analysis.protocol import (
    DEFAULT_SEGMENTATION_DRIVERS,
    MIN_MOTION_SAMPLES,
    MIN_STATIC_SAMPLES,
    SEGMENTATION_WINDOW_S,
    STATIC_TEST,
    segmentation_window_samples,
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
    "Problem",
    "Recording",
    "RecordingKey",
    "Study",
    "StudyCheck",
    "StudyError",
    "check_study",
    "load_study",
    "min_recording_samples",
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
#: A recording table at least this large, bytes, has Arrow's freed memory returned to the system once it is
#: converted: Arrow's allocator keeps freed pages for its next table, which numpy's arrays cannot use (a
#: 142,400-sample recording of 18 sensors, 123 MB of samples: peak RSS of loading it 692 -> 552 MB).
RELEASE_ARROW_MEMORY_BYTES: int = 64 << 20
#: The values of a ``recordings.csv`` row that :meth:`Study.load_recording` reads, in its order.
_RECORDING_ROW: tuple[str, ...] = ("file", "sampling_rate_hz", "subject_id", "test", "repetition")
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

#: Supported recording file extensions (lower-case; matched case-insensitively).
SUPPORTED_EXTENSIONS: tuple[str, ...] = (".parquet", ".csv")

#: Sensor ids: letters, digits, ``_`` and ``-`` (the ``.`` separates id and channel).
_SENSOR_ID_CHARS = r"^[A-Za-z0-9_-]+$"

# --------------------------------------------------------------------------------------
# Validation thresholds
# --------------------------------------------------------------------------------------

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


class _Table:
    """A :class:`Recording` table given as a DataFrame or as a function that builds it when first read.

    The loader passes functions: building the two small pandas tables of a recording costs more
    than reading and checking its samples, and most callers never read them.  A data descriptor
    (a dataclass field: the instance's value is kept under ``_<name>``); without a value the table
    is empty with ``columns``.
    """

    def __init__(self, columns: Sequence[str]) -> None:
        self._columns = tuple(columns)

    def __set_name__(self, owner: type, name: str) -> None:
        self._slot = f"_{name}"

    def __get__(self, instance: object, owner: type | None = None) -> pd.DataFrame | None:
        if instance is None:
            return None  # the dataclass field's default: an empty table
        value = instance.__dict__[self._slot]
        if value is None:
            value = pd.DataFrame(columns=list(self._columns))
        elif callable(value):
            value = value()
        instance.__dict__[self._slot] = value  # built once
        return value

    def __set__(self, instance: object, value: pd.DataFrame | Callable[[], pd.DataFrame] | None) -> None:
        instance.__dict__[self._slot] = value


#: Recordings :meth:`Study.load_recordings` reads ahead, each in a thread of its own: two keep both cores of a
#: 2-core machine busy while the caller waits (``make bench`` of the default study, 2026-12-22: validated loading
#: 1.1-1.2 s one at a time, 0.72-0.76 s read ahead); with a caller that works on each recording, one of them
#: overlaps that work.
READ_AHEAD: int = 2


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
        :data:`SATURATION_LEVEL_FRACTION`.  (Built when first read; the constructor also takes
        a function returning the table.)
    faults
        One row per sensor, the flags of the signal checks (:data:`analysis.faults.FAULT_COLUMNS`):
        clipping runs and the samples in them per instrument (:func:`analysis.faults.clipping`), the
        gyroscope unit judged from the data (``gyr_unit_verdict`` ``"consistent"`` or ``"no verdict"``
        with ``gyr_unit_note`` saying why; ``gyr_unit_ratio``, the gyroscope's tilt change over the
        accelerometer's; :func:`analysis.faults.gyr_unit_check`), the recording's dropped samples
        (``dropped_gaps``, ``dropped_samples``, ``longest_gap_s``; :func:`analysis.faults.time_gaps`)
        and ``flagged`` (any clipping run or gap).  (Built when first read, like ``saturation``.)
    """

    subject_id: str | None
    test: str | None
    repetition: int | None
    file: Path
    sampling_rate_hz: float
    time_s: np.ndarray
    acc: dict[str, np.ndarray]
    gyr: dict[str, np.ndarray]
    saturation: pd.DataFrame = _Table(_SATURATION_COLUMNS)
    faults: pd.DataFrame = _Table(FAULT_COLUMNS)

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
            self, acc=dict(self.acc), gyr=dict(self.gyr), saturation=lambda: self.saturation.copy(),
            faults=lambda: self.faults.copy(),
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
    #: What reading its recordings needs, computed once per study (not per recording): the
    #: validated sensors (:func:`_readable_sensors`) and the row of each key of ``recordings.csv``.
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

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

    def of_subjects(self, subject_ids: Iterable[str]) -> Study:
        """The same study restricted to some subjects (their rows of ``subjects.csv`` and ``recordings.csv``).

        Parameters
        ----------
        subject_ids
            Subjects of the study (others are ignored).

        Returns
        -------
        Study
            A new study sharing the sensors table and root; recordings already loaded are kept for
            these subjects only.
        """
        keep = set(subject_ids)
        recordings = self.recordings[self.recordings["subject_id"].isin(keep)].reset_index(drop=True)
        loaded = {key: value for key, value in self.loaded_recordings.items() if key[0] in keep}
        return replace(self, subjects=self.subjects[self.subjects["subject_id"].isin(keep)].reset_index(drop=True),
                       recordings=recordings, loaded_recordings=MappingProxyType(loaded))

    def right_axis_vectors(self) -> dict[str, np.ndarray]:
        """:meth:`right_axis_vector` of every sensor, in table order (one pass over the table).

        Returns
        -------
        dict of str to numpy.ndarray
            ``sensor_id -> `` signed unit vector in the sensor frame, shape (3,).
        """
        return {sensor_id: parse_axis(axis)
                for sensor_id, axis in zip(self.sensors["sensor_id"], self.sensors["right_axis"])}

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
        return self._load_recording(subject_id, test, repetition, arrow_threads=True)

    def _load_recording(self, subject_id: str, test: str, repetition: int, *, arrow_threads: bool) -> Recording:
        """:meth:`load_recording`; ``arrow_threads=False`` decodes a Parquet file in this thread only.

        When recordings are read ahead, each in a thread of its own, Arrow's thread pool as well
        would put more threads than cores to work (``make bench`` on 2 cores: validated loading
        read ahead 0.85 s with Arrow's threads, 0.73 s without, best of 7 rounds side by side).
        """
        key = (str(subject_id), str(test), repetition)
        cached = self.loaded_recordings.get(key)
        if cached is not None:
            return cached._fresh_copy()
        try:
            row = self._rows().get(key)
        except TypeError:  # an unhashable repetition matches no row
            row = None
        if row is None:
            raise StudyError(
                f"{self.root / RECORDINGS_FILE}: no recording with subject_id {key[0]!r}, "
                f"test {key[1]!r}, repetition {repetition!r}"
            )
        file, rate, subject, test_name, number = row
        return _read_recording(self.root / file, self._readable_sensors(), float(rate),
                               subject_id=subject, test=test_name, repetition=int(number),
                               arrow_threads=arrow_threads)

    def _readable_sensors(self) -> _Sensors:
        """The sensors table as the file checks use it, built once per study."""
        if "sensors" not in self._cache:
            self._cache["sensors"] = _readable_sensors(self.sensors)
        return self._cache["sensors"]

    def _rows(self) -> dict[tuple, tuple]:
        """Each key of ``recordings.csv`` -> its first row's ``(file, sampling_rate_hz, subject_id, test, repetition)``.

        A dict built once per study (a pandas look-up per value cost more than the checks of a small file).
        """
        rows = self._cache.get("rows")
        if rows is None:
            table = self.recordings
            values = zip(*(table[column].tolist() for column in _RECORDING_ROW))
            rows = {}
            for found, row in zip(zip(table["subject_id"], table["test"], table["repetition"]), values):
                rows.setdefault(found, row)  # per recording, once per study
            self._cache["rows"] = rows
        return rows

    def iter_recordings(self) -> Iterator[Recording]:
        """Yield every recording, in ``recordings.csv`` order (see :meth:`load_recording`)."""
        return self.load_recordings(self.recording_keys)

    def load_recordings(self, keys: Iterable[tuple], *, read_ahead: int = READ_AHEAD) -> Iterator[Recording]:
        """Yield the recordings of ``keys`` in their order, the next ones read while one is used.

        :meth:`load_recording` of each key; up to ``read_ahead`` of the following recordings are
        read and validated in background threads meanwhile (the Parquet decoding and most of
        numpy's work release the GIL, so on two cores the reading overlaps the caller's work and
        the checks of the next file; each file is decoded in its own thread only, without Arrow's
        thread pool).  At most ``read_ahead + 1`` recordings are held at once.  A
        key or file that fails raises its :class:`StudyError` when its turn comes (the recordings
        before it have been yielded); the ones after it are not waited for.

        Parameters
        ----------
        keys : iterable of tuple
            ``(subject_id, test, repetition)`` keys of ``recordings.csv``.
        read_ahead : int
            Recordings read ahead (0: one at a time, in this thread).

        Yields
        ------
        Recording
            As :meth:`load_recording`.
        """
        read_ahead = checks.non_negative_int(read_ahead, "read_ahead")
        keys = iter(keys)
        if read_ahead == 0:
            for key in keys:
                yield self.load_recording(*key)
            return
        from collections import deque
        from concurrent.futures import ThreadPoolExecutor

        self._readable_sensors()  # built once here, not by two threads at once
        self._rows()  # the key -> row dict, likewise
        pending: deque = deque()
        with ThreadPoolExecutor(max_workers=read_ahead, thread_name_prefix="read-ahead") as pool:
            try:
                for key in keys:
                    pending.append(pool.submit(self._load_recording, *key, arrow_threads=False))
                    if len(pending) > read_ahead:
                        yield pending.popleft().result()
                while pending:
                    yield pending.popleft().result()
            finally:  # an error or an early stop: nothing more is started, the running ones end
                for future in pending:
                    future.cancel()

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
# Problems: what check_study lists and load_study raises
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Problem:
    """One problem of a study folder: :func:`check_study` lists them, :func:`load_study` raises them.

    Attributes
    ----------
    file
        The file (or folder) the problem is in; ``"sensors table"`` for a table given to
        :func:`read_recording` directly.
    message
        What is wrong, in full: it names the row, column or sensor itself.
    row
        The data row meant, counting from 1 (the header is not a row), or ``None``.
    sensor
        The sensor meant, or ``None``.
    column
        The column meant, or ``None``.
    """

    file: Path | str
    message: str
    row: int | None = None
    sensor: str | None = None
    column: str | None = None

    def __str__(self) -> str:
        return f"{self.file}: {self.message}"


@dataclass(frozen=True)
class StudyCheck:
    """Every problem of a study folder, from :func:`check_study`.

    Attributes
    ----------
    root
        The study folder.
    problems
        In the order the files are checked: ``subjects.csv``, ``sensors.csv``,
        ``recordings.csv``, then every recording file in table order.
    recordings_listed
        Rows of ``recordings.csv`` (0 when it cannot be read).
    recordings_checked
        Recording files read and validated.
    not_checked
        Why some or all listed recording files were not read (their row of
        ``recordings.csv`` has problems, or ``sensors.csv`` does); empty when every one was.
    notes
        What is valid but worth knowing, naming the file and rows: recordings of a test the
        protocol cannot segment (not ``T0`` and without a rule in
        :data:`analysis.protocol.DEFAULT_SEGMENTATION_DRIVERS`), which only the automatic
        pipeline (``imu-calib calibrate --auto``) uses; and each recording's flagged sensors
        (clipping runs, dropped-sample gaps below the error thresholds:
        :func:`analysis.faults.flag_notes`).
    """

    root: Path
    problems: tuple[Problem, ...]
    recordings_listed: int
    recordings_checked: int
    not_checked: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()

    @property
    def ok(self) -> bool:
        """True when the study has no problem (every listed recording was read)."""
        return not self.problems and not self.not_checked

    @property
    def files(self) -> tuple[Path | str, ...]:
        """The files with problems, in order, each once."""
        return tuple(dict.fromkeys(problem.file for problem in self.problems))



def _where(path: Path, subject_id: str | None, test: str | None, repetition: int | None) -> str:
    """How messages name a recording file: its path, and its key when it has one."""
    if subject_id is None and test is None and repetition is None:
        return str(path)
    return f"{path} (subject_id {subject_id!r}, test {test!r}, repetition {repetition!r})"


def _refusal(problems: Sequence[Problem], where: object | None = None) -> StudyError:
    """One :class:`StudyError` for the problems of one file, keeping them as ``error.problems``.

    The message is ``"<where>: <problem>; <problem> ..."``, ``where`` defaulting to the file.
    """
    prefix = problems[0].file if where is None else where
    error = StudyError(f"{prefix}: " + "; ".join(problem.message for problem in problems))
    error.problems = tuple(problems)
    return error


def _raise_first(problems: Sequence[Problem]) -> None:
    """Raise the problems of the first file that has any (what :func:`load_study` reports)."""
    if problems:
        first = problems[0].file
        raise _refusal([problem for problem in problems if problem.file == first])


def _problems_of(error: StudyError, file: Path, where: str) -> list[Problem]:
    """The problems a :class:`StudyError` of ``file`` stands for (one, its message, if it kept none)."""
    kept = getattr(error, "problems", None)
    if kept:
        return list(kept)
    message = str(error)
    return [Problem(file, message[len(where) + 2:] if message.startswith(f"{where}: ") else message)]


def _one_line(text: object) -> str:
    return " ".join(str(text).split())


#: What reading a file can raise that is not ours: the OS, bad bytes, the csv module, Arrow
#: (``ArrowInvalid`` is a ``ValueError``), numbers out of range.  Turned into :class:`StudyError`
#: naming the file; :class:`StudyError` itself (a ``ValueError``) is always re-raised first.
_READ_ERRORS: tuple[type[BaseException], ...] = (
    OSError, UnicodeError, csv.Error, pa.ArrowException, ValueError, KeyError, IndexError, TypeError,
    OverflowError, EOFError,
)


# --------------------------------------------------------------------------------------
# CSV files (metadata tables and recordings): one reader
# --------------------------------------------------------------------------------------


def _csv_header(path: Path) -> list[str] | None:
    """The first line's fields as written (``None`` for an empty file)."""
    with path.open("r", encoding="utf-8-sig", newline="") as handle:
        return next(csv.reader(handle), None)


def _name_problems(path: Path, names: Sequence[str], *, csv_file: bool) -> list[Problem]:
    """Columns without a name (a trailing comma, a saved CSV index) and duplicated names."""
    problems = []
    empty = [position for position, name in enumerate(names) if not name]  # per column
    if empty and csv_file and empty == [len(names) - 1] and len(names) > 1:
        problems.append(Problem(path, f"the header's last field (column {len(names)}) is empty: a trailing comma "
                                      "at the end of the lines? Every line must have exactly the header's fields"))
    elif empty and csv_file and empty == [0] and len(names) > 1:
        problems.append(Problem(path, "the header's first field is empty: a saved index (pandas to_csv without "
                                      "index=False)? Write the file without it"))
    elif empty:
        problems.append(Problem(path, f"column(s) {', '.join(str(p + 1) for p in empty)} of {len(names)} have no "
                                      "name"))
    duplicated = sorted(name for name, count in Counter(names).items() if name and count > 1)
    if duplicated:
        problems.append(Problem(path, f"duplicate column(s) {', '.join(map(repr, duplicated))}: every column name "
                                      "must appear once", column=duplicated[0]))
    return problems


def _ragged_row_problem(path: Path, row: pacsv.InvalidRow) -> Problem:
    """A CSV row with more or fewer fields than the header."""
    expected, actual = row.expected_columns, row.actual_columns
    data_row = None if row.number is None else int(row.number) - 1  # Arrow counts the header as row 1
    which = "a row" if data_row is None else f"row {data_row}"
    if actual == expected + 1 and row.text.rstrip().endswith(","):
        why = "a trailing comma at the end of the line"
    elif actual > expected:
        why = "more fields than the header has names"
    else:
        why = "fewer fields than the header has names (a cut line?)"
    return Problem(path, f"{which} has {actual} field{'s' * (actual != 1)} but the header has {expected}: {why}; "
                         "every row must have exactly the header's fields", row=data_row)


def _arrow_csv(path: Path, header: Sequence[str], value_type: pa.DataType, *, blanks_missing: bool) -> pa.Table:
    """Every column of a CSV file as ``value_type``.

    With ``blanks_missing``, blank fields and Arrow's null spellings (``NaN``, ``NA``, ...) are
    missing values (NaN once numbers); without, every field is kept as written.  A row with a
    field count other than the header's raises :class:`StudyError` naming it.
    """
    invalid: list[pacsv.InvalidRow] = []

    def first_invalid(row: pacsv.InvalidRow) -> str:  # called once: "error" stops the read
        invalid.append(row)
        return "error"

    try:
        with path.open("rb") as handle:
            return pacsv.read_csv(
                handle,
                read_options=pacsv.ReadOptions(use_threads=False),
                parse_options=pacsv.ParseOptions(invalid_row_handler=first_invalid),
                convert_options=pacsv.ConvertOptions(column_types={name: value_type for name in header},
                                                     strings_can_be_null=blanks_missing,
                                                     quoted_strings_can_be_null=blanks_missing),
            )
    except pa.ArrowInvalid:
        if invalid:
            raise _refusal([_ragged_row_problem(path, invalid[0])]) from None
        raise


def _check_utf8(path: Path) -> None:
    """Refuse a CSV file that is not UTF-8 text, naming the first bad byte (read in 1 MiB blocks)."""
    decoder = codecs.getincrementaldecoder("utf-8")()
    offset = 0
    with path.open("rb") as handle:
        if handle.read(4) == b"PAR1":
            raise _refusal([Problem(path, "this is a Parquet file (it starts with PAR1) but its name ends in .csv")])
        handle.seek(0)
        for block in iter(lambda: handle.read(1 << 20), b""):  # per block, not per sample
            try:
                decoder.decode(block)
            except UnicodeDecodeError as exc:
                raise _refusal([Problem(path, f"cannot be read as CSV: not UTF-8 text (byte {block[exc.start]:#04x} "
                                              f"at offset {offset + exc.start})")]) from None
            offset += len(block)
        try:
            decoder.decode(b"", final=True)
        except UnicodeDecodeError:
            raise _refusal([Problem(path, "cannot be read as CSV: not UTF-8 text (it ends inside a character)")]) \
                from None


def _csv_table(path: Path, value_type: pa.DataType, *, blanks_missing: bool) -> tuple[list[str], pa.Table]:
    """A CSV file's stripped column names and Arrow table (:func:`_arrow_csv`); its text and header checked first."""
    _check_utf8(path)
    header = _csv_header(path)
    if header is None:
        raise _refusal([Problem(path, "file is empty (no header line)")])
    if not header:
        raise _refusal([Problem(path, "the first line is empty: the header must be the first line")])
    names = [name.strip() for name in header]
    problems = _name_problems(path, names, csv_file=True)
    if problems:
        raise _refusal(problems)
    table = _arrow_csv(path, header, value_type, blanks_missing=blanks_missing)
    if len(table.column_names) != len(names):  # Arrow parsed another header than the csv module did
        names = [name.strip() for name in table.column_names]
        problems = _name_problems(path, names, csv_file=True)
        if problems:
            raise _refusal(problems)
    return names, table


# --------------------------------------------------------------------------------------
# Metadata tables
# --------------------------------------------------------------------------------------


def _read_metadata_csv(path: Path, required: Sequence[str]) -> tuple[pd.DataFrame | None, list[Problem]]:
    """A metadata CSV as stripped strings (``None`` if unreadable) and its problems so far."""
    if path.is_dir():
        return None, [Problem(path, "is a folder, not a file (a file of this name is required by the study layout)")]
    if not path.is_file():
        return None, [Problem(path, "file not found (required by the study layout)")]
    try:
        names, table = _csv_table(path, pa.string(), blanks_missing=False)
    except StudyError as error:
        return None, list(error.problems)
    except _READ_ERRORS as exc:
        return None, [Problem(path, f"cannot be read as CSV: {_one_line(exc)}")]
    frame = pd.DataFrame({name: pd.Series(column.to_numpy(zero_copy_only=False), dtype=object).astype(str)
                          for name, column in zip(names, table.columns)}, columns=names)
    missing = [name for name in required if name not in frame.columns]
    if missing:
        return None, [Problem(path, f"missing required column(s) {', '.join(map(repr, missing))} "
                                     f"(required: {', '.join(required)})", column=missing[0])]
    if frame.empty:
        return None, [Problem(path, "has a header but no data rows")]
    return frame.apply(lambda column: column.str.strip()), []


def _rows_text(frame: pd.DataFrame, positions: np.ndarray, id_column: str | None) -> str:
    """``"row 2 (sensor_id 'a'), row 5 (sensor_id 'b')"`` for 0-based row positions."""
    labels = []
    for position in positions[:5]:
        label = f"row {checks.row_number(position)}"
        if id_column is not None and id_column in frame.columns:
            label += f" ({id_column} {frame[id_column].iloc[int(position)]!r})"
        labels.append(label)
    if len(positions) > 5:
        labels.append(f"... ({len(positions)} rows in all)")
    return ", ".join(labels)


def _cells_problem(source: Path | str, frame: pd.DataFrame, positions: np.ndarray, column: str,
                   id_column: str | None, what: str) -> Problem:
    """A problem of some cells of one column (``positions`` 0-based, the first one is ``row``)."""
    first = int(positions[0])
    sensor = str(frame["sensor_id"].iloc[first]).strip() or None if "sensor_id" in frame.columns else None
    return Problem(source, f"{_rows_text(frame, positions, id_column)}, column {column!r}: {what}",
                   row=checks.row_number(first), sensor=sensor, column=column)


def _as_text(column: pd.Series) -> pd.Series:
    """A column as stripped strings, missing values as ``""``."""
    return column.astype(object).where(column.notna(), "").astype(str).str.strip()


def _require_text(frame: pd.DataFrame, column: str, source: Path | str, id_column: str | None,
                  problems: list[Problem]) -> pd.Series:
    values = _as_text(frame[column])
    bad = np.flatnonzero((values == "").to_numpy())
    if bad.size:
        problems.append(_cells_problem(source, frame, bad, column, id_column, "empty value (required)"))
    return values


def _require_number(
    frame: pd.DataFrame,
    column: str,
    source: Path | str,
    id_column: str | None,
    problems: list[Problem],
    *,
    allow_missing: bool = False,
) -> pd.Series:
    """A column as float64 (NaN where blank or bad); values must be finite and > 0 (blank allowed if asked)."""
    raw = frame[column]
    text = _as_text(raw)
    with np.errstate(over="ignore"):  # "1e999" is inf: refused below as not finite
        numbers = pd.to_numeric(raw if pd.api.types.is_numeric_dtype(raw) else text, errors="coerce")
        numbers = pd.Series(np.asarray(numbers, dtype=np.float64), index=frame.index)
    blank = (text == "") | (text.str.lower() == "nan")
    if not allow_missing:
        bad = np.flatnonzero(blank.to_numpy())
        if bad.size:
            problems.append(_cells_problem(source, frame, bad, column, id_column,
                                           "empty value (a positive number is required)"))
    bad = np.flatnonzero((numbers.isna() & ~blank).to_numpy())
    if bad.size:
        problems.append(_cells_problem(source, frame, bad, column, id_column,
                                       f"{text.iloc[bad[0]]!r} is not a number"))
    values = numbers.to_numpy()
    bad = np.flatnonzero(numbers.notna().to_numpy() & ~(np.isfinite(values) & (values > 0)))
    if bad.size:
        problems.append(_cells_problem(source, frame, bad, column, id_column,
                                       f"{text.iloc[bad[0]]!r} is not a positive finite number"))
        numbers.iloc[bad] = np.nan
    return numbers


def _require_allowed(values: pd.Series, frame: pd.DataFrame, column: str, allowed: Sequence[str],
                     source: Path | str, id_column: str | None, problems: list[Problem]) -> None:
    bad = np.flatnonzero((~values.isin(list(allowed)) & (values != "")).to_numpy())  # blanks: reported as empty
    if bad.size:
        problems.append(_cells_problem(source, frame, bad, column, id_column,
                                       f"{values.iloc[bad[0]]!r} is not allowed (use one of "
                                       f"{', '.join(map(repr, allowed))})"))


def _scalar(value: object) -> object:
    """A numpy scalar as the Python one (for messages)."""
    return value.item() if isinstance(value, np.generic) else value


def _require_unique(frame: pd.DataFrame, columns: Sequence[str], source: Path | str,
                    problems: list[Problem]) -> None:
    duplicated = frame.duplicated(subset=list(columns), keep=False).to_numpy()
    bad = np.flatnonzero(duplicated)
    if bad.size:
        first = frame.iloc[bad[0]]
        value = ", ".join(f"{column} {_scalar(first[column])!r}" for column in columns)
        rows = ", ".join(map(str, map(checks.row_number, bad[:10])))
        problems.append(Problem(
            source, f"rows {rows}: duplicate {'/'.join(columns)} ({value}); "
                    "each must appear once", row=checks.row_number(bad[0]), column=columns[0],
            sensor=str(first["sensor_id"]) if "sensor_id" in columns else None))


def _missing_columns(frame: pd.DataFrame, columns: Sequence[str], source: Path | str) -> list[Problem]:
    missing = [name for name in columns if name not in frame.columns]
    if not missing:
        return []
    return [Problem(source, f"missing required column(s) {', '.join(map(repr, missing))}", column=missing[0])]


def _validate_subjects(frame: pd.DataFrame, source: Path) -> tuple[pd.DataFrame, list[Problem]]:
    problems = _missing_columns(frame, SUBJECT_COLUMNS, source)
    if problems:
        return frame, problems
    out = frame.copy()
    out["subject_id"] = _require_text(frame, "subject_id", source, None, problems)
    _require_unique(out, ["subject_id"], source, problems)
    for column in ("age", "height_cm", "weight_kg"):
        out[column] = _require_number(frame, column, source, "subject_id", problems, allow_missing=True)
    return out.reset_index(drop=True), problems


def _validate_sensors(
    frame: pd.DataFrame, source: Path | str, columns: Sequence[str] = SENSOR_COLUMNS
) -> tuple[pd.DataFrame, list[Problem]]:
    """Validate a sensors table (strings from CSV or already typed); return a new one and its problems."""
    problems = _missing_columns(frame, columns, source)
    if problems:
        return frame, problems
    if len(frame) == 0:
        return frame, [Problem(source, "no sensors")]
    out = frame.copy().reset_index(drop=True)
    frame = out.copy()
    ids = _require_text(frame, "sensor_id", source, None, problems)
    bad = np.flatnonzero((~ids.str.match(_SENSOR_ID_CHARS) & (ids != "")).to_numpy())
    if bad.size:
        problems.append(_cells_problem(source, frame, bad, "sensor_id", "sensor_id",
                                       "use only letters, digits, '_' and '-' (the '.' separates sensor id and "
                                       "channel in recording columns)"))
    out["sensor_id"] = ids
    _require_unique(out, ["sensor_id"], source, problems)
    for column in ("set", "segment", "side", "right_axis"):
        if column in columns:
            out[column] = _require_text(frame, column, source, "sensor_id", problems)
    if "segment" in columns:
        out["segment"] = out["segment"].str.lower()
    if "side" in columns:
        out["side"] = out["side"].str.lower()
        _require_allowed(out["side"], out, "side", ALLOWED_SIDES, source, "sensor_id", problems)
    if "right_axis" in columns:
        for position, spec in enumerate(out["right_axis"]):  # one per sensor
            if not spec:
                continue  # reported as empty
            try:
                parse_axis(spec)
            except ValueError as exc:
                problems.append(_cells_problem(source, out, np.array([position]), "right_axis", "sensor_id",
                                               str(exc)))
    out["acc_unit"] = _require_text(frame, "acc_unit", source, "sensor_id", problems)
    _require_allowed(out["acc_unit"], out, "acc_unit", tuple(ACC_UNIT_TO_M_S2), source, "sensor_id", problems)
    out["gyr_unit"] = _require_text(frame, "gyr_unit", source, "sensor_id", problems)
    _require_allowed(out["gyr_unit"], out, "gyr_unit", tuple(GYR_UNIT_TO_RAD_S), source, "sensor_id", problems)
    out["acc_range_g"] = _require_number(frame, "acc_range_g", source, "sensor_id", problems)
    out["gyr_range_dps"] = _require_number(frame, "gyr_range_dps", source, "sensor_id", problems)
    return out, problems


#: ``repetition`` is a positive integer written with digits only; at most 18 of them (int64).
_REPETITION_PATTERN = r"\+?[0-9]{1,18}"


def _validate_recordings(
    frame: pd.DataFrame, source: Path, root: Path, subject_ids: pd.Series | None
) -> tuple[pd.DataFrame, list[Problem], np.ndarray]:
    """The recordings table, its problems, and which rows name a readable file with a valid sampling rate."""
    problems = _missing_columns(frame, RECORDING_COLUMNS, source)
    if problems:
        return frame, problems, np.zeros(len(frame), dtype=bool)
    out = frame.copy()
    for column in ("subject_id", "test", "file"):
        out[column] = _require_text(frame, column, source, None, problems)
    if subject_ids is not None:
        unknown = np.flatnonzero((~out["subject_id"].isin(subject_ids) & (out["subject_id"] != "")).to_numpy())
        if unknown.size:
            problems.append(_cells_problem(
                source, out, unknown, "subject_id", "subject_id",
                f"unknown subject {out['subject_id'].iloc[unknown[0]]!r} (not in {SUBJECTS_FILE})"))
    repetition = _require_text(frame, "repetition", source, None, problems)
    integer = repetition.str.fullmatch(_REPETITION_PATTERN).to_numpy(dtype=bool)
    not_integer = np.flatnonzero(~integer & (repetition != "").to_numpy())
    if not_integer.size:
        value = repetition.iloc[not_integer[0]]
        too_long = " (at most 18 digits)" if value.lstrip("+").isdigit() else ""
        problems.append(_cells_problem(source, out, not_integer, "repetition", None,
                                       f"{value!r} is not a positive integer{too_long}"))
    repetition = repetition.where(integer, "0").astype("int64")
    not_positive = np.flatnonzero(integer & (repetition <= 0).to_numpy())
    if not_positive.size:
        problems.append(_cells_problem(source, out, not_positive, "repetition", None,
                                       f"{int(repetition.iloc[not_positive[0]])} is not a positive integer"))
    out["repetition"] = repetition
    _require_unique(out, ["subject_id", "test", "repetition"], source, problems)
    rate_problems: list[Problem] = []
    out["sampling_rate_hz"] = _require_number(frame, "sampling_rate_hz", source, None, rate_problems)
    problems += rate_problems
    usable = out["sampling_rate_hz"].notna().to_numpy() & (out["file"] != "").to_numpy()
    for position, name in enumerate(out["file"]):  # one per recording, not per sample
        if not name:
            continue
        where = f"{_rows_text(out, np.array([position]), None)}, column 'file'"
        relative = Path(name)
        target = root / relative
        if relative.is_absolute():
            what = f"{name!r} must be relative to the study folder"
        elif relative.suffix.lower() not in SUPPORTED_EXTENSIONS:
            what = (f"{name!r} has unsupported extension {relative.suffix!r} "
                    f"(use {', '.join(SUPPORTED_EXTENSIONS)})")
        elif target.is_dir():
            what = f"recording file {target} is a folder, not a file"
        elif not target.is_file():
            what = f"recording file {target} does not exist"
        else:
            continue
        usable[position] = False
        problems.append(Problem(source, f"{where}: {what}", row=checks.row_number(position), column="file"))
    return out.reset_index(drop=True), problems, usable


class _Metadata(NamedTuple):
    """The three validated tables of a study folder and every problem found in them."""

    subjects: pd.DataFrame | None
    sensors: pd.DataFrame | None
    recordings: pd.DataFrame | None
    problems: list[Problem]
    usable: np.ndarray  # rows of recordings.csv whose file can be read (a file, a valid rate)
    sensors_readable: bool  # the sensors table has what read_recording needs, without problems


def _metadata(root: Path) -> _Metadata:
    """Read and validate the three metadata tables, collecting every problem (one file's never hides another's)."""
    none = np.zeros(0, dtype=bool)
    if not root.is_dir():
        what = "is a file, not a study folder" if root.exists() else "study folder does not exist"
        return _Metadata(None, None, None, [Problem(root, what)], none, False)
    subjects_path, sensors_path, recordings_path = root / SUBJECTS_FILE, root / SENSORS_FILE, root / RECORDINGS_FILE
    problems: list[Problem] = []
    subjects = sensors = recordings = None
    sensors_readable = False
    usable = none
    frame, found = _read_metadata_csv(subjects_path, SUBJECT_COLUMNS)
    problems += found
    if frame is not None and not found:
        subjects, found = _validate_subjects(frame, subjects_path)
        problems += found
    frame, found = _read_metadata_csv(sensors_path, SENSOR_COLUMNS)
    problems += found
    if frame is not None and not found:
        sensors, found = _validate_sensors(frame, sensors_path)
        problems += found
        sensors_readable = not _validate_sensors(frame, sensors_path, _READ_SENSOR_COLUMNS)[1]
    frame, found = _read_metadata_csv(recordings_path, RECORDING_COLUMNS)
    problems += found
    if frame is not None and not found:
        ids = None if subjects is None else subjects["subject_id"]
        recordings, found, usable = _validate_recordings(frame, recordings_path, root, ids)
        problems += found
    return _Metadata(subjects, sensors, recordings, problems, usable, sensors_readable)


# --------------------------------------------------------------------------------------
# Recording files
# --------------------------------------------------------------------------------------


def _min_samples(sampling_rate_hz: float) -> tuple[int, str]:
    """:func:`min_recording_samples` and the reason, for the message."""
    window = segmentation_window_samples(SEGMENTATION_WINDOW_S, sampling_rate_hz)
    need = max(MIN_STATIC_SAMPLES, MIN_MOTION_SAMPLES, window)
    why = (f"the calibration needs {MIN_STATIC_SAMPLES} samples of quiet stance and {MIN_MOTION_SAMPLES} of motion, "
           f"the segmentation's {SEGMENTATION_WINDOW_S:g} s moving-std window is {window} samples")
    return need, why


def min_recording_samples(sampling_rate_hz: float) -> int:
    """The fewest samples a recording at this rate needs for what the study does with it.

    The largest of the calibration's minimum numbers of quiet-stance and motion samples
    (``MIN_STATIC_SAMPLES``, ``MIN_MOTION_SAMPLES`` of :mod:`analysis.protocol`) and the
    moving-std window of the Figure 5 segmentation (``SEGMENTATION_WINDOW_S``, in samples at this
    rate): 10 samples at 50 Hz, 20 at 100 Hz.  :func:`read_recording` refuses shorter files.

    Parameters
    ----------
    sampling_rate_hz : float
        The recording's sampling rate, Hz (> 0).

    Returns
    -------
    int
        The minimum number of samples (data rows).
    """
    return _min_samples(checks.sampling_rate(sampling_rate_hz, error=StudyError))[0]


class _FileTable(NamedTuple):
    """A recording file read: its column names, the Arrow table, and the columns that are a saved pandas index.

    ``index()`` reads them from the file's pandas metadata when asked: only a column outside the
    layout's needs it (parsing the JSON of every file cost more than the look-ups it serves).
    """

    names: list[str]
    table: pa.Table
    index: Callable[[], frozenset[str]]


def _pandas_index_columns(schema: pa.Schema) -> frozenset[str]:
    """The columns a Parquet file's pandas metadata declares as its saved index (none without metadata)."""
    try:
        meta = json.loads((schema.metadata or {}).get(b"pandas", b"{}"))
        return frozenset(name for name in meta.get("index_columns", []) if isinstance(name, str))
    except (ValueError, TypeError, AttributeError):  # no or broken pandas metadata: no index known
        return frozenset()


def _parquet_table(path: Path, *, use_threads: bool = True) -> _FileTable:
    """A Parquet file read whole, its names checked.

    A column the file's pandas metadata declares as its saved index (``df.to_parquet(path)`` of
    a frame with another index than 0..N-1 writes ``__index_level_0__``) is not data: it is left
    out unless it carries the name of a layout column (``df.set_index("time_s")`` saves
    ``time_s`` as the index), which is then read as that column (see :func:`_check_columns`).
    """
    with path.open("rb") as handle:
        parquet = pq.ParquetFile(handle)
        schema = parquet.schema_arrow
        names = list(schema.names)
        problems = _name_problems(path, names, csv_file=False)  # before reading: Arrow cannot select duplicates
        if problems:
            raise _refusal(problems)
        table = parquet.read(use_pandas_metadata=False, use_threads=use_threads)
    return _FileTable(names, table, lambda: _pandas_index_columns(schema) & set(names))


def _csv_recording(path: Path) -> _FileTable:
    """A CSV recording read as numbers; values that are no number are named (column, row, value)."""
    try:
        names, table = _csv_table(path, pa.float64(), blanks_missing=True)
    except pa.ArrowInvalid as exc:
        if "conversion error" not in str(exc).lower():
            raise
        names, text = _csv_table(path, pa.string(), blanks_missing=True)  # again, as written, to find them
        problems = [_non_numeric_problem(path, name, column, "text") for name, column in zip(names, text.columns)
                    if _first_non_numeric(column) is not None]  # per column
        raise _refusal(problems or [Problem(path, f"values that are not numbers: {_one_line(exc)}")]) from None
    return _FileTable(names, table, frozenset)


def _recording_table(path: Path, where: str, *, arrow_threads: bool = True) -> _FileTable:
    """Read a recording file, read-only, into an Arrow table; anything unreadable is a StudyError naming it.

    ``arrow_threads=False``: a Parquet file decoded in the calling thread only (a CSV file as ever).
    """
    suffix = path.suffix.lower()
    try:
        return _csv_recording(path) if suffix == ".csv" else _parquet_table(path, use_threads=arrow_threads)
    except StudyError as error:
        raise _refusal(_problems_of(error, path, where), where) from None
    except _READ_ERRORS as exc:
        raise _refusal([Problem(path, f"cannot be read as {suffix[1:].upper()}: {_one_line(exc)}")], where) from exc


def _check_length(path: Path, n_rows: int, sampling_rate_hz: float, where: str) -> None:
    """At least :func:`min_recording_samples` data rows."""
    if n_rows == 0:
        raise _refusal([Problem(path, "file has no data rows (zero samples)")], where)
    need, why = _min_samples(sampling_rate_hz)
    if n_rows < need:
        raise _refusal([Problem(path, f"file has {n_rows} data row(s) (samples), fewer than the {need} a recording "
                                      f"at {sampling_rate_hz:g} Hz needs ({why})")], where)


def _expected_columns(sensor_ids: Sequence[str]) -> list[str]:
    """The columns of a recording file of these sensors, in order: ``time_s``, then each sensor's :data:`CHANNELS`."""
    return [TIME_COLUMN] + [f"{s}.{ch}" for s in sensor_ids for ch in CHANNELS]


def _check_columns(file: _FileTable, sensor_ids: Sequence[str], path: Path, where: str) -> tuple[list[str], list[int]]:
    """The expected columns in order and their positions in the table; raise on missing or extra columns."""
    expected = _expected_columns(sensor_ids)
    wanted = set(expected)
    outside = any(name not in wanted for name in file.names)
    index = file.index() if outside else frozenset()  # a saved pandas index is data only by its name
    present = {name: position for position, name in enumerate(file.names) if name in wanted or name not in index}
    problems = []
    if TIME_COLUMN not in present:
        problems.append(Problem(path, f"missing column {TIME_COLUMN!r}", column=TIME_COLUMN))
    missing_by_sensor = []
    for sensor_id in sensor_ids:  # per sensor, not per sample
        missing = [ch for ch in CHANNELS if f"{sensor_id}.{ch}" not in present]
        if missing:
            missing_by_sensor.append(f"sensor {sensor_id!r}: {', '.join(missing)}")
    if missing_by_sensor:
        problems.append(Problem(path, "missing columns (every file must contain every sensor of sensors.csv) - "
                                      + "; ".join(missing_by_sensor)))
    known_sensors = set(sensor_ids)
    extra = []
    for name in present:
        if name in wanted:
            continue
        prefix, dot, channel = str(name).rpartition(".")
        if dot and channel in CHANNELS and prefix not in known_sensors:
            extra.append(f"column {name!r} of unknown sensor {prefix!r} (not in sensors.csv)")
        else:
            extra.append(f"unknown column {name!r}")
    if extra:
        problems.append(Problem(path, "; ".join(extra)))
    if problems:
        raise _refusal(problems, where)
    return expected, [present[name] for name in expected]


def _first_non_numeric(column: pa.ChunkedArray) -> tuple[int, object] | None:
    """The first value of a column that is no number (0-based row, value), if one is found."""
    values = pd.Series(column.to_numpy(zero_copy_only=False), dtype=object)
    if pa.types.is_boolean(column.type):
        bad = values.notna().to_numpy()
    else:
        bad = (pd.to_numeric(values, errors="coerce").isna() & values.notna()).to_numpy()
    rows = np.flatnonzero(bad)
    return (int(rows[0]), values.iloc[rows[0]]) if rows.size else None


def _non_numeric_problem(path: Path, name: str, column: pa.ChunkedArray, kind: str) -> Problem:
    kind_of_values = pa.types.is_string(column.type) or pa.types.is_large_string(column.type)
    found = _first_non_numeric(column) if kind_of_values or pa.types.is_boolean(column.type) else None
    detail = "" if found is None else f" (row {checks.row_number(found[0])}: {found[1]!r})"
    return Problem(path, f"column {name!r} is not numeric, {kind}{detail}", column=name,
                   row=None if found is None else checks.row_number(found[0]))


def _check_numeric(file: _FileTable, path: Path, columns: Sequence[str], positions: Sequence[int],
                   where: str, schema: pa.Schema | None = None) -> np.ndarray:
    """The columns as one (M, N) float64 array, a row per column (missing values NaN); raise on non-numeric columns.

    ``schema``, the columns all float64 (:attr:`_Sensors.schema`): a table that has it (every
    Parquet file the package writes) is converted in one Arrow call.
    """
    table = file.table
    if schema is not None:
        selected = table.select(positions)
        if selected.schema.equals(schema):
            batches = selected.to_batches()
            if len(batches) == 1:  # one chunk per column
                return np.asarray(batches[0].to_tensor(null_to_nan=True, row_major=False)).T
    values = np.empty((len(columns), table.num_rows), dtype=np.float64)
    problems = []
    for index, (name, position) in enumerate(zip(columns, positions)):  # per column
        column = table.column(position)
        kind = column.type
        if kind == pa.float64():  # as stored (missing values NaN)
            values[index] = column.to_numpy()
        elif pa.types.is_null(kind):
            values[index] = np.nan
        elif pa.types.is_integer(kind) or pa.types.is_floating(kind) or pa.types.is_decimal(kind):
            try:
                cast = pc.cast(column, pa.float64(), safe=False)
            except pa.ArrowException as exc:
                problems.append(Problem(path, f"column {name!r} cannot be read as numbers ({kind}): "
                                              f"{_one_line(exc)}", column=name))
                continue
            values[index] = cast.to_numpy(zero_copy_only=False)
        else:
            problems.append(_non_numeric_problem(path, name, column, f"type {kind}"))
    if problems:
        raise _refusal(problems, where)
    return values


def _check_complete(values: np.ndarray, columns: Sequence[str], path: Path, where: str) -> None:
    """Raise if any value of the (M, N) columns is NaN or infinite, describing the first gap per column."""
    if np.isfinite(values).all():
        return
    nan = np.isnan(values)
    inf = np.isinf(values)
    time = values[0]
    bad = nan | inf
    first_column = int(np.argmax(bad.any(axis=1)))
    first_row = int(np.argmax(bad[first_column]))
    problems = []
    for index in np.flatnonzero(nan.any(axis=1)):  # per column
        mask = nan[index]
        start = int(np.argmax(mask))
        ends = np.flatnonzero(~mask[start:])
        length = int(ends[0]) if ends.size else int(mask.size - start)
        problems.append(
            f"column {columns[index]!r} has {int(mask.sum())} NaN value(s), first gap "
            f"starts at {faults.row_text(start, time)} and lasts {length} sample(s)"
        )
    for index in np.flatnonzero(inf.any(axis=1)):
        mask = inf[index]
        start = int(np.argmax(mask))
        problems.append(
            f"column {columns[index]!r} has {int(mask.sum())} infinite value(s), first at "
            + faults.row_text(start, time)
        )
    message = "incomplete data (the layout requires complete data, no NaN): " + "; ".join(problems)
    raise _refusal([Problem(path, message, row=checks.row_number(first_row), column=columns[first_column])], where)


def _check_time(time_s: np.ndarray, sampling_rate_hz: float, path: Path, where: str) -> None:
    steps = np.diff(time_s)
    bad = np.flatnonzero(steps <= 0)
    if bad.size:
        row = int(bad[0]) + 1
        message = (f"column {TIME_COLUMN!r} is not strictly increasing: {faults.row_text(row, time_s)} "
                   f"is not after {faults.row_text(row - 1, time_s)}")
        raise _refusal([Problem(path, message, row=checks.row_number(row), column=TIME_COLUMN)], where)
    median_step_s = float(np.median(steps))
    expected_step_s = 1.0 / sampling_rate_hz
    relative = abs(median_step_s - expected_step_s) / expected_step_s
    if relative > SAMPLING_RATE_TOLERANCE_FRACTION:
        message = (f"column {TIME_COLUMN!r}: median time step {median_step_s:.6g} s ({1.0 / median_step_s:.6g} Hz) "
                   f"disagrees with the declared sampling_rate_hz {sampling_rate_hz:.6g} (step {expected_step_s:.6g} "
                   f"s) by {relative:.1%} (> {SAMPLING_RATE_TOLERANCE_FRACTION:.0%})")
        raise _refusal([Problem(path, message, column=TIME_COLUMN)], where)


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
        missing file or a folder; an unreadable file (not Parquet; not UTF-8 CSV, a row
        with other fields than the header, e.g. a trailing comma; an unnamed or duplicated
        column); fewer rows than :func:`min_recording_samples`; missing ``time_s``; missing
        sensor columns; columns of unknown sensors or other unknown columns (a saved pandas
        index of a Parquet file is not a column, see :func:`_parquet_table`);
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
    where = _where(path, subject_id, test, repetition)
    rate = _declared_rate(sampling_rate_hz, where)
    return _read_recording(path, _readable_sensors(sensors), rate, subject_id=subject_id, test=test,
                           repetition=repetition)


def _declared_rate(sampling_rate_hz: object, where: str) -> float:
    """The declared sampling rate as a positive finite float; a StudyError naming the recording otherwise."""
    try:
        rate = float(sampling_rate_hz)
    except (TypeError, ValueError) as exc:
        raise StudyError(f"{where}: sampling_rate_hz {sampling_rate_hz!r} is not a number") from exc
    if not (np.isfinite(rate) and rate > 0):
        raise StudyError(f"{where}: sampling_rate_hz {sampling_rate_hz!r} must be positive")
    return rate


class _Sensors(NamedTuple):
    """A sensors table validated for reading (:func:`_readable_sensors`): once per study, not per recording.

    ``rows`` are the table's validated rows (``sensor_id``, units, ranges, ...), in table order;
    ``problems`` what reading a recording with it raises (:func:`_raise_first`), empty when none;
    ``ids`` the sensor ids, ``acc_to_m_s2``, ``gyr_to_rad_s`` each sensor's unit factors
    (:data:`analysis.frames.ACC_UNIT_TO_M_S2`, :data:`analysis.frames.GYR_UNIT_TO_RAD_S`), and
    ``schema`` the columns of a recording file, in order, all float64 (:func:`_check_numeric`).
    """

    rows: tuple
    problems: tuple[Problem, ...]
    ids: tuple[str, ...] = ()
    acc_to_m_s2: np.ndarray = np.zeros(0)
    gyr_to_rad_s: np.ndarray = np.zeros(0)
    schema: pa.Schema | None = None


def _readable_sensors(sensors: pd.DataFrame) -> _Sensors:
    """Validate the columns of a sensors table that :func:`read_recording` needs (problems kept, raised on read)."""
    table, problems = _validate_sensors(sensors, "sensors table", _READ_SENSOR_COLUMNS)
    if problems:
        return _Sensors((), tuple(problems))
    rows = tuple(table.itertuples(index=False))
    ids = tuple(row.sensor_id for row in rows)
    return _Sensors(rows, (), ids,
                    np.array([ACC_UNIT_TO_M_S2[row.acc_unit] for row in rows], dtype=np.float64),
                    np.array([GYR_UNIT_TO_RAD_S[row.gyr_unit] for row in rows], dtype=np.float64),
                    pa.schema([pa.field(name, pa.float64()) for name in _expected_columns(ids)]))


def _read_recording(path: Path, sensors: _Sensors, sampling_rate_hz: object, *, subject_id: str | None,
                    test: str | None, repetition: int | None, arrow_threads: bool = True) -> Recording:
    """:func:`read_recording` with the sensors table validated already (the checks in the same order).

    ``arrow_threads``: as :func:`_recording_table`.
    """
    path = Path(path)
    where = _where(path, subject_id, test, repetition)
    rate = _declared_rate(sampling_rate_hz, where)
    _raise_first(sensors.problems)
    if path.suffix.lower() not in SUPPORTED_EXTENSIONS:
        raise StudyError(
            f"{where}: unsupported extension {path.suffix!r} "
            f"(use {', '.join(SUPPORTED_EXTENSIONS)})"
        )
    if path.is_dir():
        raise StudyError(f"{where}: is a folder, not a recording file")
    if not path.is_file():
        raise StudyError(f"{where}: recording file does not exist")

    file = _recording_table(path, where, arrow_threads=arrow_threads)
    _check_length(path, file.table.num_rows, rate, where)
    columns, positions = _check_columns(file, sensors.ids, path, where)
    values = _check_numeric(file, path, columns, positions, where, sensors.schema)  # (M, N): a row per column
    large = file.table.nbytes >= RELEASE_ARROW_MEMORY_BYTES
    del file
    if large:  # the table's pages back to the system before numpy allocates the converted arrays
        pa.default_memory_pool().release_unused()
    _check_complete(values, columns, path, where)
    time_s = values[0].copy()
    _check_time(time_s, rate, path, where)

    n_samples = values.shape[1]
    gaps = faults.time_gaps(time_s, rate)
    problems: list[str] = faults.gap_problems(gaps, n_samples, time_s, TIME_COLUMN)
    channels = values[1:].reshape(len(sensors.rows), len(CHANNELS), n_samples)  # (S, 6, N) views, as stored
    acc_raw, gyr_raw = channels[:, :3].transpose(0, 2, 1), channels[:, 3:].transpose(0, 2, 1)  # (S, N, 3) views
    shape = (len(sensors.rows), n_samples, 3)  # converted into new arrays, each sensor's (N, 3) C-contiguous
    acc_m_s2, gyr_rad_s = np.empty(shape), np.empty(shape)
    for stored, factors, out in ((channels[:, :3], sensors.acc_to_m_s2, acc_m_s2),
                                 (channels[:, 3:], sensors.gyr_to_rad_s, gyr_rad_s)):
        np.multiply(stored, factors[:, None, None], out=out.transpose(0, 2, 1))  # read along the stored columns
    checked = faults.recording_checks(sensors.rows, acc_raw=acc_raw, gyr_raw=gyr_raw, acc_m_s2=acc_m_s2,
                                      gyr_rad_s=gyr_rad_s, time_s=time_s, sampling_rate_hz=rate, gaps=gaps)
    acc_m_s2.setflags(write=False)  # and so every sensor's view
    gyr_rad_s.setflags(write=False)
    acc = dict(zip(sensors.ids, acc_m_s2))
    gyr = dict(zip(sensors.ids, gyr_rad_s))
    for found in checked:  # per sensor
        problems += found.problems
    if problems:
        raise StudyError(f"{where}: " + "; ".join(problems))

    time_s.setflags(write=False)
    return Recording(
        subject_id=subject_id,
        test=test,
        repetition=repetition,
        file=path,
        sampling_rate_hz=rate,
        time_s=time_s,
        acc=acc,
        gyr=gyr,
        saturation=lambda: _saturation_table(sensors.ids, checked, n_samples),
        faults=lambda: pd.DataFrame([found.faults for found in checked], columns=list(FAULT_COLUMNS)),
    )


def _saturation_table(sensor_ids: Sequence[str], checked: Sequence[faults.SensorChecks],
                      n_samples: int) -> pd.DataFrame:
    """:attr:`Recording.saturation` from the checks of its sensors."""
    return pd.DataFrame([(sensor_id, found.acc_saturated, found.gyr_saturated, n_samples,
                          found.acc_saturated / n_samples, found.gyr_saturated / n_samples,
                          bool(found.acc_saturated or found.gyr_saturated))
                         for sensor_id, found in zip(sensor_ids, checked)], columns=list(_SATURATION_COLUMNS))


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
        For the first file with problems (every problem of that file), naming the file and
        the row/column or sensor; :func:`check_study` lists every file's.  Metadata checks
        (every table is checked before the first problem is raised): required columns present
        and named once, every row with as many fields as the header; ids non-empty and
        unique (``subject_id``; ``sensor_id``; ``(subject_id, test, repetition)``); numbers
        positive (``age``, ``height_cm``, ``weight_kg`` may be left blank);
        ``acc_unit`` in ``m/s^2``, ``g``; ``gyr_unit`` in ``rad/s``, ``deg/s``;
        ``side`` in ``left``, ``right``, ``none``; ``right_axis`` parseable by
        :func:`analysis.frames.parse_axis`; ``repetition`` a positive integer;
        ``subject_id`` of every recording in ``subjects.csv``; every ``file``
        relative, with a supported extension, and an existing file (not a folder).
        Recording checks: see :func:`read_recording`.
    """
    root = Path(path)
    tables = _metadata(root)
    _raise_first(tables.problems)
    study = Study(
        root=root,
        name=root.name or root.resolve().name,
        subjects=tables.subjects,
        sensors=tables.sensors,
        recordings=tables.recordings,
    )
    if not load_recordings:
        return study
    loaded = {key: study.load_recording(*key) for key in study.recording_keys}
    return replace(study, loaded_recordings=MappingProxyType(loaded))


def check_study(path: str | Path, *, progress: Callable[[int, int, str], None] | None = None) -> StudyCheck:
    """Every problem of a study folder at once: every metadata table, every recording file.

    The checks are those of :func:`load_study` (the metadata tables) and :func:`read_recording`
    (each file): :func:`load_study` raises the first file's problems, this lists them all.  A
    recording file is read when its row of ``recordings.csv`` names an existing file with a
    valid ``sampling_rate_hz`` and ``sensors.csv`` has valid ``sensor_id``, units and ranges;
    :attr:`StudyCheck.not_checked` says which were not.  Nothing in the folder is modified.

    Parameters
    ----------
    path : str or Path
        The study folder.
    progress : callable, optional
        Called as ``progress(number, total, description)`` before each recording file is read.

    Returns
    -------
    StudyCheck
        The problems (each a :class:`Problem`: file, message, and the row, sensor and column
        where one is meant) and how many recording files were read.
    """
    root = Path(path)
    tables = _metadata(root)
    problems = list(tables.problems)
    recordings = tables.recordings
    if recordings is None:
        return StudyCheck(root, tuple(problems), 0, 0, () if not root.is_dir() else
                          (f"no recording file was read: {RECORDINGS_FILE} cannot be used",))
    if tables.sensors is None or not tables.sensors_readable:
        return StudyCheck(root, tuple(problems), len(recordings), 0,
                          (f"no recording file was read: {SENSORS_FILE} has problems in the columns the recordings "
                           f"are read with ({', '.join(_READ_SENSOR_COLUMNS)})",))
    notes = list(_unlabelled_tests(recordings, root / RECORDINGS_FILE))
    rows = np.flatnonzero(tables.usable)
    sensors = _readable_sensors(tables.sensors)
    for number, position in enumerate(rows, start=1):  # per recording file
        row = recordings.iloc[int(position)]
        file = root / row["file"]
        key = (row["subject_id"], row["test"], int(row["repetition"]))
        if progress is not None:
            progress(number, len(rows), f"{key[0]} {key[1]} repetition {key[2]} ({row['file']})")
        try:
            recording = _read_recording(file, sensors, float(row["sampling_rate_hz"]),
                                        subject_id=key[0], test=key[1], repetition=key[2])
        except StudyError as error:
            problems.extend(_problems_of(error, file, _where(file, *key)))
        else:
            if flagged := faults.flag_notes(recording.faults):
                notes.append(f"{_where(file, *key)}: " + "; ".join(flagged))
    skipped = len(recordings) - len(rows)
    not_checked = (f"{skipped} recording file(s) not read: their row of {RECORDINGS_FILE} has problems "
                   "(file or sampling_rate_hz)",) if skipped else ()
    return StudyCheck(root, tuple(problems), len(recordings), len(rows), not_checked, tuple(notes))


def _unlabelled_tests(recordings: pd.DataFrame, source: Path) -> tuple[str, ...]:
    """One note per test name the protocol cannot segment, naming its rows of ``recordings.csv``."""
    labelled = (STATIC_TEST, *DEFAULT_SEGMENTATION_DRIVERS)
    notes = []
    for test in dict.fromkeys(recordings["test"]):  # per test name
        if test and test not in labelled:
            rows = np.flatnonzero((recordings["test"] == test).to_numpy())
            notes.append(f"{source}: {_rows_text(recordings, rows, None)}, column 'test': {test!r} is not a test of "
                         f"the protocol ({', '.join(labelled)}): calibrate --static/--motion cannot segment it, only "
                         "calibrate --auto uses these recordings")
    return tuple(notes)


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
