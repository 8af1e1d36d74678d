"""Batched calibrations (analysis.method.batch) against known answers and the per-call path."""

from itertools import combinations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from analysis.errors import InputError
from analysis.frames import STANDARD_GRAVITY_M_S2 as G
from analysis.method.batch import (
    body_axes_stack,
    comparison_angles,
    comparison_plan,
    fit_planes,
    plane_normals,
    sensor_subset_matrices,
    subset_index,
    subset_matrices,
    subset_sums,
)
from analysis.method.calibration import (
    CalibrationError,
    MotionMoments,
    body_axes,
    calibrate_from_moments,
    combine,
    fit_plane,
    reduce_repetition,
)
from analysis.method.rotations import SubsetCalibrations, incremental_angles, retest_angles, to_last_angles

LABELS = (1, 2, 3, 4, 5)


def all_subsets(labels):
    return [subset for k in range(1, len(labels) + 1) for subset in combinations(labels, k)]


def body_swing(rng, n=400, amplitude_deg=20.0, out_of_plane=0.0, noise=0.0):
    """Specific force (body frame, x forward, y right, z down) of a segment pitching about +y.

    At rest the reading is +g up, i.e. (0, 0, -g); pitching by theta tilts it in the x-z plane,
    plus a tangential acceleration in that plane; ``out_of_plane`` adds a lateral component.
    """
    theta = np.radians(amplitude_deg) * np.sin(np.linspace(0.0, 2.0 * np.pi, n) + rng.uniform(0, np.pi))
    acc = np.column_stack([G * np.sin(theta) + 2.0 * np.cos(3 * theta), np.zeros(n), -G * np.cos(theta)])
    acc[:, 1] = out_of_plane * rng.normal(size=n)
    return acc + noise * rng.normal(size=acc.shape)


def repetitions(mounting, seed, **kwargs):
    """Per-repetition moments of a sensor mounted with ``0_i R = mounting`` (d_body = R d_sensor)."""
    rng = np.random.default_rng(seed)
    return {label: reduce_repetition(body_swing(rng, **kwargs) @ mounting) for label in LABELS}


def mounting(seed):
    return Rotation.random(random_state=seed).as_matrix()


# --- known answers --------------------------------------------------------------------


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_rigid_mounting_is_recovered_exactly_from_every_subset(seed):
    truth = mounting(seed)
    moments = repetitions(truth, seed)
    hint = truth[1] + 0.3 * mounting(seed + 10)[0]  # roughly right, not exactly
    subsets = all_subsets(LABELS)
    matrices, accepted = subset_matrices(truth[2], moments, subsets, right_axis=hint)
    assert matrices.shape == (31, 3, 3) and accepted.all()
    np.testing.assert_allclose(matrices, np.broadcast_to(truth, matrices.shape), atol=1e-12)


def test_the_hint_fixes_the_sign_and_a_perpendicular_hint_is_refused():
    truth = mounting(5)
    moments = repetitions(truth, 5)
    subsets = all_subsets(LABELS)
    right, ok = subset_matrices(truth[2], moments, subsets, right_axis=truth[1])
    left, ok_left = subset_matrices(truth[2], moments, subsets, right_axis=-truth[1])
    assert ok.all() and ok_left.all()
    np.testing.assert_allclose(right[:, 1], np.broadcast_to(truth[1], (31, 3)), atol=1e-12)  # y0 right
    np.testing.assert_allclose(left[:, 1], np.broadcast_to(-truth[1], (31, 3)), atol=1e-12)  # the hint's side
    np.testing.assert_allclose(left[:, 0], np.broadcast_to(-truth[0], (31, 3)), atol=1e-12)  # x0 follows
    _, perpendicular = subset_matrices(truth[2], moments, subsets, right_axis=truth[0])
    assert not perpendicular.any()


def test_body_axes_stack_is_eqs_4_5_1_in_the_body_convention():
    # sensor aligned with the body: normal +y (right), vertical +z (down) -> identity
    np.testing.assert_array_equal(body_axes_stack(np.array([[0.0, 1.0, 0.0]]), np.array([0.0, 0.0, 1.0]))[0],
                                  np.eye(3))
    rng = np.random.default_rng(4)
    normals = rng.normal(size=(50, 3))
    verticals = rng.normal(size=(50, 3))
    verticals /= np.linalg.norm(verticals, axis=1, keepdims=True)
    stacked = body_axes_stack(normals, verticals)
    for normal, vertical, matrix in zip(normals, verticals, stacked):
        np.testing.assert_array_equal(matrix, body_axes(normal, vertical))
    np.testing.assert_allclose(stacked @ np.swapaxes(stacked, -1, -2), np.broadcast_to(np.eye(3), (50, 3, 3)),
                               atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(stacked), 1.0, atol=1e-12)


@pytest.mark.parametrize("seed", [0, 7])
def test_equivariant_under_a_rotation_of_the_sensor_frame(seed):
    truth = mounting(seed)
    moments = repetitions(truth, seed, out_of_plane=0.8, noise=0.3)  # an imperfect, noisy motion
    rotation = mounting(seed + 100)  # d' = rotation @ d
    subsets = all_subsets(LABELS)
    vertical = truth[2] + 0.01 * np.array([1.0, -0.5, 0.2])
    matrices, ok = subset_matrices(vertical, moments, subsets, right_axis=truth[1])
    rotated, ok_rotated = subset_matrices(rotation @ vertical, {k: m.rotated(rotation) for k, m in moments.items()},
                                          subsets, right_axis=rotation @ truth[1])
    assert ok.all() and ok_rotated.all()
    np.testing.assert_allclose(rotated, matrices @ rotation.T, atol=1e-10)
    assert np.abs(matrices - truth).max() > 1e-4  # the motion is imperfect: the test can fail


# --- the same numbers as the per-call path --------------------------------------------


def realistic_sensor(seed, **kwargs):
    truth = mounting(seed)
    return SubsetCalibrations(truth[2] + 0.02 * np.random.default_rng(seed).normal(size=3),
                              repetitions(truth, seed, out_of_plane=0.5, noise=0.4, **kwargs),
                              right_axis=truth[1])


def test_fit_planes_and_subset_sums_are_the_per_call_functions_bit_for_bit():
    sensor = realistic_sensor(11)
    subsets = all_subsets(LABELS)
    stack = np.stack([sensor.moments[label].acc_second_moment for label in LABELS])
    sums = subset_sums(stack, subset_index(LABELS, subsets))
    counts = subset_sums(np.array([sensor.moments[label].n_samples for label in LABELS]),
                         subset_index(LABELS, subsets))
    values, vectors = fit_planes(sums / counts[:, None, None])
    for subset, total, count, value, vector in zip(subsets, sums, counts, values, vectors):
        combined = combine(sensor.moments[label] for label in subset)
        np.testing.assert_array_equal(total, combined.acc_second_moment)
        assert count == combined.n_samples
        expected_values, expected_vectors = fit_plane(combined.acc_second_moment / combined.n_samples)
        np.testing.assert_array_equal(value, expected_values)
        np.testing.assert_array_equal(vector, expected_vectors)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_matrices_equal_calibrate_from_moments_bit_for_bit(seed):
    """Bit for bit, so that make paper's outputs do not change with the batched path."""
    sensor = realistic_sensor(seed)
    subsets = all_subsets(LABELS)
    matrices, accepted = subset_matrices(sensor.vertical, sensor.moments, subsets, right_axis=sensor.right_axis)
    assert accepted.all()
    for subset, matrix in zip(subsets, matrices):
        expected = calibrate_from_moments(sensor.vertical, [sensor.moments[k] for k in subset],
                                          right_axis=sensor.right_axis)
        np.testing.assert_array_equal(matrix, expected.matrix)


def degenerate(kind):
    """A repetition the per-call path refuses on its own."""
    if kind == "still":  # no motion: lambda2 = 0
        acc = np.tile([0.0, 0.0, G], (300, 1))
        return reduce_repetition(acc + 1e-9 * np.arange(300)[:, None] * np.array([0.0, 0.0, 1.0]))
    if kind == "horizontal":  # the plane normal is the vertical
        angle = np.linspace(0, 2 * np.pi, 300)
        return reduce_repetition(np.column_stack([np.cos(angle), np.sin(angle), np.zeros(300)]))
    if kind == "few":
        return reduce_repetition(np.array([[1.0, 0.0, G], [0.0, 0.0, G]]))
    return MotionMoments(acc_second_moment=np.full((3, 3), np.inf), n_samples=300, directions=np.zeros((0, 3)))


@pytest.mark.parametrize("kind", ["still", "horizontal", "few", "overflow"])
def test_refusals_are_the_per_call_paths(kind):
    sensor = realistic_sensor(21)
    moments = {**sensor.moments, 3: degenerate(kind)}
    subsets = all_subsets(LABELS)
    matrices, accepted = subset_matrices(sensor.vertical, moments, subsets, right_axis=sensor.right_axis)
    expected = []
    for subset, matrix, ok in zip(subsets, matrices, accepted):
        try:
            calibration = calibrate_from_moments(sensor.vertical, [moments[k] for k in subset],
                                                 right_axis=sensor.right_axis)
        except CalibrationError:
            expected.append(False)
            continue
        expected.append(True)
        if ok:
            np.testing.assert_array_equal(matrix, calibration.matrix)
    assert not accepted[subsets.index((3,))]  # the degenerate repetition alone is refused
    if kind == "overflow":  # the batch leaves non-finite moments to the per-call path's message
        assert not accepted.any()
    else:
        assert accepted.tolist() == expected


@pytest.mark.parametrize("kind, function", [("incremental", incremental_angles), ("to_last", to_last_angles),
                                            ("retest", lambda sensor: retest_angles(sensor, 3))])
def test_comparison_angles_equal_the_rotations_functions(kind, function):
    sensors = [realistic_sensor(seed) for seed in (31, 32, 33)]
    columns, angles, accepted = comparison_angles(sensors, kind, 3)
    assert accepted.all() and angles.shape[0] == 3
    for sensor, row in zip(sensors, angles):
        frame = function(sensor)
        assert list(columns) == list(frame.columns[:-1])
        for name, values in columns.items():
            assert list(values) == frame[name].tolist()
        np.testing.assert_array_equal(row, frame["angle_deg"].to_numpy())
    assert angles.min() > 0.0  # noisy repetitions: the calibrations differ


def test_plan_sizes_are_the_papers_counts():
    subsets, pairs, _ = comparison_plan(LABELS, "retest", 3)
    assert len(pairs) == 45 and len(subsets) == 10 + 1  # C(C(5,3),2) pairs; the ten 3-subsets and the full set
    subsets, pairs, columns = comparison_plan(LABELS, "incremental")
    assert len(pairs) == sum(len(list(combinations(LABELS, k))) * (5 - k) for k in range(1, 5))
    assert subsets[0] == LABELS
    _, pairs, _ = comparison_plan(LABELS, "to_last")
    assert len(pairs) == 2**5 - 2


def test_bad_arguments_are_named():
    with pytest.raises(CalibrationError, match=r"unknown repetitions \[9\]"):
        subset_index(LABELS, [(1, 9)])
    with pytest.raises(CalibrationError, match="empty"):
        subset_index(LABELS, [()])
    with pytest.raises(InputError, match="kind must be one of"):
        comparison_plan(LABELS, "sideways")
    with pytest.raises(CalibrationError, match="different repetitions"):
        sensor_subset_matrices([realistic_sensor(1), SubsetCalibrations(
            [0, 0, 1], {1: realistic_sensor(1).moments[1]}, right_axis=[0, 1, 0])], [(1,)])


def test_sensors_the_batch_does_not_judge_are_left_to_the_per_call_path():
    sensor = realistic_sensor(41)
    custom = SubsetCalibrations(sensor.vertical, sensor.moments, right_axis=sensor.right_axis,
                                calibrate=lambda v, m, right_axis: calibrate_from_moments(v, m, right_axis=right_axis))
    no_hint = SubsetCalibrations(sensor.vertical, sensor.moments)
    bad_vertical = SubsetCalibrations([np.nan, 0.0, 1.0], sensor.moments, right_axis=sensor.right_axis)
    zero_hint = SubsetCalibrations(sensor.vertical, sensor.moments, right_axis=[0.0, 0.0, 0.0])
    bad_name = SubsetCalibrations(sensor.vertical, sensor.moments, right_axis="+w")
    named = SubsetCalibrations(sensor.vertical, sensor.moments, right_axis="+y")
    _, accepted = sensor_subset_matrices([sensor, custom, no_hint, bad_vertical, zero_hint, bad_name],
                                         all_subsets(LABELS))
    assert accepted[0].all() and not accepted[1:].any()
    matrices, _ = sensor_subset_matrices([named, bad_name], [LABELS])  # a bad name beside a good one
    assert np.array_equal(matrices[0, 0], named(LABELS).matrix)


def test_plane_normals_refuse_too_few_samples():
    moments = np.stack([np.diag([3.0, 2.0, 0.1])] * 2)
    normal, accepted = plane_normals(moments, np.array([10, 1000]), np.array([1.0, 0.0, 0.0]),
                                     right_axis=np.array([0.0, 0.0, 1.0]), min_motion_samples=100)
    assert accepted.tolist() == [False, True]
    np.testing.assert_array_equal(normal[1], [0.0, 0.0, 1.0])


def test_subsets_solved_before_are_reused_bit_for_bit_and_never_changed_by_a_caller():
    sensors = [realistic_sensor(seed) for seed in (20, 21, 22)]
    subsets = all_subsets(LABELS)
    first, first_ok = sensor_subset_matrices(sensors, subsets)
    first[...] = np.nan  # a caller writing into its result does not reach the kept matrices
    some = [subsets[30], subsets[3], subsets[12]]
    again, again_ok = sensor_subset_matrices(sensors, some)  # from the kept solution
    fresh = [SubsetCalibrations(s.vertical, s.moments, right_axis=s.right_axis) for s in sensors]
    expected, expected_ok = sensor_subset_matrices(fresh, some)  # new sensors: solved anew
    assert np.array_equal(again, expected) and np.array_equal(again_ok, expected_ok)
    for number, sensor in enumerate(sensors):
        for column, subset in enumerate(some):
            assert np.array_equal(again[number, column], sensor(subset).matrix)
    # another order or a part of the stack is solved anew, with the same numbers
    reordered, _ = sensor_subset_matrices(sensors[::-1], some)
    assert np.array_equal(reordered, again[::-1])
    alone, _ = sensor_subset_matrices(sensors[1:2], [subsets[0]])
    assert np.array_equal(alone[0, 0], sensors[1]((LABELS[0],)).matrix)


def test_stacked_sensors_are_judged_finite_each_on_its_own_parts():
    from dataclasses import replace

    from analysis.method.batch import _stack_sensors_moments, stack_moments

    good = realistic_sensor(30).moments
    huge = dict(good)
    huge[2] = replace(good[2], acc_sum=np.full(3, 1e308))  # finite alone, overflows summed with the others
    huge[3] = replace(good[3], acc_sum=np.full(3, 1e308))
    no_gyr = {label: replace(item, gyr_second_moment=None, gyr_third_moment=None) for label, item in good.items()}
    mixed = dict(good)
    mixed[1] = no_gyr[1]  # one repetition without a gyroscope: the others' parts are still judged
    stacks = [good, huge, no_gyr, mixed]
    acc, counts, finite = _stack_sensors_moments(stacks, LABELS)
    assert finite.tolist() == [True, False, True, True]
    for number, moments in enumerate(stacks):
        one_acc, one_counts, one_finite = stack_moments(moments, LABELS)
        assert np.array_equal(acc[number], one_acc) and np.array_equal(counts[number], one_counts)
        assert one_finite == finite[number]
