"""Readers for three public IMU formats, and :func:`to_study` to write them in the study layout.

The real recordings live beside the repository in ``../shared/datasets``
(:data:`analysis.paths.SHARED_DATASETS`; provenance and licences in its ``README.md``).
They are read from there and never copied into the repository: :func:`to_study` refuses
to write inside it unless asked.

Formats
-------
**OpenSense / Xsens MT Manager export** (:func:`read_opensense`), one ``MT_*_<id>.txt``
file per sensor:

* 5 header lines starting with ``//`` (``Update Rate: 100.0Hz`` gives the sampling
  rate), then tab-separated columns, CRLF line ends.  Used: ``PacketCounter``,
  ``Acc_X..Z`` (specific force, m/s^2, sensor frame) and ``Mat[i][j]`` (row ``i``,
  column ``j`` of the sensor-to-global orientation matrix ``R``, global ``z`` up: a
  vector ``v_s`` in the sensor frame is ``R @ v_s`` in the global frame).  The columns
  are written column-major (``Mat[1][1], Mat[2][1], Mat[3][1], Mat[1][2], ...``); they
  are read by name.  The 13 other columns (``SampleTimeFine``, UTC fields) are empty
  and ignored.  There is **no gyroscope** column.
* The sensors are aligned on ``PacketCounter``: the counter is unwrapped (it wraps
  from 65535 to 0, :data:`XSENS_COUNTER_MODULUS`), the files are cut to the counter
  range common to all of them (inner join), and dropped packets (missing counter
  values, or rows whose data fields are empty) are counted per sensor.  Gaps of at
  most :data:`MAX_INTERPOLATED_GAP_SAMPLES` samples are filled (accelerometer linearly,
  orientation by spherical linear interpolation) and flagged in
  :attr:`RealRecording.interpolated`; a longer gap is refused with :class:`ReaderError`
  (split the export there, or fill it upstream).  :attr:`RealRecording.packets`
  reports counters, gaps and trimmed samples per sensor.
* Angular velocity in the sensor frame is **derived** from consecutive orientations,
  :func:`angular_velocity_from_orientation` (central difference of the rotation
  logarithm, ``omega_k = log(R_{k-1}^T R_{k+1}) / (2 dt)``), so it is aligned with the
  samples.  It differentiates the Xsens filter's output, so it carries the filter's
  smoothing (it is ~0 at rest; feet peak near 8 rad/s in this walk).
* The global vertical seen from sensor ``k`` at sample ``n`` is
  ``R[n].T @ [0, 0, 1] = R[n, 2, :]`` (:func:`global_up_in_sensor`); at rest it agrees
  with the accelerometer's direction within 0.5 deg on the example data.

**gaitmap example** (:func:`read_gaitmap`, :func:`read_gaitmap_mocap`,
:func:`read_gaitmap_stride_events`): two foot-mounted NilsPod IMUs at 204.8 Hz, CSV with
two header rows (``sensor``: ``left_sensor``/``right_sensor``; ``axis``: ``acc_x`` ...
``gyr_z``) and an index column of sample numbers.  ``imu_sample_not_rotated.csv`` is the
device frame (columns grouped per sensor), ``imu_sample.csv`` the same samples rotated
into gaitmap's foot sensor frame (x to the toes, y to the left, z up; columns
interleaved).  acc m/s^2, gyr deg/s (converted to rad/s here).  The motion capture
(``mocap_sample.csv``, markers ``L_/R_`` ``TOE``, ``FCC``, ``FM5``, x/y/z in mm at 100 Hz,
first header cells empty) is returned in metres; the stride events are IMU sample
numbers at 204.8 Hz (they were converted from 100 Hz motion capture and rounded).

**Mobilise-D / mobgap example** (:func:`read_mobgap`, :func:`mobgap_files`): one
lower-back IMU at 100 Hz, columns ``samples`` (sample number), ``acc_x..z`` in g and
``gyr_x..z`` in deg/s.

Every reader returns a :class:`RealRecording` in the project's conventions (time s,
accelerometer m/s^2 specific force, gyroscope rad/s, sensor frame as recorded) with a
``sensors`` table in the ``sensors.csv`` layout; :func:`to_study` writes one or more of
them as a study folder that :func:`analysis.layout.load_study` loads.

``right_axis`` (the sensor axis roughly to the subject's right) and the ranges
---------------------------------------------------------------------------------
* OpenSense: nothing is documented about the mounting, so the axes were found in the
  data and are fixed in :data:`OPENSENSE_SENSORS` (tested on the data).  Quiet stance
  (first 5 s): gravity is along ``+x`` for the trunk and leg sensors (x up along the
  segment) and along ``-z`` (with 30 deg of ``y``) for the feet.  Straight walking:
  the dominant rotation axis (the medio-lateral one) is ``z`` for thighs and shanks and
  ``x`` for the feet.  Its sign follows the gait pattern (shank and thigh: the largest
  angular velocities are positive about "right", the forward swing; feet: the largest
  are negative, push-off, as in the gaitmap example).  This was confirmed without the
  derived gyroscope: zero-velocity integration of each steady stride of both feet gives
  the walking direction ``f``, and ``f x right = down`` holds for every sensor, the
  trunk sensors included (typically within 5-15 deg, at most 31 deg on the right foot
  in a steady stride; the Xsens global heading is shared by all sensors).  Result: torso, pelvis ``+y``; left femur, tibia ``+z``; right femur, tibia
  ``-z``; left foot ``+x``; right foot ``-x``.  (So the pelvis sensor's ``z`` points
  forward.)  A sensor id not in the table gets the placeholder ``+y`` with
  ``right_axis_source`` ``"placeholder: ..."`` and a note.
  Ranges: Xsens MTw Awinda, ±160 m/s^2 (16 g) and ±2000 deg/s, as given in the MTw
  Awinda user manual (Xsens document MW0502P); the export itself does not state them
  (``range_source`` says so).
* gaitmap: documented.  Foot sensor frame: y to the left for both feet, so ``-y``.
  Device frame: the fixed rotation of gaitmap's ``example_data/extract_example_data.py``
  is ``foot = M @ device`` with ``M_left = [[0,1,0],[0,0,1],[1,0,0]]`` and
  ``M_right = [[0,-1,0],[0,0,-1],[1,0,0]]`` (:data:`GAITMAP_DEVICE_TO_FOOT`, checked
  against the two files), so the device ``z`` points laterally: ``-z`` left, ``+z``
  right.  Ranges assumed: NilsPod (Bosch BMI160) full scale ±16 g (the accelerometer
  peaks at 16.1 g, i.e. at this full scale) and ±2000 deg/s.
* mobgap: documented in mobgap's ``docs/guides/coordinate_system.md`` (McRoberts
  DynaPort MM+ worn correctly: x up, y to the right, z forward): ``+y``.  Ranges
  assumed ±8 g and ±2000 deg/s (the MM+ as used in Mobilise-D; not stated in the files).
"""

from __future__ import annotations

import json
import os
import re
import shutil
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

import numpy as np
import pandas as pd
from scipy.spatial.transform import Rotation, Slerp

from analysis.frames import (
    ACC_UNIT_TO_M_S2,
    GYR_UNIT_TO_RAD_S,
    SENSOR_AXES,
    STANDARD_GRAVITY_M_S2,
)
from analysis.layout import (
    CHANNELS,
    RECORDINGS_FILE,
    SENSOR_COLUMNS,
    SENSORS_FILE,
    SUBJECTS_FILE,
    TIME_COLUMN,
    StudyError,
    load_study,
    write_recording,
    write_table,
)
from analysis.paths import ROOT, SHARED_DATASETS

__all__ = [
    "GAITMAP_DEVICE_TO_FOOT",
    "GAITMAP_FOLDER",
    "GAITMAP_SAMPLING_RATE_HZ",
    "GAITMAP_MOCAP_SAMPLING_RATE_HZ",
    "MAX_INTERPOLATED_GAP_SAMPLES",
    "MOBGAP_FOLDER",
    "MOBGAP_SAMPLING_RATE_HZ",
    "OPENSENSE_FOLDER",
    "OPENSENSE_SENSORS",
    "PROVENANCE_FILE",
    "XSENS_COUNTER_MODULUS",
    "ReaderError",
    "RealRecording",
    "SensorInfo",
    "angular_velocity_from_orientation",
    "available",
    "global_up_in_sensor",
    "mobgap_files",
    "read_gaitmap",
    "read_gaitmap_mocap",
    "read_gaitmap_stride_events",
    "read_mobgap",
    "read_opensense",
    "to_study",
]

#: The OpenSense example data (8 Xsens MTw, 100 Hz).
OPENSENSE_FOLDER: Path = SHARED_DATASETS / "opensense_example"
#: The gaitmap example data (2 foot IMUs at 204.8 Hz, motion capture, stride events).
GAITMAP_FOLDER: Path = SHARED_DATASETS / "gaitmap_example"
#: The mobgap example data (one lower-back IMU at 100 Hz per file).
MOBGAP_FOLDER: Path = SHARED_DATASETS / "mobgap_example"

#: Xsens ``PacketCounter`` is 16 bit: it wraps from 65535 to 0.
XSENS_COUNTER_MODULUS: int = 65536
#: Longest run of dropped packets (samples) that :func:`read_opensense` interpolates.
MAX_INTERPOLATED_GAP_SAMPLES: int = 3
#: gaitmap example IMU sampling rate, Hz (gaitmap ``example_data/extract_example_data.py``).
GAITMAP_SAMPLING_RATE_HZ: float = 204.8
#: gaitmap example motion-capture sampling rate, Hz.
GAITMAP_MOCAP_SAMPLING_RATE_HZ: float = 100.0
#: mobgap example sampling rate, Hz.
MOBGAP_SAMPLING_RATE_HZ: float = 100.0
#: Provenance written by :func:`to_study` beside the three tables (not read by the loader).
PROVENANCE_FILE: str = "provenance.json"

_XSENS_HEADER_LINES = 5
_XSENS_FIRST_DATA_LINE = _XSENS_HEADER_LINES + 2  # 1-based file line of data row 0
_XSENS_ACC = ("Acc_X", "Acc_Y", "Acc_Z")
_XSENS_MAT = tuple(f"Mat[{i}][{j}]" for i in (1, 2, 3) for j in (1, 2, 3))  # row-major
_ORTHONORMAL_TOLERANCE = 1e-3
_IMU_CHANNELS = CHANNELS  # acc_x, acc_y, acc_z, gyr_x, gyr_y, gyr_z
_SAFE_NAME = re.compile(r"[^A-Za-z0-9_-]+")


class ReaderError(ValueError):
    """A file does not have the expected format; the message names the file and the problem."""


# --------------------------------------------------------------------------------------
# Sensor metadata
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


_OPENSENSE_AXIS_SOURCE = (
    "from the data (see analysis.real.readers): gravity axis at quiet stance, dominant "
    "rotation axis in straight walking, sign from the gait pattern, confirmed by "
    "zero-velocity stride integration"
)

#: The OpenSense example's sensors: Xsens id -> segment (the shared README's table) and
#: the right axis found in the data (module docstring).
OPENSENSE_SENSORS: Mapping[str, SensorInfo] = MappingProxyType(
    {
        "00B42268": SensorInfo("chest", "none", "torso", "+y", _OPENSENSE_AXIS_SOURCE),
        "00B42279": SensorInfo("waist", "none", "pelvis", "+y", _OPENSENSE_AXIS_SOURCE),
        "00B4227C": SensorInfo("thigh", "right", "right femur", "-z", _OPENSENSE_AXIS_SOURCE),
        "00B4227D": SensorInfo("shank", "right", "right tibia", "-z", _OPENSENSE_AXIS_SOURCE),
        "00B421EE": SensorInfo("thigh", "left", "left femur", "+z", _OPENSENSE_AXIS_SOURCE),
        "00B421ED": SensorInfo("shank", "left", "left tibia", "+z", _OPENSENSE_AXIS_SOURCE),
        "00B421EF": SensorInfo("foot", "right", "right foot", "-x", _OPENSENSE_AXIS_SOURCE),
        "00B421E6": SensorInfo("foot", "left", "left foot", "+x", _OPENSENSE_AXIS_SOURCE),
    }
)

_XSENS_DEVICE = "Xsens MTw Awinda"
_XSENS_RANGES = (16.0, 2000.0)
_XSENS_RANGE_SOURCE = (
    "Xsens MTw Awinda user manual (document MW0502P): accelerometer ±160 m/s^2, "
    "gyroscope ±2000 deg/s; not stated in the export"
)

#: gaitmap example: device frame -> gaitmap foot sensor frame, ``foot = M @ device``
#: (the fixed rotation of gaitmap ``example_data/extract_example_data.py``).
GAITMAP_DEVICE_TO_FOOT: Mapping[str, np.ndarray] = MappingProxyType(
    {
        "left_sensor": np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]),
        "right_sensor": np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]]),
    }
)
for _matrix in GAITMAP_DEVICE_TO_FOOT.values():
    _matrix.setflags(write=False)

_GAITMAP_SENSORS = ("left_sensor", "right_sensor")
_GAITMAP_DEVICE = "NilsPod (Bosch BMI160)"
_GAITMAP_RANGES = (16.0, 2000.0)
_GAITMAP_RANGE_SOURCE = (
    "assumed: NilsPod BMI160 full scale ±16 g (the data peaks at 16.1 g) and "
    "±2000 deg/s; not stated in the files"
)
_GAITMAP_FILES = {False: "imu_sample_not_rotated.csv", True: "imu_sample.csv"}
_GAITMAP_MOCAP_FILE = "mocap_sample.csv"
_GAITMAP_EVENTS_FILE = "stride_events_sample.csv"
_GAITMAP_EVENT_COLUMNS = ("start", "end", "ic", "tc", "min_vel", "pre_ic")
_GAITMAP_MARKERS = ("TOE", "FCC", "FM5")

_MOBGAP_SENSOR = "lower_back"
_MOBGAP_DEVICE = "McRoberts DynaPort MM+ (Mobilise-D lower-back unit)"
_MOBGAP_RANGES = (8.0, 2000.0)
_MOBGAP_RANGE_SOURCE = "assumed: DynaPort MM+ ±8 g and ±2000 deg/s; not stated in the files"
_MOBGAP_AXIS_SOURCE = (
    "documented: mobgap docs/guides/coordinate_system.md (sensor frame x up, y right, "
    "z forward)"
)


# --------------------------------------------------------------------------------------
# The recording
# --------------------------------------------------------------------------------------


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


def _frozen(array: np.ndarray, dtype=np.float64) -> np.ndarray:
    out = np.ascontiguousarray(array, dtype=dtype).copy()
    out.setflags(write=False)
    return out


def _sensor_table(
    rows: Sequence[tuple[str, SensorInfo]],
    *,
    set_name: str,
    device: str,
    ranges: tuple[float, float],
    range_source: str,
    gyr_source: str,
) -> pd.DataFrame:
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


# --------------------------------------------------------------------------------------
# Orientation helpers
# --------------------------------------------------------------------------------------


def angular_velocity_from_orientation(orientation: np.ndarray, dt_s: float) -> np.ndarray:
    """Angular velocity in the sensor frame from sensor-to-global rotation matrices.

    With ``R`` mapping sensor to global, ``dR/dt = R [omega]_x`` (``omega`` in the
    sensor frame), so ``omega_k ~= log(R_{k-1}^T R_{k+1}) / (2 dt)`` (central
    difference, aligned with sample ``k``); the first and last samples use the one-sided
    ``log(R_0^T R_1) / dt`` and ``log(R_{N-2}^T R_{N-1}) / dt``.  ``log`` is the rotation
    vector (axis times angle), exact for any rotation below 180 deg between the two
    samples (at 100 Hz, below 157 rad/s).

    Parameters
    ----------
    orientation
        Shape (N, 3, 3), N >= 2, sensor-to-global rotation matrices.
    dt_s
        Sample interval, s.

    Returns
    -------
    numpy.ndarray
        Shape (N, 3), rad/s, sensor frame.
    """
    matrices = np.asarray(orientation, dtype=float)
    if matrices.ndim != 3 or matrices.shape[1:] != (3, 3) or matrices.shape[0] < 2:
        raise ValueError(f"orientation must have shape (N >= 2, 3, 3), not {matrices.shape}")
    n = matrices.shape[0]
    omega = np.empty((n, 3))
    if n > 2:
        relative = np.einsum("kji,kjl->kil", matrices[:-2], matrices[2:])
        omega[1:-1] = Rotation.from_matrix(relative).as_rotvec() / (2.0 * dt_s)
    ends = np.einsum("kji,kjl->kil", matrices[[0, -2]], matrices[[1, -1]])
    omega[[0, -1]] = Rotation.from_matrix(ends).as_rotvec() / dt_s
    return omega


def global_up_in_sensor(orientation: np.ndarray) -> np.ndarray:
    """The global ``z`` (up) axis in the sensor frame, ``R^T @ [0, 0, 1]``.

    Parameters
    ----------
    orientation
        Sensor-to-global rotation matrices, shape (..., 3, 3), global ``z`` up.

    Returns
    -------
    numpy.ndarray
        Shape (..., 3): the third row of each ``R``.  At rest the accelerometer
        (specific force) points the same way.
    """
    return np.asarray(orientation)[..., 2, :].copy()


# --------------------------------------------------------------------------------------
# OpenSense / Xsens
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _XsensExport:
    path: Path
    sensor_id: str
    rate_hz: float
    counter: np.ndarray  # unwrapped, int64, strictly increasing (rows with data only)
    raw_first: int
    raw_last: int
    rows: int
    wraps: int
    acc: np.ndarray  # (M, 3)
    orientation: np.ndarray  # (M, 3, 3)


def _xsens_sensor_id(path: Path) -> str:
    sensor_id = path.stem.rsplit("_", 1)[-1]
    if not re.fullmatch(r"[A-Za-z0-9_-]+", sensor_id):
        raise ReaderError(f"{path}: cannot take a sensor id from the file name ({sensor_id!r})")
    return sensor_id


def _read_xsens_export(path: Path) -> _XsensExport:
    """Read one MT Manager text export: header, counter, acc, orientation matrices."""
    try:
        with path.open("r", encoding="utf-8-sig", newline=None) as handle:
            header = [handle.readline() for _ in range(_XSENS_HEADER_LINES + 1)]
    except (OSError, UnicodeDecodeError) as exc:
        raise ReaderError(f"{path}: cannot be read as text: {exc}") from exc
    for number, line in enumerate(header[:_XSENS_HEADER_LINES], start=1):
        if not line.startswith("//"):
            raise ReaderError(
                f"{path}: bad header: line {number} is {line.rstrip()!r}; an Xsens MT "
                f"Manager export starts with {_XSENS_HEADER_LINES} '//' comment lines, "
                "then the tab-separated column names"
            )
    rate_match = re.search(r"Update Rate:\s*([0-9.]+)\s*Hz", "".join(header[:_XSENS_HEADER_LINES]))
    if rate_match is None:
        raise ReaderError(f"{path}: bad header: no '// Update Rate: <rate>Hz' line")
    rate_hz = float(rate_match.group(1))
    if not rate_hz > 0:
        raise ReaderError(f"{path}: bad header: update rate {rate_hz} Hz")
    names = [name.strip() for name in header[_XSENS_HEADER_LINES].rstrip("\r\n").split("\t")]
    required = ("PacketCounter", *_XSENS_ACC, *_XSENS_MAT)
    missing = [name for name in required if name not in names]
    if missing:
        raise ReaderError(
            f"{path}: line {_XSENS_HEADER_LINES + 1} (column names): missing column(s) "
            f"{', '.join(missing)} (needed: PacketCounter, Acc_X..Z, Mat[1][1]..Mat[3][3])"
        )
    try:
        frame = pd.read_csv(
            path,
            sep="\t",
            skiprows=_XSENS_HEADER_LINES,
            usecols=list(required),
            dtype=str,
            keep_default_na=False,
            encoding="utf-8-sig",
        )
    except (pd.errors.ParserError, ValueError, UnicodeDecodeError) as exc:
        raise ReaderError(f"{path}: cannot be read as a tab-separated table: {exc}") from exc
    if len(frame) < 2:
        raise ReaderError(f"{path}: {len(frame)} data row(s); at least 2 are needed")
    text = frame.apply(lambda column: column.str.strip())
    numbers = text.apply(pd.to_numeric, errors="coerce")
    bad_text = numbers.isna() & (text != "")
    if bad_text.to_numpy().any():
        row, col = np.argwhere(bad_text.to_numpy())[0]
        raise ReaderError(
            f"{path}: line {_XSENS_FIRST_DATA_LINE + row}, column {frame.columns[col]!r}: "
            f"{text.iat[row, col]!r} is not a number"
        )
    counter_raw = numbers["PacketCounter"].to_numpy()
    if np.isnan(counter_raw).any():
        row = int(np.flatnonzero(np.isnan(counter_raw))[0])
        raise ReaderError(
            f"{path}: line {_XSENS_FIRST_DATA_LINE + row}: empty PacketCounter"
        )
    if (counter_raw != np.round(counter_raw)).any() or (counter_raw < 0).any() or (
        counter_raw >= XSENS_COUNTER_MODULUS
    ).any():
        row = int(
            np.flatnonzero(
                (counter_raw != np.round(counter_raw))
                | (counter_raw < 0)
                | (counter_raw >= XSENS_COUNTER_MODULUS)
            )[0]
        )
        raise ReaderError(
            f"{path}: line {_XSENS_FIRST_DATA_LINE + row}: PacketCounter "
            f"{text['PacketCounter'].iat[row]!r} is not an integer in "
            f"[0, {XSENS_COUNTER_MODULUS - 1}]"
        )
    counter = counter_raw.astype(np.int64)
    steps = np.diff(counter)
    wrapped = steps < -(XSENS_COUNTER_MODULUS // 2)
    unwrapped = counter + XSENS_COUNTER_MODULUS * np.concatenate([[0], np.cumsum(wrapped)])
    bad = np.flatnonzero(np.diff(unwrapped) <= 0)
    if bad.size:
        row = int(bad[0])
        raise ReaderError(
            f"{path}: PacketCounter is not increasing (non-monotonic counter): line "
            f"{_XSENS_FIRST_DATA_LINE + row} has {counter[row]}, line "
            f"{_XSENS_FIRST_DATA_LINE + row + 1} has {counter[row + 1]} (a duplicate or "
            "out-of-order packet; only a wrap from 65535 to 0 may go down)"
        )
    data = numbers[list(required[1:])].to_numpy(dtype=float)
    has_data = ~np.isnan(data).any(axis=1)  # MT Manager leaves a lost packet's fields empty
    if has_data.sum() < 2 or not (has_data[0] and has_data[-1]):
        raise ReaderError(
            f"{path}: the first and last rows must hold data (and at least 2 rows); "
            f"{int((~has_data).sum())} row(s) have empty fields"
        )
    acc = data[has_data, :3]
    orientation = data[has_data, 3:].reshape(-1, 3, 3)  # Mat[i][j] read row-major by name
    gram = np.einsum("kji,kjl->kil", orientation, orientation) - np.eye(3)
    error = np.abs(gram).max(axis=(1, 2))
    determinant = np.linalg.det(orientation)
    bad = np.flatnonzero((error > _ORTHONORMAL_TOLERANCE) | (determinant <= 0))
    if bad.size:
        row = int(np.flatnonzero(has_data)[bad[0]])
        raise ReaderError(
            f"{path}: line {_XSENS_FIRST_DATA_LINE + row}: Mat[i][j] is not a rotation "
            f"matrix (|R^T R - I| = {error[bad[0]]:.3g}, det = {determinant[bad[0]]:.3g})"
        )
    return _XsensExport(
        path=path,
        sensor_id=_xsens_sensor_id(path),
        rate_hz=rate_hz,
        counter=unwrapped[has_data],
        raw_first=int(counter[0]),
        raw_last=int(counter[-1]),
        rows=len(frame),
        wraps=int(wrapped.sum()),
        acc=acc,
        orientation=orientation,
    )


def _gap_runs(present: np.ndarray) -> list[tuple[int, int]]:
    """(start index, length) of the runs of False in a bool array."""
    missing = np.concatenate([[False], ~present, [False]]).astype(np.int8)
    edges = np.diff(missing)
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1)
    return [(int(s), int(e - s)) for s, e in zip(starts, ends)]


def read_opensense(
    folder: str | Path = OPENSENSE_FOLDER,
    *,
    sensors: Mapping[str, SensorInfo] | None = None,
    max_gap_samples: int = MAX_INTERPOLATED_GAP_SAMPLES,
    name: str = "opensense_walk",
    subject_id: str = "opensense",
    test: str = "stance_walk",
) -> RealRecording:
    """Read an Xsens MT Manager export (one ``MT_*.txt`` per sensor), aligned on the counter.

    Parameters
    ----------
    folder
        Folder holding the ``MT_*_<sensor id>.txt`` files (default: the OpenSense
        example).  Files are read-only.
    sensors
        Sensor id -> :class:`SensorInfo`; default :data:`OPENSENSE_SENSORS`.  Sensors not
        in it get segment ``unknown``, side ``none`` and a placeholder ``right_axis``
        (``+y``), said in ``right_axis_source`` and :attr:`RealRecording.notes`.
    max_gap_samples
        Longest run of dropped packets (inside the common counter range) that is
        interpolated; a longer one raises :class:`ReaderError`.
    name, subject_id, test
        Stored in the recording (defaults for :func:`to_study`).

    Returns
    -------
    RealRecording
        ``time_s`` from 0 at the first common counter; ``acc`` as exported; ``gyr``
        derived from ``orientation`` (:func:`angular_velocity_from_orientation`);
        ``orientation`` sensor-to-global (z up); ``interpolated`` and ``packets``.

    Raises
    ------
    ReaderError
        No ``MT_*.txt`` file; a bad header (missing ``//`` lines, update rate or
        columns); non-numeric values; a counter that is not increasing (other than the
        wrap at 65536); a matrix that is not a rotation; files with different update
        rates; no common counter range; a gap longer than ``max_gap_samples``.
    """
    folder = Path(folder)
    paths = sorted(folder.glob("MT_*.txt"))
    if not paths:
        raise ReaderError(f"{folder}: no Xsens export (MT_*.txt) found")
    table = OPENSENSE_SENSORS if sensors is None else sensors
    exports = [_read_xsens_export(path) for path in paths]
    ids = [export.sensor_id for export in exports]
    duplicated = sorted({sensor_id for sensor_id in ids if ids.count(sensor_id) > 1})
    if duplicated:
        raise ReaderError(f"{folder}: several files for sensor(s) {', '.join(duplicated)}")
    rates = {export.rate_hz for export in exports}
    if len(rates) != 1:
        raise ReaderError(
            f"{folder}: the files have different update rates: "
            + ", ".join(f"{e.path.name} {e.rate_hz:g} Hz" for e in exports)
        )
    rate_hz = rates.pop()
    notes: list[str] = []

    # Align the unwrapped counters of all files on the first file (same wrap epoch).
    reference = exports[0].counter[0]
    counters = {}
    for export in exports:
        shift = int(round((reference - export.counter[0]) / XSENS_COUNTER_MODULUS))
        counters[export.sensor_id] = export.counter + shift * XSENS_COUNTER_MODULUS
    first = max(int(c[0]) for c in counters.values())
    last = min(int(c[-1]) for c in counters.values())
    if first > last:
        raise ReaderError(
            f"{folder}: the files share no PacketCounter range: "
            + ", ".join(
                f"{e.path.name} {e.raw_first}..{e.raw_last}" for e in exports
            )
        )
    common = np.arange(first, last + 1)
    time_s = (common - first) / rate_hz

    acc: dict[str, np.ndarray] = {}
    gyr: dict[str, np.ndarray] = {}
    orientation: dict[str, np.ndarray] = {}
    interpolated: dict[str, np.ndarray] = {}
    report = []
    rows = []
    for export in exports:
        sensor_id = export.sensor_id
        counter = counters[sensor_id]
        present_full = np.zeros(int(counter[-1] - counter[0] + 1), dtype=bool)
        present_full[counter - counter[0]] = True
        missing_total = int((~present_full).sum())
        present = np.isin(common, counter)
        runs = _gap_runs(present)
        too_long = [(start, length) for start, length in runs if length > max_gap_samples]
        if too_long:
            start, length = too_long[0]
            raise ReaderError(
                f"{export.path}: {length} consecutive dropped packet(s) (missing "
                f"PacketCounter {(common[start]) % XSENS_COUNTER_MODULUS}.."
                f"{(common[start + length - 1]) % XSENS_COUNTER_MODULUS}, t = "
                f"{time_s[start]:.2f} s), longer than max_gap_samples={max_gap_samples}: "
                f"{len(too_long)} such gap(s); split the recording at the gap or fill it "
                "upstream"
            )
        if present.all():
            keep = np.searchsorted(counter, common)
            values_acc = export.acc[keep]
            values_rot = export.orientation[keep]
        else:  # linear / slerp between the neighbouring packets, exact elsewhere
            values_acc = np.column_stack(
                [np.interp(common, counter, export.acc[:, axis]) for axis in range(3)]
            )
            slerp = Slerp(counter.astype(float), Rotation.from_matrix(export.orientation))
            values_rot = slerp(common.astype(float)).as_matrix()
            keep = np.searchsorted(counter, common[present])
            values_rot[present] = export.orientation[keep]
        n_interp = int((~present).sum())
        if n_interp:
            at = ", ".join(
                f"{common[s] % XSENS_COUNTER_MODULUS}"
                + (f"..{common[s + n - 1] % XSENS_COUNTER_MODULUS}" if n > 1 else "")
                for s, n in runs
            )
            notes.append(
                f"sensor {sensor_id}: {n_interp} dropped packet(s) in the common range "
                f"interpolated (acc linear, orientation slerp; gaps of at most "
                f"{max_gap_samples} samples) at PacketCounter {at}; flagged in "
                "`interpolated`"
            )
        acc[sensor_id] = _frozen(values_acc)
        orientation[sensor_id] = _frozen(values_rot)
        gyr[sensor_id] = _frozen(angular_velocity_from_orientation(values_rot, 1.0 / rate_hz))
        interpolated[sensor_id] = _frozen(~present, dtype=bool)
        report.append(
            {
                "sensor_id": sensor_id,
                "file": export.path.name,
                "rows": export.rows,
                "first_counter": export.raw_first,
                "last_counter": export.raw_last,
                "counter_wraps": export.wraps,
                "missing_packets": missing_total,
                "longest_gap": max([length for _, length in _gap_runs(present_full)], default=0),
                "interpolated_samples": n_interp,
                "trimmed_start": int(first - counter[0]),
                "trimmed_end": int(counter[-1] - last),
            }
        )
        info = table.get(sensor_id)
        if info is None:
            info = SensorInfo(
                "unknown",
                "none",
                "unknown",
                "+y",
                "placeholder: mounting unknown, set right_axis before calibrating",
            )
            notes.append(
                f"sensor {sensor_id}: not in the sensor table; segment 'unknown' and "
                "right_axis '+y' are placeholders"
            )
        rows.append((sensor_id, info))

    packets = pd.DataFrame.from_records(report)
    trimmed = packets[(packets["trimmed_start"] > 0) | (packets["trimmed_end"] > 0)]
    notes.insert(
        0,
        f"{len(exports)} sensors aligned on PacketCounter {first % XSENS_COUNTER_MODULUS}.."
        f"{last % XSENS_COUNTER_MODULUS} ({common.size} samples at {rate_hz:g} Hz, the "
        "range common to all files)"
        + (
            "; trimmed (start/end samples): "
            + ", ".join(
                f"{r.sensor_id} {r.trimmed_start}/{r.trimmed_end}" for r in trimmed.itertuples()
            )
            if len(trimmed)
            else ""
        ),
    )
    if (packets["counter_wraps"] > 0).any():
        notes.append("PacketCounter wrapped from 65535 to 0 and was unwrapped")
    notes.append(
        "gyr is derived, not measured: omega_k = log(R_{k-1}^T R_{k+1}) / (2 dt) from the "
        "exported sensor-to-global orientation matrices (one-sided at the ends); the "
        "export has no gyroscope column"
    )
    notes.append(f"acc_range_g / gyr_range_dps: {_XSENS_RANGE_SOURCE}")
    sensors_table = _sensor_table(
        rows,
        set_name="opensense",
        device=_XSENS_DEVICE,
        ranges=_XSENS_RANGES,
        range_source=_XSENS_RANGE_SOURCE,
        gyr_source="derived from the orientation matrices (not measured)",
    )
    return RealRecording(
        name=name,
        source=f"{folder} (Xsens MT Manager export; OpenSense example data)",
        sampling_rate_hz=rate_hz,
        time_s=_frozen(time_s),
        acc=acc,
        gyr=gyr,
        orientation=orientation,
        sensors=sensors_table,
        subject_id=subject_id,
        test=test,
        notes=tuple(notes),
        interpolated=interpolated,
        packets=packets,
    )


# --------------------------------------------------------------------------------------
# gaitmap
# --------------------------------------------------------------------------------------


def _read_two_row_header_csv(path: Path, what: str) -> pd.DataFrame:
    if not path.is_file():
        raise ReaderError(f"{path}: file not found ({what})")
    try:
        frame = pd.read_csv(path, header=[0, 1], index_col=0)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, ValueError, UnicodeDecodeError) as exc:
        raise ReaderError(f"{path}: cannot be read as CSV with two header rows: {exc}") from exc
    if not isinstance(frame.columns, pd.MultiIndex) or frame.columns.nlevels != 2:
        raise ReaderError(f"{path}: bad header: expected two header rows ({what})")
    frame.columns = pd.MultiIndex.from_tuples(
        [(str(a).strip(), str(b).strip()) for a, b in frame.columns]
    )
    if len(frame) < 2:
        raise ReaderError(f"{path}: {len(frame)} data row(s); at least 2 are needed")
    return frame


def _numeric_block(frame: pd.DataFrame, columns: list, path: Path, allow_nan: bool) -> np.ndarray:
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


def _time_from_index(index: pd.Index, rate_hz: float, path: Path) -> np.ndarray:
    """Sample numbers (integers, step 1) -> ``n / rate``; otherwise seconds, checked."""
    values = pd.to_numeric(pd.Series(index), errors="coerce").to_numpy(dtype=float)
    if np.isnan(values).any():
        raise ReaderError(f"{path}: the index (first) column is not numeric")
    steps = np.diff(values)
    if (steps <= 0).any():
        row = int(np.flatnonzero(steps <= 0)[0]) + 1
        raise ReaderError(
            f"{path}: the index (first) column is not increasing at data row {row + 1}"
        )
    if np.allclose(values, np.round(values)) and np.all(np.round(steps) == 1):
        return values / rate_hz
    step = float(np.median(steps))
    if abs(step * rate_hz - 1.0) > 0.02:
        raise ReaderError(
            f"{path}: the index column is neither sample numbers nor seconds at "
            f"{rate_hz:g} Hz (median step {step:.6g})"
        )
    return values


def read_gaitmap(folder: str | Path = GAITMAP_FOLDER, *, rotated: bool = False) -> RealRecording:
    """Read the gaitmap example IMU data (two foot sensors, 204.8 Hz).

    Parameters
    ----------
    folder
        The gaitmap example folder, or one IMU CSV file in its format (two header rows
        ``sensor`` / ``axis``, sensors ``left_sensor`` and ``right_sensor``, an index
        column of sample numbers or seconds).
    rotated
        ``False``: ``imu_sample_not_rotated.csv``, the device frame (``right_axis``
        ``-z`` left, ``+z`` right).  ``True``: ``imu_sample.csv``, gaitmap's foot sensor
        frame (x to the toes, y left, z up: ``right_axis`` ``-y``).  For a file path it
        says which frame the file is in.

    Returns
    -------
    RealRecording
        acc in m/s^2 as in the file, gyr converted from deg/s to rad/s, ``time_s`` =
        sample number / 204.8 (so the stride events' sample numbers index it).

    Raises
    ------
    ReaderError
        Missing file, bad header (not two header rows, missing sensor/axis columns),
        non-numeric or missing values, an index that is not increasing.
    """
    folder = Path(folder)
    path = folder / _GAITMAP_FILES[bool(rotated)] if folder.is_dir() else folder
    frame = _read_two_row_header_csv(path, "gaitmap IMU data: rows 'sensor' and 'axis'")
    missing = [
        f"{sensor}/{channel}"
        for sensor in _GAITMAP_SENSORS
        for channel in _IMU_CHANNELS
        if (sensor, channel) not in frame.columns
    ]
    if missing:
        raise ReaderError(
            f"{path}: bad header: missing column(s) {', '.join(missing)} (two header rows "
            "expected: sensor left_sensor/right_sensor, axis acc_x..gyr_z)"
        )
    time_s = _time_from_index(frame.index, GAITMAP_SAMPLING_RATE_HZ, path)
    acc, gyr, rows = {}, {}, []
    for sensor in _GAITMAP_SENSORS:
        values = _numeric_block(frame, [(sensor, c) for c in _IMU_CHANNELS], path, allow_nan=False)
        acc[sensor] = _frozen(values[:, :3] * ACC_UNIT_TO_M_S2["m/s^2"])
        gyr[sensor] = _frozen(values[:, 3:] * GYR_UNIT_TO_RAD_S["deg/s"])
        side = sensor.split("_")[0]
        if rotated:
            right, source = "-y", "documented: gaitmap foot sensor frame (x to the toes, y left, z up)"
        else:
            right = "-z" if side == "left" else "+z"
            source = (
                "documented: gaitmap foot frame (y left) through the fixed device-to-foot "
                "rotation of gaitmap example_data/extract_example_data.py "
                "(GAITMAP_DEVICE_TO_FOOT)"
            )
        placement = f"{side} foot (lateral side of the shoe)"
        rows.append((sensor, SensorInfo("foot", side, placement, right, source)))
    frame_text = "gaitmap foot sensor frame" if rotated else "device frame (not rotated)"
    notes = (
        f"{path.name}: {len(time_s)} samples at {GAITMAP_SAMPLING_RATE_HZ:g} Hz, {frame_text}",
        "gyr converted from deg/s to rad/s; acc already in m/s^2",
        "time_s = sample number / 204.8 Hz (the stride events index these samples)",
        f"acc_range_g / gyr_range_dps: {_GAITMAP_RANGE_SOURCE}",
    )
    return RealRecording(
        name="gaitmap_walk" + ("_rotated" if rotated else ""),
        source=f"{path} (gaitmap example data, mad-lab-fau/gaitmap example_data)",
        sampling_rate_hz=GAITMAP_SAMPLING_RATE_HZ,
        time_s=_frozen(time_s),
        acc=acc,
        gyr=gyr,
        orientation=None,
        sensors=_sensor_table(
            rows,
            set_name="gaitmap_" + ("foot_frame" if rotated else "device_frame"),
            device=_GAITMAP_DEVICE,
            ranges=_GAITMAP_RANGES,
            range_source=_GAITMAP_RANGE_SOURCE,
            gyr_source="measured",
        ),
        subject_id="gaitmap",
        test="walk",
        notes=notes,
        interpolated={
            s: _frozen(np.zeros(len(time_s), dtype=bool), dtype=bool) for s in _GAITMAP_SENSORS
        },
    )


def read_gaitmap_mocap(folder: str | Path = GAITMAP_FOLDER) -> pd.DataFrame:
    """Read the gaitmap example motion capture (``mocap_sample.csv``) in metres, tidy.

    The file has two header rows (marker ``L_TOE`` ...; axis ``x``, ``y``, ``z``; the
    first cell of each empty), an index column of frame numbers, 100 Hz, millimetres,
    synchronised with the IMU data (same start, same duration).  Axes are the
    laboratory frame as exported: ``z`` vertical up (marker heights 3-28 cm), ``x``
    along the 20 m walkway.

    Parameters
    ----------
    folder
        The gaitmap example folder, or the CSV file itself.

    Returns
    -------
    pandas.DataFrame
        One row per frame and marker: ``sample`` (int, frame number at 100 Hz),
        ``time_s`` (s), ``foot`` (``left``/``right``), ``marker`` (``TOE`` toe,
        ``FCC`` calcaneus (heel), ``FM5`` fifth metatarsal head), ``x_m``, ``y_m``,
        ``z_m`` (m; NaN where the marker was not seen).  Sorted by foot, marker, sample.

    Raises
    ------
    ReaderError
        Missing file, bad header (markers not ``L_``/``R_`` + name, axes not x/y/z),
        non-numeric values.
    """
    folder = Path(folder)
    path = folder / _GAITMAP_MOCAP_FILE if folder.is_dir() else folder
    frame = _read_two_row_header_csv(path, "gaitmap motion capture: rows marker and axis")
    markers = sorted({marker for marker, _ in frame.columns})
    bad = [m for m in markers if not re.fullmatch(r"[LR]_[A-Za-z0-9]+", m)]
    axes_missing = [f"{m}/{a}" for m in markers for a in "xyz" if (m, a) not in frame.columns]
    extra = [f"{m}/{a}" for m, a in frame.columns if a not in ("x", "y", "z")]
    if bad or axes_missing or extra or not markers:
        raise ReaderError(
            f"{path}: bad header: expected two header rows, markers 'L_<name>'/'R_<name>' "
            f"and axes x, y, z (problems: {', '.join(bad + axes_missing + extra) or 'no markers'})"
        )
    sample = pd.to_numeric(pd.Series(frame.index), errors="coerce").to_numpy(dtype=float)
    if (
        np.isnan(sample).any()
        or not np.allclose(sample, np.round(sample))
        or (np.diff(sample) <= 0).any()
    ):
        raise ReaderError(f"{path}: the index column must hold increasing frame numbers")
    parts = []
    for marker in markers:
        values = _numeric_block(frame, [(marker, a) for a in "xyz"], path, allow_nan=True) / 1000.0
        side, name = marker.split("_", 1)
        parts.append(
            pd.DataFrame(
                {
                    "sample": sample.astype(np.int64),
                    "time_s": sample / GAITMAP_MOCAP_SAMPLING_RATE_HZ,
                    "foot": "left" if side == "L" else "right",
                    "marker": name,
                    "x_m": values[:, 0],
                    "y_m": values[:, 1],
                    "z_m": values[:, 2],
                }
            )
        )
    out = pd.concat(parts, ignore_index=True)
    return out.sort_values(["foot", "marker", "sample"], kind="stable").reset_index(drop=True)


def read_gaitmap_stride_events(folder: str | Path = GAITMAP_FOLDER) -> pd.DataFrame:
    """Read the gaitmap example stride events (``stride_events_sample.csv``).

    Each row is one stride of one foot, from mid-stance (the minimum of the foot's
    velocity) to the next mid-stance.  Sample numbers are those of the IMU data at
    204.8 Hz (gaitmap converted them from 100 Hz motion capture and rounded).

    Parameters
    ----------
    folder
        The gaitmap example folder, or the CSV file itself.

    Returns
    -------
    pandas.DataFrame
        ``s_id`` (stride id), ``foot`` (``left``/``right``), and as int64 IMU sample
        numbers: ``start``, ``end`` (stride borders), ``ic`` (initial contact in the
        stride), ``tc`` (terminal contact, toe-off), ``min_vel`` (= ``start``),
        ``pre_ic`` (the initial contact before ``start``); then the same in seconds
        (``start_s`` ... ``pre_ic_s`` = sample / 204.8).

    Raises
    ------
    ReaderError
        Missing file or columns, non-integer sample numbers, unknown foot, a stride
        with ``end <= start``.
    """
    folder = Path(folder)
    path = folder / _GAITMAP_EVENTS_FILE if folder.is_dir() else folder
    if not path.is_file():
        raise ReaderError(f"{path}: file not found (gaitmap stride events)")
    try:
        frame = pd.read_csv(path)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise ReaderError(f"{path}: cannot be read as CSV: {exc}") from exc
    frame.columns = [str(c).strip() for c in frame.columns]
    required = ("s_id", "foot", *_GAITMAP_EVENT_COLUMNS)
    missing = [c for c in required if c not in frame.columns]
    if missing:
        raise ReaderError(
            f"{path}: missing column(s) {', '.join(missing)} (needed: {', '.join(required)})"
        )
    out = pd.DataFrame({"s_id": pd.to_numeric(frame["s_id"], errors="coerce")})
    out["foot"] = frame["foot"].astype(str).str.strip().str.lower()
    bad_foot = ~out["foot"].isin(["left", "right"])
    if bad_foot.any():
        row = int(np.flatnonzero(bad_foot.to_numpy())[0])
        raise ReaderError(
            f"{path}: data row {row + 1}: foot {frame['foot'].iloc[row]!r} is not left/right"
        )
    for column in ("s_id", *_GAITMAP_EVENT_COLUMNS):
        values = pd.to_numeric(frame[column], errors="coerce").to_numpy(dtype=float)
        bad = np.isnan(values) | (values != np.round(values)) | (values < 0)
        if bad.any():
            row = int(np.flatnonzero(bad)[0])
            raise ReaderError(
                f"{path}: data row {row + 1}, column {column!r}: {frame[column].iloc[row]!r} "
                "is not a sample number (non-negative integer)"
            )
        out[column] = values.astype(np.int64)
    bad = np.flatnonzero((out["end"] <= out["start"]).to_numpy())
    if bad.size:
        raise ReaderError(f"{path}: data row {int(bad[0]) + 1}: stride end <= start")
    for column in _GAITMAP_EVENT_COLUMNS:
        out[f"{column}_s"] = out[column] / GAITMAP_SAMPLING_RATE_HZ
    return out


# --------------------------------------------------------------------------------------
# mobgap
# --------------------------------------------------------------------------------------


def mobgap_files(folder: str | Path = MOBGAP_FOLDER) -> list[Path]:
    """The mobgap example recordings (``*.csv``) in ``folder``, sorted by name."""
    return sorted(Path(folder).glob("*.csv"))


def read_mobgap(path: str | Path) -> RealRecording:
    """Read one mobgap example CSV (one lower-back IMU at 100 Hz).

    Parameters
    ----------
    path
        A CSV with a header line and columns ``acc_x``, ``acc_y``, ``acc_z`` (g) and
        ``gyr_x``, ``gyr_y``, ``gyr_z`` (deg/s), optionally ``samples`` (sample numbers).
        File names like ``HA_001_TimeMeasure1_Test5_Trial1.csv`` give the subject
        (``HA_001``) and test (``Test5``).

    Returns
    -------
    RealRecording
        One sensor ``lower_back`` (segment ``waist``), acc converted to m/s^2
        (x 9.80665), gyr to rad/s, ``time_s`` = sample number / 100 Hz.

    Raises
    ------
    ReaderError
        Missing file or columns, other columns, non-numeric or missing values, sample
        numbers that are not consecutive.
    """
    path = Path(path)
    if not path.is_file():
        raise ReaderError(f"{path}: file not found (mobgap example CSV)")
    try:
        frame = pd.read_csv(path)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise ReaderError(f"{path}: cannot be read as CSV: {exc}") from exc
    frame.columns = [str(c).strip() for c in frame.columns]
    missing = [c for c in _IMU_CHANNELS if c not in frame.columns]
    extra = [c for c in frame.columns if c not in (*_IMU_CHANNELS, "samples")]
    if missing or extra:
        raise ReaderError(
            f"{path}: bad header: "
            + "; ".join(
                part
                for part in (
                    f"missing column(s) {', '.join(missing)}" if missing else "",
                    f"unexpected column(s) {', '.join(extra)}" if extra else "",
                )
                if part
            )
            + " (expected samples, acc_x, acc_y, acc_z in g, gyr_x, gyr_y, gyr_z in deg/s)"
        )
    if len(frame) < 2:
        raise ReaderError(f"{path}: {len(frame)} data row(s); at least 2 are needed")
    values = _numeric_block(frame, list(_IMU_CHANNELS), path, allow_nan=False)
    if "samples" in frame.columns:
        samples = pd.to_numeric(frame["samples"], errors="coerce").to_numpy(dtype=float)
        if np.isnan(samples).any() or not np.all(np.diff(samples) == 1):
            bad = np.flatnonzero(np.isnan(samples[1:]) | (np.diff(samples) != 1))
            row = int(bad[0]) + 2 if bad.size else 1
            raise ReaderError(
                f"{path}: column 'samples' is not consecutive sample numbers (data row {row})"
            )
    else:
        samples = np.arange(len(frame), dtype=float)
    stem = path.stem
    subject = re.match(r"^([A-Za-z]+_\d+)", stem)
    test = re.search(r"(Test\d+)", stem)
    sensor = (
        _MOBGAP_SENSOR,
        SensorInfo("waist", "none", "lower back", "+y", _MOBGAP_AXIS_SOURCE),
    )
    notes = (
        f"{path.name}: {len(frame)} samples at {MOBGAP_SAMPLING_RATE_HZ:g} Hz",
        f"acc converted from g to m/s^2 (x {STANDARD_GRAVITY_M_S2}); gyr from deg/s to rad/s",
        "time_s = sample number / 100 Hz",
        f"acc_range_g / gyr_range_dps: {_MOBGAP_RANGE_SOURCE}",
    )
    return RealRecording(
        name=stem,
        source=f"{path} (mobgap example data, mobilise-d/mobgap example_data/data_csv)",
        sampling_rate_hz=MOBGAP_SAMPLING_RATE_HZ,
        time_s=_frozen(samples / MOBGAP_SAMPLING_RATE_HZ),
        acc={_MOBGAP_SENSOR: _frozen(values[:, :3] * ACC_UNIT_TO_M_S2["g"])},
        gyr={_MOBGAP_SENSOR: _frozen(values[:, 3:] * GYR_UNIT_TO_RAD_S["deg/s"])},
        orientation=None,
        sensors=_sensor_table(
            [sensor],
            set_name="mobgap",
            device=_MOBGAP_DEVICE,
            ranges=_MOBGAP_RANGES,
            range_source=_MOBGAP_RANGE_SOURCE,
            gyr_source="measured",
        ),
        subject_id=subject.group(1) if subject else stem,
        test=test.group(1) if test else "recording",
        notes=notes,
        interpolated={_MOBGAP_SENSOR: _frozen(np.zeros(len(frame), dtype=bool), dtype=bool)},
    )


# --------------------------------------------------------------------------------------
# Availability and study export
# --------------------------------------------------------------------------------------


def available(folder: str | Path = SHARED_DATASETS) -> bool:
    """True if the three example data sets are present under ``folder``.

    Checks for at least one ``opensense_example/MT_*.txt``, the gaitmap IMU, motion
    capture and stride-event files, and at least one ``mobgap_example/*.csv``.
    """
    root = Path(folder)
    gaitmap = root / "gaitmap_example"
    return bool(
        any((root / "opensense_example").glob("MT_*.txt"))
        and all(
            (gaitmap / name).is_file()
            for name in (*_GAITMAP_FILES.values(), _GAITMAP_MOCAP_FILE, _GAITMAP_EVENTS_FILE)
        )
        and any((root / "mobgap_example").glob("*.csv"))
    )


def _safe(text: str) -> str:
    return _SAFE_NAME.sub("-", str(text)).strip("-") or "x"


def _inside(path: Path, folder: Path) -> bool:
    try:
        path.relative_to(folder)
    except ValueError:
        return False
    return True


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
    if file_format not in ("parquet", "csv"):
        raise ReaderError(f"to_study: file_format must be 'parquet' or 'csv', not {file_format!r}")
    out_dir = Path(out_dir)
    target = out_dir.resolve()
    if _inside(target, ROOT.resolve()) and not allow_inside_repository:
        raise ReaderError(
            f"to_study: {out_dir} is inside the repository ({ROOT}); the shared data must not "
            "be copied into it (pass allow_inside_repository=True to do it anyway)"
        )
    if target.exists():
        if not overwrite:
            raise ReaderError(f"to_study: {out_dir} exists (pass overwrite=True to replace it)")
        if not target.is_dir() or (any(target.iterdir()) and not (target / RECORDINGS_FILE).is_file()):
            raise ReaderError(f"to_study: {out_dir} exists and is not a study folder; not replaced")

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
    subjects = _per_recording(subject_id, names, [r.subject_id for _, r in items], "subject_id")
    test_names = _per_recording(tests, names, [r.test for _, r in items], "tests")

    counts: dict[tuple[str, str], int] = {}
    index_rows, provenance = [], {"recordings": []}
    for (name, recording), subject, test in zip(items, subjects, test_names):
        repetition = counts.get((subject, test), 0) + 1
        counts[(subject, test)] = repetition
        relative = f"recordings/{_safe(subject)}_{_safe(test)}_r{repetition}.{file_format}"
        index_rows.append(
            {
                "subject_id": subject,
                "test": test,
                "repetition": repetition,
                "file": relative,
                "sampling_rate_hz": recording.sampling_rate_hz,
                "source": recording.source,
            }
        )
        provenance["recordings"].append(
            {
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
        )

    target.parent.mkdir(parents=True, exist_ok=True)
    staging = target.parent / f".{target.name}.tmp-{os.getpid()}"
    if staging.exists():
        shutil.rmtree(staging)
    try:
        staging.mkdir()
        write_table(
            staging / SUBJECTS_FILE,
            pd.DataFrame(
                {
                    "subject_id": list(dict.fromkeys(subjects)),
                    "age": "",
                    "height_cm": "",
                    "weight_kg": "",
                }
            ),
        )
        write_table(staging / SENSORS_FILE, first.sensors)
        write_table(staging / RECORDINGS_FILE, pd.DataFrame.from_records(index_rows))
        for row, (_, recording) in zip(index_rows, items):
            write_recording(staging / row["file"], recording.columns())
        (staging / PROVENANCE_FILE).write_text(
            json.dumps(provenance, indent=1, default=str) + "\n", encoding="utf-8"
        )
        try:
            load_study(staging)
        except StudyError as exc:
            raise ReaderError(f"to_study: the written study does not load: {exc}") from exc
        backup = target.parent / f".{target.name}.old-{os.getpid()}"
        if target.exists():
            target.replace(backup)
        staging.replace(target)
        if backup.exists():
            shutil.rmtree(backup)
    finally:
        if staging.exists():
            shutil.rmtree(staging)
    return out_dir
