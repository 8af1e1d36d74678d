"""Validation of the bootstrap bounds on a simulated study (slow).

Two checks, on one simulated subject with 6 repetitions of every test:

* split half (asserted): the calibration from repetitions {1, 2, 3} against the one from
  {4, 5, 6} of every (sensor, Tex).  Both share every error common to the repetitions
  (soft tissue, toe-out, the quiet-stance vertical), so their difference is the
  repetition-to-repetition spread alone, which is what the bootstrap claims to bound.
  Under exchangeable, normal unit deviations each half's bound covers its own error with
  probability 0.95 (small-sample factor), and ``|e_A - e_B| <= sqrt(b_A^2 + b_B^2)`` then
  holds with probability at least 0.95 (each bound is an inflated t-type bound; their
  quadrature sum covers the difference of two independent such errors at least as often).
  With K calibrations the share may fall 3 binomial SE below: ``0.95 - 3 sqrt(0.0475 / K)``
  (0.86 for K = 54).  The plain bootstrap (no small-sample factor) covers about 65 % here.
* truth, precision (reported): the calibration from all repetitions against the simulator's
  true ``0_iR``.  The bootstrap cannot see errors common to all repetitions, so this
  coverage is below nominal wherever such a bias dominates.
* truth, accuracy (asserted outside thighs): the accuracy bound (precision and the model
  term in quadrature, :mod:`analysis.method.uncertainty`) of the requirement-meeting
  calibrations covers the true error at least at the target 90 %, less 3 binomial SE, and
  more often than the precision bound alone.

``python -m tests.method.test_uncertainty_study <study>`` prints both coverage tables
per segment for any simulated study (the numbers of the report).
"""

from __future__ import annotations

import sys

import numpy as np
import pandas as pd
import pytest

from analysis.layout import load_study
from analysis.method.rotations import angle_between
from analysis.method.uncertainty import calibration_uncertainty, uncertainty_coverage
from analysis.simulate.cohort import SimulationOptions, generate_study
from analysis.study.objectives import calibrate_study
from analysis.study.reduce import reduce_study
from analysis.study.truth import accuracy_table, read_true_calibrations

OPTIONS = SimulationOptions(n_subjects=1, repetitions=6)


def _calibrations(study):
    return calibrate_study(study, reduce_study(study))


def split_half_rows(calibrations, *, small_sample: bool = True) -> pd.DataFrame:
    """One row per (subject, sensor, Tex): the angle between the halves' calibrations and its bound."""
    segments = calibrations.study.sensors.set_index("sensor_id")["segment"]
    rows = []
    for key in sorted(calibrations.subsets):
        if calibrations.full(*key) is None:
            continue
        subsets = calibrations.subsets[key]
        half = len(subsets.labels) // 2
        if half < 2:
            continue
        bounds, matrices = [], []
        for labels in (subsets.labels[:half], subsets.labels[half:]):
            result = calibration_uncertainty(subsets.vertical, [subsets.moments[label] for label in labels],
                                             right_axis=subsets.right_axis, small_sample=small_sample)
            bounds.append(result.total_deg)
            matrices.append(result.calibration.matrix)
        rows.append({"subject_id": key[0], "sensor_id": key[1], "tex": key[2], "segment": segments[key[1]],
                     "difference_deg": float(angle_between(*matrices)), "bound_deg": float(np.hypot(*bounds))})
    return pd.DataFrame(rows)


def truth_rows(calibrations, truth) -> pd.DataFrame:
    """One row per (subject, sensor, Tex): the full calibration's true error and its stated bound."""
    segments = calibrations.study.sensors.set_index("sensor_id")["segment"]
    rows = []
    for key in sorted(calibrations.subsets):
        full = calibrations.full(*key)
        if full is None:
            continue
        subsets = calibrations.subsets[key]
        result = calibration_uncertainty(subsets.vertical, [subsets.moments[label] for label in subsets.labels],
                                         right_axis=subsets.right_axis)
        rows.append({"subject_id": key[0], "sensor_id": key[1], "tex": key[2], "segment": segments[key[1]],
                     "error_deg": float(angle_between(full.matrix, truth[key[:2]])),
                     "bound_deg": result.total_deg, "heading_deg": result.heading_deg, "n_units": result.n_units,
                     "accuracy_bound_deg": result.accuracy_total_deg, "model_deg": result.model_deg,
                     "meets_requirements": bool(full.meets_sagittal and full.meets_range_of_motion
                                                and full.meets_pitch is not False)})
    return pd.DataFrame(rows)


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    root = generate_study(tmp_path_factory.mktemp("uncertainty") / "sim", OPTIONS)
    study = load_study(root)
    return study, _calibrations(study), read_true_calibrations(root)


@pytest.mark.slow
def test_split_half_coverage(simulated):
    _, calibrations, _ = simulated
    rows = split_half_rows(calibrations)
    k = len(rows)
    assert k >= 40
    coverage = uncertainty_coverage(rows.difference_deg, rows.bound_deg).loc["all", "coverage"]
    assert coverage >= 0.95 - 3.0 * np.sqrt(0.95 * 0.05 / k)


@pytest.mark.slow
def test_truth_rows_agree_with_the_accuracy_table(simulated):
    _, calibrations, truth = simulated
    rows = truth_rows(calibrations, truth)
    accuracy = accuracy_table(calibrations, truth)
    np.testing.assert_allclose(rows.error_deg.to_numpy(), accuracy.angle_deg.to_numpy(), atol=1e-9)
    # one quiet stance per sensor: every resample shares the vertical, the bound is a pure heading
    np.testing.assert_allclose(rows.bound_deg, rows.heading_deg, rtol=1e-9)
    table = uncertainty_coverage(rows.error_deg, rows.bound_deg, rows.segment)
    assert table.loc["all", "n"] == len(rows) and set(rows.segment) <= set(table.index)


def _accuracy_coverage(simulated, thighs: bool, column: str = "accuracy_bound_deg") -> tuple[float, int]:
    _, calibrations, truth = simulated
    rows = truth_rows(calibrations, truth)
    rows = rows[rows.meets_requirements & ((rows.segment == "thigh") == thighs)]
    table = uncertainty_coverage(rows.error_deg, rows[column])
    return float(table.loc["all", "coverage"]), int(table.loc["all", "n"])


@pytest.mark.slow
def test_accuracy_bound_covers_the_true_error_outside_thighs(simulated):
    # the target: the 95 % bound at least the true error in 90-98 % of calibrations,
    # with the binomial tolerance of the split-half test (3 SE of a share of 0.9)
    coverage, k = _accuracy_coverage(simulated, thighs=False)
    assert k >= 30
    assert coverage >= 0.90 - 3.0 * np.sqrt(0.9 * 0.1 / k)
    precision, _ = _accuracy_coverage(simulated, thighs=False, column="bound_deg")
    assert precision < coverage  # the model term is what brings the coverage up
    # thighs: the simulated soft tissue (seated deformation, sliding with the knee angle) bends both planes
    # alike, which the model term cannot see: 57 % coverage on the default study (README), not asserted here


def main(argv: list[str]) -> None:
    """Print the split-half and truth coverage per segment of a simulated study."""
    study = load_study(argv[0])
    calibrations = _calibrations(study)
    pd.set_option("display.width", 200)
    pd.set_option("display.max_columns", 20)
    halves = split_half_rows(calibrations)
    print("split half (repetition-to-repetition spread only):")
    print(uncertainty_coverage(halves.difference_deg, halves.bound_deg, halves.segment).round(3))
    rows = truth_rows(calibrations, read_true_calibrations(study.root))
    print("\nagainst the truth (all repetitions), precision bound:")
    print(uncertainty_coverage(rows.error_deg, rows.bound_deg, rows.segment).round(3))
    print(uncertainty_coverage(rows.error_deg, rows.bound_deg, rows.tex).round(3))
    meeting = rows[rows.meets_requirements]
    print("\nagainst the truth, accuracy bound (precision + model term), requirement-meeting calibrations:")
    print(uncertainty_coverage(meeting.error_deg, meeting.accuracy_bound_deg, meeting.segment).round(3))
    print(uncertainty_coverage(meeting.error_deg, meeting.accuracy_bound_deg, meeting.tex).round(3))
    print("precision bound, same calibrations:",
          uncertainty_coverage(meeting.error_deg, meeting.bound_deg).loc["all", "coverage"].round(3))


if __name__ == "__main__":
    main(sys.argv[1:])
