"""B3, the bench's small scenes (48 and 230 disks settled in a box), in the checkout it runs in:
us a step, median and best of 7 runs of 20,000 steps after 200 (docs/performance.md, session 9):

    NUMBA_NUM_THREADS=1 python docs/scripts/speed/b3_steps.py
"""
import time
import numpy as np
from crushsim import bench
for n in (48, 230):
    res = []
    for _ in range(7):
        sim = bench.small_simulation(n)
        sim.run(200)
        t0 = time.perf_counter(); sim.run(20000); res.append((time.perf_counter() - t0) / 20000 * 1e6)
    print(f"B3 {n}: median {np.median(res):.2f} us/step, best {min(res):.2f}")
