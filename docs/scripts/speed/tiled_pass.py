"""The pair pass in tiles (kernels/forces.py: pair_forces, session 9) timed against the pass one
pair at a time as it stood at commit 86b2b63 (read with ``git show``), in one process,
alternating, median of 25 rounds of 8 calls, with and without the largest-force bookkeeping
(``track``), and its results compared bit for bit (forces, torques, history, contact counts,
largest forces, energy books, sample); and, to see where the tiled pass spends its time, the
same pass cut short after its gather and after its law; last, the packed (vector) square roots
and divisions in the law's assembly (docs/performance.md, session 9):

    NUMBA_NUM_THREADS=1 BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/tiled_pass.py
"""
import importlib, os, re, subprocess, sys, tempfile, time
from pathlib import Path
import numpy as np
from crushsim import bench
from crushsim.kernels import forces
from crushsim.kernels._jit import jit
from crushsim.kernels.parallel import _clear

BEFORE = "86b2b63"
ROOT = Path(forces.__file__).resolve().parents[2]


def before_module():
    text = subprocess.run(["git", "-C", str(ROOT), "show", f"{BEFORE}:crushsim/kernels/forces.py"],
                          check=True, capture_output=True, text=True).stdout
    folder = Path(tempfile.mkdtemp())
    (folder / "forces_before.py").write_text(text)
    sys.path.insert(0, str(folder))
    return importlib.import_module("forces_before"), folder


LAW = """        tile_law(m, tile, dt, beta_n, rolling, bonds, params[L.MU_ROLL], params[L.K_ROLL],
                 params[L.MAX_OVERLAP])
"""
SCATTER = "        for tt in range(m):  # scatter\n"
CUTS = {"gather only": [(LAW, ""), (SCATTER, "        for tt in range(0):\n")],
        "gather and law": [(SCATTER, "        for tt in range(0):\n")]}


def cut_module(name, subs, folder):
    text = Path(forces.__file__).read_text()
    for a, b in subs:
        assert a in text, a
        text = text.replace(a, b)
    module = "forces_" + name.replace(" ", "_")
    (folder / f"{module}.py").write_text(text)
    return importlib.import_module(module)


def wrap_before(pf):
    @jit
    def run(n, d, p, energy, sample, params, iparams, last, track):
        _clear(0, n, d)
        return pf(0, n, n, d, p, (d.force, d.torque, d.coord, d.pmax, d.pdir), energy, sample,
                  params, iparams, last, track)
    return run


def wrap_tiled(pf):
    @jit
    def run(n, d, p, energy, sample, params, iparams, last, track, tiles, rows, pairs, row_of):
        _clear(0, n, d)
        return pf(0, n, n, d, p, (d.force, d.torque, d.coord, d.pmax),
                  (tiles[0], rows[0], pairs[0], row_of), energy, sample, params, iparams, last,
                  track)
    return run


def with_scratch(fns, sim):
    """The tiled passes of ``fns`` with a scratch made once for ``sim``, as a kernel call makes
    it once for all its steps (the list of each pair's row included); the others as they are."""
    sc = forces.new_scratch(1, sim.disks.n, sim._bundles()[2])
    return {k: (f if k == "before" else (lambda g: lambda *a: g(*a, *sc))(f))
            for k, f in fns.items()}


def alternate(fns, sim, track, rounds, calls):
    """Each pass of ``fns`` on ``sim``'s bundles in turn, ``rounds`` times: its results (one
    call from the same history) and the us a call of ``calls`` calls, by name."""
    d, w, p = sim._bundles(); n = sim.disks.n
    h0 = p.hist.copy()
    res = {k: [] for k in fns}; outs = {}
    for _ in range(rounds):
        for k, f in fns.items():
            p.hist[:] = h0
            e, s = sim.energy.copy(), sim.sample.copy()
            f(n, d, p, e, s, sim.params, sim.iparams, True, track)
            outs[k] = (d.force.copy(), d.torque.copy(), p.hist.copy(), d.coord.copy(),
                       d.pmax.copy(), e.copy(), s.copy())
            t0 = time.perf_counter()
            for _ in range(calls):
                f(n, d, p, e, s, sim.params, sim.iparams, False, track)
            res[k].append((time.perf_counter() - t0) / calls * 1e6)
    return res, outs


def main(rounds=25, calls=8):
    before, folder = before_module()
    fns = {"before": wrap_before(before.pair_forces),
           "tiled": wrap_tiled(forces.pair_forces)}
    for name, subs in CUTS.items():
        fns[name] = wrap_tiled(cut_module(name, subs, folder).pair_forces)
    bed = Path(os.environ["BED"])
    for case, make in (("B1", lambda: bench.from_state(bed, 1)),
                       ("B2", lambda: bench.b2_simulation(bed, 1))):
        sim = make(); sim.run(200)
        n, p = sim.disks.n, sim.contacts
        timed = with_scratch(fns, sim)
        for track in (False, True):
            res, outs = alternate(timed, sim, track, rounds, calls)
            same = all(np.array_equal(a, b) for a, b in zip(outs["tiled"], outs["before"]))
            b, t = np.median(res["before"]), np.median(res["tiled"])
            pairs = p.rowptr[n]
            cuts = ", ".join(f"{k} {np.median(res[k]):.0f} us" for k in CUTS)
            print(f"{case} track={track}: before {b:.0f} us ({b / pairs * 1e3:.1f} ns/pair), "
                  f"tiled {t:.0f} us ({t / pairs * 1e3:.1f} ns/pair), tiled/before {t / b:.2f}, "
                  f"{'the same bit for bit' if same else 'DIFFERENT'}; {cuts}", flush=True)


def vector_instructions():
    """Counts of packed and scalar square roots and divisions in the law's two loops as
    compiled here (``_plain_law`` for a scene without dashpot, rolling spring or bonds, as the
    bench beds; ``_full_law`` otherwise), packed masked stores included. numba keeps no
    assembly of a function it loaded from its cache: run with an empty ``NUMBA_CACHE_DIR``
    to see them."""
    tile = np.zeros(forces.N_TILE * forces.TILE)
    forces.tile_law(8, tile, 1e-6, 0.1, True, True, 0.1, 0.5, 1.0)  # compiles _full_law too
    out = {}
    for fn in (forces._plain_law, forces._full_law):
        asm = "".join(fn.inspect_asm().values())
        if not asm:
            return "no assembly: the law came from the compile cache"
        out[fn.py_func.__name__] = {op: len(re.findall(op, asm)) for op in (
            "vsqrtpd", "vdivpd", "vsqrtsd", "vdivsd", "vmaskmovpd")}
    return out


if __name__ == "__main__":
    main()
    print("the law:", vector_instructions())
