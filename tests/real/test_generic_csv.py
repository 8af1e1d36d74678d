"""Tests for analysis.real.generic_csv: a hand-made CSV export read with a column map."""

from __future__ import annotations

import json

import numpy as np
import pytest

from analysis.errors import ReaderError
from analysis.frames import STANDARD_GRAVITY_M_S2
from analysis.layout import load_study
from analysis.real import read_csv_recording, to_study

N = 50
RATE_HZ = 100.0


def write_export(folder, *, time_ms=True):
    """Two IMUs: 'A' in g and deg/s, 'B' in m/s^2 and rad/s; a time column in ms."""
    rng = np.random.default_rng(5)
    a_acc_g = np.tile([0.0, 0.0, 1.0], (N, 1)) + rng.normal(0.0, 0.01, (N, 3))
    a_gyr_dps = rng.normal(0.0, 5.0, (N, 3))
    b_acc = np.tile([0.0, -9.81, 0.0], (N, 1)) + rng.normal(0.0, 0.1, (N, 3))
    b_gyr = rng.normal(0.0, 0.1, (N, 3))
    header = ["t_ms", "ax", "ay", "az", "gx", "gy", "gz", "b_ax", "b_ay", "b_az", "b_gx", "b_gy", "b_gz"]
    time = np.arange(N) * (1000.0 / RATE_HZ) + 1234.0
    rows = np.column_stack([time, a_acc_g, a_gyr_dps, b_acc, b_gyr])
    path = folder / "walk_01.csv"
    lines = [",".join(header)] + [",".join(f"{v:.9g}" for v in row) for row in rows]
    path.write_text("\n".join(lines) + "\n")
    return path, {"a_acc_g": a_acc_g, "a_gyr_dps": a_gyr_dps, "b_acc": b_acc, "b_gyr": b_gyr}


def column_map(**overrides):
    base = {
        "time_column": "t_ms", "time_unit": "ms", "acc_unit": "g", "gyr_unit": "deg/s",
        "subject_id": "S01", "test": "walk",
        "sensors": {
            "A": {"acc": ["ax", "ay", "az"], "gyr": ["gx", "gy", "gz"], "segment": "shank", "side": "right",
                  "right_axis": "-z", "acc_range_g": 8, "gyr_range_dps": 1000},
            "B": {"acc": ["b_ax", "b_ay", "b_az"], "gyr": ["b_gx", "b_gy", "b_gz"], "acc_unit": "m/s^2",
                  "gyr_unit": "rad/s", "segment": "waist", "acc_range_g": 8, "gyr_range_dps": 1000},
        },
    }
    base.update(overrides)
    return base


def test_units_are_converted_and_sensor_ids_kept(tmp_path):
    path, truth = write_export(tmp_path)
    recording = read_csv_recording(path, column_map())
    assert recording.sensor_ids == ("A", "B")
    np.testing.assert_allclose(recording.acc["A"], truth["a_acc_g"] * STANDARD_GRAVITY_M_S2, rtol=1e-8)
    np.testing.assert_allclose(recording.gyr["A"], np.radians(truth["a_gyr_dps"]), rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(recording.acc["B"], truth["b_acc"], rtol=1e-8)
    np.testing.assert_allclose(recording.gyr["B"], truth["b_gyr"], rtol=1e-8)
    # at rest the accelerometer reads +1 g up: 9.81 m/s^2 after conversion
    assert np.linalg.norm(recording.acc["A"].mean(axis=0)) == pytest.approx(9.80665, abs=0.02)
    assert recording.sampling_rate_hz == pytest.approx(RATE_HZ)
    np.testing.assert_allclose(recording.time_s, np.arange(N) / RATE_HZ, atol=1e-12)
    sensors = recording.sensors.set_index("sensor_id")
    assert sensors.loc["A", "segment"] == "shank" and sensors.loc["A", "side"] == "right"
    assert sensors.loc["A", "right_axis"] == "-z" and sensors.loc["A", "right_axis_source"] == "column map"
    assert sensors.loc["B", "right_axis_source"].startswith("placeholder")
    assert (recording.subject_id, recording.test) == ("S01", "walk")
    assert any("deg/s to rad/s" in note for note in recording.notes)


def test_round_trip_through_load_study(tmp_path):
    path, truth = write_export(tmp_path)
    map_file = tmp_path / "map.json"
    map_file.write_text(json.dumps(column_map()))
    recording = read_csv_recording(path, map_file)
    study = load_study(to_study(recording, tmp_path / "study"))
    (row,) = study.recordings.itertuples()
    assert (row.subject_id, row.test) == ("S01", "walk") and row.sampling_rate_hz == pytest.approx(RATE_HZ)
    assert list(study.sensor_ids) == ["A", "B"]
    (loaded,) = study.loaded_recordings.values()
    np.testing.assert_allclose(loaded.acc["A"], truth["a_acc_g"] * STANDARD_GRAVITY_M_S2, rtol=1e-6)
    np.testing.assert_allclose(loaded.gyr["A"], np.radians(truth["a_gyr_dps"]), rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(loaded.acc["B"], truth["b_acc"], rtol=1e-6)
    np.testing.assert_allclose(study.right_axis_vector("A"), [0.0, 0.0, -1.0])


def test_sampling_rate_without_time_column(tmp_path):
    path, _ = write_export(tmp_path)
    recording = read_csv_recording(path, column_map(time_column=None, sampling_rate_hz=50.0))
    np.testing.assert_allclose(np.diff(recording.time_s), 1 / 50.0)


@pytest.mark.parametrize(("change", "words"), [
    ({"acc_unit": "mg"}, ("acc_unit", "'mg'")),
    ({"sensors": {}}, ("sensors",)),
    ({"time_column": "time"}, ("'time'", "walk_01.csv")),
    ({"time_column": None}, ("sampling_rate_hz", "time_column")),
    ({"sampling_rate_hz": 60.0}, ("differs", "t_ms")),
    ({"colour": "red"}, ("unknown key", "colour")),
])
def test_bad_maps_are_refused_naming_the_problem(tmp_path, change, words):
    path, _ = write_export(tmp_path)
    with pytest.raises(ReaderError) as info:
        read_csv_recording(path, column_map(**change))
    for word in words:
        assert word in str(info.value)


def test_bad_columns_and_values_are_refused_naming_file_and_column(tmp_path):
    path, _ = write_export(tmp_path)
    bad_map = column_map()
    bad_map["sensors"]["A"]["gyr"] = ["gx", "gy", "nope"]
    with pytest.raises(ReaderError, match=r"walk_01\.csv: sensor 'A': column\(s\) \['nope'\]"):
        read_csv_recording(path, bad_map)
    text = path.read_text().splitlines()
    fields = text[3].split(",")
    fields[5] = "abc"  # column gy, data row 3
    path.write_text("\n".join(text[:3] + [",".join(fields)] + text[4:]) + "\n")
    with pytest.raises(ReaderError, match=r"walk_01\.csv: data row 3, column gy: 'abc' is not a number"):
        read_csv_recording(path, column_map())
    with pytest.raises(ReaderError, match="column map file not found"):
        read_csv_recording(path, tmp_path / "missing.json")
    with pytest.raises(ReaderError, match="file not found"):
        read_csv_recording(tmp_path / "none.csv", column_map())
