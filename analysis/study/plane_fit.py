"""Figure 2's question: whether adding the negated samples (a plane through the origin) helps.

The paper fits the sagittal plane by PCA on the accelerations together with their
negatives, i.e. through the origin (:func:`analysis.method.calibration.fit_plane` on the
uncentred second moment).  Plain PCA fits the plane through the samples' centroid.
:func:`plane_normals` gives both normals, :func:`plane_normal_errors` their angles to the
true medial-lateral axis of a simulated sensor.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from analysis.layout import Study
from analysis.method.calibration import fit_plane
from analysis.method.rotations import vector_angle_deg
from analysis.study.reduce import SegmentationSettings, sensor_masks

#: The two fits of Figure 2, in its panel order: label of each row of :func:`plane_normal_errors`.
FITS: dict[str, str] = {
    "centroid": "(a) without -a: plane through the centroid",
    "origin": "(b) with -a: plane through the origin (paper)",
}

#: Column of :func:`plane_normal_errors` holding the angle.
ERROR_COLUMN = "angle to the true medial-lateral axis (deg)"


def motion_samples(study: Study, subject_id: str, sensor_id: str, test: str, repetition: int, *,
                   settings: SegmentationSettings = SegmentationSettings()) -> np.ndarray:
    """The specific force of one sensor in one recording, kept by the Figure 5 segmentation.

    Returns
    -------
    numpy.ndarray
        (N, 3), sensor frame, m/s^2: the samples the calibration of that repetition uses.
    """
    recording = study.load_recording(subject_id, test, repetition)
    mask = sensor_masks(recording, study.sensors, settings=settings)[sensor_id]
    return np.asarray(recording.acc[sensor_id])[mask]


def plane_normals(samples) -> dict[str, np.ndarray]:
    """Unit normals of the plane fitted to ``samples`` through their centroid and through 0.

    Parameters
    ----------
    samples
        (N, 3) accelerations, any frame.

    Returns
    -------
    dict
        ``"centroid"``: the least-variance direction of the centred samples (plain PCA);
        ``"origin"``: that of the samples with their negatives, the paper's fit (eigenvector
        of the smallest eigenvalue of ``sum(a a^T)``).  Signs are arbitrary.
    """
    samples = np.asarray(samples, dtype=float)
    centred = samples - samples.mean(axis=0)
    return {"centroid": np.linalg.svd(centred, full_matrices=False)[2][2],
            "origin": fit_plane(samples.T @ samples)[1][:, 2]}


def axis_angle_deg(normal, axis) -> float:
    """Angle between the lines of two unit vectors, sign-free.

    Parameters
    ----------
    normal, axis
        Unit 3-vectors (a plane normal's sign is arbitrary).

    Returns
    -------
    float
        The angle between the lines in degrees, 0-90 (:func:`analysis.method.rotations.vector_angle_deg`).
    """
    return vector_angle_deg(normal, axis, sign_free=True)


def plane_normal_errors(samples, true_calibration) -> pd.DataFrame:
    """Angle of each fit's normal (:func:`plane_normals`) to the true medial-lateral axis.

    Parameters
    ----------
    samples
        (N, 3) specific force of one sensor during a sagittal motion, sensor frame.
    true_calibration
        The sensor's true ``0_iR`` (rows: body axes in the sensor frame); its second row
        is ``i_y0``, the medial-lateral axis the plane normal estimates.

    Returns
    -------
    pandas.DataFrame
        ``fit`` (the labels of :data:`FITS`) and :data:`ERROR_COLUMN`, one row per fit.
    """
    true_y = np.asarray(true_calibration, dtype=float)[1]
    normals = plane_normals(samples)
    return pd.DataFrame([{"fit": label, ERROR_COLUMN: axis_angle_deg(normals[key], true_y)}
                         for key, label in FITS.items()])


__all__ = ["ERROR_COLUMN", "FITS", "axis_angle_deg", "motion_samples", "plane_normal_errors", "plane_normals"]
