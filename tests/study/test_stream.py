"""The cohort streamed subject by subject gives the whole-study tables (Objectives 3-5)."""

from __future__ import annotations

import pandas as pd
import pytest

from analysis.layout import load_study
from analysis.simulate.cohort import SimulationOptions, generate_study
from analysis.study.objectives import calibrate_study, convergence_table, cross_test_table
from analysis.study.reduce import reduce_study
from analysis.study.stream import TABLES, stream_angle_tables


@pytest.fixture(scope="module")
def two_subjects(tmp_path_factory):
    folder = generate_study(tmp_path_factory.mktemp("stream") / "study",
                            SimulationOptions(n_subjects=2, repetitions=3, tests=("T1", "T3", "T5")))
    return load_study(folder, load_recordings=False)


def test_streamed_tables_are_the_whole_study_tables(two_subjects, tmp_path):
    calibrations = calibrate_study(two_subjects, reduce_study(two_subjects))
    whole = {kind: convergence_table(calibrations, kind) for kind in TABLES[:3]}
    whole["cross_test"] = cross_test_table(calibrations)
    written = stream_angle_tables(two_subjects, tmp_path / "tables")
    assert set(written) == {name for name, frame in whole.items() if not frame.empty}
    for name, path in written.items():
        streamed = pd.read_parquet(path)
        expected = whole[name].reset_index(drop=True)
        assert streamed["subject_id"].nunique() == 2
        pd.testing.assert_frame_equal(streamed, expected, check_dtype=False, check_exact=True)


def test_a_failing_subject_leaves_the_folder_as_it_was(two_subjects, tmp_path, monkeypatch):
    folder = tmp_path / "tables"
    stream_angle_tables(two_subjects, folder)
    before = {p.name: p.read_bytes() for p in folder.iterdir()}

    def fail(*args, **kwargs):
        raise RuntimeError("disk on fire")

    monkeypatch.setattr("analysis.study.stream.cross_test_table", fail)
    with pytest.raises(RuntimeError, match="disk on fire"):
        stream_angle_tables(two_subjects, folder)
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == before
