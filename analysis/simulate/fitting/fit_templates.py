"""Fit the committed motion templates to real OpenSim inverse-kinematics trials.

Run from the repository root::

    python -m analysis.simulate.fitting [--source DIR] [--out DIR]

``--source`` defaults to ``../shared/datasets/kinematics`` relative to the repository root
(the parent of the ``analysis`` package); ``--out`` to ``analysis/simulate/templates/``.
The source files (keenon/nimblephysics @ c405b05, ``data/grf/Subject4/``, BSD-2-Clause) are
read, never copied: only fitted coefficients and their provenance are written.  Writing
is deterministic (fixed row order, ``%.8g`` floats, sorted JSON keys), so a re-run gives
byte-identical files.

Processing, common to all templates
-----------------------------------
1. :func:`read_mot` parses the ``.mot`` table (radians; degrees are converted).
2. The 21 coordinates the body model uses (:data:`COORDINATES`) are low-pass filtered with
   a zero-phase Butterworth filter (order 4, run forward and backward): 6 Hz for
   sit-to-stand, squats and quiet standing, 10 Hz for walking.
3. The heading ``ψ`` is removed by rotating the whole body about the ground vertical
   (OpenSim ``+Y``) by ``-ψ``: the pelvis orientation ``R = Rz(tilt) Rx(list) Ry(rotation)``
   (the model's body-fixed ``ground_pelvis`` sequence, checked in the ``.osim``) becomes
   ``Ry(-ψ) R`` and is decomposed again, and the pelvis position is rotated likewise.
   For small tilt and list this is ``pelvis_rotation - ψ``.  ``ψ`` is the trial's mean
   ``pelvis_rotation`` for sit-to-stand, squats and standing, and the direction of the
   pelvis's net horizontal displacement over the stride for walking (so it walks along +X).
4. Cycles are cut (rules below), time-normalised to ``N_PHASE`` phase samples on [0, 1)
   (cubic spline of the filtered 100 Hz samples) and fitted one by one.

Periodic fit of a cycle
-----------------------
A single cycle does not end exactly where it started.  Each coordinate's endpoint
mismatch ``Δ = q(end) - q(start)`` is removed as a linear trend, ``p(φ) = q(φ) - Δ φ``
(periodic by construction), and ``p`` is fitted by a truncated Fourier series with ``H``
harmonics (least squares, exact via the FFT on the uniform phase grid).  For coordinates
with a secular drift (``pelvis_tx`` in gait) ``Δ`` is kept as ``drift_per_cycle``; for all
others it is discarded and ``a0`` is set to the cycle mean of ``q - Δ (φ - 1/2)``.  The
mismatches are reported in ``provenance.json``.  The template's mean coefficients are the
mean over cycles; the SD is the between-cycle SD (``ddof=1``; 0 when there is one cycle).
``H`` is, per template, the smallest of :data:`HARMONIC_CANDIDATES` for which every angle's
fit residual (pooled RMS over the cycles) is below :data:`RESIDUAL_TOLERANCE_DEG`; the
residuals of the candidates tried are in ``provenance.json``.

Cycle rules
-----------
sit_to_stand (``S4auto_STS1_ik.mot``)
    *Standing* = mean knee flexion (L/R) below the level midway between its 5th and 95th
    percentiles in the trial.  Between two standing episodes the subject leans forward
    when sitting down (a hip-flexion maximum, taken as *seat-on*), sits back, and leans
    forward again to stand up (a hip-flexion maximum, taken as *seat-off*).  The *seated
    rest* separating two cycles is the minimum of mean hip flexion between those two
    maxima.  The first and last cycles have no rest before / after them in the trial, so
    the first cycle starts the median interior (seat-off − preceding rest) before its
    seat-off, and the last ends the median interior (rest − preceding seat-on) after its
    seat-on, clipped to the trial.  Cycle: seated → standing → seated.
squat (``S4auto_squats1_ik.mot``)
    *Squatting* = mean knee flexion above the same mid level.  The standing rest between
    two squats is the midpoint of the standing interval between them; the outer cycles
    get the median interior half-interval before the first / after the last squat,
    clipped to the trial.  Cycle: standing → squat → standing.
gait (``S4auto_walking1_ik.mot``, ``S4auto_walking2_ik.mot``), gait_trunk_sway (``walkingTS1``)
    Each trial holds a bit more than one stride (~1.3 s for a ~1.1 s stride), but no
    heel strike of either leg occurs twice in it.  The stride window runs between the two
    successive *upward crossings of the left knee flexion through the mid level of its
    range in the trial* (initial swing of the left leg, just after left toe-off, where
    the knee flexes at ~400 deg/s, so the crossing time is sharp).  This event was chosen
    over the right knee's stance (loading-response) flexion peaks, which are also inside
    the trials twice but broad: their timing error made the stride ~1.5 % short and the
    endpoint mismatches about twice as large.  The phase origin is then moved to right
    *heel strike*, approximated kinematically (no force plate here) by the right
    knee-flexion minimum of terminal swing (the first local minimum after the right
    swing peak); left heel strike likewise (the first left knee minimum after the left
    swing peak) is reported as an event phase.
    ``pelvis_tx`` keeps the stride length as drift; the horizontal position is relative
    (``a0 = 0`` for ``pelvis_tx`` and ``pelvis_tz``).
quiet_stance (``S4auto_static1_ik.mot``)
    The whole trial: mean and SD of each coordinate, and the sway spectrum (periodogram
    of the linearly detrended, Hann-windowed signal): dominant frequency (peak above 0 Hz;
    resolution only ~0.2 Hz for 5 s) and power-weighted mean frequency up to the cutoff.
"""

from __future__ import annotations

import argparse
import hashlib
import io
import json
import math
import sys
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.interpolate import CubicSpline
from scipy.signal import butter, find_peaks, periodogram, sosfiltfilt
from scipy.spatial.transform import Rotation

from analysis import checks
from analysis.simulate.templates import coordinate_unit, fourier_series, fourier_terms

#: Repository root (the parent of the ``analysis`` package).
REPO_ROOT = Path(__file__).resolve().parents[3]
#: Default source folder (relative to the repository root).
DEFAULT_SOURCE_RELATIVE = "../shared/datasets/kinematics"
DEFAULT_SOURCE = REPO_ROOT / DEFAULT_SOURCE_RELATIVE
#: Default output folder.
DEFAULT_OUT = Path(__file__).resolve().parents[1] / "templates"

#: Coordinates kept (the body model's), in the order of the ``.mot`` files.
COORDINATES: tuple[str, ...] = (
    "pelvis_tilt",
    "pelvis_list",
    "pelvis_rotation",
    "pelvis_tx",
    "pelvis_ty",
    "pelvis_tz",
    "hip_flexion_r",
    "hip_adduction_r",
    "hip_rotation_r",
    "knee_angle_r",
    "ankle_angle_r",
    "subtalar_angle_r",
    "hip_flexion_l",
    "hip_adduction_l",
    "hip_rotation_l",
    "knee_angle_l",
    "ankle_angle_l",
    "subtalar_angle_l",
    "lumbar_extension",
    "lumbar_bending",
    "lumbar_rotation",
)

SOURCE_INFO = {
    "repository": "keenon/nimblephysics",
    "commit": "c405b05",
    "path": "data/grf/Subject4/",
    "description": (
        "One subject (Subject4) of the OpenCap lab validation study, optical motion capture "
        "processed with AddBiomechanics into OpenSim inverse-kinematics results (100 Hz, radians) "
        "for the scaled LaiArnoldModified2017 model S4auto_model.osim."
    ),
    "licence": "BSD-2-Clause (nimblephysics; see LICENSE in the source folder); the bundled "
    "Rajagopal-based model is MIT",
}

FILTER_ORDER = 4
#: Phase samples per cycle for the fits.
N_PHASE = 256
#: Float format of the CSVs; significant digits of the JSON values, and of its diagnostics
#: (fit residuals, endpoint mismatches, deviations).
COEFFICIENT_FORMAT = "%.8g"
JSON_DIGITS = 8
DIAGNOSTIC_DIGITS = 4

STS_FILE = "S4auto_STS1_ik.mot"
SQUAT_FILE = "S4auto_squats1_ik.mot"
STATIC_FILE = "S4auto_static1_ik.mot"
GAIT_FILES = ("S4auto_walking1_ik.mot", "S4auto_walking2_ik.mot")
GAIT_TRUNK_SWAY_FILES = ("S4auto_walkingTS1_ik.mot",)
MODEL_FILE = "S4auto_model.osim"
LICENSE_FILE = "LICENSE"

#: Low-pass cutoffs, Hz.
CUTOFF_HZ = {"sit_to_stand": 6.0, "squat": 6.0, "quiet_stance": 6.0, "gait": 10.0, "gait_trunk_sway": 10.0}
#: Candidate numbers of harmonics; each template takes the smallest whose fit residual is
#: below ``RESIDUAL_TOLERANCE_DEG`` RMS for every angle (pooled over its cycles).
HARMONIC_CANDIDATES = (6, 8, 10, 12, 15)
RESIDUAL_TOLERANCE_DEG = 0.5

_PELVIS_ANGLES = ("pelvis_tilt", "pelvis_list", "pelvis_rotation")
_PELVIS_POSITION = ("pelvis_tx", "pelvis_ty", "pelvis_tz")


# ----------------------------------------------------------------------------- reading


def read_mot(path) -> pd.DataFrame:
    """Read an OpenSim ``.mot``/``.sto`` table.

    Parameters
    ----------
    path
        File with a header ending in a line ``endheader``, then a tab-separated table with
        a ``time`` column.

    Returns
    -------
    pandas.DataFrame
        One column per table column; rotational coordinates in radians (converted when the
        header says ``inDegrees=yes``).  ``df.attrs["header"]`` holds the ``key=value``
        header lines.
    """
    lines = Path(path).read_text(encoding="utf-8").splitlines()
    try:
        end = next(i for i, line in enumerate(lines) if line.strip().lower() == "endheader")
    except StopIteration:
        raise ValueError(f"{path}: no 'endheader' line") from None
    header = dict(line.split("=", 1) for line in lines[:end] if "=" in line)
    header = {k.strip(): v.strip() for k, v in header.items()}
    table = pd.read_csv(io.StringIO("\n".join(lines[end + 1 :])), sep="\t")
    table.columns = [c.strip() for c in table.columns]
    if "time" not in table.columns:
        raise ValueError(f"{path}: no 'time' column")
    if "nRows" in header and int(header["nRows"]) != len(table):
        raise ValueError(f"{path}: header says {header['nRows']} rows, table has {len(table)}")
    if "nColumns" in header and int(header["nColumns"]) != table.shape[1]:
        raise ValueError(f"{path}: header says {header['nColumns']} columns, table has {table.shape[1]}")
    if header.get("inDegrees", "no").lower() == "yes":
        rotational = [c for c in table.columns if c != "time" and not c.endswith(("_tx", "_ty", "_tz"))]
        table[rotational] = np.radians(table[rotational].to_numpy(dtype=float))
    table.attrs["header"] = header
    return table


def check_pelvis_joint(model_path) -> None:
    """Check that the model's ``ground_pelvis`` rotations are tilt(Z), list(X), rotation(Y).

    The heading removal relies on this body-fixed Z-X-Y sequence.
    """
    root = ET.parse(model_path).getroot()
    joint = next((j for j in root.iter("CustomJoint") if j.get("name") == "ground_pelvis"), None)
    if joint is None:
        raise ValueError(f"{model_path}: no CustomJoint ground_pelvis")
    axes = {}
    for axis in joint.iter("TransformAxis"):
        axes[axis.get("name")] = (axis.findtext("coordinates", "").strip(), axis.findtext("axis", "").split())
    expected = {
        "rotation1": ("pelvis_tilt", ["0", "0", "1"]),
        "rotation2": ("pelvis_list", ["1", "0", "0"]),
        "rotation3": ("pelvis_rotation", ["0", "1", "0"]),
        "translation1": ("pelvis_tx", ["1", "0", "0"]),
        "translation2": ("pelvis_ty", ["0", "1", "0"]),
        "translation3": ("pelvis_tz", ["0", "0", "1"]),
    }
    for name, (coordinate, axis) in expected.items():
        got = axes.get(name)
        if got is None or got[0] != coordinate or [float(a) for a in got[1]] != [float(a) for a in axis]:
            raise ValueError(
                f"{model_path}: ground_pelvis {name} is {got}, expected {coordinate} about {axis}"
            )


def sha256(path) -> str:
    """SHA-256 of a file, hex."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


# ----------------------------------------------------------------------------- signals


def lowpass(values, cutoff_hz: float, sampling_rate_hz: float, order: int = FILTER_ORDER) -> np.ndarray:
    """Zero-phase Butterworth low-pass along axis 0 (``sosfiltfilt``, odd padding)."""
    sos = butter(order, cutoff_hz, btype="low", fs=sampling_rate_hz, output="sos")
    return sosfiltfilt(sos, np.asarray(values, dtype=float), axis=0)


@dataclass(frozen=True)
class Trial:
    """A filtered trial: the kept coordinates sampled at ``time_s``.

    Attributes
    ----------
    file
        Source file name.
    time_s
        (N,) sample times.
    values
        (N, len(COORDINATES)) filtered coordinates (rad, m), heading not yet removed.
    cutoff_hz
        Low-pass cutoff used.
    """

    file: str
    time_s: np.ndarray
    values: np.ndarray
    cutoff_hz: float

    def column(self, coordinate: str) -> np.ndarray:
        """The filtered samples of one coordinate.

        Parameters
        ----------
        coordinate : str
            A name of :data:`COORDINATES`.

        Returns
        -------
        numpy.ndarray
            (N,) the coordinate at ``time_s`` (rad for angles, m for translations).
        """
        return self.values[:, COORDINATES.index(coordinate)]

    @property
    def sampling_rate_hz(self) -> float:
        """Sampling rate (Hz): the inverse of the median interval between samples."""
        return 1.0 / float(np.median(np.diff(self.time_s)))


def load_trial(path, cutoff_hz: float) -> Trial:
    """Read a ``.mot`` file, keep :data:`COORDINATES` and low-pass filter them."""
    path = Path(path)
    table = read_mot(path)
    missing = [c for c in COORDINATES if c not in table.columns]
    if missing:
        raise ValueError(f"{path}: missing coordinates {missing}")
    time_s = table["time"].to_numpy(dtype=float)
    dt = np.diff(time_s)
    if np.any(dt <= 0) or np.ptp(dt) > 1e-3 * np.median(dt):
        raise ValueError(f"{path}: time is not uniformly increasing")
    fs = 1.0 / float(np.median(dt))
    values = lowpass(table[list(COORDINATES)].to_numpy(dtype=float), cutoff_hz, fs)
    return Trial(path.name, time_s, values, float(cutoff_hz))


def remove_heading(values: np.ndarray, heading_rad: float) -> np.ndarray:
    """Rotate the whole body about the ground vertical by ``-heading_rad``.

    Parameters
    ----------
    values
        (N, len(COORDINATES)) coordinates.
    heading_rad
        ``ψ``: the subject's heading, a rotation about OpenSim ``+Y`` (positive turns the
        forward axis +X toward -Z, i.e. to the left, as ``pelvis_rotation``).

    Returns
    -------
    numpy.ndarray
        Copy with the pelvis angles re-decomposed from ``Ry(-ψ) Rz(tilt) Rx(list) Ry(rot)``
        and the pelvis position rotated by ``Ry(-ψ)``; joint angles are unchanged.
    """
    out = np.array(values, dtype=float, copy=True)
    ia = [COORDINATES.index(c) for c in _PELVIS_ANGLES]
    ip = [COORDINATES.index(c) for c in _PELVIS_POSITION]
    undo = Rotation.from_rotvec([0.0, -heading_rad, 0.0])
    pelvis = undo * Rotation.from_euler("ZXY", out[:, ia])  # intrinsic Z, X, Y
    angles = pelvis.as_euler("ZXY")
    # keep the branch continuous with the naive subtraction (no 2π jumps)
    naive = out[:, ia] - np.array([0.0, 0.0, heading_rad])
    angles = naive + (angles - naive + np.pi) % (2 * np.pi) - np.pi
    out[:, ia] = angles
    out[:, ip] = undo.apply(out[:, ip])
    return out


def _vertex_time(time_s: np.ndarray, y: np.ndarray, i: int) -> float:
    """Sub-sample time of the extremum at sample ``i`` (parabola through 3 samples)."""
    if i <= 0 or i >= len(y) - 1:
        return float(time_s[i])
    den = y[i - 1] - 2.0 * y[i] + y[i + 1]
    if den == 0:
        return float(time_s[i])
    shift = 0.5 * (y[i - 1] - y[i + 1]) / den
    return float(time_s[i] + np.clip(shift, -0.5, 0.5) * (time_s[i + 1] - time_s[i]))


def _crossing_time(time_s: np.ndarray, y: np.ndarray, i: int, level: float) -> float:
    """Time where ``y`` crosses ``level`` between samples ``i`` and ``i + 1`` (linear)."""
    y0, y1 = y[i] - level, y[i + 1] - level
    return float(time_s[i] + (time_s[i + 1] - time_s[i]) * y0 / (y0 - y1))


def _mid_level(y: np.ndarray) -> float:
    return 0.5 * (float(np.percentile(y, 5)) + float(np.percentile(y, 95)))


@dataclass(frozen=True)
class Cycles:
    """Cycle boundaries and event times in one trial.

    Attributes
    ----------
    boundaries_s
        (n_cycles + 1,) times; cycle ``k`` is ``[boundaries_s[k], boundaries_s[k+1]]``.
    events_s
        ``{event: (n_cycles,) times}``.
    """

    boundaries_s: np.ndarray
    events_s: dict

    @property
    def n_cycles(self) -> int:
        """Number of cycles (one fewer than the boundaries)."""
        return len(self.boundaries_s) - 1

    def event_phases(self) -> dict:
        """The events as phases of their own cycle.

        Returns
        -------
        dict
            ``{event: (n_cycles,) phases}``: ``(time - cycle start) / cycle duration``, in
            [0, 1] for an event inside its cycle.
        """
        start, duration = self.boundaries_s[:-1], np.diff(self.boundaries_s)
        return {k: (np.asarray(v) - start) / duration for k, v in self.events_s.items()}


def _close_outer(t0: float, t1: float, first: float, last: float, lead: float, lag: float, inner):
    """Boundaries: ``first - lead``, the interior ones, ``last + lag``, clipped to ``[t0, t1]``."""
    return np.array([max(t0, first - lead), *inner, min(t1, last + lag)])


def sit_to_stand_cycles(time_s, knee_flexion, hip_flexion) -> Cycles:
    """Cut a sit-to-stand trial into seated → standing → seated cycles (rule in the module doc).

    Parameters
    ----------
    time_s
        (N,) times.
    knee_flexion, hip_flexion
        (N,) mean of left and right, filtered (any angle unit).
    """
    t, knee, hip = (np.asarray(a, dtype=float) for a in (time_s, knee_flexion, hip_flexion))
    level = _mid_level(knee)
    standing = [(int(a), int(b)) for a, b in checks.runs(knee < level)]  # [start, stop)
    if len(standing) < 2 or standing[0][0] == 0 or standing[-1][1] == len(t):
        raise ValueError("need at least two standing episodes inside the trial")
    prominence = 0.1 * (hip.max() - hip.min())
    seat_off, seat_on, rests = [], [], []
    for (_, stop_k), (start_next, _) in zip(standing[:-1], standing[1:]):
        segment = hip[stop_k:start_next]
        peaks, _ = find_peaks(segment, prominence=prominence)
        if len(peaks) < 2:
            raise ValueError(
                f"no sit-down and stand-up lean between t={t[stop_k - 1]:.2f} and {t[start_next]:.2f} s"
            )
        i_on, i_off = stop_k + peaks[0], stop_k + peaks[-1]
        i_rest = i_on + int(np.argmin(hip[i_on : i_off + 1]))
        seat_on.append(_vertex_time(t, hip, i_on))
        seat_off.append(_vertex_time(t, hip, i_off))
        rests.append(_vertex_time(t, hip, i_rest))
    i_first = int(np.argmax(hip[: standing[0][0]]))
    i_last = standing[-1][1] + int(np.argmax(hip[standing[-1][1] :]))
    seat_off.insert(0, _vertex_time(t, hip, i_first))
    seat_on.append(_vertex_time(t, hip, i_last))
    rests = np.array(rests)
    lead = float(np.median(np.array(seat_off[1:]) - rests))
    lag = float(np.median(rests - np.array(seat_on[:-1])))
    boundaries = _close_outer(t[0], t[-1], seat_off[0], seat_on[-1], lead, lag, rests)
    events = {
        "seat_off": np.array(seat_off),
        "standing_start": np.array([_crossing_time(t, knee, a - 1, level) for a, _ in standing]),
        "standing_end": np.array([_crossing_time(t, knee, b - 1, level) for _, b in standing]),
        "seat_on": np.array(seat_on),
    }
    return Cycles(boundaries, events)


def squat_cycles(time_s, knee_flexion) -> Cycles:
    """Cut a squat trial into standing → squat → standing cycles (rule in the module doc)."""
    t, knee = np.asarray(time_s, dtype=float), np.asarray(knee_flexion, dtype=float)
    level = _mid_level(knee)
    squats = [(int(a), int(b)) for a, b in checks.runs(knee > level)]  # [start, stop)
    if len(squats) < 2 or squats[0][0] == 0 or squats[-1][1] == len(t):
        raise ValueError("need at least two squats inside the trial")
    down = np.array([_crossing_time(t, knee, a - 1, level) for a, _ in squats])
    up = np.array([_crossing_time(t, knee, b - 1, level) for _, b in squats])
    bottom = np.array([_vertex_time(t, knee, a + int(np.argmax(knee[a:b]))) for a, b in squats])
    rests = 0.5 * (up[:-1] + down[1:])
    half = float(np.median(down[1:] - rests))
    boundaries = _close_outer(t[0], t[-1], down[0], up[-1], half, half, rests)
    return Cycles(boundaries, {"descent_mid": down, "bottom": bottom, "ascent_mid": up})


@dataclass(frozen=True)
class Stride:
    """One stride of a walking trial.

    Attributes
    ----------
    start_s, end_s
        The two left-knee swing onsets (upward mid-level crossings) bounding the fitted window.
    right_heel_strike_s
        Right heel strike (the template's phase origin), inside the trial.
    left_heel_strike_s
        Left heel strike, inside the trial.
    """

    start_s: float
    end_s: float
    right_heel_strike_s: float
    left_heel_strike_s: float

    @property
    def duration_s(self) -> float:
        """Length of the fitted window (s): ``end_s - start_s``."""
        return self.end_s - self.start_s

    def phase(self, time_s: float) -> float:
        """Phase of ``time_s`` relative to right heel strike, in [0, 1)."""
        return float(((time_s - self.right_heel_strike_s) / self.duration_s) % 1.0)


def gait_stride(time_s, knee_r, knee_l) -> Stride:
    """Detect the stride of a walking trial from knee flexion (rule in the module doc).

    Parameters
    ----------
    time_s
        (N,) times.
    knee_r, knee_l
        (N,) filtered knee flexion (any angle unit).
    """
    t, kr, kl = (np.asarray(a, dtype=float) for a in (time_s, knee_r, knee_l))
    mid_l = 0.5 * (kl.min() + kl.max())
    up = np.flatnonzero((kl[:-1] < mid_l) & (kl[1:] >= mid_l))
    if len(up) < 2:
        raise ValueError("fewer than two left-knee swing onsets (upward mid-level crossings)")
    i0, i1 = int(up[0]), int(up[1])
    mid_r = 0.5 * (kr.min() + kr.max())
    right_swing = [int(i) for i in find_peaks(kr)[0] if kr[i] > mid_r and i0 <= i <= i1]
    left_swing = [int(i) for i in find_peaks(kl)[0] if kl[i] > mid_l and i0 <= i <= i1]
    if not right_swing or not left_swing:
        raise ValueError("no right or left swing peak inside the stride")
    right_minima = [int(i) for i in find_peaks(-kr)[0] if i > right_swing[0]]
    left_minima = [int(i) for i in find_peaks(-kl)[0] if i > left_swing[0]]
    if not right_minima or not left_minima:
        raise ValueError("no knee-flexion minimum after a swing peak (heel strike)")
    return Stride(
        start_s=_crossing_time(t, kl, i0, mid_l),
        end_s=_crossing_time(t, kl, i1, mid_l),
        right_heel_strike_s=_vertex_time(t, kr, right_minima[0]),
        left_heel_strike_s=_vertex_time(t, kl, left_minima[0]),
    )


# ----------------------------------------------------------------------------- fitting


def phase_grid(n: int = N_PHASE) -> np.ndarray:
    """``n`` uniform phases on [0, 1)."""
    return np.arange(n) / n


def fourier_fit(samples: np.ndarray, harmonics: int) -> np.ndarray:
    """Least-squares Fourier coefficients of samples on the uniform phase grid.

    Parameters
    ----------
    samples
        (n_phase, n_coords) values at ``phase_grid(n_phase)``; ``n_phase > 2 harmonics``.

    Returns
    -------
    numpy.ndarray
        (n_coords, 2H+1) ``a0, a1..aH, b1..bH``.
    """
    n = samples.shape[0]
    if n <= 2 * harmonics:
        raise ValueError("too few phase samples for the number of harmonics")
    spectrum = np.fft.rfft(samples, axis=0) / n
    a = 2.0 * spectrum.real[1 : harmonics + 1]
    b = -2.0 * spectrum.imag[1 : harmonics + 1]
    return np.column_stack([spectrum.real[0], a.T, b.T])


def shift_phase(coefficients: np.ndarray, shift: float) -> np.ndarray:
    """Coefficients of ``p(φ + shift)`` given those of ``p(φ)``."""
    c = np.array(coefficients, dtype=float, copy=True)
    h = (c.shape[1] - 1) // 2
    w = 2.0 * np.pi * np.arange(1, h + 1) * shift
    a, b = c[:, 1 : h + 1].copy(), c[:, h + 1 :].copy()
    c[:, 1 : h + 1] = a * np.cos(w) + b * np.sin(w)
    c[:, h + 1 :] = b * np.cos(w) - a * np.sin(w)
    return c


@dataclass(frozen=True)
class CycleFit:
    """Fourier fit of one time-normalised cycle.

    Attributes
    ----------
    coefficients
        (n_coords, 2H+1).
    drift
        (n_coords,) kept drift (0 where not a drift coordinate).
    mismatch
        (n_coords,) endpoint mismatch ``q(end) - q(start)``.
    residual
        (n_phase, n_coords) detrended cycle minus its fit.
    """

    coefficients: np.ndarray
    drift: np.ndarray
    mismatch: np.ndarray
    residual: np.ndarray


def fit_cycle(spline: CubicSpline, start_s: float, end_s: float, harmonics: int, drift_mask) -> CycleFit:
    """Fit one cycle ``[start_s, end_s]`` of a trial's spline (see the module doc)."""
    phi = phase_grid()
    samples = spline(start_s + phi * (end_s - start_s))
    mismatch = spline(end_s) - spline(start_s)
    periodic = samples - phi[:, None] * mismatch
    coefficients = fourier_fit(periodic, harmonics)
    residual = periodic - fourier_series(coefficients, phi)
    drift_mask = np.asarray(drift_mask, dtype=bool)
    drift = np.where(drift_mask, mismatch, 0.0)
    coefficients[:, 0] += np.where(drift_mask, 0.0, 0.5 * mismatch)
    return CycleFit(coefficients, drift, mismatch, residual)


def fit_windows(windows, drift_mask) -> tuple[int, list[CycleFit], dict]:
    """Fit every cycle window with the smallest adequate number of harmonics.

    Parameters
    ----------
    windows
        ``[(spline, start_s, end_s), ...]``.
    drift_mask
        (n_coords,) coordinates whose endpoint mismatch is kept as drift.

    Returns
    -------
    harmonics, fits, report
        The chosen ``H``, the per-cycle fits, and ``{H: max angle residual (deg RMS)}`` of
        the candidates tried.
    """
    angles = np.array([coordinate_unit(c) == "rad" for c in COORDINATES])
    report = {}
    for harmonics in HARMONIC_CANDIDATES:
        fits = [fit_cycle(spline, a, b, harmonics, drift_mask) for spline, a, b in windows]
        residual = np.stack([f.residual for f in fits])
        worst = float(np.degrees(np.sqrt((residual[..., angles] ** 2).mean(axis=(0, 1))).max()))
        report[str(harmonics)] = worst
        if worst < RESIDUAL_TOLERANCE_DEG:
            return harmonics, fits, report
    raise ValueError(f"no candidate number of harmonics fits within {RESIDUAL_TOLERANCE_DEG} deg: {report}")


def _harmonics_entry(harmonics: int, report: dict) -> dict:
    return {
        "rule": f"smallest of {list(HARMONIC_CANDIDATES)} with every angle's fit residual below "
        f"{RESIDUAL_TOLERANCE_DEG} deg RMS (pooled over the cycles)",
        "max_angle_residual_deg_by_harmonics": _round(report, DIAGNOSTIC_DIGITS),
    }


# ----------------------------------------------------------------------------- templates


@dataclass(frozen=True)
class MotionFit:
    """Everything written for one motion template."""

    name: str
    harmonics: int
    coefficients: np.ndarray  # (n_cycles, n_coords, 2H+1)
    drift: np.ndarray  # (n_cycles, n_coords)
    durations_s: np.ndarray  # (n_cycles,)
    provenance: dict

    @property
    def mean(self) -> np.ndarray:
        """(n_coords, 2H+1) the Fourier coefficients averaged over the cycles."""
        return self.coefficients.mean(axis=0)

    @property
    def sd(self) -> np.ndarray:
        """(n_coords, 2H+1) the sample SD (n - 1) of the coefficients over the cycles; 0 for one cycle."""
        return _sd(self.coefficients)

    @property
    def drift_mean(self) -> np.ndarray:
        """(n_coords,) the per-cycle drift averaged over the cycles (0 where not a drift coordinate)."""
        return self.drift.mean(axis=0)

    @property
    def drift_sd(self) -> np.ndarray:
        """(n_coords,) the sample SD (n - 1) of the per-cycle drift; 0 for one cycle."""
        return _sd(self.drift)


def _sd(x: np.ndarray) -> np.ndarray:
    return x.std(axis=0, ddof=1) if x.shape[0] > 1 else np.zeros(x.shape[1:])


def _display(values: np.ndarray, coordinates=COORDINATES) -> dict:
    """``{coordinate: value}`` in deg for angles and mm for translations."""
    values = np.asarray(values, dtype=float)
    out = {}
    for i, c in enumerate(coordinates):
        scale = 1e3 if coordinate_unit(c) == "m" else 180.0 / math.pi
        out[c] = _round((values[..., i] * scale).tolist(), DIAGNOSTIC_DIGITS)
    return out


def _residual_summary(fits: Sequence[CycleFit], coefficients: np.ndarray, drift: np.ndarray) -> dict:
    """Fit residual, endpoint mismatch and each cycle's RMS deviation from the mean cycle."""
    residual = np.stack([f.residual for f in fits])  # (n_cycles, n_phase, n_coords)
    phi = phase_grid()
    template = fourier_series(coefficients.mean(axis=0), phi) + phi[:, None] * drift.mean(axis=0)
    cycles = np.stack([fourier_series(c, phi) + phi[:, None] * d for c, d in zip(coefficients, drift)])
    deviation = np.sqrt(((cycles - template) ** 2).mean(axis=1))  # (n_cycles, n_coords)
    rms = np.sqrt((residual**2).mean(axis=(0, 1)))
    angles = [i for i, c in enumerate(COORDINATES) if coordinate_unit(c) == "rad"]
    return {
        "fit_residual_rms": _display(rms),
        "fit_residual_rms_max_angle_deg": _round(float(np.degrees(rms[angles].max())), DIAGNOSTIC_DIGITS),
        "endpoint_mismatch": _display(np.stack([f.mismatch for f in fits])),
        "cycle_rms_deviation_from_mean": _display(deviation),
    }


def _units_note() -> str:
    return "diagnostics in deg (angles) and mm (pelvis translations); coefficients in rad and m"


def fit_sit_to_stand(source: Path, name: str = "sit_to_stand") -> MotionFit:
    """Fit the ``sit_to_stand`` template (see the module doc)."""
    trial = load_trial(source / STS_FILE, CUTOFF_HZ[name])
    knee = 0.5 * (trial.column("knee_angle_r") + trial.column("knee_angle_l"))
    hip = 0.5 * (trial.column("hip_flexion_r") + trial.column("hip_flexion_l"))
    cycles = sit_to_stand_cycles(trial.time_s, knee, hip)
    return _fit_repetitions(name, trial, cycles, _sts_rule())


def fit_squat(source: Path, name: str = "squat") -> MotionFit:
    """Fit the ``squat`` template (see the module doc)."""
    trial = load_trial(source / SQUAT_FILE, CUTOFF_HZ[name])
    knee = 0.5 * (trial.column("knee_angle_r") + trial.column("knee_angle_l"))
    cycles = squat_cycles(trial.time_s, knee)
    return _fit_repetitions(name, trial, cycles, _squat_rule())


def _sts_rule() -> str:
    return (
        "standing = mean L/R knee flexion below the midpoint of its 5th and 95th percentiles; "
        "seat-on / seat-off = the hip-flexion (mean L/R) maxima of the forward leans after / before "
        "each standing episode; seated rest (cycle boundary) = minimum of mean hip flexion between "
        "seat-on and the next seat-off; the first cycle starts the median interior (seat-off - rest) "
        "before the first seat-off, the last ends the median interior (rest - seat-on) after the "
        "last seat-on, clipped to the trial"
    )


def _squat_rule() -> str:
    return (
        "squatting = mean L/R knee flexion above the midpoint of its 5th and 95th percentiles; "
        "standing rest (cycle boundary) = midpoint between one squat's ascent crossing and the next "
        "squat's descent crossing of that level; the outer cycles extend by the median interior "
        "half-interval before the first / after the last squat, clipped to the trial"
    )


def _fit_repetitions(name: str, trial: Trial, cycles: Cycles, rule: str) -> MotionFit:
    heading = float(trial.column("pelvis_rotation").mean())
    values = remove_heading(trial.values, heading)
    for c in ("pelvis_tx", "pelvis_tz"):
        i = COORDINATES.index(c)
        values[:, i] -= values[:, i].mean()
    spline = CubicSpline(trial.time_s, values, axis=0)
    b = cycles.boundaries_s
    windows = [(spline, b[k], b[k + 1]) for k in range(cycles.n_cycles)]
    harmonics, fits, report = fit_windows(windows, np.zeros(len(COORDINATES), dtype=bool))
    coefficients = np.stack([f.coefficients for f in fits])
    drift = np.stack([f.drift for f in fits])
    durations = np.diff(b)
    phases = cycles.event_phases()
    summary = _residual_summary(fits, coefficients, drift)
    provenance = {
        "kind": "motion",
        "file": f"{name}.csv",
        "source_files": [trial.file],
        "filter": _filter_entry(trial.cutoff_hz),
        "harmonics": harmonics,
        "harmonics_choice": _harmonics_entry(harmonics, report),
        "n_cycles": cycles.n_cycles,
        "cycle_rule": rule,
        "heading_removed_deg": {trial.file: math.degrees(heading)},
        "horizontal_position": "pelvis_tx and pelvis_tz relative to the trial mean (after heading removal)",
        "cycles": [
            {
                "file": trial.file,
                "start_s": float(b[k]),
                "end_s": float(b[k + 1]),
                "duration_s": float(durations[k]),
                "events_s": {e: float(v[k]) for e, v in cycles.events_s.items()},
            }
            for k in range(cycles.n_cycles)
        ],
        "cycle_duration_s": {"mean": float(durations.mean()), "sd": float(_sd(durations[:, None])[0])},
        "events_phase": {e: float(v.mean()) for e, v in phases.items()},
        "events_phase_sd": {e: float(_sd(v[:, None])[0]) for e, v in phases.items()},
        "units": _units_note(),
        **summary,
    }
    return MotionFit(name, harmonics, coefficients, drift, durations, provenance)


def _filter_entry(cutoff_hz: float) -> dict:
    return {
        "type": "butterworth low-pass, zero-phase (scipy sosfiltfilt)",
        "order": FILTER_ORDER,
        "cutoff_hz": cutoff_hz,
    }


def fit_gait(source: Path, name: str = "gait", files: Sequence[str] = GAIT_FILES) -> MotionFit:
    """Fit a gait template from one-stride walking trials (see the module doc)."""
    ix, iz = COORDINATES.index("pelvis_tx"), COORDINATES.index("pelvis_tz")
    drift_mask = np.array([c == "pelvis_tx" for c in COORDINATES])
    windows, strides, headings = [], [], {}
    for file in files:
        trial = load_trial(source / file, CUTOFF_HZ[name])
        stride = gait_stride(trial.time_s, trial.column("knee_angle_r"), trial.column("knee_angle_l"))
        raw = CubicSpline(trial.time_s, trial.values, axis=0)
        displacement = raw(stride.end_s) - raw(stride.start_s)
        heading = math.atan2(-displacement[iz], displacement[ix])  # Ry(ψ) maps +X onto the walking direction
        spline = CubicSpline(trial.time_s, remove_heading(trial.values, heading), axis=0)
        windows.append((spline, stride.start_s, stride.end_s))
        strides.append(stride)
        headings[file] = math.degrees(heading)
    harmonics, fits, report = fit_windows(windows, drift_mask)
    coefficients, drift, cycles_info = [], [], []
    for file, stride, fit in zip(files, strides, fits):
        shift = (stride.right_heel_strike_s - stride.start_s) / stride.duration_s
        c = shift_phase(fit.coefficients, shift)
        c[:, 0] += shift * fit.drift
        c[[ix, iz], 0] = 0.0  # relative horizontal position
        coefficients.append(c)
        drift.append(fit.drift)
        cycles_info.append(
            {
                "file": file,
                "start_s": stride.start_s,
                "end_s": stride.end_s,
                "duration_s": stride.duration_s,
                "events_s": {
                    "right_heel_strike": stride.right_heel_strike_s,
                    "left_heel_strike": stride.left_heel_strike_s,
                },
                "stride_length_m": float(fit.drift[ix]),
                "speed_m_s": float(fit.drift[ix] / stride.duration_s),
            }
        )
    coefficients, drift = np.stack(coefficients), np.stack(drift)
    durations = np.array([s.duration_s for s in strides])
    left = np.array([s.phase(s.left_heel_strike_s) for s in strides])
    summary = _residual_summary(fits, coefficients, drift)
    length = drift[:, ix]
    speed = length / durations
    notes = [
        "each trial holds one usable stride: the periodic fit removes each coordinate's endpoint "
        "mismatch as a linear trend over the stride (see endpoint_mismatch)",
    ]
    if len(files) > 1:
        notes.append(
            f"between-cycle SD from only {len(files)} strides of one subject: a poor estimate of "
            "stride-to-stride (let alone between-subject) variability"
        )
    else:
        notes.append("a single stride: all SDs are 0 (no between-cycle information)")
    provenance = {
        "kind": "motion",
        "file": f"{name}.csv",
        "source_files": list(files),
        "filter": _filter_entry(CUTOFF_HZ[name]),
        "harmonics": harmonics,
        "harmonics_choice": _harmonics_entry(harmonics, report),
        "n_cycles": len(files),
        "cycle_rule": (
            "stride window = the first two upward crossings of left knee flexion through the midpoint "
            "of its range in the trial (left swing onset); phase origin moved to right heel strike = "
            "first right knee-flexion minimum after the right swing peak; left heel strike = first "
            "left knee-flexion minimum after the left swing peak (kinematic approximations, no force "
            "plate)"
        ),
        "heading_removed_deg": headings,
        "heading_rule": "direction of the pelvis's net horizontal displacement over the stride window",
        "horizontal_position": (
            "pelvis_tx = stride_length * phase + periodic part, pelvis_tz periodic; both periodic parts "
            "have zero mean (a0 = 0)"
        ),
        "cycles": cycles_info,
        "cycle_duration_s": {"mean": float(durations.mean()), "sd": float(_sd(durations[:, None])[0])},
        "stride_length_m": {"mean": float(length.mean()), "sd": float(_sd(length[:, None])[0])},
        "speed_m_s": {"mean": float(speed.mean()), "sd": float(_sd(speed[:, None])[0])},
        "events_phase": {"right_heel_strike": 0.0, "left_heel_strike": float(left.mean())},
        "events_phase_sd": {"right_heel_strike": 0.0, "left_heel_strike": float(_sd(left[:, None])[0])},
        "notes": notes,
        "units": _units_note(),
        **summary,
    }
    return MotionFit(name, harmonics, coefficients, drift, durations, provenance)


@dataclass(frozen=True)
class PostureFit:
    """Everything written for one posture template."""

    name: str
    mean: np.ndarray
    sd: np.ndarray
    dominant_frequency_hz: np.ndarray
    mean_frequency_hz: np.ndarray
    provenance: dict


def fit_quiet_stance(source: Path, name: str = "quiet_stance") -> PostureFit:
    """Mean posture and sway statistics of the static trial (see the module doc)."""
    trial = load_trial(source / STATIC_FILE, CUTOFF_HZ[name])
    heading = float(trial.column("pelvis_rotation").mean())
    values = remove_heading(trial.values, heading)
    for c in ("pelvis_tx", "pelvis_tz"):
        i = COORDINATES.index(c)
        values[:, i] -= values[:, i].mean()
    mean = values.mean(axis=0)
    sd = values.std(axis=0, ddof=1)
    freq, power = periodogram(values, fs=trial.sampling_rate_hz, window="hann", detrend="linear", axis=0)
    band = (freq > 0) & (freq <= trial.cutoff_hz)
    dominant = freq[band][np.argmax(power[band], axis=0)]
    mean_freq = (freq[band, None] * power[band]).sum(axis=0) / power[band].sum(axis=0)
    duration = float(trial.time_s[-1] - trial.time_s[0])
    provenance = {
        "kind": "posture",
        "file": f"{name}.csv",
        "source_files": [trial.file],
        "filter": _filter_entry(trial.cutoff_hz),
        "duration_s": duration,
        "heading_removed_deg": {trial.file: math.degrees(heading)},
        "horizontal_position": "pelvis_tx and pelvis_tz relative to the trial mean (after heading removal)",
        "spectrum": (
            "scipy.signal.periodogram, Hann window, linear detrend; dominant = peak in (0, cutoff] Hz, "
            "mean = power-weighted mean frequency in (0, cutoff] Hz"
        ),
        "frequency_resolution_hz": float(freq[1]),
        "notes": [
            "one 5 s recording: the SD is within-trial sway, and the dominant frequency is only "
            "resolved to about 0.2 Hz (low-frequency drift often wins)"
        ],
        "sway_rms": _display(sd),
        "units": "sway_rms in deg (angles) and mm (pelvis translations); the CSV is in rad and m",
    }
    return PostureFit(name, mean, sd, dominant, mean_freq, provenance)


# ----------------------------------------------------------------------------- writing


#: Magnitudes below this are round-off of quantities that are zero by construction.
_ZERO = 1e-12


def _clean(x: float) -> float:
    x = float(x)
    return 0.0 if abs(x) < _ZERO else x


def _fmt(x: float) -> str:
    return COEFFICIENT_FORMAT % _clean(x)


def _round(obj, digits: int = JSON_DIGITS):
    """Round floats (recursively) to ``digits`` significant digits for the JSON."""
    if isinstance(obj, dict):
        return {str(k): _round(v, digits) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_round(v, digits) for v in obj]
    if isinstance(obj, (float, np.floating)):
        return float(f"{_clean(obj):.{digits}g}")
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


def motion_csv(fit: MotionFit) -> str:
    """The CSV text of a motion template."""
    terms = fourier_terms(fit.harmonics)
    mean, sd = fit.mean, fit.sd
    lines = ["coordinate,unit,term,mean,sd"]
    for i, c in enumerate(COORDINATES):
        unit = coordinate_unit(c)
        lines += [f"{c},{unit},{term},{_fmt(mean[i, j])},{_fmt(sd[i, j])}" for j, term in enumerate(terms)]
        lines.append(f"{c},{unit},drift_per_cycle,{_fmt(fit.drift_mean[i])},{_fmt(fit.drift_sd[i])}")
    return "\n".join(lines) + "\n"


def posture_csv(fit: PostureFit) -> str:
    """The CSV text of a posture template."""
    lines = ["coordinate,unit,mean,sd,dominant_frequency_hz,mean_frequency_hz"]
    for i, c in enumerate(COORDINATES):
        values = (fit.mean[i], fit.sd[i], fit.dominant_frequency_hz[i], fit.mean_frequency_hz[i])
        lines.append(f"{c},{coordinate_unit(c)}," + ",".join(_fmt(v) for v in values))
    return "\n".join(lines) + "\n"


def _copyright_lines(path: Path) -> list[str]:
    text = path.read_text(encoding="utf-8-sig")
    return [line.strip() for line in text.splitlines() if line.strip().lower().startswith("copyright")]


def fit_all(source) -> tuple[list, dict]:
    """Fit every template from ``source``; returns the fits and the provenance document."""
    source = Path(source)
    check_pelvis_joint(source / MODEL_FILE)
    fits = [
        fit_sit_to_stand(source),
        fit_squat(source),
        fit_gait(source, "gait", GAIT_FILES),
        fit_gait(source, "gait_trunk_sway", GAIT_TRUNK_SWAY_FILES),
        fit_quiet_stance(source),
    ]
    files = sorted({f for fit in fits for f in fit.provenance["source_files"]} | {MODEL_FILE, LICENSE_FILE})
    document = {
        "description": (
            "Motion templates (truncated Fourier series per OpenSim coordinate) and a quiet-stance "
            "posture fitted to real inverse-kinematics trials; see the fitting script's docstring "
            "for every rule"
        ),
        "fitting_script": "analysis/simulate/fitting/fit_templates.py",
        "command": "python -m analysis.simulate.fitting",
        "source": {
            **SOURCE_INFO,
            "local_folder": DEFAULT_SOURCE_RELATIVE,
            "files": {f: {"sha256": sha256(source / f)} for f in files},
            "copyright": _copyright_lines(source / LICENSE_FILE),
        },
        "licence": SOURCE_INFO["licence"],
        "conventions": {
            "coordinates": list(COORDINATES),
            "units": "angles in rad, pelvis translations in m (OpenSim: tx forward, ty up, tz right)",
            "series": (
                "q(phase) = a0 + sum_k [a_k cos(2 pi k phase) + b_k sin(2 pi k phase)] "
                "+ drift_per_cycle * phase"
            ),
            "csv_columns": {
                "motion": (
                    "coordinate, unit, term (a0, a1..aH, b1..bH, drift_per_cycle), mean, "
                    "sd (between cycles)"
                ),
                "posture": "coordinate, unit, mean, sd, dominant_frequency_hz, mean_frequency_hz",
            },
            "heading": (
                "removed by rotating the whole body about the ground vertical (pelvis Z-X-Y angles "
                "re-decomposed from Ry(-heading) R, pelvis position rotated)"
            ),
            "periodicity": (
                "each cycle's endpoint mismatch is removed as a linear trend before the Fourier fit; kept "
                "as drift_per_cycle only for pelvis_tx in gait"
            ),
            "phase_samples_per_cycle": N_PHASE,
            "float_format": (
                f"{COEFFICIENT_FORMAT} in the CSVs; {JSON_DIGITS} significant digits here, "
                f"{DIAGNOSTIC_DIGITS} for the diagnostics"
            ),
        },
        "templates": {fit.name: fit.provenance for fit in fits},
    }
    return fits, document


def write_templates(source, out) -> list[Path]:
    """Fit from ``source`` and write the CSVs and ``provenance.json`` into ``out``."""
    fits, document = fit_all(source)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for fit in fits:
        text = motion_csv(fit) if isinstance(fit, MotionFit) else posture_csv(fit)
        path = out / f"{fit.name}.csv"
        path.write_bytes(text.encode("utf-8"))
        written.append(path)
    path = out / "provenance.json"
    path.write_bytes((json.dumps(_round(document), indent=2, sort_keys=True) + "\n").encode("utf-8"))
    written.append(path)
    return written


def main(argv: Sequence[str] | None = None) -> int:
    """Fit the templates from command-line arguments and print a summary of each fit.

    Parameters
    ----------
    argv : sequence of str, optional
        Command-line arguments (default ``sys.argv[1:]``): ``--source DIR`` (the ``.mot``
        files, default :data:`DEFAULT_SOURCE`) and ``--out DIR`` (default
        :data:`DEFAULT_OUT`).

    Returns
    -------
    int
        The exit status: 0 (a missing source folder exits with status 2 through argparse).
    """
    parser = argparse.ArgumentParser(
        prog="python -m analysis.simulate.fitting", description=__doc__.split("\n")[0]
    )
    parser.add_argument("--source", type=Path, default=DEFAULT_SOURCE, help="folder with the .mot files")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output folder")
    args = parser.parse_args(argv)
    if not args.source.is_dir():
        parser.error(f"source folder {args.source} does not exist")
    for path in write_templates(args.source, args.out):
        print(f"wrote {path} ({path.stat().st_size} bytes)")
    document = json.loads((args.out / "provenance.json").read_text())
    for name, entry in document["templates"].items():
        if entry["kind"] == "motion":
            duration = entry["cycle_duration_s"]
            print(
                f"{name}: H={entry['harmonics']}, {entry['n_cycles']} cycles, "
                f"duration {duration['mean']:.3f} ± {duration['sd']:.3f} s, "
                f"max angle fit residual {entry['fit_residual_rms_max_angle_deg']:.3f} deg RMS"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
