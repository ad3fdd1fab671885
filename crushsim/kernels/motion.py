"""Motion within a step: the leapfrog update of the disks, the walls' servo and rigid motion,
and the work the walls do.
"""

import math

import numpy as np

from crushsim.kernels import layout as L
from crushsim.kernels._jit import jit
from crushsim.kernels.neighbours import min_image


@jit
def integrate(lo, hi, d, params, iparams, acc, sample, last):
    """Local damping and the leapfrog update of disks lo..hi-1 (``d`` DiskArrays); damping and
    gravity work into ``acc``, kinetic energy and unbalanced force into ``sample`` at the last
    step.

    The driven disk (a wheel; row ``iparams[DRIVEN]``, -1: none) also carries the force
    ``params[DRIVEN_FX, DRIVEN_FY]``, N, and, unless ``params[DRIVEN_VX]`` is NaN, has its x
    velocity held at that value (m/s) by whatever force that takes; the work of both goes to
    W_BOUNDARY. It spins freely.
    Returns (-1, or the disk whose velocity became NaN or infinite or would carry it more than
    half the skin in one step, past contacts the neighbour list cannot see coming, left
    un-updated; the largest squared displacement since the last neighbour-list build, m^2).
    The disks are indexed as unsigned integers, as in the pair pass (kernels.forces)."""
    pos, vel, spin, force, torque = d.pos, d.vel, d.spin, d.force, d.torque
    mass, m_in, inertia, pos_ref = d.mass, d.inertial_mass, d.inertia, d.pos_ref
    gx, gy, alpha, dt = params[L.GX], params[L.GY], params[L.ALPHA], params[L.DT]
    period = params[L.PERIOD]
    driven = iparams[L.DRIVEN]
    drive_fx, drive_fy, drive_vx = params[L.DRIVEN_FX], params[L.DRIVEN_FY], params[L.DRIVEN_VX]
    max_move = 0.5 * params[L.SKIN]
    damping = 0.0
    gravity = 0.0
    external = 0.0
    moved2 = 0.0
    bad = -1
    for ii in range(lo, hi):
        i = np.uint64(ii)
        fx = force[i, 0] + mass[i] * gx
        fy = force[i, 1] + mass[i] * gy
        if ii == driven:
            fx += drive_fx
            fy += drive_fy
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
        ax = fx / m_in[i]  # gravity acts on the real mass, inertia on the inertial one
        ay = fy / m_in[i]
        aw = tq / inertia[i]
        if ii == driven:
            held = 0.0  # the x force that holds the prescribed speed, N
            if not math.isnan(drive_vx):
                held = m_in[i] * (drive_vx - vel[i, 0]) / dt - fx
                ax = (drive_vx - vel[i, 0]) / dt
            external += ((drive_fx + held) * (2.0 * vel[i, 0] + ax * dt)
                         + drive_fy * (2.0 * vel[i, 1] + ay * dt)) * 0.5 * dt
        if last:
            ux = vel[i, 0] + 0.5 * ax * dt
            uy = vel[i, 1] + 0.5 * ay * dt
            uw = spin[i] + 0.5 * aw * dt
            sample[L.E_KIN_TRANS] += 0.5 * m_in[i] * (ux * ux + uy * uy)
            sample[L.E_KIN_ROT] += 0.5 * inertia[i] * uw * uw
        vx = vel[i, 0] + ax * dt
        vy = vel[i, 1] + ay * dt
        w = spin[i] + aw * dt
        if not (math.isfinite(vx) and math.isfinite(vy) and math.isfinite(w)):
            bad = ii
            break
        if (vx * vx + vy * vy) * dt * dt > max_move * max_move:
            bad = ii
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
        ex = min_image(pos[i, 0] - pos_ref[i, 0], period)
        ey = pos[i, 1] - pos_ref[i, 1]
        moved2 = max(moved2, ex * ex + ey * ey)
        if period > 0.0 and (pos[i, 0] < 0.0 or pos[i, 0] >= period):
            # back into [0, period); the walls are not periodic (they are drawn beyond the
            # strip), so the disk's wall contacts must be looked up again: force a rebuild
            pos[i, 0] -= period * np.floor(pos[i, 0] / period)
            moved2 = np.inf
    acc[L.D_DAMPING] += damping
    acc[L.W_GRAVITY] += gravity
    acc[L.W_BOUNDARY] += external
    return bad, moved2


@jit
def body_forces(n_walls, wbody, wforce, n_bodies):
    """Total force of the disks on each rigid body, N: (fx, fy), each (n_bodies,)."""
    fx = np.zeros(n_bodies)
    fy = np.zeros(n_bodies)
    for w in range(n_walls):
        fx[wbody[w]] += wforce[w, 0]
        fy[wbody[w]] += wforce[w, 1]
    return fx, fy


@jit
def cycle_loading(n_walls, wbody, wforce, bvel, cycle):
    """Cyclic loading between two forces: a body with ``cycle[b] = (ax, ay, speed, upper, lower,
    direction)``, speed > 0, moves at ``direction * speed`` along the unit axis (pointing into
    the sample); it turns back (direction -1) in the step its force along the axis, F = -(force
    of the disks) . a, reaches ``upper``, and forward again in the step F falls to ``lower``.
    Returns how many bodies turned."""
    fx, fy = body_forces(n_walls, wbody, wforce, bvel.shape[0])
    turns = 0
    for b in range(bvel.shape[0]):
        speed = cycle[b, 2]
        if speed <= 0.0:
            continue
        ax = cycle[b, 0]
        ay = cycle[b, 1]
        measured = -(fx[b] * ax + fy[b] * ay)
        if cycle[b, 5] > 0.0 and measured >= cycle[b, 3]:
            cycle[b, 5] = -1.0
            turns += 1
        elif cycle[b, 5] < 0.0 and measured <= cycle[b, 4]:
            cycle[b, 5] = 1.0
            turns += 1
        bvel[b, 0] = cycle[b, 5] * speed * ax
        bvel[b, 1] = cycle[b, 5] * speed * ay
    return turns


@jit
def servo(n_walls, wbody, wforce, kbody, bvel, servo_axis, servo_force, servo_vmax, gain, dt):
    """PFC-style servo: a body with a servo axis a (unit, pointing into the sample) moves along
    a at v = G (F_target - F), F = -(force of the disks on the body) . a, G = gain / (k dt) with
    k the sum of its contacts' normal stiffnesses, |v| capped at its maximum speed; with no
    contact it closes in at the cap. The velocity across the axis is left as prescribed."""
    fx, fy = body_forces(n_walls, wbody, wforce, bvel.shape[0])
    for b in range(bvel.shape[0]):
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
    """Work the walls do on the disks with the forces of this step as they move by bvel dt, J
    (the step loop calls it with dt / 2 on each side of t: the trapezoidal rule)."""
    work = 0.0
    for w in range(n_walls):
        b = wbody[w]
        work -= (wforce[w, 0] * bvel[b, 0] + wforce[w, 1] * bvel[b, 1]) * dt
    return work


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
