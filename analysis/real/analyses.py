"""The method on the three example data sets: OpenSense (8 Xsens), gaitmap (feet + mocap), Mobilise-D (lower back).

Every ``analyse_*`` function returns tidy tables (and the bouts it used) for the real-data
notebook; :func:`summary` puts them in one table and :func:`bout_panels` selects what the
bout figure (:func:`analysis.study.figures.figure_bouts`) draws.  Rules used throughout,
stated once:

* Sensors of one recording are synchronous, so the bouts are found once per recording on a
  *reference* sensor (trunk or pelvis for turns and walking: its heading is not corrupted
  by the coning of swinging limbs, see :mod:`analysis.method.bouts`; a shank for quiet stance)
  and the same sample windows are used for every sensor.
* The vertical is the paper's coordinate-wise median over the quiet-stance window, unless
  an ``estimator`` is given.
* Each candidate bout is gated per sensor on the paper's requirements
  (:func:`analysis.method.bouts.gate`); the calibration uses the union of the accepted bouts
  (sum of their moments).  A sensor with no accepted bout is *refused*, with the reasons
  (:func:`calibrate_sensor`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.spatial.transform import Rotation

from analysis.frames import parse_axis
from analysis.method import bouts as bt
from analysis.method.calibration import (
    Calibration,
    CalibrationError,
    MotionMoments,
    calibrate_from_moments,
    estimate_vertical,
    reduce_repetition,
)
from analysis.method.rotations import angle_between
from analysis.paths import SHARED_DATASETS
from analysis.real.checks import (
    equivariance,
    heading_spread,
    split_half,
    vertical_agreement,
)
from analysis.real.gaitmap import GAITMAP_EXAMPLE_FILES, GAITMAP_FOLDER
from analysis.real.mobilised import MOBGAP_FOLDER
from analysis.real.opensense import OPENSENSE_FOLDER, global_up_in_sensor
from analysis.real.recording import RealRecording
from analysis.study.stats import summarise

__all__ = [
    "GAITMAP_QUIET_WINDOW_S",
    "SHORT_WALK_MIN_DURATION_S",
    "SHORT_WALK_MIN_STEPS",
    "SensorResult",
    "analyse_gaitmap",
    "analyse_mobgap",
    "analyse_opensense",
    "available",
    "bout_panels",
    "calibrate_sensor",
    "fixed_rotation",
    "gaitmap_per_stride_table",
    "mean_rotation",
    "quiet_window",
    "straight_between_turns",
    "summary",
    "walking_windows",
]

#: Straight-walking bouts in a small lab (walking back and forth): shorter than the
#: default :data:`analysis.method.bouts.WALK_MIN_DURATION_S`, stated where used.
SHORT_WALK_MIN_DURATION_S = 1.0
SHORT_WALK_MIN_STEPS = 2
#: The gaitmap example's only quiet stance lasts 1.8 s (at the end): a 1 s window.
GAITMAP_QUIET_WINDOW_S = 1.0

_TRANSITION_KINDS = ("sit_to_stand", "stand_to_sit", "transition")


def available(folder: str | Path = SHARED_DATASETS) -> bool:
    """True if the three example data sets are present under ``folder``.

    Parameters
    ----------
    folder
        The folder holding ``opensense_example``, ``gaitmap_example`` and
        ``mobgap_example`` (default :data:`analysis.paths.SHARED_DATASETS`).

    Returns
    -------
    bool
        At least one ``opensense_example/MT_*.txt``, the gaitmap IMU, motion capture and
        stride-event files (:data:`analysis.real.gaitmap.GAITMAP_EXAMPLE_FILES`), and at
        least one ``mobgap_example/*.csv``.
    """
    root = Path(folder)
    gaitmap = root / GAITMAP_FOLDER.name
    return bool(
        any((root / OPENSENSE_FOLDER.name).glob("MT_*.txt"))
        and all((gaitmap / name).is_file() for name in GAITMAP_EXAMPLE_FILES)
        and any((root / MOBGAP_FOLDER.name).glob("*.csv"))
    )


# --- rotations between frames ------------------------------------------------------------


def mean_rotation(matrices: np.ndarray) -> np.ndarray:
    """The chordal L2 mean of rotation matrices (:meth:`scipy.spatial.transform.Rotation.mean`).

    Parameters
    ----------
    matrices
        (N, 3, 3) rotation matrices (e.g. sensor-to-global orientations over a window).

    Returns
    -------
    numpy.ndarray
        (3, 3): the rotation minimising the sum of squared Frobenius distances to the
        inputs (the projection of their arithmetic mean onto SO(3)); it maps the same
        frames as the inputs.
    """
    return Rotation.from_matrix(np.asarray(matrices, dtype=float)).mean().as_matrix()


def fixed_rotation(raw: np.ndarray, rotated: np.ndarray) -> np.ndarray:
    """The rotation ``Q`` with ``rotated ≈ raw @ Q.T``, in the least-squares sense.

    Fitted by :meth:`scipy.spatial.transform.Rotation.align_vectors`.

    Parameters
    ----------
    raw, rotated
        (N, 3) the same vectors in two frames: row ``k`` of ``rotated`` is ``Q @ raw[k]``.

    Returns
    -------
    numpy.ndarray
        (3, 3) ``Q``, mapping the ``raw`` frame to the ``rotated`` frame.
    """
    rotation, _ = Rotation.align_vectors(np.asarray(rotated, dtype=float), np.asarray(raw, dtype=float))
    return rotation.as_matrix()


# --- one sensor: bouts, gating, calibration ------------------------------------------------


@dataclass
class SensorResult:
    """One sensor of a recording: its vertical, gated bouts and calibration, or why it was refused.

    Attributes
    ----------
    sensor_id, segment, side
        From the recording's sensor table.
    vertical
        ``i_z0`` from the quiet-stance window (``None`` if it could not be estimated).
    bouts
        The candidate bouts, gated (``accepted`` and ``reason`` set).
    calibration
        From the sum of the accepted bouts' moments, or ``None``.
    reason
        Why there is no calibration (empty if there is one).
    moments
        The accepted bouts' moments, in time order.
    """

    sensor_id: str
    segment: str
    side: str
    vertical: np.ndarray | None
    bouts: list = field(default_factory=list)
    calibration: Calibration | None = None
    reason: str = ""
    moments: list[MotionMoments] = field(default_factory=list)

    def row(self) -> dict:
        """One row of the per-sensor calibration table (quality figures when calibrated)."""
        accepted = [b for b in self.bouts if b.accepted]
        row = {"sensor_id": self.sensor_id, "segment": self.segment, "side": self.side,
               "bouts_candidate": len(self.bouts), "bouts_accepted": len(accepted),
               "calibrated": self.calibration is not None, "refused_because": self.reason}
        if self.calibration is not None:
            quality = self.calibration.quality()
            row.update({k: quality[k] for k in ("sagittal_fraction", "pitch_fraction", "range_of_motion_deg",
                                                 "planarity_ratio", "plane_agreement_deg", "sign_rule")})
        return row


def _arrays(recording: RealRecording, sensor_id: str):
    return np.array(recording.acc[sensor_id]), np.array(recording.gyr[sensor_id])


def _info(recording: RealRecording, sensor_id: str) -> pd.Series:
    return recording.sensors.set_index("sensor_id").loc[sensor_id]


def quiet_window(recording: RealRecording, reference_sensor: str, **kwargs) -> bt.Bout:
    """The longest quiet-stance window of the reference sensor (the first if equal).

    Parameters
    ----------
    recording, reference_sensor
        The recording and the sensor the window is found on.
    **kwargs
        Passed on to :func:`analysis.method.bouts.quiet_stance_windows` (e.g. ``window_s``).

    Returns
    -------
    analysis.method.bouts.Bout
        The window (sample indices valid for every sensor of the recording).

    Raises
    ------
    CalibrationError
        The sensor has no quiet-stance window.
    """
    acc, gyr = _arrays(recording, reference_sensor)
    windows = bt.quiet_stance_windows(acc, gyr, recording.sampling_rate_hz, order="time", **kwargs)
    if not windows:
        raise CalibrationError(f"{recording.name}: no quiet-stance window on {reference_sensor}")
    return max(windows, key=lambda b: (b.stop - b.start, -b.start))


def walking_windows(recording: RealRecording, reference_sensor: str, **kwargs) -> list[bt.Bout]:
    """Straight walking bouts and turns (rejected) on the reference sensor.

    Parameters
    ----------
    recording, reference_sensor
        The recording and the sensor the bouts are found on.
    **kwargs
        Passed on to :func:`analysis.method.bouts.walking_bouts` (e.g. ``min_duration_s``).

    Returns
    -------
    list of analysis.method.bouts.Bout
        Walking bouts (rejected ones included, with the reason) and turns, in time order.
    """
    acc, gyr = _arrays(recording, reference_sensor)
    return bt.walking_bouts(acc, gyr, recording.sampling_rate_hz, include_rejected=True, include_turns=True,
                            **kwargs)


def _straight(windows: Sequence[bt.Bout]) -> list[bt.Bout]:
    """The walking bouts not rejected by the walking detector (turns excluded)."""
    return [b for b in windows if b.kind == "walking" and b.accepted is not False]


def straight_between_turns(windows: Sequence[bt.Bout], quiet: bt.Bout, n_samples: int, sampling_rate_hz: float,
                           *, min_duration_s: float = SHORT_WALK_MIN_DURATION_S) -> list[bt.Bout]:
    """The stretches between detected turns (after the quiet window), as walking candidates.

    For recordings that walk back and forth over a few metres, where no straight part lasts
    the 3 s / 4 steps of :func:`analysis.method.bouts.walking_bouts`; the turns themselves are
    excluded, and each candidate is still gated on the paper's requirements per sensor.

    Parameters
    ----------
    windows
        Bouts of :func:`walking_windows` (only the turns are used).
    quiet
        The quiet-stance window; candidates start after it.
    n_samples, sampling_rate_hz
        Of the recording.
    min_duration_s
        Shortest stretch kept, s (:data:`SHORT_WALK_MIN_DURATION_S`).

    Returns
    -------
    list of analysis.method.bouts.Bout
        ``walking`` candidates (not yet gated), in time order.
    """
    turns = sorted((b for b in windows if b.kind == "turn"), key=lambda b: b.start)
    edges = [quiet.stop] + [x for b in turns for x in (b.start, b.stop)] + [n_samples]
    pieces = []
    for start, stop in zip(edges[0::2], edges[1::2]):
        start = max(start, quiet.stop)
        if stop - start >= min_duration_s * sampling_rate_hz:
            pieces.append(bt.Bout("walking", int(start), int(stop), start / sampling_rate_hz, stop / sampling_rate_hz,
                                  rule=f"between detected turns, after quiet stance, at least {min_duration_s:g} s "
                                       "(no 3 s straight walk in this recording)"))
    return pieces


def calibrate_sensor(recording: RealRecording, sensor_id: str, quiet: bt.Bout, candidates: Sequence[bt.Bout], *,
                     right_axis=None, sign_rule: str | None = None, plane_source: str = "acc",
                     estimator: str = "median") -> SensorResult:
    """Gate every candidate bout on one sensor and calibrate from the accepted ones.

    Parameters
    ----------
    recording, sensor_id
        The sensor.
    quiet
        The quiet-stance window (sample indices) of the vertical.
    candidates
        Candidate bouts (turns are skipped).
    right_axis, sign_rule, plane_source
        Of :func:`analysis.method.calibration.calibrate_from_moments`.
    estimator
        Of the vertical (:func:`analysis.method.calibration.estimate_vertical`).

    Returns
    -------
    SensorResult
        With the calibration, or the reason for refusing it (no vertical, no accepted
        bout with the bouts' reasons, or the calibration's error).
    """
    info = _info(recording, sensor_id)
    acc, gyr = _arrays(recording, sensor_id)
    result = SensorResult(sensor_id, info["segment"], info["side"], None)
    try:
        result.vertical = estimate_vertical(acc[quiet.slice], estimator=estimator)
    except CalibrationError as error:
        result.reason = f"vertical: {error}"
        return result
    fs = recording.sampling_rate_hz
    options = {"plane_source": plane_source}
    for bout in candidates:
        if bout.kind == "turn":
            continue
        gated = bt.gate(bout, acc, gyr, fs, result.vertical, right_axis=right_axis, **options)
        result.bouts.append(gated)
        if gated.accepted:
            result.moments.append(reduce_repetition(acc[bout.slice], gyr[bout.slice], sampling_rate_hz=fs))
    if not result.moments:
        reasons = sorted({b.reason for b in result.bouts if not b.accepted})
        result.reason = "no accepted bout: " + ("; ".join(reasons) if reasons else "no candidate bout")
        return result
    try:
        result.calibration = calibrate_from_moments(result.vertical, result.moments, right_axis=right_axis,
                                                    sign_rule=sign_rule, plane_source=plane_source)
    except CalibrationError as error:
        result.reason = str(error)
    return result


# --- OpenSense -----------------------------------------------------------------------------


def analyse_opensense(recording: RealRecording, *, rng: np.random.Generator, turn_reference: str | None = None,
                      quiet_reference: str | None = None) -> dict:
    """All OpenSense checks: vertical vs Xsens, calibration per sensor, headings, split-half, equivariance.

    Parameters
    ----------
    recording
        From :func:`analysis.real.opensense.read_opensense` (with orientations).
    rng
        For the random rotations of the equivariance check.
    turn_reference, quiet_reference
        Sensor ids the turns and walking / the quiet stance are found on (default the
        pelvis / the right shank).

    Returns
    -------
    dict
        ``quiet`` (the window), ``windows`` (turns and walking candidates), ``results``
        (sensor id -> :class:`SensorResult`), the tables ``vertical``, ``calibration``,
        ``headings``, ``split_half``, ``equivariance``, and ``turn_reference``,
        ``quiet_reference`` (sensor ids).
    """
    sensors = recording.sensors
    by_segment = sensors.set_index(["segment", "side"])["sensor_id"]
    turn_reference = turn_reference or by_segment.get(("waist", "none"))
    quiet_reference = quiet_reference or by_segment.get(("shank", "right"))
    quiet = quiet_window(recording, quiet_reference)
    windows = walking_windows(recording, turn_reference, min_duration_s=SHORT_WALK_MIN_DURATION_S,
                              min_steps=SHORT_WALK_MIN_STEPS)
    straight = _straight(windows)
    if not straight:
        straight = straight_between_turns(windows, quiet, recording.time_s.size, recording.sampling_rate_hz)
        windows = windows + straight
    hints = {row.sensor_id: parse_axis(row.right_axis) for row in sensors.itertuples(index=False)}
    results = {sensor_id: calibrate_sensor(recording, sensor_id, quiet, straight, right_axis=hints[sensor_id])
               for sensor_id in sensors["sensor_id"]}
    return {"quiet": quiet, "windows": windows, "results": results,
            "vertical": _vertical_vs_xsens(recording, results, quiet),
            "calibration": pd.DataFrame([r.row() for r in results.values()]),
            "headings": _headings(recording, results, quiet),
            "split_half": _split_halves(results, hints),
            "equivariance": _equivariance(recording, results, quiet, hints, rng),
            "turn_reference": turn_reference, "quiet_reference": quiet_reference}


def _vertical_vs_xsens(recording: RealRecording, results: dict, quiet: bt.Bout) -> pd.DataFrame:
    """The vertical against the Xsens orientation filter's (global z up -> down = -up)."""
    references = {sid: -global_up_in_sensor(np.asarray(recording.orientation[sid])[quiet.slice]).mean(axis=0)
                  for sid in results}
    verticals = {sid: r.vertical for sid, r in results.items() if r.vertical is not None}
    return vertical_agreement(verticals, references).merge(
        recording.sensors[["sensor_id", "segment", "side"]], on="sensor_id")


def _headings(recording: RealRecording, results: dict, quiet: bt.Bout) -> pd.DataFrame:
    """Forward axes in the global frame through the orientation at quiet stance (limbs only)."""
    forward = {sid: r.calibration.matrix[0] for sid, r in results.items()
               if r.calibration is not None and r.segment in ("thigh", "shank", "foot")}
    sensor_to_global = {sid: mean_rotation(np.asarray(recording.orientation[sid])[quiet.slice]) for sid in forward}
    return heading_spread(forward, sensor_to_global).merge(recording.sensors[["sensor_id", "segment", "side"]],
                                                           on="sensor_id")


def _split_halves(results: dict, hints: dict) -> pd.DataFrame:
    halves = []
    for sid, r in results.items():
        if r.calibration is not None and len(r.moments) >= 2:
            halves.append({"sensor_id": sid, "segment": r.segment, "side": r.side,
                           **split_half(r.vertical, r.moments, right_axis=hints[sid])})
    return pd.DataFrame(halves)


def _equivariance(recording: RealRecording, results: dict, quiet: bt.Bout, hints: dict,
                  rng: np.random.Generator) -> pd.DataFrame:
    """Mean and max deviation from equivariance per vertical estimator, over the calibrated sensors."""
    tables = []
    for sid, r in results.items():
        if r.calibration is not None:
            acc, _ = _arrays(recording, sid)
            table = equivariance(acc[quiet.slice], r.moments, right_axis=hints[sid], n_rotations=20, rng=rng)
            tables.append(table.assign(sensor_id=sid))
    if not tables:
        return pd.DataFrame()
    return pd.concat(tables).groupby(["estimator"])["angle_deg"].agg(["mean", "max"]).reset_index()


# --- gaitmap -------------------------------------------------------------------------------


def analyse_gaitmap(raw: RealRecording, rotated: RealRecording, mocap: pd.DataFrame, strides: pd.DataFrame) -> dict:
    """Feet: forward axis per stride against gaitmap's foot frame, toe-out from the mocap markers.

    Each foot is its own reference: quiet stance (:data:`GAITMAP_QUIET_WINDOW_S` windows;
    the recording starts walking at once, its only quiet stance, 1.8 s, is at the end) and
    straight walking found on the foot, gated with the documented right axis.

    Parameters
    ----------
    raw, rotated
        :func:`analysis.real.gaitmap.read_gaitmap` of the device frame and of the foot
        frame (the fixed rotation between them gives gaitmap's foot axis).
    mocap, strides
        :func:`~analysis.real.gaitmap.read_gaitmap_mocap`,
        :func:`~analysis.real.gaitmap.read_gaitmap_stride_events`.

    Returns
    -------
    dict
        ``feet`` (one row per foot), ``per_stride`` (one calibration per stride event),
        ``toe_out`` (mocap foot axis against the walking direction, per stride).
    """
    rows, per_stride = [], []
    for sensor_id in raw.sensors["sensor_id"]:
        row, strides_rows = _gaitmap_foot(raw, rotated, strides, sensor_id)
        rows.append(row)
        per_stride.extend(strides_rows)
    return {"feet": pd.DataFrame(rows), "per_stride": pd.DataFrame(per_stride),
            "toe_out": pd.DataFrame(_toe_out(mocap, strides, raw.sampling_rate_hz))}


def _forward_swing_check(vertical: np.ndarray, moments: list, calibration: Calibration | None) -> str:
    """The hint-free ``forward_swing`` sign rule against the calibration with the documented axis."""
    try:
        by_rule = calibrate_from_moments(vertical, moments, sign_rule="forward_swing")
    except CalibrationError as error:
        return f"refused: {str(error).split(';')[0]}"
    agrees = calibration is not None and angle_between(by_rule.matrix, calibration.matrix) < 90
    return f"{'agrees' if agrees else 'WRONG'} (skewness {by_rule.sign_confidence:.2f})"


def _gaitmap_foot(raw: RealRecording, rotated: RealRecording, strides: pd.DataFrame,
                  sensor_id: str) -> tuple[dict, list[dict]]:
    """One foot: its row of the ``feet`` table and its per-stride rows."""
    fs = raw.sampling_rate_hz
    side = _info(raw, sensor_id)["side"]
    acc, gyr = _arrays(raw, sensor_id)
    q = fixed_rotation(acc, np.array(rotated.acc[sensor_id]))  # raw -> gaitmap foot frame
    try:
        quiet = quiet_window(raw, sensor_id, window_s=GAITMAP_QUIET_WINDOW_S)
    except CalibrationError:
        return {"sensor_id": sensor_id, "side": side, "refused_because": "no quiet-stance window"}, []
    straight = _straight(walking_windows(raw, sensor_id))
    hint = parse_axis(_info(raw, sensor_id)["right_axis"])  # documented frame
    result = calibrate_sensor(raw, sensor_id, quiet, straight, right_axis=hint)
    calibration, vertical = result.calibration, result.vertical
    # gaitmap's foot frame: x forward along the foot, expressed in the raw sensor frame
    gaitmap_x = q.T @ np.array([1.0, 0.0, 0.0])
    row = {"sensor_id": sensor_id, "side": side, "quiet_window_s": f"{quiet.start_s:.1f}-{quiet.stop_s:.1f}",
           "walking_bouts": len(straight),
           "accepted": sum(1 for b in result.bouts if b.accepted), "refused_because": result.reason}
    if calibration is None:
        return row, []
    row.update({"forward_vs_gaitmap_foot_x_deg": _horizontal_angle(calibration.matrix[0], gaitmap_x, vertical),
                "forward_swing_sign_rule": _forward_swing_check(vertical, result.moments, calibration),
                "sagittal_fraction": calibration.sagittal_fraction,
                "pitch_fraction": calibration.pitch_fraction})
    per_stride = []
    for stride in strides[strides.foot == side].itertuples():
        segment = slice(int(stride.start), int(stride.end))
        try:
            single = calibrate_from_moments(vertical, reduce_repetition(acc[segment], gyr[segment],
                                                                        sampling_rate_hz=fs),
                                            right_axis=calibration.matrix[1])
        except CalibrationError:
            continue
        per_stride.append({"sensor_id": sensor_id, "side": side, "stride": int(stride.s_id),
                           "forward_vs_gaitmap_foot_x_deg": _horizontal_angle(single.matrix[0], gaitmap_x, vertical),
                           "forward_vs_all_strides_deg": angle_between(single.matrix, calibration.matrix)})
    return row, per_stride


def _toe_out(mocap: pd.DataFrame, strides: pd.DataFrame, imu_rate_hz: float) -> list[dict]:
    """Per stride: the heel-to-toe axis against the heel's displacement (deg, positive toward +y)."""
    rows = []
    for foot, markers in mocap.groupby("foot"):
        wide = markers.pivot_table(index="sample", columns="marker", values=["x_m", "y_m"])
        heel = np.c_[wide[("x_m", "FCC")], wide[("y_m", "FCC")]]
        toe = np.c_[wide[("x_m", "TOE")], wide[("y_m", "TOE")]]
        foot_axis = toe - heel
        for stride in strides[strides.foot == foot].itertuples():
            a, b = int(stride.start * 100 / imu_rate_hz), int(stride.end * 100 / imu_rate_hz)
            if b >= len(heel):
                continue
            progression = heel[b] - heel[a]
            axis = foot_axis[a:b].mean(axis=0)
            angle = np.degrees(np.arctan2(progression[0] * axis[1] - progression[1] * axis[0], progression @ axis))
            rows.append({"foot": foot, "stride": int(stride.s_id), "foot_axis_vs_progression_deg": float(angle),
                         "stride_length_m": float(np.linalg.norm(progression))})
    return rows


def _horizontal_angle(a: np.ndarray, b: np.ndarray, vertical: np.ndarray) -> float:
    """Signed angle (deg) from ``b`` to ``a`` about the vertical, both projected horizontally."""
    v = vertical / np.linalg.norm(vertical)
    a_h = a - (a @ v) * v
    b_h = b - (b @ v) * v
    return float(np.degrees(np.arctan2(np.cross(b_h, a_h) @ v, a_h @ b_h)))


# --- Mobilise-D ----------------------------------------------------------------------------


def analyse_mobgap(recordings: Sequence[RealRecording]) -> dict:
    """Lower back: calibration from sit-to-stand transitions vs from walking (Objective 5 for the waist).

    Bouts are found by :func:`analysis.method.bouts.find_bouts`; the vertical is that of the
    quiet window closest to the median vertical of all of them (the upright one);
    transitions use the ``forward_lean`` sign rule.

    Parameters
    ----------
    recordings
        From :func:`analysis.real.mobilised.read_mobgap` (one sensor each).

    Returns
    -------
    dict
        ``summary`` (one row per recording; ``sit_to_stand_vs_walking_deg`` only when some
        recording has both calibrations) and ``bouts`` (``(name, bouts found)`` per
        recording).
    """
    rows, all_bouts = [], []
    for recording in recordings:
        sensor_id = recording.sensors["sensor_id"].iloc[0]
        acc, gyr = _arrays(recording, sensor_id)
        fs = recording.sampling_rate_hz
        found = bt.find_bouts(acc, gyr, fs)
        all_bouts.append((recording.name, found))
        quiet = [b for b in found if b.kind == "quiet_stance"]
        row = {"recording": recording.name, "quiet_windows": len(quiet),
               "walking_bouts": sum(b.kind == "walking" and b.accepted is not False for b in found),
               "transitions": sum(b.kind in _TRANSITION_KINDS for b in found)}
        if not quiet:
            row["result"] = "refused: no quiet-stance window"
            rows.append(row)
            continue
        # the upright quiet window: the one whose vertical is closest to the median vertical of all
        verticals = np.array([estimate_vertical(acc[b.slice]) for b in quiet])
        typical = np.median(verticals, axis=0)
        vertical = verticals[np.argmax(verticals @ typical)]
        calibrations = {}
        for label, kinds, rule in (("sit_to_stand", _TRANSITION_KINDS, "forward_lean"),
                                   ("walking", ("walking",), None)):
            candidates = [b for b in found if b.kind in kinds and b.accepted is not False]
            gated = [bt.gate(b, acc, gyr, fs, vertical, sign_rule=rule) for b in candidates]
            accepted = [b for b in gated if b.accepted]
            row[f"{label}_accepted"] = f"{len(accepted)} of {len(gated)}"
            if accepted:
                moments = [reduce_repetition(acc[b.slice], gyr[b.slice], sampling_rate_hz=fs) for b in accepted]
                try:
                    calibrations[label] = calibrate_from_moments(vertical, moments, sign_rule=rule or "forward_lean")
                except CalibrationError as error:
                    row[f"{label}_refused"] = str(error)[:120]
            else:
                reasons = sorted({b.reason.split(";")[0] for b in gated})
                row[f"{label}_refused"] = ("; ".join(reasons) if reasons else "no candidate bout")[:160]
        if len(calibrations) == 2:
            row["sit_to_stand_vs_walking_deg"] = angle_between(calibrations["sit_to_stand"].matrix,
                                                               calibrations["walking"].matrix)
        rows.append(row)
    return {"summary": pd.DataFrame(rows), "bouts": all_bouts}


def gaitmap_per_stride_table(gaitmap_result: dict) -> pd.DataFrame:
    """The gaitmap feet per stride as mean ± SD per side: x0 vs gaitmap's foot x, per stride vs all strides, toe-out.

    Parameters
    ----------
    gaitmap_result : dict
        What :func:`analyse_gaitmap` returns (its ``per_stride`` and ``toe_out`` tables).

    Returns
    -------
    pandas.DataFrame
        Columns ``quantity``, ``side``, ``formatted`` (mean ± SD, 2 decimals) and ``n``.  The
        toe-out (foot axis vs the walking direction from the motion capture) is reported, not an
        error of the calibration.
    """
    per_stride, toe_out = gaitmap_result["per_stride"], gaitmap_result["toe_out"].rename(columns={"foot": "side"})
    parts = [
        (per_stride, "forward_vs_gaitmap_foot_x_deg", "x0 per stride vs gaitmap foot x (deg)"),
        (per_stride, "forward_vs_all_strides_deg", "per stride vs all strides (deg)"),
        (toe_out, "foot_axis_vs_progression_deg", "mocap toe-out: foot axis vs walking direction (deg)"),
    ]
    frames = [summarise(frame, ["side"], column, 2).assign(quantity=label) for frame, column, label in parts]
    return pd.concat(frames, ignore_index=True)[["quantity", "side", "formatted", "n"]]


# --- the summary table and the bout figure's panels ---------------------------------------


def summary(opensense_result: dict, gaitmap_result: dict, mobgap_result: dict) -> pd.DataFrame:
    """One table: what the method achieves on each real data set and where it refuses.

    Parameters
    ----------
    opensense_result, gaitmap_result, mobgap_result
        From :func:`analyse_opensense`, :func:`analyse_gaitmap`, :func:`analyse_mobgap`.

    Returns
    -------
    pandas.DataFrame
        ``data set``, ``check``, ``result`` (text).
    """
    rows = _opensense_rows(opensense_result) + _gaitmap_rows(gaitmap_result) + _mobgap_rows(mobgap_result)
    return pd.DataFrame(rows, columns=["data set", "check", "result"])


def _opensense_rows(result: dict) -> list[dict]:
    name = "OpenSense (8 Xsens)"
    rows = []
    vertical = result["vertical"]
    rows.append({"data set": name, "check": "quiet-stance vertical vs Xsens orientation vertical",
                 "result": f"median {vertical.angle_deg.median():.2f} deg, "
                           f"max {vertical.angle_deg.max():.2f} deg (8 sensors)"})
    calibration = result["calibration"]
    ok = calibration[calibration.calibrated]
    refused = calibration[~calibration.calibrated]
    calibrated = ", ".join(ok.segment + "_" + ok.side.str[0])
    refusals = "; ".join(f"{r.segment}_{r.side[0]}: {_short(r.refused_because)}" for r in refused.itertuples())
    rows.append({"data set": name, "check": "calibration from straight walking (turns excluded)",
                 "result": f"{len(ok)} of {len(calibration)} calibrated ({calibrated}); refused: {refusals}"})
    headings = result["headings"]
    if len(headings):
        rows.append({"data set": name, "check": "forward axis x0 in the global frame, spread across limb sensors",
                     "result": f"max |deviation| {headings.deviation_deg.abs().max():.1f} deg "
                               f"over {len(headings)} sensors (Xsens heading itself good to ~10-15 deg indoors)"})
    equi = result["equivariance"]
    if len(equi):
        by = equi.set_index("estimator")["max"]
        rows.append({"data set": name, "check": "rotation equivariance (20 random rotations)",
                     "result": f"coordinate-wise median off by up to {by.get('median', np.nan):.3f} deg; mean "
                               f"{_tiny(by.get('mean', np.nan))}, geometric median "
                               f"{_tiny(by.get('geometric_median', np.nan))}"})
    halves = result["split_half"]
    if len(halves):
        rows.append({"data set": name, "check": "split-half (first vs second half of the bouts)",
                     "result": ", ".join(f"{r.segment}_{r.side[0]} {r.angle_deg:.1f} deg"
                                         for r in halves.itertuples())})
    return rows


def _gaitmap_rows(result: dict) -> list[dict]:
    name = "gaitmap (feet + mocap)"
    rows = []
    strides = result["per_stride"]
    toe = result["toe_out"]
    for foot in result["feet"].itertuples():
        if foot.refused_because:
            rows.append({"data set": name, "check": f"{foot.side} foot", "result": f"refused: {foot.refused_because}"})
            continue
        per = strides[strides.side == foot.side]
        toe_side = toe[toe.foot == foot.side]
        rows.append({"data set": name, "check": f"{foot.side} foot: x0 vs gaitmap's foot x axis",
                     "result": f"{foot.forward_vs_gaitmap_foot_x_deg:+.1f} deg over all bouts; per stride "
                               f"{per.forward_vs_gaitmap_foot_x_deg.mean():+.1f} ± "
                               f"{per.forward_vs_gaitmap_foot_x_deg.std():.1f} deg "
                               f"(n = {len(per)}); mocap toe-out {toe_side.foot_axis_vs_progression_deg.mean():+.1f} ± "
                               f"{toe_side.foot_axis_vs_progression_deg.std():.1f} deg (reported, not error); "
                               f"forward_swing sign rule: {foot.forward_swing_sign_rule}"})
    return rows


def _mobgap_rows(result: dict) -> list[dict]:
    rows = []
    for row in result["summary"].to_dict("records"):
        parts = []
        for label in ("sit_to_stand", "walking"):
            if f"{label}_accepted" in row and isinstance(row.get(f"{label}_accepted"), str):
                parts.append(f"{label.replace('_', '-')} bouts accepted {row[f'{label}_accepted']}")
            refusal = row.get(f"{label}_refused")
            if isinstance(refusal, str):
                parts.append(f"{label.replace('_', '-')} refused: {_short(refusal)}")
        if isinstance(row.get("result"), str):
            parts.append(row["result"])
        if pd.notna(row.get("sit_to_stand_vs_walking_deg", np.nan)):
            parts.append(f"sit-to-stand vs walking {row['sit_to_stand_vs_walking_deg']:.1f} deg")
        rows.append({"data set": "Mobilise-D (lower back)", "check": row["recording"], "result": "; ".join(parts)})
    return rows


def _tiny(value: float, bound: float = 1e-9) -> str:
    """Rounding-level numbers as a bound (their digits differ between CPUs)."""
    return f"< {bound:g} deg (exact to rounding)" if value < bound else f"{value:.3g} deg"


def _short(text: str, limit: int = 70) -> str:
    text = str(text).replace("no accepted bout: ", "").replace("calibration failed: ", "")
    first = text.split(";")[0].strip()
    return first if len(first) <= limit else first[: limit - 1] + "…"


def bout_panels(opensense_recording: RealRecording, opensense_result: dict,
                mobgap_recordings: Sequence[RealRecording], mobgap_result: dict) -> list[dict]:
    """The panels of the bout figure (:func:`analysis.study.figures.figure_bouts`).

    OpenSense: the turn reference (pelvis) and the quiet reference (right shank), each with
    the quiet window, the turns and that sensor's gated walking candidates.  Mobilise-D:
    every recording with a quiet-stance window (the others are refused before any bout is
    gated), with all the bouts found in it.

    Parameters
    ----------
    opensense_recording, opensense_result
        The recording and :func:`analyse_opensense` of it.
    mobgap_recordings, mobgap_result
        The recordings and :func:`analyse_mobgap` of them (matched by name).

    Returns
    -------
    list of dict
        ``title``, ``time_s``, ``acc``, ``gyr`` (the sensor's signals), ``bouts``.
    """
    panels = []
    turns = [b for b in opensense_result["windows"] if b.kind == "turn"]
    for sid in (opensense_result["turn_reference"], opensense_result["quiet_reference"]):
        result = opensense_result["results"][sid]
        acc, gyr = _arrays(opensense_recording, sid)
        panels.append({"title": f"OpenSense {result.segment} ({result.side}) {sid}",
                       "time_s": opensense_recording.time_s, "acc": acc, "gyr": gyr,
                       "bouts": [opensense_result["quiet"], *turns, *result.bouts]})
    by_name = {recording.name: recording for recording in mobgap_recordings}
    for name, found in mobgap_result["bouts"]:
        if not any(b.kind == "quiet_stance" for b in found):
            continue
        recording = by_name[name]
        acc, gyr = _arrays(recording, recording.sensor_ids[0])
        panels.append({"title": f"Mobilise-D {name}", "time_s": recording.time_s, "acc": acc, "gyr": gyr,
                       "bouts": list(found)})
    return panels
