"""Stiff and extreme cases: each runs stably (its physics check passes) or stops with a message
naming the cause, and a file written until then stays readable."""

from pathlib import Path

import numpy as np
import pytest

from crushsim import books
from crushsim.books import QUASI_STATIC_PERIODS
from crushsim.engine import Simulation, UnstableRun
from crushsim.output.hdf5 import read_attrs, read_history
from crushsim.runner import run_scenario
from crushsim.scenario import loads
from crushsim.state import make_disks, make_walls
from systems import (disk_between_platens, disks_in_box, far_wall, scenario, squeezed_fragment,
                     two_disks)

ROOT = Path(__file__).parents[2]


@pytest.mark.parametrize("disk_kn, wall_kn", [(1e10, 1e9), (1e8, 1e11), (1e10, 1e11)])
def test_stiff_contacts_run_stably_with_the_automatic_timestep(disk_kn, wall_kn):
    """15 disks falling into a box with stiff contacts: dt follows sqrt(m / k), the budget closes
    and the bottom carries the weight once they rest."""
    sim = disks_in_box(15, 0.05, 0.05, extra="[gravity]\n\n[damping]")
    d, w = sim.disks, sim.walls
    d.kn[: d.n] = disk_kn
    d.ks[: d.n] = disk_kn
    w.kn[:] = wall_kn
    w.ks[:] = wall_kn
    sim.update_timestep()
    k = disk_kn * wall_kn / (disk_kn + wall_kn)
    assert sim.dt_crit <= np.sqrt(d.mass[: d.n].min() / k) * (1 + 1e-12)
    sim.rebuild()
    sim.run(int(0.6 / sim.dt))  # 0.6 s: they fall 5 cm and come to rest (one may roll on)
    assert abs(sim.budget()["energy_error"]) < 1e-3
    weight = d.mass[: d.n].sum() * 9.8
    assert -w.body_force("bottom")[1] == pytest.approx(weight, rel=2e-2)


@pytest.mark.kernels
def test_a_fixed_timestep_above_critical_stops_with_its_cause(tmp_path):
    """dt = 3 dt_crit: leapfrog is unstable beyond 2 / omega; the run must stop, say so, and
    leave its file readable."""
    text = (ROOT / "scenarios" / "oedometer.toml").read_text()
    text = text.replace("count = 120", "count = 40").replace("width = 0.05", "width = 0.03")
    probe = loads(text)
    from crushsim.study import registry

    disks, walls = registry()["oedometer"].build(probe)
    dt_crit = Simulation(probe, disks, walls).dt_crit
    sc = loads(text.replace("[numerics]", "") + f"\n[numerics]\ndt = {3 * dt_crit!r}\n")
    path = tmp_path / "fast.h5"
    with pytest.raises(UnstableRun, match="unstable run") as err:
        run_scenario(sc, path, plots=False)
    message = str(err.value)
    assert "lower [numerics] safety or dt" in message
    assert read_attrs(path, "run")["status"] == "unstable"
    assert read_attrs(path, "run")["message"] == message
    assert len(read_history(path)["step"]) >= 1


def test_loading_a_hundred_times_faster_runs_or_stops_with_its_cause(tmp_path):
    text = (ROOT / "scenarios" / "oedometer.toml").read_text()
    text = text.replace("count = 120", "count = 40").replace("width = 0.05", "width = 0.03")
    text = text.replace('wall_speed = "1e-7 m/step"', 'wall_speed = "1e-5 m/step"')
    sc = loads(text + "\n[settle]\nratio = 1e-2\n")
    path = tmp_path / "rush.h5"
    try:
        summary = run_scenario(sc, path, plots=False)
    except UnstableRun as exc:
        assert "overlap" in str(exc) or "energy" in str(exc) or "NaN" in str(exc)
        assert read_attrs(path, "run")["status"] == "unstable"
    else:
        assert summary.status == "completed"
        assert abs(summary.energy_error) < sc.numerics.max_energy_error
        h = read_history(path)
        assert h["top_force"][-1] >= sc.oedometer.stop_force


CASCADE = "[damping]\n\n[breakage]\nmin_radius_over_radius = 0.0\nfragment_delay = 0\n"


@pytest.mark.kernels
def test_a_cascade_down_to_r_over_216_keeps_the_budget_and_shrinks_dt():
    """No comminution limit and no fragment delay: a disk crushed between platens breaks and its
    fragments break again, five generations deep (R/3^5 < R/216); dt follows the smallest disk.
    With sigma ~ 1/r the break force P = pi r sigma is the same for every size: 94 N, an overlap
    of 1e-6 m, small against every fragment that breaks."""
    sim = disk_between_platens(0.003, speed=2e-8, sides=True, extra=CASCADE + "sigma_ref = 3e4")
    dt_start = sim.dt_crit
    deep = 0.003 / 216 * (1 + 1e-9)
    sim.run(400_000, until=lambda s: s.disks.radius[: s.disks.n].min() <= deep, check_every=10)
    r_min = sim.disks.radius[: sim.disks.n].min()
    assert r_min <= 0.003 / 216 * (1 + 1e-9)
    assert sim.disks.generation[: sim.disks.n].max() >= 3
    # dt_crit scales with r in 2D (the stiffness is the same, the mass goes with r^2)
    assert sim.dt_crit == pytest.approx(dt_start * r_min / 0.003, rel=0.05)
    assert abs(sim.budget()["energy_error"]) < 1e-2


@pytest.mark.kernels
def test_a_cascade_whose_fragments_cannot_fit_stops_with_its_cause():
    """At 942 N (sigma_ref 3e5) the overlap is 1e-5 m: a disk of r < 6e-5 m would break with
    its fragments across its contacts; the run stops there and says so."""
    sim = disk_between_platens(0.003, speed=2e-7, sides=True, extra=CASCADE + "sigma_ref = 3e5")
    with pytest.raises(UnstableRun, match="fragments would sit across its contacts"):
        sim.run(20_000)
    assert sim.disks.radius[: sim.disks.n].min() < 0.003 / 27
    assert abs(sim.budget()["energy_error"]) < 1e-2


@pytest.mark.kernels
def test_coincident_disks_stop_the_run_naming_the_disk():
    sc = scenario()
    d = make_disks([0.0, 1e-12, 0.1], [0.0, 0.0, 0.0], [0.003] * 3, 2500.0, 1e8, 1e8, 0.5)
    sim = Simulation(sc, d, far_wall())
    with pytest.raises(UnstableRun, match=r"overlap exceeded .* \(disk 0 at step 0") as err:
        sim.run(10)
    assert "lower [numerics] safety or dt" in str(err.value)  # there from the start: not a load's
    exact = make_disks([0.0, 0.0], [0.0, 0.0], [0.003] * 2, 2500.0, 1e8, 1e8, 0.5)
    with pytest.raises(UnstableRun, match="overlap exceeded"):
        Simulation(sc, exact, far_wall()).run(10)


@pytest.mark.kernels
@pytest.mark.parametrize("extra", ["[damping]",
                                   "[damping]\n\n[breakage]\nmin_radius_over_radius = 0.5"])
def test_a_fragment_pressed_slowly_past_its_radius_is_told_apart_from_an_impact(extra):
    """A disk of r = 0.1 mm between two of 1 mm in a column, the top platen coming down at 1e-7
    m/step: the small disk's overlaps grow by a few 1e-8 m a step, and the run stops at the
    force its contacts carry at an overlap of its radius, k r (k the two disks' 1e8 N/m in
    series), thousands of steps in. The message names the disks and that force and says that
    a smaller step will not help; with [breakage], that the small disk is below the comminution
    limit (0.5 x 3 mm) and the limit's key."""
    r = 1e-4
    sim = squeezed_fragment(r, 1e-3, extra=extra)
    with pytest.raises(UnstableRun, match="overlap exceeded") as err:
        sim.run(20_000)
    message = str(err.value)
    k = 0.5e8
    got = books.deepest_contact(sim, 0)
    assert not got.wall and got.partner in (1, 2) and got.stiffness == pytest.approx(k)
    assert 1.0 < got.overlap / r < 1.001  # it stopped at the step that crossed the limit
    assert 1e-8 < got.approach * sim.dt < 1e-7
    assert QUASI_STATIC_PERIODS * got.period_steps(sim.dt) < got.steps_to_form(sim.dt) <= sim.step
    assert got.force == pytest.approx(k * r, rel=1e-3) and f"by {got.force:.4g} N" in message
    assert f"is pressed into disk {got.partner} (r = 0.001 m) by {got.force:.4g} N" in message
    assert "a smaller dt will not help" in message
    assert "lower [numerics] safety or dt" not in message
    if "[breakage]" in extra:
        assert ("disk 0 (r = 0.0001 m, too small to break: the comminution limit is r = 0.0015 m)"
                in message)
        assert "raise [breakage] min_radius_over_radius (now 0.5;" in message
    else:
        assert "disk 0 (r = 0.0001 m) is pressed" in message
        assert "breakage" not in message and "raise [disks] kn" in message


@pytest.mark.kernels
def test_a_disk_pressed_through_a_wall_stops_before_its_centre_crosses():
    """A disk-wall overlap is at most the radius, so no overlap guard catches a disk pressed
    through a wall: a disk of r = 0.1 mm squeezed between platens at 1e-7 m/step was shot out
    through the top one (before the guard). It stops while its centre is still between them,
    within a step of a platen, and the message says the load did it."""
    r = 1e-4
    sim = disk_between_platens(r, speed=1e-7, extra="[damping]", sides=True)
    sim.walls.translate_body("top", 0.0, 0.2 * r)
    with pytest.raises(UnstableRun, match="centre came within a step of a wall") as err:
        sim.run(10_000)
    top = sim.walls.segments("top")[0, 1]
    assert 0.0 < sim.disks.pos[0, 1] < top
    got = books.deepest_contact(sim, 0)
    assert got.wall and got.overlap > 0.99 * r
    assert "is pressed into wall segment" in str(err.value)
    assert "a smaller dt will not help" in str(err.value)


@pytest.mark.kernels
def test_a_disk_thrown_at_a_wall_stops_before_its_centre_crosses():
    """A disk of r = 1 mm at 150 m/s onto a floor would overlap it by 1.4 mm at the spring's
    turning point (v sqrt(m / k)), past its centre: it stops before its centre crosses, and the
    message advises a smaller step."""
    sc = scenario()
    d = make_disks([0.0], [0.00105], [0.001], 2500.0, 1e8, 1e8, 0.5)
    d.vel[0, 1] = -150.0
    sim = Simulation(sc, d, make_walls({"floor": [(-0.1, 0.0, 0.1, 0.0)]}, 1e9, 1e9, 0.5))
    with pytest.raises(UnstableRun, match="centre came within a step of a wall") as err:
        sim.run(100)
    assert sim.disks.pos[0, 1] > 0.0
    assert str(err.value).endswith("lower [numerics] safety or dt, or slow the loading")


@pytest.mark.kernels
def test_an_impact_past_the_radius_keeps_the_advice_on_the_step():
    """Two disks of r = 1 mm meeting head-on at 150 m/s each overlap past their radius within a
    few steps, far less than ten periods of their contact: the dynamics', so the message
    advises a smaller step or slower loading."""
    sim = two_disks(0.001, 0.001, 150.0)
    with pytest.raises(UnstableRun, match="overlap exceeded") as err:
        sim.run(1000)
    got = books.deepest_contact(sim, 0)
    assert got.steps_to_form(sim.dt) < QUASI_STATIC_PERIODS * got.period_steps(sim.dt)
    assert str(err.value).endswith("lower [numerics] safety or dt, or slow the loading")


@pytest.mark.kernels
def test_a_huge_force_on_one_disk_stops_before_nan():
    """A disk on a wall pushed down with 1e9 N would cross the wall in one step, never seen to
    overlap it: the run stops before that step, every position still finite."""
    sc = scenario()
    d = make_disks([0.0], [0.003], [0.003], 2500.0, 1e8, 1e8, 0.5)
    walls = make_walls({"floor": [(-0.1, 0.0, 0.1, 0.0)]}, 1e9, 1e9, 0.5)
    sim = Simulation(sc, d, walls)
    sim.drive_disk(0, (0.0, -1e9), None)
    with pytest.raises(UnstableRun, match="would move .* m in one step, more than half the"):
        sim.run(10_000)
    assert np.isfinite(sim.disks.pos[:1]).all()
    assert sim.disks.pos[0, 1] > -0.003  # stopped before the disk passed through the wall
