"""Tests for analysis.method.travel: the forward axis from the direction of travel.

Known answers: a rigid foot with a known mounting that stands, swings forward along a known
heading with a known stride length, and stands again (exact specific force and angular
velocity); a trunk whose fore-aft specific force holds only even and medio-lateral only odd
harmonics of the stride.  Body frame: x forward, y right, z down; specific force at rest
reads +9.81 m/s^2 up.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from analysis.errors import InputError
from analysis.method import auto as A
from analysis.method import travel as T
from analysis.method.rotations import angle_between, vector_angle_deg

FS = 200.0
G = 9.81
MOUNTING = Rotation.from_euler("zyx", [130.0, 20.0, -35.0], degrees=True).as_matrix()  # rows: body axes, sensor


def _swing(n: int, value: float):
    """s(u) = value (u - sin(2 pi u) / (2 pi)) and its second derivative: at rest at both ends, u = k / (n - 1)."""
    u = np.linspace(0.0, 1.0, n)
    return value * (u - np.sin(2 * np.pi * u) / (2 * np.pi)), value * 2 * np.pi * np.sin(2 * np.pi * u)


def walking_foot(heading_deg: float, mounting=MOUNTING, *, strides: int = 3, stride_m: float = 1.4,
                 swing_s: float = 0.6, stance_s: float = 0.5, pitch_deg: float = 40.0, lift_m: float = 0.08):
    """(acc, gyr, zero-velocity instants) of a rigid foot walking ``strides`` strides along ``heading_deg``.

    World frame z down, the walker's forward axis at ``heading_deg`` about +z (toward +y).  In
    each swing the foot moves ``stride_m`` forward, lifts by ``lift_m`` and pitches toes-up by up
    to ``pitch_deg`` about its right axis, every profile at rest (zero velocity and angular
    velocity, zero acceleration for the lift) at both ends.  ``d_body = mounting @ d_sensor``.
    """
    psi = np.radians(heading_deg)
    forward, right = np.array([np.cos(psi), np.sin(psi), 0.0]), np.array([-np.sin(psi), np.cos(psi), 0.0])
    n = int(round(swing_s * FS)) + 1
    u = np.linspace(0.0, 1.0, n)
    duration = swing_s
    _, travel_dd = _swing(n, stride_m)
    c, s = np.cos(2 * np.pi * u), np.sin(2 * np.pi * u)
    lift_dd = 2 * np.pi ** 2 * lift_m * (s ** 2 + c - c ** 2)  # of lift_m (1 - c)^2 / 4: at rest at both ends
    pitch = np.radians(pitch_deg) * (1 - np.cos(2 * np.pi * u)) / 2
    pitch_d = np.radians(pitch_deg) * np.pi * np.sin(2 * np.pi * u) / duration
    acc_world = (travel_dd[:, None] * forward - lift_dd[:, None] * np.array([0.0, 0.0, 1.0])) / duration ** 2
    # toes up: rotation about the foot's right axis by -pitch (z down: +y lowers the toes)
    foot_to_world = Rotation.from_rotvec(-pitch[:, None] * right) * Rotation.from_euler("z", psi)
    f_body = foot_to_world.inv().apply(acc_world - np.array([0.0, 0.0, G]))
    w_body = -pitch_d[:, None] * np.array([0.0, 1.0, 0.0])
    sensor = Rotation.from_matrix(mounting).inv()
    f_swing, w_swing = sensor.apply(f_body), sensor.apply(w_body)
    still = int(round(stance_s * FS))
    f_still, w_still = np.tile(f_swing[0], (still, 1)), np.zeros((still, 3))
    acc, gyr, instants = [f_still], [w_still], []
    for _ in range(strides):  # a few strides of a synthetic walk
        instants.append(sum(len(a) for a in acc) - still // 2)
        acc += [f_swing[1:-1], f_still]
        gyr += [w_swing[1:-1], w_still]
    instants.append(sum(len(a) for a in acc) - still // 2)
    return np.concatenate(acc), np.concatenate(gyr), instants


def test_prefix_product_equals_sequential_composition():
    increments = Rotation.from_rotvec(np.random.default_rng(1).normal(0, 0.4, (37, 3)))  # not a power of 2
    sequential = [increments[0]]
    for q in increments[1:]:  # the reference: one composition after another
        sequential.append(sequential[-1] * q)
    expected = Rotation.concatenate(sequential)
    found = T.prefix_product(increments)
    assert (found.inv() * expected).magnitude().max() < 1e-12
    # order matters: the earlier increment is the left factor (not the reversed product)
    reversed_product = increments[1] * increments[0]
    assert (found[1].inv() * reversed_product).magnitude() > 1e-3
    assert (T.prefix_product(increments[:1]).inv() * increments[:1]).magnitude().max() < 1e-15
    with pytest.raises(InputError, match="increments"):
        T.prefix_product(Rotation.identity())


@pytest.mark.parametrize("heading_deg", [0.0, 37.0, -120.0])
def test_stride_travel_recovers_a_known_stride(heading_deg):
    acc, gyr, instants = walking_foot(heading_deg)
    acc.flags.writeable = gyr.flags.writeable = False  # as a loaded Recording's arrays
    travel = T.stride_travel(acc, gyr, FS, instants[0], instants[1])
    body = MOUNTING @ travel.displacement_m  # in the foot (body) frame: straight forward, 1.4 m
    np.testing.assert_allclose(body, [1.4, 0.0, 0.0], atol=2e-3)
    assert abs(travel.vertical_m) < 1e-3 and travel.velocity_drift_m_s < 1e-2


@pytest.mark.parametrize("heading_deg", [0.0, 37.0, -120.0])
def test_foot_forward_recovers_the_mounting_with_its_sign(heading_deg):
    acc, gyr, instants = walking_foot(heading_deg)
    # the units as the stride splitter cuts them (swing peak to swing peak), not at the instants
    half = (instants[1] - instants[0]) // 2
    travels = [T.stride_travel_of_unit(acc, gyr, FS, max(0, k - half), k + half) for k in instants]
    assert all(t is not None for t in travels[:-1]) and travels[-1] is None  # no stance after the last
    travels = travels[:-1]
    found = T.foot_forward(MOUNTING[2], travels)
    assert vector_angle_deg(found.forward, MOUNTING[0]) < 0.5  # signed: forward, not backward
    assert angle_between(found.matrix, MOUNTING) < 0.5  # y0 right, z0 down: a proper rotation
    assert np.linalg.det(found.matrix) == pytest.approx(1.0)
    assert found.sign_resolved and found.method == T.METHOD_FOOT_TRAVEL
    assert found.contrast == pytest.approx(1.0) and found.bound_deg < 0.1


def test_foot_forward_follows_the_travel_and_pools_by_circular_mean():
    down = np.array([0.0, 0.0, 1.0])
    # strides 10 deg left and 20 deg right of +x: circular mean 5 deg right (toward +y)
    moves = np.array([[np.cos(a), np.sin(a), 0.3] for a in np.radians([-10.0, 20.0])])
    found = T.foot_forward(down, moves)
    np.testing.assert_allclose(found.forward, [np.cos(np.radians(5.0)), np.sin(np.radians(5.0)), 0.0], atol=1e-12)
    np.testing.assert_allclose(found.unit_angles_deg, [-15.0, 15.0], atol=1e-9)
    np.testing.assert_allclose(found.matrix[1], np.cross(down, found.forward), atol=1e-15)  # y = z x x
    backward = T.foot_forward(down, -moves)
    np.testing.assert_allclose(backward.forward, -found.forward, atol=1e-12)  # the sign is the travel's
    hinted = T.foot_forward(down, moves, right_axis=[0.0, -1.0, 0.0])  # a wrong hint is reported, not obeyed
    np.testing.assert_allclose(hinted.forward, found.forward)
    assert "check the hint" in hinted.sign_note


def test_foot_forward_bound_covers_noisy_strides():
    rng = np.random.default_rng(7)
    angles = np.radians(rng.normal(0.0, 3.0, 12))
    found = T.foot_forward([0, 0, 1], np.column_stack([np.cos(angles), np.sin(angles), np.zeros(12)]))
    error = vector_angle_deg(found.forward, [1.0, 0.0, 0.0])
    assert 0 < error <= found.bound_deg < 5
    assert len(T.foot_forward([0, 0, 1], np.array([[1.0, 0.0, 0.0]])).unit_angles_deg) == 1
    assert T.foot_forward([0, 0, 1], np.array([[1.0, 0.0, 0.0]])).bound_deg is None


def test_zero_velocity_instant_needs_a_still_sample():
    acc, gyr, instants = walking_foot(0.0)
    assert T.zero_velocity_instant(gyr, FS, 0, instants[1]) is not None
    moving = np.full((200, 3), 2.0)
    assert T.zero_velocity_instant(moving, FS, 0, 200) is None
    assert T.zero_velocity_instant(moving, FS, 50, 50) is None
    assert T.stride_travel_of_unit(np.tile([0, 0, -G], (200, 1)), moving, FS, 0, 100) is None


def trunk_stride(mounting, *, n: int = 110, fore_aft: float = 1.5, lateral: float = 0.6, phase: float = 0.3):
    """One stride of a trunk: fore-aft at 2 and 4 times the stride frequency, medio-lateral at 1 and 3.

    An inverted pendulum walking forward (``fore_aft > 0``): the height ``A cos 2t`` is
    highest at mid-stance (``t = 0``), where the forward speed ``v0 - B cos 2t`` is lowest, so
    the forward acceleration is ``+sin 2t`` and the downward specific force ``-g + cos 2t``
    (z down: ``f_z = -a_up - g``).
    """
    t = 2 * np.pi * np.arange(n) / n
    body = np.column_stack([fore_aft * (np.sin(2 * t) + 0.3 * np.cos(4 * t)),
                            lateral * (np.sin(t + phase) + 0.2 * np.sin(3 * t)),
                            -G + 1.0 * np.cos(2 * t)])
    return body @ mounting  # rows of mounting: body axes in the sensor frame (d_body = R d_sensor)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_trunk_forward_gives_the_fore_aft_axis_for_any_mounting(seed):
    mounting = Rotation.random(random_state=seed).as_matrix()
    # even lateral amplitudes would not matter: the fore-aft axis wins even with a larger lateral sway
    harmonics = [T.stride_harmonics(trunk_stride(mounting, lateral=2.5)) for _ in range(4)]
    open_sign = T.trunk_forward(mounting[2], harmonics, pendulum=False)
    assert vector_angle_deg(open_sign.forward, mounting[0], sign_free=True) < 1e-6
    assert not open_sign.sign_resolved and open_sign.sign_note.startswith("unresolved")
    assert open_sign.contrast == pytest.approx(1.0, abs=1e-9) and open_sign.bound_deg < 1e-4
    # the inverted pendulum signs it: forward, x0 x y0 = z0 down
    found = T.trunk_forward(mounting[2], harmonics)
    assert found.sign_resolved and found.sign_note.startswith("pendulum sign rule (correlation 0.96")
    assert angle_between(found.matrix, mounting) < 1e-6
    # walking backward (the fore-aft acceleration reversed): the rule follows
    backward = [T.stride_harmonics(trunk_stride(mounting, fore_aft=-1.5, lateral=2.5)) for _ in range(4)]
    np.testing.assert_allclose(T.trunk_forward(mounting[2], backward).forward, -mounting[0], atol=1e-9)
    signed = T.trunk_forward(mounting[2], harmonics, right_axis=mounting[1] + 0.3 * mounting[2])
    assert signed.sign_resolved and angle_between(signed.matrix, mounting) < 1e-6
    assert signed.sign_note == "right_axis hint (the pendulum score agrees: +0.96)"
    flipped = T.trunk_forward(mounting[2], harmonics, right_axis=-mounting[1])
    np.testing.assert_allclose(flipped.forward, -mounting[0], atol=1e-9)


def test_pendulum_score_sign_and_ambiguity():
    mounting = np.eye(3)
    h = T.stride_harmonics(trunk_stride(mounting, lateral=2.5))
    # the step harmonic of the fore-aft force, 1.5 sin 2t, against the upward rate 2 sin 2t: the
    # correlation is 1.5 / sqrt(mean(fore-aft^2) * 2), the 4th harmonic only adding power
    expected = 1.5 / np.sqrt(0.5 * (1.5 ** 2 + 0.45 ** 2) * 2.0)
    assert T.pendulum_sign_score([1.0, 0, 0], [0, 0, 1.0], [h]) == pytest.approx(expected, rel=1e-9)
    assert T.pendulum_sign_score([-1.0, 0, 0], [0, 0, 1.0], [h, h]) == pytest.approx(-expected, rel=1e-9)
    # fore-aft in phase with the vertical bounce (not with its rate): no sign information
    t = 2 * np.pi * np.arange(110) / 110
    flat = T.stride_harmonics(np.column_stack([np.cos(2 * t), 0.3 * np.sin(t), -G + np.cos(2 * t)]))
    found = T.trunk_forward([0, 0, 1.0], [flat, flat])
    assert not found.sign_resolved and "ambiguous" in found.sign_note


def test_stride_harmonics_sort_even_and_odd_power():
    t = 2 * np.pi * np.arange(100) / 100
    acc = np.column_stack([2.0 * np.cos(2 * t), 1.0 * np.sin(3 * t), 0.5 + 0.01 * np.arange(100)])  # + trend
    h = T.stride_harmonics(acc, n_harmonics=5)
    np.testing.assert_allclose(h.even, np.diag([4.0, 0.0, 0.0]), atol=1e-12)
    np.testing.assert_allclose(h.odd, np.diag([0.0, 1.0, 0.0]), atol=1e-12)  # the trend leaks nowhere
    with pytest.raises(InputError, match="n_harmonics"):
        T.stride_harmonics(acc[:10], n_harmonics=5)


def test_bad_inputs_say_what_is_wrong():
    with pytest.raises(InputError, match="travels"):
        T.foot_forward([0, 0, 1], [])
    with pytest.raises(InputError, match="horizontal"):
        T.foot_forward([0, 0, 1], np.array([[0.0, 0.0, 1.0]]))
    with pytest.raises(InputError, match="vertical"):
        T.foot_forward([0, 0, 0], np.array([[1.0, 0.0, 0.0]]))
    with pytest.raises(InputError, match="harmonics"):
        T.trunk_forward([0, 0, 1], [])
    with pytest.raises(InputError, match="right_axis"):
        T.trunk_forward([0, 0, 1], [T.stride_harmonics(trunk_stride(np.eye(3)))], right_axis=[0, 0])
    acc, gyr, _ = walking_foot(0.0)
    with pytest.raises(InputError, match="zero-velocity instants"):
        T.stride_travel(acc, gyr, FS, 50, 40)


# --------------------------------------------------------------------------- auto rules 6 and 7


@cache
def _sagittal(test_ids: tuple[str, ...], sensor_id: str):
    from analysis.simulate.cohort import (
        SimulationOptions,
        make_subject,
        simulate_recording,
        subject_table,
        true_calibrations,
    )
    options = SimulationOptions(n_subjects=1, repetitions=1, tests=test_ids).sagittal()
    subject = make_subject(subject_table(options)[0], 0, options)
    parts = [simulate_recording(subject, t, 1, options)[0] for t in test_ids]
    acc = np.concatenate([np.column_stack([c[f"{sensor_id}.acc_{a}"] for a in "xyz"]) for c in parts])
    gyr = np.concatenate([np.column_stack([c[f"{sensor_id}.gyr_{a}"] for a in "xyz"]) for c in parts])
    table = true_calibrations(subject, options)[0]
    row = table[table.sensor_id == sensor_id].iloc[0]
    return acc, gyr, row[[f"r{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3)]].to_numpy(float).reshape(3, 3)


def test_rule_7_foot_travel_is_flagged_signed_and_off_by_default():
    acc, gyr, truth = _sagittal(("T0", "T6"), "fb_foot_r")
    default = A.calibrate_recording(acc, gyr, 100.0, segment="foot")
    assert default.method == A.METHOD_SAGITTAL
    on = A.calibrate_recording(acc, gyr, 100.0, segment="foot", options=A.AutoOptions(foot_travel=True))
    assert on.calibrated and on.method == A.METHOD_FOOT_TRAVEL and on.calibration is None
    assert on.sign_resolved and on.as_row()["sign_rule"] == "travel" and on.n_units == on.walking.n_units >= 3
    # the sagittal cohort walks straight along body +x: the travel is the true forward axis
    assert angle_between(on.matrix, truth) < 1.0


@pytest.mark.parametrize("sensor_id, segment", [("lat_chest", "chest"), ("fb_waist", "waist")])
def test_rule_6_uses_the_stride_harmonics_and_the_pendulum_sign(sensor_id, segment):
    acc, gyr, truth = _sagittal(("T0", "T6"), sensor_id)
    default = A.calibrate_recording(acc, gyr, 100.0, segment=segment)
    assert default.status == "refused" and default.walking is None  # rule 6 is off by default
    on = A.calibrate_recording(acc, gyr, 100.0, segment=segment, options=A.AutoOptions(walking_direction=True))
    assert on.calibrated and on.method == A.METHOD_WALKING_DIRECTION
    assert on.walking.method == T.METHOD_STRIDE_HARMONICS and on.walking.n_units >= 3
    assert "harmonic contrast" in " ".join(on.notes)
    # no hint: the sagittal cohort's trunk moves in its sagittal plane only, so the axis is exact,
    # and the inverted pendulum gives its sign
    assert on.sign_resolved and on.as_row()["sign_rule"] == "pendulum" and on.walking.pendulum_score > 0
    assert angle_between(on.matrix, truth) < 0.1
