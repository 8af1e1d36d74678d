"""What each table and figure of the paper needs of a study, stated once, and the one writer that says so.

A study smaller than the paper's (one or two subjects, two or three repetitions, a subset of
the sensors or of the tests, no box experiment) still runs through every notebook: each
output is computed where the data allow it, and where they do not, a note says which output,
what it needs and what the study has, in the notebook and in ``<folder>/<name>.md``, instead
of an exception or an empty file.

:data:`OUTPUTS` is the registry: one :class:`Output` per file stem the notebooks write (its
title, what it needs in words, and the check of that need on :class:`StudyFacts`, the few
facts of a study's design the checks read).  :func:`publish` is the writer the notebooks
call for each of them::

    publish("table09_test_retest_angle", figures, prepared, table_by_segment, retest, index="tex", value="angle_deg")

checks the need (:func:`unavailable`; the builder's first argument is the data the check may
look at, e.g. whether it has a row), then calls the builder and writes its table (CSV and
Markdown, with the builder's notes, :data:`analysis.study.stats.NOTES`) or its figure (PNG,
PDF, shown), or writes the note and removes that output's stale files.  It returns what the
notebook displays: the table's layout, ``None`` for a figure, or the :class:`Unavailable`
note.  Statistics with too few units are the statistics' own rule
(:mod:`analysis.study.stats`); they reach the table as "not computable" cells and notes.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

import pandas as pd

from analysis.errors import InputError
from analysis.protocol import SEGMENT_PAIRS, STATIC_TEST
from analysis.study.objectives import MIN_REPETITIONS, RETEST_SUBSET_SIZE, sensor_pairs
from analysis.study.outputs import save_figure, write_table, write_text
from analysis.study.pipeline import Prepared
from analysis.study.plane_fit import FIGURE02_SEGMENT, FIGURE02_TESTS, PlaneFitExample
from analysis.study.stats import MIN_SUBJECTS_MIXED, NOTES, REASON, mixed_model_reason
from analysis.study.truth import NO_TRUTH, sensor_truth_path

__all__ = ["OUTPUTS", "Output", "StudyFacts", "Unavailable", "publish", "study_facts", "unavailable"]

Site = tuple[str, str]


@dataclass(frozen=True)
class StudyFacts:
    """The facts of a study's design that the needs of :data:`OUTPUTS` are checked on.

    Attributes
    ----------
    name
        The study's name.
    subjects
        Subject ids with a recording.
    sets
        The sensor sets (sorted).
    tests
        ``motion test -> the most repetitions one subject has of it``.
    calibrated
        ``(segment, side) -> tests`` from which some sensor of that site has a calibration
        set up (the extraction tests of :func:`analysis.study.objectives.calibrate_study`
        with data).
    repetitions
        The most repetitions behind one calibration (0 without a calibration).
    set_pairs
        :func:`analysis.study.objectives.sensor_pairs` ``"sets"``: one sensor per set on a site.
    segment_pairs
        :func:`analysis.study.objectives.sensor_pairs` ``"segments"``: head-chest, thigh-shank.
    sites
        Every ``(segment, side)`` of the study, and the sets wearing it.
    truth
        Whether the study has a simulated truth (``truth/sensors.csv``).
    """

    name: str
    subjects: tuple[str, ...]
    sets: tuple[str, ...]
    tests: Mapping[str, int]
    calibrated: Mapping[Site, tuple[str, ...]]
    repetitions: int
    set_pairs: tuple[dict, ...]
    segment_pairs: tuple[dict, ...]
    sites: Mapping[Site, tuple[str, ...]]
    truth: bool

    def describe(self) -> str:
        """One line: subjects, sets, tests with their repetitions, e.g. for a note."""
        tests = ", ".join(f"{test} x{n}" for test, n in self.tests.items()) or "none"
        sets = ", ".join(self.sets) or "none"
        return (f"{len(self.subjects)} subject(s), {len(self.sites)} site(s) in set(s) {sets}, "
                f"motion tests (most repetitions) {tests}")

    def shared_calibrated(self, pairs) -> list[dict]:
        """The ``pairs`` whose two sites share a test that calibrates both."""
        return [p for p in pairs
                if set(self.calibrated.get(p["site_a"], ())) & set(self.calibrated.get(p["site_b"], ()))]


def study_facts(prepared: Prepared) -> StudyFacts:
    """The :class:`StudyFacts` of a prepared study (metadata and calibrations; no sample is read).

    Parameters
    ----------
    prepared : Prepared
        :func:`analysis.study.pipeline.prepare`.

    Returns
    -------
    StudyFacts
        Its facts.
    """
    study, calibrations = prepared.study, prepared.calibrations
    sensors = study.sensors.set_index("sensor_id")
    motion = study.recordings[study.recordings["test"] != STATIC_TEST]
    counts = motion.groupby(["test", "subject_id"]).size().groupby(level="test").max()
    calibrated: dict[Site, set[str]] = {}
    most = 0
    for (_, sensor_id, tex), subsets in calibrations.subsets.items():
        site = (sensors.at[sensor_id, "segment"], sensors.at[sensor_id, "side"])
        calibrated.setdefault(site, set()).add(tex)
        most = max(most, len(subsets.labels))

    def with_sites(pairs):
        out = []
        for pair in pairs:
            a, b = sensors.loc[pair["a"]], sensors.loc[pair["b"]]
            out.append({**pair, "site_a": (a["segment"], a["side"]), "site_b": (b["segment"], b["side"])})
        return tuple(out)

    sites = {site: tuple(sorted(group["set"])) for site, group in study.sensors.groupby(["segment", "side"])}
    return StudyFacts(
        name=study.name, subjects=tuple(dict.fromkeys(study.recordings["subject_id"])),
        sets=tuple(sorted(study.sensors["set"].unique())),
        tests=MappingProxyType({k: int(v) for k, v in counts.items()}),
        calibrated=MappingProxyType({k: tuple(sorted(v)) for k, v in sorted(calibrated.items())}), repetitions=most,
        set_pairs=with_sites(sensor_pairs(study, "sets")), segment_pairs=with_sites(sensor_pairs(study, "segments")),
        sites=MappingProxyType(sites), truth=sensor_truth_path(study.root).is_file(),
    )


# --- the checks: each returns None when met, else what the study has -------------------------

Check = Callable[[StudyFacts, Any], "str | None"]


def _empty(data) -> bool:
    return data is None or (isinstance(data, (pd.DataFrame, list, tuple)) and len(data) == 0)


def _rows(why: str) -> Check:
    """Met when the data have a row; else ``why`` (or the reason the data carry)."""
    def check(facts: StudyFacts, data) -> str | None:
        if not _empty(data):
            return None
        carried = data.attrs.get(REASON) if isinstance(data, pd.DataFrame) else None
        return carried or why
    return check


def _all(*checks: Check) -> Check:
    """Met when every check is, in order (the first unmet one speaks)."""
    def check(facts: StudyFacts, data) -> str | None:
        for item in checks:
            has = item(facts, data)
            if has is not None:
                return has
        return None
    return check


def _motion(facts: StudyFacts, data) -> str | None:
    return None if facts.tests else f"this study records no motion test (only {STATIC_TEST})"


def _two_sets(facts: StudyFacts, data) -> str | None:
    if len(facts.sets) < 2:
        return f"this study has one sensor set ({', '.join(facts.sets)})"
    if not facts.set_pairs:
        return f"its sets {' and '.join(facts.sets)} share no site"
    if not facts.shared_calibrated(facts.set_pairs):
        return "no site worn by two sets has a test that calibrates it (Table 2) recorded"
    return None


def _segment_pairs(facts: StudyFacts, data) -> str | None:
    usable = [p for p in facts.shared_calibrated(facts.segment_pairs) if set(p["taps"]) & set(facts.tests)]
    if usable:
        return None
    wanted = "; ".join(f"{a} and {b} in one set (same side) with {' or '.join(taps)} recorded and a test "
                       f"calibrating both" for a, b, taps in SEGMENT_PAIRS.values())
    return f"this study has no such pair (it needs {wanted})"


def _segment_pairs_in_two_sets(facts: StudyFacts, data) -> str | None:
    usable = {p["set"] for p in facts.shared_calibrated(facts.segment_pairs) if set(p["taps"]) & set(facts.tests)}
    return None if len(usable) >= 2 else f"its segment pairs are in {len(usable)} set(s) ({', '.join(sorted(usable))})"


def _repetitions(kind: str) -> Check:
    def check(facts: StudyFacts, data) -> str | None:
        if facts.repetitions >= MIN_REPETITIONS[kind]:
            return None
        return f"its calibrations have at most {facts.repetitions} repetition(s) of a test"
    return check


def _cross_test(facts: StudyFacts, data) -> str | None:
    if any(len(tests) >= 2 for tests in facts.calibrated.values()):
        return None
    calibrated = ", ".join(f"{segment}{'' if side == 'none' else ' ' + side}: {'/'.join(tests)}"
                           for (segment, side), tests in facts.calibrated.items()) or "none"
    return f"no site of this study is calibrated from two tests (calibrated: {calibrated})"


def _mixed_subjects(facts: StudyFacts, data) -> str | None:
    return mixed_model_reason(facts.subjects) or None


def _truth(facts: StudyFacts, data) -> str | None:
    return None if facts.truth else f"this study is not simulated ({NO_TRUTH})"


def _truth_data(facts: StudyFacts, data) -> str | None:
    return _truth(facts, data) if data is None else None


def _figure02(facts: StudyFacts, data) -> str | None:
    if data is not None:
        return None
    shanks = [site for site in facts.sites if site[0] == FIGURE02_SEGMENT]
    if not shanks:
        return f"this study has no {FIGURE02_SEGMENT} sensor"
    return f"no subject of this study has repetition 1 of {', '.join(FIGURE02_TESTS)}"


def _figure02_truth(facts: StudyFacts, data) -> str | None:
    has = _figure02(facts, data)
    if has is not None:
        return has
    if isinstance(data, PlaneFitExample):  # the recording: its sensor's truth is needed
        return _truth(facts, data) if data.true_calibration is None else None
    return _rows(_NO_ROW)(facts, data)  # the table computed from it


def _box(facts: StudyFacts, data) -> str | None:
    return None if data is not None else "this study has no box experiment (no study folder at box_study_dir)"


@dataclass(frozen=True)
class Output:
    """One file stem the notebooks write, what it needs, and the check of that need.

    Attributes
    ----------
    name
        The file stem (``table09_test_retest_angle``).
    label
        What the paper calls it (``Table 9``), for the notes.
    title
        The Markdown heading (``None``: none, as for the model tables).
    needs
        What it needs of a study, in words (the note says it).
    check
        ``check(facts, data) -> None`` when met, else what the study has instead (``data``:
        the builder's first argument, see :func:`publish`).
    markdown
        Whether a table also gets its Markdown file (not for the tidy results).
    """

    name: str
    label: str
    title: str | None
    needs: str
    check: Check
    markdown: bool = True


_TWO_SETS = "a site worn by two sensor sets (frontal and lateral) with a test calibrating it"
_PAIRS = "head and chest (T1 or T2) or thigh and shank of one side (T5) in one set, calibrated from a common test"
_RETEST = (f"a sensor calibrated from at least {MIN_REPETITIONS['retest']} repetitions of one test (two "
           f"different {RETEST_SUBSET_SIZE}-of-n subsets)")
_CONVERGENCE = f"a sensor calibrated from at least {MIN_REPETITIONS['incremental']} repetitions of one test"
_CROSS = "a site calibrated from two tests (Table 2)"
_NO_ROW = "no calibration of this study gives a row (see prepared.calibrations.failures)"


def _outputs(*items: Output) -> Mapping[str, Output]:
    return MappingProxyType({item.name: item for item in items})


#: Notebook 12's outputs (name, label, title): the accuracy study of issue 11.
_ACCURACY_OUTPUTS = (
    ("accuracy_error_floor", "The error floor",
     "The error floor: the paper's estimator on cohorts that differ only in what is simulated (mean error, deg)"),
    ("accuracy_estimators", "The estimators side by side",
     "Every estimator against the truth: mean over subjects (95 % CI), success share, split-half angle"),
    ("figure_accuracy_estimators", "The figure of the estimators", None),
    ("accuracy_requirement_thresholds", "The requirement thresholds",
     "The loosest threshold of each requirement keeping the accepted calibrations' mean error under the target"),
    ("accuracy_requirement_map", "The requirement map",
     "Mean error and share of the calibrations accepted by sagittal and pitch thresholds"),
    ("figure_accuracy_requirement_map", "The figure of the requirement map", None),
    ("accuracy_recommendation", "The recommendation by accuracy",
     "Which test and estimator to calibrate each segment from, chosen by accuracy"),
    ("accuracy_targets", "The targets of issue 11",
     "The best estimator against the targets: head and chest from T3, thighs and shanks from T6"),
)

#: The registry: every table and figure the paper's notebooks write, by file stem.
OUTPUTS: Mapping[str, Output] = _outputs(
    Output("table01_subjects", "Table 1", "Table 1. Subjects", "a subject", _rows("this study has no subject")),
    Output("table02_resettable_by_test", "Table 2",
           "Table 2. Sites whose calibration meets the requirements, by test (measured / paper)",
           "a motion test with a calibration", _all(_motion, _rows(_NO_ROW))),
    Output("figure05_segmentation", "Figure 5", None,
           "a recording of one of T1-T6 (repetition 1) of the first subject with its driver sensors",
           _all(_motion, _rows("none of the paper's panels can be drawn"))),
    Output("figure02_plane_fit", "Figure 2", None,
           f"a {FIGURE02_SEGMENT} sensor recorded in {', '.join(FIGURE02_TESTS)} (repetition 1)", _figure02),
    Output("figure02_plane_fit_normals", "Figure 2 (normals against the truth)",
           "Figure 2. Plane normals against the truth",
           f"Figure 2's recording ({FIGURE02_SEGMENT} in walking) and a simulated truth", _figure02_truth),
    Output("figure06_frontal_lateral_correlation", "Figure 6", None, _TWO_SETS,
           _all(_two_sets, _rows(_NO_ROW))),
    Output("figure06_frontal_lateral_correlation_flattened", "Figure 6 (flattened)", None, _TWO_SETS,
           _all(_two_sets, _rows(_NO_ROW))),
    Output("table03_frontal_lateral_correlation", "Table 3",
           "Table 3. Correlation between frontal/back and lateral sensors (pooled, per-axis centred)", _TWO_SETS,
           _all(_two_sets, _rows(_NO_ROW))),
    Output("table03_frontal_lateral_correlation_flattened", "Table 3 (flattened)",
           "Table 3 (flattened, globally centred coefficient, as the paper's values suggest)", _TWO_SETS,
           _all(_two_sets, _rows(_NO_ROW))),
    Output("table03_frontal_lateral_rms_difference", "Table 3 (RMS difference)",
           "Table 3 (averaged RMS difference of the two calibrated accelerations, m/s^2)", _TWO_SETS,
           _all(_two_sets, _rows(_NO_ROW))),
    Output("objective1_mixed_model_terms", "Objective 1 mixed model (terms)", None,
           f"{_TWO_SETS}, at least {MIN_SUBJECTS_MIXED} subjects and two levels of Tex, Tap and segment",
           _all(_two_sets, _mixed_subjects, _rows(_NO_ROW))),
    Output("objective1_mixed_model_coefficients", "Objective 1 mixed model (coefficients)", None,
           f"{_TWO_SETS}, at least {MIN_SUBJECTS_MIXED} subjects and two levels of Tex, Tap and segment",
           _all(_two_sets, _mixed_subjects, _rows(_NO_ROW))),
    Output("objective1_box_correlations", "The box correlations", None, "the box experiment (box_study_dir)",
           _all(_box, _rows(_NO_ROW)), markdown=False),
    Output("table04_box_acceleration_correlation", "Table 4", "Table 4. Acceleration correlation on the aluminium box",
           "the box experiment (box_study_dir)", _all(_box, _rows(_NO_ROW))),
    Output("table05_box_angular_velocity_correlation", "Table 5",
           "Table 5. Angular velocity correlation on the aluminium box", "the box experiment (box_study_dir)",
           _all(_box, _rows(_NO_ROW))),
    Output("table06_segment_pair_correlation", "Table 6", "Table 6. Acceleration correlation between body segments",
           _PAIRS, _all(_segment_pairs, _rows(_NO_ROW))),
    Output("figure08_segment_pair_correlation", "Figure 8", None, _PAIRS, _all(_segment_pairs, _rows(_NO_ROW))),
    Output("table07_segment_pair_sets_ttest", "Table 7",
           "Table 7. Paired t-test between the sets on the segment-pair correlation", f"{_PAIRS}, in both sets",
           _all(_segment_pairs, _segment_pairs_in_two_sets, _rows(_NO_ROW))),
    Output("table07_segment_pair_sets_mixed_model", "Table 7 (mixed model)",
           "Table 7 revisited: frontal - lateral correlation, paired t-test and mixed model", f"{_PAIRS}, in both sets",
           _all(_segment_pairs, _segment_pairs_in_two_sets, _rows(_NO_ROW))),
    Output("figure09_incremental_angle", "Figure 9", None, _CONVERGENCE,
           _all(_repetitions("incremental"), _rows(_NO_ROW))),
    Output("figure10_to_last_angle", "Figure 10", None, _CONVERGENCE, _all(_repetitions("to_last"), _rows(_NO_ROW))),
    Output("figure09_incremental_angle_values", "Figure 9 (values)", None, _CONVERGENCE,
           _all(_repetitions("incremental"), _rows(_NO_ROW))),
    Output("figure10_to_last_angle_values", "Figure 10 (values)", None, _CONVERGENCE,
           _all(_repetitions("to_last"), _rows(_NO_ROW))),
    Output("table08_incremental_angle_sets_ttest", "Table 8",
           "Table 8. Paired t-test on the incremental error angles between the sets (deg)",
           f"{_CONVERGENCE}, on {_TWO_SETS}", _all(_two_sets, _repetitions("incremental"), _rows(_NO_ROW))),
    Output("table08_incremental_angle_sets_mixed_model", "Table 8 (mixed model)",
           "Table 8 revisited: frontal - lateral incremental angle (deg), paired t-test and mixed model",
           f"{_CONVERGENCE}, on {_TWO_SETS}", _all(_two_sets, _repetitions("incremental"), _rows(_NO_ROW))),
    Output("table09_test_retest_angle", "Table 9",
           "Table 9. Error angle (deg) between different 3-of-5 subsets of one test", _RETEST,
           _all(_repetitions("retest"), _rows(_NO_ROW))),
    Output("table09_test_retest_angle_requirements", "Table 9 (requirement-meeting calibrations)",
           "Table 9, requirement-meeting calibrations only: error angle (deg) between 3-of-5 subsets",
           f"{_RETEST} meeting the paper's requirements",
           _all(_repetitions("retest"), _rows("no calibration with test-retest angles meets the paper's "
                                              "requirements"))),
    Output("table10_test_retest_sets_ttest", "Table 10",
           "Table 10. Paired t-test on the test-retest error angles between the sets (deg)",
           f"{_RETEST}, on {_TWO_SETS}", _all(_two_sets, _repetitions("retest"), _rows(_NO_ROW))),
    Output("table10_test_retest_sets_mixed_model", "Table 10 (mixed model)",
           "Table 10 revisited: frontal - lateral test-retest angle (deg), paired t-test and mixed model",
           f"{_RETEST}, on {_TWO_SETS}", _all(_two_sets, _repetitions("retest"), _rows(_NO_ROW))),
    Output("table11_cross_test_angle", "Table 11",
           "Table 11. Averaged error angle (deg) between matrices from different tests", _CROSS,
           _all(_cross_test, _rows(_NO_ROW))),
    Output("table11_cross_test_angle_requirements", "Table 11 (requirement-meeting calibrations)",
           "Table 11, requirement-meeting calibrations only: averaged error angle (deg) between tests",
           f"{_CROSS}, both meeting the paper's requirements",
           _all(_cross_test, _rows("no pair of calibrations from two tests both meets the paper's requirements"))),
    Output("objective5_recommendation", "The paper's recommendation (section 3.5)",
           "The paper's recommendation, checked",
           "Table 11 cells of a recommended test (T3: head, chest, waist; T6: thigh, shank) against a designed one",
           _all(_cross_test, _rows("Table 11 has no row"))),
    Output("accuracy_against_truth", "The accuracy against the truth",
           "Error angle (deg) of the calibration against the simulated truth", "a simulated truth",
           _all(_truth, _truth_data, _rows(_NO_ROW))),
    Output("repeatability_vs_accuracy", "Repeatability against accuracy",
           "Repeatability (median test-retest angle) against accuracy (median error to the truth), deg",
           f"a simulated truth and {_RETEST}", _all(_truth, _truth_data, _repetitions("retest"), _rows(_NO_ROW))),
    Output("figure_repeatability_vs_accuracy", "The figure of repeatability against accuracy", None,
           f"a simulated truth and {_RETEST}", _all(_truth, _truth_data, _repetitions("retest"), _rows(_NO_ROW))),
    # notebook 09 reads the tables the others wrote (no study): checks on the data only
    Output("comparison_with_paper", "The comparison with the paper", "Reproduced vs published values",
           "a reproduced table with a published counterpart (Tables 2-11)",
           _rows("no reproduced table with a published counterpart was written for this study")),
    Output("comparison_findings", "The paper's findings checked",
           "The paper's findings, checked on the paper's own tables and on the reproduction", "the findings",
           _rows("no finding")),
    # notebook 12 reads the accuracy results of `make accuracy` (simulated cohorts with their truth; no study)
    *(Output(name, label, title, "the accuracy results of `make accuracy` (results/accuracy/)",
             _rows(f"the accuracy results have no row for {label.lower()}"))
      for name, label, title in _ACCURACY_OUTPUTS),
)

#: The outputs of notebook 12, which reads ``results/accuracy/`` (``make accuracy``), not a study.
ACCURACY_OUTPUTS: frozenset[str] = frozenset(name for name, _, _ in _ACCURACY_OUTPUTS)


@dataclass(frozen=True)
class Unavailable:
    """The note of an output a study cannot give: which, what it needs, what the study has.

    Attributes
    ----------
    name, label
        The output (:class:`Output`).
    needs
        What it needs.
    has
        What the study has instead.
    study
        :meth:`StudyFacts.describe` of the study, with its name.
    """

    name: str
    label: str
    needs: str
    has: str
    study: str

    def __str__(self) -> str:
        return f"{self.label} ({self.name}) not computed: it needs {self.needs}; {self.has}. Study: {self.study}."

    __repr__ = __str__

    def markdown(self, title: str | None = None) -> str:
        """The note as a Markdown file (heading ``title`` or the label)."""
        return (f"# {title or self.label}\n\nNot computed on this study.\n\n"
                f"- needs: {self.needs}\n- has: {self.has}\n- study: {self.study}\n")


def _output(name: str) -> Output:
    if name not in OUTPUTS:
        raise InputError(f"name: {name!r} is not an output of the registry (analysis.study.needs.OUTPUTS: "
                         f"{', '.join(OUTPUTS)})")
    return OUTPUTS[name]


def unavailable(name: str, prepared: Prepared | None, data=None, *,
                write_to: str | Path | None = None) -> Unavailable | None:
    """Whether a study lacks what output ``name`` needs: the note, or ``None`` when it has it.

    Parameters
    ----------
    name : str
        A file stem of :data:`OUTPUTS`.
    prepared : Prepared or None
        The study (:func:`analysis.study.pipeline.prepare`); ``None`` for an output whose check
        reads only ``data`` (notebook 09's, computed from the tables written).
    data : optional
        What the output is computed from (a frame, a list, or ``None`` where absent).
    write_to : str or Path, optional
        A folder: when the need is not met, the note is written there as ``<name>.md`` (and
        stale files of that name removed), as :func:`publish` does.

    Returns
    -------
    Unavailable or None
        The note, or ``None``.

    Raises
    ------
    InputError
        ``name`` is not in :data:`OUTPUTS`.
    """
    output = _output(name)
    facts = None if prepared is None else study_facts(prepared)
    has = output.check(facts, data)
    if has is None:
        return None
    missing = Unavailable(name, output.label, output.needs, has,
                          "not prepared (the tables written for it)" if facts is None
                          else f"{facts.name}: {facts.describe()}")
    if write_to is not None:
        _write_note(missing, output, Path(write_to))
    return missing


_STALE_SUFFIXES = (".csv", ".png", ".pdf")


def _write_note(missing: Unavailable, output: Output, folder: Path) -> None:
    for suffix in _STALE_SUFFIXES:  # an earlier run's output of the same name is no longer true
        (folder / f"{missing.name}{suffix}").unlink(missing_ok=True)
    write_text(missing.markdown(output.title), missing.name, folder)


def publish(name: str, folder: str | Path, prepared: Prepared | None, what, *args, show=None, notes=(), **kwargs):
    """Write output ``name`` if the study allows it, else its note; return what the notebook shows.

    Parameters
    ----------
    name : str
        A file stem of :data:`OUTPUTS` (its title, need and check).
    folder : str or Path
        Where to write (``figures`` or ``results``).
    prepared : Prepared or None
        The study (``None``: as for :func:`unavailable`).
    what
        A builder, called as ``what(*args, **kwargs)`` only when the need is met (the check
        sees ``args[0]``), returning ``(values, layout)``, a frame or a matplotlib figure; or
        the computed table itself (a frame, or ``(values, layout)``; the check sees it).
    *args, **kwargs
        The builder's arguments.
    show : optional
        What to return instead of the layout when the table is written (e.g. a rounded copy).
    notes : sequence of str
        More notes (e.g. panels left out of a figure), besides the layout's ``attrs["notes"]``.

    Returns
    -------
    pandas.DataFrame, Unavailable or None
        The layout (or ``values``, or ``show``) of a table written; ``None`` for a figure
        (saved as PNG and PDF, then shown); the :class:`Unavailable` note when the need is
        not met or the table has no row (then ``<folder>/<name>.md`` holds the note and no
        stale CSV, PNG or PDF of that name is left).  Notes are printed and, for a table,
        appended to its Markdown file (for a figure, written to ``<name>.md``).
    """
    output = _output(name)
    folder = Path(folder)
    lazy = callable(what)
    data = (args[0] if args else None) if lazy else (what[0] if isinstance(what, tuple) else what)
    missing = unavailable(name, prepared, data)
    if missing is None and lazy:
        what = what(*args, **kwargs)
    if missing is None and not _is_figure(what):
        values = what[0] if isinstance(what, tuple) else what
        missing = unavailable(name, prepared, values)  # a builder may still give no row (and say why)
    if missing is not None:
        _write_note(missing, output, folder)
        return missing
    if _is_figure(what):
        return _publish_figure(what, output, folder, list(notes))
    values, layout = what if isinstance(what, tuple) else (what, None)
    items = [*notes, *(values.attrs.get(NOTES, ()) if layout is None else ()),
             *(layout.attrs.get(NOTES, ()) if layout is not None else ())]
    write_table(values, name, folder, markdown=layout, title=output.title, with_markdown=output.markdown,
                notes=items)
    for item in items:
        print(f"note: {item}")
    if show is not None:
        return show
    return layout if layout is not None else values


def _is_figure(what) -> bool:
    from matplotlib.figure import Figure

    return isinstance(what, Figure)


def _publish_figure(figure, output: Output, folder: Path, notes: list[str]) -> None:
    import matplotlib.pyplot as plt

    save_figure(figure, output.name, folder)
    if notes:
        write_text(f"# {output.label}\n\nDrawn with parts left out:\n\n" + "".join(f"- {n}\n" for n in notes),
                   output.name, folder)
        for item in notes:
            print(f"note: {item}")
    else:
        (folder / f"{output.name}.md").unlink(missing_ok=True)
    plt.show()
