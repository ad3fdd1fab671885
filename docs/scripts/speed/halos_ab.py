"""In one process, the step's passes with the halos added on the calling thread after the
contact pass (``add_halos``, as before session 16) against the halos added by each block in the
update pass (``halos_into``): B1 and B2, one thread and two, 40 blocks of 20 steps each way,
alternating, medians and the median of the pairs' ratios:

    BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/halos_ab.py
"""
import os
import time
from pathlib import Path
import numba, numpy as np
from passes import prepared
from crushsim import bench
from crushsim.kernels.parallel import (parallel_contact_forces, parallel_integrate, blocked_contact_forces,
                                       blocked_integrate, add_halos)
bed = Path(os.environ["BED"])  # the bench bed, <bench cache>/bed_15000.h5
for case, make in (("B1", lambda: bench.from_state(bed, 2)), ("B2", lambda: bench.b2_simulation(bed, 2))):
    sim = make(); sim.run(200)
    x = prepared(sim)
    d, w, p, n, chunks, P, I = x.d, x.w, x.p, x.n, x.chunks, x.P, x.I
    bounds, width, wbounds, bufs, sc, ut, wout = x.bounds, x.width, x.wbounds, x.bufs, x.sc, x.ut, x.wout
    e, s = sim.energy.copy(), sim.sample.copy()
    h0 = p.hist.copy(); st = [a.copy() for a in (d.pos, d.vel, d.spin)]
    for th in (1, 2):
        numba.set_num_threads(th)
        cf = parallel_contact_forces if th == 2 else blocked_contact_forces
        up = parallel_integrate if th == 2 else blocked_integrate
        def step(serial):
            cf(n, chunks, bounds, width, wbounds, d, w, p, wout, e, s, P, I, False, False, bufs, sc)
            if serial:
                add_halos(chunks, bounds, width, d, bufs)
            up(n, chunks, bounds, width, wbounds, d, p, wout, P, I, e, s, False, not serial, bufs, ut)
        step(True); step(False)
        t = {True: [], False: []}
        for k in range(40):
            for serial in ((True, False) if k % 2 == 0 else (False, True)):
                t0 = time.perf_counter()
                for _ in range(20):
                    step(serial)
                t[serial].append((time.perf_counter() - t0) / 20 * 1e6)
                p.hist[:] = h0
                for a, b in zip((d.pos, d.vel, d.spin), st):
                    a[:] = b
        a, b = np.array(t[True]), np.array(t[False])
        print(f"{case} {th}T: serial halos {np.median(a):.1f} us, halos in update {np.median(b):.1f} us, "
              f"ratio by pair median {np.median(b / a):.3f}", flush=True)
