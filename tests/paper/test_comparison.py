"""Tests for analysis.paper.comparison: the reproduced tables read into the paper's layout,
the cell-by-cell comparison and the findings, on small figures folders written here in the
notebooks' CSV layout."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
import scipy.stats as sps

from analysis.paper import comparison
from analysis.paper import findings as F
from analysis.paper import published as paper

_BOX_TAP = {"around_one_edge": "B1", "random_rotation": "B2"}
#: p values consistent with the paper's printed bounds ("**" p < 0.01, "***" p < 0.001).
_P_FOR_LABEL = {"**": 0.005, "***": 0.0001}


def write_csv(folder, name, frame):
    frame.to_csv(folder / f"{name}.csv", index=False)


def write_paper_as_reproduced(folder, edit=None):
    """The paper's Tables 2-11 written in the layout the notebooks write (figures/*.csv).

    ``edit(name, frame)`` may change a frame before it is written.
    """
    edit = edit or (lambda name, frame: frame)
    t2 = paper.table2().groupby(["test", "segment", "side"], as_index=False)["resettable"].first()
    write_csv(folder, "table02_resettable_by_test", edit("t2", t2.assign(share=t2["resettable"].astype(float))
                                                          .drop(columns="resettable")))
    t3 = edit("t3", paper.table3())
    write_csv(folder, "table03_frontal_lateral_correlation", t3)
    write_csv(folder, "table03_frontal_lateral_correlation_flattened", t3)
    for name, table in (("table04_box_acceleration_correlation", paper.table4()),
                        ("table05_box_angular_velocity_correlation", paper.table5())):
        write_csv(folder, name, edit(name, pd.DataFrame({
            "tap": table["test"].map(_BOX_TAP), "segment": "imu" + table["imu"].astype(str),
            "mean": table["correlation"], "sd": 0.001, "test": table["test"].str.replace("_", " ")})))
    write_csv(folder, "table06_segment_pair_correlation", edit("t6", paper.table6().rename(
        columns={"segment_pair": "pair"})))
    p7 = paper.table7_p().set_index("segment_pair")
    t7 = paper.table7().rename(columns={"segment_pair": "pair"})
    t7["p_value"] = [p7.loc[p, "p_value"] if pd.notna(p7.loc[p, "p_value"]) else _P_FOR_LABEL[p7.loc[p, "p_label"]]
                     for p in t7["pair"]]
    t7["label"] = [p7.loc[p, "p_label"] for p in t7["pair"]]
    write_csv(folder, "table07_segment_pair_sets_ttest", edit("t7", t7))
    for name, table, p in (("table08_incremental_angle_sets_ttest", paper.table8(), paper.table8_p()),
                           ("table10_test_retest_sets_ttest", paper.table10(), paper.table10_p())):
        frame = table.rename(columns={"mean_angle_deg": "mean"}).merge(p, on="segment")
        frame["p_value"] = frame["p_label"].map(_P_FOR_LABEL)
        write_csv(folder, name, edit(name, frame.rename(columns={"p_label": "label"})[
            ["set", "segment", "mean", "p_value", "label"]]))
    write_csv(folder, "table09_test_retest_angle", edit("t9", paper.table9()))
    write_csv(folder, "table11_cross_test_angle", edit("t11", paper.table11().drop(columns=["tex_a", "tex_b"])))


@pytest.fixture
def paper_folder(tmp_path):
    write_paper_as_reproduced(tmp_path)
    return tmp_path


# ---- compare_all --------------------------------------------------------------------------


def test_compare_all_on_the_papers_own_values_has_no_difference(paper_folder):
    frame = comparison.compare_all(paper_folder)
    counts = frame.groupby("table").size().to_dict()
    assert counts == {"2": 54, "3 (pooled)": 72, "3 (flattened)": 72, "4": 18, "5": 18, "6": 3, "7": 4,
                      "8": 12, "10": 12, "9": 36, "11": 36}
    assert frame["reproduced"].notna().all()
    assert (frame["abs_difference"] < 1e-12).all()


def test_compare_all_places_each_difference_in_its_cell(tmp_path):
    def edit(name, frame):
        if name == "t11":
            frame = frame.copy()
            frame.loc[(frame["tex_pair"] == "T3-T6") & (frame["segment"] == "thigh"), "mean"] = 12.24
        if name == "table04_box_acceleration_correlation":
            frame = frame.copy()
            frame.loc[(frame["tap"] == "B2") & (frame["segment"] == "imu7"), "mean"] = 0.900
        return frame

    write_paper_as_reproduced(tmp_path, edit)
    frame = comparison.compare_all(tmp_path)
    changed = frame[frame["abs_difference"] > 1e-12]
    assert len(changed) == 2
    t11 = changed[changed["table"] == "11"].iloc[0]
    assert (t11["row"], t11["column"], t11["statistic"]) == ("T3-T6", "thigh", "mean (deg)")
    assert t11["published"] == 10.24 and t11["difference"] == pytest.approx(2.0)
    t4 = changed[changed["table"] == "4"].iloc[0]
    assert (t4["row"], t4["column"], t4["published"]) == ("random_rotation", "7", 0.957)
    assert t4["difference"] == pytest.approx(0.900 - 0.957)


def test_compare_all_missing_cells_and_tables(tmp_path):
    write_paper_as_reproduced(tmp_path, lambda name, f: f[f["segment"] != "foot"] if name == "t9" else f)
    (tmp_path / "table06_segment_pair_correlation.csv").unlink()
    frame = comparison.compare_all(tmp_path)
    assert "6" not in set(frame["table"])
    t9 = frame[frame["table"] == "9"]
    # the cells the reproduction lacks are left out, and counted in a note (foot: T4-T6, mean and sd)
    assert "foot" not in set(t9["column"]) and len(t9) == 36 - 6 and frame["reproduced"].notna().all()
    assert frame.attrs["notes"] == ["Table 9: 6 published cell(s) not reproduced (the study lacks their test, site "
                                    "or set, or the statistic is not computable on it)"]
    nothing = comparison.compare_all(tmp_path / "nothing")
    assert nothing.empty and nothing.attrs["notes"] == []


# ---- reproduced_tables ----------------------------------------------------------------------


def test_reproduced_tables_have_the_papers_layout(paper_folder):
    tables = comparison.reproduced_tables(paper_folder)
    for name, spec in F.TABLES.items():
        if name.startswith(("figure", "table8_by_tex")):
            assert tables[name] is None, name  # no files for them in this folder
            continue
        assert set(spec.columns) <= set(tables[name].columns), name
    box = tables["table4"].set_index(["test", "imu"])["correlation"]
    assert box[("random_rotation", 9)] == 0.947 and box.index.get_level_values("imu").dtype.kind == "i"
    p = tables["table7_p"].set_index("segment_pair")
    assert p.loc["head-chest", "p_value"] == 0.005 and math.isnan(p.loc["head-chest", "p_upper"])
    assert len(tables["table8_p"]) == 6


def test_per_tex_tables_from_the_tidy_results(tmp_path):
    rng = np.random.default_rng(1)
    rows = []
    for subject, side, subset, tex in [(s, side, k, t) for s in ("S1", "S2", "S3", "S4") for side in ("left", "right")
                                       for k in ("{R1}", "{R2}") for t in ("T3", "T5")]:
        base = rng.uniform(0.5, 1.5)
        for set_name, shift in (("frontal", -0.2 if tex == "T3" else 0.1), ("lateral", 0.0)):
            rows.append({"subject_id": subject, "sensor_id": f"{set_name[:2]}_thigh_{side[0]}", "set": set_name,
                         "segment": "thigh", "side": side, "tex": tex, "k": 1, "subset": subset,
                         "superset": "{R1,R2}", "added": 2, "angle_deg": base + shift + rng.normal(0, 0.01)})
    angles = pd.DataFrame(rows)
    write_csv(tmp_path, "objective3_incremental_angles", angles)
    correlations = pd.DataFrame({"tex": ["T1", "T1", "T2"], "tap": "T1", "segment": "head",
                                 "r_flattened": [0.90, 0.92, 0.95], "r": 0.0})
    write_csv(tmp_path, "objective1_correlations", correlations)
    tables = comparison.reproduced_tables(tmp_path / "figures", tmp_path)

    figure6 = tables["figure6"].set_index("tex")["mean"]
    assert figure6["T1"] == pytest.approx(0.91) and figure6["T2"] == pytest.approx(0.95)
    assert tables["figure8"] is None and tables["table3"] is None

    means = tables["table8_by_tex"].set_index(["tex", "set"])["mean_angle_deg"]
    p = tables["table8_by_tex_p"].set_index("tex")["p_value"]
    for tex in ("T3", "T5"):
        wide = angles[angles["tex"] == tex].pivot_table(index=["subject_id", "side", "subset"], columns="set",
                                                        values="angle_deg")
        assert means[(tex, "frontal")] == pytest.approx(wide["frontal"].mean())
        assert p[tex] == pytest.approx(sps.ttest_rel(wide["frontal"], wide["lateral"]).pvalue)
    assert F.finding("obj3_thighs_t3_exception").evaluate(tables).holds is True


# ---- findings_check -------------------------------------------------------------------------


def test_findings_on_the_papers_values_written_as_a_reproduction_agree_with_the_paper(paper_folder):
    checks = comparison.findings_check(paper_folder).set_index("id")
    assert list(checks.columns) == ["finding", "paper", "reproduced", "evidence", "not_evaluated", "paper_evidence"]
    on_paper = F.evaluate(F.published_tables()).set_index("id")["holds"]
    assert checks["paper"].tolist() == on_paper.tolist()
    decided = on_paper[on_paper.notna()].drop("obj5_projection_example")
    assert len(decided) == 32
    assert checks.loc[decided.index, "reproduced"].tolist() == decided.tolist()
    assert checks.loc["obj5_projection_example", "reproduced"] is None
    # the figure-based findings need the tidy results, which this folder does not have
    assert "figure9" in checks.loc["obj3_incremental_converges", "not_evaluated"]
    assert checks.loc["obj3_incremental_converges", "paper_evidence"].startswith("not evaluated: needs figure9")


def test_findings_check_sees_a_changed_reproduction(tmp_path):
    def edit(name, frame):
        if name == "t11":
            frame = frame.copy()
            frame.loc[(frame["tex_pair"] == "T4-T6") & (frame["segment"] == "shank"), "mean"] = 6.29
        return frame

    write_paper_as_reproduced(tmp_path, edit)
    checks = comparison.findings_check(tmp_path).set_index("id")
    assert checks.loc["obj5_recommendation", "paper"] is True
    assert checks.loc["obj5_recommendation", "reproduced"] is False
    assert "shank T6 vs T4-T6, T5-T6: worst 6.29" in checks.loc["obj5_recommendation", "evidence"]
    assert checks.loc["obj5_feet_8_to_10", "reproduced"] is True


def test_reproduction_summary_is_computed_from_the_tables():
    import pandas as pd

    from analysis.paper.comparison import reproduction_summary

    comparison = pd.DataFrame({"table": ["9", "9", "11"], "statistic": ["mean (deg)"] * 3,
                               "abs_difference": [1.0, 2.0, 4.0]})
    checks = pd.DataFrame({"id": ["a", "b", "c"], "finding": ["A holds", "B fails", "C unknown"],
                           "paper": [True, True, None], "reproduced": [True, False, None]})
    recommendation = pd.DataFrame({"segment": ["head"], "recommended": ["T3"], "compared with": ["T1-T3"],
                                   "worst mean angle (deg)": [2.5], "around or below 5 deg": [True]})
    accuracy = pd.DataFrame({"tex": ["T2", "T1"], "segment": ["head", "head"], "mean": [1.25, 0.5]})
    text = reproduction_summary(comparison, checks, recommendation, accuracy)
    assert "| 9 | mean (deg) | 2 | 1.5 |" in text and "| 11 | mean (deg) | 1 | 4 |" in text
    assert "On the paper's own tables 2 of 2 checkable findings hold (1 cannot be checked)." in text
    assert "On the reproduction 1 of 2 checkable findings hold (1 cannot be checked)." in text
    assert "- `a`: A holds" in text and "`b`" not in text
    assert "- head: T3 against T1-T3, worst mean angle 2.50 deg: holds" in text
    assert "- head: T1 0.50, T2 1.25" in text
