"""Tests of the study layout loader :mod:`analysis.layout` on the hand-made example study.

Every error case copies ``tests/data/example_study`` into ``tmp_path``, corrupts one
thing and checks that :class:`StudyError` names the file and the column or sensor.
"""

from __future__ import annotations

import hashlib
import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis.errors import InputError
from analysis.frames import GYR_UNIT_TO_RAD_S, STANDARD_GRAVITY_M_S2
from analysis.layout import (
    MAX_GYR_SATURATED_FRACTION,
    MAX_SATURATED_FRACTION,
    Recording,
    Study,
    StudyError,
    load_study,
    read_recording,
)

EXAMPLE = Path(__file__).resolve().parent / "data" / "example_study"
T0 = "recordings/S1_T0_r1.csv"
T1_PARQUET = "recordings/S1_T1_r1.parquet"
T1_CSV = "recordings/S1_T1_r2.csv"
KEYS = [("S1", "T0", 1), ("S1", "T1", 1), ("S1", "T1", 2)]


# --------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------


def read_raw(path: Path) -> pd.DataFrame:
    return pd.read_parquet(path) if path.suffix == ".parquet" else pd.read_csv(path)


def write_raw(path: Path, frame: pd.DataFrame) -> None:
    if path.suffix == ".parquet":
        frame.to_parquet(path, index=False)
    else:
        frame.to_csv(path, index=False)


def edit_recording(relative: str, edit: Callable[[pd.DataFrame], pd.DataFrame | None]):
    """A corruption that edits one recording file (keeping its format)."""

    def corrupt(root: Path) -> None:
        path = root / relative
        frame = read_raw(path)
        result = edit(frame)
        write_raw(path, frame if result is None else result)

    return corrupt


def edit_table(name: str, edit: Callable[[pd.DataFrame], pd.DataFrame | None]):
    """A corruption that edits one metadata table (all values as strings)."""

    def corrupt(root: Path) -> None:
        path = root / name
        frame = pd.read_csv(path, dtype=str, keep_default_na=False)
        result = edit(frame)
        (frame if result is None else result).to_csv(path, index=False)

    return corrupt


def set_cell(name: str, row: int, column: str, value: str):
    def edit(frame: pd.DataFrame) -> None:
        frame.loc[row, column] = value

    return edit_table(name, edit)


def set_values(relative: str, column: str, rows: slice | list[int], value: float):
    def edit(frame: pd.DataFrame) -> None:
        frame.loc[frame.index[rows], column] = value

    return edit_recording(relative, edit)


def write_bytes(relative: str, data: bytes):
    def corrupt(root: Path) -> None:
        (root / relative).write_bytes(data)

    return corrupt


def rename_recording(old: str, new: str):
    def corrupt(root: Path) -> None:
        (root / old).rename(root / new)
        set_cell("recordings.csv", KEYS.index(("S1", "T0", 1)), "file", new)(root)

    return corrupt


def snapshot(root: Path) -> dict[str, tuple[str, int]]:
    return {
        str(p.relative_to(root)): (hashlib.sha256(p.read_bytes()).hexdigest(), p.stat().st_mtime_ns)
        for p in sorted(root.rglob("*"))
        if p.is_file()
    }


def non_numeric(frame: pd.DataFrame) -> None:
    column = frame["chest_b.acc_y"].astype(object)
    column.iloc[5] = "abc"
    frame["chest_b.acc_y"] = column


def swap_times(frame: pd.DataFrame) -> None:
    time = frame["time_s"].to_numpy().copy()
    time[[10, 11]] = time[[11, 10]]
    frame["time_s"] = time


# --------------------------------------------------------------------------------------
# the example study loads
# --------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def study() -> Study:
    return load_study(EXAMPLE)


def test_example_study_loads(study: Study) -> None:
    assert study.name == "example_study"
    assert study.sensor_ids == ("chest_b", "shank_l")
    assert study.recording_keys == KEYS
    assert set(study.loaded_recordings) == set(KEYS)
    assert list(study.subjects["subject_id"]) == ["S1"]
    assert study.sensors["acc_range_g"].dtype == np.float64
    assert study.recordings["repetition"].dtype == np.int64
    assert list(study.sensors["right_axis"]) == ["+y", "-z"]
    np.testing.assert_array_equal(study.right_axis_vector("chest_b"), [0.0, 1.0, 0.0])
    np.testing.assert_array_equal(study.right_axis_vector("shank_l"), [0.0, 0.0, -1.0])
    with pytest.raises(StudyError, match=r"sensors\.csv: unknown sensor 'knee'"):
        study.right_axis_vector("knee")


@pytest.mark.parametrize("key", KEYS)
def test_recordings_shape_and_time(study: Study, key: tuple[str, str, int]) -> None:
    recording = study.load_recording(*key)
    assert isinstance(recording, Recording)
    assert recording.key == key
    assert recording.n_samples == 101
    assert recording.duration_s == pytest.approx(2.0)
    assert recording.sampling_rate_hz == 50.0
    assert recording.file == EXAMPLE / study.recordings.loc[KEYS.index(key), "file"]
    for sensor_id in study.sensor_ids:
        for data in (recording.acc[sensor_id], recording.gyr[sensor_id]):
            assert data.shape == (101, 3) and data.dtype == np.float64
            assert not data.flags.writeable
        norm = np.linalg.norm(recording.acc[sensor_id], axis=1)
        assert np.median(norm) == pytest.approx(STANDARD_GRAVITY_M_S2, abs=0.05)
    assert not recording.saturation["flagged"].any()


@pytest.mark.parametrize("key", KEYS)
def test_units_converted_against_raw_file(study: Study, key: tuple[str, str, int]) -> None:
    recording = study.load_recording(*key)
    raw = read_raw(recording.file)
    np.testing.assert_array_equal(recording.time_s, raw["time_s"].to_numpy())
    acc = lambda s: raw[[f"{s}.acc_{a}" for a in "xyz"]].to_numpy()  # noqa: E731
    gyr = lambda s: raw[[f"{s}.gyr_{a}" for a in "xyz"]].to_numpy()  # noqa: E731
    # chest_b is declared m/s^2 and rad/s: unchanged.
    np.testing.assert_array_equal(recording.acc["chest_b"], acc("chest_b"))
    np.testing.assert_array_equal(recording.gyr["chest_b"], gyr("chest_b"))
    # shank_l is declared g and deg/s: converted.
    np.testing.assert_allclose(
        recording.acc["shank_l"], acc("shank_l") * 9.80665, rtol=1e-12, atol=0
    )
    np.testing.assert_allclose(
        recording.gyr["shank_l"], gyr("shank_l") * np.pi / 180.0, rtol=1e-12, atol=0
    )
    assert GYR_UNIT_TO_RAD_S["deg/s"] == pytest.approx(np.pi / 180.0)
    assert np.median(np.linalg.norm(acc("shank_l"), axis=1)) == pytest.approx(1.0, abs=0.01)


def test_cached_recordings_cannot_be_corrupted(study: Study) -> None:
    first = study.load_recording("S1", "T1", 1)
    with pytest.raises(ValueError):
        first.acc["chest_b"][0, 0] = 0.0
    with pytest.raises(ValueError):
        first.time_s[0] = 1.0
    first.acc.clear()
    first.saturation.loc[0, "flagged"] = True
    second = study.load_recording("S1", "T1", 1)
    assert set(second.acc) == {"chest_b", "shank_l"}
    assert not second.saturation["flagged"].any()


def test_sensors_of(study: Study) -> None:
    assert list(study.sensors_of(segment="shank")["sensor_id"]) == ["shank_l"]
    assert list(study.sensors_of(side="none")["sensor_id"]) == ["chest_b"]
    assert list(study.sensors_of(set="lateral", side="Left")["sensor_id"]) == ["shank_l"]
    assert list(study.sensors_of()["sensor_id"]) == ["chest_b", "shank_l"]
    assert study.sensors_of(segment="head").empty


def test_saturation_report(study: Study) -> None:
    report = study.saturation_report()
    assert len(report) == len(KEYS) * 2
    first = study.load_recording(*KEYS[0])
    # the recording's key and file, then the columns of Recording.saturation
    assert list(report.columns) == ["subject_id", "test", "repetition", "file", *first.saturation.columns]
    assert (report.loc[:1, "n_samples"] == len(first.time_s)).all()
    for quantity in ("acc", "gyr"):
        np.testing.assert_array_equal(report[f"{quantity}_saturated_fraction"],
                                      report[f"{quantity}_saturated_samples"] / report["n_samples"])
    assert not report["flagged"].any()


def test_lazy_loading(study_dir: Path, study: Study) -> None:
    lazy = load_study(study_dir, load_recordings=False)
    assert len(lazy.loaded_recordings) == 0
    recording = lazy.load_recording("S1", "T1", 2)
    np.testing.assert_array_equal(
        recording.gyr["shank_l"], study.load_recording("S1", "T1", 2).gyr["shank_l"]
    )
    assert [r.key for r in lazy.iter_recordings()] == KEYS
    with pytest.raises(StudyError, match=r"recordings\.csv: no recording .*'T5'"):
        lazy.load_recording("S1", "T5", 1)


def test_lazy_loading_defers_file_errors(study_dir: Path) -> None:
    set_values(T1_CSV, "shank_l.gyr_x", slice(3, 5), np.nan)(study_dir)
    lazy = load_study(study_dir, load_recordings=False)
    lazy.load_recording("S1", "T0", 1)
    with pytest.raises(StudyError, match=r"S1_T1_r2\.csv.*'shank_l\.gyr_x' has 2 NaN"):
        lazy.load_recording("S1", "T1", 2)


@pytest.mark.parametrize("read_ahead", [0, 1, 2, 5])
def test_load_recordings_reads_ahead_in_order_with_the_same_recordings(study_dir: Path, read_ahead: int) -> None:
    lazy = load_study(study_dir, load_recordings=False)
    keys = KEYS + KEYS[::-1]  # a key twice: read twice
    loaded = list(lazy.load_recordings(keys, read_ahead=read_ahead))
    assert [r.key for r in loaded] == keys
    for key, recording in zip(keys, loaded):
        alone = lazy.load_recording(*key)
        for sensor in alone.sensor_ids:
            np.testing.assert_array_equal(recording.acc[sensor], alone.acc[sensor])
            np.testing.assert_array_equal(recording.gyr[sensor], alone.gyr[sensor])
        pd.testing.assert_frame_equal(recording.faults, alone.faults)


@pytest.mark.parametrize("read_ahead", [0, 2])
def test_load_recordings_raises_a_bad_file_in_its_turn(study_dir: Path, read_ahead: int) -> None:
    set_values(T1_CSV, "shank_l.gyr_x", slice(3, 5), np.nan)(study_dir)
    lazy = load_study(study_dir, load_recordings=False)
    seen = []
    with pytest.raises(StudyError, match=r"S1_T1_r2\.csv.*'shank_l\.gyr_x' has 2 NaN"):
        for recording in lazy.load_recordings([*KEYS, ("S1", "T0", 1)], read_ahead=read_ahead):
            seen.append(recording.key)
    assert seen == KEYS[:2]  # the ones before it, then the error
    with pytest.raises(StudyError, match=r"no recording .*'T5'"):
        list(lazy.load_recordings([("S1", "T0", 1), ("S1", "T5", 1)], read_ahead=read_ahead))
    with pytest.raises(InputError, match="read_ahead"):
        next(lazy.load_recordings(KEYS, read_ahead=-1))


def test_load_recordings_holds_at_most_read_ahead_more(study_dir: Path, monkeypatch) -> None:
    import threading

    lazy = load_study(study_dir, load_recordings=False)
    started, lock = [], threading.Lock()
    original = Study._load_recording

    def counted(self, *key, **options):
        with lock:
            started.append(key)
        return original(self, *key, **options)

    monkeypatch.setattr(Study, "_load_recording", counted)
    recordings = lazy.load_recordings(KEYS * 4, read_ahead=2)
    first = next(recordings)
    assert first.key == KEYS[0] and len(started) <= 3  # the one yielded and two ahead
    recordings.close()  # an early stop: nothing more is started
    count = len(started)
    assert count <= 3 and len(list(recordings)) == 0 and len(started) == count


@pytest.mark.parametrize("read_ahead", [0, 2])
def test_files_read_ahead_are_decoded_without_arrows_own_threads(study_dir: Path, monkeypatch, read_ahead) -> None:
    # recordings read ahead each in a thread: Arrow's pool would put more threads than cores to work; the same
    # recordings either way
    import pyarrow.parquet as pq

    lazy = load_study(study_dir, load_recordings=False)
    parquet_keys = [tuple(row) for row in lazy.recordings[lazy.recordings["file"].str.endswith(".parquet")]
                    [["subject_id", "test", "repetition"]].itertuples(index=False)]
    assert parquet_keys
    expected = [lazy.load_recording(*key) for key in parquet_keys]
    calls, original = [], pq.ParquetFile.read

    def read(self, *args, **options):
        calls.append(options.get("use_threads", True))
        return original(self, *args, **options)

    monkeypatch.setattr(pq.ParquetFile, "read", read)
    loaded = list(lazy.load_recordings(parquet_keys, read_ahead=read_ahead))
    assert calls == [read_ahead == 0] * len(parquet_keys)  # one at a time: Arrow's threads, as load_recording
    for one, other in zip(loaded, expected):
        assert one.key == other.key and all(np.array_equal(one.acc[i], other.acc[i]) for i in one.sensor_ids)
    calls.clear()
    lazy.load_recording(*parquet_keys[0])
    assert calls == [True]


def test_read_recording_standalone(study: Study) -> None:
    recording = read_recording(EXAMPLE / T1_PARQUET, study.sensors, 50)
    assert recording.subject_id is None and recording.n_samples == 101
    minimal = study.sensors[["sensor_id", "acc_unit", "gyr_unit", "acc_range_g", "gyr_range_dps"]]
    read_recording(EXAMPLE / T0, minimal, 50.0, subject_id="S1", test="T0", repetition=1)
    with pytest.raises(StudyError, match=r"S1_T0_r1\.csv.*sampling_rate_hz"):
        read_recording(EXAMPLE / T0, minimal, -50.0)
    with pytest.raises(StudyError, match=r"sensors table.*'gyr_unit'"):
        read_recording(EXAMPLE / T0, minimal.drop(columns="gyr_unit"), 50.0)


def test_loading_never_modifies_files(study_dir: Path) -> None:
    before = snapshot(study_dir)
    study = load_study(study_dir)
    study.saturation_report()
    lazy = load_study(study_dir, load_recordings=False)
    list(lazy.iter_recordings())
    assert snapshot(study_dir) == before


# --------------------------------------------------------------------------------------
# saturation
# --------------------------------------------------------------------------------------

FOUR_G = 4 * STANDARD_GRAVITY_M_S2  # chest_b full scale in m/s^2


def test_saturation_below_fraction_is_flagged(study_dir: Path) -> None:
    set_values(T0, "chest_b.acc_x", [30], FOUR_G)(study_dir)
    set_values(T1_PARQUET, "shank_l.gyr_z", [7], -399.0)(study_dir)  # >= 0.995 x 400 deg/s
    study = load_study(study_dir)
    table = study.load_recording("S1", "T0", 1).saturation.set_index("sensor_id")
    assert table.loc["chest_b", "acc_saturated_samples"] == 1
    assert table.loc["chest_b", "gyr_saturated_samples"] == 0
    assert table.loc["chest_b", "acc_saturated_fraction"] == pytest.approx(1 / 101)
    assert 1 / 101 < MAX_SATURATED_FRACTION
    assert table.loc["chest_b", "flagged"] and not table.loc["shank_l", "flagged"]
    report = study.saturation_report()
    flagged = report.loc[report["flagged"], ["test", "repetition", "sensor_id"]]
    assert flagged.values.tolist() == [["T0", 1, "chest_b"], ["T1", 1, "shank_l"]]


def test_gyro_saturation_of_a_walking_foot_is_flagged_not_refused(study_dir: Path) -> None:
    set_values(T0, "chest_b.gyr_y", slice(0, 20), np.radians(400.0))(study_dir)  # 20 of 101
    table = load_study(study_dir).load_recording("S1", "T0", 1).saturation.set_index("sensor_id")
    assert table.loc["chest_b", "gyr_saturated_fraction"] == pytest.approx(20 / 101)
    assert MAX_SATURATED_FRACTION < 20 / 101 < MAX_GYR_SATURATED_FRACTION
    assert table.loc["chest_b", "flagged"]


# --------------------------------------------------------------------------------------
# every StudyError
# --------------------------------------------------------------------------------------

ERROR_CASES = {
    # recording files
    "missing sensor column": (
        edit_recording(T1_CSV, lambda f: f.drop(columns=["shank_l.gyr_z", "chest_b.acc_x"])),
        r"S1_T1_r2\.csv.*missing columns.*sensor 'chest_b': acc_x; sensor 'shank_l': gyr_z",
    ),
    "missing time column": (
        edit_recording(T0, lambda f: f.drop(columns="time_s")),
        r"S1_T0_r1\.csv.*missing column 'time_s'",
    ),
    "unknown sensor column": (
        edit_recording(T0, lambda f: f.assign(**{"foo.acc_x": 1.0})),
        r"S1_T0_r1\.csv.*'foo\.acc_x' of unknown sensor 'foo'",
    ),
    "unknown column": (
        edit_recording(T1_PARQUET, lambda f: f.assign(temperature=20.0)),
        r"S1_T1_r1\.parquet.*unknown column 'temperature'",
    ),
    "non-numeric column": (
        edit_recording(T0, non_numeric),
        r"S1_T0_r1\.csv.*column 'chest_b\.acc_y' is not numeric.*row 6: 'abc'",  # iloc[5]: the 6th data row
    ),
    "time not increasing": (
        edit_recording(T1_CSV, swap_times),
        r"S1_T1_r2\.csv.*'time_s' is not strictly increasing: row 12 \(time_s=0\.2\)",
    ),
    "wrong sampling rate": (
        set_cell("recordings.csv", 0, "sampling_rate_hz", "100"),
        r"S1_T0_r1\.csv.*'time_s'.*0\.02 s \(50 Hz\).*sampling_rate_hz 100",
    ),
    "NaN gap": (
        set_values(T1_PARQUET, "shank_l.gyr_x", slice(20, 25), np.nan),
        r"S1_T1_r1\.parquet.*'shank_l\.gyr_x' has 5 NaN.*row 21 \(time_s=0\.4\).*5 sample",
    ),
    "infinite value": (
        set_values(T0, "chest_b.gyr_y", [3], np.inf),
        r"S1_T0_r1\.csv.*'chest_b\.gyr_y' has 1 infinite",
    ),
    "acc in g declared m/s^2": (
        set_cell("sensors.csv", 1, "acc_unit", "m/s^2"),
        r"S1_T0_r1\.csv.*sensor 'shank_l'.*acc_unit is 'm/s\^2' but the data looks like g",
    ),
    "acc in m/s^2 declared g": (
        set_cell("sensors.csv", 0, "acc_unit", "g"),
        r"S1_T0_r1\.csv.*sensor 'chest_b'.*acc_unit is 'g' but the data looks like m/s\^2",
    ),
    "acc norm implausible": (
        edit_recording(T0, lambda f: f.assign(**{"chest_b.acc_x": 0.0, "chest_b.acc_z": 0.0})),
        r"S1_T0_r1\.csv.*sensor 'chest_b'.*median accelerometer norm .* outside \[0\.3, 3\] g",
    ),
    "gyro in deg/s declared rad/s": (
        set_cell("sensors.csv", 1, "gyr_unit", "rad/s"),
        r"S1_T1_r1\.parquet.*shank_l\.gyr_z.*gyr_unit is 'rad/s' but the data looks like deg/s",
    ),
    "acc beyond range": (
        set_values(T0, "chest_b.acc_x", [30], 5 * STANDARD_GRAVITY_M_S2),
        r"S1_T0_r1\.csv.*chest_b\.acc_x.*5 g at row 31.*acc_range_g 4.*wrong unit or range",
    ),
    "gyro beyond range": (
        set_values(T1_CSV, "shank_l.gyr_y", [3], 500.0),
        r"S1_T1_r2\.csv.*shank_l\.gyr_y.*500 deg/s.*gyr_range_dps 400",
    ),
    "saturation above fraction": (
        set_values(T0, "chest_b.acc_x", slice(0, 5), FOUR_G),
        r"S1_T0_r1\.csv.*sensor 'chest_b': accelerometer saturated in 5 of 101 .*4\.95%",
    ),
    "gyro saturation above its fraction": (
        set_values(T0, "chest_b.gyr_y", slice(0, 30), np.radians(400.0)),
        r"S1_T0_r1\.csv.*sensor 'chest_b': gyroscope saturated in 30 of 101 .*29\.70% > 25%",
    ),
    "empty file": (
        write_bytes(T0, b""),
        r"S1_T0_r1\.csv.*empty",
    ),
    "header only": (
        edit_recording(T1_CSV, lambda f: f.iloc[:0]),
        r"S1_T1_r2\.csv.*no data rows",
    ),
    "corrupt parquet": (
        write_bytes(T1_PARQUET, b"not a parquet file"),
        r"S1_T1_r1\.parquet.*cannot be read as PARQUET",
    ),
    "missing file": (
        lambda root: (root / T1_CSV).unlink(),
        r"recordings\.csv: row 3.*'file'.*S1_T1_r2\.csv does not exist",
    ),
    "unsupported extension": (
        rename_recording(T0, "recordings/S1_T0_r1.txt"),
        r"recordings\.csv: row 1.*'file'.*S1_T0_r1\.txt.*unsupported extension '\.txt'",
    ),
    # metadata tables
    "bad unit string": (
        set_cell("sensors.csv", 0, "acc_unit", "m/s2"),
        r"sensors\.csv: row 1 \(sensor_id 'chest_b'\), column 'acc_unit': 'm/s2' is not allowed",
    ),
    "bad gyro unit string": (
        set_cell("sensors.csv", 1, "gyr_unit", "dps"),
        r"sensors\.csv: row 2 \(sensor_id 'shank_l'\), column 'gyr_unit': 'dps'",
    ),
    "bad right_axis": (
        set_cell("sensors.csv", 1, "right_axis", "+w"),
        r"sensors\.csv: row 2 \(sensor_id 'shank_l'\), column 'right_axis'.*'\+w'",
    ),
    "bad side": (
        set_cell("sensors.csv", 1, "side", "middle"),
        r"sensors\.csv: row 2 \(sensor_id 'shank_l'\), column 'side': 'middle'",
    ),
    "range not positive": (
        set_cell("sensors.csv", 0, "gyr_range_dps", "-400"),
        r"sensors\.csv: row 1 \(sensor_id 'chest_b'\), column 'gyr_range_dps': '-400'",
    ),
    "range not a number": (
        set_cell("sensors.csv", 1, "acc_range_g", "eight"),
        r"sensors\.csv: row 2 \(sensor_id 'shank_l'\), column 'acc_range_g': 'eight' is not a number",
    ),
    "duplicate sensor id": (
        set_cell("sensors.csv", 1, "sensor_id", "chest_b"),
        r"sensors\.csv: rows 1, 2: duplicate sensor_id \(sensor_id 'chest_b'\)",
    ),
    "sensor id with a dot": (
        set_cell("sensors.csv", 1, "sensor_id", "shank.l"),
        r"sensors\.csv: row 2 \(sensor_id 'shank\.l'\), column 'sensor_id'",
    ),
    "missing metadata column": (
        edit_table("sensors.csv", lambda f: f.drop(columns="right_axis")),
        r"sensors\.csv: missing required column\(s\) 'right_axis'",
    ),
    "missing metadata file": (
        lambda root: (root / "subjects.csv").unlink(),
        r"subjects\.csv: file not found",
    ),
    "duplicate subject": (
        edit_table("subjects.csv", lambda f: pd.concat([f, f])),
        r"subjects\.csv: rows 1, 2: duplicate subject_id \(subject_id 'S1'\)",
    ),
    "negative height": (
        set_cell("subjects.csv", 0, "height_cm", "-172"),
        r"subjects\.csv: row 1 \(subject_id 'S1'\), column 'height_cm'",
    ),
    "unknown subject": (
        set_cell("recordings.csv", 2, "subject_id", "S9"),
        r"recordings\.csv: row 3 \(subject_id 'S9'\), column 'subject_id': unknown subject 'S9'",
    ),
    "duplicate recording key": (
        set_cell("recordings.csv", 2, "repetition", "1"),
        r"recordings\.csv: rows 2, 3: duplicate subject_id/test/repetition .*test 'T1'",
    ),
    "repetition not positive": (
        set_cell("recordings.csv", 0, "repetition", "0"),
        r"recordings\.csv: row 1, column 'repetition': 0 is not a positive integer",
    ),
    "repetition not integer": (
        set_cell("recordings.csv", 0, "repetition", "1.5"),
        r"recordings\.csv: row 1, column 'repetition': '1\.5' is not a positive integer",
    ),
    "stuck accelerometer while the gyroscope turns": (
        edit_recording(T1_CSV, lambda f: f.assign(**dict(zip(("shank_l.acc_x", "shank_l.acc_y", "shank_l.acc_z"),
                                                             (0.01, -1.0, 0.03))))),
        r"S1_T1_r2\.csv.*sensor 'shank_l'.*accelerometer stuck: every one of the \d+ samples is \(0\.01, -1, 0\.03\)"
        r" while the gyroscope turns",
    ),
    "sampling rate not positive": (
        set_cell("recordings.csv", 1, "sampling_rate_hz", "0"),
        r"recordings\.csv: row 2, column 'sampling_rate_hz': '0'",
    ),
}


@pytest.mark.parametrize("corrupt, message", ERROR_CASES.values(), ids=ERROR_CASES.keys())
def test_study_errors(study_dir: Path, corrupt: Callable[[Path], None], message: str) -> None:
    corrupt(study_dir)
    with pytest.raises(StudyError, match=message):
        load_study(study_dir)


def test_a_constant_accelerometer_at_rest_is_not_stuck(study_dir: Path) -> None:
    """A noise-free sensor at rest reads one value legitimately (no rotation to contradict it)."""
    edit_recording(T0, lambda f: f.assign(**{f"shank_l.acc_{a}": v for a, v in zip("xyz", (0.01, -1.0, 0.03))},
                                          **{f"shank_l.gyr_{a}": 0.0 for a in "xyz"}))(study_dir)
    recording = load_study(study_dir).load_recording("S1", "T0", 1)
    assert np.ptp(np.asarray(recording.acc["shank_l"]), axis=0).max() == 0.0


def test_study_error_is_value_error() -> None:
    assert issubclass(StudyError, ValueError)
    with pytest.raises(StudyError, match="does not exist"):
        load_study(EXAMPLE / "no_such_study")


def test_read_recording_unsupported_extension(study_dir: Path, study: Study) -> None:
    path = study_dir / "recordings" / "S1_T0_r1.txt"
    shutil.copy(study_dir / T0, path)
    with pytest.raises(StudyError, match=r"S1_T0_r1\.txt.*unsupported extension '\.txt'"):
        read_recording(path, study.sensors, 50.0)


@pytest.mark.parametrize("start, length", [(0, 1), (50, 3), (98, 3)])
def test_nan_gap_report(study_dir: Path, start: int, length: int) -> None:
    """Count all NaNs of a column; describe its first gap (start row, time, length)."""
    set_values(T0, "shank_l.acc_z", slice(start, start + length), np.nan)(study_dir)
    set_values(T0, "shank_l.gyr_y", [60, 61], np.nan)(study_dir)
    with pytest.raises(
        StudyError,
        match=rf"S1_T0_r1\.csv.*'shank_l\.acc_z' has {length} NaN value\(s\), first gap "
        rf"starts at row {start + 1} \(time_s={start / 50:g}\) and lasts {length} sample"
        r".*'shank_l\.gyr_y' has 2 NaN value\(s\), first gap starts at row 61",
    ):
        load_study(study_dir)


def test_output_study_folder_replaces_only_studies(tmp_path):
    from analysis.errors import InputError
    from analysis.layout import output_study_folder

    assert output_study_folder(tmp_path / "new", replace=False) == (tmp_path / "new").resolve()
    study = tmp_path / "study"
    study.mkdir()
    (study / "recordings.csv").write_text("subject_id\n")
    with pytest.raises(StudyError, match="exists \\(pass replace=True to replace it\\)"):
        output_study_folder(study, replace=False)
    assert output_study_folder(study, replace=True) == study.resolve()
    (tmp_path / "empty").mkdir()
    assert output_study_folder(tmp_path / "empty", replace=True) == (tmp_path / "empty").resolve()
    other = tmp_path / "photos"
    other.mkdir()
    (other / "a.jpg").write_text("x")
    with pytest.raises(InputError, match="x: .*photos exists and is not a study folder"):
        output_study_folder(other, replace=True, flag="--force", error=InputError, prefix="x: ")


def test_a_study_restricted_to_some_subjects():
    from analysis.layout import load_study

    study = load_study(EXAMPLE)
    subjects = list(study.subjects["subject_id"])
    one = study.of_subjects(subjects[:1])
    assert list(one.subjects["subject_id"]) == subjects[:1]
    assert set(one.recordings["subject_id"]) == set(subjects[:1])
    assert len(one.recordings) == (study.recordings["subject_id"] == subjects[0]).sum()
    assert all(key[0] == subjects[0] for key in one.loaded_recordings)
    assert one.sensors is study.sensors and one.root == study.root
    assert len(study.recordings) > len(one.recordings) or len(subjects) == 1  # the original is unchanged
    assert study.of_subjects(["nobody"]).recordings.empty


def test_a_large_tables_arrow_memory_is_released_after_conversion(study_dir: Path, monkeypatch) -> None:
    # a table at least RELEASE_ARROW_MEMORY_BYTES large has Arrow's freed pages returned; the recording is the same
    import pyarrow as pa

    from analysis import layout

    lazy = load_study(study_dir, load_recordings=False)
    key = lazy.recording_keys[1]
    expected = lazy.load_recording(*key)
    released = []

    class Pool:
        def release_unused(self):
            released.append(True)

    monkeypatch.setattr(pa, "default_memory_pool", lambda: Pool())
    lazy.load_recording(*key)
    assert released == []  # a small table: Arrow keeps its pages for the next one
    monkeypatch.setattr(layout, "RELEASE_ARROW_MEMORY_BYTES", 0)
    again = lazy.load_recording(*key)
    assert released == [True]
    assert all(np.array_equal(again.acc[i], expected.acc[i]) and np.array_equal(again.gyr[i], expected.gyr[i])
               for i in expected.sensor_ids)
