"""The rigid aluminium-box experiment of the paper's Tables 4-5, simulated.

Both sets of nine IMUs are strapped to a rigid box: the frontal/back set on its front
face, the lateral set on its right face, IMU k of both sets at the same height (one row of
the face grid per IMU group).  The box frame is the "body" frame: x out of the front face,
y out of the right face, z down.  Tests, each repetition a recording with still periods:

* ``T0``: the box at rest on a table (the vertical);
* ``B1``: a tilt forward about the bottom front edge (an axis along y through the edge),
  up to 30-50 deg and back;
* ``B2``: a random rotation of the hand-held box: yaw, pitch and roll as sums of three
  sines each (20-35 deg RMS-ish amplitude, 0.2-0.6 Hz: slow hand rotations, chosen a
  priori, not fitted to the paper) with the box centre moving by a few centimetres.

The sensors move with the box exactly (no soft tissue); device errors and the two clocks
are as in the human cohort.  The paper calibrated from the five ``B1`` repetitions and
applied the matrices to ``B1`` and ``B2``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from scipy.spatial.transform import Rotation

from analysis.atomic import staged_folder
from analysis.layout import write_metadata_table, write_recording
from analysis.protocol import BOX_TESTS, STATIC_TEST
from analysis.simulate.body import Anthropometry, CoordinateTrajectories, forward_kinematics
from analysis.simulate.cohort import SimulationOptions, _json, _matrix_columns
from analysis.simulate.imu import DeviceModel, device_readings, skin_imu_signals
from analysis.simulate.rigid import SegmentMotion
from analysis.simulate.sensors import paper_layout
from analysis.simulate.trajectory import pulse, sum_of_sines

#: Box size (x depth, y width, z height), m: an aluminium case of 40 x 30 x 25 cm.
BOX_SIZE_M = np.array([0.30, 0.40, 0.25])
BOX_STUDY_SUFFIX = "-box"
STILL_S = 1.5
_STREAM_BOX = 7


def _face_position(imu: int, face: str) -> np.ndarray:
    """Sensor position relative to the box centre: a 3 x 3 grid on the face, IMU 1..9."""
    row, column = divmod(imu - 1, 3)
    half = BOX_SIZE_M / 2.0
    height = (row - 1) * 0.3 * BOX_SIZE_M[2]  # rows at -30 %, 0, +30 % of the height
    across = (column - 1) * 0.3
    if face == "front":
        return np.array([half[0], across * BOX_SIZE_M[1], height])
    return np.array([across * BOX_SIZE_M[0], half[1], height])


def _face_mounting(face: str, rng: np.random.Generator, misalignment_deg: float) -> np.ndarray:
    """Sensor axes in the box frame: z out of the face, x up, y = z × x; small tilt."""
    z_axis = np.array([1.0, 0.0, 0.0]) if face == "front" else np.array([0.0, 1.0, 0.0])
    x_axis = np.array([0.0, 0.0, -1.0])
    nominal = np.column_stack([x_axis, np.cross(z_axis, x_axis), z_axis])
    return nominal @ Rotation.from_euler("XYZ", rng.normal(0.0, misalignment_deg, 3), degrees=True).as_matrix()


def box_sensors(options: SimulationOptions) -> list[dict]:
    """The 18 box sensors: id, set, IMU, face, position, mounting, device."""
    rng = np.random.default_rng([options.seed, _STREAM_BOX])
    sensors = []
    for spec in paper_layout():
        face = "front" if spec.set == "frontal" else "lateral"
        noise = options.noise
        errors = 1.0 if options.device_errors else 0.0
        sensors.append({
            "spec": spec,
            "face": face,
            "position_m": _face_position(spec.imu, face),
            "mounting": _face_mounting(face, rng, 2.0 if options.misalignment else 0.0),
            "device": DeviceModel(
                acc_range_g=spec.acc_range_g, gyr_range_dps=spec.gyr_range_dps,
                acc_noise_m_s2=noise.acc_noise_m_s2 * errors, gyr_noise_rad_s=noise.gyr_noise_rad_s * errors,
                acc_bias_m_s2=rng.normal(0.0, noise.acc_bias_sd_m_s2, 3) * errors,
                gyr_bias_rad_s=rng.normal(0.0, noise.gyr_bias_sd_rad_s, 3) * errors,
                adc_bits=noise.adc_bits if options.device_errors else 64,
            ),
        })
    return sensors


def _edge_motion(time_s: np.ndarray, rng_values: dict) -> tuple[SegmentMotion, np.ndarray]:
    """Tilt about the bottom front edge.

    Returns the motion of a frame at the edge, and the edge's position relative to the box
    centre.
    """
    amplitude = rng_values["amplitude_rad"]
    shape = pulse(time_s, STILL_S, rng_values["rise_s"], rng_values["hold_s"], rng_values["fall_s"])
    angle = shape * (-amplitude)  # forward tilt: the top goes forward, rotation about -y
    axis = np.array([0.0, 1.0, 0.0])
    motion = SegmentMotion(
        time_s=time_s,
        orientation=Rotation.from_rotvec(angle.value[:, None] * axis),
        angular_velocity_rad_s=angle.rate[:, None] * axis,
        angular_acceleration_rad_s2=angle.accel[:, None] * axis,
        pivot_acceleration_m_s2=np.zeros((time_s.size, 3)),
    )
    edge = np.array([BOX_SIZE_M[0] / 2.0, 0.0, BOX_SIZE_M[2] / 2.0])
    return motion, edge


def _random_motion(time_s: np.ndarray, rng_values: dict) -> SegmentMotion:
    """Hand-held random rotation.

    The box is the root segment of the body model's chain (pelvis coordinates as
    yaw/pitch/roll and translation), for exact kinematics.
    """
    envelope = pulse(time_s, STILL_S, 0.8, rng_values["duration_s"] - 1.6, 0.8)
    coords = {}
    for name, values in rng_values["angles"].items():
        coords[name] = (envelope * sum_of_sines(time_s, *values)).as_tuple()
    for name, values in rng_values["translations"].items():
        coords[name] = (envelope * sum_of_sines(time_s, *values)).as_tuple()
    trajectories = CoordinateTrajectories.from_dict(time_s, coords)
    return forward_kinematics(Anthropometry.from_height(1.75), trajectories)["pelvis"]


def _plan(test: str, repetition: int, options: SimulationOptions) -> dict:
    # T0 draws from stream 2 too
    rng = np.random.default_rng([options.seed, _STREAM_BOX, 1 if test == "B1" else 2, repetition])
    if test == STATIC_TEST:
        return {"duration_s": 10.0}
    if test == "B1":
        rise, hold, fall = rng.uniform(1.0, 1.6), rng.uniform(0.3, 0.8), rng.uniform(1.0, 1.6)
        return {"amplitude_rad": float(np.radians(rng.uniform(30.0, 50.0))), "rise_s": rise, "hold_s": hold,
                "fall_s": fall, "duration_s": 2 * STILL_S + rise + hold + fall}
    duration = float(rng.uniform(5.0, 7.0))

    def sines(amplitude, n=3):
        return (list(rng.uniform(0.3, 1.0, n) * amplitude / np.sqrt(n)), list(rng.uniform(0.2, 0.6, n)),
                list(rng.uniform(0.0, 2 * np.pi, n)))

    angles = {name: sines(np.radians(rng.uniform(20.0, 35.0)))
              for name in ("pelvis_tilt", "pelvis_list", "pelvis_rotation")}
    translations = {name: sines(0.04) for name in ("pelvis_tx", "pelvis_ty", "pelvis_tz")}
    return {"duration_s": duration + 2 * STILL_S, "angles": angles, "translations": translations}


def _box_motion(test: str, plan: dict, time_s: np.ndarray) -> tuple[SegmentMotion, np.ndarray]:
    """Motion of the frame the sensor positions are measured from.

    Returns that motion and the frame's origin relative to the box centre.
    """
    if test == "B1":
        return _edge_motion(time_s, plan)
    if test == "B2":
        return _random_motion(time_s, plan), np.zeros(3)
    n = time_s.size
    still = SegmentMotion(time_s, Rotation.identity(n), np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3)))
    return still, np.zeros(3)


def generate_box_study(out_dir: str | Path, options: SimulationOptions = SimulationOptions()) -> Path:
    """Write the box experiment as a study (same layout; ``truth/`` with the box calibration)."""
    out_dir = Path(out_dir)
    with staged_folder(out_dir) as tmp:
        _write_box(tmp, options)
    return out_dir


def _write_box(tmp: Path, options: SimulationOptions) -> None:
    """Everything :func:`generate_box_study` writes, into the staging folder ``tmp``."""
    (tmp / "truth").mkdir(parents=True)
    sensors = box_sensors(options)
    write_metadata_table(tmp / "subjects.csv",
                         pd.DataFrame([{"subject_id": "BOX", "age": "", "height_cm": "", "weight_kg": ""}]))
    write_metadata_table(tmp / "sensors.csv", pd.DataFrame([{
        "sensor_id": s["spec"].sensor_id, "set": s["spec"].set, "segment": "box", "side": "none",
        "right_axis": "+y" if s["face"] == "front" else "+z", "acc_unit": "m/s^2", "gyr_unit": "rad/s",
        "acc_range_g": s["spec"].acc_range_g, "gyr_range_dps": s["spec"].gyr_range_dps,
        "imu": s["spec"].imu, "model_segment": "box", "placement": s["face"],
    } for s in sensors]))
    fs = options.sampling_rate_hz
    recordings, offsets, truth = [], [], []
    jobs = [(STATIC_TEST, 1)] + [(test, rep) for test in BOX_TESTS for rep in range(1, options.repetitions + 1)]
    for test, rep in jobs:
        plan = _plan(test, rep, options)
        time_s = np.arange(int(round(plan["duration_s"] * fs))) / fs
        rng = np.random.default_rng([options.seed, _STREAM_BOX, 9, len(recordings)])
        offset = float(rng.uniform(-options.clock_offset_max_s, options.clock_offset_max_s)) \
            if options.clock_offset_max_s > 0 else 0.0
        columns = {"time_s": time_s}
        for sensor in sensors:
            set_offset = offset if sensor["spec"].set == "lateral" else 0.0
            motion, origin = _box_motion(test, plan, time_s + set_offset)
            acc, gyr = skin_imu_signals(motion, lever_arm_m=sensor["position_m"] - origin,
                                        mounting=sensor["mounting"])
            acc, gyr = device_readings(acc, gyr, sensor["device"], rng)
            sid = sensor["spec"].sensor_id
            for k, axis in enumerate("xyz"):
                columns[f"{sid}.acc_{axis}"] = acc[:, k]
            for k, axis in enumerate("xyz"):
                columns[f"{sid}.gyr_{axis}"] = gyr[:, k]
        relative = f"recordings/BOX/{test}_r{rep}.parquet"
        write_recording(tmp / relative, columns)
        recordings.append({"subject_id": "BOX", "test": test, "repetition": rep, "file": relative,
                           "sampling_rate_hz": fs})
        offsets.append({"subject_id": "BOX", "test": test, "repetition": rep, "lateral_clock_offset_s": offset})
    for sensor in sensors:
        truth.append({"subject_id": "BOX", "sensor_id": sensor["spec"].sensor_id,
                      **_matrix_columns(sensor["mounting"])})
    write_metadata_table(tmp / "recordings.csv", pd.DataFrame(recordings))
    write_metadata_table(tmp / "truth" / "sensors.csv", pd.DataFrame(truth))
    write_metadata_table(tmp / "truth" / "clock_offsets.csv", pd.DataFrame(offsets))
    (tmp / "truth" / "parameters.json").write_text(_json({
        "generator": "analysis.simulate.box.generate_box_study",
        "options": {"seed": options.seed, "repetitions": options.repetitions, "sampling_rate_hz": fs,
                    "device_errors": options.device_errors, "clock_offset_max_s": options.clock_offset_max_s},
        "box_size_m": BOX_SIZE_M, "positions_m": {s["spec"].sensor_id: s["position_m"] for s in sensors},
        "plans": {f"{t}/r{r}": _plan(t, r, options) for t, r in jobs},
    }), encoding="utf-8")


__all__ = ["BOX_SIZE_M", "generate_box_study", "box_sensors"]
