"""The OLS ANOVA of Objective 1 against sums of squares computed by hand."""

import numpy as np
import pandas as pd
import pytest
from scipy import stats as sps

from analysis.study.stats import ols_anova

# a balanced 2 x 3 design, two replicates per cell
BALANCED = pd.DataFrame({
    "a": ["p"] * 6 + ["q"] * 6,
    "b": ["u", "u", "v", "v", "w", "w"] * 2,
    "y": [1.0, 3.0, 4.0, 6.0, 2.0, 2.0,
          5.0, 7.0, 6.0, 8.0, 9.0, 13.0],
})


def _hand_anova(frame):
    """Two-way ANOVA with interaction from the textbook formulas of a balanced design."""
    grand = frame.y.mean()
    mean_a = frame.groupby("a").y.mean()
    mean_b = frame.groupby("b").y.mean()
    mean_ab = frame.groupby(["a", "b"]).y.mean()
    n_a, n_b = len(mean_a), len(mean_b)
    n = len(frame) // (n_a * n_b)
    ss_a = n_b * n * ((mean_a - grand) ** 2).sum()
    ss_b = n_a * n * ((mean_b - grand) ** 2).sum()
    ss_ab = n * sum((mean_ab[(i, j)] - mean_a[i] - mean_b[j] + grand) ** 2 for i in mean_a.index for j in mean_b.index)
    ss_e = sum((y - mean_ab[(i, j)]) ** 2 for i, j, y in frame[["a", "b", "y"]].itertuples(index=False))
    df = {"C(a)": n_a - 1, "C(b)": n_b - 1, "C(a):C(b)": (n_a - 1) * (n_b - 1), "Residual": n_a * n_b * (n - 1)}
    ss = {"C(a)": ss_a, "C(b)": ss_b, "C(a):C(b)": ss_ab, "Residual": ss_e}
    return ss, df


def test_balanced_two_way_anova_matches_the_textbook_formulas():
    table = ols_anova(BALANCED, "y ~ C(a) * C(b)")
    ss, df = _hand_anova(BALANCED)
    # by hand: grand mean 5.5; SS_A = 6 (3.0 - 5.5)^2 + 6 (8.0 - 5.5)^2 = 75
    assert ss["C(a)"] == pytest.approx(75.0)
    assert list(table.index) == ["C(a)", "C(b)", "C(a):C(b)", "Residual"]
    mse = ss["Residual"] / df["Residual"]
    for term in ("C(a)", "C(b)", "C(a):C(b)"):
        assert table.loc[term, "sum_sq"] == pytest.approx(ss[term], rel=1e-10)
        assert table.loc[term, "df"] == df[term]
        f_value = ss[term] / df[term] / mse
        assert table.loc[term, "F"] == pytest.approx(f_value, rel=1e-10)
        assert table.loc[term, "PR(>F)"] == pytest.approx(sps.f.sf(f_value, df[term], df["Residual"]), rel=1e-8)
    assert table.loc["Residual", "sum_sq"] == pytest.approx(ss["Residual"], rel=1e-10)
    # balanced: the sums of squares add up to the total, eta_sq = SS_term / SS_total
    total = ((BALANCED.y - BALANCED.y.mean()) ** 2).sum()
    np.testing.assert_allclose(table["eta_sq"], [ss[t] / total for t in table.index], rtol=1e-10)
    assert table["eta_sq"].sum() == pytest.approx(1.0)


def _rss(frame, columns):
    """Residual sum of squares of y on an intercept and the dummies of ``columns``."""
    parts = [np.ones((len(frame), 1))]
    for column in columns:
        parts.append(pd.get_dummies(frame[column], drop_first=True).to_numpy(float))
    design = np.hstack(parts)
    coefficients, *_ = np.linalg.lstsq(design, frame.y.to_numpy(float), rcond=None)
    residual = frame.y.to_numpy(float) - design @ coefficients
    return float(residual @ residual)


def test_type_two_sums_of_squares_in_an_unbalanced_design():
    """Type II: each main effect after the other (not in formula order, as type I would)."""
    frame = BALANCED.drop(index=[0, 2, 3]).reset_index(drop=True)  # unequal cell counts
    table = ols_anova(frame, "y ~ C(a) + C(b)")
    full = _rss(frame, ["a", "b"])
    assert table.loc["C(a)", "sum_sq"] == pytest.approx(_rss(frame, ["b"]) - full, rel=1e-10)
    assert table.loc["C(b)", "sum_sq"] == pytest.approx(_rss(frame, ["a"]) - full, rel=1e-10)
    assert table.loc["Residual", "sum_sq"] == pytest.approx(full, rel=1e-10)
    type_one_a = _rss(frame, []) - _rss(frame, ["a"])
    assert abs(table.loc["C(a)", "sum_sq"] - type_one_a) > 1.0  # the design is unbalanced enough to tell
    assert table["eta_sq"].sum() == pytest.approx(1.0)
    assert table.loc["C(a)", "eta_sq"] == pytest.approx(table.loc["C(a)", "sum_sq"] / table["sum_sq"].sum())


def test_rows_with_a_missing_response_are_dropped():
    with_missing = pd.concat([BALANCED, pd.DataFrame({"a": ["p"], "b": ["u"], "y": [np.nan]})], ignore_index=True)
    pd.testing.assert_frame_equal(ols_anova(with_missing, "y ~ C(a) * C(b)"), ols_anova(BALANCED, "y ~ C(a) * C(b)"))
