"""Tests for analysis.paper.findings: every check on small known tables, true in one and
false in another, and every finding's verdict on the paper's own tables."""

from __future__ import annotations

import dataclasses
import itertools
import math
import re

import pandas as pd
import pytest

from analysis.paper import findings as F
from analysis.paper import published as paper

IDS = [f.id for f in F.FINDINGS]

#: Findings the paper's own tables cannot decide (figures printed as plots, text only).
PAPER_CANNOT_DECIDE = {
    "obj1_tap_segment_not_tex": "figure6",
    "obj2_tap_segment_not_tex": "figure8",
    "obj3_incremental_converges": "figure9",
    "obj3_incremental_max_2_5": "figure9",
    "obj3_incremental_below_1_after_3": "figure9",
    "obj3_to_last_lower_limbs_larger": "figure10",
    "obj3_to_last_waist_feet_highest": "figure10",
    "obj3_t6_smaller_than_t5": "figure10",
    "obj3_thighs_t3_exception": "table8_by_tex",
}
#: Where the paper's own text does not hold as written: cos(15 deg) = 0.966 is not "over 97%".
PAPER_CONTRADICTS = {"obj5_projection_example"}


def verdict(tables, finding_id):
    return F.finding(finding_id).evaluate(tables)


def edited(tables, name, column, value, **keys):
    """A copy of ``tables`` with one cell of ``tables[name]`` set (exactly one row must match)."""
    out = {k: v.copy() for k, v in tables.items()}
    frame = out[name]
    mask = pd.Series(True, index=frame.index)
    for k, v in keys.items():
        mask &= frame[k] == v
    assert mask.sum() == 1, (name, keys)
    frame.loc[mask, column] = value
    return out


# ---- structure ------------------------------------------------------------------------


def test_every_finding_is_one_frozen_keyword_record():
    assert len(IDS) == len(set(IDS)) == 42
    for f in F.FINDINGS:
        assert set(f.objectives) <= {1, 2, 3, 4, 5} and f.objectives
        assert f.section in {"3.1", "3.2", "3.3", "3.4", "3.5", "4", "5"}
        assert f.text and f.source and callable(f.check)
        assert set(f.needs) <= set(F.TABLES)
        with pytest.raises(dataclasses.FrozenInstanceError):
            f.text = "changed"
        with pytest.raises(TypeError):
            f.claim["new"] = 1  # the claim is read-only
    assert set(F.findings()["id"]) == set(IDS)


def test_only_the_text_arithmetic_needs_no_table():
    assert [f.id for f in F.FINDINGS if not f.about_data] == ["obj5_projection_example"]


def test_findings_numbers_are_quoted_as_printed():
    text = F.findings().set_index("id")["text"]
    assert "over 0.95" in text["obj1_high_correlation"]
    assert "0.986 in T6" in text["obj1_head_highest"]
    assert "larger or equal to 0.998" in text["obj1_box_around_one_edge"]
    assert "around 0.97" in text["obj1_box_random_rotation"]
    assert "2.5°" in text["obj3_incremental_max_2_5"]
    assert "less than 3 degrees" in text["obj3_to_last_lower_limbs_larger"]
    assert "over 10 degrees" in text["obj5_thighs_t3_over_10"]
    assert "8 to 10 degrees" in text["obj5_feet_8_to_10"]
    assert "(T3)" in text["obj5_recommendation"] and "(T6)" in text["obj5_recommendation"]


def test_finding_texts_are_quotes_from_the_source_text():
    if not paper.SOURCE_TEXT.is_file():
        pytest.skip(f"source text not available at {paper.SOURCE_TEXT}")
    source = re.sub(r"\s+", " ", paper.SOURCE_TEXT.read_text(encoding="utf-8"))
    # Extraction artefacts: the text prints 0_i R over two lines ("0 i R"), vectors as
    # "~x0", the degree sign as "\u25e6" and a curly apostrophe.
    source = re.sub(r"0 i R", "R", source)
    source = source.replace("~", "").replace("\u25e6", "\u00b0").replace("\u2019", "'")
    missing = [(f.id, part) for f in F.FINDINGS for part in f.text.split(" ... ") if part.strip() not in source]
    assert not missing


# ---- the paper's own tables ------------------------------------------------------------


def test_every_finding_on_the_papers_own_tables_gives_the_expected_verdict():
    result = F.evaluate(F.published_tables()).set_index("id")
    assert list(result.index) == IDS
    for fid, row in result.iterrows():
        if fid in PAPER_CANNOT_DECIDE:
            assert row["holds"] is None, fid
            assert PAPER_CANNOT_DECIDE[fid] in row["not_evaluated"], fid
        elif fid in PAPER_CONTRADICTS:
            assert row["holds"] is False, fid
        else:
            assert row["holds"] is True, (fid, row["evidence"])
            assert row["evidence"] and not row["not_evaluated"], fid
    assert sum(v is True for v in result["holds"]) == 32  # 33 decidable, one contradicted


def test_the_projection_example_is_cos_15_deg():
    result = verdict({}, "obj5_projection_example")
    assert result.holds is False
    assert "0.9659" in result.evidence and "0.2588" in result.evidence


def test_a_reproduction_does_not_evaluate_the_text_arithmetic():
    result = F.evaluate(F.published_tables(), arithmetic=False).set_index("id")
    assert result.loc["obj5_projection_example", "holds"] is None
    assert "arithmetic" in result.loc["obj5_projection_example", "not_evaluated"]


def test_around_reads_the_printed_precision():
    assert F.around(0.966, "0.97") and F.around(0.9749, "0.97")
    assert not F.around(0.9651 - 0.001, "0.97") and not F.around(0.975, "0.97")
    assert F.around(0.803, "0.8") and not F.around(0.75, "0.8")
    assert F.around(5.39, "5") and F.around(4.6, "5") and not F.around(5.5, "5")


# ---- each check: true on one table, false on another ------------------------------------

P = F.published_tables()

#: (finding, tables on which it is false): one cell of the paper's tables changed.
FALSE_ON_EDITED_PAPER = [
    ("obj1_high_correlation", {**P, "table3": P["table3"].assign(mean=0.95)}),
    ("obj1_minimum_about_0_8", edited(P, "table3", "mean", 0.74, tap="T6", segment="foot")),
    ("obj1_head_highest", edited(P, "table3", "mean", 0.994, tap="T3", segment="head")),
    ("obj1_waist_and_fast_tests_lower", {**P, "table3": P["table3"].assign(
        mean=P["table3"]["mean"].where(P["table3"]["segment"] != "waist", 0.999))}),
    ("obj1_waist_and_fast_tests_lower", edited(P, "table3", "mean", 0.5, tap="T5", segment="head")),
    ("obj1_waist_sitting", edited(P, "table3", "mean", 0.951, tap="T4", segment="waist")),
    ("obj1_lower_limbs_t6", edited(P, "table3", "mean", 0.70, tap="T1", segment="foot")),
    ("obj1_box_around_one_edge", edited(P, "table4", "correlation", 0.997, test="around_one_edge", imu=1)),
    ("obj1_box_random_rotation", {**P, "table4": P["table4"].assign(
        correlation=P["table4"]["correlation"].where(P["table4"]["test"] != "random_rotation", 0.99))}),
    ("obj1_box_gyro_higher", edited(P, "table5", "correlation", 0.95, test="random_rotation", imu=6)),
    ("obj2_sets_similar", edited(P, "table7", "mean", 0.99, segment_pair="thighs-shanks", set="lateral")),
    ("obj2_head_chest_lateral_better", edited(P, "table7_p", "p_upper", 0.05, segment_pair="head-chest")),
    ("obj2_head_chest_lateral_better", edited(P, "table7", "mean", 0.976, segment_pair="head-chest", set="lateral")),
    ("obj2_head_chest_lateral_better", edited(P, "table7", "mean", 0.965, segment_pair="head-chest", set="lateral")),
    ("obj3_frontal_upper_lateral_lower", edited(P, "table8", "mean_angle_deg", 0.40, segment="head", set="frontal")),
    ("obj3_frontal_upper_lateral_lower", edited(P, "table8_p", "p_upper", 0.01, segment="foot")),
    ("obj4_t5_and_feet_over_1", edited(P, "table9", "mean", 1.1, tex="T6", segment="thigh")),
    ("obj4_t5_and_feet_over_1", edited(P, "table9", "mean", 1.0, tex="T5", segment="thigh")),
    ("obj4_frontal_upper_lateral_lower", edited(P, "table10", "mean_angle_deg", 1.6, segment="foot", set="lateral")),
    ("obj4_frontal_upper_lateral_lower", edited(P, "table10_p", "p_upper", 0.01, segment="head")),
    ("obj5_higher_than_obj3_obj4", {**P, "table11": P["table11"].assign(
        mean=P["table11"]["mean"].where(P["table11"]["segment"] != "head", 0.3))}),
    ("obj5_head_chest_small", edited(P, "table11", "mean", 5.0, tex_pair="T2-T3", segment="chest")),
    ("obj5_waist_t1", edited(P, "table11", "mean", 5.0, tex_pair="T2-T3", segment="waist")),
    ("obj5_thighs_t3_over_10", edited(P, "table11", "mean", 10.0, tex_pair="T3-T6", segment="thigh")),
    ("obj5_thighs_t5_t6_below_5", edited(P, "table11", "mean", 5.0, tex_pair="T5-T6", segment="thigh")),
    ("obj5_shanks_below_5_except_t5_t6", edited(P, "table11", "mean", 4.9, tex_pair="T5-T6", segment="shank")),
    ("obj5_shanks_below_5_except_t5_t6", edited(P, "table11", "mean", 5.0, tex_pair="T4-T6", segment="shank")),
    ("obj5_feet_8_to_10", edited(P, "table11", "mean", 10.1, tex_pair="T4-T6", segment="foot")),
    ("obj5_feet_over_8_5", edited(P, "table11", "mean", 8.5, tex_pair="T4-T5", segment="foot")),
    ("obj5_t3_upper_max_5_39", edited(P, "table11", "mean", 5.40, tex_pair="T1-T3", segment="waist")),
    ("obj5_t6_lower_max_5_12", edited(P, "table11", "mean", 5.13, tex_pair="T5-T6", segment="shank")),
    ("obj5_t3_thighs_not_desirable", edited(P, "table11", "mean", 5.4, tex_pair="T3-T6", segment="thigh")),
    ("obj5_recommendation", edited(P, "table11", "mean", 5.5, tex_pair="T5-T6", segment="shank")),
    ("obj5_recommendation", edited(P, "table11", "mean", 6.0, tex_pair="T4-T6", segment="shank")),
    ("obj5_recommendation", edited(P, "table11", "mean", 5.5, tex_pair="T2-T3", segment="head")),
    ("disc_correlation_high_except_waist_feet", edited(P, "table6", "mean", 0.95, segment_pair="head-chest", tap="T1")),
    ("disc_correlation_high_except_waist_feet", edited(P, "table3", "mean", 0.5, tap="T1", segment="thigh")),
    ("disc_frontal_upper_lateral_lower", edited(P, "table10", "mean_angle_deg", 1.2, segment="waist", set="frontal")),
    ("disc_obj4_below_2_1", edited(P, "table9", "mean", 2.1, tex="T5", segment="foot")),
    ("disc_obj4_below_2_1", edited(P, "table9", "mean", 1.0, tex="T1", segment="waist")),
    ("disc_natural_motions_fewer_repetitions", edited(P, "table9", "mean", 1.53, tex="T6", segment="foot")),
    ("disc_obj5_close_to_5", edited(P, "table11", "mean", 5.5, tex_pair="T1-T3", segment="waist")),
    ("disc_obj5_close_to_5", edited(P, "table11", "mean", 15.1, tex_pair="T3-T5", segment="thigh")),
    ("concl_motion_tests_similar_except_feet", edited(P, "table11", "mean", 5.0, tex_pair="T4-T6", segment="foot")),
    ("concl_motion_tests_similar_except_feet", edited(P, "table11", "mean", 6.0, tex_pair="T4-T6", segment="shank")),
]

#: (finding, tables on which it still holds): a change the finding must not see.
TRUE_ON_EDITED_PAPER = [
    # the thigh T3-T6 pair is no comparison of the recommendation (T3 is no designed test)
    ("obj5_recommendation", edited(P, "table11", "mean", 50.0, tex_pair="T3-T6", segment="thigh")),
    ("obj5_t6_lower_max_5_12", edited(P, "table11", "mean", 50.0, tex_pair="T3-T6", segment="thigh")),
    ("obj5_recommendation", edited(P, "table11", "mean", 5.49, tex_pair="T5-T6", segment="shank")),
    ("obj5_recommendation", edited(P, "table11", "mean", 20.0, tex_pair="T4-T5", segment="foot")),
    ("obj1_high_correlation", edited(P, "table3", "mean", 0.5, tap="T1", segment="head")),
    ("obj1_head_highest", edited(P, "table3", "mean", 0.9, tap="T6", segment="head")),
]


@pytest.mark.parametrize("finding_id,tables", FALSE_ON_EDITED_PAPER,
                         ids=[f"{fid}-{i}" for i, (fid, _) in enumerate(FALSE_ON_EDITED_PAPER)])
def test_check_is_false_on_an_edited_paper_table(finding_id, tables):
    assert verdict(P, finding_id).holds is True
    result = verdict(tables, finding_id)
    assert result.holds is False, result
    assert result.evidence


@pytest.mark.parametrize("finding_id,tables", TRUE_ON_EDITED_PAPER,
                         ids=[f"{fid}-{i}" for i, (fid, _) in enumerate(TRUE_ON_EDITED_PAPER)])
def test_check_ignores_what_its_finding_does_not_state(finding_id, tables):
    assert verdict(tables, finding_id).holds is True


def test_share_over_is_more_than_half_and_strictly_over():
    def t3(values):
        return {"table3": pd.DataFrame({"tap": [f"T{i + 1}" for i in range(len(values))], "segment": "head",
                                        "mean": values})}
    assert verdict(t3([0.96, 0.96, 0.94]), "obj1_high_correlation").holds is True
    assert verdict(t3([0.96, 0.94]), "obj1_high_correlation").holds is False  # half is not most
    assert verdict(t3([0.96, 0.95, 0.96]), "obj1_high_correlation").holds is True
    assert verdict(t3([0.96, 0.95, 0.95]), "obj1_high_correlation").holds is False  # 0.95 is not over 0.95


# ---- the figure-based findings, on small synthetic tables --------------------------------


def figure6(tex_effect, tap_effect, segment_effect):
    rows = []
    for (i, tex), (j, tap), (k, segment) in itertools.product(
            enumerate(("T1", "T2", "T3")), enumerate(("T1", "T2", "T3")), enumerate(("head", "chest"))):
        rows.append({"tex": tex, "tap": tap, "segment": segment,
                     "mean": 0.9 + tex_effect * i + tap_effect * j + segment_effect * k})
    return {"figure6": pd.DataFrame(rows)}


def figure8(tex_effect, tap_effect):
    rows = []
    for pair, texs, taps in (("head-chest", ("T1", "T2", "T3"), ("T1", "T2")),
                             ("thighs-shanks", ("T5", "T6"), ("T5",))):
        for (i, tex), (j, tap) in itertools.product(enumerate(texs), enumerate(taps)):
            rows.append({"tex": tex, "tap": tap, "segment_pair": pair, "mean": 0.9 + tex_effect * i + tap_effect * j})
    return {"figure8": pd.DataFrame(rows)}


def test_not_related_with_tex():
    assert verdict(figure6(0.001, 0.02, 0.01), "obj1_tap_segment_not_tex").holds is True
    assert verdict(figure6(0.02, 0.001, 0.03), "obj1_tap_segment_not_tex").holds is False
    assert verdict(figure6(0.005, 0.02, 0.001), "obj1_tap_segment_not_tex").holds is False  # segment flat
    assert verdict(figure8(0.001, 0.02), "obj2_tap_segment_not_tex").holds is True
    assert verdict(figure8(0.02, 0.001), "obj2_tap_segment_not_tex").holds is False


def test_not_related_with_tex_needs_two_levels():
    one_tex = {"figure6": figure6(0.0, 0.02, 0.01)["figure6"].query("tex == 'T1'")}
    result = verdict(one_tex, "obj1_tap_segment_not_tex")
    assert result.holds is None and "two tex levels" in result.not_evaluated


def angles_by_k(values):
    """A Figure 9/10 table: ``values[(segment, tex)]`` is the mean for k = 1..len."""
    rows = [{"segment": s, "tex": t, "k": k + 1, "mean": v}
            for (s, t), series in values.items() for k, v in enumerate(series)]
    return pd.DataFrame(rows)


def test_incremental_findings():
    good = angles_by_k({("head", "T1"): [2.4, 1.2, 0.9, 0.5], ("foot", "T5"): [2.0, 1.0, 0.6, 0.4]})
    assert verdict({"figure9": good}, "obj3_incremental_converges").holds is True
    assert verdict({"figure9": good}, "obj3_incremental_max_2_5").holds is True
    assert verdict({"figure9": good}, "obj3_incremental_below_1_after_3").holds is True
    flat = angles_by_k({("head", "T1"): [2.4, 1.2, 1.2, 0.5], ("foot", "T5"): [2.0, 1.0, 1.0, 0.4]})
    assert verdict({"figure9": flat}, "obj3_incremental_converges").holds is False  # strictly decreasing
    high = angles_by_k({("head", "T1"): [2.5, 1.2, 0.9, 0.5], ("foot", "T5"): [2.0, 1.0, 1.0, 0.4]})
    assert verdict({"figure9": high}, "obj3_incremental_max_2_5").holds is False
    assert verdict({"figure9": high}, "obj3_incremental_below_1_after_3").holds is False


def to_last(upper, lower, t5=1.5, t6=1.0, top=2.9):
    """A Figure 10 table: upper-body segments at ``upper``, lower limbs at ``lower`` (k = 1..4, T5 and T6
    at k = 1 for the lower limbs, ``top`` the largest)."""
    values = {}
    for segment, level in {**upper, **lower}.items():
        for tex in (("T1",) if segment in upper else ("T5", "T6")):
            first = {"T5": t5, "T6": t6}.get(tex, level)
            values[(segment, tex)] = [first, level, level, level]
    frame = angles_by_k(values)
    frame.loc[frame["mean"].idxmax(), "mean"] = top
    return {"figure10": frame}


def test_to_last_findings():
    upper = {"head": 0.3, "chest": 0.35, "waist": 0.5}
    lower = {"thigh": 0.9, "shank": 0.95, "foot": 1.2}
    good = to_last(upper, lower)
    for fid in ("obj3_to_last_lower_limbs_larger", "obj3_to_last_waist_feet_highest", "obj3_t6_smaller_than_t5"):
        assert verdict(good, fid).holds is True, fid
    assert verdict(to_last(upper, lower, top=3.0), "obj3_to_last_lower_limbs_larger").holds is False
    assert verdict(to_last({**upper, "head": 1.9}, lower), "obj3_to_last_lower_limbs_larger").holds is False
    assert verdict(to_last({**upper, "chest": 0.6}, lower), "obj3_to_last_waist_feet_highest").holds is False
    assert verdict(to_last(upper, {**lower, "thigh": 1.3}), "obj3_to_last_waist_feet_highest").holds is False
    assert verdict(to_last(upper, lower, t5=1.0, t6=1.0), "obj3_t6_smaller_than_t5").holds is False


def by_tex(frontal, lateral, p_value):
    return {"table8_by_tex": pd.DataFrame({"segment": "thigh", "tex": "T3", "set": ["frontal", "lateral"],
                                           "mean_angle_deg": [frontal, lateral]}),
            "table8_by_tex_p": pd.DataFrame({"segment": ["thigh"], "tex": ["T3"], "p_value": [p_value],
                                             "p_upper": [math.nan]})}


def test_thighs_t3_exception():
    assert verdict(by_tex(0.5, 0.7, 1e-4), "obj3_thighs_t3_exception").holds is True
    assert verdict(by_tex(0.5, 0.7, 0.002), "obj3_thighs_t3_exception").holds is False
    assert verdict(by_tex(0.7, 0.5, 1e-4), "obj3_thighs_t3_exception").holds is False


def test_every_data_finding_is_shown_false_somewhere():
    synthetic = {"obj1_tap_segment_not_tex", "obj2_tap_segment_not_tex", "obj3_incremental_converges",
                 "obj3_incremental_max_2_5", "obj3_incremental_below_1_after_3", "obj3_to_last_lower_limbs_larger",
                 "obj3_to_last_waist_feet_highest", "obj3_t6_smaller_than_t5", "obj3_thighs_t3_exception"}
    covered = {fid for fid, _ in FALSE_ON_EDITED_PAPER} | synthetic
    assert covered == {f.id for f in F.FINDINGS if f.about_data}


# ---- undecidable: a missing table, column, cell ------------------------------------------


def test_missing_tables_make_every_data_finding_undecided_with_the_reason():
    result = F.evaluate({}).set_index("id")
    data = [f for f in F.FINDINGS if f.about_data]
    for f in data:
        assert result.loc[f.id, "holds"] is None
        assert f.needs[0] in result.loc[f.id, "not_evaluated"]


def test_missing_column_or_empty_table_is_reported():
    no_mean = {**P, "table11": P["table11"].drop(columns="mean")}
    result = verdict(no_mean, "obj5_recommendation")
    assert result.holds is None and "table11 lacks column(s) mean" in result.not_evaluated
    empty = {**P, "table11": P["table11"].iloc[0:0]}
    assert "table11 is empty" in verdict(empty, "obj5_feet_over_8_5").not_evaluated


def test_missing_cell_is_not_read_as_false():
    t11 = P["table11"]
    no_t3_t5 = {**P, "table11": t11[~((t11["tex_pair"] == "T3-T5") & (t11["segment"] == "thigh"))]}
    result = verdict(no_t3_t5, "obj5_thighs_t3_over_10")
    assert result.holds is None and "T3-T5 thigh" in result.not_evaluated
    no_feet = {**P, "table11": t11[t11["segment"] != "foot"]}
    assert verdict(no_feet, "obj5_feet_8_to_10").holds is None
    assert verdict(no_feet, "concl_motion_tests_similar_except_feet").holds is None
    no_shank = {**P, "table11": t11[t11["segment"] != "shank"]}
    result = verdict(no_shank, "obj5_recommendation")
    assert result.holds is None and "shank" in result.not_evaluated


# ---- the recommendation table -------------------------------------------------------------


def test_recommendation_table_on_the_papers_table_11():
    table = F.recommendation_table(paper.table11()).set_index("segment")
    assert list(table.index) == ["head", "chest", "waist", "thigh", "shank"]
    assert list(table["recommended"]) == ["T3", "T3", "T3", "T6", "T6"]
    assert table.loc["waist", "compared with"] == "T1-T3, T2-T3"
    assert table.loc["thigh", "compared with"] == "T5-T6"  # not T3-T6; T4 cannot reset the thighs
    assert table.loc["shank", "compared with"] == "T4-T6, T5-T6"
    # the worst cells, read in the paper's Table 11 (section 3.5 quotes 5.39 and 5.12)
    assert table.loc["waist", "worst mean angle (deg)"] == 5.39
    assert table.loc["thigh", "worst mean angle (deg)"] == 4.46
    assert table.loc["shank", "worst mean angle (deg)"] == 5.12
    assert table["around or below 5 deg"].tolist() == [True] * 5


def test_recommendation_table_flags_a_segment_over_the_limit():
    frame = pd.DataFrame({"tex_pair": ["T4-T6", "T5-T6", "T3-T6", "T5-T6"],
                          "segment": ["shank", "shank", "thigh", "thigh"], "mean": [6.29, 5.51, 12.56, 4.21]})
    table = F.recommendation_table(frame).set_index("segment")
    assert table.loc["thigh", "worst mean angle (deg)"] == 4.21
    assert bool(table.loc["thigh", "around or below 5 deg"]) is True
    assert bool(table.loc["shank", "around or below 5 deg"]) is False
    assert table.loc["head", "compared with"] == "" and table.loc["head", "around or below 5 deg"] is None
    # the segments left unjudged are said, with the cells they lack (issue 12: never a silent None)
    assert F.recommendation_table(frame).attrs["notes"] == [
        f"{segment}: Table 11 has no cell of T3 against T1 or T2: not judged" for segment in ("head", "chest", "waist")]
    assert "notes" not in F.recommendation_table(paper.table11()).attrs
