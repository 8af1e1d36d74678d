"""One check that two reductions are identical, field by field, without naming the fields of ``MotionMoments``.

Used by the tests of the cache (:mod:`analysis.study.cache`) and of the parallel reduction
(:mod:`analysis.study.parallel`): a cached or parallel ``ReducedStudy`` must equal the serial
one exactly (same keys in the same order, same dtypes and shapes, bit-identical values).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from analysis.study.reduce import ReducedStudy


def assert_same_value(a, b, where: str) -> None:
    """Assert ``a`` and ``b`` are identical: arrays bit for bit, dataclasses field by field, containers item by item."""
    assert type(a) is type(b), f"{where}: {type(a).__name__} vs {type(b).__name__}"
    if isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape, f"{where}: {a.dtype}{a.shape} vs {b.dtype}{b.shape}"
        assert np.array_equal(a, b, equal_nan=True), f"{where}: values differ"
    elif dataclasses.is_dataclass(a):
        for field in dataclasses.fields(a):
            assert_same_value(getattr(a, field.name), getattr(b, field.name), f"{where}.{field.name}")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), f"{where}: {len(a)} vs {len(b)} items"
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same_value(x, y, f"{where}[{i}]")
    elif isinstance(a, dict):
        assert list(a) == list(b), f"{where}: keys differ"
        for key in a:
            assert_same_value(a[key], b[key], f"{where}[{key!r}]")
    elif isinstance(a, float):
        assert a == b or (np.isnan(a) and np.isnan(b)), f"{where}: {a!r} vs {b!r}"
    else:
        assert a == b, f"{where}: {a!r} vs {b!r}"


def assert_same_reduction(a: ReducedStudy, b: ReducedStudy) -> None:
    """Assert two reductions are identical: keys in the same order, every value bit for bit."""
    for name in ("verticals", "moments", "active_fraction"):
        mine, theirs = dict(getattr(a, name)), dict(getattr(b, name))
        assert list(mine) == list(theirs), f"{name}: keys differ (or their order)"
        for key in mine:
            assert_same_value(mine[key], theirs[key], f"{name}[{key!r}]")
