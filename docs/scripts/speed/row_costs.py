"""What a history row costs against the kernel's chunk between two rows, for each study: a
crushable twin from its recorded sample, one chunk run, then ``books.history_row`` and the
protocol's own ``observe`` timed 50 times each (one thread):

    NUMBA_NUM_THREADS=1 python docs/scripts/speed/row_costs.py SAMPLES NAME...

SAMPLES is a folder of recorded samples (``make all``'s results/all); NAME a scenario file's
stem (``ring_shear_150kN`` starts from ``ring_shear``'s sample, as its file says).
"""
import sys
import time
from pathlib import Path

from crushsim import books, runner
from crushsim.engine import Simulation
from crushsim.scenario import load
from crushsim.study import registry

ROOT = Path(__file__).resolve().parents[3]
SAMPLE_OF = {"ring_shear_150kN": "ring_shear"}


def simulation(name: str, samples: Path) -> Simulation:
    sc = load(ROOT / "scenarios" / f"{name}.toml")
    sample = samples / f"{SAMPLE_OF.get(name, name)}_sample.h5"
    disks, walls, contacts, saved = runner.read_sample(sample)
    sim = Simulation(sc, disks, walls, **runner.sample_state(contacts, saved))
    first = registry()[sc.run.protocol].load(sc)[0]
    sim.observe = first.observe
    first.begin(sim)
    return sim


def per_call(f, count: int = 50) -> float:
    t0 = time.perf_counter()
    for _ in range(count):
        f()
    return (time.perf_counter() - t0) / count


def main() -> None:
    samples = Path(sys.argv[1])
    for name in sys.argv[2:]:
        sim = simulation(name, samples)
        every = sim.history_every.interval
        sim.run(every)
        chunk = per_call(lambda: sim._advance(every), 3)
        row = per_call(lambda: books.history_row(sim))
        observe = per_call(lambda: sim.observe(sim))
        print(f"{name:18s} {sim.disks.n:6d} disks, a row every {every:5d} steps: chunk "
              f"{1e3 * chunk:8.2f} ms, row {1e3 * row:6.3f} ms ({100 * row / chunk:5.1f} %), "
              f"of which observe {1e3 * observe:6.3f} ms")


if __name__ == "__main__":
    main()
