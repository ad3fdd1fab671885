"""The first settling of a field sample, every 10,000 steps: unbalanced-force ratio, largest
and rms speed, top and mean height of the disks, coordination; until the stage's quiescence:

    python docs/scripts/speed/heap_trace.py FILE [table.key=value ...]
"""
import dataclasses, sys, time
import numpy as np
from crushsim.scenario import load, with_settings
from crushsim.study import registry
from crushsim.engine import Simulation
sc = load(sys.argv[1])
if len(sys.argv) > 2: sc = with_settings(sc, sys.argv[2:])
protocol = registry()[sc.run.protocol]
unb = dataclasses.replace(sc, breakage=None)
disks, walls = protocol.build(unb)
sim = Simulation(unb, disks, walls)
stages = protocol.prepare(unb)[:1]
st = stages[0]
steps = st.begin(sim)
d = sim.disks
print("dt0", sim.dt0, "ymax0", d.pos[:d.n,1].max(), "ymin0", d.pos[:d.n,1].min())
k = 0
while sim.step < steps:
    sim.run(10000)
    k += 1
    n = d.n
    v2 = (d.vel[:n]**2).sum(1)
    print(f"{sim.step:8d} ratio {sim.unbalanced_ratio():9.3g} vmax {np.sqrt(v2.max()):8.3g} vrms {np.sqrt(v2.mean()):8.3g} ytop {d.pos[:n,1].max():.4f} ymean {d.pos[:n,1].mean():.4f} coord {d.coord[:n].mean():.3f}", flush=True)
    if st.until(sim): break
