"""What make, papermill and nbstripout leave to do for the paper's notebooks (notebooks/README.md).

``python -m analysis.notebooks deps NOTEBOOK...`` prints make's ``DEPS_<name> := <names>``;
``python -m analysis.notebooks run SOURCE TARGET [NAME=VALUE...]`` checks and runs one notebook
(VALUEs are YAML, as papermill's ``-y``: ``7``, ``true``, ``null``, else text).
"""

import graphlib
import sys
from pathlib import Path

import nbformat
import papermill
import yaml
from nbstripout import strip_output

from analysis.atomic import atomic_write
from analysis.errors import AnalysisError
from analysis.paths import ROOT

__all__ = ["NotebookError", "check_parameters", "main", "read_dependencies", "run"]

#: Stripped from executed notebooks: papermill's run records and nbstripout's command-line defaults.
STRIP_KEYS = ["metadata.papermill", "metadata.signature", "metadata.widgets"] + [f"cell.metadata.{key}" for key in (
    "papermill", "collapsed", "ExecuteTime", "execution", "heading_collapsed", "hidden", "scrolled")]
#: Silences the kernel's own log (a warning about TCP without encryption, and the interrupt
#: jupyter_client sends at shutdown); what cells print, warn or raise is in their outputs.
KERNEL_ARGUMENTS = ["--IPKernelApp.log_level=CRITICAL"]


class NotebookError(AnalysisError):
    """Bad dependencies or parameters, or a failing cell (the message names the notebook)."""


def read_dependencies(paths) -> dict[str, list[str]]:
    """Map each notebook's name (file stem) to its ``metadata["kong"]["depends_on"]``, dependencies first.

    Raises `NotebookError` for a dependency that is not one of ``paths`` and for a cycle.
    """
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
    nb, name = nbformat.read(path, as_version=4), Path(path).stem
    if names and not any("parameters" in cell.metadata.get("tags", []) for cell in nb.cells):
        raise NotebookError(f"{name} has no cell tagged 'parameters': {', '.join(names)} would be overridden")
    declared = papermill.inspect_notebook(str(path))
    if unknown := [key for key in names if key not in declared]:
        raise NotebookError(f"{name} has no parameter {', '.join(unknown)} (its parameters: {', '.join(declared)})")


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
        print(str(exc).strip(), file=sys.stderr)  # the cell's traceback, as papermill formats it
        first = next((line for line in exc.source.splitlines() if line.strip()), "")
        where = f"{source.stem} failed at In [{exc.exec_count}] {first!r}"
        raise NotebookError(f"{where}: {exc.ename}: {exc.evalue}") from None


def main(argv=None) -> int:
    """The command line of the module docstring; returns the exit status."""
    command, *args = (sys.argv[1:] if argv is None else argv) or ["help"]
    try:
        if command == "deps" and args:
            for name, names in read_dependencies(args).items():
                print(f"DEPS_{name} := {' '.join(names)}")
        elif command == "run" and len(args) >= 2 and all("=" in arg for arg in args[2:]):
            run(args[0], args[1], {k: yaml.safe_load(v) for k, v in (arg.split("=", 1) for arg in args[2:])})
            print(f"{args[0]} -> {args[1]}")
        else:
            raise SystemExit(__doc__)
    except NotebookError as exc:
        print(f"analysis.notebooks: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
