"""The reproduction beside the paper: every published cell, and the findings checked.

:func:`reproduced_tables` reads the reproduced tables written by the notebooks (CSV in the
figures folder, tidy results in the results folder) into the column layout of the paper's
tables (:mod:`analysis.paper.published`), the one adapter between the two layouts.
:func:`compare_all` puts each published cell next to the reproduced one;
:func:`findings_check` runs the paper's findings (:mod:`analysis.paper.findings`, each
written once) on the paper's own tables and on the reproduced ones.

Sources of the reproduced tables (figures folder unless noted)
---------------------------------------------------------------
``table3``   ``table03_frontal_lateral_correlation_flattened`` (the globally centred
             coefficient: the paper's Table 3 values are only reproduced with it);
             ``table3_pooled`` the per-axis-centred one (compared, not used by findings)
``table4``, ``table5``  ``table04_box_acceleration_correlation``,
             ``table05_box_angular_velocity_correlation`` (Tap B1 = around one edge,
             B2 = random rotation; segment ``imuN`` = IMU N)
``table6``, ``table7`` (+ ``table7_p``)  ``table06_segment_pair_correlation``,
             ``table07_segment_pair_sets_ttest``
``table8``, ``table10`` (+ ``_p``)  ``table08_incremental_angle_sets_ttest``,
             ``table10_test_retest_sets_ttest``
``table9``, ``table11``  ``table09_test_retest_angle``, ``table11_cross_test_angle``
``figure9``, ``figure10``  ``figure09_incremental_angle_values``,
             ``figure10_to_last_angle_values``
``figure6``  results ``objective1_correlations`` (mean ``r_flattened`` per Tex, Tap, segment)
``figure8``  results ``objective2_correlations`` (mean ``r`` per Tex, Tap, pair)
``table8_by_tex`` (+ ``_p``)  results ``objective3_incremental_angles``: the paired
             t-test between the sets per segment and Tex
             (:func:`analysis.study.objectives.set_comparison`)

A table whose file is absent is None; the findings that need it say so.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from analysis import protocol
from analysis.paper import findings as paper_findings
from analysis.paper import published as paper
from analysis.study.objectives import set_comparison
from analysis.study.stats import NOTES, summarise

__all__ = ["compare_all", "findings_check", "reproduced_tables", "reproduction_summary"]

_BOX_TEST = dict(zip(protocol.BOX_TESTS, paper.BOX_TESTS, strict=True))


def _read(folder: Path, name: str) -> pd.DataFrame | None:
    path = Path(folder) / f"{name}.csv"
    return pd.read_csv(path) if path.exists() else None


def _p_frame(frame: pd.DataFrame, key: str) -> pd.DataFrame:
    """The p values of a reproduced set comparison, one per ``key``.

    In the layout of the paper's ``tableN_p()``: the exact p, no printed bound.
    """
    first = frame.drop_duplicates(key)
    return pd.DataFrame({key: first[key].to_numpy(), "p_label": first["label"].astype(str).to_numpy(),
                         "p_value": first["p_value"].astype(float).to_numpy(), "p_upper": np.nan})


def _box(frame: pd.DataFrame) -> pd.DataFrame:
    return pd.DataFrame({"test": frame["tap"].map(_BOX_TEST),
                         "imu": frame["segment"].str.extract(r"(\d+)")[0].astype(int),
                         "correlation": frame["mean"], "sd": frame["sd"]})


def _sets(frame: pd.DataFrame) -> pd.DataFrame:
    return frame[["segment", "set", "mean"]].rename(columns={"mean": "mean_angle_deg"})


def _pairs_by_tex(frame: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The set comparison of per-subset angles per segment and Tex.

    Paired on every identifying column but the set and the sensor.
    """
    pair_on = [c for c in frame.columns if c not in ("set", "sensor_id", "angle_deg", "segment", "tex")]
    tests = set_comparison(frame, value="angle_deg", pair_on=pair_on, by=["segment", "tex"])
    means = tests.melt(id_vars=["segment", "tex"], value_vars=["mean_frontal", "mean_lateral"],
                       var_name="set", value_name="mean_angle_deg")
    means["set"] = means["set"].str.removeprefix("mean_")
    p = tests[["segment", "tex", "label", "p_value"]].rename(columns={"label": "p_label"}).assign(p_upper=np.nan)
    return means, p


def reproduced_tables(figures_dir: str | Path, results_dir: str | Path | None = None) -> dict[str, pd.DataFrame | None]:
    """The reproduced tables in the layout of the paper's.

    Named as in :data:`analysis.paper.findings.TABLES`, plus ``table3_pooled``.

    Parameters
    ----------
    figures_dir
        The folder of the reproduced tables (``figures/``).
    results_dir
        The folder of the tidy per-comparison results (default ``figures_dir``).

    Returns
    -------
    dict
        Table name to :class:`pandas.DataFrame`, or None where the file is absent.
    """
    figures = Path(figures_dir)
    results = Path(results_dir) if results_dir is not None else figures
    tables: dict[str, pd.DataFrame | None] = {}

    for name, file in (("table3", "table03_frontal_lateral_correlation_flattened"),
                       ("table3_pooled", "table03_frontal_lateral_correlation")):
        frame = _read(figures, file)
        tables[name] = None if frame is None else frame[["tap", "segment", "mean", "sd"]]
    for name, file in (("table4", "table04_box_acceleration_correlation"),
                       ("table5", "table05_box_angular_velocity_correlation")):
        frame = _read(figures, file)
        tables[name] = None if frame is None else _box(frame)
    frame = _read(figures, "table06_segment_pair_correlation")
    tables["table6"] = None if frame is None else frame.rename(columns={"pair": "segment_pair"})[
        ["segment_pair", "tap", "mean", "sd"]]
    frame = _read(figures, "table07_segment_pair_sets_ttest")
    if frame is None:
        tables["table7"] = tables["table7_p"] = None
    else:
        frame = frame.rename(columns={"pair": "segment_pair"})
        tables["table7"] = frame[["segment_pair", "set", "mean", "sd"]]
        tables["table7_p"] = _p_frame(frame, "segment_pair")
    for name, file in (("table8", "table08_incremental_angle_sets_ttest"),
                       ("table10", "table10_test_retest_sets_ttest")):
        frame = _read(figures, file)
        tables[name] = None if frame is None else _sets(frame)
        tables[f"{name}_p"] = None if frame is None else _p_frame(frame, "segment")
    frame = _read(figures, "table09_test_retest_angle")
    tables["table9"] = None if frame is None else frame[["tex", "segment", "mean", "sd"]]
    frame = _read(figures, "table11_cross_test_angle")
    if frame is None:
        tables["table11"] = None
    else:
        pairs = frame["tex_pair"].str.split("-", expand=True)
        tables["table11"] = frame[["tex_pair", "segment", "mean", "sd"]].assign(
            tex_a=pairs[0], tex_b=pairs[1])[["tex_pair", "tex_a", "tex_b", "segment", "mean", "sd"]]
    for name, file in (("figure9", "figure09_incremental_angle_values"), ("figure10", "figure10_to_last_angle_values")):
        frame = _read(figures, file)
        tables[name] = None if frame is None else frame[["segment", "tex", "k", "mean", "sd"]]

    frame = _read(results, "objective1_correlations")
    tables["figure6"] = None if frame is None else summarise(frame, ["tex", "tap", "segment"], "r_flattened")
    frame = _read(results, "objective2_correlations")
    tables["figure8"] = None if frame is None else summarise(frame, ["tex", "tap", "pair"], "r").rename(
        columns={"pair": "segment_pair"})
    frame = _read(results, "objective3_incremental_angles")
    if frame is None:
        tables["table8_by_tex"] = tables["table8_by_tex_p"] = None
    else:
        tables["table8_by_tex"], tables["table8_by_tex_p"] = _pairs_by_tex(frame)
    return tables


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


#: (label, reproduced table, published table, keys (row keys..., column key),
#:  (value column, statistic label) ...), in the order of the output.
_CELLS = (
    ("3 (pooled)", "table3_pooled", paper.table3, ["tap", "segment"], (("mean", "mean"), ("sd", "sd"))),
    ("3 (flattened)", "table3", paper.table3, ["tap", "segment"], (("mean", "mean"), ("sd", "sd"))),
    ("4", "table4", paper.table4, ["test", "imu"], (("correlation", "correlation"),)),
    ("5", "table5", paper.table5, ["test", "imu"], (("correlation", "correlation"),)),
    ("6", "table6", paper.table6, ["segment_pair", "tap"], (("mean", "mean"),)),
    ("7", "table7", paper.table7, ["set", "segment_pair"], (("mean", "mean"),)),
    ("8", "table8", paper.table8, ["set", "segment"], (("mean_angle_deg", "mean angle (deg)"),)),
    ("10", "table10", paper.table10, ["set", "segment"], (("mean_angle_deg", "mean angle (deg)"),)),
    ("9", "table9", paper.table9, ["tex", "segment"], (("mean", "mean (deg)"), ("sd", "sd (deg)"))),
    ("11", "table11", paper.table11, ["tex_pair", "segment"], (("mean", "mean (deg)"), ("sd", "sd (deg)"))),
)


def compare_all(figures_dir: str | Path) -> pd.DataFrame:
    """Published vs reproduced for Tables 2-11 (every published cell whose table exists).

    Returns
    -------
    pandas.DataFrame
        table, row, column, statistic (mean, sd, share, correlation, ...), published,
        reproduced, difference (reproduced - published), abs_difference.  Only the cells the
        reproduction has (a smaller study lacks tests, sites or sets); how many published cells
        of each table it lacks is said in ``attrs["notes"]``.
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

    reproduced = reproduced_tables(figures_dir)
    for label, name, published, keys, values in _CELLS:
        frame = reproduced[name]
        if frame is None:
            continue
        columns = [v for v, _ in values]
        merged = published().merge(frame[keys + columns], on=keys, how="left", suffixes=("_pub", "_rep"))
        for value, statistic in values:
            rows += _rows(label, merged, keys, f"{value}_pub", f"{value}_rep", statistic)

    frame = pd.DataFrame(rows, columns=["table", "row", "column", "statistic", "published", "reproduced"])
    lacking = frame[frame["reproduced"].isna()].groupby("table", sort=False).size()
    frame = frame[frame["reproduced"].notna()].reset_index(drop=True)
    frame["difference"] = frame["reproduced"] - frame["published"]
    frame["abs_difference"] = frame["difference"].abs()
    frame.attrs[NOTES] = [f"Table {table}: {n} published cell(s) not reproduced (the study lacks their test, site "
                          f"or set, or the statistic is not computable on it)" for table, n in lacking.items()]
    return frame


def findings_check(figures_dir: str | Path, results_dir: str | Path | None = None) -> pd.DataFrame:
    """The paper's findings evaluated on the paper's own tables and on the reproduction.

    Parameters
    ----------
    figures_dir, results_dir
        As :func:`reproduced_tables`.

    Returns
    -------
    pandas.DataFrame
        id, finding (the paper's sentence), paper (the verdict on the paper's own tables:
        True, False, or None when they cannot decide it), reproduced (the verdict on the
        reproduced tables), evidence (the reproduction's deciding numbers), not_evaluated
        (why ``reproduced`` is None, else ""), paper_evidence (the paper's numbers, or why
        its tables cannot decide).  The findings that are arithmetic of the text are not
        evaluated on the reproduction.
    """
    on_paper = paper_findings.evaluate(paper_findings.published_tables())
    on_reproduction = paper_findings.evaluate(reproduced_tables(figures_dir, results_dir), arithmetic=False)
    out = pd.DataFrame({
        "id": on_reproduction["id"],
        "finding": on_reproduction["text"],
        "paper": on_paper["holds"],
        "reproduced": on_reproduction["holds"],
        "evidence": on_reproduction["evidence"],
        "not_evaluated": on_reproduction["not_evaluated"],
        "paper_evidence": on_paper["evidence"].where(on_paper["holds"].notna(),
                                                     "not evaluated: " + on_paper["not_evaluated"]),
    })
    return out


def reproduction_summary(comparison: pd.DataFrame, checks: pd.DataFrame, recommendation: pd.DataFrame | None = None,
                         accuracy: pd.DataFrame | None = None) -> str:
    """The README's reproduction summary, as Markdown, from the outputs themselves.

    Every number in it is computed here from the tables the notebooks wrote, so it cannot
    drift from ``figures/`` (the README links this file instead of copying numbers).

    Parameters
    ----------
    comparison
        :func:`compare_all` (one row per published cell).
    checks
        :func:`findings_check` (one row per finding: ``paper``, ``reproduced`` True/False/NaN).
    recommendation
        ``figures/objective5_recommendation.csv`` (``segment``, ``recommended``, ``compared with``,
        ``worst mean angle (deg)``, ``around or below 5 deg``), optional.
    accuracy
        ``figures/accuracy_against_truth.csv`` (``tex``, ``segment``, ``mean``), optional.

    Returns
    -------
    str
        Markdown text (ends with a newline).
    """
    lines = ["# What the reproduction shows (generated by notebooks/09_comparison_with_paper.ipynb)", "",
             "Mean absolute difference between every published cell and the reproduced one "
             "(`figures/comparison_with_paper.md`):", "", "| table | what | cells | mean abs. difference |",
             "| --- | --- | --- | --- |"]
    for (table, statistic), group in comparison.groupby(["table", "statistic"], sort=False):
        lines.append(f"| {table} | {statistic} | {len(group)} | {group['abs_difference'].mean():.3g} |")
    lines.append("")
    for column, where in (("paper", "the paper's own tables"), ("reproduced", "the reproduction")):
        decided = checks[column].dropna().astype(bool)
        lines.append(f"On {where} {int(decided.sum())} of {len(decided)} checkable findings hold "
                     f"({int(checks[column].isna().sum())} cannot be checked).")
    holding = checks[checks["reproduced"] == True]  # noqa: E712 (object column)
    lines += ["", "Findings that hold on the reproduction (`figures/comparison_findings.md`):", ""]
    lines += [f"- `{row.id}`: {row.finding}" for row in holding.itertuples(index=False)]
    if recommendation is not None and len(recommendation):
        lines += ["", "The paper's recommendation, judged as the paper judges it "
                  "(`figures/objective5_recommendation.md`):", ""]
        for row in recommendation.itertuples(index=False):
            verdict = "holds" if bool(row[4]) else "does not hold"
            lines.append(f"- {row.segment}: {row.recommended} against {row[2]}, worst mean angle "
                         f"{float(row[3]):.2f} deg: {verdict}")
    if accuracy is not None and len(accuracy):
        lines += ["", "Against the simulated truth (`figures/accuracy_against_truth.md`), mean error per segment "
                  "over its tests (deg):", ""]
        for segment, group in accuracy.groupby("segment", sort=False):
            parts = ", ".join(f"{r.tex} {r.mean:.2f}" for r in group.sort_values("tex").itertuples(index=False))
            lines.append(f"- {segment}: {parts}")
    return "\n".join(lines) + "\n"
