"""A run's first calls beside a competing process: a fresh B1 from the bench bed, beside a Python
busy loop, its first 3,000 steps (history every 1,000: three kernel calls after a first step)
on the automatic choice, then on one thread, in one process; M particle-steps/s and their
ratio. Session 14 ran it alternately from two checkouts, five rounds:

    BED=<bench cache>/bed_15000.h5 PYTHONPATH=<checkout> python docs/scripts/speed/first_calls.py
"""
import os
import time
from pathlib import Path

from crushsim import bench


def main():
    bed = Path(os.environ["BED"])
    out = []
    with bench.competitor():
        for threads in (0, 1):
            sim = bench.from_state(bed, threads, every=1000)
            sim.run(1)  # loads the compiled loop, builds the lists
            t0 = time.perf_counter()
            sim.run(3000)
            out.append(sim.disks.n * 3000 / (time.perf_counter() - t0) / 1e6)
    print(f"automatic {out[0]:.2f}, one thread {out[1]:.2f}, ratio {out[0] / out[1]:.3f}")


if __name__ == "__main__":
    main()
