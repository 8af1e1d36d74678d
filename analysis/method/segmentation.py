"""Trim each repetition of a motion test to the part where the subject moves.

Kong et al. 2016, Figure 5: "data in each repetition is trimmed automatically through
thresholding on the normalized squared modulus of angular velocity and moving standard
deviation to exclude the recording without movement ... Threshold at 0.1 followed by
morphologically close on the binary (length: 1 s)".  The moving standard deviation uses a
0.2 s window.

The pipeline is

1. :func:`activity_curves` -- two curves in ``[0, 1]`` from the gyroscope of one or
   several *driver* sensors:

   * the normalised squared modulus ``|w(t)|^2 / max_t |w(t)|^2``;
   * the normalised squared modulus of the moving standard deviation
     ``sum_axes movstd(w)^2 / max_t (same)``.

   With several driver sensors each sensor's curves are normalised on their own and then
   averaged sample-wise ("the averaged value from IMUs on shanks").  The sensors are
   processed as one stack: :func:`sensor_activity_curves` gives every sensor's curves at
   once, :meth:`ActivityCurves.averaged` the mean of any group of them.
2. :func:`activity_mask` -- the curves are thresholded (``curve > threshold``), combined
   (default: either curve above the threshold) and closed with :func:`close_mask`
   (:func:`curves_mask` does this to curves already computed).
3. :func:`trim_span` -- the slice from the first to the last active sample, the "trimmed
   data" of Figure 5 (:func:`active_runs` lists every active run).

Which sensors drive the segmentation depends on the test (paper, section 2.3: "For T1, T2
and T3, only IMU on chest was used for segmentation. For T4 and T5, IMUs on shanks were
used separately for segmentation (upper: right shank; lower: left shank). For T6, the
averaged value from IMUs on shanks were used."); see :data:`analysis.protocol.PAPER_SEGMENTATION_DRIVERS`
and :func:`segmentation_drivers`.

Gyroscope data are angular velocities in rad/s in any sensor frame (the curves only use
rotation-invariant quantities: the modulus, and the sum over axes of the moving variance);
time is in seconds (see :mod:`analysis.frames`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from analysis import checks
from analysis.protocol import PAPER_SEGMENTATION_DRIVERS, SEGMENTATION_WINDOW_S, segmentation_window_samples

__all__ = [
    "DEFAULT_WINDOW_S",
    "DEFAULT_THRESHOLD",
    "DEFAULT_CLOSING_S",
    "COMBINE_MODES",
    "ActivityCurves",
    "moving_std",
    "sensor_activity_curves",
    "activity_curves",
    "close_mask",
    "activity_mask",
    "curves_mask",
    "active_runs",
    "trim_span",
    "segmentation_drivers",
]

#: Window of the moving standard deviation, s (paper, Figure 5; :data:`analysis.protocol.SEGMENTATION_WINDOW_S`).
DEFAULT_WINDOW_S: float = SEGMENTATION_WINDOW_S

#: Threshold on the normalised curves (paper, Figure 5).
DEFAULT_THRESHOLD: float = 0.1

#: Length of the morphological closing of the binary activity mask, s (paper, Figure 5).
DEFAULT_CLOSING_S: float = 1.0

#: Accepted values of ``combine`` in :func:`activity_mask`.
COMBINE_MODES: tuple[str, ...] = ("or", "and", "modulus", "movstd")

_MOVING_STD_MODES = ("reflect", "nearest")

# Relative rounding error of ``mean(x^2) - mean(x)^2`` (a few ulps of ``mean(x^2)``).
_VARIANCE_RTOL = 16 * np.finfo(float).eps

@dataclass(frozen=True)
class ActivityCurves:
    """The two normalised activity curves of Figure 5.

    Attributes
    ----------
    squared_modulus
        ``|w(t)|^2 / max_t |w(t)|^2``, shape (N,), in ``[0, 1]``.
    squared_moving_std
        ``sum_axes movstd(w)(t)^2 / max_t (same)``, shape (N,), in ``[0, 1]``.

    Both are all zeros when their maximum is 0 (no motion).  When several driver sensors
    were averaged the maximum may be below 1.  From :func:`sensor_activity_curves` both
    have shape (S, N) instead, one row per driver sensor.  The arrays are read-only.
    """

    squared_modulus: np.ndarray
    squared_moving_std: np.ndarray

    def averaged(self, rows: Sequence[int] | None = None) -> ActivityCurves:
        """The sample-wise mean of per-sensor curves (shape (S, N)): the curves of a group.

        Parameters
        ----------
        rows
            The sensors (row indices) averaged, in the order they are summed; all by default.

        Returns
        -------
        ActivityCurves
            Arrays of shape (N,), read-only.

        Raises
        ------
        ValueError
            If the curves are not per-sensor (2-D) or ``rows`` is empty.
        """
        if self.squared_modulus.ndim != 2:
            raise ValueError(f"averaged() needs per-sensor curves of shape (S, N), got {self.squared_modulus.shape}")
        picked = [curve if rows is None else curve[list(rows)] for curve in (self.squared_modulus,
                                                                              self.squared_moving_std)]
        if picked[0].shape[0] == 0:
            raise ValueError("averaged() needs at least one sensor")
        # a sum row after row, then one division: the same rounding as adding sensor by sensor
        return ActivityCurves(*(_read_only(np.add.reduce(curve, axis=0) / curve.shape[0]) for curve in picked))


# --------------------------------------------------------------------------- validation


def _as_gyro_list(gyr: object) -> list[np.ndarray]:
    """One (N, 3) array, an (S, N, 3) stack, or a sequence of (N, 3) arrays -> list."""
    if isinstance(gyr, np.ndarray):
        if gyr.ndim == 3:
            sensors = [checks.vectors(g, f"gyr[{i}]") for i, g in enumerate(gyr)]
        else:
            sensors = [checks.vectors(gyr, "gyr")]
    elif isinstance(gyr, Sequence) and not isinstance(gyr, (str, bytes)):
        if len(gyr) == 0:
            raise ValueError("gyr is an empty sequence: give at least one driver sensor")
        if all(np.ndim(g) == 2 for g in gyr):
            sensors = [checks.vectors(g, f"gyr[{i}]") for i, g in enumerate(gyr)]
        else:  # e.g. a list of [x, y, z] rows
            sensors = [checks.vectors(gyr, "gyr")]
    else:
        sensors = [checks.vectors(gyr, "gyr")]
    if not sensors:
        raise ValueError("gyr holds no driver sensor")
    lengths = {s.shape[0] for s in sensors}
    if len(lengths) != 1:
        raise ValueError(f"driver sensors must have the same number of samples, got {sorted(lengths)}")
    return sensors


def _as_gyro_stack(gyr: object) -> np.ndarray:
    """The driver sensors of :func:`_as_gyro_list` as one (S, N, 3) float array.

    A sequence of equal-shape 2-D arrays (a recording's sensors) is stacked and checked in one
    pass (:func:`analysis.checks.vector_stacks`: the rule and messages of :func:`_as_gyro_list`,
    ``gyr[i]``); anything else goes through :func:`_as_gyro_list`.
    """
    if (isinstance(gyr, (list, tuple)) and gyr and all(isinstance(g, np.ndarray) and g.ndim == 2 for g in gyr)
            and len({g.shape for g in gyr}) == 1):
        return checks.vector_stacks(np.stack(gyr), "gyr")
    return np.stack(_as_gyro_list(gyr))


def _as_mask(mask: object) -> np.ndarray:
    array = np.asarray(mask)
    if array.ndim != 1:
        raise ValueError(f"mask must be one-dimensional, got shape {array.shape}")
    if array.dtype != bool:
        if not np.issubdtype(array.dtype, np.number) or not np.all(np.isin(array, (0, 1))):
            raise ValueError("mask must be boolean (or contain only 0 and 1)")
        array = array.astype(bool)
    return array


def _read_only(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


# --------------------------------------------------------------------------- curves


def moving_std(x: np.ndarray, window_samples: int, *, mode: str = "reflect") -> np.ndarray:
    """Centred moving (population) standard deviation of each column.

    ``out[i, j] = sqrt(mean(x[w, j]^2) - mean(x[w, j])^2)`` over the window
    ``w = i - window_samples // 2, ..., i - window_samples // 2 + window_samples - 1``
    (for an even window: ``window_samples // 2`` samples before ``i`` and one fewer
    after), computed with :func:`scipy.ndimage.uniform_filter1d` on ``x`` and ``x^2``.
    Each column is first shifted by its mean (which leaves the standard deviation unchanged
    and limits cancellation); a variance below the rounding error of the difference
    (``16 eps * mean(x^2)``, negative values included) is set to 0 before the square root,
    so constant stretches give exactly 0.  (``uniform_filter1d`` is a running sum, so a
    still stretch *after* motion may keep a residual of the order of ``sqrt(eps)`` times
    the signal amplitude.)

    Parameters
    ----------
    x
        Data, shape (N,) or (N, k); finite.
    window_samples
        Window length in samples, ``1 <= window_samples <= N``.  A window of 1 gives zeros.
    mode
        How the window is completed at the borders, passed to ``uniform_filter1d``:
        ``"reflect"`` (default: half-sample mirror ``d c b a | a b c d``, equivalent to
        ``numpy.pad(..., mode="symmetric")``) or ``"nearest"`` (repeat the border sample,
        ``numpy.pad(..., mode="edge")``).

    Returns
    -------
    numpy.ndarray
        Same shape as ``x``, float, non-negative.

    Raises
    ------
    ValueError
        For an empty or non-finite ``x``, a ``window_samples`` outside ``[1, N]`` or an
        unknown ``mode``.
    """
    array = np.asarray(x, dtype=float)
    if array.ndim not in (1, 2) or array.shape[0] == 0:
        raise ValueError(f"x must have shape (N,) or (N, k) with N >= 1, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError("x contains NaN or infinite values")
    window = checks.non_negative_int(window_samples, "window_samples")
    if not 1 <= window <= array.shape[0]:
        raise ValueError(f"window_samples must be in [1, N={array.shape[0]}], got {window}")
    if mode not in _MOVING_STD_MODES:
        raise ValueError(f"mode must be one of {_MOVING_STD_MODES}, got {mode!r}")
    return _moving_std(array, window, mode, axis=0)


def _moving_std(array: np.ndarray, window: int, mode: str, *, axis: int) -> np.ndarray:
    """:func:`moving_std` along ``axis`` of a finite float array of any shape, unchecked.

    Every line along ``axis`` is filtered on its own, so a stack of sensors gives, sensor by
    sensor, exactly the values of :func:`moving_std` on each.
    """
    if window == 1:
        return np.zeros_like(array)
    shifted = array - array.mean(axis=axis, keepdims=True)
    mean = ndimage.uniform_filter1d(shifted, window, axis=axis, mode=mode)
    mean_sq = ndimage.uniform_filter1d(shifted * shifted, window, axis=axis, mode=mode)
    variance = mean_sq - mean * mean
    # Below the rounding error of the difference the variance is indistinguishable from 0:
    # clamp it there so constant stretches give exactly 0 rather than ~sqrt(eps) * |x|.
    variance[variance <= _VARIANCE_RTOL * mean_sq] = 0.0
    return np.sqrt(variance)


def _normalised_rows(curves: np.ndarray) -> np.ndarray:
    """Each row divided by its maximum; a row whose maximum is 0 stays all zeros."""
    peaks = curves.max(axis=-1, keepdims=True)
    return np.divide(curves, peaks, out=np.zeros_like(curves), where=peaks > 0.0)


def sensor_activity_curves(
    gyr: np.ndarray | Sequence[np.ndarray],
    sampling_rate_hz: float,
    *,
    window_s: float = DEFAULT_WINDOW_S,
) -> ActivityCurves:
    """The normalised activity curves of each driver sensor, not yet averaged.

    The sensors are stacked and processed together (one squared modulus, one moving
    standard deviation along the samples of the whole stack); each row is exactly what
    :func:`activity_curves` gives for that sensor alone.

    Parameters
    ----------
    gyr
        Angular velocity of the driver sensors, rad/s: an (N, 3) array (one sensor), a
        sequence of (N, 3) arrays or an (S, N, 3) array.
    sampling_rate_hz
        Sampling rate, Hz (> 0).
    window_s
        Window of the moving standard deviation, s; ``round(window_s * sampling_rate_hz)``
        samples, at least 1.

    Returns
    -------
    ActivityCurves
        Arrays of shape (S, N), one row per sensor, each row normalised by its own maximum
        (all zeros for a sensor that does not move at all); :meth:`ActivityCurves.averaged`
        gives the curves of a group of them.

    Raises
    ------
    ValueError
        For a wrong shape, NaN, sensors of different lengths, a non-positive rate or
        window, or fewer samples than the moving-std window.
    """
    stack = _as_gyro_stack(gyr)  # (S, N, 3)
    rate = checks.sampling_rate(sampling_rate_hz)
    window_s = checks.positive(window_s, "window_s", allow_zero=False)
    n_samples = stack.shape[1]
    window = segmentation_window_samples(window_s, rate)
    if n_samples < window:
        raise ValueError(
            f"gyr has {n_samples} samples, fewer than the moving-std window of {window} samples "
            f"({window_s} s at {rate} Hz)"
        )
    std = _moving_std(stack, window, "reflect", axis=1)
    modulus = _normalised_rows(np.einsum("snj,snj->sn", stack, stack))
    movstd = _normalised_rows(np.einsum("snj,snj->sn", std, std))
    return ActivityCurves(_read_only(modulus), _read_only(movstd))


def activity_curves(
    gyr: np.ndarray | Sequence[np.ndarray],
    sampling_rate_hz: float,
    *,
    window_s: float = DEFAULT_WINDOW_S,
) -> ActivityCurves:
    """Normalised squared modulus of angular velocity and of its moving standard deviation.

    Parameters
    ----------
    gyr
        Angular velocity of the driver sensor, rad/s, shape (N, 3); or several driver
        sensors (a sequence of (N, 3) arrays or an (S, N, 3) array), whose normalised curves
        are averaged sample-wise.
    sampling_rate_hz
        Sampling rate, Hz (> 0).
    window_s
        Window of the moving standard deviation, s; ``round(window_s * sampling_rate_hz)``
        samples, at least 1.

    Returns
    -------
    ActivityCurves
        ``squared_modulus = |w|^2 / max |w|^2`` and
        ``squared_moving_std = sum_axes movstd(w)^2 / max(same)`` (see :func:`moving_std`,
        border mode ``"reflect"``), each shape (N,).  A curve whose maximum is 0 (a sensor
        that does not move at all) is all zeros.  The per-sensor curves are
        :func:`sensor_activity_curves`; these are their :meth:`ActivityCurves.averaged`.

    Raises
    ------
    ValueError
        For a wrong shape, NaN, sensors of different lengths, a non-positive rate or
        window, or fewer samples than the moving-std window.
    """
    return sensor_activity_curves(gyr, sampling_rate_hz, window_s=window_s).averaged()


# --------------------------------------------------------------------------- masks


def active_runs(mask: np.ndarray) -> np.ndarray:
    """Runs of consecutive True samples.

    Parameters
    ----------
    mask
        Boolean mask, shape (N,).

    Returns
    -------
    numpy.ndarray
        Integer array of shape (k, 2): row ``[start, stop)`` for each run, in order
        (shape (0, 2) if the mask has no True).
    """
    return checks.runs(_as_mask(mask))


def close_mask(mask: np.ndarray, closing_samples: int) -> np.ndarray:
    """Morphological closing of a 1-D boolean mask without border artefacts.

    A run of False of length ``g`` that lies *between* two True samples is filled iff
    ``g < closing_samples``.  This is exactly what a binary closing (dilation then erosion)
    with a flat structuring element of ``closing_samples`` samples does to interior gaps
    (dilation by ``L`` followed by erosion by ``L`` fills gaps of length ``<= L - 1``), i.e.
    :func:`scipy.ndimage.binary_closing` on the mask padded with infinitely many False.
    Unlike ``scipy.ndimage.binary_closing`` on the unpadded mask, leading and trailing False
    are never touched, so the result neither grows past the first / last True sample nor
    loses any True sample.

    Parameters
    ----------
    mask
        Boolean mask, shape (N,) (0/1 integers are accepted).
    closing_samples
        Length ``L`` of the structuring element, samples (``>= 0``; 0 and 1 change nothing).

    Returns
    -------
    numpy.ndarray
        New boolean mask, shape (N,).

    Raises
    ------
    ValueError
        For a mask that is not one-dimensional and boolean, or a negative or non-integer
        ``closing_samples``.
    """
    array = _as_mask(mask)
    length = checks.non_negative_int(closing_samples, "closing_samples")
    runs = active_runs(array)
    gap_starts = runs[:-1, 1]
    gap_stops = runs[1:, 0]
    fill = (gap_stops - gap_starts) < length
    delta = np.zeros(array.size + 1, dtype=np.intp)
    delta[gap_starts[fill]] += 1  # gaps are disjoint: the indices are unique
    delta[gap_stops[fill]] -= 1
    return array | (np.cumsum(delta[:-1]) > 0)


def activity_mask(
    gyr: np.ndarray | Sequence[np.ndarray],
    sampling_rate_hz: float,
    *,
    window_s: float = DEFAULT_WINDOW_S,
    threshold: float = DEFAULT_THRESHOLD,
    closing_s: float = DEFAULT_CLOSING_S,
    combine: str = "or",
) -> np.ndarray:
    """Binary "moving" mask of Figure 5.

    Parameters
    ----------
    gyr
        Angular velocity of the driver sensor(s), rad/s: (N, 3), or a sequence of (N, 3)
        arrays / an (S, N, 3) array whose normalised curves are averaged (see
        :func:`activity_curves`).
    sampling_rate_hz
        Sampling rate, Hz (> 0).
    window_s
        Window of the moving standard deviation, s.
    threshold
        A sample is active for a curve when ``curve > threshold`` (finite, ``>= 0``).
    closing_s
        Length of the morphological closing, s: ``round(closing_s * sampling_rate_hz)``
        samples passed to :func:`close_mask` (so False gaps shorter than that between
        active samples are filled); 0 disables the closing.
    combine
        ``"or"`` (default: active when either curve is above the threshold), ``"and"``
        (both), ``"modulus"`` (squared modulus only) or ``"movstd"`` (moving std only).

    Returns
    -------
    numpy.ndarray
        Boolean mask, shape (N,).  All False if the driver sensors do not move at all.

    Raises
    ------
    ValueError
        For invalid data (see :func:`activity_curves`), a negative or non-finite
        ``threshold`` or ``closing_s``, or an unknown ``combine``.
    """
    threshold, closing_samples = _mask_settings(threshold, closing_s, combine, sampling_rate_hz)
    curves = activity_curves(gyr, sampling_rate_hz, window_s=window_s)
    return _thresholded(curves, threshold, closing_samples, combine)


def curves_mask(
    curves: ActivityCurves,
    sampling_rate_hz: float,
    *,
    threshold: float = DEFAULT_THRESHOLD,
    closing_s: float = DEFAULT_CLOSING_S,
    combine: str = "or",
) -> np.ndarray:
    """The Figure 5 mask of curves already computed: :func:`activity_mask` after its curves.

    Parameters
    ----------
    curves
        :func:`activity_curves`, or a group of :func:`sensor_activity_curves`
        (:meth:`ActivityCurves.averaged`); arrays of shape (N,).
    sampling_rate_hz, threshold, closing_s, combine
        As for :func:`activity_mask`.

    Returns
    -------
    numpy.ndarray
        Boolean mask, shape (N,).

    Raises
    ------
    ValueError
        As for :func:`activity_mask`, for the parameters.
    """
    threshold, closing_samples = _mask_settings(threshold, closing_s, combine, sampling_rate_hz)
    return _thresholded(curves, threshold, closing_samples, combine)


def _mask_settings(threshold: float, closing_s: float, combine: str, sampling_rate_hz: float) -> tuple[float, int]:
    """Checked ``threshold`` and the closing length in samples."""
    if combine not in COMBINE_MODES:
        raise ValueError(f"combine must be one of {COMBINE_MODES}, got {combine!r}")
    threshold = float(threshold)
    if not np.isfinite(threshold) or threshold < 0.0:
        raise ValueError(f"threshold must be a non-negative finite number, got {threshold!r}")
    closing_s = checks.positive(closing_s, "closing_s", allow_zero=True)
    return threshold, round(closing_s * checks.sampling_rate(sampling_rate_hz))


def _thresholded(curves: ActivityCurves, threshold: float, closing_samples: int, combine: str) -> np.ndarray:
    above_modulus = curves.squared_modulus > threshold
    above_movstd = curves.squared_moving_std > threshold
    if combine == "or":
        raw = above_modulus | above_movstd
    elif combine == "and":
        raw = above_modulus & above_movstd
    elif combine == "modulus":
        raw = above_modulus
    else:
        raw = above_movstd
    return close_mask(raw, closing_samples)


def trim_span(mask: np.ndarray) -> slice:
    """Slice from the first to the last active sample, inclusive (Figure 5 "trimmed data").

    Parameters
    ----------
    mask
        Boolean mask, shape (N,).

    Returns
    -------
    slice
        ``slice(first, last + 1)``.

    Raises
    ------
    ValueError
        If the mask has no True sample.
    """
    active = np.flatnonzero(_as_mask(mask))
    if active.size == 0:
        raise ValueError("mask has no active sample: nothing to trim to (no movement detected)")
    return slice(int(active[0]), int(active[-1]) + 1)


# --------------------------------------------------------------------------- drivers


def segmentation_drivers(
    test: str,
    side: str,
    *,
    rules: Mapping[str, Mapping[str, Sequence[tuple[str, str]]]] | None = None,
) -> tuple[tuple[str, str], ...]:
    """Sensors whose gyroscopes drive the segmentation of a sensor in a test.

    Parameters
    ----------
    test
        Test name, e.g. ``"T4"``.
    side
        Side of the sensor being segmented: ``"left"``, ``"right"`` or ``"none"`` (midline
        and upper-body sensors), as keys of ``rules[test]``.
    rules
        ``rules[test][side]`` -> sequence of ``(segment, side)`` pairs; default
        :data:`analysis.protocol.PAPER_SEGMENTATION_DRIVERS` (T1-T3: chest; T4, T5: the shank on the same
        side, both shanks for ``"none"``; T6: both shanks, averaged).

    Returns
    -------
    tuple of (str, str)
        The ``(segment, side)`` pairs; with several, their curves are averaged (pass their
        gyroscopes together to :func:`activity_mask`).

    Raises
    ------
    ValueError
        If ``test`` has no rule (T0, quiet stance, is not segmented) or ``side`` has no rule
        for that test.
    """
    rules = PAPER_SEGMENTATION_DRIVERS if rules is None else rules
    if test not in rules:
        raise ValueError(
            f"no segmentation rule for test {test!r} (known: {sorted(rules)}); "
            "T0 (quiet stance) is not segmented"
        )
    by_side = rules[test]
    if side not in by_side:
        raise ValueError(
            f"no segmentation rule for side {side!r} in test {test!r} (known: {sorted(by_side)})"
        )
    drivers = tuple((str(segment), str(driver_side)) for segment, driver_side in by_side[side])
    if not drivers:
        raise ValueError(f"the rule for test {test!r}, side {side!r} lists no driver sensor")
    return drivers
