"""The first two steps of session 10's gather, each alone, on the pair pass of commit ab79ce5
(read with ``git show``, the steps made by replacing its text): each pair's row read from a list
made beforehand (``row_of``) in place of the walk along ``rowptr``, and the pairs kept by their
squared distance in place of a square root; both; and each of those cut to its gather alone (no
law, no scatter). Timed in one process, alternating, median of 15 rounds of 8 calls, one thread,
results compared bit for bit with ab79ce5's pass (the third step, selecting the pairs before
gathering them, is the pass of this checkout: select_gather.py):

    NUMBA_NUM_THREADS=1 BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/gather_steps.py
"""
import importlib, os, subprocess, sys, tempfile
from pathlib import Path
import numpy as np
from crushsim import bench
from crushsim.kernels import forces
from crushsim.kernels._jit import jit
from crushsim.kernels.parallel import _clear
from tiled_pass import alternate  # the same harness (this folder)

BEFORE = "ab79ce5"
ROOT = Path(forces.__file__).resolve().parents[2]
SIGNATURE = ("def pair_forces(lo, hi, split, d, p, halo, scratch, acc, sample, params, iparams, "
             "last, track):")
KEEP = ("            keep = radius[ui] + radius[uj] - math.sqrt(dx * dx + dy * dy) > 0.0 or "
        "fs_old != 0.0\n")
SQUARED = ("            reach = radius[ui] + radius[uj]\n"
           "            keep = (dx * dx + dy * dy < reach * reach * (1.0 + 1e-12)) | "
           "(fs_old != 0.0)\n")
WALK = "            while rowptr[i + 1] <= k:\n                i += 1\n"
LAW = """        tile_law(m, tile, dt, beta_n, rolling, params[L.MU_ROLL], params[L.K_ROLL],
                 params[L.MAX_OVERLAP])
"""
SCATTER = "        for tt in range(m):  # scatter\n"
GATHER_ONLY = [(LAW, ""), (SCATTER, "        for tt in range(0):\n")]
ROWS = [(WALK, "            i = row_of[uk]\n")]
STEPS = {BEFORE: [], "row list": ROWS, "squared distance": [(KEEP, SQUARED)],
         "both": ROWS + [(KEEP, SQUARED)], f"{BEFORE}, gather only": GATHER_ONLY,
         "both, gather only": ROWS + [(KEEP, SQUARED)] + GATHER_ONLY}


def variant(name, subs, text, folder):
    text = text.replace(SIGNATURE, SIGNATURE[:-2] + ", row_of):")  # every variant takes the list
    for a, b in subs:
        assert a in text, a
        text = text.replace(a, b)
    module = "gather_" + "".join(c if c.isalnum() else "_" for c in name)
    (folder / f"{module}.py").write_text(text)
    return importlib.import_module(module)


def wrap(mod):
    @jit
    def run(n, d, p, energy, sample, params, iparams, last, track, tiles, rows, row_of):
        _clear(0, n, d)
        return mod.pair_forces(0, n, n, d, p, (d.force, d.torque, d.coord, d.pmax),
                               (tiles[0], rows[0], rows[1]), energy, sample, params, iparams,
                               last, track, row_of)
    return run


def main(rounds=15, calls=8):
    text = subprocess.run(["git", "-C", str(ROOT), "show", f"{BEFORE}:crushsim/kernels/forces.py"],
                          check=True, capture_output=True, text=True).stdout
    folder = Path(tempfile.mkdtemp())
    sys.path.insert(0, str(folder))
    runs = {name: wrap(variant(name, subs, text, folder)) for name, subs in STEPS.items()}
    bed = Path(os.environ["BED"])
    for case, make in (("B1", lambda: bench.from_state(bed, 1)),
                       ("B2", lambda: bench.b2_simulation(bed, 1))):
        sim = make(); sim.run(200)
        n = sim.disks.n
        tiles = np.empty((1, forces.N_TILE * forces.TILE))
        rows = np.empty((2, forces.TILE), np.int64)  # the rows and the pairs of a tile
        row_of = np.empty(sim.contacts.col.shape[0], np.int64)
        forces.pair_rows(n, sim.contacts.rowptr, row_of)
        fns = {k: (lambda f: lambda *a: f(*a, tiles, rows, row_of))(f) for k, f in runs.items()}
        for track in (False, True):
            res, outs = alternate(fns, sim, track, rounds, calls)
            same = all(all(np.array_equal(a, b) for a, b in zip(outs[k], outs[BEFORE]))
                       for k in fns if "only" not in k)
            print(f"{case} track={track}: " + ", ".join(
                f"{k} {np.median(v):.0f} us" for k, v in res.items())
                + ("; the full passes the same bit for bit" if same else "; DIFFERENT"), flush=True)


if __name__ == "__main__":
    main()
