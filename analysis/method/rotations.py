"""Comparisons between calibrations (paper eqs. 11-16).

Every comparison is the angle of the axis-angle representation (eq. 14) of
``Re = Ra Rb^-1`` for two calibration matrices.  Since both matrices share the vertical
from quiet stance, ``Re`` is a rotation about the vertical for calibrations of one sensor.

Subsets of repetitions are tuples of repetition labels (e.g. ``(1, 3, 4)``), sorted.  The
calibration of a subset is the calibration of the sum of its repetitions' moments
(:mod:`analysis.method.calibration`), so each comparison costs a few 3x3 eigen-decompositions
and never touches raw samples again.  :class:`SubsetCalibrations` computes each subset's
calibration once and the comparison functions read from it:

* :func:`incremental_angles` — eqs. 11-12: ``A_k`` vs ``A_k ∪ {a}`` (Figure 9);
* :func:`to_last_angles` — eq. 13 generalised: every subset of size ``k < n`` vs all ``n``
  (Figure 10; the paper's eq. 13 is the ``k = 1`` case);
* :func:`retest_angles` — eq. 15: every unordered pair of distinct ``k``-subsets
  (Table 9 uses ``k = 3`` of 5, i.e. 45 pairs);
* :func:`cross_test_angles` — eq. 16: calibrations from different extraction tests.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Iterable, Mapping
from itertools import combinations

import numpy as np
import pandas as pd

from analysis.method.calibration import Calibration, CalibrationError, MotionMoments, calibrate_from_moments

Subset = tuple


def rotation_angle_deg(rotation) -> np.ndarray | float:
    """Angle of the axis-angle representation of rotation matrices, in degrees.

    Computed as ``atan2(|v|, (trace - 1) / 2)`` with ``v`` the axial vector of the
    antisymmetric part, which is accurate to rounding near 0 and near 180 degrees (unlike
    ``arccos`` of the trace alone).

    Parameters
    ----------
    rotation
        (3, 3) or (..., 3, 3) rotation matrices.
    """
    r = np.asarray(rotation, dtype=float)
    if r.shape[-2:] != (3, 3):
        raise ValueError(f"expected (..., 3, 3) matrices, got shape {r.shape}")
    cos_part = (np.trace(r, axis1=-2, axis2=-1) - 1.0) / 2.0
    axial = np.stack(
        [r[..., 2, 1] - r[..., 1, 2], r[..., 0, 2] - r[..., 2, 0], r[..., 1, 0] - r[..., 0, 1]],
        axis=-1,
    )
    sin_part = np.linalg.norm(axial, axis=-1) / 2.0
    angle = np.degrees(np.arctan2(sin_part, cos_part))
    return float(angle) if np.ndim(angle) == 0 else angle


def angle_between(ra, rb) -> np.ndarray | float:
    """Angle in degrees between rotations: the axis-angle angle of ``Ra Rb^-1`` (eq. 14).

    Parameters
    ----------
    ra, rb
        (3, 3) rotation matrices or broadcastable stacks (..., 3, 3).  ``Rb^-1 = Rb^T``.
    """
    ra = np.asarray(ra, dtype=float)
    rb = np.asarray(rb, dtype=float)
    return rotation_angle_deg(ra @ np.swapaxes(rb, -1, -2))


def vector_angle_deg(a, b, *, sign_free: bool = False) -> np.ndarray | float:
    """Angle in degrees between 3-vectors (any length), accurate to rounding near 0 and 180.

    Parameters
    ----------
    a, b
        (3,) vectors or broadcastable stacks (..., 3).
    sign_free : bool
        Angle between the *lines* (0-90 deg): for axes whose sign is arbitrary, e.g. plane
        normals.

    Returns
    -------
    float or numpy.ndarray
        ``atan2(|a x b|, a . b)`` in degrees (0-180, or 0-90 with ``sign_free``).
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    dot = np.einsum("...i,...i->...", a, b)
    angle = np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.abs(dot) if sign_free else dot))
    return float(angle) if np.ndim(angle) == 0 else angle


# --- subset enumeration -------------------------------------------------------------


def subsets_of_size(labels: Iterable[Hashable], k: int) -> list[Subset]:
    """All ``C(n, k)`` subsets of size ``k`` of the repetition labels, sorted tuples."""
    labels = sorted(labels)
    if not 1 <= k <= len(labels):
        raise ValueError(f"subset size {k} outside 1..{len(labels)}")
    return list(combinations(labels, k))


def incremental_pairs(labels: Iterable[Hashable]) -> list[tuple[Subset, Subset, Hashable]]:
    """Every ``(A_k, A_k ∪ {a}, a)`` for ``k = 1 .. n-1`` and ``a ∉ A_k`` (eq. 12)."""
    labels = sorted(labels)
    pairs = []
    for k in range(1, len(labels)):
        for subset in combinations(labels, k):
            for added in labels:
                if added not in subset:
                    pairs.append((subset, tuple(sorted(subset + (added,))), added))
    return pairs


def to_last_pairs(labels: Iterable[Hashable], sizes: Iterable[int] | None = None) -> list[tuple[Subset, Subset]]:
    """Every ``(A_k, full set)`` for ``k`` in ``sizes`` (default ``1 .. n-1``) (eq. 13)."""
    labels = sorted(labels)
    full = tuple(labels)
    sizes = range(1, len(labels)) if sizes is None else sizes
    return [(subset, full) for k in sizes for subset in combinations(labels, k)]


def retest_pairs(labels: Iterable[Hashable], k: int = 3) -> list[tuple[Subset, Subset]]:
    """Every unordered pair of distinct ``k``-subsets (eq. 15); 45 pairs for 3 of 5."""
    return list(combinations(subsets_of_size(labels, k), 2))


# --- calibrations of subsets ----------------------------------------------------------


class SubsetCalibrations:
    """Calibrations of one sensor from any subset of its repetitions, each computed once.

    Parameters
    ----------
    vertical
        ``i_z0`` of the sensor (from quiet stance).
    moments
        Mapping of repetition label to that repetition's :class:`MotionMoments`.
    right_axis
        The sensor's right-axis hint (see :func:`analysis.method.calibration.calibrate_from_moments`).
    calibrate
        The function ``(vertical, moments, right_axis=...) -> Calibration``; defaults to
        the paper's method.  Other estimators plug in here.
    """

    def __init__(
        self,
        vertical,
        moments: Mapping[Hashable, MotionMoments],
        *,
        right_axis=None,
        calibrate: Callable[..., Calibration] = calibrate_from_moments,
    ) -> None:
        if not moments:
            raise CalibrationError("no repetitions")
        self.vertical = np.asarray(vertical, dtype=float)
        self.moments = dict(moments)
        self.labels: tuple = tuple(sorted(self.moments))
        self.right_axis = right_axis
        self._calibrate = calibrate
        self._cache: dict[Subset, Calibration] = {}

    def __call__(self, subset: Iterable[Hashable]) -> Calibration:
        """The calibration from the union of the repetitions in ``subset``."""
        key = tuple(sorted(subset))
        if key not in self._cache:
            unknown = [label for label in key if label not in self.moments]
            if unknown or not key:
                raise KeyError(f"subset {key} has unknown repetitions {unknown}")
            self._cache[key] = self._calibrate(
                self.vertical, [self.moments[label] for label in key], right_axis=self.right_axis
            )
        return self._cache[key]

    @property
    def full(self) -> Calibration:
        """The calibration from all repetitions (the paper's ``0_i R_Tj``)."""
        return self(self.labels)


def _subset_name(subset: Subset) -> str:
    return "{" + ",".join(f"R{label}" for label in subset) + "}"


def incremental_angles(calibrations: SubsetCalibrations) -> pd.DataFrame:
    """Eq. 11: the angle between ``R(A_k)`` and ``R(A_k ∪ {a})`` for every ``A_k`` and ``a``.

    Returns
    -------
    pandas.DataFrame
        Columns ``k`` (size of ``A_k``), ``subset``, ``superset``, ``added``, ``angle_deg``.
    """
    rows = []
    for subset, superset, added in incremental_pairs(calibrations.labels):
        rows.append(
            {
                "k": len(subset),
                "subset": _subset_name(subset),
                "superset": _subset_name(superset),
                "added": added,
                "angle_deg": angle_between(calibrations(superset).matrix, calibrations(subset).matrix),
            }
        )
    return pd.DataFrame(rows, columns=["k", "subset", "superset", "added", "angle_deg"])


def to_last_angles(calibrations: SubsetCalibrations, sizes: Iterable[int] | None = None) -> pd.DataFrame:
    """Eq. 13: the angle between ``R(A_k)`` and ``R(all)`` for every subset of each size.

    Returns
    -------
    pandas.DataFrame
        Columns ``k``, ``subset``, ``angle_deg``.
    """
    full = calibrations.full.matrix
    rows = [
        {"k": len(subset), "subset": _subset_name(subset),
         "angle_deg": angle_between(full, calibrations(subset).matrix)}
        for subset, _ in to_last_pairs(calibrations.labels, sizes)
    ]
    return pd.DataFrame(rows, columns=["k", "subset", "angle_deg"])


def retest_angles(calibrations: SubsetCalibrations, k: int = 3) -> pd.DataFrame:
    """Eq. 15: the angle between ``R(A_k^m)`` and ``R(A_k^m')`` for every ``m != m'``.

    Returns
    -------
    pandas.DataFrame
        Columns ``subset_a``, ``subset_b``, ``shared`` (repetitions in common), ``angle_deg``.
    """
    rows = [
        {
            "subset_a": _subset_name(a),
            "subset_b": _subset_name(b),
            "shared": len(set(a) & set(b)),
            "angle_deg": angle_between(calibrations(a).matrix, calibrations(b).matrix),
        }
        for a, b in retest_pairs(calibrations.labels, k)
    ]
    return pd.DataFrame(rows, columns=["subset_a", "subset_b", "shared", "angle_deg"])


def cross_test_angles(calibrations: Mapping[Hashable, Calibration]) -> pd.DataFrame:
    """Eq. 16: the angle between calibrations from every pair of extraction tests.

    Parameters
    ----------
    calibrations
        Mapping of extraction test (e.g. ``"T3"``) to the calibration of one sensor.

    Returns
    -------
    pandas.DataFrame
        Columns ``test_a``, ``test_b`` (sorted, ``test_a < test_b``), ``angle_deg``.
    """
    rows = [
        {"test_a": a, "test_b": b, "angle_deg": angle_between(calibrations[a].matrix, calibrations[b].matrix)}
        for a, b in combinations(sorted(calibrations), 2)
    ]
    return pd.DataFrame(rows, columns=["test_a", "test_b", "angle_deg"])
