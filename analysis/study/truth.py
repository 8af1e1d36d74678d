"""The ground truth of a simulated study, and the calibrations' accuracy against it.

Only a simulated study has a truth: :func:`analysis.simulate.cohort.generate_study` writes
it to ``<study>/truth/`` (see ``data/README.md``, "Ground truth").  The analysis never
reads it; this module is the one place where the notebooks compare against it.

``truth/sensors.csv`` holds, per ``subject_id`` and ``sensor_id``, the true ``0_iR`` at
quiet stance as ``r11 .. r33`` in row-major order.  Its convention is the calibration's
(README, "Conventions"; :mod:`analysis.frames`): the **rows are the body axes x0
(forward), y0 (right), z0 (down) expressed in the sensor frame**, so ``d_body = R @
d_sensor``.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.layout import StudyError
from analysis.method.rotations import angle_between
from analysis.study.objectives import StudyCalibrations

#: The folder of a simulated study holding its ground truth.
TRUTH_FOLDER = "truth"

#: The file of the true sensor-to-body rotations, inside :data:`TRUTH_FOLDER`.
SENSOR_TRUTH_FILE = "sensors.csv"

#: The columns of one true ``0_iR``, row-major: ``r<row><column>``.
MATRIX_COLUMNS: tuple[str, ...] = tuple(f"r{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3))

#: Largest ``|R R^T - I|`` entry (and ``|det R - 1|``) accepted for a true rotation.
ROTATION_TOLERANCE = 1e-6

#: What a notebook says when the study has no truth (:func:`read_true_calibrations` gives ``None``).
NO_TRUTH = "no truth/ folder: this study is not simulated, accuracy cannot be measured"

#: Columns of :func:`accuracy_table`.
ACCURACY_COLUMNS: tuple[str, ...] = ("subject_id", "sensor_id", "set", "segment", "side", "tex", "angle_deg")

TrueCalibrations = dict[tuple[str, str], np.ndarray]


def sensor_truth_path(study_root: str | Path) -> Path:
    """Where a study keeps its true sensor rotations.

    Parameters
    ----------
    study_root
        The study folder.

    Returns
    -------
    pathlib.Path
        ``<study_root>/truth/sensors.csv``, whether or not it exists.
    """
    return Path(study_root) / TRUTH_FOLDER / SENSOR_TRUTH_FILE


def read_true_calibrations(study_root: str | Path) -> TrueCalibrations | None:
    """The true ``0_iR`` of every sensor of a simulated study.

    Parameters
    ----------
    study_root
        The study folder (``Study.root``).

    Returns
    -------
    dict or None
        ``(subject_id, sensor_id) -> (3, 3)`` rotation matrix whose rows are ``i_x0``,
        ``i_y0``, ``i_z0`` (the body axes in the sensor frame); ``None`` when the study has
        no ``truth/sensors.csv`` (it is not simulated).

    Raises
    ------
    StudyError
        The file lacks a column, has a non-numeric or missing entry, repeats a
        ``(subject_id, sensor_id)``, or holds a matrix that is not a proper rotation
        (within :data:`ROTATION_TOLERANCE`).
    """
    path = sensor_truth_path(study_root)
    if not path.is_file():
        return None
    frame = pd.read_csv(path, dtype={"subject_id": str, "sensor_id": str})
    missing = [c for c in ("subject_id", "sensor_id", *MATRIX_COLUMNS) if c not in frame.columns]
    if missing:
        raise StudyError(f"{path}: missing column(s) {', '.join(map(repr, missing))}")
    duplicated = frame.duplicated(["subject_id", "sensor_id"], keep=False)
    if duplicated.any():
        keys = sorted(set(zip(frame.subject_id[duplicated], frame.sensor_id[duplicated])))
        raise StudyError(f"{path}: (subject_id, sensor_id) repeated: {keys[:5]}")
    values = frame[list(MATRIX_COLUMNS)].apply(pd.to_numeric, errors="coerce").to_numpy(float)
    truth: TrueCalibrations = {}
    for row, (subject_id, sensor_id) in enumerate(zip(frame.subject_id, frame.sensor_id)):
        matrix = values[row].reshape(3, 3)
        where = f"{path}: row {row + 1} (subject_id {subject_id!r}, sensor_id {sensor_id!r})"
        if not np.isfinite(matrix).all():
            raise StudyError(f"{where}: missing or non-numeric r_ij")
        deviation = float(np.abs(matrix @ matrix.T - np.eye(3)).max())
        determinant = float(np.linalg.det(matrix))
        if deviation > ROTATION_TOLERANCE or abs(determinant - 1.0) > ROTATION_TOLERANCE:
            raise StudyError(f"{where}: not a proper rotation (|R R^T - I| = {deviation:.2e}, "
                             f"det = {determinant:.6f})")
        truth[(subject_id, sensor_id)] = matrix
    return truth


def accuracy_table(calibrations: StudyCalibrations, truth: Mapping[tuple[str, str], np.ndarray]) -> pd.DataFrame:
    """The angle between every calibration (all repetitions of one Tex) and the truth (eq. 14).

    Parameters
    ----------
    calibrations
        From :func:`analysis.study.objectives.calibrate_study` (``Prepared.calibrations``).
    truth
        ``(subject_id, sensor_id) -> 0_iR``, as from :func:`read_true_calibrations`.

    Returns
    -------
    pandas.DataFrame
        One row per ``(subject_id, sensor_id, tex)`` whose calibration succeeded, in that
        sorted order: :data:`ACCURACY_COLUMNS`, ``angle_deg`` the axis-angle angle of
        ``R_calibration R_true^T`` in degrees.

    Raises
    ------
    StudyError
        A calibrated sensor has no true rotation.
    """
    sensors = calibrations.study.sensors.set_index("sensor_id")
    rows = []
    for subject_id, sensor_id, tex in sorted(calibrations.subsets):
        calibration = calibrations.full(subject_id, sensor_id, tex)
        if calibration is None:
            continue
        if (subject_id, sensor_id) not in truth:
            raise StudyError(f"no true rotation for subject {subject_id!r}, sensor {sensor_id!r}")
        sensor = sensors.loc[sensor_id]
        rows.append({"subject_id": subject_id, "sensor_id": sensor_id, "set": sensor["set"],
                     "segment": sensor["segment"], "side": sensor["side"], "tex": tex,
                     "angle_deg": float(angle_between(calibration.matrix, truth[(subject_id, sensor_id)]))})
    return pd.DataFrame(rows, columns=list(ACCURACY_COLUMNS))


__all__ = [
    "ACCURACY_COLUMNS",
    "MATRIX_COLUMNS",
    "NO_TRUTH",
    "ROTATION_TOLERANCE",
    "SENSOR_TRUTH_FILE",
    "TRUTH_FOLDER",
    "TrueCalibrations",
    "accuracy_table",
    "read_true_calibrations",
    "sensor_truth_path",
]
