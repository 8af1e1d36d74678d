"""The paper's 18-sensor layout (Figure 4b) and how each sensor sits on its segment.

Two sets of nine IMUs (head, chest, waist, both thighs, shanks and feet):

* the **frontal/back set** ``fb_*``: back of the head, between the shoulder blades, over
  the sacrum (L5), and on the front of the thighs, shins (over the tibia) and on the
  dorsum of the feet;
* the **lateral set** ``lat_*``: on the lateral side of the same segments, at the same
  height (the paper strapped each pair with one elastic band); the upper-body lateral
  sensors sit on the right side.

Nominal mounting (before the random misalignment): the sensor's ``z`` axis is the
outward skin normal, its ``x`` axis points along the segment toward the head (toward the
toes on the feet), ``y = z × x``.  The mounting matrix ``M`` has the sensor axes as
columns in the segment frame (``d_segment = M d_sensor``).  ``right_axis`` in
``sensors.csv`` is the sensor axis nearest to the subject's right for the *nominal*
mounting, which is what a user would write down from the placement.

Ranges as in the paper: ±4 g upper body, ±8 g lower body, ±400 deg/s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from analysis.frames import format_axis
from analysis.simulate.body import Anthropometry

UPPER_BODY_ACC_RANGE_G = 4.0
LOWER_BODY_ACC_RANGE_G = 8.0
GYR_RANGE_DPS = 400.0


@dataclass(frozen=True)
class SensorSpec:
    """One sensor of the layout.

    Attributes
    ----------
    sensor_id
        ``fb_<segment>[_<side>]`` or ``lat_<segment>[_<side>]``.
    imu
        The paper's IMU number (1 head, 2 chest, 3 waist, 4-6 right thigh/shank/foot,
        7-9 left thigh/shank/foot).
    set
        ``frontal`` or ``lateral``.
    segment, side
        The study's labels (``head``, ``chest``, ``waist``, ``thigh``, ``shank``, ``foot``;
        ``left``/``right``/``none``).
    model_segment
        The body-model segment it is strapped to.
    placement
        ``front``, ``back`` or ``lateral`` (see :meth:`Anthropometry.surface_point`).
    fraction_along
        Position along the segment's long axis from its proximal joint.
    acc_range_g, gyr_range_dps
        Configured ranges.
    """

    sensor_id: str
    imu: int
    set: str
    segment: str
    side: str
    model_segment: str
    placement: str
    fraction_along: float
    acc_range_g: float
    gyr_range_dps: float = GYR_RANGE_DPS


# segment label, side, model segment, IMU number, frontal placement, fraction along
_SITES = (
    ("head", "none", "head", 1, "back", 0.45),
    ("chest", "none", "trunk", 2, "back", 0.70),
    ("waist", "none", "pelvis", 3, "back", 0.60),
    ("thigh", "right", "thigh_r", 4, "front", 0.50),
    ("shank", "right", "shank_r", 5, "front", 0.35),
    ("foot", "right", "foot_r", 6, "front", 0.35),
    ("thigh", "left", "thigh_l", 7, "front", 0.50),
    ("shank", "left", "shank_l", 8, "front", 0.35),
    ("foot", "left", "foot_l", 9, "front", 0.35),
)
#: Where the lateral sensor sits along the foot (below and in front of the malleolus).
_LATERAL_FOOT_FRACTION = 0.25


def paper_layout() -> tuple[SensorSpec, ...]:
    """The 18 sensors of the paper, frontal/back set first, each in IMU order."""
    specs = []
    for set_name, prefix in (("frontal", "fb"), ("lateral", "lat")):
        for segment, side, model_segment, imu, front_placement, fraction in _SITES:
            suffix = "" if side == "none" else f"_{side[0]}"
            placement = front_placement if set_name == "frontal" else "lateral"
            if set_name == "lateral" and segment == "foot":
                fraction = _LATERAL_FOOT_FRACTION
            specs.append(
                SensorSpec(
                    sensor_id=f"{prefix}_{segment}{suffix}",
                    imu=imu,
                    set=set_name,
                    segment=segment,
                    side=side,
                    model_segment=model_segment,
                    placement=placement,
                    fraction_along=fraction,
                    acc_range_g=UPPER_BODY_ACC_RANGE_G if imu <= 3 else LOWER_BODY_ACC_RANGE_G,
                )
            )
    return tuple(specs)


def outward_normal(spec: SensorSpec) -> np.ndarray:
    """The skin's outward normal at the sensor, segment frame."""
    if spec.placement == "front":
        return np.array([0.0, 0.0, -1.0]) if spec.model_segment.startswith("foot") else np.array([1.0, 0.0, 0.0])
    if spec.placement == "back":
        return np.array([-1.0, 0.0, 0.0])
    if spec.placement == "lateral":
        return np.array([0.0, -1.0, 0.0]) if spec.side == "left" else np.array([0.0, 1.0, 0.0])
    raise ValueError(f"{spec.sensor_id}: unknown placement {spec.placement!r}")


def nominal_mounting(spec: SensorSpec) -> np.ndarray:
    """``M`` for the ideal placement: columns are the sensor axes in the segment frame."""
    z_axis = outward_normal(spec)
    x_axis = np.array([1.0, 0.0, 0.0]) if spec.model_segment.startswith("foot") else np.array([0.0, 0.0, -1.0])
    y_axis = np.cross(z_axis, x_axis)
    return np.column_stack([x_axis, y_axis, z_axis])


def right_axis_label(spec: SensorSpec) -> str:
    """The sensor axis nearest to the subject's right for the nominal mounting (``"+y"`` ...)."""
    right_in_sensor = nominal_mounting(spec).T @ np.array([0.0, 1.0, 0.0])
    return format_axis(np.round(right_in_sensor))


def lever_arm_m(spec: SensorSpec, anthropometry: Anthropometry) -> np.ndarray:
    """The sensor's position on the skin relative to the segment origin, segment frame."""
    return anthropometry.surface_point(spec.model_segment, spec.placement, spec.fraction_along)


@dataclass(frozen=True)
class MisalignmentModel:
    """Random deviation of a real strap placement from the nominal mounting.

    Rotations about the sensor's own axes, Gaussian with these standard deviations
    (deg): ``twist`` about the segment's long axis (sensor ``x``), which for a strapped
    sensor is the least constrained, and ``tilt`` about the two others.  The
    lateral set is placed only "roughly" on the lateral side (paper, section 2.3), so its
    twist about the long axis is larger.
    """

    tilt_sd_deg: float = 4.0
    twist_sd_deg: float = 6.0
    lateral_twist_sd_deg: float = 10.0

    def draw(self, spec: SensorSpec, rng: np.random.Generator) -> np.ndarray:
        """The actual mounting ``M`` of one sensor: nominal, then rotated about its axes."""
        twist = self.lateral_twist_sd_deg if spec.set == "lateral" else self.twist_sd_deg
        # sensor x runs along the segment's long axis: twist is about sensor x
        angles = rng.normal(0.0, [twist, self.tilt_sd_deg, self.tilt_sd_deg])
        return nominal_mounting(spec) @ Rotation.from_euler("XYZ", angles, degrees=True).as_matrix()
