"""The pair search (kernels/neighbours.py: build_pairs) of this checkout, in one search, in 4
blocks of rows on one thread and on two, against commit ab79ce5's (read with ``git show``): the
same list each time (and the same count asked for when ``col`` is too small), the median of 7
blocks of 5 calls each, ms, on B1 and B2 after 200 steps:

    BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/pair_search.py
"""
import os, time
from pathlib import Path
import numpy as np
import numba
from crushsim import bench
from crushsim.kernels import layout as L, neighbours
from select_gather import BEFORE, at  # the same harness (this folder)

before = at(BEFORE, "neighbours")


def median_ms(f, blocks=7, calls=5):
    f()
    out = []
    for _ in range(blocks):
        t0 = time.perf_counter()
        for _ in range(calls):
            f()
        out.append((time.perf_counter() - t0) / calls * 1e3)
    return float(np.median(out))


def main():
    bed = Path(os.environ["BED"])
    for case, make in (("B1", lambda: bench.from_state(bed, 2)),
                       ("B2", lambda: bench.b2_simulation(bed, 2))):
        sim = make(); sim.run(200)
        d = sim.disks; n = d.n
        skin, per, cap = sim.params[L.SKIN], sim.params[L.PERIOD], sim.contacts.col.shape[0]
        ways = {BEFORE: (lambda r, c: before.build_pairs(n, d.pos, d.radius, skin, r, c, per), 1),
                "now, one search": (lambda r, c: neighbours.build_pairs(
                    n, d.pos, d.radius, skin, r, c, per, 1, False), 1),
                "now, 4 blocks, 1 thread": (lambda r, c: neighbours.build_pairs(
                    n, d.pos, d.radius, skin, r, c, per, 4, False), 1),
                "now, 4 blocks, 2 threads": (lambda r, c: neighbours.build_pairs(
                    n, d.pos, d.radius, skin, r, c, per, 4, True), 2)}
        ref, line = None, []
        for name, (f, threads) in ways.items():
            numba.set_num_threads(threads)
            rowptr, col = np.zeros(n + 1, np.int64), np.zeros(cap, np.int64)
            got = f(rowptr, col)
            ref = ref or (got, rowptr.copy(), col[:got].copy())
            same = (got == ref[0] and np.array_equal(rowptr, ref[1])
                    and np.array_equal(col[:got], ref[2]))
            short = f(np.zeros(n + 1, np.int64), np.zeros(got - 5, np.int64)) == -got
            line.append(f"{name} {median_ms(lambda: f(rowptr, col)):.2f} ms"
                        f"{'' if same and short else ' DIFFERENT'}")
        print(f"{case} ({n} disks, {ref[0]} pairs): " + "; ".join(line), flush=True)


if __name__ == "__main__":
    main()
