"""Time the two-thread contact pass alone on B1 and B2 (best of 7 blocks of 50 calls): the
renovation's record in docs/performance.md (session 4), the code before it against the code
after it, each run from its own checkout of the commit:

    PYTHONPATH=<checkout of c0fda37> python contact_pass_threads.py base
    PYTHONPATH=<checkout of cc947ca> python contact_pass_threads.py after

It calls the contact pass as those two commits wrote it; the pass has taken other arguments
since (the blocks' halo widths, the tiles), so it does not run on later code.
"""
import os
import sys, time
from pathlib import Path
import numpy as np
from crushsim import bench
from crushsim.kernels import layout as L
from crushsim.kernels.parallel import balance, parallel_contact_forces as pcf
bed = Path(os.environ.get("BED", "results/bench/bed_15000.h5"))  # the bench bed
tree = sys.argv[1]
for case, make in (("B1", lambda: bench.from_state(bed, 2)), ("B2", lambda: bench.b2_simulation(bed, 2))):
    sim = make(); sim.run(200)
    d, w, c = sim.disks, sim.walls, sim.contacts
    n, chunks = d.n, 2
    bounds = np.zeros(chunks + 1, np.int64)
    balance(n, chunks, c.rowptr, d.coord, bounds)
    bufs = (np.zeros((chunks, n, 2)), np.zeros((chunks, n)), np.zeros((chunks, n), np.int64), np.zeros((chunks, n)),
            np.zeros((chunks, n, 2)), np.zeros((chunks, L.N_ENERGY)), np.zeros((chunks, L.N_SAMPLE)))
    if tree == "base":
        f = lambda: pcf(n, chunks, bounds, d.pos, d.vel, d.spin, d.force, d.torque, d.radius, d.mass, c.kn_p, c.ks_p, c.mu_p,
                        d.coord, d.wcoord, d.pmax, d.pdir, c.rowptr, c.col, c.fs, c.fn, c.bn, c.bs, sim.energy, sim.sample,
                        sim.dt, 0.0, 1.0, False, 0.0, *bufs)
    else:
        db, wb, pb = sim._bundles()
        f = lambda: pcf(n, chunks, bounds, db, pb, sim.energy, sim.sample, sim.params, sim.iparams, False, bufs)
    f()
    blocks = []
    for _ in range(7):
        t0 = time.perf_counter()
        for _ in range(50):
            f()
        blocks.append((time.perf_counter() - t0) / 50)
    print(tree, case, f"{min(blocks)*1e6:.0f} us/call")
