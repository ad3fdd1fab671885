"""In one process, a step's two passes with the contact pass zeroing all five of its arrays
(``iparams[CLEAR_PMAX] = iparams[CLEAR_WCOORD] = 1``: every step before session 18) against
zeroing only the forces, moments and contact counts (both 0: what most steps do since): B1 and
B2 on one thread (``blocked_contact_forces``, ``blocked_integrate``) and on two
(``parallel_step``), 40 blocks of 20 steps each way, alternating, medians and the median of
the pairs' ratios, after checking that five steps either way give the same state bit for bit
(the largest forces and wall-contact counts aside, which no step that tracks nothing reads).
``AA=1``: both sides zero three, to read the method's own bias:

    BED=<bench cache>/bed_15000.h5 [AA=1] python docs/scripts/speed/clear_ab.py
"""
import os
import time
from pathlib import Path
import numba, numpy as np
from passes import prepared
from crushsim import bench
from crushsim.kernels import layout as L
from crushsim.kernels.forces import wall_sums
from crushsim.kernels.parallel import (add_block_sums, add_update_sums, blocked_contact_forces,
                                       blocked_integrate, parallel_step)
bed = Path(os.environ["BED"])  # the bench bed, <bench cache>/bed_15000.h5
numba.set_num_threads(2)
for case, make in (("B1", lambda: bench.from_state(bed, 2)), ("B2", lambda: bench.b2_simulation(bed, 2))):
    sim = make(); sim.run(200)
    x = prepared(sim)
    d, w, p, n, chunks, P = x.d, x.w, x.p, x.n, x.chunks, x.P
    bounds, width, wbounds, bufs, sc, ut, wout = x.bounds, x.width, x.wbounds, x.bufs, x.sc, x.ut, x.wout
    kbody, flags = x.kbody, x.flags
    e, s = sim.energy.copy(), sim.sample.copy()
    every, some = sim.iparams.copy(), sim.iparams.copy()
    every[L.CLEAR_PMAX] = every[L.CLEAR_WCOORD] = 1
    some[L.CLEAR_PMAX] = some[L.CLEAR_WCOORD] = 0
    if os.environ.get("AA") == "1":
        every = some
    def one_thread(I):
        def step():
            blocked_contact_forces(n, chunks, bounds, width, wbounds, d, w, p, wout, e, s, P, I, False, False, bufs, sc)
            wall_sums(w, p, wout, kbody, e, s, I, False)
            blocked_integrate(n, chunks, bounds, width, wbounds, d, p, wout, P, I, e, s, False, True, bufs, ut)
        return step
    def two_threads(I):
        def step():
            parallel_step(n, chunks, bounds, width, wbounds, d, w, p, wout, P, I, False, False, bufs, sc, ut, flags)
            add_block_sums(chunks, bufs, e, s)
            wall_sums(w, p, wout, kbody, e, s, I, False)
            add_update_sums(chunks, bufs, e, s)
        return step
    for label, make_step in (("1 thread", one_thread), ("2 threads", two_threads)):
        fs = {"all five": make_step(every), "three": make_step(some)}
        out = []
        for f in fs.values():
            x.reset(); e[:] = sim.energy; s[:] = sim.sample
            for _ in range(5):
                f()
            out.append([a.copy() for a in (d.pos, d.vel, d.spin, d.force, d.torque, d.coord, e)])
        same = all(np.array_equal(a, b) for a, b in zip(*out))
        t = {name: [] for name in fs}
        for k in range(40):
            for name in (list(fs) if k % 2 == 0 else list(fs)[::-1]):
                x.reset()
                t0 = time.perf_counter()
                for _ in range(20):
                    fs[name]()
                t[name].append((time.perf_counter() - t0) / 20 * 1e6)
        a, b = np.array(t["all five"]), np.array(t["three"])
        print(f"{case} {label}: identical {same}; all five zeroed {np.median(a):.1f} us, three "
              f"{np.median(b):.1f} us, three / all five by pair, median {np.median(b / a):.3f}", flush=True)
