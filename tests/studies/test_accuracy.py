"""crushsim study: the ladder of controls, its reference, its table and figure."""

import dataclasses
import json
from pathlib import Path

from crushsim.accuracy import REFERENCE_SAFETY, SAFETIES, SPEED_FACTORS, run_study, variants
from crushsim.scenario import load, loads, table_names, table_of, with_settings

ROOT = Path(__file__).parents[2]


def differences(a, b) -> set[str]:
    """Names 'table.key' where two scenarios differ."""
    out = set()
    for name in table_names(a):
        ta, tb = table_of(a, name), table_of(b, name)
        if ta != tb:
            out |= {f"{name}.{k.name}" for k in dataclasses.fields(ta)
                    if getattr(ta, k.name) != getattr(tb, k.name)}
    return out


def test_the_reference_is_the_finest_and_each_rung_changes_one_control():
    sc = load(ROOT / "scenarios" / "oedometer.toml")
    ladder = variants(sc)
    ref = ladder[0]
    assert ref.control == "reference"
    assert ref.scenario.numerics.safety == REFERENCE_SAFETY == min(
        v.scenario.numerics.safety for v in ladder)
    speed = lambda v: v.scenario.oedometer.wall_speed.value  # noqa: E731
    assert speed(ref) == sc.oedometer.wall_speed.value == min(speed(v) for v in ladder)
    assert not ref.scenario.breakage.mass_scaling
    assert ref.scenario.breakage.min_radius_over_radius == sc.breakage.min_radius_over_radius
    expect = {"noise floor": {"numerics.safety"}, "safety": {"numerics.safety"},
              "speed": {"oedometer.wall_speed"}, "mass scaling": {"breakage.mass_scaling"},
              "comminution": {"breakage.min_radius_over_radius"}}
    for v in ladder[1:]:
        assert differences(ref.scenario, v.scenario) == expect[v.control], v
    assert [v.setting for v in ladder if v.control == "safety"] == [f"{s:g}" for s in SAFETIES]
    assert [v.setting for v in ladder if v.control == "speed"] == [f"x{f:g}" for f in SPEED_FACTORS]


def test_study_writes_its_table_and_figure(tmp_path):
    text = (ROOT / "scenarios" / "oedometer.toml").read_text()
    text = text.replace("count = 120", "count = 30").replace("width = 0.05", "width = 0.03")
    text = text.replace("stop_force = 5e4", "stop_force = 3e3")
    # weak enough to crush by 3 kN (23 breaks): the headlines (first break, yield) exist
    sc = with_settings(loads(text + "\n[settle]\nratio = 1e-2\n"), ["breakage.sigma_ref=3e5"])
    result = run_study(sc, tmp_path)
    rows = result["rows"]
    assert rows[0]["control"] == "reference" and rows[0]["max_error"] == 0.0
    assert len(rows) == len(variants(sc))
    for row in rows:
        assert row["status"] in ("completed", "unstable")
        assert row["wall_seconds"] > 0
        if row["status"] == "completed":
            assert set(row["errors"]) == set(rows[0]["headlines"])
    table = (tmp_path / "study.md").read_text()
    assert table.count("\n| ") == len(rows) + 1  # header and one line a run
    assert json.loads((tmp_path / "study.json").read_text())[0]["control"] == "reference"
    assert (tmp_path / "study.png").stat().st_size > 10_000


def test_the_study_on_several_samples_pairs_every_rung_with_the_reference(tmp_path):
    from crushsim.accuracy import run_study_ensemble

    text = (ROOT / "scenarios" / "oedometer.toml").read_text()
    text = text.replace("count = 120", "count = 30").replace("width = 0.05", "width = 0.03")
    sc = loads(text.replace("stop_force = 5e4", "stop_force = 3e3") + "\n[settle]\nratio = 1e-2\n")
    first = run_study_ensemble(sc, tmp_path, 2, workers=2)
    ladder = variants(sc)
    assert first["ran"] == 2 * len(ladder) and first["skipped"] == 0
    rows = first["rows"]
    assert [r["control"] for r in rows] == [v.control for v in ladder]
    reference = rows[0]
    assert reference["completed"] == 2 and reference["resolved"] == []
    for row in rows[1:]:
        assert set(row["bias"]) == set(reference["bias"]) != set()
        for bias in row["bias"].values():
            assert bias["n"] <= row["completed"] and not bias["resolved"]  # 2 pairs: p >= 1/2
    assert "no bias can be resolved" in first["knees"]["all"]
    more = run_study_ensemble(sc, tmp_path, 3, workers=2)
    assert (more["ran"], more["skipped"]) == (len(ladder), 2 * len(ladder))
    table = (tmp_path / "study.md").read_text()
    assert table.count("\n| ") == len(ladder) + 1 and "3 samples" in table
    saved = json.loads((tmp_path / "study.json").read_text())
    assert saved["seeds"] == [sc.run.seed, sc.run.seed + 1, sc.run.seed + 2]
    assert (tmp_path / "study.png").stat().st_size > 10_000
