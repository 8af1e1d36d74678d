"""analysis.study.accuracy: the estimators against the truth (issue 11), on small cohorts and known rows."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from analysis.errors import InputError
from analysis.simulate.cohort import generate_study
from analysis.study import accuracy

TESTS = ("T3", "T6")


@pytest.fixture(scope="module")
def cohorts(tmp_path_factory):
    """One subject, two repetitions of T3 and T6: the sagittal (exact) and the full simulation."""
    root = tmp_path_factory.mktemp("accuracy")
    folders = {}
    for variant in ("sagittal", "full"):
        options = accuracy.variant_options(variant, 1, repetitions=2)
        options = type(options)(**{**options.__dict__, "tests": TESTS})
        folders[variant] = generate_study(root / variant.replace(" ", "-"), options)
    return folders


@pytest.fixture(scope="module")
def rows(cohorts):
    return pd.concat([accuracy.variant_errors(folder).assign(variant=variant) for variant, folder in cohorts.items()],
                     ignore_index=True)


def test_every_estimator_is_exact_on_sagittal_rigid_motion(rows):
    sagittal = rows[rows["variant"] == "sagittal"]
    assert set(sagittal["estimator"]) == set(accuracy.all_estimators())
    made = sagittal[sagittal["calibrated"]]
    assert made.groupby("estimator").size().min() >= 4
    # exact up to the quiet stance's sway (the truth is the stance without sway): measured at most 0.016 deg
    feet_by_gyroscope = (made["segment"] == "foot") & (made["estimator"] == "gyroscope axis")
    assert float(made.loc[~feet_by_gyroscope, "error_deg"].max()) < 0.05
    # a planted foot turns a little about other axes than its pitch (pitch share 0.9997): the principal
    # rotation axis is then off by a fraction of a degree (measured 0.23-0.70), the plane of the paper is not
    assert float(made.loc[feet_by_gyroscope, "error_deg"].max()) < 1.0
    paper = sagittal[(sagittal["estimator"] == "paper") & ~sagittal["tex"].str.contains("+", regex=False)]
    assert not paper.duplicated(["sensor_id", "tex"]).any()
    assert set(paper["tex"]) == set(TESTS)


def test_the_full_simulation_has_errors_and_keeps_refusals_with_reasons(rows):
    full = rows[rows["variant"] == "full"]
    made = full[full["calibrated"]]
    assert float(made["error_deg"].median()) > 0.1  # soft tissue and device errors move every calibration
    refused = full[~full["calibrated"]]
    assert (refused["reason"].str.len() > 0).all()
    assert refused["error_deg"].isna().all()
    assert (made["reason"] == "").all()
    # pooled tests appear for the legs (T6 only here: no pool of two) and for nothing else
    assert not full["tex"].str.contains("+", regex=False).any()


def test_summary_is_the_mean_over_subjects_of_sensor_means():
    frame = pd.DataFrame({
        "variant": "full", "estimator": "paper", "tex": "T3", "segment": "head",
        "subject_id": ["S1", "S1", "S2", "S2", "S3", "S3"], "sensor_id": ["a", "b"] * 3,
        "calibrated": [True, True, True, False, True, True], "error_deg": [1.0, 3.0, 4.0, np.nan, 0.5, 1.5],
        "split_half_deg": [0.1, 0.3, 0.2, np.nan, 0.4, 0.5], "meets_requirements": [True, False, True, False, True,
                                                                                    True]})
    (row,) = accuracy.segment_summary(frame).to_dict("records")
    subject_means = np.array([2.0, 4.0, 1.0])
    half = stats.t.ppf(0.975, 2) * subject_means.std(ddof=1) / np.sqrt(3)
    assert row["mean_deg"] == pytest.approx(7.0 / 3.0)
    assert row["ci_low_deg"] == pytest.approx(7.0 / 3.0 - half)
    assert row["ci_high_deg"] == pytest.approx(7.0 / 3.0 + half)
    assert row["success_share"] == pytest.approx(5 / 6)
    assert row["median_deg"] == pytest.approx(1.5)
    assert row["split_half_median_deg"] == pytest.approx(0.3)
    assert row["meets_requirements_share"] == pytest.approx(0.8)
    assert (row["subjects"], row["calibrations"]) == (3, 6)


def _threshold_rows(n: int = 400, seed: int = 0) -> pd.DataFrame:
    """Calibrations whose error is 10 (1 - sagittal share) deg: the mean of those >= t is 10 (1 - mean share)."""
    rng = np.random.default_rng(seed)
    sagittal = rng.uniform(0.5, 1.0, n)
    return pd.DataFrame({"estimator": "paper", "tex": "T3", "calibrated": True, "sagittal_fraction": sagittal,
                         "pitch_fraction": np.full(n, 0.95), "range_of_motion_deg": np.full(n, 45.0),
                         "error_deg": 10.0 * (1.0 - sagittal)})


def test_requirement_thresholds_pick_the_loosest_that_keeps_the_target():
    frame = _threshold_rows()
    table = accuracy.requirement_thresholds(frame, target_deg=2.0).set_index("figure")
    chosen = table.loc["sagittal_fraction", "threshold"]
    grid = accuracy.THRESHOLD_GRID["sagittal_fraction"]
    error, share = frame["error_deg"].to_numpy(), frame["sagittal_fraction"].to_numpy()
    assert error[share >= chosen].mean() <= 2.0
    looser = grid[grid < chosen].max()
    assert error[share >= looser].mean() > 2.0  # one step looser breaks it
    # uniform shares on [0.5, 1]: the mean of those >= t is 10 (1 - (1 + t) / 2) <= 2 from t = 0.6 on
    assert chosen == pytest.approx(0.6, abs=0.021)
    assert table.loc["sagittal_fraction", "paper_threshold"] == 0.8
    assert table.loc["sagittal_fraction", "paper_mean_deg"] == pytest.approx(error[share >= 0.8].mean())
    # pitch and range are the same for every calibration: a threshold on them accepts all (mean 2.5 deg) or
    # none, so none keeps the target
    assert np.isnan(table.loc["range_of_motion_deg", "threshold"])
    assert np.isnan(table.loc["pitch_fraction", "threshold"])
    assert table.loc["pitch_fraction", "paper_mean_deg"] == pytest.approx(error.mean())


def test_requirement_map_counts_what_both_thresholds_accept():
    frame = _threshold_rows(50)
    grid = accuracy.requirement_map(frame)
    cell = grid[(grid["sagittal_fraction"] == 0.7) & (grid["pitch_fraction"] == 0.9)].iloc[0]
    keep = frame["sagittal_fraction"] >= 0.7
    assert cell["accepted"] == keep.sum()
    assert cell["mean_deg"] == pytest.approx(frame.loc[keep, "error_deg"].mean())
    assert grid[grid["pitch_fraction"] == 1.0]["accepted"].eq(0).all()  # 0.95 < 1: nothing accepted


def _summary(values: dict) -> pd.DataFrame:
    rows = []
    for (variant, estimator, segment, tex), (mean, share) in values.items():
        rows.append({"variant": variant, "estimator": estimator, "segment": segment, "tex": tex, "mean_deg": mean,
                     "ci_low_deg": mean - 0.1, "ci_high_deg": mean + 0.1, "success_share": share,
                     "split_half_median_deg": 0.5, "subjects": 5, "calibrations": 10, "median_deg": mean,
                     "p90_deg": mean, "meets_requirements_share": 1.0})
    return pd.DataFrame(rows)


def test_recommendation_targets_and_floor():
    summary = _summary({
        ("full", "paper", "head", "T3"): (2.4, 1.0), ("full", "gyroscope axis", "head", "T3"): (0.7, 1.0),
        ("full", "combined", "head", "T1"): (0.5, 0.5),  # better but too often refused: does not compete
        ("no device errors", "paper", "head", "T3"): (1.9, 1.0),
        ("full", "paper", "thigh", "T6"): (3.6, 1.0), ("full", "combined", "thigh", "T6"): (2.3, 1.0),
        ("no device errors", "paper", "thigh", "T6"): (2.0, 1.0),
        ("full", "paper", "shank", "T6"): (4.8, 1.0), ("no device errors", "paper", "shank", "T6"): (1.0, 1.0),
    })
    best = accuracy.recommendation(summary).set_index("segment")
    assert (best.loc["head", "estimator"], best.loc["head", "tex"]) == ("gyroscope axis", "T3")
    assert accuracy.recommendation(summary, estimators=["paper"]).set_index("segment").loc["thigh", "tex"] == "T6"
    table = accuracy.estimator_table(summary)
    assert table.loc[(table["estimator"] == "paper") & (table["segment"] == "head"), "floor_deg"].item() == 1.9
    targets = accuracy.targets_table(table).set_index(["segment", "tex"])
    assert bool(targets.loc[("head", "T3"), "met"])
    assert targets.loc[("head", "T3"), "best_estimator"] == "gyroscope axis"
    # thigh: 2.3 > 2, but the floor 2.0 is not above the target: not met
    assert not bool(targets.loc[("thigh", "T6"), "met"])
    assert not bool(targets.loc[("shank", "T6"), "met"])  # 4.8 > 2 and > 1.2 x 1.0
    assert targets.loc[("chest", "T3"), "how"] == "no estimator calibrates this cell"
    floor = accuracy.floor_table(summary).set_index(["segment", "tex"])
    assert floor.loc[("thigh", "T6"), "soft_tissue_share"] == pytest.approx(2.0 / 3.6)


def test_targets_within_the_floor_margin_where_the_floor_is_above_the_target():
    summary = _summary({("full", "paper", "thigh", "T6"): (2.9, 1.0),
                        ("no device errors", "paper", "thigh", "T6"): (2.5, 1.0)})
    targets = accuracy.targets_table(accuracy.estimator_table(summary)).set_index(["segment", "tex"])
    assert bool(targets.loc[("thigh", "T6"), "met"])  # 2.9 <= 1.2 x 2.5 = 3.0
    assert "within 1.2x the floor" in targets.loc[("thigh", "T6"), "how"]


def test_results_round_trip(rows, tmp_path):
    stamp = {"subjects": 1, "variants": ["sagittal", "full"]}
    accuracy.write_results(rows, tmp_path, stamp)
    back, stamp_back = accuracy.read_results(tmp_path)
    assert stamp_back == stamp
    assert list(back.columns) == list(rows.columns)
    assert len(back) == len(rows)
    np.testing.assert_allclose(back["error_deg"], rows["error_deg"], atol=1e-6)
    assert back["calibrated"].dtype == bool and (back["calibrated"] == rows["calibrated"]).all()
    assert (back["reason"] == rows["reason"]).all()
    with pytest.raises(InputError, match="make accuracy"):
        accuracy.read_results(tmp_path / "none")
    with pytest.raises(InputError, match="variant"):
        accuracy.variant_options("soft", 1)


def test_recommendation_comparison_names_the_papers_choice():
    summary = _summary({
        ("full", "paper", "head", "T3"): (2.4, 1.0), ("full", "paper", "head", "T1"): (0.7, 1.0),
        ("full", "gyroscope axis", "head", "T3"): (0.6, 1.0), ("full", "paper", "foot", "T4"): (1.8, 1.0)})
    table = accuracy.recommendation_comparison(summary).set_index("segment")
    assert tuple(table.loc["head", ["best_estimator", "best_tex"]]) == ("gyroscope axis", "T3")
    assert (table.loc["head", "paper_best_tex"], table.loc["head", "paper_best_deg"]) == ("T1", 0.7)
    assert (table.loc["head", "paper_recommended_tex"], table.loc["head", "paper_recommended_deg"]) == ("T3", 2.4)
    assert table.loc["foot", "paper_recommended_tex"] == "" and np.isnan(table.loc["foot", "paper_recommended_deg"])
    assert table.loc["chest", "best_estimator"] == ""  # no cell


def test_estimator_table_costs_and_overview():
    summary = _summary({("full", "paper", "head", "T3"): (2.0, 1.0), ("full", "paper", "head", "T1"): (1.0, 0.5),
                        ("full", "robust", "head", "T3"): (1.5, 1.0),
                        ("no device errors", "paper", "head", "T3"): (1.0, 1.0)})
    table = accuracy.estimator_table(summary, costs={"cohort": "full", "paper": 0.3, "robust": 0.9})
    overview = accuracy.estimator_overview(table).set_index("estimator")
    assert overview.loc["paper", "cells"] == 2 and overview.loc["paper", "median_mean_deg"] == 1.5
    assert overview.loc["paper", "median_success_share"] == 0.75
    assert overview.loc["robust", "median_above_floor"] == 1.5
    assert overview.loc["robust", "cost_ms_per_calibration"] == 0.9


def test_out_of_plane_spread_is_relative_to_each_calibrations_median(cohorts):
    from analysis.layout import load_study
    from analysis.study.reduce import reduce_study

    study = load_study(cohorts["full"], load_recordings=False)
    spread = accuracy.out_of_plane_spread(study, reduce_study(study))
    assert len(spread) > 0
    medians = spread.groupby(["subject_id", "sensor_id", "tex"])["energy_over_median"].median()
    np.testing.assert_allclose(medians, 1.0, rtol=1e-12)  # each calibration's median is 1 by construction
    assert (spread["energy_over_median"] >= 0).all()


def test_thresholds_by_estimator_and_the_best_estimators_own_floor():
    frame = pd.concat([_threshold_rows(200, seed=1), _threshold_rows(200, seed=2).assign(estimator="combined")])
    table = accuracy.requirement_thresholds_by_estimator(frame)
    assert list(table["estimator"].unique()) == ["paper", "combined"]
    assert len(table) == 2 * len(accuracy.THRESHOLD_GRID)
    summary = _summary({("full", "gyroscope axis", "head", "T3"): (0.8, 1.0),
                        ("full", "paper", "head", "T3"): (2.0, 1.0),
                        ("no device errors", "gyroscope axis", "head", "T3"): (0.7, 1.0),
                        ("rigid", "gyroscope axis", "head", "T3"): (0.6, 1.0),
                        ("no device errors", "paper", "head", "T3"): (1.9, 1.0)})
    targets = accuracy.targets_table(accuracy.estimator_table(summary), summary).set_index(["segment", "tex"])
    assert targets.loc[("head", "T3"), "best_no_device_errors_deg"] == 0.7
    assert targets.loc[("head", "T3"), "best_rigid_deg"] == 0.6


def test_relative_rotation_is_recovered_through_a_clock_offset():
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(3)
    rotation = Rotation.random(random_state=4).as_matrix()
    t = np.arange(600) / 100.0
    recordings_a, recordings_b = [], []
    for lag in (0, 3, -5):  # the second set's clock ahead or behind by some samples
        w = np.stack([np.sin(2.1 * t), 0.5 * np.cos(3.3 * t), 0.3 * np.sin(1.3 * t + 1)], axis=1)
        w += 0.01 * rng.normal(size=w.shape)
        shifted = np.roll(w, lag, axis=0)  # b's sample k is a's sample k - lag
        recordings_a.append((w @ rotation.T)[10:-10])
        recordings_b.append(shifted[10:-10])
    estimate = accuracy.relative_rotation(recordings_a, recordings_b, 100.0)
    assert float(np.degrees(np.arccos(np.clip((np.trace(estimate.T @ rotation) - 1) / 2, -1, 1)))) < 0.5
    one_axis = [np.outer(np.sin(2.1 * t), [0.0, 1.0, 0.0])]
    with pytest.raises(Exception, match="about one axis only"):
        accuracy.relative_rotation(one_axis, one_axis, 100.0)


def test_two_sensors_with_the_known_rotation_are_exact_on_sagittal_motion(rows):
    sagittal = rows[rows["variant"] == "sagittal"]
    known = sagittal[sagittal["estimator"].str.contains("known rotation") & sagittal["calibrated"]]
    assert len(known) > 10 and float(known["error_deg"].max()) < 0.05
    # one rotation axis leaves the relative rotation free: the estimated pooling refuses, with the reason
    estimated = sagittal[sagittal["estimator"].isin(["two sensors", "two sensors combined"])]
    assert len(estimated) > 0 and not estimated["calibrated"].any()
    assert estimated["reason"].str.contains("relative rotation").all()
    full = rows[(rows["variant"] == "full") & (rows["estimator"] == "two sensors")]
    assert full["calibrated"].mean() > 0.5 and (full["n_repetitions"] >= 4).all()  # both sensors' repetitions


def test_estimators_using_the_truth_do_not_compete():
    oracle = next(iter(accuracy.ORACLE_ESTIMATORS))
    summary = _summary({("full", "paper", "shank", "T6"): (6.0, 1.0), ("full", oracle, "shank", "T6"): (1.0, 1.0),
                        ("full", "combined", "shank", "T6"): (1.2, 1.0),
                        ("no device errors", "paper", "shank", "T6"): (6.0, 1.0)})
    assert accuracy.recommendation(summary).set_index("segment").loc["shank", "estimator"] == "combined"
    targets = accuracy.targets_table(accuracy.estimator_table(summary)).set_index(["segment", "tex"])
    assert targets.loc[("shank", "T6"), "best_estimator"] == "combined"
