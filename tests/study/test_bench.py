"""The benchmark (``make bench``): the naive baseline's identity with the project's tables, the entry point."""

from __future__ import annotations

import hashlib
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from analysis.errors import CalibrationError, InputError
from analysis.layout import load_study
from analysis.simulate.cohort import SimulationOptions, generate_study
from analysis.study import bench
from analysis.study.naive import naive_angle_tables, naive_matrix
from analysis.study.objectives import calibrate_study, convergence_table, cross_test_table
from analysis.study.reduce import reduce_study

G = 9.81


def _rotation(axis, angle_rad):
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle_rad) * k + (1 - np.cos(angle_rad)) * k @ k


@pytest.fixture(scope="module")
def small_study(tmp_path_factory):
    """1 subject, 4 repetitions of a trunk, a thigh and a leg test: every kind of table has rows."""
    return generate_study(tmp_path_factory.mktemp("bench") / "study",
                          SimulationOptions(n_subjects=1, repetitions=4, tests=("T1", "T3", "T5")))


def _files_digest(folder):
    return {p.relative_to(folder): hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.rglob("*"))
            if p.is_file()}


# --- the naive matrix: known answers -------------------------------------------------------


def test_naive_matrix_recovers_a_known_mounting():
    """Samples in the body's x-z (sagittal) plane seen by a rotated sensor give that sensor's calibration."""
    truth = _rotation([0.3, -0.5, 0.8], 1.1)  # body <- sensor: rows are the body axes in the sensor frame
    phase = np.linspace(0, 4 * np.pi, 400)
    # specific force in the body frame (x forward, y right, z down): at rest +9.81 m/s^2 up, i.e. -z
    body = np.column_stack([3.0 * np.sin(phase), np.zeros_like(phase), -G + 2.0 * np.cos(phase)])
    sensor = body @ truth  # a_sensor = truth^T a_body, row-wise
    vertical = truth[2]  # i_z0, down
    hint = truth[1] + np.array([0.2, -0.1, 0.1])  # roughly right
    matrix = naive_matrix(sensor, vertical, hint)
    np.testing.assert_allclose(matrix, truth, atol=1e-12)
    # the opposite hint flips the medial-lateral axis and so the forward one; the vertical stays
    flipped = naive_matrix(sensor, vertical, -hint)
    np.testing.assert_allclose(flipped, truth * np.array([[-1.0], [-1.0], [1.0]]), atol=1e-12)
    # at rest a sensor reads +9.81 up: the body applies the calibration back to gravity along -z
    np.testing.assert_allclose(matrix @ (np.array([0.0, 0.0, -G]) @ truth), [0.0, 0.0, -G], atol=1e-12)


def test_naive_matrix_refuses_as_the_method_does():
    still = np.tile([0.0, 0.0, -G], (200, 1))
    with pytest.raises(CalibrationError, match="too little motion"):
        naive_matrix(still, np.array([0.0, 0.0, 1.0]), "+y")
    rng = np.random.default_rng(3)
    with pytest.raises(CalibrationError, match="no predominant plane"):
        naive_matrix(rng.normal(size=(500, 3)), np.array([0.0, 0.0, 1.0]), "+y")
    phase = np.linspace(0, 2 * np.pi, 300)
    horizontal = np.column_stack([np.sin(phase), np.cos(phase), np.zeros_like(phase)]) * 3  # normal = vertical
    with pytest.raises(CalibrationError, match="from the vertical"):
        naive_matrix(horizontal, np.array([0.0, 0.0, 1.0]), "+x")
    with pytest.raises(CalibrationError, match="fewer than"):
        naive_matrix(horizontal[:3], np.array([0.0, 0.0, 1.0]), "+y")


# --- identity with the project's tables ----------------------------------------------------


def test_naive_baseline_gives_the_project_angles(small_study):
    study = load_study(small_study, load_recordings=False)
    recordings = [study.load_recording(r.subject_id, r.test, r.repetition) for r in study.recordings.itertuples()]
    calibrations = calibrate_study(study, reduce_study(study))
    project = {kind: convergence_table(calibrations, kind) for kind in ("incremental", "to_last", "retest")}
    project["cross_test"] = cross_test_table(calibrations)
    naive = naive_angle_tables(study, recordings)
    keys = {"incremental": ["tex", "subset", "superset"], "to_last": ["tex", "subset"],
            "retest": ["tex", "subset_a", "subset_b"], "cross_test": ["tex_pair"]}
    for kind, columns in keys.items():
        columns = ["subject_id", "sensor_id", *columns]
        assert len(project[kind]) > 0, kind
        ours = project[kind].sort_values(columns, ignore_index=True)
        theirs = naive[kind].sort_values(columns, ignore_index=True)
        pd.testing.assert_frame_equal(ours[columns], theirs[columns])  # the same rows
        np.testing.assert_allclose(theirs["angle_deg"], ours["angle_deg"], rtol=0, atol=1e-9, err_msg=kind)
    # one PCA per distinct subset: 2^4 - 1 subsets of each calibrated (sensor, test)
    assert int(naive["n_pca"]["n_pca"].iloc[0]) == 15 * len(calibrations.subsets)
    assert bench.compare_angles(naive, project)["retest"]["max_difference_deg"] < 1e-9


def test_compare_angles_sees_a_difference_and_a_missing_row():
    project = {kind: pd.DataFrame({"subject_id": ["S1", "S1"], "sensor_id": ["a", "b"], "tex": "T1",
                                   "subset": ["{R1}", "{R1}"], "superset": ["{R1,R2}"] * 2,
                                   "subset_a": "{R1}", "subset_b": "{R2}", "tex_pair": "T1-T2",
                                   "angle_deg": [1.0, 2.0]}) for kind in bench._ANGLE_KEYS}
    naive = {kind: frame.copy() for kind, frame in project.items()}
    naive["to_last"].loc[1, "angle_deg"] = 2.5
    naive["retest"] = naive["retest"].iloc[:1]
    result = bench.compare_angles(naive, project)
    assert result["incremental"] == {"project_rows": 2, "naive_rows": 2, "matched": 2, "max_difference_deg": 0.0}
    assert result["to_last"]["max_difference_deg"] == pytest.approx(0.5)
    assert (result["retest"]["naive_rows"], result["retest"]["matched"]) == (1, 1)


def test_peak_rss_counts_this_process_pages():
    # in a fresh process: in this one an earlier test may have set a higher peak already (the peak is a
    # high-water mark, so 80 MB more in use need not raise it)
    code = ("import numpy as np; from analysis.study.bench import peak_rss_mb; before = peak_rss_mb(); "
            "block = np.ones(80 * 2**20 // 8); print(peak_rss_mb() - before, block[-1])")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    grown_mb, touched = done.stdout.split()
    assert float(touched) == 1.0 and float(grown_mb) > 70


def test_a_worker_does_not_inherit_the_parents_peak():
    block = np.ones(300 * 2**20 // 8)  # the parent holds 300 MB
    done = subprocess.run([sys.executable, "-c", "from analysis.study.bench import peak_rss_mb; print(peak_rss_mb())"],
                          capture_output=True, text=True, check=True)
    assert float(done.stdout) < 250 * (block[0] == 1.0)


# --- targets -------------------------------------------------------------------------------


def _frame(**seconds):
    rows = [bench._row("stage", name, seconds=value) for name, value in seconds.items()]
    rows += [bench._row("cohort", f"cohort_{n}", subjects=n, peak_rss_mb=mb) for n, mb in ((5, 200.0), (100, 250.0))]
    return pd.DataFrame(rows, columns=list(bench.COLUMNS))


def test_targets_table_known_ratios():
    met = bench.targets_table(_frame(io_floor=2.0, load_validate=2.4, analysis=0.1, naive_pca=3.0))
    assert met["measured"].iloc[:4].tolist() == pytest.approx([0.05, 30.0, 1.2, 1.25])
    assert met["met"].iloc[:4].tolist() == ["yes"] * 4
    assert met["met"].iloc[4].startswith("not measured")
    missed = bench.targets_table(_frame(io_floor=1.0, load_validate=4.0, analysis=0.5, naive_pca=5.0))
    assert missed["measured"].iloc[:3].tolist() == pytest.approx([0.5, 10.0, 4.0])
    assert missed["met"].iloc[:3].tolist() == ["no"] * 3
    without = bench.targets_table(_frame(io_floor=1.0, load_validate=1.0))
    assert without["met"].iloc[0] == "not measured"


# --- the entry point -----------------------------------------------------------------------


@pytest.mark.slow  # ~7 s: two fresh worker processes
def test_bench_entry_on_a_tiny_study(tmp_path, capsys):
    study = generate_study(tmp_path / "tiny", SimulationOptions(n_subjects=1, repetitions=2, tests=("T1", "T5")))
    before = _files_digest(study)
    figures, build = tmp_path / "figures", tmp_path / "build"
    status = bench.main(["--study", str(study), "--repeat", "1", "--cohorts", "1,2", "--cohort-repetitions", "2",
                         "--cohort-tests", "T1", "--figures-dir", str(figures), "--json", str(build / "bench.json"),
                         "--build-dir", str(build)])
    assert status == 0
    frame = pd.read_csv(figures / "benchmark.csv", keep_default_na=False, na_values=[""])
    assert tuple(frame.columns) == bench.COLUMNS
    assert frame["name"].tolist() == ["io_floor", "load_validate", "load_one_at_a_time", "reduce", "compare",
                                      "analysis", "naive_pca", "cohort_1", "cohort_2"]
    assert (frame["seconds"] > 0).all()
    naive = frame.set_index("name").loc["naive_pca"]
    assert naive["max_difference_deg"] < 1e-9
    assert "DIFFER" not in naive["note"]
    cohorts = frame[frame["kind"] == "cohort"]
    assert cohorts["subjects"].tolist() == [1, 2]
    assert cohorts["recordings"].tolist() == [3, 6]  # T0 and 2 repetitions of T1 per subject
    assert (cohorts["peak_rss_mb"] > 10).all() and (cohorts["generate_seconds"] > 0).all()
    assert not list(build.glob("bench-cohort*"))  # the temporary cohorts are removed
    for suffix in ("md", "png", "pdf"):
        assert (figures / f"benchmark.{suffix}").stat().st_size > 0
    text = (figures / "benchmark.md").read_text()
    assert "## Machine" in text and "numpy" in text and "skipped" in text
    assert (build / "bench.json").exists()
    assert _files_digest(study) == before  # the input folder is not modified
    assert "naive_pca" in capsys.readouterr().out


def test_bench_refuses_bad_arguments(tmp_path):
    with pytest.raises(InputError, match="no such study folder"):
        bench.main(["--study", str(tmp_path / "absent"), "--cohorts", ""])
    with pytest.raises(InputError, match="--repeat"):
        bench.main(["--study", str(tmp_path), "--repeat", "0"])
    with pytest.raises(SystemExit):
        bench.main(["--cohorts", "5,x"])
    with pytest.raises(SystemExit):
        bench.main(["--cohorts", "0"])


def test_peer_install_failure_is_reported_and_the_run_continues(small_study, tmp_path, monkeypatch, capsys):
    calls = []

    def fake_run(command, **kwargs):
        calls.append(command)
        if "venv" in command:
            (tmp_path / "bench-peers" / "bin").mkdir(parents=True)
            (tmp_path / "bench-peers" / "bin" / "python").touch()
        if "install" in command:
            return subprocess.CompletedProcess(command, 1, "", "ERROR: No matching distribution found for gaitmap")
        return subprocess.CompletedProcess(command, 0 if "venv" in command else 1, "", "ModuleNotFoundError")

    monkeypatch.setattr(bench.subprocess, "run", fake_run)
    row = bench.peer_row(load_study(small_study, load_recordings=False), tmp_path)
    assert row["name"] == "gaitmap_pca" and np.isnan(row["seconds"])
    assert row["note"].startswith("pip install gaitmap failed (status 1): ERROR: No matching distribution")
    assert "continuing without the peer" in capsys.readouterr().err
    assert any("install" in command for command in calls)


def test_kept_cohorts_are_reused_until_the_simulator_changes(tmp_path, monkeypatch):
    kept, build = tmp_path / "kept", tmp_path / "build"
    generated = []
    real_generate = generate_study

    def counting_generate(folder, options, **kwargs):
        generated.append(options.n_subjects)
        return real_generate(folder, options, **kwargs)

    monkeypatch.setattr("analysis.simulate.cohort.generate_study", counting_generate)
    first = bench.cohort_rows((1,), repetitions=1, tests=("T1",), build_dir=build, cohort_dir=kept)
    second = bench.cohort_rows((1,), repetitions=1, tests=("T1",), build_dir=build, cohort_dir=kept)
    assert generated == [1]  # the second run reused the kept cohort
    assert second[0]["generate_seconds"] == first[0]["generate_seconds"]
    assert "kept from an earlier run" in second[0]["note"] and "kept" not in first[0]["note"]
    assert second[0]["recordings"] == first[0]["recordings"] == 2
    other_options = bench.cohort_rows((1,), repetitions=2, tests=("T1",), build_dir=build, cohort_dir=kept)
    assert generated == [1, 1] and other_options[0]["recordings"] == 3
    stopped = kept / "cohort1-stopped"  # a generation stopped before its stamp: left alone
    (stopped / "study").mkdir(parents=True)
    stale = sorted(kept.glob("cohort1-*"))
    monkeypatch.setattr("analysis.simulate.kept.simulator_version", lambda: "changed")
    bench.cohort_rows((1,), repetitions=1, tests=("T1",), build_dir=build, cohort_dir=kept)
    assert generated == [1, 1, 1]  # another simulator: generated again
    left = sorted(kept.glob("cohort1-*"))
    # the stale cohort of these options is removed; the other options' and the unstamped folder stay
    assert len(left) == 3 and stopped in left and len(set(stale) & set(left)) == 2
    bench.cohort_rows((1,), repetitions=1, tests=("T1",), build_dir=build, cohort_dir=kept)
    assert generated == [1, 1, 1]  # the new one is reused


def test_interleaved_stages_run_side_by_side_and_keep_their_best(monkeypatch):
    from analysis.study import bench

    clock = [0.0]  # a fake clock: each stage advances it by its duration of that round
    monkeypatch.setattr(bench.time, "perf_counter", lambda: clock[0])
    calls = []
    durations = iter([3.0, 1.0, 0.5, 2.0])  # first stage: 3 s then 0.5 s; second: 1 s then 2 s

    def stage(name):
        def run():
            calls.append(name)
            clock[0] += next(durations)
            return len(calls)
        return run

    (first, first_result), (second, second_result) = bench._interleaved_best([stage("a"), stage("b")], 2)
    assert calls == ["a", "b", "a", "b"]  # a round runs each stage once, in order
    assert (first, second) == (0.5, 1.0)  # each stage's best round
    assert (first_result, second_result) == (3, 4)  # the last round's results
