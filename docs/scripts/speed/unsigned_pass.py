"""The pair pass (kernels/forces.py: pair_forces) with its disks and pairs indexed as unsigned integers, timed
against the pass as it stood, in one process, alternating, median of 7 rounds of 30 calls, and
its results compared (docs/performance.md, session 8). Written against the kernels of commit
daa0b4b, before the change: run it in a checkout of that commit,

    NUMBA_NUM_THREADS=1 BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/unsigned_pass.py unsigned
"""
import importlib, os, re, sys, tempfile, time
from pathlib import Path
import numpy as np
import crushsim.kernels.forces as forces
from crushsim import bench
from crushsim.kernels._jit import jit
from passes import clear_all  # this folder: the clearing the script was measured with

SOURCE = Path(forces.__file__).read_text()

def unsigned(text):
    a = text.index("def pair_forces"); b = text.index("@jit\ndef wall_forces")
    body = text[a:b]
    body = body.replace("        for k in range(rowptr[i], rowptr[i + 1]):\n            j = col[k]\n",
                        "        ui = np.uint64(i)\n        for k in range(rowptr[ui], rowptr[ui + np.uint64(1)]):\n            uk = np.uint64(k)\n            j = col[uk]\n            uj = np.uint64(j)\n")
    for v in "ijk":
        body = re.sub(rf"\[{v}(,|\])", rf"[u{v}\1", body)
    body = body.replace("_keep_largest(ui", "_keep_largest(i").replace("_keep_largest(uj", "_keep_largest(j")
    return text[:a] + body + text[b:]

VARIANTS = {"unsigned": unsigned}
if not SOURCE.startswith("import numpy"):
    SOURCE = "import numpy as np\n" + SOURCE

def variant_module(name, folder):
    text = SOURCE if name == "unchanged" else VARIANTS[name](SOURCE)
    (folder / f"forces_{name}.py").write_text(text)
    return importlib.import_module(f"forces_{name}")

def wrap(pf):
    @jit
    def run(n, d, p, energy, sample, params, iparams, last):
        clear_all(0, n, d)
        halo = (d.force, d.torque, d.coord, d.pmax, d.pdir)
        return pf(0, n, n, d, p, halo, energy, sample, params, iparams, last, False)
    return run

def main(names):
    folder = Path(tempfile.mkdtemp()); sys.path.insert(0, str(folder))
    fns = {name: wrap(variant_module(name, folder).pair_forces) for name in ["unchanged", *names]}
    bed = Path(os.environ["BED"])
    for case, make in (("B1", lambda: bench.from_state(bed, 1)), ("B2", lambda: bench.b2_simulation(bed, 1))):
        sim = make(); sim.run(200)
        d, w, p = sim._bundles(); n = sim.disks.n
        h0 = p.hist.copy()
        res = {k: [] for k in fns}; outs = {}
        for _ in range(7):
            for k, f in fns.items():
                p.hist[:] = h0
                e, s = sim.energy.copy(), sim.sample.copy()
                f(n, d, p, e, s, sim.params, sim.iparams, False)
                outs[k] = (d.force.copy(), d.torque.copy(), p.hist.copy())
                t0 = time.perf_counter()
                for _ in range(30):
                    f(n, d, p, e, s, sim.params, sim.iparams, False)
                res[k].append((time.perf_counter() - t0) / 30 * 1e6)
        same = {k: all(np.array_equal(a, b) for a, b in zip(outs[k], outs["unchanged"])) for k in fns}
        print(case, " | ".join(f"{k}: {np.median(v):.0f} us{'' if same[k] else ' (DIFFERS)'}" for k, v in res.items()), flush=True)

if __name__ == "__main__":
    main(sys.argv[1:] or list(VARIANTS))
