"""The method on the three example data sets: OpenSense (8 Xsens), gaitmap (feet + mocap), Mobilise-D (lower back).

Every number goes through the automatic pipeline of ``imu-calib calibrate --auto``: OpenSense
as a study (:func:`analysis.real.recording.to_study`) through
:func:`analysis.study.auto.calibrate_study_auto` with its defaults (synchronous sensors,
:mod:`analysis.study.synchronous`; knee hinge for thighs), the single-sensor recordings of
gaitmap and Mobilise-D through :func:`analysis.method.auto.calibrate_recording` (what the study
level does for a sensor with no synchronous partner): candidates found, each unit scored on
the paper's requirements, accepted units summed, bootstrap uncertainty, refusal with the
reason.  Every ``analyse_*`` function returns tidy tables (and the units) for the
real-data notebook; :func:`summary` puts them in one table and :func:`bout_panels` selects
what the bout figure (:func:`analysis.study.figures.figure_bouts`) draws.  Rules used
throughout, stated once:

* The documented ``right_axis`` of each sensor is the sign hint.
* Split-half: the accepted units in time order, first half against second half, each
  half calibrated with the full calibration's ``i_y0`` as hint (the sign is not what is
  tested).  Its prediction: each half has half the units, so its deviation from the
  infinite-unit calibration has sqrt(2) times the full one's spread, and the
  difference of two independent halves 2 times; the 95 % bound of the split-half
  angle is therefore ``2 * total_deg`` (:data:`SPLIT_HALF_BOUND_FACTOR`), and *coverage*
  says whether the angle is within it.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.spatial.transform import Rotation

from analysis.frames import parse_axis
from analysis.method import bouts as bt
from analysis.method.auto import (
    METHOD_FOOT_TRAVEL,
    METHOD_SAGITTAL,
    AutoCalibration,
    AutoOptions,
    calibrate_recording,
)
from analysis.method.calibration import (
    CalibrationError,
    calibrate_from_moments,
    reduce_repetition,
)
from analysis.method.hinge import JOINTS, calibrate_pair, pair_units
from analysis.paths import SHARED_DATASETS
from analysis.real.checks import (
    equivariance,
    heading_deg,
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
    "GAITMAP_METHODS",
    "GAITMAP_QUIET_WINDOW_S",
    "SPLIT_HALF_BOUND_FACTOR",
    "analyse_gaitmap",
    "analyse_mobgap",
    "analyse_opensense",
    "available",
    "bout_panels",
    "fixed_rotation",
    "gaitmap_per_stride_table",
    "mean_rotation",
    "split_half_coverage",
    "summary",
]

#: The gaitmap example's only quiet stance lasts 1.8 s (at the end): quiet windows of 1 s
#: (the finder's default is 2 s).
GAITMAP_QUIET_WINDOW_S = 1.0
#: The split-half angle's 95 % bound over the full calibration's ``total_deg`` (module notes).
SPLIT_HALF_BOUND_FACTOR = 2.0
_LIMBS = ("thigh", "shank", "foot")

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


# --- shared: one sensor through the automatic pipeline ------------------------------------


def _arrays(recording: RealRecording, sensor_id: str):
    return np.array(recording.acc[sensor_id]), np.array(recording.gyr[sensor_id])


def _info(recording: RealRecording, sensor_id: str) -> pd.Series:
    return recording.sensors.set_index("sensor_id").loc[sensor_id]


def _used_moments(acc: np.ndarray, gyr: np.ndarray, fs: float, result: AutoCalibration) -> list:
    """The moments of the accepted motion units, in time order (re-reduced from their windows)."""
    used = result.used.sort_values("start")
    return [reduce_repetition(acc[int(r.start):int(r.stop)], gyr[int(r.start):int(r.stop)], sampling_rate_hz=fs)
            for r in used.itertuples()]


def _quiet_samples(acc: np.ndarray, result: AutoCalibration) -> np.ndarray:
    table = result.units
    rows = table[(table["role"] == "vertical") & (table["accepted"] == True)]  # noqa: E712 (object column)
    return np.concatenate([acc[int(r.start):int(r.stop)] for r in rows.itertuples()])


def _row(result: AutoCalibration, **extra) -> dict:
    row = {**extra, **result.as_row()}
    row["n_candidates"] = int((result.units["role"] == "motion").sum())
    return row


def split_half_coverage(result: AutoCalibration, moments: Sequence) -> dict | None:
    """Split-half of a calibrated sensor's units and whether the stated uncertainty predicts it.

    Parameters
    ----------
    result
        A calibrated :class:`~analysis.method.auto.AutoCalibration` (paper's method).
    moments
        Its accepted units' moments in time order (at least 2).

    Returns
    -------
    dict or None
        ``units_first``, ``units_second``, ``angle_deg``, ``total_deg`` (of the full
        calibration), ``predicted_bound_deg`` (:data:`SPLIT_HALF_BOUND_FACTOR` times it) and
        ``covered`` (angle within it; ``None`` when the bound is unknown); ``None`` when
        not calibrated by the plane fit or with fewer than 2 units.
    """
    if not result.calibrated or result.method != METHOD_SAGITTAL or len(moments) < 2:
        return None
    halves = split_half(result.vertical, list(moments), right_axis=result.matrix[1])
    total = None if result.uncertainty is None else result.uncertainty.total_deg
    bound = None if total is None else SPLIT_HALF_BOUND_FACTOR * total
    return {"units_first": halves["bouts_first"], "units_second": halves["bouts_second"],
            "angle_deg": halves["angle_deg"], "total_deg": total, "predicted_bound_deg": bound,
            "covered": None if bound is None else bool(halves["angle_deg"] <= bound)}


# --- OpenSense -----------------------------------------------------------------------------


def analyse_opensense(recording: RealRecording, *, rng: np.random.Generator,
                      quiet_reference: str | None = None) -> dict:
    """All OpenSense checks through the command line's pipeline (module notes).

    The recording is written as a study (:func:`analysis.real.recording.to_study`, a temporary
    folder) and calibrated by :func:`analysis.study.auto.calibrate_study_auto` with its defaults,
    as ``imu-calib import opensense`` then ``imu-calib calibrate --auto --walking-direction`` do
    (rule 6, flagged, changes only trunk sensors whose units all fail).

    Parameters
    ----------
    recording
        From :func:`analysis.real.opensense.read_opensense` (with orientations).
    rng
        For the random rotations of the equivariance check.
    quiet_reference
        Sensor id whose quiet stance gives the Xsens orientation at rest (the validation
        reference; default the right shank).

    Returns
    -------
    dict
        ``quiet`` (the reference bout), ``turns`` (on the pipeline's turn reference),
        ``strides`` (the pipeline's stride table, :func:`analysis.study.synchronous.synchronous_strides`),
        ``results`` (sensor id -> :class:`~analysis.method.auto.AutoCalibration`), the tables
        ``vertical``, ``calibration``, ``headings`` (limbs), ``walking_direction`` (trunk against
        the limbs), ``split_half``, ``equivariance``, ``knee_hinge`` (a diagnostic: the knee's
        hinge axis over every stride, turns included, :mod:`analysis.method.hinge`), and the
        reference ids.
    """
    import tempfile

    from analysis.layout import load_study
    from analysis.real.recording import to_study
    from analysis.study.auto import calibrate_study_auto
    from analysis.study.synchronous import references, synchronous_strides

    sensors = recording.sensors
    fs = recording.sampling_rate_hz
    segments = sensors.set_index("sensor_id")["segment"].to_dict()
    with tempfile.TemporaryDirectory() as folder:
        study = load_study(to_study(recording, Path(folder) / "opensense"), load_recordings=False)
        subject = study.subjects["subject_id"].iloc[0]
        # the CLI's defaults plus rule 6 (--walking-direction): it changes only trunk sensors whose
        # units all fail, every other result is the default one
        auto = calibrate_study_auto(study, options=AutoOptions(walking_direction=True))
    results = {sid: auto.calibrations[(subject, sid)] for sid in segments}
    turn_reference, stride_reference = references(segments)
    acc = {sid: _arrays(recording, sid)[0] for sid in segments}
    gyr = {sid: _arrays(recording, sid)[1] for sid in segments}
    stride_table = synchronous_strides(acc, gyr, fs, turn_reference=turn_reference,
                                       stride_reference=stride_reference).table
    by_segment = sensors.set_index(["segment", "side"])["sensor_id"]
    quiet_reference = quiet_reference or by_segment.get(("shank", "right"))
    quiet_bouts = [b for b in bt.find_bouts(acc[quiet_reference], gyr[quiet_reference], fs, transitions=False)
                   if b.kind == "quiet_stance"]
    if not quiet_bouts:
        raise CalibrationError(f"{recording.name}: no quiet stance on {quiet_reference}")
    quiet = max(quiet_bouts, key=lambda b: (b.n_samples, -b.start))
    turns = [b for b in bt.find_bouts(acc[turn_reference], gyr[turn_reference], fs, transitions=False)
             if b.kind == "turn"]
    moments = {sid: _used_moments(acc[sid], gyr[sid], fs, result) for sid, result in results.items()}
    info = sensors.set_index("sensor_id")
    rows = [_row(result, sensor_id=sid, side=info.loc[sid, "side"]) for sid, result in results.items()]
    every_stride = [(int(r.start), int(r.stop)) for r in stride_table.itertuples()] if len(stride_table) else []
    hinge_rows = _opensense_knee_hinge(recording, results, every_stride)
    orientation_at_rest = {sid: mean_rotation(np.asarray(recording.orientation[sid])[quiet.slice])
                           for sid in sensors["sensor_id"]}
    names = sensors[["sensor_id", "segment", "side"]]
    references_up = {sid: -global_up_in_sensor(np.asarray(recording.orientation[sid])[quiet.slice]).mean(axis=0)
                     for sid in results}
    verticals = {sid: r.vertical for sid, r in results.items() if r.vertical is not None}
    limbs = {sid: r.matrix[0] for sid, r in results.items() if r.calibrated and r.segment in _LIMBS}
    headings = heading_spread(limbs, orientation_at_rest).merge(names, on="sensor_id")
    halves = []
    for sid, result in results.items():
        row = split_half_coverage(result, moments[sid])
        if row is not None:
            halves.append({"sensor_id": sid, **row})
    equi = []
    for sid, result in results.items():
        if result.calibrated and result.method == METHOD_SAGITTAL:
            equi.append(equivariance(_quiet_samples(acc[sid], result), moments[sid], right_axis=result.matrix[1],
                                     n_rotations=20, rng=rng).assign(sensor_id=sid))
    return {"quiet": quiet, "turns": turns, "strides": stride_table, "results": results,
            "vertical": vertical_agreement(verticals, references_up).merge(names, on="sensor_id"),
            "calibration": pd.DataFrame(rows),
            "headings": headings,
            "walking_direction": _walking_vs_limbs(results, orientation_at_rest, headings, names),
            "split_half": pd.DataFrame(halves).merge(names, on="sensor_id") if halves else pd.DataFrame(),
            "equivariance": (pd.concat(equi).groupby("estimator")["angle_deg"].agg(["mean", "max"]).reset_index()
                             if equi else pd.DataFrame()),
            "knee_hinge": pd.DataFrame(hinge_rows),
            "turn_reference": turn_reference, "quiet_reference": quiet_reference}


def _opensense_knee_hinge(recording: RealRecording, results: dict, windows: list) -> list[dict]:
    """A diagnostic: the knee's hinge axis over every stride, turns included.

    For the sides whose thigh or shank the pipeline left refused (the pipeline itself pairs
    the sensors over the straight strides only); nothing is replaced.
    """
    by_segment = recording.sensors.set_index(["segment", "side"])["sensor_id"]
    info = recording.sensors.set_index("sensor_id")
    proximal, distal = JOINTS["knee"]
    rows = []
    for side in ("left", "right"):
        a, b = by_segment.get((proximal, side)), by_segment.get((distal, side))
        if a is None or b is None or (results[a].calibrated and results[b].calibrated) or not windows:
            continue
        units = pair_units(*_arrays(recording, a), *_arrays(recording, b), recording.sampling_rate_hz, windows,
                           recording=recording.name)
        hinged = calibrate_pair([units], results[a], results[b], joint="knee",
                                right_axis_a=parse_axis(info.loc[a, "right_axis"]),
                                right_axis_b=parse_axis(info.loc[b, "right_axis"]), names=(a, b))
        joint = hinged[0].joint
        for sid, after in zip((a, b), hinged):
            rows.append({"side": side, "sensor_id": sid, "segment": info.loc[sid, "segment"],
                         "pipeline": results[sid].status, "status": after.status, "reason": after.reason,
                         "total_deg": None if after.uncertainty is None else after.uncertainty.total_deg,
                         **({} if joint is None else {f"joint_{k}": v for k, v in joint.as_row().items()})})
    return rows


def _walking_vs_limbs(results: dict, orientation_at_rest: dict, headings: pd.DataFrame,
                      names: pd.DataFrame) -> pd.DataFrame:
    """Rule 6 on the trunk sensors: the stride-harmonic axis, against the calibrated limbs' headings (Xsens).

    The axis is signed by the documented right-axis hint, so ``vs_limbs_deg`` is the signed
    heading difference (-180..180).
    """
    if len(headings):
        angles = np.radians(headings["heading_deg"].to_numpy())
        limb_mean = float(np.degrees(np.arctan2(np.sin(angles).mean(), np.cos(angles).mean())))
    else:
        limb_mean = np.nan
    rows = []
    for sid, result in results.items():
        found = result.walking
        if found is None:
            continue
        heading = heading_deg(orientation_at_rest[sid] @ found.forward)
        rows.append({"sensor_id": sid, "status": result.status, "reason": result.reason,
                     "n_strides": found.n_units, "harmonic_contrast": found.contrast,
                     "bound_deg": found.bound_deg, "sign": found.sign_note,
                     "pendulum_score": found.pendulum_score, "heading_deg": heading,
                     "limb_mean_heading_deg": limb_mean,
                     "vs_limbs_deg": (heading - limb_mean + 180.0) % 360.0 - 180.0})
    return pd.DataFrame(rows).merge(names, on="sensor_id") if rows else pd.DataFrame()


# --- gaitmap -------------------------------------------------------------------------------


def _foot_frames(mocap: pd.DataFrame, foot: str) -> tuple[Rotation, np.ndarray]:
    """Marker foot frame (x heel to toe, z up from the heel-toe-5th-metatarsal plane) and the heel track."""
    wide = mocap[mocap.foot == foot].pivot_table(index="sample", columns="marker", values=["x_m", "y_m", "z_m"])
    point = {m: np.column_stack([wide[(c, m)] for c in ("x_m", "y_m", "z_m")]) for m in ("FCC", "TOE", "FM5")}
    x = point["TOE"] - point["FCC"]
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    z = np.cross(point["FM5"] - point["FCC"], x)  # up for either foot when FM5 is lateral? sign fixed below
    z *= np.sign(z[:, 2:3])
    z -= np.sum(z * x, axis=1, keepdims=True) * x
    z /= np.linalg.norm(z, axis=1, keepdims=True)
    return Rotation.from_matrix(np.stack([x, np.cross(z, x), z], axis=2)), point["FCC"]


def _sensor_to_marker_frame(gyr: np.ndarray, imu_rate_hz: float, frames: Rotation, mocap_rate_hz: float):
    """Fixed rotation ``Q`` (sensor -> marker foot frame) from the angular velocities, and its RMS residual.

    The marker frame's angular velocity (central differences of its orientation, in its own
    frame) against the gyroscope resampled at the mocap instants: ``w_marker = Q w_sensor``.
    """
    n = len(frames)
    rates = (frames[:-2].inv() * frames[2:]).as_rotvec() * mocap_rate_hz / 2.0  # at samples 1..n-2
    t = np.arange(1, n - 1) / mocap_rate_hz
    t_imu = np.arange(gyr.shape[0]) / imu_rate_hz
    inside = t <= t_imu[-1]
    sensor = np.column_stack([np.interp(t[inside], t_imu, gyr[:, k]) for k in range(3)])
    q = fixed_rotation(sensor, rates[inside])
    residual = rates[inside] - sensor @ q.T
    return q, float(np.degrees(np.sqrt(np.mean(np.sum(residual ** 2, axis=1)))))


def _signed_heading_deg(a: np.ndarray, b: np.ndarray) -> float:
    """Signed angle (deg) from horizontal ``b`` to horizontal ``a`` about global +z (z-up frame)."""
    return float(np.degrees(np.arctan2(b[0] * a[1] - b[1] * a[0], a[:2] @ b[:2])))


#: The two forward axes of the gaitmap feet: the paper's plane fit and the foot's travel (rule 7).
GAITMAP_METHODS: dict[str, AutoOptions] = {
    METHOD_SAGITTAL: AutoOptions(quiet_window_s=GAITMAP_QUIET_WINDOW_S),
    METHOD_FOOT_TRAVEL: AutoOptions(foot_travel=True, quiet_window_s=GAITMAP_QUIET_WINDOW_S)}


def analyse_gaitmap(raw: RealRecording, rotated: RealRecording, mocap: pd.DataFrame, strides: pd.DataFrame) -> dict:
    """Feet: the automatic calibration from walking, its forward axis against the mocap walking direction.

    Each foot through :func:`analysis.method.auto.calibrate_recording` with quiet windows of
    :data:`GAITMAP_QUIET_WINDOW_S` (the only quiet stance, 1.8 s, is at the end; ``imu-calib
    calibrate --auto --quiet-window-s 1``); the units are the strides of its straight walking; the documented right
    axis is the hint.  Each foot is calibrated twice (:data:`GAITMAP_METHODS`): by the
    paper's plane fit and by the foot's travel (rule 7 of :mod:`analysis.method.auto`:
    strapdown integration between zero-velocity instants).  The forward axis ``x0`` is
    taken into the marker foot frame by the fixed rotation fitted between the gyroscope and
    the marker frame's angular velocity (:func:`fixed_rotation`), then into the mocap frame
    through the marker frame at each mocap sample of a unit, and its horizontal heading is
    compared with the heel's displacement over the same unit (the walking direction).  The
    toe-out (heel-to-toe axis against the same displacement) and gaitmap's own foot ``x``
    axis are reported beside it.

    Parameters
    ----------
    raw, rotated
        :func:`analysis.real.gaitmap.read_gaitmap` of the device frame and of the foot frame.
    mocap, strides
        :func:`~analysis.real.gaitmap.read_gaitmap_mocap`,
        :func:`~analysis.real.gaitmap.read_gaitmap_stride_events` (gaitmap's own stride
        events; only the toe-out table uses them).

    Returns
    -------
    dict
        ``results`` (sensor id -> AutoCalibration of the plane fit), ``travel_results`` (of
        the foot travel), ``feet`` (one row per foot and method), ``per_stride`` (one row per
        used unit and method), ``split_half`` (per foot and method), ``toe_out`` (per gaitmap
        stride).
    """
    fs = raw.sampling_rate_hz
    mocap_rate = 1.0 / float(np.median(np.diff(np.unique(mocap["time_s"]))))
    results, travel_results, feet, per_stride, halves = {}, {}, [], [], []
    for sensor_id in raw.sensors["sensor_id"]:
        info = _info(raw, sensor_id)
        acc, gyr = _arrays(raw, sensor_id)
        hint = parse_axis(info["right_axis"])
        frames, heel = _foot_frames(mocap, info["side"])
        q, residual = _sensor_to_marker_frame(gyr, fs, frames, mocap_rate)
        gaitmap_x = fixed_rotation(acc, np.array(rotated.acc[sensor_id])).T @ np.array([1.0, 0.0, 0.0])
        for method, options in GAITMAP_METHODS.items():  # loop over the two forward axes
            result = calibrate_recording(acc, gyr, fs, right_axis=hint, segment="foot", recording=raw.name,
                                         options=options)
            (results if method == METHOD_SAGITTAL else travel_results)[sensor_id] = result
            row = _row(result, sensor_id=sensor_id, side=info["side"])
            moments = _used_moments(acc, gyr, fs, result) if method == METHOD_SAGITTAL else []
            halves_row = split_half_coverage(result, moments) if method == METHOD_SAGITTAL else \
                _travel_split_half(result)
            if halves_row is not None:
                halves.append({"sensor_id": sensor_id, "side": info["side"], "method": method, **halves_row})
            if result.calibrated:
                stride_rows = _foot_per_unit(result, moments, q, frames, heel, fs, mocap_rate, gaitmap_x)
                for r in stride_rows:
                    r.update(sensor_id=sensor_id, side=info["side"], method=method)
                per_stride.extend(stride_rows)
                angles = pd.DataFrame(stride_rows)
                row.update({"gyr_fit_residual_deg_s": residual,
                            "x0_vs_walking_direction_deg": float(angles["x0_vs_walking_direction_deg"].mean())
                            if len(angles) else None,
                            "x0_vs_walking_direction_sd_deg": float(angles["x0_vs_walking_direction_deg"].std())
                            if len(angles) > 1 else None})
            feet.append(row)
    return {"results": results, "travel_results": travel_results, "feet": pd.DataFrame(feet),
            "per_stride": pd.DataFrame(per_stride), "split_half": pd.DataFrame(halves),
            "toe_out": pd.DataFrame(_toe_out(mocap, strides, fs))}


def _travel_split_half(result: AutoCalibration) -> dict | None:
    """Split-half of a foot-travel calibration: the strides' directions in time order, halves pooled apart."""
    if not result.calibrated or result.method != METHOD_FOOT_TRAVEL or result.walking.n_units < 2:
        return None
    found = result.walking
    used = result.used.reset_index(drop=True)
    order = np.argsort(used["start"].to_numpy(), kind="stable")
    angles = np.radians(found.unit_angles_deg[order])  # unit_angles_deg follow the used units' order
    half = len(angles) // 2
    means = [np.arctan2(np.sin(part).mean(), np.cos(part).mean()) for part in (angles[:half], angles[half:])]
    angle = float(abs(np.degrees((means[1] - means[0] + np.pi) % (2 * np.pi) - np.pi)))
    bound = None if found.bound_deg is None else SPLIT_HALF_BOUND_FACTOR * found.bound_deg
    return {"units_first": half, "units_second": len(angles) - half, "angle_deg": angle,
            "total_deg": found.bound_deg, "predicted_bound_deg": bound,
            "covered": None if bound is None else bool(angle <= bound)}


def _foot_per_unit(result: AutoCalibration, moments: list, q: np.ndarray, frames: Rotation, heel: np.ndarray,
                   fs: float, mocap_rate: float, gaitmap_x: np.ndarray) -> list[dict]:
    """Per used unit: x0 (all units, and the unit alone) and gaitmap's x against the heel's displacement.

    The unit alone: the plane fit of its moments (``moments``, in time order), or, for the
    foot travel, the stride's own travel direction.
    """
    x0 = result.matrix[0]
    rows = []
    used = result.used.reset_index(drop=True)
    if result.method == METHOD_FOOT_TRAVEL:
        found = result.walking
        turn = np.radians(found.unit_angles_deg)
        alone_axes = np.cos(turn)[:, None] * found.matrix[0] + np.sin(turn)[:, None] * found.matrix[1]
    order = np.argsort(used["start"].to_numpy(), kind="stable")
    for k, index in enumerate(order):  # loop over units, in time order
        unit = used.iloc[index]
        a, b = int(round(unit.start / fs * mocap_rate)), int(round(unit.stop / fs * mocap_rate))
        if b >= len(heel):
            continue
        progression = heel[b] - heel[a]
        through = frames[a:b].apply(np.tile(q @ x0, (b - a, 1))).mean(axis=0)
        if result.method == METHOD_FOOT_TRAVEL:
            alone = alone_axes[index]
        else:
            try:
                alone = calibrate_from_moments(result.vertical, moments[k], right_axis=result.matrix[1]).matrix[0]
            except CalibrationError:
                alone = None
        row = {"start_s": float(unit.start_s), "stop_s": float(unit.stop_s),
               "x0_vs_walking_direction_deg": _signed_heading_deg(through, progression),
               "gaitmap_x_vs_walking_direction_deg": _signed_heading_deg(
                   frames[a:b].apply(np.tile(q @ gaitmap_x, (b - a, 1))).mean(axis=0), progression),
               "stride_length_m": float(np.linalg.norm(progression[:2]))}
        if alone is not None:
            row["unit_x0_vs_walking_direction_deg"] = _signed_heading_deg(
                frames[a:b].apply(np.tile(q @ alone, (b - a, 1))).mean(axis=0), progression)
        rows.append(row)
    return rows


def _toe_out(mocap: pd.DataFrame, strides: pd.DataFrame, imu_rate_hz: float) -> list[dict]:
    """Per gaitmap stride: the heel-to-toe axis against the heel's displacement (deg, positive toward +y)."""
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


def gaitmap_per_stride_table(gaitmap_result: dict) -> pd.DataFrame:
    """The gaitmap feet per unit as mean ± SD per side and method: x0, gaitmap's x vs the walking direction, toe-out.

    Parameters
    ----------
    gaitmap_result : dict
        What :func:`analyse_gaitmap` returns (its ``per_stride`` and ``toe_out`` tables).

    Returns
    -------
    pandas.DataFrame
        Columns ``quantity``, ``side``, ``formatted`` (mean ± SD, 2 decimals) and ``n``.
    """
    per_stride, toe_out = gaitmap_result["per_stride"], gaitmap_result["toe_out"].rename(columns={"foot": "side"})
    methods = [(per_stride, "")] if "method" not in per_stride.columns else \
        [(group, f" [{method}]") for method, group in per_stride.groupby("method", sort=False)]
    parts = [part for frame, tag in methods for part in (
        (frame, "x0_vs_walking_direction_deg", f"x0 (all units) vs mocap walking direction (deg){tag}"),
        (frame, "unit_x0_vs_walking_direction_deg", f"x0 of the unit alone vs mocap walking direction (deg){tag}"))]
    parts += [
        (methods[0][0], "gaitmap_x_vs_walking_direction_deg", "gaitmap foot x vs mocap walking direction (deg)"),
        (toe_out, "foot_axis_vs_progression_deg", "mocap toe-out: heel-toe axis vs walking direction (deg)"),
    ]
    frames = [summarise(frame, ["side"], column, 2).assign(quantity=label) for frame, column, label in parts
              if column in frame.columns]
    return pd.concat(frames, ignore_index=True)[["quantity", "side", "formatted", "n"]]


# --- Mobilise-D ----------------------------------------------------------------------------


def analyse_mobgap(recordings: Sequence[RealRecording]) -> dict:
    """Lower back through the automatic pipeline: sit-to-stand transitions and strides, with the uncertainty.

    Parameters
    ----------
    recordings
        From :func:`analysis.real.mobilised.read_mobgap` (one sensor each).

    Returns
    -------
    dict
        ``summary`` (one row per recording: :meth:`AutoCalibration.as_row` and counts),
        ``results`` (name -> AutoCalibration), ``split_half``, ``bouts`` (``(name, bouts)``
        of the units table per recording, for the figure).
    """
    rows, results, halves, bouts = [], {}, [], []
    for recording in recordings:
        sensor_id = recording.sensors["sensor_id"].iloc[0]
        acc, gyr = _arrays(recording, sensor_id)
        fs = recording.sampling_rate_hz
        result = calibrate_recording(acc, gyr, fs, segment="lower_back", recording=recording.name)
        results[recording.name] = result
        units = result.units
        rows.append(_row(result, recording=recording.name,
                         quiet_bouts=int((units["kind"] == "quiet_stance").sum()),
                         transitions_found=int(units["kind"].isin(("sit_to_stand", "stand_to_sit",
                                                                   "transition")).sum())))
        row = split_half_coverage(result, _used_moments(acc, gyr, fs, result))
        if row is not None:
            halves.append({"recording": recording.name, **row})
        bouts.append((recording.name, _bouts_of(units, fs)))
    return {"summary": pd.DataFrame(rows), "results": results, "split_half": pd.DataFrame(halves), "bouts": bouts}


def _bouts_of(units: pd.DataFrame, fs: float) -> list[bt.Bout]:
    """The units table as bouts (accepted solid, left out hatched) for the bout figure."""
    kinds = {"stride": "walking"}
    return [bt.Bout(kinds.get(r.kind, r.kind), int(r.start), int(r.stop), float(r.start_s), float(r.stop_s), {},
                    "", accepted=bool(r.accepted) if r.role != "vertical" else None)
            for r in units.itertuples()]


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


def _bound(value) -> str:
    return "unknown (one unit)" if value is None or pd.isna(value) else f"±{value:.1f} deg"


def _coverage_text(halves: pd.DataFrame, label) -> str:
    if not len(halves):
        return "no sensor with 2 or more units"
    parts = []
    for r in halves.itertuples():
        bound = "no bound" if pd.isna(r.predicted_bound_deg) else \
            f"bound {r.predicted_bound_deg:.1f} -> {'covered' if r.covered else 'NOT covered'}"
        parts.append(f"{label(r)} {r.angle_deg:.1f} deg ({r.units_first}+{r.units_second} units; {bound})")
    return "; ".join(parts)


def _opensense_rows(result: dict) -> list[dict]:
    name = "OpenSense (8 Xsens)"
    rows = []
    vertical = result["vertical"]
    rows.append({"data set": name, "check": "quiet-stance vertical vs Xsens orientation vertical",
                 "result": f"median {vertical.angle_deg.median():.2f} deg, "
                           f"max {vertical.angle_deg.max():.2f} deg ({len(vertical)} sensors)"})
    table = result["calibration"]
    strides = result["strides"]
    ok = table[table.status == "calibrated"]
    refused = table[table.status != "calibrated"]
    short = lambda r: f"{r.segment}_{r.side[0]}"  # noqa: E731
    flag = lambda r: "" if r.method == METHOD_SAGITTAL else f", {r.method}"  # noqa: E731
    calibrated = ", ".join(f"{short(r)} ({r.n_units} units, {_bound(r.total_deg)}{flag(r)})" for r in ok.itertuples())
    refusals = "; ".join(f"{short(r)}: {_short(r.reason)}" for r in refused.itertuples())
    rows.append({"data set": name, "check": "automatic calibration (imu-calib calibrate --auto: calibrate_study_auto)",
                 "result": f"{len(ok)} of {len(table)} calibrated: {calibrated}; refused: {refusals} "
                           f"[{int(strides.kept.sum())} of {len(strides)} strides straight]"})
    hinge = result.get("knee_hinge", pd.DataFrame())
    if len(hinge):
        could = hinge[hinge.status == "calibrated"]
        parts = []
        for side, group in hinge.groupby("side", sort=True):
            first = group.iloc[0]
            text = f"{side} knee"
            if "joint_n_units" in group:
                text += (f": {int(first.joint_n_units)} strides, residual ratio {first.joint_residual_ratio:.2f}, "
                         f"excitation {first.joint_excitation:.2f}")
            text += ": " + ", ".join(_hinge_status(r, short) for r in group.itertuples())
            failed = group[group.status != "calibrated"]
            parts.append(text + (f" [{_short(failed.reason.iloc[0], 90)}]" if len(failed) else ""))
        rows.append({"data set": name, "check": "knee hinge over every stride incl. turns (a diagnostic) for the "
                                                "sides the pipeline left refused",
                     "result": f"{len(could)} sensor(s) would calibrate: " + "; ".join(parts)})
    headings = result["headings"]
    if len(headings):
        rows.append({"data set": name, "check": "forward axis x0 in the global frame, spread across limb sensors",
                     "result": f"max |deviation| {headings.deviation_deg.abs().max():.1f} deg "
                               f"over {len(headings)} sensors (Xsens heading itself good to ~10-15 deg indoors)"})
    walking = result["walking_direction"]
    for r in walking.itertuples():
        rows.append({"data set": name, "check": f"{r.segment}: walking direction (rule 6) vs limbs' heading",
                     "result": f"{r.vs_limbs_deg:+.1f} deg from the limbs' mean heading ({r.n_strides} strides, "
                               f"harmonic contrast {r.harmonic_contrast:.2f}, bound {_bound(r.bound_deg)}, "
                               f"pendulum score of the hint-signed axis {r.pendulum_score:+.2f}); "
                               f"{r.status}{': ' + _short(r.reason.split(': ')[-1]) if r.reason else ''}"})
    equi = result["equivariance"]
    if len(equi):
        by = equi.set_index("estimator")["max"]
        rows.append({"data set": name, "check": "rotation equivariance (20 random rotations)",
                     "result": f"coordinate-wise median off by up to {by.get('median', np.nan):.3f} deg; mean "
                               f"{_tiny(by.get('mean', np.nan))}, geometric median "
                               f"{_tiny(by.get('geometric_median', np.nan))}"})
    rows.append({"data set": name, "check": "split-half (first vs second half of the units) vs 2 x stated bound",
                 "result": _coverage_text(result["split_half"], short)})
    return rows


def _hinge_status(row, short) -> str:
    """One sensor's knee-hinge diagnostic: calibrated or refused, beside the pipeline's status."""
    if row.status == "calibrated":
        return f"{short(row)} calibrated ({_bound(row.total_deg)}; pipeline: {row.pipeline})"
    return f"{short(row)} refused (pipeline: {row.pipeline})"


def _gaitmap_rows(result: dict) -> list[dict]:
    name = "gaitmap (feet + mocap)"
    rows = []
    per = result["per_stride"]
    for foot in result["feet"].itertuples():
        label = f"{foot.side} foot ({foot.method})"
        if foot.status != "calibrated":
            rows.append({"data set": name, "check": label, "result": f"refused: {foot.reason}"})
            continue
        units = per[(per.side == foot.side) & (per.method == foot.method)]
        rows.append({"data set": name, "check": f"{label}: x0 vs mocap walking direction",
                     "result": f"{foot.x0_vs_walking_direction_deg:+.1f} ± {foot.x0_vs_walking_direction_sd_deg:.1f} "
                               f"deg over {len(units)} strides (x0 from {foot.n_units} units, "
                               f"{_bound(foot.total_deg)}; "
                               f"unit alone {units.unit_x0_vs_walking_direction_deg.std():.1f} deg SD); "
                               f"gaitmap foot x {units.gaitmap_x_vs_walking_direction_deg.mean():+.1f} deg; "
                               f"gyro-to-marker fit residual {foot.gyr_fit_residual_deg_s:.0f} deg/s RMS"})
    toe = result["toe_out"]
    if len(toe):
        rows.append({"data set": name, "check": "mocap toe-out (heel-toe axis vs walking direction; not an error)",
                     "result": ", ".join(f"{side} {g.foot_axis_vs_progression_deg.mean():+.1f} ± "
                                         f"{g.foot_axis_vs_progression_deg.std():.1f} deg"
                                         for side, g in toe.groupby("foot"))})
    rows.append({"data set": name, "check": "split-half (first vs second half of the units) vs 2 x stated bound",
                 "result": _coverage_text(result["split_half"], lambda r: f"{r.side} foot ({r.method})")})
    return rows


def _mobgap_rows(result: dict) -> list[dict]:
    name = "Mobilise-D (lower back)"
    rows = []
    for row in result["summary"].itertuples():
        if row.status == "calibrated":
            text = (f"calibrated from {row.n_units} of {row.n_candidates} units ({row.n_transitions} transitions, "
                    f"{row.n_strides} strides), {_bound(row.total_deg)}; sign {row.sign_rule}")
        else:
            text = f"refused: {_short(row.reason, 110)}"
        rows.append({"data set": name, "check": row.recording, "result": text})
    rows.append({"data set": name, "check": "split-half (first vs second half of the units) vs 2 x stated bound",
                 "result": _coverage_text(result["split_half"], lambda r: r.recording.split("_Test")[0])})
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
    the quiet stance, the turns and that sensor's units (accepted solid, left out hatched).
    Mobilise-D: every recording with a quiet-stance bout, with its units.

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
    fs = opensense_recording.sampling_rate_hz
    for sid in (opensense_result["turn_reference"], opensense_result["quiet_reference"]):
        result = opensense_result["results"][sid]
        info = _info(opensense_recording, sid)
        acc, gyr = _arrays(opensense_recording, sid)
        units = result.units[result.units["role"] == "motion"]
        panels.append({"title": f"OpenSense {info['segment']} ({info['side']}) {sid}",
                       "time_s": opensense_recording.time_s, "acc": acc, "gyr": gyr,
                       "bouts": [opensense_result["quiet"], *opensense_result["turns"], *_bouts_of(units, fs)]})
    by_name = {recording.name: recording for recording in mobgap_recordings}
    for name, found in mobgap_result["bouts"]:
        if not any(b.kind == "quiet_stance" for b in found):
            continue
        recording = by_name[name]
        acc, gyr = _arrays(recording, recording.sensor_ids[0])
        panels.append({"title": f"Mobilise-D {name}", "time_s": recording.time_s, "acc": acc, "gyr": gyr,
                       "bouts": list(found)})
    return panels
