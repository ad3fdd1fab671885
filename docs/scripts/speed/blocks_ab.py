"""The passes in more blocks than 4 (``parameters.PARALLEL_BLOCKS``), B1 and B2 from the bench
bed, each block count a run of its own in one process, calls of 1,000 steps on one thread and
on two, the block counts alternated (which first, in turn), medians and the ratios to the first
count by round. More blocks let the one region's claims even out a thread the host slows, but
group the sums otherwise (the results of every run of 2,000 disks or more would change):

    BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/blocks_ab.py [rounds] ["4 8 16"]

(session 17 ran it as ``blocks_ab.py 6``: 4 blocks against 8.)
"""
import os
import sys, time
from pathlib import Path
import numpy as np
from crushsim import bench, parameters
from crushsim.threads import ThreadChoice
bed = Path(os.environ["BED"])  # the bench bed, <bench cache>/bed_15000.h5
rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 6
counts = [int(c) for c in sys.argv[2].split()] if len(sys.argv) > 2 else [4, 8]
for case, make in (("B1", lambda: bench.from_state(bed, 2)), ("B2", lambda: bench.b2_simulation(bed, 2))):
    sims = {}
    for chunks in counts:
        parameters.PARALLEL_BLOCKS = chunks
        sims[chunks] = make(); sims[chunks].run(200)
    res = {(c, t): [] for c in counts for t in (1, 2)}
    for r in range(rounds):
        turn = counts[r % len(counts):] + counts[: r % len(counts)]
        for t in (1, 2):
            for c in turn:
                sim = sims[c]; sim.threads = ThreadChoice(t, adaptive=False)
                t0 = time.perf_counter(); sim.run(1000); res[(c, t)].append((time.perf_counter() - t0) * 1e3)
    first = counts[0]
    for t in (1, 2):
        line = f"{case} {t}T: {first} blocks {np.median(res[(first, t)]):.0f} us/step"
        for c in counts[1:]:
            a, b = np.array(res[(first, t)]), np.array(res[(c, t)])
            line += f", {c} blocks {np.median(b):.0f} ({c}/{first} by round {np.round(b / a, 3)} median {np.median(b / a):.3f})"
        print(line, flush=True)
    for c in counts:
        r1 = np.array(res[(c, 1)]) / np.array(res[(c, 2)])
        print(f"{case} 2T/1T, {c} blocks: {np.round(r1, 2)} median {np.median(r1):.2f}", flush=True)
