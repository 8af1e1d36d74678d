"""The knee hinge against the paper's plane fit and the truth, on a simulated study.

Two tables, the numbers of the issue-9/11 report:

* :func:`knee_t6_table`: per subject and thigh/shank sensor, the labelled T6 walking
  calibrated by the paper's plane fit (:func:`analysis.study.objectives.calibrate_study`) and
  by the knee hinge over the same recordings' strides (cut on the shank), both with the same
  T0 vertical and the sign of the ``right_axis`` hint; the angle (eq. 14) and heading to the
  truth, the hinge's bound, and how far the hinge's axis is from the knee axis of the standing
  posture (``truth/segments.csv``) and that axis from the body's y (``posture_deg``: a
  difference of definition, not an error of the estimate).
* :func:`free_living_table`: :func:`analysis.study.auto.calibrate_study_auto` with each of
  :data:`analysis.study.auto.HINGE_MODES`, coverage and error per segment.

``python -m tests.study.test_hinge_study <study>`` prints both (about 2 minutes on the default
study).
"""

from __future__ import annotations

import sys

import numpy as np
import pandas as pd
import pytest

from analysis.layout import load_study
from analysis.method.auto import AutoOptions, find_candidates
from analysis.method.hinge import JOINTS, hinge_calibration, joint_axis, pair_units
from analysis.method.rotations import angle_between, vector_angle_deg
from analysis.method.uncertainty import heading_angle_deg
from analysis.simulate.cohort import SimulationOptions, generate_study
from analysis.study.auto import (
    HINGE_MODES,
    _find_study_candidates,
    _judge_study,
    _with_hinge,
    auto_accuracy,
    knee_pairs,
)
from analysis.study.objectives import calibrate_study
from analysis.study.reduce import reduce_study
from analysis.study.truth import read_true_calibrations


def _knee_axes(root) -> pd.DataFrame:
    return pd.read_csv(f"{root}/truth/segments.csv").set_index(["subject_id", "segment"])[["r12", "r22", "r32"]]


def knee_t6_table(root, test: str = "T6") -> pd.DataFrame:
    """Plane fit vs knee hinge vs truth on the labelled walking test (module notes)."""
    study = load_study(root, load_recordings=False)
    truth = read_true_calibrations(root)
    labelled = calibrate_study(study, reduce_study(study))
    sensors = study.sensors.set_index("sensor_id")
    knee_axes = _knee_axes(root)
    rows = []
    for subject_id in study.subjects["subject_id"]:
        table = study.recordings
        recordings = table[(table["subject_id"] == subject_id) & (table["test"] == test)]
        for thigh, shank in knee_pairs(study):
            units = []
            for row in recordings.itertuples():  # a few recordings
                recording = study.load_recording(subject_id, test, int(row.repetition))
                found = find_candidates(recording.acc[shank], recording.gyr[shank], recording.sampling_rate_hz)
                windows = [(u.bout.start, u.bout.stop) for u in found.units if u.kind == "stride"]
                units.append(pair_units(recording.acc[thigh], recording.gyr[thigh], recording.acc[shank],
                                        recording.gyr[shank], recording.sampling_rate_hz, windows))
            axis = joint_axis([g for u in units for g in u.gyr_a], [g for u in units for g in u.gyr_b])
            for sensor_id, found_axis, resampled in ((thigh, axis.axis_a, axis.resampled_a),
                                                     (shank, axis.axis_b, axis.resampled_b)):
                plane = labelled.full(subject_id, sensor_id, test)
                true = truth[(subject_id, sensor_id)]
                signed = found_axis * np.sign(found_axis @ study.right_axis_vector(sensor_id))
                hinge, spread = hinge_calibration(plane.vertical, signed, resampled=resampled, n_units=axis.n_units)
                knee = knee_axes.loc[(subject_id, sensors.loc[sensor_id, "model_segment"])].to_numpy(float).copy()
                knee[2] = 0.0
                rows.append({
                    "subject_id": subject_id, "sensor_id": sensor_id, "segment": sensors.loc[sensor_id, "segment"],
                    "hinge_total_deg": float(angle_between(hinge.matrix, true)),
                    "hinge_heading_deg": float(heading_angle_deg(hinge.matrix @ true.T)),
                    "plane_total_deg": float(angle_between(plane.matrix, true)),
                    "plane_heading_deg": float(heading_angle_deg(plane.matrix @ true.T)),
                    "hinge_bound_deg": spread.total_deg,
                    "hinge_vs_knee_axis_deg": float(vector_angle_deg(true @ hinge.matrix[1], knee)),
                    "posture_deg": float(vector_angle_deg(knee, [0.0, 1.0, 0.0])),
                    "n_units": axis.n_units, "excitation": axis.excitation, "residual_ratio": axis.residual_ratio,
                    "correlation": axis.correlation})
    return pd.DataFrame(rows)


def free_living_table(root, *, sign: str = "hint") -> pd.DataFrame:
    """Every recording unlabelled: coverage and error of thighs and shanks per hinge mode."""
    study = load_study(root, load_recordings=False)
    truth = read_true_calibrations(root)
    legs = list(study.sensors[study.sensors["segment"].isin(JOINTS["knee"])]["sensor_id"])
    subject_ids = list(study.subjects["subject_id"])
    found, keys, paired = _find_study_candidates(study, subject_ids, legs, transitions=True, progress=False,
                                                 pairs=knee_pairs(study, legs))
    single = _judge_study(study, found, keys, AutoOptions(), sign)
    tables = []
    for mode in HINGE_MODES:  # four modes, judged on the same candidates
        autos = single if mode == "off" else _with_hinge(single, paired, mode, sign)
        summary, _ = auto_accuracy([autos], truth, labelled=False)
        tables.append(summary.assign(method=f"hinge={mode} ({sign})"))
    return pd.concat(tables, ignore_index=True)


def test_knee_t6_table_on_rigid_segments_is_the_standing_posture(tmp_path):
    """Rigid segments, exact hinge: the hinge's error to the truth is exactly the posture's leg rotation."""
    root = generate_study(tmp_path / "rigid", SimulationOptions(n_subjects=1, repetitions=2, tests=("T6",)).rigid())
    table = knee_t6_table(root)
    assert len(table) == 8 and set(table["segment"]) == {"thigh", "shank"}
    assert (table["hinge_vs_knee_axis_deg"] < 0.1).all()
    np.testing.assert_allclose(table["hinge_heading_deg"], table["posture_deg"], atol=0.1)
    assert (table["residual_ratio"] < 1e-3).all()


@pytest.mark.slow
def test_free_living_table_has_every_mode(tmp_path):
    root = generate_study(tmp_path / "walk", SimulationOptions(n_subjects=1, repetitions=2, tests=("T6",)))
    table = free_living_table(root)
    assert set(table["method"]) == {f"hinge={mode} (hint)" for mode in HINGE_MODES}
    by = table.set_index(["method", "segment"])
    for segment in ("thigh", "shank"):  # the hinge never loses a calibrated sensor
        assert by.loc[("hinge=always (hint)", segment), "n_calibrated"] >= by.loc[("hinge=off (hint)", segment),
                                                                                  "n_calibrated"]


def main(argv: list[str]) -> None:
    """Print both tables' summaries for the study in ``argv[0]`` (default ``data/kong2016-sim``)."""
    root = argv[0] if argv else "data/kong2016-sim"
    pd.set_option("display.width", 200)
    t6 = knee_t6_table(root)
    columns = ["hinge_total_deg", "hinge_heading_deg", "plane_total_deg", "plane_heading_deg", "hinge_bound_deg",
               "hinge_vs_knee_axis_deg", "posture_deg"]
    print("T6 walking, labelled (median / max over subjects and sensors):")
    print(t6.groupby("segment")[columns].agg(["median", "max"]).round(2).to_string())
    print()
    for sign in ("hint", "rules"):
        table = free_living_table(root, sign=sign)
        print(table[["segment", "method", "n", "n_calibrated", "n_sign_resolved", "median_error_deg",
                     "max_error_deg"]].round(2).to_string(index=False))


if __name__ == "__main__":
    main(sys.argv[1:])
