"""Issue 12: studies smaller than the paper's run through every notebook of ``make paper``.

Each small study (:mod:`tests.study.small_studies`) is run through the notebooks' own code
cells in this process (:mod:`tests.study.notebook_cells`; the study prepared once), and every
output of the registry (:data:`analysis.study.needs.OUTPUTS`) must be either written (a CSV
or a PNG) or replaced by its note (``<name>.md`` saying what it needs and what the study
has), as stated here per study from its design.  One study goes through papermill as
``make paper STUDY=...`` does (slow).  A study without quiet stance is refused where the
paper's pipeline first needs it.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from analysis import paths
from analysis.errors import StudyError
from analysis.layout import load_study
from analysis.study import notebook as notebook_setup
from analysis.study.needs import ACCURACY_OUTPUTS, OUTPUTS
from analysis.study.objectives import quality_table
from analysis.study.pipeline import prepare
from analysis.study.reduce import reduce_study
from tests.study.notebook_cells import parameters_for, run_notebook
from tests.study.small_studies import NO_T0, SMALL_STUDIES, make_small_study

#: The notebooks ``make paper`` runs on a study (10 reads the real data sets, 11 is the explorer).
NOTEBOOKS = ("00_study_overview", "01_figure02_plane_fit", "02_objective1_correlation",
             "03_objective2_segment_correlation", "04_objective3_convergence", "05_objective4_test_retest",
             "06_objective5_cross_test", "09_comparison_with_paper")
#: Cells that do not read the study (the Figure 2 sweep is synthetic): not run here.
STUDY_FREE_CELLS = {"01_figure02_plane_fit": (6,)}

_BOX = {"table04_box_acceleration_correlation", "table05_box_angular_velocity_correlation",
        "objective1_box_correlations"}
_MIXED_TERMS = {"objective1_mixed_model_terms", "objective1_mixed_model_coefficients"}
_RETEST = {"table09_test_retest_angle", "table09_test_retest_angle_requirements", "table10_test_retest_sets_ttest",
           "table10_test_retest_sets_mixed_model", "repeatability_vs_accuracy", "figure_repeatability_vs_accuracy"}
_OBJECTIVE1 = {"figure06_frontal_lateral_correlation", "figure06_frontal_lateral_correlation_flattened",
               "table03_frontal_lateral_correlation", "table03_frontal_lateral_correlation_flattened",
               "table03_frontal_lateral_rms_difference"}
_PAIRS = {"table06_segment_pair_correlation", "figure08_segment_pair_correlation"}
_TABLE7 = {"table07_segment_pair_sets_ttest", "table07_segment_pair_sets_mixed_model"}
_TABLE8 = {"table08_incremental_angle_sets_ttest", "table08_incremental_angle_sets_mixed_model"}
_CROSS = {"table11_cross_test_angle", "table11_cross_test_angle_requirements", "objective5_recommendation"}

#: Per study, from its design: the outputs that must be notes instead of files (every other must be written).
NOTED: dict[str, set[str]] = {
    # no box experiment anywhere; the Objective 1 model needs 3 subjects; test-retest needs 4 repetitions
    "one-subject-3reps": _BOX | _MIXED_TERMS | _RETEST,
    "two-subjects-no-T3": _BOX | _MIXED_TERMS,
    # only T6: no segment pair has its test (head-chest T1/T2, thigh-shank T5), no site two tests
    "one-subject-T0-T6": _BOX | _MIXED_TERMS | _PAIRS | _TABLE7 | _CROSS,
    "right-side-no-feet": _BOX | _MIXED_TERMS | _RETEST,
    # one set: nothing compares the sets; T1 and T5 calibrate different sites
    "frontal-set-only": _BOX | _MIXED_TERMS | _RETEST | _OBJECTIVE1 | _TABLE7 | _TABLE8 | _CROSS,
}

#: Per study: (output, a sentence its Markdown file must hold) for the outputs written with a note.
NOTES: dict[str, list[tuple[str, str]]] = {
    "one-subject-3reps": [
        ("table01_subjects", "SD: needs at least 2 subjects; this study has 1"),
        ("table07_segment_pair_sets_ttest", "head-chest: paired t-test not computable: pairs from 1 subject (S1)"),
        ("table08_incremental_angle_sets_mixed_model", "head: mixed model not computable: 1 subject (S1)"),
    ],
    "two-subjects-no-T3": [
        ("figure05_segmentation", "Figure 5 panel T3: no recording of S1 T3 repetition 1"),
        ("table07_segment_pair_sets_mixed_model", "thighs-shanks: mixed model not computable: 2 subjects (S1, S2)"),
        ("table10_test_retest_sets_mixed_model", "waist: mixed model not computable: 2 subjects"),
        ("objective5_recommendation", "head: Table 11 has no cell of T3 against T1 or T2: not judged"),
    ],
    "one-subject-T0-T6": [
        ("figure05_segmentation", "Figure 5 panel T1: no recording of S1 T1 repetition 1"),
        ("table10_test_retest_sets_ttest", "shank: paired t-test not computable: pairs from 1 subject"),
    ],
    "right-side-no-feet": [
        ("figure05_segmentation", "Figure 5 panel T4 (left): no driver sensor (shank left)"),
        ("objective5_recommendation", "thigh: Table 11 has no cell of T6 against T4 or T5: not judged"),
        ("table07_segment_pair_sets_mixed_model", "head-chest: mixed model not computable: 2 subjects (S1, S2)"),
        ("table08_incremental_angle_sets_mixed_model", "shank: mixed model not computable: 2 subjects"),
    ],
    "frontal-set-only": [
        ("figure05_segmentation", "Figure 5 panel T6: no recording of S1 T6 repetition 1"),
    ],
}
#: Per study: (output, what its note must say the study has).
HAS: dict[str, list[tuple[str, str]]] = {
    "one-subject-3reps": [("table09_test_retest_angle", "at most 3 repetition(s) of a test"),
                          ("objective1_mixed_model_terms", "1 subject (S1): a mixed model needs at least 3 subjects"),
                          ("table04_box_acceleration_correlation", "no box experiment")],
    "right-side-no-feet": [("table10_test_retest_sets_ttest", "at most 2 repetition(s)")],
    "one-subject-T0-T6": [("table11_cross_test_angle", "no site of this study is calibrated from two tests"),
                          ("table06_segment_pair_correlation", "this study has no such pair")],
    "frontal-set-only": [("table03_frontal_lateral_correlation", "this study has one sensor set (frontal)"),
                         ("table07_segment_pair_sets_ttest", "its segment pairs are in 1 set(s) (frontal)")],
}


def _folder(out, name):
    return out / ("results" if name == "objective1_box_correlations" else "figures")


@pytest.fixture(scope="module", params=list(SMALL_STUDIES))
def ran(request, tmp_path_factory):
    """A small study, run through every notebook; its outputs folder and the cells' runs."""
    spec = SMALL_STUDIES[request.param]
    root = tmp_path_factory.mktemp(spec.name)
    study = make_small_study(spec, root / spec.name)
    prepared = prepare(study)
    out = root / "out"
    parameters = parameters_for(study, out)
    with pytest.MonkeyPatch.context() as patch:
        # prepared once, as every setup would (whatever it passes besides the folder: the cache switch)
        patch.setattr(notebook_setup, "prepare", lambda study_dir, **options: prepared)
        runs = {name: run_notebook(name, parameters, skip=STUDY_FREE_CELLS.get(name, ())) for name in NOTEBOOKS}
    return spec, out, runs


@pytest.mark.slow
def test_every_output_is_written_or_noted_as_the_study_allows(ran):
    spec, out, runs = ran
    noted = NOTED[spec.name]
    assert noted <= set(OUTPUTS)
    for name in sorted(set(OUTPUTS) - ACCURACY_OUTPUTS):  # notebook 12 reads make accuracy's results, no study
        folder = _folder(out, name)
        written = [p.name for p in (folder / f"{name}.csv", folder / f"{name}.png") if p.is_file()]
        note = folder / f"{name}.md"
        if name in noted:
            assert not written, f"{spec.name}: {name} should be a note, but {written} were written"
            text = note.read_text(encoding="utf-8")
            assert "Not computed on this study." in text and f"- needs: {OUTPUTS[name].needs}" in text, text
            assert spec.name in text  # the study it is about
        else:
            assert written, f"{spec.name}: {name} was neither written nor noted"
            if name.startswith("table"):
                assert "Not computed" not in note.read_text(encoding="utf-8")
    shown = "".join(run.text() for cells in runs.values() for run in cells)
    for name in noted - _BOX - {"objective1_mixed_model_coefficients"}:
        assert f"({name}) not computed" in shown, f"{spec.name}: the notebook does not show the note of {name}"


@pytest.mark.slow
def test_partial_outputs_say_what_they_leave_out(ran):
    spec, out, runs = ran
    for name, sentence in NOTES.get(spec.name, []):
        text = (_folder(out, name) / f"{name}.md").read_text(encoding="utf-8")
        assert sentence in text, f"{spec.name}: {name}.md lacks {sentence!r}:\n{text}"
        assert sentence in "".join(run.text() for cells in runs.values() for run in cells)
    for name, has in HAS.get(spec.name, []):
        text = (_folder(out, name) / f"{name}.md").read_text(encoding="utf-8")
        assert f"- has: {has}" in text or has in text.split("- has: ", 1)[1], text


@pytest.mark.slow
def test_no_statistic_is_a_silent_nan(ran):
    """Every set comparison written has a p value or says "not computable", with its reason in the notes."""
    spec, out, _ = ran
    import pandas as pd

    for name in ("table07_segment_pair_sets_ttest", "table08_incremental_angle_sets_ttest",
                 "table10_test_retest_sets_ttest"):
        path = out / "figures" / f"{name}.csv"
        if not path.is_file():
            continue
        values = pd.read_csv(path, keep_default_na=False)
        silent = values[(values["p_value"] == "") & (values["label"] != "not computable")]
        assert silent.empty, f"{spec.name}: {name} has p values missing without a reason:\n{silent}"
        if (values["label"] == "not computable").any():
            assert "paired t-test not computable: " in (out / "figures" / f"{name}.md").read_text(encoding="utf-8")
    for name in ("table07_segment_pair_sets_mixed_model", "table08_incremental_angle_sets_mixed_model",
                 "table10_test_retest_sets_mixed_model"):
        path = out / "figures" / f"{name}.md"
        if (out / "figures" / f"{name}.csv").is_file():
            values = pd.read_csv(out / "figures" / f"{name}.csv")
            text = path.read_text(encoding="utf-8")
            for row in values.itertuples(index=False):
                assert pd.notna(row.mixed_p_value) or "mixed model not computable: " in text
                assert pd.notna(row.t_p_value) or "paired t-test not computable: " in text


def test_a_study_without_quiet_stance_is_refused_where_the_paper_needs_it(tmp_path):
    folder = make_small_study(NO_T0, tmp_path / NO_T0.name)
    study = load_study(folder)  # the loader accepts it: the automatic pipeline finds quiet stance elsewhere
    assert "T0" not in set(study.recordings["test"])
    with pytest.raises(StudyError) as error:
        prepare(folder)
    message = str(error.value)
    assert str(folder) in message and "no quiet stance (T0) for 2 of 2 subject(s)" in message
    assert "S1 (sets frontal, lateral); S2 (sets frontal, lateral)" in message
    assert "imu-calib calibrate --auto" in message
    with pytest.raises(StudyError, match="no quiet stance"):  # Table 2's quality figures need it as well
        quality_table(study, reduce_study(study))


@pytest.mark.slow
def test_make_paper_on_a_small_study_with_papermill(tmp_path):
    """``make paper STUDY=...``, notebook by notebook in dependency order, as the Makefile's rule runs them."""
    spec = SMALL_STUDIES["one-subject-T0-T6"]
    study = make_small_study(spec, tmp_path / spec.name)
    out = tmp_path / "out"
    parameters = parameters_for(study, out)
    for name in NOTEBOOKS:
        result = subprocess.run(
            [sys.executable, "-m", "analysis.notebooks", "run", f"notebooks/{name}.ipynb",
             str(out / "notebooks" / f"{name}.ipynb"), *(f"{k}={v}" for k, v in parameters.items())],
            cwd=paths.ROOT, capture_output=True, text=True, timeout=900)
        assert result.returncode == 0, f"{name}:\n{result.stdout[-3000:]}\n{result.stderr[-3000:]}"
    def shown(name):
        executed = json.loads((out / "notebooks" / f"{name}.ipynb").read_text(encoding="utf-8"))
        return "".join("".join(o.get("text", "")) + "".join(o.get("data", {}).get("text/plain", ""))
                       for c in executed["cells"] if c["cell_type"] == "code" for o in c.get("outputs", []))

    assert "Table 6 (table06_segment_pair_correlation) not computed" in shown("03_objective2_segment_correlation")
    assert "Table 11 (table11_cross_test_angle) not computed" in shown("06_objective5_cross_test")
    assert "note: Figure 5 panel T1: no recording of S1 T1 repetition 1" in shown("00_study_overview")
    figures = out / "figures"
    for name in ("table03_frontal_lateral_correlation", "table09_test_retest_angle", "table10_test_retest_sets_ttest",
                 "accuracy_against_truth"):
        assert (figures / f"{name}.csv").is_file(), name
    assert not (figures / "table11_cross_test_angle.csv").exists()
    assert "Not computed" in (figures / "table11_cross_test_angle.md").read_text(encoding="utf-8")
    assert (figures / "reproduction_summary.md").is_file()
