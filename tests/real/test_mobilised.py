"""Tests of :mod:`analysis.real.mobilised` on the Mobilise-D (mobgap) example and on slices
of it (skipped, marked ``real_data``, when the shared data sets are absent)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis.errors import ReaderError
from analysis.frames import STANDARD_GRAVITY_M_S2
from analysis.real.mobilised import MOBGAP_FOLDER, mobgap_files, read_mobgap


@pytest.mark.real_data
def test_mobgap_files_units_and_axes(mobgap):
    files = mobgap_files()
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


@pytest.mark.real_data
def test_mobgap_slice_bad_header_and_samples_raise(tmp_path: Path):
    source = mobgap_files()[1]
    frame = pd.read_csv(source).iloc[:300]
    good = tmp_path / "HA_009_Test5_slice.csv"
    frame.to_csv(good, index=False)
    rec = read_mobgap(good)
    assert rec.n_samples == 300 and rec.subject_id == "HA_009" and rec.test == "Test5"

    missing = tmp_path / "missing.csv"
    frame.drop(columns="gyr_z").to_csv(missing, index=False)
    with pytest.raises(ReaderError, match="missing column.*gyr_z") as info:
        read_mobgap(missing)
    assert str(missing) in str(info.value)

    skipped = tmp_path / "skipped.csv"
    frame.drop(index=[50]).to_csv(skipped, index=False)
    with pytest.raises(ReaderError, match="not consecutive"):
        read_mobgap(skipped)
