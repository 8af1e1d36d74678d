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
def test_opensense_vertical_agrees_with_xsens_and_the_trunk_is_refused(opensense_result):
    result = opensense_result
    assert len(result["vertical"]) == 8 and result["vertical"]["angle_deg"].max() < 1.0
    table = result["calibration"].set_index(["segment", "side"])
    # pelvis and torso do not move in a sagittal plane when walking: refused, not a confident matrix
    assert not table.loc[("waist", "none"), "calibrated"] and not table.loc[("chest", "none"), "calibrated"]
    assert table["calibrated"].any()
    equi = result["equivariance"].set_index("estimator")["max"]
    assert equi["geometric_median"] < 1e-9 and equi["mean"] < 1e-9 and equi["median"] > 1e-4


@pytest.mark.real_data
def test_gaitmap_feet_are_calibrated_and_compared_per_stride(gaitmap_device, gaitmap_foot):
    from analysis.real import read_gaitmap_mocap, read_gaitmap_stride_events

    result = analyses.analyse_gaitmap(gaitmap_device, gaitmap_foot, read_gaitmap_mocap(), read_gaitmap_stride_events())
    feet = result["feet"]
    assert len(feet) == 2 and (feet["refused_because"] == "").all()
    assert len(result["per_stride"]) > 40
    # the per-stride spread is a few degrees: the calibration is repeatable stride to stride
    assert result["per_stride"]["forward_vs_all_strides_deg"].median() < 10


@pytest.mark.real_data
def test_mobgap_walking_lower_back_is_refused(mobgap_result):
    summary = mobgap_result["summary"].set_index("recording")
    gated = summary[summary["walking_accepted"].notna()]
    assert len(gated) >= 2  # recordings whose walking bouts were gated at all
    for name, row in summary.iterrows():
        if pd.isna(row["walking_accepted"]):  # refused before any bout was gated
            assert row["result"] == "refused: no quiet-stance window", name
        else:  # no walking bout accepted, and the reason is given
            assert row["walking_accepted"].startswith("0 of "), name
            assert isinstance(row["walking_refused"], str) and row["walking_refused"], name
    assert "fails requirement 1" in summary.loc["MS_001_TimeMeasure1_Test11_Trial1", "walking_refused"]
    # so no recording has a sit-to-stand vs walking comparison (the column exists only with one)
    assert "sit_to_stand_vs_walking_deg" not in summary.columns


@pytest.mark.real_data
def test_bout_panels_show_the_references_and_the_gated_mobgap_recordings(opensense, opensense_result, mobgap,
                                                                         mobgap_result):
    panels = analyses.bout_panels(opensense, opensense_result, mobgap, mobgap_result)
    turn, quiet = opensense_result["turn_reference"], opensense_result["quiet_reference"]
    assert [p["title"] for p in panels] == [
        f"OpenSense waist (none) {turn}", f"OpenSense shank (right) {quiet}",
        "Mobilise-D HA_001_TimeMeasure1_Test11_Trial1", "Mobilise-D MS_001_TimeMeasure1_Test11_Trial1"]
    np.testing.assert_array_equal(panels[1]["acc"], opensense.acc[quiet])
    kinds = [b.kind for b in panels[0]["bouts"]]
    assert kinds[0] == "quiet_stance" and kinds.count("turn") == 5
    assert panels[0]["bouts"][6:] == opensense_result["results"][turn].bouts
    found = dict(mobgap_result["bouts"])
    assert panels[3]["bouts"] == list(found["MS_001_TimeMeasure1_Test11_Trial1"])
    for panel in panels:
        assert panel["acc"].shape == panel["gyr"].shape == (panel["time_s"].size, 3)


def test_gaitmap_per_stride_table_on_known_values():
    per_stride = pd.DataFrame({
        "side": ["left", "left", "right"],
        "forward_vs_gaitmap_foot_x_deg": [20.0, 24.0, -22.0],
        "forward_vs_all_strides_deg": [1.0, 3.0, 2.0],
    })
    toe_out = pd.DataFrame({"foot": ["left", "right"], "foot_axis_vs_progression_deg": [12.0, -7.0]})
    table = analyses.gaitmap_per_stride_table({"per_stride": per_stride, "toe_out": toe_out})
    assert list(table.columns) == ["quantity", "side", "formatted", "n"]
    assert len(table) == 6
    left_x = table[(table.side == "left") & table.quantity.str.startswith("x0 per stride")]
    assert left_x["formatted"].item() == "22.00 ± 2.83" and left_x["n"].item() == 2
    toe = table[table.quantity.str.startswith("mocap toe-out")]
    assert toe["formatted"].tolist() == ["12.00", "-7.00"]
