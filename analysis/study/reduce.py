"""The per-recording reduction: raw samples to verticals and per-repetition moments.

This is the only step that touches raw samples (the paper's "common processing",
section 2.4.1).  For each recording it

* for the static test (``T0``): estimates every sensor's vertical ``i_z0`` (eq. 2) from the
  whole recording;
* for a motion test: segments the repetition with the paper's driver sensors (Figure 5,
  :mod:`analysis.method.segmentation`) and reduces each sensor's active samples to
  :class:`analysis.method.calibration.MotionMoments`.

The result is a small :class:`ReducedStudy`: a vertical per (subject, sensor) and moments
per (subject, sensor, test, repetition).  Every comparison (subsets, tests, sets) is then
a sum of 3x3 matrices.  :func:`reduce_recording` works on one recording at a time, so a
large cohort can be streamed recording by recording (or mapped over workers) and the
pieces joined with :meth:`ReducedStudy.concat`.
"""

from __future__ import annotations

from collections.abc import Hashable, Iterable, Mapping
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import pandas as pd

from analysis import checks
from analysis.errors import StudyError
from analysis.layout import RECORDINGS_FILE, Recording, Study
from analysis.method.calibration import CalibrationError, MotionMoments, estimate_vertical, reduce_repetition
from analysis.method.segmentation import (
    DEFAULT_CLOSING_S,
    DEFAULT_THRESHOLD,
    DEFAULT_WINDOW_S,
    activity_mask,
    segmentation_drivers,
)
from analysis.protocol import DEFAULT_SEGMENTATION_DRIVERS, STATIC_TEST

MomentsKey = tuple[str, str, str, int]  # subject_id, sensor_id, test, repetition


@dataclass(frozen=True)
class SegmentationSettings:
    """Parameters of the Figure 5 trimming.

    By default the paper's values and drivers, plus the box experiment's drivers.
    """

    window_s: float = DEFAULT_WINDOW_S
    threshold: float = DEFAULT_THRESHOLD
    closing_s: float = DEFAULT_CLOSING_S
    combine: str = "or"
    rules: Mapping = field(default_factory=lambda: DEFAULT_SEGMENTATION_DRIVERS)


@dataclass(frozen=True)
class ReducedStudy:
    """Verticals and per-repetition moments of a study (or of a part of one).

    Attributes
    ----------
    verticals
        ``(subject_id, sensor_id) -> i_z0`` from the static test.
    moments
        ``(subject_id, sensor_id, test, repetition) -> MotionMoments``.
    active_fraction
        ``(subject_id, sensor_id, test, repetition) -> share of samples kept by the
        segmentation``.
    """

    verticals: Mapping[tuple[str, str], np.ndarray]
    moments: Mapping[MomentsKey, MotionMoments]
    active_fraction: Mapping[MomentsKey, float]

    @classmethod
    def concat(cls, parts: Iterable[ReducedStudy]) -> ReducedStudy:
        """The union of reductions of disjoint recordings (e.g. from parallel workers)."""
        verticals: dict = {}
        moments: dict = {}
        fractions: dict = {}
        for part in parts:
            for mine, theirs in ((verticals, part.verticals), (moments, part.moments)):
                overlap = mine.keys() & theirs.keys()
                if overlap:
                    raise ValueError(f"reductions overlap on {sorted(overlap)[:3]}")
                mine.update(theirs)
            fractions.update(part.active_fraction)
        return cls(verticals=verticals, moments=moments, active_fraction=fractions)

    @cached_property
    def _by_sensor_test(self) -> dict[tuple[str, str, str], dict[Hashable, MotionMoments]]:
        index: dict[tuple[str, str, str], dict[Hashable, MotionMoments]] = {}
        for (subject, sensor, test, rep), moments in self.moments.items():
            index.setdefault((subject, sensor, test), {})[rep] = moments
        return index

    def repetitions(self, subject_id: str, sensor_id: str, test: str) -> dict[Hashable, MotionMoments]:
        """``repetition -> moments`` of one sensor in one test (input of ``SubsetCalibrations``).

        Looked up in an index built once (the study's moments are never modified).
        """
        return dict(self._by_sensor_test.get((subject_id, sensor_id, test), {}))

    def summary(self) -> pd.DataFrame:
        """One row per (subject, sensor, test, repetition): samples kept and their share."""
        rows = [
            {
                "subject_id": key[0],
                "sensor_id": key[1],
                "test": key[2],
                "repetition": key[3],
                "n_samples": m.n_samples,
                "active_fraction": self.active_fraction[key],
            }
            for key, m in self.moments.items()
        ]
        return pd.DataFrame(rows).sort_values(["subject_id", "sensor_id", "test", "repetition"],
                                              ignore_index=True)


def _driver_gyros(recording: Recording, sensors: pd.DataFrame, drivers) -> list[np.ndarray]:
    """Gyroscope arrays of the driver sensors (all sets) of a recording."""
    gyros = []
    for segment, side in drivers:
        ids = sensors.loc[(sensors["segment"] == segment) & (sensors["side"] == side), "sensor_id"]
        gyros.extend(recording.gyr[sensor_id] for sensor_id in ids)
    if not gyros:
        raise CalibrationError(
            f"{recording.file}: no sensor on {list(drivers)} to segment test {recording.test!r}"
        )
    return gyros


def sensor_masks(
    recording: Recording, sensors: pd.DataFrame, *, settings: SegmentationSettings = SegmentationSettings()
) -> dict[str, np.ndarray]:
    """The Figure 5 activity mask of every sensor of a motion recording (by its drivers).

    Sensors with the same drivers share one mask (computed once).

    Raises
    ------
    CalibrationError
        No driver sensor exists, or the segmentation finds no movement for a sensor.
    """
    by_drivers: dict[tuple, np.ndarray] = {}
    masks: dict[str, np.ndarray] = {}
    for row in sensors.itertuples(index=False):
        drivers = segmentation_drivers(recording.test, row.side, rules=settings.rules)
        if drivers not in by_drivers:
            by_drivers[drivers] = activity_mask(
                _driver_gyros(recording, sensors, drivers),
                recording.sampling_rate_hz,
                window_s=settings.window_s,
                threshold=settings.threshold,
                closing_s=settings.closing_s,
                combine=settings.combine,
            )
        mask = by_drivers[drivers]
        if not mask.any():
            raise CalibrationError(
                f"{recording.file}: sensor {row.sensor_id!r}: no movement found by the segmentation "
                f"(drivers {list(drivers)})"
            )
        masks[row.sensor_id] = mask
    return masks


def reduce_recording(
    recording: Recording,
    sensors: pd.DataFrame,
    *,
    settings: SegmentationSettings = SegmentationSettings(),
    static_test: str = STATIC_TEST,
) -> ReducedStudy:
    """Reduce one recording to verticals (static test) or per-sensor moments (motion test).

    Parameters
    ----------
    recording
        A validated recording (:func:`analysis.layout.read_recording`).
    sensors
        The study's ``sensors`` table (segment and side decide the driver sensors).
    settings
        Segmentation parameters and driver rules.
    static_test
        Name of the quiet-stance test.

    Raises
    ------
    CalibrationError
        A vertical cannot be estimated, no driver sensor exists, or a sensor has no active
        sample; the message names the file and sensor.
    """
    subject = recording.subject_id
    if recording.test == static_test:
        verticals = {}
        for sensor_id in recording.sensor_ids:
            try:
                verticals[(subject, sensor_id)] = estimate_vertical(recording.acc[sensor_id])
            except CalibrationError as error:
                raise CalibrationError(f"{recording.file}: sensor {sensor_id!r}: {error}") from None
        return ReducedStudy(verticals=verticals, moments={}, active_fraction={})

    moments: dict[MomentsKey, MotionMoments] = {}
    fractions: dict[MomentsKey, float] = {}
    for sensor_id, mask in sensor_masks(recording, sensors, settings=settings).items():
        key = (subject, sensor_id, recording.test, int(recording.repetition))
        moments[key] = reduce_repetition(
            recording.acc[sensor_id][mask],
            recording.gyr[sensor_id][mask],
            sampling_rate_hz=recording.sampling_rate_hz,
        )
        fractions[key] = float(mask.mean())
    return ReducedStudy(verticals={}, moments=moments, active_fraction=fractions)


def reduce_study(
    study: Study,
    *,
    tests: Iterable[str] | None = None,
    settings: SegmentationSettings = SegmentationSettings(),
    static_test: str = STATIC_TEST,
    progress: bool = False,
) -> ReducedStudy:
    """Reduce every recording of a study, one recording at a time.

    Parameters
    ----------
    study
        A study from :func:`analysis.layout.load_study` (lazy or not).
    tests
        Motion tests to reduce (the static test is always reduced); all by default.
    progress
        Show a progress bar (tqdm).
    """
    keys = study.recordings
    if tests is not None:
        wanted = set(tests) | {static_test}
        keys = keys[keys["test"].isin(wanted)]
    _require_segmentable(study, keys, settings, static_test)
    iterator = keys.itertuples(index=False)
    if progress:
        from tqdm.auto import tqdm

        iterator = tqdm(iterator, total=len(keys), desc=f"reduce {study.name}")
    return ReducedStudy.concat(
        reduce_recording(
            study.load_recording(row.subject_id, row.test, row.repetition),
            study.sensors,
            settings=settings,
            static_test=static_test,
        )
        for row in iterator
    )


def _require_segmentable(study: Study, keys: pd.DataFrame, settings: SegmentationSettings, static_test: str) -> None:
    """Raise `StudyError` naming recordings.csv and its rows for tests without a segmentation rule."""
    unknown = sorted(set(keys["test"]) - set(settings.rules) - {static_test})
    if not unknown:
        return
    positions = np.flatnonzero(study.recordings["test"].isin(unknown).to_numpy())
    rows = ", ".join(str(checks.row_number(i)) for i in positions[:10]) + (" ..." if positions.size > 10 else "")
    raise StudyError(
        f"{study.root / RECORDINGS_FILE}: rows {rows}, column 'test': {', '.join(map(repr, unknown))} "
        f"is not a test the paper's pipeline can segment (known: {', '.join(sorted(settings.rules))}; "
        f"{static_test} is quiet stance); leave these recordings out, or calibrate them with "
        "`imu-calib calibrate --auto`, which finds the bouts itself"
    )


#: Figure 5's panels, in the paper's order: ``(test, side of the sensors it segments)``.
FIGURE5_PANELS: tuple[tuple[str, str], ...] = (("T1", "none"), ("T2", "none"), ("T3", "none"), ("T4", "right"),
                                               ("T4", "left"), ("T5", "right"), ("T5", "left"), ("T6", "none"))


def segmentation_panels(study: Study, panels=FIGURE5_PANELS, *, repetition: int = 1,
                        settings: SegmentationSettings = SegmentationSettings()) -> tuple[list[dict], list[str]]:
    """The Figure 5 panels a study can show, for its first subject, and why the others are left out.

    A panel ``(test, side)`` needs that subject's recording of ``test`` (``repetition``) and
    at least one of the test's driver sensors for ``side`` (:func:`segmentation_drivers`).

    Parameters
    ----------
    study : Study
        The study.
    panels : sequence of (str, str)
        ``(test, side)`` pairs; default :data:`FIGURE5_PANELS`.
    repetition : int
        The repetition shown.
    settings : SegmentationSettings
        The segmentation's parameters and drivers.

    Returns
    -------
    examples : list of dict
        :func:`segmentation_example` of each panel shown, in order.
    left_out : list of str
        One sentence per panel left out, e.g. ``"T3: no recording of S1 T3 repetition 1"``.
    """
    subject = str(study.subjects["subject_id"].iloc[0])
    recorded = set(zip(study.recordings["subject_id"], study.recordings["test"],
                       study.recordings["repetition"].astype(int)))
    sites = set(zip(study.sensors["segment"], study.sensors["side"]))
    examples, left_out = [], []
    for test, side in panels:
        name = f"Figure 5 panel {test}" + ("" if side == "none" else f" ({side})")
        if (subject, test, int(repetition)) not in recorded:
            left_out.append(f"{name}: no recording of {subject} {test} repetition {repetition}")
            continue
        drivers = segmentation_drivers(test, side, rules=settings.rules)
        if not sites & set(drivers):
            left_out.append(f"{name}: no driver sensor ({', '.join(f'{g} {d}' for g, d in drivers)})")
            continue
        examples.append(segmentation_example(study, subject, test, repetition, side, settings=settings))
    return examples, left_out


def segmentation_example(study: Study, subject_id: str, test: str, repetition: int, side: str, *,
                         settings: SegmentationSettings = SegmentationSettings()) -> dict:
    """What Figure 5 shows for one recording: the driver gyroscopes of a side and its mask."""
    recording = study.load_recording(subject_id, test, repetition)
    drivers = segmentation_drivers(test, side, rules=settings.rules)
    gyros = _driver_gyros(recording, study.sensors, drivers)
    mask = activity_mask(gyros, recording.sampling_rate_hz, window_s=settings.window_s,
                         threshold=settings.threshold, closing_s=settings.closing_s, combine=settings.combine)
    names = ", ".join(f"{segment} ({s})" if s != "none" else segment for segment, s in drivers)
    return {"title": f"{test}, {subject_id} repetition {repetition}: driven by {names}",
            "time_s": recording.time_s, "gyr": gyros, "sampling_rate_hz": recording.sampling_rate_hz,
            "mask": mask}
