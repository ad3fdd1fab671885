"""A neighbour-list rebuild's parts, B1 after 200 steps: the search on one thread and on two,
then the serial rest (the old lists' copies, carrying the histories over, the pair materials, the
wall pairs, each pair's row, the blocks' split) and the whole rebuild on one and two (best of 5
blocks, us a call):

    BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/rebuild_parts.py
"""
import os
from pathlib import Path
import numba, numpy as np
from passes import best
from crushsim import bench
from crushsim.kernels import layout as L
from crushsim.kernels.neighbours import build_pairs, build_wall_pairs, carry_pair_history, pair_materials
from crushsim.kernels.forces import pair_rows
from crushsim.kernels.parallel import split_blocks
from crushsim.kernels.step import rebuild
bed = Path(os.environ["BED"])  # the bench bed, <bench cache>/bed_15000.h5
sim = bench.from_state(bed, 2); sim.run(200)
d, w, p = sim._bundles(); n = sim.disks.n
P, I = sim.params, sim.iparams
npairs = p.rowptr[n]
print("pairs", npairs, "hist shape", p.hist.shape, "mat", p.mat.shape, "wall pairs", p.wp_count[0])
ro, co, ho = p.rowptr[:n+1].copy(), p.col[:npairs].copy(), p.hist[:npairs].copy()
rowptr, col, hist = p.rowptr.copy(), p.col.copy(), p.hist.copy()
for th in (1, 2):
    numba.set_num_threads(th)
    print(th, "search", best(lambda: build_pairs(n, d.pos, d.radius, P[L.SKIN], rowptr, col, P[L.PERIOD], 4, th == 2)))
numba.set_num_threads(2)
print("copies", best(lambda: (p.rowptr[:n+1].copy(), p.col[:npairs].copy(), p.hist[:npairs].copy())))
print("carry", best(lambda: carry_pair_history(n, ro, co, ho, rowptr, col, hist, False)))
mat = p.mat.copy()
print("materials", best(lambda: pair_materials(n, rowptr, col, d.kn, d.ks, d.mu, mat)))
wd, ww = p.wp_disk.copy(), p.wp_wall.copy()
print("wall pairs", best(lambda: build_wall_pairs(n, d.pos, d.radius, w.seg.shape[0], w.seg, P[L.SKIN], wd, ww)))
ro_ = np.empty(p.col.shape[0], np.int64)
print("pair_rows", best(lambda: pair_rows(n, rowptr, ro_)))
b = np.zeros(5, np.int64); wi = np.zeros(4, np.int64); wb = np.zeros(5, np.int64)
print("split_blocks", best(lambda: split_blocks(n, 4, p, d.coord, b, wi, wb)))
for th in (1, 2):
    numba.set_num_threads(th); I[L.THREADED] = th - 1
    print(th, "whole rebuild", best(lambda: rebuild(n, d, w, p, P, I), calls=5))
