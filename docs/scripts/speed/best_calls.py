"""Whole runs of B1 and B2 from the bench bed on a fixed thread count: 200 steps, then the best
of three 1,000-step calls, us a step. Run from the checkout to time (``PYTHONPATH``), each on
its own compile cache, and alternate the checkouts' processes:

    BED=<bench cache>/bed_15000.h5 PYTHONPATH=<checkout> python docs/scripts/speed/best_calls.py THREADS LABEL
"""
import os
import sys
import time
from pathlib import Path

from crushsim import bench
from crushsim.threads import ThreadChoice

bed = Path(os.environ["BED"])  # the bench bed, <bench cache>/bed_15000.h5
threads, label = int(sys.argv[1]), sys.argv[2]
out = []
for case, make in (("B1", lambda: bench.from_state(bed, 2)), ("B2", lambda: bench.b2_simulation(bed, 2))):
    sim = make()
    sim.threads = ThreadChoice(threads, adaptive=False)
    sim.run(200)
    best = []
    for _ in range(3):
        t0 = time.perf_counter()
        sim.run(1000)
        best.append((time.perf_counter() - t0) / 1000 * 1e6)
    out.append(f"{case} {min(best):.1f}")
print(label, threads, " ".join(out), flush=True)
