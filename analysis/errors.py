"""The package's one error family.

Every problem the package detects raises a subclass of :class:`AnalysisError`, so a caller can
catch everything the package refuses with one ``except AnalysisError`` and still tell the kinds
apart.  :class:`AnalysisError` derives from :class:`ValueError`: the problems are all about
values (data, metadata, arguments), and code written against ``ValueError`` keeps working.

* :class:`InputError`: an argument of a function is malformed (shape, NaN, a sampling rate
  that is not a positive number, ...); the message names the argument.
* :class:`StudyError`: a study folder does not follow the documented layout
  (``data/README.md``); the message names the file, row, column or sensor.
* :class:`CalibrationError`: the data are well formed but do not allow a calibration (no
  motion, no predominant plane, a plane normal near the vertical, ...).
* :class:`ReaderError`: a third-party recording (OpenSense/Xsens, gaitmap, Mobilise-D) cannot be
  read into the layout.

The notebook tool's :class:`analysis.notebooks.NotebookError` (bad notebook dependencies or
parameters, a failing cell) derives from :class:`AnalysisError` too.
"""

from __future__ import annotations

__all__ = ["AnalysisError", "CalibrationError", "InputError", "ReaderError", "StudyError"]


class AnalysisError(ValueError):
    """Base of every error raised by :mod:`analysis`; the message names the problem."""


class InputError(AnalysisError):
    """A function argument is malformed; the message names the argument and what is wrong."""


class StudyError(AnalysisError):
    """A study folder does not follow the layout; the message names the file and the problem."""


class CalibrationError(AnalysisError):
    """The data do not allow a calibration; the message names the problem."""


class ReaderError(AnalysisError):
    """A third-party recording cannot be read; the message names the file and the problem."""
