"""The paired t-test and the mixed-model wrapper against published and closed-form answers."""

import warnings

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from analysis.errors import InputError
from analysis.study.objectives import set_comparison, set_comparison_models
from analysis.study.stats import (
    BOUNDARY_SD_RATIO,
    NOT_COMPUTABLE,
    _boundary_sd,
    conclusions_differ,
    mixed_model_effect,
    mixed_model_reason,
    mixed_model_terms,
    mixed_model_terms_reason,
    paired_t_test,
    reported,
    t_test_reason,
)
from analysis.study.tables import notes, table01_subjects, table_by_segment, table_models, table_sets

# Student (1908), "The probable error of a mean", Biometrika 6: extra hours of sleep of 10
# patients under two drugs (R's datasets::sleep).  Published: t = -4.062, df = 9, p = 0.00283,
# mean difference -1.58, 95 % CI [-2.460, -0.700] (R: t.test(extra ~ group, paired = TRUE)).
DRUG_A = [0.7, -1.6, -0.2, -1.2, -0.1, 3.4, 3.7, 0.8, 0.0, 2.0]
DRUG_B = [1.9, 0.8, 1.1, 0.1, -0.1, 4.4, 5.5, 1.6, 4.6, 3.4]
SLEEP = pd.DataFrame({"subject_id": [f"P{i}" for i in range(10)] * 2, "drug": ["A"] * 10 + ["B"] * 10,
                      "extra": DRUG_A + DRUG_B})


def test_paired_t_test_reproduces_students_sleep_data():
    result = paired_t_test(SLEEP, pair_on=["subject_id"], condition="drug", value="extra", first="A", second="B")
    assert result["n"] == 10 and result["df"] == 9
    assert result["t"] == pytest.approx(-4.062, abs=5e-4)
    assert result["p_value"] == pytest.approx(0.00283, abs=5e-6)
    assert result["mean_difference"] == pytest.approx(-1.58, abs=1e-12)
    assert result["ci_low"] == pytest.approx(-2.4599, abs=1e-4)
    assert result["ci_high"] == pytest.approx(-0.7001, abs=1e-4)
    assert result["label"] == "**"
    # the same numbers independently: scipy on the two columns, and the formula on the differences
    reference = sps.ttest_rel(DRUG_A, DRUG_B)
    assert result["t"] == pytest.approx(float(reference.statistic), rel=1e-12)
    d = np.subtract(DRUG_A, DRUG_B)
    assert result["t"] == pytest.approx(d.mean() / (d.std(ddof=1) / np.sqrt(10)), rel=1e-12)


def test_paired_t_test_averages_rows_equal_on_pair_on_and_drops_unpaired():
    extra = pd.concat([SLEEP, pd.DataFrame({"subject_id": ["P0", "Q"], "drug": ["A", "A"], "extra": [0.7, 9.0]})],
                      ignore_index=True)  # P0's duplicate is equal, Q has no B
    result = paired_t_test(extra, pair_on=["subject_id"], condition="drug", value="extra", first="A", second="B")
    assert result["n"] == 10 and result["t"] == pytest.approx(-4.0621, abs=1e-4)


def test_mixed_model_with_one_unit_per_subject_is_the_paired_t_test():
    """The sleep data as a random-intercept model (lme4: group effect 1.58, SE 0.389, t 4.06)."""
    result = mixed_model_effect(SLEEP, pair_on=["subject_id"], condition="drug", value="extra", first="A",
                                second="B", significant_digits=None)
    d = np.subtract(DRUG_A, DRUG_B)
    assert result["n_subjects"] == 10 and result["df"] == 9
    assert result["effect"] == pytest.approx(-1.58, abs=1e-9)
    assert result["se"] == pytest.approx(d.std(ddof=1) / np.sqrt(10), rel=1e-6)
    assert result["se"] == pytest.approx(0.389, abs=5e-4)
    assert result["t"] == pytest.approx(-4.062, abs=5e-4)
    assert result["p_value"] == pytest.approx(0.00283, abs=5e-6)
    assert result["ci_low"] == pytest.approx(-2.4599, abs=1e-4)
    assert result["ci_high"] == pytest.approx(-0.7001, abs=1e-4)


def _balanced(seed=7, n_subjects=6, sides=("left", "right"), units=5, effect=0.8, sd_subject=0.6):
    """Both conditions on every unit; each subject has its own effect (subject x condition)."""
    rng = np.random.default_rng(seed)
    rows = []
    for s in range(n_subjects):
        level, own = rng.normal(0.0, 2.0), rng.normal(0.0, sd_subject)
        for side in sides:
            for u in range(units):
                shared = rng.normal(0.0, 1.0)  # the unit's own level, common to both conditions
                for condition, shift in (("frontal", effect + own), ("lateral", 0.0)):
                    rows.append({"subject_id": f"S{s}", "side": side, "unit": u, "set": condition,
                                 "y": level + shared + shift + rng.normal(0.0, 0.3)})
    return pd.DataFrame(rows)


def test_balanced_mixed_model_effect_is_the_mean_of_subject_differences():
    """Balanced random-intercept model of the differences: effect = mean, SE = SD / sqrt(n)."""
    frame = _balanced()
    result = mixed_model_effect(frame, pair_on=["subject_id", "side", "unit"], condition="set", value="y",
                                first="frontal", second="lateral", significant_digits=None)
    means = frame.pivot_table(index="subject_id", columns="set", values="y")
    d = means["frontal"] - means["lateral"]
    assert result["n_subjects"] == 6 and result["n_units"] == 60 and result["df"] == 5
    assert result["effect"] == pytest.approx(d.mean(), rel=1e-9)
    assert result["se"] == pytest.approx(d.std(ddof=1) / np.sqrt(6), rel=1e-4)
    subject_level = sps.ttest_rel(means["frontal"], means["lateral"])
    assert result["p_value"] == pytest.approx(float(subject_level.pvalue), rel=1e-3)
    assert result["converged"]
    # the naive t-test on the 60 pairs is far more confident than the 6 subjects allow
    naive = paired_t_test(frame, pair_on=["subject_id", "side", "unit"], condition="set", value="y",
                          first="frontal", second="lateral")
    assert naive["p_value"] < result["p_value"] / 10


def test_a_nested_level_enters_only_where_it_splits_the_subject():
    frame = _balanced(seed=3)
    two_sides = mixed_model_effect(frame, pair_on=["subject_id", "side", "unit"], condition="set", value="y",
                                   first="frontal", second="lateral", nested=["side"])
    assert two_sides["components"] == "subject_id, side"
    midline = _balanced(seed=3, sides=("none",))
    one_side = mixed_model_effect(midline, pair_on=["subject_id", "side", "unit"], condition="set", value="y",
                                  first="frontal", second="lateral", nested=["side"])
    assert one_side["components"] == "subject_id"  # side is the subject itself: confounded, left out


def test_the_effect_sign_is_first_minus_second():
    frame = _balanced(effect=2.0, sd_subject=0.2)
    forward = mixed_model_effect(frame, pair_on=["subject_id", "side", "unit"], condition="set", value="y",
                                 first="frontal", second="lateral")
    backward = mixed_model_effect(frame, pair_on=["subject_id", "side", "unit"], condition="set", value="y",
                                  first="lateral", second="frontal")
    assert forward["effect"] == pytest.approx(2.0, abs=0.3) and forward["p_value"] < 0.001
    assert backward["effect"] == pytest.approx(-forward["effect"], rel=1e-9)
    assert backward["ci_low"] == pytest.approx(-forward["ci_high"], rel=1e-6)


def test_mixed_model_refuses_bad_arguments_and_reports_too_few_subjects():
    frame = _balanced()
    with pytest.raises(InputError, match="no column"):
        mixed_model_effect(frame, pair_on=["subject_id", "unit"], condition="set", value="angle_deg",
                           first="frontal", second="lateral")
    with pytest.raises(InputError, match="must be in pair_on"):
        mixed_model_effect(frame, pair_on=["subject_id", "unit"], condition="set", value="y",
                           first="frontal", second="lateral", nested=["side"])
    with pytest.raises(InputError, match="both 'frontal'"):
        mixed_model_effect(frame, pair_on=["subject_id", "unit"], condition="set", value="y",
                           first="frontal", second="frontal")
    one = mixed_model_effect(frame[frame.subject_id == "S0"], pair_on=["subject_id", "side", "unit"],
                             condition="set", value="y", first="frontal", second="lateral")
    assert one["n_subjects"] == 1 and np.isnan(one["p_value"]) and one["label"] == NOT_COMPUTABLE
    assert one["reason"].startswith("1 subject (S0): a mixed model needs at least 3 subjects")
    # two subjects: the subject variance from two levels, a t on 1 df (+-12.7 SE): not computable either
    two = mixed_model_effect(frame[frame.subject_id.isin(["S0", "S1"])], pair_on=["subject_id", "side", "unit"],
                             condition="set", value="y", first="frontal", second="lateral")
    assert two["n_subjects"] == 2 and np.isnan(two["effect"]) and "2 subjects (S0, S1)" in two["reason"]
    three = mixed_model_effect(frame[frame.subject_id.isin(["S0", "S1", "S2"])],
                               pair_on=["subject_id", "side", "unit"], condition="set", value="y",
                               first="frontal", second="lateral")
    assert three["reason"] == "" and three["df"] == 2 and np.isfinite(three["p_value"])
    none = mixed_model_effect(frame[frame.set == "frontal"], pair_on=["subject_id", "side", "unit"],
                              condition="set", value="y", first="frontal", second="lateral")
    assert none["reason"] == "no unit measured in both 'frontal' and 'lateral'" and none["label"] == NOT_COMPUTABLE


def test_paired_t_test_with_too_few_units_is_not_computable_and_says_why():
    frame = _balanced(n_subjects=3)
    pair_on = ["subject_id", "side", "unit"]
    one = paired_t_test(frame[frame.subject_id == "S0"], pair_on=pair_on, condition="set", value="y",
                        first="frontal", second="lateral")
    # ten pairs, but from one subject: a test of that subject's sensors, not of the sets
    assert one["n"] == 10 and np.isnan(one["p_value"]) and np.isnan(one["t"]) and one["label"] == NOT_COMPUTABLE
    assert one["reason"].startswith("pairs from 1 subject (S0): a paired t-test needs pairs from at least 2 subjects")
    mine = frame[frame.subject_id == "S0"].pivot_table(index=pair_on, columns="set", values="y")
    assert one["mean_difference"] == pytest.approx((mine["frontal"] - mine["lateral"]).mean())  # still described
    two = paired_t_test(frame[frame.subject_id.isin(["S0", "S1"])], pair_on=pair_on, condition="set", value="y",
                        first="frontal", second="lateral")
    assert two["reason"] == "" and two["n"] == 20 and two["df"] == 19 and np.isfinite(two["p_value"])
    single = paired_t_test(frame[(frame.unit == 0) & (frame.side == "left") & (frame.subject_id == "S0")],
                           pair_on=pair_on, condition="set", value="y", first="frontal", second="lateral")
    assert single["n"] == 1 and single["reason"] == "1 pair: a paired t-test needs at least 2"
    # without the subject among pair_on the pairs are taken as independent (as the sleep data's patients)
    flat = paired_t_test(frame[frame.subject_id == "S0"], pair_on=["side", "unit"], condition="set", value="y",
                         first="frontal", second="lateral")
    assert flat["reason"] == "" and np.isfinite(flat["p_value"])
    equal = pd.DataFrame({"subject_id": ["A", "A", "B", "B"], "set": ["frontal", "lateral"] * 2,
                          "y": [1.0, 0.5, 2.0, 1.5]})
    same = paired_t_test(equal, pair_on=["subject_id"], condition="set", value="y", first="frontal", second="lateral")
    assert same["label"] == NOT_COMPUTABLE and "all equal" in same["reason"] and same["mean_difference"] == 0.5
    assert t_test_reason(0, first="a", second="b") == "no unit measured in both 'a' and 'b'"
    assert mixed_model_reason(["S1", "S2", "S3"]) == ""


def test_no_warning_leaks_out_of_the_fit():
    frame = _balanced(sd_subject=0.0)  # the subject variance on the boundary: statsmodels warns
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = mixed_model_effect(frame, pair_on=["subject_id", "side", "unit"], condition="set", value="y",
                                    first="frontal", second="lateral", nested=["side"])
    assert np.isfinite(result["se"])


def test_set_comparison_models_and_where_the_conclusions_differ():
    frames = []
    for segment, effect in (("head", 0.8), ("waist", 0.0)):
        frames.append(_balanced(seed=11 if segment == "head" else 5, effect=effect, sd_subject=0.9)
                      .assign(segment=segment))
    frame = pd.concat(frames, ignore_index=True)
    table = set_comparison_models(frame, value="y", pair_on=["subject_id", "side", "unit"], nested=["side"])
    assert list(table["segment"]) == ["head", "waist"]
    for row in table.itertuples(index=False):
        # balanced: the same point estimate (the mixed model's reported to MIXED_MODEL_SIGNIFICANT_DIGITS)
        assert row.mixed_effect == pytest.approx(reported(row.t_effect), rel=1e-9)
        assert row.mixed_ci_high - row.mixed_ci_low > row.t_ci_high - row.t_ci_low  # wider: 6 subjects, not 60
    differ = conclusions_differ(table)
    expected = (table["t_p_value"] < 0.05) != (table["mixed_p_value"] < 0.05)
    assert list(differ["segment"]) == list(table.loc[expected, "segment"])
    assert set(differ["which"]) <= {"t-test only", "mixed model only"}
    values, layout = table_models(table, group="segment")
    assert list(layout["segment"]) == ["head", "waist"] and "mixed model: effect [95 % CI]" in layout


def test_conclusions_differ_by_hand():
    table = pd.DataFrame({"g": list("abcd"), "t_p_value": [0.01, 0.2, 0.01, np.nan],
                          "mixed_p_value": [0.3, 0.01, 0.02, 0.01]})
    differ = conclusions_differ(table)
    assert list(differ["g"]) == ["a", "b"] and list(differ["which"]) == ["t-test only", "mixed model only"]


def test_mixed_model_terms_finds_a_real_effect_and_not_a_null_one():
    rng = np.random.default_rng(5)
    rows = []
    for s in range(6):
        level = rng.normal(0.0, 1.0)
        for tap, shift in (("T1", 0.0), ("T2", 1.5)):
            for tex in ("T1", "T2", "T3"):
                for rep in range(4):
                    rows.append({"subject_id": f"S{s}", "tap": tap, "tex": tex, "repetition": rep,
                                 "r": level + shift + rng.normal(0.0, 0.5)})
    frame = pd.DataFrame(rows)
    terms, coefficients, _ = mixed_model_terms(frame, "C(tex) + C(tap)", value="r", nested=[("tap", "repetition")])
    terms = terms.set_index("term")
    assert terms.loc["C(tap)", "df"] == 1 and terms.loc["C(tex)", "df"] == 2
    assert terms.loc["C(tap)", "p_value"] < 1e-6 and terms.loc["C(tex)", "p_value"] > 0.01
    tap = coefficients.set_index("coefficient").loc["C(tap)[T.T2]"]
    assert tap["ci_low"] < 1.5 < tap["ci_high"]
    with pytest.raises(InputError, match="no column"):
        mixed_model_terms(frame, "C(tap)", value="angle")


def test_mixed_model_terms_not_computable_with_few_subjects_or_one_level():
    rows = [{"subject_id": f"S{s}", "tap": tap, "tex": "T6", "r": s + (tap == "T2") + 0.1 * rep}
            for s in range(4) for tap in ("T1", "T2") for rep in range(3)]
    frame = pd.DataFrame(rows)
    terms, coefficients, message = mixed_model_terms(frame, "C(tex) + C(tap)", value="r")
    assert terms.empty and coefficients.empty and list(terms.columns) == ["term", "chi2", "df", "p_value"]
    assert message == "not computable: a single level of tex (T6): each factor of 'C(tex) + C(tap)' needs two"
    assert terms.attrs["reason"] == "the mixed model is not computable: " + message.removeprefix("not computable: ")
    few = frame[frame.subject_id.isin(["S0", "S1"])]
    assert mixed_model_terms_reason(few, "C(tap)", value="r").startswith("2 subjects (S0, S1): a mixed model needs")
    assert mixed_model_terms_reason(frame, "C(tap)", value="r") == ""


def test_tables_say_which_statistic_is_not_computable_and_why():
    frames = [_balanced(n_subjects=2, seed=seed).assign(segment=segment)
              for segment, seed in (("head", 1), ("foot", 2))]
    frame = pd.concat(frames, ignore_index=True)
    models = set_comparison_models(frame, value="y", pair_on=["subject_id", "side", "unit"], nested=["side"])
    assert models["t_reason"].eq("").all() and models["mixed_reason"].str.startswith("2 subjects (S0, S1)").all()
    assert not models["conclusion_differs"].any()  # a test not computable concludes nothing
    values, layout = table_models(models, group="segment")
    assert "t_reason" not in values and "mixed_reason" not in values  # the CSV keeps its columns
    row = layout.set_index("segment").loc["head"]
    assert row["mixed model: p"] == NOT_COMPUTABLE and row["mixed model: effect [95 % CI]"] == NOT_COMPUTABLE
    assert row["mixed model: converged"] == "not fitted" and row["paired t-test: p"] != NOT_COMPUTABLE
    reasons = models.set_index("segment")["mixed_reason"]
    assert layout.attrs["notes"] == [f"{s}: mixed model not computable: {reasons[s]}" for s in ("foot", "head")]
    # one subject: the t-test too; Table 7's layout says so in its p row and its notes
    one = frame[frame.subject_id == "S0"]
    tests = set_comparison(one, value="y", pair_on=["subject_id", "side", "unit"])
    values, layout = table_sets(one, tests, group="segment", value="y")
    assert layout.set_index("set").loc["p value"].tolist() == [NOT_COMPUTABLE, NOT_COMPUTABLE]
    assert values["label"].eq(NOT_COMPUTABLE).all() and values["p_value"].isna().all()
    assert layout.attrs["notes"][0].startswith("foot: paired t-test not computable: pairs from 1 subject (S0)")
    # computable everywhere: no note at all (the default study's tables are unchanged)
    full = _balanced(n_subjects=4).assign(segment="head")
    _, layout = table_sets(full, set_comparison(full, value="y", pair_on=["subject_id", "side", "unit"]),
                           group="segment", value="y")
    assert notes(layout) == []


def test_empty_inputs_give_empty_tables_not_exceptions():
    empty = _balanced().iloc[:0].assign(segment=pd.Series(dtype=str))
    tests = set_comparison(empty, value="y", pair_on=["subject_id", "side", "unit"])
    assert tests.empty and {"segment", "p_value", "label", "reason"} <= set(tests.columns)
    models = set_comparison_models(empty, value="y", pair_on=["subject_id", "side", "unit"], nested=["side"])
    assert models.empty and {"t_p_value", "mixed_p_value", "conclusion_differs"} <= set(models.columns)
    assert conclusions_differ(models).empty
    values, layout = table_sets(empty, tests, group="segment", value="y")
    assert values.empty
    values, _ = table_models(models, group="segment")
    assert values.empty
    values, _ = table_by_segment(empty.assign(tex="T1"), index="tex", value="y")
    assert values.empty


def test_table01_of_one_subject_says_why_it_has_no_sd():
    subjects = pd.DataFrame({"subject_id": ["S1"], "age": [30.0], "height_cm": [180.0], "weight_kg": [81.0]})
    values, layout = table01_subjects(subjects)
    assert layout["SD"].isna().all() and notes(layout) == ["SD: needs at least 2 subjects; this study has 1"]
    _, layout = table01_subjects(pd.concat([subjects, subjects.assign(subject_id="S2")]))
    assert notes(layout) == []


def test_reported_keeps_significant_digits():
    assert reported(0.008491) == 0.00849 and reported(0.0084915) == 0.00849
    assert reported(3747.4929) == 3750.0 and reported(-0.188127) == -0.188
    assert reported(0.0) == 0.0 and np.isnan(reported(np.nan))
    np.testing.assert_array_equal(reported([51506.4489, 1e-9, np.inf], digits=2), [52000.0, 1e-9, np.inf])


def test_a_random_effect_on_the_boundary_is_reported_as_zero():
    assert _boundary_sd(3e-6, 0.17, 3) == 0.0 and _boundary_sd(3e-6, 0.17, None) == 3e-6
    assert _boundary_sd(0.01, 0.17, 3) == 0.01
    frame = _balanced(sd_subject=0.0)
    options = dict(pair_on=["subject_id", "side", "unit"], condition="set", value="y", first="frontal",
                   second="lateral", nested=["side"])
    every_digit = mixed_model_effect(frame, significant_digits=None, **options)
    shown = mixed_model_effect(frame, **options)
    on_boundary = every_digit["sd_subject"] < BOUNDARY_SD_RATIO * every_digit["sd_residual"]
    assert shown["sd_subject"] == (0.0 if on_boundary else reported(every_digit["sd_subject"]))
    assert shown["se"] == reported(every_digit["se"]) and shown["p_value"] == reported(every_digit["p_value"])
    assert shown["label"] == every_digit["label"]


def test_a_mixed_model_is_fitted_with_one_blas_thread_whatever_the_callers_setting(monkeypatch):
    """Two processes fitting with OpenBLAS's threads on 2 cores spin against each other (60x slower)."""
    from statsmodels.regression.mixed_linear_model import MixedLM
    from threadpoolctl import threadpool_info, threadpool_limits

    from analysis.study.stats import FIT_BLAS_THREADS

    seen, original = [], MixedLM.fit

    def recording(self, *args, **kwargs):
        seen.append({pool["num_threads"] for pool in threadpool_info() if pool["user_api"] == "blas"})
        return original(self, *args, **kwargs)

    monkeypatch.setattr(MixedLM, "fit", recording)
    with threadpool_limits(limits=2, user_api="blas"):  # a caller with two threads (the default on 2 cores)
        mixed_model_effect(SLEEP, pair_on=["subject_id"], condition="drug", value="extra", first="A", second="B")
        after = {pool["num_threads"] for pool in threadpool_info() if pool["user_api"] == "blas"}
    assert seen and all(threads == {FIT_BLAS_THREADS} for threads in seen)
    assert after == {2}  # the caller's setting is back after the fit
