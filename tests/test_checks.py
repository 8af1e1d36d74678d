"""The shared input checks and the error family."""

import numpy as np
import pytest

from analysis import checks
from analysis.errors import AnalysisError, CalibrationError, InputError, ReaderError, StudyError


def test_error_family():
    for error in (InputError, StudyError, CalibrationError, ReaderError):
        assert issubclass(error, AnalysisError) and issubclass(error, ValueError)
    assert len({InputError, StudyError, CalibrationError, ReaderError}) == 4


def test_vectors_accepts_and_refuses():
    data = [[0.0, 0.0, 9.81], [0.1, 0.0, 9.8]]
    out = checks.vectors(data, "acc", min_samples=2)
    assert out.shape == (2, 3) and out.dtype == float
    with pytest.raises(InputError, match=r"acc: expected an \(N, 3\) array, got shape \(2, 2\)"):
        checks.vectors([[0.0, 1.0], [1.0, 2.0]], "acc")
    with pytest.raises(InputError, match="acc: 2 samples, fewer than the 3 needed"):
        checks.vectors(data, "acc", min_samples=3)
    bad = np.zeros((5, 3))
    bad[3, 1] = np.nan
    bad[4, 0] = np.inf
    with pytest.raises(CalibrationError, match=r"gyr: 2 samples with NaN or infinite values \(first at row 3\)"):
        checks.vectors(bad, "gyr", error=CalibrationError)
    with pytest.raises(InputError, match="ragged: not an array: its rows have different lengths"):
        checks.vectors([[1, 2, 3], [1, 2]], "ragged")
    with pytest.raises(InputError, match="not a numeric array"):
        checks.vectors([["a", "b", "c"]], "text")


def test_signal_shapes():
    assert checks.signal([1.0, 2.0, 3.0], "x").shape == (3, 1)
    assert checks.signal(np.ones((4, 2)), "x").shape == (4, 2)
    with pytest.raises(InputError, match="expected an"):
        checks.signal(np.ones((2, 2, 2)), "x")
    with pytest.raises(InputError, match="fewer than the 5 needed"):
        checks.signal(np.ones(4), "x", min_samples=5)


@pytest.mark.parametrize("value", [0.0, -1.0, np.nan, np.inf, "fast", None])
def test_positive_refuses(value):
    with pytest.raises(InputError):
        checks.positive(value, "window_s")


def test_positive_and_rates():
    assert checks.positive(0.2, "window_s") == 0.2
    assert checks.positive(0.0, "closing_s", allow_zero=True) == 0.0
    assert checks.sampling_rate(100) == 100.0
    with pytest.raises(InputError, match="sampling_rate_hz must be a positive finite number"):
        checks.sampling_rate(0)
    assert checks.non_negative_int(np.int64(3), "n") == 3
    for bad in (True, 1.5, -1):
        with pytest.raises(InputError):
            checks.non_negative_int(bad, "n")


def test_fixed_shape_copies_freezes_and_refuses():
    source = np.arange(6.0).reshape(2, 3)
    out = checks.fixed_shape(source, "mean", (2, 3))
    assert out.dtype == float and not out.flags.writeable
    source[0, 0] = 99.0  # the caller's array changes, the checked copy does not
    assert out[0, 0] == 0.0
    with pytest.raises(ValueError, match="read-only"):
        out[0, 0] = 1.0
    assert checks.fixed_shape([1, 2], "sd", (2,)).tolist() == [1.0, 2.0]
    with pytest.raises(InputError, match=r"mean: expected shape \(3, 2\), got \(2, 3\)"):
        checks.fixed_shape(source, "mean", (3, 2))
    with pytest.raises(InputError, match="sd: NaN or infinite values"):
        checks.fixed_shape([1.0, np.inf], "sd", (2,))
    with pytest.raises(CalibrationError, match="not a numeric array"):
        checks.fixed_shape([["a"]], "x", (1, 1), error=CalibrationError)


@pytest.mark.parametrize(
    ("mask", "expected"),
    [
        ([], []),
        ([0, 0, 0], []),
        ([1, 1, 1], [[0, 3]]),
        ([0, 1, 1, 0, 1], [[1, 3], [4, 5]]),
        ([1, 0, 0, 1], [[0, 1], [3, 4]]),
    ],
)
def test_runs_half_open(mask, expected):
    got = checks.runs(np.asarray(mask, dtype=bool))
    assert got.shape == (len(expected), 2)
    assert got.tolist() == expected
    # each run covers exactly the True samples
    rebuilt = np.zeros(len(mask), dtype=bool)
    for start, stop in got:
        rebuilt[start:stop] = True
    assert rebuilt.tolist() == [bool(v) for v in mask]


def test_runs_refuses_2d():
    with pytest.raises(InputError, match="1-D"):
        checks.runs(np.ones((2, 2), dtype=bool))


def test_imu_samples_pairs_two_sensors_of_equal_length():
    acc, gyr = checks.imu_samples(np.zeros((4, 3)), np.ones((4, 3)))
    assert acc.shape == gyr.shape == (4, 3)
    with pytest.raises(InputError, match=r"same shape, got \(4, 3\) and \(5, 3\)"):
        checks.imu_samples(np.zeros((4, 3)), np.zeros((5, 3)))
    with pytest.raises(InputError, match="acc: 1 samples, fewer than the 2 needed"):
        checks.imu_samples(np.zeros((1, 3)), np.zeros((1, 3)))


def test_axis_accepts_sensors_csv_names_and_vectors():
    np.testing.assert_array_equal(checks.axis("+y", "right_axis"), [0.0, 1.0, 0.0])
    np.testing.assert_array_equal(checks.axis("-z", "right_axis"), [0.0, 0.0, -1.0])
    np.testing.assert_array_equal(checks.axis(" X ", "right_axis"), [1.0, 0.0, 0.0])
    np.testing.assert_array_equal(checks.axis(np.str_("-x"), "right_axis"), [-1.0, 0.0, 0.0])
    np.testing.assert_array_equal(checks.axis([0, 2, 0], "right_axis"), [0.0, 2.0, 0.0])  # not normalised
    with pytest.raises(InputError, match=r"right_axis: '\+w' is neither an axis"):
        checks.axis("+w", "right_axis")
    for bad in ([0, 0, 0], [1, 0], [np.inf, 0, 0], None, {"y": 1}):
        with pytest.raises(CalibrationError, match="right_axis must be an axis"):
            checks.axis(bad, "right_axis", error=CalibrationError)


def test_complex_and_ragged_arrays_are_named():
    with pytest.raises(InputError, match="acc: complex values"):
        checks.vectors(np.ones((4, 3)) * 1j, "acc")
    with pytest.raises(InputError, match="acc: not an array: its rows have different lengths"):
        checks.vectors([[1, 2, 3], [1, 2, 3], [4]], "acc")


def test_vector_stacks_is_the_vectors_rule_for_every_sensor_at_once():
    vector_stacks = checks.vector_stacks
    stack = np.zeros((3, 5, 3))
    assert vector_stacks(stack.astype(int), "acc").dtype == np.float64
    with pytest.raises(InputError, match=r"acc: expected an \(S, M, 3\) array, got shape \(5, 3\)"):
        vector_stacks(stack[0], "acc")
    stack[2, 1, 0] = np.nan
    with pytest.raises(InputError, match=r"acc\[2\]: 1 samples with NaN or infinite values \(first at row 1\)"):
        vector_stacks(stack, "acc")
    with pytest.raises(InputError, match=r"acc\[0\]: 5 samples, fewer than the 6 needed"):
        vector_stacks(np.zeros((2, 5, 3)), "acc", min_samples=6)
