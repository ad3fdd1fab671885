"""The contact passes of a step: disk-disk pairs and disk-wall contacts.

Each adds forces, torques, contact counts and the largest normal force per disk, friction and
dashpot losses into an accumulator, and (at the last step of a call) the contacts' share of the
energy sample. Sign conventions are those of ``kernels.contacts``.
"""

import math

from crushsim.kernels import layout as L
from crushsim.kernels._jit import jit
from crushsim.kernels.contacts import (bond_response, break_bond, contact_response, series,
                                      spring_energy)
from crushsim.kernels.neighbours import min_image, segment_closest_point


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
def pair_forces(lo, hi, split, pos, vel, spin, radius, mass, kn_p, ks_p, mu_p, rowptr, col, fs,
                fn, bn, bs, force, torque, coord, pmax, pdir, hforce, htorque, hcoord, hpmax, hpdir,
                acc, sample, dt, beta_n, max_overlap, last, period):
    """Disk-disk contacts of CSR rows lo..hi-1. Adds forces, torques, contact counts and the
    largest normal force into ``force, torque, coord, pmax, pdir`` for disks below ``split``,
    and into the halo arrays ``h*`` at index j - split for the partners j >= split (a thread's
    share of a parallel pass writes only its own rows directly), slip and dashpot losses into
    ``acc``, and, at the last step of a call, the contacts' share of ``sample``. Returns -1, or
    the disk whose overlap is too large. Losses are summed locally and added to ``acc`` once:
    threads must not share a cache line.

    Bonds (``bn, bs`` non-empty): a pair with ``bn[k] > 0`` is bonded (``bond_response``: tension
    allowed, no slip) until its tension exceeds ``bn[k]`` or its shear force ``bs[k]``; then the
    bond is gone for good (``bn = bs = 0``), the step's forces are those of an ordinary contact
    (``break_bond``) and the spring energy released goes to D_BONDS.
    """
    friction = 0.0
    viscous = 0.0
    released = 0.0
    has_bonds = bn.shape[0] > 0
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
            bonded = has_bonds and bn[k] > 0.0
            if dist == 0.0:  # coincident centres: no normal is defined, and no sound state
                bad = i
                break
            if overlap <= 0.0 and not bonded:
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
            if bonded:
                fn_el, fs_new = bond_response(overlap, vt, fs[k], k_n, k_s, dt)
                if -fn_el > bn[k] or abs(fs_new) > bs[k]:
                    fn_el, fs_new, energy_out = break_bond(fn_el, fs_new, k_n, k_s, mu_p[k])
                    released += energy_out
                    bn[k] = 0.0
                    bs[k] = 0.0
                    if fn_el == 0.0:  # pulled apart: an open contact now
                        fs[k] = 0.0
                        fn[k] = 0.0
                        continue
                fn_tot = fn_el
            else:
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
    acc[L.D_BONDS] += released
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
        if dist == 0.0:  # the centre on the wall: no normal is defined
            return i
        if overlap <= 0.0:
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
