"""The signal checks of :mod:`analysis.faults` on every data set available: no rule may fire.

Run as a module it prints the figures the thresholds of :mod:`analysis.faults` were chosen from
(the module notes quote them)::

    python -m tests.test_faults_datasets [data/kong2016-sim data/kong2016-sim-box ...]

Without arguments: the default simulated study and the box study (if ``make data`` wrote them),
small simulated studies with and without noise, ``tests/data/example_study`` and the real
recordings of ``../shared/datasets`` (when present).
"""

from __future__ import annotations

import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis import faults, real
from analysis.frames import STANDARD_GRAVITY_M_S2
from analysis.layout import load_study
from analysis.paths import DEFAULT_BOX_STUDY, DEFAULT_STUDY, SHARED_DATASETS
from analysis.simulate.box import generate_box_study
from analysis.simulate.cohort import SimulationOptions, generate_study

EXAMPLE = Path(__file__).resolve().parent / "data" / "example_study"
SMALL = SimulationOptions(n_subjects=1, repetitions=2)


def small_studies(root: Path) -> dict[str, Path]:
    """Small simulated studies: noisy at 100 and 50 Hz, noise-free rigid and sagittal, a noise-free box."""
    made = {
        "sim noisy 100 Hz": (generate_study, SMALL),
        "sim noisy 50 Hz": (generate_study, SimulationOptions(n_subjects=1, repetitions=2, sampling_rate_hz=50.0,
                                                              seed=7)),
        "sim noise-free rigid": (generate_study, SMALL.rigid()),
        "sim noise-free sagittal": (generate_study, SMALL.sagittal()),
        "box noise-free": (generate_box_study, SMALL.rigid()),
    }
    out = {}
    for name, (generate, options) in made.items():
        out[name] = generate(root / name.replace(" ", "_"), options)
    return out


def real_studies(root: Path) -> dict[str, Path]:
    """Every real recording of ../shared/datasets written as a study (read by the project's readers)."""
    gaitmap = SHARED_DATASETS / "gaitmap_example"
    recordings = {
        "OpenSense": {"walk": real.read_opensense()},
        "gaitmap device frame": {"walk": real.read_gaitmap()},
        "gaitmap foot frame": {"walk": real.read_gaitmap(rotated=True)},
        "gaitmap stairs": {"stairs": real.read_gaitmap(gaitmap / "imu_sample_healthy_stair_up.csv")},
        "Mobilise-D": {path.stem: real.read_mobgap(path) for path in real.mobgap_files()},
    }
    out = {}
    for name, items in recordings.items():
        tests = {key: f"R{index}" for index, key in enumerate(items)}
        out[name] = real.to_study(items, root / name.replace(" ", "_"), tests=tests)
    return out


def every_study(root: Path) -> dict[str, Path]:
    """All the data sets available here."""
    studies = {name: path for name, path in (("default simulated study", DEFAULT_STUDY),
                                            ("default box study", DEFAULT_BOX_STUDY)) if path.is_dir()}
    studies["example study"] = EXAMPLE
    studies.update(small_studies(root / "small"))
    if real.available(SHARED_DATASETS):
        studies.update(real_studies(root / "real"))
    return studies


def _runs(values: np.ndarray, quantity: str, full_scale: float) -> dict[str, int]:
    """Longest runs of one repeated value of any channel of one instrument (SI units; range in g or deg/s).

    ``any``: of all runs; ``moving``: of 3 samples or more, not at an extreme, while another axis moves (what
    :func:`analysis.faults.flatline_problems` judges, without its length limit); ``extreme``: at the
    channel's extreme with a magnitude that can be a range limit, below the declared range (what
    :func:`analysis.faults.clipping` counts beyond saturation).
    """
    held, extreme = faults._held_runs(values, 2, quantity)
    lengths = held[:, 2] - held[:, 1]
    moving = (faults.FLATLINE_MIN_OTHER_RANGE_M_S2 if quantity == "acc" else faults.FLATLINE_MIN_OTHER_RANGE_RAD_S)
    spreads = np.zeros(len(held))
    for index in np.flatnonzero(lengths >= 3):  # per run of 3 or more samples (few), not per sample
        axis, start, stop = held[index]
        spreads[index] = np.ptp(values[start:stop][:, [a for a in range(3) if a != axis]], axis=0).max()
    per_unit = STANDARD_GRAVITY_M_S2 if quantity == "acc" else np.pi / 180.0
    level = np.abs(values[held[:, 1], held[:, 0]]) / per_unit if len(held) else np.zeros(0)
    below = extreme & (level < faults.SATURATION_LEVEL_FRACTION * full_scale)
    return {
        "any": int(lengths.max()) if lengths.size else 1,
        "moving": int(lengths[~extreme & (spreads > moving)].max()) if (~extreme & (spreads > moving)).any() else 0,
        "extreme": int(lengths[below].max()) if below.any() else 0,
    }


def sensor_figures(study_dir: Path) -> Iterator[dict]:
    """One row of figures per recording and sensor (the study loads: every rule passed)."""
    study = load_study(study_dir, load_recordings=False)
    sensors = study.sensors.set_index("sensor_id")
    for recording in study.iter_recordings():
        steps = np.diff(recording.time_s) * recording.sampling_rate_hz
        flags = recording.faults.set_index("sensor_id")
        for sensor_id in recording.sensor_ids:
            acc, gyr = recording.acc[sensor_id], recording.gyr[sensor_id]
            acc_runs = _runs(acc, "acc", sensors.loc[sensor_id, "acc_range_g"])
            gyr_runs = _runs(gyr, "gyr", sensors.loc[sensor_id, "gyr_range_dps"])
            unit = faults.gyr_unit_check(acc, gyr, recording.sampling_rate_hz)
            caught = 0  # how many of the two deg/s <-> rad/s mix-ups the check refuses on this recording
            if unit.verdict == "consistent":
                caught = sum(faults.gyr_unit_check(acc, gyr * scale, recording.sampling_rate_hz).wrong
                             for scale in (np.pi / 180.0, 180.0 / np.pi))
            yield {
                "test": recording.test, "mix_ups_refused": caught,
                "recording": recording.file.name, "sensor_id": sensor_id,
                "max_acc_g": float(np.abs(acc).max() / STANDARD_GRAVITY_M_S2),
                "max_gyr_dps": float(np.rad2deg(np.abs(gyr)).max()),
                "longest_repeat": max(acc_runs["any"], gyr_runs["any"]),
                "longest_repeat_moving": max(acc_runs["moving"], gyr_runs["moving"]),
                "longest_extreme_run_below_range": max(acc_runs["extreme"], gyr_runs["extreme"]),
                "max_step_periods": float(steps.max()),
                "clip_runs": int(flags.loc[sensor_id, "acc_clipped_runs"] + flags.loc[sensor_id, "gyr_clipped_runs"]),
                "verdict": unit.verdict,
                "error_declared_deg": unit.errors_deg.get("declared", np.nan),
                "error_other_deg": min((v for k, v in unit.errors_deg.items() if k != "declared"), default=np.nan),
                "ratio": np.nan if unit.ratio is None else unit.ratio,
            }


def summary(studies: dict[str, Path]) -> pd.DataFrame:
    """The figures of :func:`sensor_figures`, one row per data set."""
    rows = []
    for name, path in studies.items():
        frame = pd.DataFrame(sensor_figures(path))
        judged = frame[frame["verdict"] != "no verdict"]
        rows.append({
            "data set": name, "sensor recordings": len(frame),
            "max |acc| g": frame["max_acc_g"].max(), "max |gyr| deg/s": frame["max_gyr_dps"].max(),
            "longest repeat": frame["longest_repeat"].max(),
            "longest repeat, others moving": frame["longest_repeat_moving"].max(),
            "longest extreme run": frame["longest_extreme_run_below_range"].max(),
            "clipping runs": frame["clip_runs"].sum(), "max step (periods)": frame["max_step_periods"].max(),
            "unit verdicts": f"{len(judged)} ({', '.join(sorted(set(judged['verdict'])))})" if len(judged) else "0",
            "judged tests": " ".join(f"{t}:{n}" for t, n in judged["test"].value_counts().sort_index().items()),
            "mix-ups refused": f"{int(judged['mix_ups_refused'].sum())}/{2 * len(judged)}",
            "max error declared (deg)": judged["error_declared_deg"].max(),
            "min error other (deg)": judged["error_other_deg"].min(),
            "ratio": (f"{judged['ratio'].min():.3f}-{judged['ratio'].max():.3f}" if len(judged) else ""),
        })
    return pd.DataFrame(rows)


# --------------------------------------------------------------------------------------
# tests: every rule silent on every data set (loading raises on any)
# --------------------------------------------------------------------------------------


def _no_false_alarm(frame: pd.DataFrame) -> None:
    assert (frame["verdict"].isin(["consistent", "no verdict"])).all()
    judged = frame[frame["verdict"] == "consistent"]
    assert (judged["mix_ups_refused"] == 2).all()  # and the check would catch both mix-ups there
    # the margins the thresholds rely on (module notes of analysis.faults)
    assert (faults.UNIT_CLEAR_FACTOR * judged["error_declared_deg"] <= judged["error_other_deg"]).all()
    assert (frame["longest_extreme_run_below_range"] < faults.CLIP_MIN_RUN_SAMPLES).all()
    assert (frame["longest_repeat_moving"] < faults.FLATLINE_MIN_SAMPLES).all()
    assert (frame["max_step_periods"] <= faults.GAP_MIN_PERIODS).all()
    assert (frame["max_acc_g"] < faults.MAX_PHYSICAL_ACC_G).all() and (
        frame["max_gyr_dps"] < faults.MAX_PHYSICAL_GYR_DPS).all()


@pytest.mark.slow
def test_no_rule_fires_on_the_small_simulated_studies(tmp_path: Path) -> None:
    studies = small_studies(tmp_path)
    for name, path in studies.items():
        frame = pd.DataFrame(sensor_figures(path))
        _no_false_alarm(frame)
        noisy = name.startswith("sim noisy")
        if noisy:  # a noisy sensor never repeats a value long (16-bit quantisation at rest: a few samples)
            assert frame["longest_repeat"].max() < faults.FLATLINE_MIN_SAMPLES
        if name != "box noise-free":  # sit-to-stand and seated tests tilt between still moments
            assert (frame["verdict"] == "consistent").sum() >= 10, name


@pytest.mark.slow
def test_no_rule_fires_on_the_real_data(tmp_path: Path) -> None:
    if not real.available(SHARED_DATASETS):
        pytest.skip(f"shared real data sets not found under {SHARED_DATASETS}")
    studies = real_studies(tmp_path)
    frames = {name: pd.DataFrame(sensor_figures(path)) for name, path in studies.items()}
    for frame in frames.values():
        _no_false_alarm(frame)
        assert (frame["clip_runs"] == 0).all()
    # the Mobilise-D daily-activity recordings stand up and sit down: the unit is judged, and fits
    mobilised = frames["Mobilise-D"]
    assert (mobilised["verdict"] == "consistent").sum() >= 1


@pytest.mark.slow
def test_no_rule_fires_on_the_default_studies() -> None:
    for path in (DEFAULT_STUDY, DEFAULT_BOX_STUDY):
        if not path.is_dir():
            pytest.skip(f"{path} not written (make data)")
        frame = pd.DataFrame(sensor_figures(path))
        _no_false_alarm(frame)


def main(argv: list[str]) -> int:
    """Print :func:`summary` for the given study folders, or for every data set available."""
    with tempfile.TemporaryDirectory() as tmp:
        studies = {Path(a).name: Path(a) for a in argv} if argv else every_study(Path(tmp))
        with pd.option_context("display.width", 250, "display.max_columns", 30, "display.precision", 3):
            print(summary(studies).to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
