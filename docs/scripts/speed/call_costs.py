"""What a kernel call costs beyond its steps, B1 after 200 steps, one thread and two: the
bundles, ``advance`` for 0, 1, 2 and 5 steps (best of 5 blocks, us a call):

    BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/call_costs.py
"""
import os
from pathlib import Path
import numba
from passes import best
from crushsim import bench
from crushsim.kernels import layout as L
from crushsim.kernels.step import advance
bed = Path(os.environ["BED"])  # the bench bed, <bench cache>/bed_15000.h5
sim = bench.from_state(bed, 2); sim.run(200)
n = sim.disks.n
b = sim._bundles()
print("bundles", best(lambda: sim._bundles(), calls=50))
for th in (1, 2):
    numba.set_num_threads(th); sim.iparams[L.THREADED] = th - 1; sim.iparams[L.TRIAL_STEPS] = 0
    print(th, "advance(0)", best(lambda: advance(0, n, *b, sim.params, sim.iparams, sim.energy, sim.sample), calls=50))
    print(th, "advance(1)", best(lambda: advance(1, n, *b, sim.params, sim.iparams, sim.energy, sim.sample), calls=20))
    print(th, "advance(2)", best(lambda: advance(2, n, *b, sim.params, sim.iparams, sim.energy, sim.sample), calls=20))
    print(th, "advance(5)", best(lambda: advance(5, n, *b, sim.params, sim.iparams, sim.energy, sim.sample), calls=20))
