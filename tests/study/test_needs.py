"""The registry of what each table and figure needs (analysis.study.needs), and its one writer."""

from __future__ import annotations

import re

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402

from analysis import paths  # noqa: E402
from analysis.errors import InputError  # noqa: E402
from analysis.layout import load_study  # noqa: E402
from analysis.simulate.cohort import SimulationOptions, generate_study  # noqa: E402
from analysis.study.needs import OUTPUTS, Unavailable, publish, study_facts, unavailable  # noqa: E402
from analysis.study.objectives import convergence_table  # noqa: E402
from analysis.study.pipeline import prepare  # noqa: E402
from analysis.study.plane_fit import figure02_example, motion_samples  # noqa: E402
from analysis.study.reduce import SegmentationSettings, segmentation_panels  # noqa: E402
from analysis.study.tables import table_by_segment  # noqa: E402
from analysis.study.truth import read_true_calibrations  # noqa: E402

EXAMPLE = paths.ROOT / "tests" / "data" / "example_study"


@pytest.fixture(scope="module")
def prepared(tmp_path_factory):
    """One subject, three repetitions of T1 and T6, both sets: Table 9 and the set statistics cannot be made."""
    options = SimulationOptions(n_subjects=1, repetitions=3, tests=("T1", "T6"))
    return prepare(generate_study(tmp_path_factory.mktemp("needs") / "tiny", options))


def test_facts_of_a_study(prepared):
    facts = study_facts(prepared)
    assert facts.subjects == ("S1",) and facts.sets == ("frontal", "lateral")
    assert dict(facts.tests) == {"T1": 3, "T6": 3} and facts.repetitions == 3 and facts.truth
    assert facts.calibrated[("head", "none")] == ("T1",) and facts.calibrated[("shank", "right")] == ("T6",)
    assert len(facts.set_pairs) == 9  # every site in both sets
    assert facts.describe() == "1 subject(s), 9 site(s) in set(s) frontal, lateral, motion tests (most repetitions) " \
                               "T1 x3, T6 x3"


def test_unavailable_says_which_output_what_it_needs_and_what_the_study_has(prepared):
    retest = convergence_table(prepared.calibrations, "retest")
    assert retest.empty and "tex" in retest.columns  # 3 repetitions: no two 3-subsets (the KeyError 'tex' of issue 12)
    missing = unavailable("table09_test_retest_angle", prepared, retest)
    assert isinstance(missing, Unavailable) and missing.label == "Table 9"
    assert missing.has == "its calibrations have at most 3 repetition(s) of a test"
    assert str(missing).startswith("Table 9 (table09_test_retest_angle) not computed: it needs a sensor calibrated "
                                   "from at least 4 repetitions of one test")
    assert repr(missing) == str(missing) and "tiny: 1 subject(s)" in str(missing)
    assert unavailable("table03_frontal_lateral_correlation", prepared, pd.DataFrame({"x": [1]})) is None
    with pytest.raises(InputError, match="'table99' is not an output of the registry"):
        unavailable("table99", prepared)


def test_publish_writes_a_note_and_removes_the_stale_files(prepared, tmp_path):
    for suffix in (".csv", ".png", ".pdf"):
        (tmp_path / f"table09_test_retest_angle{suffix}").write_text("from a bigger study")
    retest = convergence_table(prepared.calibrations, "retest")
    shown = publish("table09_test_retest_angle", tmp_path, prepared, table_by_segment, retest, index="tex",
                    value="angle_deg")
    assert isinstance(shown, Unavailable)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["table09_test_retest_angle.md"]
    text = (tmp_path / "table09_test_retest_angle.md").read_text(encoding="utf-8")
    assert text.startswith("# Table 9. Error angle (deg) between different 3-of-5 subsets of one test\n\n"
                           "Not computed on this study.\n\n- needs: a sensor calibrated from at least 4")
    assert "- has: its calibrations have at most 3 repetition(s) of a test\n" in text


def test_publish_writes_a_table_with_its_title_and_notes(prepared, tmp_path, capsys):
    values = pd.DataFrame({"segment": ["head"], "mean": [1.25]})
    layout = values.copy()
    layout.attrs["notes"] = ["head: the reason"]
    (tmp_path / "comparison_with_paper.md").write_text("a stale note")
    shown = publish("comparison_with_paper", tmp_path, None, (values, layout))  # a table given: checked on it
    assert shown is layout
    assert capsys.readouterr().out == "note: head: the reason\n"
    assert (tmp_path / "comparison_with_paper.csv").read_text() == "segment,mean\nhead,1.25\n"
    assert (tmp_path / "comparison_with_paper.md").read_text(encoding="utf-8") == (
        "# Reproduced vs published values\n\n| segment | mean |\n"
        "| --- | --- |\n| head | 1.25 |\n\nNotes:\n\n- head: the reason\n")
    assert publish("comparison_with_paper", tmp_path, None, values, show="shown") == "shown"
    assert capsys.readouterr().out == ""  # no note, nothing printed
    assert "Notes" not in (tmp_path / "comparison_with_paper.md").read_text(encoding="utf-8")
    # a builder that gives no row says why (attrs "reason"), and the note says it
    empty = pd.DataFrame(columns=["term"])
    empty.attrs["reason"] = "the mixed model is not computable: because"
    missing = publish("comparison_findings", tmp_path, None, empty)
    assert isinstance(missing, Unavailable) and missing.has == "the mixed model is not computable: because"
    assert not (tmp_path / "comparison_findings.csv").exists()


def test_publish_draws_a_figure_only_when_its_need_is_met(prepared, tmp_path):
    calls = []

    def build(frame):
        calls.append(len(frame))
        return plt.figure()

    empty = convergence_table(prepared.calibrations, "incremental").iloc[:0]
    assert isinstance(publish("figure09_incremental_angle", tmp_path, prepared, build, empty), Unavailable)
    assert calls == [] and (tmp_path / "figure09_incremental_angle.md").is_file()
    incremental = convergence_table(prepared.calibrations, "incremental")
    assert publish("figure09_incremental_angle", tmp_path, prepared, build, incremental, notes=["a panel left out"]) \
        is None
    assert calls == [len(incremental)]
    assert (tmp_path / "figure09_incremental_angle.png").is_file()
    assert (tmp_path / "figure09_incremental_angle.pdf").is_file()
    assert "- a panel left out" in (tmp_path / "figure09_incremental_angle.md").read_text(encoding="utf-8")
    publish("figure09_incremental_angle", tmp_path, prepared, build, incremental)
    assert not (tmp_path / "figure09_incremental_angle.md").exists()  # drawn whole: no stale note
    plt.close("all")


#: Tables written to figures/ without a study's need: the synthetic Figure 2 sweep.
STUDY_FREE = {"figure02_plane_fit_sweep", "figure02_plane_fit_sweep_regimes"}


def _notebook_sources() -> str:
    import json

    text = []
    for path in sorted((paths.ROOT / "notebooks").glob("[0-9][0-9]_*.ipynb")):
        if path.name.startswith("10_"):  # the real data sets, not a study
            continue
        notebook = json.loads(path.read_text(encoding="utf-8"))
        text += ["".join(c["source"]) for c in notebook["cells"] if c["cell_type"] == "code"]
    return "\n".join(text)


def test_the_registry_is_what_the_notebooks_write():
    sources = _notebook_sources()
    named = set(re.findall(r'(?:publish|unavailable)\(\s*"([a-z0-9_]+)"', sources))
    assert named == set(OUTPUTS)
    # every other table written to figures/ goes through publish (the study's own tidy results go to results/)
    direct = re.findall(r'write_table\(\s*\w+,\s*"([a-z0-9_]+)",\s*(\w+)', sources)
    assert {name for name, folder in direct if folder != "results"} == STUDY_FREE


def test_the_registry_titles_are_those_of_the_committed_outputs():
    """The default study's Markdown files (figures/, committed) start with the registry's titles."""
    checked = 0
    for name, output in OUTPUTS.items():
        path = paths.ROOT / "figures" / f"{name}.md"
        if not path.is_file():
            continue
        first = path.read_text(encoding="utf-8").splitlines()[0]
        assert first == (f"# {output.title}" if output.title else first.lstrip("#")), name
        checked += 1
    assert checked >= 25


# --- what a smaller study can draw: Figure 2's recording, Figure 5's panels -------------------


def test_figure02_takes_the_papers_shank_in_the_first_walking_test_the_study_has(prepared):
    truth = read_true_calibrations(prepared.study.root)
    example = figure02_example(prepared.study, truth)  # no T4, T5: T6
    assert (example.subject_id, example.sensor_id, example.test, example.repetition) == ("S1", "fb_shank_r", "T6", 1)
    assert example.title == "fb_shank_r, S1 T6 repetition 1"
    np.testing.assert_array_equal(example.samples, motion_samples(prepared.study, "S1", "fb_shank_r", "T6", 1))
    np.testing.assert_array_equal(example.true_calibration, truth[("S1", "fb_shank_r")])
    assert figure02_example(prepared.study).true_calibration is None
    assert figure02_example(load_study(EXAMPLE, load_recordings=False)) is None  # T1 only


def test_figure05_draws_the_panels_the_study_has_and_says_why_not_the_others():
    study = load_study(EXAMPLE, load_recordings=False)  # T0 and T1 of S1; a chest and a left shank
    examples, left_out = segmentation_panels(study)
    assert [e["title"] for e in examples] == ["T1, S1 repetition 1: driven by chest"]
    assert left_out[0] == "Figure 5 panel T2: no recording of S1 T2 repetition 1" and len(left_out) == 7
    head_driven = SegmentationSettings(rules={"T1": {"none": (("head", "none"),)}})  # the study has no head
    examples, left_out = segmentation_panels(study, panels=(("T1", "none"),), settings=head_driven)
    assert examples == [] and left_out == ["Figure 5 panel T1: no driver sensor (head none)"]
