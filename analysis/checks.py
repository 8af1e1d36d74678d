"""The input checks shared by every function of the package, written once.

Each check returns the validated value or raises an :class:`~analysis.errors.AnalysisError`
subclass whose message names the argument and the problem.  Data come back as float64 arrays:
the caller's own array when it already is one (no copy; the checks never write to it), else a
new array.  ``error`` selects the subclass where the caller's context
makes a more specific one right (e.g. :class:`~analysis.errors.CalibrationError` for the samples
of a calibration); the default is :class:`~analysis.errors.InputError`.

Run lengths follow one convention everywhere: :func:`runs` gives half-open ``[start, stop)``
sample indices.
"""

from __future__ import annotations

import numpy as np

from analysis.errors import AnalysisError, InputError
from analysis.frames import parse_axis

__all__ = [
    "axis",
    "imu_samples",
    "fixed_shape",
    "non_negative_int",
    "positive",
    "row_number",
    "runs",
    "sampling_rate",
    "signal",
    "vectors",
]


def positive(value: float, name: str, *, allow_zero: bool = False, error: type[AnalysisError] = InputError) -> float:
    """A positive (or, with ``allow_zero``, non-negative) finite number.

    Parameters
    ----------
    value : float
        The value to check.
    name : str
        The argument's name, used in the message.
    allow_zero : bool
        Accept 0.
    error : type
        The :class:`~analysis.errors.AnalysisError` subclass to raise.

    Returns
    -------
    float
        ``value`` as a float.
    """
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise error(f"{name} must be a number, got {value!r}") from None
    if not np.isfinite(number) or number < 0.0 or (number == 0.0 and not allow_zero):
        kind = "non-negative" if allow_zero else "positive"
        raise error(f"{name} must be a {kind} finite number, got {value!r}")
    return number


def sampling_rate(sampling_rate_hz: float, *, error: type[AnalysisError] = InputError) -> float:
    """A sampling rate in Hz: a positive finite number.

    Parameters
    ----------
    sampling_rate_hz : float
        The rate to check.
    error : type
        The :class:`~analysis.errors.AnalysisError` subclass to raise.

    Returns
    -------
    float
        The rate as a float.
    """
    return positive(sampling_rate_hz, "sampling_rate_hz", error=error)


def non_negative_int(value: int, name: str, *, error: type[AnalysisError] = InputError) -> int:
    """A non-negative integer (``bool`` is refused).

    Parameters
    ----------
    value : int
        The value to check.
    name : str
        The argument's name, used in the message.
    error : type
        The :class:`~analysis.errors.AnalysisError` subclass to raise.

    Returns
    -------
    int
        ``value`` as an int.
    """
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise error(f"{name} must be an integer, got {value!r}")
    if value < 0:
        raise error(f"{name} must be non-negative, got {value}")
    return int(value)


def _as_float_array(data: object, name: str, error: type[AnalysisError]) -> np.ndarray:
    try:
        complex_values = bool(np.iscomplexobj(data))
    except (TypeError, ValueError, AttributeError):  # not array-like: the conversion below says why
        complex_values = False
    if complex_values:
        raise error(f"{name}: complex values; real numbers are expected")
    try:
        return np.asarray(data, dtype=float)
    except (TypeError, ValueError) as exc:
        if "inhomogeneous" in str(exc):
            raise error(f"{name}: not an array: its rows have different lengths (a ragged nested sequence)") from None
        raise error(f"{name}: not a numeric array ({exc})") from None


def axis(value: object, name: str, *, error: type[AnalysisError] = InputError) -> np.ndarray:
    """A direction in the sensor frame: an axis as ``sensors.csv`` writes it, or a 3-vector.

    Parameters
    ----------
    value : str or array_like
        ``"+y"``, ``"-z"``, ``"x"`` ... (:func:`analysis.frames.parse_axis`), or a finite non-zero
        3-vector.
    name : str
        The argument's name, used in the message.
    error : type
        The :class:`~analysis.errors.AnalysisError` subclass to raise.

    Returns
    -------
    numpy.ndarray
        The vector (3,), float64 (a unit vector for an axis name; a given vector is not normalised).
    """
    if isinstance(value, str):
        try:
            return parse_axis(value)
        except ValueError:
            raise error(f"{name}: {value!r} is neither an axis ('+x', '-y', 'z', ...) nor a 3-vector") from None
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        array = np.zeros(0)
    if array.shape != (3,) or not np.all(np.isfinite(array)) or not np.any(array):
        raise error(f"{name} must be an axis ('+x', '-y', 'z', ...) or a finite non-zero 3-vector, got {value!r}")
    return array


def _enough_finite_samples(array: np.ndarray, name: str, min_samples: int, error: type[AnalysisError]) -> np.ndarray:
    if array.shape[0] < min_samples:
        raise error(f"{name}: {array.shape[0]} samples, fewer than the {min_samples} needed")
    bad = ~np.isfinite(array)
    if bad.any():
        rows = np.flatnonzero(bad.any(axis=1))
        raise error(f"{name}: {rows.size} samples with NaN or infinite values (first at row {rows[0]})")
    return array


def vectors(
    data: object, name: str, *, min_samples: int = 1, error: type[AnalysisError] = InputError
) -> np.ndarray:
    """Samples of a 3-axis sensor: a finite ``(N, 3)`` array with ``N >= min_samples``.

    The parameters are those of :func:`signal`; the result is a float64 ``(N, 3)`` array.
    """
    array = _as_float_array(data, name, error)
    if array.ndim != 2 or array.shape[1] != 3:
        raise error(f"{name}: expected an (N, 3) array, got shape {array.shape}")
    return _enough_finite_samples(array, name, min_samples, error)


def vector_stacks(
    data: object, name: str, *, min_samples: int = 1, error: type[AnalysisError] = InputError
) -> np.ndarray:
    """Samples of S 3-axis sensors recorded together: a finite ``(S, M, 3)`` array with ``M >= min_samples``.

    The rule of :func:`vectors` for every sensor at once; the first sensor that breaks it is
    named ``name[s]`` with the message :func:`vectors` gives it.

    Parameters
    ----------
    data : array_like
        (S, M, 3) values, or a sequence of S equal-shape (M, 3) arrays.
    name : str
        The argument's name, used in the messages.
    min_samples : int
        The least number of samples of each sensor.
    error : type
        The :class:`~analysis.errors.AnalysisError` subclass to raise.

    Returns
    -------
    numpy.ndarray
        The float64 (S, M, 3) array.
    """
    array = _as_float_array(data, name, error)
    if array.ndim != 3 or array.shape[2] != 3:
        raise error(f"{name}: expected an (S, M, 3) array, got shape {array.shape}")
    if array.shape[1] < min_samples or not np.isfinite(array).all():
        for number, sensor in enumerate(array):  # the first bad sensor's message
            vectors(sensor, f"{name}[{number}]", min_samples=min_samples, error=error)
    return array


def imu_samples(acc: object, gyr: object, *, min_samples: int = 2,
                error: type[AnalysisError] = InputError) -> tuple[np.ndarray, np.ndarray]:
    """One sensor's accelerometer and gyroscope samples: two finite ``(N, 3)`` arrays of equal N.

    Parameters
    ----------
    acc, gyr : array_like
        Specific force (m/s^2) and angular velocity (rad/s), one row per sample.
    min_samples : int
        The least number of samples accepted.
    error : type
        The :class:`~analysis.errors.AnalysisError` subclass to raise.

    Returns
    -------
    tuple of numpy.ndarray
        ``acc`` and ``gyr`` as by :func:`vectors`.
    """
    acc = vectors(acc, "acc", min_samples=min_samples, error=error)
    gyr = vectors(gyr, "gyr", min_samples=min_samples, error=error)
    if acc.shape != gyr.shape:
        raise error(f"acc and gyr must have the same shape, got {acc.shape} and {gyr.shape}")
    return acc, gyr


def signal(
    data: object, name: str, *, min_samples: int = 1, error: type[AnalysisError] = InputError
) -> np.ndarray:
    """A finite signal of shape ``(N,)`` or ``(N, k)``, returned as ``(N, k)`` with ``k >= 1``.

    Parameters
    ----------
    data : array_like
        The signal.
    name : str
        The argument's name, used in the message.
    min_samples : int
        The least number of samples accepted.
    error : type
        The :class:`~analysis.errors.AnalysisError` subclass to raise.

    Returns
    -------
    numpy.ndarray
        A float64 array of shape ``(N, k)`` (the input itself when it already is one).
    """
    array = _as_float_array(data, name, error)
    if array.ndim == 1:
        array = array[:, None]
    if array.ndim != 2 or array.shape[1] == 0:
        raise error(f"{name}: expected an (N,) or (N, k) array, got shape {np.shape(data)}")
    return _enough_finite_samples(array, name, min_samples, error)


def fixed_shape(
    data: object, name: str, shape: tuple[int, ...], *, error: type[AnalysisError] = InputError
) -> np.ndarray:
    """A finite array of exactly ``shape``, returned as a read-only float64 copy.

    For the arrays a frozen dataclass keeps (coordinate trajectories, template
    coefficients): the copy cannot be changed by the caller, nor through the object.

    Parameters
    ----------
    data : array_like
        The values.
    name : str
        The argument's name, used in the message.
    shape : tuple of int
        The required shape.
    error : type
        The :class:`~analysis.errors.AnalysisError` subclass to raise.

    Returns
    -------
    numpy.ndarray
        A new float64 array of shape ``shape`` with ``flags.writeable`` false.
    """
    array = _as_float_array(data, name, error).copy()
    if array.shape != tuple(shape):
        raise error(f"{name}: expected shape {tuple(shape)}, got {array.shape}")
    if not np.isfinite(array).all():
        raise error(f"{name}: NaN or infinite values")
    array.setflags(write=False)
    return array


def runs(mask: object) -> np.ndarray:
    """Runs of consecutive True samples of a 1-D boolean mask.

    Parameters
    ----------
    mask : array_like of bool
        Shape ``(N,)``.

    Returns
    -------
    numpy.ndarray
        Integer array of shape ``(k, 2)``: row ``[start, stop)`` for each run, in order
        (shape ``(0, 2)`` if the mask has no True).
    """
    array = np.asarray(mask)
    if array.ndim != 1:
        raise InputError(f"mask must be 1-D, got shape {array.shape}")
    padded = np.zeros(array.shape[0] + 2, dtype=bool)
    padded[1:-1] = array
    edges = np.flatnonzero(padded[1:] != padded[:-1])  # alternately a run's start and its stop
    return edges.astype(np.intp, copy=False).reshape(-1, 2)


def row_number(index: int) -> int:
    """The row number every message gives for the 0-based data row ``index`` of a file or array.

    The one convention of the package (data/README.md): ``row N`` is the N-th data row, counting
    from 1; a file's header is not a row (in a spreadsheet or ``sed -n`` it is on line N + 1).

    Parameters
    ----------
    index : int
        The 0-based position of the row.

    Returns
    -------
    int
        ``index + 1``.
    """
    return int(index) + 1
