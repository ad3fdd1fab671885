"""The update pass with its vectorised loop inlined (kernels/motion.py: ``_tile_motion``, session
17) timed against the pass of commit cf26e84 (read with ``git show``), which called it once a
tile, on B1 and B2 after their contact pass, one thread, in one process, alternating, median
of 41 rounds of 20 calls, results compared bit for bit (positions, velocities, spins, energy
books, sample, the returned disk and move); then the same comparison on the cases a bench bed
does not meet: a driven disk held at a speed and free, without damping, a periodic strip, a
disk too fast for the skin and one with an infinite force. With ``AA=1`` the commit's pass is
timed against a second copy of itself, which shows what the method reads as a gain when there
is none:

    NUMBA_NUM_THREADS=1 BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/update_inline.py
"""
import importlib, os, subprocess, sys, tempfile, time
from pathlib import Path
import numpy as np
from crushsim import bench
from crushsim.kernels import motion
from update_pass import compare_cases, run, same, settled  # the same harness (this folder)

BEFORE = "cf26e84"
ROOT = Path(motion.__file__).resolve().parents[2]


def at(commit, module, name):
    """``crushsim/kernels/<module>.py`` as it was at ``commit``, imported as ``name``."""
    text = subprocess.run(["git", "-C", str(ROOT), "show", f"{commit}:crushsim/kernels/{module}.py"],
                          check=True, capture_output=True, text=True).stdout
    folder = Path(tempfile.mkdtemp())
    (folder / f"{name}.py").write_text(text)
    sys.path.insert(0, str(folder))
    return importlib.import_module(name)


before = at(BEFORE, "motion", f"motion_{BEFORE}")  # (update_pass.py has its own motion_before)
if os.environ.get("AA"):  # the commit's pass against itself
    motion = at(BEFORE, "motion", "motion_twin")


def main(rounds=41, calls=20):
    bed = Path(os.environ["BED"])
    tiles = before.new_motion_tiles(1)[0], motion.new_motion_tiles(1)[0]
    fns = {"before": lambda *a: before.integrate(*a, tiles[0]),
           "now": lambda *a: motion.integrate(*a, tiles[1])}
    for case, make in (("B1", lambda: bench.from_state(bed, 1)),
                       ("B2", lambda: bench.b2_simulation(bed, 1))):
        sim, st, n = settled(make)
        d = sim._bundles()[0]
        res = {k: [] for k in fns}
        for r in range(rounds):
            for k, f in (fns.items() if r % 2 == 0 else reversed(fns.items())):
                run(f, sim, st, 0, n, sim.params, sim.iparams)
                e, s = sim.energy.copy(), sim.sample.copy()
                t0 = time.perf_counter()
                for _ in range(calls):
                    f(0, n, d, sim.params, sim.iparams, e, s, False)
                res[k].append((time.perf_counter() - t0) / calls * 1e6)
        outs = [run(f, sim, st, 0, n, sim.params, sim.iparams) for f in fns.values()]
        b, t = np.median(res["before"]), np.median(res["now"])
        ratio = np.median(np.array(res["now"]) / np.array(res["before"]))
        print(f"{case}: {BEFORE} {b:.1f} us ({b / n * 1e3:.2f} ns/disk), now {t:.1f} us "
              f"({t / n * 1e3:.2f} ns/disk), now/before by round {ratio:.3f}, "
              f"{'the same bit for bit' if same(*outs) else 'DIFFERENT'}", flush=True)
    compare_cases(fns, bed)  # update_pass.py's


if __name__ == "__main__":
    main()
