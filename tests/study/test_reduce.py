"""The per-recording reduction, end to end on studies with known mountings."""

import importlib.util
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.spatial.transform import Rotation

from analysis.frames import format_axis, parse_axis
from analysis.layout import load_study, write_metadata_table, write_recording
from analysis.method.calibration import CalibrationError
from analysis.method.rotations import SubsetCalibrations, angle_between
from analysis.simulate.rigid import at_rest, hinge_swing, imu_signals
from analysis.study.reduce import ReducedStudy, reduce_study

EXAMPLE = Path(__file__).resolve().parents[1] / "data" / "example_study"
FS = 100.0


def _example_generator():
    spec = importlib.util.spec_from_file_location("make_example_study", EXAMPLE.parent / "make_example_study.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_example_study_recovers_the_generator_mountings():
    study = load_study(EXAMPLE)
    reduced = reduce_study(study)
    mount = _example_generator().MOUNT  # columns: sensor axes in the body frame -> 0_i R
    for sensor_id in study.sensor_ids:
        cals = SubsetCalibrations(
            reduced.verticals[("S1", sensor_id)],
            reduced.repetitions("S1", sensor_id, "T1"),
            right_axis=study.right_axis_vector(sensor_id),
        )
        assert angle_between(cals.full.matrix, mount[sensor_id]) < 1.0


# --- a small simulated study with static margins and side-specific drivers -----------

MOUNTINGS = {
    "chest": Rotation.from_euler("xyz", [3, -5, 8], degrees=True).as_matrix(),
    "shank_l": Rotation.from_euler("xyz", [-90, 4, -6], degrees=True).as_matrix(),
    "shank_r": Rotation.from_euler("xyz", [90, -3, 5], degrees=True).as_matrix(),
}
SEGMENTS = {"chest": ("chest", "none"), "shank_l": ("shank", "left"), "shank_r": ("shank", "right")}


def _still(seconds):
    return at_rest(seconds, FS)


def _swing(seconds, amplitude_deg=20.0):
    return hinge_swing([0, 1, 0], amplitude_deg=amplitude_deg, frequency_hz=0.5, duration_s=seconds,
                       sampling_rate_hz=FS)


def _concat(parts):
    acc = np.vstack([p[0] for p in parts])
    gyr = np.vstack([p[1] for p in parts])
    return acc, gyr


def _write(path, columns_by_sensor):
    n = next(iter(columns_by_sensor.values()))[0].shape[0]
    columns = {"time_s": np.arange(n) / FS}
    for sensor_id, (acc, gyr) in columns_by_sensor.items():
        for k, axis in enumerate("xyz"):
            columns[f"{sensor_id}.acc_{axis}"] = acc[:, k]
        for k, axis in enumerate("xyz"):
            columns[f"{sensor_id}.gyr_{axis}"] = gyr[:, k]
    write_recording(path, columns)


def _recording_row(test, repetition, file):
    return {"subject_id": "S1", "test": test, "repetition": repetition, "file": file, "sampling_rate_hz": FS}


@pytest.fixture(scope="module")
def simulated_study(tmp_path_factory):
    root = tmp_path_factory.mktemp("sim_study")
    sensors = pd.DataFrame(
        [
            {"sensor_id": sid, "set": "frontal", "segment": seg, "side": side,
             "right_axis": format_axis(np.round(MOUNTINGS[sid][1])),  # nearest sensor axis to the right
             "acc_unit": "m/s^2", "gyr_unit": "rad/s", "acc_range_g": 8, "gyr_range_dps": 400}
            for sid, (seg, side) in SEGMENTS.items()
        ]
    )
    write_metadata_table(root / "subjects.csv",
                         pd.DataFrame([{"subject_id": "S1", "age": 30, "height_cm": 175, "weight_kg": 70}]))
    write_metadata_table(root / "sensors.csv", sensors)
    rows = []
    # T0: still; T1: the chest swings between 2 s still margins; T4: left shank swings, then right
    static = {sid: imu_signals(_still(5), lever_arm_m=(0, 0, 0.2), mounting=MOUNTINGS[sid]) for sid in SEGMENTS}
    _write(root / "rec" / "T0.parquet", static)
    rows.append(_recording_row("T0", 1, "rec/T0.parquet"))
    for rep in (1, 2, 3):
        t1 = {}
        for sid in SEGMENTS:
            moving = sid == "chest"
            parts = [_still(2.0), _swing(4.0) if moving else _still(4.0), _still(2.0)]
            t1[sid] = _concat([imu_signals(p, lever_arm_m=(0, 0, -0.3), mounting=MOUNTINGS[sid]) for p in parts])
        _write(root / "rec" / f"T1_{rep}.parquet", t1)
        rows.append(_recording_row("T1", rep, f"rec/T1_{rep}.parquet"))
        t4 = {}
        for sid in SEGMENTS:
            left = [_still(1.0), _swing(4.0, 30.0) if sid == "shank_l" else _still(4.0)]
            right = [_still(2.0), _swing(4.0, 30.0) if sid == "shank_r" else _still(4.0), _still(1.0)]
            t4[sid] = _concat([imu_signals(p, lever_arm_m=(0, 0, 0.2), mounting=MOUNTINGS[sid]) for p in left + right])
        _write(root / "rec" / f"T4_{rep}.csv", t4)
        rows.append(_recording_row("T4", rep, f"rec/T4_{rep}.csv"))
    write_metadata_table(root / "recordings.csv", pd.DataFrame(rows))
    return load_study(root)


def test_segmentation_trims_the_still_margins(simulated_study):
    reduced = reduce_study(simulated_study)
    summary = reduced.summary()
    chest_t1 = summary[(summary.sensor_id == "chest") & (summary.test == "T1")]
    # 4 s of swing in 8 s: about half, a little more for the moving-std window edges
    assert chest_t1["active_fraction"].between(0.45, 0.56).all()
    left_t4 = summary[(summary.sensor_id == "shank_l") & (summary.test == "T4")]
    right_t4 = summary[(summary.sensor_id == "shank_r") & (summary.test == "T4")]
    assert left_t4["active_fraction"].between(0.3, 0.4).all()  # 4 s of 12 s
    assert right_t4["active_fraction"].between(0.3, 0.4).all()


def test_each_sensor_is_calibrated_from_its_own_driver(simulated_study):
    reduced = reduce_study(simulated_study)
    for sensor_id, test in (("chest", "T1"), ("shank_l", "T4"), ("shank_r", "T4")):
        cals = SubsetCalibrations(
            reduced.verticals[("S1", sensor_id)],
            reduced.repetitions("S1", sensor_id, test),
            right_axis=simulated_study.right_axis_vector(sensor_id),
        )
        assert angle_between(cals.full.matrix, MOUNTINGS[sensor_id]) < 1e-6
        assert cals.full.meets_requirements
        assert cals.full.range_of_motion_deg == pytest.approx(
            40.0 if test == "T1" else 60.0, abs=0.5)


def test_a_still_sensor_cannot_be_calibrated_from_a_test_it_does_not_move_in(simulated_study):
    reduced = reduce_study(simulated_study)
    cals = SubsetCalibrations(reduced.verticals[("S1", "shank_l")], reduced.repetitions("S1", "shank_l", "T1"),
                              right_axis=parse_axis(simulated_study.sensors.set_index("sensor_id").right_axis["shank_l"]))
    with pytest.raises(CalibrationError, match="too little motion"):
        _ = cals.full


def test_reduction_of_parts_concatenates(simulated_study):
    whole = reduce_study(simulated_study)
    parts = [reduce_study(simulated_study, tests=["T1"]), reduce_study(simulated_study, tests=["T4"])]
    with pytest.raises(ValueError, match="overlap"):
        ReducedStudy.concat(parts)  # both contain T0
    t4_only = ReducedStudy(verticals={}, moments=parts[1].moments, active_fraction=parts[1].active_fraction)
    joined = ReducedStudy.concat([parts[0], t4_only])
    assert joined.moments.keys() == whole.moments.keys()
    assert joined.verticals.keys() == whole.verticals.keys()


def test_written_files_round_trip_and_no_temporary_file_is_left(tmp_path):
    columns = {"time_s": np.arange(5) / FS, "a.acc_x": np.linspace(0, 1, 5)}
    for name in ("r.parquet", "r.csv"):
        write_recording(tmp_path / name, columns)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.csv", "r.parquet"]
    back = pd.read_parquet(tmp_path / "r.parquet")
    np.testing.assert_array_equal(back["a.acc_x"], columns["a.acc_x"])
    first = (tmp_path / "r.parquet").read_bytes()
    write_recording(tmp_path / "r.parquet", columns)
    assert (tmp_path / "r.parquet").read_bytes() == first  # deterministic


def test_a_failed_write_leaves_the_previous_file_intact(tmp_path):
    target = tmp_path / "r.csv"
    write_recording(target, {"time_s": np.arange(3.0)})
    before = target.read_bytes()

    class Boom:
        def __array__(self, *args, **kwargs):
            raise RuntimeError("boom")

    with pytest.raises(RuntimeError):
        write_recording(target, {"time_s": np.arange(3.0), "x.acc_x": Boom()})
    assert target.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["r.csv"]


def test_a_test_without_a_segmentation_rule_is_named_with_its_rows(tmp_path):
    import shutil

    from analysis.errors import StudyError

    root = tmp_path / "study"
    shutil.copytree(EXAMPLE, root)
    recordings = pd.read_csv(root / "recordings.csv", dtype=str, keep_default_na=False)
    row = int(np.flatnonzero(recordings["test"] != "T0")[0])
    recordings.loc[row, "test"] = "T9"
    recordings.to_csv(root / "recordings.csv", index=False)
    study = load_study(root)  # the layout accepts it: the automatic pipeline can use it
    with pytest.raises(StudyError, match=rf"recordings\.csv: rows {row + 1}, column 'test': 'T9' is not a test the "
                                         r"paper's pipeline can segment .*imu-calib calibrate --auto"):
        reduce_study(study)
    assert reduce_study(study, tests=["T1"]).verticals  # leaving it out works


def test_a_bad_sensor_in_a_stacked_group_is_named_with_its_file(simulated_study):
    """Loaded recordings are finite; one altered in memory must still be refused naming the sensor."""
    from dataclasses import replace

    from analysis.study.reduce import reduce_recording

    study = simulated_study
    row = study.recordings[study.recordings["test"] != "T0"].iloc[0]
    recording = study.load_recording(row["subject_id"], row["test"], row["repetition"])
    sensor_id = recording.sensor_ids[-1]
    broken = recording.acc[sensor_id].copy()
    broken[:, 1] = np.nan  # every sample, so the active ones too
    altered = replace(recording, acc={**recording.acc, sensor_id: broken})
    with pytest.raises(CalibrationError, match=rf"{recording.file.name}: sensor '{sensor_id}': motion_acc: .*NaN"):
        reduce_recording(altered, study.sensors)
