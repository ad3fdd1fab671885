"""make all and crushsim report: the batch targets, and the eight-study document built from a
results folder of short runs (recorded the way make all records them)."""

import json
import re
import subprocess
from pathlib import Path

import pytest
from typer.testing import CliRunner

from crushsim.analysis import source_study
from crushsim.analysis.document import titles
from crushsim.cli import app
from crushsim.output.hdf5 import read_attrs

ROOT = Path(__file__).parents[2]
runner = CliRunner()


def test_make_all_has_both_twins_of_every_scenario_as_separate_targets(tmp_path):
    plan = subprocess.run(["make", "-n", "all", f"RESULTS={tmp_path}", "STAMP="], cwd=ROOT,
                          capture_output=True, text=True, check=True).stdout
    for scenario in sorted((ROOT / "scenarios").glob("*.toml")):
        name = scenario.stem
        assert re.search(rf"run scenarios/{name}\.toml --sample \S+ --output "
                         rf"{tmp_path}/{name}\.h5", plan), name
        assert re.search(rf"run scenarios/{name}\.toml --unbreakable --sample \S+ --output "
                         rf"{tmp_path}/{name}_unbreakable\.h5", plan), name
    sample_of = re.search(r"run scenarios/ring_shear_150kN\.toml --sample (\S+)", plan).group(1)
    assert sample_of == f"{tmp_path}/ring_shear_sample.h5"  # its file says to start from it
    assert "--resume; s=$?; if [ $s -eq 2 ]" in plan  # an interrupted run goes on
    # every sample first, the longest (footing, pile) first; then the twins, the longest first
    samples, twins = plan.split("twins\n", 1)
    assert samples.count("crushsim sample") == len(list((ROOT / "scenarios").glob("*.toml"))) - 1
    assert "crushsim run" not in samples
    assert re.findall(r"sample scenarios/(\w+)\.toml", samples)[:2] == ["footing", "pile"]
    runs = re.findall(r"^\S* ?\S*crushsim run scenarios/(\w+)\.toml (--unbreakable )?", twins,
                      re.MULTILINE)
    # the twins the Makefile's LONGEST names (by measured run time) start first, in its order
    longest = re.search(r"^LONGEST := ((?:.*\\\n)*.*)$", (ROOT / "Makefile").read_text(),
                        re.MULTILINE).group(1).replace("\\\n", " ").split()
    started = [f"{name}.{'unbreakable' if unbreakable else 'crushable'}"
               for name, unbreakable in runs]
    assert longest[:4] == ["pile.crushable", "ring_shear_150kN.crushable", "ring_shear.crushable",
                           "footing.crushable"]
    assert started[: len(longest)] == longest
    assert len(started) == 2 * len(list((ROOT / "scenarios").glob("*.toml")))


@pytest.mark.parametrize("status, stamped", [(3, True), (1, False)])
def test_make_all_goes_on_past_an_unstable_run_and_stops_at_a_bug(tmp_path, status, stamped):
    """A run that went unstable (exit status 3) is over, its file says why: the batch stamps it
    and goes on. A crushsim bug (1) stops it. (The commands are a stand-in that records samples
    as empty files and ends every run with ``status``.)"""
    stub = tmp_path / "crushsim"
    stub.write_text("#!/bin/sh\n"
                    'if [ "$1" = sample ]; then while [ "$1" != --output ]; do shift; done; '
                    f'touch "$2"; exit 0; fi\nexit {status}\n')
    stub.chmod(0o755)
    results = tmp_path / "all"
    done = subprocess.run(["make", "-s", "all", f"RESULTS={results}", "STAMP=",
                           f"CRUSHSIM={stub}"], cwd=ROOT, capture_output=True, text=True)
    if stamped:
        assert done.returncode == 0, done.stderr
        stamps = list((results / ".done").glob("*"))
        assert len(stamps) == 2 * len(list((ROOT / "scenarios").glob("*.toml")))
        assert "went unstable" in done.stdout
    else:
        assert done.returncode != 0
        assert not (results / ".done").exists()


def short(name: str, tmp: Path) -> Path:
    text = (ROOT / "scenarios" / f"{name}.toml").read_text()
    if name == "oedometer":
        text = text.replace("count = 120", "count = 40").replace("width = 0.05", "width = 0.03")
        text = text.replace("stop_force = 5e4", "stop_force = 2.5e4")
        text = text.replace("snapshot_every = 20000", "snapshot_every = 4000")
        text += "\n[settle]\nratio = 1e-2\n"
    else:
        text = text.replace("shear_distance = 0.005", "shear_distance = 0.0005")
        text += "\n[settle]\nratio = 0.3\n"
    path = tmp / f"{name}.toml"
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    """Two short studies run as make all runs them (sample, then each twin on its own), an
    interrupted run, and an ensemble of one of them, in one folder; then the report."""
    tmp = tmp_path_factory.mktemp("document")
    scenarios, folder = tmp / "scenarios", tmp / "all"
    scenarios.mkdir()
    for name in ("oedometer", "direct_shear"):
        scenario = short(name, scenarios)
        sample = folder / f"{name}_sample.h5"
        for args in (["sample", str(scenario), "-o", str(sample)],
                     ["run", str(scenario), "--sample", str(sample), "-o", str(folder / f"{name}.h5"),
                      "--no-plots"],
                     ["run", str(scenario), "--unbreakable", "--sample", str(sample), "-o",
                      str(folder / f"{name}_unbreakable.h5"), "--no-plots"]):
            result = runner.invoke(app, [*args, "--quiet"])
            assert result.exit_code == 0, result.output
    stopped = runner.invoke(app, ["run", str(scenarios / "oedometer.toml"), "-o",
                                  str(folder / "stopped.h5"), "--max-steps", "1000", "--quiet"])
    assert stopped.exit_code == 0
    with __import__("h5py").File(folder / "stopped.h5", "r+") as f:  # as if it was interrupted
        f["run"].attrs["status"] = "interrupted"
    ensemble = runner.invoke(app, ["ensemble", str(scenarios / "oedometer.toml"), "--samples",
                                   "2", "--out", str(folder / "ensembles" / "oedometer")])
    assert ensemble.exit_code == 0, ensemble.output
    result = runner.invoke(app, ["report", str(folder), "--scenarios", str(scenarios)])
    assert result.exit_code == 0, result.output
    return folder, result.output


def test_the_report_has_every_study_and_says_which_were_not_run(results):
    folder, output = results
    assert f"wrote {folder / 'report.md'}" in output and f"wrote {folder / 'report.html'}" in output
    md = (folder / "report.md").read_text()
    run = {"oedometer", "direct_shear"}  # the fixture ran two studies
    not_run = [line for line in md.splitlines() if line.startswith("Not run in this folder: ")]
    assert len(not_run) == 1  # the others in one line
    for protocol, title in titles().items():
        assert (f"## {title}" in md) == (protocol in run)
        assert (title in not_run[0]) == (protocol not in run)
    assert "Left out: stopped.h5: interrupted." in md
    assert "[scenario file](scenarios/oedometer.toml)" in md  # copied beside the report
    assert (folder / "scenarios" / "oedometer.toml").is_file()


def test_the_twins_numbers_are_those_of_their_runs(results):
    folder, _ = results
    md = (folder / "report.md").read_text()
    for name in ("oedometer", "direct_shear"):
        crushable, unbreakable = (read_attrs(folder / f"{name}{s}.h5", "run")
                                  for s in ("", "_unbreakable"))
        assert crushable["sample_sha256"] == unbreakable["sample_sha256"]
        part = md[md.index(f"### {name}"):]
        breaks = re.search(r"\| breaks \| (\d+) \| (\d+) \|", part)
        assert int(breaks.group(1)) == crushable["n_broken"]
        assert int(breaks.group(2)) == unbreakable["n_broken"] == 0
        assert f"SHA-256 {crushable['sample_sha256'][:12]}" in part
    summary = json.loads((folder / "analysis" / "direct_shear" / "summary.json").read_text())
    peak = re.search(r"\| peak tau / sigma \| (\S+) \|", md).group(1)
    assert float(peak) == pytest.approx(summary["study"]["friction"]["peak"], rel=1e-3)


def test_every_figure_the_report_shows_exists_in_markdown_and_html(results):
    folder, _ = results
    md = (folder / "report.md").read_text()
    page = (folder / "report.html").read_text()
    images = re.findall(r"!\[[^]]*\]\(([^)]+)\)", md)
    assert len(images) >= 8 and any("_twins.png" in i for i in images)
    for src in images:
        assert (folder / src).stat().st_size > 1000, src
        assert f"src='{src}'" in page
    # the run list, two parts' twins, the ensemble, and one source table per study run that the
    # source study has findings of
    held = {f.protocol for f in source_study.FINDINGS} & {"oedometer", "direct_shear"}
    assert page.count("<table>") == len(re.findall(r"^\|---", md, re.M)) == 4 + len(held)
    assert any(i.endswith("ensembles/oedometer/ensemble_curve.png") for i in images)


def test_an_ensemble_is_shown_where_there_is_one_and_single_runs_say_so(results):
    folder, _ = results
    md = (folder / "report.md").read_text()
    oedometer = md[md.index("### oedometer"):md.index("### direct_shear")
                   if md.index("### direct_shear") > md.index("### oedometer") else None]
    shear = md[md.index("### direct_shear"):]
    assert "| crushable (one sample) | unbreakable (one sample) |" in oedometer
    assert "Ensemble: 2 of 2 samples completed" in oedometer and "| n_broken |" in oedometer
    assert "No ensemble of this scenario" in shear.split("\n## ")[0]


def test_every_study_is_held_against_the_source_study(results):
    folder, _ = results
    md = (folder / "report.md").read_text()
    assert md.count("### Against the source study") == 2  # the studies run
    oedometer = md[md.index("## Oedometer"):md.index("## Direct shear")]
    assert "| oedometer: final fractal dimension about 1.0 |" in oedometer
    assert "| ensemble of 2 |" in oedometer
    shear = md[md.index("## Direct shear"):]
    assert "| one sample |" in shear and "| nothing in the folder | not run |" in shear
    assert "## Driven pile" not in md  # not run: named in the one line
