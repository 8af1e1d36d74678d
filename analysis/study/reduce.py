"""The per-recording reduction: raw samples to verticals and per-repetition moments.

This is the only step that touches raw samples (the paper's "common processing",
section 2.4.1).  For each recording it

* for the static test (``T0``): estimates every sensor's vertical ``i_z0`` (eq. 2) from the
  whole recording;
* for a motion test: segments the repetition with the paper's driver sensors (Figure 5,
  :mod:`analysis.method.segmentation`) and reduces each sensor's active samples to
  :class:`analysis.method.calibration.MotionMoments`.

Which sensors drive the segmentation of which (the segment/side rules of
:class:`SegmentationSettings`) is resolved once per sensors table and settings, not per
recording: :func:`segmentation_plan` (cached by content) gives a :class:`SegmentationPlan`
of sensor ids and groups of sensors sharing one mask, and the driver sensors of a recording
are segmented as one stack.

The result is a small :class:`ReducedStudy`: a vertical per (subject, sensor) and moments
per (subject, sensor, test, repetition).  Every comparison (subsets, tests, sets) is then
a sum of 3x3 matrices.  :func:`reduce_recording` works on one recording at a time, so a
large cohort can be streamed recording by recording (or mapped over workers) and the
pieces joined with :meth:`ReducedStudy.concat`.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Iterable, Mapping
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import pandas as pd

from analysis import checks
from analysis.errors import StudyError
from analysis.layout import RECORDINGS_FILE, Recording, Study
from analysis.method.calibration import (
    CalibrationError,
    MotionMoments,
    estimate_vertical,
    estimate_verticals,
    reduce_repetition,
    reduce_repetitions,
)
from analysis.method.segmentation import (
    DEFAULT_CLOSING_S,
    DEFAULT_THRESHOLD,
    DEFAULT_WINDOW_S,
    activity_mask,
    curves_mask,
    segmentation_drivers,
    sensor_activity_curves,
)
from analysis.protocol import (
    BOX_SEGMENTATION_DRIVERS,
    DEFAULT_SEGMENTATION_DRIVERS,
    PAPER_SEGMENTATION_DRIVERS,
    STATIC_TEST,
)

MomentsKey = tuple[str, str, str, int]  # subject_id, sensor_id, test, repetition
SensorRow = tuple[str, str, str]  # sensor_id, segment, side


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


def _sensor_rows(sensors: pd.DataFrame) -> tuple[SensorRow, ...]:
    """``(sensor_id, segment, side)`` of every row of a sensors table, in order."""
    return tuple(zip(*(sensors[column].tolist() for column in ("sensor_id", "segment", "side")), strict=True))


def _driver_ids(rows: tuple[SensorRow, ...], drivers: tuple[tuple[str, str], ...]) -> tuple[str, ...]:
    """The sensors of ``drivers`` (all sets): for each ``(segment, side)`` in turn, in table order."""
    return tuple(sensor_id for segment, side in drivers
                 for sensor_id, row_segment, row_side in rows if (row_segment, row_side) == (segment, side))


def _no_driver_error(recording: Recording, drivers: tuple[tuple[str, str], ...]) -> CalibrationError:
    return CalibrationError(f"{recording.file}: no sensor on {list(drivers)} to segment test {recording.test!r}")


def _driver_gyros(recording: Recording, sensors: pd.DataFrame, drivers) -> list[np.ndarray]:
    """Gyroscope arrays of the driver sensors (all sets) of a recording."""
    gyros = [recording.gyr[sensor_id] for sensor_id in _driver_ids(_sensor_rows(sensors), tuple(drivers))]
    if not gyros:
        raise _no_driver_error(recording, drivers)
    return gyros


@dataclass(frozen=True)
class DriverGroup:
    """The sensors of one test segmented by the same drivers (one mask).

    Attributes
    ----------
    drivers
        The ``(segment, side)`` pairs (:func:`analysis.method.segmentation.segmentation_drivers`).
    rows
        Rows of :attr:`MotionTestPlan.driver_ids` whose curves are averaged, in the order they are
        summed (empty when no sensor of the table is on ``drivers``).
    sensor_ids
        The sensors of the table this mask is for, in table order.
    """

    drivers: tuple[tuple[str, str], ...]
    rows: tuple[int, ...]
    sensor_ids: tuple[str, ...]


@dataclass(frozen=True)
class MotionTestPlan:
    """How the sensors of one motion test are segmented: the driver sensors and the groups.

    Attributes
    ----------
    driver_ids
        Every driver sensor of the test, each once (its curves are computed once per recording).
    groups
        One :class:`DriverGroup` per distinct drivers, in the order of their first sensor in the table.
    """

    driver_ids: tuple[str, ...]
    groups: tuple[DriverGroup, ...]


class SegmentationPlan:
    """The driver sensors of every test, resolved once per sensors table and settings.

    The segment/side rules (:attr:`SegmentationSettings.rules`) are resolved to sensor ids and
    groups of sensors sharing a mask, test by test on first use, so that a recording is
    segmented without looking anything up in the sensors table.  Build it with
    :func:`segmentation_plan` (cached).

    Parameters
    ----------
    rows
        ``(sensor_id, segment, side)`` of every row of the sensors table, in order.
    settings
        The segmentation's parameters and driver rules.
    """

    def __init__(self, rows: tuple[SensorRow, ...], settings: SegmentationSettings) -> None:
        self.rows = tuple(rows)
        self.settings = settings
        self._rules = {test: dict(by_side) for test, by_side in _frozen(settings.rules)}  # as built
        self._tests: dict[str, MotionTestPlan] = {}

    def for_test(self, test: str) -> MotionTestPlan:
        """The plan of one motion test.

        Raises
        ------
        ValueError
            If the rules have no entry for ``test`` or for the side of one of its sensors.
        """
        plan = self._tests.get(test)
        if plan is None:
            plan = self._tests[test] = self._resolve(test)
        return plan

    def _resolve(self, test: str) -> MotionTestPlan:
        members: dict[tuple[tuple[str, str], ...], list[str]] = {}
        for sensor_id, _segment, side in self.rows:
            members.setdefault(segmentation_drivers(test, side, rules=self._rules), []).append(sensor_id)
        driver_ids: dict[str, int] = {}
        groups = []
        for drivers, sensor_ids in members.items():
            rows = tuple(driver_ids.setdefault(i, len(driver_ids)) for i in _driver_ids(self.rows, drivers))
            groups.append(DriverGroup(drivers=drivers, rows=rows, sensor_ids=tuple(sensor_ids)))
        return MotionTestPlan(driver_ids=tuple(driver_ids), groups=tuple(groups))


def _freeze(rules: Mapping) -> tuple:
    """Driver rules as nested tuples (hashable, and a snapshot of a mapping that may change)."""
    return tuple((test, tuple((side, tuple(map(tuple, drivers))) for side, drivers in by_side.items()))
                 for test, by_side in rules.items())


#: The protocol's rules are read-only all the way down: frozen once, looked up by identity.
_FROZEN_CONSTANTS: dict[int, tuple[Mapping, tuple]] = {
    id(rules): (rules, _freeze(rules))
    for rules in (DEFAULT_SEGMENTATION_DRIVERS, PAPER_SEGMENTATION_DRIVERS, BOX_SEGMENTATION_DRIVERS)
}


def _frozen(rules: Mapping) -> tuple:
    """:func:`_freeze`, without the work for the protocol's constants."""
    known = _FROZEN_CONSTANTS.get(id(rules))
    return known[1] if known is not None and known[0] is rules else _freeze(rules)


#: Plans by the content of their sensors table and settings (a few studies at a time).
_PLANS: dict[tuple, SegmentationPlan] = {}
_MAX_PLANS = 16


def segmentation_plan(sensors: pd.DataFrame, settings: SegmentationSettings = SegmentationSettings()
                      ) -> SegmentationPlan:
    """The :class:`SegmentationPlan` of a sensors table and settings, cached by their content.

    Parameters
    ----------
    sensors
        The study's ``sensors`` table (``sensor_id``, ``segment``, ``side``).
    settings
        Segmentation parameters and driver rules.

    Returns
    -------
    SegmentationPlan
        The same object for an equal table and equal settings (a table or rules changed in
        place give a new plan).
    """
    rows = _sensor_rows(sensors)
    key = (rows, settings.window_s, settings.threshold, settings.closing_s, settings.combine,
           _frozen(settings.rules))
    plan = _PLANS.get(key)
    if plan is None:
        if len(_PLANS) >= _MAX_PLANS:
            del _PLANS[next(iter(_PLANS))]  # the oldest
        plan = _PLANS[key] = SegmentationPlan(rows, settings)
    return plan


def _group_masks(recording: Recording, plan: SegmentationPlan) -> list[tuple[DriverGroup, np.ndarray]]:
    """Each group's mask of a motion recording, its driver curves computed in one stack.

    Raises `CalibrationError`, group by group in table order, for drivers without a sensor or
    a mask without movement.
    """
    settings = plan.settings
    test_plan = plan.for_test(recording.test)
    curves = None
    masks = []
    for group in test_plan.groups:
        if not group.rows:
            raise _no_driver_error(recording, group.drivers)
        if curves is None:
            curves = sensor_activity_curves([recording.gyr[i] for i in test_plan.driver_ids],
                                            recording.sampling_rate_hz, window_s=settings.window_s)
        mask = curves_mask(curves.averaged(group.rows), recording.sampling_rate_hz, threshold=settings.threshold,
                           closing_s=settings.closing_s, combine=settings.combine)
        if not mask.any():
            raise CalibrationError(
                f"{recording.file}: sensor {group.sensor_ids[0]!r}: no movement found by the segmentation "
                f"(drivers {list(group.drivers)})"
            )
        masks.append((group, mask))
    return masks


def _checked_plan(sensors: pd.DataFrame, settings: SegmentationSettings,
                  plan: SegmentationPlan | None) -> SegmentationPlan:
    if plan is None:
        return segmentation_plan(sensors, settings)
    if plan.settings is not settings and plan.settings != settings:
        raise ValueError(f"the plan was built for other settings ({plan.settings}) than these ({settings})")
    return plan


def sensor_masks(
    recording: Recording,
    sensors: pd.DataFrame,
    *,
    settings: SegmentationSettings = SegmentationSettings(),
    plan: SegmentationPlan | None = None,
) -> dict[str, np.ndarray]:
    """The Figure 5 activity mask of every sensor of a motion recording (by its drivers).

    Sensors with the same drivers share one mask (computed once), and every driver sensor's
    curves are computed once (:func:`analysis.method.segmentation.sensor_activity_curves`).

    Parameters
    ----------
    recording
        A validated motion recording.
    sensors
        The study's ``sensors`` table.
    settings
        Segmentation parameters and driver rules.
    plan
        ``segmentation_plan(sensors, settings)``, to skip looking it up (it is cached by the
        table's content); built from this table and these settings.

    Returns
    -------
    dict
        ``sensor_id -> boolean mask`` of shape (N,), in table order.

    Raises
    ------
    CalibrationError
        No driver sensor exists, or the segmentation finds no movement for a sensor.
    """
    return _masks_in_table_order(recording, _checked_plan(sensors, settings, plan))


def _masks_in_table_order(recording: Recording, plan: SegmentationPlan) -> dict[str, np.ndarray]:
    by_sensor = {sensor_id: mask for group, mask in _group_masks(recording, plan) for sensor_id in group.sensor_ids}
    return {sensor_id: by_sensor[sensor_id] for sensor_id, _segment, _side in plan.rows}


def _stack(signals: Mapping[str, np.ndarray], sensor_ids: Iterable[str], active: np.ndarray) -> np.ndarray:
    """The active samples of some sensors as one (S, M, 3) array (one copy)."""
    return np.stack([signals[sensor_id].take(active, axis=0) for sensor_id in sensor_ids])


def _raise_for_sensor(recording: Recording, sensor_ids: Iterable[str], one: Callable[[str], object]) -> None:
    """After a stack of sensors was refused (naming a position): raise the first sensor's own refusal, named.

    ``one(sensor_id)`` repeats the step for one sensor; its ``CalibrationError`` is raised again with the
    recording's file and the sensor's id.
    """
    for sensor_id in sensor_ids:
        try:
            one(sensor_id)
        except CalibrationError as error:
            raise CalibrationError(f"{recording.file}: sensor {sensor_id!r}: {error}") from None


def reduce_recording(
    recording: Recording,
    sensors: pd.DataFrame,
    *,
    settings: SegmentationSettings = SegmentationSettings(),
    static_test: str = STATIC_TEST,
    plan: SegmentationPlan | None = None,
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
    plan
        ``segmentation_plan(sensors, settings)``, to skip looking it up per recording (it is
        cached by the table's content; :func:`reduce_study` passes it); built from this table
        and these settings.

    Raises
    ------
    CalibrationError
        A vertical cannot be estimated, no driver sensor exists, or a sensor has no active
        sample; the message names the file and sensor.
    """
    subject = recording.subject_id
    if recording.test == static_test:
        ids = list(recording.sensor_ids)
        try:  # the sensors at once
            found = estimate_verticals(np.stack([recording.acc[sensor_id] for sensor_id in ids]))
        except CalibrationError:
            _raise_for_sensor(recording, ids, lambda sensor_id: estimate_vertical(recording.acc[sensor_id]))
            raise
        return ReducedStudy(verticals={(subject, sensor_id): vertical for sensor_id, vertical in zip(ids, found)},
                            moments={}, active_fraction={})

    by_sensor: dict[str, tuple[MotionMoments, float]] = {}  # sensor -> (moments, active share)
    rate = recording.sampling_rate_hz
    plan = _checked_plan(sensors, settings, plan)
    for group, mask in _group_masks(recording, plan):
        active = np.flatnonzero(mask)
        ids = group.sensor_ids  # one mask: their samples reduced as one stack
        try:
            stacked = reduce_repetitions(_stack(recording.acc, ids, active), _stack(recording.gyr, ids, active),
                                         sampling_rate_hz=rate)
        except CalibrationError:
            _raise_for_sensor(recording, ids, lambda sensor_id, active=active: reduce_repetition(
                recording.acc[sensor_id].take(active, axis=0), recording.gyr[sensor_id].take(active, axis=0),
                sampling_rate_hz=rate))
            raise
        share = float(mask.mean())
        by_sensor.update((sensor_id, (reduced, share)) for sensor_id, reduced in zip(ids, stacked))
    keys = {sensor_id: (subject, sensor_id, recording.test, int(recording.repetition))
            for sensor_id, _segment, _side in plan.rows}  # in table order
    return ReducedStudy(verticals={}, moments={keys[i]: by_sensor[i][0] for i in keys},
                        active_fraction={keys[i]: by_sensor[i][1] for i in keys})


def reduce_study(
    study: Study,
    *,
    tests: Iterable[str] | None = None,
    settings: SegmentationSettings = SegmentationSettings(),
    static_test: str = STATIC_TEST,
    progress: bool = False,
) -> ReducedStudy:
    """Reduce every recording of a study, one recording at a time (the next ones read meanwhile).

    Parameters
    ----------
    study
        A study from :func:`analysis.layout.load_study` (lazy or not).
    tests
        Motion tests to reduce (the static test is always reduced); all by default.
    progress
        Show a progress bar (tqdm).
    """
    keys = recordings_to_reduce(study, tests=tests, settings=settings, static_test=static_test)
    plan = segmentation_plan(study.sensors, settings)
    recordings = study.load_recordings(zip(keys["subject_id"], keys["test"], keys["repetition"]))  # read ahead
    if progress:
        from tqdm.auto import tqdm

        recordings = tqdm(recordings, total=len(keys), desc=f"reduce {study.name}")
    return ReducedStudy.concat(
        reduce_recording(recording, study.sensors, settings=settings, static_test=static_test, plan=plan)
        for recording in recordings
    )


def recordings_to_reduce(study: Study, *, tests: Iterable[str] | None = None,
                         settings: SegmentationSettings = SegmentationSettings(),
                         static_test: str = STATIC_TEST) -> pd.DataFrame:
    """The rows of ``recordings.csv`` that :func:`reduce_study` reduces, checked as it checks them.

    Parameters
    ----------
    study : Study
        The study.
    tests : iterable of str, optional
        Motion tests to keep (the static test is always kept); all by default.
    settings : SegmentationSettings
        The segmentation whose rules every kept motion test needs.
    static_test : str
        Name of the quiet-stance test.

    Returns
    -------
    pandas.DataFrame
        The rows, with their index in ``study.recordings``.

    Raises
    ------
    StudyError
        A kept test has no segmentation rule (naming ``recordings.csv`` and its rows).
    """
    keys = study.recordings
    if tests is not None:
        keys = keys[keys["test"].isin(set(tests) | {static_test})]
    _require_segmentable(study, keys, settings, static_test)
    return keys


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
