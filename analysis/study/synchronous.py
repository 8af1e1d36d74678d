"""Synchronous sensors of one recording: bouts found where they are found best, used by all.

The sensors of one set of one recording (``sensors.csv`` column ``set``: one device system, one
clock; two sets may be offset in time, as the paper's two systems) share a clock, so what one
sensor shows about the activity holds for all of them. Found on each sensor alone
(:func:`analysis.method.auto.find_candidates`), small-lab walking defeats the finder: the trunk
sways before the feet move, so a trunk sensor may show no 2 s of stillness although the subject
stands; and between the turns of a short walkway no 3 s of straight walking is left on any
sensor (the OpenSense example: only about 1.5 strides between its 180 deg turns).
:func:`synchronous_candidates` therefore finds, per recording (rules documented once here; the
sensors' segments come from the study's ``sensors.csv``):

1. **Quiet stance.**  Each sensor's own quiet bouts.  Only a sensor with no quiet bout in
   *any* recording of the subject borrows (last resort, :func:`borrow_quiet_stance`) those of
   the sensor of the recording with the longest total quiet time (the subject stood then);
   its vertical is still estimated from its own samples in those windows, and a note says
   so.  Not earlier: a foot is still while the trunk bows, so borrowing for every recording
   without a quiet bout of its own moved the simulated head and chest verticals (median
   error to the truth 1.5 -> 3.7 deg in free-living mode).
2. **Turn reference.**  The first sensor on a segment of :data:`TURN_REFERENCE_SEGMENTS`
   (pelvis first): the heading of the trunk is not corrupted by the coning of swinging
   limbs (:mod:`analysis.method.bouts`).
3. **Stride reference.**  The first sensor on a segment of :data:`STRIDE_REFERENCE_SEGMENTS`
   (shank first: one clear angular-rate peak per stride).  Its walking activity (every
   bout the finder calls walking, turn or rejected walking, merged where less than twice
   :data:`analysis.method.bouts.TURN_MARGIN_S` apart, the margin the finder cuts off a turn,
   and kept where it holds a walking bout or a turn: "rejected" periodic pieces alone are leg
   swings or bows, measured on the simulated T3-T5) is cut into strides
   (:func:`analysis.method.bouts.split_strides`); a stride is **straight** when
   the turn reference's heading changes by at most
   :data:`analysis.method.bouts.WALK_MAX_HEADING_CHANGE_DEG` over it (the finder's rule for
   straight walking; measured over a window of the median stride duration centred on the
   stride).
4. With both references, every sensor's strides are the straight strides of step 3
   (``strides`` of :func:`~analysis.method.auto.find_candidates`), and its own walking bouts
   are left out (they would count the same strides twice); its quiet bouts, transitions and
   excluded bouts stay its own.  Without one of the references the sensors are treated
   alone (only rule 1 applies).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from analysis.errors import InputError
from analysis.method import bouts as bt
from analysis.method.auto import QUIET_VERTICAL_ESTIMATOR, Candidates, find_candidates
from analysis.method.calibration import estimate_vertical

__all__ = [
    "STRIDE_REFERENCE_SEGMENTS",
    "TURN_REFERENCE_SEGMENTS",
    "SynchronousStrides",
    "borrow_quiet_stance",
    "references",
    "synchronous_candidates",
    "synchronous_strides",
]

#: Segments whose sensor measures the turns of a recording, in order of preference.
TURN_REFERENCE_SEGMENTS: tuple[str, ...] = ("waist", "lower_back", "chest", "head")
#: Segments whose sensor cuts the strides of a recording, in order of preference.
STRIDE_REFERENCE_SEGMENTS: tuple[str, ...] = ("shank", "foot", "thigh")
#: Bout kinds that make up the walking activity of the stride reference (rule 3).
_WALKING_KINDS = ("walking", "turn", "rejected")


@dataclass(frozen=True)
class SynchronousStrides:
    """The strides of one recording cut on the stride reference and judged on the turn reference.

    Attributes
    ----------
    windows
        ``(start, stop)`` sample windows of the straight strides.
    table
        Every stride cut: ``start``, ``stop``, ``start_s``, ``stop_s``, ``heading_change_deg``
        (of the turn reference over the stride), ``kept``.
    turn_reference, stride_reference
        The sensor ids used.
    """

    windows: tuple
    table: pd.DataFrame
    turn_reference: str
    stride_reference: str


def references(segments: Mapping[str, str]) -> tuple[str | None, str | None]:
    """The turn and stride references of one set (rules 2 and 3).

    Parameters
    ----------
    segments
        Sensor id -> segment.

    Returns
    -------
    tuple
        ``(turn_reference, stride_reference)`` sensor ids, ``None`` where no sensor qualifies.
    """
    return _first(segments, TURN_REFERENCE_SEGMENTS), _first(segments, STRIDE_REFERENCE_SEGMENTS)


def _first(segments: Mapping[str, str], wanted: tuple[str, ...]) -> str | None:
    for segment in wanted:
        for sensor_id, own in segments.items():
            if own == segment:
                return sensor_id
    return None


def _activity_spans(found: list[bt.Bout], sampling_rate_hz: float) -> list[tuple[int, int]]:
    """Merged ``[start, stop)`` spans of the walking-like bouts that hold walking or a turn (rule 3).

    The finder cuts :data:`analysis.method.bouts.TURN_MARGIN_S` off each side of a turn, so
    bouts less than twice that apart are one activity.  A span of "rejected" pieces alone
    (periodic motion that is not walking: leg swings, bows) is not walking.
    """
    gap = int(round(2.0 * bt.TURN_MARGIN_S * sampling_rate_hz))
    spans = sorted((b.start, b.stop) for b in found
                   if b.kind in _WALKING_KINDS and (b.kind != "rejected" or b.figures.get("candidate") == "walking"))
    anchors = [(b.start, b.stop) for b in found if b.kind in ("walking", "turn")]
    merged: list[list[int]] = []
    for start, stop in spans:  # loop over bouts (a few per recording)
        if merged and start <= merged[-1][1] + gap:
            merged[-1][1] = max(merged[-1][1], stop)
        else:
            merged.append([start, stop])
    return [(a, b) for a, b in merged if any(a <= s0 and e0 <= b for s0, e0 in anchors)]


def synchronous_strides(acc: Mapping, gyr: Mapping, sampling_rate_hz: float, *, turn_reference: str,
                        stride_reference: str, bouts: list[bt.Bout] | None = None) -> SynchronousStrides:
    """Rule 3: strides cut on ``stride_reference``, kept where ``turn_reference`` walks straight.

    Parameters
    ----------
    acc, gyr
        Sensor id -> (N, 3) specific force (m/s^2) and angular velocity (rad/s) of one recording.
    sampling_rate_hz
        Of the recording.
    turn_reference, stride_reference
        Sensor ids.
    bouts
        The bouts already found on the stride reference (default: found here).

    Returns
    -------
    SynchronousStrides
        The straight strides and the table of every stride.
    """
    fs = float(sampling_rate_hz)
    for sensor_id in (turn_reference, stride_reference):
        if sensor_id not in acc or sensor_id not in gyr:
            raise InputError(f"reference sensor {sensor_id!r} is not in the recording")
    s_acc, s_gyr = np.asarray(acc[stride_reference]), np.asarray(gyr[stride_reference])
    found = bt.find_bouts(s_acc, s_gyr, fs) if bouts is None else list(bouts)
    strides = []
    for start, stop in _activity_spans(found, fs):  # loop over activity spans
        span = bt.Bout("walking", start, stop, start / fs, stop / fs, {}, "walking activity of the stride reference")
        try:
            strides += bt.split_strides(s_acc, s_gyr, fs, span)
        except InputError:
            continue  # no stride period in this span
    columns = ["start", "stop", "start_s", "stop_s", "heading_change_deg", "kept"]
    if not strides:
        return SynchronousStrides((), pd.DataFrame(columns=columns), turn_reference, stride_reference)
    starts = np.array([s.start for s in strides])
    stops = np.array([s.stop for s in strides])
    window_s = float(np.median(stops - starts)) / fs
    change = bt.heading_change(np.asarray(acc[turn_reference]), np.asarray(gyr[turn_reference]), fs,
                               window_s=window_s, smoothing_s=1.0 / fs)[(starts + stops) // 2]
    kept = np.abs(change) <= bt.WALK_MAX_HEADING_CHANGE_DEG
    table = pd.DataFrame({"start": starts, "stop": stops, "start_s": starts / fs, "stop_s": stops / fs,
                          "heading_change_deg": change, "kept": kept}, columns=columns)
    windows = tuple((int(a), int(b)) for a, b, k in zip(starts, stops, kept) if k)
    return SynchronousStrides(windows, table, turn_reference, stride_reference)


def synchronous_candidates(acc: Mapping, gyr: Mapping, sampling_rate_hz: float, segments: Mapping[str, str], *,
                           recording: str = "recording", transitions: bool = True,
                           quiet_window_s: float = bt.QUIET_WINDOW_S,
                           ) -> tuple[dict[str, Candidates], dict[str, tuple], SynchronousStrides | None]:
    """The candidates of every sensor of one recording, with the module's rules 1-4.

    Parameters
    ----------
    acc, gyr
        Sensor id -> (N, 3) specific force (m/s^2) and angular velocity (rad/s), one clock.
    sampling_rate_hz
        Of the recording.
    segments
        Sensor id -> segment (``sensors.csv``); the sensors to treat.
    recording
        Label of the recording in the units tables.
    transitions
        Look for sit-to-stand transitions (:func:`analysis.method.bouts.find_bouts`).
    quiet_window_s
        Shortest quiet-stance window, s (:func:`analysis.method.bouts.find_bouts`).

    Returns
    -------
    candidates : dict
        Sensor id -> :class:`~analysis.method.auto.Candidates` (its own quiet bouts).
    lent : dict
        Sensor id -> the quiet ``(bout, samples)`` the recording's stillest sensor lends it
        (for :func:`borrow_quiet_stance`; empty when no sensor is still).
    strides : SynchronousStrides or None
        The strides of rule 3, or ``None`` without both references.
    """
    fs = float(sampling_rate_hz)
    sensor_ids = list(segments)
    own = {s: bt.find_bouts(np.asarray(acc[s]), np.asarray(gyr[s]), fs, transitions=transitions,
                            quiet_window_s=quiet_window_s) for s in sensor_ids}  # loop over sensors
    quiet = {s: [b for b in own[s] if b.kind == "quiet_stance"] for s in sensor_ids}
    quiet_time = {s: sum(b.n_samples for b in quiet[s]) for s in sensor_ids}
    lender = max(sensor_ids, key=lambda s: quiet_time[s]) if sensor_ids else None
    turn_ref, stride_ref = references(segments)
    shared = None
    if turn_ref is not None and stride_ref is not None:
        shared = synchronous_strides(acc, gyr, fs, turn_reference=turn_ref, stride_reference=stride_ref,
                                     bouts=own[stride_ref])
    result = {}
    for s in sensor_ids:  # loop over sensors
        found = own[s]
        windows = None
        if shared is not None:
            found = [b for b in found if b.kind != "walking"]
            windows = shared.windows
        result[s] = find_candidates(acc[s], gyr[s], fs, recording=recording, transitions=transitions,
                                    bouts=found, strides=windows)
    lent = {}
    if lender is not None and quiet_time[lender] > 0:
        lent = {s: tuple(_lend(bout, np.asarray(acc[s])) for bout in quiet[lender]) for s in sensor_ids if s != lender}
    return result, lent, shared


def _lend(bout: bt.Bout, acc: np.ndarray) -> tuple:
    """A quiet bout of another sensor with this sensor's samples and vertical figure."""
    samples = np.array(acc[bout.slice])
    vertical = estimate_vertical(samples, estimator=QUIET_VERTICAL_ESTIMATOR, min_samples=1)
    return replace(bout, figures={**bout.figures, "vertical": vertical},
                   rule=f"{bout.rule}; lent by a synchronous sensor"), samples


def borrow_quiet_stance(candidates: list[Candidates], lent: list[tuple]) -> list[Candidates]:
    """Rule 1's last resort: the quiet bouts lent by a synchronous sensor, if the sensor has none.

    Parameters
    ----------
    candidates
        One sensor's :class:`~analysis.method.auto.Candidates`, one per recording.
    lent
        Per recording, the ``(bout, samples)`` lent to this sensor (:func:`synchronous_candidates`;
        ``()`` when none).

    Returns
    -------
    list of Candidates
        ``candidates`` unchanged when any has a quiet bout of its own; else each with the lent
        quiet bouts.
    """
    if any(c.quiet for c in candidates):
        return list(candidates)
    return [replace(c, quiet=tuple(q)) if q else c for c, q in zip(candidates, lent)]
