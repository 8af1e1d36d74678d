"""Tests of :mod:`analysis.real.analyses`: the rotation helpers on constructed rotations with
known answers, and the analyses of the three example data sets (marked ``real_data``:
skipped when ../shared/datasets is absent)."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.spatial.transform import Rotation

from analysis.real import analyses
from analysis.real.gaitmap import GAITMAP_DEVICE_TO_FOOT

E_X, E_Y, E_Z = np.eye(3)


@pytest.fixture(scope="module")
def opensense_result(opensense):
    return analyses.analyse_opensense(opensense, rng=np.random.default_rng(0))


@pytest.fixture(scope="module")
def mobgap_result(mobgap):
    return analyses.analyse_mobgap(mobgap)


# --- rotations between frames (no data needed) ------------------------------------------


def test_fixed_rotation_recovers_a_known_rotation():
    rng = np.random.default_rng(0)
    raw = rng.normal(size=(500, 3))
    q = Rotation.random(random_state=3).as_matrix()
    np.testing.assert_allclose(analyses.fixed_rotation(raw, raw @ q.T), q, atol=1e-12)


def test_fixed_rotation_maps_the_raw_frame_to_the_rotated_frame():
    # rotated = Q raw with Q a quarter turn about z: x -> y, y -> -x
    raw = np.array([E_X, E_Y, E_Z, E_X + 2 * E_Y])
    rotated = np.array([E_Y, -E_X, E_Z, E_Y - 2 * E_X])
    q = analyses.fixed_rotation(raw, rotated)
    np.testing.assert_allclose(q, [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-15)
    np.testing.assert_allclose(q @ E_X, E_Y, atol=1e-15)  # not the transpose: that maps x to -y


def test_mean_rotation_of_symmetric_pairs_is_the_centre():
    centre = Rotation.from_euler("xyz", [25.0, -40.0, 130.0], degrees=True)
    spread = Rotation.from_rotvec(np.radians(8.0) * np.array([[0, 0, 1], [0, 0, -1], [1, 0, 0], [-1, 0, 0]]))
    for pair in (centre * spread, spread * centre):  # sensor-frame and global-frame spreads
        np.testing.assert_allclose(analyses.mean_rotation(pair.as_matrix()), centre.as_matrix(), atol=1e-15)
    np.testing.assert_allclose(analyses.mean_rotation(centre.as_matrix()[None]), centre.as_matrix(), atol=1e-15)


def test_mean_rotation_is_the_projection_of_the_mean_matrix():
    # the chordal L2 mean: the arithmetic mean of the matrices projected onto SO(3) (SVD)
    centre = Rotation.from_euler("zyx", [-70.0, 15.0, 5.0], degrees=True)
    matrices = (centre * Rotation.from_rotvec(np.random.default_rng(2).normal(0, 0.2, (50, 3)))).as_matrix()
    u, _, vt = np.linalg.svd(matrices.mean(axis=0))
    projected = u @ np.diag([1.0, 1.0, np.linalg.det(u @ vt)]) @ vt
    mean = analyses.mean_rotation(matrices)
    np.testing.assert_allclose(mean, projected, atol=1e-14)
    assert (Rotation.from_matrix(mean).inv() * centre).magnitude() < 0.1  # near the centre


def test_available_is_false_without_the_data(tmp_path: Path):
    assert analyses.available(tmp_path) is False


# --- the example data sets --------------------------------------------------------------


@pytest.mark.real_data
def test_fixed_rotation_recovers_the_documented_gaitmap_device_to_foot_rotation(gaitmap_device, gaitmap_foot):
    for sensor_id, matrix in GAITMAP_DEVICE_TO_FOOT.items():
        q = analyses.fixed_rotation(gaitmap_device.acc[sensor_id], gaitmap_foot.acc[sensor_id])
        np.testing.assert_allclose(q, matrix, atol=1e-6)


@pytest.mark.real_data
def test_opensense_through_the_automatic_pipeline(opensense_result):
    result = opensense_result
    assert len(result["vertical"]) == 8 and result["vertical"]["angle_deg"].max() < 1.0
    table = result["calibration"].set_index(["segment", "side"])
    assert set(table["status"]) <= {"calibrated", "refused"} and (table["status"] == "calibrated").any()
    for row in table.itertuples():  # a refusal always says why, a calibration never does
        assert (row.status == "refused") == bool(row.reason)
    # every sensor saw the same stride windows (found once on the references)
    kept = result["strides"]
    assert kept["kept"].sum() >= 1 and (kept.loc[kept.kept, "heading_change_deg"].abs() <= 20).all()
    for sid, auto in result["results"].items():
        strides = auto.units[auto.units["kind"] == "stride"]
        assert len(strides) == kept["kept"].sum(), sid
    # pelvis and torso: rule 6 was tried, and its axis is reported against the limbs
    walking = result["walking_direction"].set_index("segment")
    assert set(walking.index) == {"waist", "chest"}
    assert walking["n_strides"].min() >= 1 and walking["vs_limbs_deg"].notna().all()
    equi = result["equivariance"].set_index("estimator")["max"]
    assert equi["geometric_median"] < 1e-9 and equi["mean"] < 1e-9 and equi["median"] > 1e-4


@pytest.mark.real_data
def test_gaitmap_feet_against_the_mocap_walking_direction(gaitmap_device, gaitmap_foot):
    from analysis.real import read_gaitmap_mocap, read_gaitmap_stride_events

    result = analyses.analyse_gaitmap(gaitmap_device, gaitmap_foot, read_gaitmap_mocap(), read_gaitmap_stride_events())
    feet = result["feet"]
    assert len(feet) == 4 and (feet["status"] == "calibrated").all()  # two feet, two methods
    assert set(feet["method"]) == set(analyses.GAITMAP_METHODS)
    assert (feet["n_units"] >= 10).all() and (feet["total_deg"] < 15).all()
    per = result["per_stride"]
    assert len(per) == feet["n_units"].sum() and (per["stride_length_m"] > 0.5).all()
    # the angles are physical: forward, not reversed, within a few tens of degrees of travel
    assert per["x0_vs_walking_direction_deg"].abs().max() < 45
    # the foot travel is signed by the physics: forward without the hint
    assert all(r.sign_resolved for r in result["travel_results"].values())
    halves = result["split_half"]
    assert len(halves) == 4 and halves["covered"].notna().all()


@pytest.mark.real_data
def test_mobgap_is_refused_with_reasons_and_tables_its_units(mobgap_result):
    summary = mobgap_result["summary"].set_index("recording")
    assert len(summary) == 3
    assert summary.loc["HA_001_TimeMeasure1_Test5_Trial1", "reason"].startswith("no quiet stance")
    for name, row in summary.iterrows():
        assert (row["status"] == "refused") == bool(row["reason"]), name
    assert summary.loc["HA_001_TimeMeasure1_Test11_Trial1", "n_transitions"] >= 1


@pytest.mark.real_data
def test_bout_panels_show_the_references_and_the_mobgap_recordings(opensense, opensense_result, mobgap,
                                                                   mobgap_result):
    panels = analyses.bout_panels(opensense, opensense_result, mobgap, mobgap_result)
    turn, quiet = opensense_result["turn_reference"], opensense_result["quiet_reference"]
    assert [p["title"] for p in panels][:2] == [f"OpenSense waist (none) {turn}", f"OpenSense shank (right) {quiet}"]
    np.testing.assert_array_equal(panels[1]["acc"], opensense.acc[quiet])
    kinds = [b.kind for b in panels[0]["bouts"]]
    assert kinds[0] == "quiet_stance" and kinds.count("turn") == len(opensense_result["turns"]) >= 1
    for panel in panels:
        assert panel["acc"].shape == panel["gyr"].shape == (panel["time_s"].size, 3)


def test_split_half_bound_is_twice_the_stated_one():
    assert analyses.SPLIT_HALF_BOUND_FACTOR == 2.0  # sqrt(2) per half, sqrt(2) for the difference


def test_gaitmap_per_stride_table_on_known_values():
    per_stride = pd.DataFrame({
        "side": ["left", "left", "right"],
        "x0_vs_walking_direction_deg": [-4.0, -6.0, 7.0],
        "unit_x0_vs_walking_direction_deg": [-3.0, -7.0, 8.0],
        "gaitmap_x_vs_walking_direction_deg": [20.0, 24.0, -22.0],
    })
    toe_out = pd.DataFrame({"foot": ["left", "right"], "foot_axis_vs_progression_deg": [12.0, -7.0]})
    table = analyses.gaitmap_per_stride_table({"per_stride": per_stride, "toe_out": toe_out})
    assert list(table.columns) == ["quantity", "side", "formatted", "n"]
    assert len(table) == 8
    left_x = table[(table.side == "left") & table.quantity.str.startswith("x0 (all units)")]
    assert left_x["formatted"].item() == "-5.00 ± 1.41" and left_x["n"].item() == 2
    toe = table[table.quantity.str.startswith("mocap toe-out")]
    assert toe["formatted"].tolist() == ["12.00", "-7.00"]


def test_sensor_to_marker_rotation_and_signed_heading_on_a_known_case():
    # marker frames rotating with a known body-frame rate; the sensor is mounted by a known Q
    rate = 100.0
    t = np.arange(400) / rate
    w_marker = np.column_stack([3 * np.sin(2 * np.pi * t), 2 * np.cos(3 * t), 1.0 + 0 * t])  # rad/s, marker frame
    steps = Rotation.from_rotvec(w_marker[:-1] / rate)
    frames = [Rotation.identity()]
    for step in steps:  # exact integration of the body-frame rate
        frames.append(frames[-1] * step)
    frames = Rotation.concatenate(frames)
    q = Rotation.from_euler("xyz", [30.0, -50.0, 100.0], degrees=True).as_matrix()
    w_true = (frames[:-2].inv() * frames[2:]).as_rotvec() * rate / 2.0
    gyr = np.vstack([w_true[:1], w_true, w_true[-1:]]) @ q  # w_sensor = Q^T w_marker
    fitted, residual = analyses._sensor_to_marker_frame(gyr, rate, frames, rate)
    np.testing.assert_allclose(fitted, q, atol=1e-9)
    assert residual < 1e-6
    # signed heading about +z (z up): from x to y is +90
    assert analyses._signed_heading_deg(E_Y, E_X) == pytest.approx(90.0)
    assert analyses._signed_heading_deg(E_X + 0.2 * E_Z, E_Y) == pytest.approx(-90.0)


@pytest.mark.real_data
def test_opensense_knee_hinge_diagnostic_covers_the_refused_thighs_and_shanks(opensense_result):
    """Every side with a thigh or shank the pipeline refused gets a knee-hinge row with its figures."""
    hinge = opensense_result["knee_hinge"]
    results = opensense_result["results"]
    table = opensense_result["calibration"].set_index("sensor_id")
    refused_sides = {r.side for r in table.itertuples() if r.segment in ("thigh", "shank") and r.status == "refused"}
    assert set(hinge["side"]) >= refused_sides and len(hinge) == 2 * len(set(hinge["side"]))
    for row in hinge.itertuples():
        assert row.joint_n_units == len(opensense_result["strides"])  # every stride, turns included
        assert (row.status == "calibrated") != bool(row.reason)
        assert row.pipeline == results[row.sensor_id].status == table.loc[row.sensor_id, "status"]  # not replaced
    text = " ".join(r["result"] for r in analyses._opensense_rows(opensense_result))
    assert "knee" in text and "residual ratio" in text


@pytest.mark.real_data
def test_opensense_goes_through_the_command_line_pipeline(opensense, opensense_result, tmp_path):
    """The notebook's OpenSense calibrations are those of imu-calib import + calibrate --auto."""
    from analysis.layout import load_study
    from analysis.real.recording import to_study
    from analysis.study.auto import calibrate_study_auto

    study = load_study(to_study(opensense, tmp_path / "os"), load_recordings=False)
    auto = calibrate_study_auto(study)
    for (_, sensor_id), result in auto.calibrations.items():
        mine = opensense_result["results"][sensor_id]
        if mine.walking is None:  # rule 6 is the notebook's flagged extra for refused trunk sensors
            assert mine.status == result.status, sensor_id
            if result.calibrated:
                np.testing.assert_allclose(mine.matrix, result.matrix, atol=1e-12)
