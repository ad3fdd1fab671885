"""`crushsim bench`: standard cases that time the compiled core.

B1 dense bed: 15,000 disks of r = 3 mm +-10 %, kn = ks = 1e8 N/m, mu = 0.7, on a hexagonal
   lattice in a walled box 0.6 m wide, settled under gravity with local damping, then timed.
B2 crushed bed: the same box with 12,000 originals of which 400 are broken into the 8-fragment
   template and 30 of their R/6 fragments broken again: about 15,000 disks, radius ratio 1:36.
B3 small systems: 48 and 230 disks in a box, wall-clock time per step.
Each case reports particle-steps per second (disks x steps / kernel seconds), contacts per disk,
neighbour-list rebuilds per 1000 steps, the cost of one rebuild per disk, and the energy closure
error of its timed run, so that a fast but wrong core cannot pass.
"""

import json
import resource
import time
from dataclasses import asdict, dataclass

import numpy as np

from crushsim.breakage import break_batch
from crushsim.engine import Simulation
from crushsim.kernels import layout as L
from crushsim.scenario import loads
from crushsim.state import make_disks, make_walls

SCENARIO = """
[run]
name = "bench"
protocol = "oedometer"
[box]
width = 0.6
height = 2.0
[disks]
count = 1
radius = 0.003
[gravity]
[damping]
[oedometer]
stop_strain = 0.1
[output]
history_every = {every}
snapshot_every = 100000000
"""


@dataclass
class Result:
    case: str
    disks: int
    steps: int
    seconds: float
    particle_steps_per_second: float
    us_per_step: float
    contacts_per_disk: float
    rebuilds_per_1000_steps: float
    rebuild_ns_per_disk: float
    energy_error: float


def lattice_bed(n: int, width: float, radius: float, spread: float, seed: int):
    """``n`` disks of radii r (1 +- spread), stacked in the rows of a hexagonal lattice of
    spacing 2 r_max across a box of ``width``: each disk keeps its lattice x and sits at the
    height where it touches the higher of its two supports below (the floor for the first row),
    so the bed is dense and in contact from the start. Returns (x, y, r)."""
    rng = np.random.default_rng(seed)
    r_max = radius * (1 + spread)
    a = 2.0 * r_max * 1.001
    per_row = int((width - a) / a)
    rows = -(-n // per_row)
    r = radius * (1.0 + spread * rng.uniform(-1.0, 1.0, rows * per_row))
    x = np.empty(rows * per_row)
    y = np.empty(rows * per_row)
    col = np.arange(per_row)
    for k in range(rows):
        row = slice(k * per_row, (k + 1) * per_row)
        x[row] = r_max + a * (col + 0.5 * (k % 2))
        if k == 0:
            y[row] = r[row]
            continue
        below = slice((k - 1) * per_row, k * per_row)
        height = np.zeros(per_row)
        for shift in (-0.5, 0.5):  # the two supports, a/2 to either side
            c = col + 0.5 * (k % 2) - 0.5 * ((k - 1) % 2) + shift
            ok = (c >= 0) & (c < per_row) & (c == np.round(c))
            s_idx = np.round(c[ok]).astype(int)
            xs, ys, rs = x[below][s_idx], y[below][s_idx], r[below][s_idx]
            reach = rs + r[row][ok]
            h = ys + np.sqrt(reach**2 - (x[row][ok] - xs) ** 2)
            height[ok] = np.maximum(height[ok], h)
        y[row] = height
    return x[:n], y[:n], r[:n]


def bed_simulation(x, y, r, width, every=1000):
    sc = loads(SCENARIO.format(every=every))
    d = make_disks(x, y, r, 2500.0, 1e8, 1e8, 0.7, spare=0.2)
    top = float((y + r).max()) * 1.5 + 0.01
    walls = make_walls({"bottom": [(0.0, 0.0, width, 0.0)], "left": [(0.0, 0.0, 0.0, top)],
                        "right": [(width, 0.0, width, top)]}, 1e9, 1e9, 0.7)
    return Simulation(sc, d, walls)


def crush_some(sim: Simulation, count: int, radius: float, seed: int) -> None:
    """Break ``count`` disks of the given radius into the template (random load directions)."""
    d = sim.disks
    rng = np.random.default_rng(seed)
    pick = rng.choice(np.flatnonzero(np.isclose(d.radius[: d.n], radius, rtol=0.11)), count,
                      replace=False)
    d.util[: d.n] = 0.0
    d.util[pick] = 2.0
    angle = rng.uniform(0, np.pi, d.n)
    d.pdir[: d.n, 0], d.pdir[: d.n, 1] = np.cos(angle), np.sin(angle)
    from crushsim.scenario import Breakage

    break_batch(d, sim.contacts, Breakage(), 0, sim.step, sim.t)
    d.util[: d.n] = 0.0
    sim.rebuild()
    sim.update_timestep()


def settle_bed(sim: Simulation, steps: int) -> None:
    """Close the lattice's gaps: ten times gravity for 3/4 of ``steps``, then normal gravity."""
    g = sim.params[L.GY]
    sim.params[L.GY] = 10.0 * g
    sim.run(3 * steps // 4)
    sim.params[L.GY] = g
    sim.run(steps - 3 * steps // 4)


def timed(case: str, sim: Simulation, steps: int) -> Result:
    """Time ``steps`` steps of a prepared simulation."""
    rebuilds0 = _rebuild_count(sim)
    k0, ps0 = sim.kernel_seconds, sim.particle_steps
    t0 = time.perf_counter()
    sim.run(steps)
    wall = time.perf_counter() - t0
    kernel = sim.kernel_seconds - k0
    n = sim.disks.n
    rebuilds = _rebuild_count(sim) - rebuilds0
    t1 = time.perf_counter()
    for _ in range(5):
        sim.rebuild()
    rebuild_ns = (time.perf_counter() - t1) / 5 / n * 1e9
    return Result(case=case, disks=n, steps=steps, seconds=wall,
                  particle_steps_per_second=(sim.particle_steps - ps0) / kernel,
                  us_per_step=wall / steps * 1e6, contacts_per_disk=sim.coordination(),
                  rebuilds_per_1000_steps=1000.0 * rebuilds / steps,
                  rebuild_ns_per_disk=rebuild_ns, energy_error=sim.budget()["energy_error"])


def _rebuild_count(sim: Simulation) -> int:
    return int(sim.rebuild_count)


def b1(steps: int = 2000, settle: int = 10000) -> Result:
    x, y, r = lattice_bed(15000, 0.6, 0.003, 0.1, seed=1)
    sim = bed_simulation(x, y, r, 0.6)
    settle_bed(sim, settle)
    return timed("B1 dense bed", sim, steps)


def b2(steps: int = 2000, settle: int = 10000) -> Result:
    x, y, r = lattice_bed(12000, 0.6, 0.003, 0.1, seed=1)
    sim = bed_simulation(x, y, r, 0.6)
    crush_some(sim, 400, 0.003, seed=2)
    crush_some(sim, 30, 0.0005, seed=3)
    settle_bed(sim, settle)
    return timed("B2 crushed bed", sim, steps)


def b3(n: int, steps: int = 20000) -> Result:
    width = 0.006 * np.sqrt(n) * 1.5
    x, y, r = lattice_bed(n, width, 0.003, 0.1, seed=1)
    sim = bed_simulation(x, y, r, width, every=steps)
    settle_bed(sim, 10000)
    return timed(f"B3 {n} disks", sim, steps)


def peak_memory_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def table(results: list[Result]) -> str:
    head = (f"{'case':<16}{'disks':>7}{'steps':>7}{'Mpart-steps/s':>15}{'us/step':>10}"
            f"{'contacts/disk':>15}{'rebuilds/1k':>13}{'ns/disk/rebuild':>17}{'energy err':>12}")
    lines = [head]
    for r in results:
        lines.append(f"{r.case:<16}{r.disks:>7}{r.steps:>7}{r.particle_steps_per_second / 1e6:>15.2f}"
                     f"{r.us_per_step:>10.2f}{r.contacts_per_disk:>15.2f}"
                     f"{r.rebuilds_per_1000_steps:>13.2f}{r.rebuild_ns_per_disk:>17.0f}"
                     f"{r.energy_error:>12.2e}")
    return "\n".join(lines)


def to_json(results: list[Result], extra: dict) -> str:
    return json.dumps({"results": [asdict(r) for r in results], **extra}, indent=2)
