"""The pair pass of this checkout (session 10: each pair's row read from ``row_of``, the pairs of
a tile selected by their squared distance first and only those gathered) timed against the pass
of commit ab79ce5 (session 9's, read with ``git show``), in one process, alternating, median of
15 rounds of 8 calls, with and without ``track``, results compared bit for bit (forces, torques,
history, contact counts, largest forces, energy books, sample):

    NUMBA_NUM_THREADS=1 BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/select_gather.py
"""
import importlib, os, subprocess, sys, tempfile
from pathlib import Path
import numpy as np
from crushsim import bench
from crushsim.kernels import forces
from crushsim.kernels._jit import jit
from passes import clear_all  # this folder: the clearing the script was measured with
from tiled_pass import alternate  # the same harness (this folder)

BEFORE = "ab79ce5"
ROOT = Path(forces.__file__).resolve().parents[2]


def at(commit, module):
    source = f"{commit}:crushsim/kernels/{module}.py"
    text = subprocess.run(["git", "-C", str(ROOT), "show", source], check=True,
                          capture_output=True, text=True).stdout
    folder = Path(tempfile.mkdtemp())
    (folder / f"{module}_before.py").write_text(text)
    sys.path.insert(0, str(folder))
    return importlib.import_module(f"{module}_before")


before = at(BEFORE, "forces")


@jit
def run_before(n, d, p, energy, sample, params, iparams, last, track, tiles, rows, pairs):
    clear_all(0, n, d)
    return before.pair_forces(0, n, n, d, p, (d.force, d.torque, d.coord, d.pmax),
                              (tiles[0], rows[0], pairs[0]), energy, sample, params, iparams,
                              last, track)


@jit
def run_now(n, d, p, energy, sample, params, iparams, last, track, tiles, rows, pairs, row_of):
    clear_all(0, n, d)
    return forces.pair_forces(0, n, n, d, p, (d.force, d.torque, d.coord, d.pmax),
                              (tiles[0], rows[0], pairs[0], row_of), energy, sample, params,
                              iparams, last, track)


def main(rounds=15, calls=8):
    bed = Path(os.environ["BED"])
    for case, make in (("B1", lambda: bench.from_state(bed, 1)),
                       ("B2", lambda: bench.b2_simulation(bed, 1))):
        sim = make(); sim.run(200)
        n, p = sim.disks.n, sim.contacts
        tiles, rows, pairs, row_of = forces.new_scratch(1, n, sim._bundles()[2])  # once, as a call
        fns = {"before": lambda *a: run_before(*a, tiles, rows, pairs),
               "now": lambda *a: run_now(*a, tiles, rows, pairs, row_of)}
        for track in (False, True):
            res, outs = alternate(fns, sim, track, rounds, calls)
            same = all(np.array_equal(a, b) for a, b in zip(outs["before"], outs["now"]))
            b, t = np.median(res["before"]), np.median(res["now"])
            pairs_n = p.rowptr[n]
            print(f"{case} track={track}: {BEFORE} {b:.0f} us ({b / pairs_n * 1e3:.1f} ns/pair), "
                  f"now {t:.0f} us ({t / pairs_n * 1e3:.1f} ns/pair), now/before {t / b:.2f}, "
                  f"{'the same bit for bit' if same else 'DIFFERENT'}", flush=True)


if __name__ == "__main__":
    main()
