"""B5 traced: B1 beside a Python busy loop, three rounds of one thread then the automatic
choice (``threads = 0``), 10,000 steps each after the bench's 200 untimed ones; for each run
its speed, how often the choice switched, the counts of its first kernel calls and the speed
of each of its first eight calls (M particle-steps/s):

    BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/b5_trace.py
"""
import os
from pathlib import Path

import numpy as np

from crushsim import bench
from crushsim import threads as T

log = []
_measured = T.ThreadChoice.measured


def measured(self, seconds, particle_steps, ended_on, trial=None):
    log.append((self.current, seconds, particle_steps))
    return _measured(self, seconds, particle_steps, ended_on, trial)


def main():
    bed = Path(os.environ["BED"])
    T.ThreadChoice.measured = measured
    with bench.competitor():
        for r in range(3):
            for threads in (1, 0):
                log.clear()
                sim = bench.from_state(bed, threads, every=500)
                res = bench.timed("B5", "crushsim", sim, 10000)
                used = [c for c, _, _ in log]
                rates = [p / s / 1e6 for _, s, p in log]
                print(r, threads, f"{res.particle_steps_per_second / 1e6:.2f} M/s", "switches",
                      sim.threads.switches, "counts", used[:6], "...", "rates",
                      " ".join(f"{x:.1f}" for x in rates[:8]),
                      f"| median rate {np.median(rates):.2f}", flush=True)


if __name__ == "__main__":
    main()
