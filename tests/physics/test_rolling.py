"""Rolling resistance (the ``spring`` rolling sub-model) against closed forms and its books."""


import numpy as np
import pytest
from systems import disk_on_wall, disks_in_box, two_disks

from crushsim.kernels import layout as L
from crushsim.protocols.settle import settle

MU_R = 0.05
ROLLING = f'[contact]\nrolling = "spring"\nrolling_friction = {MU_R}'


def roll_until_stopped(sim, v0, max_steps=200_000):
    """Set the disk rolling to +x at v0 without slip; step until its velocity turns. Returns
    the distance it travelled, m."""
    d = sim.disks
    x0 = float(d.pos[0, 0])
    d.vel[0] = (v0, 0.0)
    d.spin[0] = -v0 / d.radius[0]
    while sim.step < max_steps:
        sim.run(20)
        if d.vel[0, 0] <= 0.0:
            return float(d.pos[0, 0]) - x0
    return float(d.pos[0, 0]) - x0


@pytest.mark.kernels
@pytest.mark.parametrize("v0", [0.05, 0.1])
def test_a_disk_rolling_on_a_flat_wall_stops_at_the_closed_form_distance(v0):
    # plastic rolling resistance M = mu_r r m g takes the rolling energy 3/4 m v0^2 at the rate
    # mu_r m g v: the disk stops after s = 3 v0^2 / (4 mu_r g)
    sim, _ = disk_on_wall(0.003, 0.0, mu=0.7, extra=f"[gravity]\n\n{ROLLING}")
    s = roll_until_stopped(sim, v0)
    expected = 3.0 * v0**2 / (4.0 * MU_R * sim.sc.gravity.g)
    assert s == pytest.approx(expected, rel=0.01)
    assert abs(sim.budget()["energy_error"]) < 1e-3
    assert sim.budget()["d_rolling"] == pytest.approx(0.75 * sim.disks.mass[0] * v0**2, rel=0.01)


def test_without_rolling_resistance_the_disk_rolls_on():
    sim, _ = disk_on_wall(0.003, 0.0, mu=0.7)
    s = roll_until_stopped(sim, 0.05, max_steps=30_000)
    assert sim.disks.vel[0, 0] == pytest.approx(0.05, rel=1e-6)  # nothing resists rolling
    assert s == pytest.approx(0.05 * sim.t, rel=1e-6)
    assert "d_rolling" not in sim.budget()  # no column where the model is off
    assert sim.contacts.width == L.H_FN + 1  # nor history columns


@pytest.mark.kernels
def test_a_spinning_disk_pressed_on_another_meets_the_capped_rolling_moment():
    # head-on at 0.05 m/s each, frictionless, disk 0 spinning: while they touch, the rolling
    # moment on disk 0 opposes its spin relative to disk 1, never exceeds mu_r r_r fn, and acts
    # on both disks with opposite signs (equal and opposite spin changes, equal inertias)
    sim = two_disks(0.003, 0.003, speed=0.05, extra=f"[numerics]\ndt = 2e-7\n\n{ROLLING}")
    sim.disks.spin[0] = 100.0
    capped = 0
    for _ in range(1200):  # contact after about 500 steps, for about 420
        sim.run(1)
        c = sim.contacts
        if sim.disks.coord[0] == 0:
            continue
        moment, fn = float(c.mr[0]), float(c.fn[0])
        cap = MU_R * 0.0015 * fn  # r_r = r r / (r + r)
        assert moment <= 0.0 and abs(moment) <= cap * (1 + 1e-12)
        capped += abs(moment) > 0.999 * cap
    assert capped > 0
    d = sim.disks
    assert d.spin[0] + d.spin[1] == pytest.approx(100.0, rel=1e-9)  # the moments cancel


def pair_caps(sim):
    """(|rolling moment|, its cap mu_r r_roll fn) of every disk-disk and disk-wall pair."""
    d, c = sim.disks, sim.contacts
    n = d.n
    n_pairs = int(c.rowptr[n])
    i = np.repeat(np.arange(n), np.diff(c.rowptr[: n + 1]))
    j = c.col[:n_pairs]
    r_roll = d.radius[i] * d.radius[j] / (d.radius[i] + d.radius[j])
    nw = int(c.wp_count[0])
    moment = np.concatenate([c.mr[:n_pairs], c.wp_hist[:nw, L.H_MR]])
    cap = MU_R * np.concatenate([r_roll * np.maximum(c.fn[:n_pairs], 0.0),
                                 d.radius[c.wp_disk[:nw]] * np.maximum(c.wp_fn[:nw], 0.0)])
    return np.abs(moment), cap


def test_the_rolling_moment_never_exceeds_its_cap_and_the_budget_closes():
    # violent: 0.2 m/s and 200 rad/s at random; at safety 0.05 the budget of the same scene
    # without rolling resistance closes to 2.2e-5, with it to 2.8e-5 (measured)
    sim = disks_in_box(80, 0.06, 0.1, extra=f"[gravity]\n\n{ROLLING}\n\n[numerics]\nsafety = 0.05")
    sim.disks.vel[:80] = np.random.default_rng(1).normal(0.0, 0.2, (80, 2))
    sim.disks.spin[:80] = np.random.default_rng(2).normal(0.0, 200.0, 80)
    reached_cap = 0
    worst = 0.0
    for _ in range(60):
        sim.run(500)
        moment, cap = pair_caps(sim)
        assert (moment <= cap * (1 + 1e-12) + 1e-300).all()
        reached_cap += int((moment > 0.999 * cap)[cap > 0].sum())
        worst = max(worst, abs(sim.budget()["energy_error"]))
    assert reached_cap > 0  # the cap was met, so the check above tested it
    assert sim.budget()["d_rolling"] > 0.0
    assert worst < 1e-4, f"worst relative energy error {worst:.2e}"


def test_rolling_resistance_settles_a_sample_on_fewer_contacts():
    # disks settled with rolling resistance rest in fewer contacts than without: the rolling
    # moment carries what a third contact would (the effect rolling resistance is used for)
    results = {}
    for name, extra in (("none", ""), ("spring", '\n\n[contact]\nrolling = "spring"\nrolling_friction = 0.3')):
        sim = disks_in_box(100, 0.06, 0.15, extra="[gravity]\n\n[damping]" + extra)
        sim.run_stages([settle(sim.sc)])
        results[name] = sim.coordination()
    assert results["spring"] < results["none"]
