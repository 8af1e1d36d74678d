"""The reduction on Dask workers: identical to the serial one, the same errors, in the CLI and in prepare."""

from pathlib import Path

import pytest

from analysis.errors import CalibrationError, StudyError
from analysis.layout import load_study, write_recording
from analysis.simulate.cohort import SimulationOptions, generate_study
from analysis.study.parallel import connect, map_over_workers, reduce_study_parallel
from analysis.study.pipeline import prepare
from analysis.study.reduce import SegmentationSettings, reduce_study
from tests.study.reduced_equality import assert_same_reduction


@pytest.fixture(scope="module")
def client():
    """One local cluster of two worker threads for the module (processes are tested once, below)."""
    with connect(None, n_workers=2, processes=False) as running:
        yield running


@pytest.fixture(scope="module")
def small_cohort(tmp_path_factory) -> Path:
    """A simulated cohort of 2 subjects x 2 repetitions of T0-T6."""
    root = tmp_path_factory.mktemp("parallel") / "small"
    generate_study(root, SimulationOptions(n_subjects=2, repetitions=2))
    return root


def test_identical_to_the_serial_reduction(client, small_cohort):
    study = load_study(small_cohort, load_recordings=False)
    serial = reduce_study(study)
    assert len(serial.moments) > 100  # every sensor of every motion repetition
    assert_same_reduction(reduce_study_parallel(study, scheduler=client), serial)


def test_tests_and_settings_as_serially(client, small_cohort):
    study = load_study(small_cohort, load_recordings=False)
    settings = SegmentationSettings(window_s=0.3, threshold=0.15)
    serial = reduce_study(study, tests=["T4"], settings=settings)
    parallel = reduce_study_parallel(study, scheduler=client, tests=["T4"], settings=settings)
    assert {key[2] for key in parallel.moments} == {"T4"}
    assert_same_reduction(parallel, serial)


def test_an_eagerly_loaded_study_gives_the_same(client, study_dir):
    study = load_study(study_dir)  # recordings in memory: the workers read the files instead
    assert_same_reduction(reduce_study_parallel(study, scheduler=client), reduce_study(study))


def _error_of(call):
    with pytest.raises((StudyError, CalibrationError)) as caught:
        call()
    return caught.value


def test_an_invalid_recording_raises_the_serial_error(client, study_dir):
    path = study_dir / "recordings" / "S1_T1_r2.csv"
    lines = path.read_text().splitlines(keepends=True)
    fields = lines[5].split(",")
    fields[2] = "oops"
    lines[5] = ",".join(fields)
    path.write_text("".join(lines))
    study = load_study(study_dir, load_recordings=False)
    serial = _error_of(lambda: reduce_study(study))
    parallel = _error_of(lambda: reduce_study_parallel(study, scheduler=client))
    assert type(parallel) is type(serial) is StudyError
    assert str(parallel) == str(serial) and "S1_T1_r2.csv" in str(parallel)


def test_a_recording_that_cannot_be_reduced_raises_the_serial_error(client, study_dir):
    study = load_study(study_dir, load_recordings=False)
    recording = study.load_recording("S1", "T1", 1)  # a motion test with no movement at all
    still = {"time_s": recording.time_s}
    for sensor_id in recording.sensor_ids:
        row = study.sensors.set_index("sensor_id").loc[sensor_id]
        scale = 1.0 if row["acc_unit"] == "m/s^2" else 1 / 9.80665
        for axis, value in zip("xyz", (0.0, 0.0, 9.80665 * scale)):
            still[f"{sensor_id}.acc_{axis}"] = recording.time_s * 0 + value
            still[f"{sensor_id}.gyr_{axis}"] = recording.time_s * 0
    write_recording(study_dir / "recordings" / "S1_T1_r1.parquet", still)
    serial = _error_of(lambda: reduce_study(study))
    parallel = _error_of(lambda: reduce_study_parallel(study, scheduler=client))
    assert type(parallel) is type(serial)
    assert str(parallel) == str(serial)


def test_the_first_failure_in_the_serial_order_is_raised(client):
    def fail_on_odd(number):
        if number % 2:
            raise CalibrationError(f"item {number} fails")
        return number

    with pytest.raises(CalibrationError, match="^item 3 fails$"):
        map_over_workers(fail_on_odd, [0, 2, 3, 4, 5, 7], scheduler=client)
    assert map_over_workers(fail_on_odd, [4, 0, 2], scheduler=client) == [4, 0, 2]
    assert map_over_workers(fail_on_odd, [], scheduler=client) == []


def test_an_unknown_test_is_refused_before_any_task(client, study_dir):
    recordings = study_dir / "recordings.csv"
    recordings.write_text(recordings.read_text().replace("S1,T1,2,", "S1,T9,2,"))
    study = load_study(study_dir, load_recordings=False)
    serial = _error_of(lambda: reduce_study(study))
    assert str(_error_of(lambda: reduce_study_parallel(study, scheduler=client))) == str(serial)


def test_prepare_on_a_scheduler_with_and_without_the_cache(client, small_cohort, tmp_path, monkeypatch):
    from analysis import paths

    monkeypatch.setattr(paths, "REDUCED_CACHE_DIR", tmp_path / "cache")
    serial = prepare(small_cohort)
    parallel = prepare(small_cohort, scheduler=client)
    assert_same_reduction(parallel.reduced, serial.reduced)
    cached = prepare(small_cohort, scheduler=client, cache=True)
    assert_same_reduction(cached.reduced, serial.reduced)
    assert len(list((tmp_path / "cache").glob("*.pickle"))) == 1
    assert_same_reduction(prepare(small_cohort, cache=True).reduced, serial.reduced)  # the same entry


def test_worker_processes_of_a_local_cluster(study_dir):
    """The default: a new LocalCluster of worker processes, each reading its own recordings."""
    study = load_study(study_dir, load_recordings=False)
    assert_same_reduction(reduce_study_parallel(study, n_workers=2), reduce_study(study))
