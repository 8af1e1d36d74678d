"""The common set-up of the study notebooks, as one call.

Every notebook of the paper starts with the same cell::

    %matplotlib inline
    import matplotlib.pyplot as plt

    from analysis.study.notebook import setup
    from analysis.study.outputs import rounded, save_figure, write_table

    figures, results, prepared, study = setup(study_dir, figures_dir, results_dir)

:func:`setup` sets the notebook-wide options (warnings, pandas display, the figure
style), resolves the output folders against the repository root, prepares the study
(:func:`analysis.study.pipeline.prepare`; its reduction from the on-disk cache,
:mod:`analysis.study.cache`, unless ``IMU_CALIB_CACHE=0``) and prints one line describing it.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pandas as pd

from analysis import paths
from analysis.layout import Study, load_study
from analysis.study.cache import cache_enabled
from analysis.study.figures import use_style
from analysis.study.pipeline import Prepared, prepare, resolve

#: pandas display options of the notebooks (their text outputs are compared by nbval).
DISPLAY_OPTIONS: dict[str, int] = {"display.width": 200, "display.max_columns": 30}


class NotebookSetup(NamedTuple):
    """What :func:`setup` returns; unpacks as ``figures, results, prepared, study``.

    Attributes
    ----------
    figures
        The folder of the tables and figures (absolute).
    results
        The folder of the large tidy result tables (absolute).
    prepared
        The loaded, reduced and calibrated study.
    study
        ``prepared.study``.
    """

    figures: Path
    results: Path
    prepared: Prepared
    study: Study


def describe(study: Study) -> str:
    """The line a notebook prints about its study.

    Parameters
    ----------
    study
        A loaded study (name, subjects, sensors, recordings).

    Returns
    -------
    str
        ``"<name> subjects: <n> sensors: <n> recordings: <n>"``.
    """
    return (f"{study.name} subjects: {len(study.subjects)} sensors: {len(study.sensors)} "
            f"recordings: {len(study.recordings)}")


def apply_display_options(**extra: int) -> None:
    """The notebook-wide options: FutureWarnings silenced, :data:`DISPLAY_OPTIONS`, the figure style.

    These change process-wide state (the ``warnings`` filters, pandas options, matplotlib
    rcParams); they are meant for a notebook's kernel.

    Parameters
    ----------
    **extra : int
        More pandas display options, without the ``display.`` prefix (e.g. ``max_colwidth=90``).
    """
    warnings.simplefilter("ignore", category=FutureWarning)
    for option, value in {**DISPLAY_OPTIONS, **{f"display.{k}": v for k, v in extra.items()}}.items():
        pd.set_option(option, value)
    use_style()


def setup(study_dir: str | Path, figures_dir: str | Path, results_dir: str | Path, *,
          cache: bool | None = None) -> NotebookSetup:
    """Set up a study notebook: options, output folders, the prepared study; print :func:`describe`.

    Parameters
    ----------
    study_dir, figures_dir, results_dir
        The notebook's parameters; relative paths are resolved against the repository root
        (:func:`analysis.study.pipeline.resolve`).
    cache : bool, optional
        Use the cache of the reduced study (:mod:`analysis.study.cache`); default: on unless
        ``IMU_CALIB_CACHE=0`` (:func:`analysis.study.cache.cache_enabled`), so that the notebooks
        of one ``make paper`` reduce the study once.

    Returns
    -------
    NotebookSetup
        ``figures``, ``results``, ``prepared`` and ``study``.
    """
    apply_display_options()
    prepared = prepare(study_dir, cache=cache_enabled() if cache is None else cache)
    print(describe(prepared.study))
    return NotebookSetup(figures=resolve(figures_dir), results=resolve(results_dir), prepared=prepared,
                         study=prepared.study)


class RealDataSetup(NamedTuple):
    """What :func:`setup_real_data` returns; unpacks as ``figures, datasets, available, rng``.

    Attributes
    ----------
    figures
        The folder of the tables and figures (absolute).
    datasets
        The folder of the shared real data sets.
    available
        Whether the three example data sets are there (:func:`analysis.real.available`).
    rng
        The notebook's seeded generator.
    """

    figures: Path
    datasets: Path
    available: bool
    rng: np.random.Generator


#: What the real-data notebook prints when the shared data sets are absent.
REAL_DATA_SKIPPED = ("SKIPPED: the real data sets (../shared/datasets) are not present on this machine; "
                     "nothing below runs.")


def setup_real_data(datasets_dir: str | Path, figures_dir: str | Path, seed: int) -> RealDataSetup:
    """Set up the real-data notebook: options, output folder, the data sets; print whether they are there.

    Parameters
    ----------
    datasets_dir : str or Path
        The shared data sets; empty: :data:`analysis.paths.SHARED_DATASETS`.
    figures_dir : str or Path
        The folder of the tables and figures (relative to the repository root or absolute).
    seed : int
        Seed of the notebook's generator.

    Returns
    -------
    RealDataSetup
        ``figures``, ``datasets``, ``available`` and ``rng``.
    """
    from analysis.real import available

    apply_display_options(max_colwidth=90)
    datasets = resolve(datasets_dir) if datasets_dir else paths.SHARED_DATASETS
    found = available(datasets)
    print("real data sets available:" if found else REAL_DATA_SKIPPED)
    return RealDataSetup(figures=resolve(figures_dir), datasets=datasets, available=found,
                         rng=np.random.default_rng(seed))


def setup_explorer(study_dir: str | Path) -> tuple[Study, dict | None, dict[str, list]]:
    """Set up the explorer notebook: options, the study (lazily), its truth, what can be chosen.

    Parameters
    ----------
    study_dir : str or Path
        The study folder (relative to the repository root or absolute).

    Returns
    -------
    tuple
        ``(study, truth, available)``: the study loaded without its recordings, its truth
        (:func:`analysis.study.truth.read_true_calibrations`, ``None`` when not simulated; then
        :data:`analysis.study.truth.NO_TRUTH` is printed) and
        :func:`analysis.study.explore.choices`; the study's one-line description is printed.
    """
    from analysis.study.explore import choices
    from analysis.study.truth import NO_TRUTH, read_true_calibrations

    apply_display_options()
    study = load_study(resolve(study_dir), load_recordings=False)
    truth = read_true_calibrations(study.root)
    print(describe(study))
    if truth is None:
        print(NO_TRUTH)
    return study, truth, choices(study)


__all__ = ["DISPLAY_OPTIONS", "REAL_DATA_SKIPPED", "NotebookSetup", "RealDataSetup", "apply_display_options",
           "describe", "setup", "setup_explorer", "setup_real_data"]
