"""What make, papermill and nbstripout do not do for the paper's notebooks (notebooks/README.md).

``python -m analysis.notebooks deps NOTEBOOK...`` prints ``DEPS_<name> := <names>`` for make
from each notebook's ``metadata["kong"]["depends_on"]``, refusing unknown names and cycles
(make would only warn about a cycle and drop an edge).

``python -m analysis.notebooks run SOURCE TARGET [-p NAME VALUE]...`` checks the parameters,
executes SOURCE with papermill (kernel ``python3``, in ``notebooks/``) into a temporary file
beside TARGET, strips the run metadata with nbstripout and renames the file to TARGET only
on success (TARGET may be SOURCE).  A failure names the notebook, the cell and the error and
keeps the partial run beside TARGET (in place: in ``build/notebooks/``) as ``<name>.failed.ipynb``.
"""

from __future__ import annotations

import argparse
import ast
import graphlib
import os
import sys
import time
from pathlib import Path

import nbformat

from analysis.paths import BUILD_DIR, ROOT

__all__ = ["NotebookError", "read_dependencies", "check_parameters", "run", "main"]

#: Volatile metadata stripped from executed notebooks: papermill's run records, plus
#: nbstripout's own defaults (its command line adds them; its ``strip_output`` does not).
STRIP_KEYS = [
    "metadata.papermill", "cell.metadata.papermill", "metadata.signature", "metadata.widgets",
    "cell.metadata.collapsed", "cell.metadata.ExecuteTime", "cell.metadata.execution",
    "cell.metadata.heading_collapsed", "cell.metadata.hidden", "cell.metadata.scrolled",
]

#: The kernel's own log (ipykernel warns about TCP without encryption, and logs the interrupt
#: jupyter_client sends at shutdown); cell errors, warnings and prints are in the outputs.
KERNEL_ARGUMENTS = ["--IPKernelApp.log_level=CRITICAL"]


class NotebookError(Exception):
    """A notebook's dependencies, parameters or execution are wrong (the message says which)."""


def _tagged(nb, tag: str) -> list:
    return [cell for cell in nb.cells if tag in cell.metadata.get("tags", [])]


def read_dependencies(paths) -> dict[str, list[str]]:
    """The ``depends_on`` of each notebook, keyed by name (file stem), in execution order.

    Parameters
    ----------
    paths : iterable of str or Path
        The notebooks; every dependency must be one of them.

    Returns
    -------
    dict of str to list of str
        Notebook name to the names it depends on, ordered so that dependencies come first.

    Raises
    ------
    NotebookError
        For a dependency that is not one of ``paths`` and for a cycle (naming it).
    """
    deps = {Path(p).stem: nbformat.read(p, as_version=4).metadata.get("kong", {}).get("depends_on", [])
            for p in paths}
    for name, names in deps.items():
        unknown = sorted(set(names) - deps.keys())
        if unknown:
            raise NotebookError(f"{name} depends on {', '.join(unknown)}, which is not a notebook here")
    try:
        order = graphlib.TopologicalSorter(deps).static_order()
        return {name: deps[name] for name in order}
    except graphlib.CycleError as exc:
        raise NotebookError("dependency cycle between notebooks: " + " -> ".join(exc.args[1])) from None


def check_parameters(path, names) -> None:
    """Refuse ``names`` as papermill parameters of the notebook ``path`` unless it declares each.

    Without a cell tagged ``parameters`` papermill would inject the values at the top of the
    notebook, where its own assignments would silently override them.

    Raises
    ------
    NotebookError
        Naming the notebook and the parameter.
    """
    from papermill import inspect_notebook

    name, nb = Path(path).stem, nbformat.read(path, as_version=4)
    if names and not _tagged(nb, "parameters"):
        raise NotebookError(f"{name} has no cell tagged 'parameters': {', '.join(names)} would be overridden")
    declared = inspect_notebook(str(path))
    unknown = [key for key in names if key not in declared]
    if unknown:
        raise NotebookError(f"{name} has no parameter {', '.join(unknown)} (its parameters: {', '.join(declared)})")


def run(source, target, parameters: dict | None = None) -> None:
    """Execute ``source`` with ``parameters`` and write it, stripped, to ``target`` atomically.

    Outputs and execution counts are kept; papermill's metadata is dropped and its injected
    cell gets the fixed id ``injected-parameters`` so that equal outputs give equal bytes.

    Raises
    ------
    NotebookError
        For bad parameters (nothing runs) and for a failing cell (``target`` is left as it was).
    """
    import papermill
    from nbstripout import strip_output

    source, target, parameters = Path(source), Path(target), parameters or {}
    check_parameters(source, list(parameters))
    before = source.read_bytes()
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(f".{target.stem}.running.ipynb")  # beside the target: os.replace is atomic
    inplace = target.resolve() == source.resolve()
    failed = (BUILD_DIR / "notebooks" if inplace else target.parent) / f"{source.stem}.failed.ipynb"
    try:
        nb = papermill.execute_notebook(source, tmp, parameters, kernel_name="python3", cwd=ROOT / "notebooks",
                                        progress_bar=False, extra_arguments=KERNEL_ARGUMENTS)
        for cell in nb.cells:  # what nbstripout cannot strip: papermill's random id and empty tags
            if "injected-parameters" in cell.metadata.get("tags", []):
                cell.id = "injected-parameters"
            if cell.metadata.get("tags") == []:
                del cell.metadata["tags"]
        nbformat.write(strip_output(nb, keep_output=True, keep_count=True, keep_id=True, extra_keys=STRIP_KEYS), tmp)
        if inplace and source.read_bytes() != before:
            raise NotebookError(f"{source} was edited during the run; not overwritten")
        os.replace(tmp, target)
        failed.unlink(missing_ok=True)
    except papermill.PapermillExecutionError as exc:
        failed.parent.mkdir(parents=True, exist_ok=True)
        os.replace(tmp, failed)
        print(str(exc).strip(), file=sys.stderr)  # the cell's traceback, as papermill formats it
        first = next((line for line in exc.source.splitlines() if line.strip()), "")
        raise NotebookError(f"{source.stem} failed at In [{exc.exec_count}] {first!r}: {exc.ename}: {exc.evalue} "
                            f"(partial run: {os.path.relpath(failed)})") from None
    finally:
        Path(tmp).unlink(missing_ok=True)


def _value(text: str):
    """A ``-p`` value: a Python literal (``7``, ``True``, ``None``) or else the string itself."""
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text


def main(argv=None) -> int:
    """The command line (see the module docstring); returns the exit status."""
    parser = argparse.ArgumentParser(prog="python -m analysis.notebooks", description=__doc__.split("\n")[0])
    commands = parser.add_subparsers(dest="command", required=True)
    commands.add_parser("deps", help="print make variables DEPS_<name>").add_argument("notebooks", nargs="+")
    runner = commands.add_parser("run", help="execute SOURCE into TARGET")
    runner.add_argument("source")
    runner.add_argument("target")
    runner.add_argument("-p", nargs=2, action="append", default=[], metavar=("NAME", "VALUE"), dest="parameters")
    args = parser.parse_args(argv)
    try:
        if args.command == "deps":
            for name, names in read_dependencies(args.notebooks).items():
                print(f"DEPS_{name} := {' '.join(names)}")
        else:
            start = time.monotonic()
            run(args.source, args.target, {key: _value(value) for key, value in args.parameters})
            print(f"{args.source} -> {args.target} ({time.monotonic() - start:.0f} s)")
    except NotebookError as exc:
        print(f"analysis.notebooks: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
