"""The committed accuracy results (``results/accuracy/``, ``make accuracy``) against the code that reads them.

They are produced by a slow target (four 20-subject cohorts), so they are committed; these tests
fail when the code has moved on without them (another set of estimators or variants) and check
that the constants taken from them (:data:`analysis.method.calibration.ACCURACY_SAGITTAL_FRACTION`,
``ACCURACY_PITCH_FRACTION``) still follow from them.
"""

from __future__ import annotations

import numpy as np

from analysis.method.calibration import ACCURACY_PITCH_FRACTION, ACCURACY_SAGITTAL_FRACTION
from analysis.study import accuracy


def _results():
    return accuracy.read_results(accuracy.RESULTS_DIR)


def test_the_results_are_of_the_current_estimators_and_variants():
    rows, stamp = _results()
    assert stamp["estimators"] == accuracy.ESTIMATORS
    assert stamp["hinge_estimators"] == accuracy.HINGE_ESTIMATORS
    assert stamp["two_sensor_estimators"] == {k: list(v) for k, v in accuracy.TWO_SENSOR_ESTIMATORS.items()}
    assert stamp["variants"] == list(accuracy.VARIANTS)
    assert stamp["subjects"] == accuracy.DEFAULT_SUBJECTS
    assert list(rows.columns) == ["variant", *accuracy.ERROR_COLUMNS]
    assert set(rows["variant"]) == set(accuracy.VARIANTS)
    assert set(rows["estimator"]) == set(accuracy.all_estimators())
    assert rows["subject_id"].nunique() == accuracy.DEFAULT_SUBJECTS
    made = rows[rows["calibrated"]]
    assert np.isfinite(made["error_deg"]).all() and (rows.loc[~rows["calibrated"], "reason"] != "").all()


def test_the_accuracy_requirements_follow_from_the_results():
    rows, _ = _results()
    table = accuracy.requirement_thresholds(rows[rows["variant"] == "full"]).set_index("figure")
    assert table.loc["sagittal_fraction", "threshold"] == ACCURACY_SAGITTAL_FRACTION
    assert table.loc["pitch_fraction", "threshold"] == ACCURACY_PITCH_FRACTION
    assert np.isnan(table.loc["range_of_motion_deg", "threshold"])  # none keeps the target: the paper's kept


def test_the_sagittal_cohort_is_exact_for_the_papers_estimator():
    """The pipeline check of the error floor: rigid sagittal motion, no device errors.

    What is left is the quiet stance's sway (the truth is the stance without it): the same error for a
    sensor from every test, so none of it comes from the motion.
    """
    rows, _ = _results()
    paper = rows[(rows["variant"] == "sagittal") & (rows["estimator"] == "paper") & rows["calibrated"]]
    assert len(paper) > 100
    spread = paper.groupby(["subject_id", "sensor_id"])["error_deg"].agg(lambda v: v.max() - v.min())
    assert float(spread.max()) < 1e-3  # the results are rounded to 1e-6 deg
    assert float(paper["error_deg"].max()) < 0.5  # measured 0.13 (sway of one subject's head)
