"""A 3-D multi-segment body driven by joint-angle trajectories, with exact kinematics.

Nine rigid segments form a tree rooted at the pelvis::

    pelvis ─┬─ trunk ── head
            ├─ thigh_r ── shank_r ── foot_r
            └─ thigh_l ── shank_l ── foot_l

Frames
------
The world frame is the body frame {0} of the subject standing (see
:mod:`analysis.frames`): ``x`` forward, ``y`` right, ``z`` down, gravity ``(0, 0, +g)``.
Its origin is on the floor (``z = -height above the floor``).  Every segment frame is
aligned with the world frame when all coordinates are zero (upright neutral standing).
Segment origins: pelvis at the midpoint of the two hip joint centres; trunk at the
lumbar joint (L5/S1), straight above the pelvis origin; head at the neck joint (C7/T1)
at the top of the trunk; thigh at the hip joint centre; shank at the knee joint centre;
foot at the ankle joint centre.  Joint centres are fixed points in both segments (no
knee translation coupling, no patella, the subtalar axis passes through the ankle
centre).

Coordinates
-----------
Names and anatomical sign meanings are OpenSim's (the LaiArnoldModified2017 / Rajagopal
family, read from ``S4auto_model.osim``), so angles from OpenSim inverse kinematics (in
radians, as in the ``*_ik.mot`` files with ``inDegrees=no``) drop in directly.  OpenSim
ground is X forward, Y up, Z right; ours is ``x = X``, ``y = Z``, ``z = -Y``, so an
OpenSim axis ``(X, Y, Z)`` is ``(X, Z, -Y)`` here, and a rotation about OpenSim ``+Z`` is
a rotation about our ``+y`` (the same physical rotation: it lifts the forward axis).

Each multi-DoF joint is a sequence of elementary rotations about axes fixed in the
preceding (partially rotated) frame, in the order of the model's ``CustomJoint``
``rotation1, rotation2, rotation3`` (Simbody's ``FunctionBased`` mobiliser composes
``R(q1, a1) R(q2, a2) R(q3, a3)``: a body-fixed sequence).  OpenSim mirrors left-side
axes (``LinearFunction`` coefficient ``-1`` on hip adduction and rotation, mirrored
offset frames at the knee, ankle and subtalar joints) so that adduction, internal
rotation and inversion mean the same on both sides; the left axis is the right axis
reflected in the sagittal plane as a pseudo-vector, ``(-a_x, a_y, -a_z)``.

=================  =====  ==========================  ==============================================
coordinate         order  axis (our frame; OpenSim)   positive value means
=================  =====  ==========================  ==============================================
pelvis_tx            -    +x  (ground +X)             pelvis forward, m
pelvis_ty            -    -z  (ground +Y)             pelvis UP, m (``z = -pelvis_ty``)
pelvis_tz            -    +y  (ground +Z)             pelvis to the right, m
pelvis_tilt          1    +y  (+Z)                    posterior tilt: forward axis lifts, top of the
                                                      pelvis (and the trunk on it) goes backward
                                                      (IK gives negative = anterior tilt in squats)
pelvis_list          2    +x  (+X)                    up axis tips to the right: right hip drops
pelvis_rotation      3    -z  (+Y)                    turns to the left: right hip comes forward
lumbar_extension     1    +y  (+Z)                    trunk leans backward (extension)
lumbar_bending       2    +x  (+X)                    trunk bends to the right
lumbar_rotation      3    -z  (+Y)                    trunk turns to the left
neck_flexion         1    -y  (not in the model)      head tips FORWARD (flexion; opposite sense to
                                                      lumbar_extension)
neck_bending         2    +x  (not in the model)      head bends to the right (as lumbar_bending)
neck_rotation        3    -z  (not in the model)      head turns to the left (as lumbar_rotation)
hip_flexion_r        1    +y  (+Z)                    flexion: knee goes forward
hip_adduction_r      2    +x  (+X)                    adduction: knee toward the midline (-y)
hip_rotation_r       3    -z  (+Y)                    internal rotation: toes turn inward (-y)
knee_angle_r         1    -y  (~ -Z, walker knee)     flexion: ankle goes backward (range 0-140 deg)
ankle_angle_r        1    +y  (~ +Z, pin)             dorsiflexion: toes go up
subtalar_angle_r     2    +x  (~ +X, oblique pin)     inversion: medial edge of the sole lifts
hip_flexion_l        1    +y  (+Z)                    flexion: knee goes forward
hip_adduction_l      2    -x  (+X, coefficient -1)    adduction: knee toward the midline (+y)
hip_rotation_l       3    +z  (+Y, coefficient -1)    internal rotation: toes turn inward (+y)
knee_angle_l         1    -y  (~ -Z)                  flexion: ankle goes backward
ankle_angle_l        1    +y  (~ +Z)                  dorsiflexion: toes go up
subtalar_angle_l     2    -x  (mirrored)              inversion: medial edge of the sole lifts
=================  =====  ==========================  ==============================================

The knee, ankle and subtalar axes are *idealised* to the nearest anatomical axis; in the
model they are oblique (as unit vectors in our frame: knee ``(0, -0.997, ±0.071)``;
ankle ``(-0.105, 0.979, 0.174)`` right, ``(0.105, 0.979, -0.174)`` left; subtalar
``(0.787, -0.121, -0.605)`` right, the Inman axis forward-medial-up, so positive subtalar
is inversion plus adduction).  The signs agree: each idealised axis is the model axis'
dominant component.  The knee's coupled small rotations and translations
(``walker_knee`` splines), ``knee_angle_*_beta``, ``mtp_angle_*`` and the arms are not
modelled.  Missing coordinates are zero.

Kinematics
----------
With ``R_k`` the world orientation after ``k`` elementary rotations of a joint and
``u_k = R_{k-1} e_k`` the world direction of the ``k``-th axis ``e_k``::

    ω_k = ω_{k-1} + u_k q̇_k
    α_k = α_{k-1} + u_k q̈_k + ω_{k-1} × u_k q̇_k

and a child origin at the fixed offset ``d`` (parent frame) from the parent's origin::

    p_c = p_p + r,   v_c = v_p + ω_p × r,   a_c = a_p + α_p × r + ω_p × (ω_p × r),   r = R_p d

All of it is exact from the coordinates and their analytic derivatives (no numerical
differentiation) and vectorised over time.  IMU signals come from
:func:`analysis.simulate.rigid.imu_signals` applied to a segment's
:class:`~analysis.simulate.rigid.SegmentMotion`, with the lever arm from the segment
origin (e.g. :meth:`Anthropometry.surface_point`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
from scipy.spatial.transform import Rotation

from analysis import checks
from analysis.simulate.rigid import SegmentMotion

#: Segment names, parents before children.
SEGMENT_NAMES: tuple[str, ...] = (
    "pelvis",
    "trunk",
    "head",
    "thigh_r",
    "shank_r",
    "foot_r",
    "thigh_l",
    "shank_l",
    "foot_l",
)

#: Parent of each segment (``None``: the pelvis hangs from the world).
SEGMENT_PARENTS: Mapping[str, str | None] = MappingProxyType(
    {
        "pelvis": None,
        "trunk": "pelvis",
        "head": "trunk",
        "thigh_r": "pelvis",
        "shank_r": "thigh_r",
        "foot_r": "shank_r",
        "thigh_l": "pelvis",
        "shank_l": "thigh_l",
        "foot_l": "shank_l",
    }
)

_X = (1.0, 0.0, 0.0)
_Y = (0.0, 1.0, 0.0)
_Z = (0.0, 0.0, 1.0)
_NEG_X = (-1.0, 0.0, 0.0)
_NEG_Y = (0.0, -1.0, 0.0)
_NEG_Z = (0.0, 0.0, -1.0)

#: Rotational coordinates of the joint that moves each segment relative to its parent,
#: in order, with the axis (our frame, fixed in the preceding frame).  See the module
#: docstring for the OpenSim correspondence.
JOINT_AXES: Mapping[str, tuple[tuple[str, tuple[float, float, float]], ...]] = MappingProxyType(
    {
        "pelvis": (("pelvis_tilt", _Y), ("pelvis_list", _X), ("pelvis_rotation", _NEG_Z)),
        "trunk": (("lumbar_extension", _Y), ("lumbar_bending", _X), ("lumbar_rotation", _NEG_Z)),
        "head": (("neck_flexion", _NEG_Y), ("neck_bending", _X), ("neck_rotation", _NEG_Z)),
        "thigh_r": (("hip_flexion_r", _Y), ("hip_adduction_r", _X), ("hip_rotation_r", _NEG_Z)),
        "shank_r": (("knee_angle_r", _NEG_Y),),
        "foot_r": (("ankle_angle_r", _Y), ("subtalar_angle_r", _X)),
        "thigh_l": (("hip_flexion_l", _Y), ("hip_adduction_l", _NEG_X), ("hip_rotation_l", _Z)),
        "shank_l": (("knee_angle_l", _NEG_Y),),
        "foot_l": (("ankle_angle_l", _Y), ("subtalar_angle_l", _NEG_X)),
    }
)

#: Translational coordinates (m) of the pelvis origin in OpenSim ground (X forward, Y up,
#: Z right): world position ``(pelvis_tx, pelvis_tz, -pelvis_ty)``.
TRANSLATIONAL_COORDINATES: tuple[str, ...] = ("pelvis_tx", "pelvis_ty", "pelvis_tz")

#: Rotational coordinates (rad), in tree order.
ROTATIONAL_COORDINATES: tuple[str, ...] = tuple(
    name for segment in SEGMENT_NAMES for name, _ in JOINT_AXES[segment]
)

#: Every coordinate name :class:`CoordinateTrajectories` accepts.
COORDINATE_NAMES: tuple[str, ...] = TRANSLATIONAL_COORDINATES + ROTATIONAL_COORDINATES

#: Direction of each segment's long axis (segment frame), from its proximal end.
LONG_AXES: Mapping[str, np.ndarray] = MappingProxyType(
    {
        "pelvis": np.array(_NEG_Z),
        "trunk": np.array(_NEG_Z),
        "head": np.array(_NEG_Z),
        "thigh_r": np.array(_Z),
        "shank_r": np.array(_Z),
        "foot_r": np.array(_X),
        "thigh_l": np.array(_Z),
        "shank_l": np.array(_Z),
        "foot_l": np.array(_X),
    }
)

PLACEMENTS: tuple[str, ...] = ("front", "back", "lateral", "medial")

_MIDLINE_SEGMENTS = frozenset({"pelvis", "trunk", "head"})


def _check_segment(segment: str) -> None:
    if segment not in SEGMENT_PARENTS:
        raise ValueError(f"unknown segment {segment!r}; valid segments: {', '.join(SEGMENT_NAMES)}")


def lateral_sign(segment: str) -> float:
    """``+1`` if "lateral" is ``+y`` for ``segment`` (right side and midline), ``-1`` for left."""
    _check_segment(segment)
    return -1.0 if segment.endswith("_l") else 1.0


# --- anthropometry -------------------------------------------------------------------


@dataclass(frozen=True)
class SegmentSection:
    """Skin distances from a segment's long axis, linearly tapered along it.

    Each attribute is a ``(proximal, distal)`` pair of distances in metres, interpolated
    linearly in ``fraction_along``.  ``front_m`` is measured along the segment's
    "front" direction (``+x``; for the foot the dorsal direction ``-z``), ``back_m``
    along the opposite direction (for the foot: down to the sole), ``half_width_m``
    sideways (``±y``).  A negative distance puts the skin on the other side of the axis
    (the foot's dorsum lies below the ankle level toward the toes).
    """

    front_m: tuple[float, float]
    back_m: tuple[float, float]
    half_width_m: tuple[float, float]


def _lerp(pair: tuple[float, float], fraction: float) -> float:
    return (1.0 - fraction) * pair[0] + fraction * pair[1]


@dataclass(frozen=True, eq=False)
class Anthropometry:
    """Segment lengths, joint offsets and skin geometry of one subject.

    Build it with :meth:`from_height`; every length is in metres.

    Attributes
    ----------
    height_m
        Body height (floor to vertex).
    ankle_height_m
        Ankle joint centre above the sole.
    shank_length_m, thigh_length_m
        Knee to ankle, hip to knee joint centres.
    hip_separation_m
        Distance between the two hip joint centres.
    lumbar_height_m
        Lumbar joint (L5/S1) above the hip-centre line (pelvis origin to trunk origin).
    trunk_length_m
        Lumbar joint to neck joint (C7/T1).
    head_length_m
        Neck joint to vertex.
    foot_length_m, heel_length_m, foot_width_m
        Heel to toe tip; heel behind the ankle centre; foot breadth.
    sections
        :class:`SegmentSection` of every segment, by name.
    """

    height_m: float
    ankle_height_m: float
    shank_length_m: float
    thigh_length_m: float
    hip_separation_m: float
    lumbar_height_m: float
    trunk_length_m: float
    head_length_m: float
    foot_length_m: float
    heel_length_m: float
    foot_width_m: float
    sections: Mapping[str, SegmentSection] = field(repr=False)

    def __post_init__(self) -> None:
        missing = set(SEGMENT_NAMES) - set(self.sections)
        if missing:
            raise ValueError(f"sections missing for segments: {', '.join(sorted(missing))}")
        object.__setattr__(self, "sections", MappingProxyType(dict(self.sections)))

    @classmethod
    def from_height(cls, height_m: float) -> Anthropometry:
        """Standard proportions of a body of height ``height_m``.

        Vertical landmarks and foot size are Winter, D. A. (2009) *Biomechanics and Motor
        Control of Human Movement*, 4th ed., Wiley, Fig. 4.1 (segment lengths as
        fractions of height H):

        * ankle height 0.039H;
        * knee 0.285H, so shank (knee to ankle) 0.285H - 0.039H = 0.246H;
        * hip (greater trochanter, taken as the hip joint centre level) 0.530H, so thigh
          0.530H - 0.285H = 0.245H;
        * chin 0.870H, taken as the neck joint (C7/T1) level -- cervicale (C7 spinous
          process) height in adult surveys such as ANSUR is about 0.86-0.87H; head
          (neck joint to vertex) 1.000H - 0.870H = 0.130H;
        * foot length 0.152H, foot width 0.055H.

        Not in Winter, and our choices (approximate):

        * hip joint centre separation 0.0955H: half of Winter's hip width 0.191H
          (bitrochanteric breadth, skin to skin), i.e. each centre 0.048H from the
          midline (0.167 m at H = 1.75 m; the S4auto OpenSim model has 0.157 m);
        * lumbar joint (L5/S1) 0.055H above the hip-centre line, straight above it (no
          antero-posterior offset), below the omphalion at about 0.084H above mid-hip
          (de Leva, J. Biomech. 29(9), 1996, lower trunk); so the trunk (L5/S1 to C7/T1)
          is 0.870H - 0.530H - 0.055H = 0.285H;
        * heel 0.25 of the foot length behind the ankle centre (0.038H);
        * skin distances from the segment axes (H fractions; proximal -> distal):
          pelvis front 0.035 (ASIS skin), back 0.070 (PSIS/sacral skin), half-width
          0.0955 (Winter's hip width / 2); trunk front 0.065 -> 0.075, back 0.055 ->
          0.045, half-width 0.085 -> 0.095 (waist and chest depth ~0.12H, breadth
          ~0.17-0.19H); head front/back 0.055 (head length ~0.11H), half-width 0.044
          (head breadth ~0.088H); thigh radius 0.053 -> 0.035 and shank radius 0.034 ->
          0.020 (circular sections, r = C/2π, from circumferences of about 0.33H upper
          thigh, 0.22H above the knee, 0.21H calf, 0.13H ankle, typical adult survey
          means); foot: sole at the ankle height below the ankle centre, dorsum from the
          ankle level (0) down to 0.8 ankle height at the toe tip, half-width 0.0275H.

        Parameters
        ----------
        height_m
            Body height, metres (> 0).

        Returns
        -------
        Anthropometry
        """
        height = float(height_m)
        if not np.isfinite(height) or height <= 0.0:
            raise ValueError(f"height_m must be a positive finite number, got {height_m!r}")
        h = height
        ankle = 0.039 * h
        foot_width = 0.055 * h
        sections = {
            "pelvis": SegmentSection(
                (0.035 * h, 0.035 * h), (0.070 * h, 0.070 * h), (0.0955 * h, 0.0955 * h)
            ),
            "trunk": SegmentSection((0.065 * h, 0.075 * h), (0.055 * h, 0.045 * h), (0.085 * h, 0.095 * h)),
            "head": SegmentSection((0.055 * h, 0.055 * h), (0.055 * h, 0.055 * h), (0.044 * h, 0.044 * h)),
        }
        for side in ("r", "l"):
            sections[f"thigh_{side}"] = SegmentSection(
                (0.053 * h, 0.035 * h), (0.053 * h, 0.035 * h), (0.053 * h, 0.035 * h)
            )
            sections[f"shank_{side}"] = SegmentSection(
                (0.034 * h, 0.020 * h), (0.034 * h, 0.020 * h), (0.034 * h, 0.020 * h)
            )
            sections[f"foot_{side}"] = SegmentSection(
                (0.0, -0.8 * ankle), (ankle, ankle), (0.5 * foot_width, 0.5 * foot_width)
            )
        return cls(
            height_m=h,
            ankle_height_m=ankle,
            shank_length_m=(0.285 - 0.039) * h,
            thigh_length_m=(0.530 - 0.285) * h,
            hip_separation_m=0.5 * 0.191 * h,
            lumbar_height_m=0.055 * h,
            trunk_length_m=(0.870 - 0.530 - 0.055) * h,
            head_length_m=(1.000 - 0.870) * h,
            foot_length_m=0.152 * h,
            heel_length_m=0.25 * 0.152 * h,
            foot_width_m=foot_width,
            sections=sections,
        )

    def segment_length_m(self, segment: str) -> float:
        """Length of the segment's long axis from its origin (``fraction_along`` 0 to 1).

        Pelvis: hip-centre line to L5/S1; trunk: L5/S1 to C7/T1; head: C7/T1 to vertex;
        thigh: hip to knee; shank: knee to ankle; foot: ankle to toe tip.
        """
        _check_segment(segment)
        kind = segment.split("_")[0]
        return {
            "pelvis": self.lumbar_height_m,
            "trunk": self.trunk_length_m,
            "head": self.head_length_m,
            "thigh": self.thigh_length_m,
            "shank": self.shank_length_m,
            "foot": self.foot_length_m - self.heel_length_m,
        }[kind]

    def surface_point(self, segment: str, placement: str, fraction_along: float = 0.5) -> np.ndarray:
        """A point on the skin of a segment, segment frame, relative to its origin (m).

        Parameters
        ----------
        segment
            One of :data:`SEGMENT_NAMES`.
        placement
            ``"front"`` (``+x``), ``"back"`` (``-x``), ``"lateral"`` (away from the
            midline: ``+y`` on right segments, ``-y`` on left ones; on the midline
            segments pelvis, trunk and head it means the right side, ``+y``) or
            ``"medial"`` (toward the midline; not defined on midline segments).  For the
            foot, whose long axis is horizontal, ``"front"`` is the dorsum (top) and
            ``"back"`` the sole.  Lateral and medial points lie midway between the front
            and back skin.
        fraction_along
            Position along the long axis (:data:`LONG_AXES`) from the segment origin
            (0) to its distal end (1): up for the pelvis (to L5/S1), trunk (to C7/T1) and
            head (to the vertex), down for thigh and shank, forward for the foot (ankle
            to toe tip; down to ``-heel_length / (foot_length - heel_length)``, the
            back of the heel, is allowed for the foot).

        Returns
        -------
        numpy.ndarray
            (3,) position in the segment frame, metres.
        """
        _check_segment(segment)
        if placement not in PLACEMENTS:
            raise ValueError(f"unknown placement {placement!r}; valid placements: {', '.join(PLACEMENTS)}")
        if placement == "medial" and segment in _MIDLINE_SEGMENTS:
            raise ValueError(
                f"{segment!r} is a midline segment: it has no medial side ('lateral' is its right side, +y)"
            )
        fraction = float(fraction_along)
        length = self.segment_length_m(segment)
        is_foot = segment.startswith("foot")
        lowest = -self.heel_length_m / length if is_foot else 0.0
        if not (lowest <= fraction <= 1.0):
            raise ValueError(
                f"fraction_along must be in [{lowest:g}, 1] for {segment!r}, got {fraction_along!r}"
            )
        section = self.sections[segment]
        taper = min(max(fraction, 0.0), 1.0)
        front_dir = np.array(_NEG_Z) if is_foot else np.array(_X)
        front = _lerp(section.front_m, taper)
        back = _lerp(section.back_m, taper)
        on_axis = fraction * length * LONG_AXES[segment]
        if placement == "front":
            return on_axis + front * front_dir
        if placement == "back":
            return on_axis - back * front_dir
        centre = on_axis + 0.5 * (front - back) * front_dir
        side = lateral_sign(segment) * (1.0 if placement == "lateral" else -1.0)
        return centre + side * _lerp(section.half_width_m, taper) * np.array(_Y)


def joint_centres(anthropometry: Anthropometry) -> dict[str, np.ndarray]:
    """Fixed offset of each non-root segment's origin in its parent's frame (m).

    Keyed by the child segment (the joint that carries it): ``trunk`` (L5/S1 above the
    pelvis origin), ``head`` (C7/T1 at the top of the trunk), ``thigh_r``/``thigh_l``
    (hip centres, ``±hip_separation/2`` in ``y``), ``shank_*`` (knee below the hip),
    ``foot_*`` (ankle below the knee).  The pelvis origin is set by ``pelvis_t*``.
    """
    a = anthropometry
    half_hip = 0.5 * a.hip_separation_m
    return {
        "trunk": np.array([0.0, 0.0, -a.lumbar_height_m]),
        "head": np.array([0.0, 0.0, -a.trunk_length_m]),
        "thigh_r": np.array([0.0, half_hip, 0.0]),
        "shank_r": np.array([0.0, 0.0, a.thigh_length_m]),
        "foot_r": np.array([0.0, 0.0, a.shank_length_m]),
        "thigh_l": np.array([0.0, -half_hip, 0.0]),
        "shank_l": np.array([0.0, 0.0, a.thigh_length_m]),
        "foot_l": np.array([0.0, 0.0, a.shank_length_m]),
    }


def standing_pelvis_height_m(anthropometry: Anthropometry) -> float:
    """``pelvis_ty`` that puts the soles on the floor (``z = 0``) in neutral standing.

    Thigh + shank + ankle height (= 0.530H with :meth:`Anthropometry.from_height`).
    """
    a = anthropometry
    return a.thigh_length_m + a.shank_length_m + a.ankle_height_m


# --- coordinate trajectories ---------------------------------------------------------


@dataclass(frozen=True, eq=False)
class CoordinateTrajectories:
    """Coordinate values and their first and second time derivatives, sampled.

    Attributes
    ----------
    time_s
        (N,) sample times, s.
    coordinates
        ``{name: (q, q_dot, q_ddot)}``, three (N,) arrays each: rad, rad/s, rad/s^2 for
        rotations, m, m/s, m/s^2 for ``pelvis_t*``.  Names are from
        :data:`COORDINATE_NAMES`; coordinates not given are zero.  Stored read-only.

    Raises
    ------
    ValueError
        On an unknown coordinate name (the message lists the valid ones), a time axis
        that is not 1-D, an entry that is not a ``(q, q_dot, q_ddot)`` triple, or an
        array whose shape is not ``time_s.shape``.
    """

    time_s: np.ndarray
    coordinates: Mapping[str, tuple[np.ndarray, np.ndarray, np.ndarray]]

    def __post_init__(self) -> None:
        time_s = np.array(self.time_s, dtype=float)
        if time_s.ndim != 1:
            raise ValueError(f"time_s must be 1-D, got shape {time_s.shape}")
        time_s.setflags(write=False)
        unknown = sorted(set(self.coordinates) - set(COORDINATE_NAMES))
        if unknown:
            raise ValueError(
                f"unknown coordinate(s) {', '.join(map(repr, unknown))}; "
                f"valid names: {', '.join(COORDINATE_NAMES)}"
            )
        frozen: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        for name in COORDINATE_NAMES:  # canonical order
            if name not in self.coordinates:
                continue
            triple = self.coordinates[name]
            if isinstance(triple, np.ndarray) or len(triple) != 3:
                raise ValueError(f"{name} must be a (value, first derivative, second derivative) triple")
            frozen[name] = tuple(  # type: ignore[assignment]
                checks.fixed_shape(values, f"{name}[{order}] (one value per sample of time_s)", time_s.shape)
                for order, values in enumerate(triple)
            )
        object.__setattr__(self, "time_s", time_s)
        object.__setattr__(self, "coordinates", MappingProxyType(frozen))

    @classmethod
    def from_dict(cls, time_s, coordinates: Mapping[str, tuple]) -> CoordinateTrajectories:
        """Build from ``{name: (q, q_dot, q_ddot)}`` (see the class docstring)."""
        return cls(time_s=time_s, coordinates=coordinates)

    @classmethod
    def constant(cls, time_s, values: Mapping[str, float] | None = None) -> CoordinateTrajectories:
        """A still pose: each named coordinate held at its value, zero derivatives."""
        time_s = np.asarray(time_s, dtype=float)
        zeros = np.zeros(time_s.shape)
        return cls(
            time_s=time_s,
            coordinates={
                name: (np.full(time_s.shape, float(v)), zeros, zeros) for name, v in (values or {}).items()
            },
        )

    def get(self, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q, q_dot, q_ddot)`` of ``name``; zeros if it was not given."""
        if name not in COORDINATE_NAMES:
            raise ValueError(f"unknown coordinate {name!r}; valid names: {', '.join(COORDINATE_NAMES)}")
        if name in self.coordinates:
            return self.coordinates[name]
        zeros = np.zeros(self.time_s.shape)
        return zeros, zeros, zeros


# --- forward kinematics --------------------------------------------------------------


def forward_kinematics(
    anthropometry: Anthropometry, trajectories: CoordinateTrajectories
) -> dict[str, SegmentMotion]:
    """Exact kinematics of every segment from the coordinate trajectories.

    Parameters
    ----------
    anthropometry
        Segment offsets (:func:`joint_centres`).
    trajectories
        Coordinates with their analytic first and second derivatives.

    Returns
    -------
    dict[str, SegmentMotion]
        By segment name (:data:`SEGMENT_NAMES`): orientation ``R_ws`` (segment to world),
        angular velocity and acceleration (world), and the origin's position, velocity
        and acceleration (world).  Feed one to
        :func:`analysis.simulate.rigid.imu_signals` for the signals of a sensor on it.
    """
    n = trajectories.time_s.size
    offsets = joint_centres(anthropometry)

    tx, tx_d, tx_dd = trajectories.get("pelvis_tx")
    ty, ty_d, ty_dd = trajectories.get("pelvis_ty")
    tz, tz_d, tz_dd = trajectories.get("pelvis_tz")
    # OpenSim ground (X fwd, Y up, Z right) -> world (x fwd, y right, z down)
    root_position = np.stack([tx, tz, -ty], axis=1)
    root_velocity = np.stack([tx_d, tz_d, -ty_d], axis=1)
    root_acceleration = np.stack([tx_dd, tz_dd, -ty_dd], axis=1)

    zeros = np.zeros((n, 3))
    motions: dict[str, SegmentMotion] = {}
    for segment in SEGMENT_NAMES:
        parent = SEGMENT_PARENTS[segment]
        if parent is None:
            orientation = Rotation.identity(n)
            omega, alpha = zeros, zeros
            position, velocity, acceleration = root_position, root_velocity, root_acceleration
        else:
            pm = motions[parent]
            orientation = pm.orientation
            omega, alpha = pm.angular_velocity_rad_s, pm.angular_acceleration_rad_s2
            r = orientation.apply(offsets[segment])
            w_cross_r = np.cross(omega, r)
            position = pm.pivot_position_m + r
            velocity = pm.pivot_velocity_m_s + w_cross_r
            acceleration = pm.pivot_acceleration_m_s2 + np.cross(alpha, r) + np.cross(omega, w_cross_r)

        for name, axis in JOINT_AXES[segment]:
            q, q_d, q_dd = trajectories.get(name)
            e = np.asarray(axis)
            u = orientation.apply(e)  # world direction of the axis, fixed in the preceding frame
            alpha = alpha + u * q_dd[:, None] + np.cross(omega, u) * q_d[:, None]
            omega = omega + u * q_d[:, None]
            orientation = orientation * Rotation.from_rotvec(q[:, None] * e)

        motions[segment] = SegmentMotion(
            time_s=trajectories.time_s,
            orientation=orientation,
            angular_velocity_rad_s=omega,
            angular_acceleration_rad_s2=alpha,
            pivot_acceleration_m_s2=acceleration,
            pivot_position_m=position,
            pivot_velocity_m_s=velocity,
        )
    return motions
