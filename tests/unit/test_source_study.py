"""Against the source study: the verdict rule, the comparison of a folder's ensembles and single
runs with the findings, and the figures the findings need (from the study's record), on the
session's tiny oedometer."""

import json
import math

import numpy as np
import pytest

from crushsim.analysis import source_study as ss
from crushsim.analysis.report import member_figures, open_run, read_table
from crushsim.scenario import load
from helpers import SCENARIOS


@pytest.mark.parametrize("low, high, band, expected", [
    (2.1e4, 2.8e4, (2e4, 3e4), ss.REPRODUCED),
    (1.9e4, 2.8e4, (2e4, 3e4), ss.NOT_RESOLVED),   # straddles the lower edge
    (3.1e4, 3.5e4, (2e4, 3e4), ss.NOT_REPRODUCED),
    (0.31, 0.38, (0.85, 1.15), ss.NOT_REPRODUCED),
    (-0.05, -0.02, (-math.inf, 0.0), ss.REPRODUCED),
    (-0.05, 0.02, (-math.inf, 0.0), ss.NOT_RESOLVED),
    (math.nan, 1.0, (0.0, 2.0), ss.NOT_RESOLVED),
])
def test_the_verdict_compares_the_interval_with_the_band(low, high, band, expected):
    assert ss.verdict(low, high, band) == expected


def test_every_finding_names_a_scenario_file_of_its_study_and_a_valid_band():
    assert {f.protocol for f in ss.FINDINGS} == {"oedometer", "direct_shear", "ring_shear",
                                                 "biaxial", "pile", "footing", "ballast",
                                                 "pavement"}
    for f in ss.FINDINGS:
        assert load(SCENARIOS / f"{f.scenario}.toml").run.protocol == f.protocol, f
        assert f.of in ("crushable", "unbreakable", "effect", "relative"), f
        assert f.band[0] < f.band[1], f
    assert ss.about(0.3) == pytest.approx((0.255, 0.345))
    assert ss.about_relative(-0.21) == pytest.approx((-0.31, -0.11))


def _ensemble(folder, name, figures):
    stats = {"completed_members": 8, "figures": figures}
    path = folder / "ensembles" / name / "ensemble.json"
    path.parent.mkdir(parents=True)
    path.write_text(json.dumps({"statistics": stats}))


def _twin(mean, low, high, n=8):
    return {"mean": mean, "ci_low": low, "ci_high": high, "n": n}


def test_a_folder_is_compared_from_its_ensembles_and_says_what_it_lacks(tmp_path):
    _ensemble(tmp_path, "oedometer", {
        "first_break_top_force": {"crushable": _twin(2.4e4, 2.1e4, 2.8e4)},
        "final_fractal_dimension": {"crushable": _twin(0.34, 0.31, 0.38)}})
    _ensemble(tmp_path, "footing", {"bearing_force": {
        "crushable": _twin(1.3e5, 1.2e5, 1.4e5), "unbreakable": _twin(1.7e5, 1.5e5, 1.9e5),
        "effect": {"mean": -4e4, "ci_low": -5e4, "ci_high": -3e4, "n": 8, "relative": -0.24,
                   "relative_ci": [-0.29, -0.18]}}})
    rows = {(r["finding"].scenario, r["finding"].figure, r["finding"].of): r
            for r in ss.compare(tmp_path)}
    assert len(rows) == len(ss.FINDINGS)
    first = rows["oedometer", "first_break_top_force", "crushable"]
    assert (first["verdict"], first["source"], first["n"]) == (ss.REPRODUCED, "ensemble of 8", 8)
    assert rows["oedometer", "final_fractal_dimension", "crushable"]["verdict"] == \
        ss.NOT_REPRODUCED
    relative = rows["footing", "bearing_force", "relative"]
    assert (relative["mean"], relative["low"], relative["high"]) == (-0.24, -0.29, -0.18)
    assert relative["verdict"] == ss.REPRODUCED
    assert rows["pile", "mean_tip_force", "crushable"]["verdict"] == "not run"
    header, body = ss.table(list(rows.values()))
    assert len(header) == 6 and len(body) == len(ss.FINDINGS)
    text = ss.markdown(list(rows.values()))
    assert "| footing: crushing lowers the capacity by about 21 % |" in text
    assert "-24 [-29, -18] %" in text


def test_single_runs_are_one_sample_and_say_where_they_fall(tiny, tmp_path):
    import shutil

    for src, name in ((tiny.crushable, "oedometer.h5"), (tiny.unbreakable,
                                                        "oedometer_unbreakable.h5")):
        shutil.copy(src, tmp_path / name)
    rows = [r for r in ss.compare(tmp_path) if r["finding"].scenario == "oedometer"]
    assert rows and all(r["source"] == "one sample" and r["n"] == 1 for r in rows)
    d = next(r for r in rows if r["finding"].figure == "final_fractal_dimension")
    assert d["verdict"].startswith("one sample (") and d["verdict"].endswith("): not resolved")
    effect = next(r for r in rows if r["finding"].of == "effect")
    crushable, unbreakable = member_figures(tiny.crushable), member_figures(tiny.unbreakable)
    key = effect["finding"].figure
    assert effect["mean"] == pytest.approx(crushable[key] - unbreakable[key])


def test_the_oedometer_figures_are_those_of_its_history_and_breaks(tiny):
    from crushsim.protocols.oedometer import LOADED
    from crushsim.study import registry as studies

    STUDIES = studies()

    rf = open_run(tiny.crushable)
    got = STUDIES["oedometer"].findings_figures(rf)
    h = rf.history
    events = read_table(tiny.crushable, "events/breakage")
    first = np.argsort(events["step"], kind="stable")[:5]
    top = np.interp(events["step"][first], h["step"], h["top_y"])
    assert got["upper_share_first_breaks"] == np.mean(events["y"][first] > top / 2)
    gap = h["void_ratio_upper"] - h["void_ratio_lower"]
    loaded = np.isfinite(gap) & (h["top_force"] >= LOADED * np.nanmax(h["top_force"]))
    assert got["upper_minus_lower_void_ratio"] == gap[loaded].max()
    assert got["final_upper_minus_lower_void_ratio"] == gap[loaded][-1]
    assert "upper_share_first_breaks" not in STUDIES["oedometer"].findings_figures(
        open_run(tiny.unbreakable))
    assert set(got) <= set(member_figures(tiny.crushable))


def test_the_packing_of_a_biaxial_test_is_measured_inside_its_moving_walls():
    from types import SimpleNamespace

    from crushsim.study import registry

    STUDIES = registry()
    # a box narrowed to 4 cm (x from 0.5 to 4.5 cm) and 6 cm tall, as the servos leave it
    walls = np.array([[0.005, 0.0, 0.005, 0.08], [0.045, 0.0, 0.045, 0.08],
                      [-0.01, 0.0, 0.06, 0.0], [-0.01, 0.06, 0.06, 0.06]])
    region = STUDIES["biaxial"].region(SimpleNamespace(), {"walls": walls})
    assert region == pytest.approx((0.005, 0.045, 0.0, 0.06))
    assert STUDIES["oedometer"].region is None  # the box's width, up to the surface
