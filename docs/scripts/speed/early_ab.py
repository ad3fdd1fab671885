"""In one process, a step's one region with the disks moving in the contact pass (``early``)
against the one region that moves them after it (``parallel_step``, ``blocked_step``, the
sums, the walls' sums): B1 and B2, one thread and two, two rounds, 40 blocks of 20 steps
each way, alternating, medians and the median of the pairs' ratios, after checking that five
steps either way give the same disks bit for bit (and the energies within round-off):

    BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/early_ab.py
"""
import os
import time
from pathlib import Path
import numba, numpy as np
from passes import prepared
from crushsim import bench
from crushsim.kernels.forces import wall_sums
from crushsim.kernels.parallel import blocked_step, parallel_step, add_block_sums, add_update_sums
bed = Path(os.environ["BED"])  # the bench bed, <bench cache>/bed_15000.h5
for rnd in range(2):
  for case, make in (("B1", lambda: bench.from_state(bed, 2)), ("B2", lambda: bench.b2_simulation(bed, 2))):
    sim = make(); sim.run(200)
    x = prepared(sim)
    d, w, p, n, chunks, P, I = x.d, x.w, x.p, x.n, x.chunks, x.P, x.I
    e, s = sim.energy.copy(), sim.sample.copy()
    for threads in (1, 2):
        numba.set_num_threads(threads)
        region = parallel_step if threads == 2 else blocked_step
        def step(early):
            region(n, chunks, x.bounds, x.width, x.wbounds, d, w, p, x.wout, P, I, early, x.bufs, x.sc,
                   x.ut, x.flags, x.found, x.sizes)
            add_block_sums(chunks, x.bufs, e, s)
            wall_sums(w, p, x.wout, x.kbody, e, s, I, False)
            add_update_sums(chunks, x.bufs, e, s)
        after, early = (lambda: step(False)), (lambda: step(True))
        out = []
        for f in (after, early):
            x.reset(); e[:] = sim.energy; s[:] = sim.sample
            for _ in range(5):
                f()
            out.append([a.copy() for a in (d.pos, d.vel, d.spin, d.force, d.torque, d.coord, e)])
        same = all(np.array_equal(a, b) for a, b in zip(out[0][:-1], out[1][:-1]))
        close = np.allclose(out[0][-1], out[1][-1], rtol=1e-12, atol=1e-15)
        t = {"after": [], "early": []}
        for k in range(40):
            for name, f in ((("after", after), ("early", early)) if k % 2 == 0 else (("early", early), ("after", after))):
                x.reset()
                t0 = time.perf_counter()
                for _ in range(20):
                    f()
                t[name].append((time.perf_counter() - t0) / 20 * 1e6)
        a, b = np.array(t["after"]), np.array(t["early"])
        print(f"{rnd} {case} {threads} thread(s): disks identical {same}, energies within round-off {close}; "
              f"moved after {np.median(a):.1f} us, early {np.median(b):.1f} us, early / after by pair, "
              f"median {np.median(b / a):.3f}", flush=True)
