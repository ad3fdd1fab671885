"""What finding the blocks' halo widths costs (``kernels/parallel.py: halo_widths``), which
until session 11 each block of the contact pass did at every step, and now ``split_blocks``
does where the list or the blocks change (after a rebuild, every 100 steps): B1 and B2 after
200 steps, the passes' 4 blocks, median of 7 blocks of 1,000 calls, us:

    BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/halo_scan.py
"""
import os, time
from pathlib import Path
import numpy as np
from crushsim import bench
from crushsim.kernels.parallel import balance, halo_widths


def main(chunks=4, calls=1000):
    bed = Path(os.environ["BED"])
    for case, make in (("B1", lambda: bench.from_state(bed, 1)),
                       ("B2", lambda: bench.b2_simulation(bed, 1))):
        sim = make(); sim.run(200)
        d, _, p = sim._bundles(); n = sim.disks.n
        bounds, width = np.zeros(chunks + 1, np.int64), np.zeros(chunks, np.int64)
        balance(n, chunks, p.rowptr, d.coord, bounds)
        halo_widths(chunks, bounds, p.rowptr, p.col, width)
        out = []
        for _ in range(7):
            t0 = time.perf_counter()
            for _ in range(calls):
                halo_widths(chunks, bounds, p.rowptr, p.col, width)
            out.append((time.perf_counter() - t0) / calls * 1e6)
        print(f"{case}: {p.rowptr[n]} pairs in 4 blocks, halos {' '.join(map(str, width))} disks: "
              f"{np.median(out):.1f} us a step", flush=True)


if __name__ == "__main__":
    main()
