"""Find calibration bouts in unlabelled recordings: quiet stance, straight walking, sit-to-stand.

The paper's calibration (:mod:`analysis.method.calibration`) needs (1) quiet-stance samples for
the vertical and (2) a motion performed mainly in the sagittal plane.  In a labelled
protocol these are the tests T0 and T1-T6; in a real recording (a lower-back IMU during
daily life, sensors during "stand, then walk back and forth with 180-degree turns", foot
sensors walking 2 x 20 m) they must be found.  This module finds them from one sensor
whose mounting is unknown, and reports every bout with the numbers that selected it, the
window they were computed over and the rule that chose it (:class:`Bout`).

Conventions are those of :mod:`analysis.frames`: the accelerometer reads specific force in
m/s^2 (+9.81 *up* at rest), the gyroscope angular velocity in rad/s, in any sensor frame;
"down" is the body's ``z``; time is seconds from the first sample; ``[start, stop)`` are
sample indices.  Every detector uses only rotation-invariant quantities (norms, angles
between vectors, dot products of two measured vectors) and the gravity direction, so
rotating the sensor frame (``acc @ R.T``, ``gyr @ R.T``) leaves the bouts unchanged.

The gyro-integrated reference frame
-----------------------------------
The attitude ``C(t)`` of the sensor relative to its first sample is integrated from the
gyroscope (``dC/dt = C [ω×]``, one exact rotation per sample with the mid-point rate; a
vectorised parallel-prefix product of quaternions).  ``C(t)`` drifts with the gyro bias,
but only *relative* rotations ``C(t1)^-1 C(t2)`` over a few seconds are ever used, which
carry the bias over ``t2 - t1`` only.  Rotated into that frame, the specific force
``C(t) f(t)`` averages to gravity over any window whose velocity change is small (a
stride, a sit-to-stand), however much the sensor rotates within it (a foot swings by
60 deg): :func:`gravity_direction` (``method="gyro-aided"``) is that window mean, rotated
back into the sensor frame.  A plain low-pass of the sensor-frame accelerometer
(``method="low-pass"``) mixes directions of a rotating frame and is wrong on the limbs.

Heading: why the yaw rate is not integrated
-------------------------------------------
:func:`vertical_rate` is the projection of ω on the (down) vertical.  Its integral is the
heading change only for a sensor that does not also pitch and roll: on a swinging limb the
non-commuting pitch and roll add a net rotation about the vertical every stride (coning),
so the exact ``∫ ω·d dt`` with the *true* vertical drifts by -25 deg (shank), -34 deg
(thigh) and -123 deg (foot) over a simulated 7 m straight walk while the true heading
comes back to 0 (the trunk: 0.1 deg).
:func:`heading_change` therefore measures the heading change between two instants as the
*twist* about the vertical of the relative rotation ``C(t + L/2) C(t - L/2)^-1`` (a
path-independent quantity), over ``L =`` :data:`TURN_WINDOW_S`, and averages it over
:data:`TURN_SMOOTHING_S` (about a stride) to remove what remains of the gait phase (the
limb is not in the same pose at both ends of the window).  On the simulated cohort (10
sensors from head to feet, 10 straight walks) this stays within ±8.4 deg while a 180 deg
turn reads up to 180 deg.

Rules (heuristics, with the thresholds as module constants)
-----------------------------------------------------------
* Quiet stance (:func:`quiet_stance_windows`): runs of samples at the centre of a window
  of :data:`QUIET_WINDOW_S` whose SD of the acceleration norm is at most
  :data:`QUIET_MAX_ACC_SD_M_S2`, whose mean angular-rate norm is at most
  :data:`QUIET_MAX_GYR_NORM_RAD_S`, whose mean specific force has the norm of gravity
  (:data:`analysis.method.calibration.STATIC_NORM_BAND_M_S2`) and, given a reference vertical,
  lies within :data:`QUIET_MAX_TILT_DEG` of it.
* Walking (:func:`walking_bouts`): active where the SD of the acceleration norm over
  :data:`WALK_SD_WINDOW_S` exceeds :data:`WALK_MIN_ACC_SD_M_S2` (gaps shorter than
  :data:`WALK_CLOSING_S` closed, :func:`analysis.method.segmentation.close_mask`); minus the turns
  (:func:`turns`: ``|heading change| >`` :data:`TURN_MIN_HEADING_CHANGE_DEG` over
  :data:`TURN_WINDOW_S`) widened by :data:`TURN_MARGIN_S`; each remaining straight part is
  walking when the autocorrelation of its acceleration norm is at least
  :data:`WALK_MIN_REGULARITY` at its stride lag (a step frequency in
  :data:`STEP_FREQUENCY_RANGE_HZ`, steps/s; at least :data:`MIN_STRIDES_IN_RUN` strides; the
  stride told from a step and from two strides by the angular velocity and
  :data:`STRIDE_HARMONIC_FRACTION`), on the whole part or without its first and last stride
  (start and stop), and is kept when it lasts :data:`WALK_MIN_DURATION_S`, has
  :data:`WALK_MIN_STEPS` steps and its net heading change is within
  :data:`WALK_MAX_HEADING_CHANGE_DEG`.  A part that is not walking is reported as a
  ``"rejected"`` bout with the failing figure.
* Sit-to-stand (:func:`sit_to_stand_transitions`, trunk and lower-back sensors): runs where
  the angular rate about the horizontal axes (smoothed over :data:`STS_SMOOTHING_S`)
  exceeds :data:`STS_MIN_HORIZONTAL_RATE_RAD_S`, outside walking; within each, the signed
  tilt of the sensor from its attitude at the start of the run (gyro-integrated) rises by
  at least :data:`STS_MIN_TILT_DEG` and comes back (a peak of that prominence: trunk
  flexion then extension), lasting :data:`STS_DURATION_RANGE_S`.  Both the stand-up and
  the sit-down are such a hump.  The vertical displacement over the hump (double
  integration with zero velocity at the still ends of the run) labels it
  ``"sit_to_stand"`` (rise of at least :data:`STS_MIN_RISE_M`), ``"stand_to_sit"`` or
  ``"transition"``.

:func:`gate` calibrates a candidate bout with :mod:`analysis.method.calibration` and records the
quality figures and the paper's requirements in the bout, accepting or rejecting it with
the reason; :func:`bout_table` makes a tidy table of bouts.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from types import MappingProxyType

import numpy as np
import pandas as pd
from scipy import ndimage, signal
from scipy.spatial.transform import Rotation

from analysis import checks
from analysis.errors import InputError
from analysis.frames import attitude_quaternions
from analysis.method.calibration import (
    MIN_PITCH_FRACTION,
    MIN_RANGE_OF_MOTION_DEG,
    MIN_SAGITTAL_FRACTION,
    STATIC_NORM_BAND_M_S2,
    Calibration,
    CalibrationError,
    MotionMoments,
    calibrate_from_moments,
    estimate_vertical,
    reduce_repetition,
)
from analysis.method.segmentation import active_runs, close_mask, moving_std

__all__ = [
    "BOUT_KINDS",
    "VERTICAL_WINDOW_S",
    "QUIET_WINDOW_S",
    "QUIET_MAX_ACC_SD_M_S2",
    "QUIET_MAX_GYR_NORM_RAD_S",
    "QUIET_MAX_TILT_DEG",
    "WALK_SD_WINDOW_S",
    "WALK_MIN_ACC_SD_M_S2",
    "WALK_CLOSING_S",
    "STEP_FREQUENCY_RANGE_HZ",
    "WALK_MIN_REGULARITY",
    "STRIDE_HARMONIC_FRACTION",
    "MIN_STRIDES_IN_RUN",
    "WALK_MIN_DURATION_S",
    "WALK_MIN_STEPS",
    "WALK_MAX_HEADING_CHANGE_DEG",
    "TURN_WINDOW_S",
    "TURN_SMOOTHING_S",
    "TURN_MIN_HEADING_CHANGE_DEG",
    "TURN_MARGIN_S",
    "STS_SMOOTHING_S",
    "STS_MIN_HORIZONTAL_RATE_RAD_S",
    "STS_CLOSING_S",
    "STS_PAD_S",
    "STS_MIN_TILT_DEG",
    "STS_DURATION_RANGE_S",
    "STS_EXTENT_REL_HEIGHT",
    "STS_MIN_RISE_M",
    "REQUIREMENTS",
    "Bout",
    "attitude",
    "gravity_direction",
    "vertical_rate",
    "heading_change",
    "quiet_stance_windows",
    "turns",
    "walking_bouts",
    "sit_to_stand_transitions",
    "gate",
    "gate_calibration",
    "find_bouts",
    "bout_table",
    "STRIDE_SEARCH_FRACTION",
    "STRIDE_SMOOTHING_FRACTION",
    "Stride",
    "split_strides",
]

#: Kinds of bout this module reports.  ``"transition"`` is a sit-to-stand or stand-to-sit
#: whose direction could not be told.
#: ``"rejected"`` is an active stretch that was a walking candidate but is not walking (not
#: periodic at a stride lag); it is reported with its figures and the reason, never used.
BOUT_KINDS: tuple[str, ...] = (
    "quiet_stance", "walking", "turn", "sit_to_stand", "stand_to_sit", "transition", "rejected",
)

# --------------------------------------------------------------------------- thresholds

#: Window of the gravity estimate, s: the mean of the specific force in the gyro-integrated
#: frame over it.  At least a stride (about 1.1 s), so that the linear accelerations of
#: gait average out; short enough that the gyro bias (a few tenths of deg/s) tilts the
#: integrated frame by well under a degree within it.
VERTICAL_WINDOW_S: float = 2.0

#: Default window of :func:`quiet_stance_windows`, s.
QUIET_WINDOW_S: float = 2.0
#: Stillness: largest SD of the acceleration norm over the window, m/s^2.  About 1 % of g:
#: eight times the white noise of a consumer MEMS accelerometer (0.012 m/s^2 per axis),
#: above postural sway (0.01-0.02 m/s^2 in simulated quiet stance) and far below walking
#: (1-2 m/s^2 at the trunk, more on the limbs).
QUIET_MAX_ACC_SD_M_S2: float = 0.1
#: Stillness: largest mean norm of the angular rate over the window, rad/s (5.7 deg/s).
#: Quiet-stance sway turns the trunk at well under 1 deg/s; the bias of an uncalibrated
#: MEMS gyroscope is up to a few deg/s; walking turns every segment at > 30 deg/s.
QUIET_MAX_GYR_NORM_RAD_S: float = 0.1
#: Upright-ish: with a reference vertical, the largest angle between it and the window's
#: vertical, deg.  Standing vs sitting changes the pelvis inclination by 10-20 deg and the
#: thigh's by about 90 deg.
QUIET_MAX_TILT_DEG: float = 20.0

#: Window of the moving SD of the acceleration norm for the walking activity, s (two steps).
WALK_SD_WINDOW_S: float = 1.0
#: Walking activity: the moving SD of the acceleration norm exceeds this, m/s^2.  Trunk
#: sensors read 1.5-2.2 m/s^2 in simulated walking at preferred speed, limb sensors more;
#: slow gait roughly halves it; quiet stance reads 0.01.
WALK_MIN_ACC_SD_M_S2: float = 0.4
#: Gaps of the walking activity shorter than this are closed, s (as Figure 5's closing).
WALK_CLOSING_S: float = 1.0
#: Step frequencies of walking (cadence), **steps** per second, Hz; the stride (two steps)
#: is the period looked for, so stride lags from ``2 / 2.6`` = 0.77 s to ``2 / 0.8`` = 2.5 s.
#: The upper end is fast walking (156 steps/min).  The lower end (48 steps/min) was 1.4 Hz
#: (84 steps/min), the slow end of healthy adults, until two real walks of the project's
#: issue 9 had cadences below it; it now covers slow pathological gait as that issue
#: states it (about 50-80 steps/min) with a margin; the figure is the issue's, not
#: checked here against a published norm.  The range spans more than an octave of stride
#: lags, so a stride is told from two strides by :data:`STRIDE_HARMONIC_FRACTION` and from
#: a step by the angular velocity (:func:`walking_bouts`).
STEP_FREQUENCY_RANGE_HZ: tuple[float, float] = (0.8, 2.6)
#: Smallest autocorrelation of the acceleration norm at the stride lag ("stride
#: regularity", Moe-Nilssen and Helbostad 2004, typically 0.6-0.9 in healthy gait), judged
#: on the *steady part* of the candidate (one stride trimmed at each end,
#: :func:`walking_bouts`): the regularity is defined on steady-state walking, and gait
#: initiation and termination (about one stride each) are not periodic.
WALK_MIN_REGULARITY: float = 0.5
#: A stride period is looked for only up to this fraction (one over it) of the run: the
#: regularity is then the correlation of the run with itself shifted by a stride over at
#: least two thirds of it.  With two (lag up to half the run, as before) a stand-up then a
#: sit-down, two similar movements 1.5 s apart, scored 0.65 on a simulated chest sensor
#: (walking, falsely); a plain 5 m walk has about 3.5 strides at 1.8 steps/s, more when
#: slower.
MIN_STRIDES_IN_RUN: int = 3
#: Of the local maxima of the stride score (the mean of the autocorrelations of the
#: acceleration norm and of the angular-velocity vector) in the stride-lag range, the
#: stride is the shortest lag scoring at least this fraction of the best one: two strides
#: score as high as one (0.99 vs 1.0 in simulated gait, 0.72 vs 0.81 on gaitmap's feet),
#: while a step scores far lower because the angular velocity mirrors between left and
#: right steps (its autocorrelation is -0.2 to -0.65 at a step on trunk and thigh sensors,
#: about 0 on shanks and feet, 0.9-1.0 at a stride).
STRIDE_HARMONIC_FRACTION: float = 0.9
#: Shortest straight walking bout kept, s (at least about 2.5 strides).
WALK_MIN_DURATION_S: float = 3.0
#: Fewest steps in a straight walking bout kept.
WALK_MIN_STEPS: int = 4
#: Largest net heading change within a straight walking bout, deg.  Below the turn
#: threshold: a bout can pass the windowed turn test and still curve slowly.
WALK_MAX_HEADING_CHANGE_DEG: float = 20.0

#: Window of the heading change of :func:`heading_change`, s.
TURN_WINDOW_S: float = 2.0
#: Moving mean applied to the windowed heading change, s (about a stride: removes what is
#: left of the gait phase).
TURN_SMOOTHING_S: float = 1.0
#: A turn: the heading changes by more than this over :data:`TURN_WINDOW_S`, deg.  Straight
#: simulated walking stays within 8.4 deg on every segment; 25 deg in 2 s is 12.5 deg/s,
#: a 6 m radius at 1.3 m/s.
TURN_MIN_HEADING_CHANGE_DEG: float = 25.0
#: Walking within this of a turn is not straight walking either (pivot steps, slowing down
#: and speeding up), s.
TURN_MARGIN_S: float = 0.5

#: Moving mean of the horizontal angular-rate norm for the sit-to-stand candidates, s.
STS_SMOOTHING_S: float = 0.5
#: Sit-to-stand candidates: the smoothed horizontal angular rate exceeds this, rad/s
#: (17 deg/s).  The trunk flexes by 30-50 deg in about a second during a sit-to-stand.
STS_MIN_HORIZONTAL_RATE_RAD_S: float = 0.3
#: Gaps of the candidate mask shorter than this are closed, s (joins stand-up and sit-down).
STS_CLOSING_S: float = 1.0
#: Each candidate run is widened by this on both sides, s, and its tilt is measured from
#: its attitude at the start of the widened run.
STS_PAD_S: float = 0.5
#: Smallest tilt excursion (peak prominence of the signed tilt), deg.  Simulated chest and
#: waist sensors tilt by 24-59 deg per transition; a backward sway between stand-up and
#: sit-down reaches 17-18 deg on the unsigned tilt (a trough on the signed one).
STS_MIN_TILT_DEG: float = 20.0
#: Duration of a transition, s (rising or sitting down takes 1-3 s).
STS_DURATION_RANGE_S: tuple[float, float] = (0.5, 4.0)
#: A transition extends, on each side of its tilt peak, to where the tilt has come this
#: fraction of the way down to that side's base.
STS_EXTENT_REL_HEIGHT: float = 0.9
#: A transition whose estimated vertical displacement is at least this (up or down) is
#: labelled ``sit_to_stand`` / ``stand_to_sit``, m.  The pelvis rises by about 0.4 m.
STS_MIN_RISE_M: float = 0.2

#: The paper's requirements that :func:`gate` can enforce (:class:`analysis.method.calibration.Calibration`).
REQUIREMENTS: tuple[str, ...] = ("sagittal", "pitch", "range_of_motion")

_DESCRIPTIONS = {
    "sagittal": f"requirement 1, motion in the sagittal plane: sagittal_fraction >= {MIN_SAGITTAL_FRACTION}",
    "pitch": f"requirement 2, rotation about the medial-lateral axis: pitch_fraction >= {MIN_PITCH_FRACTION}",
    "range_of_motion": f"requirement 3, range of motion: range_of_motion_deg > {MIN_RANGE_OF_MOTION_DEG}",
}


# --------------------------------------------------------------------------- the bout


def _plain(value):
    """NumPy scalars and arrays -> Python numbers and tuples (for tidy tables)."""
    if isinstance(value, np.ndarray):
        return tuple(_plain(v) for v in value.tolist())
    if isinstance(value, (list, tuple)):
        return tuple(_plain(v) for v in value)
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    return value


@dataclass(frozen=True)
class Bout:
    """A stretch of a recording selected by a rule, with the numbers that selected it.

    Attributes
    ----------
    kind
        One of :data:`BOUT_KINDS`.
    start, stop
        Sample indices, ``[start, stop)``.
    start_s, stop_s
        The same in seconds from the first sample (``index / sampling_rate_hz``).
    figures
        The figures computed for the bout (read-only mapping): those the rule tested and
        descriptive ones, with units in their names (e.g. ``heading_change_deg``,
        ``n_steps``, ``acc_norm_sd_m_s2``); after :func:`gate` also the calibration's
        quality figures.  Vectors are tuples, in the sensor frame.
    rule
        Short text of the rule and the thresholds (and windows) that chose the bout.
    accepted
        ``None`` for a candidate not judged yet, ``True`` / ``False`` once judged (a turn
        is always ``False``: it is reported to be excluded).
    reason
        Why it was rejected (every failed test, ``"; "``-separated), or ``""``.
    """

    kind: str
    start: int
    stop: int
    start_s: float
    stop_s: float
    figures: Mapping = field(default_factory=dict, hash=False)
    rule: str = ""
    accepted: bool | None = None
    reason: str = ""

    def __post_init__(self) -> None:
        if self.kind not in BOUT_KINDS:
            raise ValueError(f"kind must be one of {BOUT_KINDS}, got {self.kind!r}")
        if not 0 <= int(self.start) < int(self.stop):
            raise ValueError(f"need 0 <= start < stop, got [{self.start}, {self.stop})")
        object.__setattr__(self, "start", int(self.start))
        object.__setattr__(self, "stop", int(self.stop))
        object.__setattr__(self, "start_s", float(self.start_s))
        object.__setattr__(self, "stop_s", float(self.stop_s))
        object.__setattr__(
            self, "figures", MappingProxyType({str(k): _plain(v) for k, v in dict(self.figures).items()})
        )

    @property
    def duration_s(self) -> float:
        """``stop_s - start_s``, s."""
        return self.stop_s - self.start_s

    @property
    def n_samples(self) -> int:
        """``stop - start``."""
        return self.stop - self.start

    @property
    def slice(self) -> slice:
        """``slice(start, stop)``, to index the recording's arrays."""
        return slice(self.start, self.stop)

    def with_figures(self, **figures) -> Bout:
        """A copy with more (or replaced) figures."""
        return replace(self, figures={**self.figures, **figures})


def _bout(kind: str, start: int, stop: int, rate: float, figures: dict, rule: str, *,
          accepted: bool | None = None, reason: str = "") -> Bout:
    return Bout(kind, int(start), int(stop), start / rate, stop / rate, figures, rule, accepted, reason)


# --------------------------------------------------------------------------- validation


def _samples(duration_s: float, rate: float, *, minimum: int = 1) -> int:
    return max(minimum, int(round(duration_s * rate)))


def _unit_rows(vectors: np.ndarray) -> np.ndarray:
    norms = np.linalg.norm(vectors, axis=-1, keepdims=True)
    return vectors / np.where(norms > 0, norms, 1.0)


def _moving_mean(x: np.ndarray, window: int) -> np.ndarray:
    return ndimage.uniform_filter1d(x, size=max(1, window), axis=0, mode="nearest")


# --------------------------------------------------------------------------- attitude


def _rotate(rotation: Rotation, vectors: np.ndarray) -> np.ndarray:
    """``rotation.apply(vectors)``, also for read-only arrays (e.g. a loaded recording's).

    scipy's ``Rotation.apply`` (1.17, Cython memoryview) refuses a read-only buffer; only then
    is a writeable copy made, so the caller's array is never modified nor copied needlessly.
    """
    return rotation.apply(vectors if vectors.flags.writeable else vectors.copy())


@dataclass(frozen=True)
class _Motion:
    """What every detector needs, computed once per recording."""

    rate: float
    acc: np.ndarray
    gyr: np.ndarray
    quaternions: np.ndarray  # C(t), sensor t -> reference frame (sample 0)
    force_ref: np.ndarray  # specific force in the reference frame
    down_ref: np.ndarray  # unit down vertical in the reference frame, per sample
    vertical_window_s: float

    @property
    def n(self) -> int:
        return self.acc.shape[0]

    @property
    def acc_norm(self) -> np.ndarray:
        return np.linalg.norm(self.acc, axis=1)

    def down_sensor(self) -> np.ndarray:
        return Rotation.from_quat(self.quaternions).inv().apply(self.down_ref)


def _motion(acc, gyr, sampling_rate_hz, vertical_window_s: float = VERTICAL_WINDOW_S) -> _Motion:
    acc, gyr = checks.imu_samples(acc, gyr)
    rate = checks.sampling_rate(sampling_rate_hz)
    vertical_window_s = checks.positive(vertical_window_s, "vertical_window_s")
    quaternions = attitude_quaternions(gyr, rate)
    force_ref = _rotate(Rotation.from_quat(quaternions), acc)
    down_ref = -_unit_rows(_moving_mean(force_ref, _samples(vertical_window_s, rate)))
    return _Motion(rate, acc, gyr, quaternions, force_ref, down_ref, vertical_window_s)


def attitude(gyr, sampling_rate_hz: float) -> Rotation:
    """Attitude of the sensor relative to its first sample, integrated from the gyroscope.

    Parameters
    ----------
    gyr
        (N, 3) angular velocity, sensor frame, rad/s.
    sampling_rate_hz
        Sampling rate, Hz.

    Returns
    -------
    scipy.spatial.transform.Rotation
        N rotations ``C(t)`` mapping sensor-frame vectors at sample ``t`` to the sensor
        frame at sample 0 (``C(0)`` is the identity): ``dC/dt = C [ω×]``, each step the
        exact rotation by the mid-point rate over one sample.  It drifts by the gyro bias
        times the elapsed time; use relative rotations ``C(t1).inv() * C(t2)``.
    """
    gyr = checks.vectors(gyr, "gyr", min_samples=2)
    return Rotation.from_quat(attitude_quaternions(gyr, checks.sampling_rate(sampling_rate_hz)))


def gravity_direction(
    acc, gyr, sampling_rate_hz: float, *, window_s: float = VERTICAL_WINDOW_S, method: str = "gyro-aided"
) -> np.ndarray:
    """The local vertical (pointing **down**) in the sensor frame, per sample.

    Specific force points up at rest, so the down direction is the *negated* direction of
    the low-passed specific force.

    Parameters
    ----------
    acc, gyr
        (N, 3) specific force (m/s^2) and angular velocity (rad/s), sensor frame.
    sampling_rate_hz
        Sampling rate, Hz.
    window_s
        Length of the centred moving mean, s.
    method
        ``"gyro-aided"`` (default): the specific force is rotated into the gyro-integrated
        frame of the first sample (:func:`attitude`), averaged there, and rotated back:
        right however much the sensor rotates within the window.  ``"low-pass"``: the moving
        mean of the sensor-frame specific force (right only for a sensor that keeps its
        attitude over the window; on a swinging limb it is the mean of rotating directions).

    Returns
    -------
    numpy.ndarray
        (N, 3) unit vectors, sensor frame.
    """
    if method == "low-pass":
        acc, _ = checks.imu_samples(acc, gyr)
        rate = checks.sampling_rate(sampling_rate_hz)
        return -_unit_rows(_moving_mean(acc, _samples(checks.positive(window_s, "window_s"), rate)))
    if method != "gyro-aided":
        raise ValueError(f"method must be 'gyro-aided' or 'low-pass', got {method!r}")
    return _motion(acc, gyr, sampling_rate_hz, window_s).down_sensor()


def vertical_rate(
    gyr, acc, sampling_rate_hz: float, *, window_s: float = VERTICAL_WINDOW_S, method: str = "gyro-aided"
) -> np.ndarray:
    """Angular velocity about the local vertical (the yaw rate), rad/s.

    ``ω · d`` with ``d`` the unit **down** vector of :func:`gravity_direction`: positive is
    a rotation about the down axis, i.e. clockwise seen from above, a turn to the **right**
    (body frame x forward, y right, z down: x turns toward y).

    Its time integral is the heading change only for a sensor that does not pitch and roll
    at the same time; on a limb in gait the coning of the swing adds a spurious net yaw
    every stride (see the module notes): use :func:`heading_change` for turns.

    Parameters
    ----------
    gyr, acc
        (N, 3) angular velocity (rad/s) and specific force (m/s^2), sensor frame.
    sampling_rate_hz
        Sampling rate, Hz.
    window_s, method
        Of the vertical estimate (:func:`gravity_direction`).

    Returns
    -------
    numpy.ndarray
        (N,) yaw rate, rad/s.
    """
    down = gravity_direction(acc, gyr, sampling_rate_hz, window_s=window_s, method=method)
    return np.einsum("ij,ij->i", checks.vectors(gyr, "gyr", min_samples=2), down)


def _twist_deg(q_start: np.ndarray, q_stop: np.ndarray, down_ref: np.ndarray) -> np.ndarray:
    """Twist (deg) about ``down_ref`` of the reference-frame rotation from pose 1 to pose 2.

    ``W = C2 C1^-1`` takes the sensor from its pose at the first instant to its pose at the
    second (reference-frame coordinates); its twist about the down axis is the heading
    change, positive to the right, wrapped to (-180, 180].
    """
    relative = (Rotation.from_quat(q_stop) * Rotation.from_quat(q_start).inv()).as_quat()
    along = np.einsum("...j,...j->...", relative[..., :3], down_ref)
    angle = 2.0 * np.arctan2(along, relative[..., 3])
    return np.degrees((angle + np.pi) % (2.0 * np.pi) - np.pi)


def _heading_change(motion: _Motion, window_s: float, smoothing_s: float) -> np.ndarray:
    n = motion.n
    half = _samples(window_s, motion.rate) // 2
    index = np.arange(n)
    first = np.clip(index - half, 0, n - 1)
    last = np.clip(index + half, 0, n - 1)
    change = _twist_deg(motion.quaternions[first], motion.quaternions[last], motion.down_ref)
    return _moving_mean(change, _samples(smoothing_s, motion.rate))


def heading_change(
    acc, gyr, sampling_rate_hz: float, *, window_s: float = TURN_WINDOW_S, smoothing_s: float = TURN_SMOOTHING_S,
    vertical_window_s: float = VERTICAL_WINDOW_S,
) -> np.ndarray:
    """Heading change over a sliding window, deg (positive: turning right).

    At sample ``t`` it is the twist about the vertical of the sensor's rotation from
    ``t - window_s/2`` to ``t + window_s/2`` (the gyro-integrated relative rotation, seen
    in a frame where the vertical is known), then averaged over ``smoothing_s``.  Unlike
    the integral of :func:`vertical_rate` this does not drift on swinging limbs.  Windows
    are clipped at the ends of the recording.

    Parameters
    ----------
    acc, gyr
        (N, 3) specific force (m/s^2) and angular velocity (rad/s), sensor frame.
    sampling_rate_hz
        Sampling rate, Hz.
    window_s
        Window over which the heading change is measured, s (:data:`TURN_WINDOW_S`).
    smoothing_s
        Moving mean afterwards, s (:data:`TURN_SMOOTHING_S`, about a stride).
    vertical_window_s
        Window of the vertical estimate (:func:`gravity_direction`).

    Returns
    -------
    numpy.ndarray
        (N,) deg, within (-180, 180].
    """
    motion = _motion(acc, gyr, sampling_rate_hz, vertical_window_s)
    return _heading_change(
        motion, checks.positive(window_s, "window_s"), checks.positive(smoothing_s, "smoothing_s")
    )


def _net_heading_deg(motion: _Motion, start: int, stop: int, smoothing_s: float) -> float:
    """Heading change from the start to the end of a bout, averaged over the gait phase.

    The twist between ``start + u`` and ``stop - m + u`` for ``u = 0 .. m-1``
    (``m`` samples of ``smoothing_s``, at most half the bout) averaged as a circular mean:
    pairs of instants a fixed lag apart, sampled over about a stride at both ends.
    """
    m = max(1, min(_samples(smoothing_s, motion.rate), (stop - start) // 2))
    first = start + np.arange(m)
    last = stop - m + np.arange(m)
    middle = (first + last) // 2
    twists = np.radians(_twist_deg(motion.quaternions[first], motion.quaternions[last], motion.down_ref[middle]))
    return float(np.degrees(np.arctan2(np.sin(twists).mean(), np.cos(twists).mean())))


# --------------------------------------------------------------------------- quiet stance


def quiet_stance_windows(
    acc,
    gyr,
    sampling_rate_hz: float,
    *,
    window_s: float = QUIET_WINDOW_S,
    max_acc_sd_m_s2: float = QUIET_MAX_ACC_SD_M_S2,
    max_gyr_norm_rad_s: float = QUIET_MAX_GYR_NORM_RAD_S,
    gravity_band_m_s2: tuple[float, float] = STATIC_NORM_BAND_M_S2,
    reference_vertical=None,
    max_tilt_deg: float = QUIET_MAX_TILT_DEG,
    min_duration_s: float | None = None,
    vertical_estimator: str = "geometric_median",
    order: str = "stillness",
    max_count: int | None = None,
) -> list[Bout]:
    """Stretches where the sensor is still (and upright, given a reference): quiet stance.

    A sample is still when the centred window of ``window_s`` around it has an SD of the
    acceleration norm of at most ``max_acc_sd_m_s2``, a mean angular-rate norm of at most
    ``max_gyr_norm_rad_s``, a mean specific force whose norm is within
    ``gravity_band_m_s2`` (as :func:`analysis.method.calibration.estimate_vertical` requires), and,
    if ``reference_vertical`` is given, whose direction (``-mean(acc)`` normalised, the
    down vertical) is within ``max_tilt_deg`` of it.  Each bout is a run of still samples
    lasting at least ``min_duration_s``: every sample of it is the centre of a still
    window, so a bout stays about half a window clear of the motion around it (a still
    period of length ``P`` between movements gives a bout of about ``P - window_s``).
    Windows are completed at the ends of the recording by mirroring
    (:func:`analysis.method.segmentation.moving_std`), so a recording that is still throughout is
    one bout from its first to its last sample.

    Parameters
    ----------
    acc, gyr
        (N, 3) specific force (m/s^2) and angular velocity (rad/s), any sensor frame.
    sampling_rate_hz
        Sampling rate, Hz.
    window_s
        Window length, s (at most the recording).
    max_acc_sd_m_s2, max_gyr_norm_rad_s, gravity_band_m_s2
        Stillness thresholds (:data:`QUIET_MAX_ACC_SD_M_S2`, :data:`QUIET_MAX_GYR_NORM_RAD_S`).
    reference_vertical
        Optional (3,) down direction in the sensor frame of the upright posture (e.g. from
        an earlier quiet stance, or the nominal mounting); windows tilted from it by more
        than ``max_tilt_deg`` are not quiet *stance* (sitting, lying).
    max_tilt_deg
        See ``reference_vertical`` (:data:`QUIET_MAX_TILT_DEG`).
    min_duration_s
        Shortest bout, s; default ``window_s``.
    vertical_estimator
        Estimator of the ``vertical`` figure (:func:`analysis.method.calibration.estimate_vertical`):
        default ``"geometric_median"``, which is rotation-equivariant (the paper's
        coordinate-wise ``"median"`` depends on the sensor axes).
    order
        ``"stillness"`` (default: smallest SD of the acceleration norm first) or ``"time"``.
    max_count
        Return at most this many bouts (after ordering); ``None`` for all.

    Returns
    -------
    list of Bout
        ``kind="quiet_stance"`` with figures ``acc_norm_sd_m_s2`` (over the bout),
        ``max_window_acc_norm_sd_m_s2`` and ``max_window_gyr_norm_mean_rad_s`` (the largest
        windowed figures of its samples), ``acc_norm_mean_m_s2``, ``gyr_norm_mean_rad_s``,
        ``vertical`` (down, sensor frame, by :func:`analysis.method.calibration.estimate_vertical`
        with ``vertical_estimator``), ``tilt_deg`` (from the reference,
        if given), ``window_s``.
    """
    acc, gyr = checks.imu_samples(acc, gyr)
    rate = checks.sampling_rate(sampling_rate_hz)
    window_s = checks.positive(window_s, "window_s")
    if order not in ("stillness", "time"):
        raise ValueError(f"order must be 'stillness' or 'time', got {order!r}")
    window = _samples(window_s, rate, minimum=2)
    n = acc.shape[0]
    if window > n:
        raise ValueError(f"window_s={window_s} s is {window} samples, longer than the recording ({n})")
    acc_norm = np.linalg.norm(acc, axis=1)
    gyr_norm = np.linalg.norm(gyr, axis=1)
    acc_sd = moving_std(acc_norm, window)
    gyr_mean = ndimage.uniform_filter1d(gyr_norm, window, mode="reflect")
    mean_acc = ndimage.uniform_filter1d(acc, window, axis=0, mode="reflect")
    mean_norm = np.linalg.norm(mean_acc, axis=1)
    low, high = gravity_band_m_s2
    still = (acc_sd <= max_acc_sd_m_s2) & (gyr_mean <= max_gyr_norm_rad_s) & (mean_norm >= low) & (mean_norm <= high)
    rule = (
        f"quiet stance: centre of a {window_s:g} s window with SD(|acc|) <= {max_acc_sd_m_s2:g} m/s^2, "
        f"mean |gyr| <= {max_gyr_norm_rad_s:g} rad/s, |mean acc| in [{low:.3g}, {high:.3g}] m/s^2"
    )
    reference = None
    if reference_vertical is not None:
        reference = np.asarray(reference_vertical, dtype=float)
        if reference.shape != (3,) or not np.all(np.isfinite(reference)) or not np.linalg.norm(reference) > 0:
            raise ValueError(f"reference_vertical must be a finite non-zero 3-vector, got {reference_vertical!r}")
        reference = reference / np.linalg.norm(reference)
        cos_tilt = -(mean_acc @ reference) / np.where(mean_norm > 0, mean_norm, 1.0)
        still &= cos_tilt >= np.cos(np.radians(max_tilt_deg))
        rule += f", vertical within {max_tilt_deg:g} deg of the reference"
    min_samples = _samples(window_s if min_duration_s is None else float(min_duration_s), rate)
    rule += f"; runs of >= {min_samples / rate:g} s"
    bouts = []
    for start, stop in active_runs(still):  # loop over bouts
        if stop - start < min_samples:
            continue
        part = slice(start, stop)
        vertical = estimate_vertical(acc[part], estimator=vertical_estimator, min_samples=1)
        figures = {
            "acc_norm_sd_m_s2": float(acc_norm[part].std()),
            "max_window_acc_norm_sd_m_s2": float(acc_sd[part].max()),
            "acc_norm_mean_m_s2": float(acc_norm[part].mean()),
            "gyr_norm_mean_rad_s": float(gyr_norm[part].mean()),
            "max_window_gyr_norm_mean_rad_s": float(gyr_mean[part].max()),
            "vertical": vertical,
            "window_s": window_s,
        }
        if reference is not None:
            figures["tilt_deg"] = float(np.degrees(np.arccos(np.clip(vertical @ reference, -1.0, 1.0))))
        bouts.append(_bout("quiet_stance", start, stop, rate, figures, rule))
    if order == "stillness":
        bouts.sort(key=lambda b: (b.figures["acc_norm_sd_m_s2"], b.figures["gyr_norm_mean_rad_s"]))
    return bouts if max_count is None else bouts[: int(max_count)]


# --------------------------------------------------------------------------- walking


def _autocorrelation(x: np.ndarray) -> np.ndarray:
    """Unbiased autocorrelation (lag 0 = 1) of a signal; of a vector signal, of the dot product.

    For (N, k) input it is ``mean(x(t) . x(t + lag)) / mean(|x|^2)`` after removing the mean
    of each column: unchanged by a fixed rotation of the vectors.  All NaN when the signal
    is constant.
    """
    x = np.asarray(x, dtype=float)
    x = (x - x.mean(axis=0)).reshape(x.shape[0], -1)
    n = x.shape[0]
    power = (np.abs(np.fft.rfft(x, 2 * n, axis=0)) ** 2).sum(axis=1)
    autocov = np.fft.irfft(power)[:n] / (n - np.arange(n))
    if not autocov[0] > 0:
        return np.full(n, np.nan)
    return autocov / autocov[0]


def _stride_period(x: np.ndarray, rate: float, step_frequency_hz: tuple[float, float],
                   gyr: np.ndarray | None = None, min_strides: int | None = None) -> tuple[float, float]:
    """Stride period (s) and regularity from the unbiased autocorrelation of ``x``.

    The stride score is the autocorrelation ``r`` of ``x`` (the acceleration norm) or, given
    ``gyr``, the mean of ``r`` and of the angular-velocity vector's autocorrelation.  Among
    the local maxima of the score at lags from ``2 / f_max`` to ``2 / f_min`` (two steps;
    at most the segment / ``min_strides``, default :data:`MIN_STRIDES_IN_RUN`), the stride is the shortest lag scoring
    at least :data:`STRIDE_HARMONIC_FRACTION` of the best, refined by a parabola through
    ``r``; the regularity is ``r`` there.  ``(nan, nan)`` when the range is empty, and
    ``(nan, max r)`` when the score has no local maximum inside it.
    """
    x = np.asarray(x, dtype=float)
    n = x.size
    f_low, f_high = step_frequency_hz
    lag_low = int(np.floor(2.0 / f_high * rate))
    lag_high = int(np.ceil(2.0 / f_low * rate))
    lag_high = min(lag_high, n // (min_strides or MIN_STRIDES_IN_RUN) - 1)  # strides in the segment
    if lag_low < 1 or lag_high <= lag_low + 1:
        return float("nan"), float("nan")
    r = _autocorrelation(x)
    if not np.isfinite(r[0]):
        return float("nan"), float("nan")
    score = r if gyr is None else 0.5 * (r + np.nan_to_num(_autocorrelation(gyr), nan=0.0))
    lags = np.arange(lag_low + 1, lag_high)  # interior: a peak has both neighbours in range
    peaks = lags[(score[lags] >= score[lags - 1]) & (score[lags] > score[lags + 1])]
    if peaks.size == 0:
        return float("nan"), float(r[lag_low: lag_high + 1].max())
    best = score[peaks].max()
    if best > 0:
        k = int(peaks[score[peaks] >= STRIDE_HARMONIC_FRACTION * best][0])
    else:
        k = int(peaks[np.argmax(score[peaks])])
    a, b, c = r[k - 1], r[k], r[k + 1]
    denom = a - 2.0 * b + c
    shift = float(np.clip(0.5 * (a - c) / denom, -0.5, 0.5)) if denom < 0 else 0.0
    return float((k + shift) / rate), float(b - 0.25 * (a - c) * shift)


def _steady_stride(acc_norm: np.ndarray, gyr: np.ndarray, start: int, stop: int, rate: float,
                   step_frequency_hz: tuple[float, float]) -> dict:
    """Stride period and regularity of a candidate, on its steady part.

    The whole candidate first; then, if it has a stride period ``T``, the candidate without
    its first and last ``T`` (gait initiation and termination), if that still holds two
    strides, with the lag searched within :data:`STRIDE_SEARCH_FRACTION` of ``T``.  The
    more regular of the two is used: trimming removes the non-periodic ends but shortens
    the overlap of the autocorrelation, whose noise grows on short runs (a 4.5 s real
    walk: 0.52 whole, 0.40 trimmed).  Returns the figures ``stride_period_s``,
    ``stride_regularity`` (of the part used), ``stride_regularity_whole``,
    ``steady_start``, ``steady_stop`` (indices of the part used).
    """
    part = slice(start, stop)
    period, regularity = _stride_period(acc_norm[part], rate, step_frequency_hz, gyr[part])
    out = {"stride_period_s": period, "stride_regularity": regularity, "stride_regularity_whole": regularity,
           "steady_start": start, "steady_stop": stop}
    if np.isfinite(period):
        trim = _samples(period, rate)
        first, last = start + trim, stop - trim
        if last - first >= 2 * trim + 4:
            steady = slice(first, last)
            # the same stride (within STRIDE_SEARCH_FRACTION), re-measured; the whole run
            # already holds MIN_STRIDES_IN_RUN of them, two suffice here
            near = (2.0 / ((1.0 + STRIDE_SEARCH_FRACTION) * period),
                    2.0 / ((1.0 - STRIDE_SEARCH_FRACTION) * period))
            p2, r2 = _stride_period(acc_norm[steady], rate, near, gyr[steady], min_strides=2)
            if np.isfinite(p2) and not r2 <= regularity:
                out.update(stride_period_s=p2, stride_regularity=r2, steady_start=first, steady_stop=last)
    return out


def _walking_activity(motion: _Motion, min_acc_sd_m_s2: float, closing_s: float) -> np.ndarray:
    sd = moving_std(motion.acc_norm, min(motion.n, _samples(WALK_SD_WINDOW_S, motion.rate, minimum=2)))
    return close_mask(sd > min_acc_sd_m_s2, _samples(closing_s, motion.rate, minimum=0))


def _turns(motion: _Motion, change: np.ndarray, min_heading_change_deg: float, window_s: float,
           smoothing_s: float) -> list[Bout]:
    mask = np.abs(change) > min_heading_change_deg
    rule = (
        f"turn: |heading change| over {window_s:g} s (twist of the gyro-integrated rotation about the "
        f"vertical, {smoothing_s:g} s moving mean) > {min_heading_change_deg:g} deg"
    )
    rate = motion.rate
    # an unwrapped, smoothed heading path: the windowed change is about window * heading rate
    path = np.cumsum(change) / (_samples(window_s, rate) or 1)
    spread = (_samples(window_s, rate) + _samples(smoothing_s, rate)) // 2
    bouts = []
    for start, stop in active_runs(mask):
        # the exact twist between the ends wraps at +/-180 deg: unwrap it to the nearest
        # value of the smoothed path (taken over the run widened by the path's blur)
        rough = float(path[min(motion.n - 1, stop - 1 + spread)] - path[max(0, start - spread)])
        exact = _net_heading_deg(motion, start, stop, smoothing_s)
        heading = exact + 360.0 * round((rough - exact) / 360.0)
        duration = (stop - start) / rate
        figures = {
            "heading_change_deg": heading,
            "peak_window_heading_change_deg": float(change[start:stop][np.argmax(np.abs(change[start:stop]))]),
            "mean_yaw_rate_deg_s": heading / duration,
            "window_s": window_s,
        }
        bouts.append(_bout("turn", start, stop, rate, figures, rule, accepted=False,
                           reason="turn: excluded from straight walking"))
    return bouts


def turns(
    acc,
    gyr,
    sampling_rate_hz: float,
    *,
    min_heading_change_deg: float = TURN_MIN_HEADING_CHANGE_DEG,
    window_s: float = TURN_WINDOW_S,
    smoothing_s: float = TURN_SMOOTHING_S,
    vertical_window_s: float = VERTICAL_WINDOW_S,
) -> list[Bout]:
    """Turns: where the heading changes by more than a threshold over a sliding window.

    Parameters
    ----------
    acc, gyr
        (N, 3) specific force (m/s^2) and angular velocity (rad/s), any sensor frame.
    sampling_rate_hz
        Sampling rate, Hz.
    min_heading_change_deg
        A sample is in a turn when ``|heading_change| >`` this
        (:data:`TURN_MIN_HEADING_CHANGE_DEG`).
    window_s, smoothing_s, vertical_window_s
        Of :func:`heading_change`.

    Returns
    -------
    list of Bout
        ``kind="turn"``, ``accepted=False``, in time order, with figures
        ``heading_change_deg`` (from the start to the end of the turn, positive to the
        right: the phase-averaged twist, unwrapped beyond ±180 deg by the integral of the
        windowed heading change), ``peak_window_heading_change_deg``,
        ``mean_yaw_rate_deg_s`` (heading change / duration), ``window_s``.  A turn's extent includes up to about
        ``(window_s + smoothing_s) / 2`` before and after the rotation itself.
    """
    motion = _motion(acc, gyr, sampling_rate_hz, vertical_window_s)
    window_s = checks.positive(window_s, "window_s")
    smoothing_s = checks.positive(smoothing_s, "smoothing_s")
    change = _heading_change(motion, window_s, smoothing_s)
    return _turns(motion, change, float(min_heading_change_deg), window_s, smoothing_s)


def _default_walking(motion: _Motion) -> tuple[list[Bout], list[Bout], list[Bout], list[Bout]]:
    """:func:`_walking` with every threshold at its module default (those of :func:`walking_bouts`)."""
    return _walking(
        motion, min_duration_s=WALK_MIN_DURATION_S, min_steps=WALK_MIN_STEPS,
        max_heading_change_deg=WALK_MAX_HEADING_CHANGE_DEG, min_acc_sd_m_s2=WALK_MIN_ACC_SD_M_S2,
        min_regularity=WALK_MIN_REGULARITY, step_frequency_hz=STEP_FREQUENCY_RANGE_HZ,
        closing_s=WALK_CLOSING_S, turn_heading_change_deg=TURN_MIN_HEADING_CHANGE_DEG,
        turn_window_s=TURN_WINDOW_S, turn_smoothing_s=TURN_SMOOTHING_S, turn_margin_s=TURN_MARGIN_S,
    )


def _walking(
    motion: _Motion,
    *,
    min_duration_s: float,
    min_steps: int,
    max_heading_change_deg: float,
    min_acc_sd_m_s2: float,
    min_regularity: float,
    step_frequency_hz: tuple[float, float],
    closing_s: float,
    turn_heading_change_deg: float,
    turn_window_s: float,
    turn_smoothing_s: float,
    turn_margin_s: float,
) -> tuple[list[Bout], list[Bout], list[Bout], list[Bout]]:
    """(kept walking bouts, rejected straight walking parts, turns, candidates that are not walking)."""
    rate = motion.rate
    active = _walking_activity(motion, min_acc_sd_m_s2, closing_s)
    change = _heading_change(motion, turn_window_s, turn_smoothing_s)
    turn_bouts = _turns(motion, change, turn_heading_change_deg, turn_window_s, turn_smoothing_s)
    turning = np.zeros(motion.n, dtype=bool)
    margin = _samples(turn_margin_s, rate, minimum=0)
    for turn in turn_bouts:
        turning[max(0, turn.start - margin): turn.stop + margin] = True
    f_low, f_high = step_frequency_hz
    rule = (
        f"walking: SD(|acc|) over {WALK_SD_WINDOW_S:g} s > {min_acc_sd_m_s2:g} m/s^2 (gaps < {closing_s:g} s closed), "
        f"minus turns (|heading change| over {turn_window_s:g} s > {turn_heading_change_deg:g} deg) "
        f"+/- {turn_margin_s:g} s; stride autocorrelation of |acc| >= {min_regularity:g} at a step frequency in "
        f"[{f_low:g}, {f_high:g}] Hz (steps/s), >= {MIN_STRIDES_IN_RUN} strides, on the whole run or without "
        f"its first and last stride; duration >= {min_duration_s:g} s, steps >= {min_steps}, "
        f"|net heading change| <= {max_heading_change_deg:g} deg"
    )
    kept, rejected, not_walking = [], [], []
    acc_norm = motion.acc_norm
    for start, stop in active_runs(active & ~turning):  # loop over candidate bouts
        duration = (stop - start) / rate
        stride = _steady_stride(acc_norm, motion.gyr, start, stop, rate, step_frequency_hz)
        stride_s, regularity = stride["stride_period_s"], stride["stride_regularity"]
        common = {
            "stride_period_s": stride_s,
            "step_frequency_hz": 2.0 / stride_s,
            "stride_regularity": regularity,
            "stride_regularity_whole": stride["stride_regularity_whole"],
            "steady_start_s": stride["steady_start"] / rate,
            "steady_stop_s": stride["steady_stop"] / rate,
            "acc_norm_sd_m_s2": float(acc_norm[start:stop].std()),
        }
        if not (np.isfinite(stride_s) and regularity >= min_regularity):
            # not periodic: not walking at all; reported (kind "rejected") with the failing figure
            if not np.isfinite(stride_s):
                why = (f"not walking: no stride period (no autocorrelation peak at a step frequency in "
                       f"[{f_low:g}, {f_high:g}] Hz with two strides in {duration:.2f} s)")
            else:
                why = (f"not walking: stride_regularity={regularity:.3g} < {min_regularity:g} "
                       f"(|acc| autocorrelation at the stride lag {stride_s:.2f} s, steady part)")
            not_walking.append(_bout("rejected", start, stop, rate, {"candidate": "walking", **common}, rule,
                                     accepted=False, reason=why))
            continue
        n_steps = 2.0 * duration / stride_s
        heading = _net_heading_deg(motion, start, stop, turn_smoothing_s)
        figures = {
            "heading_change_deg": heading,
            "mean_yaw_rate_deg_s": heading / duration,
            "max_window_heading_change_deg": float(np.abs(change[start:stop]).max()),
            "n_steps": float(n_steps),
            **common,
        }
        failures = []
        if duration < min_duration_s:
            failures.append(f"duration {duration:.2f} s < {min_duration_s:g} s")
        if n_steps < min_steps:
            failures.append(f"n_steps {n_steps:.1f} < {min_steps}")
        if abs(figures["heading_change_deg"]) > max_heading_change_deg:
            failures.append(
                f"|heading_change_deg| {abs(figures['heading_change_deg']):.1f} > {max_heading_change_deg:g}"
                " (not straight)"
            )
        if failures:
            rejected.append(
                _bout("walking", start, stop, rate, figures, rule, accepted=False, reason="; ".join(failures))
            )
        else:
            kept.append(_bout("walking", start, stop, rate, figures, rule))
    return kept, rejected, turn_bouts, not_walking


def walking_bouts(
    acc,
    gyr,
    sampling_rate_hz: float,
    *,
    min_duration_s: float = WALK_MIN_DURATION_S,
    min_steps: int = WALK_MIN_STEPS,
    max_heading_change_deg: float = WALK_MAX_HEADING_CHANGE_DEG,
    min_acc_sd_m_s2: float = WALK_MIN_ACC_SD_M_S2,
    min_regularity: float = WALK_MIN_REGULARITY,
    step_frequency_hz: tuple[float, float] = STEP_FREQUENCY_RANGE_HZ,
    closing_s: float = WALK_CLOSING_S,
    turn_heading_change_deg: float = TURN_MIN_HEADING_CHANGE_DEG,
    turn_window_s: float = TURN_WINDOW_S,
    turn_smoothing_s: float = TURN_SMOOTHING_S,
    turn_margin_s: float = TURN_MARGIN_S,
    vertical_window_s: float = VERTICAL_WINDOW_S,
    include_rejected: bool = False,
    include_turns: bool = False,
    include_not_walking: bool = False,
) -> list[Bout]:
    """Straight walking bouts, split at turns, from one sensor of unknown mounting.

    1. Activity: the moving SD of the acceleration norm over :data:`WALK_SD_WINDOW_S`
       exceeds ``min_acc_sd_m_s2``; gaps shorter than ``closing_s`` are closed.
    2. Turns (:func:`turns`) widened by ``turn_margin_s`` are removed.
    3. Each remaining run is walking if the autocorrelation of its acceleration norm is at
       least ``min_regularity`` at its stride lag, on the whole run or on its steady part:
       the stride period ``T`` is found on the whole run, then period and regularity again
       on the run without its first and last ``T`` (gait initiation and termination, lag
       within :data:`STRIDE_SEARCH_FRACTION` of ``T``) when two strides remain; the more
       regular of the two counts.  The stride lag is a local maximum, at two steps of a
       step frequency in ``step_frequency_hz`` (steps/s) and at most a third of the run
       (:data:`MIN_STRIDES_IN_RUN`), of the mean of the autocorrelations of the
       acceleration norm and of the angular-velocity vector: the shortest such lag within
       :data:`STRIDE_HARMONIC_FRACTION` of the best (not two strides; not a step, where
       the angular velocity mirrors).  Other runs are not walking: ``kind="rejected"``
       bouts with the failing figure in ``reason`` (``include_not_walking``).
    4. A walking run is kept when it lasts ``min_duration_s``, has ``min_steps`` steps
       (``2 duration / stride period``) and its net heading change (phase-averaged twist
       from its start to its end) is within ``max_heading_change_deg``.

    Parameters
    ----------
    acc, gyr
        (N, 3) specific force (m/s^2) and angular velocity (rad/s), any sensor frame.
    sampling_rate_hz
        Sampling rate, Hz.
    min_duration_s, min_steps, max_heading_change_deg, min_acc_sd_m_s2, min_regularity,
    step_frequency_hz, closing_s
        Walking thresholds (module constants ``WALK_*`` and :data:`STEP_FREQUENCY_RANGE_HZ`).
    turn_heading_change_deg, turn_window_s, turn_smoothing_s, turn_margin_s
        Turn detection (:data:`TURN_MIN_HEADING_CHANGE_DEG`, :data:`TURN_WINDOW_S`,
        :data:`TURN_SMOOTHING_S`, :data:`TURN_MARGIN_S`).
    vertical_window_s
        Of the vertical estimate (:func:`gravity_direction`).
    include_rejected
        Also return walking parts that failed step 4 (``accepted=False`` with the reason).
    include_turns
        Also return the turns (``kind="turn"``, ``accepted=False``).
    include_not_walking
        Also return the runs that failed step 3 (``kind="rejected"``, ``accepted=False``,
        figure ``candidate="walking"``, the stride figures and the reason).

    Returns
    -------
    list of Bout
        In time order.  Walking figures: ``heading_change_deg`` (net, start to end,
        phase-averaged twist about the vertical), ``mean_yaw_rate_deg_s``,
        ``max_window_heading_change_deg`` (largest ``|heading_change|`` inside), ``n_steps``, ``step_frequency_hz``,
        ``stride_period_s``, ``stride_regularity`` (the part used), ``stride_regularity_whole``
        (whole run), ``steady_start_s``, ``steady_stop_s`` (the part used),
        ``acc_norm_sd_m_s2``.  Kept bouts have
        ``accepted=None`` until :func:`gate` judges them for the calibration.
    """
    motion = _motion(acc, gyr, sampling_rate_hz, vertical_window_s)
    kept, rejected, turn_bouts, not_walking = _walking(
        motion,
        min_duration_s=float(min_duration_s),
        min_steps=int(min_steps),
        max_heading_change_deg=float(max_heading_change_deg),
        min_acc_sd_m_s2=float(min_acc_sd_m_s2),
        min_regularity=float(min_regularity),
        step_frequency_hz=tuple(step_frequency_hz),
        closing_s=float(closing_s),
        turn_heading_change_deg=float(turn_heading_change_deg),
        turn_window_s=checks.positive(turn_window_s, "turn_window_s"),
        turn_smoothing_s=checks.positive(turn_smoothing_s, "turn_smoothing_s"),
        turn_margin_s=float(turn_margin_s),
    )
    bouts = (kept + (rejected if include_rejected else []) + (turn_bouts if include_turns else [])
             + (not_walking if include_not_walking else []))
    return sorted(bouts, key=lambda b: (b.start, b.stop))


# --------------------------------------------------------------------------- sit-to-stand


def _overlaps(start: int, stop: int, bouts: Iterable[Bout]) -> bool:
    return any(b.start < stop and start < b.stop for b in bouts)


def _vertical_displacement(motion: _Motion, start: int, stop: int, down: np.ndarray, gravity: float) -> np.ndarray:
    """Height (m, up positive) over ``[start, stop)`` by double integration, zero velocity at both ends."""
    up_acc = -(motion.force_ref[start:stop] @ down) - gravity
    velocity = np.cumsum(up_acc) / motion.rate
    velocity -= np.linspace(0.0, 1.0, velocity.size) * velocity[-1]  # the run starts and ends still
    return np.cumsum(velocity) / motion.rate


def _hump_edges(tilt: np.ndarray, peaks: np.ndarray, left_bases: np.ndarray, right_bases: np.ndarray) -> list:
    """``[first, last)`` of each tilt hump: where the tilt is above its side's threshold.

    On each side the threshold is :data:`STS_EXTENT_REL_HEIGHT` of the way down from the
    peak to that side's base (the lowest point before a higher peak, as for the
    prominence), so a hump between a seated rest and a dip keeps all of its rise.
    Neighbouring humps share at most one sample.
    """
    edges = []
    for peak, left_base, right_base in zip(peaks, left_bases, right_bases):  # loop over humps
        top = tilt[peak]
        left_level = top - STS_EXTENT_REL_HEIGHT * (top - tilt[left_base])
        right_level = top - STS_EXTENT_REL_HEIGHT * (top - tilt[right_base])
        below = np.flatnonzero(tilt[left_base:peak] <= left_level)
        first = int(left_base + below[-1]) if below.size else int(left_base)
        below = np.flatnonzero(tilt[peak: right_base + 1] <= right_level)
        last = int(peak + below[0] + 1) if below.size else int(right_base + 1)
        if edges and first < edges[-1][1] - 1:
            first = edges[-1][1] - 1
        edges.append((first, last))
    return edges


def sit_to_stand_transitions(
    acc,
    gyr,
    sampling_rate_hz: float,
    *,
    min_tilt_deg: float = STS_MIN_TILT_DEG,
    min_horizontal_rate_rad_s: float = STS_MIN_HORIZONTAL_RATE_RAD_S,
    duration_range_s: tuple[float, float] = STS_DURATION_RANGE_S,
    min_rise_m: float = STS_MIN_RISE_M,
    smoothing_s: float = STS_SMOOTHING_S,
    closing_s: float = STS_CLOSING_S,
    pad_s: float = STS_PAD_S,
    exclude: Sequence[Bout] | None = None,
    vertical_window_s: float = VERTICAL_WINDOW_S,
) -> list[Bout]:
    """Sit-to-stand and stand-to-sit transitions seen by a trunk or lower-back sensor.

    A heuristic: trunk flexion then extension with the body rising or lowering.

    1. Candidates: the norm of the angular rate about the horizontal axes (the rate minus
       its component along the vertical), smoothed over ``smoothing_s``, exceeds
       ``min_horizontal_rate_rad_s``; gaps shorter than ``closing_s`` are closed and each
       run is widened by ``pad_s``.  Runs overlapping ``exclude`` (default: the walking
       bouts of :func:`walking_bouts` with default thresholds) are dropped.
    2. The signed tilt of the sensor from its attitude at the start of the widened run
       (gyro-integrated, so free of linear accelerations): the angle of the sensor axis
       that was vertical then, in the vertical plane of the run's dominant horizontal
       rotation axis, signed so that the larger excursion is positive (trunk flexion).
    3. Every peak of the tilt with a prominence of at least ``min_tilt_deg`` (it rises
       *and comes back*) is a transition, extending where the tilt is above
       :data:`STS_EXTENT_REL_HEIGHT` of its excursion below the peak, if it lasts
       ``duration_range_s``.
    4. Label: the height change over the transition (double integration of the vertical
       specific force, zero velocity at the still ends of the run) of at least
       ``min_rise_m`` up is ``"sit_to_stand"``, down ``"stand_to_sit"``, else
       ``"transition"``.  This is rough (double integration over a few seconds); it is a
       figure, not a test.

    A standing or seated bow is also a tilt hump (without the height change); turning while
    bending is not excluded.  For thigh sensors the stand-up and the sit-down are one hump
    (the thigh stays vertical in between): distinguish sitting and standing there by the
    inclination before and after instead.

    Parameters
    ----------
    acc, gyr
        (N, 3) specific force (m/s^2) and angular velocity (rad/s), any sensor frame.
    sampling_rate_hz
        Sampling rate, Hz.
    min_tilt_deg, min_horizontal_rate_rad_s, duration_range_s, min_rise_m, smoothing_s,
    closing_s, pad_s
        Thresholds (module constants ``STS_*``).
    exclude
        Bouts to stay out of (walking); ``None`` runs :func:`walking_bouts`.
    vertical_window_s
        Of the vertical estimate (:func:`gravity_direction`).

    Returns
    -------
    list of Bout
        In time order, ``kind`` ``"sit_to_stand"``, ``"stand_to_sit"`` or
        ``"transition"``, with figures ``peak_tilt_deg``, ``tilt_excursion_deg``
        (prominence), ``tilt_start_deg``, ``tilt_stop_deg``, ``peak_horizontal_rate_rad_s``,
        ``vertical_displacement_m``, ``direction`` (``"up"``, ``"down"``, ``"unknown"``),
        ``run_start_s``, ``run_stop_s``.
    """
    motion = _motion(acc, gyr, sampling_rate_hz, vertical_window_s)
    rate = motion.rate
    if exclude is None:
        exclude, _, _, _ = _default_walking(motion)
    exclude = list(exclude)
    low_s, high_s = duration_range_s
    rotation = Rotation.from_quat(motion.quaternions)
    omega_ref = _rotate(rotation, motion.gyr)
    along = np.einsum("ij,ij->i", omega_ref, motion.down_ref)
    horizontal = omega_ref - along[:, None] * motion.down_ref
    rate_h = _moving_mean(np.linalg.norm(horizontal, axis=1), _samples(smoothing_s, rate))
    candidates = close_mask(rate_h > min_horizontal_rate_rad_s, _samples(closing_s, rate, minimum=0))
    pad = _samples(pad_s, rate, minimum=0)
    rule = (
        f"sit-to-stand (heuristic): smoothed ({smoothing_s:g} s) horizontal angular rate > "
        f"{min_horizontal_rate_rad_s:g} rad/s (gaps < {closing_s:g} s closed, +/- {pad_s:g} s), outside walking; "
        f"a signed-tilt hump of prominence >= {min_tilt_deg:g} deg lasting [{low_s:g}, {high_s:g}] s; "
        f"labelled by a vertical displacement of >= {min_rise_m:g} m"
    )
    bouts = []
    for run_start, run_stop in active_runs(candidates):  # loop over candidate runs
        start, stop = max(0, run_start - pad), min(motion.n, run_stop + pad)
        if stop - start < 3 or _overlaps(start, stop, exclude):
            continue
        before = slice(max(0, start - pad), start) if start > 0 else slice(start, min(stop, start + max(pad, 1)))
        reference_force = motion.force_ref[before].mean(axis=0)
        gravity = float(np.linalg.norm(reference_force))
        if not gravity > 0:
            continue
        down = -reference_force / gravity
        # the sensor axis that pointed down at the start, followed through the run
        axis_sensor = rotation[start].inv().apply(down)
        path = rotation[start:stop].apply(axis_sensor)
        h = horizontal[start:stop]
        _, vectors = np.linalg.eigh(h.T @ h)
        pitch_axis = vectors[:, -1] - (vectors[:, -1] @ down) * down
        if not np.linalg.norm(pitch_axis) > 0:
            continue
        pitch_axis /= np.linalg.norm(pitch_axis)
        tilt = np.degrees(np.arctan2(np.cross(down, path) @ pitch_axis, path @ down))
        if -tilt.min() > tilt.max():
            tilt = -tilt
        peaks, properties = signal.find_peaks(tilt, prominence=min_tilt_deg)
        if peaks.size == 0:
            continue
        height = _vertical_displacement(motion, start, stop, down, gravity)
        edges = _hump_edges(tilt, peaks, properties["left_bases"], properties["right_bases"])
        for k, peak in enumerate(peaks):  # loop over transitions
            first, last = edges[k]
            duration = (last - first) / rate
            if not low_s <= duration <= high_s or last - first < 2:
                continue
            rise = float(height[last - 1] - height[first])
            direction = "up" if rise >= min_rise_m else "down" if rise <= -min_rise_m else "unknown"
            kind = {"up": "sit_to_stand", "down": "stand_to_sit", "unknown": "transition"}[direction]
            figures = {
                "peak_tilt_deg": float(tilt[peak]),
                "tilt_excursion_deg": float(properties["prominences"][k]),
                "tilt_start_deg": float(tilt[first]),
                "tilt_stop_deg": float(tilt[last - 1]),
                "peak_horizontal_rate_rad_s": float(rate_h[start + first: start + last].max()),
                "vertical_displacement_m": rise,
                "direction": direction,
                "run_start_s": start / rate,
                "run_stop_s": stop / rate,
            }
            bouts.append(_bout(kind, start + first, start + last, rate, figures, rule))
    return sorted(bouts, key=lambda b: (b.start, b.stop))


# --------------------------------------------------------------------------- gating


def gate_calibration(
    bout: Bout, calibration: Calibration, *, requirements: Sequence[str] = REQUIREMENTS
) -> Bout:
    """Record a calibration's quality figures in a bout and accept or reject it.

    Parameters
    ----------
    bout
        The candidate.
    calibration
        Its calibration (from its samples alone), :class:`analysis.method.calibration.Calibration`.
    requirements
        Which of :data:`REQUIREMENTS` must hold (default: the paper's three).  A
        requirement the data do not allow judging (``pitch`` without gyroscope) is skipped.

    Returns
    -------
    Bout
        A copy with the quality figures (``planarity_ratio``, ``sagittal_fraction``,
        ``pitch_fraction``, ``range_of_motion_deg``, ``meets_*``, ...) and
        ``calibration_matrix`` (row-major, 9 numbers) added, ``accepted`` set and, if
        rejected, ``reason`` naming every failed requirement with its figure and threshold.
        An earlier rejection (e.g. a turn) stays rejected.
    """
    unknown = set(requirements) - set(REQUIREMENTS)
    if unknown:
        raise ValueError(f"unknown requirements {sorted(unknown)}; known: {REQUIREMENTS}")
    quality = calibration.quality()
    checks = {
        "sagittal": (calibration.meets_sagittal, "sagittal_fraction", calibration.sagittal_fraction),
        "pitch": (calibration.meets_pitch, "pitch_fraction", calibration.pitch_fraction),
        "range_of_motion": (calibration.meets_range_of_motion, "range_of_motion_deg", calibration.range_of_motion_deg),
    }
    failures = []
    for name in requirements:
        met, figure, value = checks[name]
        if met is False:
            failures.append(f"{figure}={value:.3g} fails {_DESCRIPTIONS[name]}")
    figures = {**quality, "calibration_matrix": calibration.matrix.ravel(), "requirements": ",".join(requirements)}
    previous = [bout.reason] if bout.accepted is False and bout.reason else []
    accepted = not failures and bout.accepted is not False
    return replace(bout, figures={**bout.figures, **figures}, accepted=accepted,
                   reason="; ".join(previous + failures))


def gate(
    bout: Bout,
    acc,
    gyr,
    sampling_rate_hz: float,
    vertical,
    *,
    right_axis=None,
    requirements: Sequence[str] = REQUIREMENTS,
    **calibrate_options,
) -> Bout:
    """Calibrate a candidate bout alone and accept or reject it on the quality figures.

    The bout's samples are reduced (:func:`analysis.method.calibration.reduce_repetition`, with the
    gyroscope and sampling rate, so the pitch fraction and the gyro range of motion are
    judged) and calibrated with the given vertical
    (:func:`analysis.method.calibration.calibrate_from_moments`); see :func:`gate_calibration`.

    Parameters
    ----------
    bout
        The candidate (indices into ``acc`` / ``gyr``).
    acc, gyr
        (N, 3) the whole recording: specific force (m/s^2) and angular velocity (rad/s).
    sampling_rate_hz
        Sampling rate, Hz.
    vertical
        ``i_z0``, the down axis in the sensor frame (e.g. the ``vertical`` figure of a
        quiet-stance bout, or :func:`analysis.method.calibration.estimate_vertical`).
    right_axis
        Optional sensor axis pointing roughly right (fixes the sign of ``i_y0``).
    requirements
        Which of :data:`REQUIREMENTS` must hold.
    **calibrate_options
        Passed on to :func:`analysis.method.calibration.calibrate_from_moments` (e.g.
        ``plane_source``, ``sign_rule``).

    Returns
    -------
    Bout
        The bout with the figures of :func:`gate_calibration` and ``accepted`` /
        ``reason``.  If the calibration itself fails (:class:`analysis.method.calibration.CalibrationError`,
        e.g. no predominant plane), the bout is rejected with ``"calibration failed: ..."``
        and the message.
    """
    acc, gyr = checks.imu_samples(acc, gyr)
    rate = checks.sampling_rate(sampling_rate_hz)
    if bout.stop > acc.shape[0]:
        raise ValueError(f"bout [{bout.start}, {bout.stop}) is outside the recording ({acc.shape[0]} samples)")
    try:
        moments = reduce_repetition(acc[bout.slice], gyr[bout.slice], sampling_rate_hz=rate)
        calibration = calibrate_from_moments(vertical, moments, right_axis=right_axis, **calibrate_options)
    except CalibrationError as error:
        previous = [bout.reason] if bout.accepted is False and bout.reason else []
        return replace(bout, accepted=False, reason="; ".join(previous + [f"calibration failed: {error}"]),
                       figures={**bout.figures, "requirements": ",".join(requirements)})
    return gate_calibration(bout, calibration, requirements=requirements)


# --------------------------------------------------------------------------- strides

#: Each stride boundary is the peak of the event signal within this fraction of a stride
#: period either side of the previous boundary plus one period.  Under half of a half
#: stride: the other leg's step (half a stride away) is never chosen, and stride-to-stride
#: variation (2-3 % of the period in healthy gait) stays well inside the search.
STRIDE_SEARCH_FRACTION: float = 0.2
#: The event signal (a norm) is smoothed over this fraction of the stride period first.
STRIDE_SMOOTHING_FRACTION: float = 0.05


@dataclass(frozen=True)
class Stride:
    """One stride of a walking bout and its calibration moments.

    Attributes
    ----------
    start, stop
        ``[start, stop)`` sample indices into the recording.
    start_s, stop_s
        The same in seconds from the first sample.
    moments
        :func:`analysis.method.calibration.reduce_repetition` of the stride's samples (with the
        gyroscope and sampling rate): one unit of :func:`analysis.method.uncertainty.calibration_uncertainty`.
    """

    start: int
    stop: int
    start_s: float
    stop_s: float
    moments: MotionMoments = field(repr=False)

    @property
    def duration_s(self) -> float:
        """``stop_s - start_s``."""
        return self.stop_s - self.start_s


def _stride_boundaries(event: np.ndarray, period: int, search: int) -> np.ndarray:
    """Indices of the event peaks, one per stride, chained both ways from the highest peak."""
    anchor = int(np.argmax(event))
    chains = []
    for step in (period, -period):  # forward, then backward
        chain = [anchor]
        while 0 <= chain[-1] + step - search and chain[-1] + step + search < event.size:  # one stride at a time
            centre = chain[-1] + step
            chain.append(centre - search + int(np.argmax(event[centre - search: centre + search + 1])))
        chains.append(chain)
    return np.asarray(chains[1][:0:-1] + chains[0])


def split_strides(
    acc,
    gyr,
    sampling_rate_hz: float,
    bout: Bout | None = None,
    *,
    stride_period_s: float | None = None,
    event: str = "gyr",
    step_frequency_hz: tuple[float, float] = STEP_FREQUENCY_RANGE_HZ,
) -> list[Stride]:
    """Cut a walking bout into strides, each reduced to calibration moments.

    1. The stride period: ``stride_period_s``, else the bout's ``stride_period_s`` figure
       (:func:`walking_bouts`), else the autocorrelation of the acceleration norm over the
       bout (the rule of :func:`walking_bouts`).
    2. The event signal: the norm of the angular rate (``event="gyr"``; the swing of a foot,
       shank or thigh, the pelvis rotation of a trunk sensor) or of the specific force
       (``"acc"``), smoothed over :data:`STRIDE_SMOOTHING_FRACTION` of the period.  Both are
       rotation-invariant: the sensor's mounting does not matter.
    3. The first boundary is the event's highest peak in the bout (steady gait, not the
       ramps at its ends); from it, each next boundary (forward and backward) is the peak
       within :data:`STRIDE_SEARCH_FRACTION` of a period of the previous one plus (minus) a
       period, so the same gait event is followed and slow changes of cadence are tracked.
       A stride runs from one boundary to the next; the parts of the bout before
       the first and after the last boundary are left out.

    Parameters
    ----------
    acc, gyr
        (N, 3) the recording: specific force (m/s^2) and angular velocity (rad/s).
    sampling_rate_hz
        Sampling rate, Hz.
    bout
        The walking bout (indices into ``acc`` / ``gyr``); ``None`` for the whole recording.
    stride_period_s
        Known stride period, s (overrides the bout's figure and the estimate).
    event
        ``"gyr"`` (default) or ``"acc"``: which norm marks the strides.
    step_frequency_hz
        Range of step frequencies of the period estimate (:data:`STEP_FREQUENCY_RANGE_HZ`).

    Returns
    -------
    list of Stride
        In time order, contiguous (each stride's ``stop`` is the next one's ``start``); empty
        when the bout holds less than about two periods.

    Raises
    ------
    InputError
        Bad arrays, an ``event`` other than ``"gyr"`` / ``"acc"``, a bout outside the recording,
        or no stride period (not periodic within ``step_frequency_hz``).
    """
    acc, gyr = checks.imu_samples(acc, gyr)
    rate = checks.sampling_rate(sampling_rate_hz)
    if event not in ("gyr", "acc"):
        raise InputError(f"event must be 'gyr' or 'acc', got {event!r}")
    start, stop = (0, acc.shape[0]) if bout is None else (bout.start, bout.stop)
    if not 0 <= start < stop <= acc.shape[0]:
        raise InputError(f"bout [{start}, {stop}) is outside the recording ({acc.shape[0]} samples)")
    part = slice(start, stop)
    if stride_period_s is None and bout is not None and "stride_period_s" in bout.figures:
        stride_period_s = bout.figures["stride_period_s"]
    if stride_period_s is None:
        stride_period_s, _ = _stride_period(np.linalg.norm(acc[part], axis=1), rate, step_frequency_hz, gyr[part])
        if not np.isfinite(stride_period_s):
            raise InputError(f"bout [{start}, {stop}): no stride period (|acc| not periodic at a step frequency "
                             f"in {tuple(step_frequency_hz)} Hz)")
    period = _samples(checks.positive(stride_period_s, "stride_period_s"), rate, minimum=2)
    norm = np.linalg.norm((gyr if event == "gyr" else acc)[part], axis=1)
    smoothed = _moving_mean(norm, _samples(STRIDE_SMOOTHING_FRACTION * period / rate, rate))
    if smoothed.size < 2 * period:
        return []
    search = max(1, int(round(STRIDE_SEARCH_FRACTION * period)))
    boundaries = start + _stride_boundaries(smoothed, period, search)
    return [
        Stride(int(a), int(b), a / rate, b / rate,
               reduce_repetition(acc[a:b], gyr[a:b], sampling_rate_hz=rate))
        for a, b in zip(boundaries[:-1], boundaries[1:])  # loop over strides
    ]


# --------------------------------------------------------------------------- everything


def find_bouts(
    acc,
    gyr,
    sampling_rate_hz: float,
    *,
    quiet_window_s: float = QUIET_WINDOW_S,
    reference_vertical=None,
    transitions: bool = True,
) -> list[Bout]:
    """Every bout of a recording with default thresholds, in time order.

    Quiet-stance windows (:func:`quiet_stance_windows`), walking bouts including the rejected
    straight parts, the turns and the active runs that are not walking (``kind="rejected"``,
    with the reason; :func:`walking_bouts`), and, if ``transitions``, the
    sit-to-stand transitions outside walking (:func:`sit_to_stand_transitions`; meaningful
    for trunk and lower-back sensors).  Nothing is gated: see :func:`gate`.
    """
    motion = _motion(acc, gyr, sampling_rate_hz)
    quiet = quiet_stance_windows(motion.acc, motion.gyr, motion.rate, window_s=quiet_window_s,
                                 reference_vertical=reference_vertical, order="time") \
        if motion.n >= _samples(quiet_window_s, motion.rate, minimum=2) else []
    kept, rejected, turn_bouts, not_walking = _default_walking(motion)
    bouts = quiet + kept + rejected + turn_bouts + not_walking
    if transitions:
        bouts += sit_to_stand_transitions(motion.acc, motion.gyr, motion.rate, exclude=kept + rejected)
    return sorted(bouts, key=lambda b: (b.start, b.stop, b.kind))


def bout_table(bouts: Iterable[Bout]) -> pd.DataFrame:
    """A tidy table of bouts: one row per bout.

    Columns ``kind, start, stop, start_s, stop_s, duration_s, accepted, reason, rule``, then
    every figure that any bout has (missing ones are NaN / None); vector figures (tuples of
    three numbers, e.g. ``vertical``) are split into ``<name>_x``, ``_y``, ``_z``, other
    tuples (``calibration_matrix``) into ``<name>_0`` ... .
    """
    rows = []
    for bout in bouts:
        row = {
            "kind": bout.kind, "start": bout.start, "stop": bout.stop, "start_s": bout.start_s,
            "stop_s": bout.stop_s, "duration_s": bout.duration_s, "accepted": bout.accepted,
            "reason": bout.reason, "rule": bout.rule,
        }
        for name, value in bout.figures.items():
            if isinstance(value, tuple):
                suffixes = "xyz" if len(value) == 3 else [str(i) for i in range(len(value))]
                for suffix, item in zip(suffixes, value):
                    row[f"{name}_{suffix}"] = item
            else:
                row[name] = value
        rows.append(row)
    columns = ["kind", "start", "stop", "start_s", "stop_s", "duration_s", "accepted", "reason", "rule"]
    table = pd.DataFrame(rows, columns=None if rows else columns)
    if rows:
        table = table[columns + [c for c in table.columns if c not in columns]]
    return table
