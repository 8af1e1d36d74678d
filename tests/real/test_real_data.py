"""The method on the real recordings (skipped without ../shared/datasets)."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from analysis import paths

from analysis.real import readers

from analysis.real import real_data
needs_data = pytest.mark.skipif(not readers.available(paths.SHARED_DATASETS),
                                reason="../shared/datasets (real recordings) not present")


def test_fixed_rotation_recovers_a_known_rotation():
    rng = np.random.default_rng(0)
    raw = rng.normal(size=(500, 3))
    q = Rotation.random(random_state=3).as_matrix()
    np.testing.assert_allclose(real_data.fixed_rotation(raw, raw @ q.T), q, atol=1e-12)


@needs_data
def test_opensense_vertical_agrees_with_xsens_and_the_trunk_is_refused():
    result = real_data.opensense(readers.read_opensense(), rng=np.random.default_rng(0))
    assert result["vertical"]["angle_deg"].max() < 1.0
    table = result["calibration"].set_index(["segment", "side"])
    # pelvis and torso do not move in a sagittal plane when walking: refused, not a confident matrix
    assert not table.loc[("waist", "none"), "calibrated"] and not table.loc[("chest", "none"), "calibrated"]
    assert table["calibrated"].any()
    equi = result["equivariance"].set_index("estimator")["max"]
    assert equi["geometric_median"] < 1e-9 and equi["mean"] < 1e-9 and equi["median"] > 1e-4


@needs_data
def test_gaitmap_feet_are_calibrated_and_compared_per_stride():
    folder = paths.SHARED_DATASETS / "gaitmap_example"
    result = real_data.gaitmap(readers.read_gaitmap(folder), readers.read_gaitmap(folder, rotated=True),
                               readers.read_gaitmap_mocap(folder), readers.read_gaitmap_stride_events(folder))
    feet = result["feet"]
    assert (feet["refused_because"] == "").all()
    assert len(result["per_stride"]) > 40
    # the per-stride spread is a few degrees: the calibration is repeatable stride to stride
    assert result["per_stride"]["forward_vs_all_strides_deg"].median() < 10


@needs_data
def test_mobgap_walking_lower_back_is_refused():
    result = real_data.mobgap([readers.read_mobgap(f) for f in readers.mobgap_files()])
    summary = result["summary"]
    refused = summary["walking_refused"].dropna()
    assert len(refused) >= 1
    assert summary.get("sit_to_stand_vs_walking_deg") is None or summary["sit_to_stand_vs_walking_deg"].isna().all()
