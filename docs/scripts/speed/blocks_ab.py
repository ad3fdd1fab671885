"""The passes in 8 blocks against 4 (``parameters.PARALLEL_BLOCKS``), B1 and B2 from the bench
bed, each as two runs in one process, calls of 1,000 steps on one thread and on two, the two
block counts alternated (which first, in turn), six rounds, medians and the ratios by round.
More blocks let the one region's claims even out a thread the host slows, but group the sums
otherwise (the results of every run of 2,000 disks or more would change):

    BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/blocks_ab.py [rounds]
"""
import os
import sys, time
from pathlib import Path
import numpy as np
from crushsim import bench, parameters
from crushsim.threads import ThreadChoice
bed = Path(os.environ["BED"])  # the bench bed, <bench cache>/bed_15000.h5
rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 6
for case, make in (("B1", lambda: bench.from_state(bed, 2)), ("B2", lambda: bench.b2_simulation(bed, 2))):
    sims = {}
    for chunks in (4, 8):
        parameters.PARALLEL_BLOCKS = chunks
        sims[chunks] = make(); sims[chunks].run(200)
    res = {(c, t): [] for c in (4, 8) for t in (1, 2)}
    for r in range(rounds):
        order = [(c, t) for t in (1, 2) for c in ((4, 8) if r % 2 == 0 else (8, 4))]
        for c, t in order:
            sim = sims[c]; sim.threads = ThreadChoice(t, adaptive=False)
            t0 = time.perf_counter(); sim.run(1000); res[(c, t)].append((time.perf_counter() - t0) * 1e3)
    for t in (1, 2):
        a, b = np.array(res[(4, t)]), np.array(res[(8, t)])
        print(f"{case} {t}T: 4 blocks {np.median(a):.0f} us/step, 8 blocks {np.median(b):.0f}, 8/4 by round {np.round(b/a, 3)} median {np.median(b/a):.3f}", flush=True)
    r1 = np.array(res[(4, 1)]) / np.array(res[(4, 2)]); r2 = np.array(res[(8, 1)]) / np.array(res[(8, 2)])
    print(f"{case} 2T/1T: 4 blocks {np.round(r1, 2)} median {np.median(r1):.2f}; 8 blocks {np.round(r2, 2)} median {np.median(r2):.2f}", flush=True)
