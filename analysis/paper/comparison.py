"""The reproduction beside the paper: every published cell, and the findings checked.

:func:`compare_all` reads the reproduced tables written by the notebooks (CSV in the
figures folder) and puts each next to the published value of :mod:`analysis.paper.published`.
:func:`findings_check` evaluates the paper's qualitative findings on the reproduced
tables, one by one, with the numbers that decide them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from analysis.paper import published as paper

_BOX_TEST = {"B1": "around_one_edge", "B2": "random_rotation"}


def _read(figures_dir: Path, name: str) -> pd.DataFrame | None:
    path = Path(figures_dir) / f"{name}.csv"
    return pd.read_csv(path) if path.exists() else None


def _rows(table: str, merged: pd.DataFrame, keys: list[str], published: str, reproduced: str,
          statistic: str) -> list[dict]:
    rows = []
    for item in merged.itertuples(index=False):
        record = item._asdict()
        rows.append({"table": table, "row": " / ".join(str(record[k]) for k in keys[:-1]) if len(keys) > 1 else "",
                     "column": str(record[keys[-1]]), "statistic": statistic,
                     "published": float(record[published]),
                     "reproduced": float(record[reproduced]) if pd.notna(record[reproduced]) else np.nan})
    return rows


def compare_all(figures_dir: str | Path) -> pd.DataFrame:
    """Published vs reproduced for Tables 2-11 (every published cell whose table exists).

    Returns
    -------
    pandas.DataFrame
        table, row, column, statistic (mean, sd, share, correlation, ...), published,
        reproduced, difference (reproduced - published), abs_difference.
    """
    figures_dir = Path(figures_dir)
    rows: list[dict] = []

    t2 = _read(figures_dir, "table02_resettable_by_test")
    if t2 is not None:
        ref = paper.table2().groupby(["test", "segment", "side"], as_index=False)["resettable"].first()
        merged = ref.merge(t2, on=["test", "segment", "side"], how="left")
        merged["published_share"] = merged["resettable"].astype(float)
        merged["site"] = merged["segment"] + np.where(merged["side"] == "none", "", "_" + merged["side"].str[0])
        rows += _rows("2", merged, ["test", "site"], "published_share", "share", "resettable (1 = yes) vs share")

    for name, table in (("table03_frontal_lateral_correlation", "3 (pooled)"),
                        ("table03_frontal_lateral_correlation_flattened", "3 (flattened)")):
        t3 = _read(figures_dir, name)
        if t3 is not None:
            merged = paper.table3().merge(t3, on=["tap", "segment"], how="left", suffixes=("_pub", ""))
            rows += _rows(table, merged, ["tap", "segment"], "mean_pub", "mean", "mean")
            rows += _rows(table, merged, ["tap", "segment"], "sd_pub", "sd", "sd")

    for name, table, loader in (("table04_box_acceleration_correlation", "4", paper.table4),
                                ("table05_box_angular_velocity_correlation", "5", paper.table5)):
        box = _read(figures_dir, name)
        if box is not None:
            box = box.assign(test=box["tap"].map(_BOX_TEST),
                             imu=box["segment"].str.extract(r"(\d+)")[0].astype(int))
            merged = loader().merge(box, on=["test", "imu"], how="left")
            rows += _rows(table, merged, ["test", "imu"], "correlation", "mean", "correlation")

    t6 = _read(figures_dir, "table06_segment_pair_correlation")
    if t6 is not None:
        merged = paper.table6().merge(t6.rename(columns={"pair": "segment_pair"}), on=["segment_pair", "tap"],
                                      how="left", suffixes=("_pub", ""))
        rows += _rows("6", merged, ["segment_pair", "tap"], "mean_pub", "mean", "mean")

    t7 = _read(figures_dir, "table07_segment_pair_sets_ttest")
    if t7 is not None:
        merged = paper.table7().merge(t7.rename(columns={"pair": "segment_pair"}), on=["segment_pair", "set"],
                                      how="left", suffixes=("_pub", ""))
        rows += _rows("7", merged, ["set", "segment_pair"], "mean_pub", "mean", "mean")

    for name, table, loader in (("table08_incremental_angle_sets_ttest", "8", paper.table8),
                                ("table10_test_retest_sets_ttest", "10", paper.table10)):
        frame = _read(figures_dir, name)
        if frame is not None:
            merged = loader().merge(frame, on=["segment", "set"], how="left")
            rows += _rows(table, merged, ["set", "segment"], "mean_angle_deg", "mean", "mean angle (deg)")

    t9 = _read(figures_dir, "table09_test_retest_angle")
    if t9 is not None:
        merged = paper.table9().merge(t9, on=["tex", "segment"], how="left", suffixes=("_pub", ""))
        rows += _rows("9", merged, ["tex", "segment"], "mean_pub", "mean", "mean (deg)")
        rows += _rows("9", merged, ["tex", "segment"], "sd_pub", "sd", "sd (deg)")

    t11 = _read(figures_dir, "table11_cross_test_angle")
    if t11 is not None:
        merged = paper.table11().merge(t11, on=["tex_pair", "segment"], how="left", suffixes=("_pub", ""))
        rows += _rows("11", merged, ["tex_pair", "segment"], "mean_pub", "mean", "mean (deg)")
        rows += _rows("11", merged, ["tex_pair", "segment"], "sd_pub", "sd", "sd (deg)")

    frame = pd.DataFrame(rows, columns=["table", "row", "column", "statistic", "published", "reproduced"])
    frame["difference"] = frame["reproduced"] - frame["published"]
    frame["abs_difference"] = frame["difference"].abs()
    return frame


def _check(rows: list, texts: dict, finding: str, reproduced: bool | None, evidence: str) -> None:
    rows.append({"id": finding, "finding": texts.get(finding, ""), "reproduced": reproduced, "evidence": evidence})


def findings_check(figures_dir: str | Path, results_dir: str | Path | None = None) -> pd.DataFrame:
    """The paper's checkable findings evaluated on the reproduced tables.

    ``reproduced`` is True/False where the reproduced tables decide the finding, ``None``
    where a table it needs is missing.  ``evidence`` gives the deciding numbers.
    ``results_dir`` holds the tidy per-comparison results (default: ``figures_dir``).
    """
    d = Path(figures_dir)
    results = Path(results_dir) if results_dir is not None else d
    texts = paper.findings().set_index("id")["text"].to_dict()
    rows: list[dict] = []
    t3 = _read(d, "table03_frontal_lateral_correlation_flattened")
    if t3 is not None:
        share = float((t3["mean"] > 0.95).mean())
        _check(rows, texts, "obj1_high_correlation", share >= 0.5,
               f"{share:.0%} of Tap x segment means over 0.95 (flattened coefficient)")
        worst = t3.loc[t3["mean"].idxmin()]
        _check(rows, texts, "obj1_minimum_about_0_8", bool(worst.tap == "T6" and worst.segment == "foot"),
               f"lowest mean {worst['mean']:.3f} at {worst.tap} {worst.segment}")
        head = t3[t3.segment == "head"].set_index("tap")["mean"]
        _check(rows, texts, "obj1_head_highest",
               bool(t3.groupby("segment")["mean"].mean().idxmax() == "head"),
               "test-averaged mean by segment: " + ", ".join(
                   f"{k} {v:.3f}" for k, v in t3.groupby("segment")["mean"].mean().sort_values().items())
               + f"; head in T6 {head.get('T6', np.nan):.3f}")
    correlations = _read(results, "objective1_correlations")
    if correlations is not None:
        data = correlations.dropna(subset=["r_flattened"])
        by_tex = data.groupby(["tap", "segment", "tex"])["r_flattened"].mean()
        spread_tex = float(by_tex.groupby(["tap", "segment"]).std().mean())
        spread_tap = float(data.groupby(["segment", "tap"])["r_flattened"].mean().groupby("segment").std().mean())
        _check(rows, texts, "obj1_tap_segment_not_tex", spread_tex < spread_tap,
               f"mean SD of the correlation across Tex {spread_tex:.4f} vs across Tap {spread_tap:.4f}")
    t4, t5 = _read(d, "table04_box_acceleration_correlation"), _read(d, "table05_box_angular_velocity_correlation")
    if t4 is not None:
        edge = t4[t4.tap == "B1"]["mean"]
        rand = t4[t4.tap == "B2"]["mean"]
        _check(rows, texts, "obj1_box_around_one_edge", bool(edge.min() >= 0.998), f"min around one edge {edge.min():.3f}")
        _check(rows, texts, "obj1_box_random_rotation", bool(abs(rand.mean() - 0.97) <= 0.02),
               f"mean random rotation {rand.mean():.3f}")
        if t5 is not None:
            gyr = t5[t5.tap == "B2"]["mean"]
            _check(rows, texts, "obj1_box_gyro_higher", bool(gyr.mean() > rand.mean()),
                   f"random rotation: gyro {gyr.mean():.3f} vs acc {rand.mean():.3f}")
    t7 = _read(d, "table07_segment_pair_sets_ttest")
    if t7 is not None:
        hc = t7[t7.pair == "head-chest"].set_index("set")
        if {"frontal", "lateral"} <= set(hc.index):
            better = hc.loc["lateral", "mean"] > hc.loc["frontal", "mean"]
            _check(rows, texts, "obj2_head_chest_lateral_better", bool(better and hc["p_value"].iloc[0] < 0.01),
                   f"lateral {hc.loc['lateral', 'mean']:.4f} vs frontal {hc.loc['frontal', 'mean']:.4f}, "
                   f"p = {hc['p_value'].iloc[0]:.3g}")
    f9 = _read(d, "figure09_incremental_angle_values")
    if f9 is not None:
        by_k = f9.groupby("k")["mean"].mean()
        _check(rows, texts, "obj3_incremental_converges", bool(by_k.is_monotonic_decreasing),
               "mean by k: " + ", ".join(f"{k}: {v:.2f}" for k, v in by_k.items()))
        _check(rows, texts, "obj3_incremental_max_2_5", bool(f9["mean"].max() < 2.5), f"max {f9['mean'].max():.2f} deg")
        late = f9[f9.k >= 3]["mean"].max()
        _check(rows, texts, "obj3_incremental_below_1_after_3", bool(late < 1.0), f"max for k >= 3: {late:.2f} deg")
    f10 = _read(d, "figure10_to_last_angle_values")
    if f10 is not None:
        seg = f10.groupby("segment")["mean"].mean()
        upper = seg.reindex(["head", "chest", "waist"]).dropna()
        lower = seg.reindex(["thigh", "shank", "foot"]).dropna()
        _check(rows, texts, "obj3_to_last_lower_limbs_larger", bool(f10["mean"].max() < 3.0 and lower.min() > upper.max()),
               f"max {f10['mean'].max():.2f}; upper {upper.round(2).to_dict()}, lower {lower.round(2).to_dict()}")
        _check(rows, texts, "obj3_to_last_waist_feet_highest", bool(upper.idxmax() == "waist" and lower.idxmax() == "foot"),
               f"highest upper {upper.idxmax()}, lower {lower.idxmax()}")
        k1 = f10[f10.k == 1].set_index(["segment", "tex"])["mean"]
        lower_ok = all(k1.get((s, "T6"), np.inf) < k1.get((s, "T5"), -np.inf) for s in ("thigh", "shank", "foot"))
        _check(rows, texts, "obj3_t6_smaller_than_t5", bool(lower_ok), "k = 1: " + ", ".join(
            f"{s} T5 {k1.get((s, 'T5'), np.nan):.2f} / T6 {k1.get((s, 'T6'), np.nan):.2f}" for s in ("thigh", "shank", "foot")))
    for name, finding in (("table08_incremental_angle_sets_ttest", "obj3_frontal_upper_lateral_lower"),
                          ("table10_test_retest_sets_ttest", "obj4_frontal_upper_lateral_lower")):
        frame = _read(d, name)
        if frame is not None:
            wide = frame.pivot_table(index="segment", columns="set", values="mean")
            upper = all(wide.loc[s, "frontal"] < wide.loc[s, "lateral"] for s in ("head", "chest", "waist") if s in wide.index)
            lower = all(wide.loc[s, "lateral"] < wide.loc[s, "frontal"] for s in ("thigh", "shank", "foot") if s in wide.index)
            _check(rows, texts, finding, bool(upper and lower), "frontal - lateral: " + ", ".join(
                f"{s} {wide.loc[s, 'frontal'] - wide.loc[s, 'lateral']:+.2f}" for s in wide.index))
    t9 = _read(d, "table09_test_retest_angle")
    if t9 is not None:
        over = t9[t9["mean"] > 1.0]
        exact = bool(((over.tex == "T5") | (over.segment == "foot")).all()
                     and (t9[(t9.tex == "T5") | (t9.segment == "foot")]["mean"] > 1.0).all())
        _check(rows, texts, "obj4_t5_and_feet_over_1", exact,
               "cells over 1 deg: " + ", ".join(f"{r.tex} {r.segment} {r['mean']:.2f}" for _, r in over.iterrows()))
        _check(rows, texts, "disc_obj4_below_2_1", bool(t9["mean"].max() < 2.1), f"max {t9['mean'].max():.2f} deg")
    t11 = _read(d, "table11_cross_test_angle")
    if t11 is not None:
        cell = t11.set_index(["tex_pair", "segment"])["mean"]

        def get(pair, segment):
            return float(cell.get((pair, segment), np.nan))

        _check(rows, texts, "obj5_thighs_t3_over_10", bool(get("T3-T5", "thigh") > 10 and get("T3-T6", "thigh") > 10),
               f"T3-T5 {get('T3-T5', 'thigh'):.2f}, T3-T6 {get('T3-T6', 'thigh'):.2f}")
        _check(rows, texts, "obj5_thighs_t5_t6_below_5", bool(get("T5-T6", "thigh") < 5), f"{get('T5-T6', 'thigh'):.2f}")
        shanks = t11[(t11.segment == "shank") & (t11.tex_pair != "T5-T6")]["mean"]
        _check(rows, texts, "obj5_shanks_below_5_except_t5_t6", bool((shanks < 5).all()),
               ", ".join(f"{v:.2f}" for v in shanks))
        feet = t11[t11.segment == "foot"]["mean"]
        _check(rows, texts, "obj5_feet_8_to_10", bool(feet.between(8, 10).all()), ", ".join(f"{v:.2f}" for v in feet))
        recommended = {"head": "T3", "chest": "T3", "waist": "T3", "thigh": "T6", "shank": "T6"}
        worst = max(t11[(t11.segment == s) & t11.tex_pair.str.contains(t)]["mean"].max() for s, t in recommended.items())
        _check(rows, texts, "obj5_recommendation", bool(worst <= 5.5), f"worst mean angle of the recommended tests {worst:.2f} deg")
    return pd.DataFrame(rows, columns=["id", "finding", "reproduced", "evidence"])
