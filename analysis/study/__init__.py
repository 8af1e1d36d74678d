"""The paper's study on any study folder, from loaded recordings to tables and figures.

``reduce`` (the one pass over the samples: verticals from T0, Figure 5 trimming, per-repetition
moments), ``objectives`` (the five objectives: calibrations of every site, test and subset,
correlations, convergence, test-retest, cross-test, set comparisons), ``pipeline`` (a study
folder to calibrations in one call), ``stats`` (summaries and tests), ``tables`` and ``figures``
(the paper's layouts and the one figure style; builders compute nothing beyond what they draw),
``outputs`` (atomic CSV/Markdown/PNG/PDF writers), ``truth`` (a simulated study's ground truth and
the accuracy against it), ``plane_fit`` (Figure 2's two normals), ``summaries`` (small summaries
shown by the notebooks), ``auto`` (every sensor calibrated from its recordings as unlabelled, and
the accuracy of that against a simulated truth), ``repeatability`` (Tables 9 and 11 on the
requirement-meeting calibrations, repeatability against accuracy), ``synchronous`` (bouts shared
by the synchronous sensors of a set), ``needs`` (what each table and figure needs of a study, stated
once, and ``publish``, the writer that gives the output or a note saying what is missing),
``notebook`` (the one setup call of every notebook) and ``bench`` (``make bench``).
"""

from analysis._lazy import lazy_exports

_PUBLIC = {
    **{name: "analysis.study.reduce" for name in ("ReducedStudy", "SegmentationSettings", "reduce_recording",
                                                   "reduce_study")},
    **{name: "analysis.study.objectives" for name in (
        "StudyCalibrations", "calibrate_study", "convergence_table", "correlation_table", "cross_test_table",
        "measured_extraction", "quality_table", "require_quiet_stance", "resettable_table", "set_comparison",
        "set_comparison_models",
    )},
    **{name: "analysis.study.pipeline" for name in ("Prepared", "box_correlation_table", "prepare", "resolve")},
    **{name: "analysis.study.needs" for name in ("OUTPUTS", "Unavailable", "publish", "unavailable")},
    **{name: "analysis.study.stats" for name in ("format_mean_sd", "mean_sd", "paired_t_test", "summarise")},
    **{name: "analysis.study.outputs" for name in ("rounded", "save_figure", "write_table")},
    **{name: "analysis.study.truth" for name in ("accuracy_table", "read_true_calibrations")},
    **{name: "analysis.study.auto" for name in ("requirement_rules_table",)},
    **{name: "analysis.study.stats" for name in ("conclusions_differ", "mixed_model_effect", "mixed_model_terms")},
    **{name: "analysis.study.notebook" for name in ("setup",)},
    **{name: "analysis.study.auto" for name in ("StudyAutoCalibrations", "auto_accuracy", "calibrate_study_auto")},
    **{name: "analysis.study.repeatability" for name in ("meeting_requirements", "repeatability_vs_accuracy",
                                                          "requirement_flags")},
}

__getattr__, __dir__, __all__ = lazy_exports(__name__, _PUBLIC, globals())
