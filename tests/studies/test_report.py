"""crushsim analyze on a short real twin pair: every promised file, numbers that match the runs."""

import json
import pytest
from typer.testing import CliRunner

from crushsim.cli import app
from crushsim.output.hdf5 import read_attrs

runner = CliRunner()


@pytest.fixture(scope="module")
def analysed(tiny, tmp_path_factory):
    """crushsim analyze on the session's tiny twins (conftest.py)."""
    folder = tmp_path_factory.mktemp("report") / "an"
    result = runner.invoke(app, ["analyze", str(tiny.crushable), str(tiny.unbreakable), "--out",
                                 str(folder)])
    assert result.exit_code == 0, result.output
    return tiny.crushable, tiny.unbreakable, folder, result.output


def test_every_promised_file_is_written(analysed):
    out, twin, folder, output = analysed
    for stem in ("tiny", "tiny_unbreakable"):
        summary = json.loads((folder / stem / "summary.json").read_text())
        assert (folder / stem / "summary.md").read_text().startswith("# oedometer")
        for name in summary["figures"]:
            assert (folder / stem / name).stat().st_size > 1000, name
        assert {f"{stem}_grading.png", f"{stem}_animation.gif", f"{stem}_snapshot.png",
                f"{stem}_velocity.png"} <= set(summary["figures"])
        if stem == "tiny":
            assert f"{stem}_fractal_dimension.png" in summary["figures"]
        else:  # no disk broke: no empty figure, a reason instead
            assert f"{stem}_fractal_dimension.png" not in summary["figures"]
            assert "no disk broke" in summary["figures_not_made"][f"{stem}_fractal_dimension"]
    for name in ("summary.json", "summary.md", "tiny_twins.png"):
        assert (folder / "twins_tiny" / name).stat().st_size > 100
    assert output.count("wrote ") == len(list(folder.rglob("*.*")))


def test_summary_numbers_match_the_run(analysed):
    out, twin, folder, _ = analysed
    crushable = json.loads((folder / "tiny" / "summary.json").read_text())
    run = read_attrs(out, "run")
    assert crushable["breakage"]["n_broken"] == run["n_broken"] > 0
    assert crushable["twin"] == "crushable"
    assert sum(crushable["breakage"]["broken_by_generation"].values()) == run["n_broken"]
    assert crushable["grading"]["hardin_breakage"] > 0
    assert 0 < crushable["grading"]["b10"] < 1
    assert crushable["study"]["max_top_force"] >= 2.5e4
    assert crushable["study"]["yield"]["stress"] > 0  # crushing gives the curve a yield
    unbreakable = json.loads((folder / "tiny_unbreakable" / "summary.json").read_text())
    assert unbreakable["breakage"]["n_broken"] == 0
    assert unbreakable["grading"]["hardin_breakage"] == 0
    assert unbreakable["study"]["yield"]["stress"] is None  # none: nothing crushed
    pair = json.loads((folder / "twins_tiny" / "summary.json").read_text())
    assert pair["crushable"]["file"] == str(out) and pair["unbreakable"]["file"] == str(twin)
    packing = crushable["packing"]
    assert 0.05 < packing["porosity_whole"] < 0.5
    assert packing["coordination_without_rattlers"] >= packing["coordination"]


def test_analyze_refuses_a_missing_file(tmp_path):
    result = runner.invoke(app, ["analyze", str(tmp_path / "nope.h5")])
    assert result.exit_code == 2
    assert result.output.startswith("error: ") and "Traceback" not in result.output
