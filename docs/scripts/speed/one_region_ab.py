"""In one process, a step's passes as two parallel regions (``parallel_contact_forces``, the
walls' sums, ``parallel_integrate``) against one (``parallel_step``, the sums, the walls' sums):
B1 and B2 on two threads, two rounds, 40 blocks of 20 steps each way, alternating, medians and
the median of the pairs' ratios, after checking that five steps either way give the same state
bit for bit:

    BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/one_region_ab.py
"""
import os
import time
from pathlib import Path
import numba, numpy as np
from passes import prepared
from crushsim import bench
from crushsim.kernels.forces import wall_sums
from crushsim.kernels.parallel import (parallel_contact_forces, parallel_integrate, parallel_step,
                                       add_block_sums, add_update_sums)
bed = Path(os.environ["BED"])  # the bench bed, <bench cache>/bed_15000.h5
numba.set_num_threads(2)
for rnd in range(2):
  for case, make in (("B1", lambda: bench.from_state(bed, 2)), ("B2", lambda: bench.b2_simulation(bed, 2))):
    sim = make(); sim.run(200)
    x = prepared(sim)
    d, w, p, n, chunks, P, I = x.d, x.w, x.p, x.n, x.chunks, x.P, x.I
    bounds, width, wbounds, bufs, sc, ut, wout = x.bounds, x.width, x.wbounds, x.bufs, x.sc, x.ut, x.wout
    kbody, flags = x.kbody, x.flags
    e, s = sim.energy.copy(), sim.sample.copy()
    def two():
        parallel_contact_forces(n, chunks, bounds, width, wbounds, d, w, p, wout, e, s, P, I, False, False, bufs, sc)
        wall_sums(w, p, wout, kbody, e, s, I, False)
        parallel_integrate(n, chunks, bounds, width, wbounds, d, p, wout, P, I, e, s, False, True, bufs, ut)
    def one():
        parallel_step(n, chunks, bounds, width, wbounds, d, w, p, wout, P, I, False, False, bufs, sc, ut, flags)
        add_block_sums(chunks, bufs, e, s)
        wall_sums(w, p, wout, kbody, e, s, I, False)
        add_update_sums(chunks, bufs, e, s)
    reset = x.reset
    out = []
    for f in (two, one):
        reset(); e[:] = sim.energy; s[:] = sim.sample
        for _ in range(5):
            f()
        out.append([x.copy() for x in (d.pos, d.vel, d.spin, d.force, d.torque, d.coord, e)])
    same = all(np.array_equal(a, b) for a, b in zip(*out))
    t = {"two": [], "one": []}
    for k in range(40):
        for name, f in ((("two", two), ("one", one)) if k % 2 == 0 else (("one", one), ("two", two))):
            reset()
            t0 = time.perf_counter()
            for _ in range(20):
                f()
            t[name].append((time.perf_counter() - t0) / 20 * 1e6)
    a, b = np.array(t["two"]), np.array(t["one"])
    print(f"{rnd} {case}: identical {same}; two regions {np.median(a):.1f} us, one region {np.median(b):.1f} us, "
          f"one / two by pair, median {np.median(b / a):.3f}", flush=True)
