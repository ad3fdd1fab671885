"""crushsim ensemble: local processes and a local Dask cluster give the same table; a second
call with more samples runs only the new members; the files it promises."""

import dataclasses
import json

import pytest
from typer.testing import CliRunner

from crushsim.cli import app
from crushsim.ensemble import EnsembleError, run_ensemble
from crushsim.scenario import loads, with_settings
from helpers import tiny_text

SAMPLES = 3


def without_timing(members: list[dict]) -> list[dict]:
    return [{k: ({kk: vv for kk, vv in v.items() if kk != "wall_seconds"}
                 if isinstance(v, dict) else v) for k, v in m.items()
             if k not in ("skipped", "sample_seconds")} for m in members]


@pytest.fixture(scope="module")
def local(tmp_path_factory):
    folder = tmp_path_factory.mktemp("ensemble")
    sc = loads(tiny_text())
    first = run_ensemble(sc, 2, folder / "local", workers=2, progress=lambda m: None)
    more = run_ensemble(sc, SAMPLES, folder / "local", workers=2, progress=lambda m: None)
    return sc, folder, first, more


def test_a_larger_ensemble_runs_only_the_new_members(local):
    sc, folder, first, more = local
    assert (first["ran"], first["skipped"]) == (2, 0)
    assert (more["ran"], more["skipped"]) == (1, 2)
    assert [m["seed"] for m in more["members"]] == [sc.run.seed + k for k in range(SAMPLES)]
    assert without_timing(more["members"][:2]) == without_timing(first["members"])
    # the samples' recording times carry over from the first call, which recorded them
    assert [m["sample_seconds"] for m in more["members"][:2]] == [
        m["sample_seconds"] for m in first["members"]]
    assert all(m["sample_seconds"] > 0 for m in more["members"])
    stats = json.loads(more["json"].read_text())["statistics"]
    assert stats["completed_members"] == SAMPLES
    broken = stats["figures"]["n_broken"]
    assert broken["unbreakable"]["mean"] == 0 and broken["crushable"]["mean"] > 0
    assert broken["crushable"]["n"] == SAMPLES and broken["effect"]["n"] == SAMPLES
    assert not broken["effect"]["resolved"]  # three pairs cannot reach p < 0.05 (p >= 1/4)
    for figure in more["figures"]:
        assert figure.stat().st_size > 10_000
    assert "| n_broken |" in more["markdown"].read_text()


def test_a_local_dask_cluster_gives_the_same_table(local):
    from distributed import LocalCluster

    sc, folder, _, more = local
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        on_dask = run_ensemble(sc, SAMPLES, folder / "dask", scheduler=cluster.scheduler_address,
                               progress=lambda m: None)
    assert on_dask["ran"] == SAMPLES
    assert without_timing(on_dask["members"]) == without_timing(more["members"])


def test_an_ensemble_needs_twins_and_two_samples(tmp_path, tiny):
    sc = loads(tiny_text())
    with pytest.raises(EnsembleError, match="at least 2"):
        run_ensemble(sc, 1, tmp_path)
    with pytest.raises(EnsembleError, match=r"needs a \[breakage\] table"):
        run_ensemble(dataclasses.replace(sc, breakage=None), 4, tmp_path)
    result = CliRunner().invoke(app, ["ensemble", str(tiny.scenario), "--samples", "1",
                                      "--out", str(tmp_path)])
    assert result.exit_code == 2 and "Traceback" not in result.output


def test_the_statistics_are_calibrated_on_synthetic_ensembles():
    """The rates docs/ensembles.md quotes (docs/scripts/statistics_calibration.py), on fewer
    trials: the interval covers the mean nearly 95 % of the time (a little less for 8 samples,
    as a bootstrap does), and the exact sign-flip test keeps false 'resolved' near 5 %."""
    import importlib.util

    from helpers import ROOT

    spec = importlib.util.spec_from_file_location(
        "calibration", ROOT / "docs" / "scripts" / "statistics_calibration.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    for n, lowest in ((8, 0.82), (30, 0.90)):
        coverage, false = module.calibration(n, 300)
        assert lowest <= coverage <= 0.99, (n, coverage)
        assert false <= 0.08, (n, false)


def test_a_sample_that_cannot_be_prepared_is_left_out_not_the_end(tmp_path):
    sc = with_settings(loads(tiny_text()), ["settle.max_steps=2000"])  # it cannot settle so fast
    result = run_ensemble(sc, 2, tmp_path, workers=1, progress=lambda m: None)
    assert result["statistics"]["completed_members"] == 0
    for member in result["members"]:
        assert member["crushable"]["status"].startswith("failed: its sample: ")
    text = result["markdown"].read_text()
    assert "0 of 2 members completed" in text and "Left out" in text and "did not settle" in text
    assert not list(tmp_path.glob("runs/*.h5*"))  # no sample, whole or in part


def test_a_sample_of_another_scenario_is_not_reused(local):
    sc, folder, _, more = local
    changed = with_settings(sc, ["oedometer.stop_force=2e4"])
    again = run_ensemble(changed, 1 + 1, folder / "local", workers=1, progress=lambda m: None)
    for member in again["members"]:
        assert "recorded from another scenario" in member["crushable"]["status"]
