"""Figure 2's plane normals on constructed samples with known planes, and the truth's convention."""

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from analysis.layout import load_study
from analysis.study.plane_fit import (
    ERROR_COLUMN,
    FITS,
    axis_angle_deg,
    motion_samples,
    plane_normal_errors,
    plane_normals,
)
from analysis.study.reduce import sensor_masks

EXAMPLE = Path(__file__).resolve().parents[1] / "data" / "example_study"
G = 9.80665


def _sagittal_body_samples(n: int = 400) -> np.ndarray:
    """Specific force of a segment pitching +-40 deg: gravity turning in the body's x-z plane."""
    pitch = np.radians(40.0) * np.sin(np.linspace(0.0, 4 * np.pi, n))
    return G * np.column_stack([np.sin(pitch), np.zeros(n), -np.cos(pitch)])


def test_axis_angle_is_the_angle_between_lines():
    x, y = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    assert axis_angle_deg(x, x) == 0.0
    assert axis_angle_deg(x, -x) == 0.0
    assert axis_angle_deg(x, y) == pytest.approx(90.0)
    assert axis_angle_deg(x, [np.cos(np.radians(30)), np.sin(np.radians(30)), 0.0]) == pytest.approx(30.0)
    assert axis_angle_deg(-x, [np.cos(np.radians(150)), np.sin(np.radians(150)), 0.0]) == pytest.approx(30.0)


def test_a_plane_through_the_origin_is_found_by_both_fits():
    normals = plane_normals(_sagittal_body_samples())
    for normal in normals.values():
        assert np.linalg.norm(normal) == pytest.approx(1.0)
        assert axis_angle_deg(normal, [0.0, 1.0, 0.0]) < 1e-6


def test_an_offset_plane_misleads_only_the_fit_through_the_origin():
    """Samples on the plane y = 3 (not through 0), spread 4 along x and 2 along z: the centroid
    fit finds the normal y; through the origin, y carries 3^2 > 2^2 of the second moment, so
    the least-moment direction is z, 90 deg away."""
    phase = np.linspace(0.0, 2 * np.pi, 360, endpoint=False)
    samples = np.column_stack([4 * np.sqrt(2) * np.cos(phase), np.full(phase.size, 3.0),
                               2 * np.sqrt(2) * np.sin(phase)])
    normals = plane_normals(samples)
    assert axis_angle_deg(normals["centroid"], [0.0, 1.0, 0.0]) < 1e-6
    assert axis_angle_deg(normals["origin"], [0.0, 0.0, 1.0]) < 1e-6


def test_normal_errors_use_the_true_medial_lateral_row():
    """Sagittal samples mounted by R: the normal is i_y0 = R[1], so both errors are 0; a truth
    turned about the vertical by 12 deg moves i_y0 by 12 deg in the horizontal plane."""
    mounting = Rotation.from_euler("xyz", [80.0, -25.0, 140.0], degrees=True).as_matrix()
    sensor_samples = _sagittal_body_samples() @ mounting  # d_sensor = R^T d_body, row-wise
    errors = plane_normal_errors(sensor_samples, mounting)
    assert list(errors["fit"]) == list(FITS.values())
    np.testing.assert_allclose(errors[ERROR_COLUMN], 0.0, atol=1e-5)
    turned = Rotation.from_euler("z", 12.0, degrees=True).as_matrix() @ mounting
    np.testing.assert_allclose(plane_normal_errors(sensor_samples, turned)[ERROR_COLUMN], 12.0, atol=1e-6)
    # the first row (i_x0) lies in the plane: reading it instead would give 90 deg
    assert axis_angle_deg(plane_normals(sensor_samples)["origin"], mounting[0]) == pytest.approx(90.0, abs=1e-5)


def test_motion_samples_are_the_segmented_specific_force():
    study = load_study(EXAMPLE, load_recordings=False)
    samples = motion_samples(study, "S1", "shank_l", "T1", 1)
    recording = study.load_recording("S1", "T1", 1)
    mask = sensor_masks(recording, study.sensors)["shank_l"]
    assert 0 < samples.shape[0] == mask.sum() and samples.shape[1] == 3
    np.testing.assert_array_equal(samples, np.asarray(recording.acc["shank_l"])[mask])
    # declared in g, returned in m/s^2: only gravity turning in this rigid pitch
    np.testing.assert_allclose(np.linalg.norm(samples, axis=1), G, atol=0.1)
