"""The step loop: one compiled call advances many steps and returns at events.

Per step, in order (leapfrog / central differences, Cundall & Strack 1979):

1. rebuild the neighbour lists if a disk has moved more than half the skin, or a disk and a
   wall together more than the skin, since the last build (history carried over);
2. contact forces at x(t) from the disk-disk and disk-wall lists, with velocities v(t - dt/2);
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
from numba import prange

from crushsim.kernels._jit import jit, jit_parallel
from crushsim.kernels.contacts import contact_response, series, spring_energy
from crushsim.kernels.neighbours import (
    build_pairs,
    build_wall_pairs,
    carry_pair_history,
    carry_wall_history,
    min_image,
    pair_materials,
    segment_closest_point,
)


@jit
def rebuild(n, pos, radius, kn, ks, mu, pos_ref, n_walls, seg, bdisp, bdisp_ref, rowptr, col, fs,
            fn, kn_p, ks_p, mu_p, wp_count, wp_disk, wp_wall, wp_fs, wp_fn, skin, period):
    """Rebuild both neighbour lists, carry the shear history over, store the pair materials.

    Returns (code, needed): code DONE, or GROW_PAIRS / GROW_WALL_PAIRS with the capacity needed;
    on a GROW code the old lists are left as they were.
    """
    n_pairs = rowptr[n]
    rowptr_old = rowptr[: n + 1].copy()
    col_old = col[:n_pairs].copy()
    fs_old = fs[:n_pairs].copy()
    got = build_pairs(n, pos, radius, skin, rowptr, col, period)
    if got < 0:
        rowptr[: n + 1] = rowptr_old
        col[:n_pairs] = col_old
        return L.GROW_PAIRS, -got
    carry_pair_history(n, rowptr_old, col_old, fs_old, rowptr, col, fs)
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
def _sample_contact(sample, fn_el, fn, fs, k_n, k_s):
    """Add one force-carrying contact to the instantaneous sample."""
    sample[L.E_STRAIN_N] += spring_energy(fn_el, k_n)
    sample[L.E_STRAIN_S] += spring_energy(fs, k_s)
    sample[L.SUM_CONTACT] += math.sqrt(fn * fn + fs * fs)
    sample[L.N_CONTACTS] += 1.0


@jit
def _keep_largest(i, fn_el, nx, ny, pmax, pdir):
    """Remember the largest normal force on disk i and the direction it acts along."""
    if fn_el > pmax[i]:
        pmax[i] = fn_el
        pdir[i, 0] = nx
        pdir[i, 1] = ny


@jit
def breakage_check(n, radius, coord, wcoord, pmax, strength, born, util, step, iparams, min_radius):
    """Brazilian criterion (Lobo-Guerrero & Vallejo 2005): a disk with at most MAX_COORD
    force-carrying contacts, of radius >= the comminution limit and older than FRAGMENT_DELAY
    steps, is loaded to ``util = sigma_t / sigma_max`` with sigma_t = 2 P / (pi D L), P its
    largest normal contact force, D = 2 r, L = 1 m. ``util`` is 0 for a disk that may not
    break. Returns the number of disks with util > 1."""
    over = 0
    for i in range(n):
        c = coord[i] if iparams[L.COUNT_WALLS] == 1 else coord[i] - wcoord[i]
        util[i] = 0.0
        if (c <= iparams[L.MAX_COORD] and radius[i] >= min_radius
                and step - born[i] >= iparams[L.FRAGMENT_DELAY]):
            sigma_t = 2.0 * pmax[i] / (math.pi * 2.0 * radius[i])
            util[i] = sigma_t / strength[i]
            if util[i] > 1.0:
                over += 1
    return over


@jit
def pair_forces(lo, hi, split, pos, vel, spin, radius, mass, kn_p, ks_p, mu_p, rowptr, col, fs,
                fn, force, torque, coord, pmax, pdir, hforce, htorque, hcoord, hpmax, hpdir, acc,
                sample, dt, beta_n, max_overlap, last, period):
    """Disk-disk contacts of CSR rows lo..hi-1. Adds forces, torques, contact counts and the
    largest normal force into ``force, torque, coord, pmax, pdir`` for disks below ``split``,
    and into the halo arrays ``h*`` at index j - split for the partners j >= split (a thread's
    share of a parallel pass writes only its own rows directly), slip and dashpot losses into
    ``acc``, and, at the last step of a call, the contacts' share of ``sample``. Returns -1, or
    the disk whose overlap is too large. Losses are summed locally and added to ``acc`` once:
    threads must not share a cache line.
    """
    friction = 0.0
    viscous = 0.0
    bad = -1
    for i in range(lo, hi):
        if bad >= 0:
            break
        for k in range(rowptr[i], rowptr[i + 1]):
            j = col[k]
            dx = min_image(pos[j, 0] - pos[i, 0], period)
            dy = pos[j, 1] - pos[i, 1]
            dist = math.sqrt(dx * dx + dy * dy)
            overlap = radius[i] + radius[j] - dist
            if overlap <= 0.0 or dist == 0.0:
                # the contact opened: the energy left in its shear spring is lost
                if fs[k] != 0.0:
                    friction += spring_energy(fs[k], ks_p[k])
                    fs[k] = 0.0
                fn[k] = 0.0
                continue
            if overlap > max_overlap * min(radius[i], radius[j]):
                bad = i
                break
            inv = 1.0 / dist
            nx = dx * inv
            ny = dy * inv
            tx = -ny
            ty = nx
            arm_i = radius[i] - 0.5 * overlap
            arm_j = radius[j] - 0.5 * overlap
            dvx = vel[i, 0] - vel[j, 0]
            dvy = vel[i, 1] - vel[j, 1]
            vn = dvx * nx + dvy * ny
            vt = dvx * tx + dvy * ty + spin[i] * arm_i + spin[j] * arm_j
            k_n = kn_p[k]
            k_s = ks_p[k]
            m_eff = mass[i] * mass[j] / (mass[i] + mass[j]) if beta_n > 0.0 else 0.0
            fn_el, fn_tot, fs_new, loss, visc = contact_response(
                overlap, vn, vt, fs[k], k_n, k_s, mu_p[k], beta_n, m_eff, dt)
            friction += loss
            viscous += visc
            fs[k] = fs_new
            fn[k] = fn_el
            fx = -fn_tot * nx + fs_new * tx
            fy = -fn_tot * ny + fs_new * ty
            force[i, 0] += fx
            force[i, 1] += fy
            torque[i] += arm_i * fs_new
            coord[i] += 1
            _keep_largest(i, fn_el, nx, ny, pmax, pdir)
            if j < split:
                force[j, 0] -= fx
                force[j, 1] -= fy
                torque[j] += arm_j * fs_new
                coord[j] += 1
                _keep_largest(j, fn_el, nx, ny, pmax, pdir)
            else:
                h = j - split
                hforce[h, 0] -= fx
                hforce[h, 1] -= fy
                htorque[h] += arm_j * fs_new
                hcoord[h] += 1
                _keep_largest(h, fn_el, nx, ny, hpmax, hpdir)
            if last:
                _sample_contact(sample, fn_el, fn_tot, fs_new, k_n, k_s)
    acc[L.D_FRICTION] += friction
    acc[L.D_VISCOUS] += viscous
    return bad


@jit
def wall_forces(wp_count, wp_disk, wp_wall, wp_fs, wp_fn, seg, wkn, wks, wmu, wbody, bvel, wforce,
                kbody, pos, vel, spin, radius, mass, kn, ks, mu, force, torque, coord, wcoord,
                pmax, pdir, acc, sample, dt, beta_n, max_overlap, last):
    """Disk-wall contacts; the wall is body j: no spin, the velocity of its rigid body. Adds
    each contact's normal stiffness to ``kbody`` of its wall's body (for the servo). Returns -1
    or the disk whose overlap is too large."""
    for k in range(wp_count[0]):
        i = wp_disk[k]
        w = wp_wall[k]
        qx, qy = segment_closest_point(pos[i, 0], pos[i, 1], seg[w, 0], seg[w, 1], seg[w, 2], seg[w, 3])
        dx = qx - pos[i, 0]
        dy = qy - pos[i, 1]
        dist = math.sqrt(dx * dx + dy * dy)
        overlap = radius[i] - dist
        if overlap <= 0.0 or dist == 0.0:
            acc[L.D_FRICTION] += spring_energy(wp_fs[k], series(ks[i], wks[w]))
            wp_fs[k] = 0.0
            wp_fn[k] = 0.0
            continue
        if overlap > max_overlap * radius[i]:
            return i
        nx = dx / dist
        ny = dy / dist
        tx = -ny
        ty = nx
        arm_i = radius[i] - 0.5 * overlap
        b = wbody[w]
        dvx = vel[i, 0] - bvel[b, 0]
        dvy = vel[i, 1] - bvel[b, 1]
        vn = dvx * nx + dvy * ny
        vt = dvx * tx + dvy * ty + spin[i] * arm_i
        k_n = series(kn[i], wkn[w])
        k_s = series(ks[i], wks[w])
        fn_el, fn_tot, fs_new, loss, visc = contact_response(
            overlap, vn, vt, wp_fs[k], k_n, k_s, min(mu[i], wmu[w]), beta_n, mass[i], dt)
        acc[L.D_FRICTION] += loss
        acc[L.D_VISCOUS] += visc
        wp_fs[k] = fs_new
        wp_fn[k] = fn_el
        fx = -fn_tot * nx + fs_new * tx
        fy = -fn_tot * ny + fs_new * ty
        force[i, 0] += fx
        force[i, 1] += fy
        torque[i] += arm_i * fs_new
        wforce[w, 0] -= fx
        wforce[w, 1] -= fy
        kbody[b] += k_n
        coord[i] += 1
        wcoord[i] += 1
        _keep_largest(i, fn_el, nx, ny, pmax, pdir)
        if last:
            _sample_contact(sample, fn_el, fn_tot, fs_new, k_n, k_s)
    return -1


@jit
def servo(n_walls, wbody, wforce, kbody, bvel, servo_axis, servo_force, servo_vmax, gain, dt):
    """PFC-style servo: a body with a servo axis a (unit, pointing into the sample) moves along
    a at v = G (F_target - F), F = -(force of the disks on the body) . a, G = gain / (k dt) with
    k the sum of its contacts' normal stiffnesses, |v| capped at its maximum speed; with no
    contact it closes in at the cap. The velocity across the axis is left as prescribed."""
    n_bodies = bvel.shape[0]
    fx = np.zeros(n_bodies)
    fy = np.zeros(n_bodies)
    for w in range(n_walls):
        fx[wbody[w]] += wforce[w, 0]
        fy[wbody[w]] += wforce[w, 1]
    for b in range(n_bodies):
        ax = servo_axis[b, 0]
        ay = servo_axis[b, 1]
        if ax == 0.0 and ay == 0.0:
            continue
        measured = -(fx[b] * ax + fy[b] * ay)
        vmax = servo_vmax[b]
        v = vmax
        if kbody[b] > 0.0:
            v = gain * (servo_force[b] - measured) / (kbody[b] * dt)
            v = min(vmax, max(-vmax, v))
        along = bvel[b, 0] * ax + bvel[b, 1] * ay
        bvel[b, 0] += (v - along) * ax
        bvel[b, 1] += (v - along) * ay


@jit
def boundary_work(n_walls, wbody, wforce, bvel, dt):
    """Work the walls do on the disks as they move by bvel dt, from t to t + dt, J."""
    work = 0.0
    for w in range(n_walls):
        b = wbody[w]
        work -= (wforce[w, 0] * bvel[b, 0] + wforce[w, 1] * bvel[b, 1]) * dt
    return work


@jit
def integrate(lo, hi, pos, vel, spin, force, torque, mass, inertia, pos_ref, gx, gy, alpha, dt,
              acc, sample, last, period):
    """Local damping and the leapfrog update of disks lo..hi-1; damping and gravity work into
    ``acc``, kinetic energy and unbalanced force into ``sample`` at the last step.
    Returns (-1, or the disk whose velocity became NaN or infinite, left un-updated; the largest
    squared displacement since the last neighbour-list build, m^2)."""
    damping = 0.0
    gravity = 0.0
    moved2 = 0.0
    bad = -1
    for i in range(lo, hi):
        fx = force[i, 0] + mass[i] * gx
        fy = force[i, 1] + mass[i] * gy
        tq = torque[i]
        if last:
            sample[L.SUM_UNBALANCED] += math.sqrt(fx * fx + fy * fy)
        dfx = 0.0
        dfy = 0.0
        dtq = 0.0
        if alpha > 0.0:
            dfx = -alpha * abs(fx) * np.sign(vel[i, 0])
            dfy = -alpha * abs(fy) * np.sign(vel[i, 1])
            dtq = -alpha * abs(tq) * np.sign(spin[i])
            fx += dfx
            fy += dfy
            tq += dtq
        ax = fx / mass[i]
        ay = fy / mass[i]
        aw = tq / inertia[i]
        if last:
            ux = vel[i, 0] + 0.5 * ax * dt
            uy = vel[i, 1] + 0.5 * ay * dt
            uw = spin[i] + 0.5 * aw * dt
            sample[L.E_KIN_TRANS] += 0.5 * mass[i] * (ux * ux + uy * uy)
            sample[L.E_KIN_ROT] += 0.5 * inertia[i] * uw * uw
        vx = vel[i, 0] + ax * dt
        vy = vel[i, 1] + ay * dt
        w = spin[i] + aw * dt
        if not (math.isfinite(vx) and math.isfinite(vy) and math.isfinite(w)):
            bad = i
            break
        if alpha > 0.0:
            # work of the damping force over the step, with the mid-step velocity
            # (v(t - dt/2) + v(t + dt/2)) / 2 that the leapfrog kinetic energy change uses
            damping -= 0.5 * (dfx * (vx + vel[i, 0]) + dfy * (vy + vel[i, 1])
                              + dtq * (w + spin[i])) * dt
        gravity += mass[i] * (gx * vx + gy * vy) * dt
        vel[i, 0] = vx
        vel[i, 1] = vy
        spin[i] = w
        pos[i, 0] += vx * dt
        pos[i, 1] += vy * dt
        if period > 0.0:  # back into [0, period)
            if pos[i, 0] < 0.0:
                pos[i, 0] += period
            elif pos[i, 0] >= period:
                pos[i, 0] -= period
        ex = min_image(pos[i, 0] - pos_ref[i, 0], period)
        ey = pos[i, 1] - pos_ref[i, 1]
        moved2 = max(moved2, ex * ex + ey * ey)
    acc[L.D_DAMPING] += damping
    acc[L.W_GRAVITY] += gravity
    return bad, moved2


@jit
def move_walls(n_walls, seg, wbody, bvel, bdisp, dt):
    """Walls move rigidly with the velocity of their body."""
    for w in range(n_walls):
        b = wbody[w]
        seg[w, 0] += bvel[b, 0] * dt
        seg[w, 1] += bvel[b, 1] * dt
        seg[w, 2] += bvel[b, 0] * dt
        seg[w, 3] += bvel[b, 1] * dt
    for b in range(bvel.shape[0]):
        bdisp[b, 0] += bvel[b, 0] * dt
        bdisp[b, 1] += bvel[b, 1] * dt


@jit
def serial_contact_forces(n, pos, vel, spin, force, torque, radius, mass, kn_p, ks_p, mu_p, coord,
                           wcoord, pmax, pdir, rowptr, col, fs, fn, energy, sample, dt, beta_n,
                           max_overlap, last, period):
    force[:n] = 0.0
    torque[:n] = 0.0
    coord[:n] = 0
    wcoord[:n] = 0
    pmax[:n] = 0.0
    return pair_forces(0, n, n, pos, vel, spin, radius, mass, kn_p, ks_p, mu_p, rowptr, col, fs, fn,
                       force, torque, coord, pmax, pdir, force, torque, coord, pmax, pdir, energy,
                       sample, dt, beta_n, max_overlap, last, period)


@jit
def balance(n, chunks, rowptr, coord, bounds):
    """Row blocks of about equal cost for the parallel contact pass: a row costs its pairs plus
    three more for each force-carrying contact of its disk at the last step (a pair in contact
    costs several times one that is not)."""
    total = 0.0
    for i in range(n):
        total += (rowptr[i + 1] - rowptr[i]) + 3.0 * coord[i]
    bounds[0] = 0
    c = 1
    acc = 0.0
    for i in range(n):
        acc += (rowptr[i + 1] - rowptr[i]) + 3.0 * coord[i]
        while c < chunks and acc >= c * total / chunks:
            bounds[c] = i + 1
            c += 1
    while c <= chunks:
        bounds[c] = n
        c += 1


@jit_parallel
def parallel_contact_forces(n, chunks, bounds, pos, vel, spin, force, torque, radius, mass, kn_p,
                            ks_p, mu_p, coord, wcoord, pmax, pdir, rowptr, col, fs, fn, energy,
                            sample, dt, beta_n, max_overlap, last, period, fbuf, tbuf, cbuf, pbuf,
                            dbuf, abuf, sbuf):
    """``pair_forces`` on ``chunks`` threads without races. Chunk c takes the contiguous block
    of CSR rows [lo, hi) holding about 1/chunks of the pairs; it alone writes the global arrays
    of disks lo..hi-1 (it zeroes them first), and its partners j >= hi go to its own halo
    buffers (``fbuf`` etc., first axis the chunk), added in afterwards. As rows hold j > i, no
    chunk ever writes below its own block. With the disks sorted spatially the halos span a few
    hundred disks. Same results as the serial pass within round-off (sums grouped by chunk)."""
    bad = np.full(chunks, -1, np.int64)
    width = np.zeros(chunks, np.int64)
    for c in prange(chunks):
        lo = bounds[c]
        hi = bounds[c + 1]
        force[lo:hi] = 0.0
        torque[lo:hi] = 0.0
        coord[lo:hi] = 0
        wcoord[lo:hi] = 0
        pmax[lo:hi] = 0.0
        top = hi
        for k in range(rowptr[lo], rowptr[hi]):
            top = max(top, col[k] + 1)
        width[c] = top - hi
        fbuf[c, : width[c]] = 0.0
        tbuf[c, : width[c]] = 0.0
        cbuf[c, : width[c]] = 0
        pbuf[c, : width[c]] = 0.0
        abuf[c] = 0.0
        sbuf[c] = 0.0
        bad[c] = pair_forces(lo, hi, hi, pos, vel, spin, radius, mass, kn_p, ks_p, mu_p, rowptr, col,
                             fs, fn, force, torque, coord, pmax, pdir, fbuf[c], tbuf[c], cbuf[c],
                             pbuf[c], dbuf[c], abuf[c], sbuf[c], dt, beta_n, max_overlap, last,
                             period)
    for c in range(chunks):
        hi = bounds[c + 1]
        for h in range(width[c]):
            j = hi + h
            force[j, 0] += fbuf[c, h, 0]
            force[j, 1] += fbuf[c, h, 1]
            torque[j] += tbuf[c, h]
            coord[j] += cbuf[c, h]
            if pbuf[c, h] > pmax[j]:
                pmax[j] = pbuf[c, h]
                pdir[j, 0] = dbuf[c, h, 0]
                pdir[j, 1] = dbuf[c, h, 1]
        energy += abuf[c]
        sample[: L.N_SAMPLE_OWN] += sbuf[c, : L.N_SAMPLE_OWN]
    return bad.max()


@jit_parallel
def parallel_integrate(n, chunks, pos, vel, spin, force, torque, mass, inertia, pos_ref, params,
                       energy, sample, last, abuf, sbuf):
    """``integrate`` on ``chunks`` threads, each over a block of disks with its own energy and
    sample accumulators, summed afterwards."""
    bad = np.full(chunks, -1, np.int64)
    moved2 = np.zeros(chunks)
    for c in prange(chunks):
        abuf[c] = 0.0
        sbuf[c] = 0.0
        bad[c], moved2[c] = integrate(c * n // chunks, (c + 1) * n // chunks, pos, vel, spin,
                                      force, torque, mass, inertia, pos_ref, params[L.GX],
                                      params[L.GY], params[L.ALPHA], params[L.DT], abuf[c],
                                      sbuf[c], last, params[L.PERIOD])
    for c in range(chunks):
        energy += abuf[c]
        sample[: L.N_SAMPLE_OWN] += sbuf[c, : L.N_SAMPLE_OWN]
    return bad.max(), moved2.max()


@jit
def advance(n_steps, n, pos, vel, spin, force, torque, radius, mass, inertia, kn, ks, mu, coord,
            wcoord, pmax, pdir, strength, born, util,
            pos_ref, n_walls, seg, wkn, wks, wmu, wbody, wforce, bvel, bdisp, bdisp_ref,
            servo_axis, servo_force, servo_vmax,
            rowptr, col, fs, fn, kn_p, ks_p, mu_p, wp_count, wp_disk, wp_wall, wp_fs, wp_fn,
            params, iparams, energy, sample):
    """Advance up to ``n_steps`` steps. Returns (steps_done, code, info).

    code is layout.DONE, a GROW_* code (info = capacity needed; grow, rebuild, call again), an
    UNSTABLE_* code (info = the disk concerned), or BREAK (info = how many disks meet the
    breakage criterion; ``util`` says which). The step that meets an instability is not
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
                                   bdisp_ref, rowptr, col, fs, fn, kn_p, ks_p, mu_p, wp_count,
                                   wp_disk, wp_wall, wp_fs, wp_fn, skin, period)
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
                                          pdir, rowptr, col, fs, fn, energy, sample, dt, beta_n,
                                          max_overlap, last, period, fbuf, tbuf, cbuf, pbuf, dbuf,
                                          abuf, sbuf)
        else:
            bad = serial_contact_forces(n, pos, vel, spin, force, torque, radius, mass, kn_p,
                                        ks_p, mu_p, coord, wcoord, pmax, pdir, rowptr, col, fs, fn,
                                        energy, sample, dt, beta_n, max_overlap, last, period)
        if bad >= 0:
            return step, L.UNSTABLE_OVERLAP, bad
        kbody = np.zeros(bvel.shape[0])
        bad = wall_forces(wp_count, wp_disk, wp_wall, wp_fs, wp_fn, seg, wkn, wks, wmu, wbody,
                          bvel, wforce, kbody, pos, vel, spin, radius, mass, kn, ks, mu, force,
                          torque, coord, wcoord, pmax, pdir, energy, sample, dt, beta_n,
                          max_overlap, last)
        if bad >= 0:
            return step, L.UNSTABLE_OVERLAP, bad
        if iparams[L.SERVO_ON] == 1:
            servo(n_walls, wbody, wforce, kbody, bvel, servo_axis, servo_force, servo_vmax,
                  params[L.SERVO_GAIN], dt)
        w_boundary = boundary_work(n_walls, wbody, wforce, bvel, dt)
        # friction and dashpot losses of this step belong to the motion up to t, boundary,
        # gravity and damping work to the motion from t to t + dt: the sample sits between them
        if last:
            sample[L.N_SAMPLE_OWN :] = energy
        energy[L.W_BOUNDARY] += w_boundary
        if chunks > 1:
            bad, moved2 = parallel_integrate(n, chunks, pos, vel, spin, force, torque, mass,
                                             inertia, pos_ref, params, energy, sample, last,
                                             abuf, sbuf)
        else:
            bad, moved2 = integrate(0, n, pos, vel, spin, force, torque, mass, inertia, pos_ref,
                                    params[L.GX], params[L.GY], params[L.ALPHA], dt, energy,
                                    sample, last, period)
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
    return n_steps, L.DONE, 0
