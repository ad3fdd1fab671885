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
from crushsim import bench
from crushsim.kernels import layout as L
from crushsim.kernels.atomics import LINE
from crushsim.kernels.forces import new_scratch, wall_sums
from crushsim.kernels.motion import new_motion_tiles
from crushsim.kernels.parallel import (parallel_contact_forces, parallel_integrate, parallel_step,
                                       add_block_sums, add_update_sums, split_blocks)
bed = Path(os.environ["BED"])  # the bench bed, <bench cache>/bed_15000.h5
numba.set_num_threads(2)
for rnd in range(2):
  for case, make in (("B1", lambda: bench.from_state(bed, 2)), ("B2", lambda: bench.b2_simulation(bed, 2))):
    sim = make(); sim.run(200)
    d, w, p = sim._bundles(); n = sim.disks.n; chunks = 4
    P, I = sim.params, sim.iparams
    bounds = np.zeros(chunks + 1, np.int64); width = np.zeros(chunks, np.int64)
    wbounds = np.zeros(chunks + 1, np.int64)
    split_blocks(n, chunks, p, d.coord, bounds, width, wbounds)
    bufs = (np.zeros((chunks, n, 2)), np.zeros((chunks, n)), np.zeros((chunks, n), np.int64),
            np.zeros((chunks, n)), np.zeros((chunks, L.N_ENERGY)), np.zeros((chunks, L.N_SAMPLE)),
            np.zeros((chunks, L.N_ENERGY)), np.zeros((chunks, L.N_SAMPLE)))
    sc = new_scratch(chunks, n, p); ut = new_motion_tiles(chunks)
    wout = np.zeros((p.wp_disk.shape[0], L.N_WALL_OUT))
    kbody = np.zeros(w.vel.shape[0])
    flags = np.zeros((2 * chunks + 1) * LINE, np.int64)
    e, s = sim.energy.copy(), sim.sample.copy()
    h0 = p.hist.copy(); wh0 = p.wp_hist.copy(); st = [a.copy() for a in (d.pos, d.vel, d.spin)]
    def two():
        parallel_contact_forces(n, chunks, bounds, width, wbounds, d, w, p, wout, e, s, P, I, False, False, bufs, sc)
        wall_sums(w, p, wout, kbody, e, s, I, False)
        parallel_integrate(n, chunks, bounds, width, wbounds, d, p, wout, P, I, e, s, False, True, bufs, ut)
    def one():
        parallel_step(n, chunks, bounds, width, wbounds, d, w, p, wout, P, I, False, False, bufs, sc, ut, flags)
        add_block_sums(chunks, bufs, e, s)
        wall_sums(w, p, wout, kbody, e, s, I, False)
        add_update_sums(chunks, bufs, e, s)
    def reset():
        p.hist[:] = h0; p.wp_hist[:] = wh0
        for a, b in zip((d.pos, d.vel, d.spin), st):
            a[:] = b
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
