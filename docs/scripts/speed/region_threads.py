"""Inside the contact and update passes on one thread and on two, B1 and B2 from the bench bed:
``region_busy.py``'s harness (the two regions with clock readings round each block, 1,000
steps of the passes from one state, medians) run with numba's threads set to one, then two,
two rounds: each block's time on one thread against its time on two, from the same state.
``CHUNKS`` blocks (4 unless set), ``THREADS`` the thread counts in turn ("1 2" unless set),
``ROUNDS`` rounds (2 unless set); the sum of the block medians after them:

    BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/region_threads.py
    CHUNKS=8 THREADS=1 ROUNDS=1 BED=... python docs/scripts/speed/region_threads.py
"""
import os
import time
from pathlib import Path
import numba, numpy as np
from passes import prepared
from numba import prange
from crushsim import bench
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

bed = Path(os.environ["BED"])  # the bench bed, <bench cache>/bed_15000.h5
for case, make in (("B1", lambda: bench.from_state(bed, 2)), ("B2", lambda: bench.b2_simulation(bed, 2))):
    sim = make(); sim.run(200)
    x = prepared(sim, int(os.environ.get("CHUNKS", 4)))
    d, w, p, n, chunks, P, I = x.d, x.w, x.p, x.n, x.chunks, x.P, x.I
    bounds, width, wbounds, bufs, sc, ut, wout = x.bounds, x.width, x.wbounds, x.bufs, x.sc, x.ut, x.wout
    e, s = sim.energy.copy(), sim.sample.copy()
    h0 = p.hist.copy(); st = [a.copy() for a in (d.pos, d.vel, d.spin)]
    K = 1000
    for rnd in range(int(os.environ.get("ROUNDS", 2))):
        for th in [int(t) for t in os.environ.get("THREADS", "1 2").split()]:
            numba.set_num_threads(th)
            rc = np.zeros((K, chunks, 4), np.int64); ru = np.zeros((K, chunks, 4), np.int64)
            print(case, th, "threads, round", rnd)
            for k in range(K):
                contacts(n, chunks, bounds, width, wbounds, d, w, p, wout, e, s, P, I, False, True, bufs, sc, rc, k)
                update(n, chunks, bounds, wbounds, d, p, wout, P, I, e, s, False, bufs[4], bufs[5], ut, ru, k)
                p.hist[:] = h0
                for a, b in zip((d.pos, d.vel, d.spin), st):
                    a[:] = b
            report(case + " contacts", rc[100:]); report(case + " update", ru[100:])
