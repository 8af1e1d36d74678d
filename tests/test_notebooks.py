"""``analysis.notebooks``: dependency extraction, parameter check and the papermill wrapper.

The notebooks are tiny ones written in tmp_path; the tests that start a kernel take a few
seconds each.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import nbformat
import psutil
import pytest
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

from analysis import notebooks
from analysis.notebooks import NotebookError, check_parameters, read_dependencies

PARAMETERS = 'study_dir = "data/kong2016-sim"\nseed = 0'


def make_notebook(folder, name, *cells, depends_on=None, parameters=PARAMETERS):
    """Write ``folder/name.ipynb``: a title, a ``parameters`` cell (unless None), then ``cells``."""
    nb = new_notebook()
    nb.metadata.kernelspec = {"name": "python3", "display_name": "Python 3", "language": "python"}
    if depends_on is not None:
        nb.metadata.kong = {"depends_on": list(depends_on)}
    nb.cells.append(new_markdown_cell(f"# {name}"))
    if parameters is not None:
        nb.cells.append(new_code_cell(parameters, metadata={"tags": ["parameters"]}))
    nb.cells.extend(new_code_cell(source) for source in cells)
    path = folder / f"{name}.ipynb"
    nbformat.write(nb, path)
    return path


# --- dependencies ---------------------------------------------------------------------


def test_dependencies_come_first(tmp_path):
    paths = [
        make_notebook(tmp_path, "00_late", depends_on=["02_early"]),
        make_notebook(tmp_path, "01_free"),
        make_notebook(tmp_path, "02_early", depends_on=[]),
        make_notebook(tmp_path, "09_all", depends_on=["00_late", "01_free"]),
    ]
    deps = read_dependencies(paths)
    assert deps == {"00_late": ["02_early"], "01_free": [], "02_early": [], "09_all": ["00_late", "01_free"]}
    order = list(deps)
    assert order.index("02_early") < order.index("00_late") < order.index("09_all")
    assert order.index("01_free") < order.index("09_all")


def test_unknown_dependency_is_named(tmp_path):
    paths = [make_notebook(tmp_path, "00_a"), make_notebook(tmp_path, "01_b", depends_on=["00_a", "07_gone"])]
    with pytest.raises(NotebookError, match=r"^01_b depends on 07_gone, which is not a notebook here$"):
        read_dependencies(paths)


def test_dependency_given_with_suffix_is_unknown(tmp_path):
    paths = [make_notebook(tmp_path, "00_a"), make_notebook(tmp_path, "01_b", depends_on=["00_a.ipynb"])]
    with pytest.raises(NotebookError, match="00_a.ipynb"):
        read_dependencies(paths)


def test_cycle_is_named(tmp_path):
    paths = [
        make_notebook(tmp_path, "00_a", depends_on=["01_b"]),
        make_notebook(tmp_path, "01_b", depends_on=["02_c"]),
        make_notebook(tmp_path, "02_c", depends_on=["00_a"]),
        make_notebook(tmp_path, "03_free"),
    ]
    with pytest.raises(NotebookError, match="dependency cycle between notebooks: ") as info:
        read_dependencies(paths)
    cycle = str(info.value).split(": ", 1)[1].split(" -> ")
    assert cycle[0] == cycle[-1] and sorted(cycle[1:]) == ["00_a", "01_b", "02_c"]


def test_self_dependency_is_a_cycle(tmp_path):
    with pytest.raises(NotebookError, match="dependency cycle between notebooks: 00_a -> 00_a"):
        read_dependencies([make_notebook(tmp_path, "00_a", depends_on=["00_a"])])


def test_deps_command_prints_make_variables(tmp_path, capsys):
    paths = [make_notebook(tmp_path, "01_b", depends_on=["00_a"]), make_notebook(tmp_path, "00_a")]
    assert notebooks.main(["deps", *map(str, paths)]) == 0
    assert capsys.readouterr().out.splitlines() == ["DEPS_00_a := ", "DEPS_01_b := 00_a"]


def test_deps_command_fails_on_a_cycle(tmp_path, capsys):
    paths = [make_notebook(tmp_path, "00_a", depends_on=["01_b"]), make_notebook(tmp_path, "01_b", depends_on=["00_a"])]
    assert notebooks.main(["deps", *map(str, paths)]) == 1
    assert "dependency cycle" in capsys.readouterr().err


# --- parameters -------------------------------------------------------------------------


def test_declared_parameters_pass(tmp_path):
    path = make_notebook(tmp_path, "00_a")
    check_parameters(path, ["study_dir", "seed"])
    check_parameters(path, [])


def test_parameters_refused_without_parameters_cell(tmp_path):
    path = make_notebook(tmp_path, "00_a", 'study_dir = "x"', parameters=None)
    with pytest.raises(NotebookError, match=r"^00_a has no cell tagged 'parameters': study_dir would be overridden"):
        check_parameters(path, ["study_dir"])
    check_parameters(path, [])  # nothing to inject: fine


def test_unknown_parameter_is_named_with_the_notebook(tmp_path):
    path = make_notebook(tmp_path, "03_c")
    with pytest.raises(NotebookError, match=r"^03_c has no parameter figures_dri \(its parameters: study_dir, seed\)$"):
        check_parameters(path, ["seed", "figures_dri"])


def test_command_line_reads_values_as_yaml(tmp_path, monkeypatch):
    seen = {}
    monkeypatch.setattr(notebooks, "run", lambda source, target, parameters: seen.update(parameters))
    argv = ["run", "a.ipynb", "b.ipynb", "seed=7", "scale=2.5", "flag=true", "none=null", "study_dir=data/x=y"]
    assert notebooks.main(argv) == 0
    assert seen == {"seed": 7, "scale": 2.5, "flag": True, "none": None, "study_dir": "data/x=y"}
    with pytest.raises(SystemExit):  # a parameter without "=": usage
        notebooks.main(["run", "a.ipynb", "b.ipynb", "seed"])


def test_run_refuses_unknown_parameter_before_executing(tmp_path):
    source = make_notebook(tmp_path, "00_a", "raise SystemExit('must not run')")
    target = tmp_path / "out" / "00_a.ipynb"
    with pytest.raises(NotebookError, match="00_a has no parameter nope"):
        notebooks.run(source, target, {"nope": 1})
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


# --- execution (starts kernels) -----------------------------------------------------------


@pytest.mark.slow
def test_run_writes_a_stripped_deterministic_notebook(tmp_path):
    code = "import os\nprint(study_dir, seed, os.path.basename(os.getcwd()))"
    source = make_notebook(tmp_path, "00_a", code, "seed * 2")
    target = tmp_path / "out" / "00_a.ipynb"
    notebooks.run(source, target, {"study_dir": "data/other", "seed": 7})
    first = target.read_bytes()
    notebooks.run(source, target, {"study_dir": "data/other", "seed": 7})
    assert target.read_bytes() == first
    assert sorted(p.name for p in target.parent.iterdir()) == ["00_a.ipynb"]  # no temporary file left
    nb = json.loads(first)
    assert "papermill" not in nb["metadata"]
    injected = nb["cells"][2]
    assert injected["id"] == "injected-parameters" and injected["metadata"] == {"tags": ["injected-parameters"]}
    assert all(cell["metadata"] == {} for i, cell in enumerate(nb["cells"]) if i not in (1, 2))
    assert nb["cells"][3]["outputs"][0]["text"] == ["data/other 7 notebooks\n"]  # runs in notebooks/
    assert nb["cells"][4]["outputs"][0]["data"]["text/plain"] == ["14"]
    assert [cell.get("execution_count") for cell in nb["cells"][1:]] == [1, 2, 3, 4]


@pytest.mark.slow
def test_failure_names_notebook_cell_and_error_and_keeps_the_target(tmp_path, capsys):
    good = make_notebook(tmp_path, "02_b", "x = 1")
    target = tmp_path / "out" / "02_b.ipynb"
    notebooks.run(good, target)
    before = target.read_bytes()
    make_notebook(tmp_path, "02_b", "x = 1", "table = {'S1': 1}\ntable['S7']")
    with pytest.raises(NotebookError) as info:
        notebooks.run(good, target)
    assert str(info.value) == "02_b failed at In [3] \"table = {'S1': 1}\": KeyError: 'S7'"
    assert "table['S7']" in capsys.readouterr().err  # papermill's traceback of the cell
    assert target.read_bytes() == before
    assert sorted(p.name for p in target.parent.iterdir()) == ["02_b.ipynb"]  # no temporary file left


# --- stopping (starts a kernel) -----------------------------------------------------------

#: A notebook cell that starts a helper process in a session of its own (as a kernel is started),
#: then writes into figures_dir until it is stopped; the pids go to files for the test.
LOOP = r'''
import os, subprocess, sys, time
from pathlib import Path
out = Path(figures_dir)
out.mkdir(parents=True, exist_ok=True)
code = "import sys, time\nwhile True:\n    open(sys.argv[1], 'a').write('h\\n')\n    time.sleep(0.05)"
helper = subprocess.Popen([sys.executable, "-c", code, str(out.parent / "helper.beats")], start_new_session=True)
(out.parent / "pids").write_text(f"{os.getpid()} {helper.pid}")
for i in range(600):
    (out / f"table{i:03d}.csv").write_text("x")
    time.sleep(0.05)
'''


def wait_for(path, timeout_s=60.0):
    deadline = time.monotonic() + timeout_s
    while not (path.exists() and path.read_text()):
        assert time.monotonic() < deadline, f"{path} never written"
        time.sleep(0.05)
    return path.read_text()


def ended(pid):
    try:
        return psutil.Process(pid).status() == psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return True


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_stop_signal_ends_kernel_and_its_processes_and_nothing_is_written_after(tmp_path, sig):
    out = tmp_path / "figures"
    source = make_notebook(tmp_path, "03_sleep", LOOP, parameters=f'figures_dir = "{out}"')
    target = tmp_path / "build" / "03_sleep.ipynb"
    runner = subprocess.Popen([sys.executable, "-m", "analysis.notebooks", "run", str(source), str(target)],
                              stderr=subprocess.PIPE, text=True, env={**os.environ, "TMPDIR": str(tmp_path)},
                              preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    kernel, helper = map(int, wait_for(tmp_path / "pids").split())
    wait_for(tmp_path / "helper.beats")
    assert psutil.Process(kernel).ppid() == runner.pid and os.getsid(kernel) != os.getsid(runner.pid)
    runner.send_signal(sig)
    _, err = runner.communicate(timeout=60)
    assert runner.returncode == 128 + sig
    assert ended(kernel) and ended(helper)
    written = sorted(p.name for p in out.iterdir()), (tmp_path / "helper.beats").read_text()
    time.sleep(0.5)
    assert (sorted(p.name for p in out.iterdir()), (tmp_path / "helper.beats").read_text()) == written
    assert not target.parent.exists() or list(target.parent.iterdir()) == []  # no notebook, no temporary file
    assert f"03_sleep stopped by {sig.name}: its kernel and every process it started have ended" in err


def test_the_runner_imports_nbformat_without_the_iri_grammar_and_still_validates():
    code = (
        "import sys\n"
        "from analysis.notebooks import _nbformat\n"
        "nbformat = _nbformat()\n"
        "assert 'rfc3987_syntax' not in sys.modules, 'the IRI grammar was imported'\n"
        "nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell('1 + 1')])\n"
        "nbformat.validate(nb)\n"
        "bad = nbformat.v4.new_notebook(); bad['cells'] = [{'cell_type': 'nonsense'}]\n"
        "try:\n    nbformat.validate(bad)\nexcept nbformat.ValidationError:\n    pass\n"
        "else:\n    raise AssertionError('an invalid notebook passed')\n"
        "import rfc3987_syntax  # the mark is gone: a real import still works\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
