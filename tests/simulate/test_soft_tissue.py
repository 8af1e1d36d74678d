"""Soft-tissue artefacts: exact derivatives, where each mechanism acts, and its size.

The motion of every sensor on its bone is computed as in the cohort (drive = specific
force at the nominal attachment from the body's forward kinematics) for a sit-to-stand
(T3) and a walking (T6) trial of subject 0 on a 2 kHz grid.  Mechanisms are isolated by
switching one input of the :class:`TissueContext` off (the wobbling mass does not depend
on the context, so differences are exactly the other mechanisms).
"""

from dataclasses import replace
from functools import cache, lru_cache

import numpy as np
import pytest

from analysis.frames import STANDARD_GRAVITY_M_S2
from analysis.simulate.body import CoordinateTrajectories, forward_kinematics
from analysis.simulate.cohort import SimulationOptions, make_subject, subject_table, trial_plan
from analysis.simulate.imu import specific_force_in_segment
from analysis.simulate.sensors import lever_arm_m, outward_normal
from analysis.simulate.soft_tissue import SoftTissueParameters, TissueContext, soft_tissue_motion
from analysis.simulate.trajectory import Signal, pulse, smoothstep, sum_of_sines
from tests.simulate.derivative_checks import DT, FS, assert_derivative

SIDES = ("right", "left")
OPTIONS = SimulationOptions()
PARAMETERS: SoftTissueParameters = OPTIONS.soft_tissue_parameters
THIGH_SENSORS = ("lat_thigh_r", "fb_thigh_r", "lat_thigh_l", "fb_thigh_l")
SEATED_SENSORS = {"lat_waist", "lat_thigh_r", "lat_thigh_l"}
MUSCLE_SENSORS = {"fb_thigh_r", "fb_thigh_l"}
BONE_SENSORS = ("fb_head", "fb_chest", "fb_waist", "fb_shank_r", "fb_shank_l", "fb_foot_r", "fb_foot_l",
                "lat_head", "lat_chest", "lat_foot_r", "lat_foot_l")


def assert_exact_motion(sta, name=""):
    assert_derivative(sta.displacement_m, sta.velocity_m_s, rtol=1e-3, name=f"{name} velocity")
    # the wobble's acceleration comes from its equation of motion: integrating it back
    # drifts by round-off of the filter's steady state (~1e-9 m/s²), so only differences
    assert_derivative(sta.velocity_m_s, sta.acceleration_m_s2, rtol=3e-3, name=f"{name} acceleration",
                      kinks=True, integral_rtol=None)
    assert_derivative(sta.angles_rad, sta.rates_rad_s, rtol=1e-3, name=f"{name} angle rates")


@lru_cache(maxsize=1)
def subject():
    return make_subject(subject_table(OPTIONS)[0], 0, OPTIONS)


def sensor(sensor_id):
    return next(s for s in subject().sensors if s.spec.sensor_id == sensor_id)


@cache
def trial(test, repetition=1):
    plan = trial_plan(subject(), test, repetition, OPTIONS)
    time_s = np.arange(int(round(plan.duration_s * FS))) / FS
    coords, context = plan.coordinates(time_s)
    trajectories = CoordinateTrajectories.from_dict(time_s, {k: v.as_tuple() for k, v in coords.items()})
    return plan, time_s, context, forward_kinematics(subject().anthropometry, trajectories)


def motion(test, sensor_id, context=None):
    """The artefact motion of one sensor as the cohort computes it (optionally another context)."""
    _, _, trial_context, kinematics = trial(test)
    simulated = sensor(sensor_id)
    spec = simulated.spec
    lever = lever_arm_m(spec, subject().anthropometry)
    return soft_tissue_motion(
        model_segment=spec.model_segment, side=spec.side if spec.side != "none" else "right",
        placement=spec.placement, outward_normal=outward_normal(spec),
        drive_m_s2=specific_force_in_segment(kinematics[spec.model_segment], lever), sampling_rate_hz=FS,
        context=trial_context if context is None else context, parameters=PARAMETERS,
        scale=simulated.soft_tissue_scale,
    )


def zero_context(context: TissueContext) -> TissueContext:
    n = context.seated.value.size
    zero = Signal.constant(0.0, n)
    return TissueContext({s: zero for s in SIDES}, {s: zero for s in SIDES}, {s: zero for s in SIDES}, zero)


def all_sensor_ids():
    return [s.spec.sensor_id for s in subject().sensors]


def mirror(side):
    return -1.0 if side == "left" else 1.0


# --- exact derivatives -------------------------------------------------------------------------


@pytest.mark.parametrize("test", ["T3", "T6"])
@pytest.mark.parametrize("sensor_id", THIGH_SENSORS)
def test_thigh_sensor_artefacts_have_exact_derivatives(test, sensor_id):
    sta = motion(test, sensor_id)
    n = trial(test)[1].size
    for array in (sta.displacement_m, sta.velocity_m_s, sta.acceleration_m_s2, sta.angles_rad, sta.rates_rad_s):
        assert array.shape == (n, 3) and np.all(np.isfinite(array))
    assert_exact_motion(sta, f"{test} {sensor_id}")


@pytest.mark.parametrize("test", ["T3", "T6"])
def test_every_sensor_artefact_has_exact_derivatives(test):
    for sensor_id in all_sensor_ids():
        assert_exact_motion(motion(test, sensor_id), f"{test} {sensor_id}")


def test_artefacts_from_a_synthetic_context_have_exact_derivatives():
    """All four mechanisms at once, with every context input moving."""
    t = np.arange(0.0, 4.0, DT)
    knee = pulse(t, 0.5, 0.8, 0.6, 0.9) * 1.4 + sum_of_sines(t, [0.1], [1.3], [0.2]) + 0.2
    hip = pulse(t, 0.7, 0.6, 0.5, 0.7) * 1.2 + 0.1
    load = 0.5 + sum_of_sines(t, [0.4], [0.9], [0.0])
    seated = smoothstep(t, 1.0, 0.7) - smoothstep(t, 2.6, 0.5)
    context = TissueContext({s: knee for s in SIDES}, {s: hip for s in SIDES}, {s: load for s in SIDES}, seated)
    drive = np.column_stack([sum_of_sines(t, [2.0, 0.5], [1.1, 7.0], [0.1, 0.3]).value,
                             sum_of_sines(t, [1.0], [2.3], [1.0]).value,
                             STANDARD_GRAVITY_M_S2 + sum_of_sines(t, [3.0], [1.7], [0.5]).value])
    for segment, side, placement, normal in (("thigh_r", "right", "lateral", (0, 1, 0)),
                                             ("thigh_l", "left", "front", (1, 0, 0)),
                                             ("pelvis", "right", "lateral", (0, 1, 0)),
                                             ("shank_l", "left", "lateral", (0, -1, 0))):
        sta = soft_tissue_motion(model_segment=segment, side=side, placement=placement,
                                 outward_normal=np.array(normal, dtype=float), drive_m_s2=drive,
                                 sampling_rate_hz=FS, context=context, parameters=PARAMETERS, scale=1.3)
        assert_exact_motion(sta, f"{segment} {placement}")


# --- where each mechanism acts -----------------------------------------------------------------


@pytest.mark.parametrize("test", ["T3", "T6"])
def test_seated_deformation_acts_only_on_lateral_waist_and_thigh_and_only_while_seated(test):
    _, t, context, _ = trial(test)
    unseated = replace(context, seated=Signal.constant(0.0, t.size))
    seated = context.seated.value
    if test == "T3":
        assert seated.max() == 1.0 and seated.min() == 0.0
    else:
        np.testing.assert_array_equal(seated, 0.0)
    for sensor_id in all_sensor_ids():
        with_seat, without = motion(test, sensor_id), motion(test, sensor_id, unseated)
        np.testing.assert_array_equal(with_seat.displacement_m, without.displacement_m)
        np.testing.assert_array_equal(with_seat.acceleration_m_s2, without.acceleration_m_s2)
        delta, delta_rate = with_seat.angles_rad - without.angles_rad, with_seat.rates_rad_s - without.rates_rad_s
        if sensor_id not in SEATED_SENSORS:
            np.testing.assert_array_equal(delta, 0.0, err_msg=sensor_id)
            continue
        scale = sensor(sensor_id).soft_tissue_scale
        m = mirror(sensor(sensor_id).spec.side)
        expected = np.column_stack([m * PARAMETERS.seated_tilt_rad * scale * seated, np.zeros(t.size),
                                    m * PARAMETERS.seated_twist_rad * scale * seated])
        np.testing.assert_allclose(delta, expected, atol=1e-12, err_msg=sensor_id)
        np.testing.assert_allclose(delta_rate[:, 0], m * PARAMETERS.seated_tilt_rad * scale * context.seated.rate,
                                   atol=1e-12)
        assert np.all(delta[seated == 0.0] == 0.0)  # nothing while standing
        if test == "T3":
            assert np.abs(delta[seated == 1.0, 0]).min() == pytest.approx(PARAMETERS.seated_tilt_rad * scale)


@pytest.mark.parametrize("test", ["T3", "T6"])
def test_muscle_contraction_acts_only_on_the_frontal_thigh(test):
    _, t, context, _ = trial(test)
    unloaded = replace(context, load={s: Signal.constant(0.0, t.size) for s in SIDES})
    for sensor_id in all_sensor_ids():
        loaded, relaxed = motion(test, sensor_id), motion(test, sensor_id, unloaded)
        delta_u = loaded.displacement_m - relaxed.displacement_m
        delta_a = loaded.angles_rad - relaxed.angles_rad
        if sensor_id not in MUSCLE_SENSORS:
            np.testing.assert_array_equal(delta_u, 0.0, err_msg=sensor_id)
            np.testing.assert_array_equal(delta_a, 0.0, err_msg=sensor_id)
            continue
        spec = sensor(sensor_id).spec
        scale = sensor(sensor_id).soft_tissue_scale
        activation = context.load[spec.side].value * context.knee_flexion[spec.side].value / (np.pi / 2)
        assert activation.max() > (0.5 if test == "T3" else 0.1)  # rising from the chair; loading response in gait
        normal = outward_normal(spec)
        np.testing.assert_allclose(delta_u, (PARAMETERS.muscle_bulge_m * scale * activation)[:, None] * normal,
                                   atol=1e-15)
        np.testing.assert_allclose(delta_a[:, 0], 0.0, atol=1e-15)
        np.testing.assert_allclose(delta_a[:, 1], PARAMETERS.muscle_tilt_rad * scale * activation, atol=1e-15)
        np.testing.assert_allclose(delta_a[:, 2], mirror(spec.side) * PARAMETERS.muscle_twist_rad * scale * activation,
                                   atol=1e-15)
        # a few millimetres and degrees at most
        assert np.abs(delta_u).max() < 0.01 and np.degrees(np.abs(delta_a).max()) < 8.0


def test_joint_angle_sliding_acts_on_thigh_and_shank_and_the_hip_twist_on_the_lateral_waist():
    _, t, context, _ = trial("T6")
    zero = Signal.constant(0.0, t.size)
    straight = replace(context, knee_flexion={s: zero for s in SIDES})
    upright = replace(context, hip_flexion={s: zero for s in SIDES})
    for sensor_id in all_sensor_ids():
        spec = sensor(sensor_id).spec
        base = motion("T6", sensor_id)
        knee_part = base.displacement_m - motion("T6", sensor_id, straight).displacement_m
        hip_part = base.angles_rad - motion("T6", sensor_id, upright).angles_rad
        on_leg = spec.model_segment.startswith(("thigh", "shank"))
        assert (np.abs(knee_part).max() > 1e-4) == on_leg, sensor_id
        assert (np.abs(hip_part).max() > 0) == (sensor_id == "lat_waist"), sensor_id
        if on_leg and spec.placement == "lateral":  # sliding along the long axis only (no muscle term)
            np.testing.assert_array_equal(knee_part[:, :2], 0.0)
            assert np.all(knee_part[:, 2] * np.sign(context.knee_flexion[spec.side].value) >= 0.0)
    # lateral skin slides more than frontal (same knee, scale removed)
    for suffix in ("_r", "_l"):
        lateral = (motion("T6", f"lat_shank{suffix}").displacement_m
                   - motion("T6", f"lat_shank{suffix}", straight).displacement_m)[:, 2]
        frontal = (motion("T6", f"fb_shank{suffix}").displacement_m
                   - motion("T6", f"fb_shank{suffix}", straight).displacement_m)[:, 2]
        ratio = (np.abs(lateral).max() / sensor(f"lat_shank{suffix}").soft_tissue_scale) / (
            np.abs(frontal).max() / sensor(f"fb_shank{suffix}").soft_tissue_scale)
        assert ratio == pytest.approx(PARAMETERS.lateral_factor), suffix


def test_left_and_right_artefacts_are_mirror_images():
    """A mirrored drive and context give mirrored artefacts: displacement ``(x, -y, z)`` and
    rotations ``(-θx, θy, -θz)`` (pseudo-vectors reflected in the sagittal plane)."""
    t = np.arange(0.0, 3.0, DT)
    knee = pulse(t, 0.4, 0.7, 0.5, 0.7) * 1.2 + 0.1
    hip = pulse(t, 0.5, 0.6, 0.4, 0.6) * 0.9
    load = 0.6 + sum_of_sines(t, [0.3], [0.8], [0.4])
    seated = smoothstep(t, 0.8, 0.5)
    context = TissueContext({s: knee for s in SIDES}, {s: hip for s in SIDES}, {s: load for s in SIDES}, seated)
    drive = np.column_stack([sum_of_sines(t, [2.0], [1.1], [0.1]).value,
                             sum_of_sines(t, [1.5], [2.3], [1.0]).value,
                             STANDARD_GRAVITY_M_S2 + sum_of_sines(t, [3.0], [1.7], [0.5]).value])
    flip_vector, flip_rotation = np.array([1.0, -1.0, 1.0]), np.array([-1.0, 1.0, -1.0])
    for segment, placement, normal_right in (("thigh", "front", (1.0, 0.0, 0.0)),
                                             ("thigh", "lateral", (0.0, 1.0, 0.0)),
                                             ("shank", "front", (1.0, 0.0, 0.0)),
                                             ("shank", "lateral", (0.0, 1.0, 0.0))):
        common = dict(placement=placement, sampling_rate_hz=FS, context=context, parameters=PARAMETERS, scale=1.2)
        right = soft_tissue_motion(model_segment=f"{segment}_r", side="right", outward_normal=np.array(normal_right),
                                   drive_m_s2=drive, **common)
        left = soft_tissue_motion(model_segment=f"{segment}_l", side="left",
                                  outward_normal=np.array(normal_right) * flip_vector,
                                  drive_m_s2=drive * flip_vector, **common)
        label = f"{segment} {placement}"
        np.testing.assert_allclose(left.displacement_m, right.displacement_m * flip_vector, atol=1e-15, err_msg=label)
        np.testing.assert_allclose(left.acceleration_m_s2, right.acceleration_m_s2 * flip_vector, atol=1e-12,
                                   err_msg=label)
        np.testing.assert_allclose(left.angles_rad, right.angles_rad * flip_rotation, atol=1e-15, err_msg=label)
        np.testing.assert_allclose(left.rates_rad_s, right.rates_rad_s * flip_rotation, atol=1e-13, err_msg=label)


# --- sizes --------------------------------------------------------------------------------------


def test_wobbling_mass_is_excited_in_walking_by_millimetres():
    plan, t, context, _ = trial("T6")
    still = t < 1.0
    for sensor_id in all_sensor_ids():
        wobble = motion("T6", sensor_id, zero_context(context))  # the wobbling mass (and its rocking) alone
        u = wobble.displacement_m
        dynamic = u - u[0]
        assert np.ptp(dynamic, axis=0).max() > 5e-5, sensor_id  # excited: more than 0.05 mm
        assert np.abs(u).max() < 0.01, sensor_id  # millimetres (static sag included), not centimetres
        assert np.abs(dynamic).max() < 0.006, sensor_id
        # starts at rest in its equilibrium sag under gravity, k g / ω²
        assert np.abs(wobble.velocity_m_s[still]).max() < 1e-6, sensor_id
        assert np.abs(dynamic[still]).max() < 1e-6, sensor_id
        sag = np.linalg.norm(u[0])
        assert 0.05e-3 < sag < 6e-3, sensor_id
        # its rocking stays a few degrees
        assert np.degrees(np.abs(wobble.angles_rad).max()) < 8.0, sensor_id
    for sensor_id in THIGH_SENSORS:  # over muscle the mass visibly moves in gait
        u = motion("T6", sensor_id, zero_context(context)).displacement_m
        assert np.ptp(u, axis=0).max() > 5e-4, sensor_id


@pytest.mark.parametrize("test, limit_deg", [("T6", 10.0), ("T3", 20.0)])
def test_artefact_rotations_stay_a_few_degrees(test, limit_deg):
    for sensor_id in all_sensor_ids():
        angles = np.degrees(np.abs(motion(test, sensor_id).angles_rad).max())
        assert angles < limit_deg, sensor_id
        if sensor_id in BONE_SENSORS:  # over bone: small
            assert angles < 3.0, sensor_id
        elif sensor_id not in SEATED_SENSORS:
            assert angles < 10.0, sensor_id
