"""Summaries the notebooks print beside the paper's tables.

* :func:`table02_agreement` — how many cells of the measured Table 2 agree with the paper's;
* :func:`requirement_medians` — the median of each of the paper's three requirement figures
  per segment and test (what decides Table 2);
* :func:`median_abs_lag_samples` — the typical clock offset found when aligning two sensors
  (Objective 1).
"""

from __future__ import annotations

import pandas as pd

#: The paper's three requirements as measured by :meth:`analysis.method.calibration.Calibration.quality`.
REQUIREMENT_FIGURES: tuple[str, ...] = ("sagittal_fraction", "pitch_fraction", "range_of_motion_deg")


def table02_agreement(values: pd.DataFrame) -> tuple[int, int]:
    """Cells of the measured Table 2 that agree with the paper's.

    Parameters
    ----------
    values
        The ``values`` of :func:`analysis.study.tables.table02_resettable` built with the
        paper's table: columns ``measured`` and ``paper`` ("Yes"/"No"; ``paper`` missing
        where the paper has no cell).

    Returns
    -------
    tuple of int
        ``(agreeing, compared)``: cells with ``measured == paper``, cells with a paper value.
    """
    compared = values.dropna(subset=["paper"])
    return int((compared["measured"] == compared["paper"]).sum()), int(len(compared))


def requirement_medians(quality: pd.DataFrame) -> pd.DataFrame:
    """Median of each requirement figure over subjects, sets and sides, per segment and test.

    Parameters
    ----------
    quality
        From :func:`analysis.study.objectives.quality_table`.

    Returns
    -------
    pandas.DataFrame
        Index ``segment`` (sorted); columns ``(figure, test)`` for the
        :data:`REQUIREMENT_FIGURES`, tests sorted; NaN where a segment was not calibrated
        from a test.  Rows of failed calibrations (no figures) are ignored by the median.
    """
    figures = quality.reindex(columns=[*quality.columns, *(f for f in REQUIREMENT_FIGURES if f not in quality)])
    medians = figures.groupby(["test", "segment"])[list(REQUIREMENT_FIGURES)].median()
    return medians.unstack("test")


def correlations_line(correlations: pd.DataFrame) -> str:
    """The line notebook 02 prints about Objective 1's correlations: how many, and the typical lag.

    Parameters
    ----------
    correlations
        From :func:`analysis.study.objectives.correlation_table`.

    Returns
    -------
    str
        ``"<n> correlations; median |lag| (samples): <m>"``, or ``"0 correlations: ..."`` with
        the reason when there is none.
    """
    if correlations.empty:
        return "0 correlations: no pair of sensors of two sets on one site calibrated from a common test"
    return f"{len(correlations)} correlations; median |lag| (samples): {median_abs_lag_samples(correlations)}"


def median_abs_lag_samples(correlations: pd.DataFrame) -> float:
    """Median absolute clock offset found when aligning two sensors.

    Parameters
    ----------
    correlations
        From :func:`analysis.study.objectives.correlation_table` (column ``lag_samples``).

    Returns
    -------
    float
        The median of ``|lag_samples|``, in samples.
    """
    return float(correlations["lag_samples"].abs().median())


__all__ = ["REQUIREMENT_FIGURES", "correlations_line", "median_abs_lag_samples", "requirement_medians",
           "table02_agreement"]
