"""Contact pass time against the disk order: the engine's (rows of cells), random, a Hilbert curve.
usage: NUMBA_NUM_THREADS=1 python disk_order.py BED"""
import sys, time
from pathlib import Path
import numpy as np
from crushsim import bench
from crushsim.kernels.parallel import serial_contact_forces
from crushsim.kernels.neighbours import relabel_pairs
from crushsim.state import permute_disks
bed = Path(sys.argv[1])  # the bench bed

def best(f, blocks=5, calls=40):
    f(); out = []
    for _ in range(blocks):
        t0 = time.perf_counter()
        for _ in range(calls): f()
        out.append((time.perf_counter() - t0) / calls)
    return min(out)

def hilbert_d(order, x, y):
    # x, y integer arrays in [0, 2**order)
    d = np.zeros_like(x)
    s = 1 << (order - 1)
    x = x.copy(); y = y.copy()
    while s > 0:
        rx = ((x & s) > 0).astype(np.int64)
        ry = ((y & s) > 0).astype(np.int64)
        d += s * s * ((3 * rx) ^ ry)
        # rotate
        m = ry == 0
        flip = m & (rx == 1)
        x[flip] = s - 1 - x[flip]; y[flip] = s - 1 - y[flip]
        x[m], y[m] = y[m].copy(), x[m].copy()
        s >>= 1
    return d

def timecase(sim, label):
    d, w, p = sim._bundles(); n = sim.disks.n
    e, s = sim.energy.copy(), sim.sample.copy()
    t = best(lambda: serial_contact_forces(n, d, p, e, s, sim.params, sim.iparams, False, True))
    col = sim.contacts.col[: sim.contacts.rowptr[n]]
    rows = np.repeat(np.arange(n), np.diff(sim.contacts.rowptr[: n + 1]))
    print(f"  {label:10s} {t*1e6:7.0f} us  mean |i-j| {np.abs(col-rows).mean():8.1f}", flush=True)

for case, make in (("B1", lambda: bench.from_state(bed, 1)), ("B2", lambda: bench.b2_simulation(bed, 1))):
    print(case)
    for label in ("current", "random", "hilbert", "current"):
        sim = make(); sim.run(200)
        n = sim.disks.n
        if label == "random":
            permute_disks(sim.disks, sim.contacts, np.random.default_rng(0).permutation(n), relabel_pairs); sim.rebuild()
        elif label == "hilbert":
            x, y = sim.disks.pos[:n, 0], sim.disks.pos[:n, 1]
            cell = 1.0 * sim.disks.radius[:n].mean()
            ix = ((x - x.min()) / cell).astype(np.int64); iy = ((y - y.min()) / cell).astype(np.int64)
            order_bits = int(np.ceil(np.log2(max(ix.max(), iy.max()) + 1)))
            h = hilbert_d(order_bits, ix, iy)
            permute_disks(sim.disks, sim.contacts, np.lexsort((x, h)), relabel_pairs); sim.rebuild()
        timecase(sim, label)
