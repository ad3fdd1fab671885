"""The contact passes of a step: disk-disk pairs and disk-wall contacts, one contact core.

Both passes find each contact's geometry (normal, overlap, relative velocities, lever arms) and
hand it, with the contact's history row, to the same core: ``separate`` for a contact that
opened, ``touch`` for one that touches, which dispatches on the sub-models the scene names
(layout.MODELS), ``hold`` for a bonded pair (the bond sub-model; walls are never bonded). The
core takes and returns scalars only (an array crossing a call made once per contact costs more
than the law itself); each pass stores what it returns in the history row, blind to the
sub-models but for the columns they own. Each pass then adds forces, torques and contact counts
into the disk arrays, the largest normal force per disk where the step ``track``s it (a breakage
check or the end of a call reads it; its direction, ``largest_force_directions``, only where it
is read), friction, dashpot and rolling losses into an accumulator, and (at the last step of a
call) the contacts' share of the energy sample; ``add_stored_energy`` gives what a contact's
springs hold. The wall pass (``wall_contacts``) updates its disks' counts and largest forces
but leaves what each contact adds to its disk, wall, losses and sample in a row of its own,
added in in list order (``wall_sums``, ``add_wall_forces``): a block of wall contacts can then
run on the thread of its disks' block, with the results of one pass over the list. Sign
conventions are those of ``kernels.contacts``.

The pair pass, where a step spends most of its time, goes through its pairs in tiles
(``pair_forces``): it selects the pairs that touch or keep a history, gathers their inputs into
a tile, evaluates the core over the tile in one loop without a branch and with one array, which
LLVM vectorises (``tile_law``), and
scatters the results pair by pair in list order, so its results are those of a pass that takes
one pair at a time, bit for bit. Disks, pairs and tile entries are indexed as unsigned integers,
which numba need not test for negative values (docs/performance.md).
"""

import math

import numpy as np

from crushsim.kernels import layout as L
from crushsim.kernels._jit import jit, jit_inline
from crushsim.kernels.contacts import (bond_response, break_bond, contact_response,
                                      rolling_moment, rolling_radius, series, spring_energy)
from crushsim.kernels.neighbours import min_image, segment_closest_point


@jit
def separate(fs, k_s, m_roll, k_r):
    """A contact that opened: the energy left in its shear and rolling springs, (shear, rolling)
    in J, is lost; the caller clears its history row."""
    return spring_energy(fs, k_s), (spring_energy(m_roll, k_r) if m_roll != 0.0 else 0.0)


@jit_inline
def touch(fs_old, m_old, overlap, vn, vt, w_rel, k_n, k_s, k_r, mu, m_eff, r_roll, dt, beta_n,
          rolling, mu_r):
    """One touching contact over one step, whatever its sub-models: the normal, damping and
    shear laws (``contact_response``) from its shear force ``fs_old``, then, where the scene
    has rolling resistance, the rolling law (``rolling_moment``) from its rolling moment
    ``m_old`` and relative rolling rate ``w_rel``. Returns (fn_el, fn, fs, m_roll, friction
    loss, dashpot loss, rolling loss)."""
    fn_el, fn, fs, friction, viscous = contact_response(
        overlap, vn, vt, fs_old, k_n, k_s, mu, beta_n, m_eff, dt)
    m_roll = 0.0
    roll_loss = 0.0
    if rolling:
        m_roll, roll_loss = rolling_moment(m_old, k_r, w_rel, dt, mu_r, r_roll, fn_el)
    return fn_el, fn, fs, m_roll, friction, viscous, roll_loss


@jit
def hold(fs_old, bn, bs, overlap, vt, k_n, k_s, mu, dt):
    """One bonded contact over one step (the bond sub-model): the contact bond
    (``bond_response``) until its tension exceeds its strength ``bn`` or its shear ``bs``, then
    an ordinary contact (``break_bond``). Returns (broke, fn_el, fs, energy released, J); a bond
    that broke pulling apart has fn_el = 0: an open contact now."""
    fn_el, fs = bond_response(overlap, vt, fs_old, k_n, k_s, dt)
    if -fn_el > bn or abs(fs) > bs:
        fn_el, fs, released = break_bond(fn_el, fs, k_n, k_s, mu)
        return True, fn_el, fs, released
    return False, fn_el, fs, 0.0


@jit
def add_stored_energy(total, h, k, overlap, k_n, k_s, r_roll, params, iparams):
    """``total`` plus the energy a touching or bonded contact stores in its springs: normal
    (from the overlap), shear and, under its sub-model, rolling (from its history row), J."""
    total += 0.5 * k_n * overlap * overlap
    total += spring_energy(h[k, L.H_FS], k_s)
    if iparams[L.ROLLING_MODEL] == L.ROLLING_SPRING:
        total += spring_energy(h[k, L.H_MR], params[L.K_ROLL] * k_s * r_roll * r_roll)
    return total


@jit
def _sample_contact(sample, fn_el, fn, fs, k_n, k_s, m_roll, k_r):
    """Add one force-carrying contact to the instantaneous sample."""
    sample[L.E_STRAIN_N] += spring_energy(fn_el, k_n)
    sample[L.E_STRAIN_S] += spring_energy(fs, k_s)
    if m_roll != 0.0:
        sample[L.E_STRAIN_R] += spring_energy(m_roll, k_r)
    sample[L.SUM_CONTACT] += math.sqrt(fn * fn + fs * fs)
    sample[L.N_CONTACTS] += 1.0


@jit
def _raise_largest(pmax, i, fn_el):
    """pmax[i] = max(pmax[i], fn_el): the largest normal force on disk i so far, by a select
    rather than a branch (which force is the largest is not predictable)."""
    p = pmax[i]
    pmax[i] = fn_el if fn_el > p else p


@jit
def dashpot_beta(params, iparams):
    """The normal dashpot's fraction of critical damping under the damping sub-model (0: none)."""
    return params[L.BETA_N] if iparams[L.DAMPING_MODEL] == L.DAMPING_VISCOUS else 0.0


#: pairs per tile of the pair pass: its fields (below) stay in the 48 KB L1 cache
TILE = 128
# the tile's fields, each TILE long in one flat array (constant offsets, so that LLVM sees the
# law's loads and stores apart and vectorises it): gathered from the disks and pairs ...
T_DX, T_DY, T_RI, T_RJ, T_DVX, T_DVY, T_WI, T_WJ, T_FS, T_MR, T_KN, T_KS, T_MU, T_ME = range(14)
# ... and what the law returns: geometry, forces, moments, losses, the pair's state
(T_NX, T_NY, T_OV, T_VT, T_AI, T_AJ, T_FX, T_FY, T_TI, T_TJ, T_FNEL, T_FN, T_FSN, T_MRN, T_KR,
 T_LOSS, T_VISC, T_RLOSS, T_STATE) = range(14, 33)
N_TILE = 33
OPEN, TOUCHING, BAD = 0.0, 1.0, 2.0  # T_STATE: apart, in contact, no sound state
_U = np.uint64


@jit
def pair_rows(n, rowptr, row_of):
    """``row_of[k]``: the row (first disk) of pair k of the CSR list of ``n`` rows; refreshed
    whenever the list is rebuilt. The gather reads it rather than walking ``rowptr``, whose
    rows of a few pairs each make that walk a branch the processor cannot predict."""
    for i in range(n):
        for k in range(rowptr[i], rowptr[i + 1]):
            row_of[k] = i


@jit
def new_scratch(count, n, p):
    """``count`` tiles for the pair pass, with the rows and list indices of their pairs, and
    the row of each pair of ``p``'s list (``pair_rows``), allocated once a kernel call:
    ``(tiles, rows, pairs, row_of)``."""
    row_of = np.empty(p.col.shape[0], np.int64)
    pair_rows(n, p.rowptr, row_of)
    return (np.empty((count, N_TILE * TILE)), np.empty((count, TILE), np.int64),
            np.empty((count, TILE), np.int64), row_of)


@jit_inline
def _at(field, t):
    """Index of entry t of a tile field (unsigned: no wrap-around test for numba to add).
    Inlined: called with each field as a constant, a compiled function would be compiled once
    a field."""
    return _U(field) * _U(TILE) + t


@jit_inline
def _law_loop(m, tile, dt, beta_n, rolling, mu_r, k_roll, max_overlap, every_field):
    """The contact law of the first m pairs of a tile, from the geometry and history gathered
    into it: ``touch`` where the disks overlap, ``separate`` where they do not (forces,
    moments, torques and the contact count then zero), with no branch. It stores what every
    scene reads, and with ``every_field`` also the geometry the bond law reads again and what
    the dashpot and the rolling spring add. Inlined into its two callers with ``every_field``
    a constant, so that each loop is compiled for its case."""
    for tt in range(m):
        t = _U(tt)
        dx = tile[_at(T_DX, t)]
        dy = tile[_at(T_DY, t)]
        r_i = tile[_at(T_RI, t)]
        r_j = tile[_at(T_RJ, t)]
        dist = math.sqrt(dx * dx + dy * dy)
        overlap = r_i + r_j - dist
        touching = overlap > 0.0
        inv = 1.0 / dist if dist > 0.0 else 0.0  # (coincident centres: BAD, below)
        nx = dx * inv
        ny = dy * inv
        tx = -ny
        ty = nx
        arm_i = r_i - 0.5 * overlap
        arm_j = r_j - 0.5 * overlap
        dvx = tile[_at(T_DVX, t)]
        dvy = tile[_at(T_DVY, t)]
        w_i = tile[_at(T_WI, t)]
        w_j = tile[_at(T_WJ, t)]
        vn = dvx * nx + dvy * ny
        vt = dvx * tx + dvy * ty + w_i * arm_i + w_j * arm_j
        k_s = tile[_at(T_KS, t)]
        fs_old = tile[_at(T_FS, t)]
        m_old = tile[_at(T_MR, t)] if rolling else 0.0
        r_roll = rolling_radius(r_i, r_j) if rolling else 0.0
        k_r = k_roll * k_s * r_roll * r_roll if rolling else 0.0
        fn_el, fn, fs, m_roll, loss, visc, loss_r = touch(
            fs_old, m_old, overlap, vn, vt, w_i - w_j, tile[_at(T_KN, t)], k_s, k_r,
            tile[_at(T_MU, t)], tile[_at(T_ME, t)] if beta_n > 0.0 else 0.0, r_roll, dt,
            beta_n, rolling, mu_r)
        lost, lost_r = separate(fs_old, k_s, m_old, k_r)
        fs = fs if touching else 0.0
        m_roll = m_roll if touching else 0.0
        fn = fn if touching else 0.0
        tile[_at(T_FX, t)] = -fn * nx + fs * tx
        tile[_at(T_FY, t)] = -fn * ny + fs * ty
        tile[_at(T_TI, t)] = arm_i * fs + m_roll
        tile[_at(T_TJ, t)] = arm_j * fs - m_roll
        tile[_at(T_FNEL, t)] = fn_el
        tile[_at(T_FSN, t)] = fs
        tile[_at(T_LOSS, t)] = loss if touching else lost
        too_big = touching and overlap > max_overlap * min(r_i, r_j)
        tile[_at(T_STATE, t)] = BAD if dist == 0.0 or too_big else (
            TOUCHING if touching else OPEN)
        if every_field:
            tile[_at(T_NX, t)] = nx
            tile[_at(T_NY, t)] = ny
            tile[_at(T_OV, t)] = overlap
            tile[_at(T_VT, t)] = vt
            tile[_at(T_AI, t)] = arm_i
            tile[_at(T_AJ, t)] = arm_j
            tile[_at(T_FN, t)] = fn
            tile[_at(T_MRN, t)] = m_roll
            tile[_at(T_KR, t)] = k_r
            tile[_at(T_VISC, t)] = visc if touching else 0.0
            tile[_at(T_RLOSS, t)] = loss_r if touching else lost_r


@jit
def _plain_law(m, tile, dt, max_overlap):
    """``_law_loop`` for a scene with neither dashpot, rolling spring nor bonds: 8 fields
    stored a pair, where ``_full_law`` stores 19."""
    _law_loop(m, tile, dt, 0.0, False, 0.0, 0.0, max_overlap, False)


@jit
def _full_law(m, tile, dt, beta_n, rolling, mu_r, k_roll, max_overlap):
    """``_law_loop`` storing every field, for a scene with a dashpot, a rolling spring or
    bonds."""
    _law_loop(m, tile, dt, beta_n, rolling, mu_r, k_roll, max_overlap, True)


@jit
def tile_law(m, tile, dt, beta_n, rolling, bonds, mu_r, k_roll, max_overlap):
    """The contact law of the first m pairs of a tile (``_law_loop``), with no branch in its
    loop and one array: LLVM evaluates it four pairs at a time. Bonded pairs are evaluated
    too; ``_hold_tile`` then overrides them. A scene without the dashpot, the rolling spring
    and bonds takes a loop that stores only what it reads (``_plain_law``). A test of the
    flags inside one loop would not do: LLVM turns the stores it guards into masked stores,
    slower than storing everything (docs/performance.md, session 11)."""
    if beta_n > 0.0 or rolling or bonds:
        _full_law(m, tile, dt, beta_n, rolling, mu_r, k_roll, max_overlap)
    else:
        _plain_law(m, tile, dt, max_overlap)


@jit
def _hold_tile(tile, t, hist, uk, mat, dt, rolling):
    """A bonded pair of a tile: the bond law (``hold``) from the tile's geometry; writes its
    forces, torques and state over what ``tile_law`` left (no losses, no rolling moment: its
    history's is kept as it was). Returns the energy released."""
    overlap = tile[_at(T_OV, t)]
    k_n = mat[uk, L.M_KN]
    k_s = mat[uk, L.M_KS]
    broke, fn_el, fs, out = hold(hist[uk, L.H_FS], hist[uk, L.H_BN], hist[uk, L.H_BS], overlap,
                                 tile[_at(T_VT, t)], k_n, k_s, mat[uk, L.M_MU], dt)
    state = TOUCHING
    if broke:
        hist[uk, L.H_BN] = 0.0
        hist[uk, L.H_BS] = 0.0
        if fn_el == 0.0:  # pulled apart: an open contact now
            state = OPEN
            fn_el = fs = 0.0
    nx = tile[_at(T_NX, t)]
    ny = tile[_at(T_NY, t)]
    tile[_at(T_FX, t)] = -fn_el * nx + fs * -ny if state == TOUCHING else 0.0
    tile[_at(T_FY, t)] = -fn_el * ny + fs * nx if state == TOUCHING else 0.0
    tile[_at(T_TI, t)] = tile[_at(T_AI, t)] * fs + 0.0 if state == TOUCHING else 0.0
    tile[_at(T_TJ, t)] = tile[_at(T_AJ, t)] * fs - 0.0 if state == TOUCHING else 0.0
    tile[_at(T_FNEL, t)] = fn_el
    tile[_at(T_FN, t)] = fn_el
    tile[_at(T_FSN, t)] = fs
    tile[_at(T_MRN, t)] = hist[uk, L.H_MR] if rolling else 0.0  # k_r = 0: no rolling energy
    tile[_at(T_KR, t)] = 0.0
    tile[_at(T_LOSS, t)] = 0.0
    tile[_at(T_VISC, t)] = 0.0
    tile[_at(T_RLOSS, t)] = 0.0
    tile[_at(T_STATE, t)] = state
    return out


@jit
def pair_forces(lo, hi, split, d, p, halo, scratch, acc, sample, params, iparams, last, track):
    """Disk-disk contacts of CSR rows lo..hi-1 (``d`` DiskArrays, ``p`` PairArrays). Adds forces,
    torques, contact counts and (with ``track``) the largest normal force into the disk arrays
    for disks below ``split``, and into the halo arrays ``halo = (force, torque, coord, pmax)``
    at index j - split for the partners j >= split (a thread's share of a parallel pass writes
    only its own rows directly), losses into ``acc``, and, at the last step of a call, the
    contacts' share of ``sample``. Returns -1, or the disk whose overlap is too large. Losses
    are summed locally and added to ``acc`` once: threads must not share a cache line. Without
    ``track`` (no breakage check reads this step's largest forces and the call goes on)
    ``pmax`` is left as zeroed: what a scene without breakage does not need. The direction of
    the largest force is found afterwards where it is read (``largest_force_directions``).

    The pairs go in tiles of TILE (``scratch = (tile, rows, pairs, row_of)``, one block's
    share of ``new_scratch``), four loops each: *select* the pairs that touch or keep a history
    (a branch-free compaction: each pair's list index, row, separation, radii and shear force,
    which the select reads anyway, go into the next slot of the tile, and the slot counter
    moves on for a kept pair only; the others are open with nothing to release, their normal
    force set to 0 here); *gather* the kept pairs' velocities, spins and materials into the
    tile; *law* (``tile_law``), without a branch, which LLVM vectorises; *scatter* the results
    into the history, the disks and the books, pair by pair in list order, so that every sum is
    added in the order of a pass that takes one pair at a time (the same results bit for bit).
    Bonded pairs get their own law between the last two.
    """
    pos, vel, spin, radius, m_in = d.pos, d.vel, d.spin, d.radius, d.inertial_mass
    force, torque, coord, pmax = d.force, d.torque, d.coord, d.pmax
    hforce, htorque, hcoord, hpmax = halo
    rowptr, col, hist, mat = p.rowptr, p.col, p.hist, p.mat
    dt = params[L.DT]
    period = params[L.PERIOD]
    beta_n = dashpot_beta(params, iparams)
    bonds = iparams[L.BONDS_MODEL] == L.BONDS_CONTACT
    rolling = iparams[L.ROLLING_MODEL] == L.ROLLING_SPRING
    tile, rows, pairs, row_of = scratch
    friction = 0.0
    viscous = 0.0
    roll_loss = 0.0
    released = 0.0
    bad = -1
    k = rowptr[lo]
    k_end = rowptr[hi]
    while k < k_end:
        m = 0
        while k < k_end and m < TILE:  # select the pairs that touch or keep a history
            uk = _U(k)
            ui = _U(row_of[uk])
            uj = _U(col[uk])
            dx = min_image(pos[uj, 0] - pos[ui, 0], period)
            dy = pos[uj, 1] - pos[ui, 1]
            r_i = radius[ui]
            r_j = radius[uj]
            fs_old = hist[uk, L.H_FS]
            # touching, by the squared distance with a margin: every pair the law finds in
            # contact and a few more at a hair's breadth, which it finds open, as if left out
            reach = r_i + r_j
            keep = (dx * dx + dy * dy < reach * reach * (1.0 + 1e-12)) | (fs_old != 0.0)
            if rolling:
                keep = keep | (hist[uk, L.H_MR] != 0.0)
            if bonds:
                keep = keep | (hist[uk, L.H_BN] > 0.0)
            hist[uk, L.H_FN] = 0.0  # what an open pair keeps; the scatter writes the others'
            # into the next slot, with what the select has read: a pair left out is
            # overwritten by the next
            um = _U(m)
            pairs[um] = k
            rows[um] = row_of[uk]
            tile[_at(T_DX, um)] = dx
            tile[_at(T_DY, um)] = dy
            tile[_at(T_RI, um)] = r_i
            tile[_at(T_RJ, um)] = r_j
            tile[_at(T_FS, um)] = fs_old
            m += 1 if keep else 0
            k += 1
        for tt in range(m):  # gather the rest of the kept pairs' inputs
            t = _U(tt)
            uk = _U(pairs[t])
            ui = _U(rows[t])
            uj = _U(col[uk])
            tile[_at(T_DVX, t)] = vel[ui, 0] - vel[uj, 0]
            tile[_at(T_DVY, t)] = vel[ui, 1] - vel[uj, 1]
            tile[_at(T_WI, t)] = spin[ui]
            tile[_at(T_WJ, t)] = spin[uj]
            tile[_at(T_KN, t)] = mat[uk, L.M_KN]
            tile[_at(T_KS, t)] = mat[uk, L.M_KS]
            tile[_at(T_MU, t)] = mat[uk, L.M_MU]
            if rolling:
                tile[_at(T_MR, t)] = hist[uk, L.H_MR]
            if beta_n > 0.0:
                tile[_at(T_ME, t)] = m_in[ui] * m_in[uj] / (m_in[ui] + m_in[uj])
        tile_law(m, tile, dt, beta_n, rolling, bonds, params[L.MU_ROLL], params[L.K_ROLL],
                 params[L.MAX_OVERLAP])
        if bonds:  # the bonded pairs' own law, over what tile_law left, up to a bad pair
            for tt in range(m):
                t = _U(tt)
                uk = _U(pairs[t])
                if tile[_at(T_STATE, t)] == BAD:
                    break
                if hist[uk, L.H_BN] > 0.0:
                    released += _hold_tile(tile, t, hist, uk, mat, dt, rolling)
        for tt in range(m):  # scatter
            t = _U(tt)
            uk = _U(pairs[t])
            r = rows[t]
            ua = _U(r)
            state = tile[_at(T_STATE, t)]
            if state == BAD:
                bad = r
                break
            friction += tile[_at(T_LOSS, t)]
            if beta_n > 0.0:
                viscous += tile[_at(T_VISC, t)]
            if rolling:
                roll_loss += tile[_at(T_RLOSS, t)]
            fn_el = tile[_at(T_FNEL, t)]
            fs = tile[_at(T_FSN, t)]
            hist[uk, L.H_FS] = fs
            hist[uk, L.H_FN] = fn_el
            if rolling:
                hist[uk, L.H_MR] = tile[_at(T_MRN, t)]
            c = 1 if state == TOUCHING else 0
            fx = tile[_at(T_FX, t)]
            fy = tile[_at(T_FY, t)]
            force[ua, 0] += fx
            force[ua, 1] += fy
            torque[ua] += tile[_at(T_TI, t)]
            coord[ua] += c
            if track:
                _raise_largest(pmax, ua, fn_el)
            j = col[uk]
            if j < split:
                uj = _U(j)
                force[uj, 0] -= fx
                force[uj, 1] -= fy
                torque[uj] += tile[_at(T_TJ, t)]
                coord[uj] += c
                if track:
                    _raise_largest(pmax, uj, fn_el)
            else:
                h = j - split
                hforce[h, 0] -= fx
                hforce[h, 1] -= fy
                htorque[h] += tile[_at(T_TJ, t)]
                hcoord[h] += c
                if track:
                    _raise_largest(hpmax, h, fn_el)
            if last and state == TOUCHING:
                _sample_contact(sample, fn_el, tile[_at(T_FN, t)] if beta_n > 0.0 else fn_el,
                                fs, mat[uk, L.M_KN], mat[uk, L.M_KS],
                                tile[_at(T_MRN, t)] if rolling else 0.0,
                                tile[_at(T_KR, t)] if rolling else 0.0)
        if bad >= 0:
            break
    acc[L.D_FRICTION] += friction
    acc[L.D_VISCOUS] += viscous
    acc[L.D_BONDS] += released
    acc[L.D_ROLLING] += roll_loss
    return bad


@jit
def wall_contacts(lo, hi, d, w, p, wout, params, iparams, track):
    """Disk-wall contacts lo..hi-1 of the list (sorted by disk); the wall is body j: flat, no
    spin, the velocity of its rigid body. Each contact's history row, its disk's contact counts
    and largest normal force are updated here; what it adds to its disk, its wall and the
    accumulators goes to its row of ``wout`` (layout.WO_*), added in by ``wall_sums`` and
    ``add_wall_forces`` in list order, so a block of contacts can run on any thread. Each disk's
    wall-contact count is zeroed at its first contact (the contact pass zeroes every disk's only
    where the list is new: ``parallel._clear``). Returns -1 or the first disk whose overlap is
    too large or whose centre is within a step of the wall (its relative normal speed times
    dt): a wall's overlap is at most the radius, and a disk pressed that far would cross the
    wall with the contact's normal turned round, thrown out on the other side."""
    pos, vel, spin, radius, m_in = d.pos, d.vel, d.spin, d.radius, d.inertial_mass
    coord, wcoord, pmax = d.coord, d.wcoord, d.pmax
    seg, wbody, bvel = w.seg, w.body, w.vel
    hist = p.wp_hist
    dt = params[L.DT]
    max_overlap = params[L.MAX_OVERLAP]
    beta_n = dashpot_beta(params, iparams)
    rolling = iparams[L.ROLLING_MODEL] == L.ROLLING_SPRING
    for k in range(lo, hi):
        i = p.wp_disk[k]
        s = p.wp_wall[k]
        out = wout[k]
        if k == lo or p.wp_disk[k - 1] != i:  # the disk's first: its count starts again
            wcoord[i] = 0
        qx, qy = segment_closest_point(pos[i, 0], pos[i, 1], seg[s, 0], seg[s, 1], seg[s, 2],
                                       seg[s, 3])
        dx = qx - pos[i, 0]
        dy = qy - pos[i, 1]
        dist = math.sqrt(dx * dx + dy * dy)
        overlap = radius[i] - dist
        if dist == 0.0:  # the centre on the wall: no normal is defined
            return i
        k_s = series(d.ks[i], w.ks[s])
        k_r = params[L.K_ROLL] * k_s * radius[i] * radius[i] if rolling else 0.0
        if overlap <= 0.0:
            lost, lost_r = separate(hist[k, L.H_FS], k_s,
                                    hist[k, L.H_MR] if rolling else 0.0, k_r)
            out[:] = 0.0
            out[L.WO_FRICTION] = lost
            hist[k, L.H_FS] = 0.0
            hist[k, L.H_FN] = 0.0
            if rolling:
                out[L.WO_ROLLING] = lost_r
                hist[k, L.H_MR] = 0.0
            continue
        if overlap > max_overlap * radius[i]:
            return i
        nx = dx / dist
        ny = dy / dist
        tx = -ny
        ty = nx
        arm_i = radius[i] - 0.5 * overlap
        dvx = vel[i, 0] - bvel[wbody[s], 0]
        dvy = vel[i, 1] - bvel[wbody[s], 1]
        vn = dvx * nx + dvy * ny
        if dist <= abs(vn) * dt:  # the centre within a step of the wall: it would cross it
            return i
        vt = dvx * tx + dvy * ty + spin[i] * arm_i
        k_n = series(d.kn[i], w.kn[s])
        fn_el, fn_tot, fs, m_roll, loss, visc, loss_r = touch(
            hist[k, L.H_FS], hist[k, L.H_MR] if rolling else 0.0, overlap, vn, vt, spin[i], k_n,
            k_s, k_r, min(d.mu[i], w.mu[s]), m_in[i], radius[i], dt, beta_n, rolling,
            params[L.MU_ROLL])
        hist[k, L.H_FS] = fs
        hist[k, L.H_FN] = fn_el
        if rolling:
            hist[k, L.H_MR] = m_roll
        out[L.WO_TOUCH] = 1.0
        out[L.WO_FX] = -fn_tot * nx + fs * tx
        out[L.WO_FY] = -fn_tot * ny + fs * ty
        out[L.WO_KN] = k_n
        out[L.WO_FRICTION] = loss
        out[L.WO_VISCOUS] = visc
        out[L.WO_ROLLING] = loss_r if rolling else 0.0
        out[L.WO_TORQUE] = arm_i * fs + m_roll
        out[L.WO_FN_EL] = fn_el
        out[L.WO_FN] = fn_tot
        out[L.WO_FS] = fs
        out[L.WO_KS] = k_s
        out[L.WO_M_ROLL] = m_roll
        out[L.WO_K_ROLL] = k_r
        coord[i] += 1
        wcoord[i] += 1
        if track:
            _raise_largest(pmax, i, fn_el)
    return -1


@jit
def wall_sums(w, p, wout, kbody, acc, sample, iparams, last):
    """What the disk-wall contacts (``wall_contacts``) add to the walls (``w.force``, each
    segment's), to each body's contact stiffness (``kbody``, for the servo), to the losses
    (``acc``) and, at the last step of a call, to the sample: in list order, as one pass over
    the contacts would."""
    rolling = iparams[L.ROLLING_MODEL] == L.ROLLING_SPRING
    for k in range(p.wp_count[0]):
        out = wout[k]
        acc[L.D_FRICTION] += out[L.WO_FRICTION]  # an open contact's lost spring energy too
        if rolling:
            acc[L.D_ROLLING] += out[L.WO_ROLLING]
        if out[L.WO_TOUCH] == 1.0:
            acc[L.D_VISCOUS] += out[L.WO_VISCOUS]
            s = p.wp_wall[k]
            w.force[s, 0] -= out[L.WO_FX]
            w.force[s, 1] -= out[L.WO_FY]
            kbody[w.body[s]] += out[L.WO_KN]
            if last:
                _sample_contact(sample, out[L.WO_FN_EL], out[L.WO_FN], out[L.WO_FS],
                                out[L.WO_KN], out[L.WO_KS], out[L.WO_M_ROLL], out[L.WO_K_ROLL])


@jit
def add_wall_forces(lo, hi, p, wout, force, torque):
    """The forces and moments of disk-wall contacts lo..hi-1 on their disks, in list order."""
    for k in range(lo, hi):
        if wout[k, L.WO_TOUCH] == 1.0:
            i = p.wp_disk[k]
            force[i, 0] += wout[k, L.WO_FX]
            force[i, 1] += wout[k, L.WO_FY]
            torque[i] += wout[k, L.WO_TORQUE]


@jit
def wall_forces(d, w, p, wout, kbody, acc, sample, params, iparams, last, track):
    """The disk-wall contacts of a step on one thread: ``wall_contacts`` over the whole list,
    then ``wall_sums`` and ``add_wall_forces``. Returns -1 or the disk whose overlap is too
    large."""
    n_wp = p.wp_count[0]
    bad = wall_contacts(np.int64(0), n_wp, d, w, p, wout, params, iparams, track)
    if bad >= 0:
        return bad
    wall_sums(w, p, wout, kbody, acc, sample, iparams, last)
    add_wall_forces(np.int64(0), n_wp, p, wout, d.force, d.torque)
    return -1


@jit
def largest_force_directions(n, d, w, p, params):
    """``pdir``: for each disk with a force-carrying contact (``pmax`` > 0), the unit normal of
    the first contact in list order (pairs by row, then disk-wall contacts) whose elastic normal
    force is ``pmax``, as the contact passes compute it (from i to j; from the disk to the
    wall): the contact a pass keeping the largest force one contact after another would keep.
    (0, 0) for the other disks. Run after the contact passes of a step, before the disks move.
    """
    pos, pmax, pdir = d.pos, d.pmax, d.pdir
    rowptr, col, hist = p.rowptr, p.col, p.hist
    period = params[L.PERIOD]
    found = np.zeros(n, np.bool_)
    for i in range(n):
        pdir[i, 0] = 0.0
        pdir[i, 1] = 0.0
        found[i] = not pmax[i] > 0.0
    for i in range(n):
        for k in range(rowptr[i], rowptr[i + 1]):
            fn = hist[k, L.H_FN]
            j = col[k]
            at_i = not found[i] and fn == pmax[i]
            at_j = not found[j] and fn == pmax[j]
            if at_i or at_j:
                dx = min_image(pos[j, 0] - pos[i, 0], period)
                dy = pos[j, 1] - pos[i, 1]
                inv = 1.0 / math.sqrt(dx * dx + dy * dy)
                for x, hit in ((i, at_i), (j, at_j)):
                    if hit:
                        pdir[x, 0] = dx * inv
                        pdir[x, 1] = dy * inv
                        found[x] = True
    seg = w.seg
    for k in range(p.wp_count[0]):
        i = p.wp_disk[k]
        if not found[i] and p.wp_hist[k, L.H_FN] == pmax[i]:
            s = p.wp_wall[k]
            qx, qy = segment_closest_point(pos[i, 0], pos[i, 1], seg[s, 0], seg[s, 1],
                                           seg[s, 2], seg[s, 3])
            dx = qx - pos[i, 0]
            dy = qy - pos[i, 1]
            dist = math.sqrt(dx * dx + dy * dy)
            pdir[i, 0] = dx / dist
            pdir[i, 1] = dy / dist
            found[i] = True
