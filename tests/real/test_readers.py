"""Tests of :mod:`analysis.real.readers` on the shared real data sets and on slices of them.

The real files are read from ``analysis.paths.SHARED_DATASETS`` (never copied into the
repository).  Problem cases copy a few hundred lines of a real file into ``tmp_path``
and break one thing: a dropped packet, a long gap, unequal lengths, a counter
wrap-around, a bad header.  Tests needing the data are skipped when it is absent.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.spatial.transform import Rotation

from analysis.real import readers
from analysis.frames import STANDARD_GRAVITY_M_S2, parse_axis
from analysis.layout import load_study
from analysis.paths import ROOT, SHARED_DATASETS
from analysis.real.readers import (
    GAITMAP_DEVICE_TO_FOOT,
    GAITMAP_FOLDER,
    MOBGAP_FOLDER,
    OPENSENSE_FOLDER,
    OPENSENSE_SENSORS,
    ReaderError,
    angular_velocity_from_orientation,
    global_up_in_sensor,
)

requires_data = pytest.mark.skipif(
    not readers.available(SHARED_DATASETS),
    reason=f"shared real data sets not found under {SHARED_DATASETS} (see its README.md)",
)

HEADER_LINES = 6  # Xsens export: 5 '//' lines and the column names
QUIET_S = 2.0  # the first seconds of every recording are (nearly) still


def unit(vectors: np.ndarray) -> np.ndarray:
    return vectors / np.linalg.norm(vectors, axis=-1, keepdims=True)


def angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.degrees(np.arccos(np.clip(np.sum(unit(a) * unit(b), axis=-1), -1.0, 1.0)))


# --------------------------------------------------------------------------------------
# fixtures: full reads (once per module) and slices in tmp_path
# --------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def opensense():
    return readers.read_opensense()


@pytest.fixture(scope="module")
def gaitmap_device():
    return readers.read_gaitmap(rotated=False)


@pytest.fixture(scope="module")
def gaitmap_foot():
    return readers.read_gaitmap(rotated=True)


@pytest.fixture(scope="module")
def mobgap():
    return [readers.read_mobgap(path) for path in readers.mobgap_files()]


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


def right_axis_of(recording, sensor_id: str) -> str:
    return recording.sensors.set_index("sensor_id").loc[sensor_id, "right_axis"]


def counter_of(line: str) -> int:
    return int(line.split("\t", 1)[0])


SLICE_IDS = ("00B42279", "00B421ED", "00B421E6")  # pelvis, left tibia, left foot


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


def test_available_is_false_without_the_data(tmp_path: Path):
    assert readers.available(tmp_path) is False


# --------------------------------------------------------------------------------------
# OpenSense / Xsens: the real files
# --------------------------------------------------------------------------------------


@requires_data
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


@requires_data
def test_opensense_matrix_columns_are_read_by_name(opensense):
    # the export writes Mat[1][1], Mat[2][1], Mat[3][1], ... (column-major); check one row
    lines = xsens_lines("00B421E6")
    names = lines[HEADER_LINES - 1].rstrip("\r\n").split("\t")
    values = lines[HEADER_LINES].rstrip("\r\n").split("\t")
    row = dict(zip(names, values))
    expected = np.array([[float(row[f"Mat[{i}][{j}]"]) for j in (1, 2, 3)] for i in (1, 2, 3)])
    np.testing.assert_array_equal(opensense.orientation["00B421E6"][0], expected)
    np.testing.assert_array_equal(opensense.acc["00B421E6"][0], [float(row[f"Acc_{a}"]) for a in "XYZ"])


@requires_data
def test_quiet_stance_accelerometer_norm_is_gravity_for_every_sensor(
    opensense, gaitmap_device, gaitmap_foot, mobgap
):
    for rec in (opensense, gaitmap_device, gaitmap_foot, *mobgap):
        still = rec.time_s - rec.time_s[0] < QUIET_S
        for sensor_id in rec.sensor_ids:
            norm = np.median(np.linalg.norm(rec.acc[sensor_id][still], axis=1))
            assert 9.3 < norm < 10.4, (rec.name, sensor_id, norm)


@requires_data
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


@requires_data
def test_opensense_vertical_from_orientation_agrees_with_accelerometer_at_rest(opensense):
    still = opensense.time_s < QUIET_S
    for sensor_id in opensense.sensor_ids:
        up = global_up_in_sensor(opensense.orientation[sensor_id][still])
        acc = opensense.acc[sensor_id][still]
        assert np.median(angle_deg(up, acc)) < 2.0, sensor_id  # measured 0.1-0.4 deg
        # the transposed reading (third column) would be wrong by tens of degrees
        column = opensense.orientation[sensor_id][still][:, :, 2]
        assert np.median(angle_deg(column, acc)) > 5.0, sensor_id


@requires_data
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


@requires_data
def test_gaitmap_foot_rule_used_for_opensense_holds_in_the_documented_frame(gaitmap_foot):
    for sensor_id in gaitmap_foot.sensor_ids:
        right = parse_axis(right_axis_of(gaitmap_foot, sensor_id))
        about_right = gaitmap_foot.gyr[sensor_id] @ right
        assert -np.percentile(about_right, 0.5) > 1.1 * np.percentile(about_right, 99.5)


# --------------------------------------------------------------------------------------
# OpenSense / Xsens: slices with problems
# --------------------------------------------------------------------------------------


@requires_data
def test_opensense_slices_of_unequal_length_are_aligned_on_the_counter(tmp_path: Path):
    cuts = {"00B42279": slice(0, 300), "00B421ED": slice(5, 280), "00B421E6": slice(2, 311)}
    for sensor_id, rows in cuts.items():
        xsens_slice(tmp_path, sensor_id, rows)
    rec = readers.read_opensense(tmp_path)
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


@requires_data
@pytest.mark.parametrize("gap", [1, 3])
def test_opensense_short_gap_is_interpolated_flagged_and_reported(tmp_path: Path, gap: int):
    drop = np.arange(150, 150 + gap)
    keep = np.setdiff1d(np.arange(300), drop)
    xsens_slice(tmp_path, "00B421ED", keep)
    for sensor_id in ("00B42279", "00B421E6"):
        xsens_slice(tmp_path, sensor_id)
    rec = readers.read_opensense(tmp_path)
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


@requires_data
def test_opensense_row_with_empty_fields_is_a_dropped_packet(tmp_path: Path):
    lines = xsens_lines("00B421ED")[: HEADER_LINES + 300]
    counter = lines[HEADER_LINES + 200].split("\t", 1)[0]
    lines[HEADER_LINES + 200] = counter + "\t" * 25 + "\r\n"  # 26 fields: counter kept, data empty
    write_xsens(tmp_path, "00B421ED", lines)
    rec = readers.read_opensense(tmp_path)
    assert rec.n_samples == 300
    np.testing.assert_array_equal(np.flatnonzero(rec.interpolated["00B421ED"]), [200])
    assert rec.packets.loc[0, "missing_packets"] == 1
    assert np.isfinite(rec.acc["00B421ED"]).all() and np.isfinite(rec.gyr["00B421ED"]).all()


@requires_data
@pytest.mark.parametrize("gap", [4, 10])
def test_opensense_long_gap_raises_naming_the_file(tmp_path: Path, gap: int):
    keep = np.setdiff1d(np.arange(300), np.arange(120, 120 + gap))
    path = xsens_slice(tmp_path, "00B421ED", keep)
    xsens_slice(tmp_path, "00B42279")
    with pytest.raises(ReaderError, match=f"{gap} consecutive dropped packet") as info:
        readers.read_opensense(tmp_path)
    assert str(path) in str(info.value)
    # a longer limit accepts it
    rec = readers.read_opensense(tmp_path, max_gap_samples=gap)
    assert rec.interpolated["00B421ED"].sum() == gap


@requires_data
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
    a, b = readers.read_opensense(plain), readers.read_opensense(wrapped)
    assert a.n_samples == b.n_samples == 180
    for sensor_id in a.sensor_ids:
        np.testing.assert_array_equal(a.acc[sensor_id], b.acc[sensor_id])
        np.testing.assert_array_equal(a.orientation[sensor_id], b.orientation[sensor_id])
    packets = b.packets.set_index("sensor_id")
    assert packets.loc["00B42279", "counter_wraps"] == 1
    assert packets.loc["00B4227D", "counter_wraps"] == 0
    assert packets.loc["00B4227D", "first_counter"] == 20
    assert any("wrapped" in note for note in b.notes)


@requires_data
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
        readers.read_opensense(tmp_path)
    assert str(path) in str(info.value)


@requires_data
def test_opensense_non_monotonic_counter_and_bad_values_raise(tmp_path: Path):
    order = np.arange(300)
    order[[100, 101]] = order[[101, 100]]
    path = xsens_slice(tmp_path / "swap", "00B42279", order)
    with pytest.raises(ReaderError, match="not increasing") as info:
        readers.read_opensense(tmp_path / "swap")
    assert str(path) in str(info.value) and f"line {HEADER_LINES + 101}" in str(info.value)

    lines = xsens_lines("00B42279")[: HEADER_LINES + 50]
    fields = lines[HEADER_LINES + 10].split("\t")
    fields[15] = "abc"
    lines[HEADER_LINES + 10] = "\t".join(fields)
    write_xsens(tmp_path / "text", "00B42279", lines)
    with pytest.raises(ReaderError, match="'abc' is not a number"):
        readers.read_opensense(tmp_path / "text")

    # a matrix that is not a rotation
    lines = xsens_lines("00B42279")[: HEADER_LINES + 50]
    fields = lines[HEADER_LINES + 3].split("\t")
    fields[17] = "2.0"
    lines[HEADER_LINES + 3] = "\t".join(fields)
    write_xsens(tmp_path / "matrix", "00B42279", lines)
    with pytest.raises(ReaderError, match="not a rotation matrix"):
        readers.read_opensense(tmp_path / "matrix")

    with pytest.raises(ReaderError, match="no Xsens export"):
        readers.read_opensense(tmp_path / "empty_folder_that_does_not_exist")


@requires_data
def test_opensense_unknown_sensor_gets_a_placeholder(tmp_path: Path):
    lines = xsens_lines("00B42279")[: HEADER_LINES + 100]
    write_xsens(tmp_path, "00B4FFFF", lines)
    rec = readers.read_opensense(tmp_path)
    row = rec.sensors.set_index("sensor_id").loc["00B4FFFF"]
    assert row["segment"] == "unknown" and row["right_axis"] == "+y"
    assert row["right_axis_source"].startswith("placeholder")
    assert any("placeholder" in note for note in rec.notes)


# --------------------------------------------------------------------------------------
# gaitmap
# --------------------------------------------------------------------------------------


@requires_data
def test_gaitmap_units_time_and_frames(gaitmap_device, gaitmap_foot):
    raw = pd.read_csv(GAITMAP_FOLDER / "imu_sample_not_rotated.csv", header=[0, 1], index_col=0)
    assert gaitmap_device.n_samples == len(raw) == 7928
    assert gaitmap_device.sampling_rate_hz == 204.8
    np.testing.assert_allclose(gaitmap_device.time_s, raw.index.to_numpy() / 204.8)
    for sensor_id in ("left_sensor", "right_sensor"):
        block = raw[sensor_id]
        np.testing.assert_array_equal(gaitmap_device.acc[sensor_id], block[["acc_x", "acc_y", "acc_z"]])
        degrees = block[["gyr_x", "gyr_y", "gyr_z"]].to_numpy()
        np.testing.assert_allclose(gaitmap_device.gyr[sensor_id], np.radians(degrees), rtol=1e-15)
        # still at the start: gyroscope ~0 rad/s (converted), not deg/s
        assert np.median(np.linalg.norm(gaitmap_device.gyr[sensor_id][:200], axis=1)) < 0.02
        # the foot frame is the device frame rotated by the documented fixed rotation
        matrix = GAITMAP_DEVICE_TO_FOOT[sensor_id]
        for quantity in ("acc", "gyr"):
            device = getattr(gaitmap_device, quantity)[sensor_id]
            foot = getattr(gaitmap_foot, quantity)[sensor_id]
            np.testing.assert_allclose(foot, device @ matrix.T, atol=1e-9)
        right_device = parse_axis(right_axis_of(gaitmap_device, sensor_id))
        right_foot = parse_axis(right_axis_of(gaitmap_foot, sensor_id))
        np.testing.assert_array_equal(matrix @ right_device, right_foot)
        # foot frame: z up at rest
        assert np.median(gaitmap_foot.acc[sensor_id][:200, 2]) > 9.0


@requires_data
def test_gaitmap_slice_reads_and_bad_headers_raise(tmp_path: Path):
    lines = (GAITMAP_FOLDER / "imu_sample.csv").read_text().splitlines(keepends=True)
    good = tmp_path / "slice.csv"
    good.write_text("".join(lines[:2] + lines[1000:1300]))
    rec = readers.read_gaitmap(good, rotated=True)
    assert rec.n_samples == 300
    np.testing.assert_allclose(rec.time_s[0], 998 / 204.8)  # sample numbers are kept

    no_axis_row = tmp_path / "no_axis_row.csv"
    no_axis_row.write_text("".join(lines[:1] + lines[2:300]))
    with pytest.raises(ReaderError, match="bad header") as info:
        readers.read_gaitmap(no_axis_row)
    assert str(no_axis_row) in str(info.value)

    frame = pd.read_csv(GAITMAP_FOLDER / "imu_sample.csv", header=[0, 1], index_col=0).iloc[:300]
    missing = tmp_path / "missing_column.csv"
    frame.drop(columns=[("right_sensor", "gyr_z")]).to_csv(missing)
    with pytest.raises(ReaderError, match="right_sensor/gyr_z"):
        readers.read_gaitmap(missing)

    holes = tmp_path / "holes.csv"
    broken = frame.copy()
    broken.iloc[10, 3] = np.nan
    broken.to_csv(holes)
    with pytest.raises(ReaderError, match="missing or infinite"):
        readers.read_gaitmap(holes)


@requires_data
def test_gaitmap_mocap_is_tidy_and_in_metres(gaitmap_device):
    mocap = readers.read_gaitmap_mocap()
    assert list(mocap.columns) == ["sample", "time_s", "foot", "marker", "x_m", "y_m", "z_m"]
    assert set(mocap["marker"]) == {"TOE", "FCC", "FM5"} and set(mocap["foot"]) == {"left", "right"}
    assert len(mocap) == 6 * 3870
    raw = pd.read_csv(GAITMAP_FOLDER / "mocap_sample.csv", header=[0, 1], index_col=0)
    heel = mocap[(mocap["foot"] == "right") & (mocap["marker"] == "FCC")]
    np.testing.assert_allclose(heel["y_m"].to_numpy(), raw[("R_FCC", "y")].to_numpy() / 1000.0)
    assert mocap["z_m"].between(0.01, 0.4).all()  # marker heights: z is vertical
    assert mocap["x_m"].max() - mocap["x_m"].min() > 19  # the 20 m walkway
    # synchronised with the IMU: same duration within a frame
    assert abs(mocap["time_s"].max() - gaitmap_device.time_s[-1]) < 0.02


@requires_data
def test_gaitmap_mocap_bad_header_raises(tmp_path: Path):
    lines = (GAITMAP_FOLDER / "mocap_sample.csv").read_text().splitlines(keepends=True)
    path = tmp_path / "mocap.csv"
    path.write_text("".join([lines[0], lines[1].replace(",x,", ",q,", 1)] + lines[2:200]))
    with pytest.raises(ReaderError, match="bad header") as info:
        readers.read_gaitmap_mocap(path)
    assert str(path) in str(info.value)


@requires_data
def test_gaitmap_stride_events(tmp_path: Path, gaitmap_device):
    events = readers.read_gaitmap_stride_events()
    assert len(events) == 57
    for column in ("start", "end", "ic", "tc", "min_vel", "pre_ic"):
        assert events[column].dtype == np.int64
        np.testing.assert_allclose(events[f"{column}_s"], events[column] / 204.8)
    # strides run mid-stance to mid-stance: start < toe-off < initial contact < end
    order = events[["start", "tc", "ic", "end"]].to_numpy()
    assert (np.diff(order, axis=1) > 0).all()
    assert (events["start"] == events["min_vel"]).all() and (events["pre_ic"] < events["start"]).all()
    assert events["end"].max() < gaitmap_device.n_samples
    path = tmp_path / "events.csv"
    events_file = GAITMAP_FOLDER / "stride_events_sample.csv"
    pd.read_csv(events_file).drop(columns="tc").to_csv(path, index=False)
    with pytest.raises(ReaderError, match="missing column.*tc") as info:
        readers.read_gaitmap_stride_events(path)
    assert str(path) in str(info.value)


# --------------------------------------------------------------------------------------
# mobgap
# --------------------------------------------------------------------------------------


@requires_data
def test_mobgap_files_units_and_axes(mobgap):
    files = readers.mobgap_files()
    assert [p.name for p in files] == sorted(p.name for p in MOBGAP_FOLDER.glob("*.csv"))
    assert len(files) == 3
    for path, rec in zip(files, mobgap):
        raw = pd.read_csv(path)
        assert rec.n_samples == len(raw)
        np.testing.assert_allclose(rec.time_s, raw["samples"] / 100.0)
        acc_g = raw[["acc_x", "acc_y", "acc_z"]].to_numpy()
        np.testing.assert_allclose(rec.acc["lower_back"], acc_g * STANDARD_GRAVITY_M_S2)
        np.testing.assert_allclose(rec.gyr["lower_back"], np.radians(raw[["gyr_x", "gyr_y", "gyr_z"]]))
        assert np.median(rec.acc["lower_back"][:200, 0]) > 9.0  # x up (mobgap sensor frame)
        assert rec.sensors.loc[0, "right_axis"] == "+y"
    keys = [(r.subject_id, r.test) for r in mobgap]
    assert keys == [("HA_001", "Test11"), ("HA_001", "Test5"), ("MS_001", "Test11")]


@requires_data
def test_mobgap_slice_bad_header_and_samples_raise(tmp_path: Path):
    source = readers.mobgap_files()[1]
    frame = pd.read_csv(source).iloc[:300]
    good = tmp_path / "HA_009_Test5_slice.csv"
    frame.to_csv(good, index=False)
    rec = readers.read_mobgap(good)
    assert rec.n_samples == 300 and rec.subject_id == "HA_009" and rec.test == "Test5"

    missing = tmp_path / "missing.csv"
    frame.drop(columns="gyr_z").to_csv(missing, index=False)
    with pytest.raises(ReaderError, match="missing column.*gyr_z") as info:
        readers.read_mobgap(missing)
    assert str(missing) in str(info.value)

    skipped = tmp_path / "skipped.csv"
    frame.drop(index=[50]).to_csv(skipped, index=False)
    with pytest.raises(ReaderError, match="not consecutive"):
        readers.read_mobgap(skipped)


# --------------------------------------------------------------------------------------
# to_study
# --------------------------------------------------------------------------------------


@requires_data
def test_to_study_writes_studies_that_load(tmp_path: Path, opensense, gaitmap_device, mobgap):
    cases = (("opensense", opensense), ("gaitmap", [gaitmap_device]), ("mobgap", mobgap))
    for name, recordings in cases:
        out = readers.to_study(recordings, tmp_path / name)
        study = load_study(out)
        records = [recordings] if not isinstance(recordings, list) else recordings
        assert len(study.loaded_recordings) == len(records)
        assert (study.root / readers.PROVENANCE_FILE).is_file()
        assert study.subjects[["age", "height_cm", "weight_kg"]].isna().all().all()
        for rec, key in zip(records, study.recording_keys):
            loaded = study.loaded_recordings[key]
            assert key[:2] == (rec.subject_id, rec.test)
            for sensor_id in rec.sensor_ids:
                np.testing.assert_array_equal(loaded.acc[sensor_id], rec.acc[sensor_id])
                np.testing.assert_array_equal(loaded.gyr[sensor_id], rec.gyr[sensor_id])
                expected = parse_axis(right_axis_of(rec, sensor_id))
                np.testing.assert_array_equal(study.right_axis_vector(sensor_id), expected)
    mobgap_study = load_study(tmp_path / "mobgap")
    assert list(mobgap_study.subjects["subject_id"]) == ["HA_001", "MS_001"]
    assert list(mobgap_study.recordings["repetition"]) == [1, 1, 1]
    # the gaitmap feet reach the 16 g accelerometer range in a few samples: flagged, loads
    report = load_study(tmp_path / "gaitmap").saturation_report()
    assert report["flagged"].all() and (report["acc_saturated_fraction"] < 0.01).all()
    # overrides, and a CSV export
    out = readers.to_study(
        {"a": mobgap[1], "b": mobgap[1]},
        tmp_path / "csv",
        subject_id="S1",
        tests="T6",
        file_format="csv",
    )
    study = load_study(out)
    assert study.recording_keys == [("S1", "T6", 1), ("S1", "T6", 2)]


@requires_data
def test_to_study_refuses_unsafe_or_inconsistent_output(tmp_path: Path, opensense, mobgap):
    inside = ROOT / "data" / "readers-test-must-not-exist"
    with pytest.raises(ReaderError, match="inside the repository"):
        readers.to_study(mobgap, inside)
    assert not inside.exists()
    with pytest.raises(ReaderError, match="different sensors"):
        readers.to_study([mobgap[0], opensense], tmp_path / "mixed")
    assert not (tmp_path / "mixed").exists()
    out = readers.to_study(mobgap[1], tmp_path / "study")
    with pytest.raises(ReaderError, match="exists"):
        readers.to_study(mobgap[1], out)
    readers.to_study(mobgap[0], out, overwrite=True)
    assert load_study(out).recording_keys == [("HA_001", "Test11", 1)]
    other = tmp_path / "not_a_study"
    other.mkdir()
    (other / "keep.txt").write_text("x")
    with pytest.raises(ReaderError, match="not a study folder"):
        readers.to_study(mobgap[1], other, overwrite=True)
    assert (other / "keep.txt").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["not_a_study", "study"]  # no leftovers
