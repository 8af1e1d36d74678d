"""The constant-size state of a repetition (issue 13): the same figures as the whole rotation path.

``reduce_repetition`` keeps, of a repetition's block-averaged rotation path, only the rows on or
near its convex hull (``_hull_points``) and no accelerometer direction beside a rotation path;
``compact=False`` keeps the state as it was (every block average, every direction).  Every
range of motion must be the same number to the last bit.
"""

import re
from functools import partial
from itertools import combinations

import numpy as np
import pytest
from scipy.spatial import ConvexHull
from scipy.spatial.transform import Rotation

from analysis import paths
from analysis.frames import STANDARD_GRAVITY_M_S2 as G
from analysis.method.calibration import (
    MAX_DIRECTIONS_PER_REPETITION,
    CalibrationError,
    _gyro_range_of_motion_deg,
    _hull_points,
    _range_of_motion_deg,
    _third_moment,
    calibrate_from_moments,
    combine,
    fit_plane,
    reduce_repetition,
    reduce_repetitions,
)

RATE_HZ = 100.0
DOWN = np.array([0.0, 0.0, 1.0])
RIGHT = np.array([0.0, 1.0, 0.0])


def random_directions(rng, n=200):
    directions = rng.normal(size=(n, 3))
    return directions / np.linalg.norm(directions, axis=1, keepdims=True)


def widths(path, directions):
    """``ptp(path @ y)`` for each direction, as ``_gyro_range_of_motion_deg`` computes one."""
    return np.array([np.ptp(path @ y) for y in directions])


def swing(rng, n=300, amplitude_deg=35.0, noise=0.02, mounting=None):
    """Specific force and angular velocity of a segment pitching about +y (body: x forward, z down)."""
    t = np.arange(n) / RATE_HZ
    omega = 2.0 * np.pi / (n / RATE_HZ)
    phase = rng.uniform(0.0, np.pi)
    theta = np.radians(amplitude_deg) * np.sin(omega * t + phase)
    rate = np.radians(amplitude_deg) * omega * np.cos(omega * t + phase)
    acc = np.column_stack([G * np.sin(theta), np.zeros(n), -G * np.cos(theta)]) + 0.3 * rng.normal(size=(n, 3))
    gyr = np.column_stack([np.zeros(n), rate, np.zeros(n)]) + noise * rng.normal(size=(n, 3))
    mounting = np.eye(3) if mounting is None else mounting
    return acc @ mounting, gyr @ mounting


def both_states(rng, count=5, **kwargs):
    """The compact moments and the moments as before (``compact=False``) of ``count`` repetitions."""
    data = [swing(rng, **kwargs) for _ in range(count)]
    compact = [reduce_repetition(acc, gyr, sampling_rate_hz=RATE_HZ, compact="hull") for acc, gyr in data]
    full = [reduce_repetition(acc, gyr, sampling_rate_hz=RATE_HZ, compact=False) for acc, gyr in data]
    return compact, full


# --- the hull rows --------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(6))
def test_hull_rows_give_every_width_of_a_random_path_to_the_last_bit(seed):
    rng = np.random.default_rng(seed)
    for n in (5, 6, 17, 64, 255, 256):
        steps = rng.normal(size=(n, 3)) * rng.uniform(1e-3, 10.0, 3)  # anisotropic, as a pitch path is
        path = np.cumsum(steps, axis=0) + rng.normal(scale=100.0, size=3)  # far from the origin too
        kept = _hull_points(path)
        assert set(map(tuple, path[ConvexHull(path).vertices])) <= set(map(tuple, kept))  # every vertex kept
        assert set(map(tuple, kept)) <= set(map(tuple, path))  # rows of the path, nothing new
        directions = random_directions(rng)
        np.testing.assert_array_equal(widths(kept, directions), widths(path, directions))
        # the extreme rows along the axes and their diagonals too (directions a hull is tested by)
        diagonals = np.array([[1.0, 1.0, 0.0], [0.0, 1.0, -1.0], [1.0, -1.0, 1.0]])
        axes = np.vstack([np.eye(3), diagonals / np.linalg.norm(diagonals, axis=1, keepdims=True)])
        np.testing.assert_array_equal(widths(kept, axes), widths(path, axes))


def test_hull_rows_keep_their_order_and_drop_the_interior():
    rng = np.random.default_rng(7)
    path = rng.normal(size=(256, 3))  # a ball: most rows inside
    kept = _hull_points(path)
    positions = [int(np.flatnonzero((path == row).all(axis=1))[0]) for row in kept]
    assert positions == sorted(positions)
    assert len(kept) < len(path) // 2


def test_degenerate_paths_keep_every_row():
    rng = np.random.default_rng(8)
    few = rng.normal(size=(4, 3))
    assert _hull_points(few) is few
    line = np.outer(np.cumsum(rng.normal(size=50)), [0.3, -0.5, 0.8])  # a pure hinge: collinear
    assert _hull_points(line) is line
    plane = np.column_stack([rng.normal(size=(40, 2)), np.zeros(40)]) @ Rotation.random(random_state=1).as_matrix()
    kept = _hull_points(plane)  # coplanar up to rounding: qhull refuses (every row) or keeps the near-flat rows
    directions = random_directions(rng)
    np.testing.assert_array_equal(widths(kept, directions), widths(plane, directions))
    still = np.zeros((30, 3))  # no rotation at all
    assert _hull_points(still) is still
    infinite = rng.normal(size=(30, 3))
    infinite[3, 1] = np.inf
    assert _hull_points(infinite) is infinite


def test_a_flat_path_through_reduce_repetition_gives_the_same_range():
    rng = np.random.default_rng(9)
    acc, _ = swing(rng)
    rate = np.radians(40.0) * np.cos(np.linspace(0.0, 2.0 * np.pi, 300))
    hinge = np.column_stack([np.zeros(300), rate, np.zeros(300)])  # exactly one axis: a collinear path
    compact = reduce_repetition(acc, hinge, sampling_rate_hz=RATE_HZ, compact="hull")
    full = reduce_repetition(acc, hinge, sampling_rate_hz=RATE_HZ, compact=False)
    np.testing.assert_array_equal(compact.rotation_paths[0], full.rotation_paths[0])
    assert compact.directions.shape == (0, 3)


# --- the moments ----------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(4))
def test_every_subset_calibrates_to_the_same_numbers_as_with_the_whole_path(seed):
    rng = np.random.default_rng(seed)
    mounting = Rotation.random(random_state=seed).as_matrix()
    compact, full = both_states(rng, mounting=mounting)
    vertical, hint = mounting.T @ DOWN, mounting.T @ RIGHT
    for k in range(1, 6):
        for subset in combinations(range(5), k):
            a = calibrate_from_moments(vertical, [compact[i] for i in subset], right_axis=hint)
            b = calibrate_from_moments(vertical, [full[i] for i in subset], right_axis=hint)
            assert a.range_of_motion_source == b.range_of_motion_source == "gyroscope"
            assert a.quality() == b.quality()
            np.testing.assert_array_equal(a.matrix, b.matrix)
    for part, whole in zip(compact, full):  # the sums are untouched
        for name in ("acc_second_moment", "gyr_second_moment", "acc_sum", "gyr_third_moment"):
            np.testing.assert_array_equal(getattr(part, name), getattr(whole, name))
        assert part.directions.shape == (0, 3) and whole.directions.shape[0] == MAX_DIRECTIONS_PER_REPETITION
        assert len(part.rotation_paths[0]) < len(whole.rotation_paths[0])


def test_the_range_along_any_direction_is_that_of_the_whole_path():
    rng = np.random.default_rng(11)
    compact, full = both_states(rng, count=3, noise=0.2)
    for y in random_directions(rng, 100):
        assert _gyro_range_of_motion_deg(combine(compact).rotation_paths, y) == \
            _gyro_range_of_motion_deg(combine(full).rotation_paths, y)


@pytest.mark.parametrize("seed", range(3))
def test_rotated_compact_moments_are_the_rotated_whole_moments(seed):
    rng = np.random.default_rng(20 + seed)
    compact, full = both_states(rng, count=3)
    rotation = Rotation.random(random_state=seed).as_matrix()
    a, b = combine(compact).rotated(rotation), combine(full).rotated(rotation)
    for y in random_directions(rng, 100):
        assert _gyro_range_of_motion_deg(a.rotation_paths, y) == _gyro_range_of_motion_deg(b.rotation_paths, y)
    vertical, hint = rotation @ DOWN, rotation @ RIGHT
    assert calibrate_from_moments(vertical, a, right_axis=hint).quality() == \
        calibrate_from_moments(vertical, b, right_axis=hint).quality()


def test_without_a_rotation_path_the_directions_are_kept():
    rng = np.random.default_rng(12)
    acc, gyr = swing(rng)
    no_gyr = reduce_repetition(acc)
    no_rate = reduce_repetition(acc, gyr)  # a gyroscope without sampling rate: no path either
    for moments in (no_gyr, no_rate):
        assert moments.rotation_paths == ()
        np.testing.assert_array_equal(moments.directions, reduce_repetition(acc, compact=False).directions)
        assert moments.directions.shape[0] == MAX_DIRECTIONS_PER_REPETITION
    assert calibrate_from_moments(DOWN, no_rate, right_axis=RIGHT).range_of_motion_source == "accelerometer"


def test_a_union_with_and_without_gyroscope_is_judged_on_the_part_without():
    """The one change of behaviour: the directions of a repetition with a rotation path are not kept.

    A union of a part with a gyroscope and one without has no gyroscope figures (as before); its
    accelerometer range (in the union's plane) is now read from the directions of the part without
    a rotation path only; before, from both parts' directions.
    """
    rng = np.random.default_rng(13)
    gyro_data = [swing(rng) for _ in range(2)]
    acc_data = [swing(rng, amplitude_deg=15.0)[0] for _ in range(2)]
    with_gyr = [reduce_repetition(acc, gyr, sampling_rate_hz=RATE_HZ) for acc, gyr in gyro_data]
    acc_only = [reduce_repetition(acc) for acc in acc_data]
    union = combine(with_gyr + acc_only)
    assert union.gyr_second_moment is None and union.rotation_paths == ()
    np.testing.assert_array_equal(union.directions, combine(acc_only).directions)
    mixed = calibrate_from_moments(DOWN, union, right_axis=RIGHT)
    assert mixed.range_of_motion_source == "accelerometer"
    plane_normal = fit_plane(union.acc_second_moment / union.n_samples)[1][:, 2]
    assert mixed.range_of_motion_deg == _range_of_motion_deg(combine(acc_only).directions, plane_normal, DOWN)
    before = combine([reduce_repetition(acc, gyr, sampling_rate_hz=RATE_HZ, compact=False) for acc, gyr in gyro_data]
                     + [reduce_repetition(acc, compact=False) for acc in acc_data])
    assert before.directions.shape[0] == 4 * MAX_DIRECTIONS_PER_REPETITION  # the state before kept them all
    old = calibrate_from_moments(DOWN, before, right_axis=RIGHT)
    assert old.range_of_motion_deg == _range_of_motion_deg(before.directions, plane_normal, DOWN)
    assert old.range_of_motion_deg > mixed.range_of_motion_deg + 5.0  # the 35 deg swings no longer counted
    np.testing.assert_array_equal(old.matrix, mixed.matrix)  # the calibration itself is the same
    # a union of parts that all have a rotation path keeps no direction and is judged by the gyroscope
    gyro_union = combine(with_gyr)
    assert gyro_union.directions.shape == (0, 3)
    assert calibrate_from_moments(DOWN, gyro_union, right_axis=RIGHT).range_of_motion_source == "gyroscope"


def test_the_state_is_small():
    rng = np.random.default_rng(14)
    compact, full = both_states(rng, count=5)

    def array_bytes(moments):
        return sum(value.nbytes for value in (moments.acc_second_moment, moments.directions, moments.gyr_second_moment,
                                              moments.acc_sum, moments.gyr_third_moment, *moments.rotation_paths))

    small, large = (sum(array_bytes(m) for m in state) for state in (compact, full))
    assert small < large / 2.5
    assert all(path.base is None or path.base.size <= 3 * MAX_DIRECTIONS_PER_REPETITION
               for m in compact for path in m.rotation_paths)  # no view holding the samples alive


# --- the third moment -----------------------------------------------------------------


@pytest.mark.parametrize("n", [1, 2, 7, 300, 5000])
def test_third_moment_is_einsums_to_rounding(n):
    rng = np.random.default_rng(n)
    gyr = rng.normal(scale=3.0, size=(n, 3))
    expected = np.einsum("ni,nj,nk->ijk", gyr, gyr, gyr)
    scale = float((np.abs(gyr) ** 3).sum())  # the sums' rounding is relative to the sum of magnitudes
    for samples in (gyr, np.asfortranarray(gyr)):
        np.testing.assert_allclose(_third_moment(samples), expected, rtol=0, atol=64 * np.finfo(float).eps * scale)
    # symmetric in its three indices, as the tensor is (to rounding: (w_i w_j) w_k and (w_i w_k) w_j differ)
    third = _third_moment(gyr)
    for axes in ((1, 0, 2), (0, 2, 1), (2, 1, 0)):
        np.testing.assert_allclose(third, third.transpose(axes), rtol=0, atol=64 * np.finfo(float).eps * scale)


def test_third_moment_of_a_stack_is_each_sensors():
    rng = np.random.default_rng(5)
    stack = rng.normal(size=(4, 250, 3))
    together = _third_moment(stack)
    for sensor, expected in zip(stack, together):
        np.testing.assert_array_equal(_third_moment(sensor), expected)
    # a known answer: one sample (1, 2, 3) gives w_i w_j w_k
    w = np.array([[1.0, 2.0, 3.0]])
    np.testing.assert_array_equal(_third_moment(w), np.einsum("i,j,k->ijk", w[0], w[0], w[0]))


# --- the default study ----------------------------------------------------------------


@pytest.mark.skipif(not (paths.DEFAULT_STUDY / "recordings.csv").exists(), reason="make data writes the default study")
def test_default_study_ranges_are_those_of_the_whole_paths(monkeypatch):
    """One subject of the default study, reduced both ways: every subset's figures are the same numbers."""
    from analysis.layout import load_study
    from analysis.study import reduce as reduce_module

    study = load_study(paths.DEFAULT_STUDY, load_recordings=False)
    subject = study.subjects["subject_id"].iloc[0]
    rows = study.recordings[study.recordings["subject_id"] == subject]
    recordings = [study.load_recording(row.subject_id, row.test, row.repetition) for row in rows.itertuples()]
    monkeypatch.setattr(reduce_module, "reduce_repetitions", partial(reduce_repetitions, compact="hull"))
    compact = reduce_module.ReducedStudy.concat(reduce_module.reduce_recording(r, study.sensors) for r in recordings)
    monkeypatch.setattr(reduce_module, "reduce_repetitions", partial(reduce_repetitions, compact=False))
    full = reduce_module.ReducedStudy.concat(reduce_module.reduce_recording(r, study.sensors) for r in recordings)
    assert compact.moments.keys() == full.moments.keys() and len(compact.moments) > 100
    kept = np.array([len(m.rotation_paths[0]) for m in compact.moments.values()])
    rows_before = np.array([len(m.rotation_paths[0]) for m in full.moments.values()])
    assert np.median(kept) < 0.6 * np.median(rows_before)  # measured: about 90 of 224 rows
    groups = {}
    for (subject_id, sensor_id, test, repetition) in compact.moments:
        groups.setdefault((subject_id, sensor_id, test), []).append(repetition)
    compared = 0
    for (subject_id, sensor_id, test), labels in groups.items():
        vertical = compact.verticals[(subject_id, sensor_id)]
        hint = study.right_axis_vector(sensor_id)
        for k in (1, 2, len(labels)):
            for subset in combinations(sorted(labels), k):
                keys = [(subject_id, sensor_id, test, label) for label in subset]
                try:
                    a = calibrate_from_moments(vertical, [compact.moments[key] for key in keys], right_axis=hint)
                except CalibrationError as error:
                    with pytest.raises(CalibrationError, match=re.escape(str(error))):
                        calibrate_from_moments(vertical, [full.moments[key] for key in keys], right_axis=hint)
                    continue
                b = calibrate_from_moments(vertical, [full.moments[key] for key in keys], right_axis=hint)
                assert a.quality() == b.quality(), (subject_id, sensor_id, test, subset)
                compared += 1
    assert compared > 500


def test_the_default_state_drops_only_the_directions_beside_a_path():
    rng = np.random.default_rng(7)
    acc, gyr = rng.normal(size=(400, 3)), rng.normal(size=(400, 3))
    default = reduce_repetition(acc, gyr, sampling_rate_hz=RATE_HZ)
    full = reduce_repetition(acc, gyr, sampling_rate_hz=RATE_HZ, compact="none")
    hull = reduce_repetition(acc, gyr, sampling_rate_hz=RATE_HZ, compact=True)
    assert default.directions.shape == (0, 3) and full.directions.shape[0] > 0
    np.testing.assert_array_equal(default.rotation_paths[0], full.rotation_paths[0])  # every block kept
    assert len(hull.rotation_paths[0]) < len(full.rotation_paths[0])
    with pytest.raises(CalibrationError, match="compact must be"):
        reduce_repetition(acc, gyr, sampling_rate_hz=RATE_HZ, compact="smallest")
