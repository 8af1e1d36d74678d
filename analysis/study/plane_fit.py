"""Figure 2's question: whether adding the negated samples (a plane through the origin) helps.

The paper fits the sagittal plane by PCA on the accelerations together with their
negatives, i.e. through the origin (:func:`analysis.method.calibration.fit_plane` on the
uncentred second moment).  Plain PCA fits the plane through the samples' centroid.
:func:`plane_normals` gives both normals, :func:`plane_normal_errors` their angles to the
true medial-lateral axis of a simulated sensor.

Whether the origin helps is a property of the motion, so :func:`plane_fit_sweep` asks it of
simulated swings with a known normal (:func:`swing_specific_force`: lever arm, range of motion,
out-of-plane share, and three kinds of out-of-plane motion), :func:`sweep_regimes` counts where
each fit wins, :func:`sample_position` places a recording on the sweep's axes and
:func:`fits_verdict` says in one sentence what a recording's two errors show.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from analysis import checks
from analysis.errors import InputError
from analysis.frames import STANDARD_GRAVITY_M_S2
from analysis.layout import Study
from analysis.method.calibration import fit_plane
from analysis.method.rotations import vector_angle_deg
from analysis.study.reduce import SegmentationSettings, sensor_masks

#: The two fits of Figure 2, in its panel order: label of each row of :func:`plane_normal_errors`.
FITS: dict[str, str] = {
    "centroid": "(a) without -a: plane through the centroid",
    "origin": "(b) with -a: plane through the origin (paper)",
}

#: Column of :func:`plane_normal_errors` holding the angle.
ERROR_COLUMN = "angle to the true medial-lateral axis (deg)"


def motion_samples(study: Study, subject_id: str, sensor_id: str, test: str, repetition: int, *,
                   settings: SegmentationSettings = SegmentationSettings()) -> np.ndarray:
    """The specific force of one sensor in one recording, kept by the Figure 5 segmentation.

    Returns
    -------
    numpy.ndarray
        (N, 3), sensor frame, m/s^2: the samples the calibration of that repetition uses.
    """
    recording = study.load_recording(subject_id, test, repetition)
    mask = sensor_masks(recording, study.sensors, settings=settings)[sensor_id]
    return np.asarray(recording.acc[sensor_id])[mask]


#: Figure 2's example, the paper's: a shank in walking, the first subject with one, repetition 1;
#: sides, sets and tests in order of preference (any other set after these, sorted).
FIGURE02_SEGMENT = "shank"
FIGURE02_SIDES: tuple[str, ...] = ("right", "left")
FIGURE02_SETS: tuple[str, ...] = ("frontal", "lateral")
FIGURE02_TESTS: tuple[str, ...] = ("T4", "T5", "T6")


@dataclass(frozen=True)
class PlaneFitExample:
    """The recording Figure 2 shows: one sensor's samples kept by the Figure 5 segmentation.

    Attributes
    ----------
    subject_id, sensor_id, test, repetition
        Which recording and sensor.
    samples
        (N, 3) specific force, sensor frame, m/s^2 (:func:`motion_samples`).
    true_calibration
        The true ``0_iR`` of the sensor on a simulated study, else ``None``.
    """

    subject_id: str
    sensor_id: str
    test: str
    repetition: int
    samples: np.ndarray
    true_calibration: np.ndarray | None = None

    @property
    def title(self) -> str:
        """``"<sensor>, <subject> <test> repetition <n>"``."""
        return f"{self.sensor_id}, {self.subject_id} {self.test} repetition {self.repetition}"


def figure02_example(study: Study, truth=None, *, repetition: int = 1,
                     settings: SegmentationSettings = SegmentationSettings()) -> PlaneFitExample | None:
    """Figure 2's example on a study: a :data:`FIGURE02_SEGMENT` sensor in a walking test.

    Parameters
    ----------
    study : Study
        The study.
    truth : dict, optional
        ``(subject_id, sensor_id) -> 0_iR`` (:func:`analysis.study.truth.read_true_calibrations`).
    repetition : int
        The repetition shown.
    settings : SegmentationSettings
        The segmentation.

    Returns
    -------
    PlaneFitExample or None
        The first subject (in ``subjects.csv`` order) with a recording of one of
        :data:`FIGURE02_TESTS` (in that order) and a shank sensor (sides
        :data:`FIGURE02_SIDES`, sets :data:`FIGURE02_SETS` first); ``None`` when the study has
        none.
    """
    sensors = study.sensors[study.sensors["segment"] == FIGURE02_SEGMENT]
    sets = [*FIGURE02_SETS, *sorted(set(sensors["set"]) - set(FIGURE02_SETS))]
    ranked = sorted(sensors.itertuples(index=False),
                    key=lambda row: (FIGURE02_SIDES.index(row.side) if row.side in FIGURE02_SIDES
                                     else len(FIGURE02_SIDES), sets.index(row.set)))
    if not ranked:
        return None
    recorded = set(zip(study.recordings["subject_id"], study.recordings["test"],
                       study.recordings["repetition"].astype(int)))
    for subject in study.subjects["subject_id"]:
        for test in FIGURE02_TESTS:
            if (subject, test, int(repetition)) in recorded:
                sensor_id = ranked[0].sensor_id
                true = None if truth is None else truth.get((subject, sensor_id))
                return PlaneFitExample(str(subject), sensor_id, test, int(repetition),
                                       motion_samples(study, subject, sensor_id, test, repetition, settings=settings),
                                       None if true is None else np.asarray(true, dtype=float))
    return None


def plane_normals(samples) -> dict[str, np.ndarray]:
    """Unit normals of the plane fitted to ``samples`` through their centroid and through 0.

    Parameters
    ----------
    samples
        (N, 3) accelerations, any frame.

    Returns
    -------
    dict
        ``"centroid"``: the least-variance direction of the centred samples (plain PCA);
        ``"origin"``: that of the samples with their negatives, the paper's fit (eigenvector
        of the smallest eigenvalue of ``sum(a a^T)``).  Signs are arbitrary.
    """
    samples = np.asarray(samples, dtype=float)
    centred = samples - samples.mean(axis=0)
    return {"centroid": np.linalg.svd(centred, full_matrices=False)[2][2],
            "origin": fit_plane(samples.T @ samples)[1][:, 2]}


def axis_angle_deg(normal, axis) -> float:
    """Angle between the lines of two unit vectors, sign-free.

    Parameters
    ----------
    normal, axis
        Unit 3-vectors (a plane normal's sign is arbitrary).

    Returns
    -------
    float
        The angle between the lines in degrees, 0-90 (:func:`analysis.method.rotations.vector_angle_deg`).
    """
    return vector_angle_deg(normal, axis, sign_free=True)


def plane_normal_errors(samples, true_calibration) -> pd.DataFrame:
    """Angle of each fit's normal (:func:`plane_normals`) to the true medial-lateral axis.

    Parameters
    ----------
    samples
        (N, 3) specific force of one sensor during a sagittal motion, sensor frame.
    true_calibration
        The sensor's true ``0_iR`` (rows: body axes in the sensor frame); its second row
        is ``i_y0``, the medial-lateral axis the plane normal estimates.

    Returns
    -------
    pandas.DataFrame
        ``fit`` (the labels of :data:`FITS`) and :data:`ERROR_COLUMN`, one row per fit.
    """
    true_y = np.asarray(true_calibration, dtype=float)[1]
    normals = plane_normals(samples)
    return pd.DataFrame([{"fit": label, ERROR_COLUMN: axis_angle_deg(normals[key], true_y)}
                         for key, label in FITS.items()])




# --- the sweep: when does the plane through the origin beat the plane through the centroid? ---

#: The three ways a swing leaves the sagittal plane (:func:`swing_specific_force`), in the sweep's order.
OUT_OF_PLANE_KINDS: dict[str, str] = {
    "wobble": "wobble: roll oscillating in quadrature with the swing",
    "tilted axis": "tilted axis: swing about a horizontal axis turned from y",
    "rolled segment": "rolled segment: swing about y, y tilted from horizontal",
}


@dataclass(frozen=True)
class SweepOptions:
    """The grid and the fixed conditions of :func:`plane_fit_sweep`.

    Attributes
    ----------
    lever_arms_m
        Distances of the sensor from the pivot, along the segment (its z axis, down), m.
    ranges_of_motion_deg
        Peak-to-peak swing about the segment's y axis, deg.
    out_of_plane_shares
        RMS of the out-of-plane angle over the RMS of the swing angle (see
        :func:`swing_specific_force`); 0 is a pure sagittal swing.
    kinds
        Keys of :data:`OUT_OF_PLANE_KINDS`.
    frequency_hz, cycles, sampling_rate_hz
        The swing: ``cycles`` whole sine cycles at ``frequency_hz``.
    acc_noise_m_s2
        White noise added to every axis of every sample (standard deviation).
    seed
        Seeds the noise (one Generator, the same noise for every grid point).
    """

    lever_arms_m: tuple[float, ...] = (0.0, 0.25, 0.5)
    ranges_of_motion_deg: tuple[float, ...] = (5.0, 10.0, 20.0, 40.0, 60.0, 90.0, 120.0)
    out_of_plane_shares: tuple[float, ...] = (0.0, 0.05, 0.1, 0.2, 0.3, 0.5)
    kinds: tuple[str, ...] = tuple(OUT_OF_PLANE_KINDS)
    frequency_hz: float = 0.5
    cycles: int = 4
    sampling_rate_hz: float = 100.0
    acc_noise_m_s2: float = 0.05
    seed: int = 2016

    def __post_init__(self) -> None:
        for name in ("lever_arms_m", "ranges_of_motion_deg", "out_of_plane_shares"):
            values = getattr(self, name)
            if not values:
                raise InputError(f"SweepOptions.{name} must not be empty")
            for value in values:
                checks.positive(value, f"SweepOptions.{name}", allow_zero=name != "ranges_of_motion_deg")
        if unknown := [k for k in self.kinds if k not in OUT_OF_PLANE_KINDS]:
            raise InputError(f"SweepOptions.kinds: unknown {unknown}; known: {list(OUT_OF_PLANE_KINDS)}")
        checks.positive(self.frequency_hz, "SweepOptions.frequency_hz")
        checks.sampling_rate(self.sampling_rate_hz)
        if checks.non_negative_int(self.cycles, "SweepOptions.cycles") < 1:
            raise InputError(f"SweepOptions.cycles must be at least 1, got {self.cycles}")
        checks.positive(self.acc_noise_m_s2, "SweepOptions.acc_noise_m_s2", allow_zero=True)


def _axis_rotations(axis: int, angle_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rotation matrices about a coordinate axis and their first two derivatives in the angle."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    rotation = np.zeros(np.shape(angle_rad) + (3, 3))
    first, second = np.zeros_like(rotation), np.zeros_like(rotation)
    rotation[..., axis, axis] = 1.0
    rotation[..., i, i] = rotation[..., j, j] = c
    rotation[..., i, j], rotation[..., j, i] = -s, s
    first[..., i, i] = first[..., j, j] = -s
    first[..., i, j], first[..., j, i] = -c, c
    second[..., i, i] = second[..., j, j] = -c
    second[..., i, j], second[..., j, i] = s, -s
    return rotation, first, second


def swing_specific_force(kind: str, *, lever_arm_m: float, range_of_motion_deg: float, out_of_plane_share: float,
                         frequency_hz: float = 0.5, cycles: int = 4,
                         sampling_rate_hz: float = 100.0) -> tuple[np.ndarray, np.ndarray]:
    """What an ideal accelerometer on a swinging segment reads, in the segment's own frame.

    The segment (frame x forward, y right, z down; at rest the world frame, gravity ``(0, 0, +g)``)
    hangs from a fixed pivot; the sensor sits ``lever_arm_m`` below it on the segment's z axis.
    It swings ``φ(t) = (θ/2) sin(2π f t)`` (``θ = range_of_motion_deg``), with an out-of-plane
    part of share ``s = out_of_plane_share`` (RMS of the out-of-plane angle over RMS of ``φ``):

    * ``"wobble"``: ``R = R_y(φ) R_x(ψ)``, ``ψ = s (θ/2) cos(2π f t)``, a roll in quadrature
      (the samples thicken out of the plane; their mean stays in it);
    * ``"tilted axis"``: ``R = R_z(τ) R_y(φ) R_z(τ)^T``, ``tan τ = s``: a swing about a horizontal
      axis turned by τ from y (the plane through 0 is not the sagittal one; no fit can tell);
    * ``"rolled segment"``: ``R = R_x(β) R_y(φ)``, ``β = s (θ/2)/√2``: a swing about the
      segment's y axis, itself tilted by β from the horizontal (gravity keeps a constant
      component along y: the plane is the sagittal one, offset from 0).

    The true medial-lateral axis is the segment's y axis in every case.

    Returns
    -------
    time_s : numpy.ndarray
        (N,) ``cycles`` whole cycles.
    specific_force : numpy.ndarray
        (N, 3) ``R^T (d²(R r)/dt² - g)``, m/s^2, segment frame (at rest ``(0, 0, -g)``: up).
    """
    if kind not in OUT_OF_PLANE_KINDS:
        raise InputError(f"kind: unknown {kind!r}; known: {list(OUT_OF_PLANE_KINDS)}")
    checks.positive(lever_arm_m, "lever_arm_m", allow_zero=True)
    checks.positive(range_of_motion_deg, "range_of_motion_deg")
    share = checks.positive(out_of_plane_share, "out_of_plane_share", allow_zero=True)
    rate = checks.sampling_rate(sampling_rate_hz)
    omega = 2.0 * np.pi * checks.positive(frequency_hz, "frequency_hz")
    time_s = np.arange(int(round(cycles * rate / frequency_hz))) / rate
    amplitude = np.radians(range_of_motion_deg) / 2.0
    phi = amplitude * np.sin(omega * time_s)
    phi_rate, phi_acc = amplitude * omega * np.cos(omega * time_s), -omega**2 * phi
    pitch, pitch_d, pitch_dd = _axis_rotations(1, phi)
    pitch_d, pitch_dd = pitch_d * phi_rate[:, None, None], (pitch_dd * phi_rate[:, None, None] ** 2
                                                           + pitch_d * phi_acc[:, None, None])
    if kind == "wobble":
        psi = share * amplitude * np.cos(omega * time_s)
        psi_rate, psi_acc = -share * amplitude * omega * np.sin(omega * time_s), -omega**2 * psi
        roll, roll_d, roll_dd = _axis_rotations(0, psi)
        roll_d, roll_dd = roll_d * psi_rate[:, None, None], (roll_dd * psi_rate[:, None, None] ** 2
                                                             + roll_d * psi_acc[:, None, None])
        rotation = pitch @ roll
        second = pitch_dd @ roll + 2.0 * pitch_d @ roll_d + pitch @ roll_dd
    else:
        if kind == "tilted axis":
            before = _axis_rotations(2, np.arctan(share))[0]
            after = before.T
        else:
            before, after = _axis_rotations(0, share * amplitude / np.sqrt(2.0))[0], np.eye(3)
        rotation, second = before @ pitch @ after, before @ pitch_dd @ after
    lever = np.array([0.0, 0.0, lever_arm_m])
    world = second @ lever - np.array([0.0, 0.0, STANDARD_GRAVITY_M_S2])
    return time_s, np.einsum("nji,nj->ni", rotation, world)


#: Columns of :func:`plane_fit_sweep` holding the two fits' errors and their difference.
SWEEP_ERRORS = {"centroid": "error_centroid_deg", "origin": "error_origin_deg"}
SWEEP_DIFFERENCE = "origin_minus_centroid_deg"


def plane_fit_sweep(options: SweepOptions = SweepOptions()) -> pd.DataFrame:
    """Both fits of :func:`plane_normals` against the true normal over a grid of swings.

    Every grid point of ``options`` is simulated by :func:`swing_specific_force`, the same
    seeded noise added; the errors are the angles of each normal to the segment's y axis.

    Returns
    -------
    pandas.DataFrame
        One row per grid point: ``kind``, ``lever_arm_m``, ``range_of_motion_deg``,
        ``out_of_plane_share``, the two errors of :data:`SWEEP_ERRORS` (deg, 0-90) and
        :data:`SWEEP_DIFFERENCE` (origin minus centroid: negative where the paper's fit (b)
        is closer to the truth), sorted by the grid's order.
    """
    grid = pd.MultiIndex.from_product(
        [list(options.kinds), list(options.lever_arms_m), list(options.ranges_of_motion_deg),
         list(options.out_of_plane_shares)],
        names=["kind", "lever_arm_m", "range_of_motion_deg", "out_of_plane_share"]).to_frame(index=False)
    n = int(round(options.cycles * options.sampling_rate_hz / options.frequency_hz))
    noise = np.random.default_rng(options.seed).normal(0.0, options.acc_noise_m_s2, (n, 3))
    true_y = np.array([0.0, 1.0, 0.0])
    rows = []
    for point in grid.itertuples(index=False):  # a few hundred grid points; each one vectorised
        samples = swing_specific_force(point.kind, lever_arm_m=point.lever_arm_m,
                                       range_of_motion_deg=point.range_of_motion_deg,
                                       out_of_plane_share=point.out_of_plane_share,
                                       frequency_hz=options.frequency_hz, cycles=options.cycles,
                                       sampling_rate_hz=options.sampling_rate_hz)[1] + noise
        normals = plane_normals(samples)
        rows.append([axis_angle_deg(normals[key], true_y) for key in SWEEP_ERRORS])
    errors = pd.DataFrame(rows, columns=list(SWEEP_ERRORS.values()))
    out = pd.concat([grid, errors], axis=1)
    out[SWEEP_DIFFERENCE] = out[SWEEP_ERRORS["origin"]] - out[SWEEP_ERRORS["centroid"]]
    return out



#: Differences of :func:`plane_fit_sweep` within this many degrees count as a tie in :func:`sweep_regimes`.
TIE_DEG = 1.0


def sweep_regimes(sweep: pd.DataFrame, *, tie_deg: float = TIE_DEG) -> pd.DataFrame:
    """How often, and by how much, each fit wins over the sweep's grid, per out-of-plane kind.

    Parameters
    ----------
    sweep
        :func:`plane_fit_sweep`'s table.
    tie_deg
        Differences of at most this many degrees are ties.

    Returns
    -------
    pandas.DataFrame
        Per ``kind``: ``grid_points``, ``origin_better`` and ``centroid_better`` (counts of
        points where that fit is closer by more than ``tie_deg``), ``ties``, and the largest
        advantage of each fit (deg, 0 when it never wins).
    """
    tie = checks.positive(tie_deg, "tie_deg", allow_zero=True)
    difference = sweep[SWEEP_DIFFERENCE]
    frame = sweep.assign(origin_better=difference < -tie, centroid_better=difference > tie,
                         ties=difference.abs() <= tie, origin_gain=(-difference).clip(lower=0.0),
                         centroid_gain=difference.clip(lower=0.0))
    out = frame.groupby("kind", sort=False).agg(
        grid_points=(SWEEP_DIFFERENCE, "size"), origin_better=("origin_better", "sum"),
        centroid_better=("centroid_better", "sum"), ties=("ties", "sum"),
        max_origin_advantage_deg=("origin_gain", "max"), max_centroid_advantage_deg=("centroid_gain", "max"))
    return out.reset_index()


def sample_position(samples, true_calibration) -> pd.DataFrame:
    """Where one recording sits on the sweep's axes, measured against its truth.

    Parameters
    ----------
    samples
        (N, 3) specific force of one sensor during a sagittal motion, sensor frame, m/s^2.
    true_calibration
        The sensor's true ``0_iR`` (rows: the body axes x, y, z in the sensor frame).

    Returns
    -------
    pandas.DataFrame
        One row: the range of motion (peak to peak of the specific force's angle in the true
        x-z plane, deg), the mean and SD of its component along the true y axis (m/s^2: a mean
        is the rolled segment's offset that biases the origin fit, an SD the scatter that
        misleads the centroid fit), and the angle between the two fits' normals (deg).
    """
    samples = np.asarray(samples, dtype=float)
    body = samples @ np.asarray(true_calibration, dtype=float).T  # rows: the samples in the body axes
    swing = np.degrees(np.unwrap(np.arctan2(body[:, 0], -body[:, 2])))
    normals = plane_normals(samples)
    return pd.DataFrame([{"range of motion (deg)": float(np.ptp(swing)),
                          "mean along the true y axis (m/s^2)": float(body[:, 1].mean()),
                          "SD along the true y axis (m/s^2)": float(body[:, 1].std()),
                          "angle between the two normals (deg)": axis_angle_deg(normals["centroid"],
                                                                                normals["origin"])}])


def fits_verdict(errors: pd.DataFrame) -> str:
    """One sentence on :func:`plane_normal_errors`'s table: whether fit (b) improves on fit (a) here.

    Parameters
    ----------
    errors
        :func:`plane_normal_errors`'s table.

    Returns
    -------
    str
        Both angles and whether they support the paper's argument for adding ``-a``.
    """
    angle = dict(zip(errors["fit"], errors[ERROR_COLUMN], strict=True))
    a, b = angle[FITS["centroid"]], angle[FITS["origin"]]
    verdict = (f"(b) is {a - b:.2f} deg closer, as the paper argues" if b < a else
               f"(b) is {b - a:.2f} deg further from the truth, contrary to the paper's argument that adding -a "
               "improves the fit")
    return (f"On this sample the origin-symmetric fit (b) is {b:.2f} deg and the centroid fit (a) {a:.2f} deg from "
            f"the true medial-lateral axis: {verdict}.")


__all__ = ["ERROR_COLUMN", "FIGURE02_SEGMENT", "FIGURE02_SETS", "FIGURE02_SIDES", "FIGURE02_TESTS", "FITS",
           "OUT_OF_PLANE_KINDS", "SWEEP_DIFFERENCE", "SWEEP_ERRORS", "TIE_DEG", "PlaneFitExample",
           "SweepOptions", "axis_angle_deg", "figure02_example", "fits_verdict", "motion_samples", "plane_fit_sweep",
           "plane_normal_errors", "plane_normals", "sample_position", "sweep_regimes", "swing_specific_force"]
