"""Reader of a generic CSV export: which column is which, and in what unit, from a column map.

Format
------
One CSV file with one header row (``delimiter`` optional, default ``","``), one row per
sample, the columns of one or more IMUs.  The *column map* (a dict, or a JSON file
holding one) says which column is which::

    {
      "sampling_rate_hz": 100,              # or "time_column" (with "time_unit")
      "time_column": "t",                   # optional; times in "time_unit": "s" (default) or "ms"
      "acc_unit": "g",                      # default for every sensor: "m/s^2" or "g"
      "gyr_unit": "deg/s",                  # default for every sensor: "rad/s" or "deg/s"
      "subject_id": "S01", "test": "walk",  # optional (default: the file name)
      "set": "csv",                         # optional sensors.csv "set" (default "csv")
      "sensors": {
        "shank_r": {"acc": ["ax", "ay", "az"], "gyr": ["gx", "gy", "gz"],
                    "segment": "shank", "side": "right",     # optional
                    "right_axis": "+y",                        # optional (default "+y", marked)
                    "acc_unit": "g", "gyr_unit": "deg/s",      # optional, per sensor
                    "acc_range_g": 16, "gyr_range_dps": 2000}  # optional (else assumed, marked)
      }
    }

The keys of ``sensors`` are the sensor ids of the study.  With a ``time_column`` the
sampling rate is ``1 / median(diff(time))`` and the times must increase strictly (a
``sampling_rate_hz`` given as well must agree within :data:`RATE_TOLERANCE`); without
it, ``time_s = row / sampling_rate_hz``.  Accelerations are converted to m/s^2 and angular
rates to rad/s (:data:`analysis.frames.ACC_UNIT_TO_M_S2`, :data:`analysis.frames.GYR_UNIT_TO_RAD_S`).
The accelerometer must report specific force (+9.81 m/s^2 *up* at rest), as every sensor
the project knows does; a sensor reporting gravity down would need its sign flipped.

Every problem (missing file, unknown unit, a mapped column absent or not numeric, missing
values, times not increasing) raises :class:`analysis.errors.ReaderError` naming the file
(or the map) and the column.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.errors import ReaderError
from analysis.frames import ACC_UNIT_TO_M_S2, GYR_UNIT_TO_RAD_S, parse_axis
from analysis.layout import ALLOWED_SIDES
from analysis.real.recording import RealRecording, SensorInfo, frozen, numeric_block, sensor_table

__all__ = ["ASSUMED_RANGES", "RATE_TOLERANCE", "TIME_UNITS", "read_column_map", "read_csv_recording"]

#: Full-scale ranges written when the map gives none (``acc_range_g``, ``gyr_range_dps``):
#: a common consumer MEMS setting, marked "assumed" in the sensors table.
ASSUMED_RANGES: tuple[float, float] = (16.0, 2000.0)
#: A ``sampling_rate_hz`` given beside a ``time_column`` must agree with the times within
#: this relative difference.
RATE_TOLERANCE: float = 0.01
#: Units of a time column, in seconds.
TIME_UNITS: dict[str, float] = {"s": 1.0, "ms": 1e-3}

_MAP_KEYS = {"sampling_rate_hz", "time_column", "time_unit", "acc_unit", "gyr_unit", "subject_id", "test", "set",
             "sensors", "delimiter", "device"}
_SENSOR_KEYS = {"acc", "gyr", "segment", "side", "right_axis", "acc_unit", "gyr_unit", "acc_range_g",
                "gyr_range_dps", "placement"}


def read_column_map(column_map: Mapping | str | Path) -> tuple[dict, str]:
    """The column map as a dict, and where it came from (for messages).

    Parameters
    ----------
    column_map
        A mapping, or the path of a JSON file holding one.

    Returns
    -------
    tuple
        ``(map, origin)``: ``origin`` is the file path or ``"column map"``.

    Raises
    ------
    ReaderError
        The file is missing or not JSON, or the map is not an object.
    """
    if isinstance(column_map, Mapping):
        return dict(column_map), "column map"
    path = Path(column_map)
    if not path.is_file():
        raise ReaderError(f"{path}: column map file not found")
    try:
        loaded = json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ReaderError(f"{path}: column map is not JSON: {exc}") from exc
    if not isinstance(loaded, dict):
        raise ReaderError(f"{path}: column map must be a JSON object, not {type(loaded).__name__}")
    return loaded, str(path)


def _unit(value, table: Mapping[str, float], what: str, origin: str) -> float:
    if value not in table:
        raise ReaderError(f"{origin}: {what} {value!r} unknown (one of {', '.join(table)})")
    return table[value]


def _triple(spec: Mapping, key: str, sensor_id: str, origin: str) -> list[str]:
    columns = spec.get(key)
    if (not isinstance(columns, (list, tuple)) or len(columns) != 3
            or not all(isinstance(c, str) and c for c in columns)):
        raise ReaderError(f"{origin}: sensor {sensor_id!r}: {key!r} must be a list of three column names "
                          f"(x, y, z), got {columns!r}")
    return [c.strip() for c in columns]


def _sensor_spec(sensor_id: str, spec, defaults: Mapping, origin: str) -> dict:
    """One sensor's entry, checked, with its units as factors."""
    if not isinstance(spec, Mapping):
        raise ReaderError(f"{origin}: sensor {sensor_id!r} must be an object with 'acc' and 'gyr'")
    unknown = sorted(set(spec) - _SENSOR_KEYS)
    if unknown:
        raise ReaderError(f"{origin}: sensor {sensor_id!r}: unknown key(s) {unknown} (known: {sorted(_SENSOR_KEYS)})")
    side = spec.get("side", "none")
    if side not in ALLOWED_SIDES:
        raise ReaderError(f"{origin}: sensor {sensor_id!r}: side {side!r} not one of {ALLOWED_SIDES}")
    right_axis = spec.get("right_axis")
    if right_axis is not None:
        try:
            parse_axis(right_axis)
        except (ValueError, TypeError) as exc:
            raise ReaderError(f"{origin}: sensor {sensor_id!r}: right_axis {right_axis!r}: {exc}") from exc
    acc_unit = spec.get("acc_unit", defaults.get("acc_unit"))
    gyr_unit = spec.get("gyr_unit", defaults.get("gyr_unit"))
    ranges_given = "acc_range_g" in spec and "gyr_range_dps" in spec
    try:
        ranges = (float(spec.get("acc_range_g", ASSUMED_RANGES[0])), float(spec.get("gyr_range_dps",
                                                                                    ASSUMED_RANGES[1])))
    except (TypeError, ValueError) as exc:
        raise ReaderError(f"{origin}: sensor {sensor_id!r}: ranges must be numbers: {exc}") from exc
    return {
        "acc": _triple(spec, "acc", sensor_id, origin),
        "gyr": _triple(spec, "gyr", sensor_id, origin),
        "acc_factor": _unit(acc_unit, ACC_UNIT_TO_M_S2, f"sensor {sensor_id!r}: acc_unit", origin),
        "gyr_factor": _unit(gyr_unit, GYR_UNIT_TO_RAD_S, f"sensor {sensor_id!r}: gyr_unit", origin),
        "acc_unit": acc_unit,
        "gyr_unit": gyr_unit,
        "ranges": ranges,
        "ranges_given": ranges_given,
        "info": SensorInfo(
            segment=str(spec.get("segment", "unknown")),
            side=side,
            placement=str(spec.get("placement", spec.get("segment", "unknown"))),
            right_axis=str(right_axis or "+y"),
            right_axis_source="column map" if right_axis else "placeholder: not in the column map",
        ),
    }


def _time(frame: pd.DataFrame, column_map: Mapping, path: Path, origin: str) -> tuple[np.ndarray, float, str]:
    """``(time_s, sampling_rate_hz, note)`` from the time column or the sampling rate."""
    n = len(frame)
    rate = column_map.get("sampling_rate_hz")
    if rate is not None:
        try:
            rate = float(rate)
        except (TypeError, ValueError):
            rate = float("nan")
        if not (np.isfinite(rate) and rate > 0):
            raise ReaderError(f"{origin}: sampling_rate_hz must be a positive number, got "
                              f"{column_map.get('sampling_rate_hz')!r}")
    name = column_map.get("time_column")
    if name is None:
        if rate is None:
            raise ReaderError(f"{origin}: give 'sampling_rate_hz' or 'time_column'")
        return np.arange(n) / rate, rate, f"time_s = row / {rate:g} Hz"
    if name not in frame.columns:
        raise ReaderError(f"{path}: time column {name!r} (from {origin}) not in the header")
    factor = _unit(column_map.get("time_unit", "s"), TIME_UNITS, "time_unit", origin)
    time = numeric_block(frame, [name], path, allow_nan=False)[:, 0] * factor
    steps = np.diff(time)
    if not np.all(steps > 0):
        row = int(np.flatnonzero(~(steps > 0))[0]) + 2
        raise ReaderError(f"{path}: column {name!r}: times do not increase strictly (data row {row})")
    measured = 1.0 / float(np.median(steps))
    if rate is not None and abs(measured - rate) > RATE_TOLERANCE * rate:
        raise ReaderError(f"{path}: column {name!r}: sampling rate {measured:.4g} Hz from the times differs from "
                          f"sampling_rate_hz={rate:g} in {origin}")
    rate = rate if rate is not None else measured
    return time - time[0], rate, f"time_s from column {name!r} ({column_map.get('time_unit', 's')}), from 0"


def read_csv_recording(path: str | Path, column_map: Mapping | str | Path) -> RealRecording:
    """Read one CSV export with a column map into a :class:`~analysis.real.recording.RealRecording`.

    Parameters
    ----------
    path
        The CSV file (one header row).
    column_map
        The column map (module docstring): a mapping or the path of a JSON file.

    Returns
    -------
    RealRecording
        One entry per sensor of the map (in the map's order), acc in m/s^2, gyr in rad/s,
        ``time_s`` from 0; ``subject_id`` / ``test`` from the map or the file name; the
        unit conversions, the time source and every assumption (ranges, right axis) in
        ``notes`` and in the sensors table (``range_source``, ``right_axis_source``).

    Raises
    ------
    ReaderError
        A bad map (no sensors, unknown keys or units, a sensor without three acc and gyr
        columns, a bad side or right axis, no rate and no time column); a missing or
        unreadable file; a mapped column absent from the header; a value that is not a
        number or is missing; times that do not increase.  Each message names the file or
        map and the column.
    """
    path = Path(path)
    column_map, origin = read_column_map(column_map)
    unknown = sorted(set(column_map) - _MAP_KEYS)
    if unknown:
        raise ReaderError(f"{origin}: unknown key(s) {unknown} (known: {sorted(_MAP_KEYS)})")
    sensors = column_map.get("sensors")
    if not isinstance(sensors, Mapping) or not sensors:
        raise ReaderError(f"{origin}: 'sensors' must be a non-empty object sensor_id -> columns")
    defaults = {"acc_unit": column_map.get("acc_unit", "m/s^2"), "gyr_unit": column_map.get("gyr_unit", "rad/s")}
    specs = {str(sid): _sensor_spec(str(sid), spec, defaults, origin) for sid, spec in sensors.items()}
    if not path.is_file():
        raise ReaderError(f"{path}: file not found (CSV export)")
    try:
        frame = pd.read_csv(path, sep=column_map.get("delimiter", ","))
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise ReaderError(f"{path}: cannot be read as CSV: {exc}") from exc
    frame.columns = [str(c).strip() for c in frame.columns]
    if len(frame) < 2:
        raise ReaderError(f"{path}: {len(frame)} data row(s); at least 2 are needed")
    for sensor_id, spec in specs.items():
        missing = [c for c in spec["acc"] + spec["gyr"] if c not in frame.columns]
        if missing:
            raise ReaderError(f"{path}: sensor {sensor_id!r}: column(s) {missing} (from {origin}) not in the "
                              f"header ({', '.join(frame.columns)})")
    time_s, rate, time_note = _time(frame, column_map, path, origin)
    acc, gyr, notes, range_notes = {}, {}, [f"{path.name}: {len(frame)} samples at {rate:g} Hz", time_note], []
    for sensor_id, spec in specs.items():
        values = numeric_block(frame, spec["acc"] + spec["gyr"], path, allow_nan=False)
        acc[sensor_id] = frozen(values[:, :3] * spec["acc_factor"])
        gyr[sensor_id] = frozen(values[:, 3:] * spec["gyr_factor"])
        notes.append(f"{sensor_id}: acc {spec['acc']} from {spec['acc_unit']} to m/s^2 (x {spec['acc_factor']:.6g}), "
                     f"gyr {spec['gyr']} from {spec['gyr_unit']} to rad/s (x {spec['gyr_factor']:.6g})")
        if not spec["ranges_given"]:
            range_notes.append(sensor_id)
    range_source = "column map" if not range_notes else (
        f"assumed {ASSUMED_RANGES[0]:g} g / {ASSUMED_RANGES[1]:g} deg/s (not in the column map)")
    if range_notes:
        notes.append(f"ranges assumed {ASSUMED_RANGES} for {range_notes}")
    ranges = {spec["ranges"] for spec in specs.values()}
    if len(ranges) > 1:
        raise ReaderError(f"{origin}: sensors with different ranges {sorted(ranges)}: one study has one range "
                          "per sensor table here; give the same acc_range_g / gyr_range_dps")
    table = sensor_table([(sid, spec["info"]) for sid, spec in specs.items()],
                         set_name=str(column_map.get("set", "csv")),
                         device=str(column_map.get("device", "unknown (generic CSV export)")),
                         ranges=ranges.pop(), range_source=range_source, gyr_source="measured")
    return RealRecording(
        name=path.stem,
        source=f"{path} (generic CSV, columns from {origin})",
        sampling_rate_hz=float(rate),
        time_s=frozen(time_s),
        acc=acc,
        gyr=gyr,
        orientation=None,
        sensors=table,
        subject_id=str(column_map.get("subject_id", path.stem)),
        test=str(column_map.get("test", "recording")),
        notes=tuple(notes),
        interpolated={sid: frozen(np.zeros(len(frame), dtype=bool), dtype=bool) for sid in specs},
    )
