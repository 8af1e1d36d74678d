"""Atomic writes, written once: a file or a folder appears whole or not at all.

Every output of the package goes through here: study files (:mod:`analysis.layout`), the
simulated studies and the readers' studies (whole folders), tables and figures
(:mod:`analysis.study.outputs`), the folders of ``make paper`` (:mod:`analysis.notebooks`).
The temporary names are unique per call (``tempfile``), in the target's own folder (so the
final rename is atomic on one file system), and start with a dot, so two runs at once never
write into each other's temporary files and a failed run leaves the previous file or folder
untouched.

A folder is replaced by :func:`replace_folder`: on Linux one ``renameat2(RENAME_EXCHANGE)``
swaps the new and the old folder atomically (a reader sees the old one or the new one, never
neither); where the kernel or the file system lacks it, two POSIX renames (old aside, new in
place) leave a window of two system calls in which the folder does not exist (a reader then
gets "no such file"); a process killed inside that window leaves the old folder whole under
its backup name (``.<name>.*.old`` beside it).
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

__all__ = ["atomic_write", "replace_folder", "staged_folder"]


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
        ``path``, with the mode of the file it replaced (a new file: the mode the umask gives).
        If ``write`` raises, ``path`` is left as it was and the temporary file is removed.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=suffix)
    os.close(handle)
    tmp = Path(name)
    try:
        write(tmp)
        tmp.chmod(path.stat().st_mode & 0o7777 if path.exists() else 0o666 & ~_umask())  # not mkstemp's 0600
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


_AT_FDCWD = -100
_RENAME_EXCHANGE = 2


def _exchange(a: Path, b: Path) -> bool:
    """Swap the entries ``a`` and ``b`` in one system call; False where that is not supported."""
    try:
        renameat2 = ctypes.CDLL(None, use_errno=True).renameat2
    except (AttributeError, OSError):  # not Linux, or a C library without it (glibc < 2.28)
        return False
    if renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP):  # the file system (or kernel) cannot exchange
        return False
    raise OSError(code, f"cannot exchange {a} and {b}: {os.strerror(code)}")


def replace_folder(staged: str | Path, target: str | Path) -> Path:
    """Put the folder ``staged`` in the place of ``target`` (same parent folder) and delete the old one.

    Parameters
    ----------
    staged : str or Path
        The complete new folder, beside ``target`` (a rename never crosses file systems).
    target : str or Path
        The folder to replace; it need not exist.

    Returns
    -------
    Path
        ``target``, now holding what ``staged`` held; ``staged`` no longer exists.  The swap is
        one atomic exchange where the system offers it, else two renames (module docstring).
    """
    staged, target = Path(staged), Path(target)
    if not target.exists():
        staged.rename(target)
        return target
    if _exchange(staged, target):
        shutil.rmtree(staged)  # now the old folder
        return target
    backup = Path(tempfile.mkdtemp(dir=target.parent, prefix=f".{target.name}.", suffix=".old"))
    backup.rmdir()
    target.rename(backup)
    staged.rename(target)
    shutil.rmtree(backup)
    return target


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def staged_folder(target: str | Path, *, copy_target: bool = False) -> Iterator[Path]:
    """A staging folder that replaces ``target`` (:func:`replace_folder`) when the ``with`` block succeeds.

    Parameters
    ----------
    target : str or Path
        The folder to (re)place; a symbolic link is followed (the folder it points to is
        replaced, the link kept).
    copy_target : bool
        Start the staging folder as a copy of ``target`` (files, times and modes), so that
        whatever the block does not rewrite survives; else it starts empty.

    Yields
    ------
    Path
        A folder beside ``target`` with a unique name, and the mode of ``target`` (a new one:
        the mode the umask gives); write everything into it.  On success it replaces
        ``target``; on an exception (or a signal's ``BaseException``) it is deleted,
        ``target`` is left as it was and the folders created to hold it are removed again
        (if still empty).
    """
    target = Path(target).resolve() if Path(target).is_symlink() else Path(target)
    created = [folder for folder in (target.parent, *target.parent.parents) if not folder.exists()]
    target.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp"))
    succeeded = False
    try:
        if target.is_dir():
            if copy_target:
                shutil.copytree(target, staging, symlinks=True, dirs_exist_ok=True)
            shutil.copystat(target, staging)
        else:
            staging.chmod(0o777 & ~_umask())
        yield staging
        replace_folder(staging, target)
        succeeded = True
    finally:
        if staging.exists():
            shutil.rmtree(staging)
        for folder in created if not succeeded else ():  # the folders made for it, deepest first, if still empty
            with contextlib.suppress(OSError):
                folder.rmdir()
