"""``analysis.layout.check_study``: every problem of a study at once, by the checks ``load_study`` raises."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis.errors import StudyError
from analysis.layout import Problem, StudyCheck, check_study, load_study
from tests.test_layout import (
    ERROR_CASES,
    EXAMPLE,
    T0,
    T1_CSV,
    T1_PARQUET,
    snapshot,
)


def set_cell(root: Path, name: str, row: int, column: str, value: str) -> None:
    frame = pd.read_csv(root / name, dtype=str, keep_default_na=False)
    frame.loc[row, column] = value
    frame.to_csv(root / name, index=False)


def test_a_clean_study_has_no_problems():
    result = check_study(EXAMPLE)
    assert isinstance(result, StudyCheck)
    assert result.ok and result.problems == () and result.not_checked == ()
    assert (result.recordings_listed, result.recordings_checked) == (3, 3)


def test_three_problems_in_three_files_are_all_reported(study_dir):
    set_cell(study_dir, "subjects.csv", 0, "height_cm", "-172")
    frame = pd.read_csv(study_dir / T0)
    frame.loc[40:42, "shank_l.acc_y"] = np.nan
    frame.to_csv(study_dir / T0, index=False)
    frame = pd.read_parquet(study_dir / T1_PARQUET)
    frame.drop(columns="chest_b.gyr_z").to_parquet(study_dir / T1_PARQUET, index=False)
    before = snapshot(study_dir)

    result = check_study(study_dir)
    assert not result.ok
    assert [Path(p.file).name for p in result.problems] == ["subjects.csv", "S1_T0_r1.csv", "S1_T1_r1.parquet"]
    subjects, nan, missing = result.problems
    assert (subjects.row, subjects.column) == (1, "height_cm") and "'-172' is not a positive" in subjects.message
    assert (nan.row, nan.column) == (41, "shank_l.acc_y")  # iloc[40]: the 41st data row
    assert "3 NaN value(s), first gap starts at row 41" in nan.message
    assert "missing columns" in missing.message and "sensor 'chest_b': gyr_z" in missing.message
    assert result.recordings_checked == 3 and result.files == tuple(p.file for p in result.problems)
    assert snapshot(study_dir) == before  # nothing written, nothing touched

    with pytest.raises(StudyError) as raised:  # load_study: the first file's problems, the same text
        load_study(study_dir)
    assert str(raised.value) == str(subjects)


def test_every_problem_of_one_table_is_listed(study_dir):
    set_cell(study_dir, "sensors.csv", 0, "side", "middle")
    set_cell(study_dir, "sensors.csv", 1, "right_axis", "+w")
    set_cell(study_dir, "sensors.csv", 1, "segment", "")
    result = check_study(study_dir)
    assert [(p.row, p.sensor, p.column) for p in result.problems] == [
        (2, "shank_l", "segment"), (1, "chest_b", "side"), (2, "shank_l", "right_axis")]
    assert result.recordings_checked == 3  # these columns are not needed to read the recordings
    with pytest.raises(StudyError, match=r"sensors\.csv: row 2 .*'segment': empty value.*; row 1 .*'side': 'middle'"
                                         r".*; row 2 .*'right_axis'"):
        load_study(study_dir)


def test_recordings_are_not_read_with_a_broken_sensors_table(study_dir):
    set_cell(study_dir, "sensors.csv", 0, "acc_unit", "furlongs")
    result = check_study(study_dir)
    assert [p.column for p in result.problems] == ["acc_unit"]
    assert result.recordings_checked == 0 and result.recordings_listed == 3
    assert "no recording file was read: sensors.csv has problems" in result.not_checked[0]
    assert not result.ok


def test_a_row_with_a_bad_rate_or_file_is_not_read_but_the_others_are(study_dir):
    set_cell(study_dir, "recordings.csv", 0, "sampling_rate_hz", "fast")
    (study_dir / T1_CSV).unlink()
    frame = pd.read_parquet(study_dir / T1_PARQUET)
    frame.loc[3, "chest_b.acc_x"] = np.inf
    frame.to_parquet(study_dir / T1_PARQUET, index=False)
    result = check_study(study_dir)
    assert [(Path(p.file).name, p.row) for p in result.problems] == [
        ("recordings.csv", 1), ("recordings.csv", 3), ("S1_T1_r1.parquet", 4)]
    assert "'fast' is not a number" in result.problems[0].message
    assert "S1_T1_r2.csv does not exist" in result.problems[1].message
    assert result.recordings_checked == 1
    assert result.not_checked == ("2 recording file(s) not read: their row of recordings.csv has problems "
                                  "(file or sampling_rate_hz)",)


def test_a_missing_folder_and_missing_tables(tmp_path):
    result = check_study(tmp_path / "nowhere")
    assert [p.message for p in result.problems] == ["study folder does not exist"]
    empty = tmp_path / "empty"
    empty.mkdir()
    result = check_study(empty)
    assert [Path(p.file).name for p in result.problems] == ["subjects.csv", "sensors.csv", "recordings.csv"]
    assert all("file not found" in p.message for p in result.problems)


def test_progress_is_reported_per_recording():
    seen = []
    check_study(EXAMPLE, progress=lambda number, total, what: seen.append((number, total, what)))
    assert [(n, t) for n, t, _ in seen] == [(1, 3), (2, 3), (3, 3)]
    assert seen[1][2] == "S1 T1 repetition 1 (recordings/S1_T1_r1.parquet)"


def test_problem_is_a_small_frozen_record():
    problem = Problem(Path("a.csv"), "row 2, column 'x': bad", row=2, column="x")
    assert str(problem) == "a.csv: row 2, column 'x': bad"
    with pytest.raises(dataclasses.FrozenInstanceError):
        problem.row = 3


@pytest.mark.parametrize("corrupt", [case[0] for case in ERROR_CASES.values()], ids=list(ERROR_CASES))
def test_check_study_and_load_study_use_the_same_checks(study_dir, corrupt):
    """Every corruption of the loader's tests: load_study's error is check_study's first file's problems."""
    corrupt(study_dir)
    with pytest.raises(StudyError) as raised:
        load_study(study_dir)
    result = check_study(study_dir)
    first = [p for p in result.problems if p.file == result.problems[0].file]
    assert first, str(raised.value)
    assert str(first[0].file) in str(raised.value)
    assert str(raised.value).endswith("; ".join(p.message for p in first))


def test_a_test_the_protocol_cannot_segment_is_noted_with_its_file_and_rows(study_dir):
    """Valid (the automatic pipeline uses any name), but a labelled calibration cannot: say where it is."""
    set_cell(study_dir, "recordings.csv", 1, "test", "T9")
    set_cell(study_dir, "recordings.csv", 2, "test", "T9")
    result = check_study(study_dir)
    assert result.ok and result.recordings_checked == 3
    assert len(result.notes) == 1
    assert result.notes[0].startswith(f"{study_dir / 'recordings.csv'}: row 2, row 3, column 'test': 'T9' is not a "
                                      "test of the protocol (T0, T1, T2, T3, T4, T5, T6, B1, B2)")
    assert check_study(EXAMPLE).notes == ()


def test_flagged_sensors_of_a_loadable_recording_are_notes_not_problems(study_dir):
    frame = pd.read_parquet(study_dir / T1_PARQUET)
    frame.drop(index=frame.index[50:51]).to_parquet(study_dir / T1_PARQUET, index=False)  # 1 of 101 dropped
    result = check_study(study_dir)
    assert result.ok and result.problems == ()
    (note,) = [n for n in result.notes if "S1_T1_r1.parquet" in n]
    assert "dropped-sample gap(s) (1 samples missing" in note and "sensor '" in note
    load_study(study_dir)  # it loads: a flag, not a refusal
