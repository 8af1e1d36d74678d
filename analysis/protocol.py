"""The paper's protocol vocabulary, in one place.

Tests, segments, sides, sensor sets, which sensors drive the segmentation of which test,
which test may calibrate which segment, the segment pairs of Objective 2, and the rigid-box
experiment.

Kong et al. 2016, Section 2.2: T0 quiet standing (20 s, once), then five repetitions each of
T1 bowing while standing, T2 bowing while sitting, T3 standing up and sitting down, T4 lifting
the shanks while sitting, T5 swinging the legs while standing and T6 walking straight for 7 m.
T3 and T6 are the *standard* motion tests (found in clinical batteries), T1, T2, T4 and T5 the
movements *designed* for anatomical calibration.  The box experiment (Section 3.1, Tables 4-5)
has two tests, called ``B1`` (rotation about one edge) and ``B2`` (random rotation) here.

Everything else in the package imports these names; nothing types them again.  The extraction
table (which test can reset which site, the paper's Table 2) is derived from the published
table in :mod:`analysis.paper.published` by :func:`paper_extraction`.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import lru_cache
from types import MappingProxyType

__all__ = [
    "MIN_MOTION_SAMPLES",
    "MIN_STATIC_SAMPLES",
    "SEGMENTATION_WINDOW_S",
    "segmentation_window_samples",
    "BOX_SEGMENTATION_DRIVERS",
    "BOX_SEGMENT",
    "BOX_TESTS",
    "CALIBRATION_TESTS",
    "DEFAULT_SEGMENTATION_DRIVERS",
    "LOWER_BODY",
    "MOTION_TESTS",
    "PAPER_SEGMENTATION_DRIVERS",
    "SEGMENTS",
    "SEGMENT_PAIRS",
    "SETS",
    "SIDES",
    "STANDARD_TESTS",
    "STATIC_TEST",
    "TESTS",
    "TEST_DESCRIPTIONS",
    "UPPER_BODY",
    "paper_extraction",
]

# What the paper's method needs from a recording (the method imports these; the layout refuses
# shorter recordings with them, so they sit here, below both).
#: Fewest samples accepted for the quiet-stance vertical.
MIN_STATIC_SAMPLES = 10
#: Fewest samples accepted for the plane fit.
MIN_MOTION_SAMPLES = 10
#: Window of the moving standard deviation of the segmentation, s (paper, Figure 5).
SEGMENTATION_WINDOW_S: float = 0.2


def segmentation_window_samples(window_s: float, sampling_rate_hz: float) -> int:
    """A moving-std window in samples: ``max(1, round(window_s * sampling_rate_hz))``.

    Parameters
    ----------
    window_s : float
        The window, s (:data:`SEGMENTATION_WINDOW_S` for the paper's segmentation).
    sampling_rate_hz : float
        Sampling rate, Hz.

    Returns
    -------
    int
        At least one sample.
    """
    return max(1, round(window_s * sampling_rate_hz))


#: Quiet standing: gives the vertical only (eq. 2).
STATIC_TEST: str = "T0"
#: The motion tests T1-T6, in the paper's order (they give the medial-lateral axis).
MOTION_TESTS: tuple[str, ...] = ("T1", "T2", "T3", "T4", "T5", "T6")
#: Every test of the human protocol.
TESTS: tuple[str, ...] = (STATIC_TEST, *MOTION_TESTS)
#: What the subject does in each test (paper, Section 2.2).
TEST_DESCRIPTIONS: Mapping[str, str] = MappingProxyType({
    "T0": "quiet standing for 20 s",
    "T1": "bowing while standing",
    "T2": "bowing while sitting",
    "T3": "standing up and sitting down on a chair",
    "T4": "lifting the shank while sitting",
    "T5": "swinging the leg while standing",
    "T6": "walking straight for 7 m",
})
#: The standard motion tests of clinical batteries (sit-to-stand, walking).
STANDARD_TESTS: tuple[str, ...] = ("T3", "T6")
#: The movements designed for anatomical calibration.
CALIBRATION_TESTS: tuple[str, ...] = ("T1", "T2", "T4", "T5")

#: Body segments, head to feet (the paper's column order).
SEGMENTS: tuple[str, ...] = ("head", "chest", "waist", "thigh", "shank", "foot")
UPPER_BODY: tuple[str, ...] = ("head", "chest", "waist")
LOWER_BODY: tuple[str, ...] = ("thigh", "shank", "foot")
#: Sides: ``none`` for the midline sensors of the upper body.
SIDES: tuple[str, ...] = ("none", "right", "left")
#: The two sensor sets: the paper's "Frontal/back Set" and "Lateral Set".
SETS: tuple[str, ...] = ("frontal", "lateral")

#: Objective 2's segment pairs (the paper excluded waist and feet, Section 3.2) and the tests
#: the comparison is applied to: ``name -> (segment_a, segment_b, tests)``.
SEGMENT_PAIRS: Mapping[str, tuple[str, str, tuple[str, ...]]] = MappingProxyType({
    "head-chest": ("head", "chest", ("T1", "T2")),
    "thighs-shanks": ("thigh", "shank", ("T5",)),
})

#: The rigid-box experiment's tests: ``name -> description`` (the paper's row labels).
BOX_TESTS: Mapping[str, str] = MappingProxyType({"B1": "around one edge", "B2": "random rotation"})
#: The segment name of every sensor on the box.
BOX_SEGMENT: str = "box"

DriverRules = Mapping[str, Mapping[str, tuple[tuple[str, str], ...]]]


def _frozen_rules(rules: dict[str, dict[str, tuple[tuple[str, str], ...]]]) -> DriverRules:
    return MappingProxyType({test: MappingProxyType(dict(by_side)) for test, by_side in rules.items()})


_BOTH_SHANKS: tuple[tuple[str, str], ...] = (("shank", "left"), ("shank", "right"))
_CHEST: tuple[tuple[str, str], ...] = (("chest", "none"),)

#: The paper's segmentation drivers (Figure 5): ``rules[test][side]`` is the tuple of
#: ``(segment, side)`` pairs of the sensors whose gyroscopes drive the segmentation of a
#: sensor worn on ``side`` during ``test``: T1-T3 the chest; T4, T5 the shank on the same side
#: (both shanks for midline sensors); T6 both shanks, averaged.  T0 is not segmented.
#: Read-only; build a plain ``dict`` of the same shape to pass your own rules.
PAPER_SEGMENTATION_DRIVERS: DriverRules = _frozen_rules({
    **{test: {"left": _CHEST, "right": _CHEST, "none": _CHEST} for test in ("T1", "T2", "T3")},
    **{
        test: {"left": (("shank", "left"),), "right": (("shank", "right"),), "none": _BOTH_SHANKS}
        for test in ("T4", "T5")
    },
    "T6": {"left": _BOTH_SHANKS, "right": _BOTH_SHANKS, "none": _BOTH_SHANKS},
})

#: Drivers of the box experiment: every sensor is on the box, all drive together, averaged.
BOX_SEGMENTATION_DRIVERS: DriverRules = _frozen_rules(
    {test: {"none": ((BOX_SEGMENT, "none"),)} for test in BOX_TESTS}
)

#: The human protocol and the box experiment together (their test names differ).
DEFAULT_SEGMENTATION_DRIVERS: DriverRules = _frozen_rules({
    **{k: dict(v) for k, v in PAPER_SEGMENTATION_DRIVERS.items()},
    **{k: dict(v) for k, v in BOX_SEGMENTATION_DRIVERS.items()},
})


@lru_cache(maxsize=1)
def paper_extraction() -> Mapping[tuple[str, str], tuple[str, ...]]:
    """Which tests may calibrate which site: the paper's Table 2 as ``(segment, side) -> tests``.

    Derived from :func:`analysis.paper.published.table2` (the only place Table 2 is typed in):
    a site may be calibrated from a test where Table 2 prints "Yes".

    Returns
    -------
    Mapping
        Read-only ``(segment, side) -> tuple of tests``, tests in protocol order, sites in the
        segment order (:data:`SEGMENTS`), right before left.
    """
    from analysis.paper.published import table2  # deferred: the paper package imports this module

    table = table2()
    yes = table[table["resettable"]]
    sites = sorted(
        set(zip(table["segment"], table["side"], strict=True)),
        key=lambda site: (SEGMENTS.index(site[0]), SIDES.index(site[1])),
    )
    extraction = {
        site: tuple(
            t for t in MOTION_TESTS
            if ((yes["segment"] == site[0]) & (yes["side"] == site[1]) & (yes["test"] == t)).any()
        )
        for site in sites
    }
    return MappingProxyType(extraction)
