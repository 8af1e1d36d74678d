"""The simulated truth's reader and the accuracy table, against constructed truths."""

import importlib.util
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.spatial.transform import Rotation

from analysis.layout import StudyError
from analysis.simulate.cohort import SimulationOptions, generate_study
from analysis.study.pipeline import prepare
from analysis.study.truth import ACCURACY_COLUMNS, accuracy_table, read_true_calibrations

EXAMPLE = Path(__file__).resolve().parents[1] / "data" / "example_study"
# the example study has only T1: let both its sensors be calibrated from it
EXTRACTION = {("chest", "none"): ("T1",), ("shank", "left"): ("T1",)}


def _example_mountings() -> dict:
    spec = importlib.util.spec_from_file_location("make_example_study", EXAMPLE.parent / "make_example_study.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.MOUNT  # columns: sensor axes in the body frame, i.e. 0_iR


def write_truth(root: Path, matrices: dict) -> Path:
    """``truth/sensors.csv`` as the simulator writes it: r_ij = matrix[i - 1, j - 1]."""
    rows = [{"subject_id": subject, "sensor_id": sensor,
             **{f"r{i + 1}{j + 1}": float(matrix[i, j]) for i in range(3) for j in range(3)}}
            for (subject, sensor), matrix in matrices.items()]
    (root / "truth").mkdir(parents=True, exist_ok=True)
    pd.DataFrame(rows).to_csv(root / "truth" / "sensors.csv", index=False, float_format="%.17g")
    return root


def about_vertical(angle_deg: float) -> np.ndarray:
    """A rotation of the body frame about its vertical z0 (body coordinates)."""
    return Rotation.from_euler("z", angle_deg, degrees=True).as_matrix()


@pytest.fixture(scope="module")
def example():
    return prepare(EXAMPLE, extraction=EXTRACTION)


def test_a_study_without_truth_gives_none(tmp_path):
    assert read_true_calibrations(tmp_path) is None


def test_r_ij_is_row_i_column_j(tmp_path):
    matrix = Rotation.from_euler("xyz", [30, -50, 110], degrees=True).as_matrix()
    truth = read_true_calibrations(write_truth(tmp_path, {("S1", "a"): matrix}))
    assert list(truth) == [("S1", "a")]
    np.testing.assert_array_equal(truth[("S1", "a")], matrix)
    frame = pd.read_csv(tmp_path / "truth" / "sensors.csv")
    np.testing.assert_array_equal(truth[("S1", "a")][1], frame.loc[0, ["r21", "r22", "r23"]].to_numpy(float))


def test_true_rows_are_the_body_axes_in_the_sensor_frame(example, tmp_path):
    """The example study's quiet stance reads +g up: R @ f_sensor must point along -z0."""
    truth = read_true_calibrations(write_truth(tmp_path, {("S1", s): m for s, m in _example_mountings().items()}))
    study = example.study
    still = study.load_recording("S1", "T0", 1)
    up = np.array([0.0, 0.0, -1.0])
    for sensor_id in study.sensor_ids:
        force = np.asarray(still.acc[sensor_id]).mean(axis=0)  # T0 sways by 0.5 deg
        matrix = truth[("S1", sensor_id)]
        assert np.linalg.norm(matrix @ force) == pytest.approx(9.80665, abs=0.01)
        assert np.degrees(np.arccos(up @ matrix @ force / np.linalg.norm(force))) < 0.5
        assert np.degrees(np.arccos(up @ matrix.T @ force / np.linalg.norm(force))) > 45.0  # columns would not


def test_a_truth_rotated_about_the_vertical_comes_out_as_that_angle(example, tmp_path):
    angles = {"chest_b": 7.5, "shank_l": -20.0}
    calibrated = {sensor: example.calibrations.full("S1", sensor, "T1").matrix for sensor in angles}
    rotated = {("S1", sensor): about_vertical(angle) @ calibrated[sensor] for sensor, angle in angles.items()}
    for (_, sensor), matrix in rotated.items():
        # rows are the body axes: turning the body about z0 moves x0 and y0, keeps i_z0
        np.testing.assert_allclose(matrix[2], calibrated[sensor][2], atol=1e-15)
        assert not np.allclose(matrix[:2], calibrated[sensor][:2], atol=1e-3)
    table = accuracy_table(example.calibrations, read_true_calibrations(write_truth(tmp_path, rotated)))
    assert list(table.columns) == list(ACCURACY_COLUMNS)
    assert list(zip(table.sensor_id, table.tex)) == [("chest_b", "T1"), ("shank_l", "T1")]
    assert list(table.segment) == ["chest", "shank"] and list(table.set) == ["frontal", "lateral"]
    assert list(table.side) == ["none", "left"]
    np.testing.assert_allclose(table.angle_deg, [7.5, 20.0], atol=1e-9)


def test_the_example_calibrations_are_near_their_generator_mountings(example):
    truth = {("S1", s): m for s, m in _example_mountings().items()}
    table = accuracy_table(example.calibrations, truth)
    assert len(table) == 2
    assert table.angle_deg.max() < 1.0
    # the same mountings read as columns instead of rows are far off: the test can tell
    transposed = {key: matrix.T for key, matrix in truth.items()}
    assert accuracy_table(example.calibrations, transposed).angle_deg.min() > 5.0


def test_failed_calibrations_are_left_out(tmp_path):
    prepared = prepare(EXAMPLE, extraction=EXTRACTION)
    prepared.calibrations.failures[("S1", "shank_l", "T1")] = "refused for the test"
    truth = {("S1", s): m for s, m in _example_mountings().items()}
    assert list(accuracy_table(prepared.calibrations, truth).sensor_id) == ["chest_b"]


def test_a_calibrated_sensor_without_truth_is_an_error(example):
    with pytest.raises(StudyError, match="shank_l"):
        accuracy_table(example.calibrations, {("S1", "chest_b"): np.eye(3)})


@pytest.mark.parametrize("corrupt, message", [
    (lambda f: f.drop(columns="r23"), "missing column.*'r23'"),
    (lambda f: pd.concat([f, f.iloc[:1]]), "repeated"),
    (lambda f: f.assign(r11=f.r11 * 1.01), "not a proper rotation"),
    (lambda f: f.assign(r11=-f.r11, r21=-f.r21, r31=-f.r31), "not a proper rotation"),  # a reflection
    (lambda f: f.assign(r32="x"), "non-numeric"),
])
def test_malformed_truth_is_refused(tmp_path, corrupt, message):
    matrices = {("S1", "a"): about_vertical(10.0), ("S1", "b"): np.eye(3)}
    path = write_truth(tmp_path, matrices) / "truth" / "sensors.csv"
    corrupt(pd.read_csv(path)).to_csv(path, index=False)
    with pytest.raises(StudyError, match=message):
        read_true_calibrations(tmp_path)


def test_the_simulators_truth_is_read_and_recovered_on_a_sagittal_study(tmp_path):
    """Noise-free sagittal motion: the head and chest calibrations from T1 equal the truth."""
    options = SimulationOptions(n_subjects=1, repetitions=2, tests=("T1",)).sagittal()
    prepared = prepare(generate_study(tmp_path / "s", options))
    truth = read_true_calibrations(prepared.study.root)
    assert set(truth) == {("S1", s) for s in prepared.study.sensor_ids}
    table = accuracy_table(prepared.calibrations, truth)
    trunk = table[table.segment.isin(["head", "chest"])]
    assert len(trunk) == 4
    assert trunk.angle_deg.max() < 0.5
