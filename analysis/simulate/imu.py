"""A skin-mounted IMU: exact signals of a sensor that moves on its bone, then the device.

Kinematics (all exact, no numerical differentiation).  The sensor sits at
``ρ(t) = r + u(t)`` in the segment frame (``r`` the nominal lever arm, ``u`` the soft-tissue
displacement) and is oriented ``R_ws(t) R_sta(t) M`` (segment orientation, soft-tissue
rotation ``R_sta = Rx(θ1) Ry(θ2) Rz(θ3)`` about the segment axes, nominal mounting ``M``).
Then, in the world frame::

    a  = a_o + α × (Rρ) + ω × (ω × Rρ) + 2 ω × (R ρ') + R ρ''
    ω_s = ω + R ω_sta,    ω_sta = e_x θ1' + Rx(θ1) e_y θ2' + Rx(θ1) Ry(θ2) e_z θ3'

and the sensor reads ``f = (R R_sta M)^T (a - g)`` and ``(R R_sta M)^T ω_s``.

The device (:func:`device_readings`): per-axis bias and white noise, quantisation to the
ADC resolution over the range, and clipping at the range.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy import signal as sps
from scipy.spatial.transform import Rotation

from analysis.frames import STANDARD_GRAVITY_M_S2
from analysis.simulate.rigid import GRAVITY_WORLD_M_S2, SegmentMotion, imu_signals

_AXES = np.eye(3)


@dataclass(frozen=True)
class SoftTissueMotion:
    """Motion of a sensor relative to its bone, in the segment frame.

    Attributes
    ----------
    displacement_m, velocity_m_s, acceleration_m_s2
        (N, 3) translation ``u`` of the sensor from its nominal point and its derivatives.
    angles_rad, rates_rad_s
        (N, 3) angles ``θ1..θ3`` of ``R_sta = Rx(θ1) Ry(θ2) Rz(θ3)`` (segment axes) and
        their rates.
    """

    displacement_m: np.ndarray
    velocity_m_s: np.ndarray
    acceleration_m_s2: np.ndarray
    angles_rad: np.ndarray
    rates_rad_s: np.ndarray

    @classmethod
    def zero(cls, n: int) -> SoftTissueMotion:
        """No soft-tissue motion: every array ``(n, 3)`` zeros (the sensor stays on its bone point).

        Parameters
        ----------
        n : int
            Number of samples.

        Returns
        -------
        SoftTissueMotion
            The zero motion.
        """
        z = np.zeros((n, 3))
        return cls(z, z, z, z, z)

    def __add__(self, other: SoftTissueMotion) -> SoftTissueMotion:
        # Translations add exactly.  Angles add as Euler angles of one sequence: exact
        # for the angles, and the rates are the rates of those summed angles.
        return SoftTissueMotion(
            self.displacement_m + other.displacement_m,
            self.velocity_m_s + other.velocity_m_s,
            self.acceleration_m_s2 + other.acceleration_m_s2,
            self.angles_rad + other.angles_rad,
            self.rates_rad_s + other.rates_rad_s,
        )

    def rotation(self) -> Rotation:
        """``R_sta`` (sensor-on-skin to segment)."""
        return Rotation.from_euler("XYZ", self.angles_rad)

    def relative_angular_velocity(self) -> np.ndarray:
        """``ω_sta`` in the segment frame, (N, 3) rad/s."""
        theta = self.angles_rad
        rx = Rotation.from_rotvec(theta[:, 0:1] * _AXES[0])
        rxy = rx * Rotation.from_rotvec(theta[:, 1:2] * _AXES[1])
        return (
            self.rates_rad_s[:, 0:1] * _AXES[0]
            + self.rates_rad_s[:, 1:2] * rx.apply(_AXES[1])
            + self.rates_rad_s[:, 2:3] * rxy.apply(_AXES[2])
        )


def skin_imu_signals(
    motion: SegmentMotion, *, lever_arm_m, mounting, soft_tissue: SoftTissueMotion | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Ideal accelerometer (specific force, m/s^2) and gyroscope (rad/s), sensor frame.

    Without ``soft_tissue`` this is :func:`analysis.simulate.rigid.imu_signals`.
    """
    if soft_tissue is None:
        return imu_signals(motion, lever_arm_m=lever_arm_m, mounting=mounting)
    mounting = np.asarray(mounting, dtype=float)
    rho = np.asarray(lever_arm_m, dtype=float) + soft_tissue.displacement_m
    orientation = motion.orientation
    rho_w = orientation.apply(rho)
    rho_dot_w = orientation.apply(soft_tissue.velocity_m_s)
    rho_ddot_w = orientation.apply(soft_tissue.acceleration_m_s2)
    w = motion.angular_velocity_rad_s
    alpha = motion.angular_acceleration_rad_s2
    accel = (
        motion.pivot_acceleration_m_s2
        + np.cross(alpha, rho_w)
        + np.cross(w, np.cross(w, rho_w))
        + 2.0 * np.cross(w, rho_dot_w)
        + rho_ddot_w
    )
    sensor_to_world = orientation * soft_tissue.rotation()
    force = sensor_to_world.inv().apply(accel - GRAVITY_WORLD_M_S2)
    omega = sensor_to_world.inv().apply(w + orientation.apply(soft_tissue.relative_angular_velocity()))
    return force @ mounting, omega @ mounting


def specific_force_in_segment(motion: SegmentMotion, lever_arm_m) -> np.ndarray:
    """Specific force at a point fixed to the segment, in the segment frame, (N, 3) m/s^2."""
    acc, _ = imu_signals(motion, lever_arm_m=lever_arm_m, mounting=np.eye(3))
    return acc


def wobbling_mass(
    drive_m_s2: np.ndarray,
    sampling_rate_hz: float,
    *,
    natural_frequency_hz,
    damping_ratio,
    gain=1.0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Displacement of a damped mass-spring on the bone, per axis: ``u'' + 2ζω u' + ω² u = -k f``.

    ``f`` is the specific force at the attachment in the segment frame (the inertial load
    a mass on the bone feels, gravity included, so it sags by ``k g/ω²`` at rest).  Solved
    exactly for piecewise-linear input: the continuous system is discretised with a
    first-order hold (``scipy.signal.cont2discrete``) and run with ``lfilter`` from the
    equilibrium of the first sample.  The acceleration comes from the equation itself,
    not from differentiation.

    Parameters
    ----------
    drive_m_s2
        (N, 3) specific force in the segment frame.
    natural_frequency_hz, damping_ratio, gain
        Scalars or per-axis (3,) values.

    Returns
    -------
    displacement_m, velocity_m_s, acceleration_m_s2
        (N, 3) each.
    """
    drive = np.asarray(drive_m_s2, dtype=float)
    dt = 1.0 / sampling_rate_hz
    wn = 2.0 * np.pi * np.broadcast_to(np.asarray(natural_frequency_hz, dtype=float), (3,))
    zeta = np.broadcast_to(np.asarray(damping_ratio, dtype=float), (3,))
    k = np.broadcast_to(np.asarray(gain, dtype=float), (3,))
    u = np.empty_like(drive)
    u_dot = np.empty_like(drive)
    for axis in range(3):
        filters = _wobble_filters(float(wn[axis]), float(zeta[axis]), float(dt))
        for out, (num_d, den_d, zi) in zip((u, u_dot), filters):
            out[:, axis], _ = sps.lfilter(-k[axis] * num_d, den_d, drive[:, axis], zi=-k[axis] * zi * drive[0, axis])
    u_ddot = -(wn**2) * u - 2.0 * zeta * wn * u_dot - k * drive
    return u, u_dot, u_ddot


@lru_cache(maxsize=64)
def _wobble_filters(wn: float, zeta: float, dt: float):
    """FOH-discretised ``1/(s²+2ζωs+ω²)`` and ``s/(...)`` with their unit-step initial states."""
    den = [1.0, 2.0 * zeta * wn, wn**2]
    filters = []
    for num in ([1.0], [1.0, 0.0]):
        num_d, den_d, _ = sps.cont2discrete((num, den), dt, method="foh")
        num_d = np.ravel(num_d)
        filters.append((num_d, den_d, sps.lfilter_zi(num_d, den_d)))
    return tuple(filters)


def sensor_orientation(motion: SegmentMotion, *, mounting, soft_tissue: SoftTissueMotion | None = None) -> Rotation:
    """Sensor-to-world orientation ``R_ws R_sta M`` over time."""
    orientation = motion.orientation
    if soft_tissue is not None:
        orientation = orientation * soft_tissue.rotation()
    return orientation * Rotation.from_matrix(np.asarray(mounting, dtype=float))


@dataclass(frozen=True)
class DeviceModel:
    """The electronics of one IMU: ranges, resolution, noise and biases.

    Attributes
    ----------
    acc_range_g, gyr_range_dps
        Full scale (± this), as configured (paper: ±4 g upper body, ±8 g lower body,
        ±400 deg/s).
    acc_noise_m_s2, gyr_noise_rad_s
        White-noise standard deviation per axis and sample.
    acc_bias_m_s2, gyr_bias_rad_s
        (3,) residual biases after the factory calibration.
    adc_bits
        Resolution over the full range (quantisation step ``2 range / 2^bits``).
    """

    acc_range_g: float
    gyr_range_dps: float
    acc_noise_m_s2: float
    gyr_noise_rad_s: float
    acc_bias_m_s2: np.ndarray
    gyr_bias_rad_s: np.ndarray
    adc_bits: int = 16


def device_readings(
    acc_m_s2: np.ndarray, gyr_rad_s: np.ndarray, device: DeviceModel, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """What the device reports: bias + noise, quantised, clipped at the range (SI units)."""
    acc_full = device.acc_range_g * STANDARD_GRAVITY_M_S2
    gyr_full = np.radians(device.gyr_range_dps)
    acc = acc_m_s2 + device.acc_bias_m_s2 + rng.normal(0.0, device.acc_noise_m_s2, acc_m_s2.shape)
    gyr = gyr_rad_s + device.gyr_bias_rad_s + rng.normal(0.0, device.gyr_noise_rad_s, gyr_rad_s.shape)
    acc_step = 2.0 * acc_full / 2**device.adc_bits
    gyr_step = 2.0 * gyr_full / 2**device.adc_bits
    acc = np.clip(np.round(acc / acc_step) * acc_step, -acc_full, acc_full)
    gyr = np.clip(np.round(gyr / gyr_step) * gyr_step, -gyr_full, gyr_full)
    return acc, gyr
