"""crushsim analyze on a short real twin pair: every promised file, numbers that match the runs."""

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from crushsim.cli import app
from crushsim.output.hdf5 import read_attrs

ROOT = Path(__file__).parent.parent
runner = CliRunner()


@pytest.fixture(scope="module")
def analysed(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("report")
    text = (ROOT / "scenarios" / "oedometer.toml").read_text()
    text = text.replace("count = 120", "count = 40").replace("width = 0.05", "width = 0.03")
    text = text.replace("stop_force = 5e4", "stop_force = 2.5e4")
    text = text.replace("snapshot_every = 20000", "snapshot_every = 4000")
    scenario = tmp / "oedo.toml"
    scenario.write_text(text + "\n[settle]\nratio = 1e-2\n")
    out = tmp / "oedo.h5"
    result = runner.invoke(app, ["run", str(scenario), "-o", str(out), "--twins", "--no-plots"])
    assert result.exit_code == 0, result.output
    twin = tmp / "oedo_unbreakable.h5"
    result = runner.invoke(app, ["analyze", str(out), str(twin), "--out", str(tmp / "an")])
    assert result.exit_code == 0, result.output
    return out, twin, tmp / "an", result.output


def test_every_promised_file_is_written(analysed):
    out, twin, folder, output = analysed
    for stem in ("oedo", "oedo_unbreakable"):
        summary = json.loads((folder / stem / "summary.json").read_text())
        assert (folder / stem / "summary.md").read_text().startswith("# oedometer")
        for name in summary["figures"]:
            assert (folder / stem / name).stat().st_size > 1000, name
        assert {f"{stem}_grading.png", f"{stem}_fractal_dimension.png", f"{stem}_animation.gif",
                f"{stem}_snapshot.png", f"{stem}_velocity.png"} <= set(summary["figures"])
    for name in ("summary.json", "summary.md", "oedo_twins.png"):
        assert (folder / "twins_oedo" / name).stat().st_size > 100
    assert output.count("wrote ") == len(list(folder.rglob("*.*")))


def test_summary_numbers_match_the_run(analysed):
    out, twin, folder, _ = analysed
    crushable = json.loads((folder / "oedo" / "summary.json").read_text())
    run = read_attrs(out, "run")
    assert crushable["breakage"]["n_broken"] == run["n_broken"] > 0
    assert crushable["twin"] == "crushable"
    assert sum(crushable["breakage"]["broken_by_generation"].values()) == run["n_broken"]
    assert crushable["grading"]["hardin_breakage"] > 0
    assert 0 < crushable["grading"]["b10"] < 1
    assert crushable["study"]["max_top_force"] >= 2.5e4
    unbreakable = json.loads((folder / "oedo_unbreakable" / "summary.json").read_text())
    assert unbreakable["breakage"]["n_broken"] == 0
    assert unbreakable["grading"]["hardin_breakage"] == 0
    pair = json.loads((folder / "twins_oedo" / "summary.json").read_text())
    assert pair["crushable"]["file"] == str(out) and pair["unbreakable"]["file"] == str(twin)
    packing = crushable["packing"]
    assert 0.05 < packing["porosity_whole"] < 0.5
    assert packing["coordination_without_rattlers"] >= packing["coordination"]


def test_analyze_refuses_a_missing_file(tmp_path):
    result = runner.invoke(app, ["analyze", str(tmp_path / "nope.h5")])
    assert result.exit_code == 2
    assert result.output.startswith("error: ") and "Traceback" not in result.output
