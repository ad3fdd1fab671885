"""The figures ``crushsim analyze`` adds for one run (analysis.report computes what they show):
gradings at several states with their fractal fits, the fractal dimension D and Hardin's
relative breakage Br against the loading, the energy budget against time, and the break map.

Each function returns a ``matplotlib.figure.Figure`` in the house style (crushsim.output.style);
where a figure has nothing to show (no disk broke) the caller does not make it and says why,
or the axes say it in words.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib import colormaps
from matplotlib.collections import EllipseCollection, LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import MaxNLocator

from crushsim.output import style
from crushsim.output.plots import _extent, _walls

#: the terms of the energy budget as crushsim.books records them: (column, legend label)
HELD = (("e_kin", "kinetic"), ("e_strain", "strain (contact springs)"),
        ("d_friction", "friction"), ("d_damping", "damping"), ("d_viscous", "viscous"),
        ("d_rolling", "rolling"), ("d_bonds", "bonds broken"), ("d_breakage", "breakage"),
        ("d_edits", "construction edits"))
SUPPLIED = ("w_boundary", "w_gravity")
#: a term below this share of the largest is left out of the stack (named under it)
SMALL_SHARE = 1e-3
GENERATION_NAMES = ("0 (original)", "1", "2", "3 or more")


def state_colours(n: int) -> list:
    """``n`` colours from early (dark) to late (light) along the sequential map."""
    cmap = colormaps[style.SEQUENTIAL]
    return [cmap(v) for v in (np.linspace(0.0, 0.85, n) if n > 1 else [0.0])]


def count_law_points(r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distinct radii and N(R >= r) at each, for the log-log plot of the count law."""
    sizes = np.unique(r)
    return sizes, np.array([np.count_nonzero(r >= s * (1 - 1e-9)) for s in sizes])


def _log_limits(ax, axis: str, low: float, high: float) -> None:
    if not (math.isfinite(low) and math.isfinite(high)) or low <= 0:
        return
    low, high = (low / 1.5, high * 1.5) if high / low < 3 else (low / 1.15, high * 1.15)
    (ax.set_xlim if axis == "x" else ax.set_ylim)(low, high)
    style.log_ticks(ax.xaxis if axis == "x" else ax.yaxis, low, high)


@style.styled
def grading_figure(states: list[dict], broke: bool = True) -> Figure:
    """Left: percent finer by mass against d (log) at each state. Right: N(R >= r) against r
    on log-log axes with each state's fitted count law N = K r^-D. Each state is {label, r,
    fit (measures.grading.FractalFit), by_mass ((d, finer) as from
    measures.grading.size_distribution)}, earliest first, coloured from dark to light.
    ``broke`` False: one state, and the axes say the grading never changed."""
    fig = style.figure(style.PAGE, 3.3)
    left, right = fig.subplots(1, 2)
    colours = state_colours(len(states))
    d_lo, d_hi, r_lo, r_hi, n_lo, n_hi = np.inf, 0.0, np.inf, 0.0, np.inf, 1.0
    fitted = False
    for c, colour in zip(states, colours):
        d, finer = c["by_mass"]
        d_mm = np.concatenate(([d[0]], d)) * 1e3
        left.step(d_mm, np.concatenate(([0.0], np.asarray(finer))), where="post",  # in %
                  color=colour, label=c["label"])
        d_lo, d_hi = min(d_lo, d_mm.min()), max(d_hi, d_mm.max())
        sizes, count = count_law_points(c["r"])
        right.loglog(sizes * 1e3, count, "o", markersize=3, color=colour, label=c["label"])
        r_lo, r_hi = min(r_lo, sizes.min() * 1e3), max(r_hi, sizes.max() * 1e3)
        n_lo, n_hi = min(n_lo, count.min()), max(n_hi, count.max())
        fit = c["fit"]
        if math.isfinite(fit.D):
            fitted = True
            rr = np.geomspace(sizes.min(), sizes.max(), 20)
            right.loglog(rr * 1e3, fit.K * rr ** -fit.D, "-", color=colour,
                         label=f"D = {fit.D:.2f} (R² = {fit.r_squared:.2f})")
    left.set_xscale("log")
    _log_limits(left, "x", d_lo, d_hi)
    # fines of a few percent (a little crushing) vanish on a linear axis: a log one shows them
    fines = [f for c in states for f in np.asarray(c["by_mass"][1])[:-1] if f > 0]
    if fines and max(fines) < 20.0:
        left.set_yscale("log")
        left.set_ylim(min(fines) / 2.0, 150.0)
    else:
        left.set_ylim(0.0, 102.0)
    left.set_xlabel("diameter d [mm]")
    left.set_ylabel("mass finer than d [%]")
    style.grid(left, "both")
    _log_limits(right, "x", r_lo, r_hi)
    n_lo = max(min(n_lo, n_hi / 3.0) / 1.3, 0.8)
    right.set_ylim(n_lo, n_hi * 1.3)
    style.log_ticks(right.yaxis, n_lo, n_hi * 1.3)
    right.set_xlabel("radius r [mm]")
    right.set_ylabel("number of disks N(R ≥ r)")
    style.grid(right, "both")
    if broke:
        fig.legend(handles=left.get_lines(), loc="outside lower center", title="state",
                   ncols=min(len(states), 3))
    else:
        style.note(left, "no disk broke: the grading\nis the sample's throughout")
    if fitted:
        handles, labels = right.get_legend_handles_labels()
        keep = [k for k, label in enumerate(labels) if label.startswith("D =")]
        right.legend([handles[k] for k in keep], [labels[k] for k in keep], loc="lower left",
                     title="count law N = K r^-D")
    else:
        style.note(right, "fewer than three sizes:\nno fractal fit")
    return fig


@style.styled
def breakage_evolution_figure(x: np.ndarray, D: np.ndarray, Br: np.ndarray, xlabel: str,
                              breaks: np.ndarray | None = None) -> Figure:
    """The fractal dimension D and Hardin's relative breakage Br of each snapshot against the
    study's loading measure ``x``, stacked; ``breaks`` (the number of breaks at each) on a
    second axis of the Br panel."""
    fig = style.figure(4.5, 4.6)
    top, bottom = fig.subplots(2, 1, sharex=True)
    ok = np.isfinite(D)
    top.plot(x[ok], D[ok], "o-", markersize=3, color=style.PALETTE[0])
    if not ok.any():
        style.note(top, "fewer than three sizes in every snapshot: no fractal fit")
    top.set_ylabel("fractal dimension D [-]")
    style.grid(top)
    bottom.plot(x, Br, "s-", markersize=3, color=style.PALETTE[1], label="Br (Hardin 1985)")
    bottom.set_ylabel("relative breakage Br [-]")
    bottom.set_ylim(bottom=0.0)
    bottom.set_xlabel(xlabel)
    style.grid(bottom)
    if breaks is not None:
        twin = bottom.twinx()
        twin.plot(x, breaks, ":", color="0.35", label="breaks (right axis)")
        twin.set_ylabel("breaks [-]")
        twin.set_ylim(bottom=0.0)
        handles = bottom.get_legend_handles_labels()[0] + twin.get_legend_handles_labels()[0]
        bottom.legend(handles=handles, loc="upper left")
    return fig


def energy_terms(history: dict) -> tuple[np.ndarray, list, np.ndarray, list]:
    """(t, [(label, values)] of the held terms drawn, the supplied energy E_0 + W_boundary +
    W_gravity, [labels of the terms too small to draw])."""
    t = np.asarray(history["t"], dtype=float)
    held = [(label, np.nan_to_num(np.asarray(history[c], dtype=float)))
            for c, label in HELD if c in history]
    work = sum((np.nan_to_num(np.asarray(history[c], dtype=float)) for c in SUPPLIED
                if c in history), np.zeros_like(t))
    total = sum((v for _, v in held), np.zeros_like(t))
    e0 = total[0] - work[0] if t.size else 0.0  # the energy held at the start
    supplied = e0 + work
    top = max(float(np.max(np.abs(supplied))) if t.size else 0.0,
              max((float(np.max(np.abs(v))) for _, v in held), default=0.0), 1e-300)
    drawn = [(label, v) for label, v in held if np.max(np.abs(v)) >= SMALL_SHARE * top]
    small = [label for label, v in held if np.max(np.abs(v)) < SMALL_SHARE * top]
    return t, drawn, supplied, small


@style.styled
def energy_figure(history: dict, stages: dict | None = None) -> Figure:
    """The energy budget against time (crushsim.books): where the energy that entered (the
    start's kinetic and strain energy, the work of the walls and of gravity: the black line)
    went, as stacked areas of the kinetic and strain energy held and the energy each mechanism
    dissipated; below, the closure error. ``stages``: {time: name} of stage starts, marked."""
    t, drawn, supplied, small = energy_terms(history)
    fig = style.figure(style.PAGE * 0.8, 4.8)
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(3, 1))
    colours = {label: style.PALETTE[k % len(style.PALETTE)] for k, (_, label) in
               enumerate(HELD)}
    if drawn:
        top.stackplot(t, *[np.clip(v, 0.0, None) for _, v in drawn],
                      labels=[label for label, _ in drawn],
                      colors=[colours[label] for label, _ in drawn], alpha=0.85,
                      linewidth=0.0)
    top.plot(t, supplied, color="black", linewidth=1.4,
             label="supplied: E₀ + W_boundary + W_gravity")
    top.set_ylabel("energy [J]")
    top.set_ylim(bottom=0.0)
    style.grid(top)
    top.legend(loc="upper left", fontsize=style.SMALL_SIZE - 0.5, ncols=2)
    if small:
        style.caption(fig, "Below 0.1 % of the total, not drawn: " + ", ".join(small) + ".")
    error = 100.0 * np.asarray(history.get("energy_error", np.zeros_like(t)), dtype=float)
    bottom.plot(t, error, color="black", linewidth=style.THIN)
    bottom.axhline(0.0, color="0.5", linewidth=style.THIN)
    finite = error[np.isfinite(error)]
    if finite.size:  # zero and the error both inside, clear of the frame (a flat error too)
        low, high = min(float(finite.min()), 0.0), max(float(finite.max()), 0.0)
        pad = 0.15 * (high - low) or 1e-3
        bottom.set_ylim(low - pad, high + pad)
    bottom.set_ylabel("closure error [%]")
    bottom.set_xlabel("time t [s]")
    style.grid(bottom)
    for when, name in (stages or {}).items():
        for ax in (top, bottom):
            ax.axvline(when, color="0.5", linestyle=":", linewidth=style.THIN)
        top.annotate(name, (when, 1.0), xycoords=("data", "axes fraction"), xytext=(2, -2),
                     textcoords="offset points", rotation=90, va="top", ha="left",
                     fontsize=style.SMALL_SIZE - 1, color="0.35")
    return fig


def _generation_index(generation) -> np.ndarray:
    return np.clip(np.asarray(generation, dtype=np.int64), 0, len(GENERATION_NAMES) - 1)


@style.styled
def break_map_figure(events: dict, snap: dict, loading: np.ndarray, xlabel: str) -> Figure:
    """Where and when disks broke. The map: the last snapshot's disks (light) and walls, each
    break at the parent disk's centre, its size the parent's, coloured by the parent's
    generation. Beside it (or under a wide sample): the number of breaks so far of each
    generation against the study's loading measure ``loading`` (one value per event)."""
    x, y, r = (np.asarray(snap[k], dtype=float) for k in ("x", "y", "r"))
    walls = _walls(snap)
    x0, x1, y0, y1 = _extent(x, y, r, walls)
    aspect = (y1 - y0) / max(x1 - x0, 1e-12)
    if aspect < 0.8:
        fig = style.figure(style.PAGE, min((style.PAGE - 0.8) * aspect, 4.0) + 3.4)
        ax, when = fig.subplots(2, 1, height_ratios=(max(aspect * 2.2, 0.5), 1.0))
    else:
        fig = style.figure(style.PAGE, 4.2)
        ax, when = fig.subplots(1, 2, width_ratios=(min(1.0 / aspect, 1.3), 1.0))
    ax.set_aspect("equal")
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.add_collection(EllipseCollection(2 * r, 2 * r, np.zeros_like(r), units="xy",
                                        offsets=np.column_stack([x, y]),
                                        offset_transform=ax.transData, facecolors="0.94",
                                        edgecolors="0.75", linewidths=0.2, zorder=1))
    if walls.size:
        ax.add_collection(LineCollection(walls.reshape(-1, 2, 2), colors="black",
                                         linewidths=1.5, zorder=3))
    g = _generation_index(events["generation"])
    ex, ey = np.asarray(events["x"], dtype=float), np.asarray(events["y"], dtype=float)
    er = np.asarray(events["r"], dtype=float)
    # the marker's area: the parent's, in points (its diameter in data units to points)
    points_per_metre = (ax.get_window_extent().width / fig.dpi * 72.0) / max(x1 - x0, 1e-12)
    sizes = np.clip((2 * er * points_per_metre) ** 2, 4.0, None)
    handles = []
    order = np.argsort(np.asarray(events["step"]), kind="stable")
    loading = np.asarray(loading, dtype=float)
    for k, name in enumerate(GENERATION_NAMES):
        mine = g == k
        if not mine.any():
            continue
        colour = style.GENERATION_MARKS[k]
        ax.scatter(ex[mine], ey[mine], s=sizes[mine], facecolors="none", edgecolors=colour,
                   linewidths=1.0, zorder=2)
        steps = order[mine[order]]
        when.step(np.concatenate(([loading[steps].min()], loading[steps])),
                  np.arange(steps.size + 1), where="post", color=colour)
        handles.append(Line2D([], [], color=colour, marker="o", markerfacecolor="none",
                              linestyle="-", label=f"{name}: {int(mine.sum())}"))
    if len(handles) > 1:
        when.step(np.concatenate(([loading.min()], loading[order])), np.arange(order.size + 1),
                  where="post", color="0.5", linestyle="--")
        handles.append(Line2D([], [], color="0.5", linestyle="--", label=f"all: {order.size}"))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("where: each break at its disk, to scale")
    when.set_xlabel(xlabel)
    when.set_ylabel("breaks so far")
    when.set_ylim(bottom=0.0)
    when.yaxis.set_major_locator(MaxNLocator(integer=True))
    when.set_title("when")
    style.grid(when)
    when.legend(handles=handles, loc="upper left", title="generation of the broken disk")
    return fig
