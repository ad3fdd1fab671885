"""The bench's calls alternated on one thread and two within one run (``bench.alternate``), with
calls of 200 steps (ten pairs) and of 1,000 (six pairs), two rounds each, B1 and B2: each
pair's two threads over one, the median, and the median rates:

    BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/alternated_calls.py
"""
import os
import numpy as np
from pathlib import Path
from crushsim import bench
bed = Path(os.environ["BED"])  # the bench bed, <bench cache>/bed_15000.h5
for steps in (200, 1000, 200, 1000):
    for case, make in (("B1", lambda: bench.from_state(bed, 2)), ("B2", lambda: bench.b2_simulation(bed, 2))):
        pairs = bench.alternate(make(), 6 if steps == 1000 else 10, steps)
        r = [b / a for a, b in pairs]
        print(steps, case, " ".join(f"{x:.2f}" for x in r), "median %.2f" % np.median(r),
              "1T %.1f 2T %.1f" % (np.median([a for a, b in pairs]), np.median([b for a, b in pairs])), flush=True)
