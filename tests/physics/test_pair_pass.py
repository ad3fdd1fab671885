"""The pair pass in tiles against the linear spring law taken pair by pair in numpy, on a
squeezed lattice whose pairs fill several tiles (rows straddle their edges), and the direction
of each disk's largest force against the contact that carries it."""

import numpy as np
import pytest
from systems import scenario

from crushsim.engine import Simulation
from crushsim.kernels import layout as L
from crushsim.kernels.forces import TILE, largest_force_directions, new_scratch, wall_forces
from crushsim.kernels.neighbours import min_image
from crushsim.kernels.parallel import serial_contact_forces
from crushsim.state import make_disks, make_walls

pytestmark = pytest.mark.kernels

R = 0.003
SIDE = 20  # disks a row: 400 disks, over a thousand listed pairs


def squeezed_lattice(jitter, row_gap=2.2, seed=3):
    """SIDE x SIDE disks at rest in rows 1.96 R apart along a row (each touches its two
    neighbours) and ``row_gap`` R between rows (2.2: listed, not touching; 1.96: touching),
    radii and positions jittered by ``jitter`` of R, a floor pressed 0.1 R into the bottom row;
    the lists built."""
    rng = np.random.default_rng(seed)
    ix, iy = np.meshgrid(np.arange(SIDE), np.arange(SIDE))
    x = ix.ravel() * 1.96 * R + rng.uniform(-1.0, 1.0, SIDE * SIDE) * jitter * R
    y = iy.ravel() * row_gap * R + rng.uniform(-1.0, 1.0, SIDE * SIDE) * jitter * R
    r = R * (1.0 + rng.uniform(-1.0, 1.0, SIDE * SIDE) * jitter)
    d = make_disks(x, y, r, 2500.0, 1e8, 1e8, 0.5)
    w = make_walls({"floor": [(-R, -0.9 * R, SIDE * 2 * R, -0.9 * R)]}, 1e9, 1e9, 0.5)
    sim = Simulation(scenario(), d, w)
    sim.rebuild()
    return sim


def pairs_of(sim):
    d, p = sim.disks, sim.contacts
    n = d.n
    rows = np.repeat(np.arange(n), np.diff(p.rowptr[: n + 1]))
    return rows, p.col[: p.rowptr[n]].copy()


def reference(sim):
    """Per listed pair, in list order: (i, j, unit normal i -> j, elastic normal force)."""
    i, j = pairs_of(sim)
    pos, radius = sim.disks.pos, sim.disks.radius
    dx = min_image(pos[j, 0] - pos[i, 0], sim.params[L.PERIOD])
    dy = pos[j, 1] - pos[i, 1]
    dist = np.sqrt(dx * dx + dy * dy)
    overlap = radius[i] + radius[j] - dist
    fn = np.where(overlap > 0.0, sim.contacts.mat[: len(i), L.M_KN] * overlap, 0.0)
    return i, j, np.stack([dx / dist, dy / dist], axis=1), fn


def contact_pass(sim, track=True):
    d, w, p = sim._bundles()
    n = sim.disks.n
    energy, sample = np.zeros(L.N_ENERGY), np.zeros(L.N_SAMPLE)
    bad = serial_contact_forces(n, d, p, energy, sample, sim.params, sim.iparams, True, track,
                                new_scratch(1, n, p))
    assert bad == -1
    wout = np.zeros((p.wp_disk.shape[0], L.N_WALL_OUT))
    assert wall_forces(d, w, p, wout, np.zeros(w.vel.shape[0]), energy, sample, sim.params,
                       sim.iparams, True, track) == -1
    return energy, sample


@pytest.mark.parametrize("jitter", [0.0, 0.01])
def test_pair_pass_over_many_tiles_is_the_spring_law_pair_by_pair(jitter):
    sim = squeezed_lattice(jitter)
    n = sim.disks.n
    i, j, normal, fn = reference(sim)
    assert len(i) > 4 * TILE and (fn > 0.0).sum() > 2 * TILE and (fn == 0.0).sum() > TILE
    # open pairs that still hold a shear force release its spring energy, and let it go
    opened = np.flatnonzero(fn == 0.0)[::3]
    sim.contacts.hist[opened, L.H_FS] = 0.01 * np.arange(1, len(opened) + 1)
    ks = sim.contacts.mat[opened, L.M_KS]
    released = (0.5 * sim.contacts.hist[opened, L.H_FS] ** 2 / ks).sum()
    energy, sample = contact_pass(sim)

    force = np.zeros((n, 2))
    np.add.at(force, i, -fn[:, None] * normal)
    np.add.at(force, j, fn[:, None] * normal)
    walls = sim.contacts.wp_count[0]
    wall_disks = sim.contacts.wp_disk[:walls]
    wall_fn = sim.contacts.wp_hist[:walls, L.H_FN]
    force[wall_disks, 1] += wall_fn  # the floor pushes up (normal from the disk: -y)
    np.testing.assert_allclose(sim.disks.force[:n], force, rtol=1e-12, atol=1e-9)
    np.testing.assert_array_equal(sim.disks.torque[:n], 0.0)  # at rest: no shear
    coord = np.bincount(i[fn > 0], minlength=n) + np.bincount(j[fn > 0], minlength=n)
    coord += np.bincount(wall_disks[wall_fn > 0], minlength=n)
    np.testing.assert_array_equal(sim.disks.coord[:n], coord)
    np.testing.assert_array_equal(sim.contacts.hist[: len(i), L.H_FN], fn)
    np.testing.assert_array_equal(sim.contacts.hist[: len(i), L.H_FS], 0.0)
    largest = np.zeros(n)
    np.maximum.at(largest, i, fn)
    np.maximum.at(largest, j, fn)
    np.maximum.at(largest, wall_disks, wall_fn)
    np.testing.assert_array_equal(sim.disks.pmax[:n], largest)
    assert energy[L.D_FRICTION] == pytest.approx(released, rel=1e-12)
    kn = sim.contacts.mat[: len(i), L.M_KN]
    k_wall = 1e8 * 1e9 / (1e8 + 1e9)  # the disk's spring and the floor's in series
    strain = (0.5 * fn**2 / kn).sum() + (0.5 * wall_fn**2 / k_wall).sum()
    assert sample[L.E_STRAIN_N] == pytest.approx(strain, rel=1e-9)
    assert sample[L.N_CONTACTS] == (fn > 0).sum() + (wall_fn > 0).sum()


@pytest.mark.parametrize("jitter", [0.0, 0.01])
def test_largest_force_direction_is_the_first_contact_carrying_it(jitter):
    """The normal of the contact with the largest force, the first in list order (pairs by
    row, then walls) where several carry the very same force, as a pass keeping it contact by
    contact would find: towards the floor for the bottom row, whose floor contact is stiffest.
    On the exact square lattice a disk's horizontal and vertical contacts carry the very same
    force: which comes first decides the direction."""
    sim = squeezed_lattice(jitter, row_gap=1.96)
    n = sim.disks.n
    contact_pass(sim)
    d, w, p = sim._bundles()
    largest_force_directions(n, d, w, p, sim.params)
    i, j, normal, fn = reference(sim)
    expected = np.zeros((n, 2))
    found = np.zeros(n, bool)
    best = np.zeros(n)
    for a, b, nrm, f in zip(i, j, normal, fn):  # contact by contact, strictly larger wins
        for x in (a, b):
            if f > best[x]:
                best[x], expected[x], found[x] = f, nrm, True
    walls = sim.contacts.wp_count[0]
    floor = 0
    for k in range(walls):
        x, f = sim.contacts.wp_disk[k], sim.contacts.wp_hist[k, L.H_FN]
        if f > best[x]:
            best[x], expected[x], found[x] = f, (0.0, -1.0), True
            floor += 1
    assert floor == SIDE  # the bottom row
    np.testing.assert_array_equal(best, sim.disks.pmax[:n])
    np.testing.assert_allclose(sim.disks.pdir[:n], expected, atol=1e-12)
    carrying = [np.flatnonzero((fn == best[x]) & ((i == x) | (j == x))) for x in range(n)]
    ties = sum(1 for c in carrying if len(c) > 1 and np.ptp(normal[c], axis=0).max() > 0.5)
    if jitter == 0.0:
        assert ties > SIDE  # contacts along different normals carry the very same force
