"""Ideal IMU signals from rigid-body kinematics, with analytic derivatives.

Frames: the world frame is the body frame {0} of the subject at rest (x forward,
y right, z down), so gravity is ``(0, 0, +g)`` in it.  A segment's orientation is
``R_ws(t)`` (segment to world).  A sensor sits at ``lever_arm_m`` (segment frame) from
the segment's pivot and is mounted with ``mounting`` (``d_segment = mounting @ d_sensor``,
i.e. the sensor's true calibration ``0_i R`` when the segment frame at rest is {0}).

Specific force, what an accelerometer reads (sensor frame)::

    f = M^T R_ws^T (a_pivot + α × r + ω × (ω × r) - g),   r = R_ws @ lever_arm

and the gyroscope reads ``M^T R_ws^T ω`` (ω, α in the world frame).  A sensor at rest
reads ``-g``: +9.81 m/s^2 pointing up.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from analysis.frames import STANDARD_GRAVITY_M_S2

#: Gravity in the world frame (z down), m/s^2.
GRAVITY_WORLD_M_S2 = np.array([0.0, 0.0, STANDARD_GRAVITY_M_S2])


@dataclass(frozen=True)
class SegmentMotion:
    """Kinematics of one rigid segment, sampled: orientation and its derivatives.

    Attributes
    ----------
    time_s
        (N,) sample times.
    orientation
        ``R_ws(t)``, a scipy ``Rotation`` of length N (segment to world).
    angular_velocity_rad_s
        (N, 3) in the world frame.
    angular_acceleration_rad_s2
        (N, 3) in the world frame.
    pivot_acceleration_m_s2
        (N, 3) linear acceleration of the pivot (the segment's origin) in the world frame.
    pivot_position_m, pivot_velocity_m_s
        (N, 3) position and velocity of the pivot in the world frame, or ``None`` where
        only the signals are needed.
    """

    time_s: np.ndarray
    orientation: Rotation
    angular_velocity_rad_s: np.ndarray
    angular_acceleration_rad_s2: np.ndarray
    pivot_acceleration_m_s2: np.ndarray
    pivot_position_m: np.ndarray | None = None
    pivot_velocity_m_s: np.ndarray | None = None


def hinge_swing(
    axis_world,
    *,
    amplitude_deg: float,
    frequency_hz: float,
    duration_s: float,
    sampling_rate_hz: float,
    offset_deg: float = 0.0,
) -> SegmentMotion:
    """A segment swinging about a fixed world axis through its pivot, ``θ = θ0 + A sin(2π f t)``.

    Angular velocity and acceleration are the analytic derivatives.
    """
    axis = np.asarray(axis_world, dtype=float)
    axis = axis / np.linalg.norm(axis)
    time_s = np.arange(int(round(duration_s * sampling_rate_hz))) / sampling_rate_hz
    omega = 2.0 * np.pi * frequency_hz
    amplitude = np.radians(amplitude_deg)
    theta = np.radians(offset_deg) + amplitude * np.sin(omega * time_s)
    theta_dot = amplitude * omega * np.cos(omega * time_s)
    theta_ddot = -amplitude * omega**2 * np.sin(omega * time_s)
    return SegmentMotion(
        time_s=time_s,
        orientation=Rotation.from_rotvec(theta[:, None] * axis),
        angular_velocity_rad_s=theta_dot[:, None] * axis,
        angular_acceleration_rad_s2=theta_ddot[:, None] * axis,
        pivot_acceleration_m_s2=np.zeros((time_s.size, 3)),
    )


def at_rest(duration_s: float, sampling_rate_hz: float, orientation: Rotation | None = None) -> SegmentMotion:
    """A segment held still (quiet stance of an ideal subject)."""
    n = int(round(duration_s * sampling_rate_hz))
    orientation = Rotation.identity() if orientation is None else orientation
    zeros = np.zeros((n, 3))
    return SegmentMotion(
        time_s=np.arange(n) / sampling_rate_hz,
        orientation=Rotation.concatenate([orientation] * n) if n else orientation,
        angular_velocity_rad_s=zeros,
        angular_acceleration_rad_s2=zeros,
        pivot_acceleration_m_s2=zeros,
    )


def imu_signals(motion: SegmentMotion, *, lever_arm_m, mounting) -> tuple[np.ndarray, np.ndarray]:
    """Ideal accelerometer (specific force, m/s^2) and gyroscope (rad/s) in the sensor frame.

    Parameters
    ----------
    motion
        The segment's kinematics.
    lever_arm_m
        (3,) sensor position relative to the pivot, segment frame, metres.
    mounting
        (3, 3) ``d_segment = mounting @ d_sensor``.

    Returns
    -------
    acc, gyr
        (N, 3) each.
    """
    mounting = np.asarray(mounting, dtype=float)
    r_world = motion.orientation.apply(np.asarray(lever_arm_m, dtype=float))
    w = motion.angular_velocity_rad_s
    alpha = motion.angular_acceleration_rad_s2
    accel_world = (
        motion.pivot_acceleration_m_s2 + np.cross(alpha, r_world) + np.cross(w, np.cross(w, r_world))
    )
    specific_force_segment = motion.orientation.inv().apply(accel_world - GRAVITY_WORLD_M_S2)
    gyr_segment = motion.orientation.inv().apply(w)
    # d_sensor = mounting^T d_segment, as rows: d_segment @ mounting
    return specific_force_segment @ mounting, gyr_segment @ mounting
