"""The pair pass's tiles with and without the compaction of their gather (session 9): the pass of
commit ab79ce5 against the one of commit b0a4f35 (every listed pair into the tile; both read
with ``git show``), in one process, alternating, median of 25 rounds of 8 calls, with and without
``track``, results compared bit for bit; on B1, B2 and B1 with every gap widened by 1 %
(positions scaled about the centre by 1.01: no pair touches, as in a loose deposit):

    NUMBA_NUM_THREADS=1 BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/tiled_compaction.py
"""
import importlib, os, subprocess, sys, tempfile
from pathlib import Path
import numpy as np
from crushsim import bench
from crushsim.kernels import forces
from crushsim.kernels._jit import jit
from passes import clear_all  # this folder: the clearing the script was measured with
from tiled_pass import alternate  # the same harness (this folder)

BEFORE, AFTER = "b0a4f35", "ab79ce5"  # session 9's pass before and after the compaction
ROOT = Path(forces.__file__).resolve().parents[2]
folder = Path(tempfile.mkdtemp())
sys.path.insert(0, str(folder))


def at(commit, name):
    text = subprocess.run(["git", "-C", str(ROOT), "show", f"{commit}:crushsim/kernels/forces.py"],
                          check=True, capture_output=True, text=True).stdout
    (folder / f"{name}.py").write_text(text)
    return importlib.import_module(name)


old, new = at(BEFORE, "forces_uncompacted"), at(AFTER, "forces_compacted")


@jit
def run_old(n, d, p, energy, sample, params, iparams, last, track, tile, rows):
    clear_all(0, n, d)
    return old.pair_forces(0, n, n, d, p, (d.force, d.torque, d.coord, d.pmax), (tile, rows),
                           energy, sample, params, iparams, last, track)


@jit
def run_new(n, d, p, energy, sample, params, iparams, last, track, tile, rows, pairs):
    clear_all(0, n, d)
    return new.pair_forces(0, n, n, d, p, (d.force, d.torque, d.coord, d.pmax),
                           (tile, rows, pairs), energy, sample, params, iparams, last, track)


def main(rounds=25, calls=8):
    tiles, rows, pairs = new.new_scratch(1)
    fns = {"uncompacted": lambda *a: run_old(*a, tiles[0], rows[0]),
           "compacted": lambda *a: run_new(*a, tiles[0], rows[0], pairs[0])}
    bed = Path(os.environ["BED"])

    def settled(make):
        sim = make()
        sim.run(200)
        return sim

    def loose():
        sim = settled(lambda: bench.from_state(bed, 1))
        n = sim.disks.n
        c = sim.disks.pos[:n].mean(axis=0)
        sim.disks.pos[:n] = c + (sim.disks.pos[:n] - c) * 1.01
        return sim

    for case, make in (("B1", lambda: settled(lambda: bench.from_state(bed, 1))),
                       ("B2", lambda: settled(lambda: bench.b2_simulation(bed, 1))),
                       ("B1 gaps widened 1 %", loose)):
        sim = make()
        for track in (False, True):
            res, outs = alternate(fns, sim, track, rounds, calls)
            same = all(np.array_equal(a, b) for a, b in zip(outs["uncompacted"], outs["compacted"]))
            a, b = np.median(res["uncompacted"]), np.median(res["compacted"])
            print(f"{case} track={track}: uncompacted {a:.0f} us, compacted {b:.0f} us "
                  f"({b / a:.2f}), {'the same bit for bit' if same else 'DIFFERENT'}", flush=True)


if __name__ == "__main__":
    main()
