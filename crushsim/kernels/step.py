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

With ``iparams[THREADS] = k > 1`` the contact pass and the update pass run on k of numba's
threads: contiguous blocks of disks (balanced by cost for the contacts), each thread writing
only its own block and a halo buffer for partners beyond it (``parallel_contact_forces``), so
there is no race and no shared force array; walls, rebuilds and breakage checks stay serial.

Energy integrals are kept as the step goes (layout.W_*, layout.D_*); the sample at the last step
of a call gives kinetic and strain energy at integer time so that their sum with the integrals is
the run's energy budget. Shapes: ``pos, vel, force`` (capacity, 2); disk arrays (capacity,);
``seg`` (n_walls, 4) as x0, y0, x1, y1; ``bvel, bdisp`` (n_bodies, 2); CSR ``rowptr`` (capacity+1,),
``col, fs, fn`` (pair capacity,); wall pairs ``wp_*`` (wall-pair capacity,), count in ``wp_count[0]``.
"""

import math

import numpy as np

from crushsim.kernels import layout as L
from crushsim.kernels._jit import jit
from crushsim.kernels.disks import counted_contacts, tensile_stress
from crushsim.kernels.forces import wall_forces
from crushsim.kernels.motion import boundary_work, cycle_loading, integrate, move_walls, servo
from crushsim.kernels.parallel import (balance, parallel_contact_forces, parallel_integrate,
                                       serial_contact_forces)
from crushsim.kernels.neighbours import (
    build_pairs,
    build_wall_pairs,
    carry_pair_history,
    carry_wall_history,
    min_image,
    pair_materials,
)



@jit
def rebuild(n, pos, radius, kn, ks, mu, pos_ref, n_walls, seg, bdisp, bdisp_ref, rowptr, col, fs,
            fn, bn, bs, kn_p, ks_p, mu_p, wp_count, wp_disk, wp_wall, wp_fs, wp_fn, skin, period,
            iparams):
    """Rebuild both neighbour lists, carry the shear history and bonds over, store the pair
    materials; bonded pairs that dropped out are counted in ``iparams[BONDS_LOST]``.

    Returns (code, needed): code DONE, or GROW_PAIRS / GROW_WALL_PAIRS with the capacity needed;
    on a GROW code the old lists are left as they were.
    """
    n_pairs = rowptr[n]
    rowptr_old = rowptr[: n + 1].copy()
    col_old = col[:n_pairs].copy()
    fs_old = fs[:n_pairs].copy()
    bn_old = bn[:n_pairs].copy()
    bs_old = bs[:n_pairs].copy()
    got = build_pairs(n, pos, radius, skin, rowptr, col, period)
    if got < 0:
        rowptr[: n + 1] = rowptr_old
        col[:n_pairs] = col_old
        return L.GROW_PAIRS, -got
    iparams[L.BONDS_LOST] += carry_pair_history(n, rowptr_old, col_old, fs_old, bn_old, bs_old,
                                                rowptr, col, fs, bn, bs)
    fn[:got] = 0.0
    pair_materials(n, rowptr, col, kn, ks, mu, kn_p, ks_p, mu_p)

    n_wp = wp_count[0]
    disk_old = wp_disk[:n_wp].copy()
    wall_old = wp_wall[:n_wp].copy()
    wfs_old = wp_fs[:n_wp].copy()
    got_w = build_wall_pairs(n, pos, radius, n_walls, seg, skin, wp_disk, wp_wall)
    if got_w < 0:
        wp_disk[:n_wp] = disk_old
        wp_wall[:n_wp] = wall_old
        return L.GROW_WALL_PAIRS, -got_w
    carry_wall_history(n_wp, disk_old, wall_old, wfs_old, got_w, wp_disk, wp_wall, wp_fs)
    wp_fn[:got_w] = 0.0
    wp_count[0] = got_w
    pos_ref[:n] = pos[:n]
    bdisp_ref[:] = bdisp
    return L.DONE, 0


@jit
def _largest_move2(lo, hi, pos, pos_ref, period):
    """Largest squared displacement since the last build over disks lo..hi-1, m^2."""
    disk = 0.0
    for i in range(lo, hi):
        dx = min_image(pos[i, 0] - pos_ref[i, 0], period)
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
def advance(n_steps, n, pos, vel, spin, force, torque, radius, mass, inertia, kn, ks, mu, coord,
            wcoord, pmax, pdir, strength, born, util,
            pos_ref, n_walls, seg, wkn, wks, wmu, wbody, wforce, bvel, bdisp, bdisp_ref,
            servo_axis, servo_force, servo_vmax, cycle,
            rowptr, col, fs, fn, bn, bs, kn_p, ks_p, mu_p, wp_count, wp_disk, wp_wall, wp_fs, wp_fn,
            params, iparams, energy, sample):
    """Advance up to ``n_steps`` steps. Returns (steps_done, code, info).

    code is layout.DONE, a GROW_* code (info = capacity needed; grow, rebuild, call again), an
    UNSTABLE_* code (info = the disk concerned), BREAK (info = how many disks meet the
    breakage criterion; ``util`` says which), or TURN (a cyclically loaded body reversed). The step that meets an instability is not
    integrated, so the state returned is the last sound one plus its forces; the step that
    finds a break is completed, so no contact is ever updated twice.
    """
    dt = params[L.DT]
    skin = params[L.SKIN]
    max_overlap = params[L.MAX_OVERLAP]
    beta_n = params[L.BETA_N]
    period = params[L.PERIOD]
    chunks = iparams[L.THREADS]
    size = n if chunks > 1 else 1  # the per-thread buffers, allocated once a call
    fbuf = np.zeros((chunks, size, 2))
    tbuf = np.zeros((chunks, size))
    cbuf = np.zeros((chunks, size), np.int64)
    pbuf = np.zeros((chunks, size))
    dbuf = np.zeros((chunks, size, 2))
    abuf = np.zeros((chunks, L.N_ENERGY))
    sbuf = np.zeros((chunks, L.N_SAMPLE))
    bounds = np.zeros(chunks + 1, np.int64)
    moved2 = _largest_move2(0, n, pos, pos_ref, period)  # then kept up to date by the update
    for step in range(n_steps):
        last = step == n_steps - 1
        if _needs_rebuild(moved2, bdisp, bdisp_ref, skin):
            code, needed = rebuild(n, pos, radius, kn, ks, mu, pos_ref, n_walls, seg, bdisp,
                                   bdisp_ref, rowptr, col, fs, fn, bn, bs, kn_p, ks_p, mu_p,
                                   wp_count, wp_disk, wp_wall, wp_fs, wp_fn, skin, period,
                                   iparams)
            if code != L.DONE:
                return step, code, needed
            iparams[L.REBUILDS] += 1
            moved2 = 0.0
            if chunks > 1:
                balance(n, chunks, rowptr, coord, bounds)
        wforce[:n_walls] = 0.0
        if last:
            sample[:] = 0.0
        if chunks > 1:
            if step % 100 == 0:  # and after each rebuild
                balance(n, chunks, rowptr, coord, bounds)
            bad = parallel_contact_forces(n, chunks, bounds, pos, vel, spin, force, torque,
                                          radius, mass, kn_p, ks_p, mu_p, coord, wcoord, pmax,
                                          pdir, rowptr, col, fs, fn, bn, bs, energy, sample, dt,
                                          beta_n, max_overlap, last, period, fbuf, tbuf, cbuf,
                                          pbuf, dbuf, abuf, sbuf)
        else:
            bad = serial_contact_forces(n, pos, vel, spin, force, torque, radius, mass, kn_p,
                                        ks_p, mu_p, coord, wcoord, pmax, pdir, rowptr, col, fs, fn,
                                        bn, bs, energy, sample, dt, beta_n, max_overlap, last, period)
        if bad >= 0:
            return step, L.UNSTABLE_OVERLAP, bad
        kbody = np.zeros(bvel.shape[0])
        bad = wall_forces(wp_count, wp_disk, wp_wall, wp_fs, wp_fn, seg, wkn, wks, wmu, wbody,
                          bvel, wforce, kbody, pos, vel, spin, radius, mass, kn, ks, mu, force,
                          torque, coord, wcoord, pmax, pdir, energy, sample, dt, beta_n,
                          max_overlap, last)
        if bad >= 0:
            return step, L.UNSTABLE_OVERLAP, bad
        # boundary work by the trapezoidal rule, exact for a linear spring: F(t) acts over half
        # of the step before t (at the walls' velocity then) and half of the one after it
        energy[L.W_BOUNDARY] += boundary_work(n_walls, wbody, wforce, bvel, 0.5 * dt)
        if iparams[L.SERVO_ON] == 1:
            servo(n_walls, wbody, wforce, kbody, bvel, servo_axis, servo_force, servo_vmax,
                  params[L.SERVO_GAIN], dt)
        turns = 0
        if iparams[L.CYCLIC_ON] == 1:
            turns = cycle_loading(n_walls, wbody, wforce, bvel, cycle)
        # friction and dashpot losses of this step belong to the motion up to t, boundary,
        # gravity and damping work to the motion from t to t + dt: the sample sits between them
        if last:
            sample[L.N_SAMPLE_OWN :] = energy
        energy[L.W_BOUNDARY] += boundary_work(n_walls, wbody, wforce, bvel, 0.5 * dt)
        if chunks > 1:
            bad, moved2 = parallel_integrate(n, chunks, pos, vel, spin, force, torque, mass,
                                             inertia, pos_ref, params, iparams, energy, sample,
                                             last, abuf, sbuf)
        else:
            bad, moved2 = integrate(0, n, pos, vel, spin, force, torque, mass, inertia, pos_ref,
                                    params[L.GX], params[L.GY], params[L.ALPHA], dt, energy,
                                    sample, last, period, iparams[L.DRIVEN],
                                    params[L.DRIVEN_FX], params[L.DRIVEN_FY],
                                    params[L.DRIVEN_VX], 0.5 * skin)
        if bad >= 0:
            return step, L.UNSTABLE_NAN, bad
        move_walls(n_walls, seg, wbody, bvel, bdisp, dt)
        # --- breakage: flag the disks the forces of this step overload -------------------------
        now = iparams[L.STEP0] + step
        if iparams[L.BREAK_ON] == 1 and now % iparams[L.CHECK_EVERY] == 0:
            over = breakage_check(n, radius, coord, wcoord, pmax, strength, born, util, now,
                                  iparams, params[L.MIN_BREAK_RADIUS])
            if over > 0:
                return step + 1, L.BREAK, over
        if turns > 0:
            return step + 1, L.TURN, turns
    return n_steps, L.DONE, 0
