"""The contact passes of a step: disk-disk pairs and disk-wall contacts, one contact core.

Both passes find each contact's geometry (normal, overlap, relative velocities, lever arms) and
hand it, with the contact's history row, to the same core: ``separate`` for a contact that
opened, ``touch`` for one that touches, which dispatches on the sub-models the scene names
(layout.MODELS), ``hold`` for a bonded pair (the bond sub-model; walls are never bonded). The
core takes and returns scalars only (an array crossing a call made once per contact costs more
than the law itself); each pass stores what it returns in the history row, blind to the
sub-models but for the columns they own. Each pass then adds forces, torques and contact counts
into the disk arrays, the largest normal force per disk where the step ``track``s it (a breakage
check or the end of a call reads it), friction, dashpot and rolling losses into an accumulator,
and (at the last step of a call) the contacts' share of the energy sample; ``add_stored_energy``
gives what a contact's springs hold. Sign conventions are those of ``kernels.contacts``.

The pair pass indexes its disks and pairs as unsigned integers (``ui``, ``uj``, ``uk``), which
numba need not allow to be negative: 7 % faster on the bench beds, with the same results bit for
bit (docs/performance.md).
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
def _keep_largest(i, fn_el, nx, ny, pmax, pdir):
    """Remember the largest normal force on disk i and the direction it acts along."""
    if fn_el > pmax[i]:
        pmax[i] = fn_el
        pdir[i, 0] = nx
        pdir[i, 1] = ny


@jit
def dashpot_beta(params, iparams):
    """The normal dashpot's fraction of critical damping under the damping sub-model (0: none)."""
    return params[L.BETA_N] if iparams[L.DAMPING_MODEL] == L.DAMPING_VISCOUS else 0.0


@jit
def pair_forces(lo, hi, split, d, p, halo, acc, sample, params, iparams, last, track):
    """Disk-disk contacts of CSR rows lo..hi-1 (``d`` DiskArrays, ``p`` PairArrays). Adds forces,
    torques, contact counts and (with ``track``) the largest normal force into the disk arrays
    for disks below ``split``, and into the halo arrays ``halo = (force, torque, coord, pmax,
    pdir)`` at index j - split for the partners j >= split (a thread's share of a parallel pass
    writes only its own rows directly), losses into ``acc``, and, at the last step of a call,
    the contacts' share of ``sample``. Returns -1, or the disk whose overlap is too large.
    Losses are summed locally and added to ``acc`` once: threads must not share a cache line.
    Without ``track`` (no breakage check reads this step's largest forces and the call goes on)
    ``pmax`` and ``pdir`` are left as zeroed: what a scene without breakage does not need.
    """
    pos, vel, spin, radius, m_in = d.pos, d.vel, d.spin, d.radius, d.inertial_mass
    force, torque, coord, pmax, pdir = d.force, d.torque, d.coord, d.pmax, d.pdir
    hforce, htorque, hcoord, hpmax, hpdir = halo
    rowptr, col, hist, mat = p.rowptr, p.col, p.hist, p.mat
    dt = params[L.DT]
    period = params[L.PERIOD]
    max_overlap = params[L.MAX_OVERLAP]
    beta_n = dashpot_beta(params, iparams)
    bonds = iparams[L.BONDS_MODEL] == L.BONDS_CONTACT
    rolling = iparams[L.ROLLING_MODEL] == L.ROLLING_SPRING
    mu_r = params[L.MU_ROLL]
    k_roll = params[L.K_ROLL]
    friction = 0.0
    viscous = 0.0
    roll_loss = 0.0
    released = 0.0
    bad = -1
    for i in range(lo, hi):
        if bad >= 0:
            break
        ui = np.uint64(i)
        for k in range(rowptr[ui], rowptr[ui + np.uint64(1)]):
            uk = np.uint64(k)
            j = col[uk]
            uj = np.uint64(j)
            dx = min_image(pos[uj, 0] - pos[ui, 0], period)
            dy = pos[uj, 1] - pos[ui, 1]
            dist = math.sqrt(dx * dx + dy * dy)
            overlap = radius[ui] + radius[uj] - dist
            bonded = bonds and hist[uk, L.H_BN] > 0.0
            if dist == 0.0:  # coincident centres: no normal is defined, and no sound state
                bad = i
                break
            if overlap <= 0.0 and not bonded:
                if hist[uk, L.H_FS] != 0.0 or (rolling and hist[uk, L.H_MR] != 0.0):
                    k_s = mat[uk, L.M_KS]
                    m_old, k_r = 0.0, 0.0
                    if rolling:
                        r_roll = rolling_radius(radius[ui], radius[uj])
                        m_old, k_r = hist[uk, L.H_MR], k_roll * k_s * r_roll * r_roll
                        hist[uk, L.H_MR] = 0.0
                    lost, lost_r = separate(hist[uk, L.H_FS], k_s, m_old, k_r)
                    friction += lost
                    roll_loss += lost_r
                    hist[uk, L.H_FS] = 0.0
                hist[uk, L.H_FN] = 0.0
                continue
            if overlap > max_overlap * min(radius[ui], radius[uj]):
                bad = i
                break
            inv = 1.0 / dist
            nx = dx * inv
            ny = dy * inv
            tx = -ny
            ty = nx
            arm_i = radius[ui] - 0.5 * overlap
            arm_j = radius[uj] - 0.5 * overlap
            dvx = vel[ui, 0] - vel[uj, 0]
            dvy = vel[ui, 1] - vel[uj, 1]
            vn = dvx * nx + dvy * ny
            vt = dvx * tx + dvy * ty + spin[ui] * arm_i + spin[uj] * arm_j
            k_n = mat[uk, L.M_KN]
            k_s = mat[uk, L.M_KS]
            m_eff = m_in[ui] * m_in[uj] / (m_in[ui] + m_in[uj]) if beta_n > 0.0 else 0.0
            m_roll = 0.0
            k_r = 0.0
            if bonded:
                broke, fn_el, fs, out = hold(hist[uk, L.H_FS], hist[uk, L.H_BN], hist[uk, L.H_BS],
                                             overlap, vt, k_n, k_s, mat[uk, L.M_MU], dt)
                if broke:
                    released += out
                    hist[uk, L.H_BN] = 0.0
                    hist[uk, L.H_BS] = 0.0
                    if fn_el == 0.0:  # pulled apart: an open contact now
                        hist[uk, L.H_FS] = 0.0
                        hist[uk, L.H_FN] = 0.0
                        continue
                fn_tot = fn_el
            else:
                r_roll = 0.0
                if rolling:
                    r_roll = rolling_radius(radius[ui], radius[uj])
                    k_r = k_roll * k_s * r_roll * r_roll
                fn_el, fn_tot, fs, m_roll, loss, visc, loss_r = touch(
                    hist[uk, L.H_FS], hist[uk, L.H_MR] if rolling else 0.0, overlap, vn, vt,
                    spin[ui] - spin[uj], k_n, k_s, k_r, mat[uk, L.M_MU], m_eff, r_roll, dt, beta_n,
                    rolling, mu_r)
                friction += loss
                viscous += visc
                if rolling:
                    roll_loss += loss_r
                    hist[uk, L.H_MR] = m_roll
            hist[uk, L.H_FS] = fs
            hist[uk, L.H_FN] = fn_el
            fx = -fn_tot * nx + fs * tx
            fy = -fn_tot * ny + fs * ty
            force[ui, 0] += fx
            force[ui, 1] += fy
            torque[ui] += arm_i * fs + m_roll  # m_roll = 0 without rolling resistance
            coord[ui] += 1
            if track:
                _keep_largest(i, fn_el, nx, ny, pmax, pdir)
            if j < split:
                force[uj, 0] -= fx
                force[uj, 1] -= fy
                torque[uj] += arm_j * fs - m_roll
                coord[uj] += 1
                if track:
                    _keep_largest(j, fn_el, nx, ny, pmax, pdir)
            else:
                h = j - split
                hforce[h, 0] -= fx
                hforce[h, 1] -= fy
                htorque[h] += arm_j * fs - m_roll
                hcoord[h] += 1
                if track:
                    _keep_largest(h, fn_el, nx, ny, hpmax, hpdir)
            if last:
                _sample_contact(sample, fn_el, fn_tot, fs, k_n, k_s, m_roll, k_r)
    acc[L.D_FRICTION] += friction
    acc[L.D_VISCOUS] += viscous
    acc[L.D_BONDS] += released
    acc[L.D_ROLLING] += roll_loss
    return bad


@jit
def wall_forces(d, w, p, kbody, acc, sample, params, iparams, last, track):
    """Disk-wall contacts; the wall is body j: flat, no spin, the velocity of its rigid body.
    Adds each contact's normal stiffness to ``kbody`` of its wall's body (for the servo) and the
    force on each segment to ``w.force``. Returns -1 or the disk whose overlap is too large."""
    pos, vel, spin, radius, m_in = d.pos, d.vel, d.spin, d.radius, d.inertial_mass
    force, torque, coord, wcoord, pmax, pdir = d.force, d.torque, d.coord, d.wcoord, d.pmax, d.pdir
    seg, wbody, bvel, wforce = w.seg, w.body, w.vel, w.force
    hist = p.wp_hist
    dt = params[L.DT]
    max_overlap = params[L.MAX_OVERLAP]
    beta_n = dashpot_beta(params, iparams)
    rolling = iparams[L.ROLLING_MODEL] == L.ROLLING_SPRING
    for k in range(p.wp_count[0]):
        i = p.wp_disk[k]
        s = p.wp_wall[k]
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
            acc[L.D_FRICTION] += lost
            hist[k, L.H_FS] = 0.0
            hist[k, L.H_FN] = 0.0
            if rolling:
                acc[L.D_ROLLING] += lost_r
                hist[k, L.H_MR] = 0.0
            continue
        if overlap > max_overlap * radius[i]:
            return i
        nx = dx / dist
        ny = dy / dist
        tx = -ny
        ty = nx
        arm_i = radius[i] - 0.5 * overlap
        b = wbody[s]
        dvx = vel[i, 0] - bvel[b, 0]
        dvy = vel[i, 1] - bvel[b, 1]
        vn = dvx * nx + dvy * ny
        vt = dvx * tx + dvy * ty + spin[i] * arm_i
        k_n = series(d.kn[i], w.kn[s])
        fn_el, fn_tot, fs, m_roll, loss, visc, loss_r = touch(
            hist[k, L.H_FS], hist[k, L.H_MR] if rolling else 0.0, overlap, vn, vt, spin[i], k_n,
            k_s, k_r, min(d.mu[i], w.mu[s]), m_in[i], radius[i], dt, beta_n, rolling,
            params[L.MU_ROLL])
        hist[k, L.H_FS] = fs
        hist[k, L.H_FN] = fn_el
        acc[L.D_FRICTION] += loss
        acc[L.D_VISCOUS] += visc
        if rolling:
            acc[L.D_ROLLING] += loss_r
            hist[k, L.H_MR] = m_roll
        fx = -fn_tot * nx + fs * tx
        fy = -fn_tot * ny + fs * ty
        force[i, 0] += fx
        force[i, 1] += fy
        torque[i] += arm_i * fs + m_roll
        wforce[s, 0] -= fx
        wforce[s, 1] -= fy
        kbody[b] += k_n
        coord[i] += 1
        wcoord[i] += 1
        if track:
            _keep_largest(i, fn_el, nx, ny, pmax, pdir)
        if last:
            _sample_contact(sample, fn_el, fn_tot, fs, k_n, k_s, m_roll, k_r)
    return -1
