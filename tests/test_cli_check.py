"""``imu-calib check STUDY``: every problem, one per line, a summary line, exit 0 only when clean."""

from __future__ import annotations

import shutil

import numpy as np
import pandas as pd

from tests.test_cli import EXAMPLE, run, tree_hashes


def problem_lines(stdout: str) -> list[str]:
    return [line for line in stdout.splitlines() if line.startswith("problem: ")]


def test_check_accepts_the_example_study():
    result = run("check", EXAMPLE, "--quiet")
    assert result.returncode == 0, result.stdout + result.stderr
    assert result.stdout.strip().splitlines() == ["example_study: no problems (3 metadata tables, 3 of 3 recording "
                                                  "file(s) read)"]
    assert result.stderr == ""


def test_check_reports_every_problem_of_every_file(tmp_path):
    broken = tmp_path / "broken"
    shutil.copytree(EXAMPLE, broken)
    subjects = broken / "subjects.csv"
    subjects.write_text(subjects.read_text().replace("172.5", "-172.5"))
    t0 = broken / "recordings" / "S1_T0_r1.csv"
    frame = pd.read_csv(t0)
    frame.loc[5, "chest_b.acc_x"] = np.nan
    frame.to_csv(t0, index=False)
    t1 = broken / "recordings" / "S1_T1_r2.csv"
    pd.read_csv(t1).drop(columns=["shank_l.gyr_z"]).to_csv(t1, index=False)
    before = tree_hashes(broken)
    result = run("check", broken)
    assert result.returncode == 1
    problems = problem_lines(result.stdout)
    assert len(problems) == 3, result.stdout
    assert "subjects.csv: row 1 (subject_id 'S1'), column 'height_cm': '-172.5'" in problems[0]
    assert "S1_T0_r1.csv: " in problems[1] and "'chest_b.acc_x' has 1 NaN" in problems[1] and "row 6" in problems[1]
    assert "S1_T1_r2.csv: " in problems[2] and "missing columns" in problems[2] and "shank_l': gyr_z" in problems[2]
    assert result.stdout.splitlines()[-1] == "broken: 3 problem(s) in 3 file(s); 3 of 3 recording file(s) read"
    assert [line.split(":")[0] for line in result.stderr.splitlines()] == ["check 1/3", "check 2/3", "check 3/3"]
    assert tree_hashes(broken) == before


def test_check_says_which_recordings_it_could_not_read(tmp_path):
    broken = tmp_path / "broken"
    shutil.copytree(EXAMPLE, broken)
    sensors = broken / "sensors.csv"
    sensors.write_text(sensors.read_text().replace("m/s^2", "furlongs").replace("lateral", ""))
    result = run("check", broken, "--quiet")
    assert result.returncode == 1
    problems = problem_lines(result.stdout)
    assert len(problems) == 2 and "'set': empty value" in problems[0] and "'acc_unit': 'furlongs'" in problems[1]
    assert any(line.startswith("not checked: no recording file was read: sensors.csv has problems")
               for line in result.stdout.splitlines())
    assert result.stdout.splitlines()[-1] == "broken: 2 problem(s) in 1 file(s); 0 of 3 recording file(s) read"


def test_check_of_a_missing_folder(tmp_path):
    result = run("check", tmp_path / "nowhere", "--quiet")
    assert result.returncode == 1
    assert problem_lines(result.stdout) == [f"problem: {tmp_path / 'nowhere'}: study folder does not exist"]
    assert "Traceback" not in result.stderr


def test_check_notes_a_test_without_segmentation_rule_and_stays_clean(tmp_path):
    study = tmp_path / "study"
    shutil.copytree(EXAMPLE, study)
    table = study / "recordings.csv"
    table.write_text(table.read_text().replace("S1,T1,2,", "S1,walk,2,"))
    result = run("check", study, "--quiet")
    assert result.returncode == 0, result.stdout
    notes = [line for line in result.stdout.splitlines() if line.startswith("note: ")]
    assert len(notes) == 1 and "recordings.csv: row 3, column 'test': 'walk' is not a test of the protocol" in notes[0]
    assert "only calibrate --auto uses these recordings" in notes[0]
