"""The project's one plotting style and the builders of the paper's figures.

Builders take computed tables (from :mod:`analysis.study.objectives`) and return a matplotlib
figure; they compute nothing beyond what they draw.  Save with
:func:`analysis.study.outputs.save_figure`.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import seaborn as sns

from analysis.method.segmentation import DEFAULT_THRESHOLD, activity_curves
from analysis.protocol import MOTION_TESTS, SEGMENTS


def use_style() -> None:
    """The one style of every figure (call once per notebook)."""
    sns.set_theme(context="paper", style="whitegrid", palette="colorblind", font_scale=1.0)
    plt.rcParams.update({"figure.dpi": 100, "savefig.bbox": "tight", "svg.hashsalt": "kong2016"})


def _segments(frame: pd.DataFrame, column: str = "segment") -> list[str]:
    present = list(frame[column].unique())
    ordered = [s for s in SEGMENTS if s in present]
    return ordered + sorted(s for s in present if s not in ordered)


def figure02_plane_fit(samples: np.ndarray, *, title: str = "") -> plt.Figure:
    """Figure 2: the plane fitted to accelerations without (a) and with (b) their negatives.

    Parameters
    ----------
    samples
        (N, 3) specific force of one sensor during a motion, sensor frame, m/s^2.
    """
    samples = np.asarray(samples, dtype=float)
    centred = samples - samples.mean(axis=0)
    normal_a = np.linalg.svd(centred, full_matrices=False)[2][2]
    both = np.vstack([samples, -samples])
    normal_b = np.linalg.svd(both, full_matrices=False)[2][2]
    figure = plt.figure(figsize=(9, 4.2))
    for index, (data, normal, centre, label) in enumerate(
        ((samples, normal_a, samples.mean(axis=0), "(a) PCA on the samples: plane through their centroid"),
         (both, normal_b, np.zeros(3), "(b) with the origin-symmetric samples: plane through 0"))
    ):
        axis = figure.add_subplot(1, 2, index + 1, projection="3d")
        step = max(1, data.shape[0] // 1500)
        axis.scatter(*data[::step].T, s=2, alpha=0.4)
        extent = np.abs(data).max()
        u = np.cross(normal, [1.0, 0.0, 0.0] if abs(normal[0]) < 0.9 else [0.0, 1.0, 0.0])
        u /= np.linalg.norm(u)
        v = np.cross(normal, u)
        grid = np.linspace(-extent, extent, 2)
        gu, gv = np.meshgrid(grid, grid)
        plane = centre[:, None, None] + u[:, None, None] * gu + v[:, None, None] * gv
        axis.plot_surface(*plane, alpha=0.25, color="C1")
        axis.quiver(*centre, *(normal * extent * 0.6), color="C3")
        axis.scatter([0], [0], [0], color="k", s=15)
        axis.set_title(label, fontsize=8)
        axis.set_xlabel("x (m/s²)")
        axis.set_ylabel("y (m/s²)")
        axis.set_zlabel("z (m/s²)")
    if title:
        figure.suptitle(title)
    return figure


def figure05_segmentation(examples: list[dict]) -> plt.Figure:
    """Figure 5: the two activity curves, the threshold and the trimmed span per recording.

    Parameters
    ----------
    examples
        One dict per panel: ``title``, ``time_s``, ``gyr`` (driver gyroscope(s), as for
        :func:`analysis.method.segmentation.activity_curves`), ``sampling_rate_hz``, ``mask``.
    """
    figure, axes = plt.subplots(len(examples), 1, figsize=(8, 1.8 * len(examples)), sharex=False, squeeze=False)
    for axis, example in zip(axes[:, 0], examples):
        curves = activity_curves(example["gyr"], example["sampling_rate_hz"])
        t = example["time_s"]
        axis.plot(t, curves.squared_modulus, label="normalised squared modulus of angular velocity", lw=1)
        axis.plot(t, curves.squared_moving_std, label="... of its moving SD (0.2 s)", lw=1)
        axis.axhline(DEFAULT_THRESHOLD, color="k", lw=0.8, ls="--", label="threshold 0.1")
        axis.fill_between(t, 0, 1.05, where=example["mask"], color="C2", alpha=0.15, label="trimmed data")
        axis.set_ylim(0, 1.05)
        axis.set_title(example["title"], fontsize=9, loc="left")
        axis.set_ylabel("normalised")
    axes[-1, 0].set_xlabel("time (s)")
    axes[0, 0].legend(fontsize=7, loc="upper right", ncol=2)
    figure.tight_layout()
    return figure


def _small_multiples(groups, height_in: float, draw, *, xlabel: str, ylabel: str, title: str) -> plt.Figure:
    """One panel per group, sharing the y axis; ``draw(axis, name)`` fills a panel."""
    figure, axes = plt.subplots(1, len(groups), figsize=(2.3 * len(groups), height_in), sharey=True, squeeze=False)
    for axis, name in zip(axes[0], groups, strict=True):
        draw(axis, name)
        axis.set_title(name)
        axis.set_xlabel(xlabel)
        axis.legend(title="Tex", fontsize=6, title_fontsize=6)
    axes[0, 0].set_ylabel(ylabel)
    if title:
        figure.suptitle(title)
    figure.tight_layout()
    return figure


def figure_correlation_by_test(frame: pd.DataFrame, *, group: str = "segment", value: str = "r",
                               title: str = "") -> plt.Figure:
    """Figures 6 and 8: correlation per applied test, by extraction test, per segment (pair)."""
    groups = _segments(frame, group) if group == "segment" else sorted(frame[group].unique())

    def draw(axis, name):
        data = frame[frame[group] == name]
        sns.pointplot(data=data, x="tap", y=value, hue="tex", order=[t for t in MOTION_TESTS if t in set(data.tap)],
                      hue_order=sorted(data.tex.unique()), errorbar="sd", dodge=0.4, markersize=3,
                      linewidth=1, ax=axis)

    return _small_multiples(groups, 3.2, draw, xlabel="Tap", ylabel="correlation", title=title)


def figure_angles_by_repetitions(frame: pd.DataFrame, *, title: str = "") -> plt.Figure:
    """Figures 9 and 10: mean error angle against the number of repetitions, per segment."""

    def draw(axis, name):
        data = frame[frame.segment == name]
        sns.pointplot(data=data, x="k", y="angle_deg", hue="tex", hue_order=sorted(data.tex.unique()),
                      errorbar=None, markersize=3, linewidth=1, ax=axis)

    return _small_multiples(_segments(frame), 3.0, draw, xlabel="repetitions k", ylabel="mean error angle (deg)",
                            title=title)


_BOUT_COLOURS = {"quiet_stance": "C2", "walking": "C0", "turn": "C3", "sit_to_stand": "C4",
                 "stand_to_sit": "C5", "transition": "C4"}


def figure_bouts(panels: list[dict]) -> plt.Figure:
    """The selected bouts over the raw signals: |acc| and |gyr| per panel, bouts shaded.

    Parameters
    ----------
    panels
        One dict per panel: ``title``, ``time_s``, ``acc`` (N, 3), ``gyr`` (N, 3), ``bouts``
        (:class:`analysis.method.bouts.Bout` list; accepted ones solid, rejected hatched),
        as :func:`analysis.real.analyses.bout_panels` selects them for the real-data figure.
    """
    figure, axes = plt.subplots(len(panels), 1, figsize=(9, 2.0 * len(panels)), squeeze=False)
    for axis, panel in zip(axes[:, 0], panels):
        t = np.asarray(panel["time_s"]) - panel["time_s"][0]
        axis.plot(t, np.linalg.norm(panel["acc"], axis=1), lw=0.6, color="0.3", label="|acc| (m/s²)")
        twin = axis.twinx()
        twin.plot(t, np.linalg.norm(panel["gyr"], axis=1), lw=0.6, color="C1", alpha=0.7, label="|gyr| (rad/s)")
        twin.set_ylabel("|gyr| (rad/s)")
        seen = set()
        for bout in panel["bouts"]:
            colour = _BOUT_COLOURS.get(bout.kind, "0.7")
            label = bout.kind if bout.kind not in seen else None
            seen.add(bout.kind)
            rejected = bout.accepted is False
            axis.axvspan(t[bout.start], t[min(bout.stop, len(t)) - 1], color=colour, alpha=0.1 if rejected else 0.25,
                         hatch="//" if rejected else None, label=label, lw=0)
        axis.set_title(panel["title"], fontsize=9, loc="left")
        axis.set_ylabel("|acc| (m/s²)")
        axis.legend(fontsize=6, loc="upper right", ncol=4)
    axes[-1, 0].set_xlabel("time (s)")
    figure.tight_layout()
    return figure


def figure_repeatability_vs_accuracy(table: pd.DataFrame, *, title: str = "") -> plt.Figure:
    """Test-retest angle against the error to the truth, one point per segment and test.

    Parameters
    ----------
    table
        :func:`analysis.study.repeatability.repeatability_vs_accuracy` (medians over subjects
        and sensors).
    title
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
        Log-log axes with the identity line: a point far above it is repeatable but not accurate;
        filled markers where at least half the calibrations meet the paper's requirements.
    """
    use_style()
    figure, axis = plt.subplots(figsize=(5.0, 4.2))
    segments = list(dict.fromkeys(table["segment"]))
    colours = {name: f"C{k}" for k, name in enumerate(segments)}
    low = float(np.nanmin(table[["median_retest_angle_deg", "median_error_deg"]].to_numpy())) / 2.0
    high = float(np.nanmax(table[["median_retest_angle_deg", "median_error_deg"]].to_numpy())) * 2.0
    axis.plot([low, high], [low, high], color="0.6", linewidth=0.8, label="error = test-retest angle")
    for row in table.itertuples(index=False):
        meets = row.share_meeting_requirements >= 0.5
        axis.scatter(row.median_retest_angle_deg, row.median_error_deg, s=28, color=colours[row.segment],
                     facecolors=colours[row.segment] if meets else "none", linewidths=1.0)
        axis.annotate(row.tex, (row.median_retest_angle_deg, row.median_error_deg), fontsize=6,
                      xytext=(3, 2), textcoords="offset points")
    for name in segments:
        axis.scatter([], [], color=colours[name], s=28, label=name)
    axis.scatter([], [], facecolors="none", edgecolors="0.3", s=28, label="< half meet the requirements")
    axis.set_xscale("log")
    axis.set_yscale("log")
    axis.set_xlim(low, high)
    axis.set_ylim(low, high)
    axis.set_aspect("equal")
    axis.set_xlabel("median test-retest angle, eq. 15 (deg)")
    axis.set_ylabel("median error against the truth (deg)")
    axis.legend(fontsize=6, loc="lower right")
    if title:
        axis.set_title(title)
    figure.tight_layout()
    return figure
