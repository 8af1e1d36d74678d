"""Batched calibrations of many subsets of repetitions and their comparisons (eqs. 1-5, 11-16).

The per-call path (:class:`analysis.method.rotations.SubsetCalibrations`, one
:func:`analysis.method.calibration.calibrate_from_moments` per subset) computes every quality
figure of every subset; the comparisons of Objectives 3-5 need only the matrices.  Here the
same matrices come from stacks:

1. the accelerations' second moments and sample counts of one sensor's repetitions are
   stacked, (n_repetitions, 3, 3) and (n_repetitions,);
2. every subset's sum is formed at once, adding the repetitions in the order
   :func:`analysis.method.calibration.combine` adds them (sorted labels, left to right, one
   vectorised addition per position in the subset), so the sums are the per-call path's to
   the last bit;
3. one batched eigen-decomposition of the scaled sums (eq. 3, :func:`fit_planes`), the same
   refusals as :func:`~analysis.method.calibration.calibrate_from_moments` judged on stacks
   (:func:`plane_normals`), the sign from the right-axis hint, and the axes of eqs. 4, 5 and 1
   (:func:`body_axes_stack`);
4. eq. 14 on stacks (:func:`analysis.method.rotations.angle_between` broadcasts).

Only the paper's method is batched (``plane_source="acc"``, the right-axis hint or no sign,
the default :class:`~analysis.method.calibration.CalibrationOptions`); a calibration that the
batch finds refused is left to the per-call path, which raises the refusal with its message.
"""

from __future__ import annotations

import weakref
from collections.abc import Hashable, Iterable, Mapping, Sequence

import numpy as np

from analysis import checks
from analysis.errors import InputError
from analysis.method.calibration import (
    MAX_HINT_ANGLE_DEG,
    MAX_PLANARITY_RATIO,
    MIN_IN_PLANE_SPREAD_RATIO,
    MIN_NORMAL_VERTICAL_ANGLE_DEG,
    CalibrationError,
    CalibrationOptions,
    MotionMoments,
    _unit_vertical,
    calibrate_from_moments,
)
from analysis.method.rotations import (
    SubsetCalibrations,
    _subset_name,
    angle_between,
    incremental_pairs,
    retest_pairs,
    to_last_pairs,
)


def _norm(vectors: np.ndarray) -> np.ndarray:
    """Lengths of (..., 3) vectors, rounded as ``numpy.linalg.norm`` rounds one vector (``sqrt(x . x)``).

    ``numpy.vecdot`` sums as the BLAS dot of one vector does (``numpy.linalg.norm(..., axis=-1)``
    does not), so the batched path's axes equal the per-call path's to the last bit.
    """
    return np.sqrt(np.vecdot(vectors, vectors))


def subset_index(labels: Sequence[Hashable], subsets: Iterable[Iterable[Hashable]]) -> np.ndarray:
    """Positions of each subset's repetitions in ``labels``, sorted, padded with ``len(labels)``.

    Parameters
    ----------
    labels : sequence
        The repetition labels, sorted (a sensor's :attr:`SubsetCalibrations.labels`).
    subsets : iterable of iterable
        Subsets of ``labels`` (each non-empty, without repeats).

    Returns
    -------
    numpy.ndarray
        (n_subsets, largest subset) int positions, ascending within a row; a shorter subset is
        padded with ``len(labels)``, the position of a zero moment (:func:`subset_sums`).

    Raises
    ------
    CalibrationError
        A subset is empty, repeats a label or names one not in ``labels``.
    """
    position = {label: index for index, label in enumerate(labels)}
    rows = []
    for subset in subsets:
        subset = tuple(subset)
        unknown = [label for label in subset if label not in position]
        if unknown or not subset or len(set(subset)) != len(subset):
            raise CalibrationError(f"subset {subset}: empty, repeated or unknown repetitions {unknown} "
                                   f"(known: {list(labels)})")
        rows.append(sorted(position[label] for label in subset))
    width = max((len(row) for row in rows), default=0)
    index = np.full((len(rows), width), len(position), dtype=np.intp)
    for row_number, row in enumerate(rows):
        index[row_number, : len(row)] = row
    return index


def subset_sums(stack: np.ndarray, index: np.ndarray, *, axis: int = 0) -> np.ndarray:
    """Every subset's sum of per-repetition moments, in the order ``combine`` adds them.

    Parameters
    ----------
    stack : numpy.ndarray
        Additive moments of each repetition along ``axis`` (e.g. (n_repetitions, 3, 3), or
        (n_sensors, n_repetitions, 3, 3) with ``axis=1``).
    index : numpy.ndarray
        (n_subsets, width) positions from :func:`subset_index` (``n_repetitions`` pads).
    axis : int
        The repetitions' axis of ``stack``.

    Returns
    -------
    numpy.ndarray
        ``stack`` with the repetitions' axis replaced by the subsets': the sums, added left to
        right over the sorted positions (adding the padding's zero changes nothing), bit for bit
        the per-call path's sums.
    """
    stack = np.asarray(stack)
    index = np.asarray(index)
    if index.ndim != 2 or index.shape[1] == 0:
        raise CalibrationError(f"subset index must be (n_subsets, width >= 1), got shape {index.shape}")
    zero = np.zeros_like(np.take(stack, [0], axis=axis))
    padded = np.concatenate([stack, zero], axis=axis)
    total = np.take(padded, index[:, 0], axis=axis)
    for column in range(1, index.shape[1]):  # one vectorised addition per position in a subset
        total = total + np.take(padded, index[:, column], axis=axis)
    return total


def fit_planes(second_moments: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`analysis.method.calibration.fit_plane` on a stack: one batched ``eigh``.

    Parameters
    ----------
    second_moments : numpy.ndarray
        (..., 3, 3) symmetric second moments.

    Returns
    -------
    eigenvalues : numpy.ndarray
        (..., 3), descending, clipped at 0.
    eigenvectors : numpy.ndarray
        (..., 3, 3), column ``k`` for ``eigenvalues[..., k]`` (column 2: the plane normal),
        each column signed so that its component of largest magnitude is positive.
    """
    values, vectors = np.linalg.eigh(np.asarray(second_moments, dtype=float))
    order = np.argsort(values, axis=-1)[..., ::-1]
    values = np.take_along_axis(values, order, axis=-1)
    vectors = np.take_along_axis(vectors, order[..., None, :], axis=-1)
    pivot_rows = np.argmax(np.abs(vectors), axis=-2)
    pivots = np.take_along_axis(vectors, pivot_rows[..., None, :], axis=-2)[..., 0, :]
    vectors = vectors * np.where(pivots < 0, -1.0, 1.0)[..., None, :]
    return np.clip(values, 0.0, None), vectors


def plane_normals(acc_second_moments: np.ndarray, n_samples: np.ndarray, vertical: np.ndarray, *,
                  right_axis=None, min_motion_samples: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The signed plane normals of many calibrations and which ones the paper's method accepts.

    The refusals of :func:`analysis.method.calibration.calibrate_from_moments` (``plane_source
    ="acc"``): non-finite moments, fewer than ``min_motion_samples`` samples, too little motion
    (``λ2 <= MIN_IN_PLANE_SPREAD_RATIO λ1``), no predominant plane (``λ3/λ2 >``
    ``MAX_PLANARITY_RATIO``), a normal within ``MIN_NORMAL_VERTICAL_ANGLE_DEG`` of the vertical,
    a hint more than ``MAX_HINT_ANGLE_DEG`` from the normal.

    Parameters
    ----------
    acc_second_moments : numpy.ndarray
        (..., 3, 3) ``sum(a a^T)`` of each calibration, (m/s^2)^2.
    n_samples : numpy.ndarray
        (...) the samples summed.
    vertical : numpy.ndarray
        (..., 3) unit ``i_z0`` broadcastable to the calibrations.
    right_axis : array_like, optional
        (..., 3) right-axis hints broadcastable to the calibrations (an axis name such as ``"+y"``
        for all), or ``None``: the normal as fitted (sign unresolved).
    min_motion_samples : int, optional
        Default that of :class:`~analysis.method.calibration.CalibrationOptions`.

    Returns
    -------
    normal : numpy.ndarray
        (..., 3) unit normals, signed by the hint (pointing right).
    accepted : numpy.ndarray
        (...) bool: the per-call path would calibrate (where False, ``normal`` is meaningless).
    """
    if min_motion_samples is None:
        min_motion_samples = CalibrationOptions().min_motion_samples
    moments = np.asarray(acc_second_moments, dtype=float)
    counts = np.asarray(n_samples)
    finite = np.isfinite(moments).all(axis=(-2, -1))
    enough = counts >= min_motion_samples
    safe = np.where((finite & (counts > 0))[..., None, None], moments, np.eye(3))
    values, vectors = fit_planes(safe / np.where(counts > 0, counts, 1)[..., None, None])
    lam1, lam2, lam3 = values[..., 0], values[..., 1], values[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        spread = (lam1 > 0) & (lam2 > MIN_IN_PLANE_SPREAD_RATIO * lam1)
        planar = lam3 / lam2 <= MAX_PLANARITY_RATIO
    normal = vectors[..., :, 2]
    vertical = np.asarray(vertical, dtype=float)
    cos_vertical = np.clip(np.abs(np.vecdot(normal, vertical)), 0.0, 1.0)
    upright = np.degrees(np.arccos(cos_vertical)) >= MIN_NORMAL_VERTICAL_ANGLE_DEG
    accepted = finite & enough & spread & planar & upright
    if right_axis is not None:
        hint = right_axis if not isinstance(right_axis, str) else checks.axis(right_axis, "right_axis",
                                                                            error=CalibrationError)
        hint = np.asarray(hint, dtype=float)
        hint = hint / _norm(hint)[..., None]
        cos_hint = np.vecdot(normal, hint)
        hint_angle = np.degrees(np.arccos(np.minimum(np.abs(cos_hint), 1.0)))
        accepted &= hint_angle <= MAX_HINT_ANGLE_DEG
        normal = np.where((cos_hint < 0)[..., None], -normal, normal)
    return normal, accepted


def body_axes_stack(normal: np.ndarray, vertical: np.ndarray) -> np.ndarray:
    """:func:`analysis.method.calibration.body_axes` on stacks (eqs. 4, 5 and 1).

    Parameters
    ----------
    normal : numpy.ndarray
        (..., 3) signed plane normals (pointing right), sensor frame.
    vertical : numpy.ndarray
        (..., 3) unit ``i_z0`` (down), broadcastable to ``normal``.

    Returns
    -------
    numpy.ndarray
        (..., 3, 3) ``0_i R``: rows ``i_x0 = unit(i_n × i_z0)``, ``i_y0 = i_z0 × i_x0``, ``i_z0``.
    """
    normal = np.asarray(normal, dtype=float)
    vertical = np.broadcast_to(np.asarray(vertical, dtype=float), normal.shape)
    cross = np.cross(normal, vertical)
    x_axis = cross / _norm(cross)[..., None]  # eq. 4
    y_axis = np.cross(vertical, x_axis)  # eq. 5
    return np.stack([x_axis, y_axis, vertical], axis=-2)  # eq. 1


def stack_moments(moments: Mapping[Hashable, MotionMoments],
                  labels: Sequence[Hashable]) -> tuple[np.ndarray, np.ndarray, bool]:
    """One sensor's per-repetition moments as stacks, in the order of ``labels``.

    Parameters
    ----------
    moments : mapping
        Repetition label -> :class:`~analysis.method.calibration.MotionMoments`.
    labels : sequence
        The labels, sorted.

    Returns
    -------
    acc : numpy.ndarray
        (n, 3, 3) ``sum(a a^T)`` per repetition.
    counts : numpy.ndarray
        (n,) int samples per repetition.
    finite : bool
        Every summed part of every repetition (second moments, sums, third moment) is finite and
        stays so summed over all repetitions; otherwise only the per-call path can say which
        part overflowed.
    """
    acc, counts, finite = _stack_sensors_moments([moments], labels)
    return acc[0], counts[0], bool(finite[0])


#: The additive parts of :class:`MotionMoments` whose sums over the repetitions must stay finite.
_SUMMED_PARTS = ("acc_second_moment", "gyr_second_moment", "acc_sum", "gyr_third_moment")


def _stack_sensors_moments(moments: Sequence[Mapping[Hashable, MotionMoments]],
                           labels: Sequence[Hashable]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`stack_moments` of S sensors with the same labels: (S, n, 3, 3), (S, n) and (S,) finite."""
    items = [[sensor[label] for label in labels] for sensor in moments]
    acc = np.array([[item.acc_second_moment for item in row] for row in items], dtype=float).reshape(
        len(items), len(labels), 3, 3)
    counts = np.array([[item.n_samples for item in row] for row in items], dtype=np.int64).reshape(
        len(items), len(labels))
    finite = np.ones(len(items), dtype=bool)
    with np.errstate(over="ignore", invalid="ignore"):  # an overflowing sum is what is looked for
        for name in _SUMMED_PARTS:
            finite &= _finite_sums([[getattr(item, name) for item in row] for row in items])
    return acc, counts, finite


def _finite_sums(parts: list[list]) -> np.ndarray:
    """Per sensor (a row of per-repetition arrays or ``None``): the sum of ``|part|`` over its repetitions is finite."""
    if all(part is not None for row in parts for part in row):  # one stack of every sensor's parts
        if not parts or not parts[0]:
            return np.ones(len(parts), dtype=bool)
        total = np.abs(np.array(parts, dtype=float)).sum(axis=1)
        return np.isfinite(total.reshape(len(parts), -1)).all(axis=1)
    finite = np.ones(len(parts), dtype=bool)
    for number, row in enumerate(parts):  # some repetitions lack the part (e.g. no gyroscope)
        present = [part for part in row if part is not None]
        if present and not np.isfinite(np.abs(np.stack(present)).sum(axis=0)).all():
            finite[number] = False
    return finite


def _default_path(sensor: SubsetCalibrations) -> bool:
    return sensor._calibrate is calibrate_from_moments


class _Solved:
    """The matrices of some subsets for a stack of sensors, solved together (one batched ``eigh``)."""

    __slots__ = ("column", "matrices", "accepted")

    def __init__(self, column: dict, matrices: np.ndarray, accepted: np.ndarray):
        self.column = column  # subset (tuple of positions) -> its column in the arrays
        self.matrices = matrices  # (S, K, 3, 3)
        self.accepted = accepted  # (S, K)


class _SensorStack:
    """One sensor's stacks (its vertical, hint, moments) and the latest subsets solved with it."""

    __slots__ = ("vertical", "hint", "acc", "counts", "judged", "solved", "row")

    def __init__(self, vertical, hint, acc, counts, judged):
        self.vertical, self.hint, self.acc, self.counts, self.judged = vertical, hint, acc, counts, judged
        self.solved: _Solved | None = None
        self.row = -1  # this sensor's row in ``solved``


#: Each sensor's stacks, computed once per :class:`SubsetCalibrations` (whose moments never change).
_STACKS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _stacked(sensors: Sequence[SubsetCalibrations], labels: Sequence[Hashable]) -> list[_SensorStack]:
    """The stacks of sensors sharing ``labels``; placeholders where the batch does not judge.

    The sensors not seen before are stacked together (one array per part for all of them).
    """
    new = [sensor for sensor in dict.fromkeys(sensors) if sensor not in _STACKS]
    judged = []
    for sensor in new:
        vertical, hint = np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 0.0])
        checked = _vertical_and_hint(sensor) if _default_path(sensor) and sensor.right_axis is not None else None
        if checked is not None:
            vertical, hint = checked
            judged.append(sensor)
        _STACKS[sensor] = _SensorStack(vertical, hint, np.zeros((len(labels), 3, 3)),
                                       np.zeros(len(labels), dtype=np.int64), False)
    if judged:
        acc, counts, finite = _stack_sensors_moments([sensor.moments for sensor in judged], labels)
        for number, sensor in enumerate(judged):
            entry = _STACKS[sensor]
            entry.acc, entry.counts, entry.judged = acc[number], counts[number], bool(finite[number])
    return [_STACKS[sensor] for sensor in sensors]


def _vertical_and_hint(sensor: SubsetCalibrations) -> tuple[np.ndarray, np.ndarray] | None:
    """The sensor's unit vertical and hint as the per-call path takes them, or ``None`` where it refuses them."""
    try:
        return (_unit_vertical(sensor.vertical), checks.axis(sensor.right_axis, "right_axis", error=CalibrationError))
    except CalibrationError:
        return None


def _cached(entries: list[_SensorStack], keys: list[tuple]) -> tuple[np.ndarray, np.ndarray] | None:
    """The subsets' matrices of these sensors if they were solved together before (consecutive rows)."""
    solved, first = entries[0].solved, entries[0].row
    if solved is None:
        return None
    if any(entry.solved is not solved or entry.row != first + number for number, entry in enumerate(entries)):
        return None
    try:
        columns = [solved.column[key] for key in keys]
    except KeyError:
        return None
    rows = slice(first, first + len(entries))
    return solved.matrices[rows][:, columns], solved.accepted[rows][:, columns]


def sensor_subset_matrices(sensors: Sequence[SubsetCalibrations],
                           subsets: Sequence[Iterable[Hashable]]) -> tuple[np.ndarray, np.ndarray]:
    """The calibration matrices of many sensors with the same repetition labels, from many subsets.

    One stack of sums, one batched eigen-decomposition and one set of axes for every (sensor,
    subset); equal to the per-call path (``sensor(subset).matrix``) to the last bit.  The
    latest subsets solved for a stack of sensors are kept with them: asking the same sensors
    again for some of those subsets (Objectives 3-5 share most of theirs) takes them from there.

    Parameters
    ----------
    sensors : sequence of SubsetCalibrations
        Sensors (their vertical, moments and right-axis hint) sharing ``labels``.
    subsets : sequence of iterable
        Subsets of those labels.

    Returns
    -------
    matrices : numpy.ndarray
        (n_sensors, n_subsets, 3, 3) ``0_i R``.
    accepted : numpy.ndarray
        (n_sensors, n_subsets) bool: the per-call path calibrates it with these numbers.  False
        also for every subset of a sensor the batch does not judge (a custom ``calibrate``, an
        invalid vertical or hint, non-finite moments): ask the per-call path for those.

    Raises
    ------
    CalibrationError
        The sensors' labels differ, or a subset is not one of them.
    """
    if not sensors:
        return np.zeros((0, len(subsets), 3, 3)), np.zeros((0, len(subsets)), dtype=bool)
    labels = sensors[0].labels
    if any(sensor.labels != labels for sensor in sensors):
        raise CalibrationError(f"sensors with different repetitions cannot be stacked (first: {list(labels)})")
    index = subset_index(labels, subsets)
    keys = [tuple(int(position) for position in row if position < len(labels)) for row in index]
    entries = _stacked(sensors, labels)
    if (found := _cached(entries, keys)) is not None:
        return found
    verticals = np.stack([entry.vertical for entry in entries])
    hints = np.stack([entry.hint for entry in entries])
    acc = np.stack([entry.acc for entry in entries])
    counts = np.stack([entry.counts for entry in entries])
    judged = np.array([entry.judged for entry in entries])
    normal, accepted = plane_normals(subset_sums(acc, index, axis=1), subset_sums(counts, index, axis=1),
                                     verticals[:, None, :], right_axis=hints[:, None, :])
    matrices = body_axes_stack(normal, verticals[:, None, :])
    accepted = accepted & judged[:, None]
    if len(set(map(id, entries))) == len(entries):  # kept for the next request (a sensor listed twice: not kept)
        solved = _Solved({key: column for column, key in enumerate(keys)}, matrices.copy(), accepted.copy())
        for row, entry in enumerate(entries):
            entry.solved, entry.row = solved, row
    return matrices, accepted


def subset_matrices(vertical, moments: Mapping[Hashable, MotionMoments], subsets: Sequence[Iterable[Hashable]], *,
                    right_axis) -> tuple[np.ndarray, np.ndarray]:
    """The calibration matrices of one sensor from many subsets of its repetitions.

    Parameters
    ----------
    vertical : array_like
        ``i_z0`` from quiet stance (normalised as the per-call path does).
    moments : mapping
        Repetition label -> :class:`~analysis.method.calibration.MotionMoments`.
    subsets : sequence of iterable
        Subsets of the labels.
    right_axis : array_like or str
        The sensor's right-axis hint.

    Returns
    -------
    matrices : numpy.ndarray
        (n_subsets, 3, 3) ``0_i R`` of each subset, equal to
        ``calibrate_from_moments(vertical, [moments[l] for l in subset], right_axis=right_axis).matrix``.
    accepted : numpy.ndarray
        (n_subsets,) bool: the per-call path calibrates that subset (else it raises
        ``CalibrationError``, or the batch cannot judge it; the matrix is then meaningless).
    """
    sensor = SubsetCalibrations(vertical, moments, right_axis=right_axis)
    matrices, accepted = sensor_subset_matrices([sensor], subsets)
    return matrices[0], accepted[0]


#: The pairs each comparison of :mod:`analysis.method.rotations` makes, by kind.
COMPARISON_KINDS = ("incremental", "to_last", "retest")


def comparison_plan(labels: Sequence[Hashable], kind: str, k: int = 3) -> tuple[list, np.ndarray, dict]:
    """The subsets one comparison needs and its pairs, as :mod:`analysis.method.rotations` makes them.

    Parameters
    ----------
    labels : sequence
        A sensor's sorted repetition labels.
    kind : str
        ``"incremental"`` (eq. 11, angle of ``R(superset) R(subset)^T``), ``"to_last"`` (eq. 13,
        ``R(all) R(subset)^T``) or ``"retest"`` (eq. 15, ``R(a) R(b)^T`` of ``k``-subsets).
    k : int
        Subset size of ``"retest"``.

    Returns
    -------
    subsets : list of tuple
        The distinct subsets to calibrate; the first is the full set.
    pairs : numpy.ndarray
        (n_pairs, 2) positions in ``subsets``: ``(a, b)`` compared as ``angle_between(R_a, R_b)``.
    columns : dict
        The comparison's own columns (those of :func:`~analysis.method.rotations.incremental_angles`
        and the others, without ``angle_deg``), one value per pair.
    """
    labels = tuple(sorted(labels))
    if kind == "incremental":
        pairs = [(superset, subset) for subset, superset, _ in incremental_pairs(labels)]
        columns = {"k": [len(subset) for subset, _, _ in incremental_pairs(labels)],
                   "subset": [_subset_name(subset) for subset, _, _ in incremental_pairs(labels)],
                   "superset": [_subset_name(superset) for _, superset, _ in incremental_pairs(labels)],
                   "added": [added for _, _, added in incremental_pairs(labels)]}
    elif kind == "to_last":
        pairs = [(full, subset) for subset, full in to_last_pairs(labels)]
        columns = {"k": [len(subset) for _, subset in pairs], "subset": [_subset_name(subset) for _, subset in pairs]}
    elif kind == "retest":
        pairs = retest_pairs(labels, k)
        columns = {"subset_a": [_subset_name(a) for a, _ in pairs], "subset_b": [_subset_name(b) for _, b in pairs],
                   "shared": [len(set(a) & set(b)) for a, b in pairs]}
    else:
        raise InputError(f"kind must be one of {list(COMPARISON_KINDS)}, got {kind!r}")
    subsets = list(dict.fromkeys([labels, *(subset for pair in pairs for subset in pair)]))
    position = {subset: number for number, subset in enumerate(subsets)}
    pair_index = np.array([[position[a], position[b]] for a, b in pairs], dtype=np.intp).reshape(-1, 2)
    return subsets, pair_index, columns


def comparison_angles(sensors: Sequence[SubsetCalibrations], kind: str,
                      k: int = 3) -> tuple[dict, np.ndarray, np.ndarray]:
    """One comparison of many sensors with the same repetition labels, batched.

    Parameters
    ----------
    sensors : sequence of SubsetCalibrations
        Sensors sharing their repetition labels.
    kind : str
        As :func:`comparison_plan`.
    k : int
        Subset size of ``"retest"``.

    Returns
    -------
    columns : dict
        The comparison's own columns, one value per pair (the same for every sensor).
    angles : numpy.ndarray
        (n_sensors, n_pairs) eq. 14 angles in degrees, bit for bit those of
        :func:`~analysis.method.rotations.incremental_angles` (or ``to_last_angles``,
        ``retest_angles``) on each sensor.
    accepted : numpy.ndarray
        (n_sensors,) bool: every subset of the sensor (the full set included) is calibrated; where
        False the angles are meaningless and the per-call function gives the result or the refusal.
    """
    if not sensors:
        raise InputError("comparison_angles: no sensors")
    subsets, pairs, columns = comparison_plan(sensors[0].labels, kind, k)
    matrices, accepted = sensor_subset_matrices(sensors, subsets)
    angles = angle_between(matrices[:, pairs[:, 0]], matrices[:, pairs[:, 1]])
    return columns, np.asarray(angles, dtype=float).reshape(len(sensors), len(pairs)), accepted.all(axis=1)


__all__ = [
    "COMPARISON_KINDS",
    "body_axes_stack",
    "comparison_angles",
    "comparison_plan",
    "fit_planes",
    "plane_normals",
    "stack_moments",
    "subset_index",
    "sensor_subset_matrices",
    "subset_matrices",
    "subset_sums",
]
