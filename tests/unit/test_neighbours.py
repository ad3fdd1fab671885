"""The pair list against brute force, and shear history across rebuilds."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from systems import disks_in_box

from crushsim import books
from crushsim.kernels.neighbours import _percentile, brute_force_pairs, build_pairs
from crushsim.protocols.settle import settle


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 300), seed=st.integers(0, 2**31), ratio=st.floats(1.0, 36.0),
       skin=st.floats(0.0, 2e-3), size=st.floats(0.01, 0.2),
       blocks=st.sampled_from([(1, False), (3, False), (4, True)]))
@pytest.mark.kernels
def test_pair_list_equals_brute_force(n, seed, ratio, skin, size, blocks):
    """In one search or in blocks of rows (on the calling thread or numba's): every pair."""
    rng = np.random.default_rng(seed)
    r_max = 0.003
    radius = r_max * np.exp(-np.log(ratio) * rng.uniform(0, 1, n))  # 1 : ratio polydisperse
    pos = rng.uniform(0.0, size, (n, 2))  # overlaps allowed: the list must not care
    rowptr = np.zeros(n + 1, np.int64)
    col = np.zeros(4, np.int64)
    got = build_pairs(n, pos, radius, skin, rowptr, col, 0.0, *blocks)
    if got < 0:  # too small: it must say how much it needs
        col = np.zeros(-got, np.int64)
        got = build_pairs(n, pos, radius, skin, rowptr, col, 0.0, *blocks)
    pairs = np.column_stack([np.repeat(np.arange(n), np.diff(rowptr)), col[:got]])
    expected = brute_force_pairs(n, pos, radius, skin)
    np.testing.assert_array_equal(pairs, expected)



@settings(max_examples=60, deadline=None)
@given(values=st.lists(st.floats(-1e6, 1e6), min_size=1, max_size=300),
       q=st.sampled_from([1.0, 99.0, 0.5, 50.0, 37.3]))
@pytest.mark.kernels
def test_percentile_is_numpys(values, q):
    """The runaway grid's percentile (``_bulk``) is np.percentile's linear interpolation."""
    x = np.sort(np.array(values))
    assert _percentile(x, q) == pytest.approx(np.percentile(x, q), rel=1e-12, abs=1e-9)


@settings(max_examples=30, deadline=None)
@given(n=st.integers(2, 200), seed=st.integers(0, 2**31), runaways=st.integers(1, 4),
       far=st.floats(1.0, 1e6), periodic=st.booleans())
@pytest.mark.kernels
def test_runaway_disks_keep_the_pair_list_exact(n, seed, runaways, far, periodic):
    """A disk thrown far from the bed (out through a wall, say) joins the grid's edge cells
    instead of coarsening the grid for all: the list is still every pair within reach, the
    runaways' among them (two of them may travel together)."""
    rng = np.random.default_rng(seed)
    radius = 0.003 * np.exp(-np.log(6.0) * rng.uniform(0, 1, n))
    pos = rng.uniform(0.0, 0.05, (n, 2))
    period = 0.05 if periodic else 0.0
    gone = rng.choice(n, min(runaways, n - 1), replace=False)
    pos[gone, 1] += far * rng.choice([-1.0, 1.0], len(gone))
    if not periodic:
        pos[gone, 0] += far * rng.uniform(-1.0, 1.0, len(gone))
    pos[gone[-1]] = pos[gone[0]] + 0.002  # a pair of runaways in contact
    if periodic:
        pos[:, 0] %= period
    rowptr = np.zeros(n + 1, np.int64)
    col = np.zeros(20 * n, np.int64)
    got = build_pairs(n, pos, radius, 1e-3, rowptr, col, period, 1, False)
    pairs = np.column_stack([np.repeat(np.arange(n), np.diff(rowptr)), col[:got]])
    np.testing.assert_array_equal(pairs, brute_force_pairs(n, pos, radius, 1e-3, period))

def test_shear_history_survives_forced_rebuilds():
    def settled():
        sim = disks_in_box(30, 0.04, 0.06, seed=2, mu=0.5, wall_mu=0.5,
                           extra="[gravity]\n\n[damping]\n\n[settle]\nratio = 1e-2")
        sim.run_stages([settle(sim.sc)])
        top = sim.walls.body_index("top")
        sim.walls.vel[top] = (0.002, -0.002)  # shear and press the lid a little
        return sim

    plain, rebuilt = settled(), settled()
    for _ in range(50):
        plain.run(20)
        for _ in range(20):
            rebuilt.rebuild()
            rebuilt.run(1)
    c = plain.contacts
    loaded = np.abs(c.fs[: c.rowptr[plain.disks.n]]) > 0
    assert loaded.sum() >= 10 and int(c.wp_count[0]) > 0
    n = plain.disks.n
    np.testing.assert_array_equal(plain.disks.pos[:n], rebuilt.disks.pos[:n])
    a, b = books.snapshot_arrays(plain), books.snapshot_arrays(rebuilt)
    for key in ("pair_i", "pair_j", "fs", "fn", "wall_i", "wall_w", "wall_fs"):
        np.testing.assert_array_equal(a[key], b[key])


def test_a_rebuild_keeps_the_last_steps_contact_forces_for_the_snapshot():
    # a snapshot taken right after a rebuild (a break, a recorded sample loaded, a stage's
    # start) shows the forces of the last step, not an assembly with no loaded contact
    sim = disks_in_box(30, 0.04, 0.06, seed=2, extra="[gravity]\n\n[damping]\n\n[settle]\nratio = 1e-2")
    sim.run_stages([settle(sim.sc)])
    before = books.snapshot_arrays(sim)
    assert len(before["fn"]) >= 20 and len(before["wall_fn"]) > 0
    sim.rebuild()
    after = books.snapshot_arrays(sim)
    for key in ("pair_i", "pair_j", "fn", "fs", "wall_i", "wall_w", "wall_fn"):
        np.testing.assert_array_equal(before[key], after[key])
