"""Reader of the OpenSense example: an Xsens MT Manager export, one text file per sensor.

Format
------
:func:`read_opensense` reads one ``MT_*_<id>.txt`` file per sensor:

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
  :attr:`~analysis.real.recording.RealRecording.interpolated`; a longer gap is refused
  with :class:`~analysis.real.recording.ReaderError` (split the export there, or fill it
  upstream).  :attr:`~analysis.real.recording.RealRecording.packets` reports counters,
  gaps and trimmed samples per sensor.
* Angular velocity in the sensor frame is **derived** from consecutive orientations,
  :func:`angular_velocity_from_orientation` (central difference of the rotation
  logarithm, ``omega_k = log(R_{k-1}^T R_{k+1}) / (2 dt)``), so it is aligned with the
  samples.  It differentiates the Xsens filter's output, so it carries the filter's
  smoothing (it is ~0 at rest; feet peak near 8 rad/s in this walk).
* The global vertical seen from sensor ``k`` at sample ``n`` is
  ``R[n].T @ [0, 0, 1] = R[n, 2, :]`` (:func:`global_up_in_sensor`); at rest it agrees
  with the accelerometer's direction within 0.5 deg on the example data.

``right_axis`` (the sensor axis roughly to the subject's right) and the ranges
---------------------------------------------------------------------------------
Nothing is documented about the mounting, so the axes were found in the data and are
fixed in :data:`OPENSENSE_SENSORS` (tested on the data).  Quiet stance (first 5 s):
gravity is along ``+x`` for the trunk and leg sensors (x up along the segment) and along
``-z`` (with 30 deg of ``y``) for the feet.  Straight walking: the dominant rotation axis
(the medio-lateral one) is ``z`` for thighs and shanks and ``x`` for the feet.  Its sign
follows the gait pattern (shank and thigh: the largest angular velocities are positive
about "right", the forward swing; feet: the largest are negative, push-off, as in the
gaitmap example).  This was confirmed without the derived gyroscope: zero-velocity
integration of each steady stride of both feet gives the walking direction ``f``, and
``f x right = down`` holds for every sensor, the trunk sensors included (typically
within 5-15 deg, at most 31 deg on the right foot in a steady stride; the Xsens global
heading is shared by all sensors).  Result: torso, pelvis ``+y``; left femur, tibia
``+z``; right femur, tibia ``-z``; left foot ``+x``; right foot ``-x``.  (So the pelvis
sensor's ``z`` points forward.)  A sensor id not in the table gets the placeholder
``+y`` with ``right_axis_source`` ``"placeholder: ..."`` and a note.

Ranges: Xsens MTw Awinda, ±160 m/s^2 (16 g) and ±2000 deg/s, as given in the MTw Awinda
user manual (Xsens document MW0502P); the export itself does not state them
(``range_source`` says so).
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

import numpy as np
import pandas as pd
from scipy.spatial.transform import Rotation, Slerp

from analysis.errors import ReaderError
from analysis.method.segmentation import active_runs
from analysis.paths import SHARED_DATASETS
from analysis.real.recording import RealRecording, SensorInfo, frozen, sensor_table

__all__ = [
    "MAX_INTERPOLATED_GAP_SAMPLES",
    "OPENSENSE_FOLDER",
    "OPENSENSE_SENSORS",
    "XSENS_COUNTER_MODULUS",
    "angular_velocity_from_orientation",
    "global_up_in_sensor",
    "read_opensense",
]

#: The OpenSense example data (8 Xsens MTw, 100 Hz).
OPENSENSE_FOLDER: Path = SHARED_DATASETS / "opensense_example"
#: Xsens ``PacketCounter`` is 16 bit: it wraps from 65535 to 0.
XSENS_COUNTER_MODULUS: int = 65536
#: Longest run of dropped packets (samples) that :func:`read_opensense` interpolates.
MAX_INTERPOLATED_GAP_SAMPLES: int = 3

_XSENS_HEADER_LINES = 5
_XSENS_FIRST_DATA_LINE = _XSENS_HEADER_LINES + 2  # 1-based file line of data row 0
_XSENS_ACC = ("Acc_X", "Acc_Y", "Acc_Z")
_XSENS_MAT = tuple(f"Mat[{i}][{j}]" for i in (1, 2, 3) for j in (1, 2, 3))  # row-major
_XSENS_COLUMNS = ("PacketCounter", *_XSENS_ACC, *_XSENS_MAT)
_ORTHONORMAL_TOLERANCE = 1e-3

_OPENSENSE_AXIS_SOURCE = (
    "from the data (see analysis.real.opensense): gravity axis at quiet stance, dominant "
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

_PLACEHOLDER = SensorInfo(
    "unknown", "none", "unknown", "+y", "placeholder: mounting unknown, set right_axis before calibrating"
)
_XSENS_DEVICE = "Xsens MTw Awinda"
_XSENS_RANGES = (16.0, 2000.0)
_XSENS_RANGE_SOURCE = (
    "Xsens MTw Awinda user manual (document MW0502P): accelerometer ±160 m/s^2, "
    "gyroscope ±2000 deg/s; not stated in the export"
)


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
# One export file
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


def _read_xsens_header(path: Path) -> float:
    """Check the 5 ``//`` lines and the column names; the update rate, Hz."""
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
    missing = [name for name in _XSENS_COLUMNS if name not in names]
    if missing:
        raise ReaderError(
            f"{path}: line {_XSENS_HEADER_LINES + 1} (column names): missing column(s) "
            f"{', '.join(missing)} (needed: PacketCounter, Acc_X..Z, Mat[1][1]..Mat[3][3])"
        )
    return rate_hz


def _read_xsens_numbers(path: Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The used columns as stripped text and as numbers (NaN where empty)."""
    try:
        frame = pd.read_csv(
            path,
            sep="\t",
            skiprows=_XSENS_HEADER_LINES,
            usecols=list(_XSENS_COLUMNS),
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
    return text, numbers


def _unwrapped_counter(
    path: Path, counter_text: pd.Series, counter_raw: np.ndarray
) -> tuple[np.ndarray, np.ndarray, int]:
    """The raw counter as int64, unwrapped (it wraps at 65536) and checked increasing; the wraps."""
    if np.isnan(counter_raw).any():
        row = int(np.flatnonzero(np.isnan(counter_raw))[0])
        raise ReaderError(f"{path}: line {_XSENS_FIRST_DATA_LINE + row}: empty PacketCounter")
    invalid = (counter_raw != np.round(counter_raw)) | (counter_raw < 0) | (counter_raw >= XSENS_COUNTER_MODULUS)
    if invalid.any():
        row = int(np.flatnonzero(invalid)[0])
        raise ReaderError(
            f"{path}: line {_XSENS_FIRST_DATA_LINE + row}: PacketCounter "
            f"{counter_text.iat[row]!r} is not an integer in "
            f"[0, {XSENS_COUNTER_MODULUS - 1}]"
        )
    counter = counter_raw.astype(np.int64)
    wrapped = np.diff(counter) < -(XSENS_COUNTER_MODULUS // 2)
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
    return counter, unwrapped, int(wrapped.sum())


def _check_rotations(path: Path, orientation: np.ndarray, rows: np.ndarray) -> None:
    """Every matrix orthonormal (to :data:`_ORTHONORMAL_TOLERANCE`) with det > 0."""
    gram = np.einsum("kji,kjl->kil", orientation, orientation) - np.eye(3)
    error = np.abs(gram).max(axis=(1, 2))
    determinant = np.linalg.det(orientation)
    bad = np.flatnonzero((error > _ORTHONORMAL_TOLERANCE) | (determinant <= 0))
    if bad.size:
        raise ReaderError(
            f"{path}: line {_XSENS_FIRST_DATA_LINE + int(rows[bad[0]])}: Mat[i][j] is not a rotation "
            f"matrix (|R^T R - I| = {error[bad[0]]:.3g}, det = {determinant[bad[0]]:.3g})"
        )


def _read_xsens_export(path: Path) -> _XsensExport:
    """Read one MT Manager text export: header, counter, acc, orientation matrices."""
    rate_hz = _read_xsens_header(path)
    text, numbers = _read_xsens_numbers(path)
    counter, unwrapped, wraps = _unwrapped_counter(path, text["PacketCounter"], numbers["PacketCounter"].to_numpy())
    data = numbers[list(_XSENS_COLUMNS[1:])].to_numpy(dtype=float)
    has_data = ~np.isnan(data).any(axis=1)  # MT Manager leaves a lost packet's fields empty
    if has_data.sum() < 2 or not (has_data[0] and has_data[-1]):
        raise ReaderError(
            f"{path}: the first and last rows must hold data (and at least 2 rows); "
            f"{int((~has_data).sum())} row(s) have empty fields"
        )
    orientation = data[has_data, 3:].reshape(-1, 3, 3)  # Mat[i][j] read row-major by name
    _check_rotations(path, orientation, np.flatnonzero(has_data))
    return _XsensExport(
        path=path,
        sensor_id=_xsens_sensor_id(path),
        rate_hz=rate_hz,
        counter=unwrapped[has_data],
        raw_first=int(counter[0]),
        raw_last=int(counter[-1]),
        rows=len(numbers),
        wraps=wraps,
        acc=data[has_data, :3],
        orientation=orientation,
    )


# --------------------------------------------------------------------------------------
# All files of a folder, aligned on the counter
# --------------------------------------------------------------------------------------


def _read_exports(folder: Path) -> tuple[list[_XsensExport], float]:
    """Every ``MT_*.txt`` export of the folder (one per sensor, one update rate)."""
    paths = sorted(folder.glob("MT_*.txt"))
    if not paths:
        raise ReaderError(f"{folder}: no Xsens export (MT_*.txt) found")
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
    return exports, rates.pop()


def _aligned_counters(exports: Sequence[_XsensExport], folder: Path) -> tuple[dict[str, np.ndarray], int, int]:
    """The unwrapped counters of all files in the wrap epoch of the first; the common range."""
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
            + ", ".join(f"{e.path.name} {e.raw_first}..{e.raw_last}" for e in exports)
        )
    return counters, first, last


def _counter_text(common: np.ndarray, start: int, stop: int) -> str:
    """The raw counter values of ``common[start:stop]`` (``a..b``, or ``a`` for one)."""
    text = f"{common[start] % XSENS_COUNTER_MODULUS}"
    return text + (f"..{common[stop - 1] % XSENS_COUNTER_MODULUS}" if stop - start > 1 else "")


@dataclass(frozen=True)
class _Resampled:
    acc: np.ndarray  # (N, 3) on the common counter range
    orientation: np.ndarray  # (N, 3, 3)
    present: np.ndarray  # (N,) bool: the packet was in the file
    gaps: np.ndarray  # (k, 2) [start, stop) runs of dropped packets


def _resample(
    export: _XsensExport, counter: np.ndarray, common: np.ndarray, time_s: np.ndarray, max_gap_samples: int
) -> _Resampled:
    """One sensor on the common counter range; short gaps filled (acc linear, orientation slerp)."""
    present = np.isin(common, counter)
    gaps = active_runs(~present)
    too_long = [(start, stop) for start, stop in gaps if stop - start > max_gap_samples]
    if too_long:
        start, stop = too_long[0]
        raise ReaderError(
            f"{export.path}: {stop - start} consecutive dropped packet(s) (missing "
            f"PacketCounter {(common[start]) % XSENS_COUNTER_MODULUS}.."
            f"{(common[stop - 1]) % XSENS_COUNTER_MODULUS}, t = "
            f"{time_s[start]:.2f} s), longer than max_gap_samples={max_gap_samples}: "
            f"{len(too_long)} such gap(s); split the recording at the gap or fill it "
            "upstream"
        )
    if present.all():
        keep = np.searchsorted(counter, common)
        return _Resampled(export.acc[keep], export.orientation[keep], present, gaps)
    # linear / slerp between the neighbouring packets, exact elsewhere
    acc = np.column_stack([np.interp(common, counter, export.acc[:, axis]) for axis in range(3)])
    slerp = Slerp(counter.astype(float), Rotation.from_matrix(export.orientation))
    orientation = slerp(common.astype(float)).as_matrix()
    orientation[present] = export.orientation[np.searchsorted(counter, common[present])]
    return _Resampled(acc, orientation, present, gaps)


def _packet_report(export: _XsensExport, counter: np.ndarray, resampled: _Resampled, first: int, last: int) -> dict:
    """One row of :attr:`RealRecording.packets`."""
    present_full = np.zeros(int(counter[-1] - counter[0] + 1), dtype=bool)
    present_full[counter - counter[0]] = True
    gap_lengths = np.diff(active_runs(~present_full), axis=1)
    return {
        "sensor_id": export.sensor_id,
        "file": export.path.name,
        "rows": export.rows,
        "first_counter": export.raw_first,
        "last_counter": export.raw_last,
        "counter_wraps": export.wraps,
        "missing_packets": int((~present_full).sum()),
        "longest_gap": int(gap_lengths.max()) if gap_lengths.size else 0,
        "interpolated_samples": int((~resampled.present).sum()),
        "trimmed_start": int(first - counter[0]),
        "trimmed_end": int(counter[-1] - last),
    }


def _sensor_info(table: Mapping[str, SensorInfo], sensor_id: str) -> tuple[SensorInfo, str | None]:
    """The sensor's row, or the placeholder and a note saying so."""
    info = table.get(sensor_id)
    if info is not None:
        return info, None
    return _PLACEHOLDER, (
        f"sensor {sensor_id}: not in the sensor table; segment 'unknown' and "
        "right_axis '+y' are placeholders"
    )


def _alignment_note(packets: pd.DataFrame, first: int, last: int, n_samples: int, rate_hz: float) -> str:
    trimmed = packets[(packets["trimmed_start"] > 0) | (packets["trimmed_end"] > 0)]
    note = (
        f"{len(packets)} sensors aligned on PacketCounter {first % XSENS_COUNTER_MODULUS}.."
        f"{last % XSENS_COUNTER_MODULUS} ({n_samples} samples at {rate_hz:g} Hz, the "
        "range common to all files)"
    )
    if len(trimmed):
        note += "; trimmed (start/end samples): " + ", ".join(
            f"{r.sensor_id} {r.trimmed_start}/{r.trimmed_end}" for r in trimmed.itertuples()
        )
    return note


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
        Sensor id -> :class:`~analysis.real.recording.SensorInfo`; default
        :data:`OPENSENSE_SENSORS`.  Sensors not in it get segment ``unknown``, side
        ``none`` and a placeholder ``right_axis`` (``+y``), said in ``right_axis_source``
        and :attr:`~analysis.real.recording.RealRecording.notes`.
    max_gap_samples
        Longest run of dropped packets (inside the common counter range) that is
        interpolated; a longer one raises :class:`~analysis.real.recording.ReaderError`.
    name, subject_id, test
        Stored in the recording (defaults for :func:`~analysis.real.recording.to_study`).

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
    table = OPENSENSE_SENSORS if sensors is None else sensors
    exports, rate_hz = _read_exports(folder)
    counters, first, last = _aligned_counters(exports, folder)
    common = np.arange(first, last + 1)
    time_s = (common - first) / rate_hz

    acc, gyr, orientation, interpolated = {}, {}, {}, {}
    report, rows, notes = [], [], []
    for export in exports:
        sensor_id = export.sensor_id
        resampled = _resample(export, counters[sensor_id], common, time_s, max_gap_samples)
        n_interp = int((~resampled.present).sum())
        if n_interp:
            at = ", ".join(_counter_text(common, start, stop) for start, stop in resampled.gaps)
            notes.append(
                f"sensor {sensor_id}: {n_interp} dropped packet(s) in the common range "
                f"interpolated (acc linear, orientation slerp; gaps of at most "
                f"{max_gap_samples} samples) at PacketCounter {at}; flagged in "
                "`interpolated`"
            )
        acc[sensor_id] = frozen(resampled.acc)
        orientation[sensor_id] = frozen(resampled.orientation)
        gyr[sensor_id] = frozen(angular_velocity_from_orientation(resampled.orientation, 1.0 / rate_hz))
        interpolated[sensor_id] = frozen(~resampled.present, dtype=bool)
        report.append(_packet_report(export, counters[sensor_id], resampled, first, last))
        info, note = _sensor_info(table, sensor_id)
        if note:
            notes.append(note)
        rows.append((sensor_id, info))

    packets = pd.DataFrame.from_records(report)
    notes.insert(0, _alignment_note(packets, first, last, common.size, rate_hz))
    if (packets["counter_wraps"] > 0).any():
        notes.append("PacketCounter wrapped from 65535 to 0 and was unwrapped")
    notes.append(
        "gyr is derived, not measured: omega_k = log(R_{k-1}^T R_{k+1}) / (2 dt) from the "
        "exported sensor-to-global orientation matrices (one-sided at the ends); the "
        "export has no gyroscope column"
    )
    notes.append(f"acc_range_g / gyr_range_dps: {_XSENS_RANGE_SOURCE}")
    return RealRecording(
        name=name,
        source=f"{folder} (Xsens MT Manager export; OpenSense example data)",
        sampling_rate_hz=rate_hz,
        time_s=frozen(time_s),
        acc=acc,
        gyr=gyr,
        orientation=orientation,
        sensors=sensor_table(
            rows,
            set_name="opensense",
            device=_XSENS_DEVICE,
            ranges=_XSENS_RANGES,
            range_source=_XSENS_RANGE_SOURCE,
            gyr_source="derived from the orientation matrices (not measured)",
        ),
        subject_id=subject_id,
        test=test,
        notes=tuple(notes),
        interpolated=interpolated,
        packets=packets,
    )
