"""Rotation comparisons (paper eqs. 11-16) against constructed rotations."""

from math import comb

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from analysis.frames import STANDARD_GRAVITY_M_S2 as G
from analysis.method.calibration import calibrate, estimate_vertical, reduce_repetition
from analysis.method.rotations import (
    SubsetCalibrations,
    angle_between,
    cross_test_angles,
    incremental_angles,
    incremental_pairs,
    retest_angles,
    retest_pairs,
    rotation_angle_deg,
    subsets_of_size,
    to_last_angles,
    to_last_pairs,
)

REPS = (1, 2, 3, 4, 5)


# --- angle_between -------------------------------------------------------------------


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), angle=st.floats(0.0, 180.0))
def test_angle_of_a_constructed_rotation(seed, angle):
    axis = Rotation.random(random_state=seed).apply([1.0, 0.0, 0.0])
    rb = Rotation.random(random_state=seed + 1)
    ra = Rotation.from_rotvec(np.radians(angle) * axis) * rb
    assert angle_between(ra.as_matrix(), rb.as_matrix()) == pytest.approx(angle, abs=1e-9)


@pytest.mark.parametrize("angle_rad", [0.0, 1e-9, 1e-7, 1e-4, np.pi - 1e-4, np.pi - 1e-7, np.pi])
def test_angle_is_accurate_near_0_and_180_degrees(angle_rad):
    axis = np.array([1.0, 2.0, -0.5]) / np.linalg.norm([1.0, 2.0, -0.5])
    r = Rotation.from_rotvec(angle_rad * axis).as_matrix()
    assert rotation_angle_deg(r) == pytest.approx(np.degrees(angle_rad), abs=1e-9)


def test_arccos_of_trace_would_not_be_accurate_near_zero():
    # the reason for atan2: arccos((trace-1)/2) loses everything below ~1e-8 rad
    r = Rotation.from_rotvec([1e-9, 0.0, 0.0]).as_matrix()
    naive = np.degrees(np.arccos(np.clip((np.trace(r) - 1) / 2, -1, 1)))
    assert naive == 0.0
    assert rotation_angle_deg(r) == pytest.approx(np.degrees(1e-9), rel=1e-6)


def test_angle_between_is_symmetric_vectorised_and_matches_scipy():
    ra = Rotation.random(50, random_state=1).as_matrix()
    rb = Rotation.random(50, random_state=2).as_matrix()
    angles = angle_between(ra, rb)
    assert angles.shape == (50,)
    np.testing.assert_allclose(angles, angle_between(rb, ra), atol=1e-9)
    expected = np.degrees((Rotation.from_matrix(ra) * Rotation.from_matrix(rb).inv()).magnitude())
    np.testing.assert_allclose(angles, expected, atol=1e-9)


def test_rotation_angle_rejects_wrong_shape():
    with pytest.raises(ValueError):
        rotation_angle_deg(np.eye(2))


# --- enumeration ---------------------------------------------------------------------


def test_pair_counts_for_five_repetitions():
    assert len(subsets_of_size(REPS, 3)) == comb(5, 3) == 10
    assert len(incremental_pairs(REPS)) == sum(comb(5, k) * (5 - k) for k in range(1, 5)) == 75
    assert len(to_last_pairs(REPS)) == sum(comb(5, k) for k in range(1, 5)) == 30
    assert len(to_last_pairs(REPS, sizes=[1])) == 5
    assert len(retest_pairs(REPS, 3)) == comb(10, 2) == 45


def test_incremental_pairs_add_exactly_one_repetition():
    for subset, superset, added in incremental_pairs(REPS):
        assert set(superset) == set(subset) | {added}
        assert added not in subset
        assert list(superset) == sorted(superset)


def test_test_retest_pairs_are_distinct_and_unordered():
    pairs = retest_pairs(REPS, 3)
    assert all(a != b for a, b in pairs)
    assert len({frozenset((a, b)) for a, b in pairs}) == len(pairs)


# --- comparisons over per-repetition moments ----------------------------------------


def pitch_repetition(heading_deg: float, amplitude_deg: float = 20.0, n: int = 300) -> np.ndarray:
    """Specific force of a pure pitch in a plane turned by ``heading_deg`` about the vertical,
    in a sensor aligned with the body frame."""
    theta = np.radians(amplitude_deg) * np.sin(np.linspace(0, 2 * np.pi, n, endpoint=False))
    in_plane = np.c_[np.sin(theta), np.zeros(n), -np.cos(theta)] * G  # up vector tilting in x-z
    return Rotation.from_euler("z", heading_deg, degrees=True).apply(in_plane)


STATIC = np.tile([0.0, 0.0, -G], (50, 1))


def subset_calibrations(headings):
    moments = {rep: reduce_repetition(pitch_repetition(h)) for rep, h in zip(REPS, headings)}
    return SubsetCalibrations(estimate_vertical(STATIC), moments, right_axis=[0, 1, 0])


def test_subset_calibration_equals_calibration_of_the_joined_samples():
    headings = [0.0, 2.0, -1.0, 3.0, 0.5]
    cals = subset_calibrations(headings)
    joined = np.vstack([pitch_repetition(headings[i - 1]) for i in (1, 3, 4)])
    direct = calibrate(STATIC, joined, right_axis=[0, 1, 0])
    np.testing.assert_allclose(cals((4, 1, 3)).matrix, direct.matrix, atol=1e-12)
    assert cals((1, 3, 4)) is cals((4, 3, 1))  # computed once


def test_identical_repetitions_give_zero_angles():
    cals = subset_calibrations([5.0] * 5)
    for frame in (incremental_angles(cals), to_last_angles(cals), retest_angles(cals)):
        np.testing.assert_allclose(frame["angle_deg"], 0.0, atol=1e-6)


def test_single_repetition_angles_equal_the_heading_differences():
    headings = [0.0, 4.0, -3.0, 1.0, 7.0]
    cals = subset_calibrations(headings)
    frame = cross_test_angles({f"R{rep}": cals((rep,)) for rep in REPS})
    assert len(frame) == 10
    for _, row in frame.iterrows():
        expected = abs(headings[int(row.test_a[1]) - 1] - headings[int(row.test_b[1]) - 1])
        assert row.angle_deg == pytest.approx(expected, abs=1e-6)


def test_comparison_tables_have_the_paper_sizes_and_converge():
    rng = np.random.default_rng(3)
    cals = subset_calibrations(rng.normal(0.0, 2.0, 5))
    inc = incremental_angles(cals)
    last = to_last_angles(cals)
    retest = retest_angles(cals)
    assert len(inc) == 75 and len(last) == 30 and len(retest) == 45
    assert set(inc["k"]) == {1, 2, 3, 4} and set(retest["shared"]) == {1, 2}
    # adding a repetition to a larger set changes the calibration less (Objective 3)
    means = inc.groupby("k")["angle_deg"].mean()
    assert means.iloc[-1] < means.iloc[0]
    # every angle is a rotation about the vertical, bounded by the spread of headings
    assert last["angle_deg"].max() < 2 * 4 * 2.0 + 1


def test_unknown_subset_is_refused():
    cals = subset_calibrations([0.0] * 5)
    with pytest.raises(KeyError):
        cals((1, 9))


def test_vector_angle_deg_known_answers():
    from analysis.method.rotations import vector_angle_deg

    assert vector_angle_deg([1, 0, 0], [0, 2, 0]) == pytest.approx(90.0)
    assert vector_angle_deg([1, 0, 0], [-3, 0, 0]) == pytest.approx(180.0)
    assert vector_angle_deg([1, 0, 0], [-3, 0, 0], sign_free=True) == pytest.approx(0.0)
    assert vector_angle_deg([1, 1, 0], [-1, 0, 0], sign_free=True) == pytest.approx(45.0)
    tiny = 1e-9
    assert vector_angle_deg([1, 0, 0], [1, tiny, 0]) == pytest.approx(np.degrees(tiny), rel=1e-6)  # no arccos floor
    stack = vector_angle_deg(np.eye(3), [1, 0, 0])
    np.testing.assert_allclose(stack, [0.0, 90.0, 90.0])
