"""The blocked passes give the same results on any number of threads, bit for bit; blocks
and spatial sorting change only the order of floating-point sums."""

import numba
import numpy as np
import pytest
from systems import resumed

from crushsim.kernels import layout as L
from crushsim import threads as choice_module
from crushsim.threads import ThreadChoice

R = 0.003


def by_id(sim, array):
    n = sim.disks.n
    return array[:n][np.argsort(sim.disks.ids[:n])]


@pytest.mark.kernels
def test_blocked_passes_give_the_same_results_on_one_and_two_threads_bit_for_bit(settled):
    one, two = resumed(settled, 1, blocks=4), resumed(settled, 2, blocks=4)
    assert one.coordination() > 1.0
    one.run(500)
    two.run(500)
    assert numba.get_num_threads() == 2  # the last call ran on two
    for name in ("pos", "vel", "spin", "force", "torque", "pmax"):
        assert np.array_equal(getattr(one.disks, name), getattr(two.disks, name)), name
    assert np.array_equal(one.walls.force, two.walls.force)
    assert np.array_equal(one.energy, two.energy)


@pytest.mark.kernels
def test_trials_that_switch_threads_within_a_call_give_the_same_results_bit_for_bit(settled,
                                                                                   monkeypatch):
    """The automatic choice's trials (crushsim.threads) run a call's first steps on one
    thread, then on two, and the rest on the faster: a trial in every call, switching between
    the blocked passes on this thread and the parallel ones on two, changes nothing."""
    monkeypatch.setattr(choice_module, "TRIAL_WORK", 300)  # 5 timed steps of the 60 disks a window
    monkeypatch.setattr(choice_module, "PROBE_SECONDS", 0.0)  # and a trial in every call
    monkeypatch.setattr(choice_module, "PROBE_MAX_SECONDS", 0.0)
    one, auto = resumed(settled, 1, blocks=4), resumed(settled, 2, blocks=4)
    auto.threads = ThreadChoice(2, adaptive=True)
    for _ in range(10):
        one.run(50)
        auto.run(50)
        windows = auto.iparams[L.TRIAL_NS_ONE], auto.iparams[L.TRIAL_NS_MANY]
        assert min(windows) > 0  # both windows ran, and were timed
    assert auto.threads.trials >= 10 and set(auto.threads.rate) == {1, 2}
    for name in ("pos", "vel", "spin", "force", "torque", "pmax"):
        assert np.array_equal(getattr(one.disks, name), getattr(auto.disks, name)), name
    assert np.array_equal(one.walls.force, auto.walls.force)
    assert np.array_equal(one.energy, auto.energy)


@pytest.mark.kernels
def test_blocks_change_only_the_order_of_the_sums(settled):
    one, four = resumed(settled, 1), resumed(settled, 2, blocks=4)
    one.run(500)
    four.run(500)
    np.testing.assert_allclose(by_id(four, four.disks.pos), by_id(one, one.disks.pos), rtol=0,
                               atol=1e-9 * R)
    np.testing.assert_allclose(four.walls.force, one.walls.force, rtol=1e-8, atol=1e-9)
    b1, b4 = one.budget(), four.budget()
    for key in ("e_kin", "e_strain", "d_friction", "d_damping", "w_gravity"):
        assert b4[key] == pytest.approx(b1[key], rel=1e-8, abs=1e-15), key


@pytest.mark.kernels
def test_spatial_sort_keeps_the_trajectory_and_the_shear_history(settled):
    plain, resorted = resumed(settled, 1), resumed(settled, 1)
    before = resorted.disks.ids[: resorted.disks.n].copy()
    resorted.sort_spatially()
    assert not np.array_equal(resorted.disks.ids[: resorted.disks.n], before)
    fs_plain = np.sort(plain.contacts.fs[: plain.contacts.rowptr[plain.disks.n]])
    fs_sorted = np.sort(resorted.contacts.fs[: resorted.contacts.rowptr[resorted.disks.n]])
    np.testing.assert_allclose(fs_sorted[fs_sorted != 0], fs_plain[fs_plain != 0], rtol=1e-12)
    assert np.count_nonzero(fs_plain) > 20
    plain.run(500)
    resorted.run(500)
    np.testing.assert_allclose(by_id(resorted, resorted.disks.pos), by_id(plain, plain.disks.pos),
                               rtol=0, atol=1e-9 * R)


@pytest.mark.parametrize("threads", [1, 2])
def test_a_fresh_process_with_a_set_thread_count_runs(tmp_path, threads):
    """A regression: with [numerics] threads set, numba's threading layer was never started, and
    the step loop loaded from the compile cache crashed in its first call (SIGSEGV)."""
    import subprocess
    import sys
    from pathlib import Path

    scenario = Path(__file__).parents[2] / "scenarios" / "direct_shear.toml"
    done = subprocess.run([sys.executable, "-m", "crushsim", "run", str(scenario), "-o",
                           str(tmp_path / "run.h5"), "--no-plots", "--quiet", "--max-steps",
                           "2000", "--set", f"numerics.threads={threads}"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "step limit reached: 2000 steps" in done.stdout


@pytest.mark.kernels
def test_halo_widths_reach_the_farthest_partner_of_each_block():
    """A block's halo is the disks past it that its pairs reach: the farthest partner of the
    block's rows, less the block's end; none for a block whose partners all lie inside it."""
    from crushsim.kernels.parallel import halo_widths
    rng = np.random.default_rng(3)
    n = 40
    rows = [np.sort(rng.choice(np.arange(i + 1, min(n, i + 9)), size=min(3, n - i - 1),
                               replace=False)) if i < n - 1 else np.array([], np.int64)
            for i in range(n)]
    rowptr = np.concatenate([[0], np.cumsum([len(r) for r in rows])]).astype(np.int64)
    col = np.concatenate(rows).astype(np.int64)
    bounds = np.array([0, 7, 19, 30, n], np.int64)
    width = np.full(4, -1, np.int64)
    halo_widths(4, bounds, rowptr, col, width)
    for c in range(4):
        lo, hi = bounds[c], bounds[c + 1]
        partners = col[rowptr[lo]:rowptr[hi]]
        assert width[c] == max(0, partners.max() + 1 - hi), c
    assert width[3] == 0 and width[:3].min() > 0


def blocks_of(sim, chunks=4):
    """What the step loop allocates for the passes in ``chunks`` blocks of ``sim``'s disks, the
    blocks split as it splits them."""
    from crushsim.kernels.atomics import LINE
    from crushsim.kernels.forces import new_scratch
    from crushsim.kernels.motion import new_motion_tiles
    from crushsim.kernels.parallel import block_buffers, split_blocks

    d, w, p = sim._bundles()
    n = sim.disks.n
    bounds, width = np.zeros(chunks + 1, np.int64), np.zeros(chunks, np.int64)
    wbounds = np.zeros(chunks + 1, np.int64)
    split_blocks(n, chunks, p, d.coord, bounds, width, wbounds)
    bufs = block_buffers(chunks, n)
    return dict(n=n, chunks=chunks, bounds=bounds, width=width, wbounds=wbounds, d=d, w=w, p=p,
                wout=np.zeros((p.wp_disk.shape[0], L.N_WALL_OUT)), bufs=bufs,
                scratch=new_scratch(chunks, n, p), utiles=new_motion_tiles(chunks),
                flags=np.zeros((2 * chunks + 1) * LINE, np.int64),
                energy=sim.energy.copy(), sample=sim.sample.copy())


STATE = ("pos", "vel", "spin", "force", "torque", "coord", "pmax")


def contacts(b, sim, last, track):
    from crushsim.kernels.parallel import parallel_contact_forces
    return parallel_contact_forces(b["n"], b["chunks"], b["bounds"], b["width"], b["wbounds"],
                                   b["d"], b["w"], b["p"], b["wout"], b["energy"], b["sample"],
                                   sim.params, sim.iparams, last, track, b["bufs"], b["scratch"])


def update(b, sim, last, halos):
    from crushsim.kernels.parallel import parallel_integrate
    return parallel_integrate(b["n"], b["chunks"], b["bounds"], b["width"], b["wbounds"], b["d"],
                              b["p"], b["wout"], sim.params, sim.iparams, b["energy"],
                              b["sample"], last, halos, b["bufs"], b["utiles"])


def one_region(b, sim, params):
    """``parallel_step`` and the sums the step loop adds after it, but the walls'."""
    from crushsim.kernels.parallel import add_block_sums, add_update_sums, parallel_step
    out = parallel_step(b["n"], b["chunks"], b["bounds"], b["width"], b["wbounds"], b["d"],
                        b["w"], b["p"], b["wout"], params, sim.iparams, False, False, b["bufs"],
                        b["scratch"], b["utiles"], b["flags"])
    add_block_sums(b["chunks"], b["bufs"], b["energy"], b["sample"])
    add_update_sums(b["chunks"], b["bufs"], b["energy"], b["sample"])
    return out


def state_of(sim, b):
    n = sim.disks.n
    return {"energy": b["energy"].copy(), "sample": b["sample"].copy(),
            **{k: getattr(sim.disks, k)[:n].copy() for k in STATE}}


@pytest.mark.kernels
def test_halos_added_in_the_update_pass_give_the_same_step_bit_for_bit(settled):
    """The step loop adds the blocks' halo terms onto their disks in the update pass, each block
    onto its own (``halos_into``), and on the calling thread before it only where something
    reads the forces first (``add_halos``). ``add_halos`` adds each disk's terms in the order of
    a pass over the blocks one after another; and one step either way, from the same state, on
    two threads, gives the same forces, counts, largest forces, motion and energy, bit for
    bit."""
    from crushsim.kernels.parallel import add_halos

    out = []
    for later in (False, True):
        sim = resumed(settled, 2, blocks=4)
        sim.run(10)
        numba.set_num_threads(2)
        b = blocks_of(sim)
        d, n, bufs, bounds, width = b["d"], b["n"], b["bufs"], b["bounds"], b["width"]
        bad, wbad = contacts(b, sim, True, True)
        assert bad < 0 and wbad < 0
        if not later:  # as a pass over the blocks one after another adds the halo terms
            expected = [a[:n].copy() for a in (d.force, d.torque, d.coord, d.pmax)]
            for c in range(4):
                for h in range(width[c]):
                    j = bounds[c + 1] + h
                    for a, buf in zip(expected, bufs[:4]):
                        a[j] = max(a[j], buf[c, h]) if a is expected[3] else a[j] + buf[c, h]
            add_halos(4, bounds, width, d, bufs)
            for a, got in zip(expected, (d.force, d.torque, d.coord, d.pmax)):
                assert np.array_equal(a, got[:n])
        bad, _ = update(b, sim, True, later)
        assert bad < 0
        out.append({"width": width.copy(), "bounds": bounds.copy(), **state_of(sim, b)})
    serial, later = out
    width, bounds = serial["width"], serial["bounds"]
    assert width[:3].min() > 0  # every block but the last has a halo
    assert (width[:2] > np.diff(bounds)[1:3]).any()  # and one reaches past the next block
    for key in serial:
        assert np.array_equal(serial[key], later[key]), key


@pytest.mark.kernels
@pytest.mark.parametrize("threads", [2, 1])
def test_one_region_step_is_the_two_regions_step_bit_for_bit(settled, threads):
    """``parallel_step`` (both passes in one region, the threads meeting at a barrier of their
    own) gives the step of the contact region and the update region, bit for bit, over ten
    steps; on one thread too, where its iterations run one after another (the first then does
    every block, and the barrier must not wait for the others)."""
    from crushsim.kernels.forces import wall_sums

    runs = []
    for merged in (False, True):
        sim = resumed(settled, threads, blocks=4)
        sim.run(10)
        numba.set_num_threads(threads)
        b = blocks_of(sim)
        kbody = np.zeros(sim.walls.vel.shape[0])
        for _ in range(10):
            if merged:
                bad, wbad, ubad, _ = one_region(b, sim, sim.params)
            else:
                bad, wbad = contacts(b, sim, False, False)
                ubad, _ = update(b, sim, False, True)
            assert bad < 0 and wbad < 0 and ubad < 0
            wall_sums(b["w"], b["p"], b["wout"], kbody, b["energy"], b["sample"], sim.iparams,
                      False)
        runs.append(state_of(sim, b))
    for key in runs[0]:
        assert np.array_equal(runs[0][key], runs[1][key]), key
    assert np.count_nonzero(runs[1]["force"]) > 0


@pytest.mark.kernels
def test_one_region_step_moves_no_disk_when_a_block_finds_an_overlap_too_large(settled):
    """An overlap beyond the limit in any block stops the step before the update: every disk is
    where it was, and the region says which disk (as the two-region step does)."""
    sim = resumed(settled, 2, blocks=4)
    sim.run(10)
    numba.set_num_threads(2)
    b = blocks_of(sim)
    before = {k: getattr(sim.disks, k)[: sim.disks.n].copy() for k in ("pos", "vel", "spin")}
    strict = sim.params.copy()
    strict[L.MAX_OVERLAP] = 1e-12  # every contact's overlap is too large
    bad, wbad, ubad, _ = one_region(b, sim, strict)
    assert max(bad, wbad) >= 0 and ubad < 0
    for key, value in before.items():
        assert np.array_equal(getattr(sim.disks, key)[: sim.disks.n], value), key


@pytest.mark.kernels
def test_atomic_claims_counts_and_reads():
    """``kernels.atomics``: a slot is claimed once, counted up, and read back, compiled (and
    interpreted, where the module is plain Python)."""
    from crushsim.kernels._jit import jit
    from crushsim.kernels.atomics import claim, count_up, read

    @jit
    def exercise(flags):
        first = claim(flags, 0)
        second = claim(flags, 0)
        for _ in range(5):
            count_up(flags, 8)
        return first, second, read(flags, 8), read(flags, 0)

    flags = np.zeros(16, np.int64)
    assert exercise(flags) == (True, False, 5, 1)
    assert flags[8] == 5 and flags[0] == 1
