"""Figures of ``crushsim analyze`` (analysis.report computes the numbers, these draw them)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from crushsim.output.plots import snapshot_figure

FRAME_INCHES = 5.0
FRAME_DPI = 80
FRAME_MS = 250


def count_law_points(r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distinct radii and N(R >= r) at each, for the log-log plot of the count law."""
    sizes = np.unique(r)
    return sizes, np.array([np.count_nonzero(r >= s * (1 - 1e-9)) for s in sizes])


def grading_figure(curves: list[dict]) -> Figure:
    """Left: percent finer by mass (solid) and by count (dotted) against d (log). Right:
    N(R >= r) against r on log-log axes with each snapshot's fitted count law. Each curve is
    {label, r, fit (analysis.grading.FractalFit), by_mass, by_count ((d, finer) pairs)}."""
    fig = Figure(figsize=(11.0, 4.5), layout="constrained")
    left, right = fig.subplots(1, 2)
    for c in curves:
        for by, style in (("by_mass", "-"), ("by_count", ":")):
            d, finer = c[by]
            left.step(d * 1e3, finer, style, where="post", label=f"{c['label']}, {by.replace('_', ' ')}")
        sizes, count = count_law_points(c["r"])
        line = right.loglog(sizes * 1e3, count, "o", markersize=3, label=c["label"])[0]
        fit = c["fit"]
        if math.isfinite(fit.D):
            rr = np.geomspace(sizes.min(), sizes.max(), 20)
            right.loglog(rr * 1e3, fit.K * rr ** -fit.D, "-", color=line.get_color(),
                         label=f"D = {fit.D:.3f} (R² = {fit.r_squared:.3f}, {fit.n_disks} disks)")
    left.set_xscale("log")
    left.set_xlabel("diameter d [mm]")
    left.set_ylabel("finer than d [%]")
    left.grid(True, which="both", alpha=0.3)
    left.legend(fontsize=7)
    right.set_xlabel("radius r [mm]")
    right.set_ylabel("N(R >= r)")
    right.grid(True, which="both", alpha=0.3)
    right.legend(fontsize=7)
    return fig


def fractal_evolution_figure(x: np.ndarray, D: np.ndarray, xlabel: str) -> Figure:
    """The fractal dimension D of each snapshot against the study's deformation measure."""
    fig = Figure(figsize=(6.0, 4.5), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(x, D, "o-")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("fractal dimension D [-]")
    ax.grid(True, alpha=0.3)
    return fig


def twin_figure(curves: list[tuple[np.ndarray, np.ndarray]], labels: list[str], xlabel: str,
                ylabel: str) -> Figure:
    """A study's main curve for a crushable run and its unbreakable twin, on one plot."""
    fig = Figure(figsize=(6.0, 4.5), layout="constrained")
    ax = fig.add_subplot()
    for (x, y), label in zip(curves, labels):
        ax.plot(x, y, label=label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.legend()
    return fig


def write_animation(snapshots, name: str, path: Path) -> Path:
    """A GIF of ``snapshots`` (an iterable of snapshot dicts), each frame drawn as
    ``snapshot_figure`` draws it."""
    from PIL import Image

    frames = []
    for snap in snapshots:
        fig = snapshot_figure(snap, f"{name}: step {int(snap['step'])}")
        fig.set_size_inches(FRAME_INCHES, FRAME_INCHES)
        fig.set_dpi(FRAME_DPI)
        canvas = FigureCanvasAgg(fig)
        canvas.draw()
        frames.append(Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3]))
    path.parent.mkdir(parents=True, exist_ok=True)
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=FRAME_MS, loop=0)
    return path
