"""Benchmark: the pipeline's stages against the I/O floor, a naive baseline and cohorts (``make bench``).

    python -m analysis.study.bench [--study DIR] [--repeat N] [--cohorts 5,20,100]
                                   [--cohort-repetitions R] [--cohort-tests T0,T1,...]
                                   [--peers] [--figures-dir DIR] [--json FILE]

Stages, each timed on the same study (best of ``--repeat`` rounds; a round runs the two plain reads
and the two loaders one after the other, then the analysis stages, so that a slow spell of the
machine falls on both sides of a ratio):

* ``io_floor``: reading every recording file with pyarrow, nothing else (the least any loader
  can cost): the faster of ``pyarrow.parquet.read_table`` with Arrow's thread pool and without it
  (on this 2-core VM the pool's best of 5 rounds ranged from 0.55 to 0.88 s between runs);
* ``load_validate``: :meth:`analysis.layout.Study.load_recordings` of every file, as the pipeline
  reads them (validation, unit conversion, fault flags; :data:`analysis.layout.READ_AHEAD`
  recordings read ahead in threads);
* ``load_one_at_a_time``: the same with ``read_ahead=0`` (:meth:`~analysis.layout.Study.load_recording`
  of one file after the other, one thread);
* ``reduce``: :func:`analysis.study.reduce.reduce_recording` on the loaded recordings
  (segmentation and moments: the only step that touches samples);
* ``compare``: every calibration from every subset and the angle tables of Objectives 3-5
  (:func:`analysis.study.objectives.convergence_table` of the three kinds and
  :func:`analysis.study.objectives.cross_test_table`);
* ``analysis``: ``reduce`` and ``compare`` together, timed as one (the whole analysis after
  loading);
* ``naive_pca``: the same angles by one PCA on the concatenated samples of every distinct
  subset (:mod:`analysis.study.naive`), from the same loaded recordings; the largest
  difference to the project's angles is reported (``max_difference_deg``);
* ``gaitmap_pca`` (``--peers``): gaitmap's ``PcaAlignment`` on the same recording files, in a
  throwaway environment under ``build/`` (gaitmap pins other versions; the lock is untouched).

Cohorts (``--cohorts``): a simulated cohort of each size is generated
(:func:`analysis.simulate.cohort.generate_study`, timed) into a unique temporary folder under
``build/`` and analysed (load, reduce, Objectives 3-5) in a fresh Python process, whose wall
time (imports included) and peak resident memory (``VmHWM``, imports included) are one row.

Writes ``figures/benchmark.csv`` (one row per stage, peer and cohort), ``figures/benchmark.md``
(the tables, the targets of issue 13 against the measured ratios, the machine) and
``figures/benchmark.png``/``.pdf`` (stage times with the I/O floor; cohort time and memory
against subjects), all atomically, and ``build/bench.json``.  Speed targets are reported here,
never asserted in unit tests.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import shutil
import subprocess
import sys
import tempfile
import textwrap
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq

from analysis import paths
from analysis.atomic import atomic_write
from analysis.errors import InputError
from analysis.layout import READ_AHEAD, Recording, Study, load_study
from analysis.machine import usable_cores
from analysis.protocol import STATIC_TEST
from analysis.simulate.kept import kept_cohort
from analysis.study.naive import naive_angle_tables
from analysis.study.objectives import calibrate_study, convergence_table, cross_test_table
from analysis.study.reduce import ReducedStudy, reduce_recording, segmentation_plan
from analysis.study.stream import stream_angle_tables

#: The columns of ``figures/benchmark.csv``, in order.
COLUMNS = ("kind", "name", "subjects", "recordings", "sensor_samples", "seconds", "x_io_floor", "peak_rss_mb",
           "generate_seconds", "max_difference_deg", "note")
#: The cohort sizes of ``make bench`` (subjects).
DEFAULT_COHORTS = (5, 20, 100)
#: Issue 13's targets: ``(name, numerator row, denominator row, column, bound, "max" or "min", words)``.
TARGETS = (
    ("analysis after loading vs I/O floor", "analysis", "io_floor", "seconds", 0.1, "max", "at most 0.1x"),
    ("naive per-subset PCA vs analysis after loading", "naive_pca", "analysis", "seconds", 20.0, "min",
     "at least 20x"),
    ("validated loading vs plain read (I/O floor)", "load_validate", "io_floor", "seconds", 1.3, "max",
     "at most 1.3x"),
)
#: The memory target: the largest cohort's peak memory within this factor of the smallest's.
MEMORY_RATIO_TARGET = 1.3
#: The peer's package (with pyarrow to read the recordings) and the most seconds its installation may take.
PEER_PACKAGE = "gaitmap"
PEER_REQUIREMENTS = (PEER_PACKAGE, "pyarrow")
PEER_INSTALL_TIMEOUT_S = 1800
#: Rounds per stage (its best is reported): on this 2-core VM single runs of the I/O floor ranged from
#: 0.56 to 1.02 s within one process, and 3 rounds left the ratios noisy by about 30 %.
REPEAT = 5


def _interleaved_best(functions: list[Callable[[], object]], repeat: int) -> list[tuple[float, object]]:
    """Each function's best time of ``repeat`` rounds and its last result; a round runs each once, in order.

    Stages whose ratio is reported (a loader against the I/O floor) are timed side by side: a
    slow spell of the machine (the floor's first runs on this VM took 0.9-1.0 s, later ones
    0.56 s) then falls on both sides of a ratio, not on one.
    """
    best = [float("inf")] * len(functions)
    results: list[object] = [None] * len(functions)
    for _ in range(repeat):
        for number, function in enumerate(functions):
            start = time.perf_counter()
            results[number] = function()
            best[number] = min(best[number], time.perf_counter() - start)
    return list(zip(best, results))


def _project_tables(study: Study, reduced: ReducedStudy) -> dict[str, pd.DataFrame]:
    """Objectives 3-5's angle tables, as the notebooks compute them."""
    calibrations = calibrate_study(study, reduced)
    tables = {kind: convergence_table(calibrations, kind) for kind in ("incremental", "to_last", "retest")}
    tables["cross_test"] = cross_test_table(calibrations)
    return tables


def _reduce_all(study: Study, recordings: list[Recording]) -> ReducedStudy:
    plan = segmentation_plan(study.sensors)  # as reduce_study does: the driver sensors resolved once
    return ReducedStudy.concat(reduce_recording(r, study.sensors, plan=plan) for r in recordings)


#: The columns that identify one angle of each table (beside ``subject_id``, ``sensor_id``).
_ANGLE_KEYS = {"incremental": ["tex", "subset", "superset"], "to_last": ["tex", "subset"],
               "retest": ["tex", "subset_a", "subset_b"], "cross_test": ["tex_pair"]}


def compare_angles(naive: dict[str, pd.DataFrame], project: dict[str, pd.DataFrame]) -> dict[str, dict]:
    """The naive baseline's angles against the project's, table by table.

    Parameters
    ----------
    naive : dict of str to pandas.DataFrame
        :func:`analysis.study.naive.naive_angle_tables`.
    project : dict of str to pandas.DataFrame
        The project's tables of the same kinds (``incremental``, ``to_last``, ``retest``,
        ``cross_test``).

    Returns
    -------
    dict of str to dict
        Per kind: ``project_rows``, ``naive_rows``, ``matched`` (rows with the same key in
        both) and ``max_difference_deg`` (over the matched rows; 0 with none).
    """
    result = {}
    for kind, keys in _ANGLE_KEYS.items():
        keys = ["subject_id", "sensor_id", *keys]
        ours, theirs = project[kind], naive[kind]
        if len(ours) and len(theirs):
            merged = ours[keys + ["angle_deg"]].merge(theirs[keys + ["angle_deg"]], on=keys,
                                                      suffixes=("_project", "_naive"))
            difference = (merged["angle_deg_project"] - merged["angle_deg_naive"]).abs()
            matched, worst = len(merged), float(difference.max()) if len(merged) else 0.0
        else:
            matched, worst = 0, 0.0
        result[kind] = {"project_rows": len(ours), "naive_rows": len(theirs), "matched": matched,
                        "max_difference_deg": worst}
    return result


def _row(kind: str, name: str, **values) -> dict:
    row = dict.fromkeys(COLUMNS, np.nan)
    row.update(kind=kind, name=name, note="")
    row.update(values)
    return row


def stage_rows(study_dir: Path, repeat: int) -> tuple[list[dict], dict, list[Recording], Study]:
    """Time the stages on one study (see the module docstring).

    Parameters
    ----------
    study_dir : Path
        The study folder.
    repeat : int
        Each stage's best of this many rounds (the stages of a ratio run side by side in each).

    Returns
    -------
    rows : list of dict
        One row per stage (the columns :data:`COLUMNS`).
    info : dict
        The study's size and the naive baseline's agreement (:func:`compare_angles`).
    recordings : list of Recording
        The loaded recordings.
    study : Study
        The (lazily loaded) study.
    """
    study = load_study(study_dir, load_recordings=False)
    files = [study.root / f for f in study.recordings["file"]]
    (t_threads, n_samples), (t_single, _), (t_load, recordings), (t_serial, _) = _interleaved_best([
        lambda: sum(pq.read_table(f).num_rows for f in files),
        lambda: sum(pq.read_table(f, use_threads=False).num_rows for f in files),
        lambda: list(study.load_recordings(study.recording_keys)),
        lambda: list(study.load_recordings(study.recording_keys, read_ahead=0)),
    ], repeat)
    t_io = min(t_threads, t_single)  # the least a plain read took, either way
    reduced: list = []  # the round's reduction, which that round's compare stage uses

    def reduce() -> None:
        reduced[:] = [_reduce_all(study, recordings)]

    (t_reduce, _), (t_compare, project), (t_analysis, _), (t_naive, naive) = _interleaved_best([
        reduce,
        lambda: _project_tables(study, reduced[0]),
        lambda: _project_tables(study, _reduce_all(study, recordings)),
        lambda: naive_angle_tables(study, recordings),
    ], repeat)
    agreement = compare_angles(naive, project)
    sensor_samples = int(n_samples) * len(study.sensors)
    common = {"subjects": len(study.subjects), "recordings": len(files), "sensor_samples": sensor_samples}
    n_pca = int(naive["n_pca"]["n_pca"].iloc[0])
    rows_compared = sum(item["project_rows"] for item in agreement.values())
    same_rows = all(item["project_rows"] == item["naive_rows"] == item["matched"] for item in agreement.values())
    naive_note = (f"{n_pca} PCAs; {rows_compared} angles compared"
                  + ("" if same_rows else "; ROW SETS DIFFER: " + json.dumps(agreement)))
    rows = [
        _row("stage", "io_floor", seconds=t_io, note=f"pyarrow.parquet.read_table of every file: the faster of Arrow's "
             f"threads on ({t_threads:.3f} s) and off ({t_single:.3f} s)", **common),
        _row("stage", "load_validate", seconds=t_load, note=f"Study.load_recordings of every file ({READ_AHEAD} read "
             f"ahead in threads; {os.cpu_count()} logical cores)", **common),
        _row("stage", "load_one_at_a_time", seconds=t_serial, note="the same with read_ahead=0: one file after the "
             "other, one thread", **common),
        _row("stage", "reduce", seconds=t_reduce, note="segmentation and moments of every recording", **common),
        _row("stage", "compare", seconds=t_compare, note="calibrations and angle tables of Objectives 3-5",
             **common),
        _row("stage", "analysis", seconds=t_analysis, note="reduce + compare: the analysis after loading",
             **common),
        _row("stage", "naive_pca", seconds=t_naive, note=naive_note,
             max_difference_deg=max(item["max_difference_deg"] for item in agreement.values()), **common),
    ]
    for row in rows:
        row["x_io_floor"] = row["seconds"] / t_io
    info = {"study": study.name, "samples": int(n_samples), "sensors": len(study.sensors), "repeat": repeat,
            "agreement": agreement, "same_rows": same_rows, "n_pca": n_pca}
    return rows, info, recordings, study


# --- cohorts ------------------------------------------------------------------------------


def cohort_worker(study_dir: Path) -> dict:
    """Load, reduce and analyse one study in this process; its times and peak memory.

    Run in a fresh process per cohort (``--cohort-worker DIR``), so that the peak resident
    memory is this study's (imports included).  The cohort is streamed subject by subject
    (:func:`analysis.study.stream.stream_angle_tables`): a subject's recordings are read and
    reduced, its Objectives 3-5 tables written to a temporary Parquet file, and the subject dropped.

    Parameters
    ----------
    study_dir : Path
        The study folder.

    Returns
    -------
    dict
        ``load_seconds``, ``reduce_seconds``, ``compare_seconds``, ``recordings``,
        ``peak_rss_mb`` (:func:`peak_rss_mb`).
    """
    study = load_study(study_dir, load_recordings=False)
    seconds: dict = {}
    with tempfile.TemporaryDirectory(prefix="bench-tables-") as folder:
        stream_angle_tables(study, Path(folder) / "tables", seconds=seconds)
    return {"load_seconds": seconds.get("load", 0.0), "reduce_seconds": seconds.get("reduce", 0.0),
            "compare_seconds": seconds.get("compare", 0.0), "recordings": len(study.recordings),
            "subjects": len(study.subjects), "peak_rss_mb": peak_rss_mb()}


def peak_rss_mb() -> float:
    """The peak resident memory of this process, MB: ``VmHWM`` of ``/proc/self/status``.

    ``VmHWM`` belongs to the process's own address space, so a fresh process (``exec``) counts
    only its own pages; ``ru_maxrss`` is not used where ``/proc`` exists because Linux carries it
    over ``exec`` from the forking parent (a worker started by a parent holding 480 MB would
    report at least 480 MB).

    Returns
    -------
    float
        Megabytes (2^20 bytes).
    """
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def cohort_rows(sizes: tuple[int, ...], *, repetitions: int, tests: tuple[str, ...] | None,
                build_dir: Path, cohort_dir: Path | None = None) -> list[dict]:
    """Generate each cohort under ``build_dir``, analyse it in a fresh process, remove it.

    With ``cohort_dir``, the cohorts are kept there instead and reused by later runs while the
    options and the simulator's source (:func:`analysis.simulate.kept.simulator_version`) are the same;
    a reused cohort's ``generate_seconds`` is the time recorded when it was generated.

    Parameters
    ----------
    sizes : tuple of int
        Subjects per cohort.
    repetitions : int
        Repetitions of each motion test.
    tests : tuple of str or None
        Motion tests simulated (default every test of the protocol).
    build_dir : Path
        Where the temporary cohort folders go (each unique, removed afterwards).
    cohort_dir : Path, optional
        Where to keep the generated cohorts for reuse (not removed).

    Returns
    -------
    list of dict
        One row per cohort (the columns :data:`COLUMNS`).

    Raises
    ------
    RuntimeError
        The worker process failed (its standard error is in the message).
    """
    from analysis.simulate.cohort import SimulationOptions, generate_study

    rows = []
    build_dir.mkdir(parents=True, exist_ok=True)
    for size in sizes:
        options = SimulationOptions(n_subjects=size, repetitions=repetitions,
                                    **({} if tests is None else {"tests": tests}))
        if cohort_dir is None:
            folder, t_generate = Path(tempfile.mkdtemp(prefix=f"bench-cohort{size}-", dir=build_dir)), None
        else:
            folder, t_generate = kept_cohort(cohort_dir, options)
        reused = t_generate is not None
        try:
            if not reused:
                start = time.perf_counter()
                generate_study(folder / "study", options, workers=None)  # every usable core
                t_generate = time.perf_counter() - start
                if cohort_dir is not None:
                    kept_cohort(cohort_dir, options, t_generate)
            start = time.perf_counter()
            done = subprocess.run([sys.executable, "-m", "analysis.study.bench", "--cohort-worker",
                                   str(folder / "study")], capture_output=True, text=True, check=False)
            wall = time.perf_counter() - start
        finally:
            if cohort_dir is None:
                shutil.rmtree(folder, ignore_errors=True)
        if done.returncode != 0:
            raise RuntimeError(f"cohort of {size} subject(s): the worker failed (status {done.returncode}):\n"
                               f"{done.stderr[-2000:]}")
        result = json.loads(done.stdout.strip().splitlines()[-1])
        imports = wall - result["load_seconds"] - result["reduce_seconds"] - result["compare_seconds"]
        rows.append(_row("cohort", f"cohort_{size}", subjects=size, recordings=result["recordings"], seconds=wall,
                         peak_rss_mb=result["peak_rss_mb"], generate_seconds=t_generate,
                         note=(f"fresh process: waiting for loading (read ahead) {result['load_seconds']:.2f} s, "
                               f"reduce {result['reduce_seconds']:.2f} s, compare {result['compare_seconds']:.2f} s, "
                               f"start-up and imports {imports:.2f} s"
                               + ("; cohort kept from an earlier run (its generation time then)" if reused else ""))))
    return rows


# --- the peer: gaitmap's PcaAlignment in a throwaway environment ----------------------------

_PEER_SCRIPT = textwrap.dedent("""
    import json, sys, time
    import pandas as pd
    from gaitmap.preprocessing.sensor_alignment import PcaAlignment
    files, sensors = json.loads(sys.stdin.read())
    frames = []
    for file in files:
        table = pd.read_parquet(file)
        for sensor in sensors:
            part = table[[f"{sensor}.{q}_{a}" for q in ("acc", "gyr") for a in "xyz"]]
            part.columns = [f"{q}_{a}" for q in ("acc", "gyr") for a in "xyz"]
            frames.append(part.reset_index(drop=True))
    try:  # target_axis appeared in gaitmap 2; before, the y axis was the only target
        aligner = PcaAlignment(target_axis="y", pca_plane_axis=("gyr_x", "gyr_y"))
    except TypeError:
        aligner = PcaAlignment(pca_plane_axis=("gyr_x", "gyr_y"))
    start = time.perf_counter()
    for frame in frames:
        aligner.clone().align(frame)
    print(json.dumps({"seconds": time.perf_counter() - start, "alignments": len(frames),
                      "sensor_samples": sum(len(frame) for frame in frames)}))
""")


def peer_row(study: Study, build_dir: Path) -> dict:
    """Time gaitmap's ``PcaAlignment`` on the study's motion recordings, in a venv under ``build_dir``.

    The environment (``build_dir/bench-peers``) is created and gaitmap installed from the
    package registry with pip on first use; if either fails the row says so (``note``) and
    has no time.

    Parameters
    ----------
    study : Study
        The study whose motion recording files are aligned (every sensor of each).
    build_dir : Path
        Where the throwaway environment goes.

    Returns
    -------
    dict
        The ``gaitmap_pca`` row (the columns :data:`COLUMNS`; ``recordings`` and ``sensor_samples``
        are the motion recordings', the quiet stance is not aligned).
    """
    venv = build_dir / "bench-peers"
    python = venv / "bin" / "python"
    motion = study.recordings[study.recordings["test"] != STATIC_TEST]
    files = [str(study.root / f) for f in motion["file"]]
    common = {"subjects": len(study.subjects), "recordings": len(files)}

    def failed(what: str, completed) -> dict:
        tail = (completed.stderr or completed.stdout or "").strip().splitlines()[-1:] or [""]
        message = f"{what} failed (status {completed.returncode}): {tail[0][:300]}"
        print(f"bench: {message}; continuing without the peer", file=sys.stderr)
        return _row("peer", "gaitmap_pca", note=message, **common)

    if not python.exists():
        made = subprocess.run([sys.executable, "-m", "venv", str(venv)], capture_output=True, text=True)
        if made.returncode != 0:
            return failed(f"creating {venv}", made)
    check = subprocess.run([str(python), "-c", "import gaitmap, pyarrow"], capture_output=True, text=True)
    if check.returncode != 0:
        print(f"bench: installing {', '.join(PEER_REQUIREMENTS)} into {venv} (pip, from the registry) ...",
              file=sys.stderr)
        try:
            installed = subprocess.run([str(python), "-m", "pip", "install", "--quiet", *PEER_REQUIREMENTS],
                                       capture_output=True, text=True, timeout=PEER_INSTALL_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            installed = subprocess.CompletedProcess([], 124, "", f"timed out after {PEER_INSTALL_TIMEOUT_S} s")
        if installed.returncode != 0:
            return failed(f"pip install {PEER_PACKAGE}", installed)
    done = subprocess.run([str(python), "-c", _PEER_SCRIPT], input=json.dumps([files, list(study.sensor_ids)]),
                          capture_output=True, text=True)
    if done.returncode != 0:
        return failed("the gaitmap run", done)
    result = json.loads(done.stdout.strip().splitlines()[-1])
    return _row("peer", "gaitmap_pca", seconds=result["seconds"], sensor_samples=result["sensor_samples"],
                note=f"PcaAlignment(pca_plane_axis=('gyr_x', 'gyr_y')) to y: .align on "
                     f"{result['alignments']} sensor recordings (one PCA each, no subsets); file reading "
                     "not timed", **common)


# --- outputs ------------------------------------------------------------------------------


def machine() -> dict:
    """The machine and versions the numbers were measured on.

    Returns
    -------
    dict
        ``cpu`` (model name), ``cores`` (logical, and those this process may use), ``ram_gb``,
        ``python``, ``numpy``, ``pandas``, ``pyarrow``, ``platform``.
    """
    import pyarrow

    cpu = platform.processor() or "unknown"
    ram_gb = float("nan")
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal"):
                ram_gb = int(line.split()[1]) / 1024**2
                break
    except OSError:
        pass
    return {"cpu": cpu, "cores": f"{os.cpu_count()} logical ({usable_cores()} usable by this process)",
            "ram_gb": round(ram_gb, 1), "python": platform.python_version(), "numpy": np.__version__,
            "pandas": pd.__version__, "pyarrow": pyarrow.__version__, "platform": platform.platform()}


def _met(ratio: float, bound: float, sense: str) -> str:
    """``yes``/``no`` for a ratio against its bound (``sense`` ``max``: at most, ``min``: at least)."""
    if not np.isfinite(ratio):
        return "not measured"
    return "yes" if (ratio <= bound if sense == "max" else ratio >= bound) else "no"


def targets_table(frame: pd.DataFrame) -> pd.DataFrame:
    """Issue 13's targets against the measured ratios (one run).

    Parameters
    ----------
    frame : pandas.DataFrame
        The benchmark table (:data:`COLUMNS`).

    Returns
    -------
    pandas.DataFrame
        ``target``, ``wanted``, ``measured`` (the ratio), ``met`` (``yes``/``no``/``not measured``).
    """
    value = dict(zip(frame["name"], frame["seconds"]))
    rows = []
    for name, numerator, denominator, _, bound, sense, words in TARGETS:
        ratio = value.get(numerator, np.nan) / value.get(denominator, np.nan)
        rows.append({"target": name, "wanted": words, "measured": ratio, "met": _met(ratio, bound, sense)})
    cohorts = frame[frame["kind"] == "cohort"].sort_values("subjects")
    ratio = np.nan
    name = "peak memory, largest vs smallest cohort"
    if len(cohorts) >= 2:
        ratio = cohorts["peak_rss_mb"].iloc[-1] / cohorts["peak_rss_mb"].iloc[0]
        name = (f"peak memory, {int(cohorts['subjects'].iloc[-1])} vs {int(cohorts['subjects'].iloc[0])} "
                "subjects")
    rows.append({"target": name, "wanted": f"at most {MEMORY_RATIO_TARGET:g}x", "measured": ratio,
                 "met": _met(ratio, MEMORY_RATIO_TARGET, "max")})
    rows.append({"target": "make paper wall time vs before issue 13", "wanted": "at most 0.5x",
                 "measured": np.nan, "met": "not measured (time `make paper` itself)"})
    return pd.DataFrame(rows)


def benchmark_figure(frame: pd.DataFrame):
    """Stage times as bars with the I/O floor line; cohort time and peak memory against subjects.

    Parameters
    ----------
    frame : pandas.DataFrame
        The benchmark table (:data:`COLUMNS`).

    Returns
    -------
    matplotlib.figure.Figure
        Two panels (one when there is no cohort row).
    """
    import matplotlib.pyplot as plt

    from analysis.study.figures import use_style

    use_style()
    stages = frame[frame["kind"].isin(["stage", "peer"]) & frame["seconds"].notna()]
    cohorts = frame[frame["kind"] == "cohort"].sort_values("subjects")
    figure, axes = plt.subplots(1, 2 if len(cohorts) else 1, figsize=(10 if len(cohorts) else 5.5, 3.8),
                                squeeze=False)
    axis = axes[0, 0]
    axis.bar(stages["name"], stages["seconds"], color="C0")
    floor = frame.loc[frame["name"] == "io_floor", "seconds"]
    if len(floor):
        axis.axhline(float(floor.iloc[0]), color="C3", linestyle="--", label="I/O floor")
        axis.legend(loc="upper left")
    axis.set_yscale("log")
    axis.set_ylabel("seconds (best of the runs, log scale)")
    subjects = int(stages["subjects"].iloc[0]) if len(stages) else 0
    axis.set_title(f"stages on one study ({subjects} subjects)")
    axis.tick_params(axis="x", labelrotation=30)
    if len(cohorts):
        axis = axes[0, 1]
        axis.plot(cohorts["subjects"], cohorts["seconds"], "o-", color="C0", label="wall time (imports included)")
        axis.set_xlabel("subjects")
        axis.set_ylabel("seconds", color="C0")
        memory = axis.twinx()
        memory.plot(cohorts["subjects"], cohorts["peak_rss_mb"], "s--", color="C1", label="peak memory")
        memory.set_ylabel("peak resident memory (MB)", color="C1")
        memory.set_ylim(bottom=0)
        memory.grid(False)
        axis.set_ylim(bottom=0)
        axis.set_title("cohorts: load + reduce + Objectives 3-5, fresh process")
    figure.tight_layout()
    return figure


def write_outputs(frame: pd.DataFrame, info: dict, figures_dir: Path, json_path: Path) -> list[Path]:
    """Write ``benchmark.csv``, ``.md``, ``.png``, ``.pdf`` into ``figures_dir`` and the JSON report.

    Parameters
    ----------
    frame : pandas.DataFrame
        The benchmark table (:data:`COLUMNS`).
    info : dict
        The study's size, the naive baseline's agreement and the machine.
    figures_dir : Path
        The output folder (``figures/`` for ``make bench``).
    json_path : Path
        The JSON report (``build/bench.json``).

    Returns
    -------
    list of Path
        The files written.
    """
    import matplotlib.pyplot as plt

    from analysis.study.outputs import save_figure, write_table, write_text
    from analysis.study.stats import to_markdown

    csv_path, _ = write_table(frame, "benchmark", figures_dir, with_markdown=False)
    shown = frame.copy()
    shown["M sensor-samples/s"] = shown["sensor_samples"] / shown["seconds"] / 1e6
    stages = shown[shown["kind"].isin(["stage", "peer"])][
        ["name", "seconds", "x_io_floor", "M sensor-samples/s", "max_difference_deg", "note"]]
    cohorts = shown[shown["kind"] == "cohort"][
        ["subjects", "recordings", "generate_seconds", "seconds", "peak_rss_mb", "note"]]
    lines = [
        "# Benchmark (`make bench`, issue 13)\n",
        f"Study `{info['study']}`: {int(frame['recordings'].iloc[0])} recordings, {info['samples']:,} samples x "
        f"{info['sensors']} sensors; each stage the best of {info['repeat']} rounds, one process (a round: the "
        "two plain reads and two loading stages one after the other, then the four analysis stages).\n",
        "## Stages\n", to_markdown(stages),
        f"\nThe naive baseline ran {info['n_pca']} PCAs; its angles against the project's tables: "
        + "; ".join(f"{kind} {item['matched']} of {item['project_rows']} rows matched, largest difference "
                    f"{item['max_difference_deg']:.2e} deg" for kind, item in info["agreement"].items()) + ".\n",
    ]
    if len(cohorts):
        lines += ["\n## Cohorts (simulated; each analysed in a fresh process, peak = its VmHWM)\n",
                  to_markdown(cohorts)]
    lines += ["\n## Targets (ratios, one run)\n", to_markdown(targets_table(frame)),
              "\n## Machine\n", to_markdown(pd.DataFrame([info["machine"]]).T.reset_index()
                                            .set_axis(["item", "value"], axis=1))]
    if info.get("peers_message"):
        lines += [f"\n{info['peers_message']}\n"]
    md_path = write_text("\n".join(lines), "benchmark", figures_dir)
    figure = benchmark_figure(frame)
    try:
        png, pdf = save_figure(figure, "benchmark", figures_dir)
    finally:
        plt.close(figure)
    report = {**info, "rows": json.loads(frame.to_json(orient="records"))}
    atomic_write(json_path, lambda tmp: tmp.write_text(json.dumps(report, indent=1, sort_keys=True) + "\n"))
    return [csv_path, md_path, png, pdf, json_path]


def _sizes(text: str) -> tuple[int, ...]:
    try:
        sizes = tuple(int(part) for part in text.split(",") if part.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"--cohorts: expected sizes like 5,20,100, got {text!r}") from None
    if any(size < 1 for size in sizes):
        raise argparse.ArgumentTypeError(f"--cohorts: every size must be at least 1, got {text!r}")
    return sizes


def main(argv: list[str] | None = None) -> int:
    """Time the stages, the naive baseline, the peer and the cohorts; write the tables and the plot.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments (default ``sys.argv[1:]``): ``--study DIR`` (default
        :data:`analysis.paths.DEFAULT_STUDY`), ``--repeat N`` (each stage's best of N rounds,
        default :data:`REPEAT`), ``--cohorts 5,20,100`` (subjects per cohort; ``""`` for none),
        ``--cohort-repetitions R`` (default 5), ``--cohort-tests T1,T5`` (default every test),
        ``--peers`` (gaitmap in a throwaway environment), ``--figures-dir DIR`` (default
        ``figures/``), ``--json FILE`` (default ``build/bench.json``), ``--build-dir DIR``
        (temporary cohorts and the peer environment, default ``build/``), ``--cohort-dir DIR`` (keep
        the generated cohorts there and reuse them, :func:`cohort_rows`).

    Returns
    -------
    int
        The exit status: 0.

    Raises
    ------
    InputError
        ``--repeat`` below 1 or a study folder that does not exist.
    """
    parser = argparse.ArgumentParser(prog="python -m analysis.study.bench", description=__doc__.splitlines()[0])
    parser.add_argument("--study", type=Path, default=paths.DEFAULT_STUDY)
    parser.add_argument("--repeat", type=int, default=REPEAT)
    parser.add_argument("--cohorts", type=_sizes, default=DEFAULT_COHORTS)
    parser.add_argument("--cohort-repetitions", type=int, default=5)
    parser.add_argument("--cohort-tests", default=None, help="comma-separated motion tests (default: all)")
    parser.add_argument("--peers", action="store_true", help="also time gaitmap's PcaAlignment (throwaway venv)")
    parser.add_argument("--figures-dir", type=Path, default=paths.FIGURES_DIR)
    parser.add_argument("--json", type=Path, default=paths.BUILD_DIR / "bench.json")
    parser.add_argument("--build-dir", type=Path, default=paths.BUILD_DIR)
    parser.add_argument("--cohort-dir", type=Path, default=None,
                        help="keep the generated cohorts here and reuse them while the simulator is unchanged")
    parser.add_argument("--cohort-worker", type=Path, default=None, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.cohort_worker is not None:
        print(json.dumps(cohort_worker(args.cohort_worker)))
        return 0
    if args.repeat < 1:
        raise InputError(f"--repeat must be at least 1, got {args.repeat}")
    if not args.study.is_dir():
        raise InputError(f"--study {args.study}: no such study folder (make data writes the default one)")
    rows, info, _, study = stage_rows(args.study, args.repeat)
    info["machine"] = machine()
    if args.peers:
        rows.append(peer_row(study, args.build_dir))
        if rows[-1]["note"].startswith(("pip install", "creating", "the gaitmap run")):
            info["peers_message"] = f"Peer (gaitmap): {rows[-1]['note']}."
    else:
        info["peers_message"] = "Peer (gaitmap's PcaAlignment): skipped; `make bench PEERS=1` times it."
        print("bench: gaitmap's PcaAlignment skipped (make bench PEERS=1 installs it into a throwaway "
              "environment under build/)", file=sys.stderr)
    floor = rows[0]["seconds"]
    if args.cohorts:
        tests = None if args.cohort_tests is None else tuple(t for t in args.cohort_tests.split(",") if t)
        rows += cohort_rows(args.cohorts, repetitions=args.cohort_repetitions, tests=tests,
                            build_dir=args.build_dir, cohort_dir=args.cohort_dir)
    frame = pd.DataFrame(rows, columns=list(COLUMNS))
    frame["x_io_floor"] = np.where(frame["kind"] == "cohort", np.nan, frame["seconds"] / floor)
    written = write_outputs(frame, info, args.figures_dir, args.json)
    print(f"study {info['study']}: {len(study.recordings)} recordings, {info['samples']} samples x "
          f"{info['sensors']} sensors, best of {args.repeat}")
    print(frame[["kind", "name", "subjects", "seconds", "x_io_floor", "peak_rss_mb", "generate_seconds",
                 "max_difference_deg"]].to_string(index=False))
    print(targets_table(frame).to_string(index=False))
    print("wrote " + ", ".join(str(p) for p in written))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
