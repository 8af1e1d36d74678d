"""Tests of :mod:`analysis.real.opensense` on the OpenSense example and on slices of it.

The real files are read from ``analysis.paths.SHARED_DATASETS`` (never copied into the
repository).  Problem cases copy a few hundred lines of a real file into ``tmp_path``
and break one thing: a dropped packet, a long gap, unequal lengths, a counter
wrap-around, a bad header.  Tests marked ``real_data`` are skipped when it is absent.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from analysis.errors import ReaderError
from analysis.frames import parse_axis
from analysis.real.opensense import (
    OPENSENSE_FOLDER,
    OPENSENSE_SENSORS,
    angular_velocity_from_orientation,
    global_up_in_sensor,
    read_opensense,
)

HEADER_LINES = 6  # Xsens export: 5 '//' lines and the column names
QUIET_S = 2.0  # the first seconds of the recording are (nearly) still
SLICE_IDS = ("00B42279", "00B421ED", "00B421E6")  # pelvis, left tibia, left foot


def unit(vectors: np.ndarray) -> np.ndarray:
    return vectors / np.linalg.norm(vectors, axis=-1, keepdims=True)


def angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.degrees(np.arccos(np.clip(np.sum(unit(a) * unit(b), axis=-1), -1.0, 1.0)))


def xsens_lines(sensor_id: str) -> list[str]:
    """The lines of a real export, line ends (CRLF) kept."""
    (path,) = OPENSENSE_FOLDER.glob(f"MT_*_{sensor_id}.txt")
    with path.open("r", encoding="utf-8", newline="") as handle:
        return handle.readlines()


def write_xsens(folder: Path, sensor_id: str, lines: list[str]) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"MT_slice_{sensor_id}.txt"
    with path.open("w", encoding="utf-8", newline="") as handle:
        handle.writelines(lines)
    return path


def xsens_slice(
    folder: Path,
    sensor_id: str,
    rows: slice | np.ndarray = slice(0, 300),
    *,
    counter=None,
    header_edit=None,
) -> Path:
    """Copy the header and the given data rows of a real export into ``folder``."""
    lines = xsens_lines(sensor_id)
    header, data = lines[:HEADER_LINES], lines[HEADER_LINES:]
    selected = list(np.array(data, dtype=object)[rows])
    if counter is not None:
        selected = [
            f"{new:05d}\t{line.split(chr(9), 1)[1]}"
            for new, line in zip(counter([int(line.split("\t", 1)[0]) for line in selected]), selected)
        ]
    if header_edit is not None:
        header = header_edit(list(header))
    return write_xsens(folder, sensor_id, header + selected)


def counter_of(line: str) -> int:
    return int(line.split("\t", 1)[0])


# --------------------------------------------------------------------------------------
# orientation helpers (no data needed)
# --------------------------------------------------------------------------------------


def test_angular_velocity_from_orientation_recovers_a_constant_rate():
    dt = 0.01
    omega = np.array([0.7, -2.0, 3.1])  # rad/s, sensor frame
    start = Rotation.from_euler("xyz", [10, -40, 120], degrees=True)
    steps = Rotation.from_rotvec(np.outer(np.arange(50) * dt, omega))
    orientation = (start * steps).as_matrix()  # R_k = R_0 exp(k dt [omega]): sensor frame rate
    result = angular_velocity_from_orientation(orientation, dt)
    np.testing.assert_allclose(result, np.tile(omega, (50, 1)), atol=1e-9)
    with pytest.raises(ValueError, match="shape"):
        angular_velocity_from_orientation(orientation[:1], dt)


def test_global_up_in_sensor_is_the_third_row():
    rotation = Rotation.from_euler("zyx", [30, 20, -10], degrees=True).as_matrix()
    np.testing.assert_allclose(global_up_in_sensor(rotation), rotation.T @ [0, 0, 1])


# --------------------------------------------------------------------------------------
# the real files
# --------------------------------------------------------------------------------------


@pytest.mark.real_data
def test_opensense_reads_eight_sensors_aligned_on_the_counter(opensense):
    rec = opensense
    assert rec.sampling_rate_hz == 100.0
    assert set(rec.sensor_ids) == set(OPENSENSE_SENSORS)
    packets = rec.packets.set_index("sensor_id")
    # every file starts at counter 472; they end 0..73 samples apart; no dropped packet
    assert (packets["first_counter"] == 472).all()
    assert rec.n_samples == packets["last_counter"].min() - 472 + 1 == 2432
    assert (packets["missing_packets"] == 0).all() and (packets["interpolated_samples"] == 0).all()
    np.testing.assert_array_equal(packets["trimmed_end"], packets["rows"] - rec.n_samples)
    assert packets["trimmed_end"].max() == 73
    np.testing.assert_allclose(np.diff(rec.time_s), 0.01)
    assert rec.time_s[0] == 0.0
    assert not any(mask.any() for mask in rec.interpolated.values())
    assert any("derived" in note for note in rec.notes)
    assert (rec.sensors["gyr_source"].str.contains("derived")).all()
    assert list(rec.sensors["acc_unit"].unique()) == ["m/s^2"]
    assert list(rec.sensors["gyr_unit"].unique()) == ["rad/s"]
    for sensor_id in rec.sensor_ids:
        matrices = rec.orientation[sensor_id]
        assert matrices.shape == (rec.n_samples, 3, 3)
        gram = np.einsum("kji,kjl->kil", matrices, matrices)
        np.testing.assert_allclose(gram, np.broadcast_to(np.eye(3), gram.shape), atol=1e-4)
        assert not matrices.flags.writeable and not rec.acc[sensor_id].flags.writeable


@pytest.mark.real_data
def test_opensense_matrix_columns_are_read_by_name(opensense):
    # the export writes Mat[1][1], Mat[2][1], Mat[3][1], ... (column-major); check one row
    lines = xsens_lines("00B421E6")
    names = lines[HEADER_LINES - 1].rstrip("\r\n").split("\t")
    values = lines[HEADER_LINES].rstrip("\r\n").split("\t")
    row = dict(zip(names, values))
    expected = np.array([[float(row[f"Mat[{i}][{j}]"]) for j in (1, 2, 3)] for i in (1, 2, 3)])
    np.testing.assert_array_equal(opensense.orientation["00B421E6"][0], expected)
    np.testing.assert_array_equal(opensense.acc["00B421E6"][0], [float(row[f"Acc_{a}"]) for a in "XYZ"])


@pytest.mark.real_data
def test_opensense_derived_gyro_is_still_at_rest_and_plausible_in_walking(opensense):
    rec = opensense
    still = rec.time_s < QUIET_S
    walking = rec.time_s > 6.0
    for sensor_id in rec.sensor_ids:
        norm = np.linalg.norm(rec.gyr[sensor_id], axis=1)
        assert np.median(norm[still]) < 0.05, sensor_id  # rad/s; sway only
        peak = np.percentile(norm[walking], 99)
        segment = OPENSENSE_SENSORS[sensor_id].segment
        low, high = {"foot": (4, 15), "shank": (3, 10), "thigh": (2, 8)}.get(segment, (0.5, 4))
        assert low < peak < high, (sensor_id, segment, peak)


@pytest.mark.real_data
def test_opensense_vertical_from_orientation_agrees_with_accelerometer_at_rest(opensense):
    still = opensense.time_s < QUIET_S
    for sensor_id in opensense.sensor_ids:
        up = global_up_in_sensor(opensense.orientation[sensor_id][still])
        acc = opensense.acc[sensor_id][still]
        assert np.median(angle_deg(up, acc)) < 2.0, sensor_id  # measured 0.1-0.4 deg
        # the transposed reading (third column) would be wrong by tens of degrees
        column = opensense.orientation[sensor_id][still][:, :, 2]
        assert np.median(angle_deg(column, acc)) > 5.0, sensor_id


@pytest.mark.real_data
def test_opensense_right_axes_are_horizontal_consistent_and_follow_the_gait_pattern(opensense):
    rec = opensense
    still = rec.time_s < QUIET_S
    pelvis = "00B42279"
    # straight walking: after the quiet stance, away from the 180-degree turns
    up_pelvis = global_up_in_sensor(rec.orientation[pelvis])
    yaw_rate = np.abs(np.sum(rec.gyr[pelvis] * up_pelvis, axis=1))
    turning = np.convolve(yaw_rate, np.ones(50) / 50, mode="same") > 0.6
    straight = (rec.time_s > 5.5) & ~turning
    assert straight.sum() > 400

    def right_in_global(sensor_id):
        axis = parse_axis(OPENSENSE_SENSORS[sensor_id].right_axis)
        return rec.orientation[sensor_id][still] @ axis

    reference = np.mean(right_in_global(pelvis), axis=0)[:2]
    for sensor_id, info in OPENSENSE_SENSORS.items():
        axis = parse_axis(info.right_axis)
        # horizontal at quiet stance
        up = global_up_in_sensor(rec.orientation[sensor_id][still])
        assert np.all(np.abs(up @ axis) < np.sin(np.radians(30))), sensor_id
        # every sensor's "right" points the same way in the (shared) global frame
        horizontal = np.mean(right_in_global(sensor_id), axis=0)[:2]
        assert angle_deg(horizontal, reference) < 30, sensor_id
        # gait pattern about "right": shank/thigh swing forward (largest positive),
        # feet push off (largest negative, as in the documented gaitmap foot frame)
        about_right = rec.gyr[sensor_id][straight] @ axis
        positive, negative = np.percentile(about_right, 99.5), -np.percentile(about_right, 0.5)
        if info.segment in ("shank", "thigh"):
            assert positive > 1.4 * negative, (sensor_id, positive, negative)
        elif info.segment == "foot":
            assert negative > 1.1 * positive, (sensor_id, positive, negative)
        # and it is the dominant rotation axis of the legs (the medio-lateral one)
        if info.segment != "waist" and info.segment != "chest":
            rms = np.sqrt(np.mean(rec.gyr[sensor_id][straight] ** 2, axis=0))
            assert np.argmax(rms) == np.argmax(np.abs(axis)), (sensor_id, rms)


@pytest.mark.real_data
def test_gaitmap_foot_rule_used_for_opensense_holds_in_the_documented_frame(gaitmap_foot):
    for sensor_id in gaitmap_foot.sensor_ids:
        right = parse_axis(gaitmap_foot.sensors.set_index("sensor_id").loc[sensor_id, "right_axis"])
        about_right = gaitmap_foot.gyr[sensor_id] @ right
        assert -np.percentile(about_right, 0.5) > 1.1 * np.percentile(about_right, 99.5)


# --------------------------------------------------------------------------------------
# slices with problems
# --------------------------------------------------------------------------------------


@pytest.mark.real_data
def test_opensense_slices_of_unequal_length_are_aligned_on_the_counter(tmp_path: Path):
    cuts = {"00B42279": slice(0, 300), "00B421ED": slice(5, 280), "00B421E6": slice(2, 311)}
    for sensor_id, rows in cuts.items():
        xsens_slice(tmp_path, sensor_id, rows)
    rec = read_opensense(tmp_path)
    first = 472 + 5
    last = 472 + 279
    assert rec.n_samples == last - first + 1
    packets = rec.packets.set_index("sensor_id")
    trimmed = packets[["trimmed_start", "trimmed_end"]]
    assert tuple(trimmed.loc["00B42279"]) == (5, 20)
    assert tuple(trimmed.loc["00B421ED"]) == (0, 0)
    assert tuple(trimmed.loc["00B421E6"]) == (3, 31)
    for sensor_id in cuts:
        data = xsens_lines(sensor_id)[HEADER_LINES:]
        by_counter = {counter_of(line): line for line in data}
        for k in (0, 100, rec.n_samples - 1):
            fields = by_counter[first + k].rstrip("\r\n").split("\t")
            np.testing.assert_array_equal(rec.acc[sensor_id][k], [float(v) for v in fields[14:17]])
    assert "aligned on PacketCounter 477..751" in rec.notes[0]


@pytest.mark.real_data
@pytest.mark.parametrize("gap", [1, 3])
def test_opensense_short_gap_is_interpolated_flagged_and_reported(tmp_path: Path, gap: int):
    drop = np.arange(150, 150 + gap)
    keep = np.setdiff1d(np.arange(300), drop)
    xsens_slice(tmp_path, "00B421ED", keep)
    for sensor_id in ("00B42279", "00B421E6"):
        xsens_slice(tmp_path, sensor_id)
    rec = read_opensense(tmp_path)
    assert rec.n_samples == 300
    packets = rec.packets.set_index("sensor_id")
    assert packets.loc["00B421ED", "missing_packets"] == gap
    assert packets.loc["00B421ED", "interpolated_samples"] == gap
    assert packets.loc["00B421ED", "longest_gap"] == gap
    assert packets.loc["00B42279", "missing_packets"] == 0
    mask = rec.interpolated["00B421ED"]
    np.testing.assert_array_equal(np.flatnonzero(mask), drop)
    assert not rec.interpolated["00B42279"].any()
    acc = rec.acc["00B421ED"]
    before, after = acc[drop[0] - 1], acc[drop[-1] + 1]
    for index, position in enumerate(drop, start=1):
        np.testing.assert_allclose(acc[position], before + (after - before) * index / (gap + 1))
    # slerped orientation lies between its neighbours
    rotations = Rotation.from_matrix(rec.orientation["00B421ED"][[drop[0] - 1, drop[0], drop[-1] + 1]])
    total = (rotations[0].inv() * rotations[2]).magnitude()
    assert (rotations[0].inv() * rotations[1]).magnitude() <= total + 1e-9
    assert any("00B421ED" in note and "interpolated" in note for note in rec.notes)


@pytest.mark.real_data
def test_opensense_row_with_empty_fields_is_a_dropped_packet(tmp_path: Path):
    lines = xsens_lines("00B421ED")[: HEADER_LINES + 300]
    counter = lines[HEADER_LINES + 200].split("\t", 1)[0]
    lines[HEADER_LINES + 200] = counter + "\t" * 25 + "\r\n"  # 26 fields: counter kept, data empty
    write_xsens(tmp_path, "00B421ED", lines)
    rec = read_opensense(tmp_path)
    assert rec.n_samples == 300
    np.testing.assert_array_equal(np.flatnonzero(rec.interpolated["00B421ED"]), [200])
    assert rec.packets.loc[0, "missing_packets"] == 1
    assert np.isfinite(rec.acc["00B421ED"]).all() and np.isfinite(rec.gyr["00B421ED"]).all()


@pytest.mark.real_data
@pytest.mark.parametrize("gap", [4, 10])
def test_opensense_long_gap_raises_naming_the_file(tmp_path: Path, gap: int):
    keep = np.setdiff1d(np.arange(300), np.arange(120, 120 + gap))
    path = xsens_slice(tmp_path, "00B421ED", keep)
    xsens_slice(tmp_path, "00B42279")
    with pytest.raises(ReaderError, match=f"{gap} consecutive dropped packet") as info:
        read_opensense(tmp_path)
    assert str(path) in str(info.value)
    # a longer limit accepts it
    rec = read_opensense(tmp_path, max_gap_samples=gap)
    assert rec.interpolated["00B421ED"].sum() == gap


@pytest.mark.real_data
def test_opensense_counter_wraparound_is_unwrapped(tmp_path: Path):
    plain, wrapped = tmp_path / "plain", tmp_path / "wrapped"

    def wrap(counters):  # 472 -> 65436: 65436 ... 65535, 0, 1, ... (wraps after 100 rows)
        return [(value - 472 + 65436) % 65536 for value in counters]

    for sensor_id in SLICE_IDS:
        xsens_slice(plain, sensor_id)
        xsens_slice(wrapped, sensor_id, counter=wrap)
    # a sensor whose file starts after the wrap
    xsens_slice(plain, "00B4227D", slice(120, 300))
    xsens_slice(wrapped, "00B4227D", slice(120, 300), counter=wrap)
    a, b = read_opensense(plain), read_opensense(wrapped)
    assert a.n_samples == b.n_samples == 180
    for sensor_id in a.sensor_ids:
        np.testing.assert_array_equal(a.acc[sensor_id], b.acc[sensor_id])
        np.testing.assert_array_equal(a.orientation[sensor_id], b.orientation[sensor_id])
    packets = b.packets.set_index("sensor_id")
    assert packets.loc["00B42279", "counter_wraps"] == 1
    assert packets.loc["00B4227D", "counter_wraps"] == 0
    assert packets.loc["00B4227D", "first_counter"] == 20
    assert any("wrapped" in note for note in b.notes)


@pytest.mark.real_data
@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda h: h[1:] + [h[-1]], "bad header: line 5"),  # a comment line missing
        (lambda h: h[:1] + ["// Start: Unknown\r\n"] + h[2:], "Update Rate"),
        (lambda h: h[:5] + [h[5].replace("Acc_Y", "AccY")], "missing column.*Acc_Y"),
        (lambda h: h[:5] + [h[5].replace("Mat[2][3]", "Mat[2][4]")], r"missing column.*Mat\[2\]\[3\]"),
    ],
)
def test_opensense_bad_header_raises_naming_the_file(tmp_path: Path, edit, message):
    path = xsens_slice(tmp_path, "00B42279", header_edit=edit)
    with pytest.raises(ReaderError, match=message) as info:
        read_opensense(tmp_path)
    assert str(path) in str(info.value)


@pytest.mark.real_data
def test_opensense_non_monotonic_counter_and_missing_export_raise(tmp_path: Path):
    order = np.arange(300)
    order[[100, 101]] = order[[101, 100]]
    path = xsens_slice(tmp_path / "swap", "00B42279", order)
    with pytest.raises(ReaderError, match="not increasing") as info:
        read_opensense(tmp_path / "swap")
    assert str(path) in str(info.value) and f"line {HEADER_LINES + 101}" in str(info.value)

    with pytest.raises(ReaderError, match="no Xsens export"):
        read_opensense(tmp_path / "empty_folder_that_does_not_exist")


@pytest.mark.real_data
@pytest.mark.parametrize(
    "data_line, field, value, message",
    [
        (10, 15, "abc", "'abc' is not a number"),
        (3, 17, "2.0", "not a rotation matrix"),  # one matrix entry edited: no longer a rotation
    ],
)
def test_opensense_bad_value_raises(tmp_path: Path, data_line, field, value, message):
    lines = xsens_lines("00B42279")[: HEADER_LINES + 50]
    fields = lines[HEADER_LINES + data_line].split("\t")
    fields[field] = value
    lines[HEADER_LINES + data_line] = "\t".join(fields)
    write_xsens(tmp_path, "00B42279", lines)
    with pytest.raises(ReaderError, match=message):
        read_opensense(tmp_path)


@pytest.mark.real_data
def test_opensense_unknown_sensor_gets_a_placeholder(tmp_path: Path):
    lines = xsens_lines("00B42279")[: HEADER_LINES + 100]
    write_xsens(tmp_path, "00B4FFFF", lines)
    rec = read_opensense(tmp_path)
    row = rec.sensors.set_index("sensor_id").loc["00B4FFFF"]
    assert row["segment"] == "unknown" and row["right_axis"] == "+y"
    assert row["right_axis_source"].startswith("placeholder")
    assert any("placeholder" in note for note in rec.notes)
