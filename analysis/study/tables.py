"""The paper's tables, laid out like the paper, from the objectives' tidy results.

Each builder returns ``(values, layout)``: ``values`` is a tidy frame with means, SDs and
counts (written to CSV), ``layout`` the formatted ``mean ± sd`` table in the paper's rows
and columns (written to Markdown and shown in the notebooks).  An empty input gives empty
frames (no exception).  What a cell cannot show is said in ``layout.attrs["notes"]`` (a list
of sentences, :func:`notes`), e.g. a paired t-test not computable with one subject; the
writers (:func:`analysis.study.needs.publish`) print them and append them to the Markdown file.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from analysis.protocol import BOX_TESTS, MOTION_TESTS, SEGMENTS
from analysis.study.stats import NOT_COMPUTABLE, NOTES, summarise


def notes(frame: pd.DataFrame | None) -> list[str]:
    """The notes a builder attached to a layout (``frame.attrs["notes"]``); empty when none.

    Parameters
    ----------
    frame : pandas.DataFrame or None
        A layout (or any frame).

    Returns
    -------
    list of str
        The notes, in order.
    """
    return [] if frame is None else list(frame.attrs.get(NOTES, ()))


def _noted(frame: pd.DataFrame, items) -> pd.DataFrame:
    items = [str(item) for item in items if item]
    if items:
        frame.attrs[NOTES] = items
    return frame


def _layout(summary: pd.DataFrame, index: str, columns: str, column_order=None, index_order=None) -> pd.DataFrame:
    wide = summary.pivot(index=index, columns=columns, values="formatted").fillna("")
    if column_order is not None:
        wide = wide.reindex(columns=[c for c in column_order if c in wide.columns])
    if index_order is not None:
        wide = wide.reindex([i for i in index_order if i in wide.index])
    wide.columns.name = None
    return wide.reset_index()


def table01_subjects(subjects: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Table 1: age, height, weight and BMI per subject, with mean and SD."""
    frame = subjects[["subject_id", "age", "height_cm", "weight_kg"]].copy()
    frame["bmi"] = frame["weight_kg"] / (frame["height_cm"] / 100.0) ** 2
    values = frame.set_index("subject_id").astype(float)
    layout = values.T.copy()
    layout["Mean"] = values.mean()
    layout["SD"] = values.std(ddof=1)
    layout = layout.round(1).reset_index().rename(columns={"index": "quantity"})
    return frame.round(3), _noted(layout, [f"SD: needs at least 2 subjects; this study has {len(values)}"]
                                  if len(values) < 2 else [])


def table02_resettable(share: pd.DataFrame, paper: pd.DataFrame | None = None, *, min_share: float = 0.5):
    """Table 2 measured: share of calibrations meeting the requirements, Yes/No at ``min_share``.

    ``share`` from :func:`analysis.study.objectives.resettable_table`; ``paper`` (optional) the
    paper's Table 2 (:func:`analysis.paper.published.table2`) for a side-by-side column.
    """
    values = share.copy()
    values["measured"] = np.where(values["share"] >= min_share, "Yes", "No")
    if paper is not None:
        ref = paper[["test", "segment", "side", "resettable"]].rename(columns={"resettable": "paper"})
        ref["paper"] = np.where(ref["paper"], "Yes", "No")
        values = values.merge(ref, on=["test", "segment", "side"], how="left")
    values["site"] = values["segment"] + np.where(values["side"] == "none", "", "_" + values["side"].str[0])
    cell = values["measured"] + " (" + (100 * values["share"]).round().astype(int).astype(str) + " %)"
    if paper is not None:
        cell = cell + " / paper " + values["paper"].fillna("-")
    values["cell"] = cell
    order = [s for seg in SEGMENTS for s in (seg, f"{seg}_r", f"{seg}_l")]
    layout = values.pivot(index="test", columns="site", values="cell")
    layout = layout.reindex(columns=[c for c in order if c in layout.columns]).reset_index()
    layout.columns.name = None
    return values.drop(columns=["cell"]), layout


def table_by_segment(frame: pd.DataFrame, *, index: str, value: str, decimals: int = 3,
                     segment: str = "segment") -> tuple[pd.DataFrame, pd.DataFrame]:
    """Mean ± SD of ``value``, ``index`` (Tap, Tex or test pair) as rows, segments as columns.

    The layout of Tables 3, 9 and 11.
    """
    summary = summarise(frame, [index, segment], value, decimals)
    order = MOTION_TESTS if index in ("tap", "tex") else sorted(frame[index].unique())
    return summary, _layout(summary, index, segment, SEGMENTS, order)


def table_box(frame: pd.DataFrame, quantity: str) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Tables 4 (acc) and 5 (gyr): mean correlation over repetitions per IMU and box test."""
    data = frame[frame["quantity"] == quantity]
    summary = summarise(data, ["tap", "segment"], "r", 3)
    summary["test"] = summary["tap"].map(BOX_TESTS)
    layout = summary.assign(formatted=summary["mean"].map(lambda v: f"{v:.3f}"))
    wide = layout.pivot(index="test", columns="segment", values="formatted")
    wide = wide.reindex(columns=sorted(wide.columns, key=lambda c: int("".join(ch for ch in c if ch.isdigit()) or 0)))
    wide.columns.name = None
    return summary, wide.reset_index()


def table_pairs(frame: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Table 6: correlation between segments per pair and Tap (mean ± SD)."""
    summary = summarise(frame, ["pair", "tap"], "r", 3)
    return summary, _layout(summary, "pair", "tap", MOTION_TESTS)


def table_sets(frame: pd.DataFrame, tests: pd.DataFrame, *, group: str, value: str,
               with_sd: bool = True, decimals: int = 3) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Tables 7, 8, 10: per group, each set's mean (± SD) and the paired t-test's p value."""
    summary = summarise(frame, ["set", group], value, decimals)
    if not with_sd:
        summary["formatted"] = summary["mean"].map(lambda v: f"{v:.{decimals}f}")
    layout = summary.pivot(index="set", columns=group, values="formatted")
    order = [s for s in SEGMENTS if s in layout.columns] or sorted(layout.columns)
    layout = layout.reindex(columns=order)
    p_row = tests.set_index(group)["label"].reindex(order)
    layout.loc["p value"] = p_row
    layout.columns.name = None
    values = summary.merge(tests[[group, "n", "t", "p_value", "label"]].rename(columns={"n": "n_pairs"}),
                           on=group, how="left")
    layout = layout.reset_index().rename(columns={"index": "set"})
    reasons = tests[tests["reason"].astype(bool)] if "reason" in tests else tests.iloc[:0]
    return values, _noted(layout, [f"{getattr(row, group)}: paired t-test {NOT_COMPUTABLE}: {row.reason}"
                                   for row in reasons.itertuples(index=False)])


def table_models(comparison: pd.DataFrame, *, group: str, digits: int = 3) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The paired t-test beside the mixed model, one row per ``group`` (Tables 7, 8, 10 revisited).

    ``comparison`` from :func:`analysis.study.objectives.set_comparison_models`.  The layout
    gives each test's effect (first - second) with its 95 % confidence interval and its p
    value, the number of pairs and of subjects, and whether the conclusions at 0.05 differ;
    effects to ``digits`` significant digits (differences of correlations are of order 1e-5).
    A test that is not computable reads "not computable" and its reason is a note
    (:func:`notes`); the values are ``comparison`` without the reasons.
    """
    reasons = {prefix: (comparison[f"{prefix}_reason"].fillna("").astype(str) if f"{prefix}_reason" in comparison
                        else pd.Series("", index=comparison.index)) for prefix in ("t", "mixed")}

    def effect(prefix: str):
        return [NOT_COMPUTABLE if reason else
                f"{e:+.{digits}g} [{lo:+.{digits}g}, {hi:+.{digits}g}]" if np.isfinite(e) else ""
                for reason, (e, lo, hi) in zip(reasons[prefix], comparison[
                    [f"{prefix}_effect", f"{prefix}_ci_low", f"{prefix}_ci_high"]].itertuples(index=False))]

    def p_value(prefix: str):
        return [NOT_COMPUTABLE if reason else f"{p:.2g}" if np.isfinite(p) else ""
                for reason, p in zip(reasons[prefix], comparison[f"{prefix}_p_value"])]

    order = [s for s in SEGMENTS if s in set(comparison[group])] or sorted(comparison[group])
    layout = pd.DataFrame({
        group: comparison[group],
        "pairs (t-test)": comparison["t_n"],
        "paired t-test: effect [95 % CI]": effect("t"),
        "paired t-test: p": p_value("t"),
        "subjects": comparison["mixed_n_subjects"],
        "mixed model: effect [95 % CI]": effect("mixed"),
        "mixed model: p": p_value("mixed"),
        "conclusion differs": np.where(comparison["conclusion_differs"].astype(bool), "yes", ""),
        "mixed model: converged": np.where(reasons["mixed"].astype(bool), "not fitted",
                                           np.where(comparison["mixed_converged"].astype(bool), "yes", "no")),
    })
    layout = layout.set_index(group).reindex(order).reset_index()
    items = [f"{key}: {name} {NOT_COMPUTABLE}: {reason}"
             for prefix, name in (("t", "paired t-test"), ("mixed", "mixed model"))
             for key, reason in zip(comparison[group], reasons[prefix]) if reason]
    values = comparison.drop(columns=[c for c in ("t_reason", "mixed_reason") if c in comparison])
    return values, _noted(layout, items)
