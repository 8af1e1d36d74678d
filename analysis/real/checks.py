"""Checks of the method on real recordings that have no ground-truth calibration.

Each function takes arrays (from the readers of :mod:`analysis.real` and the bouts of
:mod:`analysis.method.bouts`) and returns a tidy table or a row;
:mod:`analysis.real.analyses` calls them on the example data sets.

* :func:`equivariance` — rotate a recording by known random rotations; the calibration must
  change by exactly that rotation.  Measures how far each vertical estimator is off.
* :func:`split_half` — first half of the bouts against the second half.
* :func:`vertical_agreement` — the quiet-stance vertical against a reference vertical (e.g.
  the Xsens orientation filter's).
* :func:`heading_spread` — each sensor's forward axis expressed in a common (global) frame
  through a reference orientation: their horizontal headings should agree.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
from scipy.spatial.transform import Rotation

from analysis.method.calibration import (
    STATIC_ESTIMATORS,
    CalibrationError,
    MotionMoments,
    calibrate_from_moments,
    combine,
    estimate_vertical,
)
from analysis.method.rotations import angle_between, vector_angle_deg


def equivariance(static_acc: np.ndarray, moments: MotionMoments | Sequence[MotionMoments], *,
                 right_axis=None, sign_rule: str | None = None, n_rotations: int = 20,
                 rng: np.random.Generator, estimators: Sequence[str] = STATIC_ESTIMATORS) -> pd.DataFrame:
    """How far each vertical estimator is from rotation-equivariant on real data.

    For ``n_rotations`` random rotations ``Q``: calibrate the rotated data (``a' = Q a``) and
    compare with ``R Q^T`` (the original calibration re-expressed).  The plane fit is exactly
    equivariant (moments rotate exactly), so the angle measures the vertical estimator.

    Returns
    -------
    pandas.DataFrame
        estimator, rotation (index), angle_deg.
    """
    if isinstance(moments, MotionMoments):
        moments = [moments]
    total = combine(moments)
    hint = None if right_axis is None else np.asarray(right_axis, dtype=float)
    rotations = Rotation.random(n_rotations, random_state=rng).as_matrix()
    rows = []
    for estimator in estimators:
        base = calibrate_from_moments(estimate_vertical(static_acc, estimator=estimator), total,
                                      right_axis=hint, sign_rule=sign_rule)
        for index, q in enumerate(rotations):
            vertical = estimate_vertical(static_acc @ q.T, estimator=estimator)
            rotated = calibrate_from_moments(vertical, total.rotated(q), right_axis=None if hint is None else q @ hint,
                                             sign_rule=sign_rule)
            rows.append({"estimator": estimator, "rotation": index,
                         "angle_deg": angle_between(rotated.matrix, base.matrix @ q.T)})
    return pd.DataFrame(rows)


def split_half(vertical: np.ndarray, bout_moments: Sequence[MotionMoments], *, right_axis=None,
               sign_rule: str | None = None, plane_source: str = "acc") -> dict:
    """Calibration from the first half of the bouts against the second half (in time order).

    Parameters
    ----------
    vertical
        ``i_z0`` used for both halves.
    bout_moments
        The bouts' moments in time order, at least 2; the first ``n // 2`` against the rest.
    right_axis, sign_rule, plane_source
        Of :func:`analysis.method.calibration.calibrate_from_moments`.

    Returns
    -------
    dict
        ``bouts_first``, ``bouts_second``, ``angle_deg`` (eq. 14 between the two
        calibrations), ``meets_requirements_first``, ``meets_requirements_second``.
    """
    n = len(bout_moments)
    if n < 2:
        raise CalibrationError(f"split-half needs at least 2 bouts, got {n}")
    first, second = bout_moments[: n // 2], bout_moments[n // 2:]
    kwargs = {"right_axis": right_axis, "sign_rule": sign_rule, "plane_source": plane_source}
    a = calibrate_from_moments(vertical, first, **kwargs)
    b = calibrate_from_moments(vertical, second, **kwargs)
    return {"bouts_first": len(first), "bouts_second": len(second), "angle_deg": angle_between(a.matrix, b.matrix),
            "meets_requirements_first": a.meets_requirements, "meets_requirements_second": b.meets_requirements}


def vertical_agreement(verticals: Mapping[str, np.ndarray], references: Mapping[str, np.ndarray]) -> pd.DataFrame:
    """Angle between each sensor's quiet-stance vertical and a reference down axis (deg).

    Parameters
    ----------
    verticals, references
        Sensor id -> down axis in the sensor frame (any length); sensors without a
        reference are left out.

    Returns
    -------
    pandas.DataFrame
        sensor_id (sorted), angle_deg.
    """
    rows = [{"sensor_id": sensor_id, "angle_deg": vector_angle_deg(verticals[sensor_id], references[sensor_id])}
            for sensor_id in sorted(verticals) if sensor_id in references]
    return pd.DataFrame(rows, columns=["sensor_id", "angle_deg"])


def heading_deg(forward_global: np.ndarray, up_global=(0.0, 0.0, 1.0)) -> float:
    """Heading (deg, about the global up axis) of a forward axis given in a z-up global frame.

    Parameters
    ----------
    forward_global
        (3,) the axis in the global frame.
    up_global
        The global up axis (unit).

    Returns
    -------
    float
        ``atan2(y, x)`` of the horizontal part, deg in (-180, 180]: counter-clockwise seen
        from above, from global ``x`` toward global ``y``.
    """
    up = np.asarray(up_global, dtype=float)
    horizontal = forward_global - (forward_global @ up) * up
    return float(np.degrees(np.arctan2(horizontal[1], horizontal[0])))


def heading_spread(forward_axes: Mapping[str, np.ndarray], sensor_to_global: Mapping[str, np.ndarray]) -> pd.DataFrame:
    """Each sensor's calibrated forward axis in the global frame, and its heading's spread.

    The forward axis ``x0`` is taken to the global frame through a reference
    sensor-to-global orientation at quiet stance; its heading (:func:`heading_deg`) is
    compared with the circular mean heading of all sensors.

    Parameters
    ----------
    forward_axes
        Sensor id -> (3,) calibrated forward axis ``x0`` in the sensor frame (unit).
    sensor_to_global
        Sensor id -> (3, 3) rotation matrix taking sensor-frame vectors to the z-up global
        frame; sensors without one are left out.

    Returns
    -------
    pandas.DataFrame
        ``sensor_id``, ``heading_deg`` (global, deg), ``deviation_deg`` (from the circular
        mean, deg in [-180, 180)); one row per sensor, sorted by id; no rows when no sensor
        has an orientation.
    """
    headings = {sid: heading_deg(np.asarray(sensor_to_global[sid]) @ np.asarray(x0))
                for sid, x0 in forward_axes.items() if sid in sensor_to_global}
    if not headings:
        return pd.DataFrame(columns=["sensor_id", "heading_deg", "deviation_deg"])
    angles = np.radians(list(headings.values()))
    mean = np.degrees(np.arctan2(np.sin(angles).mean(), np.cos(angles).mean()))
    rows = [{"sensor_id": sid, "heading_deg": h, "deviation_deg": (h - mean + 180.0) % 360.0 - 180.0}
            for sid, h in sorted(headings.items())]
    return pd.DataFrame(rows)
