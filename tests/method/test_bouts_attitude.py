"""The quaternion code of :mod:`analysis.method.bouts` (scipy ``Rotation`` composition) on
constructed rotations with known answers: composition order and frame conventions.

``C(t)`` maps sensor-frame vectors at sample ``t`` to the sensor frame at sample 0, so a
rate measured in the (moving) sensor frame composes on the right: ``C = Δ_1 Δ_2 ... Δ_t``.
"""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from analysis.method import bouts as B

FS = 100.0
E_X, E_Y, E_Z = np.eye(3)


def _rates(*pieces):
    """Constant sensor-frame rates: ``(rate vector, samples)`` pieces, one after another."""
    return np.vstack([np.tile(rate, (count, 1)) for rate, count in pieces])


def test_attitude_composes_body_frame_rotations_in_order():
    # +90 deg about the sensor's x in 1 s, then +90 deg about the sensor's (new) z in 1 s
    k = 100
    quarter = np.pi / 2
    gyr = _rates((quarter * E_X, k + 1), (quarter * E_Z, k))
    attitude = B.attitude(gyr, FS)
    # mid-point rule: k steps about x, one step at the mean rate, k - 1 steps about z
    expected = (Rotation.from_rotvec(quarter * E_X * k / FS)
                * Rotation.from_rotvec(quarter * (E_X + E_Z) / 2 / FS)
                * Rotation.from_rotvec(quarter * E_Z * (k - 1) / FS))
    assert (attitude[-1].inv() * expected).magnitude() < 1e-14
    # the other order is a different rotation (120 deg apart): the test can see the order
    reversed_order = Rotation.from_rotvec(quarter * E_Z) * Rotation.from_rotvec(quarter * E_X)
    assert (attitude[-1].inv() * reversed_order).magnitude() > 1.0
    # frame convention: after the x quarter turn, the sensor's y points along frame-0 z
    np.testing.assert_allclose(attitude[k].apply(E_Y), E_Z, atol=1e-14)
    np.testing.assert_allclose(attitude[0].as_matrix(), np.eye(3), atol=0)


def test_attitude_prefix_product_equals_the_sequential_product():
    rng = np.random.default_rng(4)
    gyr = rng.normal(0.0, 3.0, size=(777, 3))  # 777: not a power of two
    attitude = B.attitude(gyr, FS)
    steps = Rotation.from_rotvec(0.5 * (gyr[:-1] + gyr[1:]) / FS)
    sequential = [Rotation.identity()]
    for step in steps:
        sequential.append(sequential[-1] * step)
    expected = Rotation.concatenate(sequential)
    assert (attitude.inv() * expected).magnitude().max() < 1e-12


@pytest.mark.parametrize("theta_deg, swing_deg", [(30.0, 0.0), (-75.0, 40.0), (170.0, -25.0)])
def test_twist_is_the_heading_change_about_the_down_axis(theta_deg, swing_deg):
    start = Rotation.from_euler("xyz", [20.0, -35.0, 110.0], degrees=True)
    # W = C2 C1^-1: a swing about frame-0 x, then a turn of theta about frame-0 z (down)
    turn = Rotation.from_rotvec(np.radians(theta_deg) * E_Z) * Rotation.from_rotvec(np.radians(swing_deg) * E_X)
    stop = turn * start
    twist = B._twist_deg(start.as_quat()[None], stop.as_quat()[None], E_Z[None])
    assert twist[0] == pytest.approx(theta_deg, abs=1e-12)  # positive: x turns toward y, to the right
    # the same quaternions with the other sign give the same twist
    flipped = B._twist_deg(-start.as_quat()[None], -stop.as_quat()[None], E_Z[None])
    assert flipped[0] == pytest.approx(theta_deg, abs=1e-12)
    # the rotation in the sensor frame (start * turn) is a different motion: not theta in general
    sensor_frame = B._twist_deg(start.as_quat()[None], (start * turn).as_quat()[None], E_Z[None])
    assert abs(sensor_frame[0] - theta_deg) > 1.0


def test_twist_wraps_to_half_open_interval():
    start = Rotation.identity()
    stop = Rotation.from_rotvec(np.radians(190.0) * E_Z)
    twist = B._twist_deg(start.as_quat()[None], stop.as_quat()[None], E_Z[None])
    assert twist[0] == pytest.approx(-170.0, abs=1e-12)
