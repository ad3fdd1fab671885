"""Steps, wall time and neighbour-list rebuilds of each preparation stage of a scenario,
prepared as a recorded sample is (breakage off, the construction stages comparing forces with
the scenario's strength law):

    python docs/scripts/speed/stages.py FILE [table.key=value ...]

e.g. ``stages.py docs/scripts/speed/pile_small.toml settle.beta_n=0.7 settle.alpha=0.3``."""
import dataclasses, sys, time
from crushsim.scenario import load, with_settings
from crushsim.study import registry
from crushsim.engine import Simulation

path = sys.argv[1]
sets = sys.argv[2:]
sc = load(path)
if sets:
    sc = with_settings(sc, sets)
protocol = registry()[sc.run.protocol]
unb = dataclasses.replace(sc, breakage=None)
disks, walls = protocol.build(unb)
sim = Simulation(unb, disks, walls)
sim.strength_model = sc.breakage
rec = []
state = {"stage": None, "step": 0, "t": time.perf_counter(), "rb": 0}
def close_stage(s, now):
    """Record the stage under way: its steps, wall seconds and rebuilds."""
    rec.append((state["stage"], s.step - state["step"], now - state["t"],
                s.rebuild_count - state["rb"]))
def prog(s):
    if s.stage != state["stage"]:
        now = time.perf_counter()
        if state["stage"] is not None:
            close_stage(s, now)
        state.update(stage=s.stage, step=s.step, t=now, rb=s.rebuild_count)
sim.progress = prog
t0 = time.perf_counter()
sim.run_stages(protocol.prepare(unb))
now = time.perf_counter()
close_stage(sim, now)
for name, n, t, rb in rec:
    print(f"{name:30s} {n:9d} steps {t:8.1f} s {rb:7d} rebuilds")
print(f"energy error {sim.budget()['energy_error']:.3g}"); print(f"total {sim.step} steps {now-t0:.1f} s; n={sim.disks.n}; notes={ {k: round(v,4) for k,v in sim.notes.items()} }")
