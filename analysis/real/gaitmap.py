"""Readers of the gaitmap example: two foot IMUs, motion capture and stride events.

Format
------
:func:`read_gaitmap`, :func:`read_gaitmap_mocap`, :func:`read_gaitmap_stride_events`: two
foot-mounted NilsPod IMUs at 204.8 Hz, CSV with two header rows (``sensor``:
``left_sensor``/``right_sensor``; ``axis``: ``acc_x`` ... ``gyr_z``) and an index column
of sample numbers.  ``imu_sample_not_rotated.csv`` is the device frame (columns grouped
per sensor), ``imu_sample.csv`` the same samples rotated into gaitmap's foot sensor frame
(x to the toes, y to the left, z up; columns interleaved).  acc m/s^2, gyr deg/s
(converted to rad/s here).  The motion capture (``mocap_sample.csv``, markers ``L_/R_``
``TOE``, ``FCC``, ``FM5``, x/y/z in mm at 100 Hz, first header cells empty) is returned
in metres; the stride events are IMU sample numbers at 204.8 Hz (they were converted
from 100 Hz motion capture and rounded).

``right_axis`` and the ranges
-----------------------------
Documented.  Foot sensor frame: y to the left for both feet, so ``-y``.  Device frame:
the fixed rotation of gaitmap's ``example_data/extract_example_data.py`` is
``foot = M @ device`` with ``M_left = [[0,1,0],[0,0,1],[1,0,0]]`` and
``M_right = [[0,-1,0],[0,0,-1],[1,0,0]]`` (:data:`GAITMAP_DEVICE_TO_FOOT`, checked
against the two files), so the device ``z`` points laterally: ``-z`` left, ``+z`` right.
Ranges assumed: NilsPod (Bosch BMI160) full scale ±16 g (the accelerometer peaks at
16.1 g, i.e. at this full scale) and ±2000 deg/s.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType

import numpy as np
import pandas as pd

from analysis.errors import ReaderError
from analysis.frames import ACC_UNIT_TO_M_S2, GYR_UNIT_TO_RAD_S
from analysis.layout import CHANNELS
from analysis.paths import SHARED_DATASETS
from analysis.real.recording import RealRecording, SensorInfo, frozen, numeric_block, read_csv_table, sensor_table

__all__ = [
    "GAITMAP_DEVICE_TO_FOOT",
    "GAITMAP_EXAMPLE_FILES",
    "GAITMAP_FOLDER",
    "GAITMAP_MOCAP_SAMPLING_RATE_HZ",
    "GAITMAP_SAMPLING_RATE_HZ",
    "read_gaitmap",
    "read_gaitmap_mocap",
    "read_gaitmap_stride_events",
]

#: The gaitmap example data (2 foot IMUs at 204.8 Hz, motion capture, stride events).
GAITMAP_FOLDER: Path = SHARED_DATASETS / "gaitmap_example"
#: gaitmap example IMU sampling rate, Hz (gaitmap ``example_data/extract_example_data.py``).
GAITMAP_SAMPLING_RATE_HZ: float = 204.8
#: gaitmap example motion-capture sampling rate, Hz.
GAITMAP_MOCAP_SAMPLING_RATE_HZ: float = 100.0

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
#: The files of the gaitmap example folder: IMU (device frame, foot frame), mocap, stride events.
GAITMAP_EXAMPLE_FILES: tuple[str, ...] = (*_GAITMAP_FILES.values(), _GAITMAP_MOCAP_FILE, _GAITMAP_EVENTS_FILE)
_GAITMAP_EVENT_COLUMNS = ("start", "end", "ic", "tc", "min_vel", "pre_ic")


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
        for channel in CHANNELS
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
        values = numeric_block(frame, [(sensor, c) for c in CHANNELS], path, allow_nan=False)
        acc[sensor] = frozen(values[:, :3] * ACC_UNIT_TO_M_S2["m/s^2"])
        gyr[sensor] = frozen(values[:, 3:] * GYR_UNIT_TO_RAD_S["deg/s"])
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
        time_s=frozen(time_s),
        acc=acc,
        gyr=gyr,
        orientation=None,
        sensors=sensor_table(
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
            s: frozen(np.zeros(len(time_s), dtype=bool), dtype=bool) for s in _GAITMAP_SENSORS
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
        values = numeric_block(frame, [(marker, a) for a in "xyz"], path, allow_nan=True) / 1000.0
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
    frame = read_csv_table(path, "gaitmap stride events")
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
