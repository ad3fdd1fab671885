"""Inside the contact and update passes on one thread and on two, B1 and B2 from the bench bed:
``region_busy.py``'s harness (the two regions with clock readings round each block, 1,000
steps of the passes from one state, medians) run with numba's threads set to one, then two,
two rounds: each block's time on one thread against its time on two, from the same state.
``CHUNKS`` blocks (4 unless set), ``THREADS`` the thread counts in turn ("1 2" unless set),
``ROUNDS`` rounds (2 unless set); the sum of the block medians after them:

    BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/region_threads.py
    CHUNKS=8 THREADS=1 ROUNDS=1 BED=... python docs/scripts/speed/region_threads.py
"""
import os
from pathlib import Path
import numba
from passes import prepared
from region_clocks import report, timed_regions
from crushsim import bench

bed = Path(os.environ["BED"])  # the bench bed, <bench cache>/bed_15000.h5
for case, make in (("B1", lambda: bench.from_state(bed, 2)), ("B2", lambda: bench.b2_simulation(bed, 2))):
    sim = make(); sim.run(200)
    x = prepared(sim, int(os.environ.get("CHUNKS", 4)))
    for rnd in range(int(os.environ.get("ROUNDS", 2))):
        for th in [int(t) for t in os.environ.get("THREADS", "1 2").split()]:
            numba.set_num_threads(th)
            print(case, th, "threads, round", rnd)
            rc, ru = timed_regions(sim, x, 1000)
            report(case + " contacts", rc); report(case + " update", ru)
