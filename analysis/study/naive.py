"""The naive baseline of the benchmark: one PCA on the concatenated samples of every subset.

What the project avoids (:mod:`analysis.method.rotations`: a subset's calibration is the
calibration of the *sum* of its repetitions' 3x3 moments) is written out here, so that
``make bench`` compares like with like: for every sensor, extraction test and distinct
subset of repetitions that Objectives 3-5 use, the trimmed accelerometer samples of the
subset's repetitions are concatenated and one PCA is run on them (the eigen-decomposition
of the origin second-moment matrix ``a^T a / n``, the paper's estimator on the samples
together with their negatives, Figure 2b).  The calibration matrix then follows eqs. 3-5
(:func:`analysis.method.calibration.body_axes`); the angles are eq. 14.

The same subsets, the same refusals (each check is the project's own, imported) and the
same segmentation (:func:`analysis.study.reduce.sensor_masks`) give the same angles as
:func:`analysis.study.objectives.convergence_table` and
:func:`analysis.study.objectives.cross_test_table` up to rounding
(``tests/study/test_bench.py``): only the cost differs.  Not for use outside the benchmark.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from itertools import combinations

import numpy as np
import pandas as pd

from analysis.layout import Recording, Study
from analysis.method.calibration import (
    MAX_PLANARITY_RATIO,
    MIN_IN_PLANE_SPREAD_RATIO,
    CalibrationError,
    _normal_vertical_angle_deg,
    _orient_by_hint,
    body_axes,
    estimate_vertical,
    fit_plane,
)
from analysis.method.rotations import angle_between, incremental_pairs, retest_pairs, to_last_pairs
from analysis.protocol import MIN_MOTION_SAMPLES, STATIC_TEST, paper_extraction
from analysis.study.objectives import MIN_REPETITIONS, RETEST_SUBSET_SIZE
from analysis.study.reduce import SegmentationSettings, sensor_masks

#: The kinds of angle table the baseline computes (those of the project's tables).
KINDS = ("incremental", "to_last", "retest", "cross_test")


def naive_matrix(samples: np.ndarray, vertical: np.ndarray, right_axis) -> np.ndarray:
    """The calibration matrix from raw samples: one PCA of their origin second moment.

    Parameters
    ----------
    samples : numpy.ndarray
        (N, 3) specific force of the motion, sensor frame, m/s^2 (the concatenated
        trimmed repetitions of one subset).
    vertical : numpy.ndarray
        ``i_z0`` (unit, down) from quiet stance.
    right_axis : str or array_like or None
        The sensor's right-axis hint (``sensors.csv``), or ``None``.

    Returns
    -------
    numpy.ndarray
        ``0_i R`` (3, 3), rows ``i_x0, i_y0, i_z0``.

    Raises
    ------
    CalibrationError
        Where :func:`analysis.method.calibration.calibrate_from_moments` refuses (the same
        checks): too few samples, no motion, no predominant plane, a normal near the
        vertical, an ambiguous hint.
    """
    n = samples.shape[0]
    if n < MIN_MOTION_SAMPLES:
        raise CalibrationError(f"motion: {n} samples, fewer than the {MIN_MOTION_SAMPLES} needed")
    (lam1, lam2, lam3), vectors = fit_plane(samples.T @ samples / n)
    if lam1 <= 0 or lam2 <= MIN_IN_PLANE_SPREAD_RATIO * lam1:
        raise CalibrationError("motion: too little motion to define a plane")
    if lam3 / lam2 > MAX_PLANARITY_RATIO:
        raise CalibrationError("motion: no predominant plane")
    normal = vectors[:, 2]
    _normal_vertical_angle_deg(normal, vertical)
    if right_axis is not None:
        normal = _orient_by_hint(normal, right_axis)
    return body_axes(normal, vertical)


def _subset_name(subset: tuple) -> str:
    return "{" + ",".join(f"R{label}" for label in subset) + "}"


def _trimmed_samples(study: Study, recordings: Iterable[Recording], settings: SegmentationSettings,
                     static_test: str) -> tuple[dict, dict]:
    """Verticals ``(subject, sensor) -> i_z0`` and trimmed samples ``(subject, sensor, test) -> {rep: (M, 3)}``."""
    verticals: dict = {}
    samples: dict = {}
    for recording in recordings:
        subject = recording.subject_id
        if recording.test == static_test:
            for sensor_id in recording.sensor_ids:
                verticals[(subject, sensor_id)] = estimate_vertical(recording.acc[sensor_id])
            continue
        for sensor_id, mask in sensor_masks(recording, study.sensors, settings=settings).items():
            samples.setdefault((subject, sensor_id, recording.test), {})[int(recording.repetition)] = \
                recording.acc[sensor_id][mask]
    return verticals, samples


def naive_angle_tables(study: Study, recordings: Iterable[Recording], *,
                       extraction: Mapping[tuple[str, str], Iterable[str]] | None = None,
                       settings: SegmentationSettings = SegmentationSettings(),
                       static_test: str = STATIC_TEST) -> dict[str, pd.DataFrame]:
    """Objectives 3-5's angles by one PCA per distinct subset of concatenated samples.

    Parameters
    ----------
    study : Study
        The study (its sensors, right-axis hints and subjects).
    recordings : iterable of Recording
        Its loaded recordings (quiet stance and motion tests).
    extraction : mapping, optional
        ``(segment, side) -> tests``; default the paper's Table 2.
    settings : SegmentationSettings
        The Figure 5 trimming (the project's).
    static_test : str
        The quiet-stance test.

    Returns
    -------
    dict of str to pandas.DataFrame
        ``"incremental"``, ``"to_last"``, ``"retest"`` (columns ``subject_id``, ``sensor_id``,
        ``tex`` and those of :data:`analysis.study.objectives.ANGLE_COLUMNS` but ``k`` and
        ``added``) and ``"cross_test"`` (``subject_id``, ``sensor_id``, ``tex_pair``,
        ``angle_deg``); plus ``"n_pca"``, a one-cell frame with the number of PCAs run.
    """
    extraction = paper_extraction() if extraction is None else extraction
    verticals, samples = _trimmed_samples(study, recordings, settings, static_test)
    rows: dict[str, list] = {kind: [] for kind in KINDS}
    n_pca = 0
    for subject in study.subjects["subject_id"]:
        for sensor in study.sensors.itertuples(index=False):
            vertical = verticals.get((subject, sensor.sensor_id))
            right_axis = study.right_axis_vector(sensor.sensor_id)
            full: dict[str, np.ndarray] = {}
            for tex in extraction.get((sensor.segment, sensor.side), ()):
                repetitions = samples.get((subject, sensor.sensor_id, tex))
                if vertical is None or not repetitions:
                    continue
                labels = tuple(sorted(repetitions))
                sizes = range(1, len(labels) + 1) if len(labels) >= MIN_REPETITIONS["incremental"] else [len(labels)]
                matrices: dict[tuple, np.ndarray | None] = {}
                for k in sizes:
                    for subset in combinations(labels, k):
                        n_pca += 1
                        try:
                            matrices[subset] = naive_matrix(
                                np.concatenate([repetitions[label] for label in subset]), vertical, right_axis)
                        except CalibrationError:
                            matrices[subset] = None
                if matrices[labels] is None:
                    continue
                full[tex] = matrices[labels]
                _angle_rows(rows, subject, sensor.sensor_id, tex, labels, matrices)
            for test_a, test_b in combinations(sorted(full), 2):
                rows["cross_test"].append({"subject_id": subject, "sensor_id": sensor.sensor_id,
                                           "tex_pair": f"{test_a}-{test_b}",
                                           "angle_deg": angle_between(full[test_a], full[test_b])})
    tables = {kind: pd.DataFrame(rows[kind]) for kind in KINDS}
    tables["n_pca"] = pd.DataFrame({"n_pca": [n_pca]})
    return tables


def _angle_rows(rows: dict, subject: str, sensor_id: str, tex: str, labels: tuple, matrices: dict) -> None:
    """Append the incremental, to-last and retest angles of one sensor and test (every subset computed)."""
    base = {"subject_id": subject, "sensor_id": sensor_id, "tex": tex}
    pairs = {
        "incremental": [(superset, subset, {"subset": _subset_name(subset), "superset": _subset_name(superset)})
                        for subset, superset, _ in incremental_pairs(labels)],
        "to_last": [(full, subset, {"subset": _subset_name(subset)}) for subset, full in to_last_pairs(labels)],
        "retest": [(a, b, {"subset_a": _subset_name(a), "subset_b": _subset_name(b)})
                   for a, b in (retest_pairs(labels, RETEST_SUBSET_SIZE) if len(labels) >= RETEST_SUBSET_SIZE else [])],
    }
    for kind, items in pairs.items():
        if len(labels) < MIN_REPETITIONS[kind]:
            continue
        if any(matrices[a] is None or matrices[b] is None for a, b, _ in items):
            continue  # the project drops the sensor's whole table of this kind on a refused subset
        rows[kind].extend({**base, **names, "angle_deg": angle_between(matrices[a], matrices[b])}
                          for a, b, names in items)


__all__ = ["KINDS", "naive_angle_tables", "naive_matrix"]
