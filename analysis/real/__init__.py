"""Real third-party recordings: readers into the study layout and the method's checks on them.

One reader module per format returns a :class:`RealRecording` in the project's conventions
(:mod:`~analysis.real.opensense` for the Xsens MT Manager export of the OpenSense example,
:mod:`~analysis.real.gaitmap` for gaitmap's foot IMUs with motion capture and stride
events, :mod:`~analysis.real.mobilised` for the Mobilise-D lower-back CSV files,
:mod:`~analysis.real.generic_csv` for any CSV export described by a column map);
:mod:`~analysis.real.recording` holds that type, :class:`ReaderError` and :func:`to_study`,
which writes recordings as a study folder :func:`analysis.layout.load_study` loads;
:mod:`~analysis.real.checks` has the checks that need no ground truth (equivariance,
split-half, vertical and heading agreement) and :mod:`~analysis.real.analyses` runs the
method and the checks on the three example data sets in ``../shared/datasets``
(:func:`available`) for the real-data notebook.
"""

from analysis._lazy import lazy_exports

_PUBLIC = {
    **{name: "analysis.real.analyses" for name in ("analyse_gaitmap", "analyse_mobgap", "analyse_opensense",
                                                    "available", "bout_panels", "gaitmap_per_stride_table", "summary")},
    **{name: "analysis.real.gaitmap" for name in ("read_gaitmap", "read_gaitmap_mocap",
                                                   "read_gaitmap_stride_events")},
    **{name: "analysis.real.mobilised" for name in ("mobgap_files", "read_mobgap")},
    "read_opensense": "analysis.real.opensense",
    **{name: "analysis.real.generic_csv" for name in ("read_column_map", "read_csv_recording")},
    **{name: "analysis.real.recording" for name in ("RealRecording", "SensorInfo", "to_study")},
}

__getattr__, __dir__, __all__ = lazy_exports(__name__, _PUBLIC, globals())
