"""Tests of :mod:`analysis.real.gaitmap` on the gaitmap example and on slices of it
(skipped, marked ``real_data``, when the shared data sets are absent)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis.errors import ReaderError
from analysis.frames import parse_axis
from analysis.real.gaitmap import (
    GAITMAP_DEVICE_TO_FOOT,
    GAITMAP_FOLDER,
    read_gaitmap,
    read_gaitmap_mocap,
    read_gaitmap_stride_events,
)


def right_axis_of(recording, sensor_id: str) -> str:
    return recording.sensors.set_index("sensor_id").loc[sensor_id, "right_axis"]


@pytest.mark.real_data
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


@pytest.mark.real_data
def test_gaitmap_slice_reads_and_bad_headers_raise(tmp_path: Path):
    lines = (GAITMAP_FOLDER / "imu_sample.csv").read_text().splitlines(keepends=True)
    good = tmp_path / "slice.csv"
    good.write_text("".join(lines[:2] + lines[1000:1300]))
    rec = read_gaitmap(good, rotated=True)
    assert rec.n_samples == 300
    np.testing.assert_allclose(rec.time_s[0], 998 / 204.8)  # sample numbers are kept

    no_axis_row = tmp_path / "no_axis_row.csv"
    no_axis_row.write_text("".join(lines[:1] + lines[2:300]))
    with pytest.raises(ReaderError, match="bad header") as info:
        read_gaitmap(no_axis_row)
    assert str(no_axis_row) in str(info.value)

    frame = pd.read_csv(GAITMAP_FOLDER / "imu_sample.csv", header=[0, 1], index_col=0).iloc[:300]
    missing = tmp_path / "missing_column.csv"
    frame.drop(columns=[("right_sensor", "gyr_z")]).to_csv(missing)
    with pytest.raises(ReaderError, match="right_sensor/gyr_z"):
        read_gaitmap(missing)

    holes = tmp_path / "holes.csv"
    broken = frame.copy()
    broken.iloc[10, 3] = np.nan
    broken.to_csv(holes)
    with pytest.raises(ReaderError, match="missing or infinite"):
        read_gaitmap(holes)


@pytest.mark.real_data
def test_gaitmap_mocap_is_tidy_and_in_metres(gaitmap_device):
    mocap = read_gaitmap_mocap()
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


@pytest.mark.real_data
def test_gaitmap_mocap_bad_header_raises(tmp_path: Path):
    lines = (GAITMAP_FOLDER / "mocap_sample.csv").read_text().splitlines(keepends=True)
    path = tmp_path / "mocap.csv"
    path.write_text("".join([lines[0], lines[1].replace(",x,", ",q,", 1)] + lines[2:200]))
    with pytest.raises(ReaderError, match="bad header") as info:
        read_gaitmap_mocap(path)
    assert str(path) in str(info.value)


@pytest.mark.real_data
def test_gaitmap_stride_events(tmp_path: Path, gaitmap_device):
    events = read_gaitmap_stride_events()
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
        read_gaitmap_stride_events(path)
    assert str(path) in str(info.value)
