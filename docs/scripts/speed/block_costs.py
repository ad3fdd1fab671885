"""What each of the four blocks holds and costs, B1 and B2 from the bench bed after 200 steps:
disks, listed pairs, force-carrying contacts and disk-wall contacts a block, and the median
time of each block's contact pass (``_chunk_forces``) and update pass (``_update_block``) on one
thread, block after block, 40 rounds from one state (after one):

    NUMBA_NUM_THREADS=1 BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/block_costs.py
"""
import os, time
from pathlib import Path
import numpy as np
from passes import prepared
from crushsim import bench
from crushsim.kernels.parallel import _chunk_forces, _update_block
bed = Path(os.environ["BED"])
for case, make in (("B1", lambda: bench.from_state(bed, 1)), ("B2", lambda: bench.b2_simulation(bed, 1))):
    sim = make(); sim.run(200)
    x = prepared(sim)
    d, w, p = x.d, x.w, x.p
    rp = p.rowptr; b = x.bounds
    pairs = [int(rp[b[c+1]] - rp[b[c]]) for c in range(4)]
    coord = [int(d.coord[b[c]:b[c+1]].sum()) for c in range(4)]
    wc = [int(x.wbounds[c+1] - x.wbounds[c]) for c in range(4)]
    t = np.zeros((41, 4)); u = np.zeros((41, 4))
    for r in range(41):
        x.reset()
        for c in range(4):
            t0 = time.perf_counter()
            _chunk_forces(np.int64(c), x.bounds, d, w, p, x.bufs, x.sc, x.width, x.wbounds, x.wout, x.P, x.I, False, False)
            t[r, c] = (time.perf_counter() - t0) * 1e6
        for c in range(4):
            t0 = time.perf_counter()
            _update_block(np.int64(c), x.bounds, x.width, x.wbounds, d, p, x.wout, x.P, x.I, False, True, x.bufs, x.ut)
            u[r, c] = (time.perf_counter() - t0) * 1e6
    print(case, "disks", np.diff(b), "pairs", pairs, "coord", coord, "wall contacts", wc)
    print(case, "one thread, contact blocks us", np.round(np.median(t[1:], axis=0), 1), "update blocks us", np.round(np.median(u[1:], axis=0), 1), flush=True)
