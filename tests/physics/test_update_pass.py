"""The update pass in tiles against the leapfrog update with local damping taken in numpy, disk
by disk, on a scene of several tiles with a driven disk; and where a pass meets an unsound disk
it stops there, the disks before it updated and the others left as they were."""

import numpy as np
import pytest
from systems import scenario

from crushsim.engine import Simulation
from crushsim.kernels import layout as L
from crushsim.kernels.motion import DTILE, integrate, new_motion_tiles
from crushsim.state import make_disks, make_walls

pytestmark = pytest.mark.kernels

N = 2 * DTILE + 44  # three tiles, the last one short
DRIVEN = DTILE + 72  # in the second
ALPHA, GX, GY = 0.7, 0.4, -9.81


def scene(seed=5, held=0.25):
    """N disks of random radii apart from each other, with random forces, moments, velocities
    and spins (some exactly zero), and a driven disk pushed by (3, -40) N and held at ``held``
    m/s along x (NaN: free)."""
    rng = np.random.default_rng(seed)
    r = rng.uniform(0.002, 0.004, N)
    d = make_disks(np.arange(N) * 0.01, np.zeros(N), r, 2500.0, 1e8, 1e8, 0.5)
    w = make_walls({"floor": [(0.0, -1.0, 1.0, -1.0)]}, 1e9, 1e9, 0.5)
    sim = Simulation(scenario(), d, w)
    d = sim.disks
    for a in (d.force, d.vel):
        a[:N] = rng.normal(0.0, 1.0, (N, 2)) * (1e-2 if a is d.vel else 1.0)
    d.torque[:N] = rng.normal(0.0, 1e-3, N)
    d.spin[:N] = rng.normal(0.0, 1.0, N)
    d.vel[::17] = 0.0
    d.force[::23] = 0.0
    sim.params[L.ALPHA], sim.params[L.GX], sim.params[L.GY] = ALPHA, GX, GY
    sim.iparams[L.DRIVEN] = DRIVEN
    sim.params[L.DRIVEN_FX], sim.params[L.DRIVEN_FY], sim.params[L.DRIVEN_VX] = 3.0, -40.0, held
    return sim


@np.errstate(invalid="ignore")  # the unsound disk's infinite force
def reference(sim):
    """The update disk by disk in numpy: (new velocities, spins, positions, accelerations,
    forces with the weight and the drive, damping work, gravity work, the drive's work), all
    from the state before the pass."""
    d, p = sim.disks, sim.params
    dt, s = p[L.DT], slice(0, N)
    f = d.force[s] + d.mass[s, None] * np.array([GX, GY])
    f[DRIVEN] += (p[L.DRIVEN_FX], p[L.DRIVEN_FY])
    tq = d.torque[s].copy()
    v0, w0 = d.vel[s].copy(), d.spin[s].copy()
    df = -ALPHA * np.abs(f) * np.sign(v0)
    dtq = -ALPHA * np.abs(tq) * np.sign(w0)
    a = (f + df) / d.inertial_mass[s, None]
    aw = (tq + dtq) / d.inertia[s]
    held = 0.0
    if not np.isnan(p[L.DRIVEN_VX]):
        held = d.inertial_mass[DRIVEN] * (p[L.DRIVEN_VX] - v0[DRIVEN, 0]) / dt - (f + df)[DRIVEN, 0]
        a[DRIVEN, 0] = (p[L.DRIVEN_VX] - v0[DRIVEN, 0]) / dt
    v = v0 + a * dt
    w = w0 + aw * dt
    damping = -np.sum(0.5 * ((df * (v + v0)).sum(axis=1) + dtq * (w + w0)) * dt)
    gravity = np.sum(d.mass[s] * (GX * v[:, 0] + GY * v[:, 1]) * dt)
    drive = ((p[L.DRIVEN_FX] + held) * (2.0 * v0[DRIVEN, 0] + a[DRIVEN, 0] * dt)
             + p[L.DRIVEN_FY] * (2.0 * v0[DRIVEN, 1] + a[DRIVEN, 1] * dt)) * 0.5 * dt
    return v, w, d.pos[s] + v * dt, a, aw, f, damping, gravity, drive


def run(sim, lo=0, hi=N):
    d, w, p = sim._bundles()
    energy, sample = np.zeros(L.N_ENERGY), np.zeros(L.N_SAMPLE)
    bad, _ = integrate(lo, hi, d, sim.params, sim.iparams, energy, sample, True,
                       new_motion_tiles(1)[0])
    return bad, energy, sample


@pytest.mark.parametrize("held", [0.25, np.nan])
def test_tiled_update_is_the_leapfrog_update_disk_by_disk(held):
    sim = scene(held=held)
    v, w, x, a, aw, f, damping, gravity, drive = reference(sim)
    bad, energy, sample = run(sim)
    d = sim.disks
    assert bad == -1
    np.testing.assert_array_equal(d.vel[:N], v)
    np.testing.assert_array_equal(d.spin[:N], w)
    np.testing.assert_array_equal(d.pos[:N], x)
    np.testing.assert_allclose(energy[L.D_DAMPING], damping, rtol=1e-12)
    assert energy[L.D_DAMPING] > 0.0
    np.testing.assert_allclose(energy[L.W_GRAVITY], gravity, rtol=1e-12)
    np.testing.assert_allclose(energy[L.W_BOUNDARY], drive, rtol=1e-12)
    # the sample at integer time: velocities half a step back, unbalanced force with the drive
    u = v - 0.5 * a * sim.params[L.DT]
    uw = w - 0.5 * aw * sim.params[L.DT]
    kin = 0.5 * np.sum(d.inertial_mass[:N] * (u * u).sum(axis=1))
    np.testing.assert_allclose(sample[L.E_KIN_TRANS], kin, rtol=1e-9)
    np.testing.assert_allclose(sample[L.E_KIN_ROT], 0.5 * np.sum(d.inertia[:N] * uw * uw),
                               rtol=1e-9)
    np.testing.assert_allclose(sample[L.SUM_UNBALANCED], np.sum(np.hypot(f[:, 0], f[:, 1])),
                               rtol=1e-12)


def test_a_block_of_disks_updates_only_its_own():
    sim = scene()
    before = sim.disks.pos[:N].copy()
    v, w, x, *_ = reference(sim)
    lo, hi = 50, DTILE + 100  # straddles a tile edge, the driven disk inside
    assert run(sim, lo, hi)[0] == -1
    np.testing.assert_array_equal(sim.disks.pos[lo:hi], x[lo:hi])
    np.testing.assert_array_equal(sim.disks.pos[:lo], before[:lo])
    np.testing.assert_array_equal(sim.disks.pos[hi:N], before[hi:N])


@pytest.mark.parametrize("fault", ["infinite force", "too fast"])
@pytest.mark.filterwarnings("ignore:invalid value:RuntimeWarning")  # interpreted: inf - inf
def test_the_pass_stops_at_the_first_unsound_disk(fault):
    sim = scene()
    d = sim.disks
    k = DTILE + 9
    if fault == "infinite force":
        d.force[k, 0] = np.inf
    else:  # one step would carry it beyond half the skin
        d.vel[k] = (sim.params[L.SKIN] / sim.params[L.DT], 0.0)
    before = d.pos[:N].copy()
    _, _, x, *_ = reference(sim)
    assert run(sim)[0] == k
    np.testing.assert_array_equal(d.pos[:k], x[:k])
    np.testing.assert_array_equal(d.pos[k:N], before[k:N])
