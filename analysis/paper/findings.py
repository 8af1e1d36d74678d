"""The paper's qualitative findings, each written once, checked on any set of tables.

Every finding of Kong et al. 2016 (Results, section 3; Discussion, 4; Conclusions, 5) is one
keyword record, :class:`Finding`: its id, the objectives and section it belongs to, the
paper's sentence (``text``, quoted), where the paper supports it (``source``), the tables
its check reads (``needs``), the ``claim`` (the numbers the sentence states: thresholds,
tests, segments, each stated once, here and nowhere else), the ``check`` (a function of a
mapping of tables and of the claim) and a ``note``.

The tables have the column layout of the paper's tables in :mod:`analysis.paper.published`
(``table3()``, ..., ``table11()``); :data:`TABLES` lists every name a check can read, with
its columns.  :func:`published_tables` gives the paper's own; the reproduced ones are
read from the figures folder by :func:`analysis.paper.comparison.reproduced_tables`.  The
same :func:`evaluate` runs on both, so the paper's text is checked against its own tables
and against a reproduction with one rule.

Readings of the wording, used throughout (each finding's claim says which applies):

* "over x" / "less than x" / "larger than x" are strict; "x in maximum" is ``<= x``.
* "around x" means: rounds to ``x`` at the precision ``x`` is printed with (``"0.97"``:
  within 0.005; ``"5"``: within 0.5), see :func:`around`.
* A claim made on printed, rounded values that ties exactly with its bound is read
  inclusively where the note says so (Table 3 prints the T3 head as 0.995 for "all over
  0.995"; Table 11 prints the largest T6 cell as 5.12 for "in maximum lower than 5.12").

Public API
----------
``Finding``, ``Verdict``, ``Undecidable``, ``TABLES``, ``FINDINGS``, ``RECOMMENDED_TEX``,
``DESIGNED_TEX``, ``RECOMMENDED_LIMIT_DEG``; ``finding``, ``findings``,
``published_tables``, ``evaluate``, ``around``, ``recommendation_table``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
import pandas as pd

from analysis import protocol
from analysis.paper import published as paper
from analysis.study.stats import NOTES

__all__ = [
    "DESIGNED_TEX",
    "FINDINGS",
    "RECOMMENDED_LIMIT_DEG",
    "RECOMMENDED_TEX",
    "TABLES",
    "Finding",
    "TableSpec",
    "Undecidable",
    "Verdict",
    "around",
    "evaluate",
    "finding",
    "findings",
    "published_tables",
    "recommendation_table",
]

UPPER_BODY: tuple[str, ...] = protocol.UPPER_BODY
LOWER_BODY: tuple[str, ...] = protocol.LOWER_BODY


# --------------------------------------------------------------------------------------
# The tables a check can read
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class TableSpec:
    """A table the checks read: the columns they need and what it is."""

    columns: tuple[str, ...]
    description: str


#: Every table name a check can read, with the columns it needs (the layout of the paper's
#: ``tableN()`` frames; ``figureN`` are the per-Tex values behind the paper's figures,
#: which the paper prints as plots only).
TABLES: Mapping[str, TableSpec] = MappingProxyType({
    "table3": TableSpec(("tap", "segment", "mean"), "Table 3, frontal-lateral correlation per Tap and segment"),
    "table4": TableSpec(("test", "imu", "correlation"), "Table 4, box acceleration correlation"),
    "table5": TableSpec(("test", "imu", "correlation"), "Table 5, box angular velocity correlation"),
    "table6": TableSpec(("segment_pair", "tap", "mean"), "Table 6, segment-pair correlation"),
    "table7": TableSpec(("segment_pair", "set", "mean"), "Table 7, segment-pair correlation per set"),
    "table7_p": TableSpec(("segment_pair", "p_value", "p_upper"), "Table 7, p values"),
    "table8": TableSpec(("segment", "set", "mean_angle_deg"), "Table 8, incremental angle per set"),
    "table8_p": TableSpec(("segment", "p_value", "p_upper"), "Table 8, p values"),
    "table9": TableSpec(("tex", "segment", "mean"), "Table 9, test-retest angle"),
    "table10": TableSpec(("segment", "set", "mean_angle_deg"), "Table 10, test-retest angle per set"),
    "table10_p": TableSpec(("segment", "p_value", "p_upper"), "Table 10, p values"),
    "table11": TableSpec(("tex_pair", "segment", "mean"), "Table 11, angle between tests"),
    "figure6": TableSpec(("tex", "tap", "segment", "mean"),
                         "per-Tex frontal-lateral correlation (Figure 6, printed as a plot only)"),
    "figure8": TableSpec(("tex", "tap", "segment_pair", "mean"),
                         "per-Tex segment-pair correlation (Figure 8, printed as a plot only)"),
    "figure9": TableSpec(("segment", "tex", "k", "mean"),
                         "incremental angle per Tex and number of repetitions (Figure 9, a plot only)"),
    "figure10": TableSpec(("segment", "tex", "k", "mean"),
                          "'to last' angle per Tex and number of repetitions (Figure 10, a plot only)"),
    "table8_by_tex": TableSpec(("segment", "tex", "set", "mean_angle_deg"),
                               "incremental angle per set and Tex (the paper states it in the text only)"),
    "table8_by_tex_p": TableSpec(("segment", "tex", "p_value", "p_upper"),
                                 "p values of the set comparison per Tex (text only in the paper)"),
})


def published_tables() -> dict[str, pd.DataFrame]:
    """The paper's own tables, by the names of :data:`TABLES` (fresh copies).

    The figures and the per-Tex set comparison are not in the mapping: the paper prints
    them as plots or states them in the text only.
    """
    return {
        "table3": paper.table3(), "table4": paper.table4(), "table5": paper.table5(),
        "table6": paper.table6(), "table7": paper.table7(), "table7_p": paper.table7_p(),
        "table8": paper.table8(), "table8_p": paper.table8_p(), "table9": paper.table9(),
        "table10": paper.table10(), "table10_p": paper.table10_p(), "table11": paper.table11(),
    }


# --------------------------------------------------------------------------------------
# Verdicts and the helpers the checks share
# --------------------------------------------------------------------------------------


class Undecidable(Exception):
    """A check cannot decide its finding on the tables given (the message says why)."""


@dataclass(frozen=True)
class Verdict:
    """The outcome of one finding on one set of tables.

    ``holds`` is True/False when decided, None when not; ``evidence`` gives the deciding
    numbers; ``not_evaluated`` says why a finding was not decided ("" when it was).
    """

    holds: bool | None
    evidence: str = ""
    not_evaluated: str = ""


def around(value: float, printed: str) -> bool:
    """True when ``value`` rounds to the printed number ``printed`` at its precision.

    ``around(0.966, "0.97")`` is True (within 0.005), ``around(0.958, "0.97")`` False;
    ``around(5.39, "5")`` is True (within 0.5).
    """
    decimals = len(printed.split(".")[1]) if "." in printed else 0
    return abs(float(value) - float(printed)) < 0.5 * 10.0 ** (-decimals)


def _around_or_below(value: float, printed: str) -> bool:
    """"around and less than x": at most x, or rounding to x."""
    return float(value) <= float(printed) or around(value, printed)


def _select(tables: Mapping[str, pd.DataFrame], name: str, **where) -> pd.DataFrame:
    """Rows of ``tables[name]`` whose columns equal (scalar) or are in (tuple) ``where``.

    Raises :class:`Undecidable` when there are none.
    """
    frame = tables[name]
    mask = np.ones(len(frame), dtype=bool)
    for column, value in where.items():
        values = value if isinstance(value, (tuple, list, set, frozenset)) else (value,)
        mask &= frame[column].isin(list(values)).to_numpy()
    selected = frame.loc[mask]
    if selected.empty:
        raise Undecidable(f"{name} has no cell with {_where_text(where)}")
    return selected


def _value(tables: Mapping[str, pd.DataFrame], name: str, column: str, **keys) -> float:
    """The single value of ``column`` at ``keys``; :class:`Undecidable` when absent or NaN."""
    selected = _select(tables, name, **keys)
    if len(selected) != 1:
        raise Undecidable(f"{name} has {len(selected)} cells with {_where_text(keys)}, expected one")
    value = float(selected[column].iloc[0])
    if not math.isfinite(value):
        raise Undecidable(f"{name} {column} is missing at {_where_text(keys)}")
    return value


def _where_text(where: Mapping) -> str:
    return ", ".join(f"{k} {'/'.join(map(str, v)) if isinstance(v, (tuple, list)) else v}"
                     for k, v in where.items())


def _values(frame: pd.DataFrame, name: str, column: str) -> pd.Series:
    values = frame[column].astype(float)
    if values.isna().any():
        raise Undecidable(f"{name} has missing {column} values")
    return values


def _p_below(tables: Mapping[str, pd.DataFrame], name: str, bound: float, **keys) -> tuple[bool, str]:
    """Whether p < ``bound`` at ``keys``.

    From the exact p where known, else from the printed upper bound (``**``: p < 0.01).
    """
    row = _select(tables, name, **keys).iloc[0]
    if pd.notna(row["p_value"]):
        return bool(row["p_value"] < bound), f"p = {row['p_value']:.3g}"
    if pd.notna(row["p_upper"]):
        return bool(row["p_upper"] <= bound), f"p < {row['p_upper']:g}"
    raise Undecidable(f"{name} has no p value at {_where_text(keys)}")


def _f(value: float, decimals: int = 2) -> str:
    return f"{value:.{decimals}f}"


def _means_by(frame: pd.DataFrame, by: str, column: str = "mean") -> pd.Series:
    return frame.groupby(by)[column].mean()


def _spread(frame: pd.DataFrame, name: str, factor: str, within: tuple[str, ...]) -> float:
    """Mean, over the groups of ``within``, of the SD of ``mean`` across the levels of ``factor``.

    Only groups with at least two levels count.
    """
    sd = frame.groupby(list(within))["mean"].agg(lambda s: s.std(ddof=1) if s.size >= 2 else np.nan)
    if sd.isna().all():
        raise Undecidable(f"{name}: no {'/'.join(within)} group has two {factor} levels")
    return float(sd.mean())


def _sets_split(tables: Mapping[str, pd.DataFrame], name: str) -> tuple[bool, str]:
    """Frontal set smaller for every upper-body segment, lateral smaller for every lower-limb one.

    Tables 8 and 10: angles, smaller is better.
    """
    ok, parts = True, []
    for segment in paper.SEGMENTS:
        frontal = _value(tables, name, "mean_angle_deg", segment=segment, set="frontal")
        lateral = _value(tables, name, "mean_angle_deg", segment=segment, set="lateral")
        better = frontal < lateral if segment in UPPER_BODY else lateral < frontal
        ok &= better
        parts.append(f"{segment} {frontal - lateral:+.3f}")
    return bool(ok), "frontal - lateral: " + ", ".join(parts)


def _all_p_below(tables: Mapping[str, pd.DataFrame], name: str, bound: float) -> tuple[bool, str]:
    results = [_p_below(tables, name, bound, segment=s) for s in paper.SEGMENTS]
    return all(ok for ok, _ in results), f"p below {bound:g} for {sum(ok for ok, _ in results)} of 6 segments"


def _pair(a: str, b: str) -> str:
    """The Table 11 label of two tests, in the paper's order ("T1-T3")."""
    return "-".join(sorted((a, b)))


# --------------------------------------------------------------------------------------
# The paper's recommendation (section 3.5), the one rule
# --------------------------------------------------------------------------------------

#: "we recommend to use StS test (T3) for anatomical calibration of head, chest and waist,
#: and use walking test (T6) for anatomical calibration of thighs and shanks" (section 3.5).
RECOMMENDED_TEX: Mapping[str, str] = MappingProxyType(
    {"head": "T3", "chest": "T3", "waist": "T3", "thigh": "T6", "shank": "T6"})
#: What each recommendation is judged against, "the tests designed for anatomical
#: calibration": "T3 can be competitive with T1 and T2", "T6 can be competitive with T4 and
#: T5" (section 3.5).  Not T3-T6 for the thighs: T3 is no designed test.
DESIGNED_TEX: Mapping[str, tuple[str, ...]] = MappingProxyType(
    {"head": ("T1", "T2"), "chest": ("T1", "T2"), "waist": ("T1", "T2"),
     "thigh": ("T4", "T5"), "shank": ("T4", "T5")})
#: "the error angle would be around and less than 5 degrees in average": at most 5 deg or
#: rounding to 5 (below 5.5 deg); the printed bound, see :func:`around`.
RECOMMENDED_LIMIT_DEG = "5"


def _recommendation_rows(tables: Mapping[str, pd.DataFrame], segments=None) -> list[dict]:
    """Per recommended segment, the Table 11 cells of the recommended test against the designed tests.

    Only the pairs the table has (T4 cannot reset the thighs).
    """
    rows = []
    for segment, tex in RECOMMENDED_TEX.items():
        if segments is not None and segment not in segments:
            continue
        pairs = tuple(_pair(tex, designed) for designed in DESIGNED_TEX[segment])
        frame = tables["table11"]
        cells = frame[(frame["segment"] == segment) & frame["tex_pair"].isin(pairs)].sort_values("tex_pair")
        worst = float(cells["mean"].max()) if len(cells) else math.nan
        rows.append({"segment": segment, "recommended": tex, "compared with": ", ".join(cells["tex_pair"]),
                     "worst mean angle (deg)": worst,
                     f"around or below {RECOMMENDED_LIMIT_DEG} deg":
                         _around_or_below(worst, RECOMMENDED_LIMIT_DEG) if len(cells) else None})
    return rows


def recommendation_table(table11: pd.DataFrame) -> pd.DataFrame:
    """The paper's recommendation checked per segment on a Table 11 (any source).

    Parameters
    ----------
    table11
        Columns ``tex_pair`` ("T1-T3"), ``segment``, ``mean`` (deg): the paper's
        :func:`analysis.paper.published.table11` or a reproduced one.

    Returns
    -------
    pandas.DataFrame
        segment, recommended (test), compared with (the Table 11 pairs of the recommended
        test with the designed tests, :data:`DESIGNED_TEX`), worst mean angle (deg), and
        whether it is around or below 5 deg (:data:`RECOMMENDED_LIMIT_DEG`; None when the
        table has no such cell, and then ``attrs["notes"]`` says which cells are missing).
    """
    table = pd.DataFrame(_recommendation_rows({"table11": table11}))
    missing = [f"{segment}: Table 11 has no cell of {RECOMMENDED_TEX[segment]} against "
               f"{' or '.join(DESIGNED_TEX[segment])}: not judged"
               for segment, compared in zip(table["segment"], table["compared with"]) if not compared]
    if missing:
        table.attrs[NOTES] = missing
    return table


def _recommended_cells(tables, segments) -> tuple[list[dict], float]:
    rows = _recommendation_rows(tables, segments)
    empty = [r["segment"] for r in rows if not r["compared with"]]
    if empty:
        raise Undecidable(f"table11 has no cell of the recommended test against the designed tests for "
                          f"{', '.join(empty)}")
    return rows, max(r["worst mean angle (deg)"] for r in rows)


def _recommendation_evidence(rows) -> str:
    return "; ".join(f"{r['segment']} {r['recommended']} vs {r['compared with']}: "
                     f"worst {_f(r['worst mean angle (deg)'])}" for r in rows)


# --------------------------------------------------------------------------------------
# The checks: check(tables, **claim) -> Verdict
# --------------------------------------------------------------------------------------


def _chk_share_over(tables, *, over, more_than):
    t3 = tables["table3"]
    means = _values(t3, "table3", "mean")
    share = float((means > over).mean())
    return Verdict(share > more_than, f"{int((means > over).sum())} of {len(means)} Table 3 cells over "
                                      f"{over:g} ({share:.0%})")


def _chk_minimum_around(tables, *, some_at_most, minimum_around):
    t3 = tables["table3"]
    means = _values(t3, "table3", "mean")
    low = t3.loc[means.idxmin()]
    n_low = int((means <= some_at_most).sum())
    return Verdict(n_low > 0 and around(low["mean"], minimum_around),
                   f"{n_low} cells <= {some_at_most:g}; minimum {low['mean']:.3f} ({low['tap']} {low['segment']})")


def _chk_not_tex(tables, *, table, unit, with_unit):
    frame = tables[table]
    tex = _spread(frame, table, "tex", ("tap", unit))
    tap = _spread(frame, table, "tap", ("tex", unit))
    holds = tex < tap
    evidence = f"mean SD across Tex {tex:.4f}, across Tap {tap:.4f}"
    if with_unit:
        seg = _spread(frame, table, unit, ("tex", "tap"))
        holds = holds and tex < seg
        evidence += f", across {unit} {seg:.4f}"
    return Verdict(bool(holds), evidence)


def _chk_head_highest(tables, *, segment, at_least, except_tap):
    t3 = tables["table3"]
    by_segment = _means_by(t3, "segment")
    cells = _select(tables, "table3", segment=segment).set_index("tap")["mean"]
    others = cells.drop(except_tap, errors="ignore")
    if others.empty:
        raise Undecidable(f"table3 has no {segment} cell outside {except_tap}")
    holds = bool((others >= at_least).all() and by_segment.idxmax() == segment)
    ranking = ", ".join(f"{k} {v:.3f}" for k, v in by_segment.sort_values(ascending=False).items())
    return Verdict(holds, f"{segment} min outside {except_tap} {others.min():.3f}, in {except_tap} "
                          f"{cells.get(except_tap, math.nan):.3f}; Tap-averaged: {ranking}")


def _chk_waist_fast_tests(tables, *, segment, fast, slow):
    t3 = tables["table3"]
    by_segment, by_tap = _means_by(t3, "segment"), _means_by(t3, "tap")
    missing = [t for t in (*fast, *slow) if t not in by_tap.index]
    if missing:
        raise Undecidable(f"table3 has no Tap {', '.join(missing)}")
    holds = by_segment.idxmin() == segment and by_tap[list(fast)].max() < by_tap[list(slow)].min()
    return Verdict(bool(holds), f"lowest segment {by_segment.idxmin()} ({by_segment.min():.3f}); Tap means "
                   + ", ".join(f"{t} {by_tap[t]:.3f}" for t in sorted(by_tap.index)))


def _chk_waist_sitting(tables, *, segment, sitting, standing, at_most):
    cells = _select(tables, "table3", segment=segment).set_index("tap")["mean"]
    missing = [t for t in (*sitting, *standing) if t not in cells.index]
    if missing:
        raise Undecidable(f"table3 has no {segment} cell in {', '.join(missing)}")
    low, high = cells[list(sitting)], cells[list(standing)]
    holds = bool((low <= at_most).all() and low.max() < high.min())
    return Verdict(holds, f"{segment} " + ", ".join(f"{t} {cells[t]:.3f}" for t in (*sitting, *standing)))


def _chk_lower_limbs_tap(tables, *, tap, below, segments):
    ok, parts = True, []
    for segment in segments:
        cells = _select(tables, "table3", segment=segment).set_index("tap")["mean"]
        if tap not in cells.index:
            raise Undecidable(f"table3 has no {segment} cell in {tap}")
        ok &= bool(cells[tap] < below and cells.idxmin() == tap)
        parts.append(f"{segment} {tap} {cells[tap]:.3f} (lowest {cells.idxmin()})")
    return Verdict(bool(ok), ", ".join(parts))


def _chk_box_edge(tables, *, test, at_least):
    values = _values(_select(tables, "table4", test=test), "table4", "correlation")
    return Verdict(bool((values >= at_least).all()), f"min {test.replace('_', ' ')} {values.min():.3f}")


def _chk_box_random(tables, *, test, versus, mean_around):
    rand = _values(_select(tables, "table4", test=test), "table4", "correlation")
    edge = _values(_select(tables, "table4", test=versus), "table4", "correlation")
    holds = around(rand.mean(), mean_around) and rand.mean() < edge.mean()
    return Verdict(bool(holds), f"mean {test.replace('_', ' ')} {rand.mean():.4f} "
                                f"(range {rand.min():.3f}-{rand.max():.3f}), "
                                f"{versus.replace('_', ' ')} {edge.mean():.4f}")


def _chk_box_gyro(tables, *, test):
    acc = _select(tables, "table4", test=test).set_index("imu")["correlation"]
    gyr = _select(tables, "table5", test=test).set_index("imu")["correlation"]
    common = acc.index.intersection(gyr.index)
    if common.empty:
        raise Undecidable("tables 4 and 5 share no IMU")
    higher = gyr[common] > acc[common]
    return Verdict(bool(higher.all()), f"{test.replace('_', ' ')}: angular velocity above acceleration for "
                   f"{int(higher.sum())} of {len(common)} IMUs (means {gyr[common].mean():.3f} vs "
                   f"{acc[common].mean():.3f})")


def _set_means(tables, name, **keys):
    frontal = _value(tables, name, "mean", set="frontal", **keys)
    lateral = _value(tables, name, "mean", set="lateral", **keys)
    return frontal, lateral


def _chk_sets_similar(tables, *, within):
    ok, parts = True, []
    for pair in paper.SEGMENT_PAIRS:
        frontal, lateral = _set_means(tables, "table7", segment_pair=pair)
        ok &= abs(lateral - frontal) <= within
        parts.append(f"{pair} lateral - frontal {lateral - frontal:+.4f}")
    return Verdict(bool(ok), ", ".join(parts))


def _chk_head_chest_lateral(tables, *, pair, p_below, marginal_below):
    frontal, lateral = _set_means(tables, "table7", segment_pair=pair)
    significant, p_text = _p_below(tables, "table7_p", p_below, segment_pair=pair)
    holds = lateral > frontal and lateral - frontal < marginal_below and significant
    return Verdict(bool(holds), f"lateral {lateral:.4f} vs frontal {frontal:.4f}, {p_text}")


def _chk_converges(tables, *, table):
    by_k = _means_by(tables[table], "k")
    if len(by_k) < 2:
        raise Undecidable(f"{table} has fewer than two numbers of repetitions")
    return Verdict(bool((np.diff(by_k.to_numpy()) < 0).all()),
                   "mean by k: " + ", ".join(f"{k}: {_f(v)}" for k, v in by_k.items()))


def _chk_max_below(tables, *, table, below, from_k=None):
    frame = tables[table]
    if from_k is not None:
        frame = frame[frame["k"] >= from_k]
        if frame.empty:
            raise Undecidable(f"{table} has no k >= {from_k}")
    top = frame.loc[frame["mean"].idxmax()]
    scope = f" for k >= {from_k}" if from_k is not None else ""
    return Verdict(bool(top["mean"] < below),
                   f"max{scope} {_f(top['mean'])} deg ({top['tex']} {top['segment']}, k = {top['k']})")


def _chk_lower_limbs_larger(tables, *, below):
    f10 = tables["figure10"]
    by_segment = _means_by(f10, "segment")
    upper, lower = by_segment.reindex(UPPER_BODY).dropna(), by_segment.reindex(LOWER_BODY).dropna()
    if upper.empty or lower.empty:
        raise Undecidable("figure10 lacks upper-body or lower-limb segments")
    holds = f10["mean"].max() < below and lower.min() > upper.max()
    return Verdict(bool(holds), f"max {_f(f10['mean'].max())}; segment means "
                   + ", ".join(f"{s} {_f(v)}" for s, v in pd.concat([upper, lower]).items()))


def _chk_highest(tables, *, upper, lower):
    by_segment = _means_by(tables["figure10"], "segment")
    up, low = by_segment.reindex(UPPER_BODY).dropna(), by_segment.reindex(LOWER_BODY).dropna()
    if up.empty or low.empty:
        raise Undecidable("figure10 lacks upper-body or lower-limb segments")
    return Verdict(bool(up.idxmax() == upper and low.idxmax() == lower),
                   f"highest upper body {up.idxmax()} ({_f(up.max())}), lower limbs {low.idxmax()} ({_f(low.max())})")


def _chk_t6_below_t5(tables, *, k, smaller, larger):
    ok, parts = True, []
    for segment in LOWER_BODY:
        a = _value(tables, "figure10", "mean", segment=segment, tex=smaller, k=k)
        b = _value(tables, "figure10", "mean", segment=segment, tex=larger, k=k)
        ok &= a < b
        parts.append(f"{segment} {larger} {_f(b)} / {smaller} {_f(a)}")
    return Verdict(bool(ok), f"k = {k}: " + ", ".join(parts))


def _chk_sets_and_p(tables, *, table, p_below):
    split, evidence = _sets_split(tables, table)
    significant, p_text = _all_p_below(tables, f"{table}_p", p_below)
    return Verdict(split and significant, f"{evidence}; {p_text}")


def _chk_thighs_t3_exception(tables, *, segment, tex, p_below):
    frontal = _value(tables, "table8_by_tex", "mean_angle_deg", segment=segment, tex=tex, set="frontal")
    lateral = _value(tables, "table8_by_tex", "mean_angle_deg", segment=segment, tex=tex, set="lateral")
    significant, p_text = _p_below(tables, "table8_by_tex_p", p_below, segment=segment, tex=tex)
    return Verdict(bool(frontal < lateral and significant),
                   f"{segment} in {tex}: frontal {frontal:.3f} vs lateral {lateral:.3f}, {p_text}")


def _chk_over_exactly(tables, *, over, tex, segment):
    t9 = tables["table9"]
    means = _values(t9, "table9", "mean")
    is_over = means > over
    expected = (t9["tex"] == tex) | (t9["segment"] == segment)
    if not expected.any():
        raise Undecidable(f"table9 has no {tex} or {segment} cell")
    cells = ", ".join(f"{r.tex} {r.segment} {r.mean:.2f}" for r in t9[is_over].itertuples())
    return Verdict(bool((is_over == expected).all()), f"cells over {over:g} deg: {cells or 'none'}")


def _chk_higher_than(tables):
    t11, t9 = _means_by(tables["table11"], "segment"), _means_by(tables["table9"], "segment")
    t8 = tables["table8"].groupby("segment")["mean_angle_deg"].max()
    missing = [s for s in paper.SEGMENTS if s not in t11.index or s not in t9.index or s not in t8.index]
    if missing:
        raise Undecidable(f"tables 8, 9, 11 do not all have {', '.join(missing)}")
    ok = all(t11[s] > t9[s] and t11[s] > t8[s] for s in paper.SEGMENTS)
    return Verdict(bool(ok), "Table 11 / 9 / 8 (larger set): " + ", ".join(
        f"{s} {_f(t11[s])} / {_f(t9[s])} / {_f(t8[s])}" for s in paper.SEGMENTS))


def _chk_cells(tables, *, where, relation, bound):
    """Every Table 11 cell at ``where`` is ``relation`` (">", "<", "<=") ``bound``.

    Each value ``where`` lists must be in the table (the pairs for each listed segment).
    """
    cells = _select(tables, "table11", **where)
    for column, value in where.items():
        listed = value if isinstance(value, tuple) else (value,)
        missing = [v for v in listed if v not in set(cells[column])]
        if column == "tex_pair" and "segment" in where:
            segments = where["segment"] if isinstance(where["segment"], tuple) else (where["segment"],)
            present = set(zip(cells["tex_pair"], cells["segment"]))
            missing = [f"{p} {s}" for s in segments for p in listed if (p, s) not in present]
        if missing:
            raise Undecidable(f"table11 has no cell for {', '.join(map(str, missing))}")
    values = _values(cells, "table11", "mean")
    compare = {">": values > bound, "<": values < bound, "<=": values <= bound}[relation]
    return Verdict(bool(compare.all()), ", ".join(f"{r.tex_pair} {r.segment} {r.mean:.2f}" for r in cells.itertuples()))


def _chk_waist_t1(tables, *, segment, larger, smaller):
    low = _value(tables, "table11", "mean", tex_pair=smaller, segment=segment)
    high = [_value(tables, "table11", "mean", tex_pair=p, segment=segment) for p in larger]
    return Verdict(bool(min(high) > low), f"{segment} " + ", ".join(
        f"{p} {_f(v)}" for p, v in (*zip(larger, high), (smaller, low))))


def _chk_all_but_one(tables, *, segment, below, exception):
    cells = _select(tables, "table11", segment=segment).set_index("tex_pair")["mean"]
    if exception not in cells.index or len(cells) < 2:
        raise Undecidable(f"table11 lacks the {segment} {exception} cell or the others")
    others = cells.drop(exception)
    holds = bool((others < below).all() and cells[exception] >= below)
    return Verdict(holds, f"{segment} " + ", ".join(f"{p} {_f(v)}" for p, v in cells.items()))


def _chk_between(tables, *, segment, pairs, low, high):
    cells = _select(tables, "table11", segment=segment, tex_pair=pairs).set_index("tex_pair")["mean"]
    missing = [p for p in pairs if p not in cells.index]
    if missing:
        raise Undecidable(f"table11 has no {segment} cell for {', '.join(missing)}")
    return Verdict(bool(cells.between(low, high).all()),
                   f"{segment} " + ", ".join(f"{p} {_f(v)}" for p, v in cells.items()))


def _chk_recommended_max(tables, *, segments, at_most):
    rows, worst = _recommended_cells(tables, segments)
    return Verdict(bool(worst <= at_most), f"max {_f(worst)}; " + _recommendation_evidence(rows))


def _chk_not_recommendable(tables, *, segment, tex):
    cells = _select(tables, "table11", segment=segment)
    cells = cells[cells["tex_pair"].str.split("-").map(lambda pair: tex in pair)]
    if cells.empty:
        raise Undecidable(f"table11 has no {segment} cell involving {tex}")
    beyond = [not _around_or_below(v, RECOMMENDED_LIMIT_DEG) for v in cells["mean"]]
    return Verdict(bool(all(beyond)),
                   f"{segment} " + ", ".join(f"{r.tex_pair} {_f(r.mean)}" for r in cells.itertuples())
                   + f" (the recommendation's limit: around or below {RECOMMENDED_LIMIT_DEG} deg)")


def _chk_recommendation(tables):
    rows, _ = _recommended_cells(tables, None)
    holds = all(r[f"around or below {RECOMMENDED_LIMIT_DEG} deg"] for r in rows)
    return Verdict(bool(holds), _recommendation_evidence(rows))


def _chk_projection(tables, *, angle_deg, cos_over, sin_around):
    angle = math.radians(angle_deg)
    holds = math.cos(angle) > cos_over and around(math.sin(angle), sin_around)
    return Verdict(holds, f"cos({angle_deg:g} deg) = {math.cos(angle):.4f}, sin = {math.sin(angle):.4f}")


def _chk_lowest_two(tables, *, lowest, over):
    by_segment = _means_by(tables["table3"], "segment")
    two = set(by_segment.nsmallest(2).index)
    between = pd.concat([_values(tables["table6"], "table6", "mean"), _values(tables["table7"], "table7", "mean")])
    holds = two == set(lowest) and bool((between > over).all())
    lowest_text = ", ".join(f"{s} {by_segment[s]:.4f}" for s in sorted(two))
    return Verdict(holds, f"two lowest Tap-averaged segments {lowest_text}; Tables 6-7 min {between.min():.3f}")


def _chk_sets_both(tables, *, names):
    results = [_sets_split(tables, name) for name in names]
    return Verdict(all(ok for ok, _ in results), "; ".join(f"{n}: {e}" for n, (_, e) in zip(names, results)))


def _chk_retest_bounds(tables, *, below, rest_below, tex, segment):
    t9 = tables["table9"]
    rest = t9[(t9["tex"] != tex) & (t9["segment"] != segment)]
    if rest.empty:
        raise Undecidable(f"table9 has no cell outside {tex} and {segment}")
    holds = t9["mean"].max() < below and rest["mean"].max() < rest_below
    return Verdict(bool(holds), f"max {t9['mean'].max():.3f}; outside {tex} and {segment} {rest['mean'].max():.3f}")


def _chk_natural(tables, *, natural, designed):
    ok, parts = True, []
    for segment in LOWER_BODY:
        cells = tables["table9"][tables["table9"]["segment"] == segment].set_index("tex")["mean"]
        nat, des = cells.reindex(natural).dropna(), cells.reindex(designed).dropna()
        if nat.empty or des.empty:
            raise Undecidable(f"table9 lacks a natural or a designed test for the {segment}")
        ok &= nat.max() < des.min()
        parts.append(f"{segment} {'/'.join(nat.index)} max {_f(nat.max(), 3)} vs {'/'.join(des.index)} min "
                     f"{_f(des.min(), 3)}")
    return Verdict(bool(ok), ", ".join(parts))


def _chk_close_to_5(tables, *, except_segment, except_cells, extreme_at_most):
    t11 = tables["table11"]
    excluded = (t11["segment"] == except_segment) | t11.set_index(["tex_pair", "segment"]).index.isin(except_cells)
    rest = t11[~excluded]
    if rest.empty:
        raise Undecidable("table11 has no cell outside the exceptions")
    holds = _around_or_below(rest["mean"].max(), RECOMMENDED_LIMIT_DEG) and t11["mean"].max() <= extreme_at_most
    return Verdict(bool(holds), f"max outside feet and T3 thighs {_f(rest['mean'].max())}; overall max "
                                f"{_f(t11['mean'].max())}")


def _chk_all_of(tables, *, ids):
    verdicts = [finding(i).evaluate(tables) for i in ids]
    undecided = [i for i, v in zip(ids, verdicts) if v.holds is None]
    if undecided:
        raise Undecidable("; ".join(f"{i}: {v.not_evaluated}" for i, v in zip(ids, verdicts) if v.holds is None))
    return Verdict(all(v.holds for v in verdicts), " | ".join(f"{i}: {v.holds}" for i, v in zip(ids, verdicts)))


# --------------------------------------------------------------------------------------
# The findings
# --------------------------------------------------------------------------------------


def _freeze(value):
    if isinstance(value, Mapping):
        return MappingProxyType({k: _freeze(v) for k, v in value.items()})
    if isinstance(value, list):
        return tuple(_freeze(v) for v in value)
    return value


@dataclass(frozen=True)
class Finding:
    """One of the paper's findings, with the check that decides it on a set of tables.

    Attributes
    ----------
    id
        Short stable identifier, e.g. ``"obj5_recommendation"``.
    objectives
        The objectives (1-5) the statement is about.
    section
        "3.1"-"3.5" (Results), "4" (Discussion) or "5" (Conclusions).
    text
        The statement, quoted from the paper (``R`` stands for the printed ``0_i R``,
        elisions are marked "...").
    source
        Where the paper supports it (table, figure, text).
    needs
        The tables (:data:`TABLES`) the check reads; empty for arithmetic in the text.
    check
        ``check(tables, **claim) -> Verdict``; raises :class:`Undecidable` when a cell it
        needs is absent.
    claim
        The numbers, tests and segments the sentence states (read-only mapping).
    note
        How the sentence is read, where the text and the tables disagree.
    """

    id: str
    objectives: tuple[int, ...]
    section: str
    text: str
    source: str
    needs: tuple[str, ...]
    check: Callable[..., Verdict]
    claim: Mapping[str, Any] = field(default_factory=dict)
    note: str = ""

    def __post_init__(self):
        object.__setattr__(self, "claim", _freeze(dict(self.claim)))

    @property
    def about_data(self) -> bool:
        """False for arithmetic stated in the text (no table involved)."""
        return bool(self.needs)

    def evaluate(self, tables: Mapping[str, pd.DataFrame | None]) -> Verdict:
        """The verdict on ``tables``.

        ``holds`` is None, with the reason, when a table, a column or a cell the check needs
        is missing.
        """
        for name in self.needs:
            frame = tables.get(name)
            if frame is None:
                return Verdict(None, "", f"needs {name} ({TABLES[name].description}), which is not available")
            missing = [c for c in TABLES[name].columns if c not in frame.columns]
            if missing:
                return Verdict(None, "", f"{name} lacks column(s) {', '.join(missing)}")
            if frame.empty:
                return Verdict(None, "", f"{name} is empty")
        try:
            verdict = self.check(tables, **self.claim)
        except Undecidable as reason:
            return Verdict(None, "", str(reason))
        return Verdict(bool(verdict.holds), verdict.evidence, "")


_F = Finding
_TABLE3_CELLS = "Figure 6; Table 3"

#: Every finding, in the paper's order.
FINDINGS: tuple[Finding, ...] = (
    # ---- Objective 1 (section 3.1) ----
    _F(id="obj1_high_correlation", objectives=(1,), section="3.1",
       text="under most circumstances, the correlation is high (over 0.95) between the two sensors placed "
            "on the frontal and lateral sides of the same body segment",
       source=_TABLE3_CELLS, needs=("table3",), check=_chk_share_over,
       claim={"over": 0.95, "more_than": 0.5},
       note="'most' = more than half of Table 3's (Tex-averaged) cells; 'over' strict (the paper: 29 of 36)"),
    _F(id="obj1_minimum_about_0_8", objectives=(1,), section="3.1",
       text="In some of the cases, however, the correlation is relative lower (less than or equal to 0.95) "
            "and the minimum is at around 0.8",
       source=_TABLE3_CELLS, needs=("table3",), check=_chk_minimum_around,
       claim={"some_at_most": 0.95, "minimum_around": "0.8"},
       note="some cell <= 0.95 and the minimum rounds to 0.8 (the paper: 0.803, T6 feet); Figure 6 has "
            "per-Tex values, Table 3 averages over Tex"),
    _F(id="obj1_tap_segment_not_tex", objectives=(1,), section="3.1",
       text="the correlation and averaged RMS difference are not related with Tex but highly related with "
            "Tap and body segment",
       source="Figure 6", needs=("figure6",), check=_chk_not_tex,
       claim={"table": "figure6", "unit": "segment", "with_unit": True},
       note="the SD of the per-Tex means across Tex (within Tap x segment) is smaller than across Tap "
            "(within Tex x segment) and across segments (within Tex x Tap); the paper prints Figure 6 "
            "only as a plot, so its own tables cannot decide this"),
    _F(id="obj1_head_highest", objectives=(1,), section="3.1",
       text="The head, which is the most rigid body segment in our experiment, achieves that highest "
            "correlation (all over 0.995, except 0.986 in T6)",
       source="Table 3", needs=("table3",), check=_chk_head_highest,
       claim={"segment": "head", "at_least": 0.995, "except_tap": "T6"},
       note="the head has the highest Tap-averaged mean and is >= 0.995 in every Tap but T6 (Table 3 "
            "prints T3 head as 0.995, so 'over' is read on the printed value as >= 0.995); it is not the "
            "highest in every Tap (T1: thighs 0.998, shanks and feet 0.999)"),
    _F(id="obj1_waist_and_fast_tests_lower", objectives=(1,), section="3.1",
       text="the correlation is relatively lower for segments prone to soft tissue artifacts for example the "
            "waist, or during the tests having fast movement for example sit-to-stand (T3) and walking (T6)",
       source=_TABLE3_CELLS, needs=("table3",), check=_chk_waist_fast_tests,
       claim={"segment": "waist", "fast": ["T3", "T6"], "slow": ["T1", "T4", "T5"]},
       note="the waist has the lowest Tap-averaged mean, and T3 and T6 lower segment-averaged means than "
            "T1, T4, T5; T2 is left out (its low mean is the waist sitting artefact, next finding; in the "
            "paper T2 averages 0.959, below T3 0.968)"),
    _F(id="obj1_waist_sitting", objectives=(1,), section="3.1",
       text="The waist in T2, T3, T4 is affected by the artifact of soft tissue underneath the lateral "
            "sensor when sitting on/onto a chair",
       source="Table 3", needs=("table3",), check=_chk_waist_sitting,
       claim={"segment": "waist", "sitting": ["T2", "T3", "T4"], "standing": ["T1", "T5"], "at_most": 0.95},
       note="waist in T2, T3, T4 <= 0.95 (the section's 'less than or equal to 0.95') and below the "
            "waist in T1, T5 (the paper: 0.841, 0.902, 0.950 vs 0.981, 0.969)"),
    _F(id="obj1_lower_limbs_t6", objectives=(1,), section="3.1",
       text="the lower limbs in T6 are affected by soft tissue artifacts because of muscle contraction under "
            "the sensors",
       source="Table 3", needs=("table3",), check=_chk_lower_limbs_tap,
       claim={"tap": "T6", "below": 0.95, "segments": list(LOWER_BODY)},
       note="thighs, shanks, feet in T6 are below 0.95 and T6 is their lowest Tap"),
    _F(id="obj1_box_around_one_edge", objectives=(1,), section="3.1",
       text="The results (Table 4) show high correlation between the frontal lateral sensor pairs, "
            "especially when rotation around one axis (correlation larger or equal to 0.998)",
       source="Table 4", needs=("table4",), check=_chk_box_edge,
       claim={"test": "around_one_edge", "at_least": 0.998}),
    _F(id="obj1_box_random_rotation", objectives=(1,), section="3.1",
       text="The lower acceleration correlation (around 0.97) in the random rotation is due to centrifugal "
            "acceleration",
       source="Table 4", needs=("table4",), check=_chk_box_random,
       claim={"test": "random_rotation", "versus": "around_one_edge", "mean_around": "0.97"},
       note="the random-rotation mean rounds to 0.97 and is below the around-one-edge mean (the paper: "
            "0.966, range 0.947-0.976)"),
    _F(id="obj1_box_gyro_higher", objectives=(1,), section="3.1",
       text="This can be seen from the high correlation on angular velocity in Table 5",
       source="Tables 4-5", needs=("table4", "table5"), check=_chk_box_gyro,
       claim={"test": "random_rotation"},
       note="read as: in random rotation the angular velocity correlation (Table 5) is above the "
            "acceleration correlation (Table 4) for every IMU; around one edge Table 5 is not uniformly "
            "higher (IMU5 0.996 vs 0.998)"),
    # ---- Objective 2 (section 3.2) ----
    _F(id="obj2_tap_segment_not_tex", objectives=(2,), section="3.2",
       text="correlation is related strongly with Tap and body segment but not with Tex",
       source="Figure 8; Table 6", needs=("figure8",), check=_chk_not_tex,
       claim={"table": "figure8", "unit": "segment_pair", "with_unit": False},
       note="the SD across Tex (within Tap x pair) is smaller than across Tap (within Tex x pair); the two "
            "pairs share no Tex or Tap (head-chest T1-T2, thighs-shanks T5), so the segment part cannot be "
            "separated; Figure 8 is a plot only"),
    _F(id="obj2_sets_similar", objectives=(2,), section="3.2",
       text="The results suggest that the two sets have similar performance on correlation.",
       source="Table 7", needs=("table7",), check=_chk_sets_similar,
       claim={"within": 0.005},
       note="the two sets' means differ by at most 0.005 for both pairs (the paper: 0.004 and 0.000)"),
    _F(id="obj2_head_chest_lateral_better", objectives=(2,), section="3.2",
       text="for head-chest body segment pair the Lateral Set is significantly better than the Frontal/back "
            "Set in the paired t-test, the difference in averaged correlation value is marginal",
       source="Table 7", needs=("table7", "table7_p"), check=_chk_head_chest_lateral,
       claim={"pair": "head-chest", "p_below": 0.01, "marginal_below": 0.01},
       note="lateral > frontal with p < 0.01 (Table 7's '** p < 0.01') and by less than 0.01 (the paper: "
            "0.970 vs 0.966)"),
    # ---- Objective 3 (section 3.3) ----
    _F(id="obj3_incremental_converges", objectives=(3,), section="3.3",
       text="the rotation matrix R is gradually converging to zero, and the change in R decreases as increase "
            "of the number of repetitions",
       source="Figure 9", needs=("figure9",), check=_chk_converges, claim={"table": "figure9"},
       note="the mean incremental angle (over Tex and segments) decreases strictly with k"),
    _F(id="obj3_incremental_max_2_5", objectives=(3,), section="3.3",
       text="The maximum of averaged error angle is less than 2.5° for all the Tex and body segments",
       source="Figure 9", needs=("figure9",), check=_chk_max_below, claim={"table": "figure9", "below": 2.5},
       note="every Tex x segment x k mean of Figure 9; Table 8's pooled means (max 1.280) are consistent"),
    _F(id="obj3_incremental_below_1_after_3", objectives=(3,), section="3.3",
       text="after including three repetitions the change caused by adding one more repetition in R is less "
            "than one degree",
       source="Figure 9; Discussion", needs=("figure9",), check=_chk_max_below,
       claim={"table": "figure9", "below": 1.0, "from_k": 3},
       note="every Figure 9 mean from 3 to 4 and 4 to 5 repetitions (k >= 3); the Discussion repeats it"),
    _F(id="obj3_to_last_lower_limbs_larger", objectives=(3,), section="3.3",
       text="the lower limbs (thighs, shanks and feet) showed relatively larger change compared with the "
            "upper body, although the maximum change for all segments is still less than 3 degrees",
       source="Figure 10", needs=("figure10",), check=_chk_lower_limbs_larger, claim={"below": 3.0},
       note="every lower-limb segment's mean (over Tex and k) above every upper-body one, and every "
            "Figure 10 mean below 3"),
    _F(id="obj3_to_last_waist_feet_highest", objectives=(3,), section="3.3",
       text="The waist and feet have the highest change within the upper body and the lower limbs, "
            "respectively.",
       source="Figure 10", needs=("figure10",), check=_chk_highest, claim={"upper": "waist", "lower": "foot"}),
    _F(id="obj3_t6_smaller_than_t5", objectives=(3,), section="3.3",
       text="for all the segments in lower limbs, T6 (7 m walking) has much smaller change compared with T5 "
            "(standing and swing legs), when increasing the number of repetitions from 1 to 5",
       source="Figure 10", needs=("figure10",), check=_chk_t6_below_t5,
       claim={"k": 1, "smaller": "T6", "larger": "T5"},
       note="the 'to last' angle from 1 to 5 repetitions (k = 1) is smaller in T6 than in T5 for thighs, "
            "shanks and feet ('much' is not quantified)"),
    _F(id="obj3_frontal_upper_lateral_lower", objectives=(3,), section="3.3",
       text="The results showed that the Frontal/back Set is better for the upper body, having higher "
            "correlation, while the Lateral Set is better for the lower limbs.",
       source="Table 8", needs=("table8", "table8_p"), check=_chk_sets_and_p,
       claim={"table": "table8", "p_below": 0.001},
       note="smaller angle for the frontal set on head, chest, waist and for the lateral set on thighs, "
            "shanks, feet, each with p < 0.001 (Table 8's '***'); Table 8 reports angles although the "
            "text says 'higher correlation'"),
    _F(id="obj3_thighs_t3_exception", objectives=(3,), section="3.3",
       text="The exceptions, however, are the thighs calibrated in T3 (chair standing), for which the "
            "Frontal/back Set is significantly better (p value less than 0.001) than the Lateral Set.",
       source="text only", needs=("table8_by_tex", "table8_by_tex_p"), check=_chk_thighs_t3_exception,
       claim={"segment": "thigh", "tex": "T3", "p_below": 0.001},
       note="needs the incremental angles per Tex, which the paper does not print (Table 8 pools all Tex, "
            "where the lateral thighs are better: 0.629 vs 0.734)"),
    # ---- Objective 4 (section 3.4) ----
    _F(id="obj4_t5_and_feet_over_1", objectives=(4,), section="3.4",
       text="we find that the T5 and the feet had averaged difference larger than 1 degree",
       source="Table 9", needs=("table9",), check=_chk_over_exactly,
       claim={"over": 1.0, "tex": "T5", "segment": "foot"},
       note="the cells over 1 degree are exactly those of T5 and of the feet"),
    _F(id="obj4_frontal_upper_lateral_lower", objectives=(4,), section="3.4",
       text="The Frontal/back Set is more reliable for the upper body, while the Lateral Set is more "
            "reliable for the lower body except the thighs in T3, see Table 10.",
       source="Table 10", needs=("table10", "table10_p"), check=_chk_sets_and_p,
       claim={"table": "table10", "p_below": 0.001},
       note="as for Table 8; the T3 thighs exception is not visible in Table 10, which pools all Tex"),
    # ---- Objective 5 (section 3.5) ----
    _F(id="obj5_higher_than_obj3_obj4", objectives=(5,), section="3.5",
       text="in general the error angles between R estimated from different Tex are higher than the ones we "
            "obtained in Objective 3 and Objective 4",
       source="Tables 8, 9, 11", needs=("table8", "table9", "table11"), check=_chk_higher_than,
       note="per segment, the mean of Table 11 exceeds the mean of Table 9 and the larger set of Table 8"),
    _F(id="obj5_head_chest_small", objectives=(5,), section="3.5",
       text="For the upper body, especially for the head and chest, the difference between the R generated "
            "from different tests are small.",
       source="Table 11", needs=("table11",), check=_chk_cells,
       claim={"where": {"segment": ["head", "chest"]}, "relation": "<", "bound": 5.0},
       note="'small' = below 5 degrees, Table 11's 'Grey background: angle larger than 5 degrees'"),
    _F(id="obj5_waist_t1", objectives=(5,), section="3.5",
       text="The waist shows slightly larger difference between T1 and T2 or T3, which is because T2 and T3 "
            "includes sitting while T1 is standing.",
       source="Table 11", needs=("table11",), check=_chk_waist_t1,
       claim={"segment": "waist", "larger": ["T1-T2", "T1-T3"], "smaller": "T2-T3"},
       note="waist T1-T2 and T1-T3 above T2-T3 (the paper: 4.67, 5.39 vs 3.05)"),
    _F(id="obj5_thighs_t3_over_10", objectives=(5,), section="3.5",
       text="the thighs bore large difference (over 10 degrees) between T3 and T5 or T6",
       source="Table 11", needs=("table11",), check=_chk_cells,
       claim={"where": {"segment": "thigh", "tex_pair": ["T3-T5", "T3-T6"]}, "relation": ">", "bound": 10.0}),
    _F(id="obj5_thighs_t5_t6_below_5", objectives=(5,), section="3.5",
       text="while the difference between T5 and T6 is relatively low (less than 5 degrees)",
       source="Table 11", needs=("table11",), check=_chk_cells,
       claim={"where": {"segment": "thigh", "tex_pair": "T5-T6"}, "relation": "<", "bound": 5.0}),
    _F(id="obj5_shanks_below_5_except_t5_t6", objectives=(5,), section="3.5",
       text="The shanks have better results, having all the differences lower than 5 degrees except between "
            "T5 and T6.",
       source="Table 11", needs=("table11",), check=_chk_all_but_one,
       claim={"segment": "shank", "below": 5.0, "exception": "T5-T6"},
       note="every other shank pair below 5, T5-T6 not (the paper: 5.12)"),
    _F(id="obj5_feet_8_to_10", objectives=(5,), section="3.5",
       text="The feet, however, has the differences are ranging from 8 to 10 degrees for all the test pairs "
            "(T4-T5, T4-T6, T5-T6)",
       source="Table 11", needs=("table11",), check=_chk_between,
       claim={"segment": "foot", "pairs": ["T4-T5", "T4-T6", "T5-T6"], "low": 8.0, "high": 10.0}),
    _F(id="obj5_feet_over_8_5", objectives=(5,), section="3.5",
       text="for feet, the error angles are in average larger than 8.5 degree between all the pairs of T4, "
            "T5 and T6",
       source="Table 11", needs=("table11",), check=_chk_cells,
       claim={"where": {"segment": "foot", "tex_pair": ["T4-T5", "T4-T6", "T5-T6"]}, "relation": ">",
              "bound": 8.5}),
    _F(id="obj5_t3_upper_max_5_39", objectives=(5,), section="3.5",
       text="For upper body (head, chest, waist), T3 can be competitive with T1 and T2, with the averaged "
            "error angle in maximum 5.39 degree.",
       source="Table 11", needs=("table11",), check=_chk_recommended_max,
       claim={"segments": list(UPPER_BODY), "at_most": 5.39},
       note="the recommendation's upper-body cells (T1-T3, T2-T3) are at most 5.39"),
    _F(id="obj5_t6_lower_max_5_12", objectives=(5,), section="3.5",
       text="For thighs and shanks, T6 can be competitive with T4 and T5, with the averaged error angle in "
            "maximum lower than 5.12 degree.",
       source="Table 11", needs=("table11",), check=_chk_recommended_max,
       claim={"segments": ["thigh", "shank"], "at_most": 5.12},
       note="the recommendation's thigh and shank cells (T4-T6, T5-T6; T4 cannot reset the thighs) are at "
            "most 5.12: the maximum is printed 5.12 (T5-T6 shanks), so 'in maximum lower than' is read on "
            "the printed value as <="),
    _F(id="obj5_t3_thighs_not_desirable", objectives=(5,), section="3.5",
       text="However, it seems to be not desirable to use T3 for thighs' anatomical calibration.",
       source="Table 11", needs=("table11",), check=_chk_not_recommendable,
       claim={"segment": "thigh", "tex": "T3"},
       note="every thigh cell involving T3 fails the recommendation's limit (around or below 5 deg); the "
            "paper: 13.66, 10.24"),
    _F(id="obj5_recommendation", objectives=(5,), section="3.5",
       text="we recommend to use StS test (T3) for anatomical calibration of head, chest and waist, and use "
            "walking test (T6) for anatomical calibration of thighs and shanks. In such cases, the error "
            "angle would be around and less than 5 degrees in average compared with the tests designed for "
            "anatomical calibration.",
       source="Table 11", needs=("table11",), check=_chk_recommendation,
       note="per segment, the worst Table 11 cell of the recommended test against the designed tests "
            "(RECOMMENDED_TEX, DESIGNED_TEX: T1-T3, T2-T3 for the upper body; T4-T6, T5-T6 for thighs and "
            "shanks, not T3-T6) is around or below 5 deg (< 5.5); the paper: max 5.39; no foot "
            "recommendation"),
    _F(id="obj5_projection_example", objectives=(5,), section="3.5",
       text="the error angle between the sagittal plane and the estimated x0-z0 plane is 15 degree ... over "
            "97% (cos(15°)) of the motion amplitude on sagittal plane will still remain on the estimated x0-z0 "
            "plane ... at maximum about 26% (sin(15°)) of the predominant movements on sagittal plane is "
            "projected to the estimated y0-z0 plane",
       source="text (arithmetic)", needs=(), check=_chk_projection,
       claim={"angle_deg": 15.0, "cos_over": 0.97, "sin_around": "0.26"},
       note="arithmetic of the text, no table: cos(15°) = 0.966 is about 97% but not 'over 97%', so the "
            "sentence does not hold as written; sin(15°) = 0.259 is about 26%"),
    # ---- Discussion (section 4) ----
    _F(id="disc_correlation_high_except_waist_feet", objectives=(1, 2), section="4",
       text="the correlations are overall high between sensors on different sides of the same body segment, "
            "and between the sensors on the different body segments when they are moving together, except "
            "for the waist and the feet",
       source="Tables 3, 6, 7", needs=("table3", "table6", "table7"), check=_chk_lowest_two,
       claim={"lowest": ["waist", "foot"], "over": 0.95},
       note="waist and feet have the two lowest Tap-averaged means of Table 3 (the paper: feet 0.9628 vs "
            "thighs 0.9633, a near tie) and every Table 6-7 mean is over 0.95 (Objective 1's 'high')"),
    _F(id="disc_frontal_upper_lateral_lower", objectives=(2, 3, 4, 5), section="4",
       text="Concerning the sensor placement on different sides of the same body segment, we find (Objective "
            "2 to Objective 5) that in general the Frontal/back Set is better for the upper body, while the "
            "Lateral Set is better for the lower body.",
       source="Tables 8, 10", needs=("table8", "table10"), check=_chk_sets_both,
       claim={"names": ["table8", "table10"]},
       note="the split of Tables 8 and 10 (no p); in Table 7 (Objective 2) the Lateral Set is the better one "
            "for head-chest (0.970 vs 0.966, p < 0.01) and the sets tie for thighs-shanks, which 'in "
            "general' is taken to allow"),
    _F(id="disc_obj4_below_2_1", objectives=(4,), section="4",
       text="the averaged difference between the matrices generated from different combinations of three "
            "repetitions are less than 2.1 degrees and even less than 1 degree excluding T5 and both feet "
            "(Objective 4)",
       source="Table 9", needs=("table9",), check=_chk_retest_bounds,
       claim={"below": 2.1, "rest_below": 1.0, "tex": "T5", "segment": "foot"},
       note="the paper's maximum is 1.635 (T5 feet)"),
    _F(id="disc_natural_motions_fewer_repetitions", objectives=(3, 4), section="4",
       text="in more natural movements, such as sit-to-stand (T3) and walking (T6), while the distribution of "
            "the accelerations is not a single neat plane, the repeatability of these motions are high. "
            "Therefore, fewer repetitions are needed to stabilize the alignment matrix compared with less "
            "disperse but more unnatural motions, such as lifting shank in T4 and swinging leg in T5.",
       source="Figures 9-10; Table 9", needs=("table9",), check=_chk_natural,
       claim={"natural": ["T3", "T6"], "designed": ["T4", "T5"]},
       note="for thighs, shanks and feet every T3/T6 value of Table 9 is below every T4/T5 value"),
    _F(id="disc_obj5_close_to_5", objectives=(5,), section="4",
       text="From Objective 5 we know that this difference is close to or less than 5 degree, in exception of "
            "the ones related with feet or T3 thighs. Including them, in the extreme case the difference "
            "between matrices can be in average as large as 15 degrees.",
       source="Table 11", needs=("table11",), check=_chk_close_to_5,
       claim={"except_segment": "foot", "except_cells": [("T3-T5", "thigh"), ("T3-T6", "thigh")],
              "extreme_at_most": 15.0},
       note="every Table 11 cell but feet and T3 thighs around or below 5 (< 5.5), and none above 15; the "
            "paper's largest cell is 13.66 (T3-T5 thighs), so 'as large as 15' is read as an upper bound"),
    # ---- Conclusions (section 5) ----
    _F(id="concl_motion_tests_similar_except_feet", objectives=(5,), section="5",
       text="the anatomical calibrations performed with motion tests (StS and walking) are similar to the "
            "ones obtained with movements specifically designed for upper and lower body anatomical "
            "calibration respectively, except for feet",
       source="Table 11", needs=("table11",), check=_chk_all_of,
       claim={"ids": ["obj5_recommendation", "obj5_feet_over_8_5"]},
       note="obj5_recommendation and obj5_feet_over_8_5 both hold"),
)

_BY_ID: Mapping[str, Finding] = MappingProxyType({f.id: f for f in FINDINGS})
if len(_BY_ID) != len(FINDINGS):
    raise ValueError("duplicate finding ids")
for _finding in FINDINGS:
    for _name in _finding.needs:
        if _name not in TABLES:
            raise ValueError(f"{_finding.id} needs the unknown table {_name}")


def finding(finding_id: str) -> Finding:
    """The finding with id ``finding_id`` (:class:`KeyError` if none)."""
    return _BY_ID[finding_id]


def findings() -> pd.DataFrame:
    """The findings as a table: id, objectives, section, text, source, needs, claim, note."""
    return pd.DataFrame(
        [{"id": f.id, "objectives": f.objectives, "section": f.section, "text": f.text, "source": f.source,
          "needs": f.needs, "claim": dict(f.claim), "note": f.note} for f in FINDINGS],
        columns=["id", "objectives", "section", "text", "source", "needs", "claim", "note"],
    )


def evaluate(tables: Mapping[str, pd.DataFrame | None], *, arithmetic: bool = True) -> pd.DataFrame:
    """Every finding's verdict on ``tables`` (names as in :data:`TABLES`).

    Parameters
    ----------
    tables
        The tables; a name that is absent or None makes the findings that need it
        undecided, with the reason.
    arithmetic
        Also evaluate the findings that are arithmetic of the text (no table); False for a
        reproduction, where they say nothing about the data.

    Returns
    -------
    pandas.DataFrame
        id, objectives, section, text, holds (True, False or None), evidence (the deciding
        numbers) and not_evaluated (why holds is None, else "").
    """
    rows = []
    for f in FINDINGS:
        if f.about_data or arithmetic:
            verdict = f.evaluate(tables)
        else:
            verdict = Verdict(None, "", "arithmetic in the paper's text, not a property of the data")
        rows.append({"id": f.id, "objectives": f.objectives, "section": f.section, "text": f.text,
                     "holds": verdict.holds, "evidence": verdict.evidence, "not_evaluated": verdict.not_evaluated})
    frame = pd.DataFrame(rows, columns=["id", "objectives", "section", "text", "holds", "evidence", "not_evaluated"])
    frame["holds"] = frame["holds"].astype(object)
    return frame
