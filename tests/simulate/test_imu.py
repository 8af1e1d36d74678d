"""The skin-mounted IMU model against numerical differentiation and known cases."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from analysis.frames import STANDARD_GRAVITY_M_S2 as G
from analysis.simulate.imu import (
    DeviceModel,
    SoftTissueMotion,
    device_readings,
    skin_imu_signals,
    wobbling_mass,
)
from analysis.simulate.rigid import GRAVITY_WORLD_M_S2, at_rest, hinge_swing, imu_signals
from analysis.simulate.trajectory import sum_of_sines

FS = 2000.0


def _sta(time_s):
    def sig(a, f, p):
        return sum_of_sines(time_s, [a], [f], [p])

    parts = [sig(0.004, 1.3, 0.1), sig(0.003, 2.1, 0.7), sig(0.002, 0.9, 1.9)]
    angles = [sig(0.05, 1.1, 0.3), sig(0.04, 1.7, 2.0), sig(0.06, 0.7, 1.0)]
    return SoftTissueMotion(
        np.column_stack([p.value for p in parts]),
        np.column_stack([p.rate for p in parts]),
        np.column_stack([p.accel for p in parts]),
        np.column_stack([a.value for a in angles]),
        np.column_stack([a.rate for a in angles]),
    )


def test_skin_sensor_matches_numerical_differentiation_of_its_pose():
    motion = hinge_swing([0.3, 1.0, 0.2], amplitude_deg=35.0, frequency_hz=0.8, duration_s=2.0, sampling_rate_hz=FS)
    lever = np.array([0.05, 0.04, 0.3])
    mounting = Rotation.from_euler("xyz", [20, -30, 50], degrees=True).as_matrix()
    sta = _sta(motion.time_s)
    acc, gyr = skin_imu_signals(motion, lever_arm_m=lever, mounting=mounting, soft_tissue=sta)

    # numerical reference: sensor position and orientation, differentiated
    position = motion.orientation.apply(lever + sta.displacement_m)  # pivot fixed at the origin
    sensor_to_world = motion.orientation * sta.rotation() * Rotation.from_matrix(mounting)
    dt = 1.0 / FS
    accel_world = np.gradient(np.gradient(position, dt, axis=0), dt, axis=0)
    force_ref = sensor_to_world.inv().apply(accel_world - GRAVITY_WORLD_M_S2)
    relative = sensor_to_world[:-1].inv() * sensor_to_world[1:]
    gyr_ref = relative.as_rotvec() / dt  # body-frame rate at the mid-points
    inner = slice(5, -5)
    np.testing.assert_allclose(acc[inner], force_ref[inner], atol=2e-3)
    mid = 0.5 * (gyr[:-1] + gyr[1:])
    np.testing.assert_allclose(mid[inner], gyr_ref[inner], atol=2e-4 * np.abs(gyr).max())


def test_without_soft_tissue_it_is_the_rigid_model():
    motion = hinge_swing([0, 1, 0], amplitude_deg=20.0, frequency_hz=0.5, duration_s=1.0, sampling_rate_hz=100.0)
    a1, g1 = skin_imu_signals(motion, lever_arm_m=(0, 0, 0.2), mounting=np.eye(3))
    a2, g2 = skin_imu_signals(motion, lever_arm_m=(0, 0, 0.2), mounting=np.eye(3),
                              soft_tissue=SoftTissueMotion.zero(motion.time_s.size))
    a3, g3 = imu_signals(motion, lever_arm_m=(0, 0, 0.2), mounting=np.eye(3))
    np.testing.assert_allclose(a1, a3)
    np.testing.assert_allclose(a2, a3, atol=1e-12)
    np.testing.assert_allclose(g2, g3, atol=1e-12)


def test_sensor_at_rest_reads_gravity_up():
    acc, gyr = skin_imu_signals(at_rest(1.0, 100.0), lever_arm_m=(0.1, 0.0, 0.3), mounting=np.eye(3))
    np.testing.assert_allclose(acc, np.tile([0.0, 0.0, -G], (100, 1)), atol=1e-12)
    np.testing.assert_allclose(gyr, 0.0, atol=1e-15)


def test_wobbling_mass_sags_at_rest_and_resonates():
    n = 4000
    rest = np.tile([0.0, 0.0, -G], (n, 1))
    u, u_dot, u_ddot = wobbling_mass(rest, 1000.0, natural_frequency_hz=10.0, damping_ratio=0.3)
    wn = 2 * np.pi * 10.0
    np.testing.assert_allclose(u[:, 2], G / wn**2, rtol=1e-9)  # sags along +z (down) by g/ω²
    np.testing.assert_allclose(u_dot, 0.0, atol=1e-12)
    np.testing.assert_allclose(u_ddot, 0.0, atol=1e-8 * G)  # equilibrium to rounding of the filter
    # driven at resonance the amplitude is F / (2 ζ ω²)
    t = np.arange(n) / 1000.0
    drive = np.zeros((n, 3))
    drive[:, 0] = np.sin(wn * t)
    u, u_dot, u_ddot = wobbling_mass(drive, 1000.0, natural_frequency_hz=10.0, damping_ratio=0.3)
    steady = u[n // 2:, 0]
    assert np.ptp(steady) / 2 == pytest.approx(1.0 / (2 * 0.3 * wn**2), rel=0.02)
    # its acceleration is the derivative of its velocity
    np.testing.assert_allclose(np.gradient(u_dot[:, 0], 1e-3)[10:-10], u_ddot[10:-10, 0],
                               atol=2e-3 * np.abs(u_ddot).max())


def test_device_clips_only_beyond_the_range_and_quantises():
    rng = np.random.default_rng(0)
    device = DeviceModel(acc_range_g=4.0, gyr_range_dps=400.0, acc_noise_m_s2=0.0, gyr_noise_rad_s=0.0,
                         acc_bias_m_s2=np.zeros(3), gyr_bias_rad_s=np.zeros(3))
    full = 4.0 * G
    acc = np.array([[0.99 * full, -0.5 * full, 0.0], [1.2 * full, -1.5 * full, 3.0]])
    gyr = np.radians([[399.0, 0.0, -10.0], [450.0, -401.0, 0.0]])
    acc_out, gyr_out = device_readings(acc, gyr, device, rng)
    step = 2 * full / 2**16
    np.testing.assert_allclose(acc_out[0], acc[0], atol=step / 2)
    np.testing.assert_allclose(acc_out[1], [full, -full, 3.0], atol=step / 2)
    np.testing.assert_allclose(np.degrees(gyr_out[1, :2]), [400.0, -400.0])
    assert np.all(np.abs(acc_out) <= full) and np.all(np.abs(np.degrees(gyr_out)) <= 400.0 + 1e-9)
