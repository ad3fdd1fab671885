"""What the contact pass zeroes: its forces, moments and contact counts every step; the largest
normal forces only where a step tracks them and the step after (``iparams[CLEAR_PMAX]``);
every disk's wall-contact count only where the call or its wall list is new
(``iparams[CLEAR_WCOORD]``), the listed disks' at each of their first contacts otherwise. A
call of many steps must leave what calls of one step each leave: there every step is the
first and the last of its call, so every step zeroes everything."""

import numpy as np
import pytest
from systems import resumed

from crushsim.engine import UnstableRun
from crushsim.kernels import layout as L

STEPS = 1000
CHECK = 6  # steps between breakage checks: steps that track the largest forces mid-call


def shaken(settled, blocks):
    """The settled box with every disk thrown at about 1 m/s, so that wall contacts open
    and close and the lists are rebuilt within a call; breakage checks every CHECK steps on
    strengths no disk reaches (each check's ratio, ``util``, is kept for comparison)."""
    sim = resumed(settled, 1, blocks)
    n = sim.disks.n
    sim.disks.vel[:n] = np.random.default_rng(3).normal(0.0, 1.0, (n, 2))
    sim.disks.strength[:n] = 1e12
    sim.iparams[L.BREAK_ON] = 1
    sim.iparams[L.CHECK_EVERY] = CHECK
    sim.iparams[L.MAX_COORD] = 100
    sim.iparams[L.FRAGMENT_DELAY] = 0
    sim.params[L.MIN_BREAK_RADIUS] = 0.0
    return sim


def wall_counts(sim):
    """The disks' wall-contact counts from the wall contacts' histories: those carrying force."""
    n, p = sim.disks.n, sim.contacts
    k = p.wp_count[0]
    counts = np.zeros(n, np.int64)
    np.add.at(counts, p.wp_disk[:k], (p.wp_hist[:k, L.H_FN] != 0.0).astype(np.int64))
    return counts


def largest_forces(sim):
    """Each disk's largest elastic normal force from the contacts' histories (the pairs' and
    the walls'), as the pass raises it contact by contact."""
    n, p = sim.disks.n, sim.contacts
    rows = np.repeat(np.arange(n), np.diff(p.rowptr[: n + 1]))
    k, kw = p.rowptr[n], p.wp_count[0]
    out = np.zeros(n)
    np.maximum.at(out, rows, p.hist[:k, L.H_FN])
    np.maximum.at(out, p.col[:k], p.hist[:k, L.H_FN])
    np.maximum.at(out, p.wp_disk[:kw], p.wp_hist[:kw, L.H_FN])
    return out


@pytest.mark.kernels
def test_one_long_call_leaves_what_calls_of_one_step_leave(settled):
    # on the serial passes, whose sums do not depend on where a call begins (the blocks'
    # bounds are split again at each call's first step, so a run of one-step calls groups the
    # blocked passes' sums otherwise than a long call does)
    one, many = shaken(settled, 1), shaken(settled, 1)
    rebuilds, touching = one.rebuild_count, wall_counts(one) > 0
    one._advance(STEPS)  # one call: the clearing skipped wherever it can be
    for _ in range(STEPS):
        many._advance(1)  # every step a call's first and last: everything zeroed each step
    assert one.step == many.step
    assert (one.step - 1) % CHECK != 0  # the last check was mid-call for ``one``
    assert one.rebuild_count - rebuilds >= 3  # the wall list changed within the call
    assert np.any(touching != (wall_counts(one) > 0))  # and disks left and met walls
    d1, d2 = one.disks, many.disks
    n = d1.n
    for name in ("pos", "vel", "spin", "force", "torque", "coord", "wcoord", "pmax", "pdir",
                 "util"):
        assert np.array_equal(getattr(d1, name)[:n], getattr(d2, name)[:n]), name
    assert d1.util[:n].max() > 0.0  # that check read the largest forces of its step


@pytest.mark.kernels
@pytest.mark.parametrize("blocks", [1, 4])
def test_counts_and_largest_forces_after_a_long_call_are_those_of_its_last_step(settled,
                                                                                  blocks):
    sim = shaken(settled, blocks)
    sim._advance(STEPS)
    n = sim.disks.n
    assert np.array_equal(sim.disks.wcoord[:n], wall_counts(sim))
    assert np.array_equal(sim.disks.pmax[:n], largest_forces(sim))
    assert sim.disks.wcoord[:n].sum() > 0 and sim.disks.pmax[:n].max() > 0.0


@pytest.mark.kernels
@pytest.mark.parametrize("blocks", [1, 4])
def test_a_stop_right_after_a_check_leaves_the_largest_forces_zero(settled, blocks):
    # a step that tracks nothing leaves the largest forces zero, as ever, even the step right
    # after one that tracked them: a run that stops there hands Python zeros, not the check's
    # forces. One disk driven hard enough to outrun the skin at the step after a check.
    sim = shaken(settled, blocks)
    sim.iparams[L.CHECK_EVERY] = 2
    sim.params[L.ALPHA] = 0.0
    sim.params[L.MAX_OVERLAP] = 1e9  # no stop on an overlap: on the move alone
    d, n, dt = sim.disks, sim.disks.n, sim.dt
    row = int(np.argmax(d.pos[:n, 1]))  # the highest disk, driven upwards
    sim.driven_id = int(d.ids[row])
    d.vel[row] = 0.0
    check = 1 if (sim.step + 1) % 2 == 0 else 2  # the call's first check after its step 0
    stop = check + 1  # the update of this step would move the disk more than half the skin
    sim.params[L.DRIVEN_FY] = d.inertial_mass[row] * 0.5 * sim.params[L.SKIN] / dt**2 / (stop + 0.5)
    start = sim.step
    with pytest.raises(UnstableRun):
        sim._advance(10)
    assert sim.step - start == stop  # it stopped there, the steps up to the check done
    assert not np.any(d.pmax[:n])
