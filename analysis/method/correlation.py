"""Time alignment and correlation of anatomically calibrated signals (paper eqs. 7-10).

Kong et al. 2016 compare two anatomical calibrations of the same segment by correlating
the accelerations expressed in the body frame {0} by each of them, ``corr(0a_s, 0a_s')``,
and "the data from the two sets were aligned by removing the offset estimated from the
cross correlation of the acceleration after anatomical calibration".

* :func:`estimate_lag` -- integer lag from the cross-correlation summed over the axes
  (normalised per lag by default, so that an exactly shifted copy is recovered exactly);
* :func:`align` -- the overlapping parts of the two signals for a given lag;
* :func:`correlate_calibrated` -- optional alignment, then the pooled correlation
  coefficient over the three axes and the per-axis Pearson coefficients.

Lag convention, used throughout: the lag ``L`` pairs ``a[t]`` with ``b[t + L]``.  A
positive ``L`` means that ``b`` is *late*: if ``b[t] = a[t - 7]`` (b is a copy of a delayed
by 7 samples) then ``a[t] = b[t + 7]`` and the lag is ``+7``.

Signals are (N, k) arrays (k = 3 body axes for accelerations, m/s^2; see
:mod:`analysis.frames`) or (N,) arrays, treated as (N, 1).  The two signals may have
different numbers of samples; they must have the same number of axes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal

from analysis import checks

__all__ = [
    "MIN_SAMPLES",
    "CorrelationResult",
    "estimate_lag",
    "align",
    "correlate_calibrated",
]

#: Fewest overlapping samples a correlation (or a candidate lag) may rest on.
MIN_SAMPLES: int = 3


@dataclass(frozen=True)
class CorrelationResult:
    """Outcome of :func:`correlate_calibrated`.

    Attributes
    ----------
    pooled
        Pooled correlation coefficient over all axes (definition in
        :func:`correlate_calibrated`), in ``[-1, 1]``.
    per_axis
        Pearson coefficient of each axis, shape (k,) (k = 3 for body-frame accelerations);
        NaN for an axis that is constant in either signal.  Read-only.
    lag_samples
        Lag applied before correlating: ``a[t]`` was paired with ``b[t + lag_samples]``.
    n_samples
        Number of overlapping samples the coefficients were computed on.
    flattened
        Pearson coefficient of the two flattened ``k n``-vectors centred on their single
        global mean (what MATLAB's ``corr2`` gives for two ``n x k`` matrices).  Not the
        recommended measure (see :func:`correlate_calibrated`), but the likely definition
        behind the paper's Table 3: it explains why segments that barely move in a test
        (feet in T2, head in T4) still correlate at 0.99 there.
    rms_difference
        The paper's RMS difference (Objective 1): ``sqrt(mean_t |a[t] - b[t + lag]|^2)`` on
        the overlap, the root mean square of the norm of the difference of the two
        calibrated signals, in their unit (m/s^2 for accelerations).  Not centred: a
        calibration error tilts gravity and shows here (``2 g sin(theta / 2)`` for two
        calibrations ``theta`` apart about a horizontal axis while at rest).
    """

    pooled: float
    per_axis: np.ndarray
    lag_samples: int
    n_samples: int
    flattened: float = float("nan")
    rms_difference: float = float("nan")


# --------------------------------------------------------------------------- helpers


def _as_pair(a: object, b: object) -> tuple[np.ndarray, np.ndarray]:
    a2 = checks.signal(a, "a", min_samples=MIN_SAMPLES)
    b2 = checks.signal(b, "b", min_samples=MIN_SAMPLES)
    if a2.shape[1] != b2.shape[1]:
        raise ValueError(f"a and b must have the same number of axes, got {np.shape(a)} and {np.shape(b)}")
    return a2, b2


def _check_int(value: object, name: str, *, non_negative: bool) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise ValueError(f"{name} must be an integer, got {value!r}")
    if non_negative and value < 0:
        raise ValueError(f"{name} must be non-negative, got {value}")
    return int(value)


def _centred(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-axis centred copy; axes that are exactly constant become exactly 0.

    Returns the centred array and the boolean "constant axis" flags.
    """
    constant = np.ptp(x, axis=0) == 0.0
    centred = np.where(constant, 0.0, x - x.mean(axis=0))
    return centred, constant


def _overlap(n_a: int, n_b: int, lag: int | np.ndarray) -> tuple:
    """First and one-past-last index ``t`` of ``a`` such that ``b[t + lag]`` exists."""
    start = np.maximum(0, -np.asarray(lag))
    stop = np.minimum(n_a, n_b - np.asarray(lag))
    return start, stop


# --------------------------------------------------------------------------- lag


def estimate_lag(a: np.ndarray, b: np.ndarray, *, max_lag_samples: int, normalise: bool = True) -> int:
    """Integer lag that best aligns ``b`` on ``a``, from the cross-correlation.

    The lag ``L`` pairs ``a[t]`` with ``b[t + L]``: a positive lag means ``b`` is late
    (``b[t] = a[t - L]``).  The score of a lag is built from the cross-correlation of the
    per-axis-centred signals summed over the axes,

    ``c(L) = sum_axes sum_t (a[t] - mean(a)) * (b[t + L] - mean(b))``

    (computed with :func:`scipy.signal.correlate`, ``method="auto"``; the sum runs over the
    ``n(L)`` overlapping samples):

    * ``normalise=True`` (default): the score is the pooled coefficient of
      :func:`correlate_calibrated` computed on the overlap at that lag, i.e. ``c(L)``
      re-centred on the overlap means and divided by the square root of the product of the
      overlap sums of squares (all obtained for every lag at once from prefix sums).  By
      Cauchy-Schwarz an exactly shifted copy scores 1 at its true lag, so it is recovered
      exactly whatever the signal's energy distribution.  Lags whose overlap is constant on
      every axis in either signal are skipped.
    * ``normalise=False``: the score is ``c(L)`` itself.  Lags with a short overlap are
      penalised, but an uneven energy distribution can move the maximum by a sample or so
      from the true lag.

    The lags searched are ``|L| <= max_lag_samples`` with at least :data:`MIN_SAMPLES`
    overlapping samples; keep ``max_lag_samples`` well below the signal length, since
    normalised scores on short overlaps are noisy.  Exact ties go to the most negative lag.

    Parameters
    ----------
    a, b
        Signals, shape (N_a, k) and (N_b, k), or (N_a,) and (N_b,); finite.  The lengths
        may differ.
    max_lag_samples
        Largest absolute lag searched, samples (``>= 0``; 0 returns 0).
    normalise
        Score lags by the normalised (default) or the raw cross-correlation, see above.

    Returns
    -------
    int
        The lag ``L``.

    Raises
    ------
    ValueError
        For NaN, wrong shapes, fewer than :data:`MIN_SAMPLES` samples, a negative
        ``max_lag_samples``, a signal that is constant on every axis (the lag is then
        undefined), or no admissible lag.
    """
    a2, b2 = _as_pair(a, b)
    max_lag = _check_int(max_lag_samples, "max_lag_samples", non_negative=True)
    a_c, a_const = _centred(a2)
    b_c, b_const = _centred(b2)
    if a_const.all() or b_const.all():
        raise ValueError("a or b is constant on every axis: the lag is undefined")
    n_a, n_b = a2.shape[0], b2.shape[0]
    # correlate(b, a)[i] = sum_t b[t + lags[i]] * a[t]  with lags = correlation_lags(n_b, n_a)
    all_lags = signal.correlation_lags(n_b, n_a, mode="full")
    start, stop = _overlap(n_a, n_b, all_lags)
    keep = (np.abs(all_lags) <= max_lag) & (stop - start >= MIN_SAMPLES)
    if not keep.any():
        raise ValueError(f"no lag with |lag| <= {max_lag} leaves {MIN_SAMPLES} overlapping samples")
    xcorr = np.zeros(all_lags.shape)
    for axis in range(a2.shape[1]):  # a handful of axes
        xcorr += signal.correlate(b_c[:, axis], a_c[:, axis], mode="full", method="auto")
    lags, xcorr, start, stop = all_lags[keep], xcorr[keep], start[keep], stop[keep]
    if normalise:
        n = (stop - start)[:, None]
        sum_a, sum_aa = _window_sums(a_c, start, stop)
        sum_b, sum_bb = _window_sums(b_c, start + lags, stop + lags)
        cov = xcorr - (sum_a * sum_b / n).sum(axis=1)
        var_a = np.maximum(sum_aa - sum_a**2 / n, 0.0).sum(axis=1)
        var_b = np.maximum(sum_bb - sum_b**2 / n, 0.0).sum(axis=1)
        denominator = np.sqrt(var_a * var_b)
        defined = denominator > 0.0
        if not defined.any():
            raise ValueError("every admissible lag leaves a constant overlap: the lag is undefined")
        score = np.full(lags.shape, -np.inf)
        score[defined] = cov[defined] / denominator[defined]
    else:
        score = xcorr
    return int(lags[np.argmax(score)])


def _window_sums(x: np.ndarray, start: np.ndarray, stop: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-axis sums of ``x[start:stop]`` and ``x[start:stop]**2`` for arrays of windows."""
    zero = np.zeros((1, x.shape[1]))
    prefix = np.concatenate((zero, np.cumsum(x, axis=0)))
    prefix_sq = np.concatenate((zero, np.cumsum(x * x, axis=0)))
    return prefix[stop] - prefix[start], prefix_sq[stop] - prefix_sq[start]


def align(a: np.ndarray, b: np.ndarray, lag: int) -> tuple[np.ndarray, np.ndarray]:
    """Overlapping parts of ``a`` and ``b`` once ``a[t]`` is paired with ``b[t + lag]``.

    Parameters
    ----------
    a, b
        Signals, shape (N_a, ...) and (N_b, ...) (time on the first axis; lengths may
        differ).
    lag
        Lag, samples, with the convention of :func:`estimate_lag` (positive: ``b`` late).

    Returns
    -------
    a_aligned, b_aligned
        New arrays (copies) of equal length ``min(N_a, N_b - lag) - max(0, -lag)``:
        ``a_aligned[i] = a[t0 + i]`` and ``b_aligned[i] = b[t0 + lag + i]`` with
        ``t0 = max(0, -lag)``.

    Raises
    ------
    ValueError
        If ``lag`` is not an integer, the inputs are scalars, or the overlap is empty.
    """
    lag = _check_int(lag, "lag", non_negative=False)
    a_arr = np.asarray(a)
    b_arr = np.asarray(b)
    if a_arr.ndim == 0 or b_arr.ndim == 0:
        raise ValueError("a and b must be arrays with time on the first axis")
    start, stop = _overlap(a_arr.shape[0], b_arr.shape[0], lag)
    start, stop = int(start), int(stop)
    if stop <= start:
        raise ValueError(
            f"lag {lag} leaves no overlap between a ({a_arr.shape[0]} samples) "
            f"and b ({b_arr.shape[0]} samples)"
        )
    return a_arr[start:stop].copy(), b_arr[start + lag : stop + lag].copy()


# --------------------------------------------------------------------------- correlation


def correlate_calibrated(a: np.ndarray, b: np.ndarray, *, max_lag_samples: int = 0) -> CorrelationResult:
    """Correlation of two calibrated signals, after optional time alignment.

    If ``max_lag_samples > 0`` the lag is first estimated with :func:`estimate_lag`
    (normalised score, so the lag maximises ``pooled`` below over the searched lags) and the
    signals are cut to their overlap with :func:`align`; otherwise ``a[t]`` is paired with
    ``b[t]`` over the first ``min(N_a, N_b)`` samples.

    On the overlap of ``n`` samples, each axis ``j`` of each signal is centred on its own
    mean, ``a'_j = a_j - mean_t(a_j)`` (likewise ``b'``), and

    ``pooled = sum_j sum_t a'_j b'_j / sqrt( sum_j sum_t a'_j^2 * sum_j sum_t b'_j^2 )``,

    i.e. the Pearson coefficient of the two ``k n``-vectors obtained by stacking the
    per-axis-centred axes.  It weights the axes by their variance, is invariant to one
    positive scale factor applied to a whole signal and to a constant offset added to any
    axis, and equals the cosine of the rotation angle for motion in the rotation plane.

    Why per-axis centring: after anatomical calibration gravity sits almost entirely on the
    vertical axis, so the axes have very different means (about 0, 0 and -9.81 m/s^2 for
    specific force).  Centring the flattened ``k n``-vector on its single global mean would
    leave these between-axis offsets in both vectors; the offsets are common to the two
    signals, so they correlate perfectly with each other and push ``r`` towards 1 whatever
    the movement (two unrelated signals with gravity on z would look highly correlated).
    Per-axis centring removes every constant, so only the movement is compared.

    ``per_axis[j]`` is the ordinary Pearson coefficient of axis ``j`` (NaN if the axis is
    constant in either signal).  ``flattened`` is the globally centred coefficient of the
    flattened vectors (gravity offsets included), given for comparison with the paper.

    Parameters
    ----------
    a, b
        Calibrated signals, e.g. body-frame accelerations in m/s^2, shape (N_a, k) and
        (N_b, k) or (N_a,) and (N_b,); finite.
    max_lag_samples
        Largest absolute lag searched, samples; 0 (default) means no alignment.

    Returns
    -------
    CorrelationResult
        ``pooled``, ``per_axis`` (shape (k,)), ``lag_samples`` (``a[t]`` paired with
        ``b[t + lag_samples]``), ``n_samples`` (overlap length), ``flattened`` and
        ``rms_difference`` (the RMS of ``|a - b|`` on the overlap, uncentred).

    Raises
    ------
    ValueError
        For NaN, wrong or mismatched shapes, fewer than :data:`MIN_SAMPLES` (overlapping)
        samples, a negative ``max_lag_samples``, or a signal that is constant on every axis
        (``pooled`` would be 0/0).
    """
    a2, b2 = _as_pair(a, b)
    max_lag = _check_int(max_lag_samples, "max_lag_samples", non_negative=True)
    lag = estimate_lag(a2, b2, max_lag_samples=max_lag) if max_lag > 0 else 0
    a_al, b_al = align(a2, b2, lag)
    n_samples = a_al.shape[0]
    if n_samples < MIN_SAMPLES:
        raise ValueError(f"only {n_samples} overlapping samples, fewer than {MIN_SAMPLES}")
    a_c, a_const = _centred(a_al)
    b_c, b_const = _centred(b_al)
    if a_const.all() or b_const.all():
        raise ValueError("a or b is constant on every axis over the overlap: the correlation is undefined")
    cross = np.einsum("ij,ij->j", a_c, b_c)
    ss_a = np.einsum("ij,ij->j", a_c, a_c)
    ss_b = np.einsum("ij,ij->j", b_c, b_c)
    pooled = float(np.clip(cross.sum() / np.sqrt(ss_a.sum() * ss_b.sum()), -1.0, 1.0))
    valid = ~(a_const | b_const)
    per_axis = np.full(a2.shape[1], np.nan)
    per_axis[valid] = np.clip(cross[valid] / np.sqrt(ss_a[valid] * ss_b[valid]), -1.0, 1.0)
    per_axis.setflags(write=False)
    flat_a = a_al.ravel() - a_al.mean()
    flat_b = b_al.ravel() - b_al.mean()
    flattened = float(np.clip(flat_a @ flat_b / np.sqrt((flat_a @ flat_a) * (flat_b @ flat_b)), -1.0, 1.0))
    difference = a_al - b_al
    rms_difference = float(np.sqrt(np.einsum("ij,ij->", difference, difference) / n_samples))
    return CorrelationResult(pooled=pooled, per_axis=per_axis, lag_samples=int(lag), n_samples=int(n_samples),
                             flattened=flattened, rms_difference=rms_difference)
