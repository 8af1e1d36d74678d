"""One call from a study folder to everything the notebooks compare (load, reduce, calibrate).

    prepared = prepare("data/kong2016-sim")
    prepared.study, prepared.reduced, prepared.calibrations

and the box experiment's Objective 1 (Tables 4, 5) in one call, :func:`box_correlation_table`
(``None`` for a study without one).  A study whose recorded subjects lack quiet stance (T0) is
refused by :func:`analysis.study.objectives.calibrate_study` (:class:`analysis.errors.StudyError`).

Paths are resolved against the repository root (:mod:`analysis.paths`), so a notebook
gives the same result wherever its kernel was started.
"""

from __future__ import annotations

import functools
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from analysis import paths
from analysis.layout import Study, load_study
from analysis.study.cache import cached_reduce_study
from analysis.study.objectives import StudyCalibrations, calibrate_study, correlation_table
from analysis.study.parallel import reduce_study_parallel
from analysis.study.reduce import ReducedStudy, reduce_study

#: The box experiment's extraction: every IMU on the box calibrated from B1 (around one edge).
BOX_EXTRACTION: dict[tuple[str, str], tuple[str, ...]] = {("box", "none"): ("B1",)}


def resolve(path: str | Path) -> Path:
    """``path`` if absolute, else relative to the repository root."""
    path = Path(path)
    return path if path.is_absolute() else paths.ROOT / path


@dataclass
class Prepared:
    """A study ready for the objectives: what :func:`prepare` returns.

    Attributes
    ----------
    study
        The loaded, validated study (recordings read lazily).
    reduced
        Its verticals and per-repetition moments (:func:`analysis.study.reduce.reduce_study`).
    calibrations
        The calibrations of every sensor from every allowed test
        (:func:`analysis.study.objectives.calibrate_study`).
    """

    study: Study
    reduced: ReducedStudy
    calibrations: StudyCalibrations


def prepare(study_dir: str | Path, *, extraction: Mapping[tuple[str, str], Iterable[str]] | None = None,
            progress: bool = False, cache: bool = False, scheduler=None) -> Prepared:
    """Load and validate a study (lazily), reduce every recording, set up the calibrations.

    Parameters
    ----------
    study_dir : str or Path
        The study folder (relative to the repository root or absolute).
    extraction : Mapping, optional
        The tests each ``(segment, side)`` is calibrated from
        (:func:`analysis.study.objectives.calibrate_study`).
    progress : bool
        Show a progress bar while reducing.
    cache : bool
        Read the reduction from the on-disk cache when the study's files, the settings and the
        code are unchanged, and store it there otherwise
        (:func:`analysis.study.cache.cached_reduce_study`, which says why the validation still
        holds: the metadata are checked here on every call, a hit stands for recordings that
        passed their checks).  The notebooks pass :func:`analysis.study.cache.cache_enabled`
        (on unless ``IMU_CALIB_CACHE=0``).
    scheduler : None, str or distributed.Client
        ``None``: reduce in this process; else reduce on Dask workers
        (:func:`analysis.study.parallel.reduce_study_parallel`: ``"local"`` for a new local
        cluster, a scheduler's address, or a client), with the identical result.

    Returns
    -------
    Prepared
        The study, its reduction and its calibrations.

    Raises
    ------
    StudyError, CalibrationError
        The study or one of its recordings is invalid, or cannot be calibrated.
    """
    study = load_study(resolve(study_dir), load_recordings=False)
    reduce = reduce_study if scheduler is None else functools.partial(reduce_study_parallel, scheduler=scheduler)
    if cache:
        reduced = cached_reduce_study(study, progress=progress, reduce=reduce)
    else:
        reduced = reduce(study, progress=progress)
    return Prepared(study, reduced, calibrate_study(study, reduced, extraction=extraction))


def box_correlation_table(box_study_dir: str | Path) -> pd.DataFrame | None:
    """Objective 1 on the box experiment (Tables 4 and 5): every box IMU pair, acc and gyr.

    Parameters
    ----------
    box_study_dir : str or Path
        The box experiment's study folder (relative to the repository root or absolute).

    Returns
    -------
    pandas.DataFrame or None
        :func:`analysis.study.objectives.correlation_table` of the pairs of IMUs (``imu``
        column) across the two sets, calibrated from :data:`BOX_EXTRACTION`; ``None`` when
        there is no folder ``box_study_dir`` (a study without a box experiment).

    Raises
    ------
    StudyError
        The folder exists but is not a valid study.
    """
    path = resolve(box_study_dir)
    if not path.is_dir():
        return None
    box = prepare(path, extraction=BOX_EXTRACTION)
    return correlation_table(box.calibrations, kind="sets", quantities=("acc", "gyr"), pair_key=("imu",))
