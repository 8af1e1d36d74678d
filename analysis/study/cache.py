"""An on-disk cache of the reduced study, so that the notebooks of one ``make paper`` reduce once.

:func:`cached_reduce_study` is :func:`analysis.study.reduce.reduce_study` with a memory on
disk: the :class:`~analysis.study.reduce.ReducedStudy` is pickled as it is under
``<cache_dir>/<key>.pickle`` (:data:`analysis.paths.REDUCED_CACHE_DIR`, ``build/cache/reduced``
by default; ``make clean`` removes it), and a later call with the same key reads it back
instead of reducing again.

The key (:func:`reduction_key`) is a BLAKE2b digest of everything the reduction depends on:

* the content of the study's input files: ``subjects.csv``, ``sensors.csv``, ``recordings.csv``
  and every recording file that ``recordings.csv`` names (streamed, so a large file is never
  held in memory).  Content, not size and modification time: touching a file without changing
  it keeps the entry, changing one byte of one recording misses it, and a study copied to
  another folder (``make paper``'s mirror, another clone) finds the same entry;
* the reduction's settings: the tests, :class:`~analysis.study.reduce.SegmentationSettings`
  (window, threshold, closing, driver rules) and the static test;
* the code: the source of every ``.py`` file of the ``analysis`` package (a change anywhere in
  the package, e.g. to :class:`~analysis.method.calibration.MotionMoments`, misses every entry:
  simpler than a list of the modules the reduction imports, and safe);
* the versions of Python and of the libraries that read and reduce the samples (numpy, pandas,
  pyarrow, scipy).

Why the validation still holds.  The caller still loads the study
(:func:`analysis.layout.load_study`, lazily), so the metadata tables are checked on every call
as before.  The recordings' checks (:func:`analysis.layout.read_recording`: columns, numbers,
time, units, faults) run while they are read for the reduction; an entry is written only after
a reduction succeeded, and its key holds the content of every recording file and the source of
the checks, so a hit means that byte-identical files passed the same checks.  A recording that
fails its checks is never cached: every call raises its error again.

Robustness.  Each entry is written atomically (:func:`analysis.atomic.atomic_write`: two
notebooks reducing at once each rename a whole file into place, the same content, and never see
a half-written one) and carries a digest of its own bytes.  An entry that cannot be read (cut,
corrupted, written by another version of the code, not a ``ReducedStudy``) is ignored with a
:class:`CacheWarning` and recomputed; a cache folder that cannot be written is a warning too.
Neither is ever an error: the cache only saves time.  An entry is stored only if the input files
still have the key they had before the reduction (a file changed meanwhile is not cached under
the old content's key).  Entries are pickles, read only from the project's own build folder:
do not point :data:`~analysis.paths.REDUCED_CACHE_DIR` at files from elsewhere.

Size.  The key holds the code, so every change of the package adds an entry (16 MB for the default
study) and the old ones are never hit again: after each write the least recently used entries
(by modification time; a hit touches its entry) are removed until the folder's entries take at
most :data:`MAX_CACHE_BYTES`; the entry just written is always kept.

``IMU_CALIB_CACHE=0`` (also ``false``, ``no``, ``off``) switches the cache off where the caller
leaves the choice to the environment (:func:`cache_enabled`, the notebooks' default).
"""

from __future__ import annotations

import hashlib
import os
import pickle
import sys
import warnings
from collections.abc import Iterable
from importlib import metadata
from pathlib import Path

from analysis import paths
from analysis.atomic import atomic_write
from analysis.layout import RECORDINGS_FILE, SENSORS_FILE, SUBJECTS_FILE, Study
from analysis.protocol import STATIC_TEST
from analysis.study.reduce import ReducedStudy, SegmentationSettings, reduce_study

__all__ = ["CACHE_VARIABLE", "MAX_CACHE_BYTES", "CacheWarning", "cache_enabled", "cache_path", "cached_reduce_study",
           "code_version", "reduction_key"]

#: The environment variable that switches the cache off (``0``, ``false``, ``no``, ``off``).
CACHE_VARIABLE = "IMU_CALIB_CACHE"
_OFF = frozenset({"0", "false", "no", "off"})
#: The first bytes of an entry; a new layout of the entry gets a new one.
_MAGIC = b"imu-calib reduced study cache 1\n"
_DIGEST_SIZE = 32
_CHUNK = 1 << 20
#: The libraries whose versions are part of the key (they read and reduce the samples).
_LIBRARIES = ("numpy", "pandas", "pyarrow", "scipy")
#: The most the entries of a cache folder may take, bytes (the least recently used are removed first).
MAX_CACHE_BYTES: int = 1 << 30


class CacheWarning(UserWarning):
    """A cache entry could not be read or written; the reduction was (or will be) recomputed."""


def cache_enabled(default: bool = True) -> bool:
    """Whether the environment allows the cache: :data:`CACHE_VARIABLE`, else ``default``.

    Parameters
    ----------
    default : bool
        The answer when the variable is unset or empty.

    Returns
    -------
    bool
        False when ``IMU_CALIB_CACHE`` is ``0``, ``false``, ``no`` or ``off`` (any case), True
        for any other non-empty value.
    """
    value = os.environ.get(CACHE_VARIABLE, "").strip().lower()
    return default if not value else value not in _OFF


def _hash_file(digest: hashlib.blake2b, path: Path) -> None:
    """Feed ``path``'s length and content to ``digest``, streamed."""
    with path.open("rb") as handle:
        digest.update(os.fstat(handle.fileno()).st_size.to_bytes(8, "little"))
        while chunk := handle.read(_CHUNK):
            digest.update(chunk)


def code_version() -> str:
    """A digest of the source of every ``.py`` file of the ``analysis`` package (and its relative paths).

    Returns
    -------
    str
        64 hexadecimal digits; any change to any module of the package changes it.
    """
    package = Path(__file__).resolve().parent.parent
    digest = hashlib.blake2b(digest_size=_DIGEST_SIZE)
    for source in sorted(package.rglob("*.py")):
        digest.update(source.relative_to(package).as_posix().encode() + b"\0")
        _hash_file(digest, source)
    return digest.hexdigest()


def _versions() -> str:
    found = []
    for name in _LIBRARIES:
        try:
            found.append(f"{name}=={metadata.version(name)}")
        except metadata.PackageNotFoundError:
            found.append(f"{name} absent")
    return f"python {sys.version}; " + ", ".join(found)


def _settings_text(tests: Iterable[str] | None, settings: SegmentationSettings, static_test: str) -> str:
    chosen = None if tests is None else sorted(set(map(str, tests)))
    return repr((chosen, settings, static_test))


def reduction_key(study: Study, *, tests: Iterable[str] | None = None,
                  settings: SegmentationSettings = SegmentationSettings(), static_test: str = STATIC_TEST) -> str:
    """The cache key of ``reduce_study(study, tests=..., settings=..., static_test=...)`` (module docstring).

    Parameters
    ----------
    study : Study
        A loaded study (lazily or not): its metadata files and the recording files of
        ``recordings.csv`` are hashed.
    tests, settings, static_test
        As for :func:`analysis.study.reduce.reduce_study`.

    Returns
    -------
    str
        64 hexadecimal digits.

    Raises
    ------
    OSError
        A file of the study cannot be read.
    """
    digest = hashlib.blake2b(digest_size=_DIGEST_SIZE)
    files = [SUBJECTS_FILE, SENSORS_FILE, RECORDINGS_FILE, *map(str, study.recordings["file"])]
    for name in files:
        digest.update(name.encode() + b"\0")
        _hash_file(digest, study.root / name)
    for part in (_settings_text(tests, settings, static_test), code_version(), _versions()):
        digest.update(b"\0" + part.encode())
    return digest.hexdigest()


def cache_path(key: str, cache_dir: str | Path | None = None) -> Path:
    """Where the entry of ``key`` lives: ``<cache_dir>/<key>.pickle``.

    Parameters
    ----------
    key : str
        A :func:`reduction_key`.
    cache_dir : str or Path, optional
        The cache folder; default :data:`analysis.paths.REDUCED_CACHE_DIR`.

    Returns
    -------
    Path
        The entry's file (it need not exist).
    """
    return Path(paths.REDUCED_CACHE_DIR if cache_dir is None else cache_dir) / f"{key}.pickle"


def _read_entry(path: Path) -> ReducedStudy | None:
    """The entry at ``path``; ``None`` if there is none, or (with a warning) if it cannot be used."""
    try:
        data = path.read_bytes()
    except (FileNotFoundError, NotADirectoryError):  # no entry (a missing folder is created by the write)
        return None
    except OSError as exc:
        warnings.warn(f"{path}: cannot read the cache entry ({exc}); reducing again", CacheWarning, stacklevel=3)
        return None
    head, payload = data[:len(_MAGIC) + _DIGEST_SIZE], data[len(_MAGIC) + _DIGEST_SIZE:]
    problem = None
    if not head.startswith(_MAGIC) or len(head) != len(_MAGIC) + _DIGEST_SIZE:
        problem = "not a cache entry of this version"
    elif hashlib.blake2b(payload, digest_size=_DIGEST_SIZE).digest() != head[len(_MAGIC):]:
        problem = "its content does not match its digest (cut or corrupted)"
    else:
        try:
            reduced = pickle.loads(payload)  # noqa: S301 - the project's own build folder (module docstring)
        except Exception as exc:  # noqa: BLE001 - any unpickling failure means: recompute
            problem = f"cannot be unpickled ({type(exc).__name__}: {exc})"
        else:
            if isinstance(reduced, ReducedStudy):
                return reduced
            problem = f"holds a {type(reduced).__name__}, not a ReducedStudy"
    warnings.warn(f"{path}: cache entry ignored: {problem}; reducing again", CacheWarning, stacklevel=3)
    return None


def _write_entry(path: Path, reduced: ReducedStudy) -> None:
    """Store ``reduced`` at ``path`` atomically; a failure is a warning (the result is still returned)."""
    payload = pickle.dumps(reduced, protocol=pickle.HIGHEST_PROTOCOL)
    digest = hashlib.blake2b(payload, digest_size=_DIGEST_SIZE).digest()

    def write(tmp: Path) -> None:
        with tmp.open("wb") as handle:
            handle.write(_MAGIC + digest)
            handle.write(payload)

    try:
        atomic_write(path, write)
    except OSError as exc:
        warnings.warn(f"{path}: cannot write the cache entry ({exc}); the reduction is not cached", CacheWarning,
                      stacklevel=3)


def _touch(path: Path) -> None:
    """Mark an entry as just used (its modification time); a failure only weakens the pruning order."""
    try:
        os.utime(path)
    except OSError:
        pass


def _prune(keep: Path, max_bytes: int) -> None:
    """Remove the least recently used entries beside ``keep`` until all take at most ``max_bytes``; never ``keep``.

    Only whole entries (``*.pickle``) count and go: another writer's temporary file is left alone,
    and an entry another process removes or reads meanwhile is at worst recomputed there.
    """
    entries = []
    for entry in keep.parent.glob("*.pickle"):  # per entry
        try:
            found = entry.stat()
        except OSError:
            continue
        entries.append((found.st_mtime, entry.name, found.st_size, entry))
    total = sum(size for _, _, size, _ in entries)
    for _, _, size, entry in sorted(entries):  # oldest first
        if total <= max_bytes:
            break
        if entry == keep:
            continue
        try:
            entry.unlink()
        except OSError:
            continue
        total -= size


def cached_reduce_study(study: Study, *, tests: Iterable[str] | None = None,
                        settings: SegmentationSettings = SegmentationSettings(), static_test: str = STATIC_TEST,
                        progress: bool = False, cache_dir: str | Path | None = None,
                        reduce=None, max_bytes: int = MAX_CACHE_BYTES) -> ReducedStudy:
    """:func:`analysis.study.reduce.reduce_study`, read from the cache when its inputs are unchanged.

    Parameters
    ----------
    study : Study
        A loaded study (lazily or not; its metadata were validated by :func:`analysis.layout.load_study`).
    tests, settings, static_test, progress
        As for :func:`analysis.study.reduce.reduce_study` (``progress`` only shows when it reduces).
    cache_dir : str or Path, optional
        The cache folder; default :data:`analysis.paths.REDUCED_CACHE_DIR`.
    reduce : callable, optional
        What computes the reduction on a miss, called as ``reduce(study, tests=..., settings=...,
        static_test=..., progress=...)``; default :func:`~analysis.study.reduce.reduce_study`
        (e.g. :func:`analysis.study.parallel.reduce_study_parallel` with its scheduler bound).
        It must give the same result as ``reduce_study``: the key does not name it.
    max_bytes : int
        After a write, the least recently used entries of the folder are removed until they take at
        most this (default :data:`MAX_CACHE_BYTES`); the new entry is kept whatever its size.

    Returns
    -------
    ReducedStudy
        Equal to ``reduce_study(study, ...)``: the cached one (unpickled) on a hit, else the one
        just computed (and stored).

    Raises
    ------
    StudyError, CalibrationError
        As :func:`~analysis.study.reduce.reduce_study` (an invalid recording is never cached).

    Warns
    -----
    CacheWarning
        An entry could not be read (it is recomputed) or written (the result is still returned).
    """
    options = {"tests": tests, "settings": settings, "static_test": static_test}
    reduce = reduce_study if reduce is None else reduce
    try:
        key = reduction_key(study, **options)
    except OSError:  # a file that cannot be read: the reduction names it, in the package's own words
        return reduce(study, progress=progress, **options)
    path = cache_path(key, cache_dir)
    reduced = _read_entry(path)
    if reduced is not None:
        _touch(path)
        return reduced
    reduced = reduce(study, progress=progress, **options)
    try:
        unchanged = reduction_key(study, **options) == key
    except OSError:
        unchanged = False
    if unchanged:
        _write_entry(path, reduced)
        _prune(path, max_bytes)
    return reduced
