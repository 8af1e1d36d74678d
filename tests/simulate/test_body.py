"""The multi-segment body: known answers for poses, signs and exact derivatives."""

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from analysis.frames import STANDARD_GRAVITY_M_S2 as G
from analysis.simulate.body import (
    COORDINATE_NAMES,
    JOINT_AXES,
    SEGMENT_NAMES,
    Anthropometry,
    CoordinateTrajectories,
    forward_kinematics,
    joint_centres,
    standing_pelvis_height_m,
)
from analysis.simulate.rigid import imu_signals

HEIGHT_M = 1.75
BODY = Anthropometry.from_height(HEIGHT_M)
STAND = standing_pelvis_height_m(BODY)
OSIM = Path(__file__).resolve().parents[2].parent / "shared" / "datasets" / "kinematics" / "S4auto_model.osim"


def pose(**values):
    """Kinematics of a still pose, standing height unless ``pelvis_ty`` is given."""
    values.setdefault("pelvis_ty", STAND)
    return forward_kinematics(BODY, CoordinateTrajectories.constant(np.zeros(3), values))


def world_point(motions, segment, point):
    """World position (first sample) of a point given in the segment frame."""
    m = motions[segment]
    return m.pivot_position_m[0] + m.orientation[0].apply(point)


def toe(segment="foot_r"):
    return BODY.surface_point(segment, "back", 1.0)


# --- neutral standing ----------------------------------------------------------------


def test_neutral_still_pose_is_identity_and_sensors_read_gravity_up():
    motions = pose()
    rng = np.random.default_rng(0)
    for segment in SEGMENT_NAMES:
        m = motions[segment]
        assert np.allclose(m.orientation.as_matrix(), np.eye(3), atol=1e-15)
        for placement in ("front", "back", "lateral"):
            lever = BODY.surface_point(segment, placement, 0.3)
            mounting = Rotation.random(random_state=rng.integers(1 << 31)).as_matrix()
            acc, gyr = imu_signals(m, lever_arm_m=lever, mounting=mounting)
            assert np.allclose(acc @ mounting.T, [0.0, 0.0, -G], atol=1e-12)  # +9.81 up
            assert np.allclose(gyr, 0.0, atol=1e-15)
            assert np.allclose(np.linalg.norm(acc, axis=1), G)


def test_neutral_origins_at_documented_heights_and_soles_on_the_floor():
    h = HEIGHT_M
    motions = pose()
    heights = {name: -motions[name].pivot_position_m[0, 2] for name in SEGMENT_NAMES}
    assert STAND == pytest.approx(0.530 * h)
    assert heights["pelvis"] == pytest.approx(0.530 * h)
    assert heights["trunk"] == pytest.approx((0.530 + 0.055) * h)
    assert heights["head"] == pytest.approx(0.870 * h)
    for side in "rl":
        assert heights[f"thigh_{side}"] == pytest.approx(0.530 * h)
        assert heights[f"shank_{side}"] == pytest.approx(0.285 * h)
        assert heights[f"foot_{side}"] == pytest.approx(0.039 * h)
        for fraction in (-0.33, 0.0, 0.5, 1.0):  # heel to toe
            sole = world_point(motions, f"foot_{side}", BODY.surface_point(f"foot_{side}", "back", fraction))
            assert sole[2] == pytest.approx(0.0, abs=1e-12)
    vertex = world_point(motions, "head", BODY.surface_point("head", "front", 1.0) * [0, 0, 1])
    assert -vertex[2] == pytest.approx(h)
    assert motions["thigh_r"].pivot_position_m[0, 1] == pytest.approx(0.5 * 0.0955 * h)
    assert motions["thigh_l"].pivot_position_m[0, 1] == pytest.approx(-0.5 * 0.0955 * h)
    for name in SEGMENT_NAMES:
        assert motions[name].pivot_position_m[0, 0] == 0.0


def test_surface_points():
    thigh_r_lat = BODY.surface_point("thigh_r", "lateral", 0.5)
    thigh_l_lat = BODY.surface_point("thigh_l", "lateral", 0.5)
    assert thigh_r_lat[1] > 0 and thigh_l_lat[1] < 0
    assert BODY.surface_point("thigh_r", "medial")[1] < 0
    assert BODY.surface_point("shank_l", "medial")[1] > 0
    assert BODY.surface_point("pelvis", "lateral")[1] > 0
    assert BODY.surface_point("trunk", "front")[0] > 0 > BODY.surface_point("trunk", "back")[0]
    ankle_front = [0.020 * HEIGHT_M, 0.0, BODY.shank_length_m]
    assert np.allclose(BODY.surface_point("shank_r", "front", 1.0), ankle_front)
    # trunk and head axes point up, foot axis forward
    assert BODY.surface_point("trunk", "back", 1.0)[2] == pytest.approx(-BODY.trunk_length_m)
    assert BODY.surface_point("foot_r", "front", 1.0)[0] == pytest.approx(0.75 * 0.152 * HEIGHT_M)
    # the dorsum is above the sole
    assert BODY.surface_point("foot_r", "front", 0.5)[2] < BODY.surface_point("foot_r", "back", 0.5)[2]
    assert set(joint_centres(BODY)) == set(SEGMENT_NAMES) - {"pelvis"}


# --- analytic against numerical derivatives ------------------------------------------


def multisine_trajectories(duration_s=1.5, rate_hz=2000.0):
    """Every coordinate a sum of three sines with analytic derivatives."""
    t = np.arange(int(duration_s * rate_hz)) / rate_hz
    rng = np.random.default_rng(42)
    data = {}
    for name in COORDINATE_NAMES:
        translation = name.startswith("pelvis_t")
        amp = rng.uniform(0.05, 0.15, 3) if translation else rng.uniform(0.1, 0.35, 3)
        freq = rng.uniform(0.3, 2.5, 3)
        phase = rng.uniform(0, 2 * np.pi, 3)
        w = 2 * np.pi * freq
        arg = w[None, :] * t[:, None] + phase
        q = (amp * np.sin(arg)).sum(1) + (STAND if name == "pelvis_ty" else 0.0)
        qd = (amp * w * np.cos(arg)).sum(1)
        qdd = (-amp * w**2 * np.sin(arg)).sum(1)
        data[name] = (q, qd, qdd)
    return CoordinateTrajectories.from_dict(t, data)


def test_analytic_derivatives_match_numerical_ones():
    traj = multisine_trajectories()
    t = traj.time_s
    dt = t[1] - t[0]
    motions = forward_kinematics(BODY, traj)
    inner = slice(5, -5)
    for segment in SEGMENT_NAMES:
        m = motions[segment]
        rot = m.orientation
        # world angular velocity from central relative rotations R(t+h) R(t-h)^-1
        omega_num = np.full((t.size, 3), np.nan)
        omega_num[1:-1] = (rot[2:] * rot[:-2].inv()).as_rotvec() / (2 * dt)
        alpha_num = np.gradient(omega_num, dt, axis=0)
        vel_num = np.gradient(m.pivot_position_m, dt, axis=0)
        acc_num = np.gradient(vel_num, dt, axis=0)
        pairs = [
            ("angular velocity", omega_num, m.angular_velocity_rad_s),
            ("angular acceleration", alpha_num, m.angular_acceleration_rad_s2),
            ("velocity", vel_num, m.pivot_velocity_m_s),
            ("acceleration", acc_num, m.pivot_acceleration_m_s2),
        ]
        for what, numerical, analytic in pairs:
            scale = np.abs(analytic[inner]).max()
            assert scale > 0.1, (segment, what)  # the test exercises every quantity
            error = np.abs(numerical[inner] - analytic[inner]).max()
            assert error < 1e-4 * scale, f"{segment} {what}: error {error:.3g}, scale {scale:.3g}"
        # velocity itself integrates to the position (consistency of the position chain)
        assert np.allclose(
            np.gradient(m.pivot_velocity_m_s, dt, axis=0)[inner], m.pivot_acceleration_m_s2[inner],
            atol=1e-4 * np.abs(m.pivot_acceleration_m_s2).max(),
        )


def test_two_sensors_on_one_segment_see_the_same_rotation():
    motions = forward_kinematics(BODY, multisine_trajectories(duration_s=0.5, rate_hz=200.0))
    m = motions["shank_l"]
    m1 = Rotation.from_euler("xyz", [10, -40, 75], degrees=True).as_matrix()
    m2 = Rotation.from_euler("zyx", [-120, 15, 30], degrees=True).as_matrix()
    r1 = BODY.surface_point("shank_l", "lateral", 0.3)
    r2 = BODY.surface_point("shank_l", "front", 0.8)
    acc1, gyr1 = imu_signals(m, lever_arm_m=r1, mounting=m1)
    acc2, gyr2 = imu_signals(m, lever_arm_m=r2, mounting=m2)
    assert np.abs(gyr1 - gyr2).max() > 0.1  # different mountings: different raw signals
    assert np.allclose(gyr1 @ m1.T, gyr2 @ m2.T, atol=1e-12)
    # and the accelerometers differ by the rigid-body lever-arm terms, segment frame
    w = m.orientation.inv().apply(m.angular_velocity_rad_s)
    a = m.orientation.inv().apply(m.angular_acceleration_rad_s2)
    d = r2 - r1
    expected = np.cross(a, d) + np.cross(w, np.cross(w, d))
    assert np.allclose(acc2 @ m2.T - acc1 @ m1.T, expected, atol=1e-10)


def test_pure_hip_flexion_at_constant_rate_gives_centripetal_acceleration():
    rate = 3.0  # rad/s
    t = np.linspace(0.0, 1.0, 101)
    zeros = np.zeros_like(t)
    traj = CoordinateTrajectories.from_dict(
        t,
        {
            "hip_flexion_r": (-0.5 + rate * t, np.full_like(t, rate), zeros),
            "pelvis_ty": (np.full_like(t, STAND), zeros, zeros),
        },
    )
    motions = forward_kinematics(BODY, traj)
    m = motions["shank_r"]
    assert np.allclose(m.angular_velocity_rad_s, [0.0, rate, 0.0])
    assert np.allclose(m.angular_acceleration_rad_s2, 0.0)
    lever = BODY.surface_point("shank_r", "front", 0.6)
    mounting = Rotation.from_euler("xyz", [30, 20, -60], degrees=True).as_matrix()
    acc, gyr = imu_signals(m, lever_arm_m=lever, mounting=mounting)
    hip = motions["thigh_r"].pivot_position_m
    sensor = m.pivot_position_m + m.orientation.apply(lever)
    r_perp = sensor - hip
    r_perp[:, 1] = 0.0  # the hip axis is the world y axis through the hip centre
    accel_world = m.orientation.apply(acc @ mounting.T) + [0.0, 0.0, G]
    assert np.allclose(accel_world, -(rate**2) * r_perp, atol=1e-10)
    assert np.allclose(np.linalg.norm(accel_world, axis=1), rate**2 * np.linalg.norm(r_perp, axis=1))
    assert np.linalg.norm(r_perp, axis=1) == pytest.approx(
        np.hypot(BODY.thigh_length_m + 0.6 * BODY.shank_length_m, lever[0]) * np.ones_like(t)
    )
    assert np.allclose(gyr @ mounting.T, [0.0, rate, 0.0])


# --- sign conventions -----------------------------------------------------------------


ANGLE = 0.3  # rad


def test_hip_flexion_moves_the_knee_forward():
    for side in "rl":
        assert pose(**{f"hip_flexion_{side}": ANGLE})[f"shank_{side}"].pivot_position_m[0, 0] > 0.1


def test_knee_flexion_moves_the_ankle_backward_relative_to_the_thigh():
    for side in "rl":
        motions = pose(**{f"knee_angle_{side}": ANGLE, f"hip_flexion_{side}": 0.4})
        thigh = motions[f"thigh_{side}"]
        ankle = motions[f"foot_{side}"].pivot_position_m[0] - thigh.pivot_position_m[0]
        ankle_in_thigh = thigh.orientation[0].inv().apply(ankle)
        assert ankle_in_thigh[0] < -0.1


def test_dorsiflexion_lifts_the_toes():
    for side in "rl":
        neutral = world_point(pose(), f"foot_{side}", toe(f"foot_{side}"))
        lifted = world_point(pose(**{f"ankle_angle_{side}": ANGLE}), f"foot_{side}", toe(f"foot_{side}"))
        assert lifted[2] < neutral[2] - 0.03


def test_lumbar_extension_moves_the_head_backward_and_neck_flexion_forward():
    assert pose(lumbar_extension=ANGLE)["head"].pivot_position_m[0, 0] < -0.1
    vertex = np.array([0.0, 0.0, -BODY.head_length_m])
    assert world_point(pose(neck_flexion=ANGLE), "head", vertex)[0] > 0.03
    assert world_point(pose(lumbar_bending=ANGLE), "head", vertex)[1] > 0.1  # to the right
    assert world_point(pose(neck_bending=ANGLE), "head", vertex)[1] > 0.03
    nose = BODY.surface_point("head", "front", 0.5)
    assert world_point(pose(lumbar_rotation=ANGLE), "head", nose)[1] < -0.01  # turns left
    assert world_point(pose(neck_rotation=ANGLE), "head", nose)[1] < -0.01


def test_pelvis_tilt_positive_is_posterior_tilt():
    motions = pose(pelvis_tilt=ANGLE)
    assert motions["trunk"].pivot_position_m[0, 0] < -0.02  # top of the pelvis goes backward
    forward_axis = motions["pelvis"].orientation[0].apply([1.0, 0.0, 0.0])
    assert forward_axis[2] < -0.2  # the front lifts
    # IK of squats (anterior tilt) gives negative values: the front of the pelvis drops
    assert pose(pelvis_tilt=-ANGLE)["pelvis"].orientation[0].apply([1.0, 0.0, 0.0])[2] > 0.2


def test_pelvis_list_positive_drops_the_right_hip():
    motions = pose(pelvis_list=ANGLE)
    assert motions["thigh_r"].pivot_position_m[0, 2] > motions["thigh_l"].pivot_position_m[0, 2] + 0.02


def test_pelvis_rotation_positive_turns_left():
    motions = pose(pelvis_rotation=ANGLE)
    assert motions["thigh_r"].pivot_position_m[0, 0] > 0.02
    assert motions["thigh_l"].pivot_position_m[0, 0] < -0.02
    assert motions["pelvis"].orientation[0].apply([1.0, 0.0, 0.0])[1] < -0.2


def test_pelvis_translation_axes():
    m = pose(pelvis_tx=0.1, pelvis_ty=0.9, pelvis_tz=0.2)["pelvis"]
    assert np.allclose(m.pivot_position_m[0], [0.1, 0.2, -0.9])


def test_hip_adduction_moves_the_knee_toward_the_midline_on_both_sides():
    hip_y = BODY.hip_separation_m / 2
    assert pose(hip_adduction_r=ANGLE)["shank_r"].pivot_position_m[0, 1] < hip_y - 0.05
    assert pose(hip_adduction_l=ANGLE)["shank_l"].pivot_position_m[0, 1] > -hip_y + 0.05


def test_internal_hip_rotation_turns_the_toes_inward_on_both_sides():
    for side, inward in (("r", -1.0), ("l", +1.0)):
        motions = pose(**{f"hip_rotation_{side}": ANGLE})
        foot = motions[f"foot_{side}"]
        toes = world_point(motions, f"foot_{side}", toe(f"foot_{side}")) - foot.pivot_position_m[0]
        assert inward * toes[1] > 0.02


def test_positive_subtalar_angle_is_inversion_on_both_sides():
    for side in "rl":
        segment = f"foot_{side}"
        motions = pose(**{f"subtalar_angle_{side}": ANGLE})
        sole = BODY.surface_point(segment, "back", 0.5)
        medial = sole + BODY.surface_point(segment, "medial", 0.5) * [0, 1, 0]  # sole edges
        lateral = sole + BODY.surface_point(segment, "lateral", 0.5) * [0, 1, 0]
        assert world_point(motions, segment, medial)[2] < world_point(motions, segment, lateral)[2] - 0.01


def _to_ours(opensim_vector):
    x, y, z = opensim_vector
    return np.array([x, z, -y])  # OpenSim (X fwd, Y up, Z right) -> ours (x fwd, y right, z down)


def _floats(text):
    return np.array([float(v) for v in text.split()])


@pytest.mark.skipif(not OSIM.exists(), reason="OpenSim model not available")
def test_axes_agree_with_the_opensim_model():
    root = ET.parse(OSIM).getroot()
    joints = {j.get("name"): j for j in root.iter() if j.tag in ("CustomJoint", "PinJoint")}
    ours = {name: np.array(axis) for seg in SEGMENT_NAMES for name, axis in JOINT_AXES[seg]}
    # CustomJoints: exact axes (times the mirroring coefficient), in the same order
    custom = (("ground_pelvis", "pelvis"), ("hip_r", "thigh_r"), ("hip_l", "thigh_l"), ("back", "trunk"))
    for joint, segment in custom:
        transform = joints[joint].find("SpatialTransform")
        for k, (name, axis) in enumerate(JOINT_AXES[segment], start=1):
            ta = transform.find(f"TransformAxis[@name='rotation{k}']")
            assert ta.findtext("coordinates").strip() == name
            coefficient = _floats(ta.find("LinearFunction").findtext("coefficients"))[0]
            assert np.allclose(coefficient * _to_ours(_floats(ta.findtext("axis"))), axis)

    # knee (rotation1 of walker_knee), ankle and subtalar (PinJoint: z axis) are about axes
    # of the parent offset frame (orientation: body-fixed XYZ); our idealised axis is the
    # dominant component of the model's oblique one, with the same sign
    def model_axis(joint, local_axis):
        frame = joints[joint].find("frames").find("PhysicalOffsetFrame")
        orientation = Rotation.from_euler("XYZ", _floats(frame.findtext("orientation")))
        return _to_ours(orientation.apply(local_axis))

    for side in "rl":
        knee = joints[f"walker_knee_{side}"].find("SpatialTransform").find("TransformAxis[@name='rotation1']")
        knee_axis = model_axis(f"walker_knee_{side}", _floats(knee.findtext("axis")))
        assert knee_axis @ ours[f"knee_angle_{side}"] > 0.99
        assert model_axis(f"ankle_{side}", [0.0, 0.0, 1.0]) @ ours[f"ankle_angle_{side}"] > 0.97
        assert model_axis(f"subtalar_{side}", [0.0, 0.0, 1.0]) @ ours[f"subtalar_angle_{side}"] > 0.75


# --- validation -------------------------------------------------------------------------


def test_validation_errors():
    t = np.arange(5) * 0.01
    z = np.zeros(5)
    with pytest.raises(ValueError, match="hip_flexion_r"):  # the message lists valid names
        CoordinateTrajectories.from_dict(t, {"hip_flexion": (z, z, z)})
    with pytest.raises(ValueError, match="knee_angle_r_beta"):
        CoordinateTrajectories.from_dict(t, {"knee_angle_r_beta": (z, z, z)})
    with pytest.raises(ValueError, match="shape"):
        CoordinateTrajectories.from_dict(t, {"knee_angle_r": (z, z, np.zeros(4))})
    with pytest.raises(ValueError, match="shape"):
        CoordinateTrajectories.from_dict(t, {"knee_angle_r": (z[:, None], z, z)})
    with pytest.raises(ValueError, match="triple"):
        CoordinateTrajectories.from_dict(t, {"knee_angle_r": (z, z)})
    with pytest.raises(ValueError, match="1-D"):
        CoordinateTrajectories.from_dict(t[:, None], {})
    with pytest.raises(ValueError, match="unknown coordinate"):
        CoordinateTrajectories.constant(t).get("hip")
    with pytest.raises(ValueError, match="positive"):
        Anthropometry.from_height(-1.7)
    with pytest.raises(ValueError, match="unknown segment"):
        BODY.surface_point("arm_r", "front")
    with pytest.raises(ValueError, match="unknown placement"):
        BODY.surface_point("thigh_r", "top")
    with pytest.raises(ValueError, match="midline"):
        BODY.surface_point("trunk", "medial")
    with pytest.raises(ValueError, match="fraction_along"):
        BODY.surface_point("thigh_r", "front", 1.2)
    with pytest.raises(ValueError, match="fraction_along"):
        BODY.surface_point("foot_r", "back", -0.5)


def test_trajectories_are_read_only_copies():
    t = np.arange(3.0)
    q = np.zeros(3)
    traj = CoordinateTrajectories.from_dict(t, {"knee_angle_l": (q, q, q)})
    q[0] = 1.0
    assert traj.get("knee_angle_l")[0][0] == 0.0
    with pytest.raises(ValueError):
        traj.get("knee_angle_l")[0][0] = 2.0
    assert np.all(traj.get("hip_flexion_r")[0] == 0.0)  # missing coordinates are zero
