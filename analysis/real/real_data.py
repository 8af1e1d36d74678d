"""The method on real recordings: OpenSense (8 Xsens), gaitmap (feet + mocap), Mobilise-D (lower back).

Every function returns tidy tables (and the bouts it used) for the real-data notebook.
Rules used throughout, stated once:

* Sensors of one recording are synchronous, so the bouts are found once per recording on a
  *reference* sensor (trunk or pelvis for turns and walking: its heading is not corrupted
  by the coning of swinging limbs, see :mod:`analysis.method.bouts`; a shank for quiet stance)
  and the same sample windows are used for every sensor.
* The vertical is the paper's coordinate-wise median over the quiet-stance window, unless
  an ``estimator`` is given.
* Each candidate bout is gated per sensor on the paper's requirements
  (:func:`analysis.method.bouts.gate`); the calibration uses the union of the accepted bouts
  (sum of their moments).  A sensor with no accepted bout is *refused*, with the reasons.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from analysis.method import bouts as bt
from analysis.method.calibration import Calibration, CalibrationError, calibrate_from_moments, estimate_vertical, reduce_repetition
from analysis.frames import parse_axis
from analysis.real.readers import RealRecording, global_up_in_sensor
from analysis.method.rotations import angle_between
from analysis.real.validation import equivariance, heading_spread, split_half, vertical_agreement

#: Straight-walking bouts in a small lab (walking back and forth): shorter than the
#: default :data:`analysis.method.bouts.WALK_MIN_DURATION_S`, stated where used.
SHORT_WALK_MIN_DURATION_S = 1.0
SHORT_WALK_MIN_STEPS = 2
#: The gaitmap example's only quiet stance lasts 1.8 s (at the end): a 1 s window.
GAITMAP_QUIET_WINDOW_S = 1.0


@dataclass
class SensorResult:
    sensor_id: str
    segment: str
    side: str
    vertical: np.ndarray | None
    bouts: list = field(default_factory=list)  # gated bouts
    calibration: Calibration | None = None
    reason: str = ""
    moments: list = field(default_factory=list)

    def row(self) -> dict:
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


def quiet_window(recording: RealRecording, reference_sensor: str) -> bt.Bout:
    """The longest quiet-stance window of the reference sensor (the first if equal)."""
    acc, gyr = _arrays(recording, reference_sensor)
    windows = bt.quiet_stance_windows(acc, gyr, recording.sampling_rate_hz, order="time")
    if not windows:
        raise CalibrationError(f"{recording.name}: no quiet-stance window on {reference_sensor}")
    return max(windows, key=lambda b: (b.stop - b.start, -b.start))


def walking_windows(recording: RealRecording, reference_sensor: str, **kwargs) -> list[bt.Bout]:
    """Straight walking bouts and turns (rejected) on the reference sensor."""
    acc, gyr = _arrays(recording, reference_sensor)
    return bt.walking_bouts(acc, gyr, recording.sampling_rate_hz, include_rejected=True, include_turns=True,
                            **kwargs)


def straight_between_turns(windows: Sequence[bt.Bout], quiet: bt.Bout, n_samples: int, sampling_rate_hz: float,
                           *, min_duration_s: float = SHORT_WALK_MIN_DURATION_S) -> list[bt.Bout]:
    """The stretches between detected turns (after the quiet window), as walking candidates.

    For recordings that walk back and forth over a few metres, where no straight part lasts
    the 3 s / 4 steps of :func:`analysis.method.bouts.walking_bouts`; the turns themselves are
    excluded, and each candidate is still gated on the paper's requirements per sensor.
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
    """Gate every candidate bout on one sensor and calibrate from the accepted ones."""
    info = recording.sensors.set_index("sensor_id").loc[sensor_id]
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


def opensense(recording: RealRecording, *, rng: np.random.Generator, turn_reference: str | None = None,
              quiet_reference: str | None = None) -> dict:
    """All OpenSense checks: vertical vs Xsens, calibration per sensor, headings, split-half, equivariance."""
    sensors = recording.sensors
    by_segment = sensors.set_index(["segment", "side"])["sensor_id"]
    turn_reference = turn_reference or by_segment.get(("waist", "none"))
    quiet_reference = quiet_reference or by_segment.get(("shank", "right"))
    quiet = quiet_window(recording, quiet_reference)
    windows = walking_windows(recording, turn_reference, min_duration_s=SHORT_WALK_MIN_DURATION_S,
                              min_steps=SHORT_WALK_MIN_STEPS)
    straight = [b for b in windows if b.kind == "walking" and b.accepted is not False]
    if not straight:
        straight = straight_between_turns(windows, quiet, recording.time_s.size, recording.sampling_rate_hz)
        windows = windows + straight
    hints = {row.sensor_id: parse_axis(row.right_axis) for row in sensors.itertuples(index=False)}
    results = {sensor_id: calibrate_sensor(recording, sensor_id, quiet, straight, right_axis=hints[sensor_id])
               for sensor_id in sensors["sensor_id"]}
    # the vertical against the Xsens orientation filter's (global z up -> down = -up)
    references = {sid: -global_up_in_sensor(np.asarray(recording.orientation[sid])[quiet.slice]).mean(axis=0)
                  for sid in results}
    verticals = {sid: r.vertical for sid, r in results.items() if r.vertical is not None}
    vertical_table = vertical_agreement(verticals, references).merge(
        sensors[["sensor_id", "segment", "side"]], on="sensor_id")
    # forward axes in the global frame through the orientation at quiet stance (limbs only)
    forward = {sid: r.calibration.matrix[0] for sid, r in results.items()
               if r.calibration is not None and r.segment in ("thigh", "shank", "foot")}
    sensor_to_global = {sid: _mean_rotation(np.asarray(recording.orientation[sid])[quiet.slice]) for sid in forward}
    headings = heading_spread(forward, sensor_to_global).merge(sensors[["sensor_id", "segment", "side"]],
                                                               on="sensor_id")
    halves = []
    for sid, r in results.items():
        if r.calibration is not None and len(r.moments) >= 2:
            halves.append({"sensor_id": sid, "segment": r.segment, "side": r.side,
                           **split_half(r.vertical, r.moments, right_axis=hints[sid])})
    equi = []
    for sid, r in results.items():
        if r.calibration is not None:
            acc, _ = _arrays(recording, sid)
            table = equivariance(acc[quiet.slice], r.moments, right_axis=hints[sid], n_rotations=20, rng=rng)
            equi.append(table.assign(sensor_id=sid))
    equivariance_table = (pd.concat(equi).groupby(["estimator"])["angle_deg"].agg(["mean", "max"]).reset_index()
                          if equi else pd.DataFrame())
    return {"quiet": quiet, "windows": windows, "results": results, "vertical": vertical_table,
            "calibration": pd.DataFrame([r.row() for r in results.values()]), "headings": headings,
            "split_half": pd.DataFrame(halves), "equivariance": equivariance_table,
            "turn_reference": turn_reference, "quiet_reference": quiet_reference}


def _mean_rotation(matrices: np.ndarray) -> np.ndarray:
    """Chordal mean of rotation matrices (projection of the mean onto SO(3))."""
    u, _, vt = np.linalg.svd(np.mean(matrices, axis=0))
    d = np.sign(np.linalg.det(u @ vt))
    return u @ np.diag([1.0, 1.0, d]) @ vt


# --- gaitmap -------------------------------------------------------------------------------


def fixed_rotation(raw: np.ndarray, rotated: np.ndarray) -> np.ndarray:
    """The rotation ``Q`` with ``rotated ≈ raw @ Q.T`` (Kabsch, least squares)."""
    h = raw.T @ rotated
    u, _, vt = np.linalg.svd(h)
    d = np.sign(np.linalg.det(vt.T @ u.T))
    return vt.T @ np.diag([1.0, 1.0, d]) @ u.T


def gaitmap(raw: RealRecording, rotated: RealRecording, mocap: pd.DataFrame, strides: pd.DataFrame) -> dict:
    """Feet: forward axis per stride against gaitmap's foot frame, toe-out from the mocap markers."""
    fs = raw.sampling_rate_hz
    rows, per_stride, toe_out = [], [], []
    for sensor_id in raw.sensors["sensor_id"]:
        side = raw.sensors.set_index("sensor_id").loc[sensor_id, "side"]
        acc, gyr = _arrays(raw, sensor_id)
        q = fixed_rotation(acc, np.array(rotated.acc[sensor_id]))  # raw -> gaitmap foot frame
        # the recording starts walking at once; its only quiet stance (1.8 s) is at the end
        quiet = bt.quiet_stance_windows(acc, gyr, fs, order="time", window_s=GAITMAP_QUIET_WINDOW_S)
        if not quiet:
            rows.append({"sensor_id": sensor_id, "side": side, "refused_because": "no quiet-stance window"})
            continue
        longest = max(quiet, key=lambda b: b.stop - b.start)
        vertical = estimate_vertical(acc[longest.slice])
        walks = bt.walking_bouts(acc, gyr, fs, include_rejected=True, include_turns=True)
        straight = [b for b in walks if b.kind == "walking" and b.accepted is not False]
        hint = parse_axis(raw.sensors.set_index("sensor_id").loc[sensor_id, "right_axis"])  # documented frame
        result = SensorResult(sensor_id, "foot", side, vertical)
        for bout in straight:
            gated = bt.gate(bout, acc, gyr, fs, vertical, right_axis=hint)
            result.bouts.append(gated)
            if gated.accepted:
                result.moments.append(reduce_repetition(acc[bout.slice], gyr[bout.slice], sampling_rate_hz=fs))
        reason = ""
        calibration = None
        sign_check = "not judged"
        if result.moments:
            try:
                calibration = calibrate_from_moments(vertical, result.moments, right_axis=hint)
            except CalibrationError as error:
                reason = str(error)
            try:  # the hint-free rule, checked against the documented axis
                by_rule = calibrate_from_moments(vertical, result.moments, sign_rule="forward_swing")
                agrees = calibration is not None and angle_between(by_rule.matrix, calibration.matrix) < 90
                sign_check = f"{'agrees' if agrees else 'WRONG'} (skewness {by_rule.sign_confidence:.2f})"
            except CalibrationError as error:
                sign_check = f"refused: {str(error).split(';')[0]}"
        else:
            reason = ("no accepted walking bout: " + "; ".join(sorted({b.reason for b in result.bouts}))
                      if result.bouts else "no walking bout")
        # gaitmap's foot frame: x forward along the foot, expressed in the raw sensor frame
        gaitmap_x = q.T @ np.array([1.0, 0.0, 0.0])
        row = {"sensor_id": sensor_id, "side": side, "quiet_window_s": f"{longest.start_s:.1f}-{longest.stop_s:.1f}",
               "walking_bouts": len(straight),
               "accepted": sum(1 for b in result.bouts if b.accepted), "refused_because": reason}
        if calibration is not None:
            x0 = calibration.matrix[0]
            row.update({"forward_vs_gaitmap_foot_x_deg": _horizontal_angle(x0, gaitmap_x, vertical),
                        "forward_swing_sign_rule": sign_check,
                        "sagittal_fraction": calibration.sagittal_fraction,
                        "pitch_fraction": calibration.pitch_fraction})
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
        rows.append(row)
    for foot, markers in mocap.groupby("foot"):
        wide = markers.pivot_table(index="sample", columns="marker", values=["x_m", "y_m"])
        heel = np.c_[wide[("x_m", "FCC")], wide[("y_m", "FCC")]]
        toe = np.c_[wide[("x_m", "TOE")], wide[("y_m", "TOE")]]
        foot_axis = toe - heel
        for stride in strides[strides.foot == foot].itertuples():
            a, b = int(stride.start * 100 / fs), int(stride.end * 100 / fs)
            if b >= len(heel):
                continue
            progression = heel[b] - heel[a]
            axis = foot_axis[a:b].mean(axis=0)
            angle = np.degrees(np.arctan2(progression[0] * axis[1] - progression[1] * axis[0], progression @ axis))
            toe_out.append({"foot": foot, "stride": int(stride.s_id), "foot_axis_vs_progression_deg": float(angle),
                            "stride_length_m": float(np.linalg.norm(progression))})
    return {"feet": pd.DataFrame(rows), "per_stride": pd.DataFrame(per_stride), "toe_out": pd.DataFrame(toe_out)}


def _horizontal_angle(a: np.ndarray, b: np.ndarray, vertical: np.ndarray) -> float:
    """Signed angle (deg) from ``b`` to ``a`` about the vertical, both projected horizontally."""
    v = vertical / np.linalg.norm(vertical)
    a_h = a - (a @ v) * v
    b_h = b - (b @ v) * v
    return float(np.degrees(np.arctan2(np.cross(b_h, a_h) @ v, a_h @ b_h)))


# --- Mobilise-D ----------------------------------------------------------------------------


def mobgap(recordings: Sequence[RealRecording]) -> dict:
    """Lower back: calibration from sit-to-stand transitions vs from walking (Objective 5 for the waist)."""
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
               "transitions": sum(b.kind in ("sit_to_stand", "stand_to_sit", "transition") for b in found)}
        if not quiet:
            row["result"] = "refused: no quiet-stance window"
            rows.append(row)
            continue
        # the upright quiet window: the one whose vertical is closest to the median vertical of all
        verticals = np.array([estimate_vertical(acc[b.slice]) for b in quiet])
        typical = np.median(verticals, axis=0)
        vertical = verticals[np.argmax(verticals @ typical)]
        calibrations = {}
        for label, kinds, rule in (("sit_to_stand", ("sit_to_stand", "stand_to_sit", "transition"), "forward_lean"),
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


def summary(opensense_result: dict, gaitmap_result: dict, mobgap_result: dict) -> pd.DataFrame:
    """One table: what the method achieves on each real data set and where it refuses."""
    rows = []
    vertical = opensense_result["vertical"]
    rows.append({"data set": "OpenSense (8 Xsens)", "check": "quiet-stance vertical vs Xsens orientation vertical",
                 "result": f"median {vertical.angle_deg.median():.2f} deg, max {vertical.angle_deg.max():.2f} deg (8 sensors)"})
    calibration = opensense_result["calibration"]
    ok = calibration[calibration.calibrated]
    refused = calibration[~calibration.calibrated]
    rows.append({"data set": "OpenSense (8 Xsens)", "check": "calibration from straight walking (turns excluded)",
                 "result": f"{len(ok)} of {len(calibration)} calibrated ({', '.join(ok.segment + '_' + ok.side.str[0])}); "
                           f"refused: " + "; ".join(f"{r.segment}_{r.side[0]}: {_short(r.refused_because)}"
                                                     for r in refused.itertuples())})
    headings = opensense_result["headings"]
    if len(headings):
        rows.append({"data set": "OpenSense (8 Xsens)", "check": "forward axis x0 in the global frame, spread across limb sensors",
                     "result": f"max |deviation| {headings.deviation_deg.abs().max():.1f} deg over {len(headings)} sensors "
                               "(Xsens heading itself good to ~10-15 deg indoors)"})
    equi = opensense_result["equivariance"]
    if len(equi):
        by = equi.set_index("estimator")["max"]
        rows.append({"data set": "OpenSense (8 Xsens)", "check": "rotation equivariance (20 random rotations)",
                     "result": f"coordinate-wise median off by up to {by.get('median', np.nan):.3f} deg; mean "
                               f"{_tiny(by.get('mean', np.nan))}, geometric median "
                               f"{_tiny(by.get('geometric_median', np.nan))}"})
    halves = opensense_result["split_half"]
    if len(halves):
        rows.append({"data set": "OpenSense (8 Xsens)", "check": "split-half (first vs second half of the bouts)",
                     "result": ", ".join(f"{r.segment}_{r.side[0]} {r.angle_deg:.1f} deg" for r in halves.itertuples())})
    feet = gaitmap_result["feet"]
    strides = gaitmap_result["per_stride"]
    toe = gaitmap_result["toe_out"]
    for foot in feet.itertuples():
        if not foot.refused_because:
            per = strides[strides.side == foot.side]
            toe_side = toe[toe.foot == foot.side]
            rows.append({"data set": "gaitmap (feet + mocap)", "check": f"{foot.side} foot: x0 vs gaitmap's foot x axis",
                         "result": f"{foot.forward_vs_gaitmap_foot_x_deg:+.1f} deg over all bouts; per stride "
                                   f"{per.forward_vs_gaitmap_foot_x_deg.mean():+.1f} ± {per.forward_vs_gaitmap_foot_x_deg.std():.1f} deg "
                                   f"(n = {len(per)}); mocap toe-out {toe_side.foot_axis_vs_progression_deg.mean():+.1f} ± "
                                   f"{toe_side.foot_axis_vs_progression_deg.std():.1f} deg (reported, not error); "
                                   f"forward_swing sign rule: {foot.forward_swing_sign_rule}"})
        else:
            rows.append({"data set": "gaitmap (feet + mocap)", "check": f"{foot.side} foot", "result": f"refused: {foot.refused_because}"})
    for row in mobgap_result["summary"].to_dict("records"):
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
    return pd.DataFrame(rows, columns=["data set", "check", "result"])


def _tiny(value: float, bound: float = 1e-9) -> str:
    """Rounding-level numbers as a bound (their digits differ between CPUs)."""
    return f"< {bound:g} deg (exact to rounding)" if value < bound else f"{value:.3g} deg"


def _short(text: str, limit: int = 70) -> str:
    text = str(text).replace("no accepted bout: ", "").replace("calibration failed: ", "")
    first = text.split(";")[0].strip()
    return first if len(first) <= limit else first[: limit - 1] + "…"
