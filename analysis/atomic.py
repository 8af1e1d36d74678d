"""Atomic writes, written once: a file or a folder appears whole or not at all.

Every output of the package goes through here: study files (:mod:`analysis.layout`), the
simulated studies and the readers' studies (whole folders), tables and figures
(:mod:`analysis.study.outputs`).  The temporary names are unique per call (``tempfile``), in
the target's own folder (so the final rename is atomic on one file system), and start with a
dot, so two runs at once never write into each other's temporary files and a failed run
leaves the previous file or folder untouched.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

__all__ = ["atomic_write", "staged_folder"]


def atomic_write(path: str | Path, write: Callable[[Path], object], *, suffix: str = ".tmp") -> Path:
    """Write a file through a temporary file renamed onto ``path`` on success.

    Parameters
    ----------
    path : str or Path
        The file to (re)place.  Its folder is created if needed.
    write : callable
        ``write(tmp_path)`` writes the whole content to ``tmp_path``.
    suffix : str
        The temporary file's ending (for writers that choose a format by it, e.g. ``.ipynb``).

    Returns
    -------
    Path
        ``path``.  If ``write`` raises, ``path`` is left as it was and the temporary file is
        removed.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=suffix)
    os.close(handle)
    tmp = Path(name)
    try:
        write(tmp)
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


@contextlib.contextmanager
def staged_folder(target: str | Path) -> Iterator[Path]:
    """A fresh staging folder that replaces ``target`` when the ``with`` block succeeds.

    Parameters
    ----------
    target : str or Path
        The folder to (re)place.

    Yields
    ------
    Path
        An empty folder beside ``target``; write everything into it.  On success the old
        ``target`` (if any) is moved aside, the staging folder renamed onto ``target`` and the
        old one deleted; on an exception the staging folder is deleted and ``target`` is left
        as it was.
    """
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp"))
    try:
        yield staging
        backup = None
        if target.exists():
            backup = Path(tempfile.mkdtemp(dir=target.parent, prefix=f".{target.name}.", suffix=".old"))
            backup.rmdir()
            target.rename(backup)
        staging.rename(target)
        if backup is not None:
            shutil.rmtree(backup)
    finally:
        if staging.exists():
            shutil.rmtree(staging)
