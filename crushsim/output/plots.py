"""Figures of a run: void ratio against force, and a snapshot of the disks with force chains.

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
from matplotlib.collections import EllipseCollection, LineCollection  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from crushsim.output.hdf5 import read_attrs, read_history, read_snapshot, snapshot_count  # noqa: E402

#: Face colour by generation: 0 white, 1 light grey, 2 dark grey, >= 3 black.
GENERATION_COLOURS = ("white", "0.75", "0.4", "black")
DISK_EDGE_WIDTH = 0.3  # pt
WALL_WIDTH = 2.5  # pt
CHAIN_MAX_WIDTH = 3.0  # pt, width of the contact carrying max(fn)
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


def snapshot_figure(snap: dict, title: str = "") -> Figure:
    """Disks to scale coloured by generation, walls, and disk-disk force chains.

    Chains are red lines between the centres of each disk-disk contact with ``fn > 0``, of width
    ``CHAIN_MAX_WIDTH * fn / max(fn)``. Wall contacts are not drawn.
    """
    fig = Figure(figsize=(6.0, 6.0), layout="constrained")
    ax = fig.add_subplot()
    x = np.asarray(snap["x"], dtype=float)
    y = np.asarray(snap["y"], dtype=float)
    r = np.asarray(snap["r"], dtype=float)
    generation = np.asarray(snap.get("generation", np.zeros(x.size, dtype=np.int64)))

    ax.set_aspect("equal")
    xs = [x - r, x + r]
    ys = [y - r, y + r]
    walls = np.asarray(snap.get("walls", np.zeros((0, 4))), dtype=float).reshape(-1, 4)
    xs += [walls[:, 0], walls[:, 2]]
    ys += [walls[:, 1], walls[:, 3]]
    x_all, y_all = np.concatenate(xs), np.concatenate(ys)
    if x_all.size:
        margin = 0.03 * max(np.ptp(x_all), np.ptp(y_all), 1e-12)
        ax.set_xlim(x_all.min() - margin, x_all.max() + margin)
        ax.set_ylim(y_all.min() - margin, y_all.max() + margin)

    # units="xy": widths and heights are in data units, so the disks are drawn to scale.
    disks = EllipseCollection(
        2 * r,
        2 * r,
        np.zeros_like(r),
        units="xy",
        offsets=np.column_stack([x, y]),
        offset_transform=ax.transData,
        facecolors=_generation_colours(generation),
        edgecolors="black",
        linewidths=DISK_EDGE_WIDTH,
        zorder=1,
    )
    ax.add_collection(disks)

    if walls.size:
        segments = walls.reshape(-1, 2, 2)
        ax.add_collection(LineCollection(segments, colors="black", linewidths=WALL_WIDTH, zorder=3))

    if "pair_i" in snap and "fn" in snap:
        i = np.asarray(snap["pair_i"], dtype=np.int64)
        j = np.asarray(snap["pair_j"], dtype=np.int64)
        fn = np.asarray(snap["fn"], dtype=float)
        loaded = fn > 0
        if loaded.any():
            i, j, fn = i[loaded], j[loaded], fn[loaded]
            segments = np.stack([np.column_stack([x[i], y[i]]), np.column_stack([x[j], y[j]])], axis=1)
            widths = CHAIN_MAX_WIDTH * fn / fn.max()
            ax.add_collection(LineCollection(segments, colors="red", linewidths=widths, zorder=2))

    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    if title:
        ax.set_title(title)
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


def plot_run(h5_path: Path, out_dir: Path) -> list[Path]:
    """Write ``<stem>_force_void_ratio.png`` (if the history has ``top_force`` and ``void_ratio``)
    and ``<stem>_snapshot.png`` (last snapshot, if any) into ``out_dir``; return their paths."""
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
    if snapshot_count(h5_path) > 0:
        snap = read_snapshot(h5_path, -1)
        name = read_attrs(h5_path, "scenario").get("name", stem)
        title = f"{name}: step {int(snap['step'])}, t = {snap['t']:.4g} s"
        written.append(save_figure(snapshot_figure(snap, title), out_dir / f"{stem}_snapshot.png"))
        if "n_broken" in history:  # a crushable run: how the grading changed
            first = read_snapshot(h5_path, 0)
            labels = [f"step {int(first['step'])}", f"step {int(snap['step'])}"]
            written.append(save_figure(size_distribution_figure([first, snap], labels),
                                       out_dir / f"{stem}_size_distribution.png"))
    return written
