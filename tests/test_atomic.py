"""Atomic writes: a failed write leaves the earlier file or folder whole."""

import pytest

from analysis.atomic import atomic_write, staged_folder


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
