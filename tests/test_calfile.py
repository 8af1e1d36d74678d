"""The calibration file (:mod:`analysis.calfile`): a known calibration round-trips, every broken
document is refused naming where, and the hand-written validation agrees with the JSON Schema."""

from __future__ import annotations

import copy
import json
import subprocess
from datetime import UTC, datetime, timedelta, timezone
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from analysis.calfile import (
    UNCERTAINTY_NOT_COMPUTED,
    calibration_entry,
    file_record,
    read_calibration_file,
    refused_entry,
    software_record,
    write_calibration_file,
)
from analysis.errors import InputError
from analysis.frames import STANDARD_GRAVITY_M_S2
from analysis.method.calibration import calibrate

SCHEMA = Path(__file__).resolve().parents[1] / "schemas" / "calibration.schema.json"
CREATED = datetime(2024, 5, 6, 7, 8, 9, tzinfo=UTC)


def known_calibration(seed: int = 1):
    """A sensor mounted at a random rotation ``R`` (body <- sensor), bowing about body y."""
    rng = np.random.default_rng(seed)
    matrix = Rotation.random(random_state=rng).as_matrix()
    up_body = np.array([0.0, 0.0, -STANDARD_GRAVITY_M_S2])  # specific force at rest points up (-z)
    static = np.tile(matrix.T @ up_body, (50, 1))
    pitch = np.radians(np.linspace(0, 60, 200))
    bow_body = STANDARD_GRAVITY_M_S2 * np.column_stack([np.sin(pitch), np.zeros_like(pitch), -np.cos(pitch)])
    motion = bow_body @ matrix  # rows: (matrix.T @ a_body)^T
    return matrix, calibrate(static, motion, right_axis=matrix[1])


def document(tmp_path: Path) -> tuple[Path, np.ndarray]:
    matrix, cal = known_calibration()
    path = tmp_path / "cal.json"
    source = tmp_path / "sensors.csv"
    source.write_text("sensor_id\nchest\n")
    write_calibration_file(
        path,
        study={"name": "s", "path": tmp_path.as_posix()},
        inputs=[file_record(source, tmp_path)],
        options={"calibration": {}, "static_test": "T0", "motion_tests": ["T1"]},
        calibrations=[
            calibration_entry("S1", "chest", cal, repetitions=[("T1", 1), ("T1", 2)],
                              sensor={"segment": "chest", "side": "none", "right_axis": "+y"}),
            refused_entry("S1", "foot", "motion: no predominant plane", repetitions=[("T1", 1)]),
        ],
        created=CREATED,
        software={"name": "analysis", "version": "0", "git_commit": None},
    )
    return path, matrix


def test_known_calibration_is_recovered_and_round_trips_exactly(tmp_path):
    path, matrix = document(tmp_path)
    cal = read_calibration_file(path)
    np.testing.assert_allclose(cal.matrix("S1", "chest"), matrix, atol=1e-9)  # the method found R
    _, original = known_calibration()
    np.testing.assert_array_equal(cal.matrix("S1", "chest"), original.matrix)  # JSON floats are exact
    assert cal.matrix("S1", "foot") is None and cal.matrix("S2", "chest") is None
    doc = cal.document
    assert doc["created"] == "2024-05-06T07:08:09Z"
    chest = cal.entry("S1", "chest")
    assert chest["uncertainty_deg"] == {"heading": None, "total": None, "reason": UNCERTAINTY_NOT_COMPUTED}
    assert chest["quality"]["n_repetitions"] == 1 and chest["requirements"]["meets_requirements"] is True
    assert chest["sign_rule"] == "right_axis" and chest["tests_used"] == ["T1"]
    assert cal.entry("S1", "foot")["reason"] == "motion: no predominant plane"


def test_written_file_is_deterministic(tmp_path):
    first, _ = document(tmp_path)
    text = first.read_text()
    second, _ = document(tmp_path)
    assert second.read_text() == text


def test_input_record_hash(tmp_path):
    source = tmp_path / "a" / "x.csv"
    source.parent.mkdir()
    source.write_bytes(b"abc")
    record = file_record(source, tmp_path)
    assert record == {"path": "a/x.csv", "bytes": 3,
                      "sha256": "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"}


def test_non_finite_numbers_are_written_as_null(tmp_path):
    path, _ = document(tmp_path)
    doc = json.loads(path.read_text())
    _, cal = known_calibration()
    entry = calibration_entry("S1", "x", cal, repetitions=[("T1", 1)])
    entry["quality"]["planarity_ratio"] = float("nan")
    write_calibration_file(path, study=doc["study"], inputs=doc["inputs"], options=doc["options"],
                           calibrations=[entry], created=CREATED)
    assert read_calibration_file(path).entry("S1", "x")["quality"]["planarity_ratio"] is None


def test_created_is_utc(tmp_path):
    path, _ = document(tmp_path)
    doc = json.loads(path.read_text())
    local = CREATED.astimezone(timezone(timedelta(hours=2)))
    write_calibration_file(path, study=doc["study"], inputs=doc["inputs"], options=doc["options"],
                           calibrations=doc["calibrations"], created=local)
    assert json.loads(path.read_text())["created"] == "2024-05-06T07:08:09Z"


def test_software_record_names_the_checkout_commit():
    record = software_record()
    assert record["name"] == "analysis"
    root = Path(__file__).resolve().parents[1]
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True,
                              check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        head = None
    assert record["git_commit"] == head


def _mutations():
    """(name, change to the document, fragment of the error, whether JSON Schema can see it)."""
    def at(index, key, value):
        def change(doc):
            doc["calibrations"][index][key] = value
        return change

    def top(key, value):
        def change(doc):
            doc[key] = value
        return change

    def drop(key):
        def change(doc):
            del doc["calibrations"][0][key]
        return change

    def duplicate(doc):
        doc["calibrations"].append(copy.deepcopy(doc["calibrations"][0]))

    def negative_uncertainty(doc):
        doc["calibrations"][0]["uncertainty_deg"]["heading"] = -1.0

    def negative_accuracy(doc):
        doc["calibrations"][0]["uncertainty_deg"]["accuracy_total"] = -0.5

    def bad_sha(doc):
        doc["inputs"][0]["sha256"] = "xyz"

    reflection = np.diag([1.0, 1.0, -1.0]).tolist()
    sheared = [[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    return [
        ("format", top("format", "other"), "format", True),
        ("version", top("format_version", 2), "format_version", True),
        ("created", top("created", "yesterday"), "created", True),
        ("created_not_utc", top("created", "2024-05-06T07:08:09+02:00"), "UTC", True),
        ("sha", bad_sha, "sha256", True),
        ("status", at(0, "status", "maybe"), "status", True),
        ("missing_field", drop("uncertainty_deg"), "uncertainty_deg", True),
        ("matrix_shape", at(0, "matrix", [[1, 0], [0, 1]]), "3x3", True),
        ("matrix_reflection", at(0, "matrix", reflection), "proper rotation", False),
        ("matrix_not_orthogonal", at(0, "matrix", sheared), "proper rotation", False),
        ("refused_with_matrix", at(1, "matrix", np.eye(3).tolist()), "no matrix", True),
        ("refused_without_reason", at(1, "reason", ""), "must say why", True),
        ("calibrated_without_matrix", at(0, "matrix", None), "matrix", True),
        ("negative_uncertainty", negative_uncertainty, "uncertainty_deg.heading", True),
        ("negative_accuracy", negative_accuracy, "uncertainty_deg.accuracy_total", True),
        ("empty_id", at(0, "sensor_id", ""), "sensor_id", True),
        ("duplicate", duplicate, "duplicate", False),
    ]


@pytest.mark.parametrize("name, change, fragment, schema_sees", _mutations(), ids=[m[0] for m in _mutations()])
def test_broken_documents_are_refused_naming_the_problem(tmp_path, name, change, fragment, schema_sees):
    path, _ = document(tmp_path)
    doc = json.loads(path.read_text())
    change(doc)
    path.write_text(json.dumps(doc))
    with pytest.raises(InputError) as error:
        read_calibration_file(path)
    assert str(path) in str(error.value) and fragment in str(error.value)
    jsonschema = pytest.importorskip("jsonschema")
    validator = jsonschema.Draft202012Validator(json.loads(SCHEMA.read_text()))
    assert validator.is_valid(doc) is not schema_sees  # the schema catches what it can express


def test_valid_document_satisfies_the_schema(tmp_path):
    jsonschema = pytest.importorskip("jsonschema")
    path, _ = document(tmp_path)
    schema = json.loads(SCHEMA.read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    jsonschema.Draft202012Validator(schema).validate(json.loads(path.read_text()))


def test_writer_refuses_an_invalid_document_and_leaves_the_old_file(tmp_path):
    path, _ = document(tmp_path)
    text = path.read_text()
    doc = json.loads(text)
    with pytest.raises(InputError, match="duplicate"):
        write_calibration_file(path, study=doc["study"], inputs=doc["inputs"], options=doc["options"],
                               calibrations=doc["calibrations"] * 2, created=CREATED)
    assert path.read_text() == text
    with pytest.raises(InputError, match="reason"):
        refused_entry("S1", "x", "  ")


def test_unreadable_and_non_json_files(tmp_path):
    with pytest.raises(InputError, match="cannot read"):
        read_calibration_file(tmp_path / "missing.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(InputError, match="not JSON"):
        read_calibration_file(bad)


def test_the_schema_lists_every_calibration_option_value():
    """The schema is a second copy of the options' values: it must list each (issue 11 added some)."""
    from dataclasses import fields

    from analysis.method.calibration import (
        PLANE_SOURCES,
        REPETITION_WEIGHTINGS,
        REQUIREMENT_SETS,
        SIGN_RULES,
        STATIC_ESTIMATORS,
        CalibrationOptions,
    )

    schema = json.loads(SCHEMA.read_text())
    options = schema["properties"]["options"]["properties"]["calibration"]["properties"]
    assert set(options) == {f.name for f in fields(CalibrationOptions)}
    assert options["plane_source"]["enum"] == list(PLANE_SOURCES)
    assert options["repetition_weighting"]["enum"] == list(REPETITION_WEIGHTINGS)
    assert options["static_estimator"]["enum"] == list(STATIC_ESTIMATORS)
    assert options["sign_rule"]["enum"] == [*SIGN_RULES, None]
    assert options["requirements"]["enum"] == list(REQUIREMENT_SETS)
