"""Inside the two-thread contact and update passes, B1 and B2 from the bench bed: each block's
time and thread, each thread's busy time against the region's (from its start to the end of its
last block), 1,500 steps of the passes from one state, medians; and the serial halos' time.
Harness copies of the two regions with clock readings around each block (as at session 16's
start: halos added serially after the contact pass):

    BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/region_busy.py
"""
import os
from pathlib import Path
import numba, numpy as np
from passes import prepared
from region_clocks import report, timed_regions
from crushsim import bench

bed = Path(os.environ["BED"])  # the bench bed, <bench cache>/bed_15000.h5
numba.set_num_threads(2)
for case, make in (("B1", lambda: bench.from_state(bed, 2)), ("B2", lambda: bench.b2_simulation(bed, 2))):
    sim = make(); sim.run(200)
    x = prepared(sim)
    print(case, "bounds", x.bounds, "width", x.width)
    rc, ru = timed_regions(sim, x, 1500)
    report(case + " contacts", rc); report(case + " update", ru)
    print("   halos us median", np.median(rc[:, 1, 3] - rc[:, 0, 3]) / 1e3)
