"""What make, papermill and nbstripout leave to do for the paper's notebooks (notebooks/README.md).

``python -m analysis.notebooks deps NOTEBOOK...`` prints make's ``DEPS_<name> := <names>``;
``python -m analysis.notebooks run SOURCE TARGET [NAME=VALUE...]`` checks and runs one notebook
(VALUEs are YAML, as papermill's ``-y``: ``7``, ``true``, ``null``, else text);
``python -m analysis.notebooks paper [--root DIR] --folder FOLDER... -- COMMAND...`` runs COMMAND
(``make paper``'s sub-make) so that the FOLDERs change all together or not at all
(:func:`run_paper`).

Stopping.  SIGTERM, SIGINT (Ctrl-C) or SIGHUP to ``run`` ends its kernel and every process the
kernel started (the kernel runs in a session of its own, so signals to the runner's process
group never reach it), removes the temporary notebook, names what was stopped and exits with
128 + the signal's number; to ``paper`` it is passed on to the sub-make's process group, every
process the run started is ended before the staging folders are removed, and the FOLDERs stay
as they were.  A signal ignored when the process starts (``nohup``, a background job of a
script) stays ignored.
"""

import contextlib
import ctypes
import graphlib
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Iterator, Sequence
from pathlib import Path

import psutil
import yaml

from analysis.atomic import atomic_write, staged_folder
from analysis.errors import AnalysisError
from analysis.paths import ROOT

__all__ = ["NotebookError", "Stopped", "check_parameters", "end_processes", "in_repository", "main", "mirror_root",
           "read_dependencies", "run", "run_paper"]

#: Stripped from executed notebooks: papermill's run records and nbstripout's command-line defaults.
STRIP_KEYS = ["metadata.papermill", "metadata.signature", "metadata.widgets"] + [f"cell.metadata.{key}" for key in (
    "papermill", "collapsed", "ExecuteTime", "execution", "heading_collapsed", "hidden", "scrolled")]
#: Silences the kernel's own log (a warning about TCP without encryption, and the interrupt
#: jupyter_client sends at shutdown); what cells print, warn or raise is in their outputs.
KERNEL_ARGUMENTS = ["--IPKernelApp.log_level=CRITICAL"]
#: The signals that stop a run (module docstring).
STOP_SIGNALS: tuple[signal.Signals, ...] = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
#: After passing a stop signal on, how long ``paper`` lets the sub-make end (a runner ends its kernel
#: in well under a second) before it kills the sub-make's whole process group, s.
STOP_GRACE_S: float = 20.0
#: How long to wait for killed processes to be gone, s.
KILL_WAIT_S: float = 5.0


class NotebookError(AnalysisError):
    """Bad dependencies, parameters or folders, or a failing cell (the message names the notebook or argument)."""


class Stopped(BaseException):
    """A stop signal arrived and every process the run started has been ended.

    A ``BaseException`` (like ``KeyboardInterrupt``), so that no ``except Exception`` on the way
    (papermill, nbclient) swallows it; the ``finally`` clauses on the way remove the temporary files.

    Parameters
    ----------
    signum : int
        The signal's number.
    """

    def __init__(self, signum: int):
        super().__init__(int(signum))
        self.signum = int(signum)

    @property
    def name(self) -> str:
        """The signal's name, e.g. ``"SIGTERM"``."""
        return signal.Signals(self.signum).name

    @property
    def exit_status(self) -> int:
        """The conventional exit status of a process stopped by the signal: 128 + its number."""
        return 128 + self.signum


def _nbformat():
    """``nbformat``, imported without jsonschema's IRI format checks (papermill and nbstripout then find it imported).

    ``jsonschema`` imports the optional ``rfc3987_syntax`` for the ``iri`` formats, which builds a
    parser grammar at import: 1.7 s of every notebook run on this machine (``python -X importtime``),
    for a format that no notebook field has.  Marking it absent while ``nbformat`` (and so
    ``jsonschema``) is first imported skips that; the mark is removed afterwards.
    """
    if "nbformat" not in sys.modules and "rfc3987_syntax" not in sys.modules:
        sys.modules["rfc3987_syntax"] = None  # an import of it raises ImportError: jsonschema skips the iri formats
        try:
            import nbformat
        finally:
            del sys.modules["rfc3987_syntax"]
    import nbformat

    return nbformat


def read_dependencies(paths) -> dict[str, list[str]]:
    """Map each notebook's name (file stem) to its ``metadata["kong"]["depends_on"]``, dependencies first.

    Raises `NotebookError` for a dependency that is not one of ``paths`` and for a cycle.
    """
    nbformat = _nbformat()  # here and below: imported when needed, so that a runner handles a stop signal at once
    deps = {Path(p).stem: nbformat.read(p, as_version=4).metadata.get("kong", {}).get("depends_on", []) for p in paths}
    for name, names in deps.items():
        if unknown := sorted(set(names) - deps.keys()):
            raise NotebookError(f"{name} depends on {', '.join(unknown)}, which is not a notebook here")
    try:
        return {name: deps[name] for name in graphlib.TopologicalSorter(deps).static_order()}
    except graphlib.CycleError as exc:
        raise NotebookError("dependency cycle between notebooks: " + " -> ".join(exc.args[1])) from None


def check_parameters(path, names) -> None:
    """Raise `NotebookError` (naming notebook and parameter) unless ``path`` declares every name.

    Without a cell tagged ``parameters`` papermill injects them at the top, where the
    notebook's own assignments silently win.
    """
    nbformat = _nbformat()
    import papermill

    nb, name = nbformat.read(path, as_version=4), Path(path).stem
    if names and not any("parameters" in cell.metadata.get("tags", []) for cell in nb.cells):
        raise NotebookError(f"{name} has no cell tagged 'parameters': {', '.join(names)} would be overridden")
    declared = papermill.inspect_notebook(str(path))
    if unknown := [key for key in names if key not in declared]:
        raise NotebookError(f"{name} has no parameter {', '.join(unknown)} (its parameters: {', '.join(declared)})")


#: Set by ``paper`` for the processes it runs: the repository that :data:`analysis.paths.ROOT` (the mirror) stands for.
MIRROR_OF_VARIABLE = "KONG_MIRROR_OF"


def in_repository(text: str) -> str:
    """``text`` with the mirror's paths (:func:`mirror_root`) written as the repository's, for messages.

    A file under the mirror is the repository's file of the same relative path (the staged folders'
    files are about to become it), so a failure inside ``make paper`` names the file the user knows,
    not a temporary folder gone when the message is read.  Outside ``paper``: ``text`` unchanged.
    """
    repository = os.environ.get(MIRROR_OF_VARIABLE)
    return text.replace(str(ROOT), repository) if repository and str(ROOT) != repository else text


#: Longest a cell may run, s: a stuck cell fails with papermill's timeout error instead of hanging
#: make (the slowest cell of the default study takes about 40 s).
CELL_TIMEOUT_S: int = 900
#: Longest the kernel may take to start, s.
KERNEL_START_TIMEOUT_S: int = 120


def run(source, target, parameters: dict | None = None) -> None:
    """Execute ``source`` (kernel ``python3``, in ``notebooks/``) and write it to ``target`` atomically.

    papermill writes a temporary file beside ``target`` (:func:`analysis.atomic.atomic_write`), renamed
    only on success.  Outputs and
    execution counts are kept; papermill's metadata and empty tags are dropped and its injected
    cell gets the id ``injected-parameters``: equal outputs give equal bytes.

    Raises `NotebookError` for bad parameters (nothing runs) or a failing cell (naming both).
    """
    nbformat = _nbformat()
    import papermill
    from nbstripout import strip_output

    source, target, parameters = Path(source), Path(target), parameters or {}
    check_parameters(source, list(parameters))

    def execute(tmp: Path) -> None:
        nb = papermill.execute_notebook(source, tmp, parameters, kernel_name="python3", cwd=ROOT / "notebooks",
                                        progress_bar=False, extra_arguments=KERNEL_ARGUMENTS,
                                        execution_timeout=CELL_TIMEOUT_S, start_timeout=KERNEL_START_TIMEOUT_S)
        for cell in nb.cells:  # what nbstripout cannot strip: papermill's random id and empty tags
            if "injected-parameters" in cell.metadata.get("tags", []):
                cell.id = "injected-parameters"
            if cell.metadata.get("tags") == []:
                del cell.metadata["tags"]
        nbformat.write(strip_output(nb, keep_output=True, keep_count=True, keep_id=True, extra_keys=STRIP_KEYS), tmp)

    try:
        atomic_write(target, execute, suffix=".ipynb")
    except papermill.PapermillExecutionError as exc:
        print(in_repository(str(exc).strip()), file=sys.stderr)  # the cell's traceback, as papermill formats it
        first = next((line for line in exc.source.splitlines() if line.strip()), "")
        where = f"{source.stem} failed at In [{exc.exec_count}] {first!r}"
        raise NotebookError(f"{where}: {exc.ename}: {exc.evalue}") from None


# --- stopping -----------------------------------------------------------------------------


def _alive(process: psutil.Process) -> bool:
    """Whether ``process`` still runs (a zombie has ended: it can write nothing)."""
    try:
        return process.status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def end_processes(processes: Sequence[psutil.Process], timeout_s: float = KILL_WAIT_S) -> list[psutil.Process]:
    """Kill ``processes`` (SIGKILL: nothing runs after it) and wait until they have ended.

    Parameters
    ----------
    processes : sequence of psutil.Process
        What to end; processes already gone are skipped.
    timeout_s : float
        Longest wait, s.

    Returns
    -------
    list of psutil.Process
        Those still running after ``timeout_s`` (empty unless the system is stuck); the ended
        ones that are children of this process are reaped.
    """
    for process in processes:
        with contextlib.suppress(psutil.Error):
            process.kill()
    left, deadline = list(processes), time.monotonic() + timeout_s
    while True:
        for process in left:  # reap our own children (only them: a caller's other children are not ours)
            with contextlib.suppress(ChildProcessError, OSError):
                os.waitpid(process.pid, os.WNOHANG)
        left = [process for process in left if _alive(process)]
        if not left or time.monotonic() > deadline:
            return left
        time.sleep(0.02)


def _end_descendants() -> None:
    """End every process this one started, and those re-parented here meanwhile (:func:`_adopting_orphans`)."""
    for _ in range(10):
        found = [process for process in psutil.Process().children(recursive=True) if _alive(process)]
        if not found:
            return
        end_processes(found)


_PR_SET_CHILD_SUBREAPER, _PR_GET_CHILD_SUBREAPER = 36, 37


@contextlib.contextmanager
def _adopting_orphans() -> Iterator[None]:
    """For the block, orphaned descendants are re-parented to this process (Linux's child subreaper).

    A kernel whose runner died, or a process a killed kernel started, then stays findable as a
    child here and is ended with the rest; elsewhere (no ``prctl``) this does nothing.
    """
    try:
        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (AttributeError, OSError):
        yield
        return
    before = ctypes.c_int(0)
    if prctl(_PR_GET_CHILD_SUBREAPER, ctypes.byref(before), 0, 0, 0) != 0:
        yield
        return
    if prctl(_PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0) != 0:
        yield
        return
    try:
        yield
    finally:
        prctl(_PR_SET_CHILD_SUBREAPER, before.value, 0, 0, 0)


@contextlib.contextmanager
def _on_stop_signals(handler) -> Iterator[None]:
    """Call ``handler`` on the :data:`STOP_SIGNALS` for the block (main thread only), then restore.

    A signal ignored when the block starts (``nohup``, a background job of a script) stays ignored.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {sig: signal.getsignal(sig) for sig in STOP_SIGNALS}
    try:
        for sig, old in previous.items():
            if old is not signal.SIG_IGN:
                signal.signal(sig, handler)
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


def _stop_runner(signum, frame) -> None:
    """The runner's handler: end the kernel and everything it started, then raise `Stopped`."""
    for sig in STOP_SIGNALS:  # one stop: make passes SIGTERM on to the runner as well as the group
        if signal.getsignal(sig) is not signal.SIG_IGN:
            signal.signal(sig, signal.SIG_IGN)
    _end_descendants()
    raise Stopped(signum)


def _identity(path: Path) -> tuple[int, int] | None:
    """``path``'s inode and modification time, or None: tells whether a rename replaced it."""
    with contextlib.suppress(OSError):
        status = path.stat()
        return status.st_ino, status.st_mtime_ns
    return None


def _run_command(args: list[str]) -> int:
    """``run SOURCE TARGET [NAME=VALUE...]``, stoppable (module docstring)."""
    source, target = Path(args[0]), Path(args[1])
    parameters = {k: yaml.safe_load(v) for k, v in (arg.split("=", 1) for arg in args[2:])}
    before, tempdir = _identity(target), tempfile.tempdir
    try:  # a temporary folder of its own: the kernel's connection file (its keys) goes too when it is stopped
        with (_adopting_orphans(), _on_stop_signals(_stop_runner),
              tempfile.TemporaryDirectory(prefix="kong-run-") as tmp):
            tempfile.tempdir = tmp
            run(source, target, parameters)
    except Stopped as stop:
        kept = "left as it was" if _identity(target) == before else "already replaced"
        print(f"analysis.notebooks: {source.stem} stopped by {stop.name}: its kernel and every process it "
              f"started have ended; {target} {kept}", file=sys.stderr)
        return stop.exit_status
    finally:
        tempfile.tempdir = tempdir
    print(f"{source} -> {target}")
    return 0


# --- make paper: all or nothing -------------------------------------------------------------


def _folders(folders: Sequence[str | Path], root: Path) -> list[Path]:
    """The ``--folder`` arguments as relative paths, checked (`NotebookError` naming the argument)."""
    if not folders:
        raise NotebookError("paper: no --folder given: nothing would be kept from the run")
    relative = []
    for folder in folders:
        rel = Path(folder)
        if rel.is_absolute() or ".." in rel.parts or rel == Path("."):
            raise NotebookError(f"paper: --folder {folder} must be a folder inside {root}, relative to it, "
                                f"without '..'")
        if (root / rel).exists() and not (root / rel).is_dir():
            raise NotebookError(f"paper: --folder {folder}: {root / rel} exists and is not a folder")
        for other in relative:
            if rel == other or other in rel.parents or rel in other.parents:
                raise NotebookError(f"paper: --folder {folder} and --folder {other.as_posix()} overlap: "
                                    f"each folder is replaced whole")
        relative.append(rel)
    return relative


@contextlib.contextmanager
def mirror_root(root: str | Path, staged: dict[Path, Path]) -> Iterator[Path]:
    """A temporary folder that looks like ``root`` except that ``staged``'s folders are the staging copies.

    Parameters
    ----------
    root : str or Path
        The repository.
    staged : dict of Path to Path
        Each folder (relative to ``root``) and the staging folder that stands in for it.

    Yields
    ------
    Path
        A folder in the system's temporary folder holding a symbolic link to every entry of
        ``root``, except on the way to a staged folder: those folders are real, with a link to each
        of their other entries, and the staged folder's own name links to its staging copy.  A
        process started in it (or given it as ``KONG_ROOT``) reads the repository and writes into
        the staging copies through the same relative paths.  Removed afterwards (links only:
        nothing they point to is touched).
    """
    root, mirror = Path(root), Path(tempfile.mkdtemp(prefix="kong-paper-"))
    try:
        ways = {parent for rel in staged for parent in rel.parents}  # includes "."
        for way in sorted(ways, key=lambda path: len(path.parts)):
            (mirror / way).mkdir(exist_ok=True)
            entries = sorted((root / way).iterdir()) if (root / way).is_dir() else []
            for entry in entries:
                if (rel := way / entry.name) not in ways and rel not in staged:
                    (mirror / rel).symlink_to(entry)
        for rel, staging in staged.items():
            (mirror / rel).symlink_to(staging)
        yield mirror
    finally:
        shutil.rmtree(mirror)


class _Discarded(Exception):
    """Leaves the staging block by an exception, so that every staging folder is removed."""


class _Supervision:
    """The sub-make of one ``paper`` run: started in its own process group, stopped, swept."""

    def __init__(self) -> None:
        self.signum: int | None = None
        self.group: int | None = None

    def on_signal(self, signum, frame) -> None:
        """The first stop signal is passed on to the sub-make's group; a second one kills the group."""
        first = self.signum is None
        self.signum = signum if first else self.signum
        self.send(signum if first else signal.SIGKILL)

    def send(self, sig: int) -> None:
        """Send ``sig`` to the sub-make's process group, if it still has a member."""
        if self.group is not None:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(self.group, sig)

    def run(self, command: Sequence[str], *, cwd: Path, env: dict[str, str]) -> int:
        """Run ``command``, wait for it, end whatever of the run is left; its exit status (128 + signal if killed)."""
        if self.signum is not None:
            return 128 + self.signum
        ours = {child.pid for child in psutil.Process().children()}
        try:  # close_fds=False: a sub-make uses the jobserver descriptors make passed on
            process = subprocess.Popen(list(command), cwd=cwd, env=env, process_group=0, close_fds=False)
        except OSError as exc:
            raise NotebookError(f"paper: cannot run {command[0]!r}: {exc.strerror}") from None
        self.group = process.pid
        if self.signum is not None:  # arrived while starting
            self.send(self.signum)
        try:
            status = self._wait(process)
        finally:
            self._sweep(ours)
        return status if status >= 0 else 128 - status

    def _wait(self, process: subprocess.Popen) -> int:
        stopping_since = None
        while True:
            with contextlib.suppress(subprocess.TimeoutExpired):
                return process.wait(timeout=0.5)
            if self.signum is not None:
                stopping_since = stopping_since or time.monotonic()
                if time.monotonic() - stopping_since > STOP_GRACE_S:
                    self.send(signal.SIGKILL)

    def _sweep(self, ours: set[int]) -> None:
        """End every process left of the run: the group's members, their descendants, orphans adopted here."""
        for _ in range(10):
            found: dict[int, psutil.Process] = {}
            for process in psutil.process_iter():
                with contextlib.suppress(OSError):
                    if self.group is not None and os.getpgid(process.pid) == self.group:
                        found[process.pid] = process
            for child in psutil.Process().children():
                if child.pid not in ours:
                    found[child.pid] = child
            for process in list(found.values()):
                with contextlib.suppress(psutil.Error):
                    found.update((p.pid, p) for p in process.children(recursive=True))
            alive = [process for process in found.values() if _alive(process)]
            if not alive:
                return
            end_processes(alive)


def _listed(folders: Sequence[Path]) -> str:
    names = [f"{folder.as_posix()}/" for folder in folders]
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]


def run_paper(command: Sequence[str], folders: Sequence[str | Path], *, root: str | Path = ROOT) -> int:
    """Run ``command`` so that ``folders`` change together when it succeeds and not at all otherwise.

    Each folder (relative to ``root``) is copied into a staging folder beside it
    (:func:`analysis.atomic.staged_folder`: outputs the run does not regenerate survive).
    ``command`` runs in :func:`mirror_root`, its working directory and every kernel's ``KONG_ROOT``,
    so the notebooks' relative paths lead into the staging copies (``KONG_SHARED_DIR`` keeps
    ``root``'s ``../shared``; ``KONG_MIRROR_OF`` names ``root`` for :func:`in_repository`), in a
    process group of its own, with the stop signals passed on.  When it has ended, whatever is left
    of the run is ended too (the group, its descendants, orphans adopted here); then, only if it
    succeeded and was not stopped, the staging folders replace the folders one after the other
    (:func:`analysis.atomic.replace_folder`, each atomic; stop signals are held back meanwhile), else
    they are removed and stderr says that the folders are unchanged.

    Parameters
    ----------
    command : sequence of str
        The program and its arguments (``make paper``'s sub-make).
    folders : sequence of str or Path
        The folders of the run's outputs, relative to ``root``, none inside another.
    root : str or Path
        The repository (default :data:`analysis.paths.ROOT`).

    Returns
    -------
    int
        0; else ``command``'s exit status, or 128 + the number of the signal that stopped it.
    """
    root = Path(root).absolute()
    relative = _folders(folders, root)
    shown, supervision = _listed(relative), _Supervision()
    with _adopting_orphans(), _on_stop_signals(supervision.on_signal):
        try:
            with contextlib.ExitStack() as stack:
                staged = {rel: stack.enter_context(staged_folder(root / rel, copy_target=True)) for rel in relative}
                mirror = stack.enter_context(mirror_root(root, staged))
                env = {**os.environ, "KONG_ROOT": str(mirror), MIRROR_OF_VARIABLE: str(root)}
                env.setdefault("KONG_SHARED_DIR", str(root.parent / "shared"))
                status = supervision.run(command, cwd=mirror, env=env)
                if status != 0 or supervision.signum is not None:
                    raise _Discarded
                signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)  # leaving the block swaps the folders
        except _Discarded:
            if supervision.signum is not None:
                print(f"analysis.notebooks: paper stopped by {signal.Signals(supervision.signum).name}: every "
                      f"process of the run has ended; {shown} unchanged", file=sys.stderr)
                return 128 + supervision.signum
            print(f"analysis.notebooks: paper failed ({command[0]} exited with status {status}): nothing of "
                  f"the run was kept; {shown} unchanged", file=sys.stderr)
            return status
        except OSError as exc:
            raise NotebookError(f"paper: cannot stage or replace {shown}: {exc}") from None
        finally:
            signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)  # a signal held back arrives here
    if supervision.signum is not None:
        print(f"analysis.notebooks: paper stopped by {signal.Signals(supervision.signum).name} after it had "
              f"replaced {shown} with this run's", file=sys.stderr)
        return 128 + supervision.signum
    print(f"analysis.notebooks: paper: {shown} replaced with this run's")
    return 0


def main(argv=None) -> int:
    """The command line of the module docstring; returns the exit status."""
    command, *args = (sys.argv[1:] if argv is None else argv) or ["help"]
    try:
        if command == "deps" and args:
            for name, names in read_dependencies(args).items():
                print(f"DEPS_{name} := {' '.join(names)}")
        elif command == "run" and len(args) >= 2 and all("=" in arg for arg in args[2:]):
            return _run_command(args)
        elif command == "paper" and "--" in args and args[-1] != "--":
            options, sub = args[:args.index("--")], args[args.index("--") + 1:]
            if len(options) % 2 or any(flag not in ("--root", "--folder") for flag in options[::2]):
                raise SystemExit(__doc__)
            pairs = list(zip(options[::2], options[1::2]))
            root = next((value for flag, value in reversed(pairs) if flag == "--root"), ROOT)
            return run_paper(sub, [value for flag, value in pairs if flag == "--folder"], root=root)
        else:
            raise SystemExit(__doc__)
    except NotebookError as exc:
        print(in_repository(f"analysis.notebooks: {exc}"), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
