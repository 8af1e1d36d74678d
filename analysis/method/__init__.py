"""The method: what turns IMU recordings into anatomical calibrations.

``calibration`` (eqs. 1-6: the vertical from quiet stance, the sagittal plane by PCA on the
samples and their negatives, additive per-repetition moments, quality figures and the paper's
three requirements), ``rotations`` (eqs. 11-16: angles between calibrations and the subset
enumerations of Objectives 3-5), ``segmentation`` (Figure 5 trimming), ``correlation``
(eqs. 7-10: time alignment and correlation of calibrated signals), ``bouts`` (quiet stance,
straight walking, sit-to-stand found in unlabelled recordings, gated on the requirements;
walking bouts cut into strides), ``uncertainty`` (bootstrap bounds of a calibration over
its repetitions or strides, and an accuracy bound with the model term), ``travel`` (the
forward axis from the direction of travel: feet by strapdown integration with zero-velocity
updates, the trunk by the even and odd harmonics of the stride), ``hinge`` (the knee's or
ankle's hinge axis, identified from two adjacent sensors' gyroscopes, as their medial-lateral
axis) and ``auto`` (one sensor calibrated from unlabelled recordings: units found, scored,
summed, signed, with their uncertainty).
These modules import only the base layer (:mod:`analysis.frames`, :mod:`analysis.errors`,
:mod:`analysis.checks`, :mod:`analysis.protocol`), never the study, paper or real-data code.
"""

from analysis._lazy import lazy_exports

_PUBLIC = {
    **{name: "analysis.method.calibration" for name in (
        "Calibration", "CalibrationOptions", "MotionMoments", "body_axes", "calibrate", "calibrate_from_moments",
        "combine", "estimate_vertical", "estimate_verticals", "fit_plane", "geometric_median", "reduce_repetition",
        "reduce_repetitions",
    )},
    **{name: "analysis.method.rotations" for name in (
        "SubsetCalibrations", "angle_between", "cross_test_angles", "incremental_angles", "retest_angles",
        "rotation_angle_deg", "to_last_angles",
    )},
    **{name: "analysis.method.segmentation" for name in (
        "activity_curves", "activity_mask", "active_runs", "close_mask", "moving_std", "segmentation_drivers",
        "trim_span",
    )},
    **{name: "analysis.method.correlation" for name in ("CorrelationResult", "align", "correlate_calibrated",
                                                         "estimate_lag")},
    **{name: "analysis.method.bouts" for name in ("Bout", "bout_table", "find_bouts", "gate", "gate_calibration",
                                                   "quiet_stance_windows", "sit_to_stand_transitions", "split_strides",
                                                   "Stride", "turns", "walking_bouts")},
    **{name: "analysis.method.auto" for name in ("AutoCalibration", "AutoOptions", "Candidates", "calibrate_candidates",
                                                 "calibrate_recording", "find_candidates")},
    **{name: "analysis.method.travel" for name in ("TravelDirection", "foot_forward", "stride_travel",
                                                    "trunk_forward")},
    **{name: "analysis.method.hinge" for name in ("HingeCalibration", "JointAxis", "PairUnits", "calibrate_pair",
                                                  "hinge_calibration", "joint_axis", "pair_units")},
    **{name: "analysis.method.uncertainty" for name in ("CalibrationUncertainty", "calibration_uncertainty",
                                                        "uncertainty_coverage")},
    **{name: "analysis.method.batch" for name in ("comparison_angles", "sensor_subset_matrices", "subset_matrices")},
}

__getattr__, __dir__, __all__ = lazy_exports(__name__, _PUBLIC, globals())
