"""Atomic writes: a failed write leaves the earlier file or folder whole."""

import os
import stat

import pytest

from analysis import atomic
from analysis.atomic import atomic_write, replace_folder, staged_folder


def test_atomic_write_replaces_on_success_only(tmp_path):
    target = tmp_path / "sub" / "table.csv"
    atomic_write(target, lambda tmp: tmp.write_text("first\n"))
    assert target.read_text() == "first\n"

    def failing(tmp):
        tmp.write_text("half")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError, match="disk full"):
        atomic_write(target, failing)
    assert target.read_text() == "first\n"
    assert sorted(p.name for p in target.parent.iterdir()) == ["table.csv"]  # no temporary left


def test_two_writers_use_distinct_temporary_files(tmp_path):
    target = tmp_path / "a.txt"
    seen = []

    def outer(tmp):
        seen.append(tmp)
        atomic_write(target, lambda inner: (seen.append(inner), inner.write_text("inner")))
        tmp.write_text("outer")

    atomic_write(target, outer)
    assert seen[0] != seen[1] and target.read_text() == "outer"


def test_staged_folder_swaps_whole_or_not_at_all(tmp_path):
    target = tmp_path / "study"
    with staged_folder(target) as staging:
        (staging / "a.csv").write_text("1")
    assert (target / "a.csv").read_text() == "1"
    with pytest.raises(ValueError, match="broken"), staged_folder(target) as staging:
        (staging / "b.csv").write_text("2")
        raise ValueError("broken")
    assert sorted(p.name for p in target.iterdir()) == ["a.csv"]
    with staged_folder(target) as staging:
        (staging / "c.csv").write_text("3")
    assert sorted(p.name for p in target.iterdir()) == ["c.csv"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["study"]  # no staging or backup left


# --- folders: replace_folder, staged_folder(copy_target=True), modes ------------------------


def tree(folder):
    """Every file under ``folder``: relative path -> (bytes, mode); folders -> their mode."""
    return {p.relative_to(folder).as_posix(): (p.read_bytes() if p.is_file() else None, p.stat().st_mode)
            for p in sorted(folder.rglob("*"))} | {".": (None, folder.stat().st_mode)}


@pytest.mark.parametrize("exchange", [True, False], ids=["renameat2", "two-renames"])
def test_replace_folder_swaps_whole_and_removes_the_old(tmp_path, monkeypatch, exchange):
    if not exchange:  # the POSIX fallback where the system cannot exchange two names
        monkeypatch.setattr(atomic, "_exchange", lambda a, b: False)
    target, staged = tmp_path / "figures", tmp_path / ".figures.new"
    (target / "sub").mkdir(parents=True)
    (target / "old.csv").write_text("old")
    (target / "sub" / "x.md").write_text("old x")
    staged.mkdir()
    (staged / "new.csv").write_text("new")
    assert replace_folder(staged, target) == target
    assert tree(target).keys() == {".", "new.csv"} and (target / "new.csv").read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["figures"]  # neither staging nor backup left


def test_replace_folder_onto_nothing_is_a_rename(tmp_path):
    staged = tmp_path / ".new"
    staged.mkdir()
    (staged / "a").write_text("1")
    replace_folder(staged, tmp_path / "out")
    assert (tmp_path / "out" / "a").read_text() == "1" and not staged.exists()


def test_exchange_is_one_system_call_on_this_machine(tmp_path):
    """Where renameat2 exists (Linux), both names stay present throughout: the folders trade places."""
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    (a / "from_a").touch()
    if not atomic._exchange(a, b):
        pytest.skip("renameat2(RENAME_EXCHANGE) not supported here: the two-renames fallback is used")
    assert [p.name for p in a.iterdir()] == [] and [p.name for p in b.iterdir()] == ["from_a"]


def test_staged_copy_keeps_what_is_not_rewritten_and_failure_changes_nothing(tmp_path):
    target = tmp_path / "figures"
    (target / "sub").mkdir(parents=True)
    (target / "kept.csv").write_text("kept")
    (target / "redone.csv").write_text("v1")
    (target / "sub" / "deep.md").write_text("deep")
    target.chmod(0o750)
    (target / "kept.csv").chmod(0o640)
    before = tree(target)
    with pytest.raises(RuntimeError, match="cell failed"), staged_folder(target, copy_target=True) as staging:
        assert tree(staging) == before  # starts as a copy, modes included
        (staging / "redone.csv").write_text("v2")
        (staging / "extra.csv").write_text("half")
        raise RuntimeError("cell failed")
    assert tree(target) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["figures"]
    with staged_folder(target, copy_target=True) as staging:
        atomic_write(staging / "redone.csv", lambda tmp: tmp.write_text("v2"))
    after = tree(target)
    assert after["redone.csv"] == (b"v2", before["redone.csv"][1])  # the mode of the file it replaced
    assert {k: v for k, v in after.items() if k != "redone.csv"} == {k: v for k, v in before.items()
                                                                     if k != "redone.csv"}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["figures"]


def test_staged_folder_follows_a_symbolic_link(tmp_path):
    real = tmp_path / "elsewhere" / "figures"
    real.mkdir(parents=True)
    (real / "a").write_text("old")
    (tmp_path / "figures").symlink_to(real)
    with staged_folder(tmp_path / "figures", copy_target=True) as staging:
        (staging / "a").write_text("new")
    assert (tmp_path / "figures").is_symlink() and (real / "a").read_text() == "new"


def test_new_files_and_folders_get_the_umask_mode_not_0600(tmp_path):
    old = os.umask(0o022)
    try:
        path = atomic_write(tmp_path / "t.csv", lambda tmp: tmp.write_text("x"))
        with staged_folder(tmp_path / "study") as staging:
            (staging / "a").write_text("1")
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == 0o644
    assert stat.S_IMODE((tmp_path / "study").stat().st_mode) == 0o755


def test_failed_staging_removes_the_folders_it_created(tmp_path):
    (tmp_path / "build").mkdir()
    with pytest.raises(RuntimeError), staged_folder(tmp_path / "build" / "studies" / "s" / "figures") as staging:
        assert staging.parent == tmp_path / "build" / "studies" / "s"
        raise RuntimeError("the study lacks a recording")
    assert sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*")) == ["build"]
