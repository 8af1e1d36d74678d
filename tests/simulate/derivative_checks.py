"""Shared check for the simulator tests: an analytic derivative against numerical ones.

Imported by the test modules of this folder as ``tests.simulate.derivative_checks``.
"""

import numpy as np
from scipy.integrate import cumulative_trapezoid

FS = 2000.0
DT = 1.0 / FS
EDGE = 2  # samples dropped at each end (one-sided differences there)


def assert_derivative(value, derivative, dt=DT, *, rtol, name="", kinks=False, integral_rtol=1e-3):
    """``derivative`` is d(value)/dt: central differences and the cumulative integral agree.

    ``rtol`` is relative to ``max|derivative|``; with ``kinks`` the O(dt) error of central
    differences where the derivative of ``derivative`` jumps (a quintic's join) is allowed.
    """
    value = np.asarray(value, dtype=float)
    derivative = np.asarray(derivative, dtype=float)
    scale = float(np.abs(derivative).max())
    numeric = np.gradient(value, dt, axis=0)
    error = float(np.abs(numeric - derivative)[EDGE:-EDGE].max())
    tolerance = rtol * scale + 1e-12 * (1.0 + np.abs(value).max()) / dt
    if kinks:
        tolerance += 0.5 * dt * float(np.abs(np.gradient(derivative, dt, axis=0)).max())
    assert error <= tolerance, f"{name}: |numerical - analytic| = {error:.3e} > {tolerance:.3e} (scale {scale:.3e})"
    if integral_rtol is not None:
        integral = cumulative_trapezoid(derivative, dx=dt, axis=0, initial=0.0)
        span = float(np.abs(value - value[0]).max())
        ierror = float(np.abs(integral - (value - value[0])).max())
        itolerance = integral_rtol * max(span, scale * dt) + 1e-12 * (1.0 + np.abs(value).max())
        assert ierror <= itolerance, f"{name}: |∫derivative - Δvalue| = {ierror:.3e} > {itolerance:.3e}"
