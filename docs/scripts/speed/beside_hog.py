"""One thread of B1 and B2 from the bench bed beside a neighbour on the other core: 200 steps,
then the best of three 1,000-step calls, us a step. With ``neighbour_hog.py`` started first (or
nothing), LABEL naming it, for example, in rounds:

    for hog in none vector "stream 131072" "stream 1048576"; do
      [ "$hog" != none ] && { python docs/scripts/speed/neighbour_hog.py $hog & }; sleep 1.5
      BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/beside_hog.py "$hog"
      [ "$hog" != none ] && kill $!; wait; done
"""
import os, sys, time
from pathlib import Path
import numpy as np
from crushsim import bench
from crushsim.threads import ThreadChoice
bed = Path(os.environ["BED"])
out = []
for case, make in (("B1", lambda: bench.from_state(bed, 1)), ("B2", lambda: bench.b2_simulation(bed, 1))):
    sim = make(); sim.threads = ThreadChoice(1, adaptive=False); sim.run(200)
    best = []
    for _ in range(3):
        t0 = time.perf_counter(); sim.run(1000); best.append((time.perf_counter() - t0) * 1e3)
    out.append(f"{case} {min(best):.1f}")
print(sys.argv[1], " ".join(out), flush=True)
