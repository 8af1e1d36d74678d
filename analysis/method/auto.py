"""Automatic calibration of one sensor from unlabelled recordings (issue 9).

The paper's calibration (:mod:`analysis.method.calibration`) needs a quiet-stance vertical and a
motion performed mainly in the sagittal plane.  Here nobody says which part of a recording is
which: :func:`find_candidates` finds them (:func:`analysis.method.bouts.find_bouts`), every
candidate motion is cut into *units* (one stride of a straight walking bout, one sit-to-stand
or other tilt transition), every unit is scored alone on the paper's three requirements, and
the accepted units' moments are summed and calibrated (:func:`calibrate_candidates`).  The
bootstrap over the accepted units (:func:`analysis.method.uncertainty.calibration_uncertainty`)
gives the calibration's uncertainty.  :func:`calibrate_recording` does both for one recording;
:func:`analysis.study.auto.calibrate_study_auto` pools all the recordings of a sensor.

Rules (each threshold is a module constant or one of :mod:`analysis.method.bouts`)
--------------------------------------------------------------------------------
1. **Vertical.**  The quiet-stance bouts of every recording
   (:func:`analysis.method.bouts.quiet_stance_windows` thresholds).  Sitting is also still, so
   when there is straight walking the standing posture is checked against it: a quiet bout
   whose vertical is more than :data:`STANCE_MAX_ANGLE_FROM_WALKING_DEG` from the mean
   down direction during walking is left out (sitting, lying); not on a foot
   (:data:`POSTURE_UNCHECKED_SEGMENTS`: flat on the floor either way).  Among the remaining bouts
   the longest is the anchor and those within :data:`analysis.method.bouts.QUIET_MAX_TILT_DEG`
   of it are pooled; the vertical is :func:`analysis.method.calibration.estimate_vertical` of
   their samples (the estimator of the options).  Without walking the posture is not
   verified (said in the notes): the longest still posture is taken as standing.
2. **Units.**  Every straight walking bout that the finder keeps is cut into strides
   (:func:`analysis.method.bouts.split_strides`), each stride a unit; every sit-to-stand,
   stand-to-sit or undirected transition (and any other motion kind the finder reports) is
   one unit.  Turns, rejected walking and walking too short to split are listed with the
   finder's reason and never used.
3. **Score.**  Each unit is calibrated alone with the vertical
   (:func:`analysis.method.calibration.calibrate_from_moments`, sign left open: the figures
   do not depend on it) and judged by :func:`analysis.method.bouts.gate_calibration` on the
   paper's requirements (sagittal fraction >= 0.8, pitch fraction >= 0.8, range of motion >
   30 deg).  A unit that fails is left out (weight 0; the moments are sums, so a partial
   weight would be a scaled count of samples with no meaning) and stays in the table with
   its reason.  The accepted units' moments are summed and calibrated.
4. **Sign** of the medial-lateral axis, in this order: a ``right_axis`` hint; else the sign
   rule of :attr:`CalibrationOptions.sign_rule` if the caller set one (applied to all
   accepted units); else the segment's rule where the repository has one that applies:
   ``forward_swing`` on the accepted *strides* of a shank or thigh (:data:`SWING_SEGMENTS`),
   ``forward_lean`` on the accepted *transitions* of a trunk sensor
   (:data:`LEAN_SEGMENTS`).  The rule's signed axis then serves as the hint of the combined
   calibration (it must lie within :data:`analysis.method.calibration.MAX_HINT_ANGLE_DEG`
   of the combined normal).  A rule below its confidence
   (:data:`analysis.method.calibration.MIN_SIGN_CONFIDENCE`), a hint too far from the normal,
   an unknown segment or no applicable unit leave the sign **unresolved**
   (``sign_resolved=False``, ``sign_note`` says why): ``i_x0`` and ``i_y0`` may then both be
   reversed.  Never a guess.
5. **Refusal.**  The sensor is refused (``status="refused"`` with the reason) only when
   there is no quiet stance, no unit is accepted, the combination cannot be calibrated, or
   its bootstrap bound ``total_deg`` exceeds :data:`MAX_UNCERTAINTY_DEG`.  One accepted unit
   is calibrated with its uncertainty unknown (``None``, the reason said), as the labelled
   ``imu-calib calibrate`` does with one repetition.
6. **Walking direction** (a flagged alternative, :func:`walking_direction`).  The pelvis and
   the trunk barely pitch in gait (a few degrees): their strides fail the paper's
   requirements.  For a trunk sensor (:data:`LEAN_SEGMENTS`) for which no unit is accepted
   (rule 3) but strides exist, the forward axis is the horizontal direction of most even
   minus odd harmonic power of the specific force over the strides
   (:func:`analysis.method.travel.trunk_forward`: fore-aft acceleration repeats every step,
   medio-lateral every stride).  ``i_x0`` is that axis, ``i_z0`` the vertical,
   ``i_y0 = i_z0 x i_x0``; its uncertainty is the bootstrap over the strides (the same
   confidence, small-sample factor and :data:`MAX_UNCERTAINTY_DEG` refusal limit as rule 5);
   ``method`` is :data:`METHOD_WALKING_DIRECTION`.  The power gives an axis; its sign comes
   from a ``right_axis`` hint, else from the inverted pendulum (the fore-aft acceleration in
   phase with the rate of the upward one, :func:`analysis.method.travel.pendulum_sign_score`,
   when the correlation reaches :data:`analysis.method.travel.PENDULUM_MIN_CONFIDENCE`),
   else ``sign_resolved=False``.  **Off by default** (:attr:`AutoOptions.walking_direction`):
   see "Measured" below.
7. **Foot travel** (a flagged alternative, :attr:`AutoOptions.foot_travel`).  For a foot
   sensor (:data:`FOOT_SEGMENTS`) the forward axis is the direction of the strides' travel,
   integrated between zero-velocity instants (:func:`analysis.method.travel.foot_forward`),
   instead of the plane fit; every stride with two still instants is used, whether or not
   it meets the paper's requirements (they judge a plane, not a travel).  **The sign is
   resolved by the physics** (the foot travels forward; a hint is only checked).  Strides
   without a still stance are left out with the reason; with none the paper's rules 3-5
   apply.  ``method`` is :data:`METHOD_FOOT_TRAVEL`.  **Off by default**: see "Measured".

Measured
--------
On the simulated cohort (``SimulationOptions(n_subjects=5, repetitions=3, tests=("T0", "T6"))``,
15 walks; vertical from rule 1; angle of ``i_x0`` from the truth) and on the shared real data
(:mod:`analysis.real.analyses`):

* Rule 6, stride harmonics, axis: pelvis back-mounted median 1.6 deg (max 3.9), side-mounted
  14.9 (max 23.1), chest 7.0 (max 23.2), head 8.1 (max 26.7); the bootstrap bound covers the
  error in 7 of 30 pelvis and 12 of 30 chest sensors (soft tissue and the trunk's rotations
  shift every stride alike, which a bootstrap over strides cannot see).  The previous
  principal-variance axis gave the medial-lateral axis on the chest and head (61-88 deg off).
  OpenSense: pelvis -8.7 deg and torso -15.0 deg from the calibrated limbs' mean heading
  through the Xsens orientation (the limbs themselves spread by +-15 deg; previously -99 and
  -112 deg).  Better founded and no longer sideways, but not right within its bound on the
  simulation: **off by default**.
* Rule 6, pendulum sign: resolved on 52 of 60 simulated trunk sensors (pelvis, chest) and
  right on all 52; on the OpenSense pelvis and torso it agrees with the documented right
  axis (correlations +0.44, +0.70).  On the head (not a rule-6 segment) it is wrong on 2 of
  10 resolved.
* Rule 7, foot travel: 38 of 60 simulated foot sensors have still stances (most left feet of
  the simulator turn at >= 0.73 rad/s at their stillest: they keep the plane fit); their
  error to the truth is median 4.3 deg (max 14.5) against 3.5 for the plane fit of all 60 feet
  (the truth is the standing foot frame; the simulated walker changes toe-out by N(0, 3.4 deg)
  from stance to gait, which the travel does not follow).  gaitmap: left +3.5 +- 1.6 deg,
  right -0.3 +- 2.2 deg from the mocap walking direction per stride (plane fit: -5.4 +- 1.6
  and +7.5 +- 2.1).  So rule 7 is **off by default** and used where the walking direction is
  the target (:func:`analysis.real.analyses.analyse_gaitmap`).

Synchronous sensors
-------------------
:func:`find_candidates` finds the bouts on the sensor itself.  The sensors of one recording
are synchronous, so the caller may find the bouts once on a *reference* sensor and give
them (``bouts``), and give the strides cut on the reference (``strides``, e.g. where the
straight parts between turns are shorter than the finder's minimum); every sensor's units
are then the same sample windows, each still judged on that sensor's own signals.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd

from analysis import checks, faults
from analysis.errors import CalibrationError, InputError
from analysis.method.bouts import (
    QUIET_MAX_TILT_DEG,
    QUIET_WINDOW_S,
    REQUIREMENTS,
    Bout,
    find_bouts,
    gate_calibration,
    split_strides,
)
from analysis.method.calibration import (
    Calibration,
    CalibrationOptions,
    MotionMoments,
    calibrate_from_moments,
    combine,
    estimate_vertical,
    reduce_repetition,
)
from analysis.method.rotations import vector_angle_deg
from analysis.method.travel import (
    METHOD_FOOT_TRAVEL,
    METHOD_STRIDE_HARMONICS,
    StrideHarmonics,
    StrideTravel,
    TravelDirection,
    foot_forward,
    stride_harmonics,
    stride_travel_of_unit,
    trunk_forward,
)
from analysis.method.uncertainty import (
    DEFAULT_CONFIDENCE,
    DEFAULT_RESAMPLES,
    CalibrationUncertainty,
    calibration_uncertainty,
)

__all__ = [
    "MAX_UNCERTAINTY_DEG",
    "STANCE_MAX_ANGLE_FROM_WALKING_DEG",
    "POSTURE_UNCHECKED_SEGMENTS",
    "SWING_SEGMENTS",
    "LEAN_SEGMENTS",
    "TRANSITION_KINDS",
    "UNIT_COLUMNS",
    "AutoOptions",
    "Candidates",
    "AutoCalibration",
    "find_candidates",
    "calibrate_candidates",
    "calibrate_recording",
    "FOOT_SEGMENTS",
    "walking_direction",
    "METHOD_SAGITTAL",
    "METHOD_WALKING_DIRECTION",
    "METHOD_FOOT_TRAVEL",
    "METHOD_KNEE_HINGE",
    "METHOD_ANKLE_HINGE",
]

#: Largest accepted bootstrap bound (``total_deg``, 95 %) of the combined calibration, deg.
#: The paper's calibration tests themselves disagree by up to 15 deg on average in the worst
#: site pairs (Objective 5, Table 11 and section 4) and by about 5 deg elsewhere; 15 deg
#: keeps 97 % (cos 15 deg) of a sagittal motion in the estimated sagittal plane (section
#: 3.5).  A calibration whose *precision alone* is worse than that is no better than
#: choosing another test, so it is refused.
MAX_UNCERTAINTY_DEG: float = 15.0
#: A quiet bout is standing only if its vertical is within this of the mean down direction
#: of the sensor during straight walking, deg.  During gait the shank and thigh swing about
#: a mean inclination within about 10 deg of standing (hip and knee flexion ranges averaged
#: over the stride), the trunk within a few degrees; sitting tilts the thigh by about
#: 90 deg and the pelvis and trunk by 10-30 deg (the last is not always told apart: the
#: trunk's vertical changes little anyway).
STANCE_MAX_ANGLE_FROM_WALKING_DEG: float = 25.0
#: Segments whose quiet bouts are not checked against the walking posture: a foot stays
#: about flat on the floor whether the subject stands or sits, so the check cannot tell the
#: two apart, and over whole strides the mean foot orientation is up to 26 deg from standing
#: (the swing pitches the foot by up to 60 deg; default simulated study, the geometric median
#: of the stride directions no closer), so it would refuse standing feet.
POSTURE_UNCHECKED_SEGMENTS: tuple[str, ...] = ("foot",)
#: Segments whose sign follows ``forward_swing`` on strides (the fastest pitch rotations
#: in gait are the forward swings of the leg).
SWING_SEGMENTS: tuple[str, ...] = ("shank", "thigh")
#: Segments whose sign follows ``forward_lean`` on sit-to-stand transitions (the trunk
#: leans forward to rise and to sit down).
LEAN_SEGMENTS: tuple[str, ...] = ("chest", "waist", "trunk", "pelvis", "lower_back", "sternum")
#: Bout kinds that are tilt transitions (:mod:`analysis.method.bouts`).
TRANSITION_KINDS: tuple[str, ...] = ("sit_to_stand", "stand_to_sit", "transition")
#: Columns of :attr:`AutoCalibration.units` (then the figures any unit has).
UNIT_COLUMNS: tuple[str, ...] = (
    "recording", "kind", "start", "stop", "start_s", "stop_s", "role", "accepted", "reason",
    "sagittal_fraction", "pitch_fraction", "range_of_motion_deg", "planarity_ratio", "n_samples",
)
#: Estimator of the ``vertical`` figure of a quiet bout given by the caller (that of
#: :func:`analysis.method.bouts.quiet_stance_windows`).
QUIET_VERTICAL_ESTIMATOR: str = "geometric_median"
#: :attr:`AutoCalibration.method` of the paper's calibration (rules 3-5).
METHOD_SAGITTAL: str = "sagittal plane"
#: :attr:`AutoCalibration.method` of rule 6 (the trunk's fore-aft axis from the stride harmonics).
METHOD_WALKING_DIRECTION: str = METHOD_STRIDE_HARMONICS
#: Segments whose forward axis rule 7 takes from the foot's travel (strapdown, zero-velocity updates).
FOOT_SEGMENTS: tuple[str, ...] = ("foot",)
#: :attr:`AutoCalibration.method` of a thigh or shank calibrated from the knee's hinge axis
#: (:mod:`analysis.method.hinge`).
METHOD_KNEE_HINGE: str = "knee hinge"
#: :attr:`AutoCalibration.method` of a shank or foot calibrated from the ankle's hinge axis
#: (:mod:`analysis.method.hinge`).
METHOD_ANKLE_HINGE: str = "ankle hinge"
_FIGURES = ("sagittal_fraction", "pitch_fraction", "range_of_motion_deg", "planarity_ratio")
_NOT_MOTION = ("quiet_stance", "turn", "walking")


@dataclass(frozen=True)
class AutoOptions:
    """The options of the automatic calibration.

    Attributes
    ----------
    calibration : CalibrationOptions
        Of every calibration (``static_estimator``, ``plane_source``, ...).  Its
        ``sign_rule``, if set, is applied to all accepted units instead of the segment's
        rule; ``require_requirements`` is ignored (units are gated one by one).
    requirements : tuple of str
        Which of :data:`analysis.method.bouts.REQUIREMENTS` a unit must meet.
    max_uncertainty_deg : float
        :data:`MAX_UNCERTAINTY_DEG`.
    stance_max_angle_from_walking_deg : float
        :data:`STANCE_MAX_ANGLE_FROM_WALKING_DEG`.
    transitions : bool
        Look for sit-to-stand transitions (:func:`analysis.method.bouts.find_bouts`).
    n_resamples, confidence, seed
        Of the bootstrap (:func:`analysis.method.uncertainty.calibration_uncertainty`).
    walking_direction : bool
        Rule 6 for trunk sensors whose units all fail (:func:`walking_direction`); off by
        default (the module notes say why).
    foot_travel : bool
        Rule 7 for foot sensors (:data:`FOOT_SEGMENTS`): the forward axis from the strides'
        travel instead of the plane fit; off by default (the module notes say why).
    quiet_window_s : float
        Shortest quiet-stance window, s (:data:`analysis.method.bouts.QUIET_WINDOW_S`; shorter
        for recordings whose only standing is brief).
    """

    calibration: CalibrationOptions = field(default_factory=CalibrationOptions)
    requirements: tuple[str, ...] = REQUIREMENTS
    max_uncertainty_deg: float = MAX_UNCERTAINTY_DEG
    stance_max_angle_from_walking_deg: float = STANCE_MAX_ANGLE_FROM_WALKING_DEG
    transitions: bool = True
    n_resamples: int = DEFAULT_RESAMPLES
    confidence: float = DEFAULT_CONFIDENCE
    seed: int = 0
    walking_direction: bool = False
    foot_travel: bool = False
    quiet_window_s: float = QUIET_WINDOW_S

    def __post_init__(self) -> None:
        if not isinstance(self.calibration, CalibrationOptions):
            raise InputError(f"calibration must be a CalibrationOptions, got {type(self.calibration).__name__}")
        unknown = sorted(set(self.requirements) - set(REQUIREMENTS))
        if unknown:
            raise InputError(f"requirements {unknown} unknown (known: {REQUIREMENTS})")
        checks.positive(self.max_uncertainty_deg, "max_uncertainty_deg")
        checks.positive(self.stance_max_angle_from_walking_deg, "stance_max_angle_from_walking_deg")
        checks.positive(self.quiet_window_s, "quiet_window_s")


@dataclass(frozen=True, eq=False)
class _Unit:
    """One candidate motion unit: the bout it covers, its kind and moments."""

    recording: str
    kind: str
    bout: Bout
    moments: MotionMoments
    harmonics: StrideHarmonics | None = None
    travel: StrideTravel | None = None


@dataclass(frozen=True, eq=False)
class Candidates:
    """What one recording of one sensor offers, before any vertical is chosen.

    Attributes
    ----------
    recording
        A label (e.g. ``"T6 repetition 1"`` or a file name).
    sampling_rate_hz
        Of the recording.
    quiet
        ``(bout, samples)`` of each quiet-stance bout: the bout and its (M, 3) specific force.
    units
        The candidate motion units (strides and transitions) with their moments.
    excluded
        Bouts the finder rejected (turns, curved or short walking) or that could not be
        cut into strides, with the reason.
    walking_acc_sum, walking_n
        Sum of the specific force over the kept walking bouts and their sample count (the
        mean down direction during walking, rule 1).
    """

    recording: str
    sampling_rate_hz: float
    quiet: tuple = ()
    units: tuple = ()
    excluded: tuple = ()
    walking_acc_sum: np.ndarray = field(default_factory=lambda: np.zeros(3))
    walking_n: int = 0


@dataclass(frozen=True, eq=False)
class AutoCalibration:
    """The automatic calibration of one sensor, with what was used and why the rest was not.

    Attributes
    ----------
    status
        ``"calibrated"`` or ``"refused"``.
    reason
        Why it was refused; ``""`` when calibrated.
    calibration
        The calibration from the accepted units (``None`` if refused, except when refused
        for its uncertainty: then the rejected calibration is kept to be inspected).
    uncertainty
        The bootstrap over the accepted units, or ``None``.
    vertical
        ``i_z0`` (down, sensor frame) used, or ``None``.
    units
        One row per candidate (quiet bouts, strides, transitions, excluded bouts):
        :data:`UNIT_COLUMNS` then figures.  ``role`` is ``"vertical"`` (quiet stance),
        ``"motion"`` (a unit) or ``"none"``; ``accepted`` says whether it was used.
    sign_note
        How the sign was fixed, or why it was left unresolved.
    segment
        The segment given (or ``None``).
    notes
        Remarks (e.g. the standing posture not verified).
    method
        :data:`METHOD_SAGITTAL` (the paper's plane fit), :data:`METHOD_WALKING_DIRECTION`
        (rule 6) or :data:`METHOD_FOOT_TRAVEL` (rule 7); for rules 6 and 7 ``calibration``
        is ``None`` and ``walking`` holds the result.
    walking
        The :class:`~analysis.method.travel.TravelDirection` of rule 6 or 7, or ``None``.
    """

    status: str
    reason: str
    calibration: Calibration | None
    uncertainty: CalibrationUncertainty | None
    vertical: np.ndarray | None
    units: pd.DataFrame
    sign_note: str = ""
    segment: str | None = None
    notes: tuple[str, ...] = ()
    method: str = METHOD_SAGITTAL
    walking: TravelDirection | None = None

    @property
    def calibrated(self) -> bool:
        """``status == "calibrated"``."""
        return self.status == "calibrated"

    @property
    def matrix(self) -> np.ndarray | None:
        """``0_i R`` of a calibrated sensor, else ``None``."""
        if not self.calibrated:
            return None
        return self.calibration.matrix if self.walking is None else self.walking.matrix

    @property
    def sign_resolved(self) -> bool | None:
        """Whether the sign of ``i_x0`` / ``i_y0`` is fixed (``None`` when refused)."""
        if not self.calibrated:
            return None
        return self.calibration.sign_resolved if self.walking is None else self.walking.sign_resolved

    @property
    def used(self) -> pd.DataFrame:
        """The motion units that went into the calibration."""
        table = self.units
        return table[(table["role"] == "motion") & (table["accepted"] == True)]  # noqa: E712 (object column)

    @property
    def n_units(self) -> int:
        """Number of motion units used."""
        return int(len(self.used))

    def as_row(self) -> dict:
        """The headline figures as a flat dict (one table row)."""
        calibration = self.calibration if self.calibrated else None
        spread = self.uncertainty
        counts = self.units.groupby("kind")["accepted"].apply(lambda s: int((s == True).sum()))  # noqa: E712
        walking = self.walking if self.calibrated else None
        return {
            "status": self.status, "reason": self.reason, "segment": self.segment, "method": self.method,
            "n_units": self.n_units, "n_candidates": int((self.units["role"] == "motion").sum()),
            "n_strides": int(counts.get("stride", 0)),
            "n_transitions": int(sum(counts.get(kind, 0) for kind in TRANSITION_KINDS)),
            "heading_deg": (None if spread is None else spread.heading_deg) if walking is None else walking.bound_deg,
            "total_deg": (None if spread is None else spread.total_deg) if walking is None else walking.bound_deg,
            "sign_rule": (None if calibration is None else calibration.sign_rule) if walking is None
            else walking.sign_rule,
            "sign_resolved": self.sign_resolved,
            "travel_contrast": None if walking is None else walking.contrast,
            "sign_note": self.sign_note,
            "sagittal_fraction": None if calibration is None else calibration.sagittal_fraction,
            "pitch_fraction": None if calibration is None else calibration.pitch_fraction,
            "range_of_motion_deg": None if calibration is None else calibration.range_of_motion_deg,
        }


def walking_direction(vertical, strides: Sequence[StrideHarmonics], *, right_axis=None, pendulum: bool = True,
                      n_resamples: int = DEFAULT_RESAMPLES, confidence: float = DEFAULT_CONFIDENCE,
                      seed: int = 0) -> TravelDirection:
    """The fore-aft axis of a trunk sensor from the stride harmonics (rule 6).

    :func:`analysis.method.travel.trunk_forward`, the one estimator; kept under the rule's name.

    Parameters
    ----------
    vertical
        ``i_z0`` (down, sensor frame).
    strides
        :func:`analysis.method.travel.stride_harmonics` of each stride of straight walking.
    right_axis
        Optional 3-vector pointing roughly right: fixes the sign.
    pendulum
        Without a hint, the inverted-pendulum sign rule
        (:func:`analysis.method.travel.pendulum_sign_score`).
    n_resamples, confidence, seed
        Of the bootstrap over the strides.

    Returns
    -------
    TravelDirection
        The axis, its contrast and bootstrap bound.
    """
    return trunk_forward(vertical, strides, right_axis=right_axis, pendulum=pendulum, n_resamples=n_resamples,
                         confidence=confidence, seed=seed)


# --------------------------------------------------------------------------- candidates


def find_candidates(acc, gyr, sampling_rate_hz: float, *, recording: str = "recording",
                    transitions: bool = True, bouts: Sequence[Bout] | None = None,
                    strides: Sequence[tuple[int, int]] | None = None,
                    quiet_window_s: float = QUIET_WINDOW_S) -> Candidates:
    """Quiet stance, strides and transitions of one recording of one sensor (rules 1-2).

    Parameters
    ----------
    acc, gyr
        (N, 3) specific force (m/s^2) and angular velocity (rad/s), any sensor frame.
    sampling_rate_hz
        Sampling rate, Hz.
    recording
        Label of the recording in the units table.
    transitions
        Look for sit-to-stand transitions too (ignored when ``bouts`` is given).
    bouts
        Bouts found on a synchronous reference sensor of the same recording (module notes),
        used instead of finding them on this sensor; ``None``: :func:`find_bouts` here.
    strides
        ``(start, stop)`` sample windows of strides cut on a synchronous reference sensor:
        each is one ``"stride"`` unit, besides the strides of the walking bouts.
    quiet_window_s
        Shortest quiet-stance window, s (:func:`analysis.method.bouts.find_bouts`).

    Returns
    -------
    Candidates
        Nothing is judged yet (that needs the vertical of all recordings).

    Raises
    ------
    InputError
        Bad arrays or sampling rate, a bout or stride outside the recording.
    CalibrationError
        The signal checks of :func:`analysis.faults.array_problems` (magnitudes beyond any IMU, a
        stuck accelerometer or gyroscope, a flat-lined axis), as before every calibration.
    """
    acc, gyr = checks.imu_samples(acc, gyr)
    rate = checks.sampling_rate(sampling_rate_hz)
    problems = faults.array_problems(acc, gyr, f"{recording}: acc", f"{recording}: gyr")
    if problems:
        raise CalibrationError("; ".join(problems))
    n = len(acc)
    windows = [] if strides is None else [(int(a), int(b)) for a, b in strides]
    for start, stop in windows:
        if not 0 <= start < stop <= n:
            raise InputError(f"{recording}: stride [{start}, {stop}) is not within the recording's {n} samples")
    given = bouts is not None
    if not given:
        bouts = find_bouts(acc, gyr, rate, transitions=transitions, quiet_window_s=quiet_window_s)
    for bout in bouts:
        if not 0 <= bout.start < bout.stop <= n:
            raise InputError(f"{recording}: {bout.kind} bout [{bout.start}, {bout.stop}) is not within the "
                             f"recording's {n} samples")
    quiet, units, excluded = [], [], []
    walking_sum, walking_n = np.zeros(3), 0
    for start, stop in windows:  # loop over the given strides
        stride_bout = Bout("walking", start, stop, start / rate, stop / rate, {}, "stride cut on a reference sensor")
        units.append(_stride_unit(recording, stride_bout, acc, gyr, rate,
                                  reduce_repetition(acc[start:stop], gyr[start:stop], sampling_rate_hz=rate)))
        walking_sum = walking_sum + acc[start:stop].sum(axis=0)
        walking_n += stop - start
    for bout in bouts:  # loop over bouts
        if bout.kind == "quiet_stance":
            if given:  # found on another sensor: the vertical figure is this sensor's
                bout = replace(bout, figures={**bout.figures, "vertical": estimate_vertical(
                    acc[bout.slice], estimator=QUIET_VERTICAL_ESTIMATOR, min_samples=1)})
            quiet.append((bout, np.array(acc[bout.slice])))
        elif bout.accepted is False:
            excluded.append(bout)
        elif bout.kind == "walking":
            walking_sum = walking_sum + acc[bout.slice].sum(axis=0)
            walking_n += bout.n_samples
            try:
                strides = split_strides(acc, gyr, rate, bout)
            except InputError as error:
                excluded.append(replace(bout, accepted=False, reason=f"not cut into strides: {error}"))
                continue
            if not strides:
                excluded.append(replace(bout, accepted=False, reason="not cut into strides: under two periods"))
            for stride in strides:  # loop over strides
                stride_bout = Bout("walking", stride.start, stride.stop, stride.start_s, stride.stop_s,
                                   {"walking_bout_start_s": bout.start_s}, "stride of " + bout.rule)
                units.append(_stride_unit(recording, stride_bout, acc, gyr, rate, stride.moments))
        else:
            moments = reduce_repetition(acc[bout.slice], gyr[bout.slice], sampling_rate_hz=rate)
            units.append(_Unit(recording, bout.kind, bout, moments))
    return Candidates(recording, rate, tuple(quiet), tuple(units), tuple(excluded), walking_sum, walking_n)


def _stride_unit(recording: str, bout: Bout, acc: np.ndarray, gyr: np.ndarray, rate: float,
                 moments: MotionMoments) -> _Unit:
    """A stride unit with what rules 6 and 7 need from its samples (harmonics, foot travel)."""
    try:
        harmonics = stride_harmonics(acc[bout.slice])
    except InputError:  # too short for the harmonics
        harmonics = None
    return _Unit(recording, "stride", bout, moments, harmonics,
                 stride_travel_of_unit(acc, gyr, rate, bout.start, bout.stop))


# --------------------------------------------------------------------------- judging


def _row(recording: str, kind: str, bout: Bout, role: str, accepted, reason: str, **figures) -> dict:
    row = {"recording": recording, "kind": kind, "start": bout.start, "stop": bout.stop,
           "start_s": bout.start_s, "stop_s": bout.stop_s, "role": role, "accepted": accepted,
           "reason": reason}
    for name in _FIGURES:
        row[name] = bout.figures.get(name)
    row["n_samples"] = bout.n_samples
    row.update(figures)
    return row


def _choose_vertical(candidates: Sequence[Candidates], opts: AutoOptions, segment: str | None = None):
    """Rule 1: (vertical or None, rows of the quiet bouts, notes, reason if none)."""
    quiet = [(c.recording, bout, samples) for c in candidates for bout, samples in c.quiet]
    walking_n = 0 if segment in POSTURE_UNCHECKED_SEGMENTS else sum(c.walking_n for c in candidates)
    notes, rows = [], []
    if not quiet:
        return None, rows, notes, "no quiet stance found (no still window of the quiet-stance thresholds)"
    standing = quiet
    tilt_from_walking = {}
    if walking_n:
        walking_down = -sum(c.walking_acc_sum for c in candidates) / walking_n
        tilt_from_walking = {id(bout): vector_angle_deg(np.asarray(bout.figures["vertical"]), walking_down)
                             for _, bout, _ in quiet}
        standing = [q for q in quiet if tilt_from_walking[id(q[1])] <= opts.stance_max_angle_from_walking_deg]
    elif segment in POSTURE_UNCHECKED_SEGMENTS:
        notes.append(f"standing posture not checked on a {segment} (flat on the floor standing or sitting): "
                     "the longest still posture is taken as quiet stance")
    else:
        notes.append("standing posture not verified (no straight walking to compare the quiet bouts with): "
                     "the longest still posture is taken as quiet stance")
    anchor = max(standing, key=lambda q: q[1].n_samples)[1] if standing else None
    used = []
    for recording, bout, samples in quiet:  # loop over quiet bouts
        extra = {"tilt_from_walking_deg": tilt_from_walking.get(id(bout))}
        if anchor is None or (walking_n and tilt_from_walking[id(bout)] > opts.stance_max_angle_from_walking_deg):
            reason = (f"posture {tilt_from_walking[id(bout)]:.1f} deg from the walking one "
                      f"(> {opts.stance_max_angle_from_walking_deg:g}): sitting or lying, not standing")
            rows.append(_row(recording, "quiet_stance", bout, "vertical", False, reason, **extra))
            continue
        tilt = vector_angle_deg(np.asarray(bout.figures["vertical"]), np.asarray(anchor.figures["vertical"]))
        extra["tilt_from_anchor_deg"] = tilt
        if tilt > QUIET_MAX_TILT_DEG:
            rows.append(_row(recording, "quiet_stance", bout, "vertical", False,
                             f"posture {tilt:.1f} deg from the longest quiet stance (> {QUIET_MAX_TILT_DEG:g})",
                             **extra))
            continue
        used.append(samples)
        rows.append(_row(recording, "quiet_stance", bout, "vertical", True, "", **extra))
    if not used:
        return None, rows, notes, "no quiet stance in the standing posture (every still bout is sitting or lying)"
    estimator = opts.calibration.static_estimator
    try:
        vertical = estimate_vertical(np.concatenate(used), estimator=estimator, min_samples=1)
    except CalibrationError as error:
        return None, rows, notes, f"quiet stance: {error}"
    return vertical, rows, notes, ""


def _score(unit: _Unit, vertical: np.ndarray, opts: AutoOptions) -> Bout:
    """Rule 3: the unit calibrated alone (sign open) and gated on the requirements."""
    unsigned = replace(opts.calibration, sign_rule=None, require_requirements=False)
    try:
        calibration = calibrate_from_moments(vertical, unit.moments, options=unsigned)
    except CalibrationError as error:
        return replace(unit.bout, accepted=False, reason=f"calibration failed: {error}")
    return gate_calibration(unit.bout, calibration, requirements=opts.requirements)


def _sign_hint(accepted: list[tuple[_Unit, Bout]], vertical, segment, right_axis, opts: AutoOptions):
    """Rule 4: (hint for the combined calibration or None, rule name, rule confidence, note)."""
    if right_axis is not None:
        return np.asarray(right_axis, dtype=float), "right_axis", None, "right_axis hint"
    if opts.calibration.sign_rule is not None:
        rule, chosen = opts.calibration.sign_rule, accepted
        source = f"sign rule {rule!r} (options) on all accepted units"
    elif segment in SWING_SEGMENTS:
        rule, chosen = "forward_swing", [u for u in accepted if u[0].kind == "stride"]
        source = f"sign rule 'forward_swing' ({segment}) on the accepted strides"
    elif segment in LEAN_SEGMENTS:
        rule, chosen = "forward_lean", [u for u in accepted if u[0].kind in TRANSITION_KINDS]
        source = f"sign rule 'forward_lean' ({segment}) on the accepted transitions"
    else:
        what = "no segment given" if segment is None else f"no sign rule for segment {segment!r}"
        return None, None, None, f"unresolved: no right_axis hint and {what}"
    if not chosen:
        return None, None, None, f"unresolved: {source}: no such unit"
    unsigned = replace(opts.calibration, sign_rule=None, require_requirements=False)
    try:
        signed = calibrate_from_moments(vertical, [u.moments for u, _ in chosen], options=unsigned, sign_rule=rule)
    except CalibrationError as error:
        return None, None, None, f"unresolved: {source}: {error}"
    note = f"{source} (confidence {signed.sign_confidence:.3f}, {len(chosen)} unit(s))"
    return signed.normal, rule, signed.sign_confidence, note


def calibrate_candidates(
    candidates: Candidates | Sequence[Candidates],
    *,
    right_axis=None,
    segment: str | None = None,
    vertical=None,
    options: AutoOptions | None = None,
) -> AutoCalibration:
    """Judge the candidates of one sensor (from one or several recordings) and calibrate (rules 1-5).

    Parameters
    ----------
    candidates
        From :func:`find_candidates`, one per recording of the same sensor (same mounting).
    right_axis
        Optional 3-vector of the sensor axis pointing roughly right (fixes the sign).
    segment
        The segment the sensor is worn on (``"shank"``, ``"chest"``, ...): selects the sign
        rule when there is no hint (:data:`SWING_SEGMENTS`, :data:`LEAN_SEGMENTS`).
    vertical
        Optional known ``i_z0`` (down, sensor frame) instead of the quiet stance found.
    options
        :class:`AutoOptions` (default thresholds).

    Returns
    -------
    AutoCalibration
        Calibrated or refused with the reason; never raises for what the data lack.
    """
    opts = AutoOptions() if options is None else options
    items = [candidates] if isinstance(candidates, Candidates) else list(candidates)
    if not items or not all(isinstance(c, Candidates) for c in items):
        raise InputError("candidates: give one or more Candidates (from find_candidates)")
    if right_axis is not None:
        hint = np.asarray(right_axis, dtype=float)
        if hint.shape != (3,) or not np.all(np.isfinite(hint)) or not np.linalg.norm(hint) > 0:
            raise InputError(f"right_axis must be a finite non-zero 3-vector, got {right_axis!r}")
    if vertical is not None:
        given = checks.vectors(np.atleast_2d(np.asarray(vertical, dtype=float)), "vertical", min_samples=1)
        if given.shape != (1, 3) or not np.linalg.norm(given) > 0:
            raise InputError(f"vertical must be a finite non-zero 3-vector, got {vertical!r}")
        down, rows, notes, why = given[0] / np.linalg.norm(given), [], ["vertical given by the caller"], ""
        rows = [_row(c.recording, "quiet_stance", b, "vertical", False, "vertical given by the caller")
                for c in items for b, _ in c.quiet]
    else:
        down, rows, notes, why = _choose_vertical(items, opts, segment)
    rows += [_row(c.recording, b.kind, b, "none", False, b.reason) for c in items for b in c.excluded]
    units = [u for c in items for u in c.units]

    def result(status, reason, calibration=None, spread=None, sign_note="", motion_rows=(),
               method=METHOD_SAGITTAL, walking=None, extra_notes=()):
        table = pd.DataFrame(list(rows) + list(motion_rows))
        if table.empty:
            table = pd.DataFrame(columns=list(UNIT_COLUMNS))
        else:
            table = table[list(UNIT_COLUMNS) + [c for c in table.columns if c not in UNIT_COLUMNS]]
            table = table.sort_values(["recording", "start", "kind"], kind="stable").reset_index(drop=True)
        return AutoCalibration(status, reason, calibration, spread, down, table, sign_note, segment,
                               tuple(notes) + tuple(extra_notes), method, walking)

    unit_rows = [_row(u.recording, u.kind, u.bout, "motion", False, "not judged: no vertical") for u in units]
    if down is None:
        return result("refused", why, motion_rows=unit_rows)
    scored = [(u, _score(u, down, opts)) for u in units]
    accepted = [(u, b) for u, b in scored if b.accepted]
    unit_rows = [_row(u.recording, u.kind, b, "motion", bool(b.accepted), b.reason) for u, b in scored]
    if not units:
        return result("refused", "no candidate motion found (no straight walking, no sit-to-stand or other "
                      "transition)", motion_rows=unit_rows)
    travels = [u for u in units if u.kind == "stride" and u.travel is not None]
    if opts.foot_travel and segment in FOOT_SEGMENTS and travels:
        return _travel_result(result, "", travels, unit_rows, down, right_axis, opts, METHOD_FOOT_TRAVEL)
    if not accepted:
        why = (f"none of the {len(units)} candidate unit(s) meets the paper's requirements "
               f"({', '.join(opts.requirements)}); see the units table")
        strides = [u for u in units if u.kind == "stride" and u.harmonics is not None]
        if not (opts.walking_direction and segment in LEAN_SEGMENTS and strides):
            return result("refused", why, motion_rows=unit_rows)
        return _travel_result(result, why, strides, unit_rows, down, right_axis, opts, METHOD_WALKING_DIRECTION)
    hint, rule, confidence, sign_note = _sign_hint(accepted, down, segment, right_axis, opts)
    unsigned = replace(opts.calibration, sign_rule=None, require_requirements=False)
    moments = [u.moments for u, _ in accepted]
    if hint is not None:
        try:
            calibrate_from_moments(down, combine(moments), right_axis=hint, options=unsigned)
        except CalibrationError as error:
            sign_note = f"unresolved: {sign_note}: {error}"
            hint = None
    try:
        spread = calibration_uncertainty(down, moments, right_axis=hint, options=unsigned,
                                         n_resamples=opts.n_resamples, confidence=opts.confidence, seed=opts.seed)
    except CalibrationError as error:
        return result("refused", f"the {len(moments)} accepted unit(s) together: {error}", sign_note=sign_note,
                      motion_rows=unit_rows)
    calibration = spread.calibration
    if hint is not None and rule != "right_axis":  # the rule's signed axis was the hint: say which rule
        calibration = replace(calibration, sign_rule=rule, sign_confidence=confidence)
        spread = replace(spread, calibration=calibration)
    if spread.total_deg is not None and not spread.total_deg <= opts.max_uncertainty_deg:
        return result("refused", f"uncertainty {spread.total_deg:.1f} deg (95 % bootstrap over {spread.n_units} "
                      f"units) exceeds {opts.max_uncertainty_deg:g} deg{': ' + spread.reason if spread.reason else ''}",
                      calibration, spread, sign_note, unit_rows)
    return result("calibrated", "", calibration, spread, sign_note, unit_rows)


def _travel_result(result, why: str, strides: list, unit_rows: list, down, right_axis, opts: AutoOptions,
                   method: str):
    """Rules 6 and 7: the forward axis from the direction of travel over the strides that have it."""
    strides = sorted(strides, key=lambda u: (u.recording, u.bout.start))  # the units table's order
    kwargs = {"right_axis": right_axis, "n_resamples": opts.n_resamples, "confidence": opts.confidence,
              "seed": opts.seed}
    if method == METHOD_FOOT_TRAVEL:
        found, rule = foot_forward(down, [u.travel for u in strides], **kwargs), "foot travel (rule 7)"
        figure = f"mean resultant length {found.contrast:.3f}"
    else:
        found, rule = walking_direction(down, [u.harmonics for u in strides], **kwargs), "walking direction (rule 6)"
        figure = f"harmonic contrast {found.contrast:.2f}"
    ids = {(u.recording, u.bout.start, u.bout.stop) for u in strides}
    rows = [{**row, "accepted": (row["recording"], row["start"], row["stop"]) in ids,
             "reason": f"{rule}; {row['reason']}" if (row["recording"], row["start"], row["stop"]) in ids
             else f"{rule}: no zero-velocity instant or too short; {row['reason']}"}
            if row["kind"] == "stride" else row for row in unit_rows]
    note = f"{why + '; ' if why else ''}{rule} over {found.n_units} stride(s), {figure}"
    if found.bound_deg is not None and not found.bound_deg <= opts.max_uncertainty_deg:
        return result("refused", f"{note}: uncertainty {found.bound_deg:.1f} deg (95 % bootstrap over "
                      f"{found.n_units} strides) exceeds {opts.max_uncertainty_deg:g} deg", sign_note=found.sign_note,
                      motion_rows=rows, method=method, walking=found)
    return result("calibrated", "", sign_note=found.sign_note, motion_rows=rows, method=method,
                  walking=found, extra_notes=(note,))


def calibrate_recording(
    acc,
    gyr,
    sampling_rate_hz: float,
    *,
    right_axis=None,
    segment: str | None = None,
    vertical=None,
    options: AutoOptions | None = None,
    recording: str = "recording",
    bouts: Sequence[Bout] | None = None,
    strides: Sequence[tuple[int, int]] | None = None,
) -> AutoCalibration:
    """Calibrate one sensor from one unlabelled recording (the module's rules 1-5).

    Parameters
    ----------
    acc, gyr
        (N, 3) specific force (m/s^2) and angular velocity (rad/s), any sensor frame.
    sampling_rate_hz
        Sampling rate, Hz.
    right_axis
        Optional 3-vector of the sensor axis pointing roughly right (fixes the sign).
    segment
        The segment the sensor is worn on; selects the sign rule without a hint.
    vertical
        Optional known ``i_z0`` (down, sensor frame) instead of the quiet stance found.
    options
        :class:`AutoOptions`.
    recording
        Label of the recording in the units table.
    bouts, strides
        Found on a synchronous reference sensor (:func:`find_candidates`).

    Returns
    -------
    AutoCalibration
        Calibrated (with its uncertainty and the units used) or refused with the reason.

    Raises
    ------
    InputError
        Bad arrays, sampling rate, hint or options (the data lacking something is a refusal).
    """
    opts = AutoOptions() if options is None else options
    found = find_candidates(acc, gyr, sampling_rate_hz, recording=recording, transitions=opts.transitions,
                            quiet_window_s=opts.quiet_window_s,
                            bouts=bouts, strides=strides)
    return calibrate_candidates(found, right_axis=right_axis, segment=segment, vertical=vertical, options=opts)
