"""Settling (protocols.settle) with and without its own dashpot: ``[settle] beta_n`` damps the
contacts while the sample settles, its loss booked so that the budget closes, and the run goes
on with the scenario's damping afterwards."""

import pytest
from systems import disks_in_box

from crushsim.kernels import layout as L
from crushsim.protocols.settle import deposit, settle

SETTLE = "[gravity]\n\n[damping]\n\n[settle]\nratio = 1e-3\ncheck_every = 500\n"


def settled(beta_n: float):
    sim = disks_in_box(40, 0.04, 0.1, seed=3, extra=SETTLE + f"beta_n = {beta_n}")
    seen = []

    def watch(s):
        seen.append((int(s.iparams[L.DAMPING_MODEL]), float(s.params[L.BETA_N])))

    sim.progress = watch
    sim.run_stages([settle(sim.sc)])
    return sim, seen


def test_the_settling_dashpot_acts_while_settling_only_and_its_loss_is_booked():
    plain, seen_plain = settled(0.0)
    damped, seen = settled(0.3)
    assert set(seen_plain) == {(L.DAMPING_NONE, 0.0)}
    assert set(seen) == {(L.DAMPING_VISCOUS, 0.3)}  # every chunk of the stage
    assert damped.iparams[L.DAMPING_MODEL] == L.DAMPING_NONE and damped.params[L.BETA_N] == 0.0
    b = damped.budget()
    assert b["d_viscous"] > 0.01 * (b["d_damping"] + b["d_viscous"])
    # the same settling as under a [viscous] table for the whole run, bit for bit (its closure
    # error, 3.2e-3 here against 1.6e-4 without a dashpot, is the dashpot's own at this dt)
    whole = disks_in_box(40, 0.04, 0.1, seed=3, extra=SETTLE + "\n[viscous]\nbeta_n = 0.3")
    whole.run_stages([settle(whole.sc)])
    assert whole.step == damped.step and whole.budget() == b
    assert abs(b["energy_error"]) < 5e-3
    assert plain.budget()["d_viscous"] == 0.0
    assert damped.step < plain.step  # fewer steps to the same quiescence
    assert damped.unbalanced_ratio() < 1e-3
    assert damped.coordination() == pytest.approx(plain.coordination(), abs=0.5)


def test_the_settling_local_damping_acts_while_settling_only():
    extra = SETTLE + "beta_n = 0.3\nalpha = 0.3\n"
    sim = disks_in_box(40, 0.04, 0.1, seed=3, extra=extra)
    seen = []
    sim.progress = lambda s: seen.append(float(s.params[L.ALPHA]))
    sim.run_stages([settle(sim.sc)])
    assert set(seen) == {0.3} and sim.params[L.ALPHA] == 0.7  # the scenario's [damping] after
    # the same settling as under [damping] alpha = 0.3 for the whole run, bit for bit
    whole = disks_in_box(40, 0.04, 0.1, seed=3,
                         extra=extra.replace("[damping]\n", "[damping]\nalpha = 0.3\n"))
    assert whole.sc.damping.alpha == 0.3 and whole.sc.settle.alpha == 0.3
    whole.run_stages([settle(whole.sc)])
    assert whole.step == sim.step and whole.budget() == sim.budget()
    # the dashpot books more of the loss with less local damping, and its closure error is
    # its own at this dt (9.3e-3 here; 3.2e-3 with alpha = 0.7)
    assert abs(sim.budget()["energy_error"]) < 2e-2
    # a falling disk accelerates at (1 - alpha) g: less damping, a quicker fall
    assert sim.step < settled(0.3)[0].step


def test_boosted_gravity_is_free_fall_under_it_and_its_work_is_booked():
    """Leapfrog from rest under s g: y_n = y_0 - s g dt^2 n (n + 1) / 2 and the work of gravity
    m s g (y_0 - y), to round-off; back to the scenario's g after."""
    sim = disks_in_box(1, 0.04, 0.1, seed=3, extra="[gravity]")  # no damping
    y0 = float(sim.disks.pos[0, 1])
    sim.set_gravity(16.0)
    n = 200
    sim.run(n)
    g = sim.sc.gravity.g
    drop = 16.0 * g * sim.dt**2 * n * (n + 1) / 2
    assert sim.disks.pos[0, 1] == pytest.approx(y0 - drop, rel=1e-12, abs=1e-15)
    # the budget stands at the sample of the call's last step, taken before that step's update
    before = 16.0 * g * sim.dt**2 * (n - 1) * n / 2
    m = float(sim.disks.mass[0])
    assert sim.budget()["w_gravity"] == pytest.approx(m * 16.0 * g * before, rel=1e-9)
    sim.set_gravity(None)
    assert sim.params[L.GY] == -g


def test_a_deposit_under_boosted_gravity_then_settles_under_g():
    extra = SETTLE + "gravity_factor = 16"
    sim = disks_in_box(40, 0.04, 0.1, seed=3, extra=extra)
    seen = []
    sim.progress = lambda s: seen.append((s.stage, float(s.params[L.GY])))
    stages = deposit(sim.sc)
    assert [s.name for s in stages] == ["deposit", "settle"]
    sim.run_stages(stages)
    g = sim.sc.gravity.g
    assert {gy for name, gy in seen if name == "deposit"} == {-16.0 * g}
    assert {gy for name, gy in seen if name == "settle"} == {-g} and sim.params[L.GY] == -g
    assert abs(sim.budget()["energy_error"]) < 5e-3
    assert sim.unbalanced_ratio() < 1e-3  # quiescent under g
    plain = disks_in_box(40, 0.04, 0.1, seed=3, extra=SETTLE)
    assert [s.name for s in deposit(plain.sc)] == ["settle"]  # a factor of 1: as before
    plain.run_stages(deposit(plain.sc))
    assert sim.step < plain.step
    assert sim.coordination() == pytest.approx(plain.coordination(), abs=0.5)
