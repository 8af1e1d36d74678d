"""Real third-party recordings: readers into the study layout and the method's checks on them.

One reader module per format returns a :class:`RealRecording` in the project's conventions
(:mod:`~analysis.real.opensense` for the Xsens MT Manager export of the OpenSense example,
:mod:`~analysis.real.gaitmap` for gaitmap's foot IMUs with motion capture and stride
events, :mod:`~analysis.real.mobilised` for the Mobilise-D lower-back CSV files);
:mod:`~analysis.real.recording` holds that type, :class:`ReaderError` and :func:`to_study`,
which writes recordings as a study folder :func:`analysis.layout.load_study` loads;
:mod:`~analysis.real.checks` has the checks that need no ground truth (equivariance,
split-half, vertical and heading agreement) and :mod:`~analysis.real.analyses` runs the
method and the checks on the three example data sets in ``../shared/datasets``
(:func:`available`) for the real-data notebook.
"""

from analysis.real.analyses import (
    analyse_gaitmap,
    analyse_mobgap,
    analyse_opensense,
    available,
    bout_panels,
    summary,
)
from analysis.real.gaitmap import (
    read_gaitmap,
    read_gaitmap_mocap,
    read_gaitmap_stride_events,
)
from analysis.real.mobilised import mobgap_files, read_mobgap
from analysis.real.opensense import read_opensense
from analysis.real.recording import ReaderError, RealRecording, SensorInfo, to_study

__all__ = [
    "ReaderError",
    "RealRecording",
    "SensorInfo",
    "analyse_gaitmap",
    "analyse_mobgap",
    "analyse_opensense",
    "available",
    "bout_panels",
    "mobgap_files",
    "read_gaitmap",
    "read_gaitmap_mocap",
    "read_gaitmap_stride_events",
    "read_mobgap",
    "read_opensense",
    "summary",
    "to_study",
]
