"""``imu-calib calibrate --scheduler``: the recordings read and reduced on Dask workers, the same file and errors."""

from __future__ import annotations

import json

import pytest

from analysis.simulate.cohort import SimulationOptions, generate_study
from tests.test_cli import assert_one_line_error, run, tree_hashes


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    options = SimulationOptions(n_subjects=1, repetitions=2, tests=("T1", "T4"))
    return generate_study(tmp_path_factory.mktemp("cli_parallel") / "sim", options)


@pytest.fixture(scope="module")
def scheduler_address():
    """A scheduler on the loopback address with worker threads in this process (fast to start)."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False, protocol="tcp", host="127.0.0.1",
                      dashboard_address=":0") as cluster:
        yield cluster.scheduler_address


def _calibration(path) -> dict:
    found = json.loads(path.read_text())
    found.pop("created")
    return found


@pytest.fixture(scope="module")
def serial(study, tmp_path_factory):
    out = tmp_path_factory.mktemp("cli_serial") / "cal.json"
    result = run("calibrate", study, "--out", out, "--motion", "T1", "T4", "--quiet")
    assert result.returncode == 0, result.stderr
    return _calibration(out)


def test_a_scheduler_address_gives_the_same_calibration_file(study, serial, scheduler_address, tmp_path):
    before = tree_hashes(study)
    out = tmp_path / "cal.json"
    result = run("calibrate", study, "--out", out, "--motion", "T1", "T4", "--scheduler", scheduler_address)
    assert result.returncode == 0, result.stderr
    assert f"on {scheduler_address} (Dask)" in result.stderr
    assert _calibration(out) == serial
    assert tree_hashes(study) == before


def test_a_local_cluster_of_processes_gives_the_same_calibration_file(study, serial, tmp_path):
    out = tmp_path / "cal.json"
    result = run("calibrate", study, "--out", out, "--motion", "T1", "T4", "--quiet", "--scheduler", "local")
    assert result.returncode == 0, result.stderr
    assert _calibration(out) == serial


def test_a_bad_recording_gives_the_serial_error(study, scheduler_address, tmp_path):
    import shutil

    broken = tmp_path / "broken"
    shutil.copytree(study, broken)
    target = broken / "recordings" / "S1" / "T4_r2.parquet"
    target.write_bytes(b"PAR1 not really a parquet file")
    serial = run("calibrate", broken, "--out", tmp_path / "a.json", "--motion", "T1", "T4", "--quiet")
    parallel = run("calibrate", broken, "--out", tmp_path / "b.json", "--motion", "T1", "T4", "--quiet",
                   "--scheduler", scheduler_address)
    assert_one_line_error(serial, "T4_r2.parquet")
    assert parallel.returncode == serial.returncode == 1
    assert parallel.stderr == serial.stderr
    assert not (tmp_path / "b.json").exists()


def test_auto_refuses_a_scheduler(study, tmp_path):
    result = run("calibrate", study, "--auto", "--out", tmp_path / "cal.json", "--scheduler", "local")
    assert result.returncode == 2
    assert "--scheduler applies to labelled tests" in result.stderr
