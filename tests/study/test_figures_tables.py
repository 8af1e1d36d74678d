"""The committed tables in figures/ agree numerically with a fresh computation; the figure builders.

nbval compares the notebooks' displayed text exactly; this checks the CSV values with a
tolerance (a rounding at a half-way point cannot hide a real change, nor fail spuriously).
Runs on the default study written by ``make data`` (``make test`` depends on it).
"""

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from analysis import paths
from analysis.errors import InputError
from analysis.study.figures import (
    error_bar_label,
    figure02_plane_fit,
    figure02_plane_fit_sweep,
    figure_angles_by_repetitions,
    figure_correlation_by_test,
)
from analysis.study.objectives import convergence_table, cross_test_table, set_comparison
from analysis.study.pipeline import prepare
from analysis.study.plane_fit import (
    FITS,
    OUT_OF_PLANE_KINDS,
    SWEEP_DIFFERENCE,
    SweepOptions,
    plane_fit_sweep,
    swing_specific_force,
)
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


# --- the figure builders: what every error bar is, Figure 2's legend and scales, the sweep ---

def _replicated(n_subjects: int = 3, repetitions: int = 2) -> pd.DataFrame:
    """Correlations of 2 segments x 2 Tap x 1 Tex; the limb has 2 sides, the trunk 1."""
    rows = [{"segment": segment, "tap": tap, "tex": "T1", "subject_id": f"S{s}", "side": side,
             "repetition": rep, "r": 0.9}
            for segment, sides in (("chest", ("none",)), ("shank", ("left", "right")))
            for tap in ("T1", "T2") for s in range(n_subjects) for side in sides for rep in range(1, repetitions + 1)]
    return pd.DataFrame(rows)


def test_error_bar_label_names_the_statistic_what_varies_and_n():
    frame = _replicated()
    assert error_bar_label(frame, ["segment", "tap", "tex"]) == \
        "mean ± SD over subjects, sides and repetitions (n = 6-12 per point)"
    # one repetition each: repetitions no longer vary within a point and are not named
    single = frame[frame.repetition == 1]
    assert error_bar_label(single, ["segment", "tap", "tex"]) == "mean ± SD over subjects and sides (n = 3-6 per point)"
    assert error_bar_label(single[single.segment == "chest"], ["segment", "tap", "tex"]) == \
        "mean ± SD over subjects (n = 3 per point)"
    assert error_bar_label(frame, ["segment", "tap", "tex"], None) == \
        "mean over subjects, sides and repetitions (n = 6-12 per point; no error bar)"
    with pytest.raises(InputError, match="errorbar: 'ci'"):
        error_bar_label(frame, ["segment"], "ci")


def test_a_sensor_replicate_absorbs_its_set_and_side():
    frame = pd.DataFrame({"segment": "shank", "k": 1, "tex": "T4", "subject_id": ["S1", "S1", "S2", "S2"],
                          "sensor_id": ["a", "b", "a", "b"], "set": ["frontal", "lateral"] * 2,
                          "side": "left", "angle_deg": 1.0})
    assert error_bar_label(frame, ["segment", "k", "tex"], None) == \
        "mean over subjects and sensors (n = 4 per point; no error bar)"


def test_figures_with_error_bars_say_what_they_are():
    frame = _replicated()
    figure = figure_correlation_by_test(frame)
    assert figure._supxlabel.get_text() == f"points: {error_bar_label(frame, ['segment', 'tap', 'tex'])}"
    angles = _replicated().rename(columns={"tap": "k", "r": "angle_deg"}).assign(k=lambda f: f.k.str[1].astype(int))
    figure = figure_angles_by_repetitions(angles)
    assert figure._supxlabel.get_text() == f"points: {error_bar_label(angles, ['segment', 'k', 'tex'], None)}"
    plt.close("all")


def test_figure02_has_a_legend_and_equal_scales():
    _, samples = swing_specific_force("rolled segment", lever_arm_m=0.3, range_of_motion_deg=60.0,
                                      out_of_plane_share=0.3)
    figure = figure02_plane_fit(samples, true_axis=[0.0, 1.0, 0.0])
    labels = [text.get_text() for text in figure.legends[0].get_texts()]
    assert labels == ["samples a", "origin-symmetric samples -a", "fitted plane", "fitted normal",
                      "true medial-lateral axis", "origin"]
    extent = np.abs(samples).max()
    for axis in figure.axes:
        for limits in (axis.get_xlim(), axis.get_ylim(), axis.get_zlim()):
            np.testing.assert_allclose(limits, (-extent, extent))
        np.testing.assert_allclose(axis.get_box_aspect() / axis.get_box_aspect()[0], 1.0)
    assert [axis.get_title() for axis in figure.axes] == list(FITS.values())
    plt.close("all")


def test_the_sweep_figure_maps_every_value():
    sweep = plane_fit_sweep(SweepOptions(lever_arms_m=(0.0, 0.5), ranges_of_motion_deg=(5.0, 60.0),
                                         out_of_plane_shares=(0.0, 0.3)))
    figure = figure02_plane_fit_sweep(sweep)
    maps = [axis for axis in figure.axes if axis.images]
    assert len(maps) == len(OUT_OF_PLANE_KINDS) * 2
    first = sweep[(sweep.kind == "wobble") & (sweep.lever_arm_m == 0.0)]
    shown = maps[0].images[0].get_array()
    expected = first.pivot(index="out_of_plane_share", columns="range_of_motion_deg", values=SWEEP_DIFFERENCE)
    np.testing.assert_allclose(shown, expected.to_numpy())
    assert maps[0].get_title() == "wobble, lever arm 0 m"
    plt.close("all")
