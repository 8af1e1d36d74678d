"""The explorer's logic: the same calibration as the pipeline, the truth recovered, bad choices named."""

import matplotlib.pyplot as plt
import numpy as np
import pytest

from analysis.errors import InputError
from analysis.method.calibration import calibrate_from_moments
from analysis.simulate.cohort import SimulationOptions, generate_study
from analysis.study.explore import SIGN_CHOICES, choices, explore, explorer_widget
from analysis.study.figures import figure_exploration
from analysis.study.pipeline import prepare
from analysis.study.truth import read_true_calibrations


@pytest.fixture(scope="module")
def sagittal(tmp_path_factory):
    """Noise-free sagittal motion, one subject, T1 and T4: calibrations equal the truth."""
    options = SimulationOptions(n_subjects=1, repetitions=3, tests=("T1", "T4")).sagittal()
    prepared = prepare(generate_study(tmp_path_factory.mktemp("explore") / "s", options))
    return prepared, read_true_calibrations(prepared.study.root)


def test_choices_list_what_was_recorded(sagittal):
    prepared, _ = sagittal
    available = choices(prepared.study)
    assert available["subjects"] == ["S1"]
    assert available["tests"] == ["T1", "T4"]
    assert available["repetitions"] == [1, 2, 3]
    assert set(available["sensors"]) == set(prepared.study.sensor_ids)


def test_explore_is_the_pipelines_calibration_and_recovers_the_truth(sagittal):
    prepared, truth = sagittal
    study = prepared.study
    exploration = explore(study, "S1", "fb_chest", "T1", [1, 3], truth=truth)
    moments = prepared.reduced.repetitions("S1", "fb_chest", "T1")
    expected = calibrate_from_moments(prepared.reduced.verticals[("S1", "fb_chest")], [moments[1], moments[3]],
                                      right_axis=study.right_axis_vector("fb_chest"))
    np.testing.assert_allclose(exploration.calibration.matrix, expected.matrix, atol=1e-12)
    row = exploration.summary.iloc[0]
    assert row.calibrated and row.n_repetitions == 2 and row.sign_rule == "right_axis" and row.refusal == ""
    assert row.angle_to_truth_deg < 0.1
    assert [s["repetition"] for s in exploration.signals] == [1, 3]
    assert all(s["mask"].any() and not s["mask"].all() for s in exploration.signals)


def test_options_change_the_calibration_and_refusals_are_kept(sagittal):
    prepared, truth = sagittal
    gyr = explore(prepared.study, "S1", "fb_shank_r", "T4", plane_source="gyr", static_estimator="mean", truth=truth)
    assert gyr.summary.iloc[0].plane_source == "gyr" and gyr.summary.iloc[0].angle_to_truth_deg < 0.5
    unsigned = explore(prepared.study, "S1", "fb_shank_r", "T4", sign="none", truth=truth)
    assert not unsigned.summary.iloc[0].sign_resolved
    figure = figure_exploration(gyr)
    assert figure.axes[-1].get_zlim() == figure.axes[-1].get_xlim()
    # the chest does not move in seated shank lifting: refused, and the refusal is shown
    still = explore(prepared.study, "S1", "fb_chest", "T4", truth=truth)
    assert still.calibration is None and not still.summary.iloc[0].calibrated
    assert "too little motion" in still.refusal and np.isnan(still.summary.iloc[0].angle_to_truth_deg)
    assert "refused" in figure_exploration(still)._suptitle.get_text()
    plt.close("all")


@pytest.mark.parametrize(("arguments", "message"), [
    ({"subject_id": "S9"}, "subject_id 'S9' is not one of"),
    ({"test": "T6"}, "test 'T6' is not one of"),
    ({"repetitions": [4]}, r"repetitions \[4\] are not among the recorded \[1, 2, 3\]"),
    ({"sign": "sideways"}, "sign must be one of"),
    ({"plane_source": "mag"}, "plane_source must be one of"),
])
def test_bad_choices_are_named(sagittal, arguments, message):
    prepared, _ = sagittal
    choice = {"subject_id": "S1", "sensor_id": "fb_chest", "test": "T1", **arguments}
    with pytest.raises(InputError, match=message):
        explore(prepared.study, **choice)
    assert "right-axis hint" in SIGN_CHOICES


def test_the_widget_redraws_with_the_changed_option(sagittal):
    prepared, truth = sagittal
    seen = []
    ui = explorer_widget(prepared.study, truth, show=seen.append)
    assert len(seen) == 1 and seen[0].summary.iloc[0].plane_source == "acc"
    controls = {control.description: control for row in ui.children[:2] for control in row.children}
    controls["plane source"].value = "gyr"
    assert seen[-1].summary.iloc[0].plane_source == "gyr"
    controls["repetitions"].value = (2,)
    assert seen[-1].repetitions == (2,)
