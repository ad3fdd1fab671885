"""No figure of ``crushsim analyze`` is empty: a small run of every study, both twins, analysed
once per session, and every PNG it writes has something drawn in each of its axes (read back
with matplotlib's imread; the axes' places in the image are the PNG's "crushsim axes" text).
A twin where no disk broke says so: in words in the axes, or the figure is not made and
summary.json says why. ``--format`` and ``--dpi`` on analyze and on the figures of a run.

The lab studies run in the fast tier; the field studies (a bed to build first) in the slow one.
"""

import json
from pathlib import Path

import numpy as np
import pytest
from helpers import SCENARIOS
from matplotlib.image import imread
from typer.testing import CliRunner

from crushsim.cli import app
from crushsim.output import style
from crushsim.output.plots import plot_run

runner = CliRunner()

#: the settle of every small run: rough, its stages after it are what is drawn
ROUGH = ["settle.ratio=0.3", "settle.max_steps=200000", "output.history_every=50",
         "output.snapshot_every=1000"]
#: scenario file -> (its settings, the twins' --max-steps)
LAB = {
    "direct_shear": (["disks.count=30"], 3000),
    "ring_shear": (["disks.count=60", "box.width=0.05"], 3000),
    "simple_shear": (["disks.count=50"], 3000),
    "biaxial_isotropic": (["disks.count=40", "box.height=0.05"], 3000),
    "biaxial_100kPa": (["disks.count=40", "box.height=0.05"], 3000),
}
FIELD = {
    "pile": (["disks.count=300", "box.width=0.15", "box.height=0.15", "pile.penetration=0.03",
              'pile.speed="4e-6 m/step"'], 3000),
    "footing": (["disks.count=300", "box.width=0.3", "box.height=0.1",
                 "footing.settlement=0.004", "footing.width=0.06", "footing.embedment=0.01",
                 'footing.speed="2e-6 m/step"'], 3000),
    "ballast": (["disks.count=200", "ballast.cycles=2", "ballast.bed=0.17",
                 "ballast.cycle_force=1e4", "breakage.min_radius_over_radius=0.6",
                 'ballast.compact_speed="1e-6 m/step"', 'ballast.seat_speed="1e-6 m/step"'],
                3000),
    "pavement": (["disks.count=250", "pavement.passes=1", "pavement.asphalt_rows=3",
                  "pavement.wheel_margin=0.1", "breakage.min_radius_over_radius=0.6",
                  'pavement.wheel_speed="4e-5 m/step"'], 3000),
}
#: a pixel is background when it is a grey this light or lighter (white, the grid, its edges)
BACKGROUND = 0.75
#: an axes shows something when more of its pixels than this are not background
INK_PIXELS = 20


def twins(folder: Path, studies: dict) -> list[Path]:
    """``run --twins`` of each shrunk scenario into ``folder``: the twins' run files."""
    runs = []
    for name, (settings, steps) in studies.items():
        out = folder / f"{name}.h5"
        sets = [a for s in [*ROUGH, *settings] for a in ("--set", s)]
        result = runner.invoke(app, ["run", str(SCENARIOS / f"{name}.toml"), "-o", str(out),
                                     "--twins", "--quiet", "--no-plots", "--max-steps",
                                     str(steps), *sets])
        assert result.exit_code == 0, f"{name}: {result.output}"
        runs += [out, out.with_name(f"{name}_unbreakable.h5")]
    return runs


def analysed(folder: Path, runs: list[Path]) -> Path:
    out = folder / "analysis"
    result = runner.invoke(app, ["analyze", *map(str, runs), "-o", str(out), "--quiet"])
    assert result.exit_code == 0, result.output
    return out


@pytest.fixture(scope="session")
def lab(tmp_path_factory, tiny) -> Path:
    """analyze of the lab studies' twins (the oedometer: the session's tiny twins)."""
    folder = tmp_path_factory.mktemp("figures_lab")
    return analysed(folder, [tiny.crushable, tiny.unbreakable, *twins(folder, LAB)])


def ink(image: np.ndarray, box: list[float]) -> int:
    """The pixels inside an axes box (fractions from the top left; its spines and inward ticks
    left out) that are not background."""
    height, width = image.shape[:2]
    margin = 14  # px: the spines and the ticks drawn inwards at 200 dpi
    left, top, right, bottom = (round(v * n) for v, n in zip(box, (width, height) * 2))
    inner = image[top + margin:bottom - margin, left + margin:right - margin, :3]
    if inner.size == 0:
        return 0
    grey = np.ptp(inner, axis=2) < 0.04
    light = inner.min(axis=2) >= BACKGROUND
    return int(np.count_nonzero(~(grey & light)))


def empty_axes(png: Path) -> list[int]:
    """The indices of the axes of ``png`` with nothing drawn in them (a colour bar, narrower
    than the margins ``ink`` leaves out, is its own ink and not looked at)."""
    boxes = style.axes_boxes(png)
    assert boxes, f"{png.name} records no axes"
    image = imread(png)
    width = image.shape[1]
    return [k for k, box in enumerate(boxes)
            if (box[2] - box[0]) * width > 60 and ink(image, box) <= INK_PIXELS]


def check_folder(out: Path, runs: list[Path]) -> None:
    pngs = sorted(out.rglob("*.png"))
    for run in runs:  # every run has its folder, its figures, and says which it left out
        summary = json.loads((out / run.stem / "summary.json").read_text())
        names = set(summary["figures"])
        assert {f"{run.stem}_snapshot.png", f"{run.stem}_grading.png",
                f"{run.stem}_energy.png"} <= names, run.stem
        broke = summary["breakage"]["n_broken"] > 0
        for figure in ("break_map", "fractal_dimension"):
            made = f"{run.stem}_{figure}.png" in names
            why = summary["figures_not_made"].get(f"{run.stem}_{figure}", "")
            assert made or why, (run.stem, figure)
            if broke and figure == "break_map":
                assert made, (run.stem, why)
            if run.stem.endswith("_unbreakable"):
                assert not made and "unbreakable" in why, (run.stem, figure)
    empty = {png.name: empty_axes(png) for png in pngs}
    assert not {name: axes for name, axes in empty.items() if axes}
    assert len(pngs) >= 6 * len(runs)


def test_the_ink_check_finds_empty_axes(tmp_path):
    """The check can fail: axes with their grid and ticks but no data are found empty, and a
    sentence in them (what a twin without breaks says) counts as something drawn."""
    @style.styled
    def two(note: bool):
        fig = style.figure(style.PAGE, 3.0)
        a, b = fig.subplots(1, 2)
        a.plot([0, 1], [0, 1])
        style.grid(b)
        b.set_xlabel("x [mm]")
        if note:
            style.note(b, "no disk broke")
        return fig

    assert empty_axes(style.save(two(False), tmp_path / "empty.png")) == [1]
    assert empty_axes(style.save(two(True), tmp_path / "note.png")) == []


def test_every_figure_of_every_lab_study_shows_something(lab, tiny):
    runs = [tiny.crushable, tiny.unbreakable,
            *[lab.parent / f"{n}{t}.h5" for n in LAB for t in ("", "_unbreakable")]]
    check_folder(lab, runs)
    # the oedometer's twins: e against log stress with the yield, both twins on one plot
    assert (lab / "tiny" / "tiny_compression.png").is_file()
    assert (lab / "twins_tiny" / "tiny_twins_compression.png").is_file()
    assert (lab / "biaxial_isotropic" / "biaxial_isotropic_biaxial.png").is_file()


def test_a_twin_without_breaks_says_so(lab):
    summary = json.loads((lab / "tiny_unbreakable" / "summary.json").read_text())
    assert summary["breakage"]["n_broken"] == 0
    assert "tiny_unbreakable_break_map.png" not in summary["figures"]
    assert "unbreakable" in summary["figures_not_made"]["tiny_unbreakable_break_map"]
    md = (lab / "tiny_unbreakable" / "summary.md").read_text()
    assert "tiny_unbreakable_break_map: not made, an unbreakable run" in md


@pytest.mark.parametrize("fmt", ["pdf", "svg"])
def test_format_and_dpi_of_analyze(tiny, tmp_path, fmt):
    result = runner.invoke(app, ["analyze", str(tiny.unbreakable), "-o", str(tmp_path),
                                 "--format", fmt, "--dpi", "72", "--quiet"])
    assert result.exit_code == 0, result.output
    figures = [p for p in (tmp_path / "tiny_unbreakable").iterdir()
               if p.suffix not in (".json", ".md")]
    assert {p.suffix for p in figures} == {f".{fmt}", ".gif"}
    assert all(style.written_by(p) for p in figures if p.suffix == f".{fmt}")
    summary = json.loads((tmp_path / "tiny_unbreakable" / "summary.json").read_text())
    assert "tiny_unbreakable_snapshot." + fmt in summary["figures"]


def test_dpi_sets_the_size_of_a_png(tiny, tmp_path):
    sizes = {}
    for dpi in (50, 100):
        with style.output("png", dpi):
            (path,) = [p for p in plot_run(tiny.unbreakable, tmp_path / str(dpi))
                       if p.name.endswith("_snapshot.png")]
        sizes[dpi] = imread(path).shape[:2]
    assert sizes[100][0] == pytest.approx(2 * sizes[50][0], abs=2)
    assert sizes[100][1] == pytest.approx(2 * sizes[50][1], abs=2)


def test_run_takes_format_and_dpi():
    for command in ("run", "analyze"):
        text = runner.invoke(app, [command, "--help"]).output
        assert "--format" in text and "png|pdf|svg" in text and "--dpi" in text
    with pytest.raises(ValueError, match="png, pdf, svg"), style.output("jpeg"):
        pass


@pytest.mark.slow
def test_every_figure_of_every_field_study_shows_something(tmp_path_factory):
    folder = tmp_path_factory.mktemp("figures_field")
    runs = twins(folder, FIELD)
    check_folder(analysed(folder, runs), runs)


def test_analyzes_figures_of_a_twin_that_stopped_early_say_so(tiny, tmp_path, monkeypatch):
    """Every figure ``analyze`` draws of a run that did not reach its end carries the line
    ``plot_run``'s carry (a step limit here), and the twins' figures name the twin."""
    import shutil

    import h5py

    from crushsim.analysis import report

    early = tmp_path / "tiny.h5"
    shutil.copy(tiny.crushable, early)
    shutil.copy(tiny.unbreakable, tmp_path / "tiny_unbreakable.h5")
    with h5py.File(early, "r+") as f:
        f["run"].attrs["status"] = "step limit reached"
        last = int(f["history/step"][-1])
    texts = {}

    def keep(fig, path):
        texts[path.name] = [t.get_text() for t in fig.texts]
        return path

    notes = {}

    def animate(frames, name, path, note=""):
        notes[path.name] = note
        return path

    monkeypatch.setattr(report, "_save_figure", keep)
    monkeypatch.setattr("crushsim.output.plots.save_figure", keep)
    monkeypatch.setattr(report, "write_animation", animate)
    report.analyze([early, tmp_path / "tiny_unbreakable.h5"], tmp_path / "out")
    label = f"step limit reached at step {last:,}: a partial run"
    assert notes == {"tiny_animation.gif": label, "tiny_unbreakable_animation.gif": ""}
    ours = {n for n in texts if n.startswith("tiny_") and not n.startswith("tiny_unbreakable")}
    assert {"tiny_grading.png", "tiny_energy.png", "tiny_twins.png"} <= ours
    for name in ours - {"tiny_twins.png", "tiny_twins_compression.png"}:
        assert label in texts[name], name
    for name in ("tiny_twins.png", "tiny_twins_compression.png"):
        assert f"crushable twin: {label}" in texts[name], name
    whole = [n for n in texts if n.startswith("tiny_unbreakable")]
    assert whole and not any("partial" in t for n in whole for t in texts[n])


def test_every_frame_of_a_partial_runs_animation_carries_the_line(tiny, tmp_path):
    """The animation's frames have a fixed size, so the line goes above the title in them
    (red, as on the figures), on every frame; a whole run's frames have none."""
    from PIL import Image

    from crushsim.output.hdf5 import read_snapshot
    from crushsim.output.report_figures import write_animation

    snaps = [read_snapshot(tiny.crushable, k) for k in (0, -1)]
    label = "step limit reached at step 10: a partial run"
    paths = (write_animation(iter(snaps), "tiny", tmp_path / "whole.gif"),
             write_animation(iter(snaps), "tiny", tmp_path / "partial.gif", note=label))
    for path, marked in zip(paths, (False, True)):
        gif = Image.open(path)
        assert gif.n_frames == 2
        for k in range(gif.n_frames):
            gif.seek(k)
            top = np.asarray(gif.convert("RGB"))[: gif.height // 12].astype(int)
            red = (top[..., 0] > 140) & (top[..., 1] < 80) & (top[..., 2] < 90)
            assert (red.sum() > 50) == marked, (path.name, k, red.sum())
