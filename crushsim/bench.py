"""`crushsim bench`: standard cases that time the compiled core, optionally beside LAMMPS.

B1 dense bed: 15,000 disks of r = 3 mm +-10 %, kn = ks = 1e8 N/m, mu = 0.7, walls 1e9 N/m, in a
   box 0.6 m wide, placed at random and settled under gravity (made once, about two minutes,
   and kept in the cache folder as a saved state), then timed for a fixed number of steps.
B2 crushed bed: B1's bed less its 3,000 highest disks, with 400 disks broken into the
   8-fragment template and 30 of their R/6 fragments broken again: 15,010 disks, radius ratio
   1:36 (and a timestep 36 times smaller, so the same steps cover less time).
B3 small systems: 48 and 230 disks settled in a box, wall-clock time per step.
B4 scaling: B1 and B2 on 1 and 2 threads, in the rounds and in calls alternated within one run;
   beside each round's two-thread run, what the machine's two cores give two threads at that
   moment with nothing of crushsim's in the way (``host_cores``: a vector loop and a memory
   stream), for a shared machine's cores are not always two whole ones; and during each run,
   crushsim's and LAMMPS's, the share of the CPUs' time the host took (its steal, /proc/stat).
B5 a busy machine: B1 beside one competing CPU-bound process (a Python busy loop), on 1 and 2
   threads and on the automatic choice (``threads = 0``: trials within the kernel calls, on the
   faster of one thread and two, crushsim.threads), for five times B1's steps, in as many
   rounds as B1 (each round one thread and the automatic choice, in turn first, then two
   threads), so that "the automatic choice is never slower than one thread" is judged round by
   round.

Each case reports particle-steps per second (disks x steps / seconds of the timed run), the
coordination number, neighbour-list rebuilds per 1000 steps, the cost of one rebuild per disk,
and the energy drift of the timed run (the change of the budget's closure over it, divided by
the mechanical energy at its start plus the work done during it), so that a fast but wrong
core cannot pass unseen.
"""

import json
import math
from contextlib import contextmanager
import resource
import subprocess
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numba
import numpy as np
from numba import prange

from crushsim import lammps
from crushsim.analysis.statistics import t_interval
from crushsim.breakage import break_batch
from crushsim.assembly.packing import draw_radii, place_disks
from crushsim.engine import Simulation
from crushsim.kernels._jit import jit, jit_parallel
from crushsim.parameters import set_threads
from crushsim.kernels import layout as L
from crushsim.output.states import load_state, save_state
from crushsim.scenario import Breakage, loads
from crushsim.state import disks_from_arrays, make_disks, make_walls
from crushsim.threads import ThreadChoice

BUSY = "B5 busy B1"
THREAD_LABELS = {1: "1", 2: "2", 0: "auto"}  # the keys of a round's rates: "crushsim 1" ...
WIDTH = 0.6  # m
SKIN = 0.0015  # m: the default skin, half the mean radius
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
[numerics]
threads = {threads}
[output]
history_every = {every}
snapshot_every = 1000000000
"""


@dataclass
class Result:
    case: str
    code: str
    threads: int
    disks: int
    steps: int
    seconds: float
    particle_steps_per_second: float
    us_per_step: float
    coordination: float
    rebuilds_per_1000_steps: float
    rebuild_ns_per_disk: float
    energy_drift: float


def scenario(threads: int, every: int = 1000):
    return loads(SCENARIO.format(threads=threads, every=every))


def box_walls(top: float, width: float = WIDTH):
    return make_walls({"bottom": [(0.0, 0.0, width, 0.0)], "left": [(0.0, 0.0, 0.0, top)],
                       "right": [(width, 0.0, width, top)]}, 1e9, 1e9, 0.7)


def settle_bed(n: int, width: float, seed: int = 1, steps: int = 130_000,
               progress=None) -> Simulation:
    """``n`` disks placed at random (area fraction 0.5) and settled: 120,000 steps of free fall
    under a viscous normal dashpot (beta_n = 0.3, no local damping, which would slow the fall
    to 0.3 g), then local damping alone."""
    rng = np.random.default_rng(seed)
    radii = draw_radii(rng, n, 0.003, 0.1)
    height = float(np.pi * (radii**2).sum() / (0.5 * width))
    x, y, r = place_disks(rng, radii, 0.0, width, 0.0, height)
    sim = Simulation(scenario(0), make_disks(x, y, r, 2500.0, 1e8, 1e8, 0.7, spare=0.2),
                     box_walls(height * 1.2, width))
    # settled with a dashpot (the viscous damping sub-model) instead of local damping
    sim.params[L.ALPHA], sim.params[L.BETA_N] = 0.0, 0.3
    sim.iparams[L.DAMPING_MODEL] = L.DAMPING_VISCOUS
    while sim.step < steps - 10_000:
        sim.run(10_000)
        if progress:
            progress(f"settling {n} disks: step {sim.step} of {steps}")
    sim.params[L.ALPHA], sim.params[L.BETA_N] = 0.7, 0.0
    sim.iparams[L.DAMPING_MODEL] = L.DAMPING_NONE
    sim.run(steps - sim.step)
    return sim


def bed(cache: Path, progress=None) -> Path:
    """The settled B1 bed, made once and kept as a saved state in ``cache``."""
    path = Path(cache) / "bed_15000.h5"
    if not path.exists():
        sim = settle_bed(15_000, WIDTH, progress=progress)
        save_state(path, sim.disks, sim.walls, sim.contacts, step=sim.step, t=sim.t, dt0=sim.dt0,
                   scenario_toml="", energy=sim.energy, e0=sim.e0)
    return path


def from_state(path: Path, threads: int, keep: int | None = None,
               every: int = 1000) -> Simulation:
    """A simulation resumed from a saved bed; ``keep`` the number of lowest disks kept."""
    d, w, c, saved = load_state(path)
    if keep is not None:
        order = np.argsort(d.pos[: d.n, 1])[:keep]
        d = disks_from_arrays(keep, {k: v[: d.n][np.sort(order)] for k, v in d.arrays().items()})
        c = None  # the lists are rebuilt (a fresh shear history: the bed is at rest)
    return Simulation(scenario(threads, every), d, w, contacts=c, step=int(saved["step"]),
                      t=float(saved["t"]), dt0=float(saved["dt0"]))


def crush_some(sim: Simulation, count: int, radius: float, seed: int) -> None:
    """Break ``count`` disks of about ``radius`` into the template, load directions at random."""
    d = sim.disks
    rng = np.random.default_rng(seed)
    pick = rng.choice(np.flatnonzero(np.isclose(d.radius[: d.n], radius, rtol=0.11)), count,
                      replace=False)
    d.util[: d.n] = 0.0
    d.util[pick] = 2.0
    angle = rng.uniform(0.0, np.pi, d.n)
    d.pdir[: d.n, 0], d.pdir[: d.n, 1] = np.cos(angle), np.sin(angle)
    break_batch(d, sim.contacts, Breakage(), 0, sim.step, sim.t)
    d.util[: d.n] = 0.0
    sim.rebuild()
    sim.update_timestep()
    set_threads(sim)
    sim.sort_spatially()


def b2_simulation(bed_path: Path, threads: int) -> Simulation:
    sim = from_state(bed_path, threads, keep=12_000)
    crush_some(sim, 400, 0.003, seed=2)
    crush_some(sim, 30, 0.0005, seed=3)
    return sim


def small_simulation(n: int) -> Simulation:
    width = 0.006 * np.sqrt(n) * 1.2
    rng = np.random.default_rng(1)
    radii = draw_radii(rng, n, 0.003, 0.1)
    x, y, r = place_disks(rng, radii, 0.0, width, 0.0, 0.006 * np.sqrt(n) * 2.5)
    sim = Simulation(scenario(1, every=10**6), make_disks(x, y, r, 2500.0, 1e8, 1e8, 0.7),
                     box_walls(0.006 * np.sqrt(n) * 3, width))
    sim.run(100_000)
    return sim


def _drift(sim: Simulation, start: dict) -> float:
    end = sim.budget()

    def closure(b):
        held = (b["e_kin"] + b["e_strain"] + b["d_friction"] + b["d_damping"] + b["d_viscous"]
                + b["d_breakage"])
        return held - b["w_boundary"] - b["w_gravity"]

    work = abs(end["w_boundary"] - start["w_boundary"]) + abs(end["w_gravity"] - start["w_gravity"])
    scale = start["e_kin"] + start["e_strain"] + work
    return (closure(end) - closure(start)) / scale if scale > 0 else 0.0


def timed(case: str, code: str, sim: Simulation, steps: int, warm: int = 200) -> Result:
    """Time ``steps`` steps of a prepared simulation (after ``warm`` untimed ones)."""
    sim.run(warm)
    start, rebuilds0 = sim.budget(), sim.rebuild_count
    t0 = time.perf_counter()
    sim.run(steps)
    wall = time.perf_counter() - t0
    n = sim.disks.n
    rebuilds = sim.rebuild_count - rebuilds0
    t1 = time.perf_counter()
    for _ in range(3):
        sim.rebuild()
    rebuild_ns = (time.perf_counter() - t1) / 3 / n * 1e9
    return Result(case=case, code=code, threads=sim.threads.current, disks=n, steps=steps,
                  seconds=wall, particle_steps_per_second=n * steps / wall,
                  us_per_step=wall / steps * 1e6, coordination=sim.coordination(),
                  rebuilds_per_1000_steps=1000.0 * rebuilds / steps,
                  rebuild_ns_per_disk=rebuild_ns, energy_drift=_drift(sim, start))


def lammps_case(case: str, sim: Simulation, steps: int, ranks: int, workdir: Path) -> Result:
    """The same system and steps in LAMMPS on ``ranks`` MPI ranks."""
    d = sim.disks
    n = d.n
    workdir.mkdir(parents=True, exist_ok=True)
    data = workdir / "bed.data"
    lammps.write_data(data, d.pos[:n, 0], d.pos[:n, 1], d.radius[:n], d.vel[:n, 0], d.vel[:n, 1],
                      d.spin[:n], WIDTH, 2500.0)
    deck = lammps.deck(data, steps=steps, dt=sim.dt, skin=float(sim.params[L.SKIN]), width=WIDTH,
                       radii=d.radius[:n])
    out = lammps.run(workdir, deck, ranks)
    return Result(case=case, code="LAMMPS", threads=ranks, disks=out["atoms"], steps=steps,
                  seconds=out["loop_seconds"],
                  particle_steps_per_second=out["particle_steps_per_second"],
                  us_per_step=out["loop_seconds"] / steps * 1e6, coordination=float("nan"),
                  rebuilds_per_1000_steps=float("nan"), rebuild_ns_per_disk=float("nan"),
                  energy_drift=float("nan"))


def compile_times() -> dict[str, float]:
    """Seconds from a fresh process to its first step: with the cache as it is (cached) and
    with an empty cache folder (cold)."""
    import os
    import tempfile

    probe = ("import time; t = time.perf_counter(); from crushsim import bench; "
             "from crushsim.engine import Simulation; from crushsim.state import make_disks; "
             "sim = Simulation(bench.scenario(1), make_disks([0.01], [0.01], [0.003], 2500.0, "
             "1e8, 1e8, 0.7), bench.box_walls(0.1)); sim.run(1); "
             "print(time.perf_counter() - t)")
    out = {}
    for label in ("cached", "cold"):
        env = dict(os.environ)
        if label == "cold":
            env["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="crushsim-cold-")
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", probe], env=env, check=True, capture_output=True)
        out[f"{label}_start_seconds"] = time.perf_counter() - t0
    return out


#: the kernel's count of the time every CPU of the machine spent, by kind (Linux)
PROC_STAT = Path("/proc/stat")


def cpu_ticks(path: Path = PROC_STAT) -> tuple[int, int] | None:
    """(clock ticks the host took from this machine's CPUs while it wanted to run them, its
    ``steal``; ticks of every kind), summed over the CPUs, from the first line of ``path``
    (/proc/stat: user, nice, system, idle, iowait, irq, softirq, steal, then guest and
    guest_nice, which user and nice hold already); None where there is no such line."""
    try:
        fields = path.read_text().split("\n", 1)[0].split()
    except OSError:
        return None
    if len(fields) < 9 or fields[0] != "cpu":
        return None
    ticks = [int(x) for x in fields[1:9]]
    return ticks[7], sum(ticks)


@contextmanager
def stolen(into: dict, key: str, path: Path = PROC_STAT):
    """``into[key]``: the share of the machine's CPU time the host took (``cpu_ticks``) while
    the block ran, 0 to 1 (where ``path`` tells it): what a shared machine's own probes cannot
    see, that a vCPU was not there when the run wanted it."""
    before = cpu_ticks(path)
    yield
    after = cpu_ticks(path)
    if before is not None and after is not None and after[1] > before[1]:
        into[key] = (after[0] - before[0]) / (after[1] - before[1])


def run_all(cache: Path, with_lammps: bool = False, repeats: int = 3, steps: int = 2000,
            progress=print) -> tuple[list[Result], dict]:
    """Every case. B1 and B2 go in ``repeats`` rounds, each round one thread, (LAMMPS on one
    rank,) two threads (and LAMMPS on two ranks), seconds apart: the results keep each one's
    median, and ``extra["rounds"]`` every round's rates (M particle-steps/s), for ratios taken
    within a round (``round_ratios``), which a slow spell of a shared machine moves less than
    it moves ratios of medians taken minutes apart. B5 goes in as many rounds, each one
    thread and the automatic choice (in turn first) and two threads, beside the same competing
    process; a round's ``auto trials`` and ``auto switches`` say what the automatic choice did
    in its run. ``extra["alternated"]``: B1's and B2's calls on one thread and two alternated
    within one run (``alternate``). After each round's two-thread run, ``host_cores`` probes
    what the machine's two cores give two threads at that moment (the round's ``host ...``
    entries), and each timed run of B1 and B2 records the share of the CPUs' time the host
    took meanwhile (``stolen``: the round's ``steal ...`` entries, where /proc/stat tells; for
    crushsim the window also holds ``timed``'s untimed start and its rebuilds)."""
    bed_path = bed(cache, progress)
    results: list[Result] = []
    for n in (48, 230):
        progress(f"B3: {n} disks")
        results.append(timed(f"B3 {n} disks", "crushsim", small_simulation(n), 20_000))
    builders = {"B1 dense bed": lambda th: from_state(bed_path, th),
                "B2 crushed bed": lambda th: b2_simulation(bed_path, th)}
    rounds: dict[str, list[dict[str, float]]] = {}
    alternated: dict[str, list[tuple[float, float]]] = {}
    for case, make in builders.items():
        runs: dict[tuple[str, int], list[Result]] = {}
        rounds[case] = []
        for _ in range(repeats):
            this = {}
            for threads in (1, 2):
                progress(f"{case}: crushsim, {threads} thread(s)")
                sim = make(threads)
                with stolen(this, f"steal crushsim {threads}"):
                    r = timed(case, "crushsim", sim, steps)
                runs.setdefault(("crushsim", threads), []).append(r)
                this[f"crushsim {threads}"] = r.particle_steps_per_second / 1e6
                if threads == 2:  # what the machine's two cores gave two threads just then
                    this.update({f"host {name}": x for name, x in host_cores().items()})
                if with_lammps:
                    progress(f"{case}: LAMMPS, {threads} rank(s)")
                    sim = make(1)
                    with stolen(this, f"steal LAMMPS {threads}"):
                        r = lammps_case(case, sim, steps, threads, cache / "lammps" / case[:2])
                    runs.setdefault(("LAMMPS", threads), []).append(r)
                    this[f"LAMMPS {threads}"] = r.particle_steps_per_second / 1e6
            rounds[case].append(this)
        for threads in (1, 2):
            for code in ("crushsim", "LAMMPS"):
                if (code, threads) in runs:
                    results.append(_median(runs[(code, threads)]))
        progress(f"{case}: one thread and two, calls alternated")
        alternated[case] = alternate(make(2), 2 * repeats, steps // 10)
    busy: dict[int, list[Result]] = {}
    rounds[BUSY] = []
    with competitor():
        for k in range(repeats):
            this = {}
            # one thread and the automatic choice side by side, first one then the other
            for threads in ((1, 0, 2) if k % 2 == 0 else (0, 1, 2)):
                label = THREAD_LABELS[threads]
                progress(f"B5: B1 beside a competing process, crushsim {label}")
                sim = from_state(bed_path, threads, every=500)
                r = timed(BUSY + (" auto" if threads == 0 else ""), "crushsim", sim, 5 * steps)
                busy.setdefault(threads, []).append(r)
                this[f"crushsim {label}"] = r.particle_steps_per_second / 1e6
                if threads == 0:  # what the choice did, to read a round's ratio by
                    this["auto trials"] = sim.threads.trials
                    this["auto switches"] = sim.threads.switches
            rounds[BUSY].append(this)
    results.extend(_median(busy[threads]) for threads in (1, 2, 0))
    extra = {"peak_memory_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
             "rounds": rounds, "alternated": alternated}
    extra.update(compile_times())
    return results, extra


def alternate(sim: Simulation, pairs: int, steps: int) -> list[tuple[float, float]]:
    """One run's calls of ``steps`` steps alternately on one thread and on two (which first,
    in turn), after 200 untimed steps: ``pairs`` pairs of rates, M particle-steps/s. The two
    settings give the same trajectory bit for bit, so one run serves both, and the two calls of
    a pair are a fraction of a second apart: a slow spell of a shared machine that lasts
    seconds falls on both, where the rounds' runs are seconds apart."""
    sim.run(200)
    out = []
    for k in range(pairs):
        rate = {}
        for threads in ((1, 2) if k % 2 == 0 else (2, 1)):
            sim.threads = ThreadChoice(threads, adaptive=False)
            t0 = time.perf_counter()
            sim.run(steps)
            rate[threads] = sim.disks.n * steps / (time.perf_counter() - t0) / 1e6
        out.append((rate[1], rate[2]))
    return out


@jit
def _vector_work(x, y, reps):
    """``reps`` sweeps of square roots and divisions over ``x`` into ``y`` (the contact law's
    costliest operations; no branch, so LLVM vectorises it): bound by the core's arithmetic."""
    for _ in range(reps):
        for i in range(x.shape[0]):
            y[i] = math.sqrt(x[i] + y[i]) / (y[i] + 1.5)
    return y[0]


@jit
def _stream_work(x, y, reps):
    """``reps`` sweeps copying ``x``, scaled, into ``y``: bound by the memory traffic (arrays
    beyond a core's own caches)."""
    for _ in range(reps):
        for i in range(x.shape[0]):
            y[i] = 1.0000001 * x[i]
    return y[0]


@jit_parallel
def _halves(stream, xs, ys, reps, out):
    """Half c of a probe (``xs[c]``, ``ys[c]``) on numba's threads, as many as are set."""
    for c in prange(xs.shape[0]):
        out[c] = (_stream_work(xs[c], ys[c], reps) if stream
                  else _vector_work(xs[c], ys[c], reps))


#: the probes of ``host_cores``: (name, memory-bound, doubles an array of a half, sweeps), each
#: call about 20 ms on one thread of the 2-core machine of docs/performance.md (session 19); the
#: stream's 4 MB (two arrays a half) lie beyond a core's own caches, as the bench beds' do
HOST_PROBES = (("vector loop", False, 1024, 8000), ("memory stream", True, 1 << 17, 400))


def host_cores(pairs: int = 6, scale: float = 1.0) -> dict[str, float]:
    """What the machine's two cores give two threads at this moment, with nothing of crushsim's
    in the way: for each of ``HOST_PROBES``, the time of both halves on one thread over the
    time of a half each on two threads (2.0: two whole cores; less where the host runs one of
    them slower, or the two share a core's arithmetic or their memory with other work), the
    median of ``pairs`` pairs of calls, which first in turn (the second call of a pair finds
    the caches as the first left them, and runs faster or slower for it: an even number of
    pairs weighs both orders alike), each ``scale`` times as long. Empty where numba has fewer
    than two threads."""
    if numba.config.NUMBA_NUM_THREADS < 2:
        return {}
    got = {}
    for name, stream, size, sweeps in HOST_PROBES:
        times = probe_times(stream, size, max(int(sweeps * scale), 1), pairs)
        got[name] = float(np.median([one / two for one, two in times]))
    return got


def probe_times(stream: bool, size: int, reps: int, pairs: int) -> list[tuple[float, float]]:
    """``pairs`` pairs of (seconds on one thread, on two) of ``reps`` sweeps of a probe over
    two halves of ``size`` doubles an array, which first in turn; numba's thread count is left
    as it was."""
    xs = np.random.default_rng(1).random((2, size))
    ys = np.ones_like(xs)
    out = np.zeros(2)
    before = numba.get_num_threads()
    times = []
    try:
        _halves(stream, xs, ys, 1, out)  # the arrays touched, the threads started
        for k in range(pairs):
            took = {}
            for threads in ((1, 2) if k % 2 == 0 else (2, 1)):
                numba.set_num_threads(threads)
                t0 = time.perf_counter()
                _halves(stream, xs, ys, reps, out)
                took[threads] = time.perf_counter() - t0
            times.append((took[1], took[2]))
    finally:
        numba.set_num_threads(before)
    return times


def alternated_ratios(alternated: dict[str, list[tuple[float, float]]]) -> list[str]:
    """Two threads over one in each pair of ``alternate``'s calls, their median and mean."""
    out = []
    for case, pairs in alternated.items():
        if pairs:
            each = [two / one for one, two in pairs]
            out.append(f"{case}, 2 threads / 1 thread, calls alternated in one run: "
                       f"{_spread(each)}")
    return out


# the ratios taken within each round where its runs hold both: (numerator, denominator, label)
ROUND_RATIOS = (("crushsim 2", "crushsim 1", "2 threads / 1 thread"),
                ("crushsim auto", "crushsim 1", "automatic choice / 1 thread"),
                ("crushsim 1", "LAMMPS 1", "crushsim / LAMMPS, 1 thread / 1 rank"),
                ("crushsim 2", "LAMMPS 2", "crushsim / LAMMPS, 2 threads / 2 ranks"),
                # the same machine's scaling at that moment, for the ratio of threads above
                ("LAMMPS 2", "LAMMPS 1", "LAMMPS, 2 ranks / 1 rank"))


#: the runs of a round whose steal is recorded (``run_all``), as its keys name them
STEAL_RUNS = ("crushsim 1", "crushsim 2", "LAMMPS 1", "LAMMPS 2")


def round_ratios(rounds: dict[str, list[dict[str, float]]]) -> list[str]:
    """The ratios within each round of ``run_all``, round by round, their median and their
    mean's interval (``_spread``): two threads over one, crushsim over LAMMPS on as many
    threads as ranks, LAMMPS's two ranks over one, where LAMMPS ran, and each probe of the
    machine's two cores (``host_cores``), and the host's steal during each run (``stolen``),
    where the rounds hold them; and the automatic choice's trials and switches in B5."""
    out = []
    for case, runs in rounds.items():
        for top, bottom, label in ROUND_RATIOS:
            if runs and all(top in r and bottom in r for r in runs):
                out.append(_by_round(case, label, [r[top] / r[bottom] for r in runs]))
        # and what the machine's two cores gave two threads beside each round's two threads
        for name, _, _, _ in HOST_PROBES:
            if runs and all(f"host {name}" in r for r in runs):
                out.append(_by_round(case, f"the machine's two cores, a {name}, 2 threads / 1 "
                                           "thread", [r[f"host {name}"] for r in runs]))
        for run in STEAL_RUNS:
            if runs and all(f"steal {run}" in r for r in runs):
                out.append(_by_round(case, f"the host's steal during {run}, % of the CPUs' time",
                                     [100.0 * r[f"steal {run}"] for r in runs]))
        if runs and all("auto trials" in r for r in runs):
            out.append(f"{case}, the automatic choice's trials and switches a run (its first "
                       "trial falls in the untimed start), by round: "
                       + " ".join(f"{r['auto trials']}/{r['auto switches']}" for r in runs))
    return out


def _by_round(case: str, label: str, each: list[float]) -> str:
    return f"{case}, {label}, by round: {_spread(each)}"


def _spread(each: list[float]) -> str:
    """Each ratio, their median, and from three on their mean with its 95 % confidence
    interval (Student's t over the rounds): a target that the median meets or misses may lie
    within the rounds' scatter. (Two rounds' interval would be 12.7 times their difference.)"""
    text = f"{' '.join(f'{x:.2f}' for x in each)} (median {float(np.median(each)):.2f}"
    if len(each) > 2:
        low, high = t_interval(each)
        text += f"; mean {float(np.mean(each)):.2f}, 95 % CI [{low:.2f}, {high:.2f}]"
    return text + ")"


# the competing process: a pure-Python busy loop that ends by itself once its parent is gone
# (killed by a signal that runs no clean-up, it would otherwise burn a core until the machine
# restarts); it looks about every 20 ms
BUSY_LOOP = """
import os
parent = os.getppid()
while os.getppid() == parent:
    for _ in range(300_000):
        pass
"""


@contextmanager
def competitor():
    """A CPU-bound process beside the timed one while the block runs; yields its Popen."""
    proc = subprocess.Popen([sys.executable, "-c", BUSY_LOOP])
    try:
        time.sleep(0.5)
        yield proc
    finally:
        proc.kill()
        proc.wait()


def _median(runs: list[Result]) -> Result:
    return sorted(runs, key=lambda r: r.particle_steps_per_second)[len(runs) // 2]


def table(results: list[Result]) -> str:
    head = (f"{'case':<16}{'code':>9}{'thr':>4}{'disks':>7}{'steps':>7}{'Mpart-steps/s':>14}"
            f"{'us/step':>10}{'coord':>7}{'rebuilds/1k':>12}{'ns/disk/rebuild':>16}"
            f"{'drift':>10}")
    lines = [head]
    for r in results:
        lines.append(f"{r.case:<16}{r.code:>9}{r.threads:>4}{r.disks:>7}{r.steps:>7}"
                     f"{r.particle_steps_per_second / 1e6:>14.2f}{r.us_per_step:>10.2f}"
                     f"{r.coordination:>7.2f}{r.rebuilds_per_1000_steps:>12.2f}"
                     f"{r.rebuild_ns_per_disk:>16.0f}{r.energy_drift:>10.1e}")
    return "\n".join(lines)


def ratios(results: list[Result]) -> list[str]:
    """crushsim over LAMMPS, per case and thread/rank count, of the medians."""
    out = []
    for r in results:
        if r.code != "crushsim":
            continue
        for o in results:
            if o.code == "LAMMPS" and o.case == r.case and o.threads == r.threads:
                out.append(f"{r.case}, {r.threads} thread(s)/rank(s): crushsim / LAMMPS = "
                           f"{r.particle_steps_per_second / o.particle_steps_per_second:.2f} "
                           f"(medians)")
    return out


def to_json(results: list[Result], extra: dict) -> str:
    return json.dumps({"results": [asdict(r) for r in results], **extra}, indent=2)
