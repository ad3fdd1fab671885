"""Figures of a run: void ratio against force, a snapshot of the disks with force chains, the
velocity field, and the load curves of the field protocols (pile, footing, ballast, pavement).

Every figure function returns a ``matplotlib.figure.Figure`` built without pyplot (no global
state, Agg rendering); ``save_figure`` writes it. ``plot_run`` draws the standard set for one
HDF5 file.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
from matplotlib import colormaps  # noqa: E402
from matplotlib.collections import EllipseCollection, LineCollection  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from crushsim.output.hdf5 import read_attrs, read_history, read_snapshot, snapshot_count  # noqa: E402

#: Face colour by generation: 0 white, 1 light grey, 2 dark grey, >= 3 black.
GENERATION_COLOURS = ("white", "0.75", "0.4", "black")
DISK_EDGE_WIDTH = 0.3  # pt
WALL_WIDTH = 2.5  # pt
CHAIN_MAX_WIDTH = 3.0  # pt, width of the contact carrying max|fn|
COMPRESSION_COLOUR = "red"
TENSION_COLOUR = "blue"  # bonded contacts may pull (fn < 0)
#: Face colour of marked disks (strip, checkerboard grid): marked = 1, 2, 3; larger values cycle.
MARK_COLOURS = ("tab:blue", "tab:orange", "tab:green")
OUTLINE_WIDTH = 0.2  # pt, disk outlines of the velocity figure
VELOCITY_DOTS_ABOVE = 20000  # disks: above this many the velocity figure draws dots, not outlines
VELOCITY_GRID_ABOVE = 1000  # disks: above it the arrows are cell means
VELOCITY_CELLS = 60  # cells across the sample for those
ARROW_FRACTION = 0.05  # the largest speed is drawn as an arrow this fraction of the plot width
DPI = 150

VOID_RATIO_CURVES = (
    ("void_ratio", "whole sample"),
    ("void_ratio_upper", "upper half"),
    ("void_ratio_lower", "lower half"),
)


def force_void_ratio_figure(history: dict) -> Figure:
    """Void ratio e (whole, upper half, lower half) against the top wall force [N]."""
    fig = Figure(figsize=(6.0, 4.5), layout="constrained")
    ax = fig.add_subplot()
    force = np.asarray(history["top_force"], dtype=float)
    for key, label in VOID_RATIO_CURVES:
        if key in history:
            ax.plot(force, np.asarray(history[key], dtype=float), label=label)
    ax.set_xlabel("top wall force [N]")
    ax.set_ylabel("void ratio e [-]")
    ax.grid(True, linewidth=0.3)
    ax.legend()
    return fig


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


def _frame(ax, x: np.ndarray, y: np.ndarray, r: np.ndarray, walls: np.ndarray) -> None:
    """Equal aspect; limits around the disks and the walls with a 3 % margin."""
    ax.set_aspect("equal")
    x_all = np.concatenate([x - r, x + r, walls[:, 0], walls[:, 2]])
    y_all = np.concatenate([y - r, y + r, walls[:, 1], walls[:, 3]])
    if x_all.size:
        margin = 0.03 * max(np.ptp(x_all), np.ptp(y_all), 1e-12)
        ax.set_xlim(x_all.min() - margin, x_all.max() + margin)
        ax.set_ylim(y_all.min() - margin, y_all.max() + margin)


def _draw_walls(ax, walls: np.ndarray) -> None:
    if walls.size:
        ax.add_collection(LineCollection(walls.reshape(-1, 2, 2), colors="black", linewidths=WALL_WIDTH,
                                         zorder=3))


def _disk_collection(ax, x, y, r, **kwargs) -> EllipseCollection:
    # units="xy": widths and heights are in data units, so the disks are drawn to scale.
    disks = EllipseCollection(2 * r, 2 * r, np.zeros_like(r), units="xy", offsets=np.column_stack([x, y]),
                              offset_transform=ax.transData, **kwargs)
    ax.add_collection(disks)
    return disks


def snapshot_figure(snap: dict, title: str = "") -> Figure:
    """Disks to scale coloured by generation, walls, and disk-disk force chains [m].

    Disks with ``marked > 0`` (a marked strip, a checkerboard grid) are coloured by their mark
    (``MARK_COLOURS``: 1 blue, 2 orange, 3 green, larger values cycle) instead of by generation.
    Chains are lines between the centres of each disk-disk contact with ``fn != 0``, red for
    compression (fn > 0), blue for tension (fn < 0, bonded contacts), of width
    ``CHAIN_MAX_WIDTH * |fn| / max|fn|``. Wall contacts are not drawn, nor contacts across a
    periodic boundary (their centres are further apart than their radii allow).
    """
    fig = Figure(figsize=(6.0, 6.0), layout="constrained")
    ax = fig.add_subplot()
    x = np.asarray(snap["x"], dtype=float)
    y = np.asarray(snap["y"], dtype=float)
    r = np.asarray(snap["r"], dtype=float)
    walls = _walls(snap)
    _frame(ax, x, y, r, walls)
    _disk_collection(ax, x, y, r, facecolors=_disk_colours(snap, x.size), edgecolors="black",
                     linewidths=DISK_EDGE_WIDTH, zorder=1)
    _draw_walls(ax, walls)

    if "pair_i" in snap and "fn" in snap:
        i = np.asarray(snap["pair_i"], dtype=np.int64)
        j = np.asarray(snap["pair_j"], dtype=np.int64)
        fn = np.asarray(snap["fn"], dtype=float)
        reach = 1.5 * (r[i] + r[j])  # a pair whose centres are further apart meets across a period
        loaded = (fn != 0) & (np.hypot(x[j] - x[i], y[j] - y[i]) < reach)
        if loaded.any():
            i, j, fn = i[loaded], j[loaded], fn[loaded]
            segments = np.stack([np.column_stack([x[i], y[i]]), np.column_stack([x[j], y[j]])], axis=1)
            widths = CHAIN_MAX_WIDTH * np.abs(fn) / np.abs(fn).max()
            colours = np.where(fn > 0, COMPRESSION_COLOUR, TENSION_COLOUR).tolist()
            ax.add_collection(LineCollection(segments, colors=colours, linewidths=widths, zorder=2))

    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if title:
        ax.set_title(title)
    return fig


def _cell_means(x, y, vx, vy, cell):
    """Mean position and velocity of the points in each square cell of side ``cell``."""
    ix = np.floor((x - x.min()) / cell).astype(np.int64)
    iy = np.floor((y - y.min()) / cell).astype(np.int64)
    key = ix * (iy.max() + 1) + iy
    _, inverse, count = np.unique(key, return_inverse=True, return_counts=True)
    return tuple(np.bincount(inverse, weights=a) / count for a in (x, y, vx, vy))


def velocity_figure(snap: dict, title: str = "") -> Figure:
    """Velocity field: disks as thin outlines (dots above ``VELOCITY_DOTS_ABOVE`` disks), walls,
    and arrows of (vx, vy) [m/s] at the disk centres [m]; the largest speed is drawn as an arrow
    ``ARROW_FRACTION`` (5 %) of the plot width long. Above ``VELOCITY_GRID_ABOVE`` disks the
    arrows are the mean velocity of the disks in each of ``VELOCITY_CELLS`` cells across, at
    their mean position, and the 95th percentile of those speeds sets the scale (a rattler's
    speed would shrink every other arrow to nothing)."""
    fig = Figure(figsize=(6.0, 6.0), layout="constrained")
    ax = fig.add_subplot()
    x = np.asarray(snap["x"], dtype=float)
    y = np.asarray(snap["y"], dtype=float)
    r = np.asarray(snap["r"], dtype=float)
    vx = np.asarray(snap["vx"], dtype=float)
    vy = np.asarray(snap["vy"], dtype=float)
    walls = _walls(snap)
    _frame(ax, x, y, r, walls)
    if x.size > VELOCITY_DOTS_ABOVE:
        ax.plot(x, y, linestyle="none", marker=".", markersize=0.5, color="0.6", zorder=1)
    else:
        _disk_collection(ax, x, y, r, facecolors="none", edgecolors="0.6", linewidths=OUTLINE_WIDTH, zorder=1)
    _draw_walls(ax, walls)
    if x.size > VELOCITY_GRID_ABOVE:
        x, y, vx, vy = _cell_means(x, y, vx, vy, float(np.ptp(x)) / VELOCITY_CELLS)
    if x.size:
        speed = np.hypot(vx, vy)
        vmax = float(np.nanmax(speed)) if np.isfinite(speed).any() else 0.0
        scale_text = f"max speed {vmax:.3g} m/s"
        if snap["x"].size > VELOCITY_GRID_ABOVE:
            vmax = float(np.nanpercentile(speed, 95))
            scale_text = f"cell means; 95th percentile speed {vmax:.3g} m/s"
        width = float(np.diff(ax.get_xlim())[0])
        # scale: data units of speed per data unit of arrow length.
        scale = vmax / (ARROW_FRACTION * width) if vmax > 0 and width > 0 else 1.0
        ax.quiver(x, y, vx, vy, angles="xy", scale_units="xy", scale=scale, color="black", width=0.002,
                  zorder=2)
        title = "\n".join(filter(None, (title, scale_text)))
    if title:
        ax.set_title(title)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return fig


def save_figure(fig: Figure, path: Path) -> Path:
    """Save ``fig`` as PNG at ``DPI`` (creating the parent folder) and release it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI, format="png")
    if "matplotlib.pyplot" in sys.modules:  # a figure made through pyplot is registered there
        sys.modules["matplotlib.pyplot"].close(fig)
    fig.clear()
    return path


def shear_figure(history: dict) -> Figure:
    """Direct shear: tau / sigma and the top platen's rise against the shear displacement."""
    load = np.asarray(history["stage"]) == 1
    u = 1e3 * (np.asarray(history["shear_displacement"])[load]
               - np.asarray(history["shear_displacement"])[load][:1])
    fig = Figure(figsize=(6.0, 6.0))
    top, bottom = fig.subplots(2, 1, sharex=True)
    top.plot(u, np.asarray(history["tau_over_sigma"])[load])
    top.set_ylabel("tau / sigma [-]")
    top.grid(True, alpha=0.3)
    rise = np.asarray(history["top_y"])[load]
    bottom.plot(u, 1e3 * (rise - rise[:1]))
    bottom.set_ylabel("top platen rise [mm]")
    bottom.set_xlabel("shear displacement [mm]")
    bottom.grid(True, alpha=0.3)
    return fig


def biaxial_figure(history: dict) -> Figure:
    """Biaxial: void ratio against the isotropic stress (stage 1), then the deviator stress and
    the volumetric strain against the axial strain (stage 2)."""
    stage = np.asarray(history["stage"])
    fig = Figure(figsize=(11.0, 4.5))
    iso, dev, vol = fig.subplots(1, 3)
    m = stage == 1
    sigma = 0.5 * (np.asarray(history["sigma_xx"]) + np.asarray(history["sigma_yy"]))
    for key, label in (("void_ratio", "whole"), ("void_ratio_upper", "upper half"),
                       ("void_ratio_lower", "lower half")):
        iso.plot(sigma[m] / 1e3, np.asarray(history[key])[m], label=label)
    iso.set_xlabel("isotropic stress [kPa]")
    iso.set_ylabel("void ratio [-]")
    iso.legend()
    m = stage == 2
    ea = 100 * np.asarray(history["axial_strain"])[m]
    dev.plot(ea, np.asarray(history["deviator"])[m] / 1e3)
    dev.set_xlabel("axial strain [%]")
    dev.set_ylabel("deviator stress sigma1 - sigma3 [kPa]")
    vol.plot(ea, 100 * np.asarray(history["volumetric_strain"])[m])
    vol.set_xlabel("axial strain [%]")
    vol.set_ylabel("volumetric strain [%] (compression > 0)")
    for ax in (iso, dev, vol):
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig


def size_distribution_figure(snaps: list[dict], labels: list[str]) -> Figure:
    """Grain size distribution by mass (disk area, unit thickness): percent of the mass in
    disks smaller than d, against the diameter d on a log axis, one curve per snapshot."""
    fig = Figure(figsize=(6.0, 4.5))
    ax = fig.add_subplot()
    for snap, label in zip(snaps, labels):
        d = np.sort(2.0 * np.asarray(snap["r"]))
        area = d**2
        finer = 100.0 * np.cumsum(area) / area.sum()
        ax.step(d * 1e3, finer, where="post", label=label)
    ax.set_xscale("log")
    ax.set_xlabel("diameter d [mm]")
    ax.set_ylabel("mass finer than d [%]")
    ax.set_ylim(0.0, 100.0)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    return fig


def _driving(history: dict) -> np.ndarray:
    """Mask of the rows of the last stage (``stage == max(stage)``); every row without ``stage``."""
    n = len(next(iter(history.values()))) if history else 0
    if "stage" not in history:
        return np.ones(n, dtype=bool)
    stage = np.asarray(history["stage"], dtype=float)
    return stage == np.nanmax(stage) if stage.size else np.zeros(0, dtype=bool)


def _last_rows(label: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct finite values of ``label`` (sorted) and the index of the last row of each."""
    label = np.asarray(label, dtype=float)
    values = np.unique(label[np.isfinite(label)])
    last = np.array([np.flatnonzero(label == v)[-1] for v in values], dtype=np.int64)
    return values, last


def pile_figure(history: dict) -> Figure:
    """Pile driving: tip, shaft and total pile force [kN] against the penetration [cm], driving
    stage only (rows with ``stage == max(stage)``)."""
    m = _driving(history)
    pen = 100.0 * np.asarray(history["penetration"], dtype=float)[m]
    fig = Figure(figsize=(6.0, 4.5), layout="constrained")
    ax = fig.add_subplot()
    for key, label in (("tip_force", "tip"), ("shaft_force", "shaft"), ("pile_force", "total")):
        ax.plot(pen, np.asarray(history[key], dtype=float)[m] / 1e3, label=label)
    ax.set_xlabel("penetration [cm]")
    ax.set_ylabel("force [kN]")
    ax.grid(True, alpha=0.3)
    ax.legend()
    return fig


def footing_figure(history: dict) -> Figure:
    """Footing: bearing pressure [kPa] against settlement [mm], driving stage only; the peak
    (the bearing capacity) is marked by a dot with its value in the legend."""
    m = _driving(history)
    s = 1e3 * np.asarray(history["settlement"], dtype=float)[m]
    p = np.asarray(history["footing_pressure"], dtype=float)[m] / 1e3
    fig = Figure(figsize=(6.0, 4.5), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(s, p, label="footing pressure")
    if np.isfinite(p).any():
        k = int(np.nanargmax(p))
        ax.plot([s[k]], [p[k]], linestyle="none", marker="o", color="tab:red",
                label=f"peak {p[k]:.4g} kPa at {s[k]:.3g} mm")
    ax.set_xlabel("settlement [mm]")
    ax.set_ylabel("footing pressure [kPa]")
    ax.grid(True, alpha=0.3)
    ax.legend()
    return fig


def ballast_figure(history: dict) -> Figure:
    """Ballast under a cycled sleeper, two panels. Left: sleeper force [kN] against sleeper
    displacement [mm, down > 0; key in m] of the cycling stage (``stage == max(stage)``),
    coloured by cycle number. Right: permanent deformation [mm; key in m] at the last row of
    each cycle against the cycle number (NaN rows skipped)."""
    fig = Figure(figsize=(11.0, 4.5), layout="constrained")
    loops, perm = fig.subplots(1, 2)
    m = _driving(history)
    u = 1e3 * np.asarray(history["sleeper_disp"], dtype=float)[m]
    f = np.asarray(history["sleeper_force"], dtype=float)[m] / 1e3
    cyc = np.asarray(history["cycle"], dtype=float)[m]
    points = np.column_stack([u, f])
    segments = np.stack([points[:-1], points[1:]], axis=1)
    finite = np.isfinite(cyc[:-1])
    lines = LineCollection(segments[finite], cmap=colormaps["viridis"], linewidths=1.0)
    lines.set_array(cyc[:-1][finite])
    loops.add_collection(lines)
    loops.autoscale_view()
    if finite.any():
        fig.colorbar(lines, ax=loops, label="cycle")
    loops.set_xlabel("sleeper displacement [mm] (down > 0)")
    loops.set_ylabel("sleeper force [kN]")
    loops.grid(True, alpha=0.3)

    cycle = np.asarray(history["cycle"], dtype=float)
    deformation = np.asarray(history["permanent_deformation"], dtype=float)
    keep = np.isfinite(deformation)
    values, last = _last_rows(np.where(keep, cycle, np.nan))
    perm.plot(values, 1e3 * deformation[last], marker="o", markersize=3)
    perm.set_xlabel("cycle")
    perm.set_ylabel("permanent deformation [mm]")
    perm.grid(True, alpha=0.3)
    return fig


def pavement_figure(history: dict) -> Figure:
    """Pavement under passing wheels, two panels: grains broken during each pass (bars; the
    ``n_broken`` count at the end of the pass minus that at its start, the row before its first)
    and the surface settlement [mm; key in m] at the end of each pass, against the pass number.
    Rows of the passing stage only; an unbreakable run (no ``n_broken``) shows no bars."""
    m = _driving(history)
    history = {k: np.asarray(v)[m] for k, v in history.items()}
    passes = np.asarray(history["pass"], dtype=float)
    broken = np.asarray(history.get("n_broken", np.zeros(passes.size)), dtype=float)
    values, last = _last_rows(passes)
    first = np.array([np.flatnonzero(passes == v)[0] for v in values], dtype=np.int64)
    start = broken[np.maximum(first - 1, 0)]
    fig = Figure(figsize=(11.0, 4.5), layout="constrained")
    bars, settle = fig.subplots(1, 2)
    bars.bar(values, broken[last] - start, width=0.8)
    bars.set_xlabel("pass")
    bars.set_ylabel("grains broken in the pass")
    bars.grid(True, axis="y", alpha=0.3)
    settle.plot(values, 1e3 * np.asarray(history["surface_settlement"], dtype=float)[last], marker="o",
                markersize=3)
    settle.set_xlabel("pass")
    settle.set_ylabel("surface settlement [mm]")
    settle.grid(True, alpha=0.3)
    return fig


#: plot_run's field figures: (file suffix, figure function, history keys it needs).
FIELD_FIGURES = (
    ("pile", pile_figure, ("pile_force", "penetration", "tip_force", "shaft_force")),
    ("footing", footing_figure, ("footing_pressure", "settlement")),
    ("ballast", ballast_figure, ("sleeper_force", "sleeper_disp", "cycle", "permanent_deformation")),
    ("pavement", pavement_figure, ("surface_settlement", "pass")),
)


def plot_run(h5_path: Path, out_dir: Path) -> list[Path]:
    """Write into ``out_dir`` and return the paths of: ``<stem>_force_void_ratio.png`` (if the
    history has ``top_force`` and ``void_ratio``), ``_biaxial``, ``_shear``, the field figures
    ``_pile``, ``_footing``, ``_ballast``, ``_pavement`` (each when its ``FIELD_FIGURES`` keys are
    in the history), and from the last snapshot (if any) ``_snapshot``, ``_velocity`` (if it has
    vx, vy) and, for a crushable run, ``_size_distribution``."""
    h5_path, out_dir = Path(h5_path), Path(out_dir)
    stem = h5_path.stem
    written: list[Path] = []
    history = read_history(h5_path)
    if "top_force" in history and "void_ratio" in history:
        written.append(save_figure(force_void_ratio_figure(history), out_dir / f"{stem}_force_void_ratio.png"))
    if "deviator" in history:
        written.append(save_figure(biaxial_figure(history), out_dir / f"{stem}_biaxial.png"))
    if "tau_over_sigma" in history:
        written.append(save_figure(shear_figure(history), out_dir / f"{stem}_shear.png"))
    for suffix, figure, keys in FIELD_FIGURES:
        if all(key in history for key in keys):
            written.append(save_figure(figure(history), out_dir / f"{stem}_{suffix}.png"))
    if snapshot_count(h5_path) > 0:
        snap = read_snapshot(h5_path, -1)
        name = read_attrs(h5_path, "scenario").get("name", stem)
        title = f"{name}: step {int(snap['step'])}, t = {snap['t']:.4g} s"
        written.append(save_figure(snapshot_figure(snap, title), out_dir / f"{stem}_snapshot.png"))
        if "vx" in snap and "vy" in snap:
            written.append(save_figure(velocity_figure(snap, title), out_dir / f"{stem}_velocity.png"))
        if "n_broken" in history:  # a crushable run: how the grading changed
            first = read_snapshot(h5_path, 0)
            labels = [f"step {int(first['step'])}", f"step {int(snap['step'])}"]
            written.append(save_figure(size_distribution_figure([first, snap], labels),
                                       out_dir / f"{stem}_size_distribution.png"))
    return written
