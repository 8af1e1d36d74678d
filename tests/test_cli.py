"""The command line (``python -m analysis``), run as a user runs it: in a subprocess.

A tiny simulated study (one subject, T0 + two repetitions of T1 and T4) is written once;
``calibrate`` then ``apply`` must give body-frame recordings whose quiet-stance specific force
points up (body -z), without touching a byte of the input, and every bad input must end
with a one-line reason and a non-zero status.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis.calfile import read_calibration_file
from analysis.layout import load_study
from analysis.simulate.cohort import SimulationOptions, generate_study

EXAMPLE = Path(__file__).resolve().parent / "data" / "example_study"
SCHEMA = Path(__file__).resolve().parents[1] / "schemas" / "calibration.schema.json"
SUBCOMMANDS = ("check", "calibrate", "apply", "report", "simulate", "import")


def run(*args, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "analysis", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=300)


def tree_hashes(folder: Path) -> dict[str, str]:
    return {p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def assert_one_line_error(result: subprocess.CompletedProcess, *fragments: str) -> None:
    assert result.returncode != 0
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 or result.returncode == 2, result.stderr  # argparse prints usage + one error line
    assert "Traceback" not in result.stderr
    for fragment in fragments:
        assert fragment in result.stderr, result.stderr


@pytest.fixture(scope="module")
def study(tmp_path_factory) -> Path:
    options = SimulationOptions(n_subjects=1, repetitions=2, tests=("T1", "T4"))
    return generate_study(tmp_path_factory.mktemp("cli") / "sim", options)


@pytest.fixture(scope="module")
def calibrated(study, tmp_path_factory):
    """``calibrate`` (T1: the upper body and most of the legs) then ``apply``; hashes before and after."""
    work = tmp_path_factory.mktemp("cli_out")
    before = tree_hashes(study)
    cal = work / "cal.json"
    calibrate = run("calibrate", study, "--out", cal, "--static", "T0", "--motion", "T1")
    out = work / "body"
    apply = run("apply", study, cal, "--out", out)
    return {"cal": cal, "out": out, "calibrate": calibrate, "apply": apply, "before": before,
            "after": tree_hashes(study), "work": work}


def test_every_subcommand_has_help():
    for name in SUBCOMMANDS:
        result = run(name, "--help")
        assert result.returncode == 0, result.stderr
        assert f"imu-calib {name}" in result.stdout or name in result.stdout


def test_calibrate_then_apply_puts_quiet_stance_gravity_on_body_minus_z(calibrated, study):
    assert calibrated["calibrate"].returncode == 0, calibrated["calibrate"].stderr
    assert calibrated["apply"].returncode == 0, calibrated["apply"].stderr
    cal = read_calibration_file(calibrated["cal"])
    entries = {e["sensor_id"]: e for e in cal.calibrations}
    calibrated_ids = [s for s, e in entries.items() if e["status"] == "calibrated"]
    assert len(entries) == 18 and len(calibrated_ids) >= 8  # T1 calibrates the upper body at least
    applied = load_study(calibrated["out"])
    assert list(applied.sensor_ids) == calibrated_ids  # only calibrated sensors are written
    assert set(applied.sensors["right_axis"]) == {"+y"}
    t0 = applied.load_recording("S1", "T0", 1)
    for sensor_id in calibrated_ids:
        mean = t0.acc[sensor_id].mean(axis=0)
        angle = np.degrees(np.arccos(-mean[2] / np.linalg.norm(mean)))
        assert angle < 0.5, (sensor_id, angle)


def test_applied_data_are_the_matrix_times_the_sensor_data(calibrated, study):
    cal = read_calibration_file(calibrated["cal"])
    original = load_study(study, load_recordings=False).load_recording("S1", "T1", 2)
    applied = load_study(calibrated["out"], load_recordings=False).load_recording("S1", "T1", 2)
    np.testing.assert_array_equal(applied.time_s, original.time_s)
    for sensor_id in applied.sensor_ids:
        matrix = cal.matrix("S1", sensor_id)
        np.testing.assert_allclose(applied.acc[sensor_id], original.acc[sensor_id] @ matrix.T, atol=1e-9)
        np.testing.assert_allclose(applied.gyr[sensor_id], original.gyr[sensor_id] @ matrix.T, atol=1e-12)


def test_input_folder_is_unchanged(calibrated):
    assert calibrated["before"] == calibrated["after"]


def test_calibration_file_lists_inputs_with_hashes_and_refusals_with_reasons(calibrated, study):
    doc = json.loads(calibrated["cal"].read_text())
    paths = {item["path"]: item["sha256"] for item in doc["inputs"]}
    hashes = tree_hashes(study)
    assert {"subjects.csv", "sensors.csv", "recordings.csv"} <= set(paths)
    assert {p for p in paths if p.startswith("recordings/")} == {
        "recordings/S1/T0_r1.parquet", "recordings/S1/T1_r1.parquet", "recordings/S1/T1_r2.parquet"}
    assert all(hashes[p] == h for p, h in paths.items())
    for entry in doc["calibrations"]:
        spread = entry["uncertainty_deg"]
        if entry["status"] == "calibrated":  # bootstrap over the two repetitions used
            assert spread["n_units"] == len(entry["repetitions_used"]) == 2
            assert spread["heading"] is not None and 0 <= spread["heading"] <= spread["total"] + 1e-9
            assert spread["units_to_halve"] == 4 * spread["n_units"]
            # the accuracy bound: the precision and the planes' disagreement in quadrature
            assert spread["model"] == pytest.approx(entry["quality"]["plane_agreement_deg"])
            assert spread["accuracy_total"] == pytest.approx(np.hypot(spread["total"], spread["model"]))
        else:
            assert spread["heading"] is None and spread["reason"]
        if entry["status"] == "refused":
            assert entry["reason"] and entry["matrix"] is None
        else:
            assert entry["repetitions_used"] == [{"test": "T1", "repetition": 1}, {"test": "T1", "repetition": 2}]
            assert entry["sign_rule"] == "right_axis" and entry["sign_resolved"] is True


def test_calibration_file_validates_against_the_schema(calibrated):
    jsonschema = pytest.importorskip("jsonschema")
    schema = json.loads(SCHEMA.read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    jsonschema.Draft202012Validator(schema).validate(json.loads(calibrated["cal"].read_text()))


def test_calibrate_is_deterministic_except_created(calibrated, study):
    again = calibrated["work"] / "again.json"
    result = run("calibrate", study, "--out", again, "--motion", "T1", "--quiet")
    assert result.returncode == 0, result.stderr
    first, second = json.loads(calibrated["cal"].read_text()), json.loads(again.read_text())
    first.pop("created"), second.pop("created")
    assert first == second


def test_subject_sensor_and_repetition_selection(calibrated, study):
    out = calibrated["work"] / "one.json"
    result = run("calibrate", study, "--out", out, "--motion", "T4", "T1", "--sensor", "fb_shank_l",
                 "--repetitions", "2", "--quiet")
    assert result.returncode == 0, result.stderr
    (entry,) = read_calibration_file(out).calibrations
    assert entry["sensor_id"] == "fb_shank_l"
    assert entry["repetitions_used"] == [{"test": "T1", "repetition": 2}, {"test": "T4", "repetition": 2}]
    assert entry["tests_used"] == ["T1", "T4"]


def test_report_prints_every_sensor(calibrated):
    result = run("report", calibrated["cal"])
    assert result.returncode == 0, result.stderr
    doc = json.loads(calibrated["cal"].read_text())
    lines = result.stdout.splitlines()
    for entry in doc["calibrations"]:
        row = [line for line in lines if line.startswith("S1 ") and f" {entry['sensor_id']} " in line]
        assert len(row) == 1 and entry["status"] in row[0]
        if entry["status"] == "refused":
            assert entry["reason"] in row[0]


def test_apply_refuses_the_input_folder_and_an_existing_output(calibrated, study):
    cal = calibrated["cal"]
    for target in (study, study / "calibrated"):
        result = run("apply", study, cal, "--out", target, "--force")
        assert_one_line_error(result, "input")
    before = tree_hashes(calibrated["out"])
    result = run("apply", study, cal, "--out", calibrated["out"])
    assert_one_line_error(result, "exists", "--force")
    assert tree_hashes(calibrated["out"]) == before
    assert tree_hashes(study) == calibrated["before"]


def test_apply_force_replaces_a_previous_output(calibrated, study, tmp_path):
    out = tmp_path / "body"
    shutil.copytree(calibrated["out"], out)
    (out / "stale.txt").write_text("from an earlier run")
    result = run("apply", study, calibrated["cal"], "--out", out, "--force", "--quiet")
    assert result.returncode == 0, result.stderr
    assert not (out / "stale.txt").exists() and (out / "recordings.csv").is_file()
    other = tmp_path / "not_a_study"
    other.mkdir()
    (other / "notes.txt").write_text("keep me")
    result = run("apply", study, calibrated["cal"], "--out", other, "--force")
    assert_one_line_error(result, "not a study folder")
    assert (other / "notes.txt").read_text() == "keep me"


@pytest.mark.parametrize("args, fragments, status", [
    ((), ("COMMAND",), 2),
    (("calibrate", "{study}", "--out", "{tmp}/c.json"), ("--motion",), 2),
    (("calibrate", "{study}", "--motion", "T1"), ("--out",), 2),
    (("calibrate", "{study}", "--out", "{tmp}/c.json", "--motion", "T5"), ("--motion T5", "T0, T1, T4"), 1),
    (("calibrate", "{study}", "--out", "{tmp}/c.json", "--motion", "T1", "--sensor", "nose"), ("nose",), 1),
    (("calibrate", "{study}", "--out", "{tmp}/c.json", "--motion", "T1", "--static", "T9"), ("--static T9",), 1),
    (("calibrate", "{tmp}/missing", "--out", "{tmp}/c.json", "--motion", "T1"), ("does not exist",), 1),
    (("calibrate", "{study}", "--out", "{study}/c.json", "--motion", "T1"), ("inside the input",), 1),
    (("calibrate", "{study}", "--auto"), ("--out",), 2),
    (("report", "{study}/sensors.csv"), ("not JSON",), 1),
    (("apply", "{study}", "{tmp}/missing.json", "--out", "{tmp}/o"), ("missing.json",), 1),
    (("simulate", "{study}"), ("exists",), 1),
    (("import", "opensense", "{tmp}/nowhere", "--out", "{tmp}/o"), ("does not exist",), 1),
    (("import", "mobilised", "{tmp}", "--out", "{tmp}/o"), ("no *.csv",), 1),
])
def test_bad_input_exits_non_zero_with_a_one_line_reason(study, tmp_path, args, fragments, status):
    before = tree_hashes(study)
    result = run(*(a.format(study=study, tmp=tmp_path) for a in args))
    assert result.returncode == status, result.stderr
    assert_one_line_error(result, *fragments)
    assert tree_hashes(study) == before


def test_simulate_writes_a_study_that_checks(tmp_path):
    out = tmp_path / "sim"
    result = run("simulate", out, "--subjects", "1", "--repetitions", "1", "--tests", "T1", "--seed", "3",
                 "--quiet")
    assert result.returncode == 0, result.stderr
    study = load_study(out, load_recordings=False)
    assert sorted(set(study.recordings["test"])) == ["T0", "T1"]
    assert run("check", out, "--quiet").returncode == 0


def test_import_mobilised_file(tmp_path):
    rng = np.random.default_rng(0)
    n = 300
    frame = pd.DataFrame({"samples": np.arange(n)})
    # lower back at rest: mobgap frame x up, so specific force +1 g on x
    acc = np.column_stack([np.ones(n), np.zeros(n), np.zeros(n)]) + rng.normal(0, 0.01, (n, 3))
    gyr = rng.normal(0, 0.5, (n, 3))
    for i, axis in enumerate("xyz"):
        frame[f"acc_{axis}"] = acc[:, i]
        frame[f"gyr_{axis}"] = gyr[:, i]
    source = tmp_path / "HA_001_TimeMeasure1_Test5_Trial1.csv"
    frame.to_csv(source, index=False)
    out = tmp_path / "imported"
    result = run("import", "mobilised", source, "--out", out)
    assert result.returncode == 0, result.stderr
    study = load_study(out)
    assert list(study.sensor_ids) == ["lower_back"]
    recording = next(iter(study.loaded_recordings.values()))
    np.testing.assert_allclose(recording.acc["lower_back"].mean(axis=0), acc.mean(axis=0) * 9.80665, rtol=1e-6)


def test_import_csv_folder_with_a_column_map(tmp_path):
    rng = np.random.default_rng(1)
    n = 200
    source = tmp_path / "exports"
    source.mkdir()
    acc_g = np.tile([0.0, 0.0, 1.0], (n, 1)) + rng.normal(0, 0.01, (n, 3))
    for name in ("trial_a", "trial_b"):
        frame = pd.DataFrame(np.column_stack([acc_g, rng.normal(0, 2.0, (n, 3))]),
                             columns=["ax", "ay", "az", "gx", "gy", "gz"])
        frame.to_csv(source / f"{name}.csv", index=False)
    column_map = tmp_path / "map.json"
    column_map.write_text(json.dumps({
        "sampling_rate_hz": 50, "acc_unit": "g", "gyr_unit": "deg/s", "subject_id": "P1", "test": "walk",
        "sensors": {"imu1": {"acc": ["ax", "ay", "az"], "gyr": ["gx", "gy", "gz"], "segment": "waist"}}}))
    before = tree_hashes(source)
    out = tmp_path / "imported"
    result = run("import", "csv", source, "--map", column_map, "--out", out)
    assert result.returncode == 0, result.stderr
    study = load_study(out)
    assert list(study.sensor_ids) == ["imu1"]
    assert sorted(study.recordings["repetition"]) == [1, 2] and set(study.recordings["test"]) == {"walk"}
    recording = next(iter(study.loaded_recordings.values()))
    np.testing.assert_allclose(recording.acc["imu1"], acc_g * 9.80665, rtol=1e-6)
    assert tree_hashes(source) == before
    # without --map, or with a map naming a column the files lack: one-line errors, exit 1
    result = run("import", "csv", source, "--out", tmp_path / "o2")
    assert_one_line_error(result, "--map")
    column_map.write_text(json.dumps({"sampling_rate_hz": 50, "sensors": {
        "imu1": {"acc": ["ax", "ay", "az"], "gyr": ["gx", "gy", "gq"]}}}))
    result = run("import", "csv", source, "--map", column_map, "--out", tmp_path / "o3")
    assert_one_line_error(result, "trial_a.csv", "'gq'")


def test_report_into_a_closed_pipe_is_not_an_error(calibrated, tmp_path):
    # `imu-calib report cal.json | head -1`: the reader leaves after one line; the report of a
    # large study (here 400 copies of the subject) is far longer than a pipe's buffer
    doc = json.loads(calibrated["cal"].read_text())
    doc["calibrations"] = [{**entry, "subject_id": f"S{copy}"} for copy in range(400) for entry in doc["calibrations"]]
    large = tmp_path / "large.json"
    large.write_text(json.dumps(doc))
    command = [sys.executable, "-m", "analysis", "report", str(large)]
    with subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE) as process:
        first = process.stdout.readline()
        process.stdout.close()
        stderr = process.stderr.read().decode()
        status = process.wait()
    assert first.startswith(b"calibration file")
    assert status == 0 and "Broken pipe" not in stderr and "Traceback" not in stderr


@pytest.mark.parametrize("raised, status, fragment", [
    (KeyError("tex"), 70, "internal error (a bug of this package"),
    (KeyboardInterrupt(), 130, "stopped; every output is whole or was not written"),
])
def test_a_bug_or_a_stop_is_one_line_not_a_traceback(monkeypatch, capsys, tmp_path, raised, status, fragment):
    from analysis import cli

    def handler(args):
        raise raised

    parser = cli.build_parser("imu-calib")
    monkeypatch.setattr(cli, "build_parser", lambda prog: parser)
    parser._subparsers._group_actions[0].choices["report"].set_defaults(handler=handler)
    monkeypatch.delenv("IMU_CALIB_TRACEBACK", raising=False)
    assert cli.main(["report", str(tmp_path / "c.json")]) == status
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and fragment in err and "Traceback" not in err
    if isinstance(raised, KeyError):
        monkeypatch.setenv("IMU_CALIB_TRACEBACK", "1")
        with pytest.raises(KeyError):
            cli.main(["report", str(tmp_path / "c.json")])


def test_every_estimator_is_an_option_and_is_recorded(calibrated, study):
    """Issue 11: each plane source and the robust weighting from the command line, recorded in the file."""
    from analysis.method.rotations import angle_between

    paper = {e["sensor_id"]: e for e in read_calibration_file(calibrated["cal"]).calibrations}
    out = calibrated["work"] / "combined.json"
    result = run("calibrate", study, "--out", out, "--motion", "T1", "--plane-source", "combined",
                 "--repetition-weighting", "robust", "--sensor", "fb_head", "--quiet")
    assert result.returncode == 0, result.stderr
    written = json.loads(out.read_text())
    assert written["options"]["calibration"]["plane_source"] == "combined"
    assert written["options"]["calibration"]["repetition_weighting"] == "robust"
    (entry,) = read_calibration_file(out).calibrations
    assert entry["quality"]["plane_source"] == "combined"
    # another estimator of the same motion: close to the paper's, not the same numbers
    difference = float(angle_between(np.array(entry["matrix"]), np.array(paper["fb_head"]["matrix"])))
    assert 0.0 < difference < 10.0
    bad = run("calibrate", study, "--out", calibrated["work"] / "x.json", "--repetition-weighting", "huber")
    assert_one_line_error(bad, "repetition-weighting")
