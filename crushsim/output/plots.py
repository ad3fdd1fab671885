"""Figures of a run: each study's own figures, drawn from their specs (``draw``: data the study
declares, crushsim.study.FigureSpec), a snapshot of the disks with force chains, the velocity
field and the grading.

Every figure function returns a ``matplotlib.figure.Figure`` built without pyplot (no global
state, Agg rendering) in the house style (crushsim.output.style); ``save_figure`` writes it in
the format and at the resolution in force (``style.output``). ``plot_run`` draws the standard
set for one HDF5 file.
"""

from __future__ import annotations

import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.collections import EllipseCollection, LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from crushsim.measures import strength
from crushsim.measures.grading import material_radii, size_distribution
from crushsim.output import style
from crushsim.output.hdf5 import (read_attrs, read_history, read_run_attrs, read_snapshot,
                                  snapshot_count)
from crushsim.output.style import GENERATION_COLOURS, SOFTWARE  # noqa: F401  (re-exported)
from crushsim.study import FigureSpec, Panel, registry

DISK_EDGE_WIDTH = 0.3  # pt, a disk's outline (thinner for large samples: ``_edge_width``)
WALL_WIDTH = 2.0  # pt
CHAIN_MAX_WIDTH = 3.0  # pt, width of the contact carrying max|fn|
COMPRESSION_COLOUR = "red"
TENSION_COLOUR = "blue"  # bonded contacts may pull (fn < 0)
#: Face colour of marked disks (strip, checkerboard grid): marked = 1, 2, 3; larger values cycle.
MARK_COLOURS = ("tab:blue", "tab:orange", "tab:green")
OUTLINE_WIDTH = 0.2  # pt, disk outlines of the velocity figure
VELOCITY_DOTS_ABOVE = 20000  # disks: above this many the velocity figure draws dots, not outlines
VELOCITY_GRID_ABOVE = 1000  # disks: above it the arrows are cell means
VELOCITY_CELLS = 60  # cells across the sample for those
VELOCITY_PERCENTILE = 90  # this percentile of the arrows' speeds sets the arrow scale
ARROW_LENGTH = 1.5  # that speed is drawn as an arrow this many disk diameters (or cells) long
ARROW_CLIP = 3.0  # arrows longer than this many times that are drawn at it, in colour
CLIPPED_COLOUR = "#D55E00"  # vermilion
DPI = style.DEFAULT_DPI  # the default resolution (``--dpi`` changes it)


def _generation_colours(generation: np.ndarray) -> list:
    g = np.clip(np.asarray(generation, dtype=np.int64), 0, len(GENERATION_COLOURS) - 1)
    return [GENERATION_COLOURS[k] for k in g]


def _disk_colours(snap: dict, n: int) -> list:
    """Generation grey scale; original disks (generation 0) with ``marked > 0`` take
    ``MARK_COLOURS[(marked - 1) % 3]``, so fragments stay visible inside a marked strip or grid."""
    generation = np.asarray(snap.get("generation", np.zeros(n, dtype=np.int64)))
    colours = _generation_colours(generation)
    if "marked" in snap:
        marked = np.asarray(snap["marked"], dtype=np.int64)
        for k in np.flatnonzero((marked > 0) & (generation == 0)):
            colours[k] = MARK_COLOURS[(marked[k] - 1) % len(MARK_COLOURS)]
    return colours


def _walls(snap: dict) -> np.ndarray:
    return np.asarray(snap.get("walls", np.zeros((0, 4))), dtype=float).reshape(-1, 4)


#: the view reaches at most this fraction of the sample's smaller side beyond it to show walls (the
#: tall side walls of a box would leave most of the figure empty)
WALL_REACH = 0.15


def _extent(x, y, r, walls) -> tuple[float, float, float, float]:
    """Limits around the disks and the walls (those within ``WALL_REACH`` of the sample's
    size of it) with a 3 % margin."""
    x_all = np.concatenate([x - r, x + r, walls[:, 0], walls[:, 2]])
    y_all = np.concatenate([y - r, y + r, walls[:, 1], walls[:, 3]])
    if not x_all.size:
        return 0.0, 1.0, 0.0, 1.0
    lo_x, hi_x, lo_y, hi_y = x_all.min(), x_all.max(), y_all.min(), y_all.max()
    if x.size:
        size = min(np.ptp(np.concatenate([x - r, x + r])), np.ptp(np.concatenate([y - r, y + r])))
        reach = WALL_REACH * size
        lo_x, hi_x = max(lo_x, (x - r).min() - reach), min(hi_x, (x + r).max() + reach)
        lo_y, hi_y = max(lo_y, (y - r).min() - reach), min(hi_y, (y + r).max() + reach)
    margin = 0.03 * max(hi_x - lo_x, hi_y - lo_y, 1e-12)
    return lo_x - margin, hi_x + margin, lo_y - margin, hi_y + margin


def _frame(ax, x: np.ndarray, y: np.ndarray, r: np.ndarray, walls: np.ndarray) -> None:
    """Equal aspect; limits around the disks and the walls with a 3 % margin."""
    ax.set_aspect("equal")
    x0, x1, y0, y1 = _extent(x, y, r, walls)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)


def field_figure(x, y, r, walls) -> tuple[Figure, bool]:
    """A figure sized to the sample's shape: (figure, wide); a wide sample (more than 1.25
    times as wide as tall) takes its legends below, a tall one to its right."""
    x0, x1, y0, y1 = _extent(x, y, r, walls)
    aspect = (y1 - y0) / max(x1 - x0, 1e-12)
    if aspect < 0.8:  # the axes take the width less the y labels, the height less the texts
        width = style.PAGE
        return style.figure(width, float(np.clip((width - 0.8) * aspect, 1.2, 4.5)) + 1.25), True
    height = 4.6
    return style.figure(float(np.clip(height / aspect, 1.4, 4.6)) + 2.6, height + 1.0), False


def _legend(fig: Figure, handles: list, title: str, wide: bool, upper: bool = True) -> None:
    if not handles:
        return
    if wide:
        where = "outside lower left" if upper else "outside lower right"
        fig.legend(handles=handles, loc=where, title=title, ncols=min(len(handles), 4),
                   fontsize=style.SMALL_SIZE, title_fontsize=style.SMALL_SIZE)
    else:
        where = "outside right upper" if upper else "outside right lower"
        fig.legend(handles=handles, loc=where, title=title, fontsize=style.SMALL_SIZE,
                   title_fontsize=style.SMALL_SIZE)


def _draw_walls(ax, walls: np.ndarray) -> None:
    if walls.size:
        ax.add_collection(LineCollection(walls.reshape(-1, 2, 2), colors="black", linewidths=WALL_WIDTH,
                                         zorder=3))


def _edge_width(n: int) -> float:
    return DISK_EDGE_WIDTH if n <= 2000 else DISK_EDGE_WIDTH * np.sqrt(2000 / n)


def _disk_collection(ax, x, y, r, **kwargs) -> EllipseCollection:
    # units="xy": widths and heights are in data units, so the disks are drawn to scale.
    disks = EllipseCollection(2 * r, 2 * r, np.zeros_like(r), units="xy", offsets=np.column_stack([x, y]),
                              offset_transform=ax.transData, **kwargs)
    ax.add_collection(disks)
    return disks


def _disk_legend(snap: dict, n: int) -> list:
    """A patch for each generation grey and each mark colour the snapshot shows."""
    generation = np.asarray(snap.get("generation", np.zeros(n, dtype=np.int64)), dtype=np.int64)
    marked = np.asarray(snap.get("marked", np.zeros(n, dtype=np.int64)), dtype=np.int64)
    names = ("original (generation 0)", "generation 1", "generation 2", "generation 3 or more")
    handles = []
    shown = np.clip(generation[(marked <= 0) | (generation > 0)], 0, 3)
    for g in range(4):
        if (shown == g).any() or (g == 0 and n and not (marked > 0).any()):
            handles.append(Patch(facecolor=GENERATION_COLOURS[g], edgecolor="black",
                                 linewidth=0.5, label=names[g]))
    for m in sorted(set(marked[(marked > 0) & (generation == 0)].tolist()))[:3]:
        handles.append(Patch(facecolor=MARK_COLOURS[(m - 1) % 3], edgecolor="black",
                             linewidth=0.5, label=f"marked {m}"))
    return handles


def _force_text(f: float) -> str:
    return f"{f * 1e-3:.3g} kN" if abs(f) >= 1e3 else f"{f:.3g} N"


@style.styled
def snapshot_figure(snap: dict, title: str = "") -> Figure:
    """Disks to scale coloured by generation, walls, and disk-disk force chains [m], with a
    legend of the disk colours and one of the chain widths.

    Disks with ``marked > 0`` (a marked strip, a checkerboard grid) are coloured by their mark
    (``MARK_COLOURS``: 1 blue, 2 orange, 3 green, larger values cycle) instead of by generation.
    Chains are lines between the centres of each disk-disk contact with ``fn != 0``, red for
    compression (fn > 0), blue for tension (fn < 0, bonded contacts), of width
    ``CHAIN_MAX_WIDTH * |fn| / max|fn|``. Wall contacts are not drawn, nor contacts across a
    periodic boundary (their centres are further apart than their radii allow).
    """
    x = np.asarray(snap["x"], dtype=float)
    y = np.asarray(snap["y"], dtype=float)
    r = np.asarray(snap["r"], dtype=float)
    walls = _walls(snap)
    fig, wide = field_figure(x, y, r, walls)
    ax = fig.add_subplot()
    _frame(ax, x, y, r, walls)
    _disk_collection(ax, x, y, r, facecolors=_disk_colours(snap, x.size), edgecolors="black",
                     linewidths=_edge_width(x.size), zorder=1)
    _draw_walls(ax, walls)

    chains = []
    if "pair_i" in snap and "fn" in snap:
        i = np.asarray(snap["pair_i"], dtype=np.int64)
        j = np.asarray(snap["pair_j"], dtype=np.int64)
        fn = np.asarray(snap["fn"], dtype=float)
        reach = 1.5 * (r[i] + r[j])  # a pair whose centres are further apart meets across a period
        loaded = (fn != 0) & (np.hypot(x[j] - x[i], y[j] - y[i]) < reach)
        if loaded.any():
            i, j, fn = i[loaded], j[loaded], fn[loaded]
            segments = np.stack([np.column_stack([x[i], y[i]]), np.column_stack([x[j], y[j]])], axis=1)
            fmax = float(np.abs(fn).max())
            widths = CHAIN_MAX_WIDTH * np.abs(fn) / fmax
            colours = np.where(fn > 0, COMPRESSION_COLOUR, TENSION_COLOUR).tolist()
            ax.add_collection(LineCollection(segments, colors=colours, linewidths=widths, zorder=2))
            chains = [Line2D([], [], color=COMPRESSION_COLOUR, linewidth=CHAIN_MAX_WIDTH * share,
                             label=f"{_force_text(share * fmax)}" + (" (max)" if share == 1 else ""))
                      for share in (1.0, 0.5, 0.2)]
            if (fn < 0).any():
                chains.append(Line2D([], [], color=TENSION_COLOUR, linewidth=1.5,
                                     label="tension (bond)"))

    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if title:  # over the axes, clear of the legends beside them
        ax.set_title(title, fontsize=style.FONT_SIZE)
    _legend(fig, _disk_legend(snap, x.size), "disks", wide, upper=True)
    _legend(fig, chains, "normal contact force", wide, upper=False)
    return fig


def _cell_means(x, y, vx, vy, cell):
    """Mean position and velocity of the points in each square cell of side ``cell``."""
    ix = np.floor((x - x.min()) / cell).astype(np.int64)
    iy = np.floor((y - y.min()) / cell).astype(np.int64)
    key = ix * (iy.max() + 1) + iy
    _, inverse, count = np.unique(key, return_inverse=True, return_counts=True)
    return tuple(np.bincount(inverse, weights=a) / count for a in (x, y, vx, vy))


def arrow_scale(speed: np.ndarray) -> float:
    """The reference speed of a velocity field: the ``VELOCITY_PERCENTILE`` th percentile of
    its finite speeds (0 when none moves), so that a few fast fragments do not shrink every
    other arrow to nothing."""
    speed = np.asarray(speed, dtype=float)
    speed = speed[np.isfinite(speed)]
    return float(np.percentile(speed, VELOCITY_PERCENTILE)) if speed.size else 0.0


@style.styled
def velocity_figure(snap: dict, title: str = "") -> Figure:
    """Velocity field: disks as thin outlines (dots above ``VELOCITY_DOTS_ABOVE`` disks), walls,
    and arrows of (vx, vy) [m/s] at the disk centres [m]. Above ``VELOCITY_GRID_ABOVE`` disks
    the arrows are the mean velocity of the disks in each of ``VELOCITY_CELLS`` cells across, at
    their mean position. The ``VELOCITY_PERCENTILE`` th percentile of the arrows' speeds
    (``arrow_scale``) is drawn ``ARROW_LENGTH`` median disk diameters (or cells) long, with a
    key arrow; arrows over ``ARROW_CLIP`` times that are drawn at that length in
    ``CLIPPED_COLOUR``."""
    x = np.asarray(snap["x"], dtype=float)
    y = np.asarray(snap["y"], dtype=float)
    r = np.asarray(snap["r"], dtype=float)
    vx = np.asarray(snap["vx"], dtype=float)
    vy = np.asarray(snap["vy"], dtype=float)
    walls = _walls(snap)
    fig, _ = field_figure(x, y, r, walls)
    ax = fig.add_subplot()
    _frame(ax, x, y, r, walls)
    if x.size > VELOCITY_DOTS_ABOVE:
        ax.plot(x, y, linestyle="none", marker=".", markersize=0.5, color="0.6", zorder=1)
    else:
        _disk_collection(ax, x, y, r, facecolors="none", edgecolors="0.6", linewidths=OUTLINE_WIDTH, zorder=1)
    _draw_walls(ax, walls)
    cells = x.size > VELOCITY_GRID_ABOVE
    spacing = float(np.median(2.0 * r)) if r.size else 1.0
    if cells:
        spacing = float(np.ptp(x)) / VELOCITY_CELLS
        x, y, vx, vy = _cell_means(x, y, vx, vy, spacing)
    lines = []
    if x.size:
        speed = np.hypot(vx, vy)
        vref = arrow_scale(speed)
        # scale: data units of speed per data unit of arrow length.
        scale = vref / (ARROW_LENGTH * spacing) if vref > 0 and spacing > 0 else 1.0
        fast = speed > ARROW_CLIP * vref if vref > 0 else np.zeros(speed.size, dtype=bool)
        shrink = np.where(fast, ARROW_CLIP * vref / np.where(fast, speed, 1.0), 1.0)
        colours = np.where(fast, CLIPPED_COLOUR, "black").tolist()
        q = ax.quiver(x, y, vx * shrink, vy * shrink, angles="xy", scale_units="xy", scale=scale,
                      color=colours, width=0.0025 if cells else 0.004, headwidth=3.5, zorder=2)
        if vref > 0:
            ax.set_title("key", loc="right", color="none")  # holds the room of the key arrow
            key = ARROW_LENGTH * spacing / float(np.diff(ax.get_xlim())[0])
            ax.quiverkey(q, 0.99 - key / 2, 1.025, vref, f"{vref:.2g} m/s", labelpos="W",
                         coordinates="axes", fontproperties={"size": style.SMALL_SIZE})
            what = f"the mean of the disks in cells of {spacing * 1e3:.2g} mm" if cells else "disks"
            lines.append(f"Arrows: {what}; the key is the {VELOCITY_PERCENTILE}th percentile "
                         "speed.")
            if fast.any():
                lines.append(f"{int(fast.sum())} arrows over {ARROW_CLIP:g} x the key (up to "
                             f"{float(np.nanmax(speed)):.2g} m/s) are cut to it, in colour.")
        else:
            style.note(ax, "every disk at rest")
    if title:
        fig.suptitle(title, fontsize=style.FONT_SIZE)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if lines:
        style.caption(fig, " ".join(lines))
    return fig


def save_figure(fig: Figure, path: Path) -> Path:
    """Save ``fig`` in the format and at the dpi in force (``style.output``; PNG at
    ``style.DEFAULT_DPI`` unless told) beside ``path`` with that format's suffix, creating the
    parent folder, and release it; returns the path written."""
    return style.save(fig, path)


@style.styled
def size_distribution_figure(snaps: list[dict], labels: list[str]) -> Figure:
    """Grain size distribution by mass (disk area, unit thickness) of the crushable material
    (``grading.material_radii``: a pavement's wheel and asphalt left out): percent of the mass
    in disks of diameter <= d, against d on a log axis, one curve per snapshot."""
    fig = style.figure(4.5, 3.2)
    ax = fig.add_subplot()
    low, high = np.inf, 0.0
    for k, (snap, label) in enumerate(zip(snaps, labels)):
        r = material_radii(snap)
        if r.size == 0:
            continue
        d, finer = size_distribution(r, by="mass")
        d_mm = np.concatenate(([d[0]], d)) * 1e3  # from 0 % below the smallest size
        ax.step(d_mm, np.concatenate(([0.0], finer)), where="post", label=label,
                linestyle=("-", "--", ":", "-.")[k % 4])
        low, high = min(low, d_mm[0]), max(high, d_mm[-1])
    ax.set_xscale("log")
    if np.isfinite(low) and high > 0:
        ax.set_xlim(low / 1.3, high * 1.3)
        style.log_ticks(ax.xaxis, low / 1.3, high * 1.3)
    ax.set_xlabel("diameter d [mm]")
    ax.set_ylabel("mass finer than d [%]")
    ax.set_ylim(0.0, 100.0)
    style.grid(ax, "both")
    ax.legend(loc="upper left")
    return fig


def _rows(history: dict, rows) -> np.ndarray:
    """Mask of the rows a panel draws: "all", "last" (``stage == max(stage)``; every row of a
    history without ``stage``) or a stage number."""
    n = len(next(iter(history.values()))) if history else 0
    if rows == "all" or "stage" not in history:
        return np.ones(n, dtype=bool)
    stage = np.asarray(history["stage"], dtype=float)
    if rows == "last":
        return stage == np.nanmax(stage) if stage.size else np.zeros(0, dtype=bool)
    return stage == rows


def _last_rows(label: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct finite values of ``label`` (sorted) and the index of the last row of each."""
    label = np.asarray(label, dtype=float)
    values = np.unique(label[np.isfinite(label)])
    last = np.array([np.flatnonzero(label == v)[-1] for v in values], dtype=np.int64)
    return values, last


def _column(history: dict, name: str, m: np.ndarray, scale: float, relative: bool) -> np.ndarray:
    v = np.asarray(history[name], dtype=float)[m]
    return scale * (v - v[:1]) if relative and v.size else scale * v


#: a log axis starts at this fraction of its largest value (the seating of a platen lies below)
LOG_FLOOR = 1e-3

#: the history columns a breakage model writes: an unbreakable run lacks them
BREAKAGE_COLUMNS = ("n_broken", "n_gen0", "n_gen1", "n_gen2", "n_gen3plus", "mass_removed")


def _breaks_in(history: dict, m: np.ndarray) -> np.ndarray | None:
    """The rows (of those drawn) at which the number of breaks grew; None for a run without
    breakage."""
    if "n_broken" not in history:
        return None
    n = np.nan_to_num(np.asarray(history["n_broken"], dtype=float)[m])
    return np.flatnonzero(np.diff(n, prepend=n[:1]) > 0)


def _corner(ax, text: str) -> None:
    ax.text(0.03, 0.04, text, transform=ax.transAxes, ha="left", va="bottom",
            fontsize=style.SMALL_SIZE, color="0.3")


def _mark_peak_residual(ax, panel: Panel, x: np.ndarray, y: np.ndarray) -> None:
    ok = np.isfinite(x) & np.isfinite(y)
    if ok.sum() < 2:
        return
    x, y = x[ok], y[ok]
    pr = strength.peak_and_residual(x, y)
    unit = style.unit_of(panel.x.label)
    ax.plot([pr["at"]], [pr["peak"]], linestyle="none", marker="o", color=style.PEAK_COLOUR,
            zorder=4, label=f"peak {style.number(pr['peak'])} at {style.number(pr['at'])}"
                            f"{' ' + unit if unit else ''}")
    tail = x >= x.max() - 0.2 * (x.max() - x.min())
    ax.plot([x[tail].min(), x.max()], [pr["residual"]] * 2, linestyle="--", linewidth=2.0,
            color=style.RESIDUAL_COLOUR, zorder=4,
            label=f"residual {style.number(pr['residual'])} (last 20 %)")


def _mark_yield(ax, panel: Panel, x: np.ndarray, y: np.ndarray, breaks: np.ndarray | None,
                x_fit: np.ndarray, y_fit: np.ndarray) -> None:
    """The first break (of the rows drawn, ``x``, ``y``) and the yield point of the curve
    ``x_fit``, ``y_fit`` (every row with stress > 0, as the study's summary fits it)."""
    unit = style.unit_of(panel.x.label)
    if breaks is None or not breaks.size:
        _corner(ax, "no breaks: no crushing yield" if breaks is not None
                else "unbreakable: no crushing yield")
        return
    ok = np.isfinite(x_fit) & np.isfinite(y_fit) & (x_fit > 0)
    if ok.sum() >= 6:  # the yield as the summary takes it: where crushing gives it one
        yp = strength.crushing_yield(x_fit[ok], y_fit[ok], int(breaks.size))
        if yp["stress"] is not None:
            ax.axvline(yp["stress"], linestyle=":", linewidth=style.THIN, color=style.PEAK_COLOUR)
            ax.plot([yp["stress"]], [yp["void_ratio"]], linestyle="none", marker="D",
                    color=style.PEAK_COLOUR, zorder=4,
                    label=f"yield {style.number(yp['stress'])} {unit} (two-line fit)")
        else:
            _corner(ax, f"yield: none, {yp['none'].split(' (')[0]}")
    k = breaks[0]
    ax.plot([x[k]], [y[k]], linestyle="none", marker="v", color=style.BREAK_COLOUR, zorder=4,
            label=f"first break {style.number(x[k])} {unit}")


def _draw_panel(fig: Figure, ax, panel: Panel, history: dict) -> None:
    """One panel; a curve whose column the history lacks (an unbreakable run's n_broken) is
    left out, the axes kept; with none left they say why."""
    m = _rows(history, panel.rows)
    lacking = [c.column for c in panel.curves if c.column not in history]
    panel = replace(panel, curves=tuple(c for c in panel.curves if c.column in history))
    x = _column(history, panel.x.column, m, panel.x.scale, panel.relative)
    fit_rows = m
    if panel.xscale == "log":  # x <= 0 cannot be drawn, nor the seating below LOG_FLOOR x max
        positive = np.isfinite(x) & (x > 0)
        fit_rows = np.zeros_like(m)
        fit_rows[np.flatnonzero(m)[positive]] = True
        shown = positive & (x >= LOG_FLOOR * (x[positive].max() if positive.any() else 0.0))
        keep = np.flatnonzero(m)[shown]
        x = x[shown]
        m = np.zeros_like(m)
        m[keep] = True
    if panel.kind == "line":
        for curve in panel.curves:
            ax.plot(x, _column(history, curve.column, m, curve.scale, curve.relative),
                    label=curve.label or None)
        first = panel.curves[0] if panel.curves else None
        y = _column(history, first.column, m, first.scale, first.relative) if first else None
        if panel.mark_peak and first is not None and np.isfinite(y).any():
            k = int(np.nanargmax(y))
            ax.plot([x[k]], [y[k]], linestyle="none", marker="o", color=style.PEAK_COLOUR,
                    label=panel.mark_peak.format(x=x[k], y=y[k]))
        if panel.mark == "peak_residual" and first is not None:
            _mark_peak_residual(ax, panel, x, y)
        elif panel.mark == "yield" and first is not None:
            _mark_yield(ax, panel, x, y, _breaks_in(history, m),
                        _column(history, panel.x.column, fit_rows, panel.x.scale, panel.relative),
                        _column(history, first.column, fit_rows, first.scale, first.relative))
    elif panel.kind == "coloured" and panel.curves:  # one line coloured by the ``by`` column
        (curve,) = panel.curves
        points = np.column_stack([x, _column(history, curve.column, m, curve.scale, False)])
        by = np.asarray(history[panel.by], dtype=float)[m]
        finite = np.isfinite(by[:-1])
        lines = LineCollection(np.stack([points[:-1], points[1:]], axis=1)[finite],
                               cmap=colormaps[style.SEQUENTIAL], linewidths=style.LINE_WIDTH)
        lines.set_array(by[:-1][finite])
        ax.add_collection(lines)
        ax.autoscale_view()
        if finite.any():
            fig.colorbar(lines, ax=ax, label=panel.by)
    elif panel.curves:  # a value per group of rows: "last_of" points, "increase_of" bars
        (curve,) = panel.curves
        y = np.asarray(history[curve.column], dtype=float)[m]
        by = np.asarray(history[panel.by], dtype=float)[m]
        if panel.kind == "last_of":
            values, last = _last_rows(np.where(np.isfinite(y), by, np.nan))
            ax.plot(values, curve.scale * y[last], marker="o", markersize=3)
            if not values.size:  # e.g. no load cycle completed: say so, not empty axes
                style.note(ax, f"no {panel.by} completed in this run")
        else:
            values, last = _last_rows(by)
            first = np.array([np.flatnonzero(by == v)[0] for v in values], dtype=np.int64)
            grown = curve.scale * (y[last] - y[np.maximum(first - 1, 0)])
            ax.bar(values, grown, width=0.8, color=style.PALETTE[0])
            if not np.any(np.nan_to_num(grown)):  # bars of height zero draw nothing
                style.note(ax, f"none in any {panel.by} of this run")
    if not panel.curves:
        style.note(ax, "no breaks: an unbreakable run" if set(lacking) & set(BREAKAGE_COLUMNS)
                   else f"not in this run: {', '.join(lacking)}")
        if x.size:
            ax.set_xlim(np.nanmin(x), np.nanmax(x)) if np.nanmax(x) > np.nanmin(x) else None
    ax.set_xlabel(panel.x.label)
    ax.set_xscale(panel.xscale)
    if panel.xscale == "log" and x.size:
        style.log_ticks(ax.xaxis, float(np.nanmin(x)), float(np.nanmax(x)))
    ax.set_ylabel(panel.ylabel)
    style.grid(ax, axis="y" if panel.kind == "increase_of" else "both")
    labelled = [h for h in ax.get_legend_handles_labels()[1] if h and not h.startswith("_")]
    if panel.kind == "line" and labelled:
        ax.legend(loc="best")


@style.styled
def draw(spec: FigureSpec, history: dict) -> Figure | None:
    """A study's figure from its spec (crushsim.study.FigureSpec): each panel's curves against
    its x axis over the rows it names, side by side or stacked. A panel whose rows the history
    does not hold (a twin's file starts after the stage it draws) is left out; None when no
    panel is left."""
    panels = [p for p in spec.panels if _rows(history, p.rows).any()]
    if not panels:
        return None
    spec = replace(spec, panels=tuple(panels))
    count = len(spec.panels)
    if spec.stacked:
        shape, size = (count, 1), (4.5, 1.2 + 1.9 * count)
    else:
        shape, size = (1, count), ((style.PAGE if count > 1 else 4.5), 3.3)
    fig = style.figure(*size)
    axes = np.atleast_1d(fig.subplots(*shape, sharex=spec.stacked))
    for ax, panel in zip(axes, spec.panels):
        _draw_panel(fig, ax, panel, history)
    if spec.stacked:  # the shared x axis is labelled once, at the bottom
        for ax in axes[:-1]:
            ax.set_xlabel("")
    fig.align_ylabels(axes)
    return fig


def study_figures(study, history: dict, scenario=None) -> list[tuple[str, Figure]]:
    """(suffix, figure) of each of a study's figures whose columns the history has; the study's
    derived columns (``Study.derived``, from the history and ``scenario``) are added first."""
    history = dict(history)
    for name, f in study.derived.items():
        try:
            history[name] = f(history, scenario)
        except (KeyError, AttributeError, TypeError):  # a column it is made from is missing
            pass
    drawn = [(spec.suffix, draw(spec, history)) for spec in study.figures
             if all(key in history for key in spec.needs)]
    return [(suffix, fig) for suffix, fig in drawn if fig is not None]


def _scenario(toml: str):
    """The run file's scenario, None where it cannot be read (a hand-made test file)."""
    from crushsim.scenario import loads

    try:
        return loads(toml, source="run file")
    except Exception:  # noqa: BLE001  (a figure is drawn without what it cannot read)
        return None


def plot_run(h5_path: Path, out_dir: Path) -> list[Path]:
    """Write into ``out_dir`` and return the paths of: the run's study figures
    ``<stem>_<suffix>.png`` (the study named by its scenario's run.protocol: ``Study.figures``,
    each when the history has its columns), and from the last snapshot (if any) ``_snapshot``,
    ``_velocity`` (if it has vx, vy) and, for a crushable run, ``_size_distribution``; each in
    the format in force (``style.output``: .png, .pdf or .svg)."""
    h5_path, out_dir = Path(h5_path), Path(out_dir)
    stem = h5_path.stem
    written: list[Path] = []
    history = read_history(h5_path)
    attrs = read_attrs(h5_path, "scenario")
    steps = history.get("step")
    partial = partial_label(read_run_attrs(h5_path),
                            int(steps[-1]) if steps is not None and len(steps) else None)

    def save(fig: Figure, path: Path) -> Path:
        if partial:
            mark_partial(fig, partial)
        return save_figure(fig, path)

    try:
        protocol = tomllib.loads(attrs.get("toml", "")).get("run", {}).get("protocol")
    except tomllib.TOMLDecodeError:
        protocol = None
    study = registry().get(protocol)
    if study is not None:
        scenario = _scenario(attrs.get("toml", "")) if study.derived else None
        for suffix, fig in study_figures(study, history, scenario):
            written.append(save(fig, out_dir / f"{stem}_{suffix}.png"))
    if snapshot_count(h5_path) > 0:
        snap = read_snapshot(h5_path, -1)
        name = attrs.get("name", stem)
        title = f"{name}: step {int(snap['step'])}, t = {snap['t']:.4g} s"
        written.append(save(snapshot_figure(snap, title), out_dir / f"{stem}_snapshot.png"))
        if "vx" in snap and "vy" in snap:
            written.append(save(velocity_figure(snap, title), out_dir / f"{stem}_velocity.png"))
        if "n_broken" in history:  # a crushable run: how the grading changed
            first = read_snapshot(h5_path, 0)
            labels = [f"step {int(first['step'])}", f"step {int(snap['step'])}"]
            written.append(save(size_distribution_figure([first, snap], labels),
                                out_dir / f"{stem}_size_distribution.png"))
    return written


def partial_label(run: dict, last_step: int | None) -> str:
    """What a run's figures must say of it when it did not run to its end (``run``: its
    ``/run`` attrs; ``last_step``: the history's last step): "" for a completed run, or a file
    without a status."""
    status = run.get("status", "completed")
    where = f" at step {last_step:,}" if last_step is not None else ""
    if status == "unstable":
        return f"unstable{where}: the run stopped there, and its curves end early"
    if status == "step limit reached":
        return f"step limit reached{where}: a partial run"
    return ""


PARTIAL_COLOUR = "#b2182b"  # the line that says a figure is of a run that stopped early


def mark_partial(fig: Figure, label: str) -> None:
    """Write ``label`` in red above everything ``fig`` holds, so that a figure of a run that
    stopped early is never taken for one of a whole run (the figure is saved in its tight box,
    which then takes the line in)."""
    from matplotlib.transforms import blended_transform_factory

    fig.draw_without_rendering()
    top = fig.get_tightbbox(fig._get_renderer()).y1  # inches
    fig.text(0.5, top + 0.05, label, ha="center", va="bottom", color=PARTIAL_COLOUR,
             fontweight="bold", fontsize="small",
             transform=blended_transform_factory(fig.transFigure, fig.dpi_scale_trans))


def figure_names(protocol: str | None, stem: str) -> list[str]:
    """Every file name ``plot_run`` may write for a run file of stem ``stem`` of the study
    ``protocol`` (which of them it writes depends on the history), in the format in force."""
    study = registry().get(protocol)
    suffixes = [spec.suffix for spec in study.figures] if study is not None else []
    ext = style.current().format
    return [f"{stem}_{s}.{ext}" for s in [*suffixes, "snapshot", "velocity", "size_distribution"]]


def written_by_crushsim(path: Path) -> bool:
    """Whether the figure ``path`` (PNG, PDF or SVG) is one crushsim wrote (its "Software" or
    "Creator" text)."""
    return style.written_by(path)
