"""crushsim sweep: the variants of a base scenario on local processes and on a Dask cluster
give the same table; a rerun skips what is finished; bad sweep files get one clear line."""

from pathlib import Path

import pytest
from typer.testing import CliRunner

from crushsim.cli import app
from crushsim.sweep import SweepError, read_csv, read_sweep, run_sweep

ROOT = Path(__file__).parents[2]
SWEEP = f"""
[sweep]
scenario = "{ROOT / 'scenarios' / 'direct_shear.toml'}"
workers = 2

[set]
"direct_shear.shear_distance" = 0.0005
"settle.ratio" = 0.3

[vary]
"direct_shear.normal_force" = [1.6e4, 2.4e4]
"run.seed" = {{range = [1, 3]}}
"""


def without_timing(rows: list[dict]) -> list[dict]:
    return [{k: v for k, v in r.items() if k != "wall_seconds"} for r in rows]


@pytest.fixture(scope="module")
def local(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sweep")
    (folder / "sweep.toml").write_text(SWEEP)
    result = run_sweep(folder / "sweep.toml", folder / "local", progress=lambda m: None)
    return folder, result


def test_four_variants_run_on_local_processes(local):
    folder, result = local
    assert result["ran"] == 4 and result["skipped"] == 0
    rows = read_csv(result["csv"])
    assert [(r["direct_shear.normal_force"], r["run.seed"]) for r in rows] == [
        ("16000.0", "1"), ("16000.0", "2"), ("24000.0", "1"), ("24000.0", "2")]
    assert all(r["status"] == "completed" for r in rows)
    assert all(0.0 < float(r["peak_friction"]) < 1.0 for r in rows)
    assert len({r["peak_friction"] for r in rows}) == 4  # four different runs
    assert result["figure"].stat().st_size > 10_000


def test_a_local_dask_cluster_gives_the_same_table(local):
    from distributed import LocalCluster

    folder, result = local
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        on_dask = run_sweep(folder / "sweep.toml", folder / "dask",
                            scheduler=cluster.scheduler_address, progress=lambda m: None)
    assert on_dask["ran"] == 4
    assert without_timing(read_csv(on_dask["csv"])) == without_timing(read_csv(result["csv"]))


def test_a_rerun_skips_the_finished_variants(local):
    folder, result = local
    runs = sorted((folder / "local" / "runs").glob("*.h5"))
    before = {p: p.read_bytes() for p in runs}
    again = run_sweep(folder / "sweep.toml", folder / "local", progress=lambda m: None)
    assert again["ran"] == 0 and again["skipped"] == 4
    assert {p: p.read_bytes() for p in runs} == before
    assert read_csv(again["csv"]) == read_csv(result["csv"])


def test_ranges_and_spacings_expand_to_their_values(tmp_path):
    base = ROOT / "scenarios" / "direct_shear.toml"
    (tmp_path / "s.toml").write_text(f"""
[sweep]
scenario = "{base}"
[vary]
disks.mu = {{linspace = [0.3, 0.7, 3]}}
"breakage.sigma_ref" = {{logspace = [1e6, 1e8, 3]}}
""")
    _, variants = read_sweep(tmp_path / "s.toml")
    values = [tuple(v.values.values()) for v in variants]
    assert values == [(mu, s) for mu in (0.3, 0.5, 0.7) for s in (1e6, 1e7, 1e8)]
    assert variants[0].name == "mu=0.3,sigma_ref=1e+06"
    assert "threads = 1" in variants[0].toml  # [sweep] threads, the same wherever it runs


@pytest.mark.parametrize("body, message", [
    ("[vary]\n\"run.seed\" = [1]", "scenario is missing"),
    ("[sweep]\nscenario = \"nowhere.toml\"\n[vary]\n\"run.seed\" = [1]", "nowhere.toml"),
    ("[sweep]\nscenario = \"{base}\"", "[vary] is empty"),
    ("[sweep]\nscenario = \"{base}\"\n[vary]\n\"run.seed\" = []", "at least one value"),
    ("[sweep]\nscenario = \"{base}\"\n[vary]\n\"run.seed\" = {{range = [0.5, 2]}}", "integers"),
    ("[sweep]\nscenario = \"{base}\"\n[vary]\n\"disks.mu\" = {{linspace = [0, 1]}}",
     "start, stop, count"),
    ("[sweep]\nscenario = \"{base}\"\n[vary]\n\"disks.mu\" = 0.3", "give a list"),
    ("[sweep]\nscenario = \"{base}\"\n[vary]\nmu = [0.3]", "table.key"),
    ("[sweep]\nscenario = \"{base}\"\n[vary]\n\"disks.mew\" = [0.3]", "mew"),
    ("[sweep]\nscenario = \"{base}\"\n[vary]\n\"disks.mu\" = [-1.0]", "mu"),
    ("[sweep]\nscenario = \"{base}\"\nworkers = 0\n[vary]\n\"run.seed\" = [1]", "workers"),
    ("[sweep]\nscenario = \"{base}\"\n[set]\n\"run.seed\" = 2\n[vary]\n\"run.seed\" = [1]",
     "both in [set] and [vary]"),
    ("[sweeps]\nscenario = \"{base}\"", "unknown table"),
    ("[sweep\n", "not a TOML file"),
])
def test_a_bad_sweep_file_gets_one_line_naming_the_problem(tmp_path, body, message):
    path = tmp_path / "bad.toml"
    path.write_text(body.format(base=ROOT / "scenarios" / "direct_shear.toml"))
    with pytest.raises(SweepError) as info:
        read_sweep(path)
    assert message in str(info.value)
    result = CliRunner().invoke(app, ["sweep", str(path), "--out", str(tmp_path / "out")])
    assert result.exit_code == 2 and message in result.output
    assert "Traceback" not in result.output


def test_a_variant_that_cannot_be_built_fails_alone(tmp_path):
    (tmp_path / "s.toml").write_text(f"""
[sweep]
scenario = "{ROOT / 'scenarios' / 'direct_shear.toml'}"
[set]
"direct_shear.shear_distance" = 0.0005
"settle.ratio" = 0.3
[vary]
"settle.max_steps" = [2000000, 100]
""")
    result = run_sweep(tmp_path / "s.toml", tmp_path / "out", workers=2, progress=lambda m: None)
    rows = read_csv(result["csv"])
    assert rows[0]["status"] == "completed"
    assert rows[1]["status"].startswith("failed:") and "did not settle" in rows[1]["status"]


def test_a_variant_the_scenario_checks_refuse_stops_the_sweep_before_any_run(tmp_path):
    (tmp_path / "s.toml").write_text(f"""
[sweep]
scenario = "{ROOT / 'scenarios' / 'direct_shear.toml'}"
[vary]
"disks.count" = [48, 4000]
""")
    with pytest.raises(SweepError, match="cannot fit"):
        run_sweep(tmp_path / "s.toml", tmp_path / "out", progress=lambda m: None)
    assert not (tmp_path / "out").exists()
