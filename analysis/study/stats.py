"""Statistics and table formatting: mean ± SD, paired t-tests, mixed models, Markdown.

Standard deviations are sample SDs (``ddof=1``), as is usual for a mean ± SD table.

The mixed model of every set comparison (:func:`mixed_model_effect`), written once here.
The paper's paired t-tests pair every combination of test, repetition and subset of five
subjects, so their thousands of "pairs" are not independent.  The mixed model keeps the
design.  Both conditions are measured on the same *unit* (the rows equal on ``pair_on``: a
recording, or a subset of repetitions, seen by both sensor sets at once), so a unit's own
level cancels in its difference ``d = y_first - y_second`` (averaged over rows equal on
``pair_on``, as in the t-test), and the model is the random-intercept model of the
differences::

    d_u = effect + w_s + sum_n v_{s, n} + e_u

``w_s`` is the subject's own effect (random intercept, grouped by ``subject``), ``v_{s, n}``
a variance component for every level within the subject (``nested``, each a column or a
tuple of columns of ``pair_on``, nested or crossed: ``side`` is the site, ``(side, tex)`` the
calibration from one test, ``(side, tap, repetition)`` the recording), ``e_u`` the unit's
residual.  The factors crossed with the condition (Tex, Tap, subset size) need no term:
their main effects cancel in ``d``, and ``effect`` is the condition's effect averaged over
them.  Fitted by REML (``statsmodels`` ``MixedLM``, the differences standardised for the
optimiser and scaled back, the converged fit of highest likelihood over several optimisers
kept); the effect's SE is the generalised-least-squares one at the fitted variances (as
lme4's ``vcov``), which stays defined when a variance is estimated at zero.  The effect's
information comes from the subjects, so its 95 % confidence interval and p value use the
Student t distribution with ``n_subjects - 1`` degrees of freedom (the containment rule).  With one
unit per subject this is the paired t-test itself; in a balanced design the effect is the
mean of the subjects' mean differences and its SE their SD over ``sqrt(n_subjects)`` (both
tested in ``tests/study/test_stats.py``).  Warnings of the fit are caught and reported in a
``warnings`` column, never printed.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np
import pandas as pd
from scipy import stats as sps
from statsmodels.regression.mixed_linear_model import MixedLM

from analysis.errors import InputError

#: Significance level of every "significant" judgement (the paper's p < 0.05).
ALPHA = 0.05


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

    Rows equal on ``pair_on`` and ``condition`` are averaged first; pairs missing either
    condition are dropped.

    Returns
    -------
    dict
        ``n`` pairs, the means of each condition, ``mean_difference`` (first - second) with
        its 95 % confidence interval ``ci_low``, ``ci_high``, ``df`` (``n - 1``), ``t``,
        ``p_value`` (two-sided, ``scipy.stats.ttest_rel``) and its ``label``.
    """
    _require_columns(frame, [*pair_on, condition, value], "paired_t_test")
    wide = frame.pivot_table(index=list(pair_on), columns=condition, values=value, aggfunc="mean")
    empty = {"n": 0, f"mean_{first}": np.nan, f"mean_{second}": np.nan, "mean_difference": np.nan,
             "ci_low": np.nan, "ci_high": np.nan, "df": np.nan, "t": np.nan, "p_value": np.nan, "label": ""}
    if first not in wide or second not in wide:
        return empty
    wide = wide[[first, second]].dropna()
    n = int(len(wide))
    if n == 0:
        return empty
    difference = (wide[first] - wide[second]).to_numpy(float)
    t, p, low, high = np.nan, np.nan, np.nan, np.nan
    if n >= 2:
        result = sps.ttest_rel(wide[first], wide[second])
        t, p = float(result.statistic), float(result.pvalue)
        interval = result.confidence_interval(1.0 - ALPHA)
        low, high = float(interval.low), float(interval.high)
    return {"n": n, f"mean_{first}": float(wide[first].mean()), f"mean_{second}": float(wide[second].mean()),
            "mean_difference": float(difference.mean()), "ci_low": low, "ci_high": high,
            "df": float(n - 1) if n >= 2 else np.nan, "t": t, "p_value": p, "label": significance_label(p)}


def _require_columns(frame: pd.DataFrame, columns: Sequence[str], where: str) -> None:
    missing = [c for c in dict.fromkeys(columns) if c not in frame.columns]
    if missing:
        raise InputError(f"{where}: the frame has no column(s) {missing} (columns: {list(frame.columns)})")


def _nested_columns(nested) -> list[tuple[str, ...]]:
    """Each nested item as a tuple of column names (a single name becomes a 1-tuple)."""
    return [(item,) if isinstance(item, str) else tuple(item) for item in nested]


def _fit(formula: str, data: pd.DataFrame, vc: dict) -> tuple:
    """REML fit of ``MixedLM`` grouped by ``_g``; every warning caught and returned as text.

    The response ``_y`` is standardised before the fit (the optimiser fails on responses of
    scale 1e-3 such as differences of correlations) and scaled back by the caller; the model
    is equivariant, so this changes nothing but the optimiser's path.

    Every optimiser of :data:`_OPTIMISERS` is tried; the converged fit of highest REML
    log-likelihood is kept.

    Returns
    -------
    tuple
        The fit, the scale of the response, and the optimiser with the caught warnings of
        its fit as one string.
    """
    scale = float(data["_y"].std(ddof=0)) or 1.0
    scaled = data.assign(_y=(data["_y"] - data["_y"].mean()) / scale)
    model = MixedLM.from_formula(formula, scaled, groups="_g", re_formula="1", vc_formula=vc or None)
    best = None
    for method in _OPTIMISERS:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                result = model.fit(reml=True, method=[method])
            except (np.linalg.LinAlgError, ValueError):
                continue
        messages = sorted({f"{w.category.__name__}: {str(w.message).splitlines()[0]}" for w in caught})
        rank = (bool(result.converged), float(result.llf))
        if best is None or rank > best[0]:
            best = (rank, result, f"{method}" + (": " + "; ".join(messages) if messages else ""))
    if best is None:
        raise InputError(f"the mixed model {formula!r} could not be fitted by any of {_OPTIMISERS}")
    return best[1], scale, best[2]


#: The optimisers tried for every mixed model; the converged fit of highest REML likelihood is kept
#: (each alone stops short of the optimum on some of the study's comparisons).
_OPTIMISERS = ("bfgs", "lbfgs", "powell", "nm")


def _intercept_se(data: pd.DataFrame, columns_of: dict[str, str], fit) -> float:
    """SE of the intercept by generalised least squares at the fitted variances (as lme4's ``vcov``).

    ``Var = 1 / sum_s 1' V_s^-1 1`` with ``V_s = s_w^2 J + sum_n s_n^2 Z_n Z_n' + s_e^2 I`` the
    covariance of subject ``s``'s units; unlike the inverse Hessian of all parameters it stays
    defined when a variance sits on the boundary (zero).  In the standardised units of the fit.
    """
    variances = dict(zip(fit.model.exog_vc.names, np.asarray(fit.vcomp, dtype=float)))
    subject_var, residual_var = float(fit.cov_re.iloc[0, 0]), float(fit.scale)
    information = 0.0
    for _, units in data.groupby("_g", sort=True):  # one block per subject (a handful)
        covariance = np.full((len(units), len(units)), subject_var) + residual_var * np.eye(len(units))
        for name, column in columns_of.items():
            label = units[column].to_numpy()
            covariance += variances[name] * (label[:, None] == label[None, :])
        ones = np.ones(len(units))
        information += float(ones @ np.linalg.solve(covariance, ones))
    return float(np.sqrt(1.0 / information))


def mixed_model_effect(frame: pd.DataFrame, *, pair_on: Sequence[str], condition: str, value: str,
                       first: str, second: str, subject: str = "subject_id", nested: Sequence = ()) -> dict:
    """Effect of ``condition`` (first - second) on ``value`` in the mixed model of this module.

    Parameters
    ----------
    frame
        One row per observation.
    pair_on
        The columns identifying a unit measured in both conditions (as for
        :func:`paired_t_test`); must contain ``subject`` and every nested column.
    condition, value, first, second
        The two conditions compared and the response (e.g. ``"set"``, ``"angle_deg"``,
        ``"frontal"``, ``"lateral"``).
    subject
        The grouping column (the subject's random effect).
    nested
        Variance components within the subject, nested or crossed: each a column or a tuple
        of columns of ``pair_on`` (e.g. ``"side"``, ``("side", "tex")``,
        ``("side", "tap", "repetition")``).

    Returns
    -------
    dict
        ``n_subjects``, ``n_units``, ``effect`` (first - second), ``se``, ``df``
        (``n_subjects - 1``), ``ci_low``, ``ci_high`` (95 %), ``t``, ``p_value``, ``label``,
        ``sd_subject`` (SD of the subjects' own effects ``w``), ``sd_residual``,
        ``components`` (the random effects fitted: a level that does not split the subject,
        such as ``side`` on a midline segment, or that is the unit itself is confounded and
        left out), ``converged`` and ``warnings`` (the fit's caught warnings;
        empty when none).

    Raises
    ------
    InputError
        When a named column is missing, ``subject`` or a nested column is not in
        ``pair_on``, or ``first == second``.
    """
    nested_columns = _nested_columns(nested)
    _require_columns(frame, [*pair_on, condition, value], "mixed_model_effect")
    outside = [c for c in [subject, *(c for cols in nested_columns for c in cols)] if c not in pair_on]
    if outside:
        raise InputError(f"mixed_model_effect: subject and nested columns must be in pair_on, {outside} are not")
    if first == second:
        raise InputError(f"mixed_model_effect: first and second are both {first!r}")
    result = {"n_subjects": 0, "n_units": 0, "effect": np.nan, "se": np.nan, "df": np.nan, "ci_low": np.nan,
              "ci_high": np.nan, "t": np.nan, "p_value": np.nan, "label": "", "sd_subject": np.nan,
              "sd_residual": np.nan, "components": "", "converged": False, "warnings": ""}
    wide = frame.pivot_table(index=list(pair_on), columns=condition, values=value, aggfunc="mean")
    if first not in wide or second not in wide:
        result["warnings"] = f"no unit with both {first!r} and {second!r}: not fitted"
        return result
    wide = wide[[first, second]].dropna().reset_index()
    data = pd.DataFrame({"_y": (wide[first] - wide[second]).to_numpy(float),
                         "_g": wide[subject].astype(str).to_numpy()})
    vc, used, columns_of = {}, [], {}
    n_subjects = int(data["_g"].nunique())
    for i, columns in enumerate(nested_columns):
        label = wide[list(columns)].astype(str).agg("|".join, axis=1).to_numpy()
        levels = (data["_g"] + "/" + label).nunique()
        # a level that does not split the subject (one side per subject) or that is the unit
        # itself is confounded with the subject or with the residual: left out
        if levels == n_subjects or levels == len(data):
            continue
        data[f"_n{i}"] = label
        vc[":".join(columns)] = f"0 + C(_n{i})"
        used.append(":".join(columns))
        columns_of[":".join(columns)] = f"_n{i}"
    result.update(n_subjects=n_subjects, n_units=int(len(data)), components=", ".join([subject, *used]))
    if n_subjects < 2:
        result["warnings"] = f"fewer than 2 subjects with both {first!r} and {second!r}: not fitted"
        return result
    fit, scale, messages = _fit("_y ~ 1", data, vc)
    mean = float(data["_y"].mean())
    effect, se = mean + scale * float(fit.fe_params["Intercept"]), scale * _intercept_se(data, columns_of, fit)
    df = n_subjects - 1
    t = effect / se if se > 0 else np.nan
    p = float(2.0 * sps.t.sf(abs(t), df)) if np.isfinite(t) else np.nan
    half = float(sps.t.ppf(1.0 - ALPHA / 2.0, df)) * se
    result.update(effect=effect, se=se, df=float(df), ci_low=effect - half, ci_high=effect + half, t=float(t),
                  p_value=p, label=significance_label(p),
                  sd_subject=scale * float(np.sqrt(max(fit.cov_re.iloc[0, 0], 0.0))),
                  sd_residual=scale * float(np.sqrt(fit.scale)), converged=bool(fit.converged), warnings=messages)
    return result


def mixed_model_terms(frame: pd.DataFrame, fixed_formula: str, *, value: str, subject: str = "subject_id",
                      nested: Sequence = ()) -> tuple[pd.DataFrame, pd.DataFrame, str]:
    """Wald test of every fixed term of a mixed model, in place of an OLS ANOVA.

    ``value ~ fixed_formula``, grouped by ``subject`` (random intercept), with a variance
    component within the subject for every ``nested`` level; REML, the response standardised
    for the optimiser and the estimates scaled back, as in :func:`mixed_model_effect`.

    Parameters
    ----------
    frame
        The data.
    fixed_formula
        The fixed part, patsy syntax on the frame's column names, without the response,
        e.g. ``"C(tex) + C(tap) * C(segment)"``.
    value
        The response column.
    subject
        The grouping column (random intercept).
    nested
        Variance components within the subject: each a column or a tuple of columns
        (e.g. ``("segment", "side")``: the site; ``("tap", "repetition")``: the recording).

    Returns
    -------
    terms : pandas.DataFrame
        One row per fixed term (intercept left out): ``term``, ``chi2`` (Wald), ``df``,
        ``p_value`` (chi-squared reference: a large-sample test).
    coefficients : pandas.DataFrame
        ``coefficient``, ``estimate``, ``se``, ``ci_low``, ``ci_high`` (95 %, normal),
        ``p_value``, then the variances of the random effects (``estimate`` only).
    warnings : str
        The fit's caught warnings (empty when none).

    Raises
    ------
    InputError
        When ``value``, ``subject`` or a nested column is missing.
    """
    nested_columns = _nested_columns(nested)
    _require_columns(frame, [value, subject, *(c for cols in nested_columns for c in cols)], "mixed_model_terms")
    data = frame[np.isfinite(frame[value].to_numpy(float))].copy()
    data["_y"] = data[value].to_numpy(float)
    data["_g"] = data[subject].astype(str)
    vc = {}
    for i, columns in enumerate(nested_columns):
        data[f"_n{i}"] = data[list(columns)].astype(str).agg("|".join, axis=1)
        vc[":".join(columns)] = f"0 + C(_n{i})"
    fit, scale, messages = _fit(f"_y ~ {fixed_formula}", data, vc)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        wald = fit.wald_test_terms(scalar=True)
    table = wald.table.reset_index().rename(columns={"index": "term"})
    table = pd.DataFrame({"term": table["term"], "chi2": table["statistic"].astype(float),
                          "df": table["df_constraint"].astype(int), "p_value": table["pvalue"].astype(float)})
    table = table[table["term"] != "Intercept"].reset_index(drop=True)
    names = [n for n in fit.fe_params.index if n != "Intercept"]
    z = float(sps.norm.ppf(1.0 - ALPHA / 2.0))
    estimate, bse = scale * fit.fe_params[names], scale * fit.bse_fe[names]
    coefficients = pd.DataFrame({"coefficient": names, "estimate": estimate.to_numpy(), "se": bse.to_numpy(),
                                 "ci_low": (estimate - z * bse).to_numpy(), "ci_high": (estimate + z * bse).to_numpy(),
                                 "p_value": fit.pvalues[names].to_numpy()})
    variance = scale**2
    components = {"subject (variance)": variance * float(fit.cov_re.iloc[0, 0]),
                  **{f"{name} (variance)": variance * float(v) for name, v in zip(fit.model.exog_vc.names, fit.vcomp)},
                  "residual (variance)": variance * float(fit.scale)}
    components = pd.DataFrame({"coefficient": list(components), "estimate": list(components.values())})
    return table, pd.concat([coefficients, components], ignore_index=True), messages


def conclusions_differ(comparison: pd.DataFrame, *, t_p: str = "t_p_value", mixed_p: str = "mixed_p_value",
                       alpha: float = ALPHA) -> pd.DataFrame:
    """The rows where one test is significant at ``alpha`` and the other is not.

    Parameters
    ----------
    comparison
        One row per comparison with the two p values (columns ``t_p`` and ``mixed_p``).
    t_p, mixed_p
        The p-value columns of the paired t-test and of the mixed model.
    alpha
        The significance level (default :data:`ALPHA`).

    Returns
    -------
    pandas.DataFrame
        The rows whose conclusions differ, with a ``which`` column (``"t-test only"`` or
        ``"mixed model only"``); rows with a missing p value are left out.
    """
    _require_columns(comparison, [t_p, mixed_p], "conclusions_differ")
    t_sig = comparison[t_p] < alpha
    m_sig = comparison[mixed_p] < alpha
    defined = comparison[t_p].notna() & comparison[mixed_p].notna()
    differs = comparison[defined & (t_sig != m_sig)].copy()
    differs["which"] = np.where(t_sig[differs.index], "t-test only", "mixed model only")
    return differs.reset_index(drop=True)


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
