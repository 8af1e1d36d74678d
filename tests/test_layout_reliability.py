"""Issue 12, the loader: the corrupted copies of the example study that did not get a clear message.

Each case copies ``tests/data/example_study`` into ``tmp_path`` and corrupts one thing the way a
user's tools do (pandas with its index, a spreadsheet export with a trailing comma, ...); each
test failed before the fix (an exception from inside pandas or Arrow, a message blaming the
wrong column, no file named, or a later error deep in the method).
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from analysis.errors import StudyError
from analysis.layout import load_study, min_recording_samples, read_recording
from tests.test_layout import EXAMPLE, T0, T1_CSV, T1_PARQUET


@pytest.fixture(scope="module")
def clean():
    return load_study(EXAMPLE)


def assert_same_recordings(study, clean) -> None:
    assert study.recording_keys == clean.recording_keys
    for key in clean.recording_keys:
        got, want = study.load_recording(*key), clean.load_recording(*key)
        np.testing.assert_array_equal(got.time_s, want.time_s)
        for sensor_id in want.sensor_ids:
            np.testing.assert_array_equal(got.acc[sensor_id], want.acc[sensor_id])
            np.testing.assert_array_equal(got.gyr[sensor_id], want.gyr[sensor_id])


# --------------------------------------------------------------------------------------
# a saved pandas index (was: "ValueError: Length mismatch: Expected axis has 13 elements, new values have 14")
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("save", [
    lambda frame, path: frame.set_axis(frame.index + 1000).to_parquet(path),  # non-default index, index=None
    lambda frame, path: frame.to_parquet(path, index=True),  # a RangeIndex stored as a column
    lambda frame, path: frame.assign(sample=np.arange(len(frame))).set_index("sample").to_parquet(path),
    lambda frame, path: frame.set_index("time_s").to_parquet(path),  # the time itself as the index
], ids=["shifted index", "index=True", "named index", "time_s as index"])
def test_a_saved_pandas_index_of_a_parquet_file_is_not_data(study_dir, clean, save):
    path = study_dir / T1_PARQUET
    save(pd.read_parquet(path), path)
    index = pq.read_schema(path).pandas_metadata["index_columns"]
    assert index and (isinstance(index[0], dict) or index[0] in pq.read_schema(path).names)
    assert_same_recordings(load_study(study_dir), clean)


def test_a_saved_index_of_a_csv_file_is_refused_as_such(study_dir):
    path = study_dir / T0
    pd.read_csv(path).to_csv(path)  # index=True: an unnamed first column 0..N-1
    with pytest.raises(StudyError, match=r"S1_T0_r1\.csv.*: the header's first field is empty: a saved index"):
        load_study(study_dir)


# --------------------------------------------------------------------------------------
# a trailing comma (was: columns shifted by one, "shank_l.gyr_z has 101 NaN values")
# --------------------------------------------------------------------------------------


def add_commas(path: Path, *, header: bool) -> None:
    lines = path.read_text().splitlines()
    path.write_text("\n".join(line + "," if number or header else line for number, line in enumerate(lines)) + "\n")


def test_a_trailing_comma_on_every_data_row_is_named(study_dir):
    add_commas(study_dir / T1_CSV, header=False)
    with pytest.raises(StudyError, match=r"S1_T1_r2\.csv .*: row 1 has 14 fields but the header has 13: a trailing "
                                         r"comma at the end of the line"):
        load_study(study_dir)


def test_a_trailing_comma_on_every_line_is_named(study_dir):
    add_commas(study_dir / T1_CSV, header=True)
    with pytest.raises(StudyError, match=r"S1_T1_r2\.csv .*: the header's last field \(column 14\) is empty: a "
                                         r"trailing comma"):
        load_study(study_dir)


@pytest.mark.parametrize("edit, message", [
    (lambda line: line + ",0.5", r"row 7 has 14 fields but the header has 13: more fields"),
    (lambda line: line.rsplit(",", 2)[0], r"row 7 has 11 fields but the header has 13: fewer fields"),
], ids=["one value too many", "a cut line"])
def test_one_ragged_row_is_named_by_its_row(study_dir, edit, message):
    path = study_dir / T0
    lines = path.read_text().splitlines()
    lines[7] = edit(lines[7])  # line 8 of the file: data row 7
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(StudyError, match=r"S1_T0_r1\.csv .*: " + message):
        load_study(study_dir)


def test_a_trailing_comma_in_a_metadata_table_is_named(study_dir):
    add_commas(study_dir / "recordings.csv", header=False)
    with pytest.raises(StudyError, match=r"recordings\.csv: row 1 has 6 fields but the header has 5: a trailing comma"):
        load_study(study_dir)


# --------------------------------------------------------------------------------------
# a duplicated column (was: a FieldRef schema dump that never says "duplicate")
# --------------------------------------------------------------------------------------


def test_a_duplicated_parquet_column_is_named(study_dir):
    path = study_dir / T1_PARQUET
    table = pq.read_table(path)
    pq.write_table(table.append_column("chest_b.acc_z", table.column("chest_b.acc_z")), path)
    with pytest.raises(StudyError, match=r"S1_T1_r1\.parquet .*: duplicate column\(s\) 'chest_b\.acc_z'"):
        load_study(study_dir)


def test_a_duplicated_csv_column_is_named(study_dir):
    path = study_dir / T0
    lines = path.read_text().splitlines()
    path.write_text("\n".join(f"{line},{line.split(',')[1]}" for line in lines) + "\n")
    with pytest.raises(StudyError, match=r"S1_T0_r1\.csv .*: duplicate column\(s\) 'chest_b\.acc_x'"):
        load_study(study_dir)


# --------------------------------------------------------------------------------------
# too short a recording (was: later "gyr has 5 samples, fewer than the moving-std window", no file named)
# --------------------------------------------------------------------------------------


def test_minimum_length_follows_the_constants_that_consume_it():
    from analysis.method.calibration import MIN_MOTION_SAMPLES, MIN_STATIC_SAMPLES
    from analysis.method.segmentation import DEFAULT_WINDOW_S

    assert (MIN_STATIC_SAMPLES, MIN_MOTION_SAMPLES, DEFAULT_WINDOW_S) == (10, 10, 0.2)  # the numbers below
    assert min_recording_samples(50.0) == 10  # 0.2 s = 10 samples = the calibration's 10
    assert min_recording_samples(100.0) == 20  # the window decides
    assert min_recording_samples(1000.0) == 200
    assert min_recording_samples(10.0) == 10  # the calibration decides
    with pytest.raises(StudyError, match="sampling_rate_hz"):
        min_recording_samples(0.0)


@pytest.mark.parametrize("rate_hz", [10.0, 50.0, 100.0, 333.0])
def test_the_minimum_is_what_the_method_needs(rate_hz):
    """N samples pass the segmentation and the vertical; N - 1 fail one of them (the rule tied to its consumers)."""
    from analysis.errors import CalibrationError
    from analysis.method.calibration import estimate_vertical
    from analysis.method.segmentation import activity_curves

    need = min_recording_samples(rate_hz)
    rng = np.random.default_rng(0)
    acc = np.array([0.0, 0.0, 9.81]) + 0.01 * rng.standard_normal((need, 3))
    gyr = 0.1 * rng.standard_normal((need, 3))
    activity_curves(gyr, rate_hz)
    estimate_vertical(acc)
    failures = 0
    for call in (lambda: activity_curves(gyr[:-1], rate_hz), lambda: estimate_vertical(acc[:-1])):
        try:
            call()
        except (ValueError, CalibrationError):
            failures += 1
    assert failures >= 1


def test_a_recording_too_short_for_the_study_is_refused_naming_both_numbers(study_dir):
    path = study_dir / T1_CSV
    pd.read_csv(path).iloc[:5].to_csv(path, index=False)
    with pytest.raises(StudyError, match=r"S1_T1_r2\.csv .*: file has 5 data row\(s\) \(samples\), fewer than the 10 "
                                         r"a recording at 50 Hz needs \(.*0\.2 s moving-std window is 10 samples\)"):
        load_study(study_dir)
    pd.read_csv(EXAMPLE / T1_CSV).iloc[:10].to_csv(path, index=False)  # exactly the minimum: accepted
    assert load_study(study_dir).load_recording("S1", "T1", 2).n_samples == 10


# --------------------------------------------------------------------------------------
# rows counted one way (was: recordings from 0, metadata from 1)
# --------------------------------------------------------------------------------------


def test_recording_and_metadata_messages_count_rows_alike(study_dir):
    """Row N is the N-th data row in both kinds of message: in the file (and a spreadsheet) it is line N + 1."""
    recording = study_dir / T0
    frame = pd.read_csv(recording)
    column = frame["chest_b.acc_y"].astype(object)
    column.iloc[2] = "abc"  # the third data row
    frame["chest_b.acc_y"] = column
    frame.to_csv(recording, index=False)
    with pytest.raises(StudyError, match=r"S1_T0_r1\.csv .*column 'chest_b\.acc_y' is not numeric.*\(row 3: 'abc'\)"):
        load_study(study_dir)
    assert "abc" in recording.read_text().splitlines()[3]  # line 4 of the file
    shutil.copy(EXAMPLE / T0, recording)
    table = study_dir / "recordings.csv"
    lines = table.read_text().splitlines()
    lines[3] = lines[3].replace(",2,", ",two,")  # the third data row
    table.write_text("\n".join(lines) + "\n")
    with pytest.raises(StudyError, match=r"recordings\.csv: row 3, column 'repetition': 'two' is not a positive"):
        load_study(study_dir)


def test_nan_and_time_rows_count_from_one(study_dir):
    path = study_dir / T1_PARQUET
    frame = pd.read_parquet(path)
    frame.loc[0, "shank_l.acc_y"] = np.nan  # the first data row
    frame.to_parquet(path, index=False)
    with pytest.raises(StudyError, match=r"'shank_l\.acc_y' has 1 NaN value\(s\), first gap starts at row 1 "
                                         r"\(time_s=0\)"):
        load_study(study_dir)


# --------------------------------------------------------------------------------------
# a folder where a file should be (was: "does not exist")
# --------------------------------------------------------------------------------------


def test_a_folder_named_as_a_recording_is_called_a_folder(study_dir, clean):
    (study_dir / T1_CSV).unlink()
    (study_dir / T1_CSV).mkdir()
    with pytest.raises(StudyError, match=r"recordings\.csv: row 3, column 'file': recording file .*S1_T1_r2\.csv is "
                                         r"a folder, not a file"):
        load_study(study_dir)
    with pytest.raises(StudyError, match=r"S1_T1_r2\.csv: is a folder, not a recording file"):
        read_recording(study_dir / T1_CSV, clean.sensors, 50.0)


def test_a_folder_named_as_a_metadata_table_is_called_a_folder(study_dir):
    (study_dir / "subjects.csv").unlink()
    (study_dir / "subjects.csv").mkdir()
    with pytest.raises(StudyError, match=r"subjects\.csv: is a folder, not a file"):
        load_study(study_dir)


# --------------------------------------------------------------------------------------
# nothing from inside a reader escapes (was: OverflowError, UnicodeDecodeError paths, ArrowInvalid ...)
# --------------------------------------------------------------------------------------


def write(relative: str, data: bytes):
    return lambda root: (root / relative).write_bytes(data)


def parquet_column(relative: str, column: str, array: pa.Array):
    def corrupt(root: Path) -> None:
        table = pq.read_table(root / relative)
        pq.write_table(table.set_column(table.column_names.index(column), column, array), root / relative)

    return corrupt


def truncate(relative: str, keep: float):
    def corrupt(root: Path) -> None:
        data = (root / relative).read_bytes()
        (root / relative).write_bytes(data[: int(len(data) * keep)])

    return corrupt


N = 101  # rows of every example recording
READER_CASES = {
    "binary garbage csv": (write(T0, bytes(range(256)) * 40), r"S1_T0_r1\.csv .*cannot be read as CSV"),
    "nul bytes csv": (write(T0, b"time_s\x00,a\n\x00\x00\n"), r"S1_T0_r1\.csv"),
    "one huge header line": (write(T0, b"x" * 300_000), r"S1_T0_r1\.csv .*(cannot be read as CSV|unknown column)"),
    "parquet bytes in a .csv": (lambda root: shutil.copy(root / T1_PARQUET, root / T0),
                                r"S1_T0_r1\.csv .*this is a Parquet file \(it starts with PAR1\)"),
    "csv bytes in a .parquet": (lambda root: shutil.copy(root / T0, root / T1_PARQUET),
                                r"S1_T1_r1\.parquet .*cannot be read as PARQUET"),
    "truncated parquet": (truncate(T1_PARQUET, 0.6), r"S1_T1_r1\.parquet .*cannot be read as PARQUET"),
    "truncated csv": (truncate(T0, 0.5), r"S1_T0_r1\.csv .*(fewer fields|not numeric)"),
    "boolean parquet column": (parquet_column(T1_PARQUET, "chest_b.gyr_x", pa.array([True] * N)),
                               r"column 'chest_b\.gyr_x' is not numeric, type bool \(row 1: True\)"),
    "text parquet column": (parquet_column(T1_PARQUET, "chest_b.gyr_x", pa.array(["0.1"] * 3 + ["x"] * (N - 3))),
                            r"column 'chest_b\.gyr_x' is not numeric, type string \(row 4: 'x'\)"),
    "timestamp parquet column": (parquet_column(T1_PARQUET, "time_s", pa.array(np.arange(N).astype("M8[ms]"))),
                                 r"column 'time_s' is not numeric, type timestamp"),
    "empty (null) parquet column": (parquet_column(T1_PARQUET, "chest_b.gyr_x", pa.nulls(N)),
                                    r"'chest_b\.gyr_x' has 101 NaN value\(s\)"),
    "invalid utf-8 in a metadata value": (write("subjects.csv", b"subject_id,age,height_cm,weight_kg\nS\xff1,3,4,5\n"),
                                          r"subjects\.csv: cannot be read as CSV"),
    "repetition beyond int64": (lambda root: (root / "recordings.csv").write_text(
        (root / "recordings.csv").read_text().replace("S1,T1,2,", "S1,T1,123456789012345678901234567890,")),
        r"recordings\.csv: row 3, column 'repetition': .* is not a positive integer \(at most 18 digits\)"),
    "rate beyond float": (lambda root: (root / "recordings.csv").write_text(
        (root / "recordings.csv").read_text().replace(",50\n", ",1e999\n", 1)),
        r"recordings\.csv: row 1, column 'sampling_rate_hz': '1e999' is not a positive finite number"),
    "blank first line": (lambda root: (root / "sensors.csv").write_text("\n" + (root / "sensors.csv").read_text()),
                         r"sensors\.csv: the first line is empty"),
}


@pytest.mark.parametrize("corrupt, message", READER_CASES.values(), ids=READER_CASES.keys())
def test_reader_failures_become_study_errors_naming_the_file(study_dir, corrupt, message):
    corrupt(study_dir)
    with pytest.raises(StudyError, match=message):
        load_study(study_dir)


def test_integer_parquet_columns_are_numbers(study_dir, clean):
    """An int64 column (a counter, a time in whole seconds) is read as the same numbers."""
    path = study_dir / T1_PARQUET
    frame = pd.read_parquet(path)
    frame["chest_b.gyr_x"] = np.arange(len(frame)) % 3 - 1
    frame.to_parquet(path, index=False)
    got = load_study(study_dir).load_recording("S1", "T1", 1).gyr["chest_b"][:, 0]
    np.testing.assert_array_equal(got, (np.arange(len(frame)) % 3 - 1).astype(float))


def test_harmless_csv_variants_load_identically(study_dir, clean):
    """A UTF-8 byte-order mark, Windows line ends, spaces around values: the same numbers."""
    path = study_dir / T0
    text = path.read_text()
    path.write_bytes(b"\xef\xbb\xbf" + text.replace("\n", "\r\n").replace(",", " , ").encode())
    assert_same_recordings(load_study(study_dir), clean)
