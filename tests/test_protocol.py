"""The protocol vocabulary and the extraction table derived from the paper's Table 2."""

import pytest

from analysis import protocol
from analysis.paper import published


def test_tests_and_segments():
    assert protocol.TESTS == ("T0", "T1", "T2", "T3", "T4", "T5", "T6")
    assert set(protocol.STANDARD_TESTS) | set(protocol.CALIBRATION_TESTS) == set(protocol.MOTION_TESTS)
    assert not set(protocol.STANDARD_TESTS) & set(protocol.CALIBRATION_TESTS)
    assert protocol.UPPER_BODY + protocol.LOWER_BODY == protocol.SEGMENTS
    assert set(protocol.TEST_DESCRIPTIONS) == set(protocol.TESTS)


def test_extraction_is_table2():
    extraction = protocol.paper_extraction()
    # the paper's Table 2 as printed (Section 2.3), written out by site
    assert dict(extraction) == {
        ("head", "none"): ("T1", "T2", "T3"),
        ("chest", "none"): ("T1", "T2", "T3"),
        ("waist", "none"): ("T1", "T2", "T3"),
        ("thigh", "right"): ("T3", "T5", "T6"),
        ("thigh", "left"): ("T3", "T5", "T6"),
        ("shank", "right"): ("T4", "T5", "T6"),
        ("shank", "left"): ("T4", "T5", "T6"),
        ("foot", "right"): ("T4", "T5", "T6"),
        ("foot", "left"): ("T4", "T5", "T6"),
    }
    # and cell by cell against the published frame, both ways
    table = published.table2()
    for row in table.itertuples():
        assert (row.test in extraction[(row.segment, row.side)]) == row.resettable
    with pytest.raises(TypeError):
        extraction[("head", "none")] = ()  # read-only


def test_drivers_cover_the_motion_tests():
    assert set(protocol.PAPER_SEGMENTATION_DRIVERS) == set(protocol.MOTION_TESTS)
    assert set(protocol.DEFAULT_SEGMENTATION_DRIVERS) == set(protocol.MOTION_TESTS) | set(protocol.BOX_TESTS)
    for test in ("T4", "T5"):
        assert protocol.PAPER_SEGMENTATION_DRIVERS[test]["left"] == (("shank", "left"),)
    for pair in protocol.SEGMENT_PAIRS.values():
        assert pair[0] in protocol.SEGMENTS and pair[1] in protocol.SEGMENTS
        assert set(pair[2]) <= set(protocol.MOTION_TESTS)
