"""Command line: write the simulated default study (and the box experiment).

Usage::

    python -m analysis.simulate [--out DIR] [--box-out DIR] [--subjects N] [--seed S]
                                [--sampling-rate-hz F] [--no-box] [--progress]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from analysis import paths
from analysis.simulate.box import generate_box_study
from analysis.simulate.cohort import DEFAULT_SEED, SimulationOptions, generate_study


def main(argv: list[str] | None = None) -> int:
    """Write the simulated study (and the box experiment) from command-line arguments.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments (default ``sys.argv[1:]``); see the module docstring and
        ``--help``.  ``--subjects`` and ``--repetitions`` must be at least 1.

    Returns
    -------
    int
        The exit status: 0 (argument errors exit with status 2 through argparse).
    """
    parser = argparse.ArgumentParser(prog="python -m analysis.simulate", description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=paths.DEFAULT_STUDY, help="study folder to write")
    parser.add_argument("--box-out", type=Path, default=paths.DEFAULT_BOX_STUDY, help="box-experiment folder")
    parser.add_argument("--subjects", type=int, default=5, help="number of subjects (the first 5 are Table 1)")
    parser.add_argument("--repetitions", type=int, default=5, help="repetitions of each motion test")
    parser.add_argument("--seed", type=int, default=DEFAULT_SEED)
    parser.add_argument("--sampling-rate-hz", type=float, default=100.0)
    parser.add_argument("--no-box", action="store_true", help="do not write the box experiment")
    parser.add_argument("--progress", action="store_true", help="show a progress bar")
    parser.add_argument("--workers", type=int, default=None,
                        help="processes simulating the recordings (default: every available core; same bytes)")
    args = parser.parse_args(argv)
    if args.subjects < 1 or args.repetitions < 1:
        parser.error("--subjects and --repetitions must be at least 1")
    options = SimulationOptions(seed=args.seed, n_subjects=args.subjects, repetitions=args.repetitions,
                                sampling_rate_hz=args.sampling_rate_hz)
    start = time.perf_counter()
    generate_study(args.out, options, progress=args.progress, workers=args.workers)
    print(f"wrote {args.out} ({args.subjects} subjects) in {time.perf_counter() - start:.1f} s")
    if not args.no_box:
        start = time.perf_counter()
        generate_box_study(args.box_out, options)
        print(f"wrote {args.box_out} in {time.perf_counter() - start:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
