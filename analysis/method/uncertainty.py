"""How far to trust one calibration: a bootstrap over its repetitions (or strides).

A calibration from ``n`` units (repetitions of a calibration motion, or strides of a walk)
is the calibration of the sum of their :class:`~analysis.method.calibration.MotionMoments`
(:func:`~analysis.method.calibration.calibrate_from_moments`).  :func:`calibration_uncertainty`
resamples the units with replacement (``B`` multinomial count vectors over the ``n`` units,
one matrix product for all the summed moments, one batched eigen-decomposition), rebuilds
the body axes of every resample (eqs. 3-5) and measures the angle between each resampled
calibration and the full one:

* ``heading_deg``: the twist about the body's vertical of ``R_b R^T`` (the rotation about
  the vertical, ``2 atan2(R_yx - R_xy, 1 + trace)``);
* ``total_deg``: the axis-angle angle of ``R_b R^T`` (eq. 14).

With one vertical for all units (the usual case: one quiet stance) every calibration shares
``i_z0`` and the two are equal; with one vertical per unit (a quiet stance before each
repetition) the vertical is resampled too (the normalised count-weighted mean of the units'
verticals) and ``total_deg >= heading_deg``.

The bound is the ``confidence`` quantile of the resampled angles (the bootstrap principle:
the spread of resampled calibrations about the full one stands for the spread of the full
calibration about the one that infinitely many such units would give), multiplied by the
small-sample factor :func:`small_sample_factor` (``sqrt(n / (n - 1)) t_{n-1} / z``, the
"expanded" bootstrap of Hesterberg 2015, exact for the mean of ``n`` normal deviations):
the plain bootstrap of a mean of 5 units covers about 85 % at a nominal 95 %, not 95 %.

Assumptions and limits
----------------------
* The units are **exchangeable**: independent draws from one distribution (no trend,
  no learning, no drift of the sensor on the skin between them).
* The bound measures the **repetition-to-repetition spread** only.  An error common to all
  units -- soft-tissue motion that repeats every time, the subject's toe-out, a motion that
  is never quite sagittal, an error of the quiet-stance vertical shared by all units --
  is invisible to it: the bootstrap bounds the *precision* of the calibration, not its
  *accuracy* (the accuracy bounds below add what the data show of such errors).
* One unit: there is no spread to resample.  The bounds are ``None`` with the reason
  (never 0).  Two to four units give a bound, but a rough one (the factor is 9.2 for 2
  units, 2.7 for 3).
* Resamples whose plane the calibration would refuse (no predominant plane, a normal near
  the vertical, no dominant rotation axis, same thresholds as
  :func:`~analysis.method.calibration.calibrate_from_moments`) count as an infinite angle:
  if more than ``1 - confidence`` of them fail, the bound is infinite.
* The sign of each resample's medial-lateral axis is the one nearest the full
  calibration's (what its right-axis hint or sign rule chose): the bootstrap measures the
  direction of the axis, not the sign decision.

Accuracy: the errors common to all units
----------------------------------------
The paper's model is a rigid segment rotating about its medial-lateral axis: the specific
force then stays in the sagittal plane (eq. 3's normal) and the angular velocity along its
normal, so the two planes of :func:`~analysis.method.calibration.calibrate_from_moments`
(accelerometer plane normal and principal rotation axis) agree exactly.  Soft tissue, an
oblique joint axis, toe-out and out-of-plane motion bend them apart, and repeat in every unit.
Their disagreement on the pooled moments, :attr:`Calibration.plane_agreement_deg`, is the
*model term* (:attr:`CalibrationUncertainty.model_deg`): the data's own evidence of a model
violation that no resampling can see.  The **accuracy bounds** add it in quadrature to the
precision (``accuracy_total_deg = hypot(total_deg, model_deg)``, likewise for the heading;
the GUM's combination of independent components); more units shrink the precision, never the
model term.  Measured on the default simulated study against the truth
(``python -m tests.method.test_uncertainty_study data/kong2016-sim``): the accuracy bound
covers the true error of 86 % of the requirement-meeting labelled calibrations (precision
alone 71 %), 93 % outside thighs calibrated from sit-to-stand; what it misses is an error
that bends both planes alike (the simulated seated thigh deformation).  It is a stated
heuristic, not a theorem.  Without gyroscope moments the model term is unknown (``None``)
and so are the accuracy bounds.

Stop rule: the bound falls like ``1 / sqrt(n)`` (the mean of ``n`` exchangeable
deviations), so about ``4 n`` units halve it (:attr:`CalibrationUncertainty.units_to_halve`)
and ``n (bound / target)^2`` reach a target (:meth:`CalibrationUncertainty.units_for`).
Estimates: the small-sample factor also shrinks as ``n`` grows, so these are upper
estimates.

:func:`uncertainty_coverage` checks bounds against known true errors (simulated studies).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

from analysis import checks
from analysis.errors import InputError
from analysis.method.calibration import (
    MAX_GYR_AXIS_RATIO,
    MAX_PLANARITY_RATIO,
    MIN_IN_PLANE_SPREAD_RATIO,
    MIN_NORMAL_VERTICAL_ANGLE_DEG,
    Calibration,
    CalibrationOptions,
    MotionMoments,
    calibrate_from_moments,
)
from analysis.method.rotations import rotation_angle_deg

__all__ = [
    "DEFAULT_CONFIDENCE",
    "DEFAULT_RESAMPLES",
    "ONE_UNIT_REASON",
    "COVERAGE_COLUMNS",
    "CalibrationUncertainty",
    "calibration_uncertainty",
    "heading_angle_deg",
    "small_sample_factor",
    "uncertainty_coverage",
]

#: Default confidence of the bounds.
DEFAULT_CONFIDENCE: float = 0.95
#: Default number of bootstrap resamples (the 95 % quantile of 200 resamples has a relative
#: Monte-Carlo error of about 5-10 %).
DEFAULT_RESAMPLES: int = 200
#: Why one unit has no bound.
ONE_UNIT_REASON: str = (
    "one unit: no spread between units to resample (no bootstrap possible); the uncertainty "
    "is unknown, not zero"
)
#: Columns of :func:`uncertainty_coverage`.
COVERAGE_COLUMNS: tuple[str, ...] = (
    "n", "n_without_bound", "n_covered", "coverage", "coverage_low", "coverage_high",
    "median_bound_deg", "median_error_deg",
)


@dataclass(frozen=True)
class CalibrationUncertainty:
    """Bootstrap bounds of one calibration (see the module notes).

    Attributes
    ----------
    calibration
        The calibration from all units.
    n_units
        Number of units (repetitions or strides).
    confidence
        Confidence of the bounds (e.g. 0.95).
    n_resamples
        Bootstrap resamples drawn (0 with one unit).
    heading_deg
        Bound of the rotation about the vertical between the calibration and the one of
        infinitely many units, deg; ``None`` when it cannot be estimated (``reason``),
        ``inf`` when too many resamples could not be calibrated.
    total_deg
        Bound of the whole rotation angle (eq. 14), deg; as ``heading_deg``.
    units_to_halve
        Estimated number of units (in all) that would halve the bounds (``4 n``, the
        ``1 / sqrt(n)`` law); ``None`` with one unit.
    small_sample_factor
        The factor applied to the bootstrap quantiles (1 when switched off).
    n_failed_resamples
        Resamples whose plane the calibration would refuse (counted as infinite angles).
    model_deg
        The model term: the angle between the accelerometer plane normal and the principal
        rotation axis of the pooled moments (module notes), deg; ``None`` without gyroscope
        moments.
    accuracy_heading_deg, accuracy_total_deg
        ``hypot`` of the precision bound and ``model_deg``: bounds of the distance to the
        true calibration (module notes); ``None`` when either part is ``None``.
    reason
        Why a bound is ``None`` or infinite; ``""`` otherwise.
    """

    calibration: Calibration
    n_units: int
    confidence: float
    n_resamples: int
    heading_deg: float | None
    total_deg: float | None
    units_to_halve: int | None
    small_sample_factor: float
    n_failed_resamples: int = 0
    reason: str = ""
    model_deg: float | None = None
    accuracy_heading_deg: float | None = None
    accuracy_total_deg: float | None = None

    def units_for(self, target_deg: float) -> int | None:
        """Estimated number of units (in all) that would bring ``total_deg`` to ``target_deg``.

        Parameters
        ----------
        target_deg
            The wanted bound, deg (positive).

        Returns
        -------
        int or None
            ``ceil(n (total_deg / target_deg)^2)`` (the ``1 / sqrt(n)`` law, an estimate), at
            least ``n``; ``None`` when there is no finite bound.
        """
        target = checks.positive(target_deg, "target_deg")
        if self.total_deg is None or not math.isfinite(self.total_deg):
            return None
        return max(self.n_units, math.ceil(self.n_units * (self.total_deg / target) ** 2))

    def as_row(self) -> dict:
        """The figures as a flat dict (one table row)."""
        return {"n_units": self.n_units, "confidence": self.confidence, "n_resamples": self.n_resamples,
                "heading_deg": self.heading_deg, "total_deg": self.total_deg,
                "units_to_halve": self.units_to_halve, "small_sample_factor": self.small_sample_factor,
                "n_failed_resamples": self.n_failed_resamples, "reason": self.reason,
                "model_deg": self.model_deg, "accuracy_heading_deg": self.accuracy_heading_deg,
                "accuracy_total_deg": self.accuracy_total_deg}


def small_sample_factor(n_units: int, confidence: float = DEFAULT_CONFIDENCE) -> float:
    """Expansion of a bootstrap quantile for a mean of few units.

    The bootstrap spread of the mean of ``n`` units is ``sqrt((n - 1) / n)`` times the
    sample SD over ``sqrt(n)``, and the mean's deviation over that SD follows Student's ``t``
    with ``n - 1`` degrees of freedom, not the normal law.  The factor
    ``sqrt(n / (n - 1)) t_{n-1}((1 + c) / 2) / z((1 + c) / 2)`` makes the bound of a mean of
    normal deviations cover exactly ``c`` (Hesterberg 2015, "expanded percentile").

    Parameters
    ----------
    n_units
        Number of units, at least 2.
    confidence
        Two-sided confidence ``c`` in (0, 1).

    Returns
    -------
    float
        The factor (1.58 for 5 units at 95 %, tending to 1).
    """
    n = checks.non_negative_int(n_units, "n_units")
    if n < 2:
        raise InputError(f"n_units: {n}; the small-sample factor needs at least 2 units")
    level = 0.5 * (1.0 + _confidence(confidence))
    return float(np.sqrt(n / (n - 1.0)) * stats.t.ppf(level, n - 1) / stats.norm.ppf(level))


def _confidence(confidence: float) -> float:
    value = float(confidence)
    if not 0.0 < value < 1.0:
        raise InputError(f"confidence must be in (0, 1), got {confidence!r}")
    return value


def heading_angle_deg(rotation) -> np.ndarray | float:
    """Magnitude of the rotation about the body's vertical (z) of relative rotations, deg.

    The twist of the swing-twist decomposition about ``z``: ``|2 atan2(R_yx - R_xy, 1 +
    trace R)|``; equal to :func:`~analysis.method.rotations.rotation_angle_deg` for a
    rotation about ``z``, 0 for a rotation about a horizontal axis.

    Parameters
    ----------
    rotation
        (3, 3) or (..., 3, 3) rotation matrices, body coordinates (``R_b R^T`` of two
        calibrations).

    Returns
    -------
    float or numpy.ndarray
        Degrees in [0, 180].
    """
    r = np.asarray(rotation, dtype=float)
    if r.shape[-2:] != (3, 3):
        raise InputError(f"rotation: expected (..., 3, 3) matrices, got shape {r.shape}")
    twist = 2.0 * np.arctan2(r[..., 1, 0] - r[..., 0, 1], 1.0 + np.trace(r, axis1=-2, axis2=-1))
    angle = np.abs(np.degrees((twist + np.pi) % (2.0 * np.pi) - np.pi))
    return float(angle) if np.ndim(angle) == 0 else angle


def _unit_rows(vectors: np.ndarray) -> np.ndarray:
    return vectors / np.linalg.norm(vectors, axis=-1, keepdims=True)


def _verticals(vertical, n_units: int) -> np.ndarray:
    """(n_units, 3) unit down vectors: one shared vertical repeated, or one per unit."""
    array = np.asarray(vertical, dtype=float)
    if array.shape == (3,):
        array = np.broadcast_to(array, (n_units, 3))
    elif array.shape != (n_units, 3):
        raise InputError(f"vertical: expected a 3-vector or one per unit ({n_units}, 3), got shape {array.shape}")
    norms = np.linalg.norm(array, axis=1)
    if not (np.all(np.isfinite(array)) and np.all(norms > 0)):
        raise InputError("vertical: every vertical must be a finite non-zero 3-vector")
    return array / norms[:, None]


def _resampled_normals(moments: Sequence[MotionMoments], counts: np.ndarray, plane_source: str):
    """Plane normals (B, 3) of the resampled sums, and which resamples the calibration refuses."""
    n_samples = counts @ np.array([m.n_samples for m in moments], dtype=float)
    if plane_source == "acc":
        second = np.einsum("bu,uij->bij", counts, np.stack([m.acc_second_moment for m in moments]))
        values, vectors = np.linalg.eigh(second / n_samples[:, None, None])
        lam3, lam2, lam1 = values[:, 0], values[:, 1], values[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            refused = (lam1 <= 0) | (lam2 <= MIN_IN_PLANE_SPREAD_RATIO * lam1) | (lam3 / lam2 > MAX_PLANARITY_RATIO)
        return vectors[:, :, 0], refused
    if any(m.gyr_second_moment is None for m in moments):
        raise InputError("moments: plane_source 'gyr' needs the gyroscope moments of every unit")
    second = np.einsum("bu,uij->bij", counts, np.stack([m.gyr_second_moment for m in moments]))
    values, vectors = np.linalg.eigh(second / n_samples[:, None, None])
    with np.errstate(divide="ignore", invalid="ignore"):
        refused = ~(values[:, 2] > 0) | (values[:, 1] / values[:, 2] > MAX_GYR_AXIS_RATIO)
    return vectors[:, :, 2], refused


def calibration_uncertainty(
    vertical,
    moments: Sequence[MotionMoments],
    *,
    right_axis=None,
    options: CalibrationOptions | None = None,
    n_resamples: int = DEFAULT_RESAMPLES,
    confidence: float = DEFAULT_CONFIDENCE,
    seed: int = 0,
    small_sample: bool = True,
) -> CalibrationUncertainty:
    """Bootstrap bounds of the calibration from ``moments`` (one per unit; module notes).

    Parameters
    ----------
    vertical : array_like
        ``i_z0`` (down, sensor frame): one (3,) vertical shared by all units, or (n, 3), one
        per unit, resampled with them (the full calibration then uses their normalised mean).
    moments : sequence of MotionMoments
        One per unit (repetition or stride), as from
        :func:`~analysis.method.calibration.reduce_repetition`.
    right_axis : array_like, optional
        The right-axis hint of :func:`~analysis.method.calibration.calibrate_from_moments`.
    options : CalibrationOptions, optional
        The calibration options (``plane_source`` is honoured by the resamples).
    n_resamples : int
        Bootstrap resamples, at least 1.
    confidence : float
        Confidence of the bounds, in (0, 1).
    seed : int
        Seed of the numpy Generator drawing the resamples.
    small_sample : bool
        Multiply the bootstrap quantiles by :func:`small_sample_factor` (default).

    Returns
    -------
    CalibrationUncertainty
        The calibration from all units and its bounds.

    Raises
    ------
    InputError
        No units, a unit that is not :class:`MotionMoments`, a bad vertical, bad
        ``n_resamples`` or ``confidence``.
    CalibrationError
        The calibration from all units fails.
    """
    units = list(moments) if not isinstance(moments, MotionMoments) else [moments]
    if not units:
        raise InputError("moments: no units (repetitions or strides) given")
    bad = [i for i, m in enumerate(units) if not isinstance(m, MotionMoments)]
    if bad:
        raise InputError(f"moments: unit(s) {bad[:5]} are not MotionMoments")
    n = len(units)
    confidence = _confidence(confidence)
    n_resamples = checks.non_negative_int(n_resamples, "n_resamples")
    if n_resamples < 1:
        raise InputError("n_resamples must be at least 1")
    verticals = _verticals(vertical, n)
    full_vertical = _unit_rows(verticals.sum(axis=0))
    opts = CalibrationOptions() if options is None else options
    full = calibrate_from_moments(full_vertical, units, right_axis=right_axis, options=opts)
    model = full.plane_agreement_deg
    if n == 1:
        return CalibrationUncertainty(full, 1, confidence, 0, None, None, None, float("nan"), 0, ONE_UNIT_REASON,
                                      model_deg=model)
    rng = np.random.default_rng(seed)
    counts = rng.multinomial(n, np.full(n, 1.0 / n), size=n_resamples).astype(float)
    normals, refused = _resampled_normals(units, counts, opts.plane_source)
    down = _unit_rows(counts @ verticals)
    cos_vertical = np.abs(np.einsum("bi,bi->b", normals, down))
    refused |= cos_vertical > np.cos(np.radians(MIN_NORMAL_VERTICAL_ANGLE_DEG))
    normals = normals * np.where(normals @ full.normal < 0, -1.0, 1.0)[:, None]
    with np.errstate(invalid="ignore"):
        x_axes = _unit_rows(np.cross(normals, down))  # eq. 4
    matrices = np.stack([x_axes, np.cross(down, x_axes), down], axis=1)  # eqs. 5, 1
    relative = matrices @ full.matrix.T
    total = np.where(refused, np.inf, rotation_angle_deg(relative))
    heading = np.where(refused, np.inf, heading_angle_deg(relative))
    factor = small_sample_factor(n, confidence) if small_sample else 1.0
    heading_bound = float(np.quantile(heading, confidence, method="higher")) * factor
    total_bound = float(np.quantile(total, confidence, method="higher")) * factor
    n_failed = int(refused.sum())
    reason = ""
    if not math.isfinite(total_bound):
        reason = (f"{n_failed} of {n_resamples} resamples could not be calibrated (more than "
                  f"{1.0 - confidence:.0%}): the bound is unbounded")
    return CalibrationUncertainty(full, n, confidence, n_resamples, heading_bound, total_bound, 4 * n,
                                  factor, n_failed, reason, model_deg=model,
                                  accuracy_heading_deg=_with_model(heading_bound, model),
                                  accuracy_total_deg=_with_model(total_bound, model))


def _with_model(precision_deg: float, model_deg: float | None) -> float | None:
    """The accuracy bound: precision and model term in quadrature (``None`` without a model term)."""
    return None if model_deg is None else float(np.hypot(precision_deg, model_deg))


def _wilson(covered: int, n: int, confidence: float) -> tuple[float, float]:
    if n == 0:
        return float("nan"), float("nan")
    z = stats.norm.ppf(0.5 * (1.0 + confidence))
    share = covered / n
    centre = (share + z * z / (2 * n)) / (1 + z * z / n)
    half = z * np.sqrt(share * (1 - share) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return float(centre - half), float(centre + half)


def uncertainty_coverage(errors_deg, bounds_deg, groups=None, *, interval_confidence: float = 0.95) -> pd.DataFrame:
    """Coverage of stated bounds: the share of calibrations whose true error is within the bound.

    Parameters
    ----------
    errors_deg : array_like
        (K,) true errors, deg (e.g. the angle between each calibration and the truth).
    bounds_deg : array_like
        (K,) stated bounds, deg; ``None`` / NaN where no bound was stated (one unit): such
        calibrations are counted in ``n_without_bound`` and left out of the coverage.
    groups : array_like, optional
        (K,) labels (e.g. the segment); one row per label, plus ``"all"``.  Default: one
        row ``"all"``.
    interval_confidence : float
        Confidence of the Wilson score interval of the coverage.

    Returns
    -------
    pandas.DataFrame
        Indexed by group: :data:`COVERAGE_COLUMNS` (``coverage_low`` / ``_high`` the Wilson
        interval, which reflects the number of calibrations only, not their dependence:
        calibrations of one subject share its style).

    Raises
    ------
    InputError
        Lengths differ or an error is not a finite non-negative number.
    """
    errors = np.asarray(errors_deg, dtype=float)
    bounds = np.array([np.nan if b is None else b for b in np.asarray(bounds_deg, dtype=object)], dtype=float)
    if errors.ndim != 1 or bounds.shape != errors.shape:
        raise InputError(f"errors_deg and bounds_deg must be 1-D of one length, got {errors.shape} and {bounds.shape}")
    if not (np.all(np.isfinite(errors)) and np.all(errors >= 0)):
        raise InputError("errors_deg: every true error must be a finite angle >= 0")
    labels = np.full(errors.shape, "all", dtype=object) if groups is None else np.asarray(groups, dtype=object)
    if labels.shape != errors.shape:
        raise InputError(f"groups: expected {errors.shape[0]} labels, got shape {labels.shape}")
    confidence = _confidence(interval_confidence)
    rows, names = [], []
    for name in [*sorted(set(labels.tolist()) - {"all"}), "all"]:
        mask = np.ones(errors.shape, bool) if name == "all" else labels == name
        if not mask.any():
            continue
        bounded = mask & ~np.isnan(bounds)
        n = int(bounded.sum())
        covered = int((errors[bounded] <= bounds[bounded]).sum())
        low, high = _wilson(covered, n, confidence)
        rows.append({"n": n, "n_without_bound": int(mask.sum()) - n, "n_covered": covered,
                     "coverage": covered / n if n else float("nan"), "coverage_low": low, "coverage_high": high,
                     "median_bound_deg": float(np.median(bounds[bounded])) if n else float("nan"),
                     "median_error_deg": float(np.median(errors[mask]))})
        names.append(name)
    return pd.DataFrame(rows, index=pd.Index(names, name="group"), columns=list(COVERAGE_COLUMNS))
