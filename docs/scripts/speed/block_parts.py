"""What a block of the contact pass costs, part by part, to weigh the blocks in ``balance``:
B1 and B2 from the bench bed after 200 steps, split into ``CHUNKS`` blocks (16 unless set) as
the step loop would split them; for each block on one thread, the best of 5 x 200 calls of its
pairs (``pair_forces``) and of its disks' wall contacts (``wall_contacts``), from one state (the
forces pile up from call to call; the histories move a little: neither changes the work).
Prints each block's listed pairs, force-carrying contacts (sum of ``coord``), disk-wall
contacts and times, then the least-squares cost of a listed pair, of a unit of ``coord`` and
of a disk-wall contact, each call's time less that of a call on nothing (the same call
with an empty range: what Python's call into numba costs):

    NUMBA_NUM_THREADS=1 BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/block_parts.py
"""
import os
from pathlib import Path
import numpy as np
from passes import prepared, best
from crushsim import bench
from crushsim.kernels.forces import pair_forces, wall_contacts
from crushsim.kernels.parallel import _chunk_forces

bed = Path(os.environ["BED"])
chunks = int(os.environ.get("CHUNKS", 16))
rows = []
for case, make in (("B1", lambda: bench.from_state(bed, 1)), ("B2", lambda: bench.b2_simulation(bed, 1))):
    sim = make(); sim.run(200)
    x = prepared(sim, chunks)
    d, w, p, b = x.d, x.w, x.p, x.bounds
    tiles, trows, tpairs, row_of = x.sc
    fb, tb, cb, pb, ab, sb = x.bufs[:6]
    coord = d.coord.copy()
    def empty_pairs():
        pair_forces(0, 0, 0, d, p, (fb[0], tb[0], cb[0], pb[0]), (tiles[0], trows[0], tpairs[0], row_of),
                    ab[0], sb[0], x.P, x.I, False, False)
    def empty_walls():
        wall_contacts(0, 0, d, w, p, x.wout, x.P, x.I, False)
    zb, zw = np.zeros(chunks + 1, np.int64), np.zeros(chunks + 1, np.int64)
    def empty_chunk():
        _chunk_forces(np.int64(0), zb, d, w, p, x.bufs, x.sc, x.width * 0, zw, x.wout, x.P, x.I, False, False)
    p0, w0, c0 = best(empty_pairs, 200), best(empty_walls, 200), best(empty_chunk, 200)
    print(f"{case}: a call on nothing (Python's call into numba): pairs {p0:.1f} us, walls {w0:.1f} us, block {c0:.1f} us")
    for c in range(chunks):
        lo, hi = b[c], b[c + 1]
        x.reset()
        def pairs():
            pair_forces(lo, hi, hi, d, p, (fb[c], tb[c], cb[c], pb[c]), (tiles[c], trows[c], tpairs[c], row_of),
                        ab[c], sb[c], x.P, x.I, False, False)
        def walls():
            wall_contacts(x.wbounds[c], x.wbounds[c + 1], d, w, p, x.wout, x.P, x.I, False)
        def chunk():
            _chunk_forces(np.int64(c), b, d, w, p, x.bufs, x.sc, x.width, x.wbounds, x.wout, x.P, x.I, False, False)
        tp, tw, tc = best(pairs, 200) - p0, best(walls, 200) - w0, best(chunk, 200) - c0
        n_p = int(p.rowptr[hi] - p.rowptr[lo]); n_c = int(coord[lo:hi].sum()); n_w = int(x.wbounds[c + 1] - x.wbounds[c])
        rows.append((n_p, n_c, n_w, tp, tw, tc))
        print(f"{case} block {c:2d}: {hi - lo:5d} disks {n_p:6d} pairs {n_c:6d} coord {n_w:4d} wall contacts  pairs {tp:7.1f} us  walls {tw:6.2f} us  block {tc:7.1f} us", flush=True)
a = np.array(rows)
coef, *_ = np.linalg.lstsq(a[:, :2], a[:, 3], rcond=None)
print("pairs' time: %.2f ns a listed pair, %.2f ns a unit of coord" % (coef[0] * 1e3, coef[1] * 1e3))
wall = np.linalg.lstsq(np.c_[a[:, 2]], a[:, 4], rcond=None)[0][0]
print("walls' time: %.2f ns a disk-wall contact (%d contacts)" % (wall * 1e3, a[:, 2].sum()))
print("in units of a listed pair: coord %.2f, wall contact %.2f" % (coef[1] / coef[0], wall / coef[0]))
