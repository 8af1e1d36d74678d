"""Generated cohorts kept on disk and reused while the simulator and the options are unchanged.

Generating a simulated cohort takes minutes (about 7 s per subject on 2 cores); the benchmark
(``make bench``) and the accuracy study (``make accuracy``) keep the cohorts they generate in a
folder of their own under ``build/`` and reuse one while its options and the simulator's source
(:func:`simulator_version`) are those it was generated with.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import time
from pathlib import Path

from analysis.atomic import atomic_write

#: The stamp file of a kept cohort (inside its folder, beside ``study/``; the benchmark's name, kept so that
#: the cohorts it kept before this module existed are still found).
STAMP_FILE = "bench-cohort.json"


def simulator_version() -> str:
    """A digest of the simulator's source and templates: a kept cohort is reused only while it matches.

    Returns
    -------
    str
        The hexadecimal BLAKE2b digest (16 bytes) of every file under ``analysis/simulate/`` but this
        one (paths and contents, in sorted order).
    """
    digest = hashlib.blake2b(digest_size=16)
    folder = Path(__file__).resolve().parent
    own = Path(__file__).resolve()
    for file in sorted(p for p in folder.rglob("*")
                       if p.is_file() and "__pycache__" not in p.parts and p.resolve() != own):
        digest.update(file.relative_to(folder).as_posix().encode() + b"\0" + file.read_bytes() + b"\0")
    return digest.hexdigest()


def kept_cohort(cohort_dir: Path, options, generate_seconds: float | None = None, *,
                prefix: str = "cohort") -> tuple[Path, float | None]:
    """The folder of a kept cohort and its recorded generation time (``None``: not generated yet).

    Parameters
    ----------
    cohort_dir : Path
        Where the cohorts are kept.
    options : SimulationOptions
        The cohort's options (their ``repr`` is part of the stamp).
    generate_seconds : float, optional
        Record this generation time: the cohort was just generated into ``<folder>/study``.  The
        cohorts kept beside it with the same prefix, size and options but another simulator
        (stale: never reused again) are then removed, so that the folder does not grow by a
        cohort per change of the simulator (a 100-subject cohort is about 0.9 GB).
    prefix : str
        The folder name's start (then the number of subjects and a digest of the stamp).

    Returns
    -------
    folder : Path
        ``cohort_dir/<prefix><n_subjects>-<digest>``; the study is its ``study/`` sub-folder.
    generate_seconds : float or None
        The recorded time, or ``None`` when no matching cohort is kept there.
    """
    stamp = {"options": repr(options), "simulator": simulator_version()}
    digest = hashlib.blake2b(json.dumps(stamp).encode(), digest_size=6).hexdigest()
    folder = Path(cohort_dir) / f"{prefix}{options.n_subjects}-{digest}"
    stamp_file = folder / STAMP_FILE
    if generate_seconds is not None:
        record = json.dumps({**stamp, "generate_seconds": generate_seconds})
        atomic_write(stamp_file, lambda tmp: tmp.write_text(record))
        _remove_stale(folder, stamp, f"{prefix}{options.n_subjects}-")
        return folder, generate_seconds
    try:
        kept = json.loads(stamp_file.read_text())
    except (OSError, ValueError):
        return folder, None
    if {key: kept.get(key) for key in stamp} != stamp or not (folder / "study" / "recordings.csv").is_file():
        return folder, None
    return folder, float(kept["generate_seconds"])


def _remove_stale(current: Path, stamp: dict, name_start: str) -> None:
    """Remove the kept cohorts beside ``current`` named ``name_start*`` whose stamp has its options, another simulator.

    A folder without a readable stamp (a generation that was stopped) or with other options is left alone.
    """
    for other in current.parent.glob(f"{name_start}*"):
        if other == current or not other.is_dir():
            continue
        try:
            kept = json.loads((other / STAMP_FILE).read_text())
        except (OSError, ValueError):
            continue
        if kept.get("options") == stamp["options"] and kept.get("simulator") != stamp["simulator"]:
            shutil.rmtree(other, ignore_errors=True)


def generated_cohort(cohort_dir: Path, options, *, prefix: str = "cohort", progress: bool = False) -> Path:
    """The study folder of a kept cohort with these options, generated first if none is kept.

    Parameters
    ----------
    cohort_dir : Path
        Where the cohorts are kept.
    options : SimulationOptions
        The cohort's options.
    prefix : str
        As :func:`kept_cohort`.
    progress : bool
        Show the simulator's progress bar.

    Returns
    -------
    Path
        ``<folder>/study`` (a study in the layout of ``data/README.md``, with its ``truth/``).
    """
    from analysis.simulate.cohort import generate_study

    folder, seconds = kept_cohort(cohort_dir, options, prefix=prefix)
    if seconds is None:
        start = time.perf_counter()
        generate_study(folder / "study", options, progress=progress)
        kept_cohort(cohort_dir, options, time.perf_counter() - start, prefix=prefix)
    return folder / "study"
