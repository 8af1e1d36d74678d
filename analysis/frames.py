"""Frame conventions, physical constants and unit conversions: the one place they live.

Body frame {0} (the paper's "whole body" frame, Kong et al. 2016, section 2.1):

* ``x`` forward (anterior-posterior axis),
* ``y`` to the subject's right (medial-lateral axis),
* ``z`` down (vertical axis).

It is right-handed: ``x × y = z``.

Sensor frame {i}: the axes the IMU reports its data in, as recorded.

Accelerometers report **specific force** ``f = R^T (a - g)`` in m/s^2, where ``g`` is
the gravity vector (pointing down).  A sensor at rest therefore reads about +9.81 m/s^2
pointing *up*, i.e. along ``-z`` of the body frame.  The paper's equation 2 takes the
vertical as the normalised median of the accelerometer, which is correct for a sensor
convention where gravity reads +9.81 *down*; with specific force the down axis is the
*negated* normalised median (see :func:`analysis.method.calibration.estimate_vertical`).

Gyroscopes report angular velocity in rad/s; time is in seconds.
"""

from __future__ import annotations

import re

import numpy as np

#: Standard gravity, m/s^2 (CGPM 1901).  Used to convert accelerometer data in g.
STANDARD_GRAVITY_M_S2: float = 9.80665

#: Names of the body-frame axes, in row order of a calibration matrix.
BODY_AXES: tuple[str, str, str] = ("x_forward", "y_right", "z_down")

#: Unit vectors of the body frame expressed in the body frame.
BODY_X_FORWARD = np.array([1.0, 0.0, 0.0])
BODY_Y_RIGHT = np.array([0.0, 1.0, 0.0])
BODY_Z_DOWN = np.array([0.0, 0.0, 1.0])

#: Sensor axis names used in column names: ``<sensor_id>.acc_x`` ... ``<sensor_id>.gyr_z``.
SENSOR_AXES: tuple[str, str, str] = ("x", "y", "z")

#: Multiply an accelerometer value in the given unit by this to get m/s^2.
ACC_UNIT_TO_M_S2: dict[str, float] = {"m/s^2": 1.0, "g": STANDARD_GRAVITY_M_S2}

#: Multiply a gyroscope value in the given unit by this to get rad/s.
GYR_UNIT_TO_RAD_S: dict[str, float] = {"rad/s": 1.0, "deg/s": np.pi / 180.0}

_AXIS_RE = re.compile(r"^\s*([+-]?)\s*([xyzXYZ])\s*$")


def parse_axis(spec: str) -> np.ndarray:
    """Turn an axis name such as ``"+y"``, ``"-z"`` or ``"x"`` into a unit 3-vector.

    Parameters
    ----------
    spec
        An optional sign followed by one of ``x``, ``y``, ``z`` (case-insensitive).

    Returns
    -------
    numpy.ndarray
        The signed unit vector, shape (3,).

    Raises
    ------
    ValueError
        If ``spec`` is not of that form.
    """
    match = _AXIS_RE.match(str(spec))
    if match is None:
        raise ValueError(f"axis {spec!r} is not of the form '+x', '-y', 'z' ...")
    sign = -1.0 if match.group(1) == "-" else 1.0
    vector = np.zeros(3)
    vector["xyz".index(match.group(2).lower())] = sign
    return vector


def format_axis(vector: np.ndarray) -> str:
    """Inverse of :func:`parse_axis` for signed unit axis vectors (e.g. ``"-z"``)."""
    vector = np.asarray(vector, dtype=float)
    index = int(np.argmax(np.abs(vector)))
    if not np.allclose(np.delete(vector, index), 0.0) or not np.isclose(abs(vector[index]), 1.0):
        raise ValueError(f"{vector!r} is not a signed unit axis vector")
    return ("+" if vector[index] > 0 else "-") + "xyz"[index]


def _quaternion_product_into(p: np.ndarray, q: np.ndarray, out: np.ndarray) -> None:
    """Element-wise Hamilton product ``p q`` of component-first quaternions ``(x, y, z, w)`` along axis 0.

    The rotation ``q``, then ``p``; written into ``out`` (not ``p`` or ``q``). Each component is
    one contiguous row, so every operation runs on contiguous memory.
    """
    px, py, pz, pw = p
    qx, qy, qz, qw = q
    out[0] = pw * qx + px * qw + py * qz - pz * qy
    out[1] = pw * qy - px * qz + py * qw + pz * qx
    out[2] = pw * qz + px * qy - py * qx + pz * qw
    out[3] = pw * qw - px * qx - py * qy - pz * qz


def attitude_quaternions(gyr_rad_s: np.ndarray, sampling_rate_hz: float) -> np.ndarray:
    """The attitude integrated from a gyroscope, as scalar-last unit quaternions.

    ``C(t)`` maps sensor-frame vectors at sample ``t`` to the sensor frame at sample 0
    (``dC/dt = C [ω×]``; ``C(0)`` is the identity), each step the exact rotation by the
    mid-point rate over one sample period.  A world-fixed vector ``v`` (gravity) seen at
    sample ``a`` is, in the sensor frame at sample ``b``, ``(C(a)^-1 C(b))^-1 v``
    (``dv/dt = v × ω``).  The product is an inclusive parallel prefix (Hillis-Steele): log2(N)
    vectorised passes.

    Parameters
    ----------
    gyr_rad_s : numpy.ndarray
        (N, 3) angular velocity, sensor frame, rad/s (finite; not checked here); or (..., N, 3),
        several recordings of equal length integrated at once.
    sampling_rate_hz : float
        Sampling rate, Hz.

    Returns
    -------
    numpy.ndarray
        (N, 4) (or (..., N, 4)) unit quaternions ``(x, y, z, w)``, the order
        :class:`scipy.spatial.transform.Rotation` uses.
    """
    n = gyr_rad_s.shape[-2]
    shape = (4,) + gyr_rad_s.shape[:-1]  # component first: (4, ..., N)
    steps = np.zeros(shape)
    steps[3] = 1.0
    if n > 1:
        steps[..., 1:] = _step_quaternions(gyr_rad_s, sampling_rate_hz)
    spare = np.empty(shape)
    offset = 1
    while offset < n:  # log2(N) passes: steps[i] becomes the product of steps[i - 2 offset + 1 .. i]
        _quaternion_product_into(steps[..., :-offset], steps[..., offset:], spare[..., offset:])
        spare[..., :offset] = steps[..., :offset]
        steps, spare = spare, steps
        offset *= 2
    steps = np.ascontiguousarray(np.moveaxis(steps, 0, -1))  # (..., N, 4), normalised as (x, y, z, w) rows
    return steps / np.linalg.norm(steps, axis=-1)[..., None]


def _step_quaternions(gyr_rad_s: np.ndarray, sampling_rate_hz: float) -> np.ndarray:
    """The rotations from each sample to the next, component first: (..., N, 3) -> (4, ..., N - 1).

    The exact rotation by the mid-point rate over one sample period (:func:`attitude_quaternions`).
    """
    rotation = 0.5 * (gyr_rad_s[..., :-1, :] + gyr_rad_s[..., 1:, :]) / sampling_rate_hz  # per step
    angle = np.linalg.norm(rotation, axis=-1)
    scale = 0.5 * np.sinc(angle / (2.0 * np.pi))  # sin(angle / 2) / angle, finite at 0
    steps = np.empty((4,) + angle.shape)
    steps[:3] = np.moveaxis(rotation * scale[..., None], -1, 0)
    steps[3] = np.cos(0.5 * angle)
    return steps


def interval_quaternions(gyr_rad_s: np.ndarray, steps: np.ndarray, sampling_rate_hz: float) -> np.ndarray:
    """The rotation over the first ``steps`` sample periods of each window: ``C(0)^-1 C(steps)``.

    ``C`` is :func:`attitude_quaternions`' attitude of the window (the same steps), so a world-fixed
    vector seen at the window's first sample is, at sample ``steps``, ``R^-1 v``.  Only the product
    of the steps inside is formed, as a pairwise tree (log2(M) passes over halving arrays, about
    twice the steps' count of products instead of log2(M) times it); the samples after
    ``steps`` are not used, so a window's result does not depend on how far it was padded.

    Parameters
    ----------
    gyr_rad_s : numpy.ndarray
        (..., M, 3) windows of angular velocity, sensor frame, rad/s (finite; not checked).
    steps : numpy.ndarray
        (...) integer sample periods per window, ``0 <= steps <= M - 1`` (broadcast against the
        windows' leading shape).
    sampling_rate_hz : float
        Sampling rate, Hz.

    Returns
    -------
    numpy.ndarray
        (..., 4) unit quaternions ``(x, y, z, w)`` (the identity for ``steps == 0``).

    Raises
    ------
    ValueError
        For a ``steps`` outside ``[0, M - 1]``.
    """
    lead = gyr_rad_s.shape[:-2]
    steps = np.asarray(steps)
    if steps.size and not (steps.min() >= 0 and steps.max() <= gyr_rad_s.shape[-2] - 1):
        raise ValueError(f"steps must be in [0, M - 1 = {gyr_rad_s.shape[-2] - 1}], got {steps.min()}..{steps.max()}")
    product = np.zeros((4,) + lead + (1,))
    product[3] = 1.0
    if gyr_rad_s.shape[-2] > 1:
        product = _step_quaternions(gyr_rad_s, sampling_rate_hz)
        beyond = np.arange(product.shape[-1]) >= steps[..., None]  # (..., M - 1)
        product[:3, np.broadcast_to(beyond, lead + beyond.shape[-1:])] = 0.0  # the identity: exact in a product
        product[3, np.broadcast_to(beyond, lead + beyond.shape[-1:])] = 1.0
    while product.shape[-1] > 1:  # earlier times later, pairwise, until one is left
        if product.shape[-1] % 2:
            identity = np.zeros(product.shape[:-1] + (1,))
            identity[3] = 1.0
            product = np.concatenate((product, identity), axis=-1)
        halved = np.empty(product.shape[:-1] + (product.shape[-1] // 2,))
        _quaternion_product_into(product[..., 0::2], product[..., 1::2], halved)
        product = halved
    product = np.moveaxis(product[..., 0], 0, -1)  # (..., 4)
    return product / np.linalg.norm(product, axis=-1)[..., None]
