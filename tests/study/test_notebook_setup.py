"""The notebooks' common set-up cell as one call."""

import warnings
from pathlib import Path

import matplotlib
import numpy as np
import pandas as pd
import pytest

from analysis import paths
from analysis.study.notebook import DISPLAY_OPTIONS, NotebookSetup, describe, setup

EXAMPLE = Path(__file__).resolve().parents[1] / "data" / "example_study"


@pytest.fixture
def restored_state():
    """setup() changes process-wide options: put them back after the test."""
    saved = {option: pd.get_option(option) for option in DISPLAY_OPTIONS}
    with warnings.catch_warnings(), matplotlib.rc_context():
        yield
    for option, value in saved.items():
        pd.set_option(option, value)


def test_setup_prepares_the_study_and_prints_one_line(restored_state, tmp_path, capsys):
    result = setup(EXAMPLE, tmp_path / "figures", "build/results")
    assert capsys.readouterr().out == "example_study subjects: 1 sensors: 2 recordings: 3\n"
    assert isinstance(result, NotebookSetup)
    figures, results, prepared, study = result
    assert figures == tmp_path / "figures"
    assert results == paths.ROOT / "build" / "results"  # relative: against the repository root
    assert study is prepared.study and study.root == EXAMPLE
    assert prepared.reduced.verticals  # the study is reduced
    assert ("S1", "chest_b", "T1") in prepared.calibrations.subsets  # and set up for calibration


def test_setup_sets_the_notebook_options(restored_state, tmp_path, capsys):
    setup(EXAMPLE, tmp_path, tmp_path)
    for option, value in DISPLAY_OPTIONS.items():
        assert pd.get_option(option) == value
    with warnings.catch_warnings(record=True) as caught:
        warnings.warn("silenced", FutureWarning, stacklevel=1)
        warnings.warn("kept", UserWarning, stacklevel=1)
    assert [str(w.message) for w in caught] == ["kept"]
    assert matplotlib.rcParams["svg.hashsalt"] == "kong2016"  # the project's figure style


def test_describe_is_the_line_the_notebooks_print():
    class Study:
        name = "s"
        subjects = [1, 2]
        sensors = [1, 2, 3]
        recordings = [1] * 7

    assert describe(Study()) == "s subjects: 2 sensors: 3 recordings: 7"


def test_setup_real_data_without_the_data_sets_says_skipped(restored_state, tmp_path, capsys):
    from analysis.study.notebook import REAL_DATA_SKIPPED, setup_real_data

    saved = pd.get_option("display.max_colwidth")
    try:
        figures, datasets, available, rng = setup_real_data(tmp_path / "none", tmp_path / "figs", seed=5)
        assert pd.get_option("display.max_colwidth") == 90
    finally:
        pd.set_option("display.max_colwidth", saved)
    assert capsys.readouterr().out == REAL_DATA_SKIPPED + "\n"
    assert available is False and datasets == tmp_path / "none" and figures == tmp_path / "figs"
    assert rng.integers(1 << 30) == np.random.default_rng(5).integers(1 << 30)


def test_setup_real_data_finds_the_shared_data_sets(restored_state, tmp_path, capsys):
    from analysis.real import available as real_available
    from analysis.study.notebook import setup_real_data

    if not real_available(paths.SHARED_DATASETS):
        pytest.skip("the shared real data sets are not on this machine")
    saved = pd.get_option("display.max_colwidth")
    try:
        _, datasets, available, _ = setup_real_data("", tmp_path / "figs", seed=0)
    finally:
        pd.set_option("display.max_colwidth", saved)
    assert available is True and datasets == paths.SHARED_DATASETS
    assert capsys.readouterr().out == "real data sets available:\n"


def test_setup_explorer_loads_lazily_and_says_there_is_no_truth(restored_state, capsys):
    from analysis.study.explore import choices
    from analysis.study.notebook import setup_explorer
    from analysis.study.truth import NO_TRUTH

    study, truth, available = setup_explorer(EXAMPLE)
    assert capsys.readouterr().out == f"example_study subjects: 1 sensors: 2 recordings: 3\n{NO_TRUTH}\n"
    assert truth is None and study.root == EXAMPLE and available == choices(study)
