"""Statistics and table formatting: mean ± SD, paired t-tests, OLS ANOVA, Markdown.

Standard deviations are sample SDs (``ddof=1``), as is usual for a mean ± SD table.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
from scipy import stats as sps
from statsmodels.formula.api import ols
from statsmodels.stats.anova import anova_lm


def mean_sd(values) -> tuple[float, float, int]:
    """Mean, sample SD (NaN for one value) and count of the finite values."""
    array = np.asarray(values, dtype=float)
    array = array[np.isfinite(array)]
    if array.size == 0:
        return float("nan"), float("nan"), 0
    sd = float(array.std(ddof=1)) if array.size > 1 else float("nan")
    return float(array.mean()), sd, int(array.size)


def format_mean_sd(mean: float, sd: float, decimals: int = 3) -> str:
    """``"0.997 ± 0.002"`` (the paper's style); empty for a missing cell."""
    if not np.isfinite(mean):
        return ""
    if not np.isfinite(sd):
        return f"{mean:.{decimals}f}"
    return f"{mean:.{decimals}f} ± {sd:.{decimals}f}"


def summarise(frame: pd.DataFrame, by: Sequence[str], value: str, decimals: int = 3) -> pd.DataFrame:
    """Mean, SD, n and the formatted ``mean ± sd`` of ``value`` per group of ``by`` (sorted)."""
    rows = []
    for key, group in frame.groupby(list(by), sort=True, dropna=False):
        key = key if isinstance(key, tuple) else (key,)
        mean, sd, n = mean_sd(group[value])
        rows.append({**dict(zip(by, key)), "mean": mean, "sd": sd, "n": n,
                     "formatted": format_mean_sd(mean, sd, decimals)})
    return pd.DataFrame(rows, columns=[*by, "mean", "sd", "n", "formatted"])


def significance_label(p_value: float) -> str:
    """The paper's notation: ``***`` p < 0.001, ``**`` p < 0.01, ``*`` p < 0.05, else the value."""
    if not np.isfinite(p_value):
        return ""
    if p_value < 0.001:
        return "***"
    if p_value < 0.01:
        return "**"
    if p_value < 0.05:
        return "*"
    return f"{p_value:.3f}"


def paired_t_test(frame: pd.DataFrame, *, pair_on: Sequence[str], condition: str, value: str,
                  first: str, second: str) -> dict:
    """Paired t-test of ``value`` between two conditions, pairing rows equal on ``pair_on``.

    Returns
    -------
    dict
        ``n`` pairs, the means of each condition, ``t``, ``p_value`` (two-sided,
        ``scipy.stats.ttest_rel``) and its ``label``.
    """
    wide = frame.pivot_table(index=list(pair_on), columns=condition, values=value, aggfunc="mean")
    if first not in wide or second not in wide:
        return {"n": 0, f"mean_{first}": np.nan, f"mean_{second}": np.nan, "t": np.nan, "p_value": np.nan,
                "label": ""}
    wide = wide[[first, second]].dropna()
    if len(wide) < 2:
        t, p = np.nan, np.nan
    else:
        result = sps.ttest_rel(wide[first], wide[second])
        t, p = float(result.statistic), float(result.pvalue)
    return {"n": int(len(wide)), f"mean_{first}": float(wide[first].mean()) if len(wide) else np.nan,
            f"mean_{second}": float(wide[second].mean()) if len(wide) else np.nan,
            "t": t, "p_value": p, "label": significance_label(p)}


def ols_anova(frame: pd.DataFrame, formula: str, *, typ: int = 2) -> pd.DataFrame:
    """ANOVA table of an ordinary least-squares fit, with each term's share of the sums of squares.

    Parameters
    ----------
    frame
        The data; rows with a missing value in a variable of the formula are dropped
        (patsy's default).
    formula
        A patsy formula, e.g. ``"r ~ C(tex) + C(tap) * C(segment)"``.
    typ
        The type of the sums of squares (``statsmodels.stats.anova.anova_lm``): 2 (the
        default) tests each term after every other term that does not contain it.

    Returns
    -------
    pandas.DataFrame
        One row per term and ``Residual``: ``sum_sq``, ``df``, ``F``, ``PR(>F)`` (from
        ``anova_lm``) and ``eta_sq``, each row's ``sum_sq`` divided by the sum of the
        column (Residual included).  In a balanced design the sums of squares add up to the
        total sum of squares, so ``eta_sq`` is the classical ``SS_term / SS_total``.
    """
    table = anova_lm(ols(formula, data=frame).fit(), typ=typ)
    table["eta_sq"] = table["sum_sq"] / table["sum_sq"].sum()
    return table


def to_markdown(frame: pd.DataFrame, *, index: bool = False) -> str:
    """A GitHub-flavoured Markdown table (no third-party dependency)."""
    table = frame.reset_index() if index else frame
    header = [str(c) for c in table.columns]

    def cell(value) -> str:
        if isinstance(value, float):
            return "" if not np.isfinite(value) else f"{value:.6g}"
        return str(value).replace("|", "\\|")

    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |"]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in table.itertuples(index=False)]
    return "\n".join(lines) + "\n"
