"""The simulated cohort end to end: layout, determinism, ground truth, recovery."""

import filecmp
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis.layout import load_study
from analysis.method.calibration import CalibrationError
from analysis.method.correlation import estimate_lag
from analysis.method.rotations import SubsetCalibrations, angle_between
from analysis.simulate.box import generate_box_study
from analysis.simulate.cohort import (
    PAPER_SUBJECTS,
    SimulationOptions,
    generate_study,
    make_subject,
    simulate_recording,
    subject_table,
)
from analysis.study.reduce import reduce_study

SMALL = SimulationOptions(n_subjects=1, repetitions=2)


def truth_matrices(study_dir: Path) -> dict:
    frame = pd.read_csv(study_dir / "truth" / "sensors.csv")
    columns = [f"r{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3)]
    return {(row.subject_id, row.sensor_id): np.array([getattr(row, c) for c in columns]).reshape(3, 3)
            for row in frame.itertuples()}


@pytest.fixture(scope="module")
def small_study(tmp_path_factory):
    return generate_study(tmp_path_factory.mktemp("sim") / "study", SMALL)


def test_generated_study_follows_the_layout_and_loads(small_study):
    study = load_study(small_study)
    assert len(study.sensors) == 18
    assert set(study.recordings["test"]) == {"T0", "T1", "T2", "T3", "T4", "T5", "T6"}
    assert len(study.recordings) == 1 + 6 * SMALL.repetitions
    report = study.saturation_report()
    assert report["acc_saturated_fraction"].max() <= 0.01
    # the accelerometers read specific force: +9.81 up at rest (T0 median norm)
    t0 = study.load_recording("S1", "T0", 1)
    for sensor_id in study.sensor_ids:
        assert np.median(np.linalg.norm(t0.acc[sensor_id], axis=1)) == pytest.approx(9.81, abs=0.1)
    assert (small_study / "truth" / "parameters.json").exists()
    assert not any(p.name.endswith(".tmp") for p in small_study.parent.iterdir())


@pytest.mark.parametrize("workers", [1, 2])
def test_generation_is_byte_identical_for_a_seed_with_any_number_of_workers(small_study, tmp_path, workers):
    again = generate_study(tmp_path / "again", SMALL, workers=workers)  # the fixture's: one process
    files = sorted(p.relative_to(small_study) for p in small_study.rglob("*") if p.is_file())
    assert files == sorted(p.relative_to(again) for p in again.rglob("*") if p.is_file())
    _, mismatch, errors = filecmp.cmpfiles(small_study, again, [str(f) for f in files], shallow=False)
    assert mismatch == [] and errors == []


def test_another_seed_gives_another_study(small_study, tmp_path):
    other = generate_study(tmp_path / "other", SimulationOptions(seed=7, n_subjects=1, repetitions=1, tests=("T1",)))
    a = pd.read_parquet(small_study / "recordings" / "S1" / "T1_r1.parquet")
    b = pd.read_parquet(other / "recordings" / "S1" / "T1_r1.parquet")
    assert a.shape != b.shape or not np.allclose(a.to_numpy(), b.to_numpy())


def test_truth_matrices_are_proper_rotations(small_study):
    for matrix in truth_matrices(small_study).values():
        np.testing.assert_allclose(matrix @ matrix.T, np.eye(3), atol=1e-9)
        assert np.linalg.det(matrix) == pytest.approx(1.0)


def test_subjects_are_those_of_table_1_and_more_subjects_keep_them():
    assert subject_table(SimulationOptions(n_subjects=5)) == [dict(r) for r in PAPER_SUBJECTS]
    six = SimulationOptions(n_subjects=6)
    rows = subject_table(six)
    assert rows[:5] == [dict(r) for r in PAPER_SUBJECTS] and rows[5]["subject_id"] == "S6"
    five = SimulationOptions(n_subjects=5)
    first_of_five = make_subject(subject_table(five)[0], 0, five)
    first_of_six = make_subject(rows[0], 0, six)
    a, _, _ = simulate_recording(first_of_five, "T1", 1, five)
    b, _, _ = simulate_recording(first_of_six, "T1", 1, six)
    for name in a:
        np.testing.assert_array_equal(a[name], b[name])


def test_lateral_clock_offset_is_in_the_data(small_study):
    study = load_study(small_study)
    offsets = pd.read_csv(small_study / "truth" / "clock_offsets.csv")
    row = offsets[(offsets.test == "T1") & (offsets.repetition == 1)].iloc[0]
    recording = study.load_recording("S1", "T1", 1)
    # the head is the most rigid segment: |ω| of both head sensors is one signal, shifted
    frontal = np.linalg.norm(recording.gyr["fb_head"], axis=1)
    lateral = np.linalg.norm(recording.gyr["lat_head"], axis=1)
    lag = estimate_lag(lateral, frontal, max_lag_samples=10)
    assert lag == round(row.lateral_clock_offset_s * recording.sampling_rate_hz)


@pytest.fixture(scope="module")
def sagittal_study(tmp_path_factory):
    options = SimulationOptions(n_subjects=2, repetitions=2, tests=("T1", "T6")).sagittal()
    return generate_study(tmp_path_factory.mktemp("sagittal") / "study", options)


def test_rigid_sagittal_T1_and_T6_recover_the_truth(sagittal_study):
    """Noise-free, artefact-free, purely sagittal motion: the paper's method must give the
    true 0_iR for every sensor whose motion meets the paper's requirements."""
    study = load_study(sagittal_study)
    reduced = reduce_study(study)
    truth = truth_matrices(sagittal_study)
    checked = 0
    for subject in study.subjects.subject_id:
        for sensor_id in study.sensor_ids:
            for test in ("T1", "T6"):
                try:
                    calibration = SubsetCalibrations(
                        reduced.verticals[(subject, sensor_id)],
                        reduced.repetitions(subject, sensor_id, test),
                        right_axis=study.right_axis_vector(sensor_id),
                    ).full
                except CalibrationError:
                    continue  # no motion of this segment in this test (e.g. the feet in T1)
                if calibration.meets_requirements:
                    error_deg = angle_between(calibration.matrix, truth[(subject, sensor_id)])
                    assert error_deg < 0.5, (subject, sensor_id, test)
                    checked += 1
    # at least head and chest in T1 (4 sensors) and the legs in T6 (12), for 2 subjects
    # (the waist's range of motion in T1 is near the 30 deg requirement: not always judged)
    assert checked >= 2 * (4 + 12)


def test_box_study_loads_and_the_edge_rotation_recovers_the_mounting(tmp_path):
    box = generate_box_study(tmp_path / "box", SimulationOptions(repetitions=2).rigid())
    study = load_study(box)
    reduced = reduce_study(study)
    truth = truth_matrices(box)
    for sensor_id in study.sensor_ids:
        calibration = SubsetCalibrations(reduced.verticals[("BOX", sensor_id)],
                                         reduced.repetitions("BOX", sensor_id, "B1"),
                                         right_axis=study.right_axis_vector(sensor_id)).full
        assert calibration.meets_requirements
        assert angle_between(calibration.matrix, truth[("BOX", sensor_id)]) < 0.1


def test_hint_free_sign_rules_and_trunk_refusal_on_the_simulated_cohort(small_study):
    """Without right-axis hints: 'forward_lean' on the trunk in T1/T3 and 'forward_swing' on
    the legs in T6 give the true sign or refuse; the pelvis and trunk in walking are refused
    when the paper's requirements are enforced."""
    from analysis.method.calibration import calibrate_from_moments

    study = load_study(small_study)
    reduced = reduce_study(study)
    truth = truth_matrices(small_study)
    decided = 0
    for test, rule, segments in (("T1", "forward_lean", ("head", "chest", "waist")),
                                 ("T3", "forward_lean", ("head", "chest", "waist")),
                                 ("T6", "forward_swing", ("thigh", "shank", "foot"))):
        for row in study.sensors[study.sensors.segment.isin(segments)].itertuples():
            moments = list(reduced.repetitions("S1", row.sensor_id, test).values())
            try:
                calibration = calibrate_from_moments(reduced.verticals[("S1", row.sensor_id)], moments,
                                                     sign_rule=rule)
            except CalibrationError as error:
                assert "ambiguous" in str(error)
                continue
            assert angle_between(calibration.matrix, truth[("S1", row.sensor_id)]) < 90, (test, row.sensor_id)
            decided += 1
    assert decided >= 20
    for sensor_id in ("fb_waist", "lat_waist", "fb_chest", "lat_chest"):
        # refused one way or another: a failed requirement, or a plane so far from sagittal
        # that the right-axis hint no longer identifies the medial-lateral axis
        with pytest.raises(CalibrationError, match="requirements|hint|right_axis|plane"):
            calibrate_from_moments(reduced.verticals[("S1", sensor_id)],
                                   list(reduced.repetitions("S1", sensor_id, "T6").values()),
                                   right_axis=study.right_axis_vector(sensor_id), require_requirements=True)


def test_naming_the_quiet_stance_in_tests_does_not_repeat_it_and_unknown_tests_are_refused():
    from analysis.errors import InputError
    from analysis.simulate.cohort import SimulationOptions

    assert SimulationOptions(tests=("T0", "T6", "T6")).tests == ("T6",)  # T0 is always recorded once
    with pytest.raises(InputError, match="T9"):
        SimulationOptions(tests=("T9",))


def test_workers_must_be_at_least_one(tmp_path):
    from analysis.errors import InputError

    with pytest.raises(InputError, match="workers must be at least 1"):
        generate_study(tmp_path / "none", SMALL, workers=0)
    assert not (tmp_path / "none").exists()
