"""Tests for analysis.method.uncertainty: bootstrap bounds of a calibration over its units.

Known answers come from constructed units: one pitch motion (a 40 deg hinge about the
sensor's y axis, gravity in the sensor's x-z plane) rotated about the vertical by a chosen
"plane tilt", so that the heading error of a calibration from units is the mean of their
tilts (small angles), with known distribution.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats
from scipy.spatial.transform import Rotation

from analysis.errors import CalibrationError, InputError
from analysis.method.calibration import calibrate_from_moments, combine, reduce_repetition
from analysis.method.rotations import angle_between
from analysis.method.uncertainty import (
    ONE_UNIT_REASON,
    calibration_uncertainty,
    heading_angle_deg,
    small_sample_factor,
    uncertainty_coverage,
)

DOWN = np.array([0.0, 0.0, 1.0])
RIGHT = np.array([0.0, 1.0, 0.0])
TRUE = np.eye(3)  # the unit's body axes are the sensor axes when the tilt is 0


def _hinge(n: int = 200) -> np.ndarray:
    """Specific force of a sensor pitching by +/-40 deg about its y (right) axis, at rest-like speed."""
    theta = np.radians(40.0) * np.sin(np.linspace(0.0, 2.0 * np.pi, n, endpoint=False))
    return 9.81 * np.stack([np.sin(theta), np.zeros(n), -np.cos(theta)], axis=1)


HINGE = _hinge()


def _unit(tilt_deg: float = 0.0, *, about=DOWN):
    """Moments of the hinge motion rotated by ``tilt_deg`` about ``about`` (sensor frame)."""
    rotation = Rotation.from_rotvec(np.radians(tilt_deg) * np.asarray(about, float)).as_matrix()
    return reduce_repetition(HINGE @ rotation.T)


def test_heading_angle_known_rotations():
    about_z = Rotation.from_euler("z", 30, degrees=True).as_matrix()
    about_x = Rotation.from_euler("x", 30, degrees=True).as_matrix()
    assert heading_angle_deg(about_z) == pytest.approx(30.0)
    assert heading_angle_deg(about_z.T) == pytest.approx(30.0)  # a magnitude
    assert heading_angle_deg(about_x) == pytest.approx(0.0, abs=1e-12)
    # swing (about x) after a twist (about z) keeps the twist
    assert heading_angle_deg(about_x @ about_z) == pytest.approx(30.0)
    np.testing.assert_allclose(heading_angle_deg(np.stack([about_z, about_x])), [30.0, 0.0], atol=1e-12)


def test_small_sample_factor_known_values():
    assert small_sample_factor(5) == pytest.approx(np.sqrt(5 / 4) * 2.7764451 / 1.9599640, rel=1e-6)
    assert small_sample_factor(10_000) == pytest.approx(1.0, abs=1e-3)
    with pytest.raises(InputError, match="at least 2"):
        small_sample_factor(1)


def test_identical_units_give_zero_bound():
    result = calibration_uncertainty(DOWN, [_unit(5.0)] * 6, right_axis=RIGHT)
    assert result.heading_deg == pytest.approx(0.0, abs=1e-6)
    assert result.total_deg == pytest.approx(0.0, abs=1e-6)
    assert result.n_units == 6 and result.units_to_halve == 24 and result.n_failed_resamples == 0
    assert angle_between(result.calibration.matrix, calibrate_from_moments(DOWN, [_unit(5.0)] * 6,
                                                                           right_axis=RIGHT).matrix) < 1e-9


def test_one_unit_has_no_bound_never_zero():
    result = calibration_uncertainty(DOWN, [_unit(3.0)], right_axis=RIGHT)
    assert result.heading_deg is None and result.total_deg is None and result.units_to_halve is None
    assert result.reason == ONE_UNIT_REASON and "not zero" in result.reason
    assert result.units_for(1.0) is None
    assert angle_between(result.calibration.matrix, TRUE) == pytest.approx(3.0, abs=1e-6)


@pytest.mark.parametrize("n_units", [100, 400])
def test_bound_is_z_sigma_over_sqrt_n(n_units):
    """Tilts drawn N(0, 2 deg): the 95 % bound of the mean is 1.96 s / sqrt(n) (plain bootstrap)."""
    tilts = np.random.default_rng(n_units).normal(0.0, 2.0, n_units)
    result = calibration_uncertainty(DOWN, [_unit(t) for t in tilts], right_axis=RIGHT, n_resamples=4000,
                                     small_sample=False)
    expected = stats.norm.ppf(0.975) * tilts.std() / np.sqrt(n_units)
    assert result.heading_deg == pytest.approx(expected, rel=0.1)
    assert result.total_deg == pytest.approx(result.heading_deg, rel=1e-6)  # one vertical: a pure heading
    # the error of the full calibration is the mean tilt
    assert angle_between(result.calibration.matrix, TRUE) == pytest.approx(abs(tilts.mean()), abs=0.01)


def test_bound_halves_with_four_times_the_units():
    tilts = np.random.default_rng(7).normal(0.0, 2.0, 400)
    small = calibration_uncertainty(DOWN, [_unit(t) for t in tilts[:100]], right_axis=RIGHT, n_resamples=4000)
    large = calibration_uncertainty(DOWN, [_unit(t) for t in tilts], right_axis=RIGHT, n_resamples=4000)
    assert small.units_to_halve == 400
    assert large.total_deg / small.total_deg == pytest.approx(0.5, rel=0.15)
    assert small.units_for(small.total_deg / 2) == 400


def test_heading_and_total_differ_for_a_tilted_vertical():
    """Identical planes but one vertical per unit, tilted about the forward axis: no heading, all tilt."""
    tilts = np.random.default_rng(3).normal(0.0, 1.0, 40)
    verticals = Rotation.from_euler("x", tilts[:, None], degrees=True).apply(DOWN)
    result = calibration_uncertainty(verticals, [_unit(0.0)] * 40, right_axis=RIGHT, n_resamples=2000,
                                     small_sample=False)
    assert result.heading_deg == pytest.approx(0.0, abs=1e-6)
    expected = stats.norm.ppf(0.975) * tilts.std() / np.sqrt(40)
    assert result.total_deg == pytest.approx(expected, rel=0.15)


def test_resamples_match_the_calibration_of_their_summed_moments():
    """The batched resamples are the calibrations of the summed moments (seeded counts replayed)."""
    tilts = np.random.default_rng(11).normal(0.0, 3.0, 6)
    units = [_unit(t) for t in tilts]
    result = calibration_uncertainty(DOWN, units, right_axis=RIGHT, n_resamples=50, seed=5, small_sample=False)
    counts = np.random.default_rng(5).multinomial(6, np.full(6, 1 / 6), size=50)
    angles = [angle_between(calibrate_from_moments(DOWN, combine([u for u, c in zip(units, row) for _ in range(c)]),
                                                   right_axis=RIGHT).matrix, result.calibration.matrix)
              for row in counts]
    assert result.total_deg == pytest.approx(np.quantile(angles, 0.95, method="higher"), abs=1e-9)


def test_coverage_of_exchangeable_units_is_nominal():
    """400 calibrations of 5 units with N(0, 2 deg) tilts: the truth (0) is covered 95 % of the time.

    Exact under normality with the small-sample factor; 3 binomial SE (0.033) either side.
    The plain bootstrap covers about 85 % (P(|t_4| <= 1.96 sqrt(4/5))), which this test refuses.
    """
    rng = np.random.default_rng(2016)
    errors, bounds, plain = [], [], []
    for k in range(400):
        units = [_unit(t) for t in rng.normal(0.0, 2.0, 5)]
        result = calibration_uncertainty(DOWN, units, right_axis=RIGHT, seed=k)
        errors.append(angle_between(result.calibration.matrix, TRUE))
        bounds.append(result.total_deg)
        plain.append(result.total_deg / result.small_sample_factor)
    table = uncertainty_coverage(errors, bounds)
    assert 0.917 <= table.loc["all", "coverage"] <= 0.983
    assert uncertainty_coverage(errors, plain).loc["all", "coverage"] < 0.9


def test_failed_resamples_make_the_bound_infinite():
    still = reduce_repetition(np.tile([[0.0, 0.0, -9.81]], (200, 1)))
    result = calibration_uncertainty(DOWN, [_unit(0.0), still], right_axis=RIGHT)
    assert result.n_failed_resamples > 0.05 * result.n_resamples  # {still, still}: 1 in 4
    assert result.total_deg == np.inf and "could not be calibrated" in result.reason
    assert result.units_for(1.0) is None


def test_bad_input_is_named():
    with pytest.raises(InputError, match="no units"):
        calibration_uncertainty(DOWN, [])
    with pytest.raises(InputError, match="vertical"):
        calibration_uncertainty(np.ones((2, 3)), [_unit()] * 3)
    with pytest.raises(InputError, match="not MotionMoments"):
        calibration_uncertainty(DOWN, [_unit(), "x"])
    with pytest.raises(InputError, match="confidence"):
        calibration_uncertainty(DOWN, [_unit()] * 3, confidence=1.5)
    with pytest.raises(CalibrationError):
        calibration_uncertainty(DOWN, [reduce_repetition(np.tile([[0.0, 0.0, -9.81]], (200, 1)))] * 3)


def test_coverage_table_known_values():
    table = uncertainty_coverage([1.0, 2.0, 3.0, 0.5], [2.0, 1.0, None, np.nan], ["a", "a", "b", "b"])
    assert table.loc["a", ["n", "n_covered", "n_without_bound"]].tolist() == [2, 1, 0]
    assert table.loc["a", "coverage"] == 0.5
    assert table.loc["b", "n"] == 0 and table.loc["b", "n_without_bound"] == 2
    assert table.loc["all", "coverage"] == 0.5 and table.loc["all", "median_error_deg"] == 1.5
    low, high = table.loc["a", ["coverage_low", "coverage_high"]]
    assert low < 0.5 < high
    with pytest.raises(InputError, match="one length"):
        uncertainty_coverage([1.0], [1.0, 2.0])


def _gyro_unit(acc_tilt_deg: float, gyr_tilt_deg: float, noise: float, rng) -> object:
    """The hinge with its gyroscope: acc plane turned by ``acc_tilt_deg`` and rotation axis by ``gyr_tilt_deg``
    about the vertical (equal: the paper's model, a rigid hinge; different: a model violation)."""
    n = HINGE.shape[0]
    rate = np.radians(40.0) * 2.0 * np.pi * np.cos(np.linspace(0.0, 2.0 * np.pi, n, endpoint=False))
    gyr = np.stack([np.zeros(n), rate, np.zeros(n)], axis=1)
    turn = lambda deg: Rotation.from_rotvec(np.radians(deg) * DOWN).as_matrix()  # noqa: E731
    acc = HINGE @ turn(acc_tilt_deg).T + noise * rng.standard_normal(HINGE.shape)
    return reduce_repetition(acc, gyr @ turn(gyr_tilt_deg).T, sampling_rate_hz=float(n))


def test_model_term_is_zero_for_a_rigid_hinge_and_the_planes_angle_otherwise():
    rng = np.random.default_rng(3)
    tilts = rng.normal(0.0, 1.0, 8)
    hinge = calibration_uncertainty(DOWN, [_gyro_unit(t, t, 0.0, rng) for t in tilts], right_axis=RIGHT)
    assert hinge.model_deg == pytest.approx(0.0, abs=1e-3)  # rate varies between units: planes still agree
    assert hinge.accuracy_total_deg == pytest.approx(hinge.total_deg, abs=1e-6)
    # a rotation axis 6 deg off the accelerometer plane's normal in every unit: an error common to all units
    oblique = calibration_uncertainty(DOWN, [_gyro_unit(t, t + 6.0, 0.0, rng) for t in tilts], right_axis=RIGHT)
    assert oblique.model_deg == pytest.approx(6.0, abs=0.2)
    assert oblique.total_deg == pytest.approx(hinge.total_deg, rel=1e-6)  # invisible to the bootstrap
    assert oblique.accuracy_total_deg == pytest.approx(np.hypot(oblique.total_deg, 6.0), abs=0.2)
    assert oblique.accuracy_heading_deg == pytest.approx(np.hypot(oblique.heading_deg, oblique.model_deg))


def test_accuracy_bounds_need_gyroscope_moments():
    result = calibration_uncertainty(DOWN, [_unit(1.0), _unit(-1.0), _unit(0.5)], right_axis=RIGHT)
    assert result.model_deg is None and result.accuracy_total_deg is None and result.accuracy_heading_deg is None
    one = calibration_uncertainty(DOWN, [_gyro_unit(0.0, 4.0, 0.0, np.random.default_rng(0))], right_axis=RIGHT)
    assert one.model_deg == pytest.approx(4.0, abs=0.2) and one.accuracy_total_deg is None  # precision unknown
