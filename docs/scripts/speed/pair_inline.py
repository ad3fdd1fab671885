"""The pair pass (kernels/forces.py: pair_forces) with one of its small kernels inlined by numba
(``jit_inline``) instead of compiled on its own (``jit``), timed against the pass of commit
cf26e84 (read with ``git show``) on B1 and B2 after 200 steps, one block, one thread, in one
process, alternating, median of 41 rounds of 10 calls, results compared bit for bit (forces,
torques, counts, largest forces, histories). Variants: ``_raise_largest`` (the largest force
per disk, called twice a pair where the step tracks it: timed with ``track``), ``tile_law``
(called once a tile: timed without), and none (the commit against a second copy of itself):

    NUMBA_NUM_THREADS=1 BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/pair_inline.py
"""
import importlib, os, subprocess, sys, tempfile, time
from pathlib import Path
import numpy as np
from passes import prepared
from crushsim import bench
from crushsim.kernels import forces

COMMIT = "cf26e84"
ROOT = Path(forces.__file__).resolve().parents[2]
SOURCE = subprocess.run(["git", "-C", str(ROOT), "show", f"{COMMIT}:crushsim/kernels/forces.py"],
                        check=True, capture_output=True, text=True).stdout


def variant(name, inlined):
    """The commit's forces.py with ``inlined`` (a function name, or None) made ``jit_inline``."""
    text = SOURCE
    if inlined:
        old = f"@jit\ndef {inlined}("
        assert old in text
        text = text.replace(old, f"@jit_inline\ndef {inlined}(")
    folder = Path(tempfile.mkdtemp())
    (folder / f"{name}.py").write_text(text)
    sys.path.insert(0, str(folder))
    return importlib.import_module(name)


def main(rounds=41, calls=10):
    bed = Path(os.environ["BED"])
    base = variant("forces_base", None)
    for inlined, track in (("_raise_largest", True), ("tile_law", False), (None, False)):
        other = variant(f"forces_{inlined or 'twin'}", inlined)
        for case, make in (("B1", lambda: bench.from_state(bed, 1)),
                           ("B2", lambda: bench.b2_simulation(bed, 1))):
            sim = make(); sim.run(200)
            x = prepared(sim, chunks=1)
            d, p, n = x.d, x.p, x.n
            halo = (d.force, d.torque, d.coord, d.pmax)
            tile = (x.sc[0][0], x.sc[1][0], x.sc[2][0], x.sc[3])

            def call(mod):
                d.force[:n] = 0.0; d.torque[:n] = 0.0; d.coord[:n] = 0; d.pmax[:n] = 0.0
                return mod.pair_forces(0, n, n, d, p, halo, tile, x.e, x.s, x.P, x.I, False, track)

            outs = []
            for mod in (base, other):
                x.reset(); call(mod)
                outs.append([a.copy() for a in (d.force, d.torque, d.coord, d.pmax, p.hist)])
            same = all(np.array_equal(a, b) for a, b in zip(*outs))
            t = {0: [], 1: []}
            for r in range(rounds):
                for k, mod in ((0, base), (1, other)) if r % 2 == 0 else ((1, other), (0, base)):
                    x.reset(); t0 = time.perf_counter()
                    for _ in range(calls):
                        call(mod)
                    t[k].append((time.perf_counter() - t0) / calls * 1e6)
            a, b = np.array(t[0]), np.array(t[1])
            print(f"{case}, {inlined or 'none'} inlined, track {track}: {COMMIT} {np.median(a):.1f} us, "
                  f"variant {np.median(b):.1f} us, variant / {COMMIT} by round {np.median(b / a):.3f}, "
                  f"{'the same bit for bit' if same else 'DIFFERENT'}", flush=True)


if __name__ == "__main__":
    main()
