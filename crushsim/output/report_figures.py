"""Figures of ``crushsim analyze`` across runs (twins side by side, the animation) and of the
error studies, sweeps and ensembles (analysis.report and the commands compute the numbers,
these draw them), in the house style (crushsim.output.style). One run's own figures are in
output.plots and output.figures_run."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, LogLocator

from crushsim.output import style
from crushsim.output.plots import PARTIAL_COLOUR, snapshot_figure

FRAME_INCHES = 5.0
FRAME_DPI = 80
FRAME_MS = 250


@style.styled
def twin_figure(curves: list[tuple[np.ndarray, np.ndarray]], labels: list[str], xlabel: str,
                ylabel: str) -> Figure:
    """A study's main curve for a crushable run and its unbreakable twin, on one plot."""
    fig = style.figure(4.5, 3.3)
    ax = fig.add_subplot()
    for (x, y), label in zip(curves, labels):
        ax.plot(x, y, label=label, color=style.TWIN_COLOURS.get(label))
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    style.grid(ax)
    ax.legend(title="twin")
    return fig


@style.styled
def twin_compression_figure(curves: list[tuple[np.ndarray, np.ndarray]], labels: list[str],
                            xlabel: str, yields: list[float | None]) -> Figure:
    """Void ratio against the log of the stress (kPa) of both twins of a compression test, each
    with its yield stress (kPa) marked where it has one (None: no disk broke, no yield)."""
    fig = style.figure(4.5, 3.3)
    ax = fig.add_subplot()
    low, high = np.inf, 0.0
    for (s, e), label, sy in zip(curves, labels, yields):
        s, e = np.asarray(s, dtype=float), np.asarray(e, dtype=float)
        shown = s >= 1e-3 * s.max() if s.size else np.zeros(0, dtype=bool)
        colour = style.TWIN_COLOURS.get(label)
        # the crushable twin on top: both follow one curve until the first break
        ax.plot(s[shown], e[shown], color=colour, label=label,
                zorder=3 if label == "crushable" else 2)
        if shown.any():
            low, high = min(low, s[shown].min()), max(high, s[shown].max())
        if sy is not None and math.isfinite(sy):
            ax.axvline(sy, color=colour, linestyle=":", linewidth=style.THIN)
            ax.plot([sy], [np.interp(sy, np.sort(s), e[np.argsort(s)])], "D", color=colour,
                    label=f"{label}: yield {style.number(sy)} kPa")
        else:
            ax.plot([], [], " ", label=f"{label}: no breaks, no yield")
    ax.set_xscale("log")
    if np.isfinite(low) and high > low:
        style.log_ticks(ax.xaxis, low, high)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("void ratio e [-]")
    style.grid(ax, "both")
    ax.legend(loc="lower left")
    return fig


def write_animation(snapshots, name: str, path: Path, note: str = "") -> Path:
    """A GIF of ``snapshots`` (an iterable of snapshot dicts), each frame drawn as
    ``snapshot_figure`` draws it; ``note`` (a run that stopped early: ``plots.partial_label``)
    in red at the top of every frame (a frame has a fixed size, not the tight box above which
    ``plots.mark_partial`` writes it on a figure)."""
    from PIL import Image

    frames = []
    for snap in snapshots:
        fig = snapshot_figure(snap, f"{name}: step {int(snap['step'])}")
        fig.set_size_inches(FRAME_INCHES, FRAME_INCHES)
        fig.set_dpi(FRAME_DPI)
        if note:  # above the axes' title, where the layout makes room; clear of the legends
            fig.suptitle(note.replace(": ", ":\n"), x=0.02, ha="left", color=PARTIAL_COLOUR,
                         fontweight="bold", fontsize="x-small")
        canvas = FigureCanvasAgg(fig)
        canvas.draw()
        frames.append(Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3]))
    path.parent.mkdir(parents=True, exist_ok=True)
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=FRAME_MS, loop=0)
    return path


@style.styled
def work_precision_figure(rows: list[dict], title: str) -> Figure:
    """Largest relative error of the headline figures against wall-clock time, one line per
    control through the reference point (error 0 drawn at the axis floor), log-log."""
    fig = Figure(figsize=(6.5, 4.8), layout="constrained")
    ax = fig.add_subplot()
    ref = rows[0]
    finite = [r["max_error"] for r in rows[1:] if r.get("max_error") and math.isfinite(r["max_error"])
              and r["max_error"] > 0]
    floor = min(finite) / 3 if finite else 1e-3
    for r in rows:
        if r["control"] == "noise floor" and r.get("max_error") and math.isfinite(r["max_error"]):
            ax.axhline(max(r["max_error"], floor), color="0.5", linestyle="--",
                       label="noise floor (timestep changed by 0.1 %)")
    for control in dict.fromkeys(r["control"] for r in rows[1:] if r["control"] != "noise floor"):
        pts = [(ref["wall_seconds"], floor, "ref")] + [
            (r["wall_seconds"], max(r["max_error"], floor), r["setting"]) for r in rows
            if r["control"] == control and r.get("max_error") is not None
            and math.isfinite(r["max_error"])]
        pts.sort()
        line = ax.loglog([p[0] for p in pts], [p[1] for p in pts], "o-", label=control)[0]
        for x, y, label in pts[1:] if pts[0][2] == "ref" else pts:
            ax.annotate(label, (x, y), fontsize=7, color=line.get_color(),
                        xytext=(3, 3), textcoords="offset points")
    ax.set_xlabel("wall-clock time of the run [s]")
    ax.set_ylabel("largest relative error of the headline figures")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    return fig


@style.styled
def sweep_figure(series: dict, x_key: str) -> Figure:
    """A sweep's headline figures: one panel per figure, ``series[figure][label][x]`` the
    values at x (several: the seeds), drawn as their mean with their range as error bars, one
    line per label (a combination of the other varied keys)."""
    names = sorted(series) or ["(no headline figure)"]
    cols = min(3, len(names))
    rows = math.ceil(len(names) / cols)
    fig = Figure(figsize=(4.2 * cols, 3.4 * rows), layout="constrained")
    axes = np.atleast_1d(fig.subplots(rows, cols)).ravel()
    for ax, name in zip(axes, names):
        for label, points in series.get(name, {}).items():
            xs = sorted(points)
            mean = np.array([np.mean(points[x]) for x in xs])
            low = mean - np.array([np.min(points[x]) for x in xs])
            high = np.array([np.max(points[x]) for x in xs]) - mean
            ax.errorbar(xs, mean, yerr=[low, high], marker="o", capsize=3, label=label)
        ax.set_xlabel(x_key)
        ax.set_title(name, fontsize=9)
        ax.grid(True, alpha=0.3)
        if any(label for label in series.get(name, {})):
            ax.legend(fontsize=7)
    for ax in axes[len(names):]:
        ax.set_visible(False)
    return fig


TWIN_COLOURS = style.TWIN_COLOURS


@style.styled
def ensemble_curve_figure(bands: dict, xlabel: str, ylabel: str, title: str,
                          xscale: str = "linear") -> Figure:
    """Each twin's ensemble mean of the study's main curve with its pointwise 95 % band;
    ``bands[twin]`` holds x, mean, low, high and n (members present at each x) as from
    analysis.statistics.mean_band."""
    fig = Figure(figsize=(6.5, 4.5), layout="constrained")
    ax = fig.add_subplot()
    for twin, band in bands.items():
        colour = TWIN_COLOURS.get(twin)
        members = int(np.max(band["n"])) if len(band["n"]) else 0
        ax.fill_between(band["x"], band["low"], band["high"], color=colour, alpha=0.25,
                        linewidth=0)
        ax.plot(band["x"], band["mean"], color=colour, label=f"{twin} ({members} samples)")
    ax.set_xscale(xscale)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both" if xscale == "log" else "major", alpha=0.3)
    ax.legend()
    return fig


@style.styled
def effects_figure(effects: dict, title: str) -> Figure:
    """The crushing effect of each figure relative to the unbreakable mean, with its 95 % CI:
    filled markers where resolved (CI excludes zero, sign-flip p < 0.05), open where not."""
    names = list(effects)
    fig = Figure(figsize=(6.5, 0.45 * len(names) + 1.4), layout="constrained")
    ax = fig.add_subplot()
    for k, name in enumerate(names):
        e = effects[name]
        mid = 100.0 * e["relative"]
        low, high = (100.0 * v for v in e["relative_ci"])
        ax.errorbar([mid], [k], xerr=[[mid - low], [high - mid]], fmt="o", capsize=3,
                    color="black", markerfacecolor="black" if e["resolved"] else "white")
    ax.axvline(0.0, color="grey", linewidth=0.8)
    ax.set_yticks(range(len(names)), names)
    ax.invert_yaxis()
    ax.set_xlabel("crushable minus unbreakable, % of the unbreakable mean (95 % CI)")
    ax.set_title(title + " (filled: resolved)", fontsize=10)
    ax.grid(True, axis="x", alpha=0.3)
    return fig


@style.styled
def study_ensemble_figure(rows: list[dict], title: str) -> Figure:
    """Work against precision with error bars: one panel per headline figure, each rung's bias
    relative to the reference (%, 95 % CI) against its mean wall time (log), a colour per
    control, filled where the bias is resolved; the reference at zero."""
    names = list(rows[0]["bias"])
    cols = min(len(names), 2) or 1
    nrows = max(math.ceil(len(names) / cols), 1)
    fig = Figure(figsize=(6.0 * cols, 3.6 * nrows), layout="constrained")
    axes = np.atleast_1d(fig.subplots(nrows, cols, squeeze=False).ravel())
    controls = list(dict.fromkeys(r["control"] for r in rows[1:]))
    colours = {c: f"C{k}" for k, c in enumerate(controls)}
    ref_time = rows[0]["wall_seconds"]["mean"]
    for ax, name in zip(axes, names):
        ax.axhline(0.0, color="grey", linewidth=0.8)
        if math.isfinite(ref_time):
            ax.plot([ref_time], [0.0], "k*", markersize=10, label="reference")
        for control in controls:
            first = True
            for r in rows[1:]:
                b = r["bias"][name]
                t = r["wall_seconds"]["mean"]
                if r["control"] != control or not (math.isfinite(b["relative"])
                                                   and math.isfinite(t)):
                    continue
                mid = 100.0 * b["relative"]
                low, high = (100.0 * v for v in b["relative_ci"])
                ax.errorbar([t], [mid], yerr=[[mid - low], [high - mid]], fmt="o", capsize=3,
                            color=colours[control], label=control if first else None,
                            markerfacecolor=colours[control] if b["resolved"] else "white")
                ax.annotate(r["setting"], (t, mid), fontsize=7, color=colours[control],
                            xytext=(4, 3), textcoords="offset points")
                first = False
        ax.set_xscale("log")
        ax.xaxis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        ax.xaxis.set_minor_formatter(FuncFormatter(lambda v, _: ""))
        ax.set_xlabel("mean wall-clock time of a run [s]")
        ax.set_ylabel(f"bias of {name} [%]")
        ax.grid(True, which="both", alpha=0.3)
    for ax in axes[len(names):]:
        ax.set_visible(False)
    if names:
        axes[0].legend(fontsize=8)
    fig.suptitle(f"{title}: bias against the reference (95 % CI; filled: resolved)",
                 fontsize=10)
    return fig
