"""The pair pass of this checkout against two earlier ones, read with ``git show``: 9c93406
(session 10's) and c518a76 (the law's loop for a plain scene, before the select wrote what it
reads into the tile), in one process, alternating, median of ROUNDS (default 15) rounds of 8
calls, with ``track`` (as a crushable twin's every step), and the results compared bit for bit
(forces, torques, history, contact counts, largest forces, energy books, sample). Last, the
packed square roots, divisions and masked stores in the law's two loops (with an empty
``NUMBA_CACHE_DIR``; numba keeps no assembly of what it loads from its cache):

    NUMBA_NUM_THREADS=1 BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/lean_law.py
"""
import importlib, os, subprocess, sys, tempfile
from pathlib import Path
import numpy as np
from crushsim import bench
from crushsim.kernels import forces
from tiled_pass import alternate, vector_instructions, wrap_tiled  # this folder's harness

ROOT = Path(forces.__file__).resolve().parents[2]
FOLDER = Path(tempfile.mkdtemp())
sys.path.insert(0, str(FOLDER))


def forces_at(commit):
    """kernels/forces.py as it stood at ``commit``, imported under a name of its own."""
    text = subprocess.run(["git", "-C", str(ROOT), "show", f"{commit}:crushsim/kernels/forces.py"],
                          check=True, capture_output=True, text=True).stdout
    (FOLDER / f"forces_{commit}.py").write_text(text)
    return importlib.import_module(f"forces_{commit}")

COMMITS = {"9c93406": "session 10", "c518a76": "plain law"}


def main(rounds=int(os.environ.get("ROUNDS", 15)), calls=8):
    fns = {c: wrap_tiled(forces_at(c).pair_forces) for c in COMMITS}
    fns["now"] = wrap_tiled(forces.pair_forces)
    bed = Path(os.environ["BED"])
    for case, make in (("B1", lambda: bench.from_state(bed, 1)),
                       ("B2", lambda: bench.b2_simulation(bed, 1))):
        sim = make(); sim.run(200)
        n, p = sim.disks.n, sim.contacts
        sc = forces.new_scratch(1, n, sim._bundles()[2])  # once, as a kernel call makes it
        timed = {k: (lambda f: lambda *a: f(*a, *sc))(f) for k, f in fns.items()}
        res, outs = alternate(timed, sim, True, rounds, calls)
        base = res["9c93406"]
        parts = []
        for k in timed:
            same = all(np.array_equal(a, b) for a, b in zip(outs["9c93406"], outs[k]))
            ratio = np.median(np.array(res[k]) / np.array(base))
            us = np.median(res[k])
            parts.append(f"{k} {us:.0f} us ({us / p.rowptr[n] * 1e3:.1f} ns/pair, {ratio:.2f} of "
                         f"9c93406 by round{'' if same else ', DIFFERENT results'})")
        print(f"{case}: " + "; ".join(parts), flush=True)
    print("the law:", vector_instructions())


if __name__ == "__main__":
    main()
