"""The two regions of ``region_busy.py`` and ``region_threads.py``: the contact and update passes
of a step as parallel loops over their blocks, with clock readings round each block (as at
session 16's start: the halos added serially after the contact pass), and what they print."""
import time

import numba
import numpy as np
from numba import prange

from crushsim.kernels.clock import monotonic_ns
from crushsim.kernels.forces import add_wall_forces
from crushsim.kernels.motion import integrate
from crushsim.kernels.parallel import _chunk_forces, add_halos

CLK = time.CLOCK_MONOTONIC

@numba.njit(parallel=True)
def contacts(n, chunks, bounds, width, wbounds, d, w, p, wout, energy, sample, params, iparams,
             last, track, bufs, scratch, rec, k):
    t00 = monotonic_ns(CLK)
    for c in prange(chunks):
        t0 = monotonic_ns(CLK)
        _chunk_forces(np.int64(c), bounds, d, w, p, bufs, scratch, width, wbounds, wout, params,
                      iparams, last, track)
        rec[k, c, 0] = t0 - t00
        rec[k, c, 1] = monotonic_ns(CLK) - t00
        rec[k, c, 2] = numba.get_thread_id()
    t1 = monotonic_ns(CLK)
    add_halos(chunks, bounds, width, d, bufs)
    rec[k, 0, 3] = t1 - t00
    rec[k, 1, 3] = monotonic_ns(CLK) - t00

@numba.njit(parallel=True)
def update(n, chunks, bounds, wbounds, d, p, wout, params, iparams, energy, sample, last, abuf,
           sbuf, utiles, rec, k):
    t00 = monotonic_ns(CLK)
    for c in prange(chunks):
        t0 = monotonic_ns(CLK)
        abuf[c] = 0.0
        sbuf[c] = 0.0
        add_wall_forces(wbounds[c], wbounds[c + 1], p, wout, d.force, d.torque)
        integrate(bounds[c], bounds[c + 1], d, params, iparams, abuf[c], sbuf[c], last, utiles[c])
        rec[k, c, 0] = t0 - t00
        rec[k, c, 1] = monotonic_ns(CLK) - t00
        rec[k, c, 2] = numba.get_thread_id()
    rec[k, 0, 3] = monotonic_ns(CLK) - t00

def report(name, rec):
    # per region: each thread's busy time, region time
    busy = np.zeros((rec.shape[0], 2))
    for t in (0, 1):
        m = rec[:, :, 2] == t
        busy[:, t] = ((rec[:, :, 1] - rec[:, :, 0]) * m).sum(axis=1)
    region = rec[:, :, 1].max(axis=1)
    print(f"{name}: region median {np.median(region)/1e3:.1f} us, thread busy medians "
          f"{np.median(busy[:,0])/1e3:.1f} {np.median(busy[:,1])/1e3:.1f}; sum(region)/sum(mean busy) "
          f"{region.sum()/busy.mean(axis=1).sum():.3f}; mean start of last block {np.mean(rec[:,:,0].max(axis=1))/1e3:.1f} us; "
          f"blocks per thread {[(rec[:, :, 2] == t).sum(axis=1).mean() for t in (0, 1)]}")
    blk = (rec[:, :, 1] - rec[:, :, 0]) / 1e3
    print("   block medians us", np.median(blk, axis=0).round(1), "sum",
          np.median(blk, axis=0).sum().round(1))


def timed_regions(sim, x, steps):
    """``steps`` steps of the two regions from ``sim``'s state (``x``: ``passes.prepared``),
    the disks and histories put back after each: the clock readings of each (contacts, update),
    the first 100 steps left out."""
    d, w, p, n, chunks, P, I = x.d, x.w, x.p, x.n, x.chunks, x.P, x.I
    e, s = sim.energy.copy(), sim.sample.copy()
    h0 = p.hist.copy()
    kept = [a.copy() for a in (d.pos, d.vel, d.spin)]
    rc = np.zeros((steps, chunks, 4), np.int64)
    ru = np.zeros((steps, chunks, 4), np.int64)
    for k in range(steps):
        contacts(n, chunks, x.bounds, x.width, x.wbounds, d, w, p, x.wout, e, s, P, I, False,
                 True, x.bufs, x.sc, rc, k)
        update(n, chunks, x.bounds, x.wbounds, d, p, x.wout, P, I, e, s, False, x.bufs[4],
               x.bufs[5], x.ut, ru, k)
        p.hist[:] = h0
        for a, b in zip((d.pos, d.vel, d.spin), kept):
            a[:] = b
    return rc[100:], ru[100:]
