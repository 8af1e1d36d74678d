"""Anatomical calibration from quiet stance and a sagittal-plane motion (paper eqs. 1-6).

The method (Kong et al. 2016, section 2.1), for one sensor {i}:

1. The vertical ``i_z0`` (body z, pointing down) from quiet stance (eq. 2).  The paper
   normalises the median of the accelerometer.  Accelerometers report *specific force*
   (a sensor at rest reads +9.81 m/s^2 pointing **up**), so here
   ``i_z0 = -median(a) / |median(a)|``: the sign of eq. 2 as printed is for a convention
   where gravity reads downwards.
2. The sagittal plane is the predominant plane of the accelerations of a motion
   performed mainly in it, found by PCA on the samples together with their
   origin-symmetric copies ``-a`` (Figure 2b).  The data set ``{a, -a}`` has zero mean,
   so its covariance is ``S / n`` with ``S = sum(a a^T)`` the *uncentred second moment*:
   the PCA is the eigen-decomposition of ``S``.  The normal ``n`` of the plane is the
   eigenvector of the smallest eigenvalue, and ``i_y0 ≈ ±n`` (eq. 3).
3. The sign of ``n`` is chosen so that it points to the subject's right, using a hint
   (the sensor axis that roughly points right), as the paper does.
4. ``i_x0 = n × i_z0`` (eq. 4), normalised, and ``i_y0 = i_z0 × i_x0`` (eq. 5).
5. ``0_i R`` has rows ``i_x0, i_y0, i_z0`` (eq. 1), and ``d_body = 0_i R @ d_sensor`` (eq. 6).

Because ``S`` is a sum over samples, a repetition reduces to a 3x3 matrix and a count
(:class:`MotionMoments`), and the calibration from any subset of repetitions is the
calibration of the sum of their moments.  This is what the convergence ("incremental",
"to last") and test-retest analyses need, and it touches each raw sample once.

Quality figures and the paper's three requirements
--------------------------------------------------
The paper requires a motion (1) at least 80 % in the sagittal plane, (2) at least 80 %
rotation about the medial-lateral axis (pitch) and (3) a range of motion over 30 degrees.
They are judged here as follows (documented operationalisations, not the paper's words):

* eigenvalues ``λ1 >= λ2 >= λ3`` of ``S / n`` in (m/s^2)^2.  For a pitch motion ``λ1`` is
  mostly the mean (gravity) direction, ``λ2`` the spread within the plane and ``λ3`` the
  spread out of it.
* ``planarity_ratio = λ3 / λ2`` (0 for a perfect plane, 1 when no plane is preferred).
* ``sagittal_fraction = λ2 / (λ2 + λ3)``: the share of the spread of the acceleration
  about its principal direction that lies in the fitted plane; requirement 1 is
  ``sagittal_fraction >= 0.8``.
* ``pitch_fraction = y0^T G y0 / trace(G)`` with ``G = sum(w w^T)`` the second moment of
  the angular velocity: the share of rotational energy about the medial-lateral axis;
  requirement 2 is ``pitch_fraction >= 0.8``.  Needs the gyroscope; ``None`` without it.
* ``range_of_motion_deg``: with a gyroscope and its sampling rate, the range (max - min)
  of the pitch angle ``y0 · ∫ω dt`` integrated within each repetition, median over the
  repetitions (exact for a hinge motion; gyro bias adds ``bias × duration``).  Without,
  the 2.5-97.5 percentile range of the inclination of the block-averaged specific-force
  direction within the fitted plane, which equals the pitch range only for slow motion
  (tangential and centripetal accelerations shrink or stretch it).
  ``range_of_motion_source`` says which.  Requirement 3 is ``> 30`` degrees.

What a repetition keeps (constant size, issue 13)
-------------------------------------------------
A repetition's :class:`MotionMoments` are sums (3x3 and 3x3x3 matrices, a 3-vector, counts) and,
for the range of motion, a few points.  The pitch range ``ptp(path @ y0)`` of a rotation path
along the fitted ``y0`` (not known when the repetition is reduced) is, for *every* direction,
decided by the vertices of the path's convex hull, so only the rows of the block-averaged path
on or within :data:`HULL_MARGIN` of its hull's boundary are kept (:func:`_hull_points`): the
ranges are those of the whole path to the last bit.  The accelerometer's block-averaged
directions are kept only for a repetition without a rotation path (no gyroscope or no sampling
rate), the only case that reads them.  On the default study that is about 90 of 224 path rows
and no direction per repetition.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, fields, replace

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from analysis import checks, faults
from analysis.errors import CalibrationError, InputError
from analysis.frames import STANDARD_GRAVITY_M_S2
from analysis.protocol import MIN_MOTION_SAMPLES, MIN_STATIC_SAMPLES

#: Requirement 1 of the paper: at least this share of the motion in the sagittal plane.
MIN_SAGITTAL_FRACTION = 0.8
#: Requirement 2 of the paper: at least this share of rotation about the medial-lateral axis.
MIN_PITCH_FRACTION = 0.8
#: Requirement 3 of the paper: range of motion over this many degrees.
MIN_RANGE_OF_MOTION_DEG = 30.0
#: The requirements by accuracy (issue 11): the loosest sagittal and pitch shares whose accepted
#: calibrations (the paper's estimator, every site and single test of the 20-subject simulated cohort)
#: have a mean error against the truth of at most 2 deg, ``analysis.study.accuracy.requirement_thresholds``
#: on ``results/accuracy/`` (``tests/study/test_accuracy_results.py`` checks they still follow from it;
#: the other estimators give 0.94-0.96 and 0.92-0.94).  No range of motion keeps that target (the
#: accepted mean stays above 3 deg at every threshold up to 90 deg), so the paper's is kept.
ACCURACY_SAGITTAL_FRACTION = 0.96
ACCURACY_PITCH_FRACTION = 0.94
#: The requirement sets a calibration can be judged by (:attr:`CalibrationOptions.requirements`):
#: ``(sagittal share, pitch share, range of motion in deg)``; a calibration meets them with the shares
#: at least these and the range above it.
REQUIREMENT_SETS: dict[str, tuple[float, float, float]] = {
    "paper": (MIN_SAGITTAL_FRACTION, MIN_PITCH_FRACTION, MIN_RANGE_OF_MOTION_DEG),
    "accuracy": (ACCURACY_SAGITTAL_FRACTION, ACCURACY_PITCH_FRACTION, MIN_RANGE_OF_MOTION_DEG),
}


def requirement_set(name: str) -> tuple[float, float, float]:
    """The thresholds ``(sagittal share, pitch share, range of motion in deg)`` of a requirement set.

    Parameters
    ----------
    name : str
        A key of :data:`REQUIREMENT_SETS` (``"paper"`` or ``"accuracy"``).

    Returns
    -------
    tuple of float
        Its thresholds.

    Raises
    ------
    InputError
        For another name.
    """
    if name not in REQUIREMENT_SETS:
        raise InputError(f"requirements must be one of {list(REQUIREMENT_SETS)}, got {name!r}")
    return REQUIREMENT_SETS[name]

#: The quiet-stance median must have a norm within this band (m/s^2), else it is not gravity.
STATIC_NORM_BAND_M_S2 = (0.5 * STANDARD_GRAVITY_M_S2, 1.5 * STANDARD_GRAVITY_M_S2)
#: Below this ratio λ2/λ1 the accelerations all point one way: there is no motion to fit a plane to.
MIN_IN_PLANE_SPREAD_RATIO = 1e-4
#: Above this planarity ratio λ3/λ2 no plane is preferred and the normal is undetermined.
MAX_PLANARITY_RATIO = 0.9
#: The plane normal must make at least this angle with the vertical (90 is ideal).
MIN_NORMAL_VERTICAL_ANGLE_DEG = 45.0
#: The right-axis hint must lie within this angle of the (unsigned) plane normal.
MAX_HINT_ANGLE_DEG = 60.0
#: Inclination directions kept per repetition for the range-of-motion figure.
MAX_DIRECTIONS_PER_REPETITION = 256
#: Percentiles of the in-plane inclination that define the range of motion.
RANGE_OF_MOTION_PERCENTILES = (2.5, 97.5)
#: A rotation path's rows within this share of its largest absolute coordinate of its convex hull's
#: boundary are kept (:func:`_hull_points`): 1e6 times the rounding of a projection, far below any motion.
HULL_MARGIN = 1e-9

STATIC_ESTIMATORS = ("median", "mean", "geometric_median")
#: Plane sources (issue 11; :class:`CalibrationOptions`): the paper's accelerometer plane (samples and
#: their negatives, eq. 3), the plane of the centred accelerations (Figure 2a), the gyroscope's
#: principal rotation axis, and both of the first and third weighted by their quality figures.
PLANE_SOURCES = ("acc", "acc_centred", "gyr", "combined")
#: How the repetitions (or strides, bouts) of one calibration are weighted in the plane fit: all alike
#: (the paper), or down-weighted where their motion leaves the fitted plane (:data:`ROBUST_CUTOFF`).
REPETITION_WEIGHTINGS = ("equal", "robust")
#: ``"robust"`` weighting: a repetition whose out-of-plane energy per sample is above this many times
#: the median of the repetitions' gets the weight ``ROBUST_CUTOFF * median / its energy`` (Huber's
#: weights on an energy).  Measured on the default study (:func:`analysis.study.accuracy.out_of_plane_spread`:
#: 347 calibrations of the paper's plane, 1735 repetitions, 2026-12-22): the middle half of the repetitions
#: lie within 0.75-1.31 times their calibration's median energy, 14 % above 2 times, 5 % above 4.8 times;
#: 2 leaves the middle spread alone and discounts the tail.
ROBUST_CUTOFF = 2.0
#: Iterations of the ``"robust"`` reweighting (it stops earlier when the normal no longer moves).
ROBUST_ITERATIONS = 20
#: A ratio (planarity, gyroscope axis) below this counts as this in the ``"combined"`` weights.
COMBINED_MIN_RATIO = 1e-6
#: Sign rules without a right-axis hint (see :func:`calibrate_from_moments`).
SIGN_RULES = ("forward_lean", "forward_swing")
#: Above this ratio λ2/λ1 of the gyroscope's second moment there is no dominant rotation axis.
MAX_GYR_AXIS_RATIO = 0.5


def _unit(vector: np.ndarray) -> np.ndarray:
    return vector / np.linalg.norm(vector)


def estimate_vertical(
    static_acc, *, estimator: str = "median", min_samples: int = MIN_STATIC_SAMPLES
) -> np.ndarray:
    """The body's down axis ``i_z0`` in the sensor frame from quiet stance (eq. 2).

    Parameters
    ----------
    static_acc
        (N, 3) specific force during quiet stance, sensor frame, m/s^2.
    estimator
        ``"median"`` (the paper's coordinate-wise median, the default), ``"mean"`` or
        ``"geometric_median"`` (the point minimising the sum of Euclidean distances,
        Weiszfeld's iteration).  The coordinate-wise median depends on the sensor's axes: it
        is not rotation-equivariant (rotating the data does not rotate the estimate exactly);
        the mean and the geometric median are, and the geometric median keeps the median's
        robustness to a few moving samples.
    min_samples
        Fewest samples accepted.

    Returns
    -------
    numpy.ndarray
        Unit vector (3,) pointing down, i.e. **opposite** to the static specific force.

    Raises
    ------
    CalibrationError
        Too few samples, NaNs, or a static reading whose norm is not that of gravity.
    """
    samples = checks.vectors(static_acc, "static_acc", min_samples=min_samples, error=CalibrationError)
    return _verticals(samples[None], estimator)[0]


def estimate_verticals(static_acc, *, estimator: str = "median", min_samples: int = MIN_STATIC_SAMPLES) -> np.ndarray:
    """:func:`estimate_vertical` of S sensors recorded together, at once: each row that of its sensor alone.

    Parameters
    ----------
    static_acc
        (S, N, 3) specific force during quiet stance, each sensor in its own frame, m/s^2.
    estimator, min_samples
        As :func:`estimate_vertical`.

    Returns
    -------
    numpy.ndarray
        (S, 3) unit vectors pointing down, bit for bit :func:`estimate_vertical` of each sensor.

    Raises
    ------
    CalibrationError
        As :func:`estimate_vertical`, for the first sensor it refuses (named ``static_acc[s]``).
    """
    samples = checks.vector_stacks(static_acc, "static_acc", min_samples=min_samples, error=CalibrationError)
    return _verticals(samples, estimator)


def _verticals(samples: np.ndarray, estimator: str) -> np.ndarray:
    """Eq. 2 on checked (S, N, 3) ``static_acc``: each centre negated and normalised, the norm band checked."""
    if estimator == "median":
        centres = np.median(samples, axis=1)  # exact: each sensor's own middle values
    elif estimator == "mean":
        centres = samples.mean(axis=1)
    elif estimator == "geometric_median":
        centres = np.stack([geometric_median(sensor) for sensor in samples])
    else:
        raise ValueError(f"estimator must be one of {STATIC_ESTIMATORS}, got {estimator!r}")
    norms = np.sqrt(np.vecdot(centres, centres))  # as numpy.linalg.norm of one vector rounds it
    low, high = STATIC_NORM_BAND_M_S2
    outside = np.flatnonzero(~((norms >= low) & (norms <= high)))
    if outside.size:
        number = int(outside[0])
        where = "static_acc" if samples.shape[0] == 1 else f"static_acc[{number}]"
        raise CalibrationError(
            f"{where}: the {estimator} specific force has norm {norms[number]:.3g} m/s^2, outside "
            f"[{low:.3g}, {high:.3g}]; not quiet stance in m/s^2 (wrong unit or moving?)"
        )
    return -centres / norms[:, None]


def geometric_median(samples: np.ndarray, *, tolerance: float = 1e-10, max_iterations: int = 200) -> np.ndarray:
    """Geometric median of (N, 3) points by Weiszfeld's iteration (vectorised over points).

    Starts from the mean; a point coinciding with the iterate is handled by the
    Vardi-Zhang modification (its weight is dropped and the step is damped).
    """
    points = np.asarray(samples, dtype=float)
    estimate = points.mean(axis=0)
    for _ in range(max_iterations):
        distances = np.linalg.norm(points - estimate, axis=1)
        coincident = distances < 1e-12
        weights = 1.0 / np.where(coincident, 1.0, distances)
        weights[coincident] = 0.0
        if weights.sum() == 0:
            return estimate
        target = (weights[:, None] * points).sum(axis=0) / weights.sum()
        if coincident.any():
            pull = np.linalg.norm((weights[:, None] * (points - estimate)).sum(axis=0))
            share = min(1.0, coincident.sum() / pull) if pull > 0 else 1.0
            target = (1.0 - share) * target + share * estimate
        step = np.linalg.norm(target - estimate)
        estimate = target
        if step <= tolerance * max(1.0, np.linalg.norm(estimate)):
            break
    return estimate


@dataclass(frozen=True)
class MotionMoments:
    """What one repetition (or a union of them) contributes to the plane fit.

    Sums over samples, so that ``a + b`` is the moments of the union of ``a`` and ``b``.

    Attributes
    ----------
    acc_second_moment
        ``sum(a a^T)`` over the accelerometer samples, (m/s^2)^2, shape (3, 3).
    n_samples
        Number of accelerometer samples summed.
    directions
        (K, 3) unit specific-force directions, block-averaged over the repetition (at most
        :data:`MAX_DIRECTIONS_PER_REPETITION` per repetition), from which the range of motion is
        judged where there is no rotation path.  :func:`reduce_repetition` keeps them only for a
        repetition without a rotation path (an empty (0, 3) array otherwise), so the directions
        of a union are those of its parts without one.
    gyr_second_moment
        ``sum(w w^T)`` over the gyroscope samples, (rad/s)^2, or ``None``.
    rotation_paths
        One (K, 3) array per repetition: rows of the block-averaged running integral ``∫ω dt``
        of the angular velocity (rad), from which the pitch range in the fitted plane is read
        (``ptp(path @ y0)``); empty without gyroscope and sampling rate.  Any rows that include
        the vertices of the whole path's convex hull give the same ranges: :func:`reduce_repetition`
        keeps those of :func:`_hull_points`.
    n_repetitions
        Number of repetitions summed.
    acc_sum
        ``sum(a)``, m/s^2 (the "forward lean" sign rule), or ``None``.
    gyr_third_moment
        ``sum(w ⊗ w ⊗ w)``, (3, 3, 3), (rad/s)^3 (the "forward swing" sign rule), or ``None``.
    """

    acc_second_moment: np.ndarray
    n_samples: int
    directions: np.ndarray
    gyr_second_moment: np.ndarray | None = None
    rotation_paths: tuple = ()
    n_repetitions: int = 1
    acc_sum: np.ndarray | None = None
    gyr_third_moment: np.ndarray | None = None

    def __add__(self, other: MotionMoments) -> MotionMoments:
        if not isinstance(other, MotionMoments):
            return NotImplemented
        if (self.gyr_second_moment is None) != (other.gyr_second_moment is None):
            gyr = None  # the union can only be judged where both parts had a gyroscope
        elif self.gyr_second_moment is None:
            gyr = None
        else:
            gyr = self.gyr_second_moment + other.gyr_second_moment
        return MotionMoments(
            acc_second_moment=self.acc_second_moment + other.acc_second_moment,
            n_samples=self.n_samples + other.n_samples,
            directions=_joined(self.directions, other.directions),
            gyr_second_moment=gyr,
            rotation_paths=(self.rotation_paths + other.rotation_paths) if gyr is not None else (),
            n_repetitions=self.n_repetitions + other.n_repetitions,
            acc_sum=_add_optional(self.acc_sum, other.acc_sum),
            gyr_third_moment=_add_optional(self.gyr_third_moment, other.gyr_third_moment) if gyr is not None else None,
        )

    def rotated(self, rotation: np.ndarray) -> MotionMoments:
        """Moments of the same data expressed in another frame, ``d' = rotation @ d``."""
        rotation = np.asarray(rotation, dtype=float)
        gyr = None
        if self.gyr_second_moment is not None:
            gyr = rotation @ self.gyr_second_moment @ rotation.T
        return MotionMoments(
            acc_second_moment=rotation @ self.acc_second_moment @ rotation.T,
            n_samples=self.n_samples,
            directions=self.directions @ rotation.T,
            gyr_second_moment=gyr,
            rotation_paths=tuple(path @ rotation.T for path in self.rotation_paths),
            n_repetitions=self.n_repetitions,
            acc_sum=None if self.acc_sum is None else rotation @ self.acc_sum,
            gyr_third_moment=None if self.gyr_third_moment is None else np.einsum(
                "ai,bj,ck,ijk->abc", rotation, rotation, rotation, self.gyr_third_moment),
        )


def _add_optional(a, b):
    return None if a is None or b is None else a + b


def _joined(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The rows of ``a`` then ``b``; one of them unchanged when the other has none (no copy)."""
    if b.shape[0] == 0:
        return a
    if a.shape[0] == 0:
        return b
    return np.concatenate([a, b])


def _block_means(samples: np.ndarray, max_blocks: int) -> np.ndarray:
    """Means of at most ``max_blocks`` equal consecutive blocks of samples, (..., M, 3) -> (..., K, 3)."""
    n_blocks = min(max_blocks, samples.shape[-2])
    block = samples.shape[-2] // n_blocks
    lead = samples.shape[:-2]
    return samples[..., : block * n_blocks, :].reshape(*lead, n_blocks, block, 3).mean(axis=-2)


def _hull_points(path: np.ndarray) -> np.ndarray:
    """The rows of a rotation path that decide its width along every direction.

    The width ``ptp(path @ y)`` of a point set along any direction ``y`` is attained at vertices
    of its convex hull.  Kept, in their order: every row within ``HULL_MARGIN * max|path|`` of
    the boundary of the hull (``scipy.spatial.ConvexHull``), its vertices included.  A dropped
    row lies at least that far inside, so for every unit ``y`` its projection, rounded to about
    ``1e-16 |row|``, is below the largest kept one (and above the smallest): ``ptp`` over the kept
    rows is ``ptp`` over all rows to the last bit, and so after any rotation of both (the hull of
    rotated points is the rotated hull, the margin rotation-invariant).  (numpy's matrix-vector
    product rounds a row alike in any array of two rows or more, measured; a hull keeps at least 4.)

    Every row is kept where no such hull exists: at most 4 rows, a non-finite path, or one that
    qhull finds flat (collinear or coplanar rows: the width across a flat set is its rounding
    noise, which only all of its rows give exactly).

    Parameters
    ----------
    path : numpy.ndarray
        (K, 3) points (a repetition's block-averaged ``∫ω dt``, rad).

    Returns
    -------
    numpy.ndarray
        (K', 3) rows of ``path``, ``K' <= K`` (``path`` itself when every row is kept).
    """
    if path.shape[0] <= 4 or not np.isfinite(path).all():
        return path
    try:
        hull = ConvexHull(path)
    except QhullError:
        return path
    keep = np.zeros(path.shape[0], dtype=bool)
    keep[hull.vertices] = True
    others = np.flatnonzero(~keep)
    # the other rows' signed distances to the facets' planes (qhull's unit outward normals), -margin or above:
    # on or near the boundary
    margin = HULL_MARGIN * float(np.abs(path).max())
    normals, offsets = hull.equations[:, :3], hull.equations[:, 3]
    keep[others] = (path[others] @ normals.T > -margin - offsets).any(axis=1)
    return path if keep.all() else path[keep]


#: The directions of a repetition with a rotation path (none; one shared read-only array).
_NO_DIRECTIONS = np.zeros((0, 3))
_NO_DIRECTIONS.setflags(write=False)

#: The distinct sums of the gyroscope's third moment: products ``w_i w_j`` with ``i <= j`` (6), each
#: times ``w_k`` (18; ``(w_i w_j) w_k`` and ``(w_j w_i) w_k`` are the same number), and where each of
#: the 27 entries ``(i, j, k)`` finds its sum.
_PAIRS = np.array([[0, 0], [0, 1], [0, 2], [1, 1], [1, 2], [2, 2]])
_PAIR_POSITION = {(int(i), int(j)): number for number, (i, j) in enumerate(_PAIRS)}
_THIRD_ENTRIES = np.array([3 * _PAIR_POSITION[min(i, j), max(i, j)] + k
                           for i in range(3) for j in range(3) for k in range(3)])


def _third_moment(samples: np.ndarray) -> np.ndarray:
    """``sum(w ⊗ w ⊗ w)`` of (..., M, 3) samples: ``numpy.einsum("ni,nj,nk->ijk", w, w, w)`` of each.

    Only the 18 distinct sums ``sum((w_i w_j) w_k)`` (``i <= j``) are formed, as one matrix
    product of the six pair products with the samples per sensor (a stack of sensors at once); the
    sums agree with ``einsum``'s to rounding (a few units in the last place relative to
    ``sum(|w|^3)``, ``tests/method/test_compact_moments.py``), not bit for bit: BLAS sums in
    another order.
    """
    lead = samples.shape[:-2]
    pairs = samples[..., _PAIRS[:, 0]] * samples[..., _PAIRS[:, 1]]  # (..., M, 6)
    sums = np.swapaxes(pairs, -1, -2) @ samples  # (..., 6, 3): row = pair, column = k
    return sums.reshape(*lead, 18)[..., _THIRD_ENTRIES].reshape(*lead, 3, 3, 3)


def reduce_repetition(
    motion_acc,
    motion_gyr=None,
    *,
    sampling_rate_hz: float | None = None,
    min_samples: int = 1,
    max_directions: int = MAX_DIRECTIONS_PER_REPETITION,
    compact: bool | str = "directions",
) -> MotionMoments:
    """Reduce the (already trimmed) samples of one repetition to :class:`MotionMoments`.

    With a rotation path, no accelerometer direction is kept (the range is judged from the path);
    with ``compact="hull"`` only the path's rows of :func:`_hull_points` (see the module notes).

    Parameters
    ----------
    motion_acc
        (M, 3) specific force, sensor frame, m/s^2.
    motion_gyr
        Optional (M', 3) angular velocity, sensor frame, rad/s, of the same repetition.
    sampling_rate_hz
        Sampling rate of ``motion_gyr``; with it, the pitch range is judged from the
        integrated angular velocity.
    min_samples
        Fewest samples accepted for this repetition (the total is checked at calibration).
    max_directions
        Most block averages (directions, rows of the rotation path) for the range-of-motion figure.
    compact
        ``"directions"`` (default): no direction beside a rotation path (half the state of
        before, no cost); ``"hull"`` (or ``True``): also only the path's convex-hull rows (a
        quarter of the path, the same ranges to the bit, but qhull makes the reduction about
        3x slower: 0.61 s against 1.99 s on the default study, AMD EPYC, 2026-12-22);
        ``"none"`` (or ``False``): every block average and direction, as before issue 13.

    Returns
    -------
    MotionMoments
        The repetition's moments.
    """
    mode = _compact_mode(compact)
    acc = checks.vectors(motion_acc, "motion_acc", min_samples=max(min_samples, 1), error=CalibrationError)
    gyr = None
    if motion_gyr is not None:
        gyr = checks.vectors(motion_gyr, "motion_gyr", min_samples=1, error=CalibrationError)
    return _reduce_stack(acc[None], None if gyr is None else gyr[None], sampling_rate_hz, max_directions, mode)[0]


def _compact_mode(compact: bool | str) -> str:
    mode = {True: "hull", False: "none"}.get(compact, compact) if isinstance(compact, bool) else compact
    if mode not in ("directions", "hull", "none"):
        raise CalibrationError(f"compact must be 'directions', 'hull', 'none' or a bool, got {compact!r}")
    return mode


def reduce_repetitions(
    motion_acc,
    motion_gyr=None,
    *,
    sampling_rate_hz: float | None = None,
    min_samples: int = 1,
    max_directions: int = MAX_DIRECTIONS_PER_REPETITION,
    compact: bool | str = "directions",
) -> list[MotionMoments]:
    """:func:`reduce_repetition` of several sensors with the same samples (one activity mask), at once.

    Each sensor's moments are those of :func:`reduce_repetition` on its own samples to the last
    bit (the same sums in the same order, on a stack: ``tests/method/test_reduce_stack.py``); the
    cost is a few array operations for the whole stack instead of per sensor.

    Parameters
    ----------
    motion_acc
        (S, M, 3) specific force of S sensors, each in its own sensor frame, m/s^2.
    motion_gyr
        Optional (S, M', 3) angular velocity of the same sensors, rad/s.
    sampling_rate_hz, min_samples, max_directions, compact
        As :func:`reduce_repetition`.

    Returns
    -------
    list of MotionMoments
        One per sensor, in stack order.

    Raises
    ------
    CalibrationError
        A stack of the wrong shape, or a sensor with too few or non-finite samples (the message
        names its position, ``motion_acc[s]``).
    """
    mode = _compact_mode(compact)
    acc = checks.vector_stacks(motion_acc, "motion_acc", min_samples=max(min_samples, 1), error=CalibrationError)
    gyr = None if motion_gyr is None else checks.vector_stacks(motion_gyr, "motion_gyr", error=CalibrationError)
    if gyr is not None and gyr.shape[0] != acc.shape[0]:
        raise CalibrationError(f"motion_gyr: {gyr.shape[0]} sensors, motion_acc has {acc.shape[0]}")
    return _reduce_stack(acc, gyr, sampling_rate_hz, max_directions, mode)


def _reduce_stack(acc: np.ndarray, gyr: np.ndarray | None, sampling_rate_hz: float | None, max_directions: int,
                  mode: str) -> list[MotionMoments]:
    """The moments of checked (S, M, 3) (and (S, M', 3)) stacks, one :class:`MotionMoments` per sensor."""
    n_sensors = acc.shape[0]
    gyr_moments = gyr_thirds = None
    paths: list[tuple] = [()] * n_sensors
    if gyr is not None:
        gyr_moments = np.swapaxes(gyr, 1, 2) @ gyr
        gyr_thirds = _third_moment(gyr)
        if sampling_rate_hz is not None:
            if not sampling_rate_hz > 0:
                raise CalibrationError(f"sampling_rate_hz must be positive, got {sampling_rate_hz}")
            blocks = _block_means(np.cumsum(gyr, axis=1) / sampling_rate_hz, max_directions)
            paths = [(_hull_points(path) if mode == "hull" else path,) for path in blocks]
    acc_moments = np.swapaxes(acc, 1, 2) @ acc
    acc_sums = acc.sum(axis=1)
    with_paths = sampling_rate_hz is not None and gyr is not None
    if with_paths and mode != "none":
        directions = [_NO_DIRECTIONS] * n_sensors
    else:
        means = _block_means(acc, max_directions)
        norms = np.linalg.norm(means, axis=2)
        directions = [mean[norm > 0] / norm[norm > 0, None] for mean, norm in zip(means, norms)]
    return [MotionMoments(
        acc_second_moment=acc_moments[s],
        n_samples=acc.shape[1],
        directions=directions[s],
        gyr_second_moment=None if gyr_moments is None else gyr_moments[s],
        rotation_paths=paths[s],
        acc_sum=acc_sums[s],
        gyr_third_moment=None if gyr_thirds is None else gyr_thirds[s],
    ) for s in range(n_sensors)]


def combine(moments: Iterable[MotionMoments]) -> MotionMoments:
    """Sum the moments of several repetitions (the calibration data set of a subset)."""
    moments = list(moments)
    if not moments:
        raise CalibrationError("no repetitions to combine")
    total = moments[0]
    for item in moments[1:]:
        total = total + item
    return total


def fit_plane(second_moment: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """PCA of origin-symmetric data from its second-moment matrix.

    Parameters
    ----------
    second_moment
        ``sum(a a^T)`` (or that divided by the count), shape (3, 3).

    Returns
    -------
    eigenvalues
        Shape (3,), descending.
    eigenvectors
        Shape (3, 3), column ``k`` belongs to ``eigenvalues[k]``; column 2 is the normal
        of the predominant plane.  Each column's sign is fixed so that its component of
        largest magnitude is positive (a deterministic but arbitrary choice).
    """
    values, vectors = np.linalg.eigh(np.asarray(second_moment, dtype=float))
    order = np.argsort(values)[::-1]
    values, vectors = values[order], vectors[:, order]
    pivots = vectors[np.argmax(np.abs(vectors), axis=0), np.arange(3)]
    vectors = vectors * np.where(pivots < 0, -1.0, 1.0)
    return np.clip(values, 0.0, None), vectors


@dataclass(frozen=True)
class Calibration:
    """A sensor-to-body calibration ``0_i R`` with the figures that say how far to trust it.

    Attributes
    ----------
    matrix
        ``0_i R``, shape (3, 3), rows ``i_x0, i_y0, i_z0`` (body axes in the sensor frame), so
        that ``d_body = matrix @ d_sensor`` (eq. 6).  Proper rotation.
    vertical
        ``i_z0``, the down axis in the sensor frame, from quiet stance.
    normal
        The plane normal ``n`` after sign resolution, before orthogonalisation (eq. 3).
    eigenvalues
        ``λ1 >= λ2 >= λ3`` of ``sum(a a^T) / n_samples``, (m/s^2)^2.
    planarity_ratio
        ``λ3 / λ2``.
    sagittal_fraction
        ``λ2 / (λ2 + λ3)``.
    normal_vertical_angle_deg
        Angle between the plane normal and the vertical before orthogonalisation (90 ideal).
    range_of_motion_deg
        Pitch range of the motion, degrees (see the module notes).
    range_of_motion_source
        ``"gyroscope"`` (integrated pitch) or ``"accelerometer"`` (inclination of the
        specific force, biased for fast motion).
    pitch_fraction
        Share of the gyroscope's energy about ``i_y0``; ``None`` without gyroscope data.
    n_samples, n_repetitions
        What went into the plane fit.
    sign_resolved
        ``True`` when a right-axis hint or a sign rule fixed the sign of ``i_y0``.
        ``False`` means the sign is the arbitrary one of :func:`fit_plane` and
        ``i_x0``/``i_y0`` may both be reversed.
    plane_source
        ``"acc"`` (the paper: normal of the accelerations' plane) or ``"gyr"`` (the
        gyroscope's principal rotation axis).
    sign_rule, sign_confidence
        What fixed the sign (``"right_axis"``, ``"forward_lean"``, ``"forward_swing"`` or
        ``"none"``) and, for the rules, how clearly (see :func:`calibrate_from_moments`).
    gyr_axis_ratio
        ``λ2/λ1`` of the gyroscope's second moment: near 0 for rotation about one axis.
    plane_agreement_deg
        Angle between the accelerometer plane's normal and the gyroscope's principal axis
        (0 when both agree that the motion is a rotation in the fitted plane).
    requirements
        Which thresholds the ``meets_*`` flags use (:data:`REQUIREMENT_SETS`): ``"paper"`` (80 %
        sagittal, 80 % pitch, 30 deg) or ``"accuracy"`` (those that keep the error under 2 deg
        on the simulated cohort, issue 11).
    meets_sagittal, meets_pitch, meets_range_of_motion
        The paper's three requirements; ``meets_pitch`` is ``None`` where the data do not
        allow judging it.
    """

    matrix: np.ndarray
    vertical: np.ndarray
    normal: np.ndarray
    eigenvalues: np.ndarray
    planarity_ratio: float
    sagittal_fraction: float
    normal_vertical_angle_deg: float
    range_of_motion_deg: float
    range_of_motion_source: str
    pitch_fraction: float | None
    n_samples: int
    n_repetitions: int
    sign_resolved: bool
    plane_source: str = "acc"
    sign_rule: str = "none"
    sign_confidence: float | None = None
    gyr_axis_ratio: float | None = None
    plane_agreement_deg: float | None = None
    requirements: str = "paper"
    meets_sagittal: bool = field(init=False)
    meets_pitch: bool | None = field(init=False)
    meets_range_of_motion: bool = field(init=False)

    def __post_init__(self) -> None:
        sagittal, pitch, range_deg = requirement_set(self.requirements)
        object.__setattr__(self, "meets_sagittal", bool(self.sagittal_fraction >= sagittal))
        object.__setattr__(
            self,
            "meets_pitch",
            None if self.pitch_fraction is None else bool(self.pitch_fraction >= pitch),
        )
        object.__setattr__(self, "meets_range_of_motion", bool(self.range_of_motion_deg > range_deg))

    @property
    def meets_requirements(self) -> bool:
        """All of the paper's requirements that the data allow judging are met."""
        flags = [self.meets_sagittal, self.meets_pitch, self.meets_range_of_motion]
        return all(flag for flag in flags if flag is not None)

    def apply(self, data) -> np.ndarray:
        """Rotate (N, 3) sensor-frame data (acc, gyro, magnetometer) into the body frame (eq. 6)."""
        array = np.asarray(data, dtype=float)
        if array.ndim != 2 or array.shape[1] != 3:
            raise ValueError(f"expected an (N, 3) array, got shape {array.shape}")
        return array @ self.matrix.T

    def quality(self) -> dict:
        """The quality figures as a flat dict (one table row)."""
        return {
            "eigenvalue_1": float(self.eigenvalues[0]),
            "eigenvalue_2": float(self.eigenvalues[1]),
            "eigenvalue_3": float(self.eigenvalues[2]),
            "planarity_ratio": self.planarity_ratio,
            "sagittal_fraction": self.sagittal_fraction,
            "normal_vertical_angle_deg": self.normal_vertical_angle_deg,
            "range_of_motion_deg": self.range_of_motion_deg,
            "range_of_motion_source": self.range_of_motion_source,
            "pitch_fraction": self.pitch_fraction,
            "n_samples": self.n_samples,
            "n_repetitions": self.n_repetitions,
            "sign_resolved": self.sign_resolved,
            "plane_source": self.plane_source,
            "sign_rule": self.sign_rule,
            "sign_confidence": self.sign_confidence,
            "gyr_axis_ratio": self.gyr_axis_ratio,
            "plane_agreement_deg": self.plane_agreement_deg,
            "meets_sagittal": self.meets_sagittal,
            "meets_pitch": self.meets_pitch,
            "meets_range_of_motion": self.meets_range_of_motion,
            "meets_requirements": self.meets_requirements,
        }


def _gyro_range_of_motion_deg(paths: tuple, y_axis: np.ndarray) -> float:
    """Median over repetitions of the range of the integrated pitch angle, degrees."""
    ranges = [np.ptp(path @ y_axis) for path in paths if path.shape[0] > 0]
    return float(np.degrees(np.median(ranges)))


def _range_of_motion_deg(directions: np.ndarray, normal: np.ndarray, vertical: np.ndarray) -> float:
    """Robust range of the inclination of ``directions`` about ``normal``, in degrees."""
    if directions.shape[0] < 2:
        return 0.0
    up = -vertical - np.dot(-vertical, normal) * normal  # "up" projected into the plane
    up = _unit(up)
    across = np.cross(normal, up)
    angles = np.arctan2(directions @ across, directions @ up)
    low, high = np.percentile(angles, RANGE_OF_MOTION_PERCENTILES)
    return float(np.degrees(high - low))


@dataclass(frozen=True)
class CalibrationOptions:
    """Every option of the calibration, in one place (the paper's method by default).

    Pass one to :func:`calibrate` or :func:`calibrate_from_moments` as ``options=``, or give
    any field as a keyword to those functions (it overrides the field of ``options``).

    Attributes
    ----------
    static_estimator : str
        Vertical from quiet stance: ``"median"`` (paper, eq. 2, coordinate-wise), ``"mean"``
        or ``"geometric_median"`` (rotation-equivariant), see :func:`estimate_vertical`.
    min_static_samples : int
        Fewest quiet-stance samples accepted.
    min_motion_samples : int
        Fewest motion samples accepted for the plane fit.
    plane_source : str
        Which estimate of the motion plane's normal (:data:`PLANE_SOURCES`):

        * ``"acc"`` (the paper, eq. 3): normal of the predominant plane of the accelerations and
          their negatives (the eigenvector of the smallest eigenvalue of ``sum(a a^T)``);
        * ``"acc_centred"``: the same of the accelerations minus their mean (the centred PCA of
          Figure 2a, which the paper argues against: it is here to be measured);
        * ``"gyr"``: the gyroscope's principal rotation axis (eigenvector of the largest
          eigenvalue of ``sum(w w^T)``), refused when there is no dominant axis (``λ2/λ1 >``
          :data:`MAX_GYR_AXIS_RATIO`), as gaitmap's ``PcaAlignment`` does on the foot;
        * ``"combined"``: the principal axis of ``w_acc n_acc n_acc^T + w_gyr n_gyr n_gyr^T``,
          each plane weighted by the inverse of its quality ratio (``1 / (λ3/λ2)`` of the
          accelerations, ``1 / (λ2/λ1)`` of the gyroscope, at least :data:`COMBINED_MIN_RATIO`);
          a plane its own rule refuses gets no weight, and the calibration is refused only when
          both are.

        Both planes' quality figures are reported either way; the eigenvalues, planarity and
        sagittal share are those of the accelerations' fit that was used (centred for
        ``"acc_centred"``).
    repetition_weighting : str
        ``"equal"`` (the paper: every repetition's samples summed alike) or ``"robust"``: the
        repetitions (strides, bouts: each :class:`MotionMoments` given) are reweighted
        iteratively, a repetition whose mean out-of-plane energy (``n^T S_k n / n_k`` of the
        accelerations; of the angular velocity off the axis for ``"gyr"``) is above
        :data:`ROBUST_CUTOFF` times the median getting ``ROBUST_CUTOFF * median / energy``.  With
        fewer than 3 repetitions it is ``"equal"``.
    sign_rule : str or None
        Without a ``right_axis`` hint, a rule that fixes the sign from the motion itself:

        * ``"forward_lean"``: the segment leans *forward* (bows, the trunk in sit-to-stand):
          the mean specific force then tilts *backward* in the segment frame, so
          ``mean(a) · x0 < 0``.  Confidence ``|mean(a) · x0| / |mean(a)|`` (the sine of the
          mean lean).
        * ``"forward_swing"``: the fastest rotations are forward swings (shanks and thighs in
          walking, the leg in a forward swing): the skewness of ``w · y0`` is positive
          (rotation about +y moves the distal end forward).  Confidence: the skewness, from
          the additive third moment.

        Below :data:`MIN_SIGN_CONFIDENCE` the sign is refused as ambiguous.
    require_requirements : bool
        Refuse (``CalibrationError``) a calibration that fails any of the requirements the data
        allow judging, instead of returning it flagged.
    requirements : str
        The thresholds of the three requirements (:data:`REQUIREMENT_SETS`): ``"paper"`` (the
        default, and the paper's tables) or ``"accuracy"`` (sagittal and pitch shares at least
        :data:`ACCURACY_SAGITTAL_FRACTION` and :data:`ACCURACY_PITCH_FRACTION`: the loosest that kept
        the mean error under 2 deg on the simulated cohort).
    """

    static_estimator: str = "median"
    min_static_samples: int = MIN_STATIC_SAMPLES
    min_motion_samples: int = MIN_MOTION_SAMPLES
    plane_source: str = "acc"
    sign_rule: str | None = None
    require_requirements: bool = False
    repetition_weighting: str = "equal"
    requirements: str = "paper"

    def __post_init__(self) -> None:
        if self.static_estimator not in STATIC_ESTIMATORS:
            raise InputError(f"static_estimator must be one of {STATIC_ESTIMATORS}, got {self.static_estimator!r}")
        if self.plane_source not in PLANE_SOURCES:
            raise InputError(f"plane_source must be one of {PLANE_SOURCES}, got {self.plane_source!r}")
        requirement_set(self.requirements)
        if self.repetition_weighting not in REPETITION_WEIGHTINGS:
            raise InputError(f"repetition_weighting must be one of {REPETITION_WEIGHTINGS}, "
                             f"got {self.repetition_weighting!r}")
        if self.sign_rule is not None and self.sign_rule not in SIGN_RULES:
            raise InputError(f"sign_rule must be one of {SIGN_RULES} or None, got {self.sign_rule!r}")
        checks.non_negative_int(self.min_static_samples, "min_static_samples")
        checks.non_negative_int(self.min_motion_samples, "min_motion_samples")

    @classmethod
    def resolve(cls, options: CalibrationOptions | None, overrides: dict) -> CalibrationOptions:
        """``options`` (default: the paper's) with the fields in ``overrides`` replaced.

        Parameters
        ----------
        options : CalibrationOptions or None
            The base options.
        overrides : dict
            Field names and values; an unknown name raises :class:`~analysis.errors.InputError`.

        Returns
        -------
        CalibrationOptions
            A new options object.
        """
        if options is not None and not isinstance(options, cls):
            raise InputError(f"options must be a {cls.__name__} or None, got {type(options).__name__}")
        base = cls() if options is None else options
        unknown = sorted(set(overrides) - {f.name for f in fields(cls)})
        if unknown:
            raise InputError(f"unknown calibration option(s) {unknown}; known: {[f.name for f in fields(cls)]}")
        return replace(base, **overrides) if overrides else base


def _unit_vertical(vertical) -> np.ndarray:
    try:
        array = np.asarray(vertical, dtype=float)
    except (TypeError, ValueError):
        array = np.zeros(0)
    if array.shape != (3,) or not np.all(np.isfinite(array)) or np.linalg.norm(array) == 0:
        raise CalibrationError(f"vertical must be a finite non-zero 3-vector, got {vertical!r}")
    return _unit(array)


@dataclass(frozen=True)
class _Plane:
    """The chosen plane normal and the figures of both candidate planes."""

    normal: np.ndarray
    eigenvalues: np.ndarray  # of the accelerations' second moment, descending
    acc_normal: np.ndarray
    gyr_ratio: float | None
    agreement_deg: float | None


def _acc_plane_problem(eigenvalues: np.ndarray) -> str | None:
    """Why the accelerations define no plane (too little motion, no predominant plane), or ``None``."""
    lam1, lam2, lam3 = eigenvalues
    if lam1 <= 0 or lam2 <= MIN_IN_PLANE_SPREAD_RATIO * lam1:
        return (f"motion: too little motion to define a plane (eigenvalue ratio λ2/λ1 = "
                f"{lam2 / lam1 if lam1 > 0 else 0.0:.2e} <= {MIN_IN_PLANE_SPREAD_RATIO:g})")
    if lam3 / lam2 > MAX_PLANARITY_RATIO:
        return (f"motion: no predominant plane (planarity ratio λ3/λ2 = {lam3 / lam2:.3f} > "
                f"{MAX_PLANARITY_RATIO}); the motion is not confined to a plane")
    return None


def _choose_plane(moments: MotionMoments, plane_source: str) -> _Plane:
    """Fit the planes (eq. 3 on the accelerations, the principal rotation axis) and pick or combine them."""
    second = moments.acc_second_moment / moments.n_samples
    if plane_source == "acc_centred":
        if moments.acc_sum is None:
            raise CalibrationError("plane_source 'acc_centred' needs the accelerometer sum (moments too old?)")
        mean = moments.acc_sum / moments.n_samples
        second = second - np.outer(mean, mean)
    eigenvalues, eigenvectors = fit_plane(second)
    acc_normal = eigenvectors[:, 2]
    gyr_axis = gyr_ratio = agreement = None
    if moments.gyr_second_moment is not None and np.trace(moments.gyr_second_moment) > 0:
        gyr_values, gyr_vectors = fit_plane(moments.gyr_second_moment / moments.n_samples)
        gyr_axis = gyr_vectors[:, 0]
        gyr_ratio = float(gyr_values[1] / gyr_values[0])
        agreement = float(np.degrees(np.arccos(min(1.0, abs(float(gyr_axis @ acc_normal))))))
    acc_problem = _acc_plane_problem(eigenvalues) if plane_source != "gyr" else None
    if gyr_axis is None:
        gyr_problem = f"motion: plane_source {plane_source!r} needs gyroscope data with some rotation"
    elif gyr_ratio > MAX_GYR_AXIS_RATIO:
        gyr_problem = f"motion: no dominant rotation axis (gyroscope λ2/λ1 = {gyr_ratio:.3f} > {MAX_GYR_AXIS_RATIO})"
    else:
        gyr_problem = None
    if plane_source in ("acc", "acc_centred"):
        if acc_problem:
            raise CalibrationError(acc_problem)
        normal = acc_normal
    elif plane_source == "gyr":
        if gyr_problem:
            raise CalibrationError(gyr_problem)
        normal = gyr_axis
    else:  # combined: each usable plane weighted by the inverse of its quality ratio
        if acc_problem and gyr_problem:
            raise CalibrationError(f"{acc_problem}; and {gyr_problem}")
        projector = np.zeros((3, 3))
        if not acc_problem:
            ratio = float(eigenvalues[2] / eigenvalues[1])
            projector += np.outer(acc_normal, acc_normal) / max(ratio, COMBINED_MIN_RATIO)
        if not gyr_problem:
            projector += np.outer(gyr_axis, gyr_axis) / max(gyr_ratio, COMBINED_MIN_RATIO)
        normal = fit_plane(projector)[1][:, 0]
    return _Plane(normal, eigenvalues, acc_normal, gyr_ratio, agreement)


def _out_of_plane_energy(parts: Sequence[MotionMoments], normal: np.ndarray, plane_source: str) -> np.ndarray:
    """Each part's mean energy off the fitted plane (or off the rotation axis for ``"gyr"``)."""
    if plane_source == "gyr":
        return np.array([(np.trace(p.gyr_second_moment) - normal @ p.gyr_second_moment @ normal) / p.n_samples
                         for p in parts])
    return np.array([normal @ p.acc_second_moment @ normal / p.n_samples for p in parts])


def _weighted(parts: Sequence[MotionMoments], weights: np.ndarray) -> MotionMoments:
    """The parts' moments summed with weights (the plane's data; the sample count stays the parts' total).

    Each part's sums are scaled so that the weighted sums keep the total sample count: the means
    (``sum / n``) of the result are the weighted means of the parts.
    """
    total = sum(p.n_samples for p in parts)
    scale = weights * total / float(np.dot(weights, [p.n_samples for p in parts]))
    with_gyr = all(p.gyr_second_moment is not None for p in parts)
    with_sum = all(p.acc_sum is not None for p in parts)
    return MotionMoments(
        acc_second_moment=sum(w * p.acc_second_moment for w, p in zip(scale, parts)),
        n_samples=total,
        directions=_NO_DIRECTIONS,  # not read by the plane fit
        gyr_second_moment=sum(w * p.gyr_second_moment for w, p in zip(scale, parts)) if with_gyr else None,
        acc_sum=sum(w * p.acc_sum for w, p in zip(scale, parts)) if with_sum else None,
    )


def _robust_plane(parts: Sequence[MotionMoments], total: MotionMoments, plane_source: str) -> tuple[_Plane, np.ndarray]:
    """The plane of :func:`_choose_plane` with the repetitions reweighted (``repetition_weighting="robust"``).

    Returns the plane and the final weights (one per part, 1 for the repetitions kept whole).
    """
    plane = _choose_plane(total, plane_source)
    weights = np.ones(len(parts))
    for _ in range(ROBUST_ITERATIONS):
        energy = _out_of_plane_energy(parts, plane.normal, plane_source)
        typical = float(np.median(energy))
        if not typical > 0:
            break
        new = np.minimum(1.0, ROBUST_CUTOFF * typical / np.maximum(energy, np.finfo(float).tiny))
        if np.array_equal(new, weights):
            break
        weights = new
        previous = plane.normal
        plane = _choose_plane(_weighted(parts, weights), plane_source)
        if abs(float(previous @ plane.normal)) >= 1.0 - 1e-15:
            break
    return plane, weights


def _normal_vertical_angle_deg(normal: np.ndarray, vertical: np.ndarray) -> float:
    """Angle between the plane normal and the vertical; refused below the minimum."""
    cos_vertical = float(np.clip(abs(np.dot(normal, vertical)), 0.0, 1.0))
    angle = float(np.degrees(np.arccos(cos_vertical)))
    if angle < MIN_NORMAL_VERTICAL_ANGLE_DEG:
        raise CalibrationError(
            f"motion: the plane normal is {angle:.1f} deg from the vertical "
            f"(at least {MIN_NORMAL_VERTICAL_ANGLE_DEG:g} needed, 90 ideal); the motion plane "
            "is not a vertical (sagittal) plane"
        )
    return angle


def _orient_by_hint(normal: np.ndarray, right_axis) -> np.ndarray:
    """The sign of eq. 3 from a right-axis hint (an axis such as ``"+y"`` or a 3-vector pointing roughly right)."""
    hint = checks.axis(right_axis, "right_axis", error=CalibrationError)
    cos_hint = float(np.dot(normal, _unit(hint)))
    hint_angle = float(np.degrees(np.arccos(min(abs(cos_hint), 1.0))))
    if hint_angle > MAX_HINT_ANGLE_DEG:
        raise CalibrationError(
            f"right_axis {right_axis if isinstance(right_axis, str) else hint.tolist()} is {hint_angle:.1f} deg "
            "from the plane normal "
            f"(at most {MAX_HINT_ANGLE_DEG:g} accepted); the sign of the medial-lateral "
            "axis is ambiguous"
        )
    return -normal if cos_hint < 0 else normal


def body_axes(normal, vertical) -> np.ndarray:
    """The calibration matrix from a plane normal and the vertical (eqs. 4, 5 and 1).

    Parameters
    ----------
    normal : array_like
        ``i_n``, the (signed) normal of the motion plane, pointing right, in the sensor frame.
    vertical : array_like
        ``i_z0``, the unit down axis in the sensor frame.

    Returns
    -------
    numpy.ndarray
        ``0_i R`` (3, 3), rows ``i_x0 = unit(i_n × i_z0)`` (eq. 4), ``i_y0 = i_z0 × i_x0``
        (eq. 5) and ``i_z0`` (eq. 1).
    """
    vertical = np.asarray(vertical, dtype=float)
    x_axis = _unit(np.cross(normal, vertical))  # eq. 4
    y_axis = np.cross(vertical, x_axis)  # eq. 5 (unit: vertical ⟂ x_axis, both unit)
    return np.vstack([x_axis, y_axis, vertical])  # eq. 1: rows i_x0, i_y0, i_z0


def _pitch_and_range(moments: MotionMoments, y_axis: np.ndarray, acc_normal: np.ndarray, vertical: np.ndarray):
    """Requirement figures 2 and 3: pitch share of the gyroscope energy and range of motion."""
    pitch_fraction = None
    if moments.gyr_second_moment is not None:
        total = float(np.trace(moments.gyr_second_moment))
        if total > 0:
            pitch_fraction = float(y_axis @ moments.gyr_second_moment @ y_axis / total)
    if moments.rotation_paths:
        return pitch_fraction, _gyro_range_of_motion_deg(moments.rotation_paths, y_axis), "gyroscope"
    return pitch_fraction, _range_of_motion_deg(moments.directions, acc_normal, vertical), "accelerometer"


def _refuse_unless_requirements(calibration: Calibration) -> None:
    if calibration.meets_requirements:
        return
    sagittal, pitch, range_deg = requirement_set(calibration.requirements)
    failed = [name for name, flag in ((f"{100 * sagittal:g} % sagittal", calibration.meets_sagittal),
                                      (f"{100 * pitch:g} % pitch", calibration.meets_pitch),
                                      (f"range of motion over {range_deg:g} deg", calibration.meets_range_of_motion))
              if flag is False]
    which = "the paper's requirements" if calibration.requirements == "paper" else \
        f"the {calibration.requirements!r} requirements"
    raise CalibrationError(
        f"motion: fails {which} (" + ", ".join(failed) + f"): sagittal fraction "
        f"{calibration.sagittal_fraction:.2f}, pitch fraction {calibration.pitch_fraction}, range of motion "
        f"{calibration.range_of_motion_deg:.1f} deg; not a sagittal-plane motion of this segment"
    )


def _check_finite_moments(moments: MotionMoments) -> None:
    """Refuse moments with infinite or NaN sums (samples beyond any IMU's range overflow them)."""
    parts = [("acc_second_moment", moments.acc_second_moment), ("gyr_second_moment", moments.gyr_second_moment),
             ("acc_sum", moments.acc_sum), ("gyr_third_moment", moments.gyr_third_moment)]
    # fast path (this runs for every subset of the convergence analyses): an overflow or NaN shows on
    # the diagonals, since |S_ij| <= sqrt(S_ii S_jj) for second moments and the largest component's
    # cube is on the third moment's diagonal
    total = moments.acc_second_moment.trace() + (0.0 if moments.acc_sum is None else moments.acc_sum.sum())
    if moments.gyr_second_moment is not None:
        total += moments.gyr_second_moment.trace()
    if moments.gyr_third_moment is not None:
        third = moments.gyr_third_moment
        total += abs(third[0, 0, 0]) + abs(third[1, 1, 1]) + abs(third[2, 2, 2])
    if np.isfinite(total):
        return
    bad = [name for name, value in parts if value is not None and not np.all(np.isfinite(value))]
    if bad:
        raise CalibrationError(
            f"motion: the moments' {', '.join(bad)} hold infinite or NaN values (samples far beyond any IMU's range "
            f"overflow them: |acc| over {faults.MAX_PHYSICAL_ACC_G:g} g or |gyr| over {faults.MAX_PHYSICAL_GYR_DPS:g} "
            "deg/s is not a measurement)"
        )


def calibrate_from_moments(
    vertical,
    moments: MotionMoments | Sequence[MotionMoments],
    *,
    right_axis=None,
    options: CalibrationOptions | None = None,
    **option_overrides,
) -> Calibration:
    """Calibration from a quiet-stance vertical and motion moments (eqs. 1, 3-5).

    The steps: fit the plane(s) and choose the normal (:attr:`CalibrationOptions.plane_source`),
    check it is far from the vertical, fix its sign (``right_axis`` hint, else
    :attr:`CalibrationOptions.sign_rule`, else unresolved), build the axes (eqs. 4, 5, 1), and
    judge the paper's three requirements.

    Parameters
    ----------
    vertical : array_like
        ``i_z0`` (down) in the sensor frame, e.g. from :func:`estimate_vertical`.
    moments : MotionMoments or sequence of MotionMoments
        The moments of one repetition, or a sequence of them to be combined.
    right_axis : array_like, optional
        3-vector in the sensor frame pointing roughly to the subject's right; it fixes the
        sign of ``i_y0``.  It must lie within :data:`MAX_HINT_ANGLE_DEG` of the plane normal
        (or its opposite).
    options : CalibrationOptions, optional
        The options (default: the paper's method).
    **option_overrides
        Any field of :class:`CalibrationOptions`, overriding ``options``.

    Returns
    -------
    Calibration
        The calibration with its quality figures.

    Raises
    ------
    CalibrationError
        Too few samples, no motion, no predominant plane, a plane normal near the
        vertical, an ambiguous right-axis hint or sign rule, no dominant rotation axis
        (gyroscope plane), or a failed requirement with ``require_requirements``.
    """
    opts = CalibrationOptions.resolve(options, option_overrides)
    vertical = _unit_vertical(vertical)
    if not isinstance(moments, MotionMoments):
        if isinstance(moments, (str, bytes)) or not isinstance(moments, Iterable):
            raise CalibrationError(f"moments must be MotionMoments or a sequence of them, got {type(moments).__name__}")
        moments = list(moments)
        wrong = [index for index, item in enumerate(moments) if not isinstance(item, MotionMoments)]
        if wrong:
            raise CalibrationError(
                f"moments[{wrong[0]}] is a {type(moments[wrong[0]]).__name__}, not MotionMoments "
                "(reduce each repetition with reduce_repetition)"
            )
        parts = moments
        moments = combine(moments)
    else:
        parts = [moments]
    _check_finite_moments(moments)
    if moments.n_samples < opts.min_motion_samples:
        raise CalibrationError(
            f"motion: {moments.n_samples} samples, fewer than the {opts.min_motion_samples} needed"
        )
    if opts.repetition_weighting == "robust" and len(parts) >= 3:
        plane, _weights = _robust_plane(parts, moments, opts.plane_source)
    else:
        plane = _choose_plane(moments, opts.plane_source)
    normal_vertical_angle = _normal_vertical_angle_deg(plane.normal, vertical)
    normal, confidence = plane.normal, None
    if right_axis is not None:
        normal, rule_used = _orient_by_hint(normal, right_axis), "right_axis"
    elif opts.sign_rule is not None:
        normal, confidence = _apply_sign_rule(opts.sign_rule, normal, vertical, moments)
        rule_used = opts.sign_rule
    else:
        rule_used = "none"
    matrix = body_axes(normal, vertical)
    pitch_fraction, rom_deg, rom_source = _pitch_and_range(moments, matrix[1], plane.acc_normal, vertical)
    lam1, lam2, lam3 = plane.eigenvalues
    calibration = Calibration(
        matrix=matrix,
        vertical=vertical,
        normal=normal,
        eigenvalues=plane.eigenvalues,
        planarity_ratio=float(lam3 / lam2) if lam2 > 0 else float("nan"),
        sagittal_fraction=float(lam2 / (lam2 + lam3)) if lam2 + lam3 > 0 else float("nan"),
        normal_vertical_angle_deg=normal_vertical_angle,
        range_of_motion_deg=rom_deg,
        range_of_motion_source=rom_source,
        pitch_fraction=pitch_fraction,
        n_samples=int(moments.n_samples),
        n_repetitions=int(moments.n_repetitions),
        sign_resolved=rule_used != "none",
        plane_source=opts.plane_source,
        sign_rule=rule_used,
        sign_confidence=confidence,
        gyr_axis_ratio=plane.gyr_ratio,
        plane_agreement_deg=plane.agreement_deg,
        requirements=opts.requirements,
    )
    if opts.require_requirements:
        _refuse_unless_requirements(calibration)
    return calibration


#: Below this confidence a sign rule refuses to decide (see :func:`calibrate_from_moments`).
MIN_SIGN_CONFIDENCE = {"forward_lean": 0.03, "forward_swing": 0.2}


def _apply_sign_rule(rule: str, normal: np.ndarray, vertical: np.ndarray, moments: MotionMoments):
    """Orient ``normal`` (the right axis) by a sign rule; returns it and the confidence."""
    if rule == "forward_lean":
        if moments.acc_sum is None:
            raise CalibrationError("sign rule 'forward_lean' needs the accelerometer sum (moments too old?)")
        mean = moments.acc_sum / moments.n_samples
        x_axis = _unit(np.cross(normal, vertical))
        lean = float(mean @ x_axis / np.linalg.norm(mean))
        confidence = abs(lean)
        if lean > 0:
            normal = -normal
    else:
        if moments.gyr_third_moment is None or moments.gyr_second_moment is None:
            raise CalibrationError("sign rule 'forward_swing' needs gyroscope data")
        n = moments.n_samples
        third = float(np.einsum("ijk,i,j,k->", moments.gyr_third_moment, normal, normal, normal)) / n
        second = float(normal @ moments.gyr_second_moment @ normal) / n
        skewness = third / second**1.5 if second > 0 else 0.0
        confidence = abs(skewness)
        if skewness < 0:
            normal = -normal
    if confidence < MIN_SIGN_CONFIDENCE[rule]:
        raise CalibrationError(
            f"sign rule {rule!r}: ambiguous (confidence {confidence:.3f} < {MIN_SIGN_CONFIDENCE[rule]}); "
            "give a right_axis hint"
        )
    return normal, float(confidence)


def _ndim(item) -> int | None:
    """``np.ndim`` of an item, ``None`` when it is not an array (ragged, not numeric)."""
    try:
        return int(np.ndim(item))
    except (TypeError, ValueError):
        return None


def _repetitions(data, name: str) -> list[tuple[str, np.ndarray]]:
    """``motion_acc`` or ``motion_gyr`` as ``(label, (M, 3) array)`` per repetition, validated.

    One (M, 3) array (or a list of M rows of 3 values) is one repetition; an (R, M, 3) array or a
    list or tuple of (M, 3) arrays holds R repetitions.  Each is checked (:func:`analysis.checks.vectors`:
    shape, numbers, finite) and named in messages: ``motion_acc`` alone, ``motion_acc[1]`` in a sequence.
    """
    if isinstance(data, (list, tuple)):
        if not data:
            raise CalibrationError(f"{name}: no repetitions given")
        dims = [_ndim(item) for item in data]
        if all(dim == 1 for dim in dims) or all(dim == 0 for dim in dims):  # rows of one repetition
            return [(name, checks.vectors(data, name, error=CalibrationError))]
        return [(f"{name}[{index}]", checks.vectors(item, f"{name}[{index}]", error=CalibrationError))
                for index, item in enumerate(data)]
    if _ndim(data) == 3:  # an (R, M, 3) array
        return [(f"{name}[{index}]", checks.vectors(item, f"{name}[{index}]", error=CalibrationError))
                for index, item in enumerate(data)]
    return [(name, checks.vectors(data, name, error=CalibrationError))]


def _fault_problems(static: np.ndarray, acc_reps: list, gyr_reps: list) -> list[str]:
    """The signal checks of :func:`analysis.faults.array_problems` on every input of :func:`calibrate`."""
    problems = faults.array_problems(static, None, "static_acc", "")
    for (acc_label, acc), gyr in zip(acc_reps, gyr_reps):
        gyr_label, gyr_array = gyr if gyr is not None else ("", None)
        problems += faults.array_problems(acc, gyr_array, acc_label, gyr_label)
    return problems


def calibrate(
    static_acc,
    motion_acc,
    *,
    right_axis=None,
    motion_gyr=None,
    sampling_rate_hz: float | None = None,
    options: CalibrationOptions | None = None,
    **option_overrides,
) -> Calibration:
    """Anatomical calibration of one sensor (the paper's method, eqs. 1-6).

    Parameters
    ----------
    static_acc
        (N, 3) specific force in the sensor frame during quiet stance, m/s^2.
    motion_acc
        (M, 3) specific force during the calibration motion, m/s^2, or the repetitions: a list or
        tuple of (M_k, 3) arrays or an (R, M, 3) array (already trimmed, see
        :mod:`analysis.method.segmentation`).
    right_axis
        Optional sensor axis that points roughly to the subject's right, as ``sensors.csv`` writes
        it (``"+y"``, ``"-z"``, ``"x"``) or as a 3-vector; it fixes the sign of the medial-lateral
        axis.
    motion_gyr
        Optional angular velocity (rad/s) with the structure of ``motion_acc`` (one array, or one
        (M'_k, 3) array per repetition), used to judge the pitch and range-of-motion requirements
        and in the signal checks.
    sampling_rate_hz
        Sampling rate of ``motion_gyr``; needed to judge the range of motion from it.
    options : CalibrationOptions, optional
        The options (default: the paper's method).
    **option_overrides
        Any field of :class:`CalibrationOptions` (``static_estimator``, ``plane_source``,
        ``sign_rule``, ``require_requirements``, ...), overriding ``options``.

    Returns
    -------
    Calibration
        ``matrix`` maps sensor-frame vectors to the body frame (x forward, y right, z down).

    Raises
    ------
    CalibrationError
        On invalid input, naming the argument and repetition (``motion_acc[1]``): not an (M, 3)
        array of finite numbers, rows of different lengths, ``motion_gyr`` with another number of
        repetitions than ``motion_acc``, a right axis that is neither an axis name nor a non-zero 3-vector, a
        sampling rate that is not a positive number; on the signal checks of
        :func:`analysis.faults.array_problems` ("before every calibration": magnitudes beyond any
        IMU, a stuck accelerometer or gyroscope, a flat-lined axis); and on degenerate data (see
        :func:`calibrate_from_moments`).
    InputError
        ``options`` that is not a :class:`CalibrationOptions`, or an unknown or invalid option.
    """
    opts = CalibrationOptions.resolve(options, option_overrides)
    if sampling_rate_hz is not None:
        sampling_rate_hz = checks.sampling_rate(sampling_rate_hz, error=CalibrationError)
    if right_axis is not None:
        checks.axis(right_axis, "right_axis", error=CalibrationError)  # before any work
    static = checks.vectors(static_acc, "static_acc", min_samples=opts.min_static_samples, error=CalibrationError)
    acc_reps = _repetitions(motion_acc, "motion_acc")
    if motion_gyr is None:
        gyr_reps = [None] * len(acc_reps)
    else:
        gyr_reps = _repetitions(motion_gyr, "motion_gyr")
        if len(gyr_reps) != len(acc_reps):
            raise CalibrationError(
                f"motion_gyr has {len(gyr_reps)} repetition(s), motion_acc {len(acc_reps)}: the gyroscope must "
                "have the accelerometer's structure (one array, or one per repetition)"
            )
    problems = _fault_problems(static, acc_reps, gyr_reps)
    if problems:
        raise CalibrationError("; ".join(problems))
    vertical = estimate_vertical(static, estimator=opts.static_estimator, min_samples=opts.min_static_samples)
    moments = [
        reduce_repetition(acc, None if gyr is None else gyr[1], sampling_rate_hz=sampling_rate_hz)
        for (_, acc), gyr in zip(acc_reps, gyr_reps)
    ]
    return calibrate_from_moments(vertical, moments, right_axis=right_axis, options=opts)
