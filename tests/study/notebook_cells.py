"""Run the code cells of the paper's notebooks in this process, on any study (a test helper).

What papermill does, without a kernel: the ``parameters`` cell, then the given parameters,
then every other code cell in order in one namespace per notebook; IPython magics
(``%matplotlib inline``) are dropped, ``display`` collects what a cell displays, and a cell's
last expression is collected as its result.  Figures are drawn with the Agg backend and
closed after each cell.  A failing cell raises, naming the notebook and the cell.
"""

from __future__ import annotations

import ast
import contextlib
import io
import json
from dataclasses import dataclass, field
from pathlib import Path

from analysis import paths


@dataclass
class CellRun:
    """What one code cell printed and displayed (its last expression included)."""

    index: int
    source: str
    printed: str = ""
    shown: list = field(default_factory=list)

    def text(self) -> str:
        """Everything the cell printed and displayed, as text."""
        return self.printed + "".join(f"{item}\n" for item in self.shown)


def code_cells(name: str) -> list[tuple[int, str, bool]]:
    """``(index, source, is_parameters)`` of every code cell of ``notebooks/<name>.ipynb``."""
    notebook = json.loads((paths.ROOT / "notebooks" / f"{name}.ipynb").read_text(encoding="utf-8"))
    return [(i, "".join(c["source"]), "parameters" in c["metadata"].get("tags", []))
            for i, c in enumerate(notebook["cells"]) if c["cell_type"] == "code"]


def run_notebook(name: str, parameters: dict, *, skip=()) -> list[CellRun]:
    """Run ``notebooks/<name>.ipynb``'s code cells with ``parameters``; the cells in ``skip`` (indices) are not run."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs: list[CellRun] = []
    namespace: dict = {}
    for index, source, is_parameters in code_cells(name):
        code = "\n".join(line for line in source.splitlines() if not line.lstrip().startswith("%"))
        if is_parameters:
            exec(code, namespace)  # noqa: S102 - the notebook's own literal assignments
            namespace.update(parameters)
            continue
        if index in skip:
            continue
        run = CellRun(index, source)
        namespace["display"] = lambda *items, _run=run: _run.shown.extend(items)
        tree = ast.parse(code)
        last = ast.Expression(tree.body.pop().value) if tree.body and isinstance(tree.body[-1], ast.Expr) else None
        printed = io.StringIO()
        try:
            with contextlib.redirect_stdout(printed):
                exec(compile(tree, f"{name} cell {index}", "exec"), namespace)  # noqa: S102
                if last is not None:
                    value = eval(compile(last, f"{name} cell {index}", "eval"), namespace)  # noqa: S307
                    if value is not None:
                        run.shown.append(value)
        except Exception as error:
            raise AssertionError(f"{name} cell {index} ({source.splitlines()[0]!r}) failed: "
                                 f"{type(error).__name__}: {error}") from error
        finally:
            plt.close("all")
        run.printed = printed.getvalue()
        runs.append(run)
    return runs


def parameters_for(study: Path, out: Path, box: Path | None = None) -> dict:
    """The parameters ``make paper STUDY=...`` gives a notebook, with outputs under ``out``."""
    return {"study_dir": str(study), "box_study_dir": str(box if box is not None else f"{study}-box"),
            "figures_dir": str(out / "figures"), "results_dir": str(out / "results")}
