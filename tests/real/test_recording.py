"""Tests of :mod:`analysis.real.recording`: the recording type, the readers' shared helpers
(no data needed) and :func:`~analysis.real.recording.to_study` on the example recordings
(marked ``real_data``: skipped when the shared data sets are absent)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from analysis.errors import ReaderError
from analysis.frames import parse_axis
from analysis.layout import load_study
from analysis.paths import ROOT
from analysis.real.recording import (
    PROVENANCE_FILE,
    RealRecording,
    SensorInfo,
    frozen,
    numeric_block,
    read_csv_table,
    sensor_table,
    to_study,
)

QUIET_S = 2.0  # every example recording starts with a few (nearly) still seconds


def right_axis_of(recording, sensor_id: str) -> str:
    return recording.sensors.set_index("sensor_id").loc[sensor_id, "right_axis"]


def constructed(name: str = "still", n: int = 300, seed: int = 0, sensor_ids=("a", "b")) -> RealRecording:
    """A recording at rest made up here: specific force +g up along z, small noise."""
    rng = np.random.default_rng(seed)
    info = SensorInfo("shank", "left", "left tibia", "+y", "made up for the test")
    return RealRecording(
        name=name,
        source="constructed in tests/real/test_recording.py",
        sampling_rate_hz=100.0,
        time_s=frozen(np.arange(n) / 100.0),
        acc={s: frozen([0.0, 0.0, 9.81] + rng.normal(0, 0.05, (n, 3))) for s in sensor_ids},
        gyr={s: frozen(rng.normal(0, 0.01, (n, 3))) for s in sensor_ids},
        orientation=None,
        sensors=sensor_table([(s, info) for s in sensor_ids], set_name="made_up", device="none",
                             ranges=(16.0, 2000.0), range_source="made up", gyr_source="measured"),
        subject_id="S1",
        test="T0",
        notes=("constructed",),
        interpolated={s: frozen(np.zeros(n, dtype=bool), dtype=bool) for s in sensor_ids},
    )


def test_recording_checks_shapes_and_keys_and_is_read_only():
    rec = constructed()
    assert rec.n_samples == 300 and rec.sensor_ids == ("a", "b")
    assert not rec.acc["a"].flags.writeable and rec.interpolated["a"].dtype == bool
    columns = rec.columns()
    assert list(columns)[:7] == ["time_s", "a.acc_x", "a.acc_y", "a.acc_z", "a.gyr_x", "a.gyr_y", "a.gyr_z"]
    np.testing.assert_array_equal(columns["b.gyr_y"], rec.gyr["b"][:, 1])
    fields = {f: getattr(rec, f) for f in ("name", "source", "sampling_rate_hz", "time_s", "acc", "gyr",
                                           "orientation", "sensors", "subject_id", "test")}
    with pytest.raises(ValueError, match=r"acc\['a'\] has shape \(299, 3\)"):
        RealRecording(**{**fields, "acc": {"a": rec.acc["a"][:-1], "b": rec.acc["b"]}})
    with pytest.raises(ValueError, match="keys differ"):
        RealRecording(**{**fields, "gyr": {"a": rec.gyr["a"]}})
    with pytest.raises(ValueError, match="orientation"):
        RealRecording(**{**fields, "orientation": {"a": np.zeros((300, 3))}})


def test_sensor_table_is_in_the_layout_units_with_provenance():
    table = constructed().sensors
    assert list(table["acc_unit"].unique()) == ["m/s^2"] and list(table["gyr_unit"].unique()) == ["rad/s"]
    assert table.loc[0, "acc_range_g"] == 16.0 and table.loc[0, "gyr_range_dps"] == 2000.0
    assert table.loc[1, "right_axis_source"] == "made up for the test"


def test_numeric_block_and_read_csv_table_name_the_file_and_cell(tmp_path: Path):
    path = tmp_path / "t.csv"
    path.write_text(" x , y\n1,2\n3,abc\n4,\n")
    frame = read_csv_table(path, "a test table")
    assert list(frame.columns) == ["x", "y"]
    np.testing.assert_array_equal(numeric_block(frame, ["x"], path, allow_nan=False), [[1.0], [3.0], [4.0]])
    with pytest.raises(ReaderError, match=r"t.csv: data row 2, column y: 'abc' is not a number"):
        numeric_block(frame, ["y"], path, allow_nan=True)
    frame.loc[1, "y"] = "5"
    assert np.isnan(numeric_block(frame, ["y"], path, allow_nan=True)[2, 0])
    with pytest.raises(ReaderError, match="data row 3, column y: missing or infinite"):
        numeric_block(frame, ["y"], path, allow_nan=False)
    with pytest.raises(ReaderError, match="file not found \\(a test table\\)"):
        read_csv_table(tmp_path / "absent.csv", "a test table")


def test_to_study_of_constructed_recordings_loads_with_the_same_values(tmp_path: Path):
    first, second = constructed("one", seed=1), constructed("two", seed=2)
    out = to_study([first, second], tmp_path / "study")
    study = load_study(out)
    assert study.recording_keys == [("S1", "T0", 1), ("S1", "T0", 2)]
    for rec, key in zip((first, second), study.recording_keys):
        np.testing.assert_array_equal(study.loaded_recordings[key].acc["a"], rec.acc["a"])
        np.testing.assert_array_equal(study.loaded_recordings[key].gyr["b"], rec.gyr["b"])
    provenance = (out / PROVENANCE_FILE).read_text()
    assert '"name": "two"' in provenance and '"constructed"' in provenance
    with pytest.raises(ReaderError, match="duplicate recording names"):
        to_study([first, first], tmp_path / "dup")
    with pytest.raises(ReaderError, match="no recordings"):
        to_study([], tmp_path / "none")
    with pytest.raises(ReaderError, match="file_format"):
        to_study(first, tmp_path / "x", file_format="xlsx")
    with pytest.raises(ReaderError, match="unknown recording"):
        to_study(first, tmp_path / "x", tests={"other": "T1"})
    with pytest.raises(ReaderError, match="different sensors"):
        to_study([first, constructed("three", sensor_ids=("a",))], tmp_path / "x")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["study"]  # nothing else written

@pytest.mark.real_data
@pytest.mark.parametrize("reader_fixture", ["opensense", "gaitmap_device", "gaitmap_foot", "mobgap"])
def test_every_reader_gives_gravity_as_the_quiet_stance_accelerometer_norm(request, reader_fixture):
    recordings = request.getfixturevalue(reader_fixture)
    for rec in recordings if isinstance(recordings, list) else [recordings]:
        still = rec.time_s - rec.time_s[0] < QUIET_S
        for sensor_id in rec.sensor_ids:
            norm = np.median(np.linalg.norm(rec.acc[sensor_id][still], axis=1))
            assert 9.3 < norm < 10.4, (rec.name, sensor_id, norm)


@pytest.mark.real_data
def test_to_study_writes_studies_that_load(tmp_path: Path, opensense, gaitmap_device, mobgap):
    cases = (("opensense", opensense), ("gaitmap", [gaitmap_device]), ("mobgap", mobgap))
    for name, recordings in cases:
        out = to_study(recordings, tmp_path / name)
        study = load_study(out)
        records = [recordings] if not isinstance(recordings, list) else recordings
        assert len(study.loaded_recordings) == len(records)
        assert (study.root / PROVENANCE_FILE).is_file()
        assert study.subjects[["age", "height_cm", "weight_kg"]].isna().all().all()
        for rec, key in zip(records, study.recording_keys):
            loaded = study.loaded_recordings[key]
            assert key[:2] == (rec.subject_id, rec.test)
            for sensor_id in rec.sensor_ids:
                np.testing.assert_array_equal(loaded.acc[sensor_id], rec.acc[sensor_id])
                np.testing.assert_array_equal(loaded.gyr[sensor_id], rec.gyr[sensor_id])
                expected = parse_axis(right_axis_of(rec, sensor_id))
                np.testing.assert_array_equal(study.right_axis_vector(sensor_id), expected)
    mobgap_study = load_study(tmp_path / "mobgap")
    assert list(mobgap_study.subjects["subject_id"]) == ["HA_001", "MS_001"]
    assert list(mobgap_study.recordings["repetition"]) == [1, 1, 1]
    # the gaitmap feet reach the 16 g accelerometer range in a few samples: flagged, loads
    report = load_study(tmp_path / "gaitmap").saturation_report()
    assert report["flagged"].all() and (report["acc_saturated_fraction"] < 0.01).all()
    # overrides, and a CSV export
    out = to_study(
        {"a": mobgap[1], "b": mobgap[1]},
        tmp_path / "csv",
        subject_id="S1",
        tests="T6",
        file_format="csv",
    )
    study = load_study(out)
    assert study.recording_keys == [("S1", "T6", 1), ("S1", "T6", 2)]


@pytest.mark.real_data
def test_to_study_refuses_unsafe_or_inconsistent_output(tmp_path: Path, opensense, mobgap):
    inside = ROOT / "data" / "to-study-test-must-not-exist"
    with pytest.raises(ReaderError, match="inside the repository"):
        to_study(mobgap, inside)
    assert not inside.exists()
    with pytest.raises(ReaderError, match="different sensors"):
        to_study([mobgap[0], opensense], tmp_path / "mixed")
    assert not (tmp_path / "mixed").exists()
    out = to_study(mobgap[1], tmp_path / "study")
    with pytest.raises(ReaderError, match="exists"):
        to_study(mobgap[1], out)
    to_study(mobgap[0], out, overwrite=True)
    assert load_study(out).recording_keys == [("HA_001", "Test11", 1)]
    other = tmp_path / "not_a_study"
    other.mkdir()
    (other / "keep.txt").write_text("x")
    with pytest.raises(ReaderError, match="not a study folder"):
        to_study(mobgap[1], other, overwrite=True)
    assert (other / "keep.txt").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["not_a_study", "study"]  # no leftovers
