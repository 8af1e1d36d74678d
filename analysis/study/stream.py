"""Objectives 3-5 of a cohort, streamed subject by subject: memory independent of the cohort's size.

Every angle of Objectives 3-5 compares calibrations of one subject's sensor (subsets of its
repetitions, its two sets, its tests), so a cohort can be analysed one subject at a time: the
subject's recordings are read and reduced (:func:`analysis.study.reduce.reduce_recording`), its
calibrations and angle tables computed (:func:`analysis.study.objectives.convergence_table`,
:func:`analysis.study.objectives.cross_test_table`), the rows appended to one Parquet file per table,
and the subject dropped.  Peak memory is then the imports plus one subject, whatever the number of
subjects; the tables are the rows the whole-study computation gives, in the same order.
"""

from __future__ import annotations

import time
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from analysis.atomic import staged_folder
from analysis.layout import Study
from analysis.study.objectives import calibrate_study, convergence_table, cross_test_table
from analysis.study.reduce import ReducedStudy, SegmentationSettings, reduce_recording, segmentation_plan

#: The streamed tables, one Parquet file each: the three kinds of Objectives 3-4 and Objective 5.
TABLES = ("incremental", "to_last", "retest", "cross_test")


def subject_tables(study: Study, subject_id: str, *, settings: SegmentationSettings = SegmentationSettings(),
                   seconds: dict | None = None) -> dict:
    """Objectives 3-5's angle tables of one subject, from that subject's recordings alone.

    Parameters
    ----------
    study : Study
        The (lazily loaded) study.
    subject_id : str
        The subject.
    settings : SegmentationSettings
        The Figure 5 segmentation.
    seconds : dict, optional
        Where to add the time spent loading, reducing and comparing (keys ``"load"``,
        ``"reduce"``, ``"compare"``), for the benchmark.

    Returns
    -------
    dict
        ``{name: DataFrame}`` for every name of :data:`TABLES`.
    """
    seconds = {} if seconds is None else seconds
    rows = study.recordings[study.recordings["subject_id"] == subject_id]
    plan = segmentation_plan(study.sensors, settings)
    parts = []
    recordings = study.load_recordings(zip(rows["subject_id"], rows["test"], rows["repetition"]))  # read ahead
    while True:
        start = time.perf_counter()
        recording = next(recordings, None)  # the wait for it: what the reading ahead did not hide
        if recording is None:
            break
        middle = time.perf_counter()
        parts.append(reduce_recording(recording, study.sensors, settings=settings, plan=plan))
        seconds["load"] = seconds.get("load", 0.0) + middle - start
        seconds["reduce"] = seconds.get("reduce", 0.0) + time.perf_counter() - middle
        del recording
    start = time.perf_counter()
    one = study.of_subjects([subject_id])
    calibrations = calibrate_study(one, ReducedStudy.concat(parts))
    tables = {kind: convergence_table(calibrations, kind) for kind in TABLES[:3]}
    tables["cross_test"] = cross_test_table(calibrations)
    seconds["compare"] = seconds.get("compare", 0.0) + time.perf_counter() - start
    return tables


def stream_angle_tables(study: Study, folder: str | Path, *, settings: SegmentationSettings = SegmentationSettings(),
                        seconds: dict | None = None) -> dict[str, Path]:
    """Write Objectives 3-5's angle tables of every subject to ``folder``, one subject at a time.

    Parameters
    ----------
    study : Study
        The (lazily loaded) study.
    folder : str or Path
        The output folder, replaced whole when every subject succeeded (a failure leaves it as it
        was, :func:`analysis.atomic.staged_folder`); one ``<table>.parquet`` per name of
        :data:`TABLES` that has rows.
    settings : SegmentationSettings
        The Figure 5 segmentation.
    seconds : dict, optional
        Times of the stages, as :func:`subject_tables` adds them.

    Returns
    -------
    dict
        ``{name: path}`` of the files written.
    """
    folder = Path(folder)
    writers: dict[str, pq.ParquetWriter] = {}
    with staged_folder(folder) as staging:
        try:
            for subject_id in study.subjects["subject_id"]:
                for name, frame in subject_tables(study, subject_id, settings=settings, seconds=seconds).items():
                    if frame.empty:
                        continue
                    table = pa.Table.from_pandas(frame, preserve_index=False)
                    if name not in writers:
                        writers[name] = pq.ParquetWriter(staging / f"{name}.parquet", table.schema)
                    writers[name].write_table(table.cast(writers[name].schema))
        finally:
            for writer in writers.values():
                writer.close()
    return {name: folder / f"{name}.parquet" for name in writers}


__all__ = ["TABLES", "stream_angle_tables", "subject_tables"]
