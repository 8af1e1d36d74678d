"""The paper's protocol T0-T6 as coordinate trajectories with exact derivatives.

Each test repetition is a :class:`TrialPlan`: all random choices (amplitudes, durations,
out-of-plane deviations) are drawn once when the plan is made, and
:meth:`TrialPlan.coordinates` evaluates the motion on any time grid, so the frontal and
the lateral set (which have their own clocks) see the same motion at their own sample
times.

Where real recordings exist the motion comes from the fitted templates of
:mod:`analysis.simulate.templates` (quiet stance posture, sit-to-stand cycle, gait cycle);
the other motions are scripted from published ranges of motion:

* T1 standing bow: trunk inclination 30-60 deg, mostly hip flexion (pelvis tilting over
  the femurs) with some lumbar flexion (lumbo-pelvic rhythm: about 2/3 hip, 1/3 lumbar
  for forward flexion, Esola et al. 1996, Spine 21:71-78; the paper asked for a nearly
  rigid trunk, so the lumbar share here is smaller).
* T2 seated bow: the seated posture of the sit-to-stand template, then a forward lean of
  25-45 deg (the forward-lean phase of a sit-to-stand, before seat-off, reaches about
  30-40 deg trunk flexion; Schenkman et al. 1990, Phys Ther 70:638-648).
* T4 seated shank lifting: knee extension from the seated ~90 deg to 10-30 deg (active
  knee extension range, Roaas and Andersson 1982, Acta Orthop Scand 53:205-208), a little
  ankle plantarflexion.
* T5 standing leg swing: hip flexion/extension of about +30/-15 deg (normal hip extension
  range 10-20 deg, Roaas and Andersson 1982) with the knee nearly straight and the ankle
  dorsiflexing to clear the floor, the pelvis hiking on the swing side.
* T6 walking: the gait template with a ramped start and stop, 7 m.

Coordinates have the names and sign meanings of :mod:`analysis.simulate.body`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from analysis.simulate.body import COORDINATE_NAMES
from analysis.simulate.soft_tissue import TissueContext
from analysis.simulate.templates import MotionTemplate, load_posture, load_template
from analysis.simulate.trajectory import Signal, compose, phase_warp, pulse, smoothstep, sum_of_sines

SIDES = ("right", "left")
_SUFFIX = {"right": "_r", "left": "_l"}

#: Still time before and after every movement trial, s (so segmentation has something to trim).
STILL_BEFORE_S = 1.5
STILL_AFTER_S = 1.5
#: Length of the walking trial, m (paper: "walking straight for 7 m").
WALK_DISTANCE_M = 7.0
#: Easing of the sit-to-stand cycle out of and into the seated rest, s.
STS_RAMP_S = 0.3
#: Duration of quiet standing, s (paper, T0).
QUIET_STANCE_S = 20.0
#: Weight borne by the feet while seated (fraction of standing), the ``load`` of the seated tests.
SEATED_LOAD = 0.2
#: Phase width (cycles) of the seated → standing transition at seat-off and back at seat-on (T3).
STS_SEAT_TRANSITION = 0.1


def _rad(deg):
    return np.radians(deg)


@dataclass(frozen=True)
class SubjectStyle:
    """How one subject performs the protocol (drawn once per subject)."""

    bow_deg: float
    bow_lumbar_share: float
    seated_bow_deg: float
    lift_target_knee_deg: float
    swing_flexion_deg: float
    swing_extension_deg: float
    sts_speed: float
    gait_speed: float
    gait_toe_out_deg: float
    sway_scale: float

    @classmethod
    def draw(cls, rng: np.random.Generator) -> SubjectStyle:
        """Draw one subject's style (uniform ranges; the toe-out angle normal).

        Parameters
        ----------
        rng : numpy.random.Generator
            The subject's random stream; exactly ten values are drawn, in field order.

        Returns
        -------
        SubjectStyle
            Angles in deg (bow 35-55, seated bow 25-40, knee lift target 10-30, leg swing
            flexion 25-35 and extension 10-18, toe-out N(0, 3)), the lumbar share of the bow
            (0.15-0.3) and speed/size factors (sit-to-stand 0.75-1.05, gait 0.9-1.1, postural
            sway 0.7-1.4).
        """
        return cls(
            bow_deg=float(rng.uniform(35.0, 55.0)),
            bow_lumbar_share=float(rng.uniform(0.15, 0.3)),
            seated_bow_deg=float(rng.uniform(25.0, 40.0)),
            lift_target_knee_deg=float(rng.uniform(10.0, 30.0)),
            swing_flexion_deg=float(rng.uniform(25.0, 35.0)),
            swing_extension_deg=float(rng.uniform(10.0, 18.0)),
            sts_speed=float(rng.uniform(0.75, 1.05)),
            gait_speed=float(rng.uniform(0.9, 1.1)),
            gait_toe_out_deg=float(rng.normal(0.0, 3.0)),
            sway_scale=float(rng.uniform(0.7, 1.4)),
        )


@dataclass(frozen=True)
class TrialPlan:
    """One repetition of one test, ready to be evaluated on any time grid.

    Attributes
    ----------
    test
        ``T0`` .. ``T6``.
    duration_s
        Length of the recording.
    build
        ``build(time_s) -> (coordinates, context)``: coordinate signals (names of
        :data:`analysis.simulate.body.COORDINATE_NAMES`) and the soft-tissue context.
    description
        The random choices, for the ground truth.
    """

    test: str
    duration_s: float
    build: Callable[[np.ndarray], tuple[dict[str, Signal], TissueContext]]
    description: dict = field(default_factory=dict)

    def coordinates(self, time_s: np.ndarray) -> tuple[dict[str, Signal], TissueContext]:
        """Evaluate the plan on a time grid.

        Parameters
        ----------
        time_s : numpy.ndarray
            (N,) times (s) from the start of the recording.

        Returns
        -------
        coordinates : dict of str to Signal
            The coordinate signals (rad, m) the test moves, by name of
            :data:`analysis.simulate.body.COORDINATE_NAMES`.
        context : TissueContext
            The joint angles and states the soft-tissue artefacts depend on.

        Raises
        ------
        ValueError
            If the plan produces a coordinate the body model does not have.
        """
        coords, context = self.build(np.asarray(time_s, dtype=float))
        unknown = set(coords) - set(COORDINATE_NAMES)
        if unknown:
            raise ValueError(f"{self.test}: unknown coordinates {sorted(unknown)}")
        return coords, context


# --- postures ---------------------------------------------------------------------------


def hip_rotation_correction() -> dict[str, float]:
    """Offset (rad) added to the hip rotation of the source's non-gait trials, per coordinate.

    The source subject's inverse kinematics gives +9.5/+7.9 deg internal hip rotation in
    the static trial (and similar values seated, at the start of the sit-to-stand) but
    -5.9/-1.8 deg on average in the same subject's gait: a 10-15 deg change of foot
    progression that natural stance and gait do not show.  Hip rotation is the
    worst-determined coordinate of a static IK trial, so the standing, seated and
    sit-to-stand hip rotation is shifted by the same offset to the gait mean; the
    dynamics of each trial are kept.  The subject's own change of toe-out in gait is
    :attr:`SubjectStyle.gait_toe_out_deg`.
    """
    static = load_posture("quiet_stance").as_dict()
    gait = load_template("gait")
    names = [f"hip_rotation{_SUFFIX[side]}" for side in SIDES]
    return {name: float(gait.mean[gait.index(name), 0]) - static[name] for name in names}


def _corrected(posture: dict[str, float]) -> dict[str, float]:
    corrected = dict(posture)
    for name, offset in hip_rotation_correction().items():
        corrected[name] = corrected[name] + offset
    return corrected


def standing_posture() -> dict[str, float]:
    """Mean quiet-stance posture (real, from the template), heading and position removed.

    The hip rotation is corrected (:func:`hip_rotation_correction`).
    """
    posture = load_posture("quiet_stance").as_dict()
    posture = {k: v for k, v in posture.items() if k in COORDINATE_NAMES}
    posture.update(pelvis_tx=0.0, pelvis_tz=0.0, pelvis_rotation=0.0)
    return _corrected(posture)


def seated_posture() -> dict[str, float]:
    """The seated posture at the start of the real sit-to-stand cycle."""
    values = load_template("sit_to_stand").evaluate(np.array([0.0]))
    posture = {k: float(v[0]) for k, v in values.items() if k in COORDINATE_NAMES}
    posture.update(pelvis_tx=0.0, pelvis_tz=0.0, pelvis_rotation=0.0)
    return _corrected(posture)


def _constant(posture: dict[str, float], n: int) -> dict[str, Signal]:
    return {name: Signal.constant(value, n) for name, value in posture.items()}


def _add(coords: dict[str, Signal], name: str, delta: Signal) -> None:
    coords[name] = coords[name] + delta if name in coords else delta


def _smooth_indicator(x: Signal, low: float, high: float) -> Signal:
    """0 below ``low``, 1 above ``high``, quintic between (exact derivatives)."""
    ramp = smoothstep(x.value, low, high - low)
    # smoothstep(x) as a function of the signal x: chain rule with dx/dt, d²x/dt²
    width = high - low
    u = (x.value - low) / width
    inside = (u > 0) & (u < 1)
    d1 = np.where(inside, 30.0 * u**2 * (1 - u) ** 2, 0.0) / width
    d2 = np.where(inside, 60.0 * u * (1 - u) * (1 - 2 * u), 0.0) / width**2
    return Signal(ramp.value, d1 * x.rate, d2 * x.rate**2 + d1 * x.accel)


def _context(coords: dict[str, Signal], n: int, *, load: dict[str, Signal] | None = None,
             seated: Signal | None = None) -> TissueContext:
    zero = Signal.constant(0.0, n)
    knee = {side: coords.get(f"knee_angle{_SUFFIX[side]}", zero) for side in SIDES}
    hip = {side: coords.get(f"hip_flexion{_SUFFIX[side]}", zero) for side in SIDES}
    if seated is None:
        mean_hip = hip["right"] * 0.5 + hip["left"] * 0.5
        seated = _smooth_indicator(mean_hip, _rad(50.0), _rad(75.0))
    if load is None:
        standing = 1.0 - seated
        load = {side: standing for side in SIDES}
    return TissueContext(knee_flexion=knee, hip_flexion=hip, load=load, seated=seated)


def _lean(coords: dict[str, Signal], lean: Signal, hip_height_m: float) -> None:
    """Whole-body inverted-pendulum lean forward by ``lean`` rad about the ankles."""
    _add(coords, "pelvis_tilt", -lean)
    for side in SIDES:
        _add(coords, f"ankle_angle{_SUFFIX[side]}", lean)
    _add(coords, "pelvis_tx", lean * hip_height_m)


# --- the tests -----------------------------------------------------------------------------


def quiet_stance(style: SubjectStyle, rng: np.random.Generator, *, hip_height_m: float,
                 duration_s: float = QUIET_STANCE_S) -> TrialPlan:
    """T0: quiet standing with postural sway (ankle strategy in AP, hip/pelvis in ML).

    Sway: AP body lean RMS about 0.3 deg (centre-of-pressure RMS of 4-6 mm in healthy
    young adults, Prieto et al. 1996, IEEE TBME 43:956-966), as five sines between 0.05
    and 0.8 Hz with random phases; ML sway half of that.
    """
    posture = standing_posture()
    frequencies = rng.uniform(0.05, 0.8, size=(2, 5))
    phases = rng.uniform(0, 2 * np.pi, size=(2, 5))
    rms_ap = _rad(0.3) * style.sway_scale
    amps = np.sqrt(2.0 / 5.0) * np.array([rms_ap, 0.5 * rms_ap])

    def build(t):
        n = t.size
        coords = _constant(posture, n)
        ap = sum_of_sines(t, [amps[0]] * 5, frequencies[0], phases[0])
        ml = sum_of_sines(t, [amps[1]] * 5, frequencies[1], phases[1])
        _lean(coords, ap, hip_height_m)
        # ML sway: the whole body tilts about the ankles in the frontal plane (legs with the
        # pelvis); the subtalar joints keep the feet flat, the pelvis shifts over the feet
        _add(coords, "pelvis_list", ml)
        _add(coords, "subtalar_angle_r", -ml)
        _add(coords, "subtalar_angle_l", ml)
        _add(coords, "pelvis_tz", ml * hip_height_m)
        return coords, _context(coords, n)

    return TrialPlan("T0", duration_s, build, {"sway_rms_ap_deg": float(np.degrees(rms_ap))})


def _movement_window(rng, nominal_s: float, spread: float = 0.15) -> float:
    return float(nominal_s * rng.uniform(1.0 - spread, 1.0 + spread))


def standing_bow(style: SubjectStyle, rng: np.random.Generator, *, hip_height_m: float) -> TrialPlan:
    """T1: one bow while standing, head-chest-waist nearly rigid."""
    posture = standing_posture()
    amplitude = _rad(style.bow_deg) * rng.uniform(0.9, 1.1)
    lumbar = style.bow_lumbar_share
    rise, hold, fall = (_movement_window(rng, 1.4), _movement_window(rng, 0.5), _movement_window(rng, 1.4))
    out_of_plane = rng.normal(0.0, 0.03, size=3)  # lumbar bending, lumbar rotation, pelvis rotation per rad
    duration = STILL_BEFORE_S + rise + hold + fall + STILL_AFTER_S

    def build(t):
        n = t.size
        coords = _constant(posture, n)
        bow = pulse(t, STILL_BEFORE_S, rise, hold, fall) * amplitude
        pelvis_part = bow * (1.0 - lumbar)
        _add(coords, "pelvis_tilt", -pelvis_part)
        for side in SIDES:
            _add(coords, f"hip_flexion{_SUFFIX[side]}", pelvis_part)
        _add(coords, "lumbar_extension", -(bow * lumbar))
        _add(coords, "neck_flexion", bow * 0.05)
        _lean(coords, bow * -0.06, hip_height_m)  # hips go back to keep the centre of mass over the feet
        _add(coords, "lumbar_bending", bow * out_of_plane[0])
        _add(coords, "lumbar_rotation", bow * out_of_plane[1])
        _add(coords, "pelvis_rotation", bow * out_of_plane[2])
        return coords, _context(coords, n)

    return TrialPlan("T1", duration, build, {"amplitude_deg": float(np.degrees(amplitude)),
                                             "out_of_plane_per_rad": out_of_plane.tolist()})


def seated_bow(style: SubjectStyle, rng: np.random.Generator) -> TrialPlan:
    """T2: one bow while seated: the pelvis rolls forward on the seat, some lumbar flexion."""
    posture = seated_posture()
    amplitude = _rad(style.seated_bow_deg) * rng.uniform(0.9, 1.1)
    pelvis_share = rng.uniform(0.55, 0.75)
    rise, hold, fall = (_movement_window(rng, 1.3), _movement_window(rng, 0.5), _movement_window(rng, 1.3))
    out_of_plane = rng.normal(0.0, 0.03, size=3)
    duration = STILL_BEFORE_S + rise + hold + fall + STILL_AFTER_S

    def build(t):
        n = t.size
        coords = _constant(posture, n)
        bow = pulse(t, STILL_BEFORE_S, rise, hold, fall) * amplitude
        _add(coords, "pelvis_tilt", -(bow * pelvis_share))
        for side in SIDES:
            _add(coords, f"hip_flexion{_SUFFIX[side]}", bow * pelvis_share)
        _add(coords, "lumbar_extension", -(bow * (1.0 - pelvis_share)))
        _add(coords, "neck_flexion", bow * 0.05)
        _add(coords, "lumbar_bending", bow * out_of_plane[0])
        _add(coords, "lumbar_rotation", bow * out_of_plane[1])
        _add(coords, "pelvis_rotation", bow * out_of_plane[2])
        seated = Signal.constant(1.0, n)
        load = {side: Signal.constant(SEATED_LOAD, n) for side in SIDES}
        return coords, _context(coords, n, load=load, seated=seated)

    return TrialPlan("T2", duration, build, {"amplitude_deg": float(np.degrees(amplitude)),
                                             "pelvis_share": float(pelvis_share)})


def _template_coords(template: MotionTemplate, phase: Signal) -> dict[str, Signal]:
    """All coordinates of a template along a phase signal (chain rule)."""
    q0 = template.evaluate(phase.value, 0)
    q1 = template.evaluate(phase.value, 1)
    q2 = template.evaluate(phase.value, 2)
    return {
        name: Signal(q0[name], q1[name] * phase.rate, q2[name] * phase.rate**2 + q1[name] * phase.accel)
        for name in template.coordinates
        if name in COORDINATE_NAMES
    }


def sit_to_stand(style: SubjectStyle, rng: np.random.Generator) -> TrialPlan:
    """T3: one stand-up and sit-down from the real sit-to-stand template, arms crossed.

    The template's real cycle is played at the subject's pace (the source subject took
    2.7 s per stand-and-sit), eased out of and into the seated rest over
    :data:`STS_RAMP_S`.  The feet and knee spacing change between repetitions: hip ab/adduction and rotation
    offsets of a few degrees per side (SD 3 and 4 deg), which tilt the thighs' planes.
    """
    template = load_template("sit_to_stand").sample(rng, spread_scale=1.0)
    duration_cycle = template.cycle_duration_s / style.sts_speed
    offsets = {side: (_rad(rng.normal(0.0, 3.0)), _rad(rng.normal(0.0, 4.0))) for side in SIDES}
    duration = STILL_BEFORE_S + duration_cycle + STS_RAMP_S + STILL_AFTER_S
    # On the chair from the seated rest until seat-off and again from seat-on (template
    # events, cycles): the seated state follows the phase, not the hip angle, because the
    # seated rest (about 57-77 deg mean hip flexion between sampled cycles) straddles the
    # hip-flexion ramp of the default context, and seat-off is the hip-flexion maximum.
    seat_off, seat_on = float(template.events["seat_off"]), float(template.events["seat_on"])

    def build(t):
        n = t.size
        # the real cycle runs at its own pace, eased in and out of the seated rests
        phase, _ = _ramped_phase(t, STILL_BEFORE_S, STS_RAMP_S, duration_cycle - STS_RAMP_S, duration_cycle)
        coords = _template_coords(template, phase)  # heading and position offsets removed in the fit
        for name, offset in hip_rotation_correction().items():
            coords[name] = coords[name] + offset
        for side in SIDES:
            add_deg, rot_deg = offsets[side]
            _add(coords, f"hip_adduction{_SUFFIX[side]}", Signal.constant(add_deg, n))
            _add(coords, f"hip_rotation{_SUFFIX[side]}", Signal.constant(rot_deg, n))
        half = 0.5 * STS_SEAT_TRANSITION
        seated = (1.0 - _smooth_indicator(phase, seat_off - half, seat_off + half)
                  + _smooth_indicator(phase, seat_on - half, seat_on + half))
        load = {side: 1.0 - seated * (1.0 - SEATED_LOAD) for side in SIDES}
        return coords, _context(coords, n, load=load, seated=seated)

    return TrialPlan("T3", duration, build, {
        "cycle_duration_s": float(duration_cycle),
        "hip_adduction_offset_deg": {s: float(np.degrees(o[0])) for s, o in offsets.items()},
        "hip_rotation_offset_deg": {s: float(np.degrees(o[1])) for s, o in offsets.items()},
    })


def seated_shank_lift(style: SubjectStyle, rng: np.random.Generator) -> TrialPlan:
    """T4: seated, lift the left shank (knee extension) and lower it, then the right."""
    posture = seated_posture()
    plans = {}
    start = STILL_BEFORE_S
    for side in ("left", "right"):
        knee0 = posture[f"knee_angle{_SUFFIX[side]}"]
        target = _rad(style.lift_target_knee_deg + rng.normal(0.0, 5.0))
        rise, hold, fall = (_movement_window(rng, 1.0), _movement_window(rng, 0.4), _movement_window(rng, 1.0))
        plans[side] = {
            "start": start, "rise": rise, "hold": hold, "fall": fall,
            "extension": max(knee0 - target, _rad(30.0)),
            "ankle": _rad(rng.uniform(3.0, 10.0)),
            "hip_rotation": _rad(rng.normal(0.0, 3.0)),
            "hip_adduction": _rad(rng.normal(0.0, 2.0)),
        }
        start += rise + hold + fall + _movement_window(rng, 1.0)
    duration = start - 1.0 + STILL_AFTER_S

    def build(t):
        n = t.size
        coords = _constant(posture, n)
        for side, p in plans.items():
            s = _SUFFIX[side]
            lift = pulse(t, p["start"], p["rise"], p["hold"], p["fall"])
            _add(coords, f"knee_angle{s}", -(lift * p["extension"]))
            _add(coords, f"ankle_angle{s}", -(lift * p["ankle"]))
            _add(coords, f"hip_flexion{s}", lift * (0.06 * p["extension"]))
            _add(coords, f"hip_rotation{s}", lift * p["hip_rotation"])
            _add(coords, f"hip_adduction{s}", lift * p["hip_adduction"])
        seated = Signal.constant(1.0, n)
        load = {side: Signal.constant(SEATED_LOAD, n) for side in SIDES}
        return coords, _context(coords, n, load=load, seated=seated)

    return TrialPlan("T4", duration, build, {
        side: {k: float(np.degrees(v)) if k not in ("start", "rise", "hold", "fall") else float(v)
               for k, v in p.items()} for side, p in plans.items()})


def standing_leg_swing(style: SubjectStyle, rng: np.random.Generator) -> TrialPlan:
    """T5: standing, swing the left leg forward and back once, then the right."""
    posture = standing_posture()
    plans = {}
    start = STILL_BEFORE_S
    for side in ("left", "right"):
        period = _movement_window(rng, 1.6)
        plans[side] = {
            "start": start, "period": period,
            "flexion": _rad(style.swing_flexion_deg * rng.uniform(0.85, 1.15)),
            "extension": _rad(style.swing_extension_deg * rng.uniform(0.85, 1.15)),
            "knee": _rad(rng.uniform(3.0, 10.0)),
            "ankle": _rad(rng.uniform(5.0, 15.0)),
            "hike": _rad(rng.uniform(1.0, 4.0)),
            "abduction": _rad(rng.normal(0.0, 3.0)),
            "rotation": _rad(rng.normal(0.0, 4.0)),
        }
        start += period + _movement_window(rng, 1.0)
    duration = start - 1.0 + STILL_AFTER_S

    def build(t):
        n = t.size
        coords = _constant(posture, n)
        stance = {side: Signal.constant(1.0, n) for side in SIDES}
        for side, p in plans.items():
            s = _SUFFIX[side]
            phase = phase_warp(t, p["start"], p["period"])
            bump = _bump_shape(phase)
            _add(coords, f"hip_flexion{s}", _swing_shape(phase, p["flexion"], p["extension"]))
            _add(coords, f"knee_angle{s}", bump * p["knee"])
            _add(coords, f"ankle_angle{s}", bump * p["ankle"])
            _add(coords, f"hip_adduction{s}", bump * (-p["abduction"]))
            _add(coords, f"hip_rotation{s}", bump * p["rotation"])
            hike = bump * (p["hike"] if side == "left" else -p["hike"])  # swing-side hip rises
            _add(coords, "pelvis_list", hike)
            _add(coords, "hip_adduction_r", -hike)
            _add(coords, "hip_adduction_l", hike)
            stance[side] = stance[side] - bump
        return coords, _context(coords, n, load=stance, seated=Signal.constant(0.0, n))

    return TrialPlan("T5", duration, build, {
        side: {k: float(np.degrees(v)) if k not in ("start", "period") else float(v) for k, v in p.items()}
        for side, p in plans.items()})


def _ramped_phase(
    t: np.ndarray, start_s: float, ramp_s: float, steady_s: float, period_s: float
) -> tuple[Signal, Signal]:
    """Gait phase whose rate ramps 0 → 1/period → 0 smoothly, and the ramp envelope itself.

    The phase is the exact integral of ``envelope / period``; the integral of the quintic
    smoothstep over its ramp is ``ramp · (2.5u⁴ - 3u⁵ + u⁶)`` (``ramp / 2`` when complete).
    """
    up = smoothstep(t, start_s, ramp_s)
    down_start = start_s + ramp_s + steady_s
    down = smoothstep(t, down_start, ramp_s)
    envelope = up - down

    def integral_of_ramp(begin):
        u = np.clip((t - begin) / ramp_s, 0.0, 1.0)
        return ramp_s * u**4 * (2.5 - 3.0 * u + u**2) + np.clip(t - begin - ramp_s, 0.0, None)

    value = (integral_of_ramp(start_s) - integral_of_ramp(down_start)) / period_s
    return Signal(value, envelope.value / period_s, envelope.rate / period_s), envelope


def _swing_shape(phase: Signal, forward: float, backward: float) -> Signal:
    """One smooth swing ``F`` forward then ``E`` back over a phase 0 → 1, rest to rest.

    ``h(θ) = (F+E)/2 sin θ + (F-E)/2 sin²θ`` with ``θ = 2π φ``: ``h = F`` at a quarter
    cycle, ``-E`` at three quarters, C-infinity in θ.
    """
    half_sum, half_diff = 0.5 * (forward + backward), 0.5 * (forward - backward)

    def shape(theta, derivative):
        if derivative == 0:
            return half_sum * np.sin(theta) + half_diff * np.sin(theta) ** 2
        if derivative == 1:
            return half_sum * np.cos(theta) + half_diff * np.sin(2 * theta)
        return -half_sum * np.sin(theta) + 2 * half_diff * np.cos(2 * theta)

    return compose(shape, phase * (2.0 * np.pi))


def _bump_shape(phase: Signal) -> Signal:
    """``(1 - cos 2πφ) / 2``: 0 → 1 → 0 over the phase, rest to rest."""

    def shape(theta, derivative):
        return {0: 0.5 - 0.5 * np.cos(theta), 1: 0.5 * np.sin(theta), 2: 0.5 * np.cos(theta)}[derivative]

    return compose(shape, phase * (2.0 * np.pi))


def walking(style: SubjectStyle, rng: np.random.Generator) -> TrialPlan:
    """T6: walk 7 m straight at preferred speed: still, ramp up, steady strides, ramp down, still.

    Real gait cycles (template) with their out-of-plane motion (pelvis rotation and
    obliquity, trunk sway, hip ab/adduction, ankle); the subject's own change of toe-out
    from stance to gait (SD 3 deg between subjects, 1.5 deg between walks) adds external
    hip rotation.  Coordinates blend from the standing posture into gait with the
    envelope.
    """
    posture = standing_posture()
    # one mean cycle per walk: the mean of its ~5 strides varies between walks by the
    # stride-to-stride spread / sqrt(strides) (strides of one walk are not simulated apart)
    mean_template = load_template("gait")
    strides = WALK_DISTANCE_M / float(mean_template.drift_per_cycle[mean_template.index("pelvis_tx")])
    template = mean_template.sample(rng, spread_scale=1.0 / np.sqrt(strides))
    period = template.cycle_duration_s / style.gait_speed
    stride = float(template.drift_per_cycle[template.index("pelvis_tx")]) * style.gait_speed ** 0.5
    ramp = period
    # distance covered: ramps contribute half a stride each on average ( ∫ envelope )
    steady = max((WALK_DISTANCE_M / stride - 1.0) * period, period)
    toe_out = _rad(style.gait_toe_out_deg + rng.normal(0.0, 1.5))
    duration = STILL_BEFORE_S + 2 * ramp + steady + STILL_AFTER_S
    tx_index = template.index("pelvis_tx")

    def build(t):
        n = t.size
        phase, envelope = _ramped_phase(t, STILL_BEFORE_S, ramp, steady, period)
        gait = _template_coords(template, phase)
        coords = _constant(posture, n)
        for name, q in gait.items():
            base = coords.get(name, Signal.constant(0.0, n))
            if name == "pelvis_tx":
                periodic = q - phase * float(template.drift_per_cycle[tx_index])
                coords[name] = base + phase * stride + envelope * (periodic - float(template.mean[tx_index, 0]))
            elif name in ("pelvis_tz", "pelvis_rotation"):
                coords[name] = base + envelope * (q - float(template.mean[template.index(name), 0]))
            else:
                coords[name] = base + envelope * (q - base)
        for side in SIDES:
            _add(coords, f"hip_rotation{_SUFFIX[side]}", envelope * (-toe_out))
        # weight bearing: stance is about the first 60 % of each leg's cycle from its heel strike
        load = {}
        for side in SIDES:
            event = template.events.get(f"{side}_heel_strike", 0.0 if side == "right" else 0.5)
            raw = 1.0 - _bump_shape(phase - (event + 0.3))  # 1 at 30 % of the cycle after heel strike
            load[side] = (1.0 - envelope) + envelope * raw
        return coords, _context(coords, n, load=load, seated=Signal.constant(0.0, n))

    return TrialPlan("T6", duration, build, {"stride_period_s": float(period), "stride_length_m": float(stride),
                                             "toe_out_deg": float(np.degrees(toe_out))})


#: Tests in which both feet stay on the floor throughout (the pelvis path is re-solved so
#: that they do): quiet stance, standing bow, sit-to-stand.
FEET_PLANTED_TESTS = ("T0", "T1", "T3")


def plant_feet(plan: TrialPlan, coords: dict[str, Signal], time_s: np.ndarray, anthropometry) -> dict[str, Signal]:
    """Replace the pelvis translation so that the mean of the two ankles stays where it is at t = 0.

    The joint angles (from templates or scripts) are kept; the pelvis position follows from
    the leg chain: ``p(t) = A - f(t)`` with ``f`` the mean ankle position of the body with
    the pelvis at the origin and ``A`` the ankles' world position at the trial's start.
    ``f``, ``f'`` and ``f''`` come from the exact forward kinematics, so the derivatives
    stay exact.  (The source subject's pelvis path does not fit this body's legs and the
    independently sampled template coefficients: without this, the feet slide by
    centimetres in a sit-to-stand.)
    """
    from analysis.simulate.body import CoordinateTrajectories, forward_kinematics

    translations = ("pelvis_tx", "pelvis_ty", "pelvis_tz")

    def ankles(values: dict[str, Signal], t: np.ndarray):
        free = {k: v for k, v in values.items() if k not in translations}
        kinematics = forward_kinematics(anthropometry, CoordinateTrajectories.from_dict(
            t, {k: v.as_tuple() for k, v in free.items()}))
        feet = [kinematics[f"foot{_SUFFIX[side]}"] for side in SIDES]
        return (0.5 * (feet[0].pivot_position_m + feet[1].pivot_position_m),
                0.5 * (feet[0].pivot_velocity_m_s + feet[1].pivot_velocity_m_s),
                0.5 * (feet[0].pivot_acceleration_m_s2 + feet[1].pivot_acceleration_m_s2))

    start = np.array([0.0])
    at_start, _ = plan.coordinates(start)
    pelvis_start = np.array([at_start.get("pelvis_tx", Signal.constant(0.0, 1)).value[0],
                             at_start.get("pelvis_tz", Signal.constant(0.0, 1)).value[0],
                             -at_start.get("pelvis_ty", Signal.constant(0.0, 1)).value[0]])
    anchor = pelvis_start + ankles(at_start, start)[0][0]
    position, velocity, acceleration = ankles(coords, time_s)
    world = anchor - position
    planted = dict(coords)
    planted["pelvis_tx"] = Signal(world[:, 0], -velocity[:, 0], -acceleration[:, 0])
    planted["pelvis_tz"] = Signal(world[:, 1], -velocity[:, 1], -acceleration[:, 1])
    planted["pelvis_ty"] = Signal(-world[:, 2], velocity[:, 2], acceleration[:, 2])
    return planted
