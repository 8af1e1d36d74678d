"""Anatomical calibration of body-worn IMUs from standard motion tests.

Reference implementation of Kong, Sessa, Zecca and Takanishi, *Anatomical Calibration through
Post-Processing of Standard Motion Tests Data*, Sensors 2016, 16(12):2011, reproduced and
extended.

The public surface is importable from here (``from analysis import load_study, calibrate``);
the subpackages are the implementation behind it:

=================  ==========================================================================
``paths``          every default path (overridable by environment variables)
``frames``         the conventions: body frame x forward, y right, z down; units; gravity
``errors``         the one error family (:class:`AnalysisError` and its subclasses)
``checks``         the shared input checks
``protocol``       the paper's vocabulary: tests T0-T6, segments, drivers, Table 2
``layout``         the study folder layout: :func:`load_study`, writers
``method``         the method: calibration (eqs. 1-6), rotations (eqs. 11-16), segmentation
                   (Figure 5), correlation (eqs. 7-10), bout finding
``study``          the paper's study on any study folder: reduction, objectives, statistics,
                   tables, figures
``paper``          the paper's published values, its findings, reproduced vs published
``real``           readers of real third-party recordings and the real-data checks
``simulate``       the simulated cohort with ground truth (the default study)
=================  ==========================================================================

Names are loaded on first use, so ``import analysis`` stays cheap.
"""

from __future__ import annotations

from analysis._lazy import lazy_exports

__version__ = "0.1.0"

#: Public name -> module that defines it.
_PUBLIC: dict[str, str] = {
    # errors
    "AnalysisError": "analysis.errors",
    "InputError": "analysis.errors",
    "StudyError": "analysis.errors",
    "CalibrationError": "analysis.errors",
    "ReaderError": "analysis.errors",
    # the study layout
    "check_study": "analysis.layout",
    "StudyCheck": "analysis.layout",
    "Problem": "analysis.layout",
    "load_study": "analysis.layout",
    "read_recording": "analysis.layout",
    "Study": "analysis.layout",
    "Recording": "analysis.layout",
    # the method
    "calibrate": "analysis.method.calibration",
    "calibrate_from_moments": "analysis.method.calibration",
    "estimate_vertical": "analysis.method.calibration",
    "reduce_repetition": "analysis.method.calibration",
    "Calibration": "analysis.method.calibration",
    "CalibrationOptions": "analysis.method.calibration",
    "MotionMoments": "analysis.method.calibration",
    "angle_between": "analysis.method.rotations",
    "trim_span": "analysis.method.segmentation",
    "find_bouts": "analysis.method.bouts",
    "gate": "analysis.method.bouts",
    "Bout": "analysis.method.bouts",
    # real recordings into the layout
    "read_opensense": "analysis.real.opensense",
    "read_gaitmap": "analysis.real.gaitmap",
    "read_mobgap": "analysis.real.mobilised",
    "RealRecording": "analysis.real.recording",
    "to_study": "analysis.real.recording",
    # the paper's study on any study folder
    "prepare": "analysis.study.pipeline",
    "calibrate_study": "analysis.study.objectives",
    # the simulator
    "generate_study": "analysis.simulate.cohort",
    "SimulationOptions": "analysis.simulate.cohort",
}

__getattr__, __dir__, __all__ = lazy_exports(__name__, _PUBLIC, globals())
