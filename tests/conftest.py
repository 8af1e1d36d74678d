"""Fixtures shared by the test modules (pytest finds them here without an import)."""

import shutil
from pathlib import Path

import pytest
from hypothesis import settings

# Property tests draw the same examples on every run (a function of the test, no example database), so
# that a run of `make test` is repeatable: a failure found once is found again, never a flake in CI.
settings.register_profile("repeatable", derandomize=True, database=None)
settings.load_profile("repeatable")

#: The tiny hand-made study of data/README.md (``tests/data/make_example_study.py`` writes it).
EXAMPLE = Path(__file__).resolve().parent / "data" / "example_study"


@pytest.fixture
def study_dir(tmp_path: Path) -> Path:
    """A private copy of the example study, free to corrupt."""
    root = tmp_path / "example_study"
    shutil.copytree(EXAMPLE, root)
    return root
