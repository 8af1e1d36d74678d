"""The forward axis from the direction of travel: feet by strapdown integration, the trunk by stride harmonics.

The paper's method (:mod:`analysis.method.calibration`) takes the medial-lateral axis as the
normal of the plane of a sagittal motion.  Two other sources of the forward axis exist in
straight walking, both with the vertical from quiet stance:

Feet: strapdown integration with zero-velocity updates
------------------------------------------------------
A foot is still at mid-stance (the basis of foot-mounted inertial gait analysis: Foxlin
2005, Skog et al. 2010, gaitmap's ``RtsKalman``).  Per stride, between two zero-velocity
instants ``s1 < s2`` (:func:`zero_velocity_instant`: the minimum of the angular rate's norm
smoothed over :data:`ZUPT_WINDOW_S`; refused when above :data:`ZUPT_MAX_GYR_RAD_S`):

1. the orientation at ``s1`` is the tilt that brings the mean specific force of the still
   window to the world's up direction (heading arbitrary: it cancels below);
2. the orientation over the stride is the product of the gyroscope's increments
   ``exp(w dt)`` (trapezoidal rate), computed as a log-depth prefix product
   (:func:`prefix_product`, ``ceil(log2 n)`` vectorised compositions);
3. the world acceleration is ``a = R f + g`` (specific force ``f = R^T (a - g)``; world
   ``z`` down, ``g = (0, 0, |f(s1)|)``: the still window's own magnitude, so an accelerometer
   scale error does not leave a constant vertical acceleration);
4. the velocity (trapezoidal integral from ``v(s1) = 0``) is corrected by the linear drift
   that brings ``v(s2)`` to zero, then integrated to the position;
5. the stride's horizontal displacement, taken back into the sensor frame at ``s1``, is the
   walking direction seen by the sensor (:class:`StrideTravel`).

:func:`foot_forward` pools the strides: each displacement is projected on the plane
normal to the calibration's vertical, the forward axis ``i_x0`` is the circular mean of
their directions, ``i_y0 = i_z0 x i_x0``.  **The sign is resolved by the physics**: the
foot travels forward, so no hint and no sign rule are needed (a ``right_axis`` hint is
only checked against it).  This axis is the *walking direction*, not the foot's long
axis: toe-out (the foot's angle to the line of progression, 5-15 deg in adults) is not
in it, by construction.

Trunk: stride harmonics
-----------------------
In gait the trunk's fore-aft acceleration repeats at every step (the even harmonics of the
stride frequency dominate) and its medio-lateral acceleration once a stride (odd
harmonics): the premise of the harmonic ratio (Menz, Lord & Fitzpatrick 2003, Gait Posture
18:35; Moe-Nilssen & Helbostad 2004, J Biomech 37:121).  Per stride (one period), the
Fourier coefficients ``c_k, s_k`` (3-vectors) of the specific force at the harmonics
``k = 1..K`` (:data:`N_HARMONICS`; least squares with a constant and a linear trend, so a
drift between the stride's ends does not leak into every harmonic) give the power along a
direction ``u`` as ``u^T P_k u`` with ``P_k = c_k c_k^T + s_k s_k^T``.  The moments
``E = sum_even P_k`` and ``O = sum_odd P_k`` (:class:`StrideHarmonics`) are additive over
strides.  The fore-aft axis is the horizontal direction that maximises ``u^T (E - O) u``:
the eigenvector of the largest eigenvalue of the 2x2 horizontal block
(:func:`trunk_forward`).  The contrast ``(l1 - l2) / trace_h(E + O)`` is 1 for pure even
fore-aft and pure odd lateral power, 0 when no horizontal direction is preferred.  The
power gives an axis, not its sign.  The sign: a ``right_axis`` hint, else the inverted
pendulum (:func:`pendulum_sign_score`; Cavagna, Heglund & Taylor 1977): the body is
highest and slowest at mid-stance, so the fore-aft acceleration is in phase with the rate
of the upward acceleration at the step harmonics; the axis is signed so that their mean
product is positive, when their correlation is clear (:data:`PENDULUM_MIN_CONFIDENCE`),
else ``sign_resolved`` is ``False``.  Measured with the true forward axes of the simulated
cohort (3 subjects x 2 walks): positive on every stride of all 12 pelvis and 12 chest
sensors, but negative on 2 of 12 head sensors (the head is not a trunk segment of rule 6);
on the OpenSense pelvis and torso positive on all 3 strides of the hint-signed axis.

Both pooled axes carry a bootstrap bound over the strides: the ``confidence`` quantile of
the angle between resampled and full axes about the vertical, times
:func:`analysis.method.uncertainty.small_sample_factor` (the rule of
:func:`analysis.method.uncertainty.calibration_uncertainty`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from analysis import checks
from analysis.errors import InputError
from analysis.method.calibration import MAX_HINT_ANGLE_DEG
from analysis.method.rotations import vector_angle_deg
from analysis.method.uncertainty import DEFAULT_CONFIDENCE, DEFAULT_RESAMPLES, small_sample_factor

__all__ = [
    "N_HARMONICS",
    "ZUPT_WINDOW_S",
    "ZUPT_MAX_GYR_RAD_S",
    "PENDULUM_MIN_CONFIDENCE",
    "METHOD_FOOT_TRAVEL",
    "METHOD_STRIDE_HARMONICS",
    "StrideTravel",
    "StrideHarmonics",
    "TravelDirection",
    "prefix_product",
    "zero_velocity_instant",
    "stride_travel",
    "stride_travel_of_unit",
    "stride_harmonics",
    "pendulum_sign_score",
    "foot_forward",
    "trunk_forward",
]

#: Harmonics of the stride frequency used for the trunk (1..K).  The harmonic-ratio
#: literature uses 10-20; at a stride frequency of about 1 Hz, 10 reach 10 Hz, above
#: which gait acceleration holds little power.
N_HARMONICS: int = 10
#: Smoothing window of the angular-rate norm in which the zero-velocity instant is the
#: minimum, s (a foot's flat phase lasts 0.2-0.4 s at preferred speed).
ZUPT_WINDOW_S: float = 0.1
#: Largest smoothed angular-rate norm at a zero-velocity instant, rad/s (about 40 deg/s:
#: at mid-stance the foot turns at 5-20 deg/s; in swing at 200-600 deg/s).
ZUPT_MAX_GYR_RAD_S: float = 0.7
#: Smallest ``|correlation|`` of :func:`pendulum_sign_score` that signs the trunk's axis without
#: a hint.
PENDULUM_MIN_CONFIDENCE: float = 0.3
#: :attr:`TravelDirection.method` of the feet (strapdown integration, zero-velocity updates);
#: also :attr:`analysis.method.auto.AutoCalibration.method` of rule 7.
METHOD_FOOT_TRAVEL: str = "foot travel"
#: :attr:`TravelDirection.method` of the trunk (stride harmonics: fore-aft even, medio-lateral
#: odd); also :attr:`analysis.method.auto.AutoCalibration.method` of rule 6.
METHOD_STRIDE_HARMONICS: str = "walking direction"


@dataclass(frozen=True)
class StrideTravel:
    """One stride of a foot integrated between two zero-velocity instants.

    Attributes
    ----------
    displacement_m
        (3,) the stride's horizontal displacement, m, in the sensor frame at ``start``.
    start, stop
        The zero-velocity instants (sample indices into the recording).
    vertical_m
        The vertical displacement, m (down positive; about 0 on level ground: a quality figure).
    velocity_drift_m_s
        ``|v(stop)|`` before the drift correction, m/s (the integration's error).
    """

    displacement_m: np.ndarray
    start: int
    stop: int
    vertical_m: float
    velocity_drift_m_s: float


@dataclass(frozen=True)
class StrideHarmonics:
    """Additive harmonic moments of one stride's specific force (module notes).

    Attributes
    ----------
    even, odd
        (3, 3) ``sum_k (c_k c_k^T + s_k s_k^T)`` over the even / odd harmonics, (m/s^2)^2.
    n_harmonics
        ``K``.
    lead
        (3, 3) ``sum_{k even} k (c_k s_k^T - s_k c_k^T) / 2``: ``u^T lead w`` is the mean over
        the stride of ``(u . f) d(w . f)/d(phase)`` at the step harmonics (the phase relation
        of two directions; :func:`pendulum_sign_score`).
    even_rate
        (3, 3) ``sum_{k even} k^2 (c_k c_k^T + s_k s_k^T)``: ``w^T even_rate w / 2`` is the
        mean square of ``d(w . f)/d(phase)`` at the step harmonics.
    """

    even: np.ndarray
    odd: np.ndarray
    n_harmonics: int
    lead: np.ndarray
    even_rate: np.ndarray


@dataclass(frozen=True, eq=False)
class TravelDirection:
    """The forward axis from the direction of travel.

    Attributes
    ----------
    matrix
        ``0_i R`` (rows ``i_x0, i_y0, i_z0``): ``i_x0`` forward, ``i_z0`` the vertical given.
    forward
        ``i_x0`` (unit, normal to the vertical).
    method
        :data:`METHOD_FOOT_TRAVEL` or :data:`METHOD_STRIDE_HARMONICS`.
    contrast
        Feet: the mean resultant length of the strides' directions (1: all agree).  Trunk:
        ``(l1 - l2) / trace_h(E + O)`` (module notes; 0: no preferred direction).
    n_units
        Strides used.
    bound_deg
        Bootstrap bound (``confidence``) of the angle of ``i_x0`` about the vertical, deg
        (the vertical is fixed: also the whole rotation's angle); ``None`` with one stride.
    confidence
        Of the bound.
    sign_resolved
        Feet: always ``True`` (travel is forward).  Trunk: ``True`` only with a hint.
    sign_note
        How the sign was fixed, or why not.
    unit_angles_deg
        (n_units,) each stride's own axis about the vertical from ``forward``, deg, signed
        (positive toward ``i_y0``; for the trunk within +-90).
    sign_rule
        ``"travel"`` (feet), ``"right_axis"``, ``"pendulum"`` or ``"none"`` (unresolved).
    pendulum_score
        Trunk: :func:`pendulum_sign_score` of the final ``forward`` (positive: the inverted
        pendulum agrees); ``None`` for the feet.
    """

    matrix: np.ndarray
    forward: np.ndarray
    method: str
    contrast: float
    n_units: int
    bound_deg: float | None
    confidence: float
    sign_resolved: bool
    sign_note: str
    unit_angles_deg: np.ndarray
    sign_rule: str = "none"
    pendulum_score: float | None = None


# --------------------------------------------------------------------------- strapdown


def prefix_product(increments: Rotation) -> Rotation:
    """Inclusive prefix products ``P[i] = q[0] * q[1] * ... * q[i]`` in ``ceil(log2 n)`` steps.

    Hillis-Steele scan: at step ``d = 1, 2, 4, ...`` every ``P[i]`` with ``i >= d`` becomes
    ``P[i - d] * P[i]`` (composition is associative, not commutative: the left factor is the
    earlier one).  With body-frame increments ``q[k]`` (``R[k+1] = R[k] q[k]``) the
    orientation after ``k + 1`` increments is ``R[0] * P[k]``.

    Parameters
    ----------
    increments
        A stack of ``n >= 1`` rotations.

    Returns
    -------
    scipy.spatial.transform.Rotation
        The ``n`` prefix products.

    Raises
    ------
    InputError
        Not a stack of rotations, or empty.
    """
    if not isinstance(increments, Rotation) or increments.single or len(increments) == 0:
        raise InputError("increments must be a non-empty stack of scipy Rotation")
    quat = increments.as_quat()
    step = 1
    while step < len(quat):  # log2(n) iterations, each vectorised over the stack
        combined = (Rotation.from_quat(quat[:-step]) * Rotation.from_quat(quat[step:])).as_quat()
        quat = np.concatenate([quat[:step], combined])
        step *= 2
    return Rotation.from_quat(quat)


def _smoothed_gyr_norm(gyr: np.ndarray, rate: float) -> np.ndarray:
    width = max(1, int(round(ZUPT_WINDOW_S * rate)))
    norm = np.linalg.norm(gyr, axis=1)
    return np.convolve(norm, np.ones(width) / width, mode="same")


def zero_velocity_instant(gyr, sampling_rate_hz: float, start: int, stop: int) -> int | None:
    """The stillest sample in ``[start, stop)``, or ``None`` when even that one moves.

    Parameters
    ----------
    gyr
        (N, 3) angular velocity, rad/s (the whole recording).
    sampling_rate_hz
        Sampling rate, Hz.
    start, stop
        The window searched (clipped to the recording).

    Returns
    -------
    int or None
        The index of the minimum of the angular-rate norm smoothed over
        :data:`ZUPT_WINDOW_S`; ``None`` when that minimum exceeds :data:`ZUPT_MAX_GYR_RAD_S`
        or the window is empty.
    """
    gyr = checks.vectors(gyr, "gyr", min_samples=1)
    rate = checks.sampling_rate(sampling_rate_hz)
    start, stop = max(0, int(start)), min(len(gyr), int(stop))
    if stop <= start:
        return None
    pad = max(1, int(round(ZUPT_WINDOW_S * rate)))
    lo, hi = max(0, start - pad), min(len(gyr), stop + pad)
    smooth = _smoothed_gyr_norm(gyr[lo:hi], rate)[start - lo:stop - lo]
    best = int(np.argmin(smooth))
    return start + best if smooth[best] <= ZUPT_MAX_GYR_RAD_S else None


def stride_travel(acc, gyr, sampling_rate_hz: float, start: int, stop: int) -> StrideTravel:
    """Integrate one stride of a foot between two zero-velocity instants (module notes, steps 1-5).

    Parameters
    ----------
    acc, gyr
        (N, 3) specific force (m/s^2) and angular velocity (rad/s) of the whole recording.
    sampling_rate_hz
        Sampling rate, Hz.
    start, stop
        The zero-velocity instants (``0 <= start < stop < N``).

    Returns
    -------
    StrideTravel
        The horizontal displacement in the sensor frame at ``start``.

    Raises
    ------
    InputError
        Bad arrays, rate or instants.
    """
    acc, gyr = checks.imu_samples(acc, gyr)
    rate = checks.sampling_rate(sampling_rate_hz)
    start, stop = int(start), int(stop)
    if not 0 <= start < stop < len(acc):
        raise InputError(f"zero-velocity instants [{start}, {stop}] are not within the recording's "
                         f"{len(acc)} samples in increasing order")
    dt = 1.0 / rate
    half = max(1, int(round(0.5 * ZUPT_WINDOW_S * rate)))
    still = acc[max(0, start - half):start + half + 1].mean(axis=0)
    gravity = float(np.linalg.norm(still))
    if not gravity > 0:
        raise InputError(f"zero-velocity instant {start}: the specific force is zero (no gravity to level on)")
    # world frame z down: at rest the specific force reads up, (0, 0, -|g|)
    initial = Rotation.align_vectors([[0.0, 0.0, -1.0]], [still / gravity])[0]
    rates = 0.5 * (gyr[start:stop] + gyr[start + 1:stop + 1])  # (n, 3): trapezoidal rate per step
    orientation = initial * prefix_product(Rotation.from_rotvec(rates * dt))  # after each step
    orientation = Rotation.concatenate([initial, orientation])  # n + 1 orientations, start..stop
    # a copy: scipy's apply refuses read-only buffers (a Recording's arrays are read-only)
    world = orientation.apply(np.array(acc[start:stop + 1])) + np.array([0.0, 0.0, gravity])
    velocity = np.concatenate([np.zeros((1, 3)), np.cumsum(0.5 * (world[1:] + world[:-1]) * dt, axis=0)])
    drift = velocity[-1].copy()
    velocity -= np.linspace(0.0, 1.0, len(velocity))[:, None] * drift
    displacement = np.sum(0.5 * (velocity[1:] + velocity[:-1]) * dt, axis=0)
    horizontal = np.array([displacement[0], displacement[1], 0.0])
    return StrideTravel(initial.inv().apply(horizontal), start, stop, float(displacement[2]),
                        float(np.linalg.norm(drift)))


def stride_travel_of_unit(acc, gyr, sampling_rate_hz: float, start: int, stop: int) -> StrideTravel | None:
    """The stride of travel that begins at the stance inside a stride window ``[start, stop)``.

    The first zero-velocity instant is the stillest sample of the window; the second the
    stillest within one window length after the fastest swing that follows the first (the
    next stance), so the window may be cut at any gait event (swing peaks, heel strikes).

    Parameters
    ----------
    acc, gyr
        (N, 3) the whole recording.
    sampling_rate_hz
        Sampling rate, Hz.
    start, stop
        The stride window (a unit of :func:`analysis.method.bouts.split_strides`).

    Returns
    -------
    StrideTravel or None
        ``None`` when either instant is not still (:data:`ZUPT_MAX_GYR_RAD_S`) or the
        recording ends before the next stance.
    """
    acc, gyr = checks.imu_samples(acc, gyr)
    rate = checks.sampling_rate(sampling_rate_hz)
    length = int(stop) - int(start)
    first = zero_velocity_instant(gyr, rate, start, stop)
    if first is None or length < 2:
        return None
    lo = max(0, first - int(round(ZUPT_WINDOW_S * rate)))
    swing = first + int(np.argmax(_smoothed_gyr_norm(gyr[lo:first + length], rate)[first - lo:]))
    second = zero_velocity_instant(gyr, rate, swing, swing + length)
    # the recording may end inside the search window: its last sample is no stance instant
    if second is None or second >= len(acc) - 1 or second <= swing:
        return None
    return stride_travel(acc, gyr, sampling_rate_hz, first, second)


# --------------------------------------------------------------------------- harmonics


def stride_harmonics(acc, n_harmonics: int = N_HARMONICS) -> StrideHarmonics:
    """Even and odd harmonic power moments of one stride's specific force (module notes).

    Parameters
    ----------
    acc
        (N, 3) specific force of one stride (one period), m/s^2, any sensor frame.
    n_harmonics
        ``K`` (:data:`N_HARMONICS`); at most ``(N - 2) // 2``.

    Returns
    -------
    StrideHarmonics
        ``even`` and ``odd`` (3, 3) moments.

    Raises
    ------
    InputError
        Bad samples, or too few for the harmonics.
    """
    acc = checks.vectors(acc, "acc", min_samples=2)
    k_max = checks.non_negative_int(n_harmonics, "n_harmonics")
    n = len(acc)
    if k_max < 1 or 2 * k_max + 2 > n:
        raise InputError(f"n_harmonics: {k_max} harmonics need at least {2 * k_max + 2} samples "
                         f"(the stride has {n}) and K >= 1")
    phase = 2.0 * np.pi * np.arange(n) / n
    k = np.arange(1, k_max + 1)
    design = np.column_stack([np.ones(n), np.arange(n) / n, np.cos(np.outer(phase, k)), np.sin(np.outer(phase, k))])
    coefficients = np.linalg.lstsq(design, acc, rcond=None)[0]  # (2 + 2K, 3)
    cos, sin = coefficients[2:2 + k_max], coefficients[2 + k_max:]
    power = np.einsum("ki,kj->kij", cos, cos) + np.einsum("ki,kj->kij", sin, sin)  # (K, 3, 3)
    cross = np.einsum("k,ki,kj->kij", k / 2.0, cos, sin)
    lead = (cross - np.transpose(cross, (0, 2, 1)))[1::2].sum(axis=0)
    rate = np.einsum("k,kij->kij", k.astype(float) ** 2, power)[1::2].sum(axis=0)
    return StrideHarmonics(power[1::2].sum(axis=0), power[0::2].sum(axis=0), k_max, lead, rate)


def pendulum_sign_score(forward, vertical, harmonics: Sequence[StrideHarmonics]) -> float:
    """Correlation of the fore-aft specific force with the rate of the upward one (step harmonics, pooled).

    In the inverted-pendulum exchange of walking (Cavagna et al. 1977) the body is highest and
    slowest at mid-stance: the fore-aft acceleration is in phase with the time derivative of
    the upward acceleration, so the score is positive when ``forward`` points forward.  The
    score is ``sum u^T lead w / sqrt(sum u^T even u * sum w^T even_rate w / 4)`` over the
    strides (``u`` forward, ``w`` up): a correlation coefficient in [-1, 1].

    Parameters
    ----------
    forward
        The candidate ``i_x0`` (sensor frame).
    vertical
        ``i_z0`` (down, sensor frame).
    harmonics
        :func:`stride_harmonics` of each stride.

    Returns
    -------
    float
        The correlation (0 when either signal has no step-harmonic power).
    """
    down = _down(vertical)
    axis = np.asarray(forward, dtype=float)
    axis = axis / np.linalg.norm(axis)
    items = list(harmonics)
    product = sum(axis @ h.lead @ (-down) for h in items)
    scale = np.sqrt(sum(axis @ h.even @ axis for h in items) * sum(down @ h.even_rate @ down for h in items)) / 2.0
    return float(product / scale) if scale > 0 else 0.0


# --------------------------------------------------------------------------- pooling


def _down(vertical) -> np.ndarray:
    down = checks.vectors(np.atleast_2d(np.asarray(vertical, dtype=float)), "vertical", min_samples=1)
    if down.shape != (1, 3) or not np.linalg.norm(down) > 0:
        raise InputError(f"vertical must be a finite non-zero 3-vector, got {vertical!r}")
    return down[0] / np.linalg.norm(down[0])


def _horizontal_basis(down: np.ndarray) -> np.ndarray:
    """(2, 3) orthonormal rows spanning the plane normal to ``down``, (e1, e2, down) right-handed."""
    seed = np.eye(3)[int(np.argmin(np.abs(down)))]
    e1 = seed - (seed @ down) * down
    e1 /= np.linalg.norm(e1)
    return np.vstack([e1, np.cross(down, e1)])


def _hint(right_axis) -> np.ndarray | None:
    if right_axis is None:
        return None
    hint = np.asarray(right_axis, dtype=float)
    if hint.shape != (3,) or not np.all(np.isfinite(hint)) or not np.linalg.norm(hint) > 0:
        raise InputError(f"right_axis must be a finite non-zero 3-vector, got {right_axis!r}")
    return hint


def _bound(angles: np.ndarray, n: int, confidence: float) -> float | None:
    if n < 2:
        return None
    return float(np.quantile(angles, confidence) * small_sample_factor(n, confidence))


def _draws(n: int, n_resamples: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.integers(0, n, size=(int(checks.positive(n_resamples, "n_resamples")), n))


def foot_forward(vertical, travels: Sequence[StrideTravel] | np.ndarray, *, right_axis=None,
                 n_resamples: int = DEFAULT_RESAMPLES, confidence: float = DEFAULT_CONFIDENCE,
                 seed: int = 0) -> TravelDirection:
    """The forward axis of a foot sensor: the circular mean of its strides' travel directions.

    Parameters
    ----------
    vertical
        ``i_z0`` (down, sensor frame), e.g. from quiet stance.
    travels
        :class:`StrideTravel` of each stride, or an (n, 3) array of their displacements.
    right_axis
        Optional 3-vector pointing roughly right: only *checked* (the sign comes from the
        travel); a hint more than :data:`analysis.method.calibration.MAX_HINT_ANGLE_DEG`
        from ``i_y0`` is said in ``sign_note``.
    n_resamples, confidence, seed
        Of the bootstrap over the strides (module notes).

    Returns
    -------
    TravelDirection
        ``sign_resolved`` is ``True``.

    Raises
    ------
    InputError
        No stride, a displacement along the vertical (no horizontal travel), bad vertical or hint.
    """
    down = _down(vertical)
    hint = _hint(right_axis)
    moves = np.asarray([t.displacement_m if isinstance(t, StrideTravel) else t for t in travels], dtype=float)
    if moves.ndim != 2 or moves.shape[1:] != (3,) or len(moves) == 0 or not np.all(np.isfinite(moves)):
        raise InputError("travels: give at least one StrideTravel (or finite 3-vector displacement)")
    basis = _horizontal_basis(down)
    planar = moves @ basis.T  # (n, 2)
    lengths = np.linalg.norm(planar, axis=1)
    if not np.all(lengths > 0):
        raise InputError(f"travels: strides {np.flatnonzero(~(lengths > 0)).tolist()} have no horizontal "
                         "displacement (normal to the vertical)")
    units = planar / lengths[:, None]
    mean = units.mean(axis=0)
    resultant = float(np.linalg.norm(mean))
    if not resultant > 0:
        raise InputError("travels: the strides' directions cancel (no mean direction)")
    forward = (mean / resultant) @ basis
    right = np.cross(down, forward)
    note = "resolved by the physics: the foot travels forward"
    if hint is not None and vector_angle_deg(right, hint) > MAX_HINT_ANGLE_DEG:
        note += (f"; the right_axis hint is {vector_angle_deg(right, hint):.1f} deg from i_y0 "
                 f"(more than {MAX_HINT_ANGLE_DEG:g}): check the hint or the mounting")
    n = len(units)
    angles = np.degrees(np.arctan2(units @ (basis @ right), units @ (basis @ forward)))
    resampled = units[_draws(n, n_resamples, seed)].mean(axis=1) @ basis  # (R, 3)
    bound = _bound(vector_angle_deg(resampled, forward), n, confidence)
    return TravelDirection(np.vstack([forward, right, down]), forward, METHOD_FOOT_TRAVEL, resultant, n, bound,
                           confidence, True, note, angles, "travel")


def _harmonic_axes(difference: np.ndarray, basis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(R, 3) the horizontal eigenvector of the largest eigenvalue of (R, 3, 3) ``E - O``; (R, 2) eigenvalues."""
    block = basis @ difference @ basis.T  # (R, 2, 2)
    values, vectors = np.linalg.eigh(block)
    return vectors[..., :, 1] @ basis, values


def trunk_forward(vertical, harmonics: Sequence[StrideHarmonics], *, right_axis=None, pendulum: bool = True,
                  n_resamples: int = DEFAULT_RESAMPLES, confidence: float = DEFAULT_CONFIDENCE,
                  seed: int = 0) -> TravelDirection:
    """The fore-aft axis of a trunk sensor: most even minus odd harmonic power (module notes).

    Parameters
    ----------
    vertical
        ``i_z0`` (down, sensor frame).
    harmonics
        :func:`stride_harmonics` of each stride.
    right_axis
        Optional 3-vector pointing roughly right: fixes the sign when within
        :data:`analysis.method.calibration.MAX_HINT_ANGLE_DEG` of ``+-i_y0``.
    pendulum
        Without a usable hint, sign the axis by :func:`pendulum_sign_score` (module notes)
        when its confidence reaches :data:`PENDULUM_MIN_CONFIDENCE`; ``False``: unresolved.
    n_resamples, confidence, seed
        Of the bootstrap over the strides (module notes).

    Returns
    -------
    TravelDirection
        ``sign_resolved`` with a usable hint or a confident pendulum score.

    Raises
    ------
    InputError
        No stride, bad vertical or hint.
    """
    down = _down(vertical)
    hint = _hint(right_axis)
    items = list(harmonics)
    if not items or not all(isinstance(h, StrideHarmonics) for h in items):
        raise InputError("harmonics: give at least one StrideHarmonics (stride_harmonics of a stride)")
    basis = _horizontal_basis(down)
    difference = np.stack([h.even - h.odd for h in items])  # (n, 3, 3)
    total = np.stack([h.even + h.odd for h in items]).sum(axis=0)
    axes, values = _harmonic_axes(difference.sum(axis=0)[None], basis)
    forward, values = axes[0] / np.linalg.norm(axes[0]), values[0]
    scale = float(np.trace(basis @ total @ basis.T))
    contrast = float((values[1] - values[0]) / scale) if scale > 0 else 0.0
    note = "unresolved: the stride harmonics give an axis, not its sign (no right_axis hint)"
    resolved = False
    if hint is not None:
        angle = vector_angle_deg(np.cross(down, forward), hint)
        if min(angle, 180.0 - angle) <= MAX_HINT_ANGLE_DEG:
            resolved, note = True, "right_axis hint"
            forward = forward if angle <= 90.0 else -forward
        else:
            note = (f"unresolved: right_axis {hint.tolist()} is {min(angle, 180.0 - angle):.1f} deg from the "
                    f"medial-lateral axis (at most {MAX_HINT_ANGLE_DEG:g})")
    score = pendulum_sign_score(forward, down, items)
    rule = "right_axis" if resolved else "none"
    if resolved:
        note += f" (the pendulum score {'agrees' if score > 0 else 'disagrees'}: {score:+.2f})"
    elif pendulum and abs(score) >= PENDULUM_MIN_CONFIDENCE:
        resolved, rule = True, "pendulum"
        note = f"pendulum sign rule (correlation {abs(score):.2f}, {len(items)} strides)"
        forward, score = (forward, score) if score > 0 else (-forward, -score)
    elif pendulum:
        note += f"; pendulum sign rule ambiguous (|correlation| {abs(score):.2f} < {PENDULUM_MIN_CONFIDENCE:g})"
    right = np.cross(down, forward)
    n = len(items)
    own = _harmonic_axes(difference, basis)[0]
    own *= np.where(own @ forward < 0, -1.0, 1.0)[:, None]
    angles = np.degrees(np.arctan2(own @ right, own @ forward))
    resampled = _harmonic_axes(difference[_draws(n, n_resamples, seed)].sum(axis=1), basis)[0]
    bound = _bound(vector_angle_deg(resampled, forward, sign_free=True), n, confidence)
    return TravelDirection(np.vstack([forward, right, down]), forward, METHOD_STRIDE_HARMONICS, contrast, n, bound,
                           confidence, resolved, note, angles, rule, score)
