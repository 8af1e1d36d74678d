"""The notebooks' summaries beside the tables, on hand-made tables with known answers."""

import numpy as np
import pandas as pd
import pytest

from analysis.study.summaries import (
    REQUIREMENT_FIGURES,
    correlations_line,
    median_abs_lag_samples,
    requirement_medians,
    table02_agreement,
)
from analysis.study.tables import table02_resettable


def test_table02_agreement_counts_only_cells_the_paper_has():
    share = pd.DataFrame({"test": ["T1", "T1", "T2", "T2"], "segment": ["head", "shank", "head", "shank"],
                          "side": ["none", "left", "none", "left"], "share": [1.0, 0.2, 0.4, 0.9], "n": [4] * 4})
    # the paper: head T1 yes (agrees), shank T1 yes (disagrees: 20 %), head T2 no (agrees); no shank T2 cell
    paper = pd.DataFrame({"test": ["T1", "T1", "T2"], "segment": ["head", "shank", "head"],
                          "side": ["none", "left", "none"], "resettable": [True, True, False]})
    values, _ = table02_resettable(share, paper)
    assert table02_agreement(values) == (2, 3)


def test_table02_agreement_needs_the_paper_column():
    with pytest.raises(KeyError):
        table02_agreement(pd.DataFrame({"measured": ["Yes"]}))


def test_requirement_medians_per_segment_and_test():
    rows = []
    for test, segment, values in (("T1", "head", (0.9, 0.8, 0.95)), ("T1", "shank", (0.1, 0.3, 0.2)),
                                  ("T4", "shank", (1.0, 0.98, 0.99))):
        for value in values:
            rows.append({"test": test, "segment": segment, "sagittal_fraction": value,
                         "pitch_fraction": value / 2, "range_of_motion_deg": 100 * value})
    # a failed calibration has no figures: it must not move the medians
    rows.append({"test": "T1", "segment": "head", "sagittal_fraction": np.nan, "pitch_fraction": np.nan,
                 "range_of_motion_deg": np.nan})
    medians = requirement_medians(pd.DataFrame(rows))
    assert list(medians.index) == ["head", "shank"]
    assert list(medians.columns) == [(f, t) for f in REQUIREMENT_FIGURES for t in ("T1", "T4")]
    assert medians.loc["head", ("sagittal_fraction", "T1")] == pytest.approx(0.9)
    assert medians.loc["shank", ("pitch_fraction", "T1")] == pytest.approx(0.1)
    assert medians.loc["shank", ("range_of_motion_deg", "T4")] == pytest.approx(99.0)
    assert np.isnan(medians.loc["head", ("sagittal_fraction", "T4")])  # head never calibrated from T4


def test_median_abs_lag_is_sign_free():
    assert median_abs_lag_samples(pd.DataFrame({"lag_samples": [-3, 1, 2, -2, 0]})) == 2.0
    assert median_abs_lag_samples(pd.DataFrame({"lag_samples": [-4, -4, 1, 1]})) == 2.5


def test_the_correlations_line_says_how_many_and_why_none():
    assert correlations_line(pd.DataFrame({"lag_samples": [-3, 1, 2]})) == "3 correlations; median |lag| (samples): 2.0"
    assert correlations_line(pd.DataFrame(columns=["lag_samples"])).startswith("0 correlations: no pair of sensors")


def test_requirement_medians_without_any_calibration_has_the_figures_and_no_row():
    empty = pd.DataFrame(columns=["subject_id", "sensor_id", "set", "segment", "side", "test", "calibrated",
                                  "meets_requirements", "reason"])
    assert requirement_medians(empty).empty
