"""What the process may use of the machine: the one rule for the default number of workers."""

import os

import pytest

from analysis import machine


def test_usable_cores_are_this_process_affinity():
    if not hasattr(os, "sched_getaffinity"):
        pytest.skip("no CPU affinity on this system")
    assert machine.usable_cores() == len(os.sched_getaffinity(0)) >= 1


def test_usable_cores_without_affinity_fall_back_to_the_cpu_count(monkeypatch):
    monkeypatch.delattr(os, "sched_getaffinity", raising=False)
    monkeypatch.setattr(os, "cpu_count", lambda: None)
    assert machine.usable_cores() == 1  # unknown: one
    monkeypatch.setattr(os, "cpu_count", lambda: 6)
    assert machine.usable_cores() == 6


def test_the_simulator_defaults_to_the_usable_cores(monkeypatch, tmp_path):
    from analysis.simulate import cohort

    seen = []
    monkeypatch.setattr(cohort, "usable_cores", lambda: 3)
    monkeypatch.setattr(cohort, "_write_cohort", lambda tmp, options, **kwargs: seen.append(kwargs["workers"]))
    cohort.generate_study(tmp_path / "study", cohort.SimulationOptions(n_subjects=1, repetitions=1), workers=None)
    assert seen == [3]
