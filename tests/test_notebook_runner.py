"""The notebook runner (``analysis.notebook_runner``), on tiny notebooks made in tmp_path.

Tests that start kernels (about 1-3 s each) are few and run two notebooks at a time.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

from analysis import notebook_runner as nr
from analysis.paths import ROOT

PARAMETERS = 'study_dir = "data/kong2016-sim"\nfigures_dir = "figures"\nseed = 0'


def make_notebook(folder: Path, name: str, *cells: str, depends_on=(), parameters: str | None = PARAMETERS) -> Path:
    """Write ``folder/name.ipynb``: a title, a ``parameters`` cell, then ``cells`` as code."""
    nb = new_notebook()
    nb.metadata.kernelspec = {"name": "python3", "display_name": "Python 3", "language": "python"}
    if depends_on:
        nb.metadata.kong = {"depends_on": list(depends_on)}
    nb.cells.append(new_markdown_cell(f"# {name}"))
    if parameters is not None:
        cell = new_code_cell(parameters)
        cell.metadata.tags = ["parameters"]
        nb.cells.append(cell)
    nb.cells.extend(new_code_cell(source) for source in cells)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.ipynb"
    nbformat.write(nb, path)
    return path


def quiet(line: str) -> None:
    pass


# --- discovery and ordering (no kernel) -------------------------------------------------


def test_discovery_takes_numbered_notebooks_only(tmp_path):
    for name in ("01_b", "00_a", "_smoke", "notes", "1_short", "10_c"):
        make_notebook(tmp_path, name)
    (tmp_path / "02_not_a_notebook.txt").write_text("")
    assert [nb.name for nb in nr.discover_notebooks(tmp_path)] == ["00_a", "01_b", "10_c"]


def test_order_is_topological_with_ties_by_name():
    nbs = [
        nr.Notebook("00_overview", Path("a")),
        nr.Notebook("01_late", Path("b"), ("03_early",)),
        nr.Notebook("02_free", Path("c")),
        nr.Notebook("03_early", Path("d")),
        nr.Notebook("09_comparison", Path("e"), ("00_overview", "01_late", "02_free", "03_early")),
    ]
    order = [nb.name for nb in nr.order_notebooks(nbs)]
    assert order == ["00_overview", "02_free", "03_early", "01_late", "09_comparison"]
    position = {name: i for i, name in enumerate(order)}
    for nb in nbs:
        assert all(position[dep] < position[nb.name] for dep in nb.depends_on)


def test_dependency_metadata_is_read_and_cycles_are_rejected(tmp_path, capsys):
    make_notebook(tmp_path, "01_a", depends_on=["03_c"])
    make_notebook(tmp_path, "02_b", depends_on=["01_a.ipynb"])  # extension tolerated
    make_notebook(tmp_path, "03_c", depends_on=["02_b"])
    make_notebook(tmp_path, "04_free")
    nbs = nr.discover_notebooks(tmp_path)
    assert nbs[1].depends_on == ("01_a",)
    with pytest.raises(nr.DependencyCycleError, match="01_a -> 03_c -> 02_b -> 01_a"):
        nr.order_notebooks(nbs)
    assert nr.main(["--notebooks-dir", str(tmp_path), "--list"]) == 2
    assert "dependency cycle between notebooks: 01_a -> 03_c -> 02_b -> 01_a" in capsys.readouterr().err
    # A notebook outside the cycle can still be run (or listed) on its own.
    assert nr.main(["--notebooks-dir", str(tmp_path), "--list", "--only", "04_free"]) == 0
    with pytest.raises(nr.DependencyCycleError, match="05_self -> 05_self"):
        nr.order_notebooks([nr.Notebook("05_self", Path("x"), ("05_self",))])


def test_unknown_names_and_bad_metadata_are_rejected(tmp_path):
    with pytest.raises(nr.NotebookRunnerError, match="depends on '07_missing'"):
        nr.order_notebooks([nr.Notebook("01_a", Path("a"), ("07_missing",))])
    make_notebook(tmp_path, "01_a")
    with pytest.raises(nr.NotebookRunnerError, match="no notebook named 02_nope"):
        nr.select_notebooks(nr.discover_notebooks(tmp_path), ["02_nope"])
    bad = make_notebook(tmp_path, "02_bad")
    nb = nbformat.read(bad, as_version=4)
    nb.metadata.kong = {"depends_on": "01_a"}  # a string, not a list
    nbformat.write(nb, bad)
    with pytest.raises(nr.NotebookRunnerError, match="must be a list of notebook names"):
        nr.discover_notebooks(tmp_path)


def test_only_with_deps_adds_the_dependencies(tmp_path):
    make_notebook(tmp_path, "00_a")
    make_notebook(tmp_path, "01_b", depends_on=["00_a"])
    make_notebook(tmp_path, "02_c", depends_on=["01_b"])
    make_notebook(tmp_path, "03_d")
    nbs = nr.discover_notebooks(tmp_path)
    assert [nb.name for nb in nr.select_notebooks(nbs, ["02_c"])] == ["02_c"]
    assert [nb.name for nb in nr.select_notebooks(nbs, ["02_c"], with_deps=True)] == ["00_a", "01_b", "02_c"]


def test_parameters_are_checked_before_anything_runs(tmp_path):
    make_notebook(tmp_path, "01_a")
    make_notebook(tmp_path, "02_no_parameters_cell", "x = 1", parameters=None)
    make_notebook(tmp_path, "03_b", parameters=PARAMETERS + "\nresults_dir = 'build/results'")
    out = tmp_path / "out"
    with pytest.raises(nr.NotebookRunnerError, match="01_a has no parameter 'sede'"):
        nr.run_notebooks(tmp_path, out, only=["01_a"], parameters={"sede": 1}, echo=quiet)
    with pytest.raises(nr.NotebookRunnerError, match="no notebook of this run has a parameter 'sede'"):
        nr.run_notebooks(tmp_path, out, only=["01_a", "03_b"], parameters={"sede": 1, "results_dir": "x"}, echo=quiet)
    lines = []
    given = nr._preflight(nr.discover_notebooks(tmp_path)[::2], {"seed": 1, "results_dir": "x"}, lines.append)
    assert given == {"01_a": {"seed": 1}, "03_b": {"seed": 1, "results_dir": "x"}}
    assert lines == ["note: results_dir is not a parameter of 01_a; not passed there"]
    with pytest.raises(nr.NotebookRunnerError, match="no cell tagged 'parameters'"):
        nr.run_notebooks(tmp_path, out, parameters={"seed": 1}, echo=quiet)
    with pytest.raises(nr.NotebookRunnerError, match="--inplace"):
        nr.run_notebooks(tmp_path, out, parameters={"seed": 1}, inplace=True, echo=quiet)
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(nr.NotebookRunnerError, match="no notebooks matching"):
        nr.run_notebooks(empty, out, echo=quiet)
    assert not out.exists()  # nothing ran, nothing was written


def test_cli_values_are_typed_like_papermill():
    assert [nr._resolve_type(v) for v in ("7", "0.5", "True", "None", "data/x", "1e-3")] == [
        7, 0.5, True, None, "data/x", 0.001
    ]


def test_strip_volatile_removes_run_specific_metadata():
    nb = new_notebook()
    nb.metadata.papermill = {"start_time": "now", "input_path": "/x"}
    nb.metadata.widgets = {"application/vnd.jupyter.widget-state+json": {}}
    injected = new_code_cell("seed = 1")
    injected.metadata = {"tags": ["injected-parameters"], "papermill": {"duration": 1.0}}
    plain = new_code_cell("1")
    plain.metadata = {"tags": [], "execution": {"iopub.status.busy": "now"}, "papermill": {}, "keep": 1}
    nb.cells = [injected, plain]
    nr.strip_volatile(nb)
    assert "papermill" not in nb.metadata and "widgets" not in nb.metadata
    assert injected.id == nr.INJECTED_CELL_ID and injected.metadata == {"tags": ["injected-parameters"]}
    assert plain.metadata == {"keep": 1}


# --- runs (kernels) ---------------------------------------------------------------------


def _outputs_text(path: Path) -> str:
    nb = nbformat.read(path, as_version=4)
    return "".join(
        out.get("text", "") + "".join(out.get("data", {}).get("text/plain", ""))
        for cell in nb.cells
        if cell.cell_type == "code"
        for out in cell.outputs
    )


def test_run_orders_injects_parameters_and_is_byte_identical(tmp_path):
    nbs = tmp_path / "nbs"
    make_notebook(nbs, "01_late",
                  "from pathlib import Path\nprint(Path('early.txt').read_text(), study_dir, seed, Path.cwd().name)",
                  depends_on=["02_early"])
    make_notebook(nbs, "02_early", "from pathlib import Path\nPath('early.txt').write_text('after early')")
    make_notebook(nbs, "03_free", "seed * 2")
    sources = {p.name: p.read_bytes() for p in nbs.glob("*.ipynb")}
    params = {"study_dir": "data/other-study", "seed": 7}

    first = nr.run_notebooks(nbs, tmp_path / "out1", jobs=2, parameters=params, echo=quiet, progress=False)
    assert first.ok and first.exit_code == 0
    assert list(first.results) == ["02_early", "01_late", "03_free"]
    assert first["01_late"].started >= first["02_early"].finished  # started only after its dependency
    assert _outputs_text(tmp_path / "out1" / "01_late.ipynb") == "after early data/other-study 7 nbs\n"
    assert _outputs_text(tmp_path / "out1" / "03_free.ipynb") == "14"

    (nbs / "early.txt").unlink()
    second = nr.run_notebooks(nbs, tmp_path / "out2", jobs=2, parameters=params, echo=quiet, progress=False)
    assert second.ok
    for name in ("01_late", "02_early", "03_free"):
        one = (tmp_path / "out1" / f"{name}.ipynb").read_bytes()
        assert one == (tmp_path / "out2" / f"{name}.ipynb").read_bytes(), name
        text = one.decode()
        assert "papermill" not in text and '"execution"' not in text and "out1" not in text
        cells = json.loads(text)["cells"]
        injected = [c["id"] for c in cells if "injected-parameters" in c["metadata"].get("tags", [])]
        assert injected == [nr.INJECTED_CELL_ID]
    assert {p.name: p.read_bytes() for p in nbs.glob("*.ipynb")} == sources  # sources untouched
    assert sorted(p.name for p in (tmp_path / "out2").iterdir()) == ["01_late.ipynb", "02_early.ipynb", "03_free.ipynb"]


def test_inplace_rewrites_the_source_only_when_asked(tmp_path):
    nbs = tmp_path / "nbs"
    source = make_notebook(nbs, "01_only", "print('seed is', seed)")
    before = source.read_bytes()
    # Without --inplace: the source stays as it was (covered by the test above with parameters).
    assert nr.main(["--notebooks-dir", str(nbs), "--output-dir", str(tmp_path / "out"), "--inplace"]) == 0
    after = source.read_bytes()
    assert after != before
    executed = nbformat.read(source, as_version=4)
    assert executed.cells[-1].outputs[0].text == "seed is 0\n"
    assert "papermill" not in after.decode() and "injected-parameters" not in after.decode()
    assert not list((tmp_path / "out").glob("*.ipynb"))  # nothing written beside it
    assert [c.id for c in executed.cells] == [c.id for c in nbformat.reads(before.decode(), as_version=4).cells]


def test_a_failing_notebook_stops_the_run(tmp_path):
    nbs, out = tmp_path / "nbs", tmp_path / "out"
    params = PARAMETERS + '\nmarker = ""'
    make_notebook(nbs, "01_fail", "x = 1", "raise ValueError('boom')\n# not reached", parameters=params)
    # Runs beside the failure and finishes after it (it waits for the failure's partial output).
    make_notebook(
        nbs,
        "02_running",
        "import time\nfrom pathlib import Path\nt = time.monotonic()\n"
        "while not Path(marker).exists() and time.monotonic() - t < 60:\n    time.sleep(0.05)\n"
        "time.sleep(1.0)\nprint('finished')",
        parameters=params,
    )
    make_notebook(nbs, "03_after", "print('must not run')", depends_on=["02_running"], parameters=params)
    out.mkdir()
    (out / "01_fail.ipynb").write_text("previous good output")

    proc = subprocess.run(
        [sys.executable, "-m", "analysis.notebook_runner", "--notebooks-dir", str(nbs), "--output-dir", str(out),
         "--jobs", "2", "-p", "marker", str(out / "01_fail.failed.ipynb")],
        cwd=ROOT, capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode == 1, proc.stdout + proc.stderr
    report = proc.stdout + proc.stderr
    assert "01_fail failed: cell 3, In [4]: \"raise ValueError('boom')\": ValueError: boom" in proc.stderr
    assert "not run  03_after" in proc.stdout and "01_fail failed" in proc.stdout
    assert "[start] 03_after" not in report

    assert (out / "01_fail.ipynb").read_text() == "previous good output"  # never overwritten
    failed = nbformat.read(out / "01_fail.failed.ipynb", as_version=4)
    errors = [o for c in failed.cells if c.cell_type == "code" for o in c.outputs if o.output_type == "error"]
    assert [(e.ename, e.evalue) for e in errors] == [("ValueError", "boom")]
    assert _outputs_text(out / "02_running.ipynb") == "finished\n"  # the running notebook finished
    assert sorted(p.name for p in out.iterdir()) == ["01_fail.failed.ipynb", "01_fail.ipynb", "02_running.ipynb"]
