"""What this process may use of the machine it runs on: the one place of that rule.

:func:`usable_cores` is the default number of worker processes (the simulator's,
:func:`analysis.simulate.cohort.generate_study` with ``workers=None``) and a figure of the
benchmark's machine table (:func:`analysis.study.bench.machine`).
"""

from __future__ import annotations

import os

__all__ = ["usable_cores"]


def usable_cores() -> int:
    """The logical cores this process may run on (its CPU affinity where the system has one), at least 1.

    Returns
    -------
    int
        ``len(os.sched_getaffinity(0))`` on Linux (a container or ``taskset`` may allow fewer than
        the machine has), else ``os.cpu_count()``; 1 when neither is known.
    """
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return os.cpu_count() or 1
