"""Soft-tissue artefacts: how a strapped sensor moves on its bone, from physical causes.

Four mechanisms, each exact in its derivatives, summed into a
:class:`~analysis.simulate.imu.SoftTissueMotion`:

1. **Wobbling mass** — the tissue under the sensor is a damped mass-spring on the bone
   excited by the specific force at the attachment (:func:`analysis.simulate.imu.wobbling_mass`);
   its shear tangential to the skin also rocks the sensor by ``u_t / rocking_radius``.
   Soft-tissue vibration of the thigh and calf muscle groups has natural frequencies of
   about 10-50 Hz with damping ratios of roughly 0.2-0.6 (Wakeling and Nigg 2001,
   J Appl Physiol 90:412-420); strapped sensors over muscle sit at the low end, over
   bone (tibia, skull, spine) higher (Forner-Cordero et al. 2008, Physiol Meas
   29:N21-N31, on attachment-dependent artefacts of skin-mounted inertial sensors).
2. **Sliding with joint angle** — skin slides over the bone as the adjacent joints
   flex: displacements of thigh skin markers relative to the femur reach 10-30 mm and more
   in gait, growing with knee and hip flexion, largest laterally (Cappozzo et al. 1996,
   Clin Biomech 11:90-100; Leardini et al. 2005, Gait Posture 21:212-225); the resulting
   segment rotation errors are of a few degrees (Benoit et al. 2006, Gait Posture
   24:152-164).  Modelled as displacement and rotation proportional to the joint angle.
3. **Muscle contraction** — the quadriceps bulges under the frontal thigh sensor when
   the knee is flexed under load (rising from a chair, stance): a tilt and an outward
   shift proportional to an activation proxy ``load × knee flexion / 90°``; a few degrees
   and millimetres at full activation, the size reported for contraction artefacts
   (Forner-Cordero et al. 2008).
4. **Seated deformation** — sitting compresses the tissue under the lateral waist and
   thigh sensors against the chair, tilting them by several degrees while seated (the
   paper, section 3.1, attributes its low waist correlations in T2-T4 to this).

The sizes are order-of-magnitude values from the literature above, never fitted to the
paper's tables.  They are parameters (:class:`SoftTissueParameters`) recorded in the
study's ``truth/parameters.json``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from analysis.simulate.imu import SoftTissueMotion, wobbling_mass
from analysis.simulate.trajectory import Signal


@dataclass(frozen=True)
class WobbleParameters:
    """Damped mass-spring of the tissue under one sensor (per segment axis x, y, z)."""

    natural_frequency_hz: float
    damping_ratio: float
    rocking_radius_m: float = 0.04


@dataclass(frozen=True)
class SoftTissueParameters:
    """Sizes of the four mechanisms, by tissue type (see the module notes for sources).

    Rotations are in rad per rad of joint angle (sliding) or rad at full
    activation/seating; displacements in m per rad or m.
    """

    wobble_over_bone: WobbleParameters = WobbleParameters(30.0, 0.5)
    wobble_over_muscle: WobbleParameters = WobbleParameters(14.0, 0.35)
    wobble_over_fat: WobbleParameters = WobbleParameters(10.0, 0.3)
    thigh_slide_m_per_rad: float = 0.012  # along the long axis, per rad of knee flexion
    thigh_twist_per_rad: float = 0.05  # about the long axis, per rad of knee flexion
    shank_slide_m_per_rad: float = 0.004
    shank_twist_per_rad: float = 0.02
    waist_twist_per_rad: float = 0.04  # lateral waist, about the vertical, per rad of hip flexion
    lateral_factor: float = 1.5  # lateral skin slides more than frontal
    muscle_tilt_rad: float = np.radians(3.0)
    muscle_twist_rad: float = np.radians(1.5)
    muscle_bulge_m: float = 0.003
    seated_tilt_rad: float = np.radians(6.0)
    seated_twist_rad: float = np.radians(4.0)

    def as_dict(self) -> dict:
        """Every parameter by field name (nested :class:`WobbleParameters` as dicts), for the ground truth."""
        return asdict(self)


@dataclass(frozen=True)
class TissueContext:
    """Joint angles and states of one trial that the artefacts depend on (per side).

    All are :class:`~analysis.simulate.trajectory.Signal` on the trial's time grid.
    ``knee_flexion`` and ``hip_flexion`` in rad; ``load`` (weight bearing) and
    ``seated`` in [0, 1].
    """

    knee_flexion: dict[str, Signal]
    hip_flexion: dict[str, Signal]
    load: dict[str, Signal]
    seated: Signal


def _tissue_type(model_segment: str, placement: str) -> str:
    if model_segment in ("head", "trunk") or (model_segment.startswith("shank") and placement == "front"):
        return "bone"
    if model_segment == "pelvis" and placement == "lateral":
        return "fat"
    if model_segment == "pelvis":
        return "bone"
    if model_segment.startswith("foot"):
        return "bone"
    return "muscle"


def _angles(n: int, x: Signal | None = None, y: Signal | None = None, z: Signal | None = None):
    zero = Signal.constant(0.0, n)
    parts = [zero if p is None else p for p in (x, y, z)]
    return np.column_stack([p.value for p in parts]), np.column_stack([p.rate for p in parts])


def _translation(n: int, direction, amount: Signal) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    d = np.asarray(direction, dtype=float)
    return amount.value[:, None] * d, amount.rate[:, None] * d, amount.accel[:, None] * d


def soft_tissue_motion(
    *,
    model_segment: str,
    side: str,
    placement: str,
    outward_normal: np.ndarray,
    drive_m_s2: np.ndarray,
    sampling_rate_hz: float,
    context: TissueContext,
    parameters: SoftTissueParameters,
    scale: float = 1.0,
) -> SoftTissueMotion:
    """The artefact motion of one sensor in one trial (segment frame).

    Parameters
    ----------
    model_segment, side, placement
        Where the sensor is (body-model segment name, ``left``/``right``/``none``,
        ``front``/``back``/``lateral``).
    outward_normal
        (3,) skin normal at the sensor, segment frame.
    drive_m_s2
        (N, 3) specific force at the nominal attachment, segment frame (wobble input).
    context
        Joint angles, load and seating of the trial.
    scale
        Per-subject and per-sensor factor on all artefact sizes (tissue variability).
    """
    n = drive_m_s2.shape[0]
    normal = np.asarray(outward_normal, dtype=float)
    tissue = _tissue_type(model_segment, placement)
    wob = {"bone": parameters.wobble_over_bone, "muscle": parameters.wobble_over_muscle,
           "fat": parameters.wobble_over_fat}[tissue]
    u, u_dot, u_ddot = wobbling_mass(
        drive_m_s2, sampling_rate_hz, natural_frequency_hz=wob.natural_frequency_hz,
        damping_ratio=wob.damping_ratio, gain=scale,
    )
    # rocking: tangential shear / radius, about the axis normal × shear direction
    tangential = u - (u @ normal)[:, None] * normal
    tangential_rate = u_dot - (u_dot @ normal)[:, None] * normal
    rock = np.cross(normal, tangential) / wob.rocking_radius_m
    rock_rate = np.cross(normal, tangential_rate) / wob.rocking_radius_m
    total = SoftTissueMotion(u, u_dot, u_ddot, rock, rock_rate)

    lateral = placement == "lateral"
    factor = scale * (parameters.lateral_factor if lateral else 1.0)
    # Segment frames are parallel on both sides (x forward, y right, z down), so a rotation
    # about x or z of the left side mirrors the right one with the opposite sign (a
    # pseudo-vector reflected in the sagittal plane, as the left joint axes of the body
    # model): twists and tilts about x or z carry ``mirror``, tilts about y do not.
    mirror = -1.0 if side == "left" else 1.0
    long_axis_down = np.array([0.0, 0.0, 1.0])
    is_thigh = model_segment.startswith("thigh")
    is_shank = model_segment.startswith("shank")
    if is_thigh or is_shank:
        knee = context.knee_flexion[side]
        slide = (parameters.thigh_slide_m_per_rad if is_thigh else parameters.shank_slide_m_per_rad) * factor
        twist = (parameters.thigh_twist_per_rad if is_thigh else parameters.shank_twist_per_rad) * factor
        d, dd, ddd = _translation(n, long_axis_down, knee * slide)
        angles, rates = _angles(n, z=knee * (mirror * twist))
        total = total + SoftTissueMotion(d, dd, ddd, angles, rates)
    if model_segment == "pelvis" and lateral:
        hip = context.hip_flexion["right"] * 0.5 + context.hip_flexion["left"] * 0.5
        angles, rates = _angles(n, z=hip * (parameters.waist_twist_per_rad * scale))
        z3 = np.zeros((n, 3))
        total = total + SoftTissueMotion(z3, z3, z3, angles, rates)
    if is_thigh and placement == "front":
        knee = context.knee_flexion[side]
        activation = context.load[side] * knee * (1.0 / (np.pi / 2.0))
        d, dd, ddd = _translation(n, normal, activation * (parameters.muscle_bulge_m * scale))
        angles, rates = _angles(n, y=activation * (parameters.muscle_tilt_rad * scale),
                                z=activation * (mirror * parameters.muscle_twist_rad * scale))
        total = total + SoftTissueMotion(d, dd, ddd, angles, rates)
    if lateral and (is_thigh or model_segment == "pelvis"):
        seated = context.seated
        z3 = np.zeros((n, 3))
        angles, rates = _angles(n, x=seated * (mirror * parameters.seated_tilt_rad * scale),
                                z=seated * (mirror * parameters.seated_twist_rad * scale))
        total = total + SoftTissueMotion(z3, z3, z3, angles, rates)
    return total


__all__ = [
    "SoftTissueParameters",
    "TissueContext",
    "WobbleParameters",
    "soft_tissue_motion",
]
