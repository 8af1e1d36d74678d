"""Reader of the Mobilise-D (mobgap) example: one lower-back IMU per CSV file.

Format
------
:func:`read_mobgap`, :func:`mobgap_files`: one lower-back IMU at 100 Hz, columns
``samples`` (sample number), ``acc_x..z`` in g and ``gyr_x..z`` in deg/s.

``right_axis`` and the ranges
-----------------------------
Documented in mobgap's ``docs/guides/coordinate_system.md`` (McRoberts DynaPort MM+ worn
correctly: x up, y to the right, z forward): ``+y``.  Ranges assumed ±8 g and
±2000 deg/s (the MM+ as used in Mobilise-D; not stated in the files).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.errors import ReaderError
from analysis.frames import ACC_UNIT_TO_M_S2, GYR_UNIT_TO_RAD_S, STANDARD_GRAVITY_M_S2
from analysis.layout import CHANNELS
from analysis.paths import SHARED_DATASETS
from analysis.real.recording import RealRecording, SensorInfo, frozen, numeric_block, read_csv_table, sensor_table

__all__ = ["MOBGAP_FOLDER", "MOBGAP_SAMPLING_RATE_HZ", "mobgap_files", "read_mobgap"]

#: The mobgap example data (one lower-back IMU at 100 Hz per file).
MOBGAP_FOLDER: Path = SHARED_DATASETS / "mobgap_example"
#: mobgap example sampling rate, Hz.
MOBGAP_SAMPLING_RATE_HZ: float = 100.0

_MOBGAP_SENSOR = "lower_back"
_MOBGAP_DEVICE = "McRoberts DynaPort MM+ (Mobilise-D lower-back unit)"
_MOBGAP_RANGES = (8.0, 2000.0)
_MOBGAP_RANGE_SOURCE = "assumed: DynaPort MM+ ±8 g and ±2000 deg/s; not stated in the files"
_MOBGAP_AXIS_SOURCE = (
    "documented: mobgap docs/guides/coordinate_system.md (sensor frame x up, y right, "
    "z forward)"
)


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
    frame = read_csv_table(path, "mobgap example CSV")
    missing = [c for c in CHANNELS if c not in frame.columns]
    extra = [c for c in frame.columns if c not in (*CHANNELS, "samples")]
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
    values = numeric_block(frame, list(CHANNELS), path, allow_nan=False)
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
        time_s=frozen(samples / MOBGAP_SAMPLING_RATE_HZ),
        acc={_MOBGAP_SENSOR: frozen(values[:, :3] * ACC_UNIT_TO_M_S2["g"])},
        gyr={_MOBGAP_SENSOR: frozen(values[:, 3:] * GYR_UNIT_TO_RAD_S["deg/s"])},
        orientation=None,
        sensors=sensor_table(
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
        interpolated={_MOBGAP_SENSOR: frozen(np.zeros(len(frame), dtype=bool), dtype=bool)},
    )
