"""Anatomical calibration of body-worn IMUs from standard motion tests.

Reference implementation of Kong, Sessa, Zecca and Takanishi, *Anatomical Calibration
through Post-Processing of Standard Motion Tests Data*, Sensors 2016, 16(12):2011.

Modules
-------
frames        conventions (body frame x forward, y right, z down), constants, units
calibration   equations 1-6: vertical from quiet stance, sagittal plane by PCA, moments
segmentation  Figure 5: trimming each repetition from the angular velocity
rotations     equations 11-16: angles between calibrations, subset enumerations
correlation   equations 7-10: time alignment and correlation of calibrated signals
io            the raw-recording study layout, ``load_study`` and ``StudyError``
reduce        the per-recording reduction to verticals and per-repetition moments
objectives    the paper's five objectives on any study; tables, figures, stats, outputs
paper         the paper's published values; comparison: reproduced vs published
readers       real-data readers (OpenSense/Xsens, gaitmap, Mobilise-D)
bouts         bout finding in unlabelled recordings; real_data, validation: real-data checks
simulate      the simulated cohort (default study) and the box experiment
"""

__version__ = "0.1.0"
