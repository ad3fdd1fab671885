"""The periodic x axis: contacts across the seam, disks crossing it, breaks at it."""

import pytest
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from systems import far_wall, scenario

from crushsim.breakage import break_batch
from crushsim.engine import Simulation
from crushsim.kernels.neighbours import brute_force_pairs, build_pairs
from crushsim.state import make_disks, make_walls

pytestmark = pytest.mark.kernels  # cheap enough with the JIT off (make coverage)

PERIOD = 0.15
def strip(x, y, r, extra=""):
    sc = scenario("[periodic]\n\n" + extra, width=PERIOD, height=0.06)
    return Simulation(sc, make_disks(x, y, r, 2500.0, 1e8, 1e8, 0.7), far_wall())


def pressed_pair(x_left):
    """Two disks overlapping by 2 um, the left one's centre at x_left, the right one moving."""
    r = 0.003
    x_right = (x_left + 2 * r - 2e-6) % PERIOD
    sim = strip([x_left, x_right], [0.03, 0.03], [r, r])
    sim.disks.vel[1] = (-0.01, 0.05)  # pressing and shearing: both springs work
    sim.run(5)
    return sim


def test_a_pair_across_the_seam_feels_what_it_feels_in_the_middle():
    middle, seam = pressed_pair(0.07), pressed_pair(PERIOD - 0.002)
    assert seam.disks.pos[1, 0] < 0.01  # its partner sits on the other side of the seam
    assert middle.contacts.fn[0] > 0
    np.testing.assert_allclose(seam.contacts.fn[0], middle.contacts.fn[0], rtol=1e-9)
    np.testing.assert_allclose(seam.contacts.fs[0], middle.contacts.fs[0], rtol=1e-9)
    np.testing.assert_allclose(seam.disks.vel[:2], middle.disks.vel[:2], rtol=1e-9)


def test_a_disk_crossing_the_seam_keeps_its_velocity_and_contact():
    r = 0.003
    # two touching disks drifting right together across x = PERIOD
    sim = strip([PERIOD - 0.004, PERIOD - 0.004 + 2 * r], [0.03, 0.03], [r, r])
    sim.disks.vel[:2] = (0.5, 0.0)
    sim.run(5000)
    x = sim.disks.pos[:2, 0]
    assert np.all((x >= 0) & (x < PERIOD)) and x[0] < 0.01  # both wrapped round
    np.testing.assert_allclose(sim.disks.vel[:2, 0], 0.5, rtol=1e-12)
    assert sim.contacts.rowptr[2] == 1 and sim.contacts.col[0] == 1  # still neighbours
    np.testing.assert_allclose(x[1] - x[0], 2 * r, rtol=1e-9)  # still touching



@pytest.mark.parametrize("steps_per_call", [1, 7, 1000])
def test_a_disk_on_a_wall_keeps_its_wall_contact_across_the_seam(steps_per_call):
    """A disk pressed against a wall that spans the seam, carried across it: the walls are not
    periodic, so its wall pairs are looked up again after the wrap, whichever step of a kernel
    call it falls on. (When the wrap fell on a call's last step the next call missed it: the
    disk lost its wall, crept through it and was later thrown out of the ring shear.)"""
    r, y = 0.003, 0.03
    sc = scenario("[periodic]", width=PERIOD, height=0.06)
    d = make_disks([PERIOD - 0.002], [y], [r], 2500.0, 1e8, 1e8, 0.0)
    d.vel[0] = (0.4, 0.0)  # along the walls, held between them by 2 um overlaps
    x = PERIOD / 40 * np.arange(-30, 71)  # walls of short segments, as the ring shear's, in phase
    walls = make_walls({name: [(a, y + side * (r - 2e-6), b, y + side * (r - 2e-6))
                               for a, b in zip(x[:-1], x[1:])]
                        for name, side in (("top", 1.0), ("bottom", -1.0))}, 1e9, 1e9, 0.0)
    sim = Simulation(sc, d, walls)
    for _ in range(6000 // steps_per_call):
        sim.run(steps_per_call)
        assert sim.disks.wcoord[0] >= 2, (sim.step, sim.disks.pos[0])  # 4 at a joint
    assert sim.disks.pos[0, 0] < 0.01  # it crossed the seam
    assert abs(sim.disks.pos[0, 1] - y) < 1e-6  # and stayed between the walls

def test_a_break_at_the_seam_puts_its_fragments_inside_the_strip():
    r = 0.003
    sim = strip([PERIOD - 0.001], [0.03], [r], extra="[breakage]")
    d = sim.disks
    d.util[0], d.pdir[0] = 2.0, (0.0, 1.0)
    break_batch(d, sim.contacts, sim.sc.breakage, 0, 0, 0.0)
    sim.rebuild()
    sim.run(1)
    assert d.n == 8
    assert np.all((d.pos[:8, 0] >= 0) & (d.pos[:8, 0] < PERIOD))
    assert np.any(d.pos[:8, 0] < 0.01) and np.any(d.pos[:8, 0] > PERIOD - 0.01)  # split by the seam
    assert sim.coordination() == 0  # inscribed: no fragment overlaps another across the seam


@settings(max_examples=30, deadline=None)
@given(n=st.integers(1, 200), seed=st.integers(0, 2**31), skin=st.floats(0.0, 2e-3))
def test_periodic_pair_list_equals_brute_force(n, seed, skin):
    rng = np.random.default_rng(seed)
    radius = 0.003 * np.exp(-np.log(6) * rng.uniform(0, 1, n))
    pos = np.column_stack([rng.uniform(0, PERIOD, n), rng.uniform(0, 0.05, n)])
    rowptr = np.zeros(n + 1, np.int64)
    col = np.zeros(8 * n + 8, np.int64)
    got = build_pairs(n, pos, radius, skin, rowptr, col, PERIOD, 1, False)
    pairs = np.column_stack([np.repeat(np.arange(n), np.diff(rowptr)), col[:got]])
    np.testing.assert_array_equal(pairs, brute_force_pairs(n, pos, radius, skin, PERIOD))


def test_a_disk_sliding_across_the_seam_keeps_its_wall_contact():
    """The walls are drawn beyond the strip; a disk wrapping round must find its wall again at
    once (not at the next scheduled rebuild) or it sinks into it and the budget jumps."""
    from crushsim.state import make_walls

    r = 0.003
    sc = scenario("[periodic]\n\n[gravity]", width=PERIOD, height=0.06)
    d = make_disks([PERIOD - 0.002], [r - 2500 * np.pi * r * r * 9.8 / 9.0909e7], [r], 2500.0,
                   1e8, 1e8, 0.0)
    d.vel[0] = (0.2, 0.0)
    edges = np.linspace(-0.047, PERIOD + 0.053, 26)  # many segments, as a wave; none meet at x = 0
    walls = make_walls({"bottom": [(a, 0.0, b, 0.0) for a, b in zip(edges[:-1], edges[1:])]},
                       1e9, 1e9, 0.0)
    sim = Simulation(sc, d, walls)
    weight = d.mass[0] * 9.8
    lowest, forces = [], []
    for _ in range(100):
        sim.run(50)
        lowest.append(sim.disks.pos[0, 1])
        forces.append(-sim.walls.body_force("bottom")[1])
    assert sim.disks.pos[0, 0] < 0.01  # it crossed the seam
    assert min(lowest) > r * 0.99
    np.testing.assert_allclose(forces, weight, rtol=0.02)
    assert abs(sim.budget()["energy_error"]) < 1e-3
