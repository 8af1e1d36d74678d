"""Tests for analysis.study.auto and ``imu-calib calibrate --auto``.

A small simulated study is searched as if nothing were labelled; the slow test measures the
free-living mode against the simulated truth beside the labelled tests (issue 9).
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from analysis.calfile import read_calibration_file
from analysis.errors import InputError
from analysis.layout import load_study
from analysis.method.rotations import angle_between, vector_angle_deg
from analysis.paths import ROOT
from analysis.simulate.cohort import SimulationOptions, generate_study
from analysis.study.auto import ACCURACY_SUMMARY_COLUMNS, AUTO_COLUMNS, auto_accuracy, calibrate_study_auto
from analysis.study.truth import read_true_calibrations

LEGS = ["fb_shank_r", "lat_shank_l", "fb_thigh_r", "lat_thigh_l"]


@pytest.fixture(scope="module")
def sagittal_study(tmp_path_factory):
    options = SimulationOptions(n_subjects=1, repetitions=2, tests=("T3", "T6")).sagittal()
    return generate_study(tmp_path_factory.mktemp("auto") / "sim", options)


def test_every_sensor_gets_a_row_and_the_legs_recover_the_truth(sagittal_study):
    study = load_study(sagittal_study, load_recordings=False)
    result = calibrate_study_auto(study, sensors=LEGS + ["fb_chest"])
    assert list(result.table.columns[: len(AUTO_COLUMNS)]) == list(AUTO_COLUMNS)
    assert len(result.table) == 5 and set(result.table["status"]) <= {"calibrated", "refused"}
    assert result.recordings["S1"] == (("T0", 1), ("T3", 1), ("T3", 2), ("T6", 1), ("T6", 2))
    truth = read_true_calibrations(sagittal_study)
    for sensor_id in LEGS + ["fb_chest"]:
        auto = result.calibrations[("S1", sensor_id)]
        assert auto.calibrated, (sensor_id, auto.reason)
        # the recordings' files, never their test labels, identify the units
        assert auto.used["recording"].str.startswith("recordings/").all()
        assert angle_between(auto.matrix, truth[("S1", sensor_id)]) < 0.1  # exact up to the sway (method tests)
    shank = result.calibrations[("S1", "fb_shank_r")]
    assert (shank.used["kind"] == "stride").sum() >= 4


def test_rules_without_hints_give_the_same_legs(sagittal_study):
    study = load_study(sagittal_study, load_recordings=False)
    hinted = calibrate_study_auto(study, sensors=LEGS)
    ruled = calibrate_study_auto(study, sensors=LEGS, sign="rules")
    for key, auto in ruled.calibrations.items():
        assert auto.calibration.sign_rule == "forward_swing"
        np.testing.assert_allclose(auto.matrix, hinted.calibrations[key].matrix, atol=1e-9)


def test_unknown_names_are_refused(sagittal_study):
    study = load_study(sagittal_study, load_recordings=False)
    with pytest.raises(InputError, match="nose"):
        calibrate_study_auto(study, sensors=["nose"])
    with pytest.raises(InputError, match="sign"):
        calibrate_study_auto(study, sign="coin")


def run(*args):
    return subprocess.run([sys.executable, "-m", "analysis", *map(str, args)], capture_output=True, text=True,
                          timeout=300)


def test_cli_auto_writes_the_calibration_file_with_the_units_used(sagittal_study, tmp_path):
    out = tmp_path / "cal.json"
    result = run("calibrate", sagittal_study, "--auto", "--out", out, "--sensor", "fb_shank_r", "fb_foot_r", "--quiet")
    assert result.returncode == 0, result.stderr
    cal = read_calibration_file(out)
    assert cal.document["options"]["mode"] == "auto"
    shank = cal.entry("S1", "fb_shank_r")
    assert shank["status"] == "calibrated"
    assert any(note.startswith("unit used: stride recordings/S1/T6_r") for note in shank["notes"])
    assert {r["test"] for r in shank["repetitions_used"]} <= {"T3", "T6"}
    assert shank["uncertainty_deg"]["n_units"] >= 4
    foot = cal.entry("S1", "fb_foot_r")
    assert foot["status"] in ("calibrated", "refused") and (foot["status"] == "calibrated" or foot["reason"])
    assert "wrote" in result.stderr


@pytest.fixture(scope="module")
def walking_study(tmp_path_factory):
    options = SimulationOptions(n_subjects=1, repetitions=2, tests=("T0", "T6"))
    return generate_study(tmp_path_factory.mktemp("walk") / "sim", options)


def test_cli_auto_walking_direction_writes_a_flagged_direction_entry(walking_study, tmp_path):
    """The pelvis barely pitches in gait: without --walking-direction it is refused, with it a flagged entry."""
    plain, flagged = tmp_path / "plain.json", tmp_path / "flagged.json"
    sensors = ("--sensor", "fb_waist", "fb_shank_r", "--quiet")
    assert run("calibrate", walking_study, "--auto", "--out", plain, *sensors).returncode == 0
    result = run("calibrate", walking_study, "--auto", "--walking-direction", "--out", flagged, *sensors)
    assert result.returncode == 0, result.stderr
    assert read_calibration_file(plain).entry("S1", "fb_waist")["status"] == "refused"
    cal = read_calibration_file(flagged)  # the reader's checks pass
    waist = cal.entry("S1", "fb_waist")
    assert waist["status"] == "calibrated" and waist["quality"]["plane_source"] == "walking direction"
    assert waist["requirements"]["meets_requirements"] is None  # the paper's requirements do not apply
    assert waist["uncertainty_deg"]["total"] is not None and waist["uncertainty_deg"]["n_units"] >= 3
    truth = read_true_calibrations(walking_study)[("S1", "fb_waist")]
    # the back-mounted pelvis: within 4 deg of the truth on the simulation (travel helper's measurement: median 1.6)
    assert angle_between(cal.matrix("S1", "fb_waist"), truth) < 4.0
    assert cal.document["options"]["auto"]["walking_direction"] is True
    jsonschema = pytest.importorskip("jsonschema")
    schema = json.loads((ROOT / "schemas" / "calibration.schema.json").read_text())
    jsonschema.Draft202012Validator(schema).validate(cal.document)


@pytest.mark.parametrize("args, fragment", [
    (("--auto",), "--out"),
    (("--auto", "--out", "{tmp}/c.json", "--motion", "T6"), "do not apply"),
    (("--auto", "--out", "{tmp}/c.json", "--quiet-window-s", "0"), "quiet_window_s"),
    (("--auto", "--out", "{tmp}/c.json", "--hinge", "sometimes"), "--hinge"),
])
def test_cli_auto_bad_arguments(sagittal_study, tmp_path, args, fragment):
    result = run("calibrate", sagittal_study, *(a.format(tmp=tmp_path) for a in args))
    assert result.returncode in (1, 2) and fragment in result.stderr and "Traceback" not in result.stderr


#: Bounds of the free-living validation (slow test), with where they come from:
#: the paper (section 3.5 and 4) finds walking-based calibrations of thighs and shanks within
#: about 5 deg of the designed tests; the automatic mode uses the same strides, found instead
#: of labelled, so its median error may exceed the labelled T6's by at most that much.
MAX_EXCESS_OVER_LABELLED_T6_DEG = 5.0
#: Thighs and shanks walk in every recording of T6: at least 3 in 4 must be calibrated.
MIN_LEG_COVERAGE = 0.75


@pytest.mark.slow
def test_free_living_validation_against_the_truth(tmp_path):
    """2 subjects x 2 repetitions of T1-T6, full artefacts; every recording unlabelled."""
    root = generate_study(tmp_path / "cohort", SimulationOptions(n_subjects=2, repetitions=2))
    study = load_study(root, load_recordings=False)
    autos = [calibrate_study_auto(study, sign=sign) for sign in ("hint", "rules")]
    summary, errors = auto_accuracy(autos, read_true_calibrations(root))
    assert list(summary.columns) == list(ACCURACY_SUMMARY_COLUMNS)
    rows = summary.set_index(["segment", "method"])
    for segment in ("thigh", "shank"):
        auto = rows.loc[(segment, "auto (hint)")]
        assert auto["coverage"] >= MIN_LEG_COVERAGE
        labelled = rows.loc[(segment, "labelled T6")]
        assert auto["median_error_deg"] <= labelled["median_error_deg"] + MAX_EXCESS_OVER_LABELLED_T6_DEG
    # never a confident wrong sign: every resolved automatic calibration is within 90 deg of the truth
    resolved = errors[errors["method"].str.startswith("auto") & (errors["sign_resolved"] == True)]  # noqa: E712
    assert len(resolved) > 0 and (resolved["error_deg"] < 90.0).all()


@pytest.mark.slow
def test_requirement_rules_table_compares_each_rule_on_the_same_calibrations(tmp_path):
    from analysis.study.auto import REQUIREMENT_RULES, requirement_rules_table

    root = generate_study(tmp_path / "rules", SimulationOptions(n_subjects=1, repetitions=2, tests=("T5", "T6")))
    study = load_study(root, load_recordings=False)
    rules = {"all three (paper)": REQUIREMENT_RULES["all three (paper)"], "none": ()}
    table = requirement_rules_table(study, read_true_calibrations(root), rules=rules)
    assert list(table.columns) == list(ACCURACY_SUMMARY_COLUMNS)
    assert set(table["method"]) == set(rules)
    by_rule = table.set_index(["method", "segment"])
    # the same sensors are judged under each rule, and each rule's figures are in range
    assert (by_rule.loc["none", "n"] == by_rule.loc["all three (paper)", "n"]).all()
    assert table["coverage"].between(0, 1).all()
    calibrated = table[table["n_sign_resolved"] > 0]
    assert len(calibrated) > 0 and (calibrated["median_error_deg"].between(0, 180)).all()


# --- the knee hinge option (analysis.method.hinge) -------------------------------------------

KNEE_LEGS = ["fb_thigh_r", "fb_shank_r", "lat_thigh_l", "lat_shank_l"]


@pytest.fixture(scope="module")
def rigid_walk(tmp_path_factory):
    options = SimulationOptions(n_subjects=1, repetitions=2, tests=("T6",)).rigid()
    return generate_study(tmp_path_factory.mktemp("hinge") / "rigid", options)


def test_knee_hinge_finds_the_knee_axis_of_the_standing_posture(rigid_walk):
    """Rigid segments, exact hinge knee: the hinge's medial-lateral axis is the knee axis.

    The simulated knee turns about the thigh's and shank's y axis; in the standing posture the
    legs are rotated about the vertical (the right leg by about 5.7 deg), so the knee axis, made
    horizontal, is the truth's (body) y axis turned by that posture: the known answer is the
    segment's y axis at quiet stance (truth/segments.csv), not the body's.
    """
    import pandas as pd

    from analysis.method.auto import METHOD_KNEE_HINGE

    study = load_study(rigid_walk, load_recordings=False)
    result = calibrate_study_auto(study, sensors=KNEE_LEGS, hinge="always")
    truth = read_true_calibrations(rigid_walk)
    segments = pd.read_csv(rigid_walk / "truth" / "segments.csv").set_index(["subject_id", "segment"])
    model = study.sensors.set_index("sensor_id")["model_segment"]
    for sensor_id in KNEE_LEGS:
        auto = result.calibrations[("S1", sensor_id)]
        assert auto.calibrated and auto.method == METHOD_KNEE_HINGE, auto.reason
        assert auto.joint.identifiable and auto.joint.hinge_like and auto.joint.residual_ratio < 1e-3
        knee_axis = segments.loc[("S1", model[sensor_id]), [f"r{i}2" for i in (1, 2, 3)]].to_numpy(float).copy()
        knee_axis[2] = 0.0  # made horizontal, as the calibration's y0
        found = truth[("S1", sensor_id)] @ auto.matrix[1]  # the calibration's y0 in body coordinates
        assert vector_angle_deg(found, knee_axis) < 0.1
    row = result.table.set_index("sensor_id").loc["fb_thigh_r"]
    assert row["method"] == METHOD_KNEE_HINGE and row["status"] == "calibrated"


def test_knee_hinge_modes(rigid_walk):
    study = load_study(rigid_walk, load_recordings=False)
    off = calibrate_study_auto(study, sensors=KNEE_LEGS, hinge="off")
    refused = calibrate_study_auto(study, sensors=KNEE_LEGS, hinge="refused")
    thigh = calibrate_study_auto(study, sensors=KNEE_LEGS, hinge="thigh")
    for key, single in off.calibrations.items():
        if single.calibrated:  # "refused" keeps every calibrated single-sensor result as it was
            assert refused.calibrations[key] is not None and refused.calibrations[key].method == single.method
            np.testing.assert_allclose(refused.calibrations[key].matrix, single.matrix)
        else:  # the hinge is tried, and either calibrates or says both reasons
            after = refused.calibrations[key]
            assert after.calibrated or ("knee hinge" in after.reason and single.reason in after.reason)
    for (_, sensor_id), auto in thigh.calibrations.items():
        if "thigh" in sensor_id:
            assert auto.method == "knee hinge"
    with pytest.raises(InputError, match="hinge"):
        calibrate_study_auto(study, sensors=KNEE_LEGS, hinge="sometimes")


def test_knee_hinge_refuses_planar_walking(sagittal_study):
    """Sagittal-only walking rotates both segments about y alone: the axis is not identifiable."""
    study = load_study(sagittal_study, load_recordings=False)
    single = calibrate_study_auto(study, sensors=KNEE_LEGS, hinge="off")
    hinged = calibrate_study_auto(study, sensors=KNEE_LEGS, hinge="always")
    for key, auto in hinged.calibrations.items():
        assert auto.method == "sagittal plane"  # the hinge refused: the plane fit stays
        np.testing.assert_allclose(auto.matrix, single.calibrations[key].matrix)
