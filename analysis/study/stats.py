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

Too few units, stated once here: a paired t-test needs at least :data:`MIN_PAIRS` pairs from at
least :data:`MIN_SUBJECTS_T_TEST` subjects (with one subject it tests that person's sensors,
not the sets), a mixed model at least :data:`MIN_SUBJECTS_MIXED` subjects (with two, the
subject variance rests on two levels and the t reference has one degree of freedom: a 95 %
interval of +-12.7 SE).  Below that the result is *not computable*: its numbers are NaN, its
``label`` is :data:`NOT_COMPUTABLE` and its ``reason`` says why; never a NaN without one.
"""

from __future__ import annotations

import re
import warnings
from collections.abc import Sequence

import numpy as np
import pandas as pd
from scipy import stats as sps

from analysis.errors import InputError

#: Significance level of every "significant" judgement (the paper's p < 0.05).
ALPHA = 0.05

#: The least number of pairs of a paired t-test.
MIN_PAIRS = 2
#: The least number of subjects the pairs of a paired t-test come from (when ``pair_on`` names the subject).
MIN_SUBJECTS_T_TEST = 2
#: The least number of subjects of a mixed model (:func:`mixed_model_effect`, :func:`mixed_model_terms`).
MIN_SUBJECTS_MIXED = 3
#: The ``label`` of a test that could not be computed (its ``reason`` says why).
NOT_COMPUTABLE = "not computable"

#: ``DataFrame.attrs`` keys a table carries to its writer (:func:`analysis.study.needs.publish`):
#: ``NOTES`` what some cells cannot show (a list of sentences), ``REASON`` why the table has no row.
NOTES = "notes"
REASON = "reason"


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


def _subjects_text(subjects) -> str:
    subjects = sorted(map(str, subjects))
    shown = ", ".join(subjects[:5]) + (", ..." if len(subjects) > 5 else "")
    return f"{len(subjects)} subject{'s' if len(subjects) != 1 else ''}" + (f" ({shown})" if subjects else "")


def t_test_reason(n_pairs: int, subjects=None, *, first: str = "first", second: str = "second") -> str:
    """Why a paired t-test cannot be computed ("" when it can): the rule of this module, once.

    Parameters
    ----------
    n_pairs : int
        Pairs with both conditions.
    subjects : iterable, optional
        The subjects the pairs come from (``None``: not known, not checked).
    first, second : str
        The two conditions (for the message).

    Returns
    -------
    str
        ``""``, or e.g. ``"pairs from 1 subject (S1): a paired t-test needs pairs from at least 2
        subjects"``.
    """
    if n_pairs == 0:
        return f"no unit measured in both {first!r} and {second!r}"
    if n_pairs < MIN_PAIRS:
        return f"{n_pairs} pair: a paired t-test needs at least {MIN_PAIRS}"
    if subjects is not None:
        subjects = set(subjects)
        if len(subjects) < MIN_SUBJECTS_T_TEST:
            return (f"pairs from {_subjects_text(subjects)}: a paired t-test needs pairs from at least "
                    f"{MIN_SUBJECTS_T_TEST} subjects (with one it tests that subject's sensors, not the sets)")
    return ""


def mixed_model_reason(subjects) -> str:
    """Why a mixed model with a subject random effect cannot be fitted ("" when it can).

    Parameters
    ----------
    subjects : iterable
        The subjects with data.

    Returns
    -------
    str
        ``""``, or e.g. ``"2 subjects (S1, S2): a mixed model needs at least 3 (...)"``.
    """
    subjects = set(subjects)
    if len(subjects) >= MIN_SUBJECTS_MIXED:
        return ""
    return (f"{_subjects_text(subjects)}: a mixed model needs at least {MIN_SUBJECTS_MIXED} subjects (its subject "
            f"variance from fewer levels, its t reference with {max(len(subjects) - 1, 0)} degree(s) of freedom)")


def paired_t_test(frame: pd.DataFrame, *, pair_on: Sequence[str], condition: str, value: str,
                  first: str, second: str, subject: str = "subject_id") -> dict:
    """Paired t-test of ``value`` between two conditions, pairing rows equal on ``pair_on``.

    Rows equal on ``pair_on`` and ``condition`` are averaged first; pairs missing either
    condition are dropped.  Not computable (:func:`t_test_reason`) with fewer than
    :data:`MIN_PAIRS` pairs or, when ``subject`` is one of ``pair_on``, with pairs from fewer
    than :data:`MIN_SUBJECTS_T_TEST` subjects.

    Returns
    -------
    dict
        ``n`` pairs, the means of each condition, ``mean_difference`` (first - second) with
        its 95 % confidence interval ``ci_low``, ``ci_high``, ``df`` (``n - 1``), ``t``,
        ``p_value`` (two-sided, ``scipy.stats.ttest_rel``), its ``label`` and ``reason``
        (``""``; when not computable the reason, ``label`` :data:`NOT_COMPUTABLE` and NaN
        ``t``, ``p_value``, ``df`` and interval; the means and the mean difference are kept
        when there is a pair).
    """
    _require_columns(frame, [*pair_on, condition, value], "paired_t_test")
    wide = frame.pivot_table(index=list(pair_on), columns=condition, values=value, aggfunc="mean")
    result = {"n": 0, f"mean_{first}": np.nan, f"mean_{second}": np.nan, "mean_difference": np.nan,
              "ci_low": np.nan, "ci_high": np.nan, "df": np.nan, "t": np.nan, "p_value": np.nan,
              "label": NOT_COMPUTABLE, "reason": ""}
    if first not in wide or second not in wide:
        result["reason"] = t_test_reason(0, first=first, second=second)
        return result
    wide = wide[[first, second]].dropna()
    n = int(len(wide))
    subjects = wide.index.get_level_values(subject) if subject in pair_on else None
    reason = t_test_reason(n, subjects, first=first, second=second)
    result["reason"] = reason
    if n == 0:
        return result
    difference = (wide[first] - wide[second]).to_numpy(float)
    result.update({"n": n, f"mean_{first}": float(wide[first].mean()), f"mean_{second}": float(wide[second].mean()),
                   "mean_difference": float(difference.mean())})
    if reason:
        return result
    if np.all(difference == difference[0]):  # no spread: t is infinite (or 0/0), no test
        result["reason"] = f"the {n} differences {first} - {second} are all equal: no spread, t is undefined"
        return result
    test = sps.ttest_rel(wide[first], wide[second])
    t, p = float(test.statistic), float(test.pvalue)
    interval = test.confidence_interval(1.0 - ALPHA)
    result.update({"ci_low": float(interval.low), "ci_high": float(interval.high), "df": float(n - 1), "t": t,
                   "p_value": p, "label": significance_label(p)})
    return result


def _require_columns(frame: pd.DataFrame, columns: Sequence[str], where: str) -> None:
    missing = [c for c in dict.fromkeys(columns) if c not in frame.columns]
    if missing:
        raise InputError(f"{where}: the frame has no column(s) {missing} (columns: {list(frame.columns)})")


def _nested_columns(nested) -> list[tuple[str, ...]]:
    """Each nested item as a tuple of column names (a single name becomes a 1-tuple)."""
    return [(item,) if isinstance(item, str) else tuple(item) for item in nested]


#: BLAS threads of a mixed-model fit.  Its solves are many small ones: one thread is as fast alone (notebook 02's
#: fits 5.8 s, two threads 6.2 s) and two processes fitting at once with OpenBLAS's threads spin against each
#: other on 2 cores (376 s each instead of 6.5 s; make runs 2 notebooks or test workers at once).
FIT_BLAS_THREADS: int = 1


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
    # imported here: a notebook without a mixed model skips 0.5-1.5 s of statsmodels import
    from statsmodels.regression.mixed_linear_model import MixedLM
    from threadpoolctl import threadpool_limits

    scale = float(data["_y"].std(ddof=0)) or 1.0
    scaled = data.assign(_y=(data["_y"] - data["_y"].mean()) / scale)
    model = MixedLM.from_formula(formula, scaled, groups="_g", re_formula="1", vc_formula=vc or None)
    best = None
    with threadpool_limits(limits=FIT_BLAS_THREADS, user_api="blas"):  # once for every optimiser's fit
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


#: Significant digits of every statistic of a mixed-model fit.  The optimisers stop where the REML
#: likelihood is flat to ~1e-11, so the fitted variances (and all that follows from them) are known to
#: about 1e-4 relative: the same fit on two CPUs (OpenBLAS's Intel and AMD kernels) gave SE 0.008491 and
#: 0.008492, p 0.188120 and 0.188127, chi2 3747.4922 and 3747.4929 on the default study.
MIXED_MODEL_SIGNIFICANT_DIGITS = 3
#: A standard deviation of a random effect below this share of the residual's is on the boundary (zero):
#: what the optimiser leaves there (3e-6 or 4e-6 against a residual 0.17 on the two CPUs above) is noise.
BOUNDARY_SD_RATIO = 1e-3


def reported(values, digits: int = MIXED_MODEL_SIGNIFICANT_DIGITS):
    """``values`` to ``digits`` significant digits (a float, or an array / Series, NaN kept).

    Parameters
    ----------
    values : float or array-like
        The statistics.
    digits : int
        Significant digits kept.

    Returns
    -------
    float or numpy.ndarray
        The rounded values (a float for a float).
    """
    array = np.asarray(values, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        magnitude = np.where(np.isfinite(array) & (array != 0), np.floor(np.log10(np.abs(array))), 0.0)
    scale = 10.0 ** (digits - 1 - magnitude)
    out = np.where(np.isfinite(array), np.round(array * scale) / scale, array)
    return float(out) if out.ndim == 0 else out


def _boundary_sd(sd: float, residual_sd: float, digits: int | None) -> float:
    """``sd``, or 0 when it is below :data:`BOUNDARY_SD_RATIO` of ``residual_sd`` (only when reporting)."""
    return 0.0 if digits is not None and sd < BOUNDARY_SD_RATIO * residual_sd else sd


def _reporter(digits: int | None):
    return (lambda values: values) if digits is None else (lambda values: reported(values, digits))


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
                       first: str, second: str, subject: str = "subject_id", nested: Sequence = (),
                       significant_digits: int | None = MIXED_MODEL_SIGNIFICANT_DIGITS) -> dict:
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

    significant_digits
        Significant digits of the reported statistics (:data:`MIXED_MODEL_SIGNIFICANT_DIGITS`,
        the precision the optimiser determines; random-effect SDs below :data:`BOUNDARY_SD_RATIO`
        of the residual's reported as 0); ``None``: every digit of the fit, nothing set to 0.

    Returns
    -------
    dict
        ``n_subjects``, ``n_units``, ``effect`` (first - second), ``se``, ``df``
        (``n_subjects - 1``), ``ci_low``, ``ci_high`` (95 %), ``t``, ``p_value``, ``label``,
        ``sd_subject`` (SD of the subjects' own effects ``w``), ``sd_residual``,
        ``components`` (the random effects fitted: a level that does not split the subject,
        such as ``side`` on a midline segment, or that is the unit itself is confounded and
        left out), ``converged``, ``warnings`` (the fit's caught warnings; empty when none)
        and ``reason`` (``""``; when not computable, :func:`mixed_model_reason` or no unit in
        both conditions, with ``label`` :data:`NOT_COMPUTABLE` and NaN numbers).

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
              "ci_high": np.nan, "t": np.nan, "p_value": np.nan, "label": NOT_COMPUTABLE, "sd_subject": np.nan,
              "sd_residual": np.nan, "components": "", "converged": False, "warnings": "", "reason": ""}
    wide = frame.pivot_table(index=list(pair_on), columns=condition, values=value, aggfunc="mean")
    if first not in wide or second not in wide or wide[[first, second]].dropna().empty:
        result["reason"] = f"no unit measured in both {first!r} and {second!r}"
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
    reason = mixed_model_reason(data["_g"])
    if reason:
        result["reason"] = reason
        return result
    fit, scale, messages = _fit("_y ~ 1", data, vc)
    mean = float(data["_y"].mean())
    effect, se = mean + scale * float(fit.fe_params["Intercept"]), scale * _intercept_se(data, columns_of, fit)
    df = n_subjects - 1
    t = effect / se if se > 0 else np.nan
    p = float(2.0 * sps.t.sf(abs(t), df)) if np.isfinite(t) else np.nan
    half = float(sps.t.ppf(1.0 - ALPHA / 2.0, df)) * se
    sd_residual = scale * float(np.sqrt(fit.scale))
    sd_subject = _boundary_sd(scale * float(np.sqrt(max(fit.cov_re.iloc[0, 0], 0.0))), sd_residual, significant_digits)
    report = _reporter(significant_digits)
    result.update({name: report(number) for name, number in (
        ("effect", effect), ("se", se), ("ci_low", effect - half), ("ci_high", effect + half), ("t", float(t)),
        ("p_value", p), ("sd_subject", sd_subject), ("sd_residual", sd_residual))})
    # the label from the unrounded p value (MIXED_MODEL_SIGNIFICANT_DIGITS is for what is reported)
    result.update(df=float(df), label=significance_label(p), converged=bool(fit.converged), warnings=messages)
    if not np.isfinite(p):
        result.update(label=NOT_COMPUTABLE, reason="the fit gives the effect no standard error (se = 0)")
    return result


#: Columns of the two tables of :func:`mixed_model_terms`.
TERMS_COLUMNS: tuple[str, ...] = ("term", "chi2", "df", "p_value")
COEFFICIENTS_COLUMNS: tuple[str, ...] = ("coefficient", "estimate", "se", "ci_low", "ci_high", "p_value")


def mixed_model_terms_reason(frame: pd.DataFrame, fixed_formula: str, *, value: str,
                             subject: str = "subject_id") -> str:
    """Why :func:`mixed_model_terms` cannot fit ``value ~ fixed_formula`` on ``frame`` ("" when it can).

    Parameters
    ----------
    frame : pandas.DataFrame
        The data (rows with a finite ``value`` count).
    fixed_formula : str
        The fixed part; each factor written ``C(name)`` needs two levels.
    value, subject : str
        The response and the grouping column.

    Returns
    -------
    str
        ``""``, :func:`mixed_model_reason`, or which factors have a single level.
    """
    data = frame[np.isfinite(frame[value].to_numpy(float))] if value in frame else frame.iloc[:0]
    reason = mixed_model_reason(data[subject] if subject in data else ())
    if reason:
        return reason
    single = [f"{name} ({', '.join(map(str, data[name].unique())) or 'none'})"
              for name in dict.fromkeys(re.findall(r"C\((\w+)\)", fixed_formula))
              if name in data and data[name].nunique() < 2]
    if single:
        return f"a single level of {', '.join(single)}: each factor of {fixed_formula!r} needs two"
    return ""


def mixed_model_terms(frame: pd.DataFrame, fixed_formula: str, *, value: str, subject: str = "subject_id",
                      nested: Sequence = (), significant_digits: int | None = MIXED_MODEL_SIGNIFICANT_DIGITS
                      ) -> tuple[pd.DataFrame, pd.DataFrame, str]:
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

    significant_digits
        Significant digits of the reported statistics (:data:`MIXED_MODEL_SIGNIFICANT_DIGITS`,
        the precision the optimiser determines; random-effect SDs below :data:`BOUNDARY_SD_RATIO`
        of the residual's reported as 0); ``None``: every digit of the fit, nothing set to 0.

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

    Not computable (:func:`mixed_model_terms_reason`: fewer than :data:`MIN_SUBJECTS_MIXED`
    subjects, or a factor ``C(name)`` of ``fixed_formula`` with fewer than two levels): then
    ``terms`` and ``coefficients`` have their columns and no row, and ``warnings`` is the reason
    (``"not computable: ..."``).

    Raises
    ------
    InputError
        When ``value``, ``subject`` or a nested column is missing.
    """
    nested_columns = _nested_columns(nested)
    _require_columns(frame, [value, subject, *(c for cols in nested_columns for c in cols)], "mixed_model_terms")
    reason = mixed_model_terms_reason(frame, fixed_formula, value=value, subject=subject)
    if reason:
        terms = pd.DataFrame(columns=list(TERMS_COLUMNS))
        coefficients = pd.DataFrame(columns=list(COEFFICIENTS_COLUMNS))
        terms.attrs[REASON] = coefficients.attrs[REASON] = f"the mixed model is {NOT_COMPUTABLE}: {reason}"
        return terms, coefficients, f"{NOT_COMPUTABLE}: {reason}"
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
    report = _reporter(significant_digits)
    table = pd.DataFrame({"term": table["term"], "chi2": report(table["statistic"].to_numpy(float)),
                          "df": table["df_constraint"].astype(int), "p_value": report(table["pvalue"].to_numpy(float))})
    table = table[table["term"] != "Intercept"].reset_index(drop=True)
    names = [n for n in fit.fe_params.index if n != "Intercept"]
    z = float(sps.norm.ppf(1.0 - ALPHA / 2.0))
    estimate, bse = scale * fit.fe_params[names], scale * fit.bse_fe[names]
    coefficients = pd.DataFrame({"coefficient": names, "estimate": report(estimate.to_numpy()),
                                 "se": report(bse.to_numpy()), "ci_low": report((estimate - z * bse).to_numpy()),
                                 "ci_high": report((estimate + z * bse).to_numpy()),
                                 "p_value": report(fit.pvalues[names].to_numpy())})
    variance, residual = scale**2, scale**2 * float(fit.scale)
    components = {"subject (variance)": variance * float(fit.cov_re.iloc[0, 0]),
                  **{f"{name} (variance)": variance * float(v) for name, v in zip(fit.model.exog_vc.names, fit.vcomp)}}
    components = {name: _boundary_sd(np.sqrt(max(v, 0.0)), np.sqrt(residual), significant_digits) ** 2
                  if significant_digits is not None else v for name, v in components.items()}
    components["residual (variance)"] = residual
    components = pd.DataFrame({"coefficient": list(components),
                               "estimate": report(np.array(list(components.values()), dtype=float))})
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
