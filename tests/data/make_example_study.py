"""Generate the tiny hand-made study ``tests/data/example_study/`` used by ``tests/test_io.py``.

Run once from the repository root; the outputs are committed::

    .venv/bin/python tests/data/make_example_study.py

Re-running rewrites byte-identical files (seeded generator, fixed CSV number format,
Parquet written from a plain Arrow table without statistics) as long as pyarrow is the
version pinned in ``environment.lock`` (Parquet files record the writer version).

One subject (S1), two sensors, three recordings of 2 s at 50 Hz (101 samples):

* ``chest_b``: frontal set, chest, m/s^2 and rad/s, 4 g / 400 deg/s.  Mounted with sensor
  x up, y right (``right_axis`` ``+y``), z forward.
* ``shank_l``: lateral set, left shank, g and deg/s, 8 g / 400 deg/s.  Mounted on the
  outside of the left shank with x up, y forward, z to the left (``right_axis`` ``-z``).

Both mountings are tilted by a few degrees.  T0 is quiet stance (CSV); T1 repetitions 1
(Parquet) and 2 (CSV) are a rigid sinusoidal pitch (rotation about the body's y axis)
about the sensors' locations, so the accelerometers see only gravity rotating
(specific force, +1 g *up* at rest) and the gyroscopes the pitch rate.  Seeded noise.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

G = 9.80665
SAMPLING_RATE_HZ = 50.0
DURATION_S = 2.0
OUT = Path(__file__).resolve().parent / "example_study"


def rotation(axis: str, angle_rad: float | np.ndarray) -> np.ndarray:
    """Rotation matrix (or stack of them) about a body axis."""
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    one, zero = np.ones_like(c), np.zeros_like(c)
    if axis == "x":
        m = [[one, zero, zero], [zero, c, -s], [zero, s, c]]
    elif axis == "y":
        m = [[c, zero, s], [zero, one, zero], [-s, zero, c]]
    else:
        m = [[c, -s, zero], [s, c, zero], [zero, zero, one]]
    return np.moveaxis(np.array(m, dtype=float), (0, 1), (-2, -1))


# Columns: sensor axes expressed in the body frame (x forward, y right, z down).
MOUNT = {
    "chest_b": np.column_stack([[0, 0, -1], [0, 1, 0], [1, 0, 0]]).astype(float)
    @ rotation("y", np.deg2rad(4.0)) @ rotation("x", np.deg2rad(-3.0)),
    "shank_l": np.column_stack([[0, 0, -1], [1, 0, 0], [0, -1, 0]]).astype(float)
    @ rotation("z", np.deg2rad(5.0)) @ rotation("y", np.deg2rad(2.0)),
}
ACC_SCALE = {"chest_b": 1.0, "shank_l": 1.0 / G}  # m/s^2 -> declared unit
GYR_SCALE = {"chest_b": 1.0, "shank_l": 180.0 / np.pi}  # rad/s -> declared unit


def simulate(rng: np.random.Generator, amplitude_deg: float, frequency_hz: float, phase: float):
    """Columns of one recording: time, then per sensor acc xyz, gyr xyz (declared units)."""
    time_s = np.arange(int(round(DURATION_S * SAMPLING_RATE_HZ)) + 1) / SAMPLING_RATE_HZ
    omega = 2 * np.pi * frequency_hz
    pitch = np.deg2rad(amplitude_deg) * np.sin(omega * time_s + phase)
    pitch_rate = np.deg2rad(amplitude_deg) * omega * np.cos(omega * time_s + phase)
    body_to_world = rotation("y", pitch)  # (N, 3, 3)
    up_force_world = np.array([0.0, 0.0, -G])  # specific force at rest: +g pointing up
    columns = {"time_s": time_s}
    for sensor_id, mount in MOUNT.items():
        sensor_to_world = body_to_world @ mount
        acc = np.einsum("nji,j->ni", sensor_to_world, up_force_world)
        gyr = np.outer(pitch_rate, np.array([0.0, 1.0, 0.0])) @ mount  # mount^T omega_b
        acc = acc + rng.normal(0.0, 0.02, acc.shape)
        gyr = gyr + rng.normal(0.0, 0.005, gyr.shape)
        for k, axis in enumerate("xyz"):
            columns[f"{sensor_id}.acc_{axis}"] = acc[:, k] * ACC_SCALE[sensor_id]
        for k, axis in enumerate("xyz"):
            columns[f"{sensor_id}.gyr_{axis}"] = gyr[:, k] * GYR_SCALE[sensor_id]
    return columns


def write_csv(path: Path, columns: dict[str, np.ndarray]) -> None:
    names = list(columns)
    data = np.column_stack([columns[name] for name in names])
    with path.open("w", encoding="utf-8", newline="\n") as handle:
        handle.write(",".join(names) + "\n")
        np.savetxt(handle, data, delimiter=",", fmt="%.6g")


def write_parquet(path: Path, columns: dict[str, np.ndarray]) -> None:
    table = pa.table({name: pa.array(values, pa.float64()) for name, values in columns.items()})
    pq.write_table(table, path, compression="zstd", write_statistics=False)


def main() -> None:
    rng = np.random.default_rng(20161201)
    (OUT / "recordings").mkdir(parents=True, exist_ok=True)
    (OUT / "subjects.csv").write_text(
        "subject_id,age,height_cm,weight_kg\nS1,31,172.5,68.0\n", encoding="utf-8"
    )
    (OUT / "sensors.csv").write_text(
        "sensor_id,set,segment,side,right_axis,acc_unit,gyr_unit,acc_range_g,gyr_range_dps\n"
        "chest_b,frontal,chest,none,+y,m/s^2,rad/s,4,400\n"
        "shank_l,lateral,shank,left,-z,g,deg/s,8,400\n",
        encoding="utf-8",
    )
    (OUT / "recordings.csv").write_text(
        "subject_id,test,repetition,file,sampling_rate_hz\n"
        "S1,T0,1,recordings/S1_T0_r1.csv,50\n"
        "S1,T1,1,recordings/S1_T1_r1.parquet,50\n"
        "S1,T1,2,recordings/S1_T1_r2.csv,50\n",
        encoding="utf-8",
    )
    write_csv(OUT / "recordings" / "S1_T0_r1.csv", simulate(rng, 0.5, 0.3, 0.0))
    write_parquet(OUT / "recordings" / "S1_T1_r1.parquet", simulate(rng, 20.0, 1.0, 0.0))
    write_csv(OUT / "recordings" / "S1_T1_r2.csv", simulate(rng, 18.0, 1.0, 0.4))


if __name__ == "__main__":
    main()
