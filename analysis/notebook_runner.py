"""Execute the paper's notebooks in dependency order with papermill.

``python -m analysis.notebook_runner`` (what ``make paper`` and ``make notebooks`` call)
discovers ``notebooks/[0-9][0-9]_*.ipynb``, orders them by the dependencies declared in
their metadata (``metadata["kong"]["depends_on"] = ["02_objective1_correlation", ...]``,
topologically, ties by name), runs up to ``--jobs`` at a time with papermill (kernel
``python3``, working directory the notebooks folder) and writes each executed notebook,
stripped of the metadata that changes from run to run, atomically to ``build/notebooks/``
(or, with ``--inplace``, back over the source notebook).

A notebook starts only when its dependencies have finished successfully.  The first
failing notebook stops the run: nothing new is started, the running notebooks finish, the
failure is reported (notebook, cell index and first source line, error name and value),
its partial output goes to ``<output-dir>/<name>.failed.ipynb`` (never over a previous
good output) and the exit status is 1.  Configuration problems (unknown notebook or
parameter, dependency cycle) exit with status 2 before anything runs.

Notebooks run in worker *processes*, not threads: papermill implements ``cwd`` with
``os.chdir`` around the whole execution (and a process-global file-handler cwd), so two
papermill calls in threads of one process race for the working directory.

Two runs with identical outputs give byte-identical executed notebooks: the runner drops
``metadata.papermill``, ``metadata.widgets``, each cell's ``metadata.papermill`` and
``metadata.execution`` and the empty ``tags`` lists papermill adds, and gives the
injected-parameters cell (and any cell without an id) a fixed id.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import contextlib
import copy
import hashlib
import heapq
import multiprocessing
import os
import signal
import sys
import tempfile
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import nbformat

from analysis.paths import BUILD_DIR, ROOT

__all__ = [
    "NOTEBOOKS_DIR",
    "OUTPUT_DIR",
    "NOTEBOOK_GLOB",
    "KERNEL_NAME",
    "NotebookRunnerError",
    "DependencyCycleError",
    "Notebook",
    "CellFailure",
    "NotebookResult",
    "RunSummary",
    "discover_notebooks",
    "order_notebooks",
    "select_notebooks",
    "strip_volatile",
    "write_notebook",
    "run_notebooks",
    "main",
]

#: Where the paper's notebooks live.
NOTEBOOKS_DIR = ROOT / "notebooks"
#: Where executed notebooks go (``make paper``).
OUTPUT_DIR = BUILD_DIR / "notebooks"
#: The notebooks the runner (and ``make test``'s nbval step) picks up.
NOTEBOOK_GLOB = "[0-9][0-9]_*.ipynb"
#: Every notebook runs on the project's kernel (the venv's ``python3`` kernelspec).
KERNEL_NAME = "python3"
#: The fixed id given to papermill's injected-parameters cell (papermill's is random).
INJECTED_CELL_ID = "injected-parameters"

_PARAMETERS_TAG = "parameters"
_INJECTED_TAG = "injected-parameters"
_ERROR_TAG = "papermill-error-cell-tag"


class NotebookRunnerError(Exception):
    """A configuration problem found before anything runs (exit status 2)."""


class DependencyCycleError(NotebookRunnerError):
    """The ``depends_on`` metadata of the notebooks forms a cycle."""

    def __init__(self, cycle: Sequence[str]):
        self.cycle = tuple(cycle)
        super().__init__("dependency cycle between notebooks: " + " -> ".join(self.cycle))


@dataclass(frozen=True)
class Notebook:
    """One notebook of the paper: its name (file stem), path and declared dependencies."""

    name: str
    path: Path
    depends_on: tuple[str, ...] = ()


@dataclass(frozen=True)
class CellFailure:
    """Where and how a notebook failed.

    ``cell_index`` counts every cell (markdown included) of the *source* notebook from 0,
    so it does not move with papermill's injected cell; ``None`` when the failure is not
    tied to a cell (kernel died, unreadable notebook, ...).
    """

    cell_index: int | None
    execution_count: int | None
    first_line: str | None
    ename: str
    evalue: str

    def describe(self) -> str:
        if self.cell_index is None:
            where = "outside any cell"
        else:
            count = f", In [{self.execution_count}]" if self.execution_count is not None else ""
            where = f"cell {self.cell_index}{count}: {self.first_line!r}"
        return f"{where}: {self.ename}: {self.evalue}"


@dataclass
class NotebookResult:
    """What became of one notebook: ``status`` is ``"ok"``, ``"failed"`` or ``"not run"``."""

    name: str
    status: str
    elapsed_s: float = 0.0
    started: float | None = None  #: ``time.monotonic()`` in the worker
    finished: float | None = None
    output: Path | None = None  #: the executed notebook (ok) or the partial one (failed)
    failure: CellFailure | None = None
    reason: str = ""  #: why it did not run, or a note on the failure
    log: str = ""  #: what the kernel and papermill wrote to stderr, known noise removed


@dataclass
class RunSummary:
    """The results of a run, in the order the notebooks were (or would have been) started."""

    results: dict[str, NotebookResult] = field(default_factory=dict)
    elapsed_s: float = 0.0

    @property
    def ok(self) -> bool:
        return all(r.status == "ok" for r in self.results.values())

    @property
    def failed(self) -> list[NotebookResult]:
        return [r for r in self.results.values() if r.status == "failed"]

    @property
    def exit_code(self) -> int:
        return 0 if self.ok else 1

    def __getitem__(self, name: str) -> NotebookResult:
        return self.results[name]


# ---------------------------------------------------------------------------------------
# Discovery and ordering
# ---------------------------------------------------------------------------------------


def _strip_suffix(name: str) -> str:
    return name[: -len(".ipynb")] if name.endswith(".ipynb") else name


def _read_dependencies(path: Path) -> tuple[str, ...]:
    try:
        nb = nbformat.read(path, as_version=4)
    except Exception as exc:  # malformed JSON, not a notebook, ...
        raise NotebookRunnerError(f"{path}: cannot read the notebook: {exc}") from exc
    kong = nb.metadata.get("kong", {})
    deps = kong.get("depends_on", []) if isinstance(kong, Mapping) else None
    if not isinstance(deps, list) or not all(isinstance(d, str) for d in deps):
        raise NotebookRunnerError(
            f'{path}: metadata["kong"]["depends_on"] must be a list of notebook names, got {deps!r}'
        )
    return tuple(dict.fromkeys(_strip_suffix(d) for d in deps))


def discover_notebooks(notebooks_dir: str | Path = NOTEBOOKS_DIR) -> list[Notebook]:
    """The notebooks ``[0-9][0-9]_*.ipynb`` of ``notebooks_dir``, sorted by name.

    Names starting with ``_`` (scratch or test notebooks) are skipped.
    """
    folder = Path(notebooks_dir)
    if not folder.is_dir():
        raise NotebookRunnerError(f"notebooks folder {folder} does not exist")
    paths = sorted(p for p in folder.glob(NOTEBOOK_GLOB) if p.is_file() and not p.name.startswith("_"))
    return [Notebook(p.stem, p, _read_dependencies(p)) for p in paths]


def order_notebooks(notebooks: Iterable[Notebook], *, external: Iterable[str] = ()) -> list[Notebook]:
    """Topological order of ``notebooks`` by ``depends_on`` (ties broken by name).

    Every dependency must be one of ``notebooks`` or be named in ``external`` (notebooks
    that exist but are not part of this run: they are assumed done).  Raises
    ``NotebookRunnerError`` for an unknown dependency and ``DependencyCycleError``
    (naming the cycle) for a cycle, including a notebook depending on itself.
    """
    by_name = {nb.name: nb for nb in notebooks}
    external = set(external)
    for nb in by_name.values():
        for dep in nb.depends_on:
            if dep not in by_name and dep not in external:
                known = ", ".join(sorted(by_name.keys() | external)) or "none"
                raise NotebookRunnerError(
                    f"{nb.name} depends on {dep!r}, which is not a notebook here (known: {known})"
                )
    pending = {name: {d for d in nb.depends_on if d in by_name} for name, nb in by_name.items()}
    dependents: dict[str, list[str]] = {name: [] for name in by_name}
    for name, deps in pending.items():
        for dep in deps:
            dependents[dep].append(name)
    ready = [name for name, deps in pending.items() if not deps]
    heapq.heapify(ready)
    order: list[Notebook] = []
    while ready:
        name = heapq.heappop(ready)
        order.append(by_name[name])
        for child in dependents[name]:
            pending[child].discard(name)
            if not pending[child]:
                heapq.heappush(ready, child)
    if len(order) < len(by_name):
        raise DependencyCycleError(_find_cycle({n: d for n, d in pending.items() if d}))
    return order


def _find_cycle(graph: Mapping[str, set[str]]) -> list[str]:
    """A cycle ``[a, b, ..., a]`` in ``graph`` (node -> dependencies), which has one."""
    start = min(graph)
    path, seen = [start], {start: 0}
    node = start
    while True:
        node = min(d for d in graph[node] if d in graph)  # every node left is on or before a cycle
        if node in seen:
            return path[seen[node] :] + [node]
        seen[node] = len(path)
        path.append(node)


def select_notebooks(
    notebooks: Sequence[Notebook], only: Iterable[str] | None = None, *, with_deps: bool = False
) -> list[Notebook]:
    """The notebooks named in ``only`` (all if ``None``), plus their dependencies if asked.

    Names may be given with or without ``.ipynb``.  Raises ``NotebookRunnerError`` for a
    name that is not a notebook.
    """
    if only is None:
        return list(notebooks)
    by_name = {nb.name: nb for nb in notebooks}
    wanted = [_strip_suffix(Path(n).name) for n in only]
    unknown = [n for n in wanted if n not in by_name]
    if unknown:
        known = ", ".join(by_name) or "none"
        raise NotebookRunnerError(f"no notebook named {', '.join(unknown)} (known: {known})")
    chosen = set(wanted)
    if with_deps:
        stack = list(wanted)
        while stack:
            for dep in by_name[stack.pop()].depends_on:
                if dep in by_name and dep not in chosen:
                    chosen.add(dep)
                    stack.append(dep)
    return [nb for nb in notebooks if nb.name in chosen]


# ---------------------------------------------------------------------------------------
# Deterministic notebook files
# ---------------------------------------------------------------------------------------


def _tags(cell) -> list:
    return list(cell.get("metadata", {}).get("tags", []))


def _first_tagged(nb, tag: str) -> int:
    return next((i for i, cell in enumerate(nb.cells) if tag in _tags(cell)), -1)


def _deterministic_ids(nb, name: str) -> None:
    """Give every cell without an id, or with a duplicate one, an id derived from ``name``."""
    if nb.get("nbformat", 4) == 4 and nb.get("nbformat_minor", 0) < 5:
        nb.nbformat_minor = 5
        for cell in nb.cells:
            cell.pop("id", None)
    stem = hashlib.sha1(name.encode("utf-8")).hexdigest()[:8]
    seen: set[str] = set()
    for index, cell in enumerate(nb.cells):
        cell_id = cell.get("id")
        if not cell_id or cell_id in seen:
            cell_id = f"{stem}-{index}"
            while cell_id in seen:
                cell_id += "x"
            cell["id"] = cell_id
        seen.add(cell_id)


def _prepare_source(nb, name: str):
    """A copy of ``nb`` as it should be executed: stable cell ids, and no stale
    injected-parameters cell (left by running papermill over a source notebook by hand: it
    would override the notebook's defaults on every later run) nor papermill error marker.
    """
    nb = copy.deepcopy(nb)
    nb.cells = [c for c in nb.cells if _INJECTED_TAG not in _tags(c) and _ERROR_TAG not in _tags(c)]
    _deterministic_ids(nb, name)
    return nb


def strip_volatile(nb):
    """Drop what changes from run to run of an executed notebook (in place; returns it).

    Removes ``metadata.papermill``, ``metadata.widgets``, each cell's
    ``metadata.papermill`` and ``metadata.execution``, and empty ``tags`` lists (papermill
    adds one to every cell); sets the injected-parameters cell's id to
    ``INJECTED_CELL_ID`` and papermill's error-marker cells' ids to fixed values.
    """
    nb.metadata.pop("papermill", None)
    nb.metadata.pop("widgets", None)
    markers = 0
    for cell in nb.cells:
        meta = cell.setdefault("metadata", nbformat.NotebookNode())
        meta.pop("papermill", None)
        meta.pop("execution", None)
        tags = meta.get("tags")
        if tags == []:
            del meta["tags"]
        elif tags:
            if _INJECTED_TAG in tags:
                cell["id"] = INJECTED_CELL_ID
            elif _ERROR_TAG in tags:
                cell["id"] = f"papermill-error-{markers}"
                markers += 1
    return nb


def _notebook_bytes(nb) -> bytes:
    text = nbformat.writes(nb)
    if not text.endswith("\n"):
        text += "\n"
    return text.encode("utf-8")


def _atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file in the same folder + rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        mode = path.stat().st_mode & 0o777
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        mode = 0o666 & ~umask
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_notebook(nb, path: str | Path) -> None:
    """Write ``nb`` to ``path`` atomically, in nbformat's canonical serialisation."""
    _atomic_write_bytes(Path(path), _notebook_bytes(nb))


# ---------------------------------------------------------------------------------------
# Executing one notebook (in a worker process)
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Job:
    name: str
    source: Path
    target: Path  #: the good output (the source itself with --inplace)
    failed_target: Path
    scratch_dir: Path
    cwd: Path
    parameters: Mapping[str, object]
    timeout: float | None


#: Kernel stderr lines that say nothing about the notebook (ipykernel 7 / jupyter_client 8).
_KERNEL_NOISE = (
    "Kernel is running over TCP without encryption",
    "KeyboardInterrupt caught in kernel",  # jupyter_client interrupts the kernel when shutting it down
)


@contextlib.contextmanager
def _stderr_to(path: Path):
    """Send file descriptor 2 (this worker's and its kernel's stderr) to ``path``."""
    sys.stderr.flush()
    saved = os.dup(2)
    with open(path, "wb") as log:
        os.dup2(log.fileno(), 2)
    try:
        yield
    finally:
        sys.stderr.flush()
        os.dup2(saved, 2)
        os.close(saved)


def _read_log(path: Path) -> str:
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return ""
    return "\n".join(line for line in text.splitlines() if line.strip() and not any(n in line for n in _KERNEL_NOISE))


def _first_line(source: str) -> str:
    lines = [line for line in source.splitlines() if line.strip()]
    return lines[0].strip() if lines else ""


_busy = False  #: in a worker process: whether a notebook is running


def _worker_init() -> None:
    """Ctrl-C interrupts a worker's notebook; an idle worker just waits to be shut down."""

    def on_sigint(signum, frame):
        if _busy:
            raise KeyboardInterrupt

    signal.signal(signal.SIGINT, on_sigint)


def _execute(job: _Job) -> NotebookResult:
    """Run one notebook (in a worker), its kernel's stderr captured; never raises."""
    global _busy
    _busy = True
    try:
        return _execute_logged(job)
    finally:
        _busy = False


def _execute_logged(job: _Job) -> NotebookResult:
    job.scratch_dir.mkdir(parents=True, exist_ok=True)
    fd, log_name = tempfile.mkstemp(prefix=f".{job.name}.", suffix=".log", dir=job.scratch_dir)
    os.close(fd)
    log = Path(log_name)
    try:
        with _stderr_to(log):
            result = _execute_notebook(job)
        result.log = _read_log(log)
    finally:
        log.unlink(missing_ok=True)
    return result


def _execute_notebook(job: _Job) -> NotebookResult:
    """Run one notebook; never raises (every outcome is a ``NotebookResult``)."""
    import papermill
    from papermill.exceptions import PapermillExecutionError

    started = time.monotonic()
    result = NotebookResult(job.name, "failed", started=started)
    scratch: Path | None = None
    try:
        source_bytes = job.source.read_bytes()
        nb = _prepare_source(nbformat.reads(source_bytes.decode("utf-8"), as_version=4), job.name)
        injected_at = _first_tagged(nb, _PARAMETERS_TAG) + 1 if job.parameters else -1
        fd, scratch_name = tempfile.mkstemp(prefix=f".{job.name}.", suffix=".running.ipynb", dir=job.scratch_dir)
        os.close(fd)
        scratch = Path(scratch_name)
        executed = None
        try:
            executed = papermill.execute_notebook(
                nb,
                str(scratch),
                parameters=dict(job.parameters) or None,
                kernel_name=KERNEL_NAME,
                cwd=str(job.cwd),
                progress_bar=False,
                log_output=False,
                request_save_on_cell_execute=True,
                execution_timeout=job.timeout,
            )
        except PapermillExecutionError as exc:
            index = exc.cell_index
            if injected_at > 0 and index >= injected_at:
                index -= 1  # count the cells of the source notebook, not papermill's injected one
            result.failure = CellFailure(
                index, exc.exec_count, _first_line(exc.source or ""), exc.ename, str(exc.evalue)
            )
        except Exception as exc:  # kernel died, cell timeout, ...
            result.failure = CellFailure(None, None, None, type(exc).__name__, str(exc))
        else:
            if job.target == job.source and job.source.read_bytes() != source_bytes:
                result.failure = CellFailure(
                    None, None, None, "SourceChanged", f"{job.source.name} was edited during the run; not overwritten"
                )
            else:
                write_notebook(strip_volatile(executed), job.target)
                job.failed_target.unlink(missing_ok=True)  # a stale failure beside a good output misleads
                result.status, result.output = "ok", job.target
                return result
        # Failed: keep what was executed for inspection, beside (never over) a good output.
        if executed is None:
            try:
                executed = nbformat.read(scratch, as_version=4) if scratch.stat().st_size else None
            except Exception:
                executed = None
        if executed is not None:
            write_notebook(strip_volatile(executed), job.failed_target)
            result.output = job.failed_target
        return result
    except Exception as exc:  # unreadable source, unwritable output folder, ...
        result.failure = result.failure or CellFailure(None, None, None, type(exc).__name__, str(exc))
        return result
    finally:
        if scratch is not None:
            scratch.unlink(missing_ok=True)
        result.finished = time.monotonic()
        result.elapsed_s = result.finished - started


# ---------------------------------------------------------------------------------------
# Scheduling
# ---------------------------------------------------------------------------------------


def _preflight(
    notebooks: Sequence[Notebook], parameters: Mapping[str, object], echo
) -> dict[str, dict[str, object]]:
    """The parameters each notebook gets, checked before any kernel starts.

    A notebook gets the parameters its ``parameters`` cell declares.  A parameter no
    notebook of the run declares (a typo) is an error, as is a notebook without a
    ``parameters`` cell when parameters are given (papermill would inject them at the top,
    where the notebook's own assignments would override them).
    """
    from papermill import inspect_notebook

    given: dict[str, dict[str, object]] = {}
    declared: dict[str, list[str]] = {}
    for nb in notebooks:
        source = nbformat.read(nb.path, as_version=4)
        if _first_tagged(source, _INJECTED_TAG) >= 0:
            echo(f"note: {nb.name} contains a stale 'injected-parameters' cell (papermill run over the "
                 "source?); it is ignored")
        given[nb.name] = {}
        if not parameters:
            continue
        if _first_tagged(source, _PARAMETERS_TAG) < 0:
            raise NotebookRunnerError(
                f"{nb.name} has no cell tagged 'parameters': papermill would inject the "
                "parameters above the notebook's own assignments, which would override them"
            )
        declared[nb.name] = list(inspect_notebook(str(nb.path)))
        given[nb.name] = {k: v for k, v in parameters.items() if k in declared[nb.name]}
    if parameters:
        unknown = [k for k in parameters if not any(k in names for names in declared.values())]
        if unknown:
            keys = ", ".join(map(repr, unknown))
            if len(declared) == 1:
                name, names = next(iter(declared.items()))
                raise NotebookRunnerError(f"{name} has no parameter {keys} (its parameters: {', '.join(names) or 'none'})")
            union = ", ".join(dict.fromkeys(k for names in declared.values() for k in names)) or "none"
            raise NotebookRunnerError(f"no notebook of this run has a parameter {keys} (their parameters: {union})")
        for key in parameters:
            without = [name for name, names in declared.items() if key not in names]
            if without:
                echo(f"note: {key} is not a parameter of {', '.join(without)}; not passed there")
    return given


def _check_kernel(echo) -> None:
    """Note when ``python3`` would not start this interpreter (a stray user kernelspec)."""
    try:
        from jupyter_client.kernelspec import KernelSpecManager

        argv0 = KernelSpecManager().get_kernel_spec(KERNEL_NAME).argv[0]
    except Exception as exc:
        raise NotebookRunnerError(f"no {KERNEL_NAME!r} kernel: {exc}") from exc
    # jupyter_client replaces python / python3 / python3.X by the running interpreter.
    version = "python%d.%d" % sys.version_info[:2]
    if argv0 not in ("python", "python3", version) and Path(argv0).resolve() != Path(sys.executable).resolve():
        echo(f"warning: the {KERNEL_NAME!r} kernelspec starts {argv0}, not {sys.executable}")


def _executor(jobs: int) -> cf.Executor:
    # fork: the workers inherit the imported modules (papermill costs ~1.5 s to import);
    # the parent has started no thread and no kernel at this point.
    context = multiprocessing.get_context("fork") if sys.platform == "linux" else None
    return cf.ProcessPoolExecutor(max_workers=jobs, mp_context=context, initializer=_worker_init)


def _relative(path: Path) -> str:
    try:
        return str(Path(path).resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def run_notebooks(
    notebooks_dir: str | Path = NOTEBOOKS_DIR,
    output_dir: str | Path = OUTPUT_DIR,
    *,
    jobs: int = 2,
    only: Iterable[str] | None = None,
    with_deps: bool = False,
    parameters: Mapping[str, object] | None = None,
    inplace: bool = False,
    timeout: float | None = None,
    echo: Callable[[str], None] | None = None,
    progress: bool | None = None,
) -> RunSummary:
    """Run the notebooks of ``notebooks_dir`` in dependency order; see the module docstring.

    ``only`` restricts the run to those notebooks (their dependencies outside the run are
    assumed to be up to date, unless ``with_deps``).  ``parameters`` go to every notebook
    run that declares them in its ``parameters`` cell (one no notebook declares is an error).  ``inplace`` writes each
    executed notebook over its source instead of into ``output_dir`` (failures still go
    to ``output_dir/<name>.failed.ipynb``); it cannot be combined with ``parameters``.
    ``echo`` receives the progress lines (default: print); ``progress`` shows a tqdm bar
    (default: when stderr is a terminal).

    Raises ``NotebookRunnerError`` for configuration problems (nothing has run then);
    a failing notebook is reported in the returned ``RunSummary`` (``exit_code`` 1).
    """
    parameters = dict(parameters or {})
    if jobs < 1:
        raise NotebookRunnerError(f"jobs must be at least 1, got {jobs}")
    if inplace and parameters:
        raise NotebookRunnerError(
            "--inplace stores the default study's outputs in notebooks/; "
            "run with parameters into an output folder instead"
        )
    notebooks_dir, output_dir = Path(notebooks_dir).resolve(), Path(output_dir).resolve()
    available = discover_notebooks(notebooks_dir)
    if not available:
        raise NotebookRunnerError(f"no notebooks matching {NOTEBOOK_GLOB} in {notebooks_dir}")
    chosen = select_notebooks(available, only, with_deps=with_deps)
    order = order_notebooks(chosen, external={nb.name for nb in available})
    if echo is None:
        def echo(line: str) -> None:
            print(line, flush=True)
    given = _preflight(order, parameters, echo)
    _check_kernel(echo)
    if progress is None:
        progress = sys.stderr.isatty()

    names = {nb.name for nb in order}
    rank = {nb.name: i for i, nb in enumerate(order)}
    by_name = {nb.name: nb for nb in order}
    summary = RunSummary({nb.name: NotebookResult(nb.name, "not run") for nb in order})
    for nb in order:
        outside = [d for d in nb.depends_on if d not in names]
        if outside:
            echo(f"note: {nb.name} depends on {', '.join(outside)} (not in this run: using their existing outputs)")

    def job(nb: Notebook) -> _Job:
        return _Job(
            name=nb.name,
            source=nb.path,
            target=nb.path if inplace else output_dir / f"{nb.name}.ipynb",
            failed_target=output_dir / f"{nb.name}.failed.ipynb",
            scratch_dir=output_dir,
            cwd=notebooks_dir,
            parameters=given[nb.name],
            timeout=timeout,
        )

    jobs = min(jobs, len(order))
    where = "in place" if inplace else f"into {_relative(output_dir)}"
    echo(f"running {len(order)} notebook(s), {jobs} at a time, {where}")
    start = time.monotonic()
    done: set[str] = set()
    waiting = [nb.name for nb in order]
    running: dict[cf.Future, str] = {}
    stopping = False
    bar = None

    def line(text: str) -> None:
        if bar is not None:
            bar.clear()
        echo(text)
        if bar is not None:
            bar.refresh()

    with _executor(jobs) as pool:
        try:
            while waiting or running:
                if not stopping:
                    ready = [n for n in waiting if all(d in done or d not in names for d in by_name[n].depends_on)]
                    for name in sorted(ready, key=rank.__getitem__)[: jobs - len(running)]:
                        waiting.remove(name)
                        running[pool.submit(_execute, job(by_name[name]))] = name
                        line(f"[start] {name}  (+{time.monotonic() - start:.1f} s)")
                if bar is None and progress:
                    from tqdm import tqdm

                    bar = tqdm(total=len(order), desc="notebooks", unit="nb", leave=False)
                if not running:
                    break  # stopping, or nothing can start (cannot happen after ordering)
                finished, _ = cf.wait(running, timeout=1.0, return_when=cf.FIRST_COMPLETED)
                for future in finished:
                    name = running.pop(future)
                    try:
                        result = future.result()
                    except Exception as exc:  # the worker process itself died
                        result = NotebookResult(name, "failed", failure=CellFailure(None, None, None, type(exc).__name__, str(exc)))
                    summary.results[name] = result
                    if bar is not None:
                        bar.update(1)
                    if result.status == "ok":
                        done.add(name)
                        line(f"[ done] {name}  {result.elapsed_s:.1f} s -> {_relative(result.output)}")
                    else:
                        stopping = True
                        line(f"[FAIL ] {name}  {result.elapsed_s:.1f} s: {result.failure.describe()}")
                    if result.log:
                        line("\n".join(f"        {name} stderr| {text}" for text in result.log.splitlines()))
                    if result.status != "ok" and running:
                        line(f"        stopping: waiting for {', '.join(sorted(running.values()))} to finish")
                if bar is not None and running:
                    bar.set_postfix_str(", ".join(sorted(running.values())), refresh=True)
        except KeyboardInterrupt:
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        finally:
            if bar is not None:
                bar.close()
    summary.elapsed_s = time.monotonic() - start
    failed_names = [r.name for r in summary.failed]
    for name in waiting:
        result = summary.results[name]
        result.reason = f"not started: {', '.join(failed_names)} failed" if failed_names else "not started"
    summary.results = {nb.name: summary.results[nb.name] for nb in order}
    _print_summary(summary, echo)
    return summary


def _print_summary(summary: RunSummary, echo: Callable[[str], None]) -> None:
    counts = {s: sum(r.status == s for r in summary.results.values()) for s in ("ok", "failed", "not run")}
    parts = [f"{n} {s}" for s, n in counts.items() if n]
    echo(f"summary: {', '.join(parts)} in {summary.elapsed_s:.1f} s")
    width = max(len(n) for n in summary.results)
    for r in summary.results.values():
        if r.status == "ok":
            detail = f"{r.elapsed_s:6.1f} s  {_relative(r.output)}"
        elif r.status == "failed":
            detail = f"{r.elapsed_s:6.1f} s  {r.failure.describe()}"
            if r.output is not None:
                detail += f"\n  {'':7}  {'':{width}}  {'':6}    partial output: {_relative(r.output)}"
        else:
            detail = f"{'':8}  {r.reason}"
        echo(f"  {r.status:7}  {r.name:{width}}  {detail}")


# ---------------------------------------------------------------------------------------
# Command line
# ---------------------------------------------------------------------------------------


def _resolve_type(value: str) -> object:
    """``-p`` values as papermill's CLI reads them: True/False/None, int, float, else str."""
    if value in ("True", "False", "None"):
        return {"True": True, "False": False, "None": None}[value]
    for kind in (int, float):
        try:
            return kind(value)
        except ValueError:
            pass
    return value


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m analysis.notebook_runner",
        description="Execute notebooks/[0-9][0-9]_*.ipynb with papermill in dependency order.",
    )
    parser.add_argument("--notebooks-dir", type=Path, default=NOTEBOOKS_DIR, help="default: %(default)s")
    parser.add_argument("--output-dir", type=Path, default=OUTPUT_DIR, help="default: %(default)s")
    parser.add_argument("-j", "--jobs", type=int, default=2, help="notebooks run at once (default: %(default)s)")
    parser.add_argument("--only", nargs="+", metavar="NAME", help="run only these notebooks (names with or without .ipynb)")
    parser.add_argument("--with-deps", action="store_true", help="with --only: also run their dependencies")
    parser.add_argument(
        "-p", "--parameter", nargs=2, action="append", default=[], metavar=("KEY", "VALUE"),
        help="parameter for every notebook run; VALUE read like papermill -p (True/False/None, int, float, str)",
    )
    parser.add_argument(
        "-r", "--parameter-raw", nargs=2, action="append", default=[], metavar=("KEY", "VALUE"),
        help="parameter passed as a string, unconverted",
    )
    parser.add_argument("--inplace", action="store_true", help="write executed notebooks over the sources (make notebooks)")
    parser.add_argument("--timeout", type=float, default=None, help="seconds allowed per cell (default: no limit)")
    parser.add_argument("--list", action="store_true", help="print the execution order and dependencies, run nothing")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    parameters: dict[str, object] = {key: _resolve_type(value) for key, value in args.parameter}
    parameters.update({key: value for key, value in args.parameter_raw})
    try:
        if args.list:
            available = discover_notebooks(args.notebooks_dir)
            chosen = select_notebooks(available, args.only, with_deps=args.with_deps)
            for nb in order_notebooks(chosen, external={n.name for n in available}):
                deps = f"  (after {', '.join(nb.depends_on)})" if nb.depends_on else ""
                print(f"{nb.name}{deps}")
            return 0
        summary = run_notebooks(
            args.notebooks_dir,
            args.output_dir,
            jobs=args.jobs,
            only=args.only,
            with_deps=args.with_deps,
            parameters=parameters,
            inplace=args.inplace,
            timeout=args.timeout,
        )
    except NotebookRunnerError as exc:
        print(f"notebook_runner: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("notebook_runner: interrupted", file=sys.stderr)
        return 130
    for result in summary.failed:
        print(f"notebook_runner: {result.name} failed: {result.failure.describe()}", file=sys.stderr)
    return summary.exit_code


if __name__ == "__main__":
    sys.exit(main())
