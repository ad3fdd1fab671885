"""How long a neighbour-list build takes on a run's last snapshot, with and without the disks
that left the bulk (y above 1 m): ``build_pairs`` (periodic and not) and ``build_wall_pairs``.

usage: python docs/scripts/speed/wallpairs.py RUN.h5   (e.g. the 1.5e5 N ring shear of make all)
"""
import sys
import time
from pathlib import Path

import h5py
import numpy as np

from crushsim.kernels.neighbours import build_pairs, build_wall_pairs
from crushsim.output.hdf5 import read_attrs
from crushsim.scenario import loads


def best(f, calls=20):
    f()
    t0 = time.perf_counter()
    for _ in range(calls):
        got = f()
    return got, (time.perf_counter() - t0) / calls * 1e6


with h5py.File(sys.argv[1]) as h:
    g = h["snapshots"][sorted(h["snapshots"].keys())[-1]]
    pos, r, seg = g["disks/pos"][()], g["disks/radius"][()], g["walls/seg"][()]
sc = loads(read_attrs(Path(sys.argv[1]), "scenario")["toml"])
period = sc.box.width if sc.periodic is not None else 0.0
skin = sc.numerics.skin_over_radius * r.mean()
print(f"{len(r)} disks (r {r.min():.3g} to {r.max():.3g} m), {len(seg)} wall segments, "
      f"highest y {pos[:, 1].max():.3g} m")
wd, ww = np.zeros(20 * len(r), np.int64), np.zeros(20 * len(r), np.int64)
got, us = best(lambda: build_wall_pairs(len(r), pos, r, len(seg), seg, skin, wd, ww))
print(f"wall pairs: {got}, {us:.0f} us a build")
rowptr, col = np.zeros(len(r) + 1, np.int64), np.zeros(50 * len(r), np.int64)
for label, keep in (("all disks", pos[:, 1] < np.inf), ("without the runaways", pos[:, 1] < 1.0)):
    p, rr = np.ascontiguousarray(pos[keep]), np.ascontiguousarray(r[keep])
    for per in (0.0, period):
        got, us = best(lambda: build_pairs(len(rr), p, rr, skin, rowptr, col, per, 1, False))
        print(f"{label}, period {per}: {got} pairs, {us:.0f} us a build")
