"""Motion templates fitted to real kinematics: the committed tables, their API, and (when the
source trials are present) that they reproduce the trials and are re-fitted byte for byte."""

import inspect
import json
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import CubicSpline
from scipy.spatial.transform import Rotation

from analysis.simulate import templates
from analysis.simulate.fitting import fit_templates as fit
from analysis.simulate.templates import (
    MotionTemplate,
    available_postures,
    available_templates,
    fourier_series,
    load_posture,
    load_template,
)

REPO_ROOT = Path(__file__).resolve().parents[2]
SOURCE = REPO_ROOT.parent / "shared" / "datasets" / "kinematics"
COMMITTED = REPO_ROOT / "analysis" / "simulate" / "templates"
needs_source = pytest.mark.skipif(
    not SOURCE.is_dir(),
    reason=f"source kinematics {SOURCE} not available (../shared/datasets/kinematics relative to the repo)",
)

MOTIONS = ("gait", "gait_trunk_sway", "sit_to_stand", "squat")
MODEL = "S4auto_model.osim"
EXPECTED_COORDINATES = {
    "pelvis_tilt", "pelvis_list", "pelvis_rotation", "pelvis_tx", "pelvis_ty", "pelvis_tz",
    "lumbar_extension", "lumbar_bending", "lumbar_rotation",
    *(f"{j}_{s}" for s in "rl" for j in (
        "hip_flexion", "hip_adduction", "hip_rotation", "knee_angle", "ankle_angle", "subtalar_angle"
    )),
}  # fmt: skip


def deg(x):
    return np.degrees(x)


def provenance():
    return json.loads((COMMITTED / "provenance.json").read_text())


# ----------------------------------------------------------------------------- committed tables


def test_available_templates_and_postures():
    assert available_templates() == MOTIONS
    assert available_postures() == ("quiet_stance",)
    assert "shared" not in inspect.getsource(templates)  # reads only the committed files


def test_unknown_template_names_raise():
    with pytest.raises(KeyError, match="available"):
        load_template("cartwheel")
    with pytest.raises(KeyError):
        load_template("quiet_stance")  # a posture, not a motion
    with pytest.raises(KeyError):
        load_posture("gait")


@pytest.mark.parametrize("name", MOTIONS)
def test_template_loads_with_consistent_shapes(name):
    t = load_template(name)
    n, width = len(t.coordinates), 2 * t.harmonics + 1
    assert set(t.coordinates) == EXPECTED_COORDINATES and n == 21
    assert t.mean.shape == t.sd.shape == (n, width)
    assert t.drift_per_cycle.shape == t.drift_per_cycle_sd.shape == (n,)
    assert np.all(t.sd >= 0) and t.cycle_duration_s > 0 and t.cycle_duration_sd_s >= 0
    assert all(0.0 <= v < 1.0 for v in t.events.values()) and t.events
    assert t.n_cycles == provenance()["templates"][name]["n_cycles"]
    assert not t.mean.flags.writeable
    values = t.evaluate(np.zeros((3, 4)))
    assert set(values) == set(t.coordinates) and values["knee_angle_r"].shape == (3, 4)
    assert np.ndim(t.evaluate(0.25)["hip_flexion_l"]) == 0


@pytest.mark.parametrize("name", MOTIONS)
def test_derivatives_match_finite_differences(name):
    t = load_template(name)
    step = 1e-4
    phi = np.arange(-0.2, 1.2, step)
    q = [np.array([t.evaluate(phi, d)[c] for c in t.coordinates]) for d in range(4)]
    for d in (1, 2, 3):
        numeric = np.gradient(q[d - 1], step, axis=1)[:, 1:-1]
        analytic = q[d][:, 1:-1]
        scale = np.abs(analytic).max(axis=1, keepdims=True) + 1e-9
        assert np.all(np.abs(numeric - analytic) <= 1e-3 * scale), (name, d)


@pytest.mark.parametrize("name", MOTIONS)
def test_periodic_up_to_the_drift(name):
    t = load_template(name)
    for d in range(3):
        start, end = t.evaluate(0.0, d), t.evaluate(1.0, d)
        for i, c in enumerate(t.coordinates):
            drift = t.drift_per_cycle[i] if d == 0 else 0.0
            assert end[c] - start[c] == pytest.approx(drift, abs=1e-10), (c, d)
    assert t.evaluate(2.3)["knee_angle_r"] == pytest.approx(t.evaluate(0.3)["knee_angle_r"], abs=1e-12)


def test_drift_only_on_gait_progression():
    for name in MOTIONS:
        t = load_template(name)
        others = np.delete(t.drift_per_cycle, t.index("pelvis_tx"))
        assert np.all(others == 0.0), name
    gait = load_template("gait")
    stride_m = gait.drift_per_cycle[gait.index("pelvis_tx")]
    assert 1.1 < stride_m < 1.7
    assert 1.0 < stride_m / gait.cycle_duration_s < 1.6  # m/s
    assert load_template("sit_to_stand").drift_per_cycle[0] == 0.0


def test_function_matches_evaluate():
    t = load_template("sit_to_stand")
    phi = np.linspace(0, 1, 17)
    f = t.function("knee_angle_l")
    for d in range(3):
        np.testing.assert_allclose(f(phi, d), t.evaluate(phi, d)["knee_angle_l"], rtol=1e-12, atol=1e-12)
    with pytest.raises(KeyError):
        t.function("neck_flexion")


def test_fourier_series_matches_direct_sum():
    rng = np.random.default_rng(3)
    c = rng.normal(size=(2, 7))  # H = 3
    phi = rng.uniform(-1, 2, size=5)
    k = np.arange(1, 4)
    arg = 2 * np.pi * np.outer(k, phi)
    direct = c[:, :1] + c[:, 1:4] @ np.cos(arg) + c[:, 4:] @ np.sin(arg)
    np.testing.assert_allclose(fourier_series(c, phi), direct.T, atol=1e-12)
    with pytest.raises(ValueError):
        fourier_series(c, phi, derivative=-1)


def test_sample_is_deterministic_for_a_seed():
    t = load_template("gait")
    a = t.sample(np.random.default_rng(42))
    b = t.sample(np.random.default_rng(42))
    c = t.sample(np.random.default_rng(43))
    np.testing.assert_array_equal(a.mean, b.mean)
    assert a.cycle_duration_s == b.cycle_duration_s
    np.testing.assert_array_equal(a.drift_per_cycle, b.drift_per_cycle)
    assert not np.array_equal(a.mean, c.mean)
    still = t.sample(np.random.default_rng(1), spread_scale=0.0)
    np.testing.assert_array_equal(still.mean, t.mean)
    assert still.cycle_duration_s == t.cycle_duration_s
    np.testing.assert_array_equal(a.sd, t.sd)  # spreads carried over


def test_sample_has_the_expected_spread():
    t = load_template("sit_to_stand")
    rng = np.random.default_rng(2024)
    n = 4000
    draws = [t.sample(rng) for _ in range(n)]
    coefficients = np.stack([d.mean for d in draws])
    durations = np.array([d.cycle_duration_s for d in draws])
    varying = t.sd > 0
    ratio = coefficients.std(axis=0, ddof=1)[varying] / t.sd[varying]
    assert np.all(np.abs(ratio - 1) < 0.08)
    z = (coefficients.mean(axis=0)[varying] - t.mean[varying]) / (t.sd[varying] / np.sqrt(n))
    assert np.all(np.abs(z) < 5)
    assert durations.std(ddof=1) == pytest.approx(t.cycle_duration_sd_s, rel=0.08)
    assert durations.mean() == pytest.approx(t.cycle_duration_s, abs=5 * t.cycle_duration_sd_s / np.sqrt(n))
    half = np.stack([t.sample(rng, spread_scale=0.5).mean for _ in range(1000)])
    assert np.median(half.std(axis=0)[varying] / t.sd[varying]) == pytest.approx(0.5, rel=0.1)
    wide = [t.sample(rng, spread_scale=200.0).cycle_duration_s for _ in range(200)]
    assert min(wide) > 0  # truncated to stay positive


def test_scaled_changes_only_the_oscillation_of_the_named_coordinates():
    t = load_template("gait")
    s = t.scaled({"knee_angle_r": 1.5, "lumbar_rotation": -1.0})
    phi = np.linspace(0, 1, 101)
    q, r = t.evaluate(phi), s.evaluate(phi)
    a0 = t.mean[t.index("knee_angle_r"), 0]
    np.testing.assert_allclose(r["knee_angle_r"] - a0, 1.5 * (q["knee_angle_r"] - a0), atol=1e-12)
    np.testing.assert_allclose(r["hip_flexion_r"], q["hip_flexion_r"], atol=0)
    np.testing.assert_allclose(r["pelvis_tx"], q["pelvis_tx"], atol=0)
    i = t.index("lumbar_rotation")
    np.testing.assert_allclose(s.sd[i], t.sd[i])  # |gain| on the SD, a0 untouched
    with pytest.raises(KeyError):
        t.scaled({"elbow_flex_r": 2.0})


def test_constructor_validates_shapes():
    good = dict(
        name="x", coordinates=("a", "b"), harmonics=1, mean=np.zeros((2, 3)), sd=np.zeros((2, 3)),
        drift_per_cycle=np.zeros(2), cycle_duration_s=1.0, cycle_duration_sd_s=0.0,
    )  # fmt: skip
    MotionTemplate(**good)
    with pytest.raises(ValueError):
        MotionTemplate(**{**good, "mean": np.zeros((2, 5))})
    with pytest.raises(ValueError):
        MotionTemplate(**{**good, "cycle_duration_s": 0.0})
    with pytest.raises(ValueError):
        MotionTemplate(**{**good, "sd": -np.ones((2, 3))})


def test_sit_to_stand_is_physiologically_plausible():
    t = load_template("sit_to_stand")
    phi = np.linspace(0, 1, 1001)
    q = t.evaluate(phi)
    standing = (phi > t.events["standing_start"]) & (phi < t.events["standing_end"])
    for side in "rl":
        knee = deg(q[f"knee_angle_{side}"])
        assert 80 <= knee[0] <= 100  # seated
        assert 0 <= knee.min() <= 15 and standing[np.argmin(knee)]  # standing
        hip = deg(q[f"hip_flexion_{side}"])
        assert 60 <= hip[0] <= 100 and hip.max() > 95 and -10 < hip[standing].min() < 15
    ty = q["pelvis_ty"]
    assert 0.3 < ty[standing].max() - ty[0] < 0.5  # the pelvis rises by a thigh length or so
    assert t.events["seat_off"] < t.events["standing_start"] < t.events["standing_end"] < t.events["seat_on"]
    assert 2.0 < t.cycle_duration_s < 3.5


@pytest.mark.parametrize("name", ["gait", "gait_trunk_sway"])
def test_gait_is_physiologically_plausible(name):
    t = load_template(name)
    phi = np.linspace(0, 1, 1001, endpoint=False)
    q = t.evaluate(phi)
    peaks = {}
    for side in "rl":
        knee = deg(q[f"knee_angle_{side}"])
        assert 55 <= knee.max() <= 70
        peaks[side] = phi[np.argmax(knee)]
        hip = deg(q[f"hip_flexion_{side}"])
        assert 35 <= hip.max() - hip.min() <= 50
    assert 0.6 < peaks["r"] < 0.85  # right swing: after toe-off, before the next heel strike
    assert abs(((peaks["l"] - peaks["r"]) % 1.0) - 0.5) < 0.05  # legs half a cycle apart
    assert deg(q["knee_angle_r"][0]) < 15  # near full extension at heel strike
    assert t.events["right_heel_strike"] == 0.0 and 0.4 < t.events["left_heel_strike"] < 0.6
    assert 0.9 < t.cycle_duration_s < 1.3


def test_trunk_sway_template_sways_more():
    normal, sway = load_template("gait").evaluate(np.linspace(0, 1, 500)), load_template(
        "gait_trunk_sway"
    ).evaluate(np.linspace(0, 1, 500))
    assert np.ptp(sway["pelvis_tilt"]) > np.ptp(normal["pelvis_tilt"])


def test_squat_is_physiologically_plausible():
    t = load_template("squat")
    q = t.evaluate(np.linspace(0, 1, 1001))
    knee = deg(q["knee_angle_r"])
    assert knee[0] < 15 and 80 < knee.max() < 120
    assert abs(np.linspace(0, 1, 1001)[np.argmax(knee)] - t.events["bottom"]) < 0.05


def test_quiet_stance_posture():
    p = load_posture()
    assert set(p.coordinates) == EXPECTED_COORDINATES
    values = p.as_dict()
    for c in ("pelvis_rotation", "pelvis_tx", "pelvis_tz"):
        assert abs(values[c]) < 1e-3  # heading and horizontal position removed
    assert 0.8 < values["pelvis_ty"] < 1.1
    assert abs(deg(values["knee_angle_r"])) < 10 and abs(deg(values["hip_flexion_l"])) < 10
    angles = [i for i, c in enumerate(p.coordinates) if c not in ("pelvis_tx", "pelvis_ty", "pelvis_tz")]
    assert np.all(p.sd > 0) and np.all(deg(p.sd[angles]) < 2)
    assert np.all((p.sway_frequency_hz > 0) & (p.sway_frequency_hz <= 6))
    assert np.all((p.sway_mean_frequency_hz > 0) & (p.sway_mean_frequency_hz <= 6))
    assert p.duration_s == pytest.approx(5.16)


def test_provenance_records_the_source_and_the_fits():
    doc = provenance()
    src = doc["source"]
    assert src["repository"] == "keenon/nimblephysics" and src["commit"] == "c405b05"
    assert src["path"] == "data/grf/Subject4/"
    assert "BSD-2-Clause" in doc["licence"] and src["copyright"]
    assert doc["fitting_script"] == "analysis/simulate/fitting/fit_templates.py"
    for name in ("S4auto_STS1_ik.mot", "S4auto_walking1_ik.mot", "S4auto_static1_ik.mot", MODEL):
        assert len(src["files"][name]["sha256"]) == 64
    for name in MOTIONS:
        entry = doc["templates"][name]
        assert entry["harmonics"] == load_template(name).harmonics
        assert len(entry["cycles"]) == entry["n_cycles"]
        assert entry["fit_residual_rms_max_angle_deg"] < fit.RESIDUAL_TOLERANCE_DEG
        assert entry["filter"]["cutoff_hz"] == (10.0 if name.startswith("gait") else 6.0)
    assert doc["templates"]["sit_to_stand"]["n_cycles"] == 5


# ----------------------------------------------------------------------------- fitting helpers


def test_read_mot_parses_header_and_converts_degrees(tmp_path):
    text = (
        "Coordinates\nversion=1\nnRows=2\nnColumns=3\ninDegrees=yes\n\nendheader\n"
        "time\tknee_angle_r\tpelvis_tx\n0\t90\t1.5\n0.01\t45\t1.6\n"
    )
    path = tmp_path / "x.mot"
    path.write_text(text)
    table = fit.read_mot(path)
    np.testing.assert_allclose(table["knee_angle_r"], [np.pi / 2, np.pi / 4])
    np.testing.assert_allclose(table["pelvis_tx"], [1.5, 1.6])  # translations untouched
    assert table.attrs["header"]["inDegrees"] == "yes"
    path.write_text(text.replace("nRows=2", "nRows=3"))
    with pytest.raises(ValueError, match="rows"):
        fit.read_mot(path)


def test_remove_heading_rotates_the_whole_body_about_the_vertical():
    rng = np.random.default_rng(0)
    values = rng.normal(scale=0.3, size=(6, len(fit.COORDINATES)))
    heading = 0.4
    out = fit.remove_heading(values, heading)
    ia = [fit.COORDINATES.index(c) for c in ("pelvis_tilt", "pelvis_list", "pelvis_rotation")]
    ip = [fit.COORDINATES.index(c) for c in ("pelvis_tx", "pelvis_ty", "pelvis_tz")]
    before = Rotation.from_euler("ZXY", values[:, ia])
    after = Rotation.from_euler("ZXY", out[:, ia])
    turn = Rotation.from_rotvec([0, heading, 0])
    np.testing.assert_allclose((turn * after).as_matrix(), before.as_matrix(), atol=1e-12)
    np.testing.assert_allclose(turn.apply(out[:, ip]), values[:, ip], atol=1e-12)
    others = [i for i in range(len(fit.COORDINATES)) if i not in ia + ip]
    np.testing.assert_array_equal(out[:, others], values[:, others])
    flat = np.zeros((1, len(fit.COORDINATES)))
    flat[0, ia[2]] = 0.1
    assert fit.remove_heading(flat, 0.3)[0, ia[2]] == pytest.approx(-0.2)  # plain subtraction when level


def test_fourier_fit_and_phase_shift_are_exact():
    rng = np.random.default_rng(5)
    c = rng.normal(size=(3, 9))  # H = 4
    phi = fit.phase_grid()
    np.testing.assert_allclose(fit.fourier_fit(fourier_series(c, phi), 4), c, atol=1e-12)
    shifted = fit.shift_phase(c, 0.37)
    np.testing.assert_allclose(fourier_series(shifted, phi), fourier_series(c, phi + 0.37), atol=1e-12)


def test_fit_cycle_removes_the_endpoint_mismatch():
    t = np.linspace(0, 2, 201)
    y = np.column_stack([np.sin(2 * np.pi * t / 2) + 0.3 * t, 1.0 + 0.5 * t])
    spline = CubicSpline(t, y)
    result = fit.fit_cycle(spline, 0.0, 2.0, 3, [False, True])
    np.testing.assert_allclose(result.mismatch, [0.6, 1.0], atol=1e-9)
    np.testing.assert_allclose(result.drift, [0.0, 1.0], atol=1e-9)
    np.testing.assert_allclose(result.coefficients[0, 0], 0.3, atol=1e-6)  # cycle mean kept as a0
    np.testing.assert_allclose(result.residual, 0.0, atol=1e-6)


# ----------------------------------------------------------------------------- against the source


def _source_cycles(name):
    """Time-normalised filtered source cycles of a repetition template, at the template's phases."""
    entry = provenance()["templates"][name]
    phi = np.linspace(0, 1, 201)
    out = []
    for cycle in entry["cycles"]:
        table = fit.read_mot(SOURCE / cycle["file"])
        time = table["time"].to_numpy()
        values = fit.lowpass(table[list(fit.COORDINATES)].to_numpy(), entry["filter"]["cutoff_hz"], 100.0)
        spline = CubicSpline(time, values, axis=0)
        out.append(spline(cycle["start_s"] + phi * cycle["duration_s"]))
    return phi, np.stack(out)  # (n_cycles, n_phase, n_coords)


FLEXION = ("knee_angle_r", "knee_angle_l", "hip_flexion_r", "hip_flexion_l", "lumbar_extension")


@needs_source
def test_sit_to_stand_reproduces_each_source_cycle():
    t = load_template("sit_to_stand")
    phi, cycles = _source_cycles("sit_to_stand")
    assert cycles.shape[0] == 5
    template = t.evaluate(phi)
    for c in FLEXION:
        i = fit.COORDINATES.index(c)
        model = deg(template[c])
        rms_each = np.sqrt(((deg(cycles[:, :, i]) - model) ** 2).mean(axis=1))
        # one cycle (the longest-standing one) deviates ~8 deg in hip flexion; the others far less
        assert np.all(rms_each < 9.0), (c, rms_each)
        assert np.median(rms_each) < 6.0, (c, rms_each)
        average = deg(cycles[:, :, i]).mean(axis=0)
        assert np.sqrt(((average - model) ** 2).mean()) < 1.0, c


@needs_source
def test_squat_reproduces_the_source_cycles():
    t = load_template("squat")
    phi, cycles = _source_cycles("squat")
    template = t.evaluate(phi)
    for c in FLEXION:
        i = fit.COORDINATES.index(c)
        average = deg(cycles[:, :, i]).mean(axis=0)
        assert np.sqrt(((average - deg(template[c])) ** 2).mean()) < 1.0, c


@needs_source
@pytest.mark.parametrize("name", ["gait", "gait_trunk_sway"])
def test_gait_reproduces_each_source_stride(name):
    t = load_template(name)
    entry = provenance()["templates"][name]
    major = FLEXION + ("ankle_angle_r", "ankle_angle_l", "pelvis_tilt", "pelvis_list", "pelvis_rotation")
    for stride in entry["cycles"]:
        table = fit.read_mot(SOURCE / stride["file"])
        time = table["time"].to_numpy()
        values = fit.lowpass(table[list(fit.COORDINATES)].to_numpy(), entry["filter"]["cutoff_hz"], 100.0)
        inside = (time >= stride["start_s"]) & (time <= stride["end_s"])
        phase = ((time[inside] - stride["events_s"]["right_heel_strike"]) / stride["duration_s"]) % 1.0
        model = t.evaluate(phase)
        for c in major:
            source = values[inside, fit.COORDINATES.index(c)]
            if c == "pelvis_rotation":  # heading removed in the template
                source = source - np.radians(entry["heading_removed_deg"][stride["file"]])
            rms = np.sqrt(np.mean(deg(source - model[c]) ** 2))
            assert rms < 2.5, (stride["file"], c, rms)


@needs_source
def test_refit_is_byte_identical_to_the_committed_files(tmp_path):
    written = fit.write_templates(SOURCE, tmp_path)
    committed = sorted(p.name for p in COMMITTED.iterdir() if p.is_file())
    assert sorted(p.name for p in written) == committed
    for path in written:
        assert path.read_bytes() == (COMMITTED / path.name).read_bytes(), path.name


@needs_source
def test_provenance_hashes_match_the_source_files():
    for name, info in provenance()["source"]["files"].items():
        assert fit.sha256(SOURCE / name) == info["sha256"], name
