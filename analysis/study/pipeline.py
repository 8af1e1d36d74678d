"""One call from a study folder to everything the notebooks compare (load, reduce, calibrate).

    prepared = prepare("data/kong2016-sim")
    prepared.study, prepared.reduced, prepared.calibrations

Paths are resolved against the repository root (:mod:`analysis.paths`), so a notebook
gives the same result wherever its kernel was started.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

from analysis import paths
from analysis.layout import Study, load_study
from analysis.study.objectives import StudyCalibrations, calibrate_study
from analysis.study.reduce import ReducedStudy, reduce_study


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
            progress: bool = False) -> Prepared:
    """Load and validate a study (lazily), reduce every recording, set up the calibrations."""
    study = load_study(resolve(study_dir), load_recordings=False)
    reduced = reduce_study(study, progress=progress)
    return Prepared(study, reduced, calibrate_study(study, reduced, extraction=extraction))
