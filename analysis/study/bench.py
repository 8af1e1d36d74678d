"""Benchmark: the pipeline's stages against the I/O floor (``make bench``).

    python -m analysis.study.bench [--study DIR] [--repeat N]

Stages, each timed (best of ``--repeat``) on the same study:

* ``io_floor``: reading every recording file with pyarrow, nothing else — the least any
  loader can cost;
* ``load_validate``: :func:`analysis.layout.read_recording` on every file (validation, unit
  conversion, saturation counts);
* ``reduce``: :func:`analysis.study.reduce.reduce_recording` on the loaded recordings
  (segmentation + moments: the only step that touches samples);
* ``calibrate_compare``: every calibration from every subset (Objectives 3-5).

Prints samples per second and the ratio to the I/O floor; writes ``build/bench.json``.
Speed targets are checked here, never in unit tests.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import pyarrow.parquet as pq

from analysis import paths
from analysis.atomic import atomic_write
from analysis.layout import load_study
from analysis.study.objectives import calibrate_study, convergence_table, cross_test_table
from analysis.study.reduce import ReducedStudy, reduce_recording


def _best(function, repeat: int) -> tuple[float, object]:
    best, result = float("inf"), None
    for _ in range(repeat):
        start = time.perf_counter()
        result = function()
        best = min(best, time.perf_counter() - start)
    return best, result


def main(argv: list[str] | None = None) -> int:
    """Time the pipeline's stages on a study, print the table and write the JSON report.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments (default ``sys.argv[1:]``): ``--study DIR`` (default
        :data:`analysis.paths.DEFAULT_STUDY`), ``--repeat N`` (each stage's best of N runs,
        default 3), ``--out FILE`` (default ``build/bench.json``).

    Returns
    -------
    int
        The exit status: 0.
    """
    parser = argparse.ArgumentParser(prog="python -m analysis.study.bench", description=__doc__.splitlines()[0])
    parser.add_argument("--study", type=Path, default=paths.DEFAULT_STUDY)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--out", type=Path, default=paths.BUILD_DIR / "bench.json")
    args = parser.parse_args(argv)
    study = load_study(args.study, load_recordings=False)
    files = [study.root / f for f in study.recordings["file"]]
    n_samples = 0

    def io_floor():
        return sum(pq.read_table(f).num_rows for f in files)

    t_io, n_samples = _best(io_floor, args.repeat)
    t_load, recordings = _best(lambda: [study.load_recording(r.subject_id, r.test, r.repetition)
                                        for r in study.recordings.itertuples()], args.repeat)
    t_reduce, reduced = _best(lambda: ReducedStudy.concat(reduce_recording(r, study.sensors) for r in recordings),
                              args.repeat)

    def compare():
        calibrations = calibrate_study(study, reduced)
        return [convergence_table(calibrations, kind) for kind in ("incremental", "to_last", "retest")] + [
            cross_test_table(calibrations)]

    t_compare, _ = _best(compare, args.repeat)
    sensors = len(study.sensors)
    rows = {"io_floor": t_io, "load_validate": t_load, "reduce": t_reduce, "calibrate_compare": t_compare}
    print(f"study {study.name}: {len(files)} recordings, {n_samples} samples x {sensors} sensors "
          f"({n_samples * sensors * 6 / 1e6:.1f} M values), best of {args.repeat}")
    print(f"{'stage':20s} {'seconds':>8s} {'M sensor-samples/s':>19s} {'x I/O floor':>12s}")
    for name, seconds in rows.items():
        rate = n_samples * sensors / seconds / 1e6
        print(f"{name:20s} {seconds:8.3f} {rate:19.1f} {seconds / t_io:12.1f}")
    report = {"study": study.name, "recordings": len(files), "samples": n_samples, "sensors": sensors,
              "repeat": args.repeat, "seconds": rows}
    atomic_write(args.out, lambda tmp: tmp.write_text(json.dumps(report, indent=1, sort_keys=True) + "\n"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
