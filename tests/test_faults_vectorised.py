"""Issue 13: the signal rules run on all sensors of a recording at once find what they find one sensor at a time.

:func:`analysis.faults.recording_checks` decides every rule for the (S, N, 3) arrays of a
recording and leaves the messages to :func:`analysis.faults.sensor_checks`; these tests corrupt
copies of a simulated recording (every rule, in several sensors at once, and each rule alone) and
hold the flags, the saturation counts, the problems and the loader's error to
:func:`~analysis.faults.sensor_checks` applied to one sensor after the other from the values alone.
"""

from __future__ import annotations

from collections import namedtuple
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from analysis import faults
from analysis.errors import StudyError
from analysis.frames import ACC_UNIT_TO_M_S2, GYR_UNIT_TO_RAD_S, STANDARD_GRAVITY_M_S2
from analysis.layout import CHANNELS, TIME_COLUMN, Recording, read_recording, write_recording
from analysis.simulate.cohort import SimulationOptions, generate_study

Row = namedtuple("Row", "sensor_id acc_unit gyr_unit acc_range_g gyr_range_dps")


@pytest.fixture(scope="module")
def bow(tmp_path_factory) -> tuple[Path, pd.DataFrame, float]:
    """A bow (T1: the unit check judges pairs of still moments) of the simulated cohort: its file, sensors, rate."""
    root = generate_study(tmp_path_factory.mktemp("vectorised") / "study",
                          SimulationOptions(n_subjects=1, repetitions=1, tests=("T1",)))
    recordings = pd.read_csv(root / "recordings.csv")
    row = recordings[recordings["test"] == "T1"].iloc[0]
    return root / row["file"], pd.read_csv(root / "sensors.csv"), float(row["sampling_rate_hz"])


def _columns(path: Path) -> dict[str, np.ndarray]:
    table = pq.read_table(path)
    return {name: table.column(name).to_numpy().copy() for name in table.column_names}


def _sensor_rows(sensors: pd.DataFrame) -> list:
    return [Row(r.sensor_id, r.acc_unit, r.gyr_unit, float(r.acc_range_g), float(r.gyr_range_dps))
            for r in sensors.itertuples(index=False)]


def _stacked(columns: dict, rows: list) -> tuple[np.ndarray, np.ndarray]:
    """(S, N, 3) accelerometers and gyroscopes as stored."""
    acc = np.stack([np.column_stack([columns[f"{r.sensor_id}.{c}"] for c in CHANNELS[:3]]) for r in rows])
    gyr = np.stack([np.column_stack([columns[f"{r.sensor_id}.{c}"] for c in CHANNELS[3:]]) for r in rows])
    return acc, gyr


def _one_at_a_time(columns: dict, rows: list, rate: float) -> tuple[list, faults.TimeGaps]:
    """The reference: :func:`faults.sensor_checks` of each sensor from its own (N, 3) arrays, nothing shared."""
    time_s = columns[TIME_COLUMN]
    gaps = faults.time_gaps(time_s, rate)
    acc, gyr = _stacked(columns, rows)
    found = []
    for k, r in enumerate(rows):  # one sensor at a time
        acc_raw, gyr_raw = np.ascontiguousarray(acc[k]), np.ascontiguousarray(gyr[k])
        with np.errstate(over="ignore", invalid="ignore"):  # its median norms of 1e200 overflow
            found.append(faults.sensor_checks(
                r.sensor_id, acc_unit=r.acc_unit, gyr_unit=r.gyr_unit, acc_range_g=r.acc_range_g,
                gyr_range_dps=r.gyr_range_dps, acc_raw=acc_raw, gyr_raw=gyr_raw,
                acc_m_s2=acc_raw * ACC_UNIT_TO_M_S2[r.acc_unit], gyr_rad_s=gyr_raw * GYR_UNIT_TO_RAD_S[r.gyr_unit],
                time_s=time_s, sampling_rate_hz=rate, gaps=gaps))
    return found, gaps


def _all_at_once(columns: dict, rows: list, rate: float, gaps: faults.TimeGaps) -> list:
    acc, gyr = _stacked(columns, rows)
    factors = np.array([[ACC_UNIT_TO_M_S2[r.acc_unit], GYR_UNIT_TO_RAD_S[r.gyr_unit]] for r in rows])
    return faults.recording_checks(rows, acc_raw=acc, gyr_raw=gyr, acc_m_s2=acc * factors[:, 0, None, None],
                                   gyr_rad_s=gyr * factors[:, 1, None, None], time_s=columns[TIME_COLUMN],
                                   sampling_rate_hz=rate, gaps=gaps)


def _corrupt(columns: dict, sensor: str, fault: str, rows: list) -> list:
    """Corrupt one sensor of the columns in place; returns the sensor rows (a declared unit may change)."""
    n = columns[TIME_COLUMN].size
    acc = [f"{sensor}.{c}" for c in CHANNELS[:3]]
    gyr = [f"{sensor}.{c}" for c in CHANNELS[3:]]
    row = next(r for r in rows if r.sensor_id == sensor)
    if fault == "impossible":
        columns[acc[2]][n // 3] = 1e200
    elif fault == "stuck_acc":
        for name in acc:
            columns[name][:] = columns[name][0]
    elif fault == "stuck_gyr":
        for name in gyr:
            columns[name][:] = columns[name][n // 2]
    elif fault == "flat_line":
        columns[acc[1]][n // 4: n // 4 + 120] = columns[acc[1]][n // 4]
    elif fault == "clipped":  # 40 samples at the gyroscope's extreme, 172 deg/s, below its declared 400 deg/s
        assert np.abs(columns[gyr[1]]).max() < 3.0
        columns[gyr[1]][n // 2: n // 2 + 40] = 3.0
    elif fault == "saturated":
        columns[acc[0]][: n // 20] = row.acc_range_g * STANDARD_GRAVITY_M_S2
    elif fault == "beyond_range":
        columns[acc[2]][n // 2] = 2.0 * row.acc_range_g * STANDARD_GRAVITY_M_S2
    elif fault == "acc_in_g":  # values in g, declared m/s^2
        for name in acc:
            columns[name] /= STANDARD_GRAVITY_M_S2
    elif fault == "gyr_in_deg_s":  # values in deg/s, declared rad/s: the percentile rule
        for name in gyr:
            columns[name] = np.rad2deg(columns[name])
    elif fault == "gyr_unit_judged":  # declared deg/s, values in rad/s: only the tilt between still moments tells
        rows = [r._replace(gyr_unit="deg/s") if r.sensor_id == sensor else r for r in rows]
    else:
        raise AssertionError(fault)
    return rows


FAULTS = ("impossible", "stuck_acc", "stuck_gyr", "flat_line", "clipped", "saturated", "beyond_range", "acc_in_g",
          "gyr_in_deg_s", "gyr_unit_judged")


def _same(together: list, alone: list) -> None:
    assert len(together) == len(alone)
    for one, other in zip(together, alone):
        assert one.problems == other.problems
        assert (one.acc_saturated, one.gyr_saturated) == (other.acc_saturated, other.gyr_saturated)
        assert pd.Series(one.faults).equals(pd.Series(other.faults))


def test_the_clean_recording_gets_the_flags_of_one_sensor_at_a_time(bow) -> None:
    path, sensors, rate = bow
    columns, rows = _columns(path), _sensor_rows(sensors)
    alone, gaps = _one_at_a_time(columns, rows, rate)
    together = _all_at_once(columns, rows, rate, gaps)
    _same(together, alone)
    assert not any(found.problems for found in together)
    verdicts = [found.faults["gyr_unit_verdict"] for found in together]
    assert "consistent" in verdicts and "no verdict" in verdicts  # both branches of the unit check are compared


@pytest.mark.parametrize("fault", FAULTS)
def test_each_rule_alone_finds_what_it_finds_one_sensor_at_a_time(bow, fault: str) -> None:
    path, sensors, rate = bow
    columns, rows = _columns(path), _sensor_rows(sensors)
    judged = [k for k, found in enumerate(_one_at_a_time(columns, rows, rate)[0])
              if found.faults["gyr_unit_verdict"] == "consistent"]
    sensor = rows[judged[0] if fault == "gyr_unit_judged" else 2].sensor_id
    rows = _corrupt(columns, sensor, fault, rows)
    alone, gaps = _one_at_a_time(columns, rows, rate)
    _same(_all_at_once(columns, rows, rate, gaps), alone)
    index = [r.sensor_id for r in rows].index(sensor)
    if fault == "clipped":
        assert alone[index].faults["gyr_clipped_runs"] > 0  # the corruption is found where it is
    else:
        assert alone[index].problems, fault
    assert not any(found.problems for k, found in enumerate(alone) if k != index)


def test_every_rule_in_several_sensors_at_once_and_the_loaders_first_error(bow, tmp_path: Path) -> None:
    path, sensors, rate = bow
    columns, rows = _columns(path), _sensor_rows(sensors)
    judged = [k for k, found in enumerate(_one_at_a_time(columns, rows, rate)[0])
              if found.faults["gyr_unit_verdict"] == "consistent"]
    targets = [k for k in range(len(rows)) if k not in judged[:1]][: len(FAULTS) - 1] + judged[:1]
    assert len(set(targets)) == len(FAULTS)
    for k, fault in zip(targets, FAULTS):
        rows = _corrupt(columns, rows[k].sensor_id, fault, rows)
    alone, gaps = _one_at_a_time(columns, rows, rate)
    _same(_all_at_once(columns, rows, rate, gaps), alone)
    problems = faults.gap_problems(gaps, columns[TIME_COLUMN].size, columns[TIME_COLUMN])
    problems += [problem for found in alone for problem in found.problems]
    # most of them are errors here too (a stuck gyroscope is one only where its sensor tilts; clipping is a flag)
    assert len([found for found in alone if found.problems]) >= len(FAULTS) - 3
    # the loader, from the file: the same error, every sensor's problems in order
    bad = tmp_path / "bad.parquet"
    write_recording(bad, columns)
    table = pd.DataFrame(rows, columns=list(Row._fields)).assign(set="frontal", segment="chest", side="none",
                                                                  right_axis="+y")
    with pytest.raises(StudyError) as raised:
        read_recording(bad, table, rate)
    assert str(raised.value) == f"{bad}: " + "; ".join(problems)


def test_recording_tables_are_built_when_read_and_taken_as_given(bow) -> None:
    path, sensors, rate = bow
    loaded = read_recording(path, sensors, rate)
    assert "_faults" in vars(loaded) and callable(vars(loaded)["_faults"])  # not built yet
    faults_table = loaded.faults
    assert loaded.faults is faults_table and list(faults_table.columns) == list(faults.FAULT_COLUMNS)
    assert len(loaded.saturation) == len(sensors)
    given = Recording(None, None, None, path, rate, loaded.time_s, loaded.acc, loaded.gyr,
                      saturation=loaded.saturation)
    assert given.saturation is loaded.saturation
    assert list(given.faults.columns) == list(faults.FAULT_COLUMNS) and given.faults.empty
    with pytest.raises(AttributeError):
        given.faults = faults_table  # frozen
    copy = loaded._fresh_copy()
    pd.testing.assert_frame_equal(copy.faults, loaded.faults)
    assert copy.faults is not loaded.faults


def test_segment_medians_and_largest_tilts_are_numpys_per_segment():
    """The gyroscope-unit check's figures for all sensors at once: numpy's median and max of each segment."""
    from analysis.faults import _largest_tilts, _segment_medians

    rng = np.random.default_rng(0)
    for trial in range(500):
        lengths = rng.integers(1, 9, size=rng.integers(1, 8))
        bounds = np.concatenate([[0], np.cumsum(lengths)])
        values = rng.normal(size=(3, bounds[-1])) * 10 ** rng.uniform(-3, 3)
        if trial % 5 == 0:
            values = np.round(values, 1)  # ties
        if trial % 50 == 1:
            values[1, bounds[0]] = np.nan  # numpy's NaN rule kept
        expected = [[np.median(row[a:b]) for a, b in zip(bounds[:-1], bounds[1:])] for row in values]
        np.testing.assert_array_equal(_segment_medians(values, bounds), expected)
        sizes = lengths + 1  # each sensor's still moments; its tilts are the lengths between them
        offsets = np.cumsum(sizes) - sizes
        tilt = rng.uniform(0, 90, size=sizes.sum())
        chosen = np.flatnonzero(rng.random(sizes.size) < 0.6)
        expected = [tilt[offsets[i]: offsets[i] + sizes[i] - 1].max() for i in chosen]
        np.testing.assert_array_equal(_largest_tilts(tilt, offsets, sizes, chosen), expected)
