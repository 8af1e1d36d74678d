"""The reduction of a study mapped over Dask workers: the same result as the serial one, in the same order.

:func:`reduce_study_parallel` is :func:`analysis.study.reduce.reduce_study` on a
``dask.distributed`` cluster, in tasks of a few recordings each (:data:`TASKS_PER_WORKER` per
worker thread): a :class:`distributed.LocalCluster` of worker processes by default (one thread
each), or the scheduler at an address (``tcp://host:8786``), or a :class:`distributed.Client`
given.  Each task gets the study's small tables and its recordings' rows of ``recordings.csv``,
reads those recordings itself (:meth:`analysis.layout.Study.load_recording`: the workers read
the files, so a remote worker must see the study folder at the same path and have this package
installed) and sends back only its :class:`~analysis.study.reduce.ReducedStudy` part (3x3
moments and a few block-averaged directions, never samples).  The parts are joined with
:meth:`ReducedStudy.concat` in the order of ``recordings.csv``, so the result is identical, key
order included, to the serial one.

Errors.  A worker catches what the package raises (:class:`analysis.errors.AnalysisError`:
``StudyError`` for an invalid file, ``CalibrationError`` for a recording that cannot be reduced)
and returns it; the client raises the one of the first failing recording in the serial order,
with the serial message.  Every task runs even after one failed (a parallel run cannot stop the
others in time), so a failing study costs a whole pass.  Anything else (a bug, a lost worker) is
raised as Dask raises it.

When it pays.  The reduction is CPU-bound (reading, checking and reducing a recording), so
``n`` workers on ``n`` free cores give at most ``n`` times, less the start-up of a local cluster
of processes (each worker imports numpy, pandas, scipy and the package: 6-8 s measured here),
the one-off set-up of each task (the study's validated sensors) and the transfer of the parts;
on a two-core machine at most 2x, and only with free cores.  Measured on the shared two-core
machine under a load average of 7-8 (other jobs), default study: serial 11.6-15.5 s, a
``LocalCluster`` of 2 worker processes 31-38 s with its start-up and 14-28 s on a running
cluster, so there it did not pay at all; it pays for a cohort much larger than the default study
on a machine (or a scheduler's cluster) with cores to spare, where the start-up is small beside
the reduction.  Within ``make paper``, :mod:`analysis.study.cache` saves more: the study is
reduced once for every notebook.
"""

from __future__ import annotations

import contextlib
import functools
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import replace
from types import MappingProxyType
from typing import Any

import numpy as np

from analysis.errors import AnalysisError
from analysis.layout import Study
from analysis.protocol import STATIC_TEST
from analysis.study.reduce import ReducedStudy, SegmentationSettings, recordings_to_reduce, reduce_study

__all__ = ["LOCAL", "connect", "map_over_workers", "reduce_study_parallel"]

#: The scheduler "address" that asks for a new :class:`distributed.LocalCluster` (also ``None``).
LOCAL = "local"


@contextlib.contextmanager
def connect(scheduler: Any = None, *, n_workers: int | None = None, processes: bool = True) -> Iterator[Any]:
    """A :class:`distributed.Client` for ``scheduler``, closed afterwards if it was opened here.

    Parameters
    ----------
    scheduler : None, str or distributed.Client
        ``None`` or ``"local"``: a new :class:`distributed.LocalCluster` (closed on exit); an
        address such as ``"tcp://127.0.0.1:8786"``: that scheduler; a ``Client``: used as it is
        (left open).
    n_workers : int, optional
        Workers of a new local cluster (default: one per core); ignored otherwise.
    processes : bool
        Whether a new local cluster's workers are processes (default) or threads of this process.

    Yields
    ------
    distributed.Client
        The client.
    """
    from distributed import Client, LocalCluster

    if isinstance(scheduler, Client):
        yield scheduler
        return
    if scheduler is None or scheduler == LOCAL:
        with LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=processes, dashboard_address=":0") \
                as cluster, Client(cluster) as client:
            yield client
        return
    with Client(str(scheduler)) as client:
        yield client


def _caught(function: Callable, item: Any) -> Any:
    """``function(item)`` in a worker; the package's own error returned (raised by the client, in order)."""
    try:
        return function(item)
    except AnalysisError as error:
        return _Failure(error)


class _Failure:
    """An error of the package raised in a worker, carried back as a result."""

    def __init__(self, error: AnalysisError):
        self.error = error


def map_over_workers(function: Callable, items: Iterable, *, scheduler: Any = None, n_workers: int | None = None,
                     processes: bool = True, progress: str | None = None) -> list:
    """``[function(item) for item in items]`` with one Dask task per item, results in the items' order.

    Parameters
    ----------
    function : callable
        A picklable function of one item (a module-level function, or a ``functools.partial``
        of one); it runs in the workers.
    items : iterable
        Its arguments (each sent to a worker: keep them small).
    scheduler, n_workers, processes
        Where it runs (:func:`connect`).
    progress : str, optional
        Show a progress bar (tqdm) with this description.

    Returns
    -------
    list
        The results, in the order of ``items``.

    Raises
    ------
    AnalysisError
        The error of the first item (in ``items``' order) whose call raised one of the package's
        errors, as the serial loop would raise it.
    """
    items = list(items)
    if not items:
        return []
    with connect(scheduler, n_workers=n_workers, processes=processes) as client:
        futures = client.map(functools.partial(_caught, function), items, pure=False)
        if progress:
            from distributed import as_completed
            from tqdm.auto import tqdm

            for _ in tqdm(as_completed(futures), total=len(futures), desc=progress):
                pass
        results = client.gather(futures)
    for result in results:
        if isinstance(result, _Failure):
            raise result.error
    return results


#: Tasks per worker thread: small enough parts to balance the load, few enough that what each task
#: sets up once (the study's validated sensors, :meth:`Study.load_recording`) stays small.
TASKS_PER_WORKER = 4


def _reduce_rows(study: Study, settings: SegmentationSettings, static_test: str,
                 positions: Sequence[int]) -> ReducedStudy:
    """In a worker: the reduction of the recordings in rows ``positions`` of ``recordings.csv``, in that order."""
    part = replace(study, recordings=study.recordings.iloc[list(positions)].reset_index(drop=True))
    return reduce_study(part, settings=settings, static_test=static_test)


def _lazy(study: Study) -> Study:
    """``study`` without the recordings kept in memory (the workers read their own)."""
    return replace(study, loaded_recordings=MappingProxyType({})) if study.loaded_recordings else study


def reduce_study_parallel(study: Study, *, scheduler: Any = None, n_workers: int | None = None,
                          processes: bool = True, tests: Iterable[str] | None = None,
                          settings: SegmentationSettings = SegmentationSettings(), static_test: str = STATIC_TEST,
                          progress: bool = False) -> ReducedStudy:
    """:func:`analysis.study.reduce.reduce_study` on Dask workers; the identical result.

    The selected recordings are cut into :data:`TASKS_PER_WORKER` contiguous runs per worker
    thread, each reduced by one task (``reduce_study`` on those rows of ``recordings.csv``).

    Parameters
    ----------
    study : Study
        A study from :func:`analysis.layout.load_study` (lazy or not: the workers read the
        recording files in either case).
    scheduler : None, str or distributed.Client
        ``None`` or ``"local"``: a new local cluster of worker processes, closed afterwards; a
        scheduler's address; or a client (:func:`connect`).
    n_workers : int, optional
        Workers of a new local cluster (default one per core).
    processes : bool
        Worker processes (default) or threads, for a new local cluster.
    tests, settings, static_test, progress
        As for :func:`~analysis.study.reduce.reduce_study`.

    Returns
    -------
    ReducedStudy
        Equal to ``reduce_study(study, tests=tests, settings=settings, static_test=static_test)``,
        key order included.

    Raises
    ------
    StudyError, CalibrationError
        As the serial reduction: the first failing recording's, with the same message.
    """
    keys = recordings_to_reduce(study, tests=tests, settings=settings, static_test=static_test)
    positions = [study.recordings.index.get_loc(label) for label in keys.index]
    if not positions:
        return ReducedStudy.concat([])
    task = functools.partial(_reduce_rows, _lazy(study), settings, static_test)
    with connect(scheduler, n_workers=n_workers, processes=processes) as client:
        threads = max(1, sum(client.nthreads().values()))
        runs = np.array_split(positions, min(len(positions), TASKS_PER_WORKER * threads))
        chunks = [run.tolist() for run in runs]  # contiguous, in order: concatenated they are the serial order
        parts = map_over_workers(task, chunks, scheduler=client,
                                 progress=f"reduce {study.name}" if progress else None)
    return ReducedStudy.concat(parts)
