"""Studies smaller than the paper's, for the tests of issue 12 (and by hand: ``python -m tests.study.small_studies``).

A small study is a simulated cohort (:func:`analysis.simulate.cohort.generate_study`) with
fewer subjects, repetitions or tests, optionally cut down afterwards to a subset of its
sensors (rows of ``sensors.csv`` dropped *and* their six columns dropped from every
recording, since the loader refuses a file with columns of sensors it does not know) or
without some tests' recordings (rows of ``recordings.csv`` and their files removed, e.g. no
quiet stance).  The cut is applied to a freshly generated folder, never to an input.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from analysis.layout import write_metadata_table, write_recording
from analysis.simulate.cohort import SimulationOptions, generate_study


@dataclass(frozen=True)
class SmallStudy:
    """How to make one small study.

    Attributes
    ----------
    name
        Folder name (and the pytest id).
    n_subjects, repetitions, tests
        The simulation's (``tests`` are the motion tests; T0 is always simulated).
    keep_sensor
        ``sensors.csv`` row -> keep it; ``None`` keeps every sensor.
    drop_tests
        Tests whose recordings are removed after the simulation (``("T0",)``: no quiet stance).
    """

    name: str
    n_subjects: int = 1
    repetitions: int = 3
    tests: tuple[str, ...] = ("T1", "T2", "T3", "T4", "T5", "T6")
    keep_sensor: Callable[[pd.Series], bool] | None = None
    drop_tests: tuple[str, ...] = ()

    def options(self) -> SimulationOptions:
        """The simulation options (the default artefacts; seeded by the default seed)."""
        return SimulationOptions(n_subjects=self.n_subjects, repetitions=self.repetitions, tests=self.tests)


def _right_side_no_feet(row: pd.Series) -> bool:
    return row["side"] != "left" and row["segment"] != "foot"


def _frontal_only(row: pd.Series) -> bool:
    return row["set"] == "frontal"


#: The small studies the tests run the paper's tables on (each generated in a few seconds).
SMALL_STUDIES: dict[str, SmallStudy] = {s.name: s for s in (
    SmallStudy("one-subject-3reps", n_subjects=1, repetitions=3),
    SmallStudy("two-subjects-no-T3", n_subjects=2, repetitions=4, tests=("T1", "T5", "T6")),
    SmallStudy("one-subject-T0-T6", n_subjects=1, repetitions=5, tests=("T6",)),
    SmallStudy("right-side-no-feet", n_subjects=2, repetitions=2, tests=("T1", "T4", "T6"),
               keep_sensor=_right_side_no_feet),
    SmallStudy("frontal-set-only", n_subjects=2, repetitions=3, tests=("T1", "T5"), keep_sensor=_frontal_only),
)}

#: A study without quiet stance: the paper's pipeline must refuse it (the automatic one accepts it).
NO_T0 = SmallStudy("no-T0", n_subjects=2, repetitions=2, tests=("T1", "T6"), drop_tests=("T0",))


def make_small_study(spec: SmallStudy, out_dir: str | Path) -> Path:
    """Write the small study ``spec`` to ``out_dir`` (which must not exist) and return it."""
    out_dir = generate_study(out_dir, spec.options())
    if spec.keep_sensor is not None:
        _keep_sensors(out_dir, spec.keep_sensor)
    if spec.drop_tests:
        _drop_tests(out_dir, spec.drop_tests)
    return out_dir


def _keep_sensors(root: Path, keep: Callable[[pd.Series], bool]) -> None:
    sensors = pd.read_csv(root / "sensors.csv", dtype=str, keep_default_na=False)
    kept = sensors[sensors.apply(keep, axis=1)]
    dropped = set(sensors["sensor_id"]) - set(kept["sensor_id"])
    write_metadata_table(root / "sensors.csv", kept)
    recordings = pd.read_csv(root / "recordings.csv", dtype=str)
    for file in recordings["file"]:
        frame = pd.read_parquet(root / file)
        write_recording(root / file, {name: frame[name].to_numpy() for name in frame.columns
                                      if name.split(".")[0] not in dropped})


def _drop_tests(root: Path, tests: tuple[str, ...]) -> None:
    recordings = pd.read_csv(root / "recordings.csv", dtype=str)
    gone = recordings["test"].isin(tests)
    for file in recordings.loc[gone, "file"]:
        (root / file).unlink()
    write_metadata_table(root / "recordings.csv", recordings[~gone])


def main(argv: list[str] | None = None) -> int:
    """Write small studies by name (default all) under ``--out`` (default ``data/``)."""
    parser = argparse.ArgumentParser(prog="python -m tests.study.small_studies", description=__doc__.splitlines()[0])
    parser.add_argument("names", nargs="*", default=[*SMALL_STUDIES, NO_T0.name])
    parser.add_argument("--out", type=Path, default=Path("data"))
    args = parser.parse_args(argv)
    specs = {**SMALL_STUDIES, NO_T0.name: NO_T0}
    for name in args.names:
        print(make_small_study(specs[name], args.out / f"small-{name}"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
