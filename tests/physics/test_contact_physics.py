"""Two-disk collisions, energy conservation, friction and statics against closed forms."""

import math

import numpy as np
import pytest
from systems import disk_on_wall, disks_in_box, two_disks

from crushsim.protocols.settle import settle


def collide(sim, max_steps=20000):
    """Step until the two disks separate; returns (steps in contact, velocities after)."""
    in_contact = 0
    for _ in range(max_steps):
        sim.run(1)
        touching = sim.disks.coord[0] > 0
        if touching:
            in_contact += 1
        elif in_contact:
            return in_contact, sim.disks.vel[:2, 0].copy()
    raise AssertionError("the disks never separated")


@pytest.mark.kernels
@pytest.mark.parametrize("r1, r2", [(0.003, 0.003), (0.003, 0.0015)])
def test_head_on_contact_duration_and_elastic_restitution(r1, r2):
    sim = two_disks(r1, r2, speed=0.1, extra="[numerics]\ndt = 2e-7")
    m1, m2 = sim.disks.mass[:2]
    m_eff = m1 * m2 / (m1 + m2)
    k = 1e8 / 2  # two equal springs in series
    duration, v_after = collide(sim)
    expected = math.pi * math.sqrt(m_eff / k)
    assert duration * sim.dt == pytest.approx(expected, rel=0.01)
    restitution = (v_after[1] - v_after[0]) / (0.1 + 0.1)
    assert restitution == pytest.approx(1.0, abs=1e-3)


@pytest.mark.kernels
@pytest.mark.parametrize("beta", [0.05, 0.3])
def test_viscous_restitution_matches_closed_form(beta):
    sim = two_disks(0.003, 0.003, speed=0.1, extra=f"[numerics]\ndt = 2e-7\n\n[viscous]\nbeta_n = {beta}")
    _, v_after = collide(sim)
    restitution = (v_after[1] - v_after[0]) / 0.2
    expected = math.exp(-math.pi * beta / math.sqrt(1.0 - beta * beta))
    assert restitution == pytest.approx(expected, rel=0.01)


def test_energy_conserved_without_damping_or_friction():
    sim = disks_in_box(50, 0.08, 0.08, mu=0.0,
                       extra="[output]\nhistory_every = 1000\n\n[numerics]\nsafety = 0.05")
    rng = np.random.default_rng(3)
    sim.disks.vel[:50] = rng.normal(0.0, 0.05, (50, 2))
    worst = 0.0
    for _ in range(100):
        sim.run(1000)
        worst = max(worst, abs(sim.budget()["energy_error"]))
    assert sim.step == 100_000
    assert sim.budget()["w_gravity"] == 0.0
    assert worst < 1e-4, f"worst relative energy error {worst:.2e}"
    assert sim.budget()["e_strain"] >= 0.0


def test_budget_closes_with_friction_damping_gravity_and_moving_wall():
    sim = disks_in_box(40, 0.04, 0.06, mu=0.5, wall_mu=0.3)
    top = sim.walls.body_index("top")
    sim.walls.vel[top] = (0.0, -0.05)  # the lid comes down on the falling disks
    sim.run(60_000)
    b = sim.budget()
    assert b["w_boundary"] > 0 and b["d_friction"] > 0 and b["d_damping"] > 0
    assert abs(b["energy_error"]) < 2e-3, b


def acceleration_along(sim, direction, steps=4000, every=40):
    """Least-squares acceleration along ``direction`` from the disk's centre path."""
    t, s = [], []
    for _ in range(steps // every):
        sim.run(every)
        t.append(sim.t)
        s.append(float(sim.disks.pos[0] @ direction))
    return 2.0 * np.polyfit(t, s, 2)[0]


@pytest.mark.kernels
def test_sliding_disk_decelerates_at_mu_g():
    mu = 0.3
    sim, _ = disk_on_wall(0.003, 0.0, mu)
    sim.disks.vel[0, 0] = 0.5
    g = sim.sc.gravity.g
    # sliding lasts v0 / (3 mu g) = 57 ms; measure over the first half
    steps = int(0.5 * 0.5 / (3 * mu * g) / sim.dt)
    a = acceleration_along(sim, np.array([1.0, 0.0]), steps=steps, every=max(steps // 100, 1))
    assert a == pytest.approx(-mu * g, rel=0.01)


@pytest.mark.kernels
@pytest.mark.parametrize("angle, mu", [(10.0, 0.7), (25.0, 0.5), (30.0, 0.1), (45.0, 0.2)])
def test_disk_on_incline_rolls_or_slides(angle, mu):
    sim, down = disk_on_wall(0.003, angle, mu)
    th = math.radians(angle)
    g = sim.sc.gravity.g
    a = acceleration_along(sim, down, steps=20000, every=200)
    if math.tan(th) <= 3.0 * mu:
        expected = 2.0 / 3.0 * g * math.sin(th)  # rolling without slip, I = m r^2 / 2
        v = sim.disks.vel[0] @ down
        assert sim.disks.spin[0] * sim.disks.radius[0] == pytest.approx(v, rel=0.01)
    else:
        expected = g * (math.sin(th) - mu * math.cos(th))
    assert a == pytest.approx(expected, rel=0.01)


def test_bottom_wall_carries_the_weight_with_frictionless_walls():
    sim = disks_in_box(40, 0.04, 0.1, mu=0.5, wall_mu=0.0,
                       extra="[gravity]\n\n[damping]\n\n[settle]\nratio = 1e-4\ncheck_every = 500")
    sim.run_stages([settle(sim.sc)])
    sim.run(2000)  # forces at the last step are those of the settled state
    weight = float(sim.disks.mass[: sim.disks.n].sum()) * sim.sc.gravity.g
    bottom = -sim.walls.body_force("bottom")[1]
    assert bottom == pytest.approx(weight, rel=0.01)
    assert abs(sim.walls.body_force("left")[1]) < 1e-9 * weight
