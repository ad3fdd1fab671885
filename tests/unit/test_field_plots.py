"""Figures of the field protocols (pile, footing, ballast, pavement), the velocity field, marked
disks and tension chains in crushsim.output.plots, on small synthetic histories and snapshots."""

import numpy as np
import pytest
from matplotlib.collections import EllipseCollection, LineCollection
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from matplotlib.quiver import Quiver

from crushsim.output.hdf5 import RunWriter
from crushsim.output.plots import (
    CHAIN_MAX_WIDTH,
    GENERATION_COLOURS,
    plot_run,
    snapshot_figure,
    study_figures,
    velocity_figure,
)
from crushsim.study import registry


def study_figure(protocol, history):
    """The study's one figure, drawn from its spec."""
    ((_, fig),) = study_figures(registry()[protocol], history)
    return fig


def pile_figure(h):
    return study_figure("pile", h)


def footing_figure(h):
    return study_figure("footing", h)


def ballast_figure(h):
    return study_figure("ballast", h)


def pavement_figure(h):
    return study_figure("pavement", h)


def four_disks():
    """Four disks in a row on a floor: generations 0, 1, 2, 3; a compressed and a pulled bond
    and an unloaded contact; three walls spanning x in [-1, 7]."""
    return {
        "x": np.array([0.0, 2.0, 4.0, 6.0]), "y": np.ones(4), "r": np.ones(4),
        "vx": np.array([0.0, 1.0, 0.0, -0.5]), "vy": np.array([0.0, 0.0, -2.0, 0.0]),
        "generation": np.array([0, 1, 2, 3], dtype=np.int64),
        "marked": np.zeros(4, dtype=np.int64),
        "pair_i": np.array([0, 1, 2], dtype=np.int64), "pair_j": np.array([1, 2, 3], dtype=np.int64),
        "fn": np.array([10.0, -5.0, 0.0]), "fs": np.zeros(3),
        "walls": np.array([[-1.0, 0.0, 7.0, 0.0], [-1.0, 0.0, -1.0, 3.0], [7.0, 0.0, 7.0, 3.0]]),
    }


def collections(ax, kind):
    return [c for c in ax.collections if type(c) is kind]


def face_colours(fig):
    (disks,) = collections(fig.axes[0], EllipseCollection)
    return [tuple(c) for c in disks.get_facecolors()]


def test_marked_disks_coloured_by_mark():
    snap = four_disks()
    snap["generation"] = np.zeros(4, dtype=np.int64)
    snap["marked"] = np.array([0, 1, 2, 4])  # 4 cycles back to blue
    colours = face_colours(snapshot_figure(snap))
    assert colours == [to_rgba(GENERATION_COLOURS[0]), to_rgba("tab:blue"), to_rgba("tab:orange"),
                       to_rgba("tab:blue")]
    snap["marked"] = np.array([3, 0, 0, 0])
    assert face_colours(snapshot_figure(snap))[0] == to_rgba("tab:green")


def test_fragments_keep_generation_colours_inside_a_mark():
    snap = four_disks()  # generations 0, 1, 2, 3
    snap["marked"] = np.array([1, 1, 2, 1])
    colours = face_colours(snapshot_figure(snap))
    assert colours == [to_rgba("tab:blue")] + [to_rgba(c) for c in GENERATION_COLOURS[1:]]


def test_unmarked_disks_keep_generation_colours():
    colours = face_colours(snapshot_figure(four_disks()))
    assert colours == [to_rgba(c) for c in GENERATION_COLOURS]


def test_chains_compression_red_tension_blue():
    ax = snapshot_figure(four_disks()).axes[0]
    chains = [c for c in collections(ax, LineCollection) if len(c.get_segments()) == 2]
    assert len(chains) == 1  # the 3 walls are the other one; fn == 0 is not drawn
    (chain,) = chains
    np.testing.assert_allclose(chain.get_segments()[1], [[2.0, 1.0], [4.0, 1.0]])
    assert [tuple(c) for c in chain.get_colors()] == [to_rgba("red"), to_rgba("blue")]
    np.testing.assert_allclose(chain.get_linewidths(), [CHAIN_MAX_WIDTH, CHAIN_MAX_WIDTH / 2])


def test_velocity_figure_quiver():
    snap = four_disks()
    fig = velocity_figure(snap, title="v")
    assert isinstance(fig, Figure) and len(fig.axes) == 1
    ax = fig.axes[0]
    assert ax.get_aspect() == 1.0 and ax.get_xlabel() == "x [m]"
    (quiver,) = [c for c in ax.collections if isinstance(c, Quiver)]
    assert quiver.N == 4
    np.testing.assert_allclose(quiver.U, snap["vx"])
    np.testing.assert_allclose(quiver.V, snap["vy"])
    np.testing.assert_allclose(quiver.XY, np.column_stack([snap["x"], snap["y"]]))
    # scale_units="xy": an arrow is |v| / scale long in data units; the 90th percentile speed
    # (1.7 m/s of 0, 1, 2, 0.5) is 1.5 disk diameters long, whatever the fastest disk
    assert quiver.scale_units == "xy"
    assert 1.7 / quiver.scale == pytest.approx(1.5 * 2.0)
    # twenty disks at 1 m/s and a fragment at 50 m/s: the scale is the slow ones'; the fast
    # arrow is cut to 3 x the key and drawn in colour
    n = 21
    row = {"x": 2.0 * np.arange(n), "y": np.ones(n), "r": np.ones(n), "vy": np.zeros(n),
           "vx": np.r_[np.ones(n - 1), 50.0], "walls": snap["walls"]}
    (fast,) = [c for c in velocity_figure(row).axes[0].collections if isinstance(c, Quiver)]
    assert 1.0 / fast.scale == pytest.approx(1.5 * 2.0)
    np.testing.assert_allclose(fast.U, np.r_[np.ones(n - 1), 3.0])
    colours = fast.get_facecolors()
    assert tuple(colours[-1]) != tuple(colours[0])
    (disks,) = collections(ax, EllipseCollection)
    assert disks.get_facecolors().shape[0] == 0 or disks.get_facecolors()[:, 3].max() == 0.0
    assert len(collections(ax, LineCollection)) == 1  # the walls


def pile_history():
    pen = np.array([0.0, 0.01, 0.0, 0.02, 0.05, 0.08])
    tip = np.array([0.0, 1.0, 0.0, 2e3, 5e3, 9e3])
    shaft = np.array([0.0, 1.0, 0.0, 1e3, 2e3, 3e3])
    return {"stage": np.array([0, 0, 1, 1, 1, 1.0]), "penetration": pen, "tip_force": tip,
            "shaft_force": shaft, "pile_force": tip + shaft}


def test_pile_figure_driving_stage_only():
    h = pile_history()
    fig = pile_figure(h)
    assert len(fig.axes) == 1
    lines = fig.axes[0].get_lines()
    assert [ln.get_label() for ln in lines] == ["tip", "shaft", "total"]
    for line, key in zip(lines, ("tip_force", "shaft_force", "pile_force")):
        np.testing.assert_allclose(line.get_xdata(), h["penetration"][2:] * 100)
        np.testing.assert_allclose(line.get_ydata(), h[key][2:] / 1e3)
    assert fig.axes[0].get_xlabel() == "penetration [cm]"


def test_footing_figure_peak():
    settlement = np.array([0.0, 0.0, 0.001, 0.002, 0.004, 0.006])
    pressure = np.array([9e9, 0.0, 50e3, 120e3, 150e3, 130e3])  # the first row is not driving
    fig = footing_figure({"stage": np.array([1, 2, 2, 2, 2, 2.0]), "settlement": settlement,
                          "footing_pressure": pressure})
    assert len(fig.axes) == 1
    curve, peak = fig.axes[0].get_lines()
    np.testing.assert_allclose(curve.get_xdata(), settlement[1:] * 1e3)
    np.testing.assert_allclose(curve.get_ydata(), pressure[1:] / 1e3)
    np.testing.assert_allclose(peak.get_xdata(), [4.0])
    np.testing.assert_allclose(peak.get_ydata(), [150.0])
    legend = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert any("150 kPa" in text for text in legend)


def test_ballast_figure_loops_and_permanent_deformation():
    cycle = np.array([0, 1, 1, 1, 2, 2, 2, 3, 3.0])
    h = {"stage": np.array([0, 1, 1, 1, 1, 1, 1, 1, 1.0]), "cycle": cycle,
         "sleeper_disp": 1e-3 * np.array([0, 0.1, 0.5, 0.2, 0.3, 0.7, 0.4, 0.5, 0.9]),
         "sleeper_force": 1e3 * np.array([0, 1, 10, 1, 1, 10, 1, 1, 10.0]),
         "permanent_deformation": 1e-3 * np.array([0.0, 0.0, 0.1, 0.2, 0.2, 0.3, 0.4, 0.4, np.nan])}
    fig = ballast_figure(h)
    assert len(fig.axes) == 3  # two panels and the colour bar of the cycle number
    loops, perm = fig.axes[:2]
    (lines,) = collections(loops, LineCollection)
    segments = lines.get_segments()
    assert len(segments) == 7  # the 8 cycling rows
    np.testing.assert_allclose(segments[0], [[0.1, 1.0], [0.5, 10.0]])
    np.testing.assert_allclose(lines.get_array(), cycle[1:-1])
    (line,) = perm.get_lines()
    # cycle 3's last row is NaN: its last finite row is taken
    np.testing.assert_allclose(line.get_xdata(), [0, 1, 2, 3])
    np.testing.assert_allclose(line.get_ydata(), [0.0, 0.2, 0.4, 0.4])


def test_pavement_figure_breaks_per_pass():
    h = {"pass": np.array([1, 1, 1, 2, 2, 3, 3.0]),
         "n_broken": np.array([5, 6, 8, 9, 12, 12, 13.0]),
         "surface_settlement": 1e-3 * np.array([0, 0.1, 0.2, 0.3, 0.5, 0.6, 0.65])}
    fig = pavement_figure(h)
    assert len(fig.axes) == 2
    bars, settle = fig.axes
    heights = [p.get_height() for p in bars.patches]
    assert heights == [3.0, 4.0, 1.0]  # 8 - 5, 12 - 8, 13 - 12
    (line,) = settle.get_lines()
    np.testing.assert_allclose(line.get_xdata(), [1, 2, 3])
    np.testing.assert_allclose(line.get_ydata(), [0.2, 0.5, 0.65])


FIELD_KEYS = ("stage", "penetration", "tip_force", "shaft_force", "pile_force", "settlement",
              "footing_pressure", "sleeper_disp", "sleeper_force", "cycle", "permanent_deformation",
              "pass", "n_broken", "surface_settlement")


def write_run(path, keys, snapshot=True, protocol="pile"):
    toml = f'[run]\nname = "field"\nprotocol = "{protocol}"\n'
    with RunWriter(path, toml, {"name": "field"}) as w:
        for k in range(6):
            w.append_history({"t": 0.1 * k, **{key: float(k // 2) for key in keys}})
        if snapshot:
            w.write_snapshot(0, 0.0, four_disks())
            w.write_snapshot(10, 0.5, four_disks())
    return path


def test_plot_run_draws_the_figures_of_the_runs_own_study(tmp_path):
    for protocol in ("pile", "footing", "ballast", "pavement"):
        path = write_run(tmp_path / f"{protocol}_run.h5", FIELD_KEYS, protocol=protocol)
        names = [p.name for p in plot_run(path, tmp_path / "figs")]
        assert names == [f"{protocol}_run_{protocol}.png", f"{protocol}_run_snapshot.png",
                         f"{protocol}_run_velocity.png", f"{protocol}_run_size_distribution.png"]
        assert all((tmp_path / "figs" / name).stat().st_size > 1000 for name in names)

    plain = write_run(tmp_path / "plain.h5", ())  # the study's columns missing: no figure
    assert [p.name for p in plot_run(plain, tmp_path)] == ["plain_snapshot.png", "plain_velocity.png"]
    pile = write_run(tmp_path / "pile.h5", FIELD_KEYS[:5], snapshot=False)
    assert [p.name for p in plot_run(pile, tmp_path)] == ["pile_pile.png"]
