"""Where a step's time goes in a run's own order of passes, on one thread and on two: B1 and B2
after 200 steps, seven rounds, each round one thread then two: 30 steps of the engine's loop
(``Simulation._advance``), then 30 times the contact pass, the wall contacts and the update pass
in turn, each timed; and (two threads) an empty parallel region of four blocks. Medians of the
rounds, us a call; "less its passes" is what the loop spends beyond the three passes:

    BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/step_overheads.py
"""
import os
import time
from pathlib import Path

import numba
import numpy as np
from numba import prange

from crushsim import bench
from crushsim.kernels import layout as L
from crushsim.kernels.forces import new_scratch, wall_forces
from crushsim.kernels.motion import new_motion_tiles
from crushsim.kernels.parallel import (blocked_contact_forces, blocked_integrate,
                                       parallel_contact_forces, parallel_integrate, split_blocks)

K = 30  # calls a block


@numba.njit(parallel=True, cache=True)
def empty_region(chunks, out):
    for c in prange(chunks):
        out[c] += 1.0


def buffers(sim, chunks=4):
    d, w, p = sim._bundles()
    n = sim.disks.n
    bounds, width = np.zeros(chunks + 1, np.int64), np.zeros(chunks, np.int64)
    split_blocks(n, chunks, p.rowptr, p.col, d.coord, bounds, width)
    bufs = (np.zeros((chunks, n, 2)), np.zeros((chunks, n)), np.zeros((chunks, n), np.int64),
            np.zeros((chunks, n)), np.zeros((chunks, L.N_ENERGY)),
            np.zeros((chunks, L.N_SAMPLE)))
    return d, w, p, n, chunks, bounds, width, bufs, new_scratch(chunks, n, p)


def main():
    bed = Path(os.environ["BED"])
    pc = time.perf_counter
    for case, make in (("B1", lambda th: bench.from_state(bed, th)),
                       ("B2", lambda th: bench.b2_simulation(bed, th))):
        sims = {th: make(th) for th in (1, 2)}
        for s in sims.values():
            s.run(200)
        out = np.zeros(4)
        res = {}
        for _ in range(7):
            for th in (1, 2):
                sim = sims[th]
                numba.set_num_threads(th)
                d, w, p, n, chunks, bounds, width, bufs, sc = buffers(sim)
                P, I = sim.params, sim.iparams
                ut = new_motion_tiles(chunks)
                e, s = sim.energy.copy(), sim.sample.copy()
                kb = np.zeros(w.vel.shape[0])
                contacts = blocked_contact_forces if th == 1 else parallel_contact_forces
                update = blocked_integrate if th == 1 else parallel_integrate
                t0 = pc()
                sim._advance(K)
                res.setdefault(f"advance {th}", []).append((pc() - t0) / K * 1e6)
                T = np.zeros(3)
                for _ in range(K):
                    a = pc()
                    contacts(n, chunks, bounds, width, d, p, e, s, P, I, False, False, bufs, sc)
                    b = pc()
                    wall_forces(d, w, p, kb, e, s, P, I, False, False)
                    c = pc()
                    update(n, chunks, d, P, I, e, s, False, bufs[4], bufs[5], ut)
                    T += (b - a, c - b, pc() - c)
                for k, v in zip(("contacts", "walls", "update"), T):
                    res.setdefault(f"{k} {th}", []).append(v / K * 1e6)
                if th == 2:
                    empty_region(chunks, out)
                    t0 = pc()
                    for _ in range(10 * K):
                        empty_region(chunks, out)
                    res.setdefault("empty region 2", []).append((pc() - t0) / (10 * K) * 1e6)
        med = {k: float(np.median(v)) for k, v in res.items()}
        line = ", ".join(f"{k} {v:.0f}" for k, v in med.items())
        for th in (1, 2):
            other = (med[f"advance {th}"] - med[f"contacts {th}"] - med[f"walls {th}"]
                     - med[f"update {th}"])
            line += f"; advance {th} less its passes {other:.0f}"
        rounds = {k: [f"{x:.0f}" for x in v] for k, v in res.items() if k.startswith("advance")}
        print(case, line, rounds, flush=True)


if __name__ == "__main__":
    main()
