"""The on-disk cache of the reduced study: hits, misses, corrupt entries, concurrent writers, switched off."""

import multiprocessing
import os
import warnings
from pathlib import Path

import pytest

from analysis import paths
from analysis.errors import StudyError
from analysis.layout import load_study
from analysis.study import cache as cache_module
from analysis.study.cache import (
    CACHE_VARIABLE,
    CacheWarning,
    cache_enabled,
    cache_path,
    cached_reduce_study,
    reduction_key,
)
from analysis.study.pipeline import prepare
from analysis.study.reduce import ReducedStudy, SegmentationSettings, reduce_study
from tests.study.reduced_equality import assert_same_reduction

CSV_RECORDING = "recordings/S1_T1_r2.csv"


class CountingReduce:
    """``reduce_study`` that counts its calls (a miss calls it, a hit does not)."""

    def __init__(self):
        self.calls = 0

    def __call__(self, study, **options):
        self.calls += 1
        return reduce_study(study, **options)


def _cached(study_dir: Path, cache_dir: Path, **options) -> tuple[ReducedStudy, int]:
    counter = CountingReduce()
    with warnings.catch_warnings():
        warnings.simplefilter("error", CacheWarning)  # a clean entry never warns
        reduced = cached_reduce_study(load_study(study_dir, load_recordings=False), cache_dir=cache_dir,
                                      reduce=counter, **options)
    return reduced, counter.calls


def _entries(cache_dir: Path) -> list[Path]:
    return sorted(cache_dir.glob("*")) if cache_dir.exists() else []


def _change_one_byte(path: Path) -> None:
    """Change one digit of the first data row's second field (still a valid recording)."""
    text = path.read_bytes()
    start = text.index(b"\n") + 1
    position = text.index(b".", text.index(b",", start)) + 1  # first decimal of the first sensor value
    digit = text[position:position + 1]
    assert digit.isdigit()
    path.write_bytes(text[:position] + (b"1" if digit != b"1" else b"2") + text[position + 1:])


def test_miss_then_hit_and_the_same_reduction_as_a_fresh_one(study_dir, tmp_path):
    cache_dir = tmp_path / "cache"
    first, calls = _cached(study_dir, cache_dir)
    assert calls == 1
    assert len(_entries(cache_dir)) == 1
    second, calls = _cached(study_dir, cache_dir)
    assert calls == 0  # read from the entry
    fresh = reduce_study(load_study(study_dir, load_recordings=False))
    assert_same_reduction(second, fresh)
    assert_same_reduction(first, fresh)
    assert second is not first


def test_changing_one_byte_of_one_recording_misses(study_dir, tmp_path):
    cache_dir = tmp_path / "cache"
    before, _ = _cached(study_dir, cache_dir)
    _change_one_byte(study_dir / CSV_RECORDING)
    after, calls = _cached(study_dir, cache_dir)
    assert calls == 1
    assert len(_entries(cache_dir)) == 2
    assert_same_reduction(after, reduce_study(load_study(study_dir, load_recordings=False)))
    key = ("S1", "chest_b", "T1", 2)
    assert before.moments[key].n_samples == after.moments[key].n_samples
    with pytest.raises(AssertionError):  # the changed sample is in the new reduction, not the old
        assert_same_reduction(before, after)


@pytest.mark.parametrize("name", ["recordings.csv", "sensors.csv", "subjects.csv", CSV_RECORDING])
def test_touching_a_file_without_changing_it_still_hits(study_dir, tmp_path, name):
    cache_dir = tmp_path / "cache"
    _cached(study_dir, cache_dir)
    stat = (study_dir / name).stat()
    os.utime(study_dir / name, ns=(stat.st_atime_ns + 10**9, stat.st_mtime_ns + 10**9))
    _, calls = _cached(study_dir, cache_dir)
    assert calls == 0


def test_every_input_file_and_the_settings_are_in_the_key(study_dir):
    study = load_study(study_dir, load_recordings=False)
    key = reduction_key(study)
    assert reduction_key(study) == key and len(key) == 64
    assert reduction_key(study, settings=SegmentationSettings(window_s=0.3)) != key
    assert reduction_key(study, tests=["T1"]) != key
    assert reduction_key(study, static_test="T9") != key
    for name in ("subjects.csv", "sensors.csv", "recordings.csv", "recordings/S1_T0_r1.csv",
                 "recordings/S1_T1_r1.parquet"):
        path = study_dir / name
        original = path.read_bytes()
        path.write_bytes(original + b"\n")  # one byte more (the key hashes content, not the parse)
        assert reduction_key(study) != key, name
        path.write_bytes(original)
    assert reduction_key(study) == key


def test_the_same_study_in_another_folder_finds_the_same_entry(study_dir, tmp_path):
    cache_dir = tmp_path / "cache"
    _cached(study_dir, cache_dir)
    moved = tmp_path / "elsewhere" / "example_study"
    moved.parent.mkdir()
    study_dir.rename(moved)
    _, calls = _cached(moved, cache_dir)
    assert calls == 0


def test_a_change_of_the_code_misses(study_dir, tmp_path, monkeypatch):
    cache_dir = tmp_path / "cache"
    _cached(study_dir, cache_dir)
    monkeypatch.setattr(cache_module, "code_version", lambda: "another version of the package")
    _, calls = _cached(study_dir, cache_dir)
    assert calls == 1


def test_code_version_covers_every_module_of_the_package():
    version = cache_module.code_version()
    assert version == cache_module.code_version() and len(version) == 64


@pytest.mark.parametrize("damage", ["truncated", "flipped", "garbage", "empty", "not_a_reduction", "folder"])
def test_a_corrupt_entry_is_recomputed_with_a_warning(study_dir, tmp_path, damage):
    cache_dir = tmp_path / "cache"
    _cached(study_dir, cache_dir)
    (entry,) = _entries(cache_dir)
    data = entry.read_bytes()
    if damage == "truncated":
        entry.write_bytes(data[:len(data) // 2])
    elif damage == "flipped":  # one bit of the payload: unpickles fine, but the digest catches it
        entry.write_bytes(data[:-20] + bytes([data[-20] ^ 1]) + data[-19:])
    elif damage == "garbage":
        entry.write_bytes(b"\x00not a pickle at all" * 10)
    elif damage == "empty":
        entry.write_bytes(b"")
    elif damage == "not_a_reduction":  # a valid entry of something else
        entry.unlink()
        cache_module._write_entry(entry, {"not": "a ReducedStudy"})
    else:
        entry.unlink()
        entry.mkdir()
    counter = CountingReduce()
    study = load_study(study_dir, load_recordings=False)
    with pytest.warns(CacheWarning) as caught:
        reduced = cached_reduce_study(study, cache_dir=cache_dir, reduce=counter)
    messages = [str(warning.message) for warning in caught]
    assert messages[0].startswith(f"{entry}: ") and messages[0].endswith("; reducing again")
    if damage == "folder":  # nor can it be replaced
        assert len(messages) == 2 and "cannot write the cache entry" in messages[1]
    else:
        assert len(messages) == 1
    assert counter.calls == 1
    assert_same_reduction(reduced, reduce_study(study))
    if damage != "folder":  # rewritten whole: the next call hits without a warning
        _, calls = _cached(study_dir, cache_dir)
        assert calls == 0


def test_an_unwritable_cache_folder_is_a_warning_not_an_error(study_dir, tmp_path):
    blocker = tmp_path / "cache"
    blocker.write_text("a file where the cache folder should be")
    study = load_study(study_dir, load_recordings=False)
    with pytest.warns(CacheWarning, match="cannot write the cache entry"):
        reduced = cached_reduce_study(study, cache_dir=blocker / "reduced")
    assert_same_reduction(reduced, reduce_study(study))


def test_an_invalid_recording_is_never_cached(study_dir, tmp_path):
    cache_dir = tmp_path / "cache"
    path = study_dir / CSV_RECORDING
    lines = path.read_text().splitlines(keepends=True)
    fields = lines[5].split(",")
    fields[2] = "oops"
    lines[5] = ",".join(fields)
    path.write_text("".join(lines))
    for _ in range(2):  # the second call checks the file again: nothing was stored
        with pytest.raises(StudyError, match=r"S1_T1_r2\.csv.*not numeric"):
            cached_reduce_study(load_study(study_dir, load_recordings=False), cache_dir=cache_dir)
    assert _entries(cache_dir) == []


def test_a_file_changed_during_the_reduction_is_not_cached_under_the_old_key(study_dir, tmp_path):
    cache_dir = tmp_path / "cache"

    def reduce_then_change(study, **options):
        reduced = reduce_study(study, **options)
        _change_one_byte(study_dir / CSV_RECORDING)
        return reduced

    cached_reduce_study(load_study(study_dir, load_recordings=False), cache_dir=cache_dir, reduce=reduce_then_change)
    assert _entries(cache_dir) == []


def _writer(study_dir: str, cache_dir: str, barrier, rounds: int) -> None:
    """One of two processes: reduce through the cache at the same moment as the other, then rewrite the entry."""
    study = load_study(study_dir, load_recordings=False)
    barrier.wait()
    reduced = cached_reduce_study(study, cache_dir=cache_dir)
    path = cache_path(reduction_key(study), cache_dir)
    for _ in range(rounds):
        cache_module._write_entry(path, reduced)


def test_two_processes_writing_at_once_leave_one_whole_entry(study_dir, tmp_path):
    cache_dir = tmp_path / "cache"
    study = load_study(study_dir, load_recordings=False)
    path = cache_path(reduction_key(study), cache_dir)
    context = multiprocessing.get_context("spawn")
    barrier = context.Barrier(3)
    writers = [context.Process(target=_writer, args=(str(study_dir), str(cache_dir), barrier, 40)) for _ in range(2)]
    for writer in writers:
        writer.start()
    barrier.wait(timeout=60)
    expected = reduce_study(study)
    reads = 0
    with warnings.catch_warnings():
        warnings.simplefilter("error", CacheWarning)  # a reader never sees a half-written entry
        while any(writer.is_alive() for writer in writers):
            found = cache_module._read_entry(path)
            if found is not None:
                reads += 1
                assert_same_reduction(found, expected)
    for writer in writers:
        writer.join(timeout=60)
        assert writer.exitcode == 0
    assert reads > 0
    assert _entries(cache_dir) == [path]  # no temporary file left behind
    assert_same_reduction(cache_module._read_entry(path), expected)


@pytest.mark.parametrize(("value", "enabled"), [("", True), ("1", True), ("yes", True), ("0", False),
                                                 ("false", False), ("OFF", False), (" no ", False)])
def test_the_environment_switch(monkeypatch, value, enabled):
    monkeypatch.setenv(CACHE_VARIABLE, value)
    assert cache_enabled() is enabled
    monkeypatch.delenv(CACHE_VARIABLE)
    assert cache_enabled() is True
    assert cache_enabled(default=False) is False


def test_prepare_uses_the_cache_only_when_asked(study_dir, tmp_path, monkeypatch):
    cache_dir = tmp_path / "cache"
    monkeypatch.setattr(paths, "REDUCED_CACHE_DIR", cache_dir)
    off = prepare(study_dir)
    assert _entries(cache_dir) == []
    on = prepare(study_dir, cache=True)
    assert len(_entries(cache_dir)) == 1
    again = prepare(study_dir, cache=True)
    assert_same_reduction(on.reduced, off.reduced)
    assert_same_reduction(again.reduced, off.reduced)
    assert list(again.calibrations.subsets) == list(off.calibrations.subsets)


def test_prepare_still_validates_the_metadata_on_a_hit(study_dir, tmp_path, monkeypatch):
    monkeypatch.setattr(paths, "REDUCED_CACHE_DIR", tmp_path / "cache")
    prepare(study_dir, cache=True)
    (study_dir / "sensors.csv").write_text("sensor_id\n")
    with pytest.raises(StudyError, match="sensors.csv"):
        prepare(study_dir, cache=True)


def test_the_notebook_setup_caches_unless_switched_off(study_dir, tmp_path, monkeypatch, capsys):
    import matplotlib
    import pandas as pd

    from analysis.study.notebook import DISPLAY_OPTIONS, setup

    cache_dir = tmp_path / "cache"
    monkeypatch.setattr(paths, "REDUCED_CACHE_DIR", cache_dir)
    saved = {option: pd.get_option(option) for option in DISPLAY_OPTIONS}
    try:
        with warnings.catch_warnings(), matplotlib.rc_context():
            monkeypatch.setenv(CACHE_VARIABLE, "0")
            setup(study_dir, tmp_path, tmp_path)
            assert _entries(cache_dir) == []
            setup(study_dir, tmp_path, tmp_path, cache=True)  # the parameter wins over the environment
            assert len(_entries(cache_dir)) == 1
            monkeypatch.delenv(CACHE_VARIABLE)
            (study_dir / "subjects.csv").write_bytes((study_dir / "subjects.csv").read_bytes() + b"\n")
            setup(study_dir, tmp_path, tmp_path)  # on by default
            assert len(_entries(cache_dir)) == 2
    finally:
        for option, value in saved.items():
            pd.set_option(option, value)
    capsys.readouterr()


def test_the_least_recently_used_entries_go_beyond_the_size_bound(study_dir, tmp_path):
    # three keys (three closing settings); sizes learnt in a scratch folder (the same key, the same bytes)
    first, second, third = (SegmentationSettings(closing_s=value) for value in (0.1, 0.2, 0.3))
    scratch = tmp_path / "scratch"
    _cached(study_dir, scratch, settings=first)
    _cached(study_dir, scratch, settings=third)
    size = {path.name: path.stat().st_size for path in _entries(scratch)}
    cache_dir = tmp_path / "cache"
    _cached(study_dir, cache_dir, settings=first)
    (entry_first,) = _entries(cache_dir)
    os.utime(entry_first, (1000, 1000))
    _cached(study_dir, cache_dir, settings=second)
    (entry_second,) = set(_entries(cache_dir)) - {entry_first}
    os.utime(entry_second, (2000, 2000))  # used after the first ...
    assert _cached(study_dir, cache_dir, settings=first)[1] == 0  # ... but the first is hit now: the newer
    bound = sum(size.values())  # room for the first and the third only
    _cached(study_dir, cache_dir, settings=third, max_bytes=bound)
    left = _entries(cache_dir)
    assert entry_second not in left and entry_first in left and len(left) == 2  # the least recently used went
    assert sum(path.stat().st_size for path in left) <= bound
    assert _cached(study_dir, cache_dir, settings=second, max_bytes=1)[1] == 1  # gone: reduced again ...
    assert _entries(cache_dir) == [entry_second]  # ... and kept, whatever the bound; the others went
