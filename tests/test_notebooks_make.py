"""``make paper`` end to end on a tiny repository: the real Makefile, runner, kernels and supervisor.

The repository is a folder of links to this one (Makefile, .venv, analysis, data, ...) with its own
``notebooks/`` (tiny notebooks that write into ``figures_dir``/``results_dir`` as the paper's do, one
of which fails or keeps writing), and its own committed ``figures/`` and ``build/``.  Each test runs
``make`` (a few kernels): marked slow.
"""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import psutil
import pytest

from analysis.paths import ROOT
from tests.test_notebooks import make_notebook

PARAMETERS = ('study_dir = "data/kong2016-sim"\nbox_study_dir = "data/kong2016-sim-box"\n'
              'figures_dir = "figures"\nresults_dir = "build/results"')
#: How a tiny notebook finds its folders: as the paper's notebooks do (analysis.study.pipeline.resolve).
SETUP = ("import os, time\nfrom pathlib import Path\nfrom analysis import paths\nfigures = paths.ROOT / figures_dir\n"
         "results = paths.ROOT / results_dir\nfigures.mkdir(parents=True, exist_ok=True)\n"
         "results.mkdir(parents=True, exist_ok=True)\n")
WRITE_A = SETUP + ("(figures / 'table02_resettable_by_test.csv').write_text('new a\\n')\n"
                   "(results / 'r.csv').write_text('r')")
WRITE_B = SETUP + "(figures / 'table03.md').write_text(f'new b from {Path(study_dir).name}\\n')"
FAIL = SETUP + "(figures / 'half_new.csv').write_text('half')\nraise KeyError(f\"S7 in {paths.ROOT / 'data'}\")"
LOOP = SETUP + ("open(os.environ['BEATS'], 'w').write(f'{os.getpid()}\\n')\nfor i in range(600):\n"
                "    (figures / f'late{i:03d}.csv').write_text('x')\n"
                "    open(os.environ['BEATS'], 'a').write('b\\n')\n    time.sleep(0.05)")


def snapshot(root: Path) -> dict[str, bytes | None]:
    return {p.relative_to(root).as_posix(): p.read_bytes() if p.is_file() else None for p in sorted(root.rglob("*"))}


@pytest.fixture
def repo(tmp_path):
    root = tmp_path / "repo"
    root.mkdir()
    for name in ("Makefile", ".venv", "analysis", "environment.lock", "pyproject.toml", "data"):
        (root / name).symlink_to(ROOT / name)
    (root / "notebooks").mkdir()
    make_notebook(root / "notebooks", "00_a", WRITE_A, parameters=PARAMETERS)
    make_notebook(root / "notebooks", "01_b", WRITE_B, parameters=PARAMETERS, depends_on=["00_a"])
    for folder, name in (("figures", "table02_resettable_by_test.csv"), ("build/results", "r.csv"),
                         ("build/notebooks", "00_a.ipynb")):
        (root / folder).mkdir(parents=True)
        (root / folder / name).write_text("committed\n")
    (root / "figures" / "real_data_summary.md").write_text("notebook 10's, not regenerated here\n")
    (tmp_path / "tmp").mkdir()
    return root


def make(repo: Path, *args: str, **popen) -> subprocess.Popen:
    """``make -C repo ARGS`` (the data and the environment taken as they are), in a process group of its own."""
    env = {**os.environ, "TMPDIR": str(repo.parent / "tmp"), "BEATS": str(repo.parent / "beats"),
           "KONG_SHARED_DIR": str(repo.parent / "no-shared")}
    for name in ("MAKEFLAGS", "MFLAGS", "MAKELEVEL"):  # not a sub-make of a make running the tests
        env.pop(name, None)
    return subprocess.Popen(["make", "-C", str(repo), "--no-print-directory", "-o", "data", "-o", ".venv/.installed",
                             *args], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, **popen)


def outputs(repo: Path) -> dict[str, dict[str, bytes | None]]:
    return {folder: snapshot(repo / folder) for folder in ("figures", "build/results", "build/notebooks")}


def run_processes(tmp_path: Path) -> list[str]:
    """Every process still running in (or on) this test's folders: make, supervisor, runners, kernels."""
    found = []
    for process in psutil.process_iter(["pid", "cmdline", "cwd", "status"]):
        text = " ".join(process.info["cmdline"] or []) + " " + (process.info["cwd"] or "")
        if str(tmp_path) in text and process.info["status"] != psutil.STATUS_ZOMBIE:
            found.append(f"{process.info['pid']} {text}")
    return found


@pytest.mark.slow
def test_failure_keeps_everything_then_success_replaces_it_whole(repo):
    make_notebook(repo / "notebooks", "02_fail", FAIL, parameters=PARAMETERS)
    before = outputs(repo)
    failed = make(repo, "paper")
    _, err = failed.communicate(timeout=300)
    assert failed.returncode != 0
    assert outputs(repo) == before  # the 00_a and 01_b that succeeded were not kept either
    assert "02_fail failed at In [" in err and f"KeyError: 'S7 in {repo / 'data'}'" in err
    assert "kong-paper" not in err  # the repository's paths, not the mirror's
    assert "figures/, build/results/ and build/notebooks/ unchanged" in err
    (repo / "notebooks" / "02_fail.ipynb").unlink()
    done = make(repo, "notebooks")  # make paper, then the executed notebooks stored in notebooks/
    out, err = done.communicate(timeout=300)
    assert done.returncode == 0, err
    after = outputs(repo)
    assert after["figures"]["table02_resettable_by_test.csv"] == b"new a\n"
    assert after["figures"]["table03.md"] == b"new b from kong2016-sim\n"
    assert after["figures"]["real_data_summary.md"] == before["figures"]["real_data_summary.md"]  # survives
    assert after["build/results"]["r.csv"] == b"r"
    assert sorted(after["build/notebooks"]) == ["00_a.ipynb", "01_b.ipynb"]
    assert "half_new.csv" not in after["figures"]
    for name in ("00_a", "01_b"):
        assert (repo / "notebooks" / f"{name}.ipynb").read_bytes() == after["build/notebooks"][f"{name}.ipynb"]
    assert "stored notebooks/00_a.ipynb" in out
    assert sorted(p.name for p in repo.iterdir() if p.name.startswith(".")) == [".venv"]  # no staging left
    assert list((repo.parent / "tmp").iterdir()) == []  # no mirror left


@pytest.mark.slow
def test_another_study_goes_to_build_studies_and_leaves_figures_alone(repo):
    before = snapshot(repo / "figures")
    other = repo.parent / "other-study"  # outside the repository: given to the notebooks as an absolute path
    other.mkdir()
    done = make(repo, "paper", f"STUDY={os.path.relpath(other, repo)}")
    _, err = done.communicate(timeout=300)
    assert done.returncode == 0, err
    assert snapshot(repo / "figures") == before
    out = repo / "build" / "studies" / "other-study"
    assert (out / "figures" / "table03.md").read_text() == "new b from other-study\n"
    assert (out / "results" / "r.csv").read_text() == "r"
    assert sorted(p.name for p in (out / "notebooks").iterdir()) == ["00_a.ipynb", "01_b.ipynb"]
    assert f"study_dir = \"{other}\"" in (out / "notebooks" / "01_b.ipynb").read_text().replace("\\\"", "\"")


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_stop_while_a_kernel_runs_ends_every_process_and_changes_nothing(repo, sig):
    """SIGTERM to make alone (make passes it on to the supervisor); SIGINT to the group, as Ctrl-C does."""
    make_notebook(repo / "notebooks", "03_sleep", LOOP, parameters=PARAMETERS)
    before = outputs(repo)
    beats = repo.parent / "beats"
    top = make(repo, "paper", preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 120
    while not (beats.exists() and len(beats.read_text().split()) > 3):
        assert time.monotonic() < deadline and top.poll() is None, "the sleeping notebook never ran"
        time.sleep(0.05)
    kernel = int(beats.read_text().split()[0])
    if sig == signal.SIGTERM:
        top.send_signal(sig)
    else:
        os.killpg(top.pid, sig)
    _, err = top.communicate(timeout=120)
    assert top.returncode == -sig  # make re-raises the signal on itself
    assert run_processes(repo.parent) == []
    assert not psutil.pid_exists(kernel) or psutil.Process(kernel).status() == psutil.STATUS_ZOMBIE
    written = beats.read_text()
    time.sleep(0.5)
    assert beats.read_text() == written  # nothing written after the stop
    assert outputs(repo) == before
    assert sorted(p.name for p in repo.iterdir() if p.name.startswith(".")) == [".venv"]
    assert list((repo.parent / "tmp").iterdir()) == []
    assert f"03_sleep stopped by {sig.name}" in err
    assert f"paper stopped by {sig.name}: every process of the run has ended" in err
    assert "figures/, build/results/ and build/notebooks/ unchanged" in err
