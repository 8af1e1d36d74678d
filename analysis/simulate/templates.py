"""Motion templates fitted to real human kinematics: truncated Fourier series per coordinate.

The templates are small committed tables in ``analysis/simulate/templates/`` (one CSV per
template plus ``provenance.json``), fitted by :mod:`analysis.simulate.fitting.fit_templates` to
OpenSim inverse-kinematics results of one subject (keenon/nimblephysics @ c405b05,
``data/grf/Subject4/``, BSD-2-Clause).  This module reads only those committed files.

Coordinates carry OpenSim names and OpenSim sign meanings (see :mod:`analysis.simulate.body`):
angles in radians, ``pelvis_tx`` forward, ``pelvis_ty`` up, ``pelvis_tz`` right, in metres.
The heading has been removed (the subject faces and walks along +X) and the horizontal
pelvis position is relative (see ``provenance.json``); ``pelvis_ty`` is the absolute
pelvis height of the source subject.

A motion template describes one cycle as a function of the phase ``φ`` (cycles)::

    q(φ) = a0 + Σ_{k=1..H} [a_k cos(2π k φ) + b_k sin(2π k φ)] + drift · φ

The Fourier part is periodic, so evaluating at ``φ`` beyond ``[0, 1)`` repeats the cycle
while the drift accumulates (e.g. the stride length of ``pelvis_tx`` in gait).

Templates
---------
``sit_to_stand``
    Seated rest → stand up → standing → sit down → seated rest (φ = 0 and 1 are seated).
``gait``, ``gait_trunk_sway``
    One stride starting at right heel strike (φ = 0), progressing along +X.
``squat``
    Standing → squat → standing.
``quiet_stance`` (a :class:`PostureTemplate`)
    Mean posture and sway statistics of quiet standing.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from importlib import resources
from types import MappingProxyType

import numpy as np
from scipy.special import ndtr, ndtri

from analysis import checks

#: Translational coordinates (metres); every other coordinate is an angle in radians.
TRANSLATIONS: tuple[str, ...] = ("pelvis_tx", "pelvis_ty", "pelvis_tz")

_PACKAGE = "analysis.simulate"
_FOLDER = "templates"
_PROVENANCE = "provenance.json"


def coordinate_unit(coordinate: str) -> str:
    """``"m"`` for the pelvis translations, ``"rad"`` for every other coordinate."""
    return "m" if coordinate in TRANSLATIONS else "rad"


def fourier_terms(harmonics: int) -> tuple[str, ...]:
    """Names of the coefficient columns: ``a0, a1..aH, b1..bH``."""
    return ("a0",) + tuple(f"a{k}" for k in range(1, harmonics + 1)) + tuple(
        f"b{k}" for k in range(1, harmonics + 1)
    )


def fourier_series(coefficients, phase, derivative: int = 0) -> np.ndarray:
    """Evaluate truncated Fourier series (or a derivative w.r.t. phase) analytically.

    Parameters
    ----------
    coefficients
        (n, 2H+1) rows ``a0, a1..aH, b1..bH``.
    phase
        Phase in cycles, any shape.
    derivative
        Order of the derivative with respect to phase, ``>= 0``.

    Returns
    -------
    numpy.ndarray
        ``phase.shape + (n,)``.
    """
    if derivative < 0 or int(derivative) != derivative:
        raise ValueError(f"derivative must be a non-negative integer, got {derivative}")
    derivative = int(derivative)
    c = np.atleast_2d(np.asarray(coefficients, dtype=float))
    h = (c.shape[1] - 1) // 2
    if c.shape[1] != 2 * h + 1:
        raise ValueError(f"expected 2H+1 coefficient columns, got {c.shape[1]}")
    phi = np.asarray(phase, dtype=float)
    omega = 2.0 * np.pi * np.arange(1, h + 1)
    arg = phi[..., None] * omega + derivative * np.pi / 2.0  # d^n cos(x) = cos(x + nπ/2)
    gain = omega**derivative
    cos, sin = np.cos(arg) * gain, np.sin(arg) * gain
    out = cos @ c[:, 1 : h + 1].T + sin @ c[:, h + 1 :].T
    if derivative == 0:
        out = out + c[:, 0]
    return out


@dataclass(frozen=True, eq=False)
class MotionTemplate:
    """One cycle of a movement as truncated Fourier series per coordinate.

    Attributes
    ----------
    name
        Template name, e.g. ``"gait"``.
    coordinates
        OpenSim coordinate names, the row order of ``mean`` and ``sd``.
    harmonics
        Number of harmonics ``H``.
    mean
        (n_coords, 2H+1) mean coefficients over the source cycles, columns
        ``a0, a1..aH, b1..bH``, in the coordinate's unit (rad or m).
    sd
        Same shape: between-cycle standard deviation of each coefficient.
    drift_per_cycle
        (n_coords,) secular change per cycle (stride length for ``pelvis_tx`` in gait,
        m), 0 elsewhere.
    cycle_duration_s, cycle_duration_sd_s
        Mean and between-cycle SD of the cycle duration.
    drift_per_cycle_sd
        (n_coords,) between-cycle SD of the drift (zeros when not given).
    events
        Phase (cycles, in [0, 1)) of named events in the mean cycle, e.g. ``seat_off``
        or ``left_heel_strike``.
    n_cycles
        Number of source cycles the mean and SD come from.
    """

    name: str
    coordinates: tuple[str, ...]
    harmonics: int
    mean: np.ndarray
    sd: np.ndarray
    drift_per_cycle: np.ndarray
    cycle_duration_s: float
    cycle_duration_sd_s: float
    drift_per_cycle_sd: np.ndarray | None = None
    events: Mapping[str, float] = field(default_factory=dict)
    n_cycles: int = 1

    def __post_init__(self) -> None:
        coords = tuple(str(c) for c in self.coordinates)
        if len(set(coords)) != len(coords):
            raise ValueError("coordinates must be unique")
        if self.harmonics < 0 or int(self.harmonics) != self.harmonics:
            raise ValueError(f"harmonics must be a non-negative integer, got {self.harmonics}")
        n, width = len(coords), 2 * int(self.harmonics) + 1
        object.__setattr__(self, "coordinates", coords)
        object.__setattr__(self, "harmonics", int(self.harmonics))
        object.__setattr__(self, "mean", checks.fixed_shape(self.mean, "mean", (n, width)))
        object.__setattr__(self, "sd", checks.fixed_shape(self.sd, "sd", (n, width)))
        object.__setattr__(self, "drift_per_cycle", checks.fixed_shape(self.drift_per_cycle, "drift_per_cycle", (n,)))
        drift_sd = np.zeros(n) if self.drift_per_cycle_sd is None else self.drift_per_cycle_sd
        object.__setattr__(self, "drift_per_cycle_sd", checks.fixed_shape(drift_sd, "drift_per_cycle_sd", (n,)))
        if np.any(self.sd < 0) or np.any(self.drift_per_cycle_sd < 0):
            raise ValueError("standard deviations must be non-negative")
        if not self.cycle_duration_s > 0:
            raise ValueError(f"cycle_duration_s must be positive, got {self.cycle_duration_s}")
        if not self.cycle_duration_sd_s >= 0:
            raise ValueError(f"cycle_duration_sd_s must be non-negative, got {self.cycle_duration_sd_s}")
        object.__setattr__(self, "cycle_duration_s", float(self.cycle_duration_s))
        object.__setattr__(self, "cycle_duration_sd_s", float(self.cycle_duration_sd_s))
        events = dict(sorted((str(k), float(v)) for k, v in self.events.items()))
        object.__setattr__(self, "events", MappingProxyType(events))

    def index(self, coordinate: str) -> int:
        """Row of ``coordinate`` in ``mean`` and ``sd`` (``KeyError`` if absent)."""
        try:
            return self.coordinates.index(coordinate)
        except ValueError:
            raise KeyError(f"{coordinate!r} is not a coordinate of template {self.name!r}") from None

    def evaluate(self, phase, derivative: int = 0) -> dict[str, np.ndarray]:
        """Coordinates (or their derivatives with respect to phase) at ``phase``.

        The derivatives are analytic (term by term of the Fourier series; the drift term
        contributes ``drift`` to the first derivative and nothing beyond).  They are with
        respect to phase in cycles: time derivatives are the caller's job by the chain
        rule, ``dq/dt = dq/dφ · dφ/dt`` and ``d²q/dt² = d²q/dφ² (dφ/dt)² + dq/dφ d²φ/dt²``
        (for a constant cadence ``dφ/dt = 1 / cycle_duration_s``).

        Parameters
        ----------
        phase
            Phase in cycles, any shape; values outside ``[0, 1)`` repeat the cycle and
            accumulate the drift.
        derivative
            0 (value), 1 (per cycle) or 2 (per cycle²); higher orders also work.

        Returns
        -------
        dict
            ``{coordinate: array of phase's shape}``, in rad or m (per cycle^derivative).
        """
        phi = np.asarray(phase, dtype=float)
        values = fourier_series(self.mean, phi, derivative)
        if derivative == 0:
            values = values + phi[..., None] * self.drift_per_cycle
        elif derivative == 1:
            values = values + self.drift_per_cycle
        return {name: values[..., i] for i, name in enumerate(self.coordinates)}

    def function(self, coordinate: str) -> Callable[[np.ndarray, int], np.ndarray]:
        """``f(phase, derivative)`` for one coordinate (the form ``trajectory.compose`` takes)."""
        i = self.index(coordinate)
        row = self.mean[i : i + 1]
        drift = float(self.drift_per_cycle[i])

        def f(phase, derivative: int = 0) -> np.ndarray:
            phi = np.asarray(phase, dtype=float)
            value = fourier_series(row, phi, derivative)[..., 0]
            if derivative == 0:
                return value + drift * phi
            if derivative == 1:
                return value + drift
            return value

        return f

    def sample(self, rng: np.random.Generator, *, spread_scale: float = 1.0) -> MotionTemplate:
        """One cycle drawn from the between-cycle spread of the source cycles.

        Every coefficient is drawn independently as ``mean + spread_scale · sd · N(0, 1)``
        (correlations between coefficients and coordinates are not modelled; by Parseval the
        expected mean-square deviation from the mean cycle still matches the source
        cycles'), then the
        drift likewise, then the cycle duration from a normal with mean
        ``cycle_duration_s`` and SD ``spread_scale · cycle_duration_sd_s`` truncated to
        positive values (by inverse-CDF sampling, one uniform draw).

        Parameters
        ----------
        rng
            The only source of randomness.
        spread_scale
            Multiplies every SD; 0 returns the mean cycle.

        Returns
        -------
        MotionTemplate
            The drawn cycle as ``mean`` (and ``drift_per_cycle``, ``cycle_duration_s``);
            the spread fields are carried over unchanged, so it can be sampled again
            (e.g. subject level, then cycle level with a smaller ``spread_scale``).
        """
        if not spread_scale >= 0:
            raise ValueError(f"spread_scale must be non-negative, got {spread_scale}")
        coefficients = self.mean + spread_scale * self.sd * rng.standard_normal(self.mean.shape)
        drift = self.drift_per_cycle + spread_scale * self.drift_per_cycle_sd * rng.standard_normal(
            self.drift_per_cycle.shape
        )
        u = rng.uniform()
        sigma = spread_scale * self.cycle_duration_sd_s
        duration = self.cycle_duration_s
        if sigma > 0:
            lower = ndtr(-duration / sigma)  # P(duration <= 0) under the untruncated normal
            duration = float(duration + sigma * ndtri(lower + u * (1.0 - lower)))
            duration = max(duration, np.finfo(float).tiny)
        return replace(self, mean=coefficients, drift_per_cycle=drift, cycle_duration_s=duration)

    def scaled(self, coordinate_gains: Mapping[str, float]) -> MotionTemplate:
        """Scale the oscillating part (``a_k``, ``b_k``, k ≥ 1, and their SDs) of some coordinates.

        ``a0`` (the cycle mean) and the drift are kept, so a gain changes the amplitude of
        the movement about its mean.  Unknown coordinates raise ``KeyError``.
        """
        mean, sd = self.mean.copy(), self.sd.copy()
        for coordinate, gain in coordinate_gains.items():
            i = self.index(coordinate)
            mean[i, 1:] *= float(gain)
            sd[i, 1:] *= abs(float(gain))
        return replace(self, mean=mean, sd=sd)


@dataclass(frozen=True, eq=False)
class PostureTemplate:
    """A static posture with sway statistics (quiet standing).

    Attributes
    ----------
    name
        Template name.
    coordinates
        OpenSim coordinate names.
    mean
        (n,) mean value of each coordinate (rad or m; heading and horizontal position
        removed, so ``pelvis_rotation``, ``pelvis_tx`` and ``pelvis_tz`` are 0).
    sd
        (n,) SD of the sway about the mean over the recording.
    sway_frequency_hz
        (n,) dominant frequency of the sway (periodogram peak; coarse, see provenance).
    sway_mean_frequency_hz
        (n,) power-weighted mean frequency of the sway.
    duration_s
        Length of the source recording.
    """

    name: str
    coordinates: tuple[str, ...]
    mean: np.ndarray
    sd: np.ndarray
    sway_frequency_hz: np.ndarray
    sway_mean_frequency_hz: np.ndarray
    duration_s: float

    def __post_init__(self) -> None:
        coords = tuple(str(c) for c in self.coordinates)
        n = len(coords)
        object.__setattr__(self, "coordinates", coords)
        for name in ("mean", "sd", "sway_frequency_hz", "sway_mean_frequency_hz"):
            object.__setattr__(self, name, checks.fixed_shape(getattr(self, name), name, (n,)))
        object.__setattr__(self, "duration_s", float(self.duration_s))

    def as_dict(self) -> dict[str, float]:
        """``{coordinate: mean value}``."""
        return {c: float(v) for c, v in zip(self.coordinates, self.mean)}


def _read_text(filename: str) -> str:
    return resources.files(_PACKAGE).joinpath(_FOLDER, filename).read_text(encoding="utf-8")


def _provenance() -> dict:
    return json.loads(_read_text(_PROVENANCE))


def _template_entry(name: str, kind: str) -> dict:
    templates = _provenance()["templates"]
    if name not in templates or templates[name]["kind"] != kind:
        names = sorted(k for k, v in templates.items() if v["kind"] == kind)
        raise KeyError(f"no {kind} template {name!r}; available: {', '.join(names)}")
    return templates[name]


def available_templates() -> tuple[str, ...]:
    """Names of the committed motion templates (for :func:`load_template`), sorted."""
    return tuple(sorted(k for k, v in _provenance()["templates"].items() if v["kind"] == "motion"))


def available_postures() -> tuple[str, ...]:
    """Names of the committed posture templates (for :func:`load_posture`), sorted."""
    return tuple(sorted(k for k, v in _provenance()["templates"].items() if v["kind"] == "posture"))


def load_template(name: str) -> MotionTemplate:
    """Load a committed motion template (see :func:`available_templates`)."""
    entry = _template_entry(name, "motion")
    harmonics = int(entry["harmonics"])
    terms = fourier_terms(harmonics)
    column = {term: j for j, term in enumerate(terms)}
    rows = list(csv.DictReader(io.StringIO(_read_text(entry["file"]))))
    coordinates = tuple(dict.fromkeys(row["coordinate"] for row in rows))
    n = len(coordinates)
    mean, sd = np.full((n, len(terms)), np.nan), np.full((n, len(terms)), np.nan)
    drift, drift_sd = np.zeros(n), np.zeros(n)
    for row in rows:
        i = coordinates.index(row["coordinate"])
        if row["term"] == "drift_per_cycle":
            drift[i], drift_sd[i] = float(row["mean"]), float(row["sd"])
        else:
            j = column[row["term"]]
            mean[i, j], sd[i, j] = float(row["mean"]), float(row["sd"])
    if np.isnan(mean).any() or np.isnan(sd).any():
        raise ValueError(f"template file {entry['file']} lacks coefficients")
    duration = entry["cycle_duration_s"]
    return MotionTemplate(
        name=name,
        coordinates=coordinates,
        harmonics=harmonics,
        mean=mean,
        sd=sd,
        drift_per_cycle=drift,
        cycle_duration_s=duration["mean"],
        cycle_duration_sd_s=duration["sd"],
        drift_per_cycle_sd=drift_sd,
        events=entry.get("events_phase", {}),
        n_cycles=int(entry["n_cycles"]),
    )


def load_posture(name: str = "quiet_stance") -> PostureTemplate:
    """Load a committed posture template (see :func:`available_postures`)."""
    entry = _template_entry(name, "posture")
    rows = list(csv.DictReader(io.StringIO(_read_text(entry["file"]))))

    def column(key: str) -> np.ndarray:
        return np.array([float(row[key]) for row in rows])

    return PostureTemplate(
        name=name,
        coordinates=tuple(row["coordinate"] for row in rows),
        mean=column("mean"),
        sd=column("sd"),
        sway_frequency_hz=column("dominant_frequency_hz"),
        sway_mean_frequency_hz=column("mean_frequency_hz"),
        duration_s=entry["duration_s"],
    )
