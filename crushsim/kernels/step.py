"""The step loop: one compiled call advances many steps and returns at events.

Per step, in order (leapfrog / central differences, Cundall & Strack 1979):

1. rebuild the neighbour lists if a disk has moved more than half the skin, or a disk and a
   wall together more than the skin, since the last build (history carried over);
2. contact forces at x(t) from the disk-disk and disk-wall lists, with velocities v(t - dt/2);
   the walls' work over the half steps either side of t (trapezoidal rule);
3. local non-viscous damping F_c -= alpha |F_c| sign(v_c) on every force and moment component
   (F includes gravity), then v(t + dt/2) = v(t - dt/2) + F/m dt, x(t + dt) = x(t) + v dt, the
   same for the spin;
4. walls move rigidly with the velocity of their body.

With ``iparams[BLOCKS] = k > 1`` the contact pass and the update pass are split into the same
k contiguous blocks of disks (balanced by the contacts' cost), each writing only its own block
and a halo buffer for partners beyond it (``parallel_contact_forces``), so there is no race and
no shared force array. The halo terms go onto their disks in the update pass, each block adding
those on its own (on the calling thread before it, at the steps whose forces are read first:
a breakage check, a call's last step, a stop). Each block also takes its disks' wall contacts,
whose sums on the walls and the losses are taken in list order afterwards (``wall_sums``) and
whose forces go onto the disks in the block's update pass. Rebuilds and breakage checks stay
serial. The blocks run on as many of numba's threads as are set (``numba.set_num_threads``;
``iparams[THREADED] = 0``: on the calling thread, ``blocked_*``), both passes in one parallel
region at the steps that track nothing (``parallel_step``): the sums are grouped by block, never
by thread, so the results are the same bit for bit on any number of threads. A call can
therefore try both settings for a few steps and go on with the faster (``iparams[TRIAL_STEPS]``,
``_trial_turn``).

Energy integrals are kept as the step goes (layout.W_*, layout.D_*); the sample at the last step
of a call gives kinetic and strain energy at integer time so that their sum with the integrals is
the run's energy budget. The arrays travel as the bundles of ``kernels.layout`` (DiskArrays,
WallArrays, PairArrays); the sub-models are codes in ``iparams`` (layout.MODELS).
"""

import math

import numpy as np

from crushsim.kernels import layout as L
from crushsim.kernels._jit import jit
from crushsim.kernels.atomics import LINE
from crushsim.kernels.clock import monotonic_ns
from crushsim.kernels.disks import counted_contacts, tensile_stress
from crushsim.kernels.forces import (largest_force_directions, new_scratch, pair_rows,
                                     wall_forces, wall_sums)
from crushsim.kernels.motion import (boundary_work, cycle_loading, integrate, move_walls,
                                     new_motion_tiles, servo)
from crushsim.kernels.parallel import (add_block_sums, add_halos, add_update_sums,
                                       block_buffers, blocked_contact_forces, blocked_integrate,
                                       parallel_contact_forces, parallel_integrate,
                                       parallel_step, serial_contact_forces, split_blocks)
from crushsim.kernels.neighbours import (
    build_pairs,
    build_wall_pairs,
    carry_pair_history,
    carry_wall_history,
    pair_materials,
)



@jit
def rebuild(n, d, w, p, params, iparams):
    """Rebuild both neighbour lists, carry the contacts' history rows over, store the pair
    materials; bonded pairs that dropped out are counted in ``iparams[BONDS_LOST]``. A carried
    row keeps its normal force of the last step (what snapshots and the books read until the
    next contact pass), a new pair starts at zero.

    Returns (code, needed): code DONE, or GROW_PAIRS / GROW_WALL_PAIRS with the capacity needed;
    on a GROW code the old lists are left as they were.
    """
    skin = params[L.SKIN]
    rowptr, col, hist = p.rowptr, p.col, p.hist
    n_pairs = rowptr[n]
    rowptr_old = rowptr[: n + 1].copy()
    col_old = col[:n_pairs].copy()
    hist_old = hist[:n_pairs].copy()
    got = build_pairs(n, d.pos, d.radius, skin, rowptr, col, params[L.PERIOD], iparams[L.BLOCKS],
                      iparams[L.THREADED] == 1)
    if got < 0:
        rowptr[: n + 1] = rowptr_old
        col[:n_pairs] = col_old
        return L.GROW_PAIRS, -got
    iparams[L.BONDS_LOST] += carry_pair_history(n, rowptr_old, col_old, hist_old, rowptr, col,
                                                hist, iparams[L.BONDS_MODEL] != L.BONDS_NONE)
    pair_materials(n, rowptr, col, d.kn, d.ks, d.mu, p.mat)

    n_wp = p.wp_count[0]
    disk_old = p.wp_disk[:n_wp].copy()
    wall_old = p.wp_wall[:n_wp].copy()
    whist_old = p.wp_hist[:n_wp].copy()
    got_w = build_wall_pairs(n, d.pos, d.radius, w.seg.shape[0], w.seg, skin, p.wp_disk,
                             p.wp_wall)
    if got_w < 0:
        p.wp_disk[:n_wp] = disk_old
        p.wp_wall[:n_wp] = wall_old
        return L.GROW_WALL_PAIRS, -got_w
    carry_wall_history(n_wp, disk_old, wall_old, whist_old, got_w, p.wp_disk, p.wp_wall,
                       p.wp_hist)
    p.wp_count[0] = got_w
    d.pos_ref[:n] = d.pos[:n]
    w.disp_ref[:] = w.disp
    return L.DONE, 0


@jit
def _largest_move2(lo, hi, pos, pos_ref):
    """Largest squared displacement since the last build over disks lo..hi-1, m^2, as the
    coordinates stand: a disk wrapped round the periodic x axis since the build has moved by
    about the period, for the walls are not periodic and its wall pairs must be looked up again
    (the update pass says so by an infinite move; this is where a call that ended on that step
    hears of it)."""
    disk = 0.0
    for i in range(lo, hi):
        dx = pos[i, 0] - pos_ref[i, 0]
        dy = pos[i, 1] - pos_ref[i, 1]
        disk = max(disk, dx * dx + dy * dy)
    return disk


@jit
def _needs_rebuild(disk_move2, bdisp, bdisp_ref, skin):
    """A disk moved more than half the skin, or a disk and a wall together more than it."""
    wall = 0.0
    for b in range(bdisp.shape[0]):
        dx = bdisp[b, 0] - bdisp_ref[b, 0]
        dy = bdisp[b, 1] - bdisp_ref[b, 1]
        wall = max(wall, dx * dx + dy * dy)
    disk = math.sqrt(disk_move2)
    wall = math.sqrt(wall)
    return 2.0 * disk > skin or disk + wall > skin


@jit
def breakage_check(n, radius, coord, wcoord, pmax, strength, born, util, step, iparams, min_radius):
    """Brazilian criterion (Lobo-Guerrero & Vallejo 2005): a disk with at most MAX_COORD
    force-carrying contacts, of radius >= the comminution limit and older than FRAGMENT_DELAY
    steps, is loaded to ``util = sigma_t / sigma_max`` with sigma_t = 2 P / (pi D L), P its
    largest normal contact force, D = 2 r, L = 1 m. ``util`` is 0 for a disk that may not
    break. Returns the number of disks with util > 1."""
    over = 0
    for i in range(n):
        c = counted_contacts(coord[i], wcoord[i], iparams[L.COUNT_WALLS] == 1)
        util[i] = 0.0
        if (c <= iparams[L.MAX_COORD] and radius[i] >= min_radius
                and step - born[i] >= iparams[L.FRAGMENT_DELAY]):
            util[i] = tensile_stress(pmax[i], radius[i]) / strength[i]
            if util[i] > 1.0:
                over += 1
    return over


@jit
def _trial_turn(step, t, ts, iparams):
    """A trial of the two thread settings (``iparams[THREADED]``, whose blocks give the same
    results), from step 1 of the call (step 0 pays its first touch of the buffers), ``t`` steps
    timed in each window, ``ts`` the trial's state (layout.T_*):

    1. 2 ``t`` steps on the calling thread alone, the second ``t`` timed (``TRIAL_NS_ONE``);
    2. 2 ``t`` on numba's threads, the second ``t`` timed (``TRIAL_NS_MANY``). Beside a busy
       process this window can run ten times slower than one thread; it stops as soon as it has
       taken 3 times the first window's timed steps (over 1.5 times slower), its time scaled
       to ``t`` steps;
    3. the call goes on with the faster and watches it: every ``t`` steps it compares the last
       ``t`` steps with the dropped setting's window, and after two slower in a row it goes back
       to the dropped setting, once (``TRIAL_BACK``, ``TRIAL_NS_WATCH``). A short window can
       flatter threads woken beside a busy process; their steps after it do not.

    The first ``t`` steps of each window let the setting settle (caches warm, threads woken).
    Called at every step from step 1 while ``ts[T_PHASE]`` is not T_OVER; reads the clock only
    at the windows' marks and, in window 2, at every step."""
    s = step - 1
    phase = ts[L.T_PHASE]
    if phase == L.T_MANY:
        now = monotonic_ns(iparams[L.CLOCK])
        taken = now - ts[L.T_START]
        if s < 4 * t and taken > 3 * iparams[L.TRIAL_NS_ONE]:
            iparams[L.TRIAL_NS_MANY] = taken * t // (s - 2 * t)
            iparams[L.THREADED] = 0
            ts[L.T_PHASE] = L.T_OVER
        elif s == 3 * t:
            ts[L.T_MARK] = now
        elif s == 4 * t:
            many = now - ts[L.T_MARK]
            iparams[L.TRIAL_NS_MANY] = many
            if many < iparams[L.TRIAL_NS_ONE]:
                ts[L.T_DROPPED] = iparams[L.TRIAL_NS_ONE]
            else:
                ts[L.T_DROPPED] = many
                iparams[L.THREADED] = 0
            ts[L.T_MARK] = now
            ts[L.T_SLOW] = 0
            ts[L.T_SLOW_NS] = 0
            ts[L.T_PHASE] = L.T_WATCH
        return
    if s % t != 0:
        return
    now = monotonic_ns(iparams[L.CLOCK])
    if phase == L.T_ONE:
        if s == 0:
            iparams[L.THREADED] = 0
        elif s == t:
            ts[L.T_MARK] = now
        else:
            iparams[L.TRIAL_NS_ONE] = now - ts[L.T_MARK]
            iparams[L.THREADED] = 1
            ts[L.T_START] = now
            ts[L.T_PHASE] = L.T_MANY
    elif phase == L.T_WATCH:
        took = now - ts[L.T_MARK]
        ts[L.T_MARK] = now
        if took > ts[L.T_DROPPED]:
            ts[L.T_SLOW] += 1
            ts[L.T_SLOW_NS] += took
        else:
            ts[L.T_SLOW] = 0
            ts[L.T_SLOW_NS] = 0
        if ts[L.T_SLOW] == 2:
            iparams[L.THREADED] = 1 - iparams[L.THREADED]
            iparams[L.TRIAL_BACK] = step
            iparams[L.TRIAL_NS_WATCH] = ts[L.T_SLOW_NS] // 2
            ts[L.T_PHASE] = L.T_OVER


@jit
def advance(n_steps, n, d, w, p, params, iparams, energy, sample):
    """Advance up to ``n_steps`` steps of the ``n`` live disks of ``d`` (DiskArrays) among the
    walls ``w`` (WallArrays) with the pair lists ``p`` (PairArrays). Returns (steps_done, code,
    info).

    code is layout.DONE, a GROW_* code (info = capacity needed; grow, rebuild, call again), an
    UNSTABLE_* code (info = the disk concerned), BREAK (info = how many disks meet the
    breakage criterion; ``util`` says which), or TURN (a cyclically loaded body reversed). The
    step that meets an instability is not integrated, so the state returned is the last sound
    one plus its forces; the step that finds a break is completed, so no contact is ever
    updated twice.
    """
    dt = params[L.DT]
    skin = params[L.SKIN]
    n_walls = w.seg.shape[0]
    chunks = iparams[L.BLOCKS]
    # a trial of both thread settings (_trial_turn) where the call is long enough for it
    trial = iparams[L.TRIAL_STEPS]
    trial = trial if chunks > 1 and 1 + 4 * trial <= n_steps else 0
    iparams[L.TRIAL_NS_ONE] = -1
    iparams[L.TRIAL_NS_MANY] = -1
    iparams[L.TRIAL_BACK] = -1
    iparams[L.TRIAL_NS_WATCH] = -1
    ts = np.zeros(L.N_TRIAL_STATE, np.int64)  # T_ONE
    size = n if chunks > 1 else 1  # the per-thread buffers, allocated once a call
    bufs = block_buffers(chunks, size)
    flags = np.zeros((2 * chunks + 1) * LINE, np.int64)  # parallel_step's claims and barrier
    bounds = np.zeros(chunks + 1, np.int64)
    width = np.zeros(chunks, np.int64)  # the blocks' halos
    wbounds = np.zeros(chunks + 1, np.int64)  # and their wall contacts
    wout = np.zeros((p.wp_disk.shape[0], L.N_WALL_OUT))  # what each wall contact adds
    scratch = new_scratch(chunks, n, p)  # a tile of the pair pass per block
    utiles = new_motion_tiles(chunks)  # and of the update pass
    kbody = np.zeros(w.vel.shape[0])  # the walls' contact stiffness per body, each step
    moved2 = _largest_move2(0, n, d.pos, d.pos_ref)  # then kept up to date by the update
    tracked = True  # whether the last contact pass left largest forces (the last call's did)
    for step in range(n_steps):
        if trial > 0 and step >= 1 and ts[L.T_PHASE] != L.T_OVER:
            _trial_turn(step, trial, ts, iparams)
        threaded = iparams[L.THREADED] == 1  # else the same blocks on this thread alone
        last = step == n_steps - 1
        now = iparams[L.STEP0] + step
        check = iparams[L.BREAK_ON] == 1 and now % iparams[L.CHECK_EVERY] == 0
        track = check or last  # the largest contact force per disk: what a check or Python reads
        # the contact pass zeroes the largest forces where it tracks them and where the last
        # pass left them (else they are zero: nothing writes them), every disk's wall-contact
        # count where the wall list is new to the call (else only its listed disks')
        iparams[L.CLEAR_PMAX] = 1 if track or tracked else 0
        iparams[L.CLEAR_WCOORD] = 1 if step == 0 else 0
        tracked = track
        if _needs_rebuild(moved2, w.disp, w.disp_ref, skin):
            code, needed = rebuild(n, d, w, p, params, iparams)
            if code != L.DONE:
                return step, code, needed
            iparams[L.REBUILDS] += 1
            iparams[L.CLEAR_WCOORD] = 1
            pair_rows(n, p.rowptr, scratch[3])
            moved2 = 0.0
            if chunks > 1:
                split_blocks(n, chunks, p, d.coord, bounds, width, wbounds)
        w.force[:n_walls] = 0.0
        if last:
            sample[:] = 0.0
        wbad = -1
        # both passes in one parallel region where nothing reads the forces between them
        one_region = chunks > 1 and threaded and not track
        ubad, umoved2 = -1, 0.0
        if chunks > 1:
            if step % 100 == 0:  # and after each rebuild
                split_blocks(n, chunks, p, d.coord, bounds, width, wbounds)
            if one_region:
                bad, wbad, ubad, umoved2 = parallel_step(n, chunks, bounds, width, wbounds, d, w,
                                                         p, wout, params, iparams, last, track,
                                                         bufs, scratch, utiles, flags)
                add_block_sums(chunks, bufs, energy, sample)
            elif threaded:
                bad, wbad = parallel_contact_forces(n, chunks, bounds, width, wbounds, d, w, p,
                                                    wout, energy, sample, params, iparams, last,
                                                    track, bufs, scratch)
            else:
                bad, wbad = blocked_contact_forces(n, chunks, bounds, width, wbounds, d, w, p,
                                                   wout, energy, sample, params, iparams, last,
                                                   track, bufs, scratch)
        else:
            bad = serial_contact_forces(n, d, p, energy, sample, params, iparams, last, track,
                                        scratch)
        # the blocks' halos go onto their disks in the update pass, each block onto its own,
        # unless the forces are read before it: by a check, at the call's end, on a stop
        halos_now = chunks > 1 and (track or bad >= 0 or wbad >= 0)
        if halos_now:
            add_halos(chunks, bounds, width, d, bufs)
        if bad >= 0:
            return step, L.UNSTABLE_OVERLAP, bad
        kbody[:] = 0.0
        if chunks > 1:  # the blocks took their wall contacts; their sums, in list order
            bad = wbad
            if bad < 0:
                wall_sums(w, p, wout, kbody, energy, sample, iparams, last)
        else:
            bad = wall_forces(d, w, p, wout, kbody, energy, sample, params, iparams, last, track)
        if bad >= 0:
            return step, L.UNSTABLE_OVERLAP, bad
        # boundary work by the trapezoidal rule, exact for a linear spring: F(t) acts over half
        # of the step before t (at the walls' velocity then) and half of the one after it
        energy[L.W_BOUNDARY] += boundary_work(n_walls, w.body, w.force, w.vel, 0.5 * dt)
        if iparams[L.SERVO_ON] == 1:
            servo(n_walls, w.body, w.force, kbody, w.vel, w.servo_axis, w.servo_force,
                  w.servo_vmax, params[L.SERVO_GAIN], dt)
        turns = 0
        if iparams[L.CYCLIC_ON] == 1:
            turns = cycle_loading(n_walls, w.body, w.force, w.vel, w.cycle)
        # friction and dashpot losses of this step belong to the motion up to t, boundary,
        # gravity and damping work to the motion from t to t + dt: the sample sits between them
        if last:
            sample[L.N_SAMPLE_OWN :] = energy
        energy[L.W_BOUNDARY] += boundary_work(n_walls, w.body, w.force, w.vel, 0.5 * dt)
        # --- breakage: flag the disks the forces of this step overload -------------------------
        over = 0
        if check:
            over = breakage_check(n, d.radius, d.coord, d.wcoord, d.pmax, d.strength, d.born,
                                  d.util, now, iparams, params[L.MIN_BREAK_RADIUS])
        if track and (last or over > 0 or turns > 0):  # the call returns: Python reads them
            largest_force_directions(n, d, w, p, params)
        if one_region:  # the disks moved in the region; the update pass's sums, in order
            add_update_sums(chunks, bufs, energy, sample)
            bad, moved2 = ubad, umoved2
        elif chunks > 1:
            if threaded:
                bad, moved2 = parallel_integrate(n, chunks, bounds, width, wbounds, d, p, wout,
                                                 params, iparams, energy, sample, last,
                                                 not halos_now, bufs, utiles)
            else:
                bad, moved2 = blocked_integrate(n, chunks, bounds, width, wbounds, d, p, wout,
                                                params, iparams, energy, sample, last,
                                                not halos_now, bufs, utiles)
        else:
            bad, moved2 = integrate(np.int64(0), n, d, params, iparams, energy, sample, last,
                                    utiles[0])
        if bad >= 0:
            return step, L.UNSTABLE_NAN, bad
        move_walls(n_walls, w.seg, w.body, w.vel, w.disp, dt)
        if over > 0:
            return step + 1, L.BREAK, over
        if turns > 0:
            return step + 1, L.TURN, turns
    return n_steps, L.DONE, 0
