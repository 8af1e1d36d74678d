"""Generate the default study: a simulated cohort that follows the paper's protocol.

``generate_study(out_dir, options)`` writes, in the layout of ``data/README.md``::

    <out_dir>/subjects.csv, sensors.csv, recordings.csv
    <out_dir>/recordings/<subject>/<test>_r<k>.parquet
    <out_dir>/truth/                 ground truth, never read by the analysis
        sensors.csv                  true 0_iR at quiet stance (rows x0, y0, z0; r11..r33)
        segments.csv                 true segment-to-body rotations at quiet stance
        mountings.csv                the sensor-on-segment mounting M, and its misalignment
        clock_offsets.csv            the lateral set's clock offset per recording
        trials.json                  every trial's random choices
        parameters.json              every simulation parameter, with the seed

Everything is drawn from ``numpy.random.default_rng([seed, subject, stream, ...])``, so a
seed gives byte-identical files and adding subjects leaves the earlier ones unchanged.
The study is written to a temporary folder and renamed into place: a failed run leaves
a previous study intact.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.spatial.transform import Rotation

from analysis import checks
from analysis.atomic import staged_folder
from analysis.errors import InputError
from analysis.frames import STANDARD_GRAVITY_M_S2
from analysis.layout import write_metadata_table, write_recording
from analysis.machine import usable_cores
from analysis.paper.published import table1
from analysis.protocol import MOTION_TESTS, STATIC_TEST
from analysis.simulate.body import Anthropometry, CoordinateTrajectories, forward_kinematics
from analysis.simulate.imu import (
    DeviceModel,
    device_readings,
    sensor_orientation,
    skin_imu_signals,
    specific_force_in_segment,
)
from analysis.simulate.protocol import (
    FEET_PLANTED_TESTS,
    SubjectStyle,
    TrialPlan,
    plant_feet,
    quiet_stance,
    seated_bow,
    seated_shank_lift,
    sit_to_stand,
    standing_bow,
    standing_leg_swing,
    walking,
)
from analysis.simulate.sensors import (
    MisalignmentModel,
    SensorSpec,
    lever_arm_m,
    nominal_mounting,
    outward_normal,
    paper_layout,
    right_axis_label,
)
from analysis.simulate.soft_tissue import SoftTissueParameters, soft_tissue_motion

#: The five subjects of the paper's Table 1 (read from :func:`analysis.paper.published.table1`).
PAPER_SUBJECTS = tuple(
    {"subject_id": row.subject, "age": int(row.age), "height_cm": float(row.height_cm),
     "weight_kg": float(row.weight_kg)}
    for row in table1().itertuples()
)

DEFAULT_SEED = 2016
DEFAULT_STUDY_NAME = "kong2016-sim"
REPETITIONS = 5
TEST_BUILDERS = dict(zip(
    MOTION_TESTS,
    (standing_bow, seated_bow, sit_to_stand, seated_shank_lift, standing_leg_swing, walking),
    strict=True,
))
_STREAM_SUBJECT, _STREAM_TRIAL, _STREAM_NOISE, _STREAM_EXTRA_SUBJECTS = 0, 1, 2, 3

#: Coordinates that move a segment out of the body's sagittal plane (or rotate a joint
#: axis out of it); zeroed in the ``sagittal_only`` variant.
OUT_OF_PLANE_COORDINATES = (
    "pelvis_tz", "pelvis_list", "pelvis_rotation", "lumbar_bending", "lumbar_rotation",
    "neck_bending", "neck_rotation", "hip_adduction_r", "hip_rotation_r", "subtalar_angle_r",
    "hip_adduction_l", "hip_rotation_l", "subtalar_angle_l",
)


@dataclass(frozen=True)
class DeviceNoise:
    """Residual errors of factory-calibrated MEMS IMUs, per axis.

    The paper calibrated offset, gain and misalignment before the experiment.  White noise
    of about 150 µg/√Hz and 0.01 (deg/s)/√Hz at 50 Hz bandwidth (typical of consumer MEMS
    datasheets, e.g. Bosch BMI160); biases after calibration of a few hundredths of m/s^2
    and a few tenths of deg/s.
    """

    acc_noise_m_s2: float = 0.012
    gyr_noise_rad_s: float = float(np.radians(0.1))
    acc_bias_sd_m_s2: float = 0.03
    gyr_bias_sd_rad_s: float = float(np.radians(0.3))
    adc_bits: int = 16


@dataclass(frozen=True)
class SimulationOptions:
    """Every knob of the simulated cohort (all recorded in ``truth/parameters.json``)."""

    seed: int = DEFAULT_SEED
    n_subjects: int = 5
    repetitions: int = REPETITIONS
    sampling_rate_hz: float = 100.0
    tests: tuple[str, ...] = tuple(TEST_BUILDERS)
    soft_tissue: bool = True
    device_errors: bool = True
    misalignment: bool = True
    clock_offset_max_s: float = 0.05
    noise: DeviceNoise = field(default_factory=DeviceNoise)
    misalignment_model: MisalignmentModel = field(default_factory=MisalignmentModel)
    soft_tissue_parameters: SoftTissueParameters = field(default_factory=SoftTissueParameters)
    soft_tissue_scale_sd: float = 0.3
    sagittal_only: bool = False

    def __post_init__(self) -> None:
        tests = tuple(str(t) for t in self.tests)
        unknown = sorted(set(tests) - set(TEST_BUILDERS) - {STATIC_TEST})
        if unknown:
            raise InputError(f"SimulationOptions.tests: unknown test(s) {unknown} (known: "
                             f"{STATIC_TEST} and {', '.join(TEST_BUILDERS)})")
        # the quiet stance is always recorded once per subject: naming it too must not repeat it
        object.__setattr__(self, "tests", tuple(dict.fromkeys(t for t in tests if t != STATIC_TEST)))

    def rigid(self) -> SimulationOptions:
        """The same cohort without artefacts, device errors or clock offsets (for tests)."""
        return replace(self, soft_tissue=False, device_errors=False, clock_offset_max_s=0.0)

    def sagittal(self) -> SimulationOptions:
        """Rigid, and every out-of-plane coordinate held at zero (:data:`OUT_OF_PLANE_COORDINATES`).

        Every segment then moves in planes parallel to the body's sagittal plane, so the
        paper's method must recover the true calibration exactly (a test of the pipeline).
        """
        return replace(self.rigid(), sagittal_only=True)


@dataclass(frozen=True)
class SimulatedSensor:
    """One sensor of a simulated subject, as drawn by :func:`make_subject`.

    Attributes
    ----------
    spec
        Where it is worn (the paper's layout, :func:`analysis.simulate.sensors.paper_layout`).
    mounting
        (3, 3) the actual mounting ``M``: its columns are the sensor axes in the segment
        frame (the nominal mounting, or one rotated by the drawn misalignment).
    misalignment_deg
        (3,) intrinsic ``XYZ`` Euler angles (deg) of the rotation from the nominal mounting
        to ``mounting``, about the sensor's own axes; zero without misalignment.
    device
        Its electronics: ranges, noise, biases, resolution.
    soft_tissue_scale
        Factor (> 0, log-normal) on every soft-tissue artefact amplitude of this sensor.
    """

    spec: SensorSpec
    mounting: np.ndarray
    misalignment_deg: np.ndarray
    device: DeviceModel
    soft_tissue_scale: float


@dataclass(frozen=True)
class SimulatedSubject:
    """One simulated subject: Table 1 values, body, way of moving, and sensors.

    Attributes
    ----------
    subject_id, age, height_cm, weight_kg
        The row of :func:`subject_table` (age in years, height in cm, weight in kg).
    index
        Position in the cohort (0-based); it selects the subject's random streams.
    anthropometry
        Segment lengths and sizes scaled from the height.
    style
        How the subject performs the protocol (drawn once).
    sensors
        The 18 sensors of the paper's layout, in layout order.
    """

    subject_id: str
    age: float
    height_cm: float
    weight_kg: float
    index: int
    anthropometry: Anthropometry
    style: SubjectStyle
    sensors: tuple[SimulatedSensor, ...]


def subject_table(options: SimulationOptions) -> list[dict]:
    """Table 1 for the first five subjects; further subjects drawn like them."""
    rows = [dict(row) for row in PAPER_SUBJECTS[: options.n_subjects]]
    rng = np.random.default_rng([options.seed, _STREAM_EXTRA_SUBJECTS])
    for index in range(len(rows), options.n_subjects):
        height = float(np.clip(rng.normal(173.8, 8.0), 150.0, 200.0))
        bmi = float(np.clip(rng.normal(25.0, 3.7), 17.0, 35.0))
        rows.append({
            "subject_id": f"S{index + 1}",
            "age": int(rng.integers(20, 31)),
            "height_cm": round(height, 1),
            "weight_kg": round(bmi * (height / 100.0) ** 2, 1),
        })
    return rows


def make_subject(row: dict, index: int, options: SimulationOptions) -> SimulatedSubject:
    """Draw one subject's style, sensor mountings, device errors and soft-tissue scales.

    Parameters
    ----------
    row : dict
        One row of :func:`subject_table` (``subject_id``, ``age``, ``height_cm``, ``weight_kg``).
    index : int
        The subject's position in the cohort (0-based): with ``options.seed`` it seeds the
        subject's own random stream, so adding subjects leaves earlier ones unchanged.
    options : SimulationOptions
        Which errors are switched on (``misalignment``, ``device_errors``) and their sizes.
        The random draws are made either way, so switching an error off changes nothing else.

    Returns
    -------
    SimulatedSubject
        The subject, with one :class:`SimulatedSensor` per sensor of the paper's layout.
    """
    rng = np.random.default_rng([options.seed, index, _STREAM_SUBJECT])
    style = SubjectStyle.draw(rng)
    sensors = []
    for spec in paper_layout():
        drawn = options.misalignment_model.draw(spec, rng)  # always drawn: same stream either way
        mounting = drawn if options.misalignment else nominal_mounting(spec)
        misalignment = _misalignment_deg(spec, mounting)
        noise = options.noise
        device = DeviceModel(
            acc_range_g=spec.acc_range_g,
            gyr_range_dps=spec.gyr_range_dps,
            acc_noise_m_s2=noise.acc_noise_m_s2 if options.device_errors else 0.0,
            gyr_noise_rad_s=noise.gyr_noise_rad_s if options.device_errors else 0.0,
            acc_bias_m_s2=rng.normal(0.0, noise.acc_bias_sd_m_s2, 3) * (1.0 if options.device_errors else 0.0),
            gyr_bias_rad_s=rng.normal(0.0, noise.gyr_bias_sd_rad_s, 3) * (1.0 if options.device_errors else 0.0),
            adc_bits=noise.adc_bits,
        )
        scale = float(np.exp(rng.normal(0.0, options.soft_tissue_scale_sd)))
        sensors.append(SimulatedSensor(spec, mounting, misalignment, device, scale))
    return SimulatedSubject(
        subject_id=row["subject_id"], age=row["age"], height_cm=row["height_cm"], weight_kg=row["weight_kg"],
        index=index, anthropometry=Anthropometry.from_height(row["height_cm"] / 100.0), style=style,
        sensors=tuple(sensors),
    )


def _misalignment_deg(spec: SensorSpec, mounting: np.ndarray) -> np.ndarray:
    return Rotation.from_matrix(nominal_mounting(spec).T @ mounting).as_euler("XYZ", degrees=True)


def _test_index(test: str) -> int:
    return 0 if test == STATIC_TEST else list(TEST_BUILDERS).index(test) + 1


def _hip_height_m(subject: SimulatedSubject) -> float:
    a = subject.anthropometry
    return a.ankle_height_m + a.shank_length_m + a.thigh_length_m


def trial_plan(subject: SimulatedSubject, test: str, repetition: int, options: SimulationOptions) -> TrialPlan:
    """The plan of one repetition (T0 is repetition 1 only)."""
    rng = np.random.default_rng([options.seed, subject.index, _STREAM_TRIAL, _test_index(test), repetition])
    if test == STATIC_TEST:
        return quiet_stance(subject.style, rng, hip_height_m=_hip_height_m(subject))
    builder = TEST_BUILDERS[test]
    if builder is standing_bow:
        return builder(subject.style, rng, hip_height_m=_hip_height_m(subject))
    return builder(subject.style, rng)


def _trajectories(plan: TrialPlan, time_s: np.ndarray, options: SimulationOptions, anthropometry):
    coords, context = plan.coordinates(time_s)
    if options.sagittal_only:
        coords = {name: q for name, q in coords.items() if name not in OUT_OF_PLANE_COORDINATES}
    if plan.test in FEET_PLANTED_TESTS:
        coords = plant_feet(plan, coords, time_s, anthropometry)
    trajectories = CoordinateTrajectories.from_dict(time_s, {k: v.as_tuple() for k, v in coords.items()})
    return trajectories, context


def _sensor_signals(subject, sensor, kinematics, context, sampling_rate_hz, options, *, with_orientation=False):
    spec = sensor.spec
    motion = kinematics[spec.model_segment]
    lever = lever_arm_m(spec, subject.anthropometry)
    sta = None
    if options.soft_tissue:
        sta = soft_tissue_motion(
            model_segment=spec.model_segment, side=spec.side if spec.side != "none" else "right",
            placement=spec.placement, outward_normal=outward_normal(spec),
            drive_m_s2=specific_force_in_segment(motion, lever), sampling_rate_hz=sampling_rate_hz,
            context=context, parameters=options.soft_tissue_parameters, scale=sensor.soft_tissue_scale,
        )
    acc, gyr = skin_imu_signals(motion, lever_arm_m=lever, mounting=sensor.mounting, soft_tissue=sta)
    if with_orientation:
        return acc, gyr, sensor_orientation(motion, mounting=sensor.mounting, soft_tissue=sta)
    return acc, gyr


def clock_offset_s(subject: SimulatedSubject, test: str, repetition: int, options: SimulationOptions) -> float:
    """Lateral-set clock offset of one recording: its sample k was taken at ``time_s[k] + offset``."""
    if options.clock_offset_max_s == 0:
        return 0.0
    rng = np.random.default_rng([options.seed, subject.index, _STREAM_NOISE, _test_index(test), repetition, 1])
    return float(rng.uniform(-options.clock_offset_max_s, options.clock_offset_max_s))


def simulate_recording(subject: SimulatedSubject, test: str, repetition: int, options: SimulationOptions):
    """One recording: ``(columns, plan, lateral_offset_s)``; columns in m/s^2 and rad/s."""
    plan = trial_plan(subject, test, repetition, options)
    fs = options.sampling_rate_hz
    n = int(round(plan.duration_s * fs))
    time_s = np.arange(n) / fs
    offset = clock_offset_s(subject, test, repetition, options)
    noise_rng = np.random.default_rng([options.seed, subject.index, _STREAM_NOISE, _test_index(test), repetition, 0])
    columns: dict[str, np.ndarray] = {"time_s": time_s}
    signals = {}
    for set_name, set_offset in (("frontal", 0.0), ("lateral", offset)):
        trajectories, context = _trajectories(plan, time_s + set_offset, options, subject.anthropometry)
        kinematics = forward_kinematics(subject.anthropometry, trajectories)
        for sensor in subject.sensors:
            if sensor.spec.set == set_name:
                signals[sensor.spec.sensor_id] = _sensor_signals(subject, sensor, kinematics, context, fs, options)
    for sensor in subject.sensors:  # noise drawn in layout order, independent of the sets
        acc, gyr = signals[sensor.spec.sensor_id]
        if options.device_errors:
            acc, gyr = device_readings(acc, gyr, sensor.device, noise_rng)
        else:
            acc, gyr = device_readings(acc, gyr, replace(sensor.device, adc_bits=64), noise_rng)
        sid = sensor.spec.sensor_id
        for k, axis in enumerate("xyz"):
            columns[f"{sid}.acc_{axis}"] = acc[:, k]
        for k, axis in enumerate("xyz"):
            columns[f"{sid}.gyr_{axis}"] = gyr[:, k]
    return columns, plan, offset


def true_calibrations(subject: SimulatedSubject, options: SimulationOptions) -> tuple[pd.DataFrame, pd.DataFrame]:
    """True 0_iR of every sensor and true segment orientations at quiet stance (no sway)."""
    style = replace(subject.style, sway_scale=0.0)
    plan = quiet_stance(style, np.random.default_rng(0), hip_height_m=_hip_height_m(subject), duration_s=1.0)
    time_s = np.arange(int(round(options.sampling_rate_hz))) / options.sampling_rate_hz
    trajectories, context = _trajectories(plan, time_s, options, subject.anthropometry)
    kinematics = forward_kinematics(subject.anthropometry, trajectories)
    sensor_rows, segment_rows = [], []
    for sensor in subject.sensors:
        *_, orientation = _sensor_signals(subject, sensor, kinematics, context, options.sampling_rate_hz,
                                          options, with_orientation=True)
        calibration = orientation[-1].as_matrix()  # sensor -> body: d_body = R d_sensor
        sensor_rows.append({"subject_id": subject.subject_id, "sensor_id": sensor.spec.sensor_id,
                            **_matrix_columns(calibration)})
    for name, motion in kinematics.items():
        segment_rows.append({"subject_id": subject.subject_id, "segment": name,
                             **_matrix_columns(motion.orientation[-1].as_matrix())})
    return pd.DataFrame(sensor_rows), pd.DataFrame(segment_rows)


def _matrix_columns(matrix: np.ndarray) -> dict[str, float]:
    return {f"r{i + 1}{j + 1}": float(matrix[i, j]) for i in range(3) for j in range(3)}


def sensors_table() -> pd.DataFrame:
    """The study's ``sensors.csv`` for the paper's layout (the same for every subject).

    Returns
    -------
    pandas.DataFrame
        One row per sensor: ``sensor_id``, ``set``, ``segment``, ``side``, ``right_axis``
        (the sensor axis nearest the subject's right for the nominal mounting, e.g. ``"+y"``),
        ``acc_unit`` (``m/s^2``), ``gyr_unit`` (``rad/s``), ``acc_range_g``,
        ``gyr_range_dps``, and the simulator's ``imu``, ``model_segment``, ``placement``.
    """
    rows = []
    for spec in paper_layout():
        rows.append({
            "sensor_id": spec.sensor_id, "set": spec.set, "segment": spec.segment, "side": spec.side,
            "right_axis": right_axis_label(spec), "acc_unit": "m/s^2", "gyr_unit": "rad/s",
            "acc_range_g": spec.acc_range_g, "gyr_range_dps": spec.gyr_range_dps,
            "imu": spec.imu, "model_segment": spec.model_segment, "placement": spec.placement,
        })
    return pd.DataFrame(rows)


def _json(value) -> str:
    def default(obj):
        if isinstance(obj, np.ndarray):
            return obj.tolist()
        if isinstance(obj, (np.floating, np.integer)):
            return obj.item()
        raise TypeError(f"not JSON serialisable: {type(obj)}")

    return json.dumps(value, indent=1, sort_keys=True, default=default) + "\n"


def generate_study(out_dir: str | Path, options: SimulationOptions = SimulationOptions(), *,
                   progress: bool = False, workers: int | None = 1) -> Path:
    """Write the simulated study (see the module docstring); returns its folder.

    Parameters
    ----------
    out_dir : str or Path
        The study folder (replaced whole when everything is written).
    options : SimulationOptions
        What to simulate.
    progress : bool
        Show a progress bar (tqdm).
    workers : int or None
        Processes simulating the recordings (each recording's random streams are seeded by its
        own key, so any number of workers writes the same bytes); ``None``: one per core this
        process may use (``python -m analysis.simulate`` and the benchmark's cohorts).

    Returns
    -------
    Path
        ``out_dir``.
    """
    out_dir = Path(out_dir)
    if workers is None:
        workers = usable_cores()
    workers = checks.non_negative_int(workers, "workers")
    if workers < 1:
        raise InputError(f"workers must be at least 1, got {workers}")
    with staged_folder(out_dir) as tmp:
        _write_cohort(tmp, options, progress=progress, name=out_dir.name, workers=workers)
    return out_dir


#: The subjects of the options last simulated in this process (a worker builds them once, from the options alone).
_SUBJECTS: dict = {}


def _subjects(options: SimulationOptions) -> list:
    if options not in _SUBJECTS:
        _SUBJECTS.clear()
        _SUBJECTS[options] = [make_subject(row, index, options) for index, row in enumerate(subject_table(options))]
    return _SUBJECTS[options]


def _simulated(job: tuple) -> tuple:
    """Simulate one recording and write its file (in any process): its duration, description and offset."""
    index, test, rep, options, path = job
    columns, plan, offset = simulate_recording(_subjects(options)[index], test, rep, options)
    write_recording(path, columns)
    return plan.duration_s, plan.description, offset


def _write_cohort(tmp: Path, options: SimulationOptions, *, progress: bool, name: str, workers: int = 1) -> None:
    """Everything :func:`generate_study` writes, into the staging folder ``tmp``."""
    (tmp / "truth").mkdir(parents=True)
    subjects = _subjects(options)
    write_metadata_table(tmp / "subjects.csv", pd.DataFrame(subject_table(options)))
    write_metadata_table(tmp / "sensors.csv", sensors_table())

    recordings, offsets, trials, truth_sensors, truth_segments, mountings = [], [], {}, [], [], []
    numbers = range(len(subjects))  # a job names its subject by number: a worker builds the subjects itself
    jobs = [(index, STATIC_TEST, 1) for index in numbers] + [
        (index, test, rep) for index in numbers for test in options.tests for rep in range(1, options.repetitions + 1)
    ]
    relatives = [f"recordings/{subjects[index].subject_id}/{test}_r{rep}.parquet" for index, test, rep in jobs]
    work = [(index, test, rep, options, tmp / relative) for (index, test, rep), relative in zip(jobs, relatives)]
    pool = None
    if workers > 1 and len(work) > 1:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        # spawn: fresh interpreters (a fork of a process whose Arrow or BLAS threads hold a lock can hang)
        pool = ProcessPoolExecutor(max_workers=min(workers, len(work)), mp_context=multiprocessing.get_context("spawn"))
        results = pool.map(_simulated, work, chunksize=1)  # in order
    else:
        results = map(_simulated, work)
    if progress:
        from tqdm.auto import tqdm

        results = tqdm(results, total=len(work), desc=f"simulate {name}")
    try:
        done = list(zip(jobs, relatives, results))
    finally:
        if pool is not None:
            pool.shutdown(cancel_futures=True)
    for (index, test, rep), relative, (duration_s, description, offset) in done:
        subject = subjects[index]
        recordings.append({"subject_id": subject.subject_id, "test": test, "repetition": rep,
                           "file": relative, "sampling_rate_hz": options.sampling_rate_hz})
        offsets.append({"subject_id": subject.subject_id, "test": test, "repetition": rep,
                        "lateral_clock_offset_s": offset})
        trials[f"{subject.subject_id}/{test}/r{rep}"] = {"duration_s": duration_s, **description}
    for subject in subjects:
        sensors_truth, segments_truth = true_calibrations(subject, options)
        truth_sensors.append(sensors_truth)
        truth_segments.append(segments_truth)
        for sensor in subject.sensors:
            mountings.append({"subject_id": subject.subject_id, "sensor_id": sensor.spec.sensor_id,
                              **{f"m{i + 1}{j + 1}": float(sensor.mounting[i, j]) for i in range(3) for j in range(3)},
                              "misalignment_x_deg": sensor.misalignment_deg[0],
                              "misalignment_y_deg": sensor.misalignment_deg[1],
                              "misalignment_z_deg": sensor.misalignment_deg[2],
                              "soft_tissue_scale": sensor.soft_tissue_scale,
                              "acc_bias_x_m_s2": sensor.device.acc_bias_m_s2[0],
                              "acc_bias_y_m_s2": sensor.device.acc_bias_m_s2[1],
                              "acc_bias_z_m_s2": sensor.device.acc_bias_m_s2[2]})
    write_metadata_table(tmp / "recordings.csv", pd.DataFrame(recordings))
    write_metadata_table(tmp / "truth" / "sensors.csv", pd.concat(truth_sensors, ignore_index=True))
    write_metadata_table(tmp / "truth" / "segments.csv", pd.concat(truth_segments, ignore_index=True))
    write_metadata_table(tmp / "truth" / "mountings.csv", pd.DataFrame(mountings))
    write_metadata_table(tmp / "truth" / "clock_offsets.csv", pd.DataFrame(offsets))
    (tmp / "truth" / "trials.json").write_text(_json(trials), encoding="utf-8")
    parameters = {
        "generator": "analysis.simulate.cohort.generate_study",
        "options": asdict(options),
        "gravity_m_s2": STANDARD_GRAVITY_M_S2,
        "subjects": {s.subject_id: {"style": asdict(s.style), "anthropometry": {
            f.name: getattr(s.anthropometry, f.name) for f in fields(s.anthropometry) if f.name != "sections"}}
            for s in subjects},
        "conventions": {
            "truth/sensors.csv": "r_ij of 0_iR: rows x0 (forward), y0 (right), z0 (down) in the sensor frame; "
                                 "d_body = R d_sensor; the body frame is the subject's at quiet stance (T0)",
            "truth/clock_offsets.csv": "lateral-set sample k was taken at time_s[k] + lateral_clock_offset_s",
        },
    }
    (tmp / "truth" / "parameters.json").write_text(_json(parameters), encoding="utf-8")
