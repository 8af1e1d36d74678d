"""Figure 2's plane normals on constructed samples with known planes, and the truth's convention."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.spatial.transform import Rotation

from analysis.errors import InputError
from analysis.layout import load_study
from analysis.study.plane_fit import (
    ERROR_COLUMN,
    FITS,
    OUT_OF_PLANE_KINDS,
    SWEEP_DIFFERENCE,
    SWEEP_ERRORS,
    SweepOptions,
    axis_angle_deg,
    fits_verdict,
    motion_samples,
    plane_fit_sweep,
    plane_normal_errors,
    plane_normals,
    sample_position,
    sweep_regimes,
    swing_specific_force,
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


# --- the sweep -----------------------------------------------------------------------------

def _documented_rotation(kind: str, phi: np.ndarray, share: float, amplitude: float, omega: float,
                         time_s: np.ndarray) -> Rotation:
    """The orientations of swing_specific_force's docstring, built with scipy (an independent route)."""
    pitch = Rotation.from_euler("y", phi[:, None])
    if kind == "wobble":
        return pitch * Rotation.from_euler("x", share * amplitude * np.cos(omega * time_s)[:, None])
    if kind == "tilted axis":
        turn = Rotation.from_euler("z", np.arctan(share))
        return turn * pitch * turn.inv()
    return Rotation.from_euler("x", share * amplitude / np.sqrt(2.0)) * pitch


@pytest.mark.parametrize("kind", list(OUT_OF_PLANE_KINDS))
def test_specific_force_is_the_second_derivative_minus_gravity(kind):
    """f = R^T (d^2(R r)/dt^2 - g), checked by differentiating the position numerically."""
    rate, lever = 2000.0, np.array([0.0, 0.0, 0.4])
    time_s, force = swing_specific_force(kind, lever_arm_m=0.4, range_of_motion_deg=70.0, out_of_plane_share=0.3,
                                         frequency_hz=0.8, cycles=1, sampling_rate_hz=rate)
    amplitude, omega = np.radians(35.0), 2 * np.pi * 0.8
    rotation = _documented_rotation(kind, amplitude * np.sin(omega * time_s), 0.3, amplitude, omega, time_s)
    position = rotation.apply(lever)
    acceleration = np.gradient(np.gradient(position, 1 / rate, axis=0), 1 / rate, axis=0)
    expected = rotation.inv().apply(acceleration - [0.0, 0.0, G])
    np.testing.assert_allclose(force[5:-5], expected[5:-5], atol=2e-4)


def test_a_sensor_at_the_bottom_of_the_swing_reads_up_plus_the_centripetal():
    """At t = 0 the segment hangs straight (φ = 0) at full speed: f = (0, 0, -g - r (A ω)^2), up."""
    _, force = swing_specific_force("tilted axis", lever_arm_m=0.5, range_of_motion_deg=60.0, out_of_plane_share=0.0)
    speed = np.radians(30.0) * 2 * np.pi * 0.5
    np.testing.assert_allclose(force[0], [0.0, 0.0, -G - 0.5 * speed**2], atol=1e-12)


def _noise_free(**grid) -> pd.DataFrame:
    return plane_fit_sweep(SweepOptions(acc_noise_m_s2=0.0, **grid))


def test_a_sagittal_swing_is_found_exactly_by_both_fits():
    sweep = _noise_free(out_of_plane_shares=(0.0,), ranges_of_motion_deg=(5.0, 60.0))
    np.testing.assert_allclose(sweep[list(SWEEP_ERRORS.values())], 0.0, atol=1e-5)


def test_a_tilted_swing_axis_misleads_both_fits_by_the_tilt():
    """The samples lie on the plane through 0 normal to the swing axis, atan(s) from y: no fit can tell."""
    sweep = _noise_free(kinds=("tilted axis",), out_of_plane_shares=(0.1, 0.5), ranges_of_motion_deg=(20.0, 90.0))
    tilt = np.degrees(np.arctan(sweep.out_of_plane_share))
    for column in SWEEP_ERRORS.values():
        np.testing.assert_allclose(sweep[column], tilt, atol=1e-6)


def test_a_rolled_segment_misleads_only_the_fit_through_the_origin():
    """Gravity keeps -g sin β along y: the centroid fit is exact; the origin fit's normal is the
    least eigenvector of sum(f f^T), whose y-z block (x decouples) has the closed form below."""
    share, rom = 0.3, 60.0
    sweep = _noise_free(kinds=("rolled segment",), lever_arms_m=(0.0,), out_of_plane_shares=(share,),
                        ranges_of_motion_deg=(rom,))
    assert sweep[SWEEP_ERRORS["centroid"]].iloc[0] < 1e-6
    time_s, _ = swing_specific_force("rolled segment", lever_arm_m=0.0, range_of_motion_deg=rom,
                                     out_of_plane_share=share)
    amplitude = np.radians(rom) / 2
    phi, beta = amplitude * np.sin(2 * np.pi * 0.5 * time_s), share * amplitude / np.sqrt(2)
    # f / g = (cos β sin φ, -sin β, -cos β cos φ)
    xx = np.cos(beta) ** 2 * np.mean(np.sin(phi) ** 2)
    yz = np.array([[np.sin(beta) ** 2, np.sin(beta) * np.cos(beta) * np.mean(np.cos(phi))],
                   [np.sin(beta) * np.cos(beta) * np.mean(np.cos(phi)), np.cos(beta) ** 2 * np.mean(np.cos(phi) ** 2)]])
    half_trace, det = np.trace(yz) / 2, np.linalg.det(yz)
    smallest = half_trace - np.sqrt(half_trace**2 - det)
    expected = 90.0 if xx < smallest else np.degrees(np.arctan2(abs(smallest - yz[0, 0]), abs(yz[0, 1])))
    assert sweep[SWEEP_ERRORS["origin"]].iloc[0] == pytest.approx(expected, abs=1e-6)
    assert 5.0 < expected < 90.0  # a real bias, not a flip


@pytest.mark.parametrize(("rom", "share"), [(10.0, 0.3), (120.0, 0.05)])
def test_a_wobble_leaves_the_origin_fit_exact_and_can_flip_the_centroid_fit(rom, share):
    """Wobble, r = 0: by the swing's symmetries both second moments are diagonal, so the origin
    fit's normal is y (error 0) and the centroid fit's is the axis of least variance, y or the
    gravity axis z (error 0 or 90): z when the arc's sagitta varies less than the roll."""
    sweep = _noise_free(kinds=("wobble",), lever_arms_m=(0.0,), out_of_plane_shares=(share,),
                        ranges_of_motion_deg=(rom,))
    time_s, _ = swing_specific_force("wobble", lever_arm_m=0.0, range_of_motion_deg=rom, out_of_plane_share=share)
    amplitude, omega = np.radians(rom) / 2, 2 * np.pi * 0.5
    phi, psi = amplitude * np.sin(omega * time_s), share * amplitude * np.cos(omega * time_s)
    variance = {"y": np.var(np.cos(phi) * np.sin(psi)), "z": np.var(np.cos(phi) * np.cos(psi))}
    expected_centroid = 90.0 if variance["z"] < variance["y"] else 0.0
    assert sweep[SWEEP_ERRORS["origin"]].iloc[0] == pytest.approx(0.0, abs=1e-5)
    assert sweep[SWEEP_ERRORS["centroid"]].iloc[0] == pytest.approx(expected_centroid, abs=1e-4)
    assert sweep[SWEEP_DIFFERENCE].iloc[0] == pytest.approx(-expected_centroid, abs=1e-4)


def test_the_sweep_is_the_whole_grid_and_deterministic():
    options = SweepOptions(lever_arms_m=(0.0, 0.3), ranges_of_motion_deg=(10.0, 40.0), out_of_plane_shares=(0.0, 0.2))
    sweep = plane_fit_sweep(options)
    assert len(sweep) == len(OUT_OF_PLANE_KINDS) * 2 * 2 * 2
    assert list(sweep.kind.unique()) == list(OUT_OF_PLANE_KINDS)
    pd.testing.assert_frame_equal(sweep, plane_fit_sweep(options))
    np.testing.assert_allclose(sweep[SWEEP_DIFFERENCE],
                               sweep[SWEEP_ERRORS["origin"]] - sweep[SWEEP_ERRORS["centroid"]])
    other_seed = plane_fit_sweep(SweepOptions(**{**options.__dict__, "seed": 7}))
    assert not np.allclose(other_seed[SWEEP_ERRORS["centroid"]], sweep[SWEEP_ERRORS["centroid"]])
    assert sweep[list(SWEEP_ERRORS.values())].to_numpy().max() <= 90.0


@pytest.mark.parametrize(("field", "value", "message"), [
    ("kinds", ("sideways",), "SweepOptions.kinds: unknown"),
    ("lever_arms_m", (), "SweepOptions.lever_arms_m must not be empty"),
    ("lever_arms_m", (-0.1,), "SweepOptions.lever_arms_m must be a non-negative"),
    ("ranges_of_motion_deg", (0.0,), "SweepOptions.ranges_of_motion_deg must be a positive"),
    ("cycles", 0, "SweepOptions.cycles must be at least 1"),
    ("acc_noise_m_s2", -1.0, "SweepOptions.acc_noise_m_s2 must be a non-negative"),
])
def test_bad_sweep_options_are_refused_by_name(field, value, message):
    with pytest.raises(InputError, match=message):
        SweepOptions(**{field: value})
    with pytest.raises(InputError, match="kind: unknown 'sideways'"):
        swing_specific_force("sideways", lever_arm_m=0.0, range_of_motion_deg=10.0, out_of_plane_share=0.0)


def test_sweep_regimes_count_wins_ties_and_the_largest_advantage():
    sweep = pd.DataFrame({"kind": ["wobble"] * 4 + ["tilted axis"],
                          SWEEP_DIFFERENCE: [-30.0, -0.5, 2.0, 1.0, 0.0]})
    regimes = sweep_regimes(sweep).set_index("kind")
    assert regimes.loc["wobble"].tolist() == [4, 1, 1, 2, 30.0, 2.0]
    assert regimes.loc["tilted axis"].tolist() == [1, 0, 0, 1, 0.0, 0.0]
    assert list(sweep_regimes(sweep, tie_deg=0.0).set_index("kind").loc["wobble", ["origin_better", "ties"]]) == [2, 0]


def test_sample_position_reads_the_rolled_segment_back():
    """Noise-free rolled segment, r = 0: the swing's range, gravity's -g sin β along y, no scatter,
    and the normals as far apart as the origin fit is from y (the centroid fit being exact)."""
    rom, share = 40.0, 0.4
    _, samples = swing_specific_force("rolled segment", lever_arm_m=0.0, range_of_motion_deg=rom,
                                      out_of_plane_share=share)
    mounting = Rotation.from_euler("xyz", [20.0, 70.0, -35.0], degrees=True).as_matrix()
    position = sample_position(samples @ mounting, mounting).iloc[0]
    beta = share * np.radians(rom) / 2 / np.sqrt(2)
    assert position["range of motion (deg)"] == pytest.approx(rom, abs=0.01)
    assert position["mean along the true y axis (m/s^2)"] == pytest.approx(-G * np.sin(beta))
    assert position["SD along the true y axis (m/s^2)"] == pytest.approx(0.0, abs=1e-9)
    origin_error = plane_normal_errors(samples @ mounting, mounting)[ERROR_COLUMN].iloc[1]
    assert position["angle between the two normals (deg)"] == pytest.approx(origin_error, abs=1e-6)


def test_fits_verdict_says_which_way_the_sample_goes():
    def table(a, b):
        return pd.DataFrame({"fit": list(FITS.values()), ERROR_COLUMN: [a, b]})
    assert fits_verdict(table(9.80, 10.61)) == (
        "On this sample the origin-symmetric fit (b) is 10.61 deg and the centroid fit (a) 9.80 deg from the true "
        "medial-lateral axis: (b) is 0.81 deg further from the truth, contrary to the paper's argument that adding "
        "-a improves the fit.")
    assert fits_verdict(table(12.0, 2.5)).endswith("(b) is 9.50 deg closer, as the paper argues.")
