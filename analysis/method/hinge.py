"""The knee (or ankle) hinge axis as the medial-lateral axis of two adjacent sensors (issues 9, 11).

The paper's calibration needs each sensor's motion to be sagittal; in real gait the thighs
are not (pitch share 0.52-0.78 < 0.8 on every stride), so the single-sensor rule refuses them.
The knee is close to a hinge, and the thigh and shank sensors of one leg share its axis.

Joint-axis identification (Seel, Raisch, Schauer 2012; Seel, Raisch, Schauer 2014, "IMU-based
joint angle measurement for gait analysis", Sensors 14:6891)
-------------------------------------------------------------------------------------------
Let ``g_a(t)``, ``g_b(t)`` be the angular velocities of two segments joined by a hinge of axis
``j_a`` (frame of sensor a) = ``j_b`` (frame of sensor b).  In a common frame ``w_b = w_a +
q'(t) j``: the two differ only along the axis, so their components perpendicular to it have
equal norms, ``|g_a x j_a| = |g_b x j_b|`` at every sample, whatever the mountings.  The axes
are the unit vectors minimising

    sum_t w_t (|g_a(t) x j_a| - |g_b(t) x j_b|)^2,

solved here by Levenberg-Marquardt on the two unit spheres (each update is a step in the
tangent plane of each axis, then normalised; the Jacobian is analytic,
``d|g x j| / d(delta u) = -(g . j)(g . u) / |g x j|``), vectorised over the samples and over
a batch of problems (several starts, bootstrap resamples).  Starts: each sensor's principal
rotation axis (the hinge dominates gait) and :data:`N_RANDOM_STARTS` seeded random pairs;
the lowest cost wins.  The cost does not change when ``j_a`` or ``j_b`` is reversed, so
each axis is found up to its sign.  No straight walking is needed: the axis is fixed in both
segments, so every stride, turns included, can be used.

What is reported (:class:`JointAxis`)
-------------------------------------
* ``residual_rms_rad_s``: the RMS of the residual; ``residual_ratio`` divides it by the RMS of
  the perpendicular norms ``|g x j|`` (0 for an exact hinge, about 1 when a hinge explains
  nothing, e.g. a ball joint).
* ``excitation``: ``sqrt(lambda_min / lambda_max)`` of the normal matrix ``J^T J`` (4 x 4) at
  the solution: how well the data fix the least-determined of the four angles relative to
  the best-determined.  It is 0 when the axis is not identifiable: the segments rigidly
  joined (any ``j_a = R j_b`` fits), one segment not rotating, or both rotating about the
  hinge axis alone (the perpendicular norms are then 0 at the solution and the cost has a
  kink there: no curvature to fix the axis).  Below :data:`MIN_EXCITATION` the axis is
  reported *not identifiable*.
* The bootstrap over units (strides): each resample weights the samples by how many times
  their unit was drawn and is solved from the full solution; ``bound_a_deg`` /
  ``bound_b_deg`` are the ``confidence`` quantiles of the angle between resampled and full
  axes, times :func:`analysis.method.uncertainty.small_sample_factor` (as every bound of
  the repository).  ``None`` with one unit.
* The **relative sign** of ``j_b``: reversing one axis leaves the cost unchanged, so it is
  chosen such that the angular velocities about the axis, ``g_a . j_a`` and ``g_b . j_b``,
  are positively correlated (the brief's premise: in gait the thigh and shank swing forward
  together).  It is *resolved* when at least a ``confidence`` share of the bootstrap
  resamples give the same sign (at least 2 units), else reported unresolved.  Measured, it
  is not a reliable rule (below), so the calibration does not use it.

The calibration (:func:`hinge_calibration`)
------------------------------------------
``i_z0`` is the quiet-stance vertical the single-sensor pipeline found
(:func:`analysis.method.auto.calibrate_candidates`, rule 1); ``i_y0`` is the hinge axis made
orthogonal to it and ``i_x0 = i_y0 x i_z0`` (:func:`analysis.method.calibration.body_axes`,
eqs. 4, 5 and 1 with the hinge axis as the normal).

The sign of each sensor's axis comes from that sensor alone, in this order: its
``right_axis`` hint (within :data:`analysis.method.calibration.MAX_HINT_ANGLE_DEG`); else the
repository's ``forward_swing`` rule (thighs and shanks: the skewness of the angular velocity
about the right axis is positive, :data:`analysis.method.calibration.MIN_SIGN_CONFIDENCE`) on
the pair's units; else unresolved (``i_x0`` and ``i_y0`` may both be reversed); never a guess.
The relative sign of the correlation is *not* carried from one sensor to the other: on the
OpenSense example the correlation is 0.07-0.22 at the knee and the bootstrap "resolves" it
with the wrong relative sign on the right knee (against both documented hints); it is only
reported (the notes say whether the two signs agree with it).

A sensor is refused when the axis is not identifiable, when the joint is not a hinge
(``residual_ratio`` above :data:`MAX_RESIDUAL_RATIO`), when the axis lies within
:data:`analysis.method.calibration.MIN_NORMAL_VERTICAL_ANGLE_DEG` of the vertical, or when the
heading bound (the bootstrap axes made horizontal, angle about the vertical) exceeds
:data:`analysis.method.auto.MAX_UNCERTAINTY_DEG`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd

from analysis import checks
from analysis.errors import CalibrationError, InputError
from analysis.method.auto import (
    MAX_UNCERTAINTY_DEG,
    METHOD_ANKLE_HINGE,
    METHOD_KNEE_HINGE,
    SWING_SEGMENTS,
    UNIT_COLUMNS,
    AutoCalibration,
)
from analysis.method.calibration import (
    MAX_HINT_ANGLE_DEG,
    MIN_NORMAL_VERTICAL_ANGLE_DEG,
    Calibration,
    MotionMoments,
    _apply_sign_rule,  # the repository's forward_swing rule, written once there
    _pitch_and_range,  # the pitch share and range about a given right axis, written once there
    body_axes,
    combine,
    fit_plane,
    reduce_repetition,
)
from analysis.method.rotations import vector_angle_deg
from analysis.method.uncertainty import (
    DEFAULT_CONFIDENCE,
    DEFAULT_RESAMPLES,
    ONE_UNIT_REASON,
    CalibrationUncertainty,
    small_sample_factor,
)

__all__ = [
    "MIN_EXCITATION",
    "MAX_RESIDUAL_RATIO",
    "JOINTS",
    "N_RANDOM_STARTS",
    "HINGE_METHODS",
    "JointAxis",
    "joint_axis",
    "PairUnits",
    "pair_units",
    "HingeCalibration",
    "hinge_calibration",
    "calibrate_pair",
]

#: Below this excitation (``sqrt(lambda_min / lambda_max)`` of ``J^T J``) the axis is not
#: identifiable: the least-determined direction is over 100 times less determined than the
#: best (a 1 deg error there costs as much residual as 0.01 deg in the best one), i.e. the data
#: constrain 3 or fewer of the 4 angles.  A numerical-rank figure, independent of units and of
#: the number of samples.  Measured: the exactly degenerate motions of the module notes 0 to
#: rounding; the synthetic gait of ``tests/method/test_hinge.py`` 0.05-0.19; the simulated knee
#: in walking (default study, T6) 0.36-0.50; the OpenSense knees 0.31-0.36.
MIN_EXCITATION: float = 0.01
#: Above this ``residual_ratio`` the joint is not a hinge: the residual's RMS is more than half
#: the RMS of the rotation perpendicular to the axis, i.e. the hinge leaves over a quarter of
#: that rotation's energy unexplained (a ball joint, a knee rotating about its long axis in
#: turns).  The bootstrap cannot see such a model error (every stride shares it), so the
#: calibration is refused.  Measured (``tests/method/test_hinge.py`` and the issue-9 report): an
#: exact hinge with 0.05 rad/s gyroscope noise 0.19, the simulated knee in walking (soft tissue,
#: device errors) 0.08-0.34; a ball joint (off-axis rotations of 1-2 rad/s added) 0.52-0.57, the
#: OpenSense knees (walking back and forth, turning at every end) 0.56-0.59.  The margin is
#: small: a hinge with more noise or soft tissue than the simulation's would be refused.
MAX_RESIDUAL_RATIO: float = 0.5
#: Random starts besides the principal-axis one (the cost has local minima, Seel et al. 2014).
N_RANDOM_STARTS: int = 8
#: Levenberg-Marquardt iterations (full fit) and from the full solution (bootstrap resamples).
MAX_ITERATIONS: int = 100
BOOTSTRAP_ITERATIONS: int = 30
#: The :attr:`~analysis.method.auto.AutoCalibration.method` of each joint.
HINGE_METHODS: dict[str, str] = {"knee": METHOD_KNEE_HINGE, "ankle": METHOD_ANKLE_HINGE}
_TINY = 1e-12
_CHUNK = 64  # bootstrap resamples solved at once (memory: chunk x samples x 4)


# --------------------------------------------------------------------------- the solver


def _unit_rows(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _tangent_basis(j: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(B, 3) unit axes -> two (B, 3) orthonormal tangent vectors each."""
    helper = np.eye(3)[np.argmin(np.abs(j), axis=1)]
    u = _unit_rows(np.cross(j, helper))
    return u, np.cross(j, u)


def _perpendicular(g: np.ndarray, j: np.ndarray):
    """``g . j`` and ``|g x j|``, (B, N), for samples (N, 3) and axes (B, 3)."""
    along = j @ g.T
    norm = np.sqrt(np.maximum(np.einsum("ni,ni->n", g, g)[None, :] - along**2, 0.0))
    return along, norm


def _cost(ga, gb, ja, jb, weights) -> np.ndarray:
    e = _perpendicular(ga, ja)[1] - _perpendicular(gb, jb)[1]
    return np.einsum("bn,bn->b", weights, e * e)


def _normal_equations(ga, gb, ja, jb, weights):
    """Residual (B, N), Jacobian (B, N, 4) in the tangent bases, the bases, J^T W J and J^T W e."""
    along_a, norm_a = _perpendicular(ga, ja)
    along_b, norm_b = _perpendicular(gb, jb)
    e = norm_a - norm_b
    ua, va = _tangent_basis(ja)
    ub, vb = _tangent_basis(jb)
    scale_a = -along_a / np.maximum(norm_a, _TINY)
    scale_b = along_b / np.maximum(norm_b, _TINY)
    jac = np.stack([scale_a * (ua @ ga.T), scale_a * (va @ ga.T),
                    scale_b * (ub @ gb.T), scale_b * (vb @ gb.T)], axis=-1)
    weighted = jac * weights[..., None]
    return e, jac, (ua, va, ub, vb), np.einsum("bni,bnj->bij", weighted, jac), np.einsum("bni,bn->bi", weighted, e)


def _retract(j, u, v, step):
    return _unit_rows(j + step[:, :1] * u + step[:, 1:] * v)


def _solve(ga, gb, ja, jb, weights, iterations: int):
    """Batched Levenberg-Marquardt from the starts ``ja``, ``jb`` (B, 3); returns the axes and costs."""
    ja, jb = _unit_rows(np.array(ja, dtype=float)), _unit_rows(np.array(jb, dtype=float))
    damping = np.full(len(ja), 1e-3)
    cost = _cost(ga, gb, ja, jb, weights)
    for _ in range(iterations):  # iterations of the whole batch (vectorised over samples and problems)
        _, _, (ua, va, ub, vb), normal, gradient = _normal_equations(ga, gb, ja, jb, weights)
        diagonal = np.einsum("bii->bi", normal)
        floor = 1e-12 * (diagonal.sum(axis=1, keepdims=True) + _TINY)
        system = normal + np.einsum("bi,ij->bij", damping[:, None] * (diagonal + floor) + floor, np.eye(4))
        step = -np.linalg.solve(system, gradient[..., None])[..., 0]
        new_a, new_b = _retract(ja, ua, va, step[:, :2]), _retract(jb, ub, vb, step[:, 2:])
        new_cost = _cost(ga, gb, new_a, new_b, weights)
        better = new_cost < cost
        ja, jb = np.where(better[:, None], new_a, ja), np.where(better[:, None], new_b, jb)
        change = np.where(better, cost - new_cost, 0.0)
        cost = np.where(better, new_cost, cost)
        damping = np.clip(np.where(better, damping / 3.0, damping * 4.0), 1e-12, 1e12)
        small = np.linalg.norm(step, axis=1) < 1e-12
        if np.all(small | (~better & (damping >= 1e12)) | (better & (change <= 1e-15 * (cost + _TINY)))):
            break
    return ja, jb, cost


def _principal_axis(g: np.ndarray) -> np.ndarray:
    return _principal_axis_of_moment(g.T @ g)


def _principal_axis_of_moment(second_moment: np.ndarray) -> np.ndarray:
    return np.linalg.eigh(second_moment)[1][:, -1]


# --------------------------------------------------------------------------- the joint axis


@dataclass(frozen=True, eq=False)
class JointAxis:
    """The hinge axis of two segments in both sensor frames (module notes).

    Attributes
    ----------
    axis_a, axis_b
        Unit axis in the frame of sensor a and of sensor b; ``axis_b``'s sign is the one whose
        angular velocity about it correlates positively with sensor a's about ``axis_a``
        (``axis_a``'s own sign is arbitrary).
    residual_rms_rad_s
        RMS of ``|g_a x j_a| - |g_b x j_b|`` at the solution, rad/s.
    residual_ratio
        ``residual_rms_rad_s`` over the RMS of the perpendicular norms (0: exact hinge).
    n_samples, n_units
        Samples and units (strides) used.
    excitation
        ``sqrt(lambda_min / lambda_max)`` of ``J^T J`` at the solution (module notes).
    identifiable
        ``excitation >= MIN_EXCITATION``; ``reason`` says why not.
    hinge_like
        ``residual_ratio <= MAX_RESIDUAL_RATIO``; ``reason`` says why not.
    correlation
        Pearson correlation of ``g_a . axis_a`` and ``g_b . axis_b`` (>= 0 by the sign choice).
    relative_sign_resolved
        Whether at least ``confidence`` of the bootstrap resamples give the same relative sign.
    bound_a_deg, bound_b_deg
        Bootstrap bounds of each axis (``confidence``), deg; ``None`` with one unit.
    resampled_a, resampled_b
        (R, 3) bootstrap axes, each on the side of the full axis (empty with one unit).
    confidence, n_resamples
        Of the bootstrap.
    reason
        Why the axis is not identifiable, not a hinge, or has no bound; ``""`` otherwise.
    """

    axis_a: np.ndarray
    axis_b: np.ndarray
    residual_rms_rad_s: float
    residual_ratio: float
    n_samples: int
    n_units: int
    excitation: float
    identifiable: bool
    hinge_like: bool
    correlation: float
    relative_sign_resolved: bool
    bound_a_deg: float | None
    bound_b_deg: float | None
    resampled_a: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    resampled_b: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    confidence: float = DEFAULT_CONFIDENCE
    n_resamples: int = 0
    reason: str = ""

    def as_row(self) -> dict:
        """The figures as a flat dict (one table row)."""
        return {"residual_rms_rad_s": self.residual_rms_rad_s, "residual_ratio": self.residual_ratio,
                "n_samples": self.n_samples, "n_units": self.n_units, "excitation": self.excitation,
                "identifiable": self.identifiable, "hinge_like": self.hinge_like, "correlation": self.correlation,
                "relative_sign_resolved": self.relative_sign_resolved, "bound_a_deg": self.bound_a_deg,
                "bound_b_deg": self.bound_b_deg, "reason": self.reason}


def _units(data, name: str) -> list[np.ndarray]:
    if isinstance(data, (list, tuple)):
        if not data:
            raise InputError(f"{name}: no units given")
        return [checks.vectors(item, f"{name}[{k}]") for k, item in enumerate(data)]
    return [checks.vectors(data, name)]


def _correlations(xa: np.ndarray, xb: np.ndarray, unit: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """Pearson correlation of xa, xb for each row of unit counts (R, K), from per-unit sums."""
    sums = np.stack([np.bincount(unit, weights=w, minlength=counts.shape[1])
                     for w in (np.ones_like(xa), xa, xb, xa * xa, xb * xb, xa * xb)])  # (6, K)
    n, sa, sb, saa, sbb, sab = (counts @ sums.T).T
    cov = sab - sa * sb / n
    var = (saa - sa * sa / n) * (sbb - sb * sb / n)
    return np.where(var > 0, cov / np.sqrt(np.maximum(var, _TINY)), 0.0)


def joint_axis(gyr_a, gyr_b, *, n_resamples: int = DEFAULT_RESAMPLES, confidence: float = DEFAULT_CONFIDENCE,
               seed: int = 0, n_starts: int = N_RANDOM_STARTS) -> JointAxis:
    """The hinge axis shared by two segments, from their gyroscopes (module notes).

    Parameters
    ----------
    gyr_a, gyr_b
        Angular velocity of sensor a and of sensor b, rad/s, each in its own sensor frame:
        one (N, 3) array (one unit), or one (N_k, 3) array per unit (e.g. stride), the two
        synchronous (the same N_k sample by sample).
    n_resamples, confidence, seed
        Of the bootstrap over the units.
    n_starts
        Random starts besides the principal axes (:data:`N_RANDOM_STARTS`).

    Returns
    -------
    JointAxis
        Both axes, the residual, the excitation, the relative sign and the bounds.

    Raises
    ------
    InputError
        Bad arrays, units of different lengths, too few samples, or bad bootstrap settings.
    """
    units_a, units_b = _units(gyr_a, "gyr_a"), _units(gyr_b, "gyr_b")
    if len(units_a) != len(units_b) or any(a.shape != b.shape for a, b in zip(units_a, units_b)):
        raise InputError("gyr_a, gyr_b: the two sensors must have the same units, of the same lengths (synchronous)")
    ga, gb = np.concatenate(units_a), np.concatenate(units_b)
    if len(ga) < 4:
        raise InputError(f"gyr_a, gyr_b: {len(ga)} samples, fewer than the 4 angles to fit")
    if not (np.any(ga) and np.any(gb)):
        raise InputError("gyr_a, gyr_b: a sensor does not rotate at all (all angular velocities are 0)")
    n_resamples = checks.non_negative_int(n_resamples, "n_resamples")
    if not 0.0 < float(confidence) < 1.0:
        raise InputError(f"confidence must be in (0, 1), got {confidence!r}")
    rng = np.random.default_rng(seed)
    starts_a = np.vstack([_principal_axis(ga), rng.normal(size=(checks.non_negative_int(n_starts, "n_starts"), 3))])
    starts_b = np.vstack([_principal_axis(gb), rng.normal(size=(n_starts, 3))])
    ones = np.ones((len(starts_a), len(ga)))
    axes_a, axes_b, costs = _solve(ga, gb, starts_a, starts_b, ones, MAX_ITERATIONS)
    best = int(np.argmin(costs))
    ja, jb = axes_a[best:best + 1], axes_b[best:best + 1]
    # polish the best from where it is (a few more iterations cost nothing)
    ja, jb, cost = _solve(ga, gb, ja, jb, ones[:1], MAX_ITERATIONS)
    e, jac, _, normal, _ = _normal_equations(ga, gb, ja, jb, ones[:1])
    values = np.linalg.eigvalsh(normal[0])
    excitation = float(np.sqrt(max(values[0], 0.0) / values[-1])) if values[-1] > 0 else 0.0
    norms = np.concatenate([_perpendicular(ga, ja)[1][0], _perpendicular(gb, jb)[1][0]])
    signal = float(np.sqrt(np.mean(norms**2)))
    rms = float(np.sqrt(cost[0] / len(ga)))
    unit = np.repeat(np.arange(len(units_a)), [len(u) for u in units_a])
    k = len(units_a)
    xa, xb = ga @ ja[0], gb @ jb[0]
    correlation = float(_correlations(xa, xb, unit, np.ones((1, k)))[0])
    if correlation < 0:
        jb, xb, correlation = -jb, -xb, -correlation
    identifiable = excitation >= MIN_EXCITATION
    hinge_like = rms <= MAX_RESIDUAL_RATIO * signal
    reason = "" if identifiable else (
        f"not identifiable: excitation {excitation:.2g} < {MIN_EXCITATION:g} (the data fix fewer than the 4 angles: "
        "segments rigidly joined, one not rotating, or both rotating about one axis only)")
    if identifiable and not hinge_like:
        reason = (f"not a hinge: residual ratio {rms / signal:.2f} > {MAX_RESIDUAL_RATIO:g} (the joint also rotates "
                  "about other axes)")
    bound_a = bound_b = None
    resampled_a = resampled_b = np.zeros((0, 3))
    resolved = False
    if k < 2:
        reason = reason or ONE_UNIT_REASON
    elif n_resamples > 0:
        counts = rng.multinomial(k, np.full(k, 1.0 / k), size=n_resamples).astype(float)  # (R, K)
        signs = np.sign(_correlations(xa, xb, unit, counts))
        resolved = bool(np.mean(signs > 0) >= confidence)
        parts = []
        for begin in range(0, n_resamples, _CHUNK):  # chunks of resamples, each chunk vectorised
            chunk = counts[begin:begin + _CHUNK]
            weights = chunk[:, unit]
            reps = len(chunk)
            parts.append(_solve(ga, gb, np.repeat(ja, reps, 0), np.repeat(jb, reps, 0), weights,
                                BOOTSTRAP_ITERATIONS)[:2])
        resampled_a = np.concatenate([p[0] for p in parts])
        resampled_b = np.concatenate([p[1] for p in parts])
        resampled_a *= np.sign(resampled_a @ ja[0])[:, None]
        resampled_b *= np.sign(resampled_b @ jb[0])[:, None]
        factor = small_sample_factor(k, confidence)
        bound_a = float(np.quantile(vector_angle_deg(resampled_a, ja[0]), confidence) * factor)
        bound_b = float(np.quantile(vector_angle_deg(resampled_b, jb[0]), confidence) * factor)
    return JointAxis(ja[0], jb[0], rms, rms / signal if signal > 0 else float("inf"), int(len(ga)), k, excitation,
                     identifiable, hinge_like, correlation, resolved, bound_a, bound_b, resampled_a, resampled_b,
                     float(confidence), int(n_resamples if k >= 2 else 0), reason)


# --------------------------------------------------------------------------- synchronous units of a pair

#: The joints and their segments (proximal, distal), with the segment names of
#: :data:`analysis.protocol.SEGMENTS`.
JOINTS: dict[str, tuple[str, str]] = {"knee": ("thigh", "shank"), "ankle": ("shank", "foot")}


@dataclass(frozen=True, eq=False)
class PairUnits:
    """Synchronous units (e.g. strides) of two sensors of one recording.

    Attributes
    ----------
    recording
        A label (the file).
    sampling_rate_hz
        Of the recording.
    windows
        ``(start, stop)`` of each unit, samples.
    gyr_a, gyr_b
        Each unit's (N_k, 3) angular velocity of sensor a and b, rad/s.
    moments_a, moments_b
        Each unit's :class:`~analysis.method.calibration.MotionMoments` (for the sign rule
        and the quality figures).
    """

    recording: str
    sampling_rate_hz: float
    windows: tuple = ()
    gyr_a: tuple = ()
    gyr_b: tuple = ()
    moments_a: tuple = ()
    moments_b: tuple = ()


def pair_units(acc_a, gyr_a, acc_b, gyr_b, sampling_rate_hz: float, windows: Sequence[tuple[int, int]], *,
               recording: str = "recording") -> PairUnits:
    """The units of two synchronous sensors over the same sample windows.

    Parameters
    ----------
    acc_a, gyr_a, acc_b, gyr_b
        (N, 3) specific force (m/s^2) and angular velocity (rad/s) of sensors a and b, each in
        its own frame, sample by sample synchronous.
    sampling_rate_hz
        Sampling rate, Hz.
    windows
        ``(start, stop)`` of each unit (e.g. the strides cut on one of the two).
    recording
        Label of the recording.

    Returns
    -------
    PairUnits
        The units' samples and moments.

    Raises
    ------
    InputError
        Bad arrays, sensors of different lengths, or a window outside the recording.
    """
    acc_a, gyr_a = checks.imu_samples(acc_a, gyr_a)
    acc_b, gyr_b = checks.imu_samples(acc_b, gyr_b)
    rate = checks.sampling_rate(sampling_rate_hz)
    if len(acc_a) != len(acc_b):
        raise InputError(f"{recording}: the two sensors have {len(acc_a)} and {len(acc_b)} samples (not synchronous)")
    kept = []
    for start, stop in windows:  # loop over a few windows
        start, stop = int(start), int(stop)
        if not 0 <= start < stop <= len(acc_a):
            raise InputError(f"{recording}: unit [{start}, {stop}) is not within the recording's {len(acc_a)} samples")
        kept.append((start, stop))
    return PairUnits(
        recording, rate, tuple(kept),
        tuple(np.array(gyr_a[a:b]) for a, b in kept), tuple(np.array(gyr_b[a:b]) for a, b in kept),
        tuple(reduce_repetition(acc_a[a:b], gyr_a[a:b], sampling_rate_hz=rate) for a, b in kept),
        tuple(reduce_repetition(acc_b[a:b], gyr_b[a:b], sampling_rate_hz=rate) for a, b in kept))


# --------------------------------------------------------------------------- the calibration


@dataclass(frozen=True, eq=False)
class HingeCalibration(AutoCalibration):
    """An :class:`~analysis.method.auto.AutoCalibration` from a joint's hinge axis.

    Attributes
    ----------
    joint
        The :class:`JointAxis` (``None`` when it could not be fitted).
    joint_name
        ``"knee"`` or ``"ankle"``.
    partner
        The other sensor of the pair (its id or label).
    """

    joint: JointAxis | None = None
    joint_name: str = ""
    partner: str = ""


def _horizontal(axes: np.ndarray, vertical: np.ndarray) -> np.ndarray:
    return _unit_rows(axes - np.outer(axes @ vertical, vertical))


def hinge_calibration(vertical, axis, *, moments: MotionMoments | None = None, resampled=None, n_units: int = 1,
                      confidence: float = DEFAULT_CONFIDENCE, sign_resolved: bool = False, sign_rule: str = "none",
                      sign_confidence: float | None = None) -> tuple[Calibration, CalibrationUncertainty]:
    """The calibration whose medial-lateral axis is a (signed) hinge axis (module notes).

    Parameters
    ----------
    vertical
        ``i_z0`` (down, sensor frame).
    axis
        The hinge axis in the sensor frame, already on the side it should point (right, when
        ``sign_resolved``).
    moments
        The motion's moments (the quality figures: the plane's eigenvalues, pitch share and
        range about the hinge's ``i_y0``); ``None``: figures NaN.
    resampled
        (R, 3) bootstrap axes (:attr:`JointAxis.resampled_a`), for the bound; ``None`` or
        empty: no bound.
    n_units
        Units the bootstrap resampled (:attr:`JointAxis.n_units`).
    confidence
        Of the bound.
    sign_resolved, sign_rule, sign_confidence
        What fixed the sign (recorded in the calibration).

    Returns
    -------
    tuple
        The :class:`~analysis.method.calibration.Calibration` (``plane_source="hinge"``) and
        its :class:`~analysis.method.uncertainty.CalibrationUncertainty` (heading bound = total
        bound: the vertical is fixed).

    Raises
    ------
    CalibrationError
        The axis within :data:`analysis.method.calibration.MIN_NORMAL_VERTICAL_ANGLE_DEG` of
        the vertical.
    """
    down = checks.vectors(np.atleast_2d(np.asarray(vertical, dtype=float)), "vertical", min_samples=1)
    axis = checks.vectors(np.atleast_2d(np.asarray(axis, dtype=float)), "axis", min_samples=1)
    if down.shape != (1, 3) or axis.shape != (1, 3) or not (np.linalg.norm(down) > 0 and np.linalg.norm(axis) > 0):
        raise InputError("vertical, axis: give finite non-zero 3-vectors")
    down, axis = down[0] / np.linalg.norm(down[0]), axis[0] / np.linalg.norm(axis[0])
    angle = vector_angle_deg(axis, down, sign_free=True)
    if angle < MIN_NORMAL_VERTICAL_ANGLE_DEG:
        raise CalibrationError(f"hinge axis {angle:.1f} deg from the vertical (at least "
                               f"{MIN_NORMAL_VERTICAL_ANGLE_DEG:g} needed): not a medial-lateral axis")
    matrix = body_axes(axis, down)
    nan = float("nan")
    eigenvalues, sagittal, planarity, pitch, rom, source, n, reps = np.full(3, nan), nan, nan, None, nan, \
        "gyroscope", 0, 0
    if moments is not None:
        eigenvalues, vectors = fit_plane(moments.acc_second_moment / moments.n_samples)
        lam2, lam3 = eigenvalues[1], eigenvalues[2]
        sagittal = float(lam2 / (lam2 + lam3)) if lam2 + lam3 > 0 else nan
        planarity = float(lam3 / lam2) if lam2 > 0 else nan
        pitch, rom, source = _pitch_and_range(moments, matrix[1], vectors[:, 2], down)
        n, reps = int(moments.n_samples), int(moments.n_repetitions)
    calibration = Calibration(matrix=matrix, vertical=down, normal=axis, eigenvalues=np.asarray(eigenvalues),
                              planarity_ratio=planarity, sagittal_fraction=sagittal, normal_vertical_angle_deg=angle,
                              range_of_motion_deg=rom, range_of_motion_source=source, pitch_fraction=pitch,
                              n_samples=n, n_repetitions=reps, sign_resolved=bool(sign_resolved),
                              plane_source="hinge", sign_rule=sign_rule, sign_confidence=sign_confidence)
    # the model term (analysis.method.uncertainty): the hinge axis against the sensor's own principal
    # rotation axis over the same strides, equal when the segment swings about the joint's axis
    model = None
    if moments is not None and moments.gyr_second_moment is not None and np.trace(moments.gyr_second_moment) > 0:
        model = float(vector_angle_deg(axis, _principal_axis_of_moment(moments.gyr_second_moment), sign_free=True))
    resampled = np.zeros((0, 3)) if resampled is None else np.asarray(resampled, dtype=float)
    if len(resampled) == 0:
        spread = CalibrationUncertainty(calibration, int(n_units), float(confidence), 0, None, None, None, 1.0, 0,
                                        ONE_UNIT_REASON, model_deg=model)
        return calibration, spread
    units = checks.non_negative_int(n_units, "n_units")
    factor = small_sample_factor(units, confidence)
    heading = vector_angle_deg(_horizontal(resampled * np.sign(resampled @ axis)[:, None], down),
                               _horizontal(axis[None], down)[0])
    bound = float(np.quantile(heading, confidence) * factor)
    accuracy = None if model is None else float(np.hypot(bound, model))
    spread = CalibrationUncertainty(calibration, units, float(confidence), len(resampled), bound, bound, 4 * units,
                                    factor, 0, "", model_deg=model, accuracy_heading_deg=accuracy,
                                    accuracy_total_deg=accuracy)
    return calibration, spread


def _own_sign(axis, vertical, segment, right_axis, moments):
    """(sign +1/-1 or None, rule, confidence, note) of one sensor's axis from its own hint or rule."""
    if right_axis is not None:
        hint = np.asarray(right_axis, dtype=float)
        if hint.shape != (3,) or not np.all(np.isfinite(hint)) or not np.linalg.norm(hint) > 0:
            raise InputError(f"right_axis must be a finite non-zero 3-vector, got {right_axis!r}")
        angle = vector_angle_deg(axis, hint)
        if min(angle, 180.0 - angle) > MAX_HINT_ANGLE_DEG:
            return None, None, None, (f"right_axis {hint.tolist()} is {min(angle, 180.0 - angle):.1f} deg from the "
                                      f"hinge axis (at most {MAX_HINT_ANGLE_DEG:g})")
        return (1 if angle <= 90.0 else -1), "right_axis", None, "right_axis hint"
    if segment not in SWING_SEGMENTS:
        return None, None, None, f"no sign rule for segment {segment!r}"
    if not moments:
        return None, None, None, "sign rule 'forward_swing': no unit"
    try:
        signed, confidence = _apply_sign_rule("forward_swing", axis, vertical, combine(moments))
    except CalibrationError as error:
        return None, None, None, f"sign rule 'forward_swing' ({segment}): {error}"
    return (1 if signed @ axis > 0 else -1), "forward_swing", confidence, \
        f"sign rule 'forward_swing' ({segment}, confidence {confidence:.3f}, {len(moments)} unit(s))"


def calibrate_pair(units: Sequence[PairUnits], result_a: AutoCalibration, result_b: AutoCalibration, *,
                   joint: str = "knee", right_axis_a=None, right_axis_b=None, names: tuple[str, str] = ("a", "b"),
                   max_uncertainty_deg: float = MAX_UNCERTAINTY_DEG, n_resamples: int = DEFAULT_RESAMPLES,
                   confidence: float = DEFAULT_CONFIDENCE, seed: int = 0) -> tuple[HingeCalibration, HingeCalibration]:
    """Both sensors of a joint calibrated from its hinge axis (module notes).

    Parameters
    ----------
    units
        The pair's synchronous units (:func:`pair_units`), from one or several recordings.
    result_a, result_b
        The single-sensor results (:func:`analysis.method.auto.calibrate_candidates`) of the
        two sensors: their quiet-stance ``vertical``, ``segment`` and units table are used.
    joint
        A key of :data:`JOINTS` (``"knee"``: a thigh, b shank; ``"ankle"``: a shank, b foot).
    right_axis_a, right_axis_b
        Optional sign hints of each sensor (3-vectors pointing roughly right).
    names
        Labels of the two sensors (e.g. their ids), for the tables and notes.
    max_uncertainty_deg
        Refusal limit of the heading bound (:data:`analysis.method.auto.MAX_UNCERTAINTY_DEG`).
    n_resamples, confidence, seed
        Of the bootstrap over the units.

    Returns
    -------
    tuple of HingeCalibration
        For sensor a and sensor b, each calibrated or refused with the reason;
        ``method`` :data:`analysis.method.auto.METHOD_KNEE_HINGE` or ``METHOD_ANKLE_HINGE``.

    Raises
    ------
    InputError
        An unknown joint, units of another type, or a bad hint.
    """
    if joint not in JOINTS:
        raise InputError(f"joint must be one of {sorted(JOINTS)}, got {joint!r}")
    units = list(units)
    if not all(isinstance(u, PairUnits) for u in units):
        raise InputError("units: give PairUnits (from pair_units)")
    method = HINGE_METHODS[joint]
    gyr_a = [g for u in units for g in u.gyr_a]
    gyr_b = [g for u in units for g in u.gyr_b]
    moments = ([m for u in units for m in u.moments_a], [m for u in units for m in u.moments_b])
    results, hints = (result_a, result_b), (right_axis_a, right_axis_b)

    def rows(accepted: bool, reason: str, k: int) -> pd.DataFrame:
        own = results[k].units
        extra = pd.DataFrame([{"recording": u.recording, "kind": "stride", "start": a, "stop": b,
                               "start_s": a / u.sampling_rate_hz, "stop_s": b / u.sampling_rate_hz, "role": "motion",
                               "accepted": accepted, "reason": reason, "n_samples": b - a}
                              for u in units for a, b in u.windows], columns=list(UNIT_COLUMNS))
        table = pd.concat([own, extra], ignore_index=True) if len(own) else extra
        return table.sort_values(["recording", "start", "kind"], kind="stable").reset_index(drop=True)

    def refused(k: int, reason: str, fitted=None, calibration=None, spread=None, note="") -> HingeCalibration:
        base = results[k]
        why = f"{method} with {names[1 - k]}: {reason}"
        return HingeCalibration("refused", why, calibration, spread, base.vertical, rows(False, why, k), note,
                                base.segment, base.notes, method, None, fitted, joint, names[1 - k])

    if not gyr_a:
        why = "no synchronous unit (stride) of the pair"
        return refused(0, why), refused(1, why)
    found = joint_axis(gyr_a, gyr_b, n_resamples=n_resamples, confidence=confidence, seed=seed)
    if not (found.identifiable and found.hinge_like):
        return refused(0, found.reason, found), refused(1, found.reason, found)
    axes, resampled = (found.axis_a, found.axis_b), (found.resampled_a, found.resampled_b)
    own = [(None, None, None, "no vertical") if results[k].vertical is None else
           _own_sign(axes[k], results[k].vertical, results[k].segment, hints[k], moments[k]) for k in (0, 1)]
    check = f"relative sign of the correlation ({found.correlation:.2f}) "
    if not found.relative_sign_resolved:
        check += "unresolved"
    elif own[0][0] is None or own[1][0] is None:
        check += "resolved; not compared (a sign unresolved)"
    else:
        check += "resolved; the two signs " + ("agree with it" if own[0][0] == own[1][0] else "DISAGREE with it")
    summary = (f"{method} with {{partner}}: {found.n_units} unit(s), {found.n_samples} samples, residual "
               f"{found.residual_rms_rad_s:.3f} rad/s (ratio {found.residual_ratio:.2f}), excitation "
               f"{found.excitation:.3f}; {check} (a check only, not used for the sign)")
    out = []
    for k in (0, 1):
        base = results[k]
        if base.vertical is None:
            out.append(refused(k, f"no vertical ({base.reason})", found))
            continue
        sign, rule, sign_confidence, note = own[k]
        sign_note = note if sign is not None else f"unresolved: {note}"
        try:
            calibration, spread = hinge_calibration(
                base.vertical, axes[k] * (sign or 1), moments=combine(moments[k]) if moments[k] else None,
                resampled=resampled[k], n_units=found.n_units, confidence=confidence, sign_resolved=sign is not None,
                sign_rule=rule or "none", sign_confidence=sign_confidence)
        except CalibrationError as error:
            out.append(refused(k, str(error), found, note=sign_note))
            continue
        notes = base.notes + (summary.format(partner=names[1 - k]),)
        if spread.total_deg is not None and not spread.total_deg <= max_uncertainty_deg:
            out.append(replace(refused(k, f"uncertainty {spread.total_deg:.1f} deg (95 % bootstrap over "
                                          f"{found.n_units} units) exceeds {max_uncertainty_deg:g} deg", found,
                                       calibration, spread, sign_note), notes=notes))
            continue
        out.append(HingeCalibration("calibrated", "", calibration, spread, base.vertical,
                                    rows(True, f"{method} with {names[1 - k]}", k), sign_note, base.segment, notes,
                                    method, None, found, joint, names[1 - k]))
    return out[0], out[1]
