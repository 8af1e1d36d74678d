"""The interactive explorer's logic: one sensor, one test, chosen repetitions, chosen options.

:func:`explore` loads the raw signals of the chosen repetitions with their Figure 5 trimming,
estimates the vertical from the subject's (first) quiet stance with the chosen estimator, calibrates
from the trimmed repetitions (:func:`analysis.method.calibration.calibrate_from_moments`) with
the chosen plane source and sign rule, and, on a simulated study, measures the error against
the truth.  :func:`explorer_widget` wraps it in ipywidgets for ``notebooks/11_explorer.ipynb``;
:func:`analysis.study.figures.figure_exploration` draws it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from analysis.errors import CalibrationError, InputError
from analysis.layout import Study
from analysis.method.calibration import (
    PLANE_SOURCES,
    SIGN_RULES,
    STATIC_ESTIMATORS,
    Calibration,
    CalibrationOptions,
    calibrate_from_moments,
    estimate_vertical,
    reduce_repetition,
)
from analysis.method.rotations import angle_between
from analysis.protocol import STATIC_TEST
from analysis.study.reduce import sensor_masks

#: The sign choices of the explorer: the sensor's right-axis hint (the study's), a rule, or none.
HINT = "right-axis hint"
SIGN_CHOICES = (HINT, *SIGN_RULES, "none")


@dataclass(frozen=True)
class Exploration:
    """What :func:`explore` computed for one choice.

    Attributes
    ----------
    subject_id, sensor_id, test
        The choice.
    repetitions
        The repetitions used, ascending.
    signals
        One dict per repetition: ``repetition``, ``time_s`` (N,), ``acc`` (N, 3) m/s^2,
        ``gyr`` (N, 3) rad/s, ``mask`` (N,) the Figure 5 trimming.
    calibration
        The calibration, or ``None`` when it was refused.
    refusal
        The refusal's message (``""`` when calibrated).
    true_calibration
        The simulated truth ``0_iR``, or ``None``.
    summary
        One row: the quality figures, the paper's requirements, the angle to the truth.
    """

    subject_id: str
    sensor_id: str
    test: str
    repetitions: tuple[int, ...]
    signals: list[dict]
    calibration: Calibration | None
    refusal: str
    true_calibration: np.ndarray | None
    summary: pd.DataFrame


def choices(study: Study) -> dict[str, list]:
    """What the explorer can choose from in ``study``.

    Parameters
    ----------
    study
        A loaded study.

    Returns
    -------
    dict
        ``subjects``, ``sensors`` (ids), ``tests`` (the motion tests recorded) and
        ``repetitions`` (every repetition number recorded in a motion test).
    """
    motion = study.recordings[study.recordings.test != STATIC_TEST]
    return {"subjects": list(study.subjects.subject_id), "sensors": list(study.sensors.sensor_id),
            "tests": sorted(motion.test.unique()), "repetitions": sorted(int(r) for r in motion.repetition.unique())}


def calibration_summary(calibration: Calibration | None, refusal: str = "",
                        true_calibration=None) -> pd.DataFrame:
    """One row of what says how far to trust a calibration (and, with a truth, how far off it is).

    Parameters
    ----------
    calibration
        The calibration, or ``None`` when refused.
    refusal
        The refusal's message.
    true_calibration
        The true ``0_iR``, or ``None``.

    Returns
    -------
    pandas.DataFrame
        One row: ``calibrated``, the repetitions and samples used, the plane's quality figures,
        the sign rule, the paper's three requirements, ``angle_to_truth_deg`` (eq. 14; NaN
        without a truth or a calibration) and ``refusal``.
    """
    row: dict = {"calibrated": calibration is not None}
    if calibration is not None:
        row.update({
            "n_repetitions": calibration.n_repetitions, "n_samples": calibration.n_samples,
            "plane_source": calibration.plane_source, "planarity_ratio": calibration.planarity_ratio,
            "sagittal_fraction": calibration.sagittal_fraction,
            "normal_vertical_angle_deg": calibration.normal_vertical_angle_deg,
            "range_of_motion_deg": calibration.range_of_motion_deg, "pitch_fraction": calibration.pitch_fraction,
            "plane_agreement_deg": calibration.plane_agreement_deg, "sign_rule": calibration.sign_rule,
            "sign_resolved": calibration.sign_resolved, "meets_sagittal": calibration.meets_sagittal,
            "meets_pitch": calibration.meets_pitch, "meets_range_of_motion": calibration.meets_range_of_motion})
    row["angle_to_truth_deg"] = (float(angle_between(calibration.matrix, true_calibration))
                                 if calibration is not None and true_calibration is not None else np.nan)
    row["refusal"] = refusal
    return pd.DataFrame([row])


def explore(study: Study, subject_id: str, sensor_id: str, test: str, repetitions=None, *,
            static_estimator: str = "median", plane_source: str = "acc", sign: str = HINT,
            truth=None) -> Exploration:
    """Calibrate one sensor from chosen repetitions of one test, with chosen options.

    Parameters
    ----------
    study
        A loaded study.
    subject_id, sensor_id, test
        The choice (``test`` a motion test).
    repetitions
        Repetition numbers (default: every one recorded).
    static_estimator, plane_source
        :class:`analysis.method.calibration.CalibrationOptions` fields.
    sign
        One of :data:`SIGN_CHOICES`: the study's right-axis hint, a sign rule, or ``"none"``.
    truth
        ``(subject_id, sensor_id) -> 0_iR`` (:func:`analysis.study.truth.read_true_calibrations`), or ``None``.

    Returns
    -------
    Exploration
        The signals, the calibration (or its refusal) and the summary.
    """
    available = choices(study)
    for name, value, known in (("subject_id", subject_id, available["subjects"]),
                               ("sensor_id", sensor_id, available["sensors"]), ("test", test, available["tests"])):
        if value not in known:
            raise InputError(f"{study.name}: {name} {value!r} is not one of {known}")
    if sign not in SIGN_CHOICES:
        raise InputError(f"sign must be one of {SIGN_CHOICES}, got {sign!r}")
    options = CalibrationOptions(static_estimator=static_estimator, plane_source=plane_source,
                                 sign_rule=sign if sign in SIGN_RULES else None)  # refuses bad options by name
    of_subject = study.recordings[study.recordings.subject_id == subject_id]
    recorded = sorted(int(r) for r in of_subject[of_subject.test == test].repetition)
    static = sorted(int(r) for r in of_subject[of_subject.test == STATIC_TEST].repetition)
    if not static:
        raise InputError(f"{study.name}: {subject_id} has no {STATIC_TEST} recording for the vertical (quiet stance); "
                         "`imu-calib calibrate --auto` finds quiet stance in the other recordings")
    wanted = recorded if repetitions is None else sorted({int(r) for r in repetitions})
    if not wanted or any(r not in recorded for r in wanted):
        raise InputError(f"{study.name}: {subject_id} {test}: repetitions {wanted} are not among the recorded "
                         f"{recorded}")
    signals = []
    for repetition in wanted:
        recording = study.load_recording(subject_id, test, repetition)
        signals.append({"repetition": repetition, "time_s": np.asarray(recording.time_s),
                        "acc": np.asarray(recording.acc[sensor_id]), "gyr": np.asarray(recording.gyr[sensor_id]),
                        "mask": sensor_masks(recording, study.sensors)[sensor_id],
                        "sampling_rate_hz": recording.sampling_rate_hz})
    true_calibration = None if truth is None else truth.get((subject_id, sensor_id))
    calibration, refusal = None, ""
    try:
        quiet = study.load_recording(subject_id, STATIC_TEST, static[0])
        vertical = estimate_vertical(quiet.acc[sensor_id], estimator=static_estimator,
                                     min_samples=options.min_static_samples)
        moments = [reduce_repetition(s["acc"][s["mask"]], s["gyr"][s["mask"]], sampling_rate_hz=s["sampling_rate_hz"])
                   for s in signals]
        calibration = calibrate_from_moments(vertical, moments, options=options,
                                             right_axis=study.right_axis_vector(sensor_id) if sign == HINT else None)
    except CalibrationError as error:
        refusal = f"{subject_id} {sensor_id} {test}: {error}"
    return Exploration(subject_id=subject_id, sensor_id=sensor_id, test=test, repetitions=tuple(wanted),
                       signals=signals, calibration=calibration, refusal=refusal,
                       true_calibration=None if true_calibration is None else np.asarray(true_calibration),
                       summary=calibration_summary(calibration, refusal, true_calibration))


def show_exploration(exploration: Exploration) -> None:
    """Display one view in a notebook: :func:`analysis.study.figures.figure_exploration` and the summary.

    Parameters
    ----------
    exploration
        What :func:`explore` returned.
    """
    import matplotlib.pyplot as plt
    from IPython.display import display

    from analysis.study.figures import figure_exploration
    from analysis.study.outputs import rounded

    figure = figure_exploration(exploration)
    display(figure, rounded(exploration.summary, 3))
    plt.close(figure)


def explorer_widget(study: Study, truth=None, *, show=None):
    """The interactive explorer: dropdowns for the choice and the options, the view below them.

    Parameters
    ----------
    study
        A loaded study.
    truth
        As for :func:`explore`.
    show
        ``show(exploration)`` draws one view (default :func:`show_exploration`).

    Returns
    -------
    ipywidgets.VBox
        The controls and an output area updated on every change.
    """
    import ipywidgets as widgets

    available = choices(study)
    controls = {
        "subject_id": widgets.Dropdown(options=available["subjects"], description="subject"),
        "sensor_id": widgets.Dropdown(options=available["sensors"], description="sensor"),
        "test": widgets.Dropdown(options=available["tests"], description="test"),
        "repetitions": widgets.SelectMultiple(options=available["repetitions"], value=tuple(available["repetitions"]),
                                              description="repetitions"),
        "static_estimator": widgets.Dropdown(options=STATIC_ESTIMATORS, description="estimator"),
        "plane_source": widgets.Dropdown(options=PLANE_SOURCES, description="plane source"),
        "sign": widgets.Dropdown(options=SIGN_CHOICES, description="sign"),
    }
    output = widgets.Output()

    def update(_change=None) -> None:
        values = {name: control.value for name, control in controls.items()}
        with output:
            output.clear_output(wait=True)
            try:
                exploration = explore(study, **values, truth=truth)
            except InputError as error:
                print(error)
                return
            (show or show_exploration)(exploration)

    for control in controls.values():
        control.observe(update, names="value")
    update()
    return widgets.VBox([widgets.HBox(list(controls.values())[:4]), widgets.HBox(list(controls.values())[4:]),
                         output])


__all__ = ["HINT", "SIGN_CHOICES", "Exploration", "calibration_summary", "choices", "explore", "explorer_widget",
           "show_exploration"]
