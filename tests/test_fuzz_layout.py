"""Property-based fuzz of the loader (issue 12): one corruption at a time of a small simulated study.

A study of one subject (T0 and one repetition of T1, 18 sensors; the T1 recording rewritten as
CSV so that both formats are met) is written once.  Each example copies it, corrupts one thing
(a field of a metadata table, a row or column of one, one recording file, or one column of a
recording) and then:

* ``load_study`` either loads it, and every recording equals what the corrupted file holds
  (the clean arrays for a corruption that keeps the data, such as a saved pandas index; the
  changed values, in SI units, for one that changes them, such as a scaled column), or it
  raises :class:`StudyError` whose message names the corrupted file (or, for a value of
  ``sensors.csv`` that contradicts the recordings, the column declaring it);
* a corruption that makes the data unusable (NaN, text, a missing or duplicated column, a
  trailing comma, huge values, a truncated file, ...) must be refused;
* ``check_study`` agrees (no problem when ``load_study`` loads; else its first file's problems
  are ``load_study``'s message), and neither changes a byte of the input.

Every action is run on every file it applies to (pytest parameters); hypothesis draws the
column, row, value and size.  Bounded (about 160 examples, 25 s) and deterministic:
``derandomize=True`` (the examples are a function of the test), no example database.
"""

from __future__ import annotations

import hashlib
import shutil
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from analysis.errors import StudyError
from analysis.layout import (
    RECORDINGS_FILE,
    SENSORS_FILE,
    SUBJECTS_FILE,
    check_study,
    load_study,
    write_metadata_table,
    write_recording,
)
from analysis.simulate.cohort import SimulationOptions, generate_study

pytestmark = pytest.mark.slow

TABLES = (SUBJECTS_FILE, SENSORS_FILE, RECORDINGS_FILE)
T0_ROWS = 300  # the quiet stance cut to 3 s: every check still applies, each example stays fast

#: Values written into one metadata cell: each is invalid for some columns and harmless (or
#: equally valid) for others; none is a valid *other* unit, which would change the data.
CELL_VALUES = ("", "   ", "abc", "-1", "0", "1e400", "nan", "1e-300", "+x", "0.5", "T0", "S1", "rad/s",
               "  padded  ", "x" * 300, "1,5", '"quoted"', "1e200", "\u00e9t\u00e9")


@dataclass(frozen=True)
class Clean:
    root: Path
    files: tuple[str, ...]  # recording files, relative, in recordings.csv order
    arrays: dict[str, dict[str, np.ndarray]]  # file -> column -> values as written (SI: every unit is m/s^2, rad/s)


@pytest.fixture(scope="module")
def clean(tmp_path_factory) -> Clean:
    root = generate_study(tmp_path_factory.mktemp("fuzz") / "sim",
                          SimulationOptions(n_subjects=1, repetitions=1, tests=("T1",)))
    sensors = pd.read_csv(root / SENSORS_FILE)
    assert set(sensors["acc_unit"]) == {"m/s^2"} and set(sensors["gyr_unit"]) == {"rad/s"}  # raw == SI
    recordings = pd.read_csv(root / RECORDINGS_FILE)
    t0, t1 = recordings["file"]
    frame = pd.read_parquet(root / t0).iloc[:T0_ROWS]
    write_recording(root / t0, {name: frame[name].to_numpy() for name in frame.columns})
    csv_name = t1.replace(".parquet", ".csv")
    frame = pd.read_parquet(root / t1)
    write_recording(root / csv_name, {name: frame[name].to_numpy() for name in frame.columns})
    (root / t1).unlink()
    recordings.loc[1, "file"] = csv_name
    write_metadata_table(root / RECORDINGS_FILE, recordings)
    files = tuple(recordings["file"])
    arrays = {name: {column: values.to_numpy() for column, values in read_raw(root / name).items()} for name in files}
    load_study(root)  # the clean study loads
    return Clean(root, files, arrays)


def read_raw(path: Path) -> pd.DataFrame:
    return pd.read_parquet(path) if path.suffix == ".parquet" else pd.read_csv(path)


def write_raw(path: Path, frame: pd.DataFrame, **kwargs) -> None:
    if path.suffix == ".parquet":
        frame.to_parquet(path, **{"index": False, **kwargs})
    else:
        frame.to_csv(path, **{"index": False, **kwargs})


def snapshot(root: Path) -> dict[str, str]:
    return {p.relative_to(root).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


# --------------------------------------------------------------------------------------
# corruptions: each edits the copy and says what a correct loader must do with it
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Outcome:
    names: tuple[str, ...]  # a refusal must name one of these (file names, or a declaring column)
    must_refuse: bool = False
    must_load: bool = False  # harmless by the layout's rules (a saved Parquet index, a byte-order mark)
    expected: dict[str, dict[str, np.ndarray]] | None = None  # if loaded: file -> column -> values (None: clean)


Corruption = Callable[[Path, Clean], Outcome]


def table_cell(table: str, row: int, column: int, value: str) -> Corruption:
    def corrupt(root: Path, clean: Clean) -> Outcome:
        frame = pd.read_csv(root / table, dtype=str, keep_default_na=False)
        name = frame.columns[column % len(frame.columns)]
        frame.loc[row % len(frame), name] = value
        frame.to_csv(root / table, index=False)
        return Outcome((table, name))
    return corrupt


def table_rows(table: str, action: str, row: int) -> Corruption:
    def corrupt(root: Path, clean: Clean) -> Outcome:
        frame = pd.read_csv(root / table, dtype=str, keep_default_na=False)
        position = row % len(frame)
        if action == "drop row":
            frame = frame.drop(index=frame.index[position])
        elif action == "duplicate row":
            frame = pd.concat([frame, frame.iloc[[position]]])
        elif action == "drop column":
            frame = frame.drop(columns=frame.columns[position % len(frame.columns)])
        elif action == "rename column":
            frame = frame.rename(columns={frame.columns[position % len(frame.columns)]: "renamed"})
        frame.to_csv(root / table, index=False)
        return Outcome((table,))
    return corrupt


def file_bytes(relative: str | int, action: str, fraction: float) -> Corruption:
    """A whole file: truncated, emptied, garbage, a trailing comma, BOM or CRLF, another format's name."""
    def corrupt(root: Path, clean: Clean) -> Outcome:
        name = clean.files[relative] if isinstance(relative, int) else relative
        path = root / name
        data = path.read_bytes()
        rng = np.random.default_rng(int(fraction * 1e6))
        if action == "truncate":
            path.write_bytes(data[: int(len(data) * fraction)])
            return Outcome((path.name,), must_refuse=path.suffix == ".parquet" or name in TABLES and fraction < 0.05)
        if action == "empty":
            path.write_bytes(b"")
            return Outcome((path.name,), must_refuse=True)
        if action == "garbage":
            path.write_bytes(rng.integers(0, 256, max(1, int(len(data) * fraction)), dtype=np.uint8).tobytes())
            return Outcome((path.name,), must_refuse=True)
        if action == "overwrite bytes":  # a run of bytes in the middle
            start = int(len(data) * fraction)
            chunk = rng.integers(0, 256, 64, dtype=np.uint8).tobytes()
            path.write_bytes(data[:start] + chunk + data[start + len(chunk):])
            return Outcome((path.name,))
        if action in ("trailing comma", "trailing comma on data rows"):
            if path.suffix != ".csv":
                return Outcome((path.name,))
            lines = data.decode().splitlines()
            skip = action == "trailing comma on data rows"
            path.write_text("\n".join(line if skip and n == 0 else line + "," for n, line in enumerate(lines)) + "\n")
            return Outcome((path.name,), must_refuse=True)
        if action == "bom and crlf":
            if path.suffix == ".csv":
                path.write_bytes(b"\xef\xbb\xbf" + data.replace(b"\n", b"\r\n"))
            return Outcome((path.name,), must_load=True)  # harmless: the clean data
        if action == "wrong extension":  # renamed, and recordings.csv updated to the new name
            if name in TABLES:
                return Outcome((path.name,))
            new = path.with_suffix(".txt" if fraction < 0.5 else (".csv" if path.suffix == ".parquet" else ".parquet"))
            path.rename(new)
            frame = pd.read_csv(root / RECORDINGS_FILE, dtype=str, keep_default_na=False)
            frame.loc[frame["file"] == name, "file"] = new.relative_to(root).as_posix()
            frame.to_csv(root / RECORDINGS_FILE, index=False)
            return Outcome((new.name,), must_refuse=True)
        raise AssertionError(action)
    return corrupt


ROW_ACTIONS = ("drop row", "duplicate row", "drop column", "rename column")
FILE_ACTIONS = ("truncate", "empty", "garbage", "overwrite bytes", "trailing comma", "trailing comma on data rows",
                "bom and crlf", "wrong extension")
COLUMN_ACTIONS = ("rename", "drop", "duplicate", "nan", "text", "constant", "scaled", "offset", "lagged", "huge",
                  "saved index")


def recording_column(file: int, column: int, action: str, row: int, factor: float) -> Corruption:
    def corrupt(root: Path, clean: Clean) -> Outcome:
        name = clean.files[file % len(clean.files)]
        path = root / name
        frame = read_raw(path)
        target = frame.columns[column % len(frame.columns)]
        at = row % len(frame)
        refuse = Outcome((path.name,), must_refuse=True)
        if action == "rename":
            write_raw(path, frame.rename(columns={target: target + "_x"}))
            return refuse
        if action == "drop":
            write_raw(path, frame.drop(columns=target))
            return refuse
        if action == "duplicate":
            if path.suffix == ".parquet":
                table = pq.read_table(path)
                pq.write_table(table.append_column(target, table.column(target)), path)
            else:
                text = path.read_text().splitlines()
                position = list(frame.columns).index(target)
                path.write_text("\n".join(f"{line},{line.split(',')[position]}" for line in text) + "\n")
            return refuse
        if action == "saved index":
            if path.suffix == ".parquet":
                write_raw(path, frame.set_axis(frame.index + at), index=True)  # pandas metadata says: the index
                return Outcome((path.name,), must_load=True)  # not data: the clean arrays
            write_raw(path, frame, index=True)  # a CSV index cannot be told from data: refused
            return refuse
        values = frame[target].to_numpy(dtype=float).copy()
        if action in ("nan", "text", "huge"):
            if action == "text":
                column_values = frame[target].astype(str if path.suffix == ".parquet" else object)  # Parquet: one type
                column_values.iloc[at] = "n/a?" if factor < 0.5 else "1.2.3"
                frame[target] = column_values
                write_raw(path, frame)
                return refuse
            values[at] = np.nan if action == "nan" else (1e200 if factor < 0.5 else -1e200)
            frame[target] = values
            write_raw(path, frame)
            return refuse
        if action == "constant":
            values[:] = values[at]
        elif action == "scaled":
            values *= 2.0 ** round(10 * factor - 5)  # a power of two: exact, so the expected values are exact
        elif action == "offset":
            values += round(8 * factor - 4) / 4
        elif action == "lagged":
            values = np.roll(values, 1 + at % 5)
        frame[target] = values
        write_raw(path, frame)
        expected = {n: dict(a) for n, a in clean.arrays.items()}
        expected[name][target] = values  # loaded, it must hold exactly the values written
        return Outcome((path.name,), expected=expected)
    return corrupt


def assert_loaded_as_expected(study, clean: Clean, outcome: Outcome) -> None:
    expected = clean.arrays if outcome.expected is None else outcome.expected
    files = {str(row.file): row for row in study.recordings.itertuples(index=False)}
    assert set(files) <= set(clean.files)
    for name, row in files.items():
        recording = study.load_recording(row.subject_id, row.test, int(row.repetition))
        np.testing.assert_array_equal(recording.time_s, expected[name]["time_s"])
        for sensor_id in recording.sensor_ids:
            for quantity, data in (("acc", recording.acc[sensor_id]), ("gyr", recording.gyr[sensor_id])):
                for axis, values in zip("xyz", data.T):
                    np.testing.assert_array_equal(values, expected[name][f"{sensor_id}.{quantity}_{axis}"])


FUZZ = settings(deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def check_one(clean: Clean, corrupt: Corruption) -> None:
    """Copy, corrupt, load and check; the properties of the module docstring."""
    with tempfile.TemporaryDirectory() as folder:
        root = Path(folder) / "study"
        shutil.copytree(clean.root, root)
        outcome = corrupt(root, clean)
        before = snapshot(root)
        try:
            study = load_study(root)
        except StudyError as error:
            message = str(error)
            assert not outcome.must_load, f"refused a study that must load: {message}"
            assert any(name in message for name in outcome.names), (outcome.names, message)
            result = check_study(root)
            first = [p for p in result.problems if p.file == result.problems[0].file]
            assert message.endswith("; ".join(p.message for p in first)), (message, result.problems)
        else:
            assert not outcome.must_refuse, f"loaded a study that must be refused ({outcome.names})"
            assert_loaded_as_expected(study, clean, outcome)
            result = check_study(root)
            assert result.ok, result.problems
        assert snapshot(root) == before


@pytest.mark.parametrize("file", [0, 1], ids=["parquet", "csv"])
@pytest.mark.parametrize("action", COLUMN_ACTIONS)
@settings(FUZZ, max_examples=3)
@given(column=st.integers(0, 200), row=st.integers(0, 10_000), factor=st.floats(0.0, 1.0))
def test_one_column_of_a_recording(clean, file, action, column, row, factor):
    check_one(clean, recording_column(file, column, action, row, factor))


@pytest.mark.parametrize("action", FILE_ACTIONS)
@settings(FUZZ, max_examples=5)
@given(target=st.sampled_from((0, 1, *TABLES)), fraction=st.floats(0.0, 1.0))
def test_one_whole_file(clean, action, target, fraction):
    check_one(clean, file_bytes(target, action, fraction))


@settings(FUZZ, max_examples=50)
@given(corrupt=st.one_of(
    st.builds(table_cell, st.sampled_from(TABLES), st.integers(0, 40), st.integers(0, 40),
              st.sampled_from(CELL_VALUES)),
    st.builds(table_rows, st.sampled_from(TABLES), st.sampled_from(ROW_ACTIONS), st.integers(0, 40)),
))
def test_one_field_row_or_column_of_a_metadata_table(clean, corrupt):
    check_one(clean, corrupt)
