"""The committed tables in figures/ agree numerically with a fresh computation.

nbval compares the notebooks' displayed text exactly; this checks the CSV values with a
tolerance (a rounding at a half-way point cannot hide a real change, nor fail spuriously).
Runs on the default study written by ``make data`` (``make test`` depends on it).
"""

import pandas as pd
import pytest

from analysis import paths
from analysis.study.objectives import convergence_table, cross_test_table, set_comparison
from analysis.study.pipeline import prepare
from analysis.study.tables import table_by_segment, table_sets

needs_study = pytest.mark.skipif(not (paths.DEFAULT_STUDY / "recordings.csv").exists(),
                                 reason="the default study is not generated (make data)")


@pytest.fixture(scope="module")
def prepared():
    return prepare(paths.DEFAULT_STUDY)


def _committed(name: str) -> pd.DataFrame:
    return pd.read_csv(paths.FIGURES_DIR / f"{name}.csv")


def _compare(fresh: pd.DataFrame, committed: pd.DataFrame, keys: list[str]) -> None:
    merged = committed.merge(fresh, on=keys, suffixes=("_committed", "_fresh"), validate="one_to_one")
    assert len(merged) == len(committed) == len(fresh)
    for column in ("mean", "sd"):
        pd.testing.assert_series_equal(merged[f"{column}_committed"], merged[f"{column}_fresh"],
                                       check_names=False, atol=1e-6, rtol=0)


@needs_study
def test_table09_test_retest(prepared):
    values, _ = table_by_segment(convergence_table(prepared.calibrations, "retest"), index="tex", value="angle_deg")
    _compare(values, _committed("table09_test_retest_angle"), ["tex", "segment"])


@needs_study
def test_table11_cross_test(prepared):
    values, _ = table_by_segment(cross_test_table(prepared.calibrations), index="tex_pair", value="angle_deg",
                                 decimals=2)
    _compare(values, _committed("table11_cross_test_angle"), ["tex_pair", "segment"])


@needs_study
def test_table08_incremental_sets(prepared):
    incremental = convergence_table(prepared.calibrations, "incremental")
    tests = set_comparison(incremental, value="angle_deg", pair_on=["subject_id", "side", "tex", "subset", "added"])
    values, _ = table_sets(incremental, tests, group="segment", value="angle_deg", with_sd=False)
    committed = _committed("table08_incremental_angle_sets_ttest")
    merged = committed.merge(values, on=["set", "segment"], suffixes=("_committed", "_fresh"))
    assert len(merged) == len(committed)
    pd.testing.assert_series_equal(merged["mean_committed"], merged["mean_fresh"], check_names=False, atol=1e-6, rtol=0)
    pd.testing.assert_series_equal(merged["p_value_committed"], merged["p_value_fresh"], check_names=False,
                                   atol=1e-6, rtol=1e-6)
