"""Where a step's time goes on one thread and on two, B1 and B2 after 200 steps, the passes in their
4 blocks: the contact pass (``blocked_contact_forces`` on one thread, ``parallel_contact_forces``
on two), the update pass (``blocked_integrate``, ``parallel_integrate``), each block's contact
pass alone on one thread, the wall contacts (serial either way), and a rebuild's parts (the
search on one and on two threads, then the serial rest: carrying the histories over, the pair
materials, the wall pairs). Best of 7 blocks of 30 calls (rebuild parts: 5 blocks of 5), us or
ms:

    BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/thread_phases.py
"""
import os, time
from pathlib import Path
import numba
import numpy as np
from crushsim import bench
from crushsim.kernels import layout as L
from crushsim.kernels.forces import new_scratch, wall_forces
from crushsim.kernels.motion import new_motion_tiles
from crushsim.kernels.neighbours import (build_pairs, build_wall_pairs, carry_pair_history,
                                         pair_materials)
from crushsim.kernels.parallel import (_chunk_forces, blocked_contact_forces,
                                       blocked_integrate, parallel_contact_forces,
                                       parallel_integrate, split_blocks)


def best(f, blocks=7, calls=30, reset=lambda: None, scale=1e6):
    f()
    out = []
    for _ in range(blocks):
        reset()
        t0 = time.perf_counter()
        for _ in range(calls):
            f()
        out.append((time.perf_counter() - t0) / calls * scale)
    return min(out)


def main():
    bed = Path(os.environ["BED"])
    for case, make in (("B1", lambda: bench.from_state(bed, 2)),
                       ("B2", lambda: bench.b2_simulation(bed, 2))):
        sim = make(); sim.run(200)
        d, w, p = sim._bundles(); n = sim.disks.n; chunks = 4
        P, I = sim.params, sim.iparams
        bounds = np.zeros(chunks + 1, np.int64)
        width = np.zeros(chunks, np.int64)
        split_blocks(n, chunks, p.rowptr, p.col, d.coord, bounds, width)
        bufs = (np.zeros((chunks, n, 2)), np.zeros((chunks, n)), np.zeros((chunks, n), np.int64),
                np.zeros((chunks, n)), np.zeros((chunks, L.N_ENERGY)),
                np.zeros((chunks, L.N_SAMPLE)))
        sc = new_scratch(chunks, n, p)
        ut = new_motion_tiles(chunks)
        e, s = sim.energy.copy(), sim.sample.copy()
        h0 = p.hist.copy()
        st = [a.copy() for a in (d.pos, d.vel, d.spin)]

        def history():
            p.hist[:] = h0

        def state():
            for a, b in zip((d.pos, d.vel, d.spin), st):
                a[:] = b

        r = {}
        for threads in (1, 2):
            numba.set_num_threads(threads)
            contacts = blocked_contact_forces if threads == 1 else parallel_contact_forces
            update = blocked_integrate if threads == 1 else parallel_integrate
            r[f"contacts, {threads}"] = best(lambda: contacts(
                n, chunks, bounds, width, d, p, e, s, P, I, False, True, bufs, sc),
                reset=history)
            r[f"update, {threads}"] = best(lambda: update(
                n, chunks, d, P, I, e, s, False, bufs[4], bufs[5], ut), reset=state)
        numba.set_num_threads(1)
        blocks = [best(lambda c=c: _chunk_forces(c, bounds, d, p, bufs, sc, width, P, I, False,
                                                 True), reset=history) for c in range(chunks)]
        kb = np.zeros(w.vel.shape[0])
        r["walls"] = best(lambda: wall_forces(d, w, p, kb, e, s, P, I, False, True))
        skin, period, cap = P[L.SKIN], P[L.PERIOD], p.col.shape[0]
        rowptr, col = np.zeros(n + 1, np.int64), np.zeros(cap, np.int64)
        ms = {}
        for threads in (1, 2):
            numba.set_num_threads(threads)
            ms[f"search, {threads}"] = best(lambda: build_pairs(
                n, d.pos, d.radius, skin, rowptr, col, period, chunks, threads == 2),
                blocks=5, calls=5, scale=1e3)
        ro, co, ho = p.rowptr.copy(), p.col.copy(), p.hist.copy()
        hist = p.hist.copy()
        ms["carry"] = best(lambda: carry_pair_history(n, ro, co, ho, rowptr, col, hist, False),
                           blocks=5, calls=5, scale=1e3)
        mat = p.mat.copy()
        ms["materials"] = best(lambda: pair_materials(n, rowptr, col, d.kn, d.ks, d.mu, mat),
                               blocks=5, calls=5, scale=1e3)
        wd, ww = p.wp_disk.copy(), p.wp_wall.copy()
        ms["wall pairs"] = best(lambda: build_wall_pairs(n, d.pos, d.radius, w.seg.shape[0],
                                                         w.seg, skin, wd, ww),
                                blocks=5, calls=5, scale=1e3)
        print(f"{case}: " + ", ".join(f"{k} {v:.0f} us" for k, v in r.items())
              + f"; the blocks alone {' '.join(f'{b:.0f}' for b in blocks)} us; a rebuild: "
              + ", ".join(f"{k} {v:.2f} ms" for k, v in ms.items()), flush=True)


if __name__ == "__main__":
    main()
