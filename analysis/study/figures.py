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
from matplotlib.colors import SymLogNorm

from analysis.errors import InputError
from analysis.method.segmentation import DEFAULT_THRESHOLD, activity_curves
from analysis.protocol import MOTION_TESTS, SEGMENTS
from analysis.study.plane_fit import FITS, OUT_OF_PLANE_KINDS, SWEEP_DIFFERENCE, plane_normals


def use_style() -> None:
    """The one style of every figure (call once per notebook)."""
    sns.set_theme(context="paper", style="whitegrid", palette="colorblind", font_scale=1.0)
    plt.rcParams.update({"figure.dpi": 100, "savefig.bbox": "tight", "svg.hashsalt": "kong2016"})


#: What the error bars of every figure show (seaborn's ``errorbar``), and its words: decided here once.
ERROR_BAR = "sd"
_ERROR_BAR_WORDS = {"sd": ("mean ± SD", ""), None: ("mean", "; no error bar")}
#: The columns that replicate a plotted point, in the order they are named, and their plural.
REPLICATES: dict[str, str] = {"subject_id": "subjects", "sensor_id": "sensors", "set": "sets", "side": "sides",
                              "repetition": "repetitions", "subset": "subsets of repetitions"}
#: Replicates that a sensor already names (its set and side).
_NAMED_BY_SENSOR = ("set", "side")


def error_bar_label(frame: pd.DataFrame, point: list[str], errorbar: str | None = ERROR_BAR) -> str:
    """What one plotted point and its error bar are: the statistic and what it spreads over.

    Parameters
    ----------
    frame
        The plotted rows.
    point
        The columns that make one point (panel, x and hue).
    errorbar
        :data:`ERROR_BAR` or ``None`` (the point is a mean without a bar).

    Returns
    -------
    str
        E.g. ``"mean ± SD over subjects, sides and repetitions (n = 25-50 per point)"``: the
        :data:`REPLICATES` columns that vary within a point, and the range of rows per point.
    """
    if errorbar not in _ERROR_BAR_WORDS:
        raise InputError(f"errorbar: {errorbar!r} has no words; known: {list(_ERROR_BAR_WORDS)}")
    groups = frame.groupby(point, observed=True)
    varying = [c for c in REPLICATES if c in frame.columns and c not in point and (groups[c].nunique() > 1).any()]
    if "sensor_id" in varying:
        varying = [c for c in varying if c not in _NAMED_BY_SENSOR]
    names = [REPLICATES[c] for c in varying]
    over = f" over {', '.join(names[:-1])} and {names[-1]}" if len(names) > 1 else (f" over {names[0]}" if names
                                                                                       else "")
    sizes = groups.size()
    n = f"{sizes.min()}" if sizes.min() == sizes.max() else f"{sizes.min()}-{sizes.max()}"
    statistic, note = _ERROR_BAR_WORDS[errorbar]
    return f"{statistic}{over} (n = {n} per point{note})"


def _segments(frame: pd.DataFrame, column: str = "segment") -> list[str]:
    present = list(frame[column].unique())
    ordered = [s for s in SEGMENTS if s in present]
    return ordered + sorted(s for s in present if s not in ordered)


def figure02_plane_fit(samples: np.ndarray, *, title: str = "", true_axis=None) -> plt.Figure:
    """Figure 2: the plane fitted to accelerations without (a) and with (b) their negatives.

    Both panels share one cube of equal scales on the three axes, centred on the origin.

    Parameters
    ----------
    samples
        (N, 3) specific force of one sensor during a motion, sensor frame, m/s^2.
    title
        The figure's title.
    true_axis
        The true medial-lateral axis in the sensor frame (a unit 3-vector), drawn when given.

    Returns
    -------
    matplotlib.figure.Figure
        Two 3-D panels with a shared legend.
    """
    samples = np.asarray(samples, dtype=float)
    normals = plane_normals(samples)
    both = np.vstack([samples, -samples])
    extent = float(np.abs(both).max())
    figure = plt.figure(figsize=(9, 4.8))
    panels = ((normals["centroid"], samples.mean(axis=0), FITS["centroid"]),
              (normals["origin"], np.zeros(3), FITS["origin"]))
    for index, (normal, centre, label) in enumerate(panels):
        axis = figure.add_subplot(1, 2, index + 1, projection="3d")
        step = max(1, samples.shape[0] // 1500)
        axis.scatter(*samples[::step].T, s=2, alpha=0.4, color="C0", label="samples a")
        if index == 1:
            axis.scatter(*(-samples[::step]).T, s=2, alpha=0.4, color="C4", label="origin-symmetric samples -a")
        u = np.cross(normal, [1.0, 0.0, 0.0] if abs(normal[0]) < 0.9 else [0.0, 1.0, 0.0])
        u /= np.linalg.norm(u)
        v = np.cross(normal, u)
        grid = np.linspace(-0.8 * extent, 0.8 * extent, 2)
        gu, gv = np.meshgrid(grid, grid)
        plane = centre[:, None, None] + u[:, None, None] * gu + v[:, None, None] * gv
        axis.plot_surface(*plane, alpha=0.25, color="C1", label="fitted plane")
        axis.quiver(*centre, *(normal * extent * 0.6), color="C3", label="fitted normal")
        if true_axis is not None:
            axis.quiver(0, 0, 0, *(np.asarray(true_axis, dtype=float) * extent * 0.6), color="k", linestyle="--",
                        label="true medial-lateral axis")
        axis.scatter([0], [0], [0], color="k", s=15, label="origin")
        axis.set_xlim(-extent, extent)
        axis.set_ylim(-extent, extent)
        axis.set_zlim(-extent, extent)
        axis.set_box_aspect((1, 1, 1))
        axis.set_title(label, fontsize=8)
        axis.set_xlabel("x (m/s²)")
        axis.set_ylabel("y (m/s²)")
        axis.set_zlabel("z (m/s²)")
    handles, labels = axis.get_legend_handles_labels()
    figure.legend(handles, labels, loc="lower center", ncol=3, fontsize=7, markerscale=3)
    if title:
        figure.suptitle(title)
    return figure


def figure02_plane_fit_example(example) -> plt.Figure:
    """Figure 2 of a :class:`analysis.study.plane_fit.PlaneFitExample`, titled by it (true axis when known).

    Parameters
    ----------
    example : analysis.study.plane_fit.PlaneFitExample
        The recording shown (:func:`analysis.study.plane_fit.figure02_example`).

    Returns
    -------
    matplotlib.figure.Figure
        :func:`figure02_plane_fit`.
    """
    true_axis = None if example.true_calibration is None else example.true_calibration[1]
    return figure02_plane_fit(example.samples, title=example.title, true_axis=true_axis)


def figure02_plane_fit_sweep(sweep: pd.DataFrame, *, title: str = "") -> plt.Figure:
    """The Figure 2 sweep: error of fit (b) minus error of fit (a), per kind and lever arm.

    Parameters
    ----------
    sweep
        :func:`analysis.study.plane_fit.plane_fit_sweep`'s table.
    title
        The figure's title.

    Returns
    -------
    matplotlib.figure.Figure
        One map per out-of-plane kind (rows) and lever arm (columns): range of motion against
        out-of-plane share, each cell annotated with the difference in degrees; blue where the
        origin-symmetric fit (b) is closer to the truth, red where the centroid fit (a) is.
    """
    kinds = [k for k in OUT_OF_PLANE_KINDS if k in set(sweep.kind)]
    arms = sorted(sweep.lever_arm_m.unique())
    figure, axes = plt.subplots(len(kinds), len(arms), figsize=(3.6 * len(arms), 2.9 * len(kinds)),
                                sharex=True, sharey=True, squeeze=False)
    norm = SymLogNorm(linthresh=1.0, vmin=-90.0, vmax=90.0, base=10)
    for row, kind in enumerate(kinds):
        for column, arm in enumerate(arms):
            axis = axes[row, column]
            grid = sweep[(sweep.kind == kind) & (sweep.lever_arm_m == arm)].pivot(
                index="out_of_plane_share", columns="range_of_motion_deg", values=SWEEP_DIFFERENCE)
            image = axis.imshow(grid.to_numpy(), cmap="RdBu_r", norm=norm, origin="lower", aspect="auto")
            for (i, j), value in np.ndenumerate(grid.to_numpy()):
                text = (f"{value:.0f}" if abs(value) >= 1 else f"{value:.1f}").replace("-0.0", "0.0")
                axis.text(j, i, text, ha="center", va="center", fontsize=5.5, color="w" if abs(value) > 20 else "k")
            axis.set_xticks(range(grid.shape[1]), [f"{v:g}" for v in grid.columns])
            axis.set_yticks(range(grid.shape[0]), [f"{v:g}" for v in grid.index])
            axis.grid(False)
            axis.set_title(f"{OUT_OF_PLANE_KINDS[kind].split(':')[0]}, lever arm {arm:g} m", fontsize=8)
    figure.supxlabel("range of motion (deg, peak to peak)", fontsize=9)
    figure.supylabel("out-of-plane share (RMS out-of-plane angle / RMS swing angle)", fontsize=9)
    figure.colorbar(image, ax=axes, shrink=0.8, ticks=[-90, -10, -1, 0, 1, 10, 90], label="error (b) - error (a), deg\n"
                    "< 0: origin-symmetric fit (b) closer to the truth; > 0: centroid fit (a)")
    figure.suptitle(title or "Figure 2 sweep: which plane fit is closer to the true medial-lateral axis")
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


def _small_multiples(groups, height_in: float, draw, *, xlabel: str, ylabel: str, title: str,
                     points: str) -> plt.Figure:
    """One panel per group, sharing the y axis; ``draw(axis, name)`` fills a panel; ``points`` says what they are."""
    figure, axes = plt.subplots(1, len(groups), figsize=(2.3 * len(groups), height_in), sharey=True, squeeze=False)
    for axis, name in zip(axes[0], groups, strict=True):
        draw(axis, name)
        axis.set_title(name)
        axis.set_xlabel(xlabel)
        if axis.get_legend_handles_labels()[0]:  # none when a panel has one Tex only (seaborn labels no hue)
            axis.legend(title="Tex", fontsize=6, title_fontsize=6)
    axes[0, 0].set_ylabel(ylabel)
    figure.supxlabel(f"points: {points}", fontsize=8)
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
                      hue_order=sorted(data.tex.unique()), errorbar=ERROR_BAR,
                      dodge=0.4 if data.tex.nunique() > 1 else False, markersize=3,
                      linewidth=1, ax=axis)

    return _small_multiples(groups, 3.2, draw, xlabel="Tap", ylabel="correlation", title=title,
                            points=error_bar_label(frame, [group, "tap", "tex"]))


def figure_angles_by_repetitions(frame: pd.DataFrame, *, title: str = "") -> plt.Figure:
    """Figures 9 and 10: mean error angle against the number of repetitions, per segment."""

    def draw(axis, name):
        data = frame[frame.segment == name]
        sns.pointplot(data=data, x="k", y="angle_deg", hue="tex", hue_order=sorted(data.tex.unique()),
                      errorbar=None, markersize=3, linewidth=1, ax=axis)

    return _small_multiples(_segments(frame), 3.0, draw, xlabel="repetitions k", ylabel="mean error angle (deg)",
                            title=title, points=error_bar_label(frame, ["segment", "k", "tex"], None))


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


def figure_exploration(exploration) -> plt.Figure:
    """The explorer's view: raw signals with the Figure 5 trimming, the samples in 3-D with the plane.

    Parameters
    ----------
    exploration
        An :class:`analysis.study.explore.Exploration`.

    Returns
    -------
    matplotlib.figure.Figure
        Left: the accelerometer axes and ``|gyr|`` of each repetition in turn, the trimmed span
        shaded; right: the trimmed specific force (sensor frame, equal scales) with the fitted
        plane through the origin, the calibration's medial-lateral axis and, on a simulated
        study, the true one.
    """
    figure = plt.figure(figsize=(11, 5))
    grid = figure.add_gridspec(2, 2, width_ratios=(1.5, 1.0))
    acc_axis = figure.add_subplot(grid[0, 0])
    gyr_axis = figure.add_subplot(grid[1, 0], sharex=acc_axis)
    offset = 0.0
    for index, signal in enumerate(exploration.signals):
        t = signal["time_s"] - signal["time_s"][0] + offset
        for k, name in enumerate("xyz"):
            acc_axis.plot(t, signal["acc"][:, k], lw=0.6, color=f"C{k}", label=f"acc {name}" if index == 0 else None)
        gyr_axis.plot(t, np.linalg.norm(signal["gyr"], axis=1), lw=0.6, color="0.3",
                      label="|gyr|" if index == 0 else None)
        for axis in (acc_axis, gyr_axis):
            axis.fill_between(t, 0, 1, where=signal["mask"], transform=axis.get_xaxis_transform(), color="C2",
                              alpha=0.15, lw=0, label="trimmed data (Figure 5)" if index == 0 else None)
        acc_axis.text(t[0], 1.0, f"R{signal['repetition']}", transform=acc_axis.get_xaxis_transform(), fontsize=7,
                      va="bottom")
        offset = t[-1] + 1.0
    acc_axis.set_ylabel("specific force (m/s²)")
    gyr_axis.set_ylabel("|gyr| (rad/s)")
    gyr_axis.set_xlabel("time, repetitions one after another (s)")
    acc_axis.legend(fontsize=6, loc="upper right", ncol=4)
    gyr_axis.legend(fontsize=6, loc="upper right", ncol=2)
    space = figure.add_subplot(grid[:, 1], projection="3d")
    kept = np.vstack([s["acc"][s["mask"]] for s in exploration.signals])
    step = max(1, kept.shape[0] // 2000)
    space.scatter(*kept[::step].T, s=2, alpha=0.4, color="C0", label="trimmed samples")
    extent = float(np.abs(kept).max())
    calibration = exploration.calibration
    if calibration is not None:
        normal = calibration.normal / np.linalg.norm(calibration.normal)
        u = np.cross(normal, [1.0, 0.0, 0.0] if abs(normal[0]) < 0.9 else [0.0, 1.0, 0.0])
        u /= np.linalg.norm(u)
        gu, gv = np.meshgrid(*(2 * [np.linspace(-0.8 * extent, 0.8 * extent, 2)]))
        space.plot_surface(*(u[:, None, None] * gu + np.cross(normal, u)[:, None, None] * gv), alpha=0.25,
                           color="C1", label=f"fitted plane ({calibration.plane_source})")
        space.quiver(0, 0, 0, *(calibration.matrix[1] * extent * 0.7), color="C3", label="calibrated y0 (right)")
    if exploration.true_calibration is not None:
        space.quiver(0, 0, 0, *(exploration.true_calibration[1] * extent * 0.7), color="k", linestyle="--",
                     label="true y0")
    for setter in (space.set_xlim, space.set_ylim, space.set_zlim):
        setter(-extent, extent)
    space.set_box_aspect((1, 1, 1))
    space.set_xlabel("x (m/s²)")
    space.set_ylabel("y (m/s²)")
    space.set_zlabel("z (m/s²)")
    space.legend(fontsize=6, loc="upper left")
    repetitions = ", ".join(f"R{r}" for r in exploration.repetitions)
    figure.suptitle(f"{exploration.sensor_id}, {exploration.subject_id} {exploration.test} ({repetitions})"
                    + ("" if calibration is not None else f": refused: {exploration.refusal}"), fontsize=9)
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


def figure_accuracy_estimators(table: pd.DataFrame, *, estimators: list[str] | None = None,
                               title: str = "") -> plt.Figure:
    """Each estimator's mean error against the truth per segment and test, with its interval and the floor.

    Parameters
    ----------
    table
        :func:`analysis.study.accuracy.estimator_table` (one variant): ``estimator``, ``tex``,
        ``segment``, ``mean_deg``, ``ci_low_deg``, ``ci_high_deg``, ``floor_deg``.
    estimators
        Which, in the order drawn (default every one in the table, in its order).
    title
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
        One panel per segment (log error axis), the tests along x, one marker per estimator with
        its confidence interval over subjects; a grey bar is the paper's estimator without
        device errors (the soft-tissue floor).
    """
    use_style()
    estimators = list(dict.fromkeys(table["estimator"])) if estimators is None else estimators
    segments = [s for s in SEGMENTS if s in set(table["segment"])]
    figure, axes = plt.subplots(1, len(segments), figsize=(2.3 * len(segments), 3.6), sharey=True, squeeze=False)
    offsets = np.linspace(-0.3, 0.3, len(estimators)) if len(estimators) > 1 else np.zeros(1)
    for axis, segment in zip(axes[0], segments):
        part = table[table["segment"] == segment]
        order = list(dict.fromkeys(part["tex"]))
        position = {tex: k for k, tex in enumerate(order)}
        floors = part.drop_duplicates("tex")
        for row in floors.itertuples(index=False):
            if np.isfinite(row.floor_deg):
                axis.hlines(row.floor_deg, position[row.tex] - 0.4, position[row.tex] + 0.4, color="0.7", linewidth=3)
        for k, name in enumerate(estimators):
            rows = part[part["estimator"] == name]
            x = np.array([position[t] for t in rows["tex"]]) + offsets[k]
            mean = rows["mean_deg"].to_numpy(dtype=float)
            low = np.where(np.isfinite(rows["ci_low_deg"]), mean - rows["ci_low_deg"], 0.0)
            high = np.where(np.isfinite(rows["ci_high_deg"]), rows["ci_high_deg"] - mean, 0.0)
            axis.errorbar(x, mean, yerr=np.vstack([np.clip(low, 0, None), np.clip(high, 0, None)]), fmt="o",
                          markersize=3.5, linewidth=0.8, color=f"C{k}", label=name)
        axis.set_xticks(range(len(order)))
        axis.set_xticklabels(order, rotation=45, ha="right", fontsize=7)
        axis.set_title(segment)
        axis.set_yscale("log")
    axes[0][0].set_ylabel("error against the truth (deg), mean over subjects, 95 % CI")
    axes[0][0].plot([], [], color="0.7", linewidth=3, label="floor (paper's, no device errors)")
    handles, labels = axes[0][0].get_legend_handles_labels()
    figure.legend(handles, labels, loc="lower center", ncol=min(len(labels), 5), fontsize=7, frameon=False)
    if title:
        figure.suptitle(title)
    figure.tight_layout(rect=(0, 0.1, 1, 1))
    return figure


def figure_requirement_map(grid: pd.DataFrame, *, x: str, y: str, target_deg: float,
                           paper: tuple[float, float] | None = None, title: str = "") -> plt.Figure:
    """Mean error and share of the calibrations accepted by two requirement thresholds.

    Parameters
    ----------
    grid
        :func:`analysis.study.accuracy.requirement_map`: ``x``, ``y``, ``mean_deg``, ``accepted_share``.
    x, y
        Its two threshold columns.
    target_deg
        The error drawn as a contour.
    paper
        The paper's ``(x, y)`` thresholds, marked.
    title
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
        Two panels: the accepted calibrations' mean error (with the ``target_deg`` contour) and the
        share accepted.
    """
    use_style()
    xs, ys = np.unique(grid[x]), np.unique(grid[y])
    shape = (len(ys), len(xs))
    table = grid.sort_values([y, x])
    mean = table["mean_deg"].to_numpy(dtype=float).reshape(shape)
    share = table["accepted_share"].to_numpy(dtype=float).reshape(shape)
    figure, axes = plt.subplots(1, 2, figsize=(8.4, 3.6))
    for axis, values, label, cmap in ((axes[0], mean, "mean error of the accepted (deg)", "viridis"),
                                      (axes[1], share, "share of calibrations accepted", "magma")):
        image = axis.pcolormesh(xs, ys, values, shading="nearest", cmap=cmap)
        figure.colorbar(image, ax=axis, label=label)
        if axis is axes[0] and np.isfinite(mean).any() and np.nanmin(mean) < target_deg < np.nanmax(mean):
            axis.contour(xs, ys, mean, levels=[target_deg], colors="white", linewidths=1.2)
        if paper is not None:
            axis.plot(*paper, marker="x", color="red", markersize=8, label="the paper's thresholds")
        axis.set_xlabel(f"{x} at least")
        axis.set_ylabel(f"{y} at least")
    axes[0].set_title(f"white: {target_deg:g} deg")
    if paper is not None:
        axes[1].legend(fontsize=7, loc="lower left")
    if title:
        figure.suptitle(title)
    figure.tight_layout()
    return figure
