"""Where the simulated T3 (sit-to-stand) thigh error comes from (issue 10: the foot drift).

In the simulated T3 the two ankles drift about 15 cm apart (the strict xfail of
``tests/simulate/test_protocol.py``), and the paper blames its own T3 thigh discrepancy on a
changing foot distance.  The same cohort is simulated four ways and calibrated from T3:

* full (soft tissue, device errors, every coordinate);
* without soft tissue;
* rigid (no soft tissue, no device errors);
* rigid and sagittal only (every out-of-plane coordinate held at zero: no foot drift, no hip
  rotation or abduction).

``python -m tests.simulate.test_t3_error_sources`` prints the median error per segment for
5 subjects x 5 repetitions (the README's numbers); the test runs 2 x 3.
"""

from __future__ import annotations

import sys
import tempfile
from dataclasses import replace
from pathlib import Path

import pandas as pd
import pytest

from analysis.layout import load_study
from analysis.simulate.cohort import SimulationOptions, generate_study
from analysis.study.objectives import calibrate_study
from analysis.study.reduce import reduce_study
from analysis.study.truth import accuracy_table, read_true_calibrations


def variants(base: SimulationOptions) -> dict[str, SimulationOptions]:
    """The four simulations of the module notes."""
    return {"full": base, "no soft tissue": replace(base, soft_tissue=False), "rigid": base.rigid(),
            "rigid, sagittal only": base.sagittal()}


def t3_errors(folder: Path, base: SimulationOptions) -> pd.DataFrame:
    """Median error (deg) of the T3 calibrations against the truth: variant x segment."""
    rows = []
    for k, (name, options) in enumerate(variants(base).items()):
        root = generate_study(folder / f"v{k}", options)
        study = load_study(root)
        accuracy = accuracy_table(calibrate_study(study, reduce_study(study)), read_true_calibrations(root))
        for segment, group in accuracy[accuracy["tex"] == "T3"].groupby("segment"):
            rows.append({"variant": name, "segment": segment, "median_error_deg": group["angle_deg"].median()})
    return pd.DataFrame(rows).pivot(index="variant", columns="segment", values="median_error_deg").loc[
        list(variants(base))]


@pytest.mark.slow
def test_the_t3_thigh_error_is_soft_tissue_not_foot_drift(tmp_path):
    table = t3_errors(tmp_path, SimulationOptions(n_subjects=2, repetitions=3, tests=("T3",)))
    # the method itself is exact when every motion is sagittal (no drift, no out-of-plane motion)
    assert (table.loc["rigid, sagittal only"] < 0.1).all()
    # out-of-plane kinematics (foot drift included) leave a few degrees; soft tissue the rest
    thigh = table["thigh"]
    assert thigh["rigid"] < 0.5 * thigh["full"]
    assert abs(thigh["no soft tissue"] - thigh["rigid"]) < 1.0  # device errors matter little


def main() -> None:
    """Print the table for the default cohort size."""
    with tempfile.TemporaryDirectory() as folder:
        table = t3_errors(Path(folder), SimulationOptions(n_subjects=5, repetitions=5, tests=("T3",)))
    print(table.round(2).to_string())


if __name__ == "__main__":
    main()
    sys.exit(0)
