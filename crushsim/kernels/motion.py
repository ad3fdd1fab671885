"""Motion within a step: the leapfrog update of the disks, the walls' servo and rigid motion,
and the work the walls do.
"""

import math

import numpy as np

from crushsim.kernels import layout as L
from crushsim.kernels._jit import jit, jit_inline
from crushsim.kernels.neighbours import min_image


#: disks per tile of the update pass (its fields stay in the L1 cache)
DTILE = 128
# the tile's fields, each DTILE long in one flat array: the new velocities and spin, the
# accelerations, and the damping and gravity work of the step, per disk
U_VX, U_VY, U_W, U_AX, U_AY, U_AW, U_DAMP, U_GRAV = range(8)
N_U = 8
_U = np.uint64


@jit
def new_motion_tiles(count):
    """``count`` tiles for the update pass (one a block), allocated once a kernel call."""
    return np.empty((count, N_U * DTILE))


@jit_inline
def _at(field, t):
    """Index of entry t of a tile field (unsigned: no wrap-around test for numba to add).
    Inlined: called with each field as a constant, a compiled function would be compiled once
    a field."""
    return _U(field) * _U(DTILE) + t


@jit_inline
def applied_force(fx, fy, mass, gx, gy, driven, drive_fx, drive_fy):
    """The force on a disk from its contacts (fx, fy) plus its weight, and the drive where it
    is the ``driven`` one (a select, not a branch), N."""
    fx = fx + mass * gx
    fy = fy + mass * gy
    return (fx + drive_fx if driven else fx), (fy + drive_fy if driven else fy)


@jit_inline
def local_damping(f, v, alpha):
    """The local non-viscous damping force on a force (or moment) component f of a body moving
    at v along it, -alpha |f| sign(v) (0 without damping)."""
    s = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else v)  # np.sign, signed zeros and NaN as numba's
    return -alpha * abs(f) * s if alpha > 0.0 else 0.0


@jit_inline
def accelerate(fx, fy, tq, vx, vy, w, m_in, inertia, alpha):
    """One disk's accelerations under the force (fx, fy) and moment tq, gravity included, less
    the local damping at velocity (vx, vy) and spin w: (ax, ay, aw, dfx, dfy, dtq), the damping
    force and moment last. Gravity acts on the real mass, inertia on the inertial one."""
    dfx = local_damping(fx, vx, alpha)
    dfy = local_damping(fy, vy, alpha)
    dtq = local_damping(tq, w, alpha)
    fx = fx + dfx if alpha > 0.0 else fx
    fy = fy + dfy if alpha > 0.0 else fy
    tq = tq + dtq if alpha > 0.0 else tq
    return fx / m_in, fy / m_in, tq / inertia, dfx, dfy, dtq


@jit_inline
def step_work(vx0, vy0, w0, vx, vy, w, dfx, dfy, dtq, mass, gx, gy, dt):
    """The work of the damping force and of gravity over a step from (vx0, vy0, w0) to
    (vx, vy, w), J: the damping's with the mid-step velocity (v(t - dt/2) + v(t + dt/2)) / 2
    that the leapfrog kinetic energy change uses, its sign that of a loss."""
    damping = 0.5 * (dfx * (vx + vx0) + dfy * (vy + vy0) + dtq * (w + w0)) * dt
    return damping, mass * (gx * vx + gy * vy) * dt


@jit_inline
def _tile_motion(lo, m, u, d, params, driven):
    """The new velocities, accelerations and work of disks lo..lo+m-1 into the tile ``u``,
    without a branch, so that LLVM evaluates it four disks at a time; the disks themselves are
    left as they are. Inlined into ``integrate``: called once a tile with the disks' bundle,
    whose arrays a call passes field by field, it took about 4 % of the pass more
    (docs/performance.md, session 17)."""
    force, vel = d.force.reshape(-1), d.vel.reshape(-1)  # (x, y) pairs, a constant stride
    torque, spin = d.torque, d.spin
    mass, m_in, inertia = d.mass, d.inertial_mass, d.inertia
    gx, gy, alpha, dt = params[L.GX], params[L.GY], params[L.ALPHA], params[L.DT]
    drive_fx, drive_fy = params[L.DRIVEN_FX], params[L.DRIVEN_FY]
    for tt in range(m):
        t = _U(tt)
        i = _U(lo + tt)
        fx, fy = applied_force(force[_U(2) * i], force[_U(2) * i + _U(1)], mass[i], gx, gy,
                               lo + tt == driven, drive_fx, drive_fy)
        vx0 = vel[_U(2) * i]
        vy0 = vel[_U(2) * i + _U(1)]
        w0 = spin[i]
        ax, ay, aw, dfx, dfy, dtq = accelerate(fx, fy, torque[i], vx0, vy0, w0, m_in[i],
                                               inertia[i], alpha)
        vx = vx0 + ax * dt
        vy = vy0 + ay * dt
        w = w0 + aw * dt
        damping, gravity = step_work(vx0, vy0, w0, vx, vy, w, dfx, dfy, dtq, mass[i], gx, gy, dt)
        u[_at(U_VX, t)] = vx
        u[_at(U_VY, t)] = vy
        u[_at(U_W, t)] = w
        u[_at(U_AX, t)] = ax
        u[_at(U_AY, t)] = ay
        u[_at(U_AW, t)] = aw
        u[_at(U_DAMP, t)] = damping
        u[_at(U_GRAV, t)] = gravity


@jit
def _drive(i, t, u, d, params):
    """The driven disk of a tile: with ``params[DRIVEN_VX]`` set, its x velocity held at that
    value by whatever force it takes (its tile entries recomputed). Returns the work of the
    applied and holding forces over the step, J."""
    vel, spin, mass = d.vel, d.spin, d.mass
    gx, gy, alpha, dt = params[L.GX], params[L.GY], params[L.ALPHA], params[L.DT]
    drive_fx, drive_fy, drive_vx = params[L.DRIVEN_FX], params[L.DRIVEN_FY], params[L.DRIVEN_VX]
    ax = u[_at(U_AX, t)]
    ay = u[_at(U_AY, t)]
    held = 0.0  # the x force that holds the prescribed speed, N
    if not math.isnan(drive_vx):
        fx, fy = applied_force(d.force[i, 0], d.force[i, 1], mass[i], gx, gy, True, drive_fx,
                               drive_fy)
        _, _, _, dfx, dfy, dtq = accelerate(fx, fy, d.torque[i], vel[i, 0], vel[i, 1], spin[i],
                                            d.inertial_mass[i], d.inertia[i], alpha)
        fx = fx + dfx if alpha > 0.0 else fx
        held = d.inertial_mass[i] * (drive_vx - vel[i, 0]) / dt - fx
        ax = (drive_vx - vel[i, 0]) / dt
        vx = vel[i, 0] + ax * dt
        damping, gravity = step_work(vel[i, 0], vel[i, 1], spin[i], vx, u[_at(U_VY, t)],
                                     u[_at(U_W, t)], dfx, dfy, dtq, mass[i], gx, gy, dt)
        u[_at(U_AX, t)] = ax
        u[_at(U_VX, t)] = vx
        u[_at(U_DAMP, t)] = damping
        u[_at(U_GRAV, t)] = gravity
    return ((drive_fx + held) * (2.0 * vel[i, 0] + ax * dt)
            + drive_fy * (2.0 * vel[i, 1] + ay * dt)) * 0.5 * dt


@jit
def integrate(lo, hi, d, params, iparams, acc, sample, last, u):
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

    The disks go in tiles of DTILE (``u``, one of ``new_motion_tiles``), two loops each: their
    new velocities and the work of the step into the tile (``_tile_motion``: no branch,
    vectorised), then, disk by disk in order, the checks, the sums and the update of the disks,
    so every sum is added in the order of a loop that takes one disk at a time. The disks are
    indexed as unsigned integers, as in the pair pass (kernels.forces)."""
    # the (x, y) arrays flat, x of disk i at 2 i and y at 2 i + 1: a constant stride for LLVM
    pos, vel, force, pos_ref = (d.pos.reshape(-1), d.vel.reshape(-1), d.force.reshape(-1),
                                d.pos_ref.reshape(-1))
    spin, mass, m_in, inertia = d.spin, d.mass, d.inertial_mass, d.inertia
    gx, gy, dt = params[L.GX], params[L.GY], params[L.DT]
    period = params[L.PERIOD]
    driven = iparams[L.DRIVEN]
    drive_fx, drive_fy = params[L.DRIVEN_FX], params[L.DRIVEN_FY]
    max_move = 0.5 * params[L.SKIN]
    damping = 0.0
    gravity = 0.0
    external = 0.0
    moved2 = 0.0
    for a in range(lo, hi, DTILE):
        m = min(DTILE, hi - a)
        _tile_motion(a, m, u, d, params, driven)
        for tt in range(m):
            t = _U(tt)
            ii = a + tt
            i = _U(ii)
            x = _U(2) * i
            y = x + _U(1)
            if ii == driven:
                external += _drive(i, t, u, d, params)
            if last:
                fx, fy = applied_force(force[x], force[y], mass[i], gx, gy, ii == driven,
                                       drive_fx, drive_fy)
                sample[L.SUM_UNBALANCED] += math.sqrt(fx * fx + fy * fy)
                ux = vel[x] + 0.5 * u[_at(U_AX, t)] * dt
                uy = vel[y] + 0.5 * u[_at(U_AY, t)] * dt
                uw = spin[i] + 0.5 * u[_at(U_AW, t)] * dt
                sample[L.E_KIN_TRANS] += 0.5 * m_in[i] * (ux * ux + uy * uy)
                sample[L.E_KIN_ROT] += 0.5 * inertia[i] * uw * uw
            vx = u[_at(U_VX, t)]
            vy = u[_at(U_VY, t)]
            w = u[_at(U_W, t)]
            if not (math.isfinite(vx) and math.isfinite(vy) and math.isfinite(w)):
                return _finish(acc, damping, gravity, external, ii, moved2)
            if (vx * vx + vy * vy) * dt * dt > max_move * max_move:
                return _finish(acc, damping, gravity, external, ii, moved2)
            damping -= u[_at(U_DAMP, t)]
            gravity += u[_at(U_GRAV, t)]
            vel[x] = vx
            vel[y] = vy
            spin[i] = w
            pos[x] += vx * dt
            pos[y] += vy * dt
            ex = min_image(pos[x] - pos_ref[x], period)
            ey = pos[y] - pos_ref[y]
            moved2 = max(moved2, ex * ex + ey * ey)
            if period > 0.0 and (pos[x] < 0.0 or pos[x] >= period):
                # back into [0, period); the walls are not periodic (they are drawn beyond the
                # strip), so the disk's wall contacts must be looked up again: force a rebuild
                pos[x] -= period * np.floor(pos[x] / period)
                moved2 = np.inf
    return _finish(acc, damping, gravity, external, -1, moved2)


@jit
def _finish(acc, damping, gravity, external, bad, moved2):
    """The update pass's sums into ``acc``; its return value (bad, moved2)."""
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
