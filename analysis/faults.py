"""Sensor faults: every per-sensor signal check of the package, written once (issue 12).

Two callers use the same checks: :func:`analysis.layout.read_recording` (a
:class:`~analysis.errors.StudyError` naming the file, sensor and column) and
:func:`analysis.method.calibration.calibrate` (a :class:`~analysis.errors.CalibrationError` naming
the argument), "before every calibration".  A check returns the problems it found as texts (empty
when the data pass), each starting with the owner and column it concerns; the caller puts its
context in front and raises its own error.  Figures that are not errors (clipping runs, dropped
samples, the gyroscope-unit verdict) are *flags*: :func:`sensor_checks` returns them as one row of
:attr:`analysis.layout.Recording.faults` (:data:`FAULT_COLUMNS`).

Conventions: accelerometers in m/s^2 (specific force, +9.81 up at rest), gyroscopes in rad/s,
time in s (:mod:`analysis.frames`); runs are ``[start, stop)`` sample indices
(:func:`analysis.checks.runs`); rows in messages are :func:`row_text`.

The checks, in the order :func:`sensor_checks` applies them (the first problem of a quantity
stops that quantity's later checks):

1. **Impossible magnitude** (:func:`impossible_problems`): ``|value|`` beyond
   :data:`MAX_PHYSICAL_ACC_G` or :data:`MAX_PHYSICAL_GYR_DPS`, beyond the full scale of any IMU:
   not a measurement (e.g. 1e200, which would overflow the norms below).
2. **Stuck** (:func:`stuck_acc_problems`, :func:`stuck_gyr_problems`): all three axes of one
   instrument hold one value each over the whole recording while the other instrument shows the
   sensor turning.
3. **Unit and range** of the accelerometer (:func:`acc_unit_problems`), the gyroscope
   (:func:`gyr_unit_problems`, the 99th percentile) and both (:func:`range_problems`).
4. **Flat-lined channel** (:func:`flatline_problems`): one axis holds one value for
   :data:`FLATLINE_MIN_SAMPLES` samples or more while another axis of the same instrument moves.
5. **Saturation** (:func:`saturated_rows`) and **clipping** (:func:`clipping`): samples at the
   declared range, and runs of one value at the channel's extreme below it; too many of either
   is an error (:data:`MAX_SATURATED_FRACTION`, :data:`MAX_GYR_SATURATED_FRACTION`).
6. **Gyroscope unit from the data** (:func:`gyr_unit_check`): between still moments, the tilt
   change integrated from the gyroscope against the accelerometer's; a gyroscope in rad/s
   declared deg/s (or the reverse) sees 1/57.3 (57.3 times) the rotation.  No verdict without
   tilt changes (quiet stance), said in the flags.
7. **Dropped samples** (:func:`time_gaps`): steps of ``time_s`` longer than
   :data:`GAP_MIN_PERIODS` sample periods; too many missing samples is an error.

Measured on every data set available (why each threshold is what it is)
-----------------------------------------------------------------------
``python -m tests.test_faults_datasets`` prints these figures; they were measured on the default
simulated study (``data/kong2016-sim``, 155 recordings x 18 sensors, and the box study), small
simulated studies (1 subject x 2 repetitions of T0-T6: with noise at 100 Hz and 50 Hz, noise-free
rigid, noise-free sagittal, noise-free box), ``tests/data/example_study`` and every real recording
in ``../shared/datasets`` (OpenSense 8 Xsens; gaitmap 2 feet, device and foot frame, and the stair
ascent; Mobilise-D 3 lower-back recordings).

* Largest magnitudes anywhere: 16.1 g (gaitmap feet, heel strike) and 796 deg/s (gaitmap feet).
* Longest run of one repeated value of any channel: 2 samples in the real data (OpenSense,
  gaitmap acc) and 3 (Mobilise-D gyr), 6 in the noisy simulations (16-bit quantisation at rest;
  runs at the 400 deg/s clipping level aside), at most 4 while another axis of the instrument
  moves.  In the noise-free simulations channels hold for whole still phases (up to 2000
  samples), but the other axes then vary by round-off only (at most 8e-15 m/s^2 or rad/s).
* Runs at the channel's extreme with ``|value|`` of at least 2 g or 125 deg/s: at most 2 samples
  below the declared range (default simulation), none in the real data; the simulated gyroscopes
  clip at their 400 deg/s range for up to 16 samples (feet in walking), which is real clipping.
* ``time_s``: every data set steps by exactly one sample period (max step 1.000 periods).
* Gyroscope unit (still moments of :data:`UNIT_STILL_BLOCK_S`, accelerometer SD at most
  :data:`UNIT_STILL_MAX_SD_G`, pairs of consecutive still moments whose tilt changed by
  :data:`UNIT_MIN_TILT_DEG` or more within :data:`UNIT_MAX_GAP_S`): judged on 227 of the default
  study's 2790 sensor recordings (the bows T1, T2 and the shank lift T4), every box tilt (B1) and
  the 2 Mobilise-D daily-activity recordings.  With the declared unit the gyroscope predicts the
  accelerometer's tilt to a median 1.8 deg (simulations; box 2.2 deg, Mobilise-D 3.4 deg); scaled
  by 57.3 either way the error is at least 3.7 deg (noise-free sagittal) and typically 20-60 deg,
  and on every one of these recordings both mix-ups are refused.  The ratio of the gyroscope's
  tilt change to the accelerometer's is 0.95-1.20.  OpenSense, gaitmap and the Mobilise-D straight
  walk have no still moments at different tilts: no verdict.
* The ratio alone, over windows where the low-passed norm is near 1 g (the first design), is
  not enough: on the right unit it ranged from 0.003 to 10 depending on the windowing (pendulum
  swings keep the accelerometer's direction along the limb, gait initiation tilts it without
  rotation), which overlaps 1/57.3 and 57.3; hence the comparison between still moments.  Read
  57.3 times too large, the integrated rotation wraps around, so the ratio is then not 57.3 (6.7
  in the tests): the decision is the tilt error, the ratio is reported.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.spatial.transform import Rotation

from analysis import checks
from analysis.checks import runs
from analysis.frames import STANDARD_GRAVITY_M_S2, interval_quaternions

__all__ = [
    "ACC_MEDIAN_NORM_MAX_G",
    "ACC_MEDIAN_NORM_MIN_G",
    "ACC_WRONG_UNIT_BAND_G",
    "CLIP_MIN_LEVEL_ACC_G",
    "CLIP_MIN_LEVEL_GYR_DPS",
    "CLIP_MIN_RUN_SAMPLES",
    "FAULT_COLUMNS",
    "FLATLINE_MIN_OTHER_RANGE_M_S2",
    "FLATLINE_MIN_OTHER_RANGE_RAD_S",
    "FLATLINE_MIN_SAMPLES",
    "GAP_MIN_PERIODS",
    "GYR_RAD_S_MAX_PERCENTILE_RAD_S",
    "GYR_RAD_S_PERCENTILE",
    "MAX_GYR_SATURATED_FRACTION",
    "MAX_MISSING_FRACTION",
    "MAX_PHYSICAL_ACC_G",
    "MAX_PHYSICAL_GYR_DPS",
    "MAX_SATURATED_FRACTION",
    "RANGE_TOLERANCE_FRACTION",
    "SATURATION_LEVEL_FRACTION",
    "STUCK_BLOCK_SAMPLES",
    "STUCK_GYR_MIN_TILT_DEG",
    "STUCK_MIN_ROTATION_RAD_S",
    "STUCK_MIN_SAMPLES",
    "UNIT_CLEAR_FACTOR",
    "UNIT_MAX_GAP_S",
    "UNIT_MIN_TILT_DEG",
    "UNIT_STILL_BLOCK_S",
    "UNIT_STILL_MAX_SD_G",
    "UNIT_STILL_NORM_TOLERANCE",
    "Clipping",
    "GyrUnitCheck",
    "SensorChecks",
    "TimeGaps",
    "array_problems",
    "acc_unit_problems",
    "clipping",
    "flatline_problems",
    "gap_problems",
    "gyr_unit_check",
    "gyr_unit_problems",
    "impossible_problems",
    "range_problems",
    "recording_checks",
    "row_text",
    "flag_notes",
    "saturated_rows",
    "sensor_checks",
    "stuck_acc_problems",
    "stuck_gyr_problems",
    "time_gaps",
]

# --------------------------------------------------------------------------------------
# Thresholds (each with where its value comes from; the measurements are in the module notes)
# --------------------------------------------------------------------------------------

#: Largest ``|value|`` of an accelerometer axis that can be a measurement, g: 2.5 times the largest
#: full scale of MEMS accelerometers (±400 g, ST H3LIS331DL; body-worn IMUs are ±2-±200 g).  The
#: real data reach 16.1 g (gaitmap heel strikes).
MAX_PHYSICAL_ACC_G: float = 1000.0
#: Largest ``|value|`` of a gyroscope axis that can be a measurement, deg/s: 2.5 times the largest
#: full scale of MEMS gyroscopes (±4000 deg/s, TDK ICM-42686-P).  The real data reach 796 deg/s.
MAX_PHYSICAL_GYR_DPS: float = 10000.0

#: Lowest plausible median accelerometer norm over a recording, in g (after conversion).
#: Body-worn sensors spend most of any recording near 1 g of specific force.
ACC_MEDIAN_NORM_MIN_G: float = 0.3
#: Highest plausible median accelerometer norm over a recording, in g (after conversion).
ACC_MEDIAN_NORM_MAX_G: float = 3.0
#: If the median norm of the *raw* accelerometer values falls in this band (in g)
#: expressed in the *other* unit, the declared unit is reported as probably wrong:
#: declared ``m/s^2`` with a raw median norm in [0.5, 2] "looks like g"; declared ``g``
#: with a raw median norm in [0.5, 2] x 9.80665 "looks like m/s^2".
ACC_WRONG_UNIT_BAND_G: tuple[float, float] = (0.5, 2.0)

#: Percentile of the absolute gyroscope values (per axis) used by the unit check, %.
GYR_RAD_S_PERCENTILE: float = 99.0
#: Declared ``rad/s`` but the :data:`GYR_RAD_S_PERCENTILE` percentile of ``|value|`` on
#: some axis exceeds this (rad/s, about 2000 deg/s: impossible for human motion and
#: beyond any gyroscope range in rad/s) -> the data "looks like deg/s".
GYR_RAD_S_MAX_PERCENTILE_RAD_S: float = 35.0

#: Values may exceed the declared range (``acc_range_g`` in g, ``gyr_range_dps`` in
#: deg/s) by at most this fraction (0.05 = 5 %); beyond, the unit or range is wrong.
RANGE_TOLERANCE_FRACTION: float = 0.05

#: An axis value is saturated if ``|value| >= SATURATION_LEVEL_FRACTION * range``.
SATURATION_LEVEL_FRACTION: float = 0.995
#: A sensor whose *accelerometer* is saturated (or clipped, :func:`clipping`) in a larger fraction
#: of a recording's samples is an error (0.01 = 1 %; a fraction equal to it is only flagged): the
#: accelerometer is what the calibration is computed from.
MAX_SATURATED_FRACTION: float = 0.01
#: The same for the *gyroscope* (0.25 = 25 %).  It is larger because gyroscopes at the
#: paper's ±400 deg/s saturate on the feet in every stride of ordinary walking (the foot
#: swings at 500-800 deg/s): the real foot recordings of ../shared/datasets/gaitmap_example
#: exceed 400 deg/s on some axis in 5-6 % of all samples of a 2 x 20 m walk, and the
#: walking part alone far more.  The gyroscope only drives the segmentation (shanks and
#: chest) and the pitch quality figure, which flag their own problems.
MAX_GYR_SATURATED_FRACTION: float = 0.25

#: A recording of at least this many samples in which all three axes of an accelerometer keep one
#: value each while its gyroscope turns faster than :data:`STUCK_MIN_ROTATION_RAD_S` is refused
#: as a stuck accelerometer (issue 12: a frozen accelerometer beside a moving gyroscope
#: calibrated 3.3 deg off with perfect quality figures).  Physically impossible: a rotating
#: sensor sees gravity turn in its frame.  (A constant value alone is not enough: a noise-free
#: simulated sensor at rest reads one value.)  The same for a stuck gyroscope.
STUCK_MIN_SAMPLES: int = 10
#: Rotation that must move a working accelerometer's reading, rad/s (5.7 deg/s: quiet-stance sway
#: turns the trunk at well under 1 deg/s, any deliberate motion at tens of deg/s).
STUCK_MIN_ROTATION_RAD_S: float = 0.1
#: A gyroscope that holds one value on all three axes over the whole recording is stuck when the
#: accelerometer's direction (means of :data:`STUCK_BLOCK_SAMPLES` samples) moves more than this
#: from its mean, deg: the sensor then turned.  Quiet-stance sway tilts a segment by 1-2 deg;
#: a noise-free simulated sensor at rest (one value on every axis) moves by 0.
STUCK_GYR_MIN_TILT_DEG: float = 10.0
#: Samples averaged per accelerometer direction in the stuck-gyroscope rule (0.1 s at 100 Hz:
#: averages the noise, keeps any deliberate tilt).
STUCK_BLOCK_SAMPLES: int = 10

#: A channel that holds one value for at least this many consecutive samples while another axis
#: of the same instrument moves (:data:`FLATLINE_MIN_OTHER_RANGE_M_S2`,
#: :data:`FLATLINE_MIN_OTHER_RANGE_RAD_S`) is flat-lined: 8 times the longest run of one value
#: measured on any noisy recording (6 samples, 16-bit simulated accelerometer at rest; 2-3 in the
#: real data), 0.5 s at 100 Hz.
FLATLINE_MIN_SAMPLES: int = 50
#: "Another accelerometer axis moves" during a flat-lined run: its range there exceeds this,
#: m/s^2 (0.05 g; in the noise-free simulations the other axes of a held channel vary by
#: round-off only, at most 8e-15).
FLATLINE_MIN_OTHER_RANGE_M_S2: float = 0.5
#: "Another gyroscope axis moves": its range exceeds this, rad/s (:data:`STUCK_MIN_ROTATION_RAD_S`).
FLATLINE_MIN_OTHER_RANGE_RAD_S: float = STUCK_MIN_ROTATION_RAD_S

#: A clipping run holds the channel's extreme value (its maximum or minimum over the recording) for
#: at least this many consecutive samples (legitimate slow peaks repeat a quantised extreme for at
#: most 2 samples at the levels below, measured; the real data never repeat it).
CLIP_MIN_RUN_SAMPLES: int = 3
#: Only values of at least this magnitude can be a range limit, g: the smallest full scale of
#: MEMS accelerometers (±2 g).
CLIP_MIN_LEVEL_ACC_G: float = 2.0
#: The same for gyroscopes, deg/s: the smallest full scale of MEMS gyroscopes (±125 deg/s).
CLIP_MIN_LEVEL_GYR_DPS: float = 125.0

#: A step of ``time_s`` longer than this many sample periods is a gap (one dropped sample makes a
#: step of 2 periods; half a period is left for timestamp jitter).
GAP_MIN_PERIODS: float = 1.5
#: More missing samples than this fraction of the recording is an error (0.01 = 1 %, the share of
#: samples that may be saturated accelerometer readings: :data:`MAX_SATURATED_FRACTION`).
MAX_MISSING_FRACTION: float = MAX_SATURATED_FRACTION

#: Length of the blocks whose accelerometer mean gives the tilt at a still moment, s.
UNIT_STILL_BLOCK_S: float = 0.5
#: A block is still when the SD of its accelerometer samples (norm of the per-axis SDs) is at most
#: this, g (quiet stance: 0.002-0.01 g in the real and simulated data; one walking step 0.1 g).
UNIT_STILL_MAX_SD_G: float = 0.02
#: ... and its mean norm is within this fraction of the recording's median norm (the sensor's 1 g;
#: real accelerometers read 9.8-10.3 m/s^2 at rest).
UNIT_STILL_NORM_TOLERANCE: float = 0.05
#: Only pairs of consecutive still blocks whose accelerometer tilt differs by at least this, deg,
#: judge the unit: below, "the gyroscope saw almost nothing" (read 57.3 times too small) fits too.
UNIT_MIN_TILT_DEG: float = 10.0
#: ... and at most this far apart, s (gyroscope bias drifts the integration by ~0.3 deg/s).
UNIT_MAX_GAP_S: float = 10.0
#: A unit is chosen only when its median tilt error is this many times smaller than the others'.
UNIT_CLEAR_FACTOR: float = 3.0

#: The scale factors the unit check compares: as declared, and the deg/s <-> rad/s mix-ups.
_UNIT_SCALES: dict[str, float] = {"declared": 1.0, "x57.3": 180.0 / np.pi, "/57.3": np.pi / 180.0}

#: Columns of :attr:`analysis.layout.Recording.faults` (one row per sensor).
FAULT_COLUMNS: tuple[str, ...] = (
    "sensor_id",
    "acc_clipped_runs",
    "acc_clipped_samples",
    "gyr_clipped_runs",
    "gyr_clipped_samples",
    "gyr_unit_verdict",
    "gyr_unit_ratio",
    "gyr_unit_error_deg",
    "gyr_unit_pairs",
    "gyr_unit_note",
    "dropped_gaps",
    "dropped_samples",
    "longest_gap_s",
    "flagged",
)

_AXES = ("x", "y", "z")


def row_text(index: int, time_s: np.ndarray | None = None) -> str:
    """How a sample is named in a message: ``row <N>`` (:func:`analysis.checks.row_number`), with its time.

    The signal checks' messages name samples through this function only.

    Parameters
    ----------
    index : int
        0-based sample index.
    time_s : numpy.ndarray, optional
        The sample times; with them, ``(time_s=...)`` is added.

    Returns
    -------
    str
        E.g. ``"row 13 (time_s=0.24)"`` for index 12.
    """
    text = f"row {checks.row_number(index)}"
    if time_s is not None:
        text += f" (time_s={float(time_s[index]):.6g})"
    return text


# --------------------------------------------------------------------------------------
# Problems (errors)
# --------------------------------------------------------------------------------------


def _physical_limit(quantity: str) -> tuple[float, str, float]:
    """(limit in SI units, unit text, limit in the text's unit) of an instrument."""
    if quantity == "acc":
        return MAX_PHYSICAL_ACC_G * STANDARD_GRAVITY_M_S2, "g", STANDARD_GRAVITY_M_S2
    return np.deg2rad(MAX_PHYSICAL_GYR_DPS), "deg/s", np.pi / 180.0


def _beyond_physical(peak: float | np.ndarray, quantity: str) -> bool | np.ndarray:
    """Whether a largest ``|value|`` (SI units; any shape) is beyond any IMU's full scale."""
    return peak > _physical_limit(quantity)[0]


def impossible_problems(values: np.ndarray, quantity: str, owner: str, columns: Sequence[str],
                        time_s: np.ndarray | None = None) -> list[str]:
    """Values beyond any IMU's full scale (:data:`MAX_PHYSICAL_ACC_G`, :data:`MAX_PHYSICAL_GYR_DPS`).

    Parameters
    ----------
    values : numpy.ndarray
        (N, 3) finite samples, m/s^2 (``quantity="acc"``) or rad/s (``"gyr"``).
    quantity : str
        ``"acc"`` or ``"gyr"``.
    owner : str
        Who the samples belong to, e.g. ``"sensor 'chest'"`` or ``"motion_acc[1]"``.
    columns : sequence of str
        The names of the three axes in messages, e.g. ``("column chest.acc_x", ...)``.
    time_s : numpy.ndarray, optional
        Sample times, quoted with the row.

    Returns
    -------
    list of str
        One problem, or none.
    """
    limit, unit, per_unit = _physical_limit(quantity)
    magnitude = np.abs(values)
    if not magnitude.size or not _beyond_physical(magnitude.max(), quantity):
        return []
    row, axis = np.unravel_index(int(np.argmax(magnitude)), magnitude.shape)
    count = int(np.count_nonzero((magnitude > limit).any(axis=1)))
    return [
        f"{owner} ({columns[axis]}): |value| reaches {magnitude[row, axis] / per_unit:.4g} {unit} at "
        f"{row_text(row, time_s)} ({count} sample(s) beyond {limit / per_unit:g} {unit}), beyond the full "
        "scale of any IMU: not a measurement (corrupt export or wrong unit?)"
    ]


def _varies(values: np.ndarray) -> np.ndarray:
    """Whether any axis takes more than one value: (N, 3) -> bool, (S, N, 3) -> (S,) bool."""
    return np.any(np.ptp(values, axis=-2) > 0, axis=-1)


def stuck_acc_problems(acc: np.ndarray, gyr: np.ndarray, owner: str, group: str, *,
                       varies: bool | None = None) -> list[str]:
    """An accelerometer frozen at one value while its own gyroscope shows the sensor rotating.

    Parameters
    ----------
    acc, gyr : numpy.ndarray
        (N, 3) specific force (any unit) and angular velocity, rad/s, of one sensor.
    owner : str
        Who the samples belong to (see :func:`impossible_problems`).
    group : str
        The accelerometer's three axes in messages, e.g. ``"columns chest.acc_x, chest.acc_y, chest.acc_z"``.
    varies : bool, optional
        ``_varies(acc)`` if already known.

    Returns
    -------
    list of str
        One problem, or none.
    """
    if acc.shape[0] < STUCK_MIN_SAMPLES or (_varies(acc) if varies is None else varies) or gyr.shape[0] == 0:
        return []
    rotation = float(np.max(np.linalg.norm(gyr, axis=1)))
    if not rotation > STUCK_MIN_ROTATION_RAD_S:
        return []  # a sensor at rest without noise (a noise-free simulation) reads one value legitimately
    value = ", ".join(f"{v:.6g}" for v in acc[0])
    return [
        f"{owner} ({group}): accelerometer stuck: every one of the {acc.shape[0]} samples is "
        f"({value}) while the gyroscope turns at up to {rotation:.3g} rad/s; a rotating sensor sees gravity "
        "move, so this output is frozen, not a measurement"
    ]


def _direction_range_deg(acc: np.ndarray) -> float:
    """Largest angle between a block-mean accelerometer direction and their mean direction, deg."""
    n_blocks = max(1, acc.shape[0] // STUCK_BLOCK_SAMPLES)
    blocks = acc[: n_blocks * STUCK_BLOCK_SAMPLES].reshape(n_blocks, -1, 3).mean(axis=1)
    norms = np.linalg.norm(blocks, axis=1)
    blocks = blocks[norms > 0] / norms[norms > 0, None]
    if blocks.shape[0] < 2:
        return 0.0
    mean = blocks.mean(axis=0)
    mean /= np.linalg.norm(mean)
    return float(np.degrees(np.arccos(np.clip(blocks @ mean, -1.0, 1.0))).max())


def stuck_gyr_problems(acc: np.ndarray, gyr: np.ndarray, owner: str, group: str, *,
                       varies: bool | None = None) -> list[str]:
    """A gyroscope frozen at one value (all axes) while the accelerometer's direction changes.

    Parameters
    ----------
    acc, gyr : numpy.ndarray
        (N, 3) specific force and angular velocity (any units) of one sensor.
    owner : str
        Who the samples belong to (see :func:`impossible_problems`).
    group : str
        The gyroscope's three axes in messages.
    varies : bool, optional
        ``_varies(gyr)`` if already known.

    Returns
    -------
    list of str
        One problem, or none (also when the sensor is at rest: a noise-free gyroscope at rest
        reads one value legitimately).
    """
    if gyr.shape[0] < STUCK_MIN_SAMPLES or (_varies(gyr) if varies is None else varies) or acc.shape[0] == 0:
        return []
    tilt = _direction_range_deg(acc)
    if not tilt > STUCK_GYR_MIN_TILT_DEG:
        return []
    value = ", ".join(f"{v:.6g}" for v in gyr[0])
    return [
        f"{owner} ({group}): gyroscope stuck: every one of the {gyr.shape[0]} samples is "
        f"({value}) while the accelerometer's direction moves up to {tilt:.3g} deg from its mean (more than "
        f"{STUCK_GYR_MIN_TILT_DEG:g}); the sensor turned, so this output is frozen, not a measurement"
    ]


def _clip_level(quantity: str) -> float:
    """The smallest ``|value|`` that can be a range limit, SI units (:data:`CLIP_MIN_LEVEL_ACC_G`, ...)."""
    return CLIP_MIN_LEVEL_ACC_G * STANDARD_GRAVITY_M_S2 if quantity == "acc" else np.deg2rad(CLIP_MIN_LEVEL_GYR_DPS)


def _held_runs_of_series(series: np.ndarray, min_length: int, level: float) -> tuple[np.ndarray, np.ndarray]:
    """Runs of at least ``min_length`` samples of one repeated value in any row of a (K, N) array of series.

    Returns ``(runs, extreme)``: (R, 3) integer rows ``series, start, stop`` (ordered by series,
    then start) and (R,) bool, whether the run holds its series' maximum or minimum with
    ``|value| >= level``.  All series at once (every channel of a recording: one pass).
    """
    width, n = series.shape
    if n < max(min_length, 2):
        return np.zeros((0, 3), dtype=np.intp), np.zeros(0, dtype=bool)
    held = np.zeros((width, n), dtype=bool)
    np.equal(np.diff(series, axis=1), 0, out=held[:, :-1])  # sample k+1 equals sample k; False after the last
    spans = runs(held.ravel())
    column = spans[:, 0] // n
    start = spans[:, 0] - column * n
    stop = spans[:, 1] - column * n + 1  # n equal steps join n + 1 samples
    keep = stop - start >= min_length
    found = np.column_stack((column, start, stop))[keep]
    value = series[found[:, 0], found[:, 1]]
    extreme = ((value == series.max(axis=1)[found[:, 0]]) | (value == series.min(axis=1)[found[:, 0]])) & (
        np.abs(value) >= level)
    return found, extreme


def _held_runs(values: np.ndarray, min_length: int, quantity: str) -> tuple[np.ndarray, np.ndarray]:
    """Runs of at least ``min_length`` samples of one repeated value, over the three axes.

    Returns ``(runs, extreme)``: (K, 3) integer rows ``axis, start, stop`` and (K,) bool, whether
    the run holds its channel's maximum or minimum with a magnitude that can be a range limit
    (:data:`CLIP_MIN_LEVEL_ACC_G`, :data:`CLIP_MIN_LEVEL_GYR_DPS`): clipping, not a flat line.
    """
    return _held_runs_of_series(values.T, min_length, _clip_level(quantity))


def _held_runs_stacked(values: np.ndarray, min_length: int, quantity: str) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_held_runs` of every sensor of an (S, N, 3) array of one instrument, in one pass.

    The runs' first column is ``3 * sensor + axis`` (rows ordered by it, then by start).
    """
    count, n = values.shape[:2]
    return _held_runs_of_series(values.transpose(0, 2, 1).reshape(3 * count, n), min_length, _clip_level(quantity))


def _constant(held: tuple[np.ndarray, np.ndarray], n: int, count: int) -> np.ndarray:
    """Which of ``count`` sensors hold one value on every axis over all ``n`` samples, from :func:`_held_runs_stacked`.

    The same as ``~_varies(values)`` of the values the runs were found in.
    """
    found = held[0]
    whole = found[(found[:, 1] == 0) & (found[:, 2] == n), 0]
    return np.bincount(whole // 3, minlength=count) == 3


def _held_runs_of_sensor(held: tuple[np.ndarray, np.ndarray], sensor: int) -> tuple[np.ndarray, np.ndarray]:
    """The runs of one sensor (first column its axis) out of :func:`_held_runs_stacked`'s."""
    found, extreme = held
    low, high = np.searchsorted(found[:, 0], [3 * sensor, 3 * sensor + 3])  # the rows are ordered by column
    part = found[low:high].copy()
    part[:, 0] -= 3 * sensor
    return part, extreme[low:high]


def _flatline_candidates(values: np.ndarray, found: np.ndarray, extreme: np.ndarray) -> np.ndarray:
    """Which held runs may be a flat line: long enough, not clipping, not exact zeros (:func:`flatline_problems`).

    ``values`` is (N, 3) with ``found``'s first column the axis, or (S, N, 3) with it ``3 * sensor + axis``.
    """
    sensor, axis = np.divmod(found[:, 0], 3)
    at_start = values[found[:, 1], axis] if values.ndim == 2 else values[sensor, found[:, 1], axis]
    return (found[:, 2] - found[:, 1] >= FLATLINE_MIN_SAMPLES) & ~extreme & (at_start != 0.0)


def flatline_problems(values: np.ndarray, quantity: str, owner: str, columns: Sequence[str],
                      time_s: np.ndarray | None = None, *, held: tuple | None = None) -> list[str]:
    """One axis holding one value for a long run while another axis of the instrument moves.

    A held run at the channel's extreme that could be a range limit is clipping
    (:func:`clipping`), not a flat line.  A run of exact zeros is not judged: an axis exactly
    perpendicular to a noise-free planar motion reads exactly 0 (synthetic data, e.g. a rigid
    segment swinging about a sensor axis), while a real axis has noise and bias (no recording of
    any data set holds an exact 0 while another axis moves); so a channel dead *at exactly 0* is
    not caught here.

    Parameters
    ----------
    values : numpy.ndarray
        (N, 3) samples of one instrument, m/s^2 (``quantity="acc"``) or rad/s (``"gyr"``).
    quantity : str
        ``"acc"`` or ``"gyr"``.
    owner : str
        Who the samples belong to (see :func:`impossible_problems`).
    columns : sequence of str
        The names of the three axes.
    time_s : numpy.ndarray, optional
        Sample times, quoted with the rows.
    held : tuple, optional
        The held runs of ``values`` if already found (``_held_runs`` with any minimum length up to
        :data:`FLATLINE_MIN_SAMPLES`).

    Returns
    -------
    list of str
        One problem per flat-lined axis (its longest run), or none.
    """
    moving = FLATLINE_MIN_OTHER_RANGE_M_S2 if quantity == "acc" else FLATLINE_MIN_OTHER_RANGE_RAD_S
    unit = "m/s^2" if quantity == "acc" else "rad/s"
    found, extreme = _held_runs(values, FLATLINE_MIN_SAMPLES, quantity) if held is None else held
    long_enough = _flatline_candidates(values, found, extreme)
    longest: dict[int, tuple[int, int, float]] = {}
    for axis, start, stop in found[long_enough]:  # per run, not per sample
        others = [other for other in range(values.shape[1]) if other != axis]
        spread = float(np.ptp(values[start:stop, others], axis=0).max())
        previous = longest.get(axis)
        if spread > moving and (previous is None or stop - start > previous[1] - previous[0]):
            longest[axis] = (start, stop, spread)
    problems = []
    for axis, (start, stop, spread) in sorted(longest.items()):
        problems.append(
            f"{owner} ({columns[axis]}): flat-lined: holds {values[start, axis]:.6g} for {stop - start} samples "
            f"from {row_text(start, time_s)} while another axis moves by {spread:.3g} {unit}; a working axis "
            f"never holds one value that long (at most {FLATLINE_MIN_SAMPLES - 1} samples allowed)"
        )
    return problems


def _median_norms(values: np.ndarray) -> np.ndarray:
    """Median over the samples of the norm of the last axis: (N, 3) -> scalar, (S, N, 3) -> (S,)."""
    return np.median(_norms(values), axis=-1)


def _norms(values: np.ndarray) -> np.ndarray:
    """Norms of the last axis (3), ``sqrt((x^2 + y^2) + z^2)``: ``numpy.linalg.norm(values, axis=-1)`` to the bit.

    Written out, the three squares and sums run over every row at once instead of one short
    reduction per row (ten times faster on a recording).
    """
    x, y, z = values[..., 0], values[..., 1], values[..., 2]
    return np.sqrt((x * x + y * y) + z * z)


def _acc_unit_cases(unit: np.ndarray, raw_norm: float | np.ndarray,
                    norm_g: float | np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The three cases of :func:`acc_unit_problems`, for one accelerometer or (arrays) several at once.

    Declared m/s^2 with a raw median norm that looks like g; declared g with one that looks like
    m/s^2; a median norm in g outside [:data:`ACC_MEDIAN_NORM_MIN_G`, :data:`ACC_MEDIAN_NORM_MAX_G`].
    """
    low, high = ACC_WRONG_UNIT_BAND_G
    looks_like_g = (unit == "m/s^2") & (low <= raw_norm) & (raw_norm <= high)
    looks_like_m_s2 = ((unit == "g") & (low * STANDARD_GRAVITY_M_S2 <= raw_norm)
                       & (raw_norm <= high * STANDARD_GRAVITY_M_S2))
    outside = np.logical_not((ACC_MEDIAN_NORM_MIN_G <= norm_g) & (norm_g <= ACC_MEDIAN_NORM_MAX_G))
    return looks_like_g, looks_like_m_s2, outside


def acc_unit_problems(owner: str, unit: str, raw: np.ndarray, acc_g: np.ndarray, *,
                      medians: tuple[float, float] | None = None) -> list[str]:
    """Unit plausibility of one accelerometer from its median norm.

    Parameters
    ----------
    owner : str
        Who the samples belong to, e.g. ``"sensor 'chest' (columns chest.acc_*)"``.
    unit : str
        The declared unit, ``"m/s^2"`` or ``"g"``.
    raw, acc_g : numpy.ndarray
        (N, 3) values as stored and converted to g.
    medians : tuple of float, optional
        The median norms of ``raw`` and ``acc_g`` if already computed (``_median_norms``).

    Returns
    -------
    list of str
        One problem, or none.
    """
    raw_norm, norm_g = (float(_median_norms(raw)), float(_median_norms(acc_g))) if medians is None else medians
    looks_like_g, looks_like_m_s2, outside = _acc_unit_cases(np.asarray(unit), raw_norm, norm_g)
    if looks_like_g:
        return [
            f"{owner}: median accelerometer norm is {raw_norm:.4g} m/s^2 but about "
            f"{STANDARD_GRAVITY_M_S2:.2f} is expected; acc_unit is 'm/s^2' but the data looks like g"
        ]
    if looks_like_m_s2:
        return [
            f"{owner}: median accelerometer norm is {raw_norm:.4g} g but about 1 is "
            "expected; acc_unit is 'g' but the data looks like m/s^2"
        ]
    if outside:
        return [
            f"{owner}: median accelerometer norm {norm_g:.4g} g (after conversion from "
            f"{unit!r}) is outside [{ACC_MEDIAN_NORM_MIN_G:g}, {ACC_MEDIAN_NORM_MAX_G:g}] g; "
            "wrong unit, or not specific force?"
        ]
    return []


def _abs_percentiles(values: np.ndarray) -> np.ndarray:
    """The :data:`GYR_RAD_S_PERCENTILE` percentile of ``|value|`` over the samples, per column (axis 0)."""
    return np.percentile(np.abs(values), GYR_RAD_S_PERCENTILE, axis=0)


def _looks_like_deg_s(value_rad_s: float | np.ndarray) -> bool | np.ndarray:
    """Whether a :data:`GYR_RAD_S_PERCENTILE` percentile of ``|value|`` (or a bound above it) is beyond rad/s."""
    return value_rad_s > GYR_RAD_S_MAX_PERCENTILE_RAD_S


def gyr_unit_problems(owner: str, columns: Sequence[str], unit: str, raw: np.ndarray, *,
                      percentiles: np.ndarray | None = None) -> list[str]:
    """Unit plausibility of one gyroscope from its magnitudes (declared rad/s but looks like deg/s).

    Parameters
    ----------
    owner : str
        Who the samples belong to, e.g. ``"sensor 'chest'"``.
    columns : sequence of str
        The names of the three axes.
    unit : str
        The declared unit, ``"rad/s"`` or ``"deg/s"``.
    raw : numpy.ndarray
        (N, 3) values as stored.
    percentiles : numpy.ndarray, optional
        (3,) ``_abs_percentiles(raw)`` if already computed.

    Returns
    -------
    list of str
        One problem, or none.
    """
    if unit != "rad/s":
        return []
    percentile = _abs_percentiles(raw) if percentiles is None else percentiles
    axis = int(np.argmax(percentile))
    if _looks_like_deg_s(percentile[axis]):
        return [
            f"{owner} ({columns[axis]}): {GYR_RAD_S_PERCENTILE:g}th percentile of |value| is "
            f"{percentile[axis]:.4g} rad/s (> {GYR_RAD_S_MAX_PERCENTILE_RAD_S:g}); gyr_unit is 'rad/s' but the "
            "data looks like deg/s"
        ]
    return []


def _beyond_range(peak: float | np.ndarray, full_scale: float | np.ndarray) -> bool | np.ndarray:
    """Whether a largest ``|value|`` exceeds the declared range by more than :data:`RANGE_TOLERANCE_FRACTION`."""
    return peak > full_scale * (1.0 + RANGE_TOLERANCE_FRACTION)


def range_problems(owner: str, columns: Sequence[str], values: np.ndarray, full_scale: float, unit_text: str,
                   range_column: str, time_s: np.ndarray) -> list[str]:
    """Values beyond the declared range (+ :data:`RANGE_TOLERANCE_FRACTION`).

    Parameters
    ----------
    owner : str
        Who the samples belong to, e.g. ``"sensor 'chest'"``.
    columns : sequence of str
        The names of the three axes.
    values : numpy.ndarray
        (N, 3) values in the range's unit (g or deg/s).
    full_scale : float
        The declared range.
    unit_text, range_column : str
        Its unit and the ``sensors.csv`` column it comes from.
    time_s : numpy.ndarray
        Sample times.

    Returns
    -------
    list of str
        One problem, or none.
    """
    magnitude = np.abs(values)
    row, axis = np.unravel_index(int(np.argmax(magnitude)), magnitude.shape)
    peak = float(magnitude[row, axis])
    if _beyond_range(peak, full_scale):
        return [
            f"{owner} ({columns[axis]}): |value| reaches {peak:.4g} {unit_text} at {row_text(row, time_s)}, "
            f"which exceeds the declared {range_column} {full_scale:g} by more than "
            f"{RANGE_TOLERANCE_FRACTION:.0%}: wrong unit or range"
        ]
    return []


def saturated_rows(values: np.ndarray, full_scale: float) -> np.ndarray:
    """Which rows have any axis at the saturation level (:data:`SATURATION_LEVEL_FRACTION`).

    Parameters
    ----------
    values : numpy.ndarray
        (N, 3) values in the range's unit, or (S, N, 3) for S sensors.
    full_scale : float or numpy.ndarray
        The declared range (or the S ranges).

    Returns
    -------
    numpy.ndarray
        (N,) bool (or (S, N)).
    """
    return (np.abs(values) >= _saturation_level(full_scale)[..., None, None]).any(axis=-1)


def _saturation_level(full_scale: float | np.ndarray) -> np.ndarray:
    """The ``|value|`` from which a sample is saturated (:data:`SATURATION_LEVEL_FRACTION` of the range)."""
    return SATURATION_LEVEL_FRACTION * np.asarray(full_scale, dtype=float)


def array_problems(acc: np.ndarray | None, gyr: np.ndarray | None, owner_acc: str, owner_gyr: str) -> list[str]:
    """The checks that apply to bare arrays: impossible magnitude, stuck, flat-lined.

    What :func:`analysis.method.calibration.calibrate` runs on its inputs (finite values are
    checked by :mod:`analysis.checks` before).

    Parameters
    ----------
    acc, gyr : numpy.ndarray or None
        (N, 3) specific force, m/s^2, and angular velocity, rad/s, of one sensor (either may
        be ``None``; the stuck rules need both).
    owner_acc, owner_gyr : str
        Their names in messages, e.g. ``"motion_acc[1]"`` (the axes are named ``axis x`` ...).

    Returns
    -------
    list of str
        Every problem found (the first of each instrument stops its later checks).
    """
    columns = tuple(f"axis {axis}" for axis in _AXES)
    problems = []
    for quantity, values, owner in (("acc", acc, owner_acc), ("gyr", gyr, owner_gyr)):
        if values is None:
            continue
        found = impossible_problems(values, quantity, owner, columns)
        if not found and acc is not None and gyr is not None:
            stuck = stuck_acc_problems if quantity == "acc" else stuck_gyr_problems
            found = stuck(acc, gyr, owner, "all axes")
        if not found:
            found = flatline_problems(values, quantity, owner, columns)
        problems += found
    return problems


# --------------------------------------------------------------------------------------
# Flags
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Clipping:
    """Runs of one instrument at its channels' extremes (:func:`clipping`).

    Attributes
    ----------
    runs : int
        Number of clipping runs (over the three axes).
    samples : numpy.ndarray
        (N,) bool: the rows inside any clipping run.
    level : float
        Largest ``|value|`` of a clipping run (SI units), 0 when there is none.
    """

    runs: int
    samples: np.ndarray
    level: float


def clipping(values: np.ndarray, quantity: str, *, held: tuple | None = None) -> Clipping:
    """Clipping runs: :data:`CLIP_MIN_RUN_SAMPLES` or more samples of one value at the channel's extreme.

    Only values of at least :data:`CLIP_MIN_LEVEL_ACC_G` (:data:`CLIP_MIN_LEVEL_GYR_DPS`) can be a
    range limit.  Unlike saturation (:func:`saturated_rows`) it needs no declared range: it finds
    a device whose range is lower than declared.

    Parameters
    ----------
    values : numpy.ndarray
        (N, 3) samples, m/s^2 (``quantity="acc"``) or rad/s (``"gyr"``).
    quantity : str
        ``"acc"`` or ``"gyr"``.
    held : tuple, optional
        The held runs of ``values`` if already found (``_held_runs`` with :data:`CLIP_MIN_RUN_SAMPLES`).

    Returns
    -------
    Clipping
        The runs, the rows they cover and their level.
    """
    found, extreme = _held_runs(values, CLIP_MIN_RUN_SAMPLES, quantity) if held is None else held
    runs_found, samples, level = _clipped(values[None], found, extreme)
    return Clipping(runs=int(runs_found[0]), samples=samples[0], level=float(level[0]))


def _clipped(values: np.ndarray, found: np.ndarray, extreme: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`clipping` of S sensors at once: (S, N, 3) values, held runs whose first column is ``3 * sensor + axis``.

    Returns the runs (S,), the rows inside any run (S, N) and the largest ``|value|`` of a run (S,; 0 without).
    """
    count, n = values.shape[:2]
    found = found[extreme & (found[:, 2] - found[:, 1] >= CLIP_MIN_RUN_SAMPLES)]
    sensor, axis = np.divmod(found[:, 0], 3)
    rows = np.zeros((count, n + 1), dtype=np.intp)
    np.add.at(rows, (sensor, found[:, 1]), 1)
    np.add.at(rows, (sensor, found[:, 2]), -1)
    level = np.zeros(count)
    np.maximum.at(level, sensor, np.abs(values[sensor, found[:, 1], axis]))
    return np.bincount(sensor, minlength=count), np.cumsum(rows, axis=1)[:, :-1] > 0, level


@dataclass(frozen=True)
class TimeGaps:
    """Dropped samples in ``time_s`` (:func:`time_gaps`).

    Attributes
    ----------
    gaps : int
        Steps longer than :data:`GAP_MIN_PERIODS` sample periods.
    missing_samples : int
        Samples missing in them (each gap: its length in periods, rounded, minus 1).
    longest_s : float
        The longest step, s (one sample period when there is no gap).
    first_row : int or None
        The first sample after the first gap.
    """

    gaps: int
    missing_samples: int
    longest_s: float
    first_row: int | None


def time_gaps(time_s: np.ndarray, sampling_rate_hz: float) -> TimeGaps:
    """Dropped-sample bursts: steps of ``time_s`` longer than :data:`GAP_MIN_PERIODS` periods.

    Parameters
    ----------
    time_s : numpy.ndarray
        (N,) strictly increasing sample times, s.
    sampling_rate_hz : float
        The declared rate, Hz.

    Returns
    -------
    TimeGaps
        Their count, the missing samples, the longest step and where the first one ends.
    """
    periods = np.diff(time_s) * sampling_rate_hz
    gap = periods > GAP_MIN_PERIODS
    first = np.flatnonzero(gap)
    return TimeGaps(
        gaps=int(gap.sum()),
        missing_samples=int(np.sum(np.rint(periods[gap]) - 1)),
        longest_s=float(periods.max() / sampling_rate_hz) if periods.size else 0.0,
        first_row=int(first[0]) + 1 if first.size else None,
    )


def gap_problems(gaps: TimeGaps, n_samples: int, time_s: np.ndarray, column: str = "time_s") -> list[str]:
    """An error when more than :data:`MAX_MISSING_FRACTION` of the samples are missing.

    Parameters
    ----------
    gaps : TimeGaps
        From :func:`time_gaps`.
    n_samples : int
        Samples present.
    time_s : numpy.ndarray
        Sample times (quoted with the first gap).
    column : str
        The time column's name.

    Returns
    -------
    list of str
        One problem, or none.
    """
    expected = n_samples + gaps.missing_samples
    if not gaps.gaps or gaps.missing_samples <= MAX_MISSING_FRACTION * expected:
        return []
    return [
        f"column {column!r}: {gaps.missing_samples} of {expected} samples missing "
        f"({gaps.missing_samples / expected:.2%} > {MAX_MISSING_FRACTION:.0%} allowed) in {gaps.gaps} gap(s) "
        f"longer than {GAP_MIN_PERIODS:g} sample periods, the longest {gaps.longest_s:.4g} s, the first before "
        f"{row_text(gaps.first_row, time_s)}: dropped-sample bursts (fill or cut them upstream)"
    ]


@dataclass(frozen=True)
class GyrUnitCheck:
    """The gyroscope's unit judged from the data (:func:`gyr_unit_check`).

    Attributes
    ----------
    verdict : str
        ``"consistent"`` (the declared unit fits), ``"x57.3"`` (the gyroscope reads 57.3 times too
        little: rad/s declared as deg/s), ``"/57.3"`` (57.3 times too much: deg/s declared as
        rad/s), or ``"no verdict"``.
    ratio : float or None
        The gyroscope's tilt change over the accelerometer's, summed over the judged pairs of
        still moments (about 1 for the right unit, 1/57.3 for rad/s declared as deg/s).
    errors_deg : dict
        Median angle between the accelerometer's tilt and the gyroscope's prediction, deg, per
        scale (``"declared"``, ``"x57.3"``, ``"/57.3"``); empty without a judged pair.
    pairs : int
        Judged pairs of still moments.
    note : str
        Why there is no verdict, or what was compared.
    """

    verdict: str
    ratio: float | None
    errors_deg: dict
    pairs: int
    note: str

    @property
    def wrong(self) -> bool:
        """The declared unit does not fit (``verdict`` is a scale)."""
        return self.verdict in _UNIT_SCALES and self.verdict != "declared"


def _still_moments(acc: np.ndarray, sampling_rate_hz: float, one_g: np.ndarray | None = None) -> tuple:
    """The still blocks (:data:`UNIT_STILL_BLOCK_S`) of S accelerometers, (S, N, 3) m/s^2, in one pass.

    Returns ``(sensor, centres, directions)``: per still block its sensor, centre sample and unit
    mean direction, ordered by sensor, then time.  ``one_g`` is each sensor's median norm
    (``_median_norms(acc)``) if already known.
    """
    size = max(2, int(round(UNIT_STILL_BLOCK_S * sampling_rate_hz)))
    count = acc.shape[1] // size
    if count < 2:
        return np.zeros(0, dtype=np.intp), np.zeros(0, dtype=np.intp), np.zeros((0, 3))
    # (samples of a block, S, blocks, 3): the sums over a block's samples run one sample after the other, as in an
    # (N, 3) array of one sensor, over every sensor and block at once
    by_sample = np.ascontiguousarray(acc[:, : count * size].reshape(acc.shape[0], count, size, 3).transpose(2, 0, 1, 3))
    mean = np.add.reduce(by_sample, axis=0) / size  # (S, blocks, 3); by_sample.mean(axis=0) to the bit
    deviation = by_sample - mean
    np.multiply(deviation, deviation, out=deviation)
    spread_g = _norms(np.sqrt(np.add.reduce(deviation, axis=0) / size)) / STANDARD_GRAVITY_M_S2  # by_sample.std
    norm = _norms(mean)
    one_g = _median_norms(acc) if one_g is None else one_g  # (S,): each sensor's 1 g
    steady = np.abs(norm / one_g[:, None] - 1.0) <= UNIT_STILL_NORM_TOLERANCE
    sensor, rows = np.nonzero((spread_g <= UNIT_STILL_MAX_SD_G) & steady)
    return sensor, rows * size + size // 2, mean[sensor, rows] / norm[sensor, rows, None]


def _still_blocks(acc: np.ndarray, sampling_rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """Centre samples and unit mean directions of the still blocks (:data:`UNIT_STILL_BLOCK_S`)."""
    return _still_moments(acc[None], sampling_rate_hz)[1:]


def _angles_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise angles between two (K, 3) arrays of vectors, deg."""
    (a0, a1, a2), (b0, b1, b2) = a.T, b.T
    cross = np.stack((a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0), axis=-1)  # numpy.cross, written out
    return np.degrees(np.arctan2(_norms(cross), (a0 * b0 + a1 * b1) + a2 * b2))


def gyr_unit_check(acc: np.ndarray, gyr: np.ndarray, sampling_rate_hz: float, *,
                   still: tuple | None = None) -> GyrUnitCheck:
    """Does the gyroscope's unit fit the accelerometer?  The tilt between still moments, both ways.

    At a still moment (a block of :data:`UNIT_STILL_BLOCK_S` whose accelerometer SD is at most
    :data:`UNIT_STILL_MAX_SD_G` and whose mean norm is the sensor's 1 g within
    :data:`UNIT_STILL_NORM_TOLERANCE`) the accelerometer gives the direction of gravity.  Between
    two consecutive still moments whose directions differ by :data:`UNIT_MIN_TILT_DEG` or more
    (and at most :data:`UNIT_MAX_GAP_S` apart), the gyroscope integrated over the motion in between
    (:func:`analysis.frames.interval_quaternions`, the attitude of
    :func:`analysis.frames.attitude_quaternions` from one to the other) must turn the first direction
    into the second.
    The median angle between its prediction and the accelerometer's direction is computed for the
    declared unit and for the two deg/s <-> rad/s mix-ups (57.3 times more, 57.3 times less); a
    scale wins when its error is :data:`UNIT_CLEAR_FACTOR` times smaller than the others'.

    Parameters
    ----------
    acc : numpy.ndarray
        (N, 3) specific force, m/s^2.
    gyr : numpy.ndarray
        (N, 3) angular velocity in rad/s *as declared* (converted with the declared unit).
    sampling_rate_hz : float
        Sampling rate, Hz.
    still : tuple, optional
        The still moments of ``acc`` if already found (``_still_blocks``: centres, directions).

    Returns
    -------
    GyrUnitCheck
        The verdict and its figures; ``"no verdict"`` (with the reason) without tilt changes
        between still moments (quiet stance only, continuous walking) or when no scale is clearly
        best.
    """
    centres, directions = _still_blocks(acc, sampling_rate_hz) if still is None else still
    moments = (np.zeros(centres.shape[0], dtype=np.intp), centres, directions)
    return _gyr_unit_checks(gyr[None], sampling_rate_hz, moments)[0]


def _gyr_unit_checks(gyr: np.ndarray, sampling_rate_hz: float, moments: tuple) -> list[GyrUnitCheck]:
    """:func:`gyr_unit_check` of S sensors at once: (S, N, 3) gyroscopes, their still moments (:func:`_still_moments`).

    The pairs of still moments of every sensor are judged together: one angle computation, one
    integration of every pair's own samples under the three scales (each pair's turn does not
    depend on the others, so the same figures as one sensor at a time), one rotation of every pair.
    """
    count, n = gyr.shape[:2]
    sensor, centres, directions = moments
    sizes = np.bincount(sensor, minlength=count)
    offsets = np.cumsum(sizes) - sizes  # each sensor's first still moment
    tilt = _angles_deg(directions[:-1], directions[1:])  # consecutive moments; a pair across two sensors is not used
    gap_s = np.diff(centres) / sampling_rate_hz
    same = sensor[:-1] == sensor[1:]
    judged = np.flatnonzero(same & (tilt >= UNIT_MIN_TILT_DEG) & (gap_s <= UNIT_MAX_GAP_S))
    checks_found: list = [None] * count
    for index in np.flatnonzero(sizes < 2):  # per sensor without two still moments
        checks_found[index] = GyrUnitCheck("no verdict", None, {}, 0, f"fewer than 2 still moments "
                                           f"({UNIT_STILL_BLOCK_S:g} s, accelerometer SD <= {UNIT_STILL_MAX_SD_G:g} g)")
    judged_sensor = sensor[judged]
    unpaired = np.flatnonzero((sizes >= 2) & (np.bincount(judged_sensor, minlength=count) == 0))  # no pair
    for index, largest in zip(unpaired, _largest_tilts(tilt, offsets, sizes, unpaired).tolist()):
        checks_found[index] = GyrUnitCheck("no verdict", None, {}, 0, f"too little rotation: no two still moments "
                                           f"within {UNIT_MAX_GAP_S:g} s whose tilt differs by {UNIT_MIN_TILT_DEG:g} "
                                           f"deg or more (largest {largest:.3g} deg)")
    if not judged.size:
        return checks_found
    spans, row = np.unique(judged_sensor, return_inverse=True)  # the judged sensors; each pair's row among them
    scales = np.array(list(_UNIT_SCALES.values()))
    turns = _pair_turns(gyr, judged_sensor, centres[judged], centres[judged + 1], scales, sampling_rate_hz)
    before, after = directions[judged], directions[judged + 1]
    predicted = Rotation.from_quat(turns.reshape(-1, 4)).inv().apply(np.tile(before, (scales.size, 1)))
    error_deg = _angles_deg(predicted, np.tile(after, (scales.size, 1))).reshape(scales.size, -1)
    turned_deg = _angles_deg(np.tile(before, (scales.size, 1)), predicted).reshape(scales.size, -1)
    bounds = np.searchsorted(row, np.arange(spans.size + 1))  # the pairs are ordered by sensor
    medians = _segment_medians(error_deg, bounds).tolist()  # (scales, judged sensors)
    for number, (index, low, high) in enumerate(zip(spans, bounds[:-1], bounds[1:])):  # per judged sensor
        errors = {name: medians[k][number] for k, name in enumerate(_UNIT_SCALES)}
        ratio = float(np.sum(turned_deg[0, low:high])) / float(np.sum(tilt[judged[low:high]]))
        checks_found[index] = _unit_verdict(errors, ratio, high - low)
    return checks_found


#: Most samples (pairs times the longest pair among them) integrated at once by :func:`_pair_turns`: the
#: pairs are taken shortest first in chunks of at most this padded size (about 25 MB of quaternions under
#: the three scales), so that many short pairs beside a long one of a long recording are not all padded to it.
UNIT_CHUNK_SAMPLES: int = 1 << 18


def _pair_turns(gyr: np.ndarray, sensor: np.ndarray, start: np.ndarray, stop: np.ndarray, scales: np.ndarray,
                sampling_rate_hz: float) -> np.ndarray:
    """The turn of each pair's own samples (``gyr[sensor[p], start[p]:stop[p] + 1]``) under each scale: (scales, P, 4).

    :func:`analysis.frames.interval_quaternions` of the pairs in chunks of at most
    :data:`UNIT_CHUNK_SAMPLES` padded samples, shortest first; a pair's turn does not depend on its
    chunk's padding, so the chunks give the turns of one call to the bit.
    """
    n = gyr.shape[1]
    steps = stop - start
    order = np.argsort(steps, kind="stable")
    turns = np.empty((scales.size, steps.size, 4))
    first = 0
    while first < steps.size:  # per chunk of pairs
        padded = np.arange(1, steps.size - first + 1) * (steps[order[first:]] + 1)  # pairs x their longest + 1
        last = first + max(1, int(np.searchsorted(padded, UNIT_CHUNK_SAMPLES, side="right")))
        chunk = order[first:last]
        samples = np.minimum(start[chunk, None] + np.arange(int(steps[chunk].max()) + 1), n - 1)  # beyond: not used
        window = gyr[sensor[chunk, None], samples]  # (pairs, longest + 1, 3): each pair's own samples
        turns[:, chunk] = interval_quaternions(window * scales[:, None, None, None], steps[chunk], sampling_rate_hz)
        first = last
    return turns


def _largest_tilts(tilt: np.ndarray, offsets: np.ndarray, sizes: np.ndarray, sensors: np.ndarray) -> np.ndarray:
    """The largest of the ``sizes - 1`` tilts between consecutive still moments of each of ``sensors`` (sizes >= 2)."""
    if not sensors.size:
        return np.zeros(0)
    starts, stops = offsets[sensors], offsets[sensors] + sizes[sensors] - 1  # tilt[k]: moments k and k + 1
    index = np.concatenate([np.arange(start, stop) for start, stop in zip(starts.tolist(), stops.tolist())])
    return np.maximum.reduceat(tilt[index], np.cumsum(stops - starts) - (stops - starts))


def _segment_medians(values: np.ndarray, bounds: np.ndarray) -> np.ndarray:
    """``numpy.median`` of every row of ``values`` over each segment ``bounds[i]:bounds[i + 1]`` (each non-empty).

    One sort per row for all segments; the median of an even count is the mean of the two middle
    values as ``numpy.median`` forms it (their sum halved), so every median is numpy's to the bit.
    """
    low, high = bounds[:-1], bounds[1:]
    if not np.isfinite(values[:, low[0]: high[-1]]).all():  # numpy's NaN rules, segment by segment
        return np.array([[np.median(row[a:b]) for a, b in zip(low.tolist(), high.tolist())] for row in values])
    segment = np.repeat(np.arange(low.size), high - low)
    ordered = np.stack([row[np.lexsort((row, segment))] for row in values[:, low[0]: high[-1]]])
    first = (low - low[0]) + (high - low - 1) // 2
    second = (low - low[0]) + (high - low) // 2
    return np.where((high - low) % 2 == 1, ordered[:, first], (ordered[:, first] + ordered[:, second]) / 2.0)


def _unit_verdict(errors: dict, ratio: float, pairs: int) -> GyrUnitCheck:
    """The verdict of :func:`gyr_unit_check` from the median tilt errors of the three scales."""
    best = min(errors, key=errors.get)
    others = [errors[name] for name in errors if name != best]
    figures = ", ".join(f"{name} {value:.3g} deg" for name, value in errors.items())
    if all(UNIT_CLEAR_FACTOR * errors[best] <= other for other in others):
        verdict = "consistent" if best == "declared" else best
        note = f"{pairs} pair(s) of still moments; median tilt error {figures}"
    else:
        verdict = "no verdict"
        note = f"inconclusive: no scale fits {UNIT_CLEAR_FACTOR:g} times better ({figures})"
    return GyrUnitCheck(verdict, ratio, errors, int(pairs), note)


# --------------------------------------------------------------------------------------
# One sensor of a recording (the loader's loop body)
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class SensorChecks:
    """What :func:`sensor_checks` found for one sensor of one recording.

    Attributes
    ----------
    problems : list of str
        Errors (empty when the sensor passes).
    acc_saturated, gyr_saturated : int
        Saturated rows (:func:`saturated_rows`).
    faults : dict
        The sensor's row of :attr:`analysis.layout.Recording.faults` (:data:`FAULT_COLUMNS`).
    """

    problems: list
    acc_saturated: int
    gyr_saturated: int
    faults: dict


def _names(sensor_id: str, quantity: str) -> tuple[str, tuple[str, ...], str]:
    """Owner, single-column and group labels of one instrument of a sensor in loader messages."""
    channels = [f"{sensor_id}.{quantity}_{axis}" for axis in _AXES]
    return f"sensor {sensor_id!r}", tuple(f"column {c}" for c in channels), "columns " + ", ".join(channels)


@dataclass(frozen=True)
class _SensorFigures:
    """What :func:`recording_checks` computes for every sensor at once and :func:`sensor_checks` uses."""

    acc_held: tuple  # _held_runs of the accelerometer (m/s^2) and gyroscope (rad/s), CLIP_MIN_RUN_SAMPLES
    gyr_held: tuple
    acc_medians: tuple  # acc_unit_problems: median norms as stored and in g
    gyr_percentiles: np.ndarray | None  # gyr_unit_problems: (3,) percentiles of |value| as stored (None: computed)
    still: tuple | None  # gyr_unit_check: the still moments (centres, directions)
    varies: tuple = (None, None)  # the stuck rules: whether the stored accelerometer and gyroscope vary


def sensor_checks(sensor_id: str, *, acc_unit: str, gyr_unit: str, acc_range_g: float, gyr_range_dps: float,
                  acc_raw: np.ndarray, gyr_raw: np.ndarray, acc_m_s2: np.ndarray, gyr_rad_s: np.ndarray,
                  time_s: np.ndarray, sampling_rate_hz: float, gaps: TimeGaps,
                  figures: _SensorFigures | None = None) -> SensorChecks:
    """Every signal check of one sensor of one recording, in the order of the module notes.

    Parameters
    ----------
    sensor_id : str
        The sensor (named in every message with its columns ``<sensor_id>.acc_x`` ...).
    acc_unit, gyr_unit : str
        Declared units (``sensors.csv``).
    acc_range_g, gyr_range_dps : float
        Declared ranges.
    acc_raw, gyr_raw : numpy.ndarray
        (N, 3) values as stored in the file.
    acc_m_s2, gyr_rad_s : numpy.ndarray
        The same converted with the declared units.
    time_s : numpy.ndarray
        (N,) sample times, s.
    sampling_rate_hz : float
        Declared rate, Hz.
    gaps : TimeGaps
        The recording's dropped samples (:func:`time_gaps`), copied into the flags.
    figures : optional
        The figures :func:`recording_checks` computed for all sensors at once (the same rules).

    Returns
    -------
    SensorChecks
        The errors, saturation counts and the row of flags.
    """
    acc_owner, acc_columns, acc_group = _names(sensor_id, "acc")
    gyr_owner, gyr_columns, gyr_group = _names(sensor_id, "gyr")
    n_samples = acc_raw.shape[0]
    acc_g = acc_m_s2 / STANDARD_GRAVITY_M_S2
    gyr_dps = np.rad2deg(gyr_rad_s)
    if figures is None:
        figures = _SensorFigures(
            _held_runs(acc_m_s2, CLIP_MIN_RUN_SAMPLES, "acc"), _held_runs(gyr_rad_s, CLIP_MIN_RUN_SAMPLES, "gyr"),
            (float(_median_norms(acc_raw)), float(_median_norms(acc_g))),
            _abs_percentiles(gyr_raw) if gyr_unit == "rad/s" else None, None)
    acc_held, gyr_held = figures.acc_held, figures.gyr_held

    acc_problems = impossible_problems(acc_m_s2, "acc", acc_owner, acc_columns, time_s)
    gyr_problems = impossible_problems(gyr_rad_s, "gyr", gyr_owner, gyr_columns, time_s)
    if not (acc_problems or gyr_problems):  # the stuck rules read both instruments
        acc_problems = stuck_acc_problems(acc_raw, gyr_rad_s, acc_owner, acc_group, varies=figures.varies[0])
        gyr_problems = stuck_gyr_problems(acc_m_s2, gyr_raw, gyr_owner, gyr_group, varies=figures.varies[1])
    acc_problems = (acc_problems
                    or acc_unit_problems(f"{acc_owner} (columns {sensor_id}.acc_*)", acc_unit, acc_raw, acc_g,
                                          medians=figures.acc_medians)
                    or range_problems(acc_owner, acc_columns, acc_g, acc_range_g, "g", "acc_range_g", time_s)
                    or flatline_problems(acc_m_s2, "acc", acc_owner, acc_columns, time_s, held=acc_held))
    gyr_problems = (gyr_problems
                    or gyr_unit_problems(gyr_owner, gyr_columns, gyr_unit, gyr_raw, percentiles=figures.gyr_percentiles)
                    or range_problems(gyr_owner, gyr_columns, gyr_dps, gyr_range_dps, "deg/s", "gyr_range_dps", time_s)
                    or flatline_problems(gyr_rad_s, "gyr", gyr_owner, gyr_columns, time_s, held=gyr_held))
    valid = not (acc_problems or gyr_problems)

    acc_saturated = saturated_rows(acc_g, acc_range_g) if not acc_problems else np.zeros(n_samples, dtype=bool)
    gyr_saturated = saturated_rows(gyr_dps, gyr_range_dps) if not gyr_problems else np.zeros(n_samples, dtype=bool)
    none = Clipping(0, np.zeros(n_samples, dtype=bool), 0.0)
    acc_clipped = clipping(acc_m_s2, "acc", held=acc_held) if not acc_problems else none
    gyr_clipped = clipping(gyr_rad_s, "gyr", held=gyr_held) if not gyr_problems else none
    for quantity, saturated, clipped, found in (("acc", acc_saturated, acc_clipped, acc_problems),
                                                ("gyr", gyr_saturated, gyr_clipped, gyr_problems)):
        if not found:
            found += _saturation_problems(sensor_id, quantity, int(saturated.sum()),
                                          int(np.count_nonzero(saturated | clipped.samples)), clipped.runs,
                                          clipped.level, n_samples)

    unit = (gyr_unit_check(acc_m_s2, gyr_rad_s, sampling_rate_hz, still=figures.still) if valid
            else GyrUnitCheck("no verdict", None, {}, 0, "not checked (the sensor has another problem)"))
    gyr_problems += _unit_problems(gyr_owner, gyr_group, gyr_unit, unit)
    row = _fault_row(sensor_id, acc_clipped.runs, int(acc_clipped.samples.sum()), gyr_clipped.runs,
                     int(gyr_clipped.samples.sum()), unit, gaps)
    return SensorChecks(acc_problems + gyr_problems, int(acc_saturated.sum()), int(gyr_saturated.sum()), row)


def _too_many(samples: int | np.ndarray, n_samples: int, quantity: str) -> bool | np.ndarray:
    """Whether more than :data:`MAX_SATURATED_FRACTION` (:data:`MAX_GYR_SATURATED_FRACTION`) of the samples are lost."""
    return samples / n_samples > (MAX_SATURATED_FRACTION if quantity == "acc" else MAX_GYR_SATURATED_FRACTION)


def _saturation_problems(sensor_id: str, quantity: str, saturated: int, lost: int, clipped_runs: int,
                         clipped_level: float, n_samples: int) -> list[str]:
    """Too many saturated (:data:`MAX_SATURATED_FRACTION`, ...) or saturated-or-clipped samples of an instrument."""
    name, limit, unit, per_unit = (("accelerometer", MAX_SATURATED_FRACTION, "g", STANDARD_GRAVITY_M_S2)
                                   if quantity == "acc" else
                                   ("gyroscope", MAX_GYR_SATURATED_FRACTION, "deg/s", np.pi / 180))
    if _too_many(saturated, n_samples, quantity):
        return [
            f"sensor {sensor_id!r}: {name} saturated in {saturated} of {n_samples} samples "
            f"({saturated / n_samples:.2%} > {limit:.0%} allowed; |value| >= {SATURATION_LEVEL_FRACTION:g} x "
            "declared range)"
        ]
    if _too_many(lost, n_samples, quantity):
        return [
            f"sensor {sensor_id!r}: {name} clipped: {clipped_runs} run(s) of {CLIP_MIN_RUN_SAMPLES} or more "
            f"samples at one extreme value (up to {clipped_level / per_unit:.4g} {unit}, below the declared "
            f"range), saturated or clipped in {lost} of {n_samples} samples ({lost / n_samples:.2%} > "
            f"{limit:.0%} allowed); the device's range is lower than declared?"
        ]
    return []


def _unit_problems(gyr_owner: str, gyr_group: str, gyr_unit: str, unit: GyrUnitCheck) -> list[str]:
    """The error of a gyroscope whose unit check (:func:`gyr_unit_check`) says its declared unit is wrong."""
    if not unit.wrong:
        return []
    otherwise = "reads 57.3 times too little" if unit.verdict == "x57.3" else "reads 57.3 times too much"
    looks = {("deg/s", "x57.3"): "looks like rad/s", ("rad/s", "/57.3"): "looks like deg/s"}.get(
        (gyr_unit, unit.verdict), otherwise)
    return [
        f"{gyr_owner} ({gyr_group}): gyr_unit is {gyr_unit!r} but the data {looks}: between "
        f"{unit.pairs} pair(s) of still moments the accelerometer's tilt changes by {UNIT_MIN_TILT_DEG:g} deg or "
        f"more, and the gyroscope integrated as {gyr_unit} turns {unit.ratio:.3g} times as far (median tilt error "
        f"{unit.errors_deg['declared']:.3g} deg; {unit.errors_deg[unit.verdict]:.3g} deg when scaled "
        f"{unit.verdict})"
    ]


def _fault_row(sensor_id: str, acc_runs: int, acc_samples: int, gyr_runs: int, gyr_samples: int,
               unit: GyrUnitCheck, gaps: TimeGaps) -> dict:
    """One row of :attr:`analysis.layout.Recording.faults` (:data:`FAULT_COLUMNS`)."""
    return {
        "sensor_id": sensor_id,
        "acc_clipped_runs": acc_runs,
        "acc_clipped_samples": acc_samples,
        "gyr_clipped_runs": gyr_runs,
        "gyr_clipped_samples": gyr_samples,
        "gyr_unit_verdict": unit.verdict,
        "gyr_unit_ratio": unit.ratio,
        "gyr_unit_error_deg": unit.errors_deg.get("declared"),
        "gyr_unit_pairs": unit.pairs,
        "gyr_unit_note": unit.note,
        "dropped_gaps": gaps.gaps,
        "dropped_samples": gaps.missing_samples,
        "longest_gap_s": gaps.longest_s,
        "flagged": bool(acc_runs or gyr_runs or gaps.gaps),
    }


def _g_medians(acc: np.ndarray, one_g: np.ndarray) -> np.ndarray:
    """Median norms in g of S accelerometers, (S, N, 3) m/s^2, as :func:`acc_unit_problems` decides on them.

    The median of the norms of ``acc / g`` and the median of the norms of ``acc`` (``one_g``,
    :func:`_median_norms`) over g differ by a few units of round-off (each norm is computed to a
    few ulps and a median is an order statistic): where ``one_g / g`` is further than
    :data:`_DECIDES_ALIKE` (relative) from the bounds of :data:`ACC_MEDIAN_NORM_MIN_G`,
    :data:`ACC_MEDIAN_NORM_MAX_G`, the rule decides alike on both, so only the other sensors'
    exact medians are computed.
    """
    near = one_g / STANDARD_GRAVITY_M_S2
    clear = ((near >= ACC_MEDIAN_NORM_MIN_G * (1.0 + _DECIDES_ALIKE))
             & (near <= ACC_MEDIAN_NORM_MAX_G * (1.0 - _DECIDES_ALIKE)))
    close = np.flatnonzero(~clear)
    near[close] = _median_norms(acc[close] / STANDARD_GRAVITY_M_S2)
    return near


#: Relative distance from a threshold beyond which two computations of one figure that differ by
#: round-off only (a few 1e-16) decide alike (:func:`_g_medians`).
_DECIDES_ALIKE: float = 1e-9


def recording_checks(sensors: Sequence, *, acc_raw: np.ndarray, gyr_raw: np.ndarray, acc_m_s2: np.ndarray,
                     gyr_rad_s: np.ndarray, time_s: np.ndarray, sampling_rate_hz: float,
                     gaps: TimeGaps) -> list[SensorChecks]:
    """:func:`sensor_checks` of every sensor of a recording, each rule run once on all sensors at once.

    Every figure over samples (largest values, held runs, median norms, still moments, clipping,
    saturation, the gyroscope-unit integration) comes from one numpy pass over the recording's
    (S, N, 3) arrays, and each rule's decision is taken for all sensors from them.  A sensor that
    any rule may find a problem in (a superset: e.g. a channel that never varies, a held run long
    enough to be a flat line) is then checked by :func:`sensor_checks` itself, which writes the
    messages; the others get their flags from the shared figures.  The results are
    :func:`sensor_checks`' to the bit.

    Parameters
    ----------
    sensors : sequence
        One row per sensor with ``sensor_id``, ``acc_unit``, ``gyr_unit``, ``acc_range_g``,
        ``gyr_range_dps`` (e.g. the validated rows of ``sensors.csv``).
    acc_raw, gyr_raw : numpy.ndarray
        (S, N, 3) values as stored in the file (or a sequence of S (N, 3) arrays).
    acc_m_s2, gyr_rad_s : numpy.ndarray
        (S, N, 3) the same converted with the declared units (or a sequence of S (N, 3) arrays).
    time_s : numpy.ndarray
        (N,) sample times, s.
    sampling_rate_hz : float
        Declared rate, Hz.
    gaps : TimeGaps
        The recording's dropped samples (:func:`time_gaps`).

    Returns
    -------
    list of SensorChecks
        One per sensor, in order.
    """
    acc_raw, gyr_raw = np.asarray(acc_raw, dtype=np.float64), np.asarray(gyr_raw, dtype=np.float64)  # read rarely
    acc_all, gyr_all = (np.ascontiguousarray(values, dtype=np.float64) for values in (acc_m_s2, gyr_rad_s))
    count, n = acc_all.shape[:2]
    acc_range = np.array([sensor.acc_range_g for sensor in sensors], dtype=np.float64)
    gyr_range = np.array([sensor.gyr_range_dps for sensor in sensors], dtype=np.float64)
    acc_unit = np.array([sensor.acc_unit for sensor in sensors])
    rad_s = np.array([sensor.gyr_unit == "rad/s" for sensor in sensors], dtype=bool)
    # a sensor with impossible values (1e200) overflows the figures below; it is checked by sensor_checks, which
    # reads them only in the rules' order, so the overflow is no warning here
    with np.errstate(over="ignore", invalid="ignore"):
        acc_peak, gyr_peak = (np.maximum(flat.max(axis=1), -flat.min(axis=1))  # (S,) largest |value|, m/s^2, rad/s
                              for flat in (acc_all.reshape(count, -1), gyr_all.reshape(count, -1)))
        # |x| / g and rad2deg(|x|) are monotonic: the largest converted value is the converted largest value
        acc_peak_g, gyr_peak_dps = acc_peak / STANDARD_GRAVITY_M_S2, np.rad2deg(gyr_peak)
        one_g = _median_norms(acc_all)
        raw_medians = one_g.copy()  # m/s^2 is stored as read (x 1.0)
        other = np.flatnonzero(acc_unit != "m/s^2")
        if other.size:
            raw_medians[other] = _median_norms(acc_raw[other])
        g_medians = _g_medians(acc_all, one_g)
        moments = _still_moments(acc_all, sampling_rate_hz, one_g)
        acc_held = _held_runs_stacked(acc_all, CLIP_MIN_RUN_SAMPLES, "acc")
        gyr_held = _held_runs_stacked(gyr_all, CLIP_MIN_RUN_SAMPLES, "gyr")
        # which sensors a rule may find a problem in (a superset; sensor_checks decides and says what)
        suspect = (_beyond_physical(acc_peak, "acc") | _beyond_physical(gyr_peak, "gyr")
                   | _constant(acc_held, n, count) | _constant(gyr_held, n, count)  # the stuck rules: no axis varies
                   | (rad_s & _looks_like_deg_s(gyr_peak))  # a percentile of |value| is at most its largest
                   | _beyond_range(acc_peak_g, acc_range) | _beyond_range(gyr_peak_dps, gyr_range))
        for held, values in ((acc_held, acc_all), (gyr_held, gyr_all)):
            suspect[held[0][_flatline_candidates(values, *held), 0] // 3] = True
        suspect |= np.logical_or.reduce(_acc_unit_cases(acc_unit, raw_medians, g_medians))
    acc_runs, acc_clipped, _ = _clipped(acc_all, *acc_held)
    gyr_runs, gyr_clipped, _ = _clipped(gyr_all, *gyr_held)
    acc_saturated = np.zeros((count, n), dtype=bool)
    gyr_saturated = np.zeros((count, n), dtype=bool)
    for saturated, peak, full_scale, values, convert in (
        (acc_saturated, acc_peak_g, acc_range, acc_all, lambda v: v / STANDARD_GRAVITY_M_S2),
        (gyr_saturated, gyr_peak_dps, gyr_range, gyr_all, np.rad2deg),
    ):
        reach = np.flatnonzero(~suspect & (peak >= _saturation_level(full_scale)))  # the others have none
        saturated[reach] = saturated_rows(convert(values[reach]), full_scale[reach])
    acc_counts, gyr_counts = acc_saturated.sum(axis=1), gyr_saturated.sum(axis=1)
    acc_lost = np.count_nonzero(acc_saturated | acc_clipped, axis=1)
    gyr_lost = np.count_nonzero(gyr_saturated | gyr_clipped, axis=1)
    suspect |= (_too_many(acc_counts, n, "acc") | _too_many(acc_lost, n, "acc") | _too_many(gyr_counts, n, "gyr")
                | _too_many(gyr_lost, n, "gyr"))
    clean = np.flatnonzero(~suspect)
    renumber = np.full(count, -1)
    renumber[clean] = np.arange(clean.size)
    keep = ~suspect[moments[0]]
    units = dict(zip(clean, _gyr_unit_checks(gyr_all[clean], sampling_rate_hz,
                                             (renumber[moments[0][keep]], moments[1][keep], moments[2][keep]))))
    found = []
    figures = zip(acc_counts.tolist(), gyr_counts.tolist(), acc_runs.tolist(), acc_clipped.sum(axis=1).tolist(),
                  gyr_runs.tolist(), gyr_clipped.sum(axis=1).tolist())
    for index, (sensor, (acc_count, gyr_count, *clipped)) in enumerate(zip(sensors, figures)):  # per sensor
        unit = units.get(index)
        if unit is not None and not unit.wrong:  # its flags; else sensor_checks, where a rule may object
            found.append(SensorChecks([], acc_count, gyr_count, _fault_row(sensor.sensor_id, *clipped, unit, gaps)))
            continue
        mine = moments[0] == index
        with np.errstate(over="ignore", invalid="ignore"):  # exact, for the message (used in the rules' order)
            g_median = float(_median_norms(acc_all[index] / STANDARD_GRAVITY_M_S2))
        figures = _SensorFigures(_held_runs_of_sensor(acc_held, index), _held_runs_of_sensor(gyr_held, index),
                                 (float(raw_medians[index]), g_median), None, (moments[1][mine], moments[2][mine]))
        found.append(sensor_checks(
            sensor.sensor_id, acc_unit=sensor.acc_unit, gyr_unit=sensor.gyr_unit, acc_range_g=sensor.acc_range_g,
            gyr_range_dps=sensor.gyr_range_dps, acc_raw=acc_raw[index], gyr_raw=gyr_raw[index],
            acc_m_s2=acc_all[index], gyr_rad_s=gyr_all[index], time_s=time_s, sampling_rate_hz=sampling_rate_hz,
            gaps=gaps, figures=figures))
    return found


def flag_notes(faults: pd.DataFrame) -> list[str]:
    """One line per flagged sensor of a recording's fault table, in the user's terms.

    The faults below the error thresholds (:data:`FAULT_COLUMNS`: clipping runs, dropped-sample
    gaps) that a recording loads with; the text ``imu-calib check`` prints as notes.

    Parameters
    ----------
    faults : pandas.DataFrame
        :attr:`analysis.layout.Recording.faults` (columns :data:`FAULT_COLUMNS`).

    Returns
    -------
    list of str
        E.g. ``"sensor 'foot_r': gyroscope clipped in 4 run(s) (14 samples)"``; empty when no
        sensor is flagged.
    """
    notes = []
    for row in faults[faults["flagged"]].itertuples(index=False):  # per flagged sensor
        parts = [f"{name} clipped in {runs} run(s) ({samples} samples) at one extreme value"
                 for name, runs, samples in (("accelerometer", row.acc_clipped_runs, row.acc_clipped_samples),
                                             ("gyroscope", row.gyr_clipped_runs, row.gyr_clipped_samples)) if runs]
        if row.dropped_gaps:
            parts.append(f"{row.dropped_gaps} dropped-sample gap(s) ({row.dropped_samples} samples missing, the "
                         f"longest {row.longest_gap_s:.3g} s)")
        notes.append(f"sensor {row.sensor_id!r}: " + "; ".join(parts))
    return notes
