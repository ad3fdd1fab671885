"""The update pass (kernels/motion.py: integrate) with its disks indexed as unsigned integers
(and, for comparison, np.sign replaced by comparisons), timed against the pass as it stood, in one process, alternating, median of 7 rounds of 30 calls, and
its results compared (docs/performance.md, session 8). Written against the kernels of commit
daa0b4b, before the change: run it in a checkout of that commit,

    NUMBA_NUM_THREADS=1 BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/unsigned_update.py unsigned
"""
import importlib, os, re, sys, tempfile, time
from pathlib import Path
import numpy as np
import crushsim.kernels.motion as motion
from crushsim import bench

SOURCE = Path(motion.__file__).read_text()

def sign(text):
    t = text.replace("np.sign(vel[i, 0])", "_sgn(vel[i, 0])").replace("np.sign(vel[i, 1])", "_sgn(vel[i, 1])").replace("np.sign(spin[i])", "_sgn(spin[i])")
    t = t.replace("@jit\ndef integrate(", "@jit_inline\ndef _sgn(v):\n    return 1.0 if v > 0.0 else (-1.0 if v < 0.0 else v)\n\n\n@jit\ndef integrate(")
    t = t.replace("from crushsim.kernels._jit import jit", "from crushsim.kernels._jit import jit, jit_inline\n")
    return t

def unsigned(text):
    a = text.index("def integrate"); b = text.index("def body_forces")
    body = text[a:b]
    body = body.replace("    for i in range(lo, hi):\n", "    for ii in range(lo, hi):\n        i = np.uint64(ii)\n")
    body = body.replace("if i == driven:", "if ii == driven:").replace("bad = i\n", "bad = ii\n")
    return text[:a] + body + text[b:]

def both(text):
    return unsigned(sign(text))

VARIANTS = {"sign": sign, "unsigned": unsigned, "both": both}

def variant_module(name, folder):
    text = SOURCE if name == "unchanged" else VARIANTS[name](SOURCE)
    (folder / f"motion_{name}.py").write_text(text)
    return importlib.import_module(f"motion_{name}")

def main(names):
    folder = Path(tempfile.mkdtemp()); sys.path.insert(0, str(folder))
    fns = {name: variant_module(name, folder).integrate for name in ["unchanged", *names]}
    bed = Path(os.environ["BED"])
    for case, make in (("B1", lambda: bench.from_state(bed, 1)), ("B2", lambda: bench.b2_simulation(bed, 1))):
        sim = make(); sim.run(200)
        d, w, p = sim._bundles(); n = sim.disks.n
        st0 = (d.pos.copy(), d.vel.copy(), d.spin.copy())
        res = {k: [] for k in fns}; outs = {}
        for _ in range(7):
            for k, f in fns.items():
                d.pos[:] = st0[0]; d.vel[:] = st0[1]; d.spin[:] = st0[2]
                e, s = sim.energy.copy(), sim.sample.copy()
                r = f(0, n, d, sim.params, sim.iparams, e, s, False)
                outs[k] = (d.pos.copy(), d.vel.copy(), d.spin.copy(), e.copy(), r)
                t0 = time.perf_counter()
                for _ in range(30):
                    f(0, n, d, sim.params, sim.iparams, e, s, False)
                res[k].append((time.perf_counter() - t0) / 30 * 1e6)
        same = {k: all(np.array_equal(a, b) for a, b in zip(outs[k][:4], outs["unchanged"][:4])) and outs[k][4] == outs["unchanged"][4] for k in fns}
        print(case, " | ".join(f"{k}: {np.median(v):.0f} us{'' if same[k] else ' (DIFFERS)'}" for k, v in res.items()), flush=True)

if __name__ == "__main__":
    main(sys.argv[1:] or list(VARIANTS))
