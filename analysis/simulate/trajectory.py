"""Smooth time functions carried with their exact first and second derivatives.

A :class:`Signal` holds ``value``, ``rate`` (d/dt) and ``accel`` (d²/dt²) sampled on a
time grid.  Sums, products (product rule), compositions with a time warp (chain rule)
and the primitives below keep the derivatives exact, so the simulated gyroscope and
accelerometer are consistent with the simulated motion without numerical
differentiation.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Signal:
    """A scalar function of time with its first two time derivatives, sampled.

    Attributes
    ----------
    value, rate, accel
        (N,) arrays: ``f(t)``, ``f'(t)``, ``f''(t)`` (units of f, per s, per s²).
    """

    value: np.ndarray
    rate: np.ndarray
    accel: np.ndarray

    @classmethod
    def constant(cls, value: float, n: int) -> Signal:
        """A signal that does not change: ``value`` at every sample, zero rate and acceleration.

        Parameters
        ----------
        value : float
            The constant, in the signal's units.
        n : int
            Number of samples.

        Returns
        -------
        Signal
            (n,) arrays.
        """
        return cls(np.full(n, float(value)), np.zeros(n), np.zeros(n))

    def __add__(self, other):
        if isinstance(other, Signal):
            return Signal(self.value + other.value, self.rate + other.rate, self.accel + other.accel)
        return Signal(self.value + other, self.rate, self.accel)

    __radd__ = __add__

    def __neg__(self) -> Signal:
        return Signal(-self.value, -self.rate, -self.accel)

    def __sub__(self, other):
        return self + (-other)

    def __rsub__(self, other):
        return (-self) + other

    def __mul__(self, other):
        if isinstance(other, Signal):  # product rule
            return Signal(
                self.value * other.value,
                self.rate * other.value + self.value * other.rate,
                self.accel * other.value + 2.0 * self.rate * other.rate + self.value * other.accel,
            )
        return Signal(self.value * other, self.rate * other, self.accel * other)

    __rmul__ = __mul__

    def as_tuple(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(value, rate, accel)``.

        The form :meth:`analysis.simulate.body.CoordinateTrajectories.from_dict` takes.
        """
        return self.value, self.rate, self.accel


def compose(function: Callable[[np.ndarray, int], np.ndarray], warp: Signal) -> Signal:
    """``f(φ(t))`` by the chain rule, for ``f`` given with derivatives w.r.t. its argument.

    Parameters
    ----------
    function
        ``function(phi, derivative)`` returning ``f``, ``f'`` or ``f''`` at ``phi``.
    warp
        ``φ(t)`` with its time derivatives.
    """
    f0 = function(warp.value, 0)
    f1 = function(warp.value, 1)
    f2 = function(warp.value, 2)
    return Signal(f0, f1 * warp.rate, f2 * warp.rate**2 + f1 * warp.accel)


def _smoothstep_poly(u: np.ndarray, derivative: int) -> np.ndarray:
    """Quintic smoothstep ``10u³ - 15u⁴ + 6u⁵`` on [0, 1], clamped outside."""
    inside = (u > 0.0) & (u < 1.0)
    uc = np.clip(u, 0.0, 1.0)
    if derivative == 0:
        return uc**3 * (10.0 - 15.0 * uc + 6.0 * uc**2)
    if derivative == 1:
        return np.where(inside, 30.0 * uc**2 * (1.0 - uc) ** 2, 0.0)
    return np.where(inside, 60.0 * uc * (1.0 - uc) * (1.0 - 2.0 * uc), 0.0)


def smoothstep(time_s: np.ndarray, start_s: float, duration_s: float) -> Signal:
    """0 before ``start_s``, 1 after ``start_s + duration_s``, a quintic ramp between.

    The ramp has zero rate and acceleration at both ends (C² joins).
    """
    if duration_s <= 0:
        raise ValueError(f"duration_s must be positive, got {duration_s}")
    u = (np.asarray(time_s, dtype=float) - start_s) / duration_s
    return Signal(
        _smoothstep_poly(u, 0),
        _smoothstep_poly(u, 1) / duration_s,
        _smoothstep_poly(u, 2) / duration_s**2,
    )


def phase_warp(time_s: np.ndarray, start_s: float, duration_s: float) -> Signal:
    """A phase running 0 → 1 over ``[start_s, start_s + duration_s]`` with zero rate at the ends.

    Feeding a rest-to-rest motion template through it starts and ends the motion from rest
    with continuous acceleration.
    """
    return smoothstep(time_s, start_s, duration_s)


def linear_phase(time_s: np.ndarray, start_s: float, period_s: float) -> Signal:
    """A phase growing at a constant ``1 / period_s`` cycles per second from ``start_s``."""
    t = np.asarray(time_s, dtype=float)
    return Signal((t - start_s) / period_s, np.full(t.shape, 1.0 / period_s), np.zeros(t.shape))


def pulse(time_s: np.ndarray, start_s: float, rise_s: float, hold_s: float, fall_s: float) -> Signal:
    """0 → 1 (quintic over ``rise_s``), hold for ``hold_s``, 1 → 0 (quintic over ``fall_s``)."""
    up = smoothstep(time_s, start_s, rise_s)
    down = smoothstep(time_s, start_s + rise_s + hold_s, fall_s)
    return up - down


def sum_of_sines(time_s: np.ndarray, amplitudes, frequencies_hz, phases_rad) -> Signal:
    """``Σ A_k sin(2π f_k t + φ_k)`` with exact derivatives (postural sway, tremor)."""
    t = np.asarray(time_s, dtype=float)[:, None]
    a = np.asarray(amplitudes, dtype=float)[None, :]
    w = 2.0 * np.pi * np.asarray(frequencies_hz, dtype=float)[None, :]
    arg = w * t + np.asarray(phases_rad, dtype=float)[None, :]
    return Signal(
        (a * np.sin(arg)).sum(axis=1),
        (a * w * np.cos(arg)).sum(axis=1),
        (-a * w**2 * np.sin(arg)).sum(axis=1),
    )
