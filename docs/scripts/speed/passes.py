"""What session 16's scripts of the passes share (imported from this folder): a prepared
simulation's buffers for the passes in blocks, as the step loop allocates them, a best-of
timing, and the contact pass's clearing as it was before session 18."""
import time
from types import SimpleNamespace

import numpy as np

from crushsim.kernels import layout as L
from crushsim.kernels._jit import jit
from crushsim.kernels.atomics import LINE
from crushsim.kernels.forces import new_scratch
from crushsim.kernels.motion import new_motion_tiles
from crushsim.kernels.parallel import block_buffers, split_blocks


def prepared(sim, chunks=4):
    """``sim``'s arrays and the passes' buffers in ``chunks`` blocks, split as the step loop
    splits them; ``reset()`` puts the disks and the contacts' histories back as they were."""
    d, w, p = sim._bundles()
    n = sim.disks.n
    bounds, width = np.zeros(chunks + 1, np.int64), np.zeros(chunks, np.int64)
    wbounds = np.zeros(chunks + 1, np.int64)
    split_blocks(n, chunks, p, d.coord, bounds, width, wbounds)
    bufs = block_buffers(chunks, n)
    kept = [a.copy() for a in (d.pos, d.vel, d.spin, p.hist, p.wp_hist)]

    def reset():
        for a, b in zip((d.pos, d.vel, d.spin, p.hist, p.wp_hist), kept):
            a[:] = b

    return SimpleNamespace(n=n, chunks=chunks, d=d, w=w, p=p, P=sim.params, I=sim.iparams,
                           bounds=bounds, width=width, wbounds=wbounds, bufs=bufs,
                           sc=new_scratch(chunks, n, p), ut=new_motion_tiles(chunks),
                           wout=np.zeros((p.wp_disk.shape[0], L.N_WALL_OUT)),
                           kbody=np.zeros(w.vel.shape[0]),
                           flags=np.zeros((2 * chunks + 1) * LINE, np.int64),
                           e=sim.energy.copy(), s=sim.sample.copy(), reset=reset)


@jit
def clear_all(lo, hi, d):
    """What the contact pass zeroed for disks lo..hi-1 before session 18 (every step all five
    arrays; ``kernels.parallel._clear`` now zeroes the largest forces and wall-contact counts
    only where they can be other than zero), for the scripts that time a pass as it was then."""
    d.force[lo:hi] = 0.0
    d.torque[lo:hi] = 0.0
    d.coord[lo:hi] = 0
    d.wcoord[lo:hi] = 0
    d.pmax[lo:hi] = 0.0


def best(f, calls=20, blocks=5):
    """The best of ``blocks`` blocks of ``calls`` calls of ``f`` (after one), us a call."""
    f()
    out = []
    for _ in range(blocks):
        t0 = time.perf_counter()
        for _ in range(calls):
            f()
        out.append((time.perf_counter() - t0) / calls * 1e6)
    return min(out)
