"""Issue 13: validated loading near the file read gives, to the bit, what the per-sensor rules give.

The loader validates the sensors once per study, looks recordings up by key and runs the signal
checks on one array per recording; these tests hold it to the reference: :func:`read_recording`
standalone, and :func:`analysis.faults.sensor_checks` applied sensor by sensor to the file's raw
values (the rule written once), on the example study and a small simulated one.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from analysis import faults
from analysis.errors import StudyError
from analysis.frames import ACC_UNIT_TO_M_S2, GYR_UNIT_TO_RAD_S
from analysis.layout import CHANNELS, TIME_COLUMN, check_study, load_study, read_recording
from analysis.simulate.cohort import SimulationOptions, generate_study

EXAMPLE = Path(__file__).resolve().parent / "data" / "example_study"


@pytest.fixture(scope="module")
def small(tmp_path_factory) -> Path:
    return generate_study(tmp_path_factory.mktemp("speed") / "small",
                          SimulationOptions(n_subjects=1, repetitions=2, tests=("T1", "T4")))


def _same_array(a: np.ndarray, b: np.ndarray) -> bool:
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def _raw_values(path: Path) -> pd.DataFrame:
    return pd.read_csv(path) if path.suffix == ".csv" else pq.read_table(path).to_pandas()


def _reference_checks(path: Path, sensors: pd.DataFrame, rate: float) -> tuple[list, list]:
    """The saturation counts and fault rows of :func:`faults.sensor_checks`, sensor by sensor."""
    raw = _raw_values(path)
    time_s = raw[TIME_COLUMN].to_numpy(dtype=np.float64)
    gaps = faults.time_gaps(time_s, rate)
    saturation, rows = [], []
    for sensor in sensors.itertuples(index=False):  # the reference: one sensor at a time
        # row-major, as read: the order of the sums in the checks follows the memory layout
        acc_raw = np.ascontiguousarray(raw[[f"{sensor.sensor_id}.{c}" for c in CHANNELS[:3]]], dtype=np.float64)
        gyr_raw = np.ascontiguousarray(raw[[f"{sensor.sensor_id}.{c}" for c in CHANNELS[3:]]], dtype=np.float64)
        found = faults.sensor_checks(
            sensor.sensor_id, acc_unit=sensor.acc_unit, gyr_unit=sensor.gyr_unit, acc_range_g=sensor.acc_range_g,
            gyr_range_dps=sensor.gyr_range_dps, acc_raw=acc_raw, gyr_raw=gyr_raw,
            acc_m_s2=acc_raw * ACC_UNIT_TO_M_S2[sensor.acc_unit],
            gyr_rad_s=gyr_raw * GYR_UNIT_TO_RAD_S[sensor.gyr_unit], time_s=time_s, sampling_rate_hz=rate, gaps=gaps)
        assert not found.problems
        saturation.append((found.acc_saturated, found.gyr_saturated))
        rows.append(found.faults)
    return saturation, rows


@pytest.mark.parametrize("which", ["example", "small"])
def test_study_loading_is_read_recording_to_the_bit(which: str, small: Path) -> None:
    root = EXAMPLE if which == "example" else small
    study = load_study(root, load_recordings=False)
    for row in study.recordings.itertuples(index=False):  # per recording
        loaded = study.load_recording(row.subject_id, row.test, row.repetition)
        alone = read_recording(root / row.file, study.sensors, row.sampling_rate_hz, subject_id=row.subject_id,
                               test=row.test, repetition=row.repetition)
        assert loaded.key == alone.key == (row.subject_id, row.test, row.repetition)
        assert _same_array(loaded.time_s, alone.time_s)
        assert loaded.sensor_ids == alone.sensor_ids == study.sensor_ids
        for sensor_id in study.sensor_ids:
            assert _same_array(loaded.acc[sensor_id], alone.acc[sensor_id])
            assert _same_array(loaded.gyr[sensor_id], alone.gyr[sensor_id])
            assert not loaded.acc[sensor_id].flags.writeable and loaded.acc[sensor_id].flags.c_contiguous
        pd.testing.assert_frame_equal(loaded.saturation, alone.saturation, check_exact=True)
        pd.testing.assert_frame_equal(loaded.faults, alone.faults, check_exact=True)
        saturation, rows = _reference_checks(root / row.file, study.sensors, float(row.sampling_rate_hz))
        assert [tuple(r) for r in loaded.saturation[["acc_saturated_samples", "gyr_saturated_samples"]]
                .itertuples(index=False)] == saturation
        pd.testing.assert_frame_equal(loaded.faults, pd.DataFrame(rows, columns=list(faults.FAULT_COLUMNS)),
                                      check_exact=True)


def test_recordings_found_by_key_as_the_table_compares_them() -> None:
    study = load_study(EXAMPLE, load_recordings=False)
    subject, test, repetition = study.recording_keys[0]
    expected = study.load_recording(subject, test, repetition)
    for spelled in (float(repetition), np.int64(repetition), True if repetition == 1 else repetition):
        assert _same_array(study.load_recording(subject, test, spelled).time_s, expected.time_s)
    for wrong in (str(repetition), repetition + 1000):
        with pytest.raises(StudyError, match=r"recordings\.csv: no recording with subject_id"):
            study.load_recording(subject, test, wrong)


def test_a_bad_sensors_table_is_refused_on_every_read(tmp_path: Path) -> None:
    study = load_study(EXAMPLE, load_recordings=False)
    sensors = study.sensors.copy()
    sensors.loc[0, "acc_unit"] = "furlong"
    row = study.recordings.iloc[0]
    for _ in range(2):  # the table's problems are kept, raised again each time
        with pytest.raises(StudyError, match=r"^sensors table: row 1 \(sensor_id .*'acc_unit': 'furlong'"):
            read_recording(EXAMPLE / row["file"], sensors, row["sampling_rate_hz"])


def test_check_study_reads_with_the_sensors_validated_once(tmp_path: Path) -> None:
    root = tmp_path / "example"
    shutil.copytree(EXAMPLE, root)
    checked = check_study(root)
    assert checked.ok and checked.recordings_checked == len(load_study(root, load_recordings=False).recordings)


def _rows(count: int, gyr_unit: str = "rad/s") -> list:
    from collections import namedtuple

    Row = namedtuple("Row", "sensor_id acc_unit gyr_unit acc_range_g gyr_range_dps")
    return [Row(f"s{k}", "m/s^2", gyr_unit, 8.0, 400.0) for k in range(count)]


def test_recording_checks_are_sensor_checks_per_sensor_with_faults_in_some_sensors() -> None:
    """Clipping in sensor 1, a flat line in sensor 2, a stuck accelerometer in sensor 3: same as one at a time."""
    rng = np.random.default_rng(13)
    n, rate = 1200, 100.0
    time_s = np.arange(n) / rate
    angle = 1.2 * np.sin(2 * np.pi * 0.4 * time_s)  # a swing about x (up to 3 rad/s), with still ends
    angle[:300] = angle[300]
    angle[900:] = angle[900]
    rate_x = np.gradient(angle, 1 / rate)
    acc = np.column_stack([np.zeros(n), -9.81 * np.sin(angle), -9.81 * np.cos(angle)])  # +z down, at rest -g on z
    gyr = np.column_stack([rate_x, np.zeros(n), np.zeros(n)])
    sensors = 4
    acc_raw = np.repeat(acc[:, None, :], sensors, axis=1) + rng.normal(0, 0.01, (n, sensors, 3))
    gyr_raw = np.repeat(gyr[:, None, :], sensors, axis=1) + rng.normal(0, 0.005, (n, sensors, 3))
    gyr_raw[:, 1, 0] = np.clip(gyr_raw[:, 1, 0], -2.5, 2.5)  # clipped at 143 deg/s, below the declared 400
    acc_raw[400:520, 2, 1] = acc_raw[400, 2, 1]  # a flat line of 120 samples while z moves
    acc_raw[:, 3, :] = acc_raw[0, 3, :]  # stuck while the gyroscope turns
    values = np.concatenate([acc_raw, gyr_raw], axis=2).reshape(n, 6 * sensors)  # as a file stores them
    channels = values.reshape(n, sensors, 6)
    stored_acc, stored_gyr = channels[:, :, :3], channels[:, :, 3:]
    acc_m_s2 = [np.ascontiguousarray(stored_acc[:, k]) for k in range(sensors)]
    gyr_rad_s = [np.ascontiguousarray(stored_gyr[:, k]) for k in range(sensors)]
    gaps = faults.time_gaps(time_s, rate)
    together = faults.recording_checks(_rows(sensors), acc_raw=stored_acc.transpose(1, 0, 2),
                                       gyr_raw=stored_gyr.transpose(1, 0, 2), acc_m_s2=acc_m_s2, gyr_rad_s=gyr_rad_s,
                                       time_s=time_s, sampling_rate_hz=rate, gaps=gaps)  # (S, N, 3) per sensor
    for k, sensor in enumerate(_rows(sensors)):
        alone = faults.sensor_checks(
            sensor.sensor_id, acc_unit=sensor.acc_unit, gyr_unit=sensor.gyr_unit, acc_range_g=sensor.acc_range_g,
            gyr_range_dps=sensor.gyr_range_dps, acc_raw=stored_acc[:, k], gyr_raw=stored_gyr[:, k],
            acc_m_s2=acc_m_s2[k], gyr_rad_s=gyr_rad_s[k], time_s=time_s, sampling_rate_hz=rate, gaps=gaps)
        assert together[k].problems == alone.problems
        assert (together[k].acc_saturated, together[k].gyr_saturated) == (alone.acc_saturated, alone.gyr_saturated)
        assert pd.Series(together[k].faults).equals(pd.Series(alone.faults))
    assert together[0].faults["gyr_unit_verdict"] == "consistent" and not together[0].problems
    assert together[1].faults["gyr_clipped_runs"] > 0  # the faults are found where they are
    assert any("flat-lined" in p and "s2.acc_y" in p for p in together[2].problems)
    assert any("accelerometer stuck" in p for p in together[3].problems)
