"""The spread of kernel calls' times on one thread and on two: B1 from the bench bed, 100 calls
of ``K`` (default 20) steps after 200, two rounds; percentiles 5, 25, 50, 75, 95 and the mean,
us a step:

    BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/call_spread.py
"""
import os
import time
from pathlib import Path

import numpy as np

from crushsim import bench
from crushsim.threads import ThreadChoice


def main():
    bed = Path(os.environ["BED"])
    k = int(os.environ.get("K", 20))
    for _ in range(2):
        for threads in (1, 2):
            sim = bench.from_state(bed, 2)
            sim.threads = ThreadChoice(threads, adaptive=False)
            sim.run(200)
            times = []
            for _ in range(100):
                t0 = time.perf_counter()
                sim.run(k)
                times.append((time.perf_counter() - t0) / k * 1e6)
            q = np.percentile(times, [5, 25, 50, 75, 95])
            print(threads, "thread(s): us a step, percentiles 5 25 50 75 95:",
                  " ".join(f"{x:.0f}" for x in q), f"mean {np.mean(times):.0f}", flush=True)


if __name__ == "__main__":
    main()
