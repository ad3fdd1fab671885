"""Two threads against one on B1 and B2, the passes in their 4 blocks either way: 2,000 steps after
200 from the bench bed, ``ROUNDS`` (default 7) alternating rounds; M particle-steps/s, and the
ratio within each round (the two runs of a round are seconds apart, so a slow spell of the shared
machine falls on both), with their medians:

    BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/threads_ratio.py
"""
import os, time
from pathlib import Path
import numpy as np
from crushsim import bench
from crushsim.threads import ThreadChoice


def rate(make, threads, steps=2000):
    sim = make()
    sim.threads = ThreadChoice(threads, adaptive=False)
    sim.run(200)
    t0 = time.perf_counter()
    sim.run(steps)
    return sim.disks.n * steps / (time.perf_counter() - t0) / 1e6


def main(rounds=int(os.environ.get("ROUNDS", 7))):
    bed = Path(os.environ["BED"])
    for case, make in (("B1", lambda: bench.from_state(bed, 2)),
                       ("B2", lambda: bench.b2_simulation(bed, 2))):
        one, two = [], []
        for _ in range(rounds):
            one.append(rate(make, 1))
            two.append(rate(make, 2))
        ratios = np.array(two) / np.array(one)
        def listed(xs):
            return f"{' '.join(f'{x:.2f}' for x in xs)} (median {np.median(xs):.2f})"
        print(f"{case}: 1 thread {listed(one)}; 2 threads {listed(two)}; "
              f"2 / 1 by round {listed(ratios)}", flush=True)


if __name__ == "__main__":
    main()
