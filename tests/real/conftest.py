"""Shared by the real-data tests: the example recordings (read once per session) and the
``real_data`` marker, whose tests are skipped, with the reason, when the data sets in
``../shared/datasets`` (:data:`analysis.paths.SHARED_DATASETS`) are absent."""

from __future__ import annotations

import pytest

from analysis import real
from analysis.paths import SHARED_DATASETS

SKIP_REASON = f"shared real data sets not found under {SHARED_DATASETS} (see its README.md)"


def pytest_configure(config):
    config.addinivalue_line("markers", "real_data: needs the real data sets of ../shared/datasets (skipped without)")


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item):
    if item.get_closest_marker("real_data") is not None and not real.available(SHARED_DATASETS):
        pytest.skip(SKIP_REASON)


@pytest.fixture(scope="session")
def opensense():
    return real.read_opensense()


@pytest.fixture(scope="session")
def gaitmap_device():
    return real.read_gaitmap(rotated=False)


@pytest.fixture(scope="session")
def gaitmap_foot():
    return real.read_gaitmap(rotated=True)


@pytest.fixture(scope="session")
def mobgap():
    return [real.read_mobgap(path) for path in real.mobgap_files()]
