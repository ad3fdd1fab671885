"""The update pass in tiles (kernels/motion.py: integrate, session 10) timed against the pass one
disk at a time of commit ab79ce5 (read with ``git show``) on B1 and B2 after their contact pass,
in one process, alternating, median of 15 rounds of 20 calls, results compared bit for bit
(positions, velocities, spins, energy books, sample, the returned disk and move); then the same
comparison on the cases a bench bed does not meet: a driven disk held at a speed and free,
without damping, a periodic strip, a disk too fast for the skin and one with an infinite force:

    NUMBA_NUM_THREADS=1 BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/update_pass.py
"""
import os, time
from pathlib import Path
import numpy as np
from crushsim import bench
from crushsim.kernels import layout as L, motion
from crushsim.kernels.forces import new_scratch
from crushsim.kernels.parallel import serial_contact_forces
from select_gather import BEFORE, at  # the same harness (this folder)

before = at(BEFORE, "motion")


def state(d):
    return [a.copy() for a in (d.pos, d.vel, d.spin)]


def run(f, sim, st, lo, hi, params, iparams):
    """One call of ``f`` from the state ``st``: everything it returns and writes."""
    d = sim._bundles()[0]
    for a, b in zip((d.pos, d.vel, d.spin), st):
        a[:] = b
    e, s = np.arange(L.N_ENERGY) * 0.1, np.arange(L.N_SAMPLE) * 0.1
    out = f(lo, hi, d, params, iparams, e, s, True)
    return (np.array(out), d.pos.copy(), d.vel.copy(), d.spin.copy(), e, s)


def same(a, b):
    return all(np.array_equal(x, y, equal_nan=True) for x, y in zip(a, b))


def settled(make):
    sim = make(); sim.run(200)
    d, w, p = sim._bundles(); n = sim.disks.n
    serial_contact_forces(n, d, p, sim.energy.copy(), sim.sample.copy(), sim.params,
                          sim.iparams, False, True, new_scratch(1, n, p))
    return sim, state(d), n


def edge_cases(sim, n):
    """The cases a bench bed does not meet, from ``sim``'s parameters: (what, params, iparams,
    first disk, end)."""
    P, I = sim.params, sim.iparams
    held, free, undamped, strip, skin = (P.copy() for _ in range(5))
    driven = I.copy(); driven[L.DRIVEN] = n // 3
    for q in (held, free, undamped):
        q[L.DRIVEN_FX], q[L.DRIVEN_FY], q[L.DRIVEN_VX] = 3.0, -1e4, 0.2
    free[L.DRIVEN_VX] = np.nan
    undamped[L.ALPHA] = 0.0
    strip[L.PERIOD] = 0.5 * sim.disks.pos[:n, 0].max()
    skin[L.SKIN] = 1e-12
    return [("a block of rows", P, I, 1000, 7777), ("a driven disk, held", held, driven, 0, n),
            ("a driven disk, free", free, driven, 0, n),
            ("a driven disk, no damping", undamped, driven, 0, n),
            ("a periodic strip", strip, I, 0, n), ("too fast for the skin", skin, I, 0, n)]


def main(rounds=15, calls=20):
    bed = Path(os.environ["BED"])
    tile = motion.new_motion_tiles(1)[0]
    fns = {"before": before.integrate, "now": lambda *a: motion.integrate(*a, tile)}
    for case, make in (("B1", lambda: bench.from_state(bed, 1)),
                       ("B2", lambda: bench.b2_simulation(bed, 1))):
        sim, st, n = settled(make)
        d = sim._bundles()[0]
        res = {k: [] for k in fns}
        for _ in range(rounds):
            for k, f in fns.items():
                run(f, sim, st, 0, n, sim.params, sim.iparams)
                e, s = sim.energy.copy(), sim.sample.copy()
                t0 = time.perf_counter()
                for _ in range(calls):
                    f(0, n, d, sim.params, sim.iparams, e, s, False)
                res[k].append((time.perf_counter() - t0) / calls * 1e6)
        outs = [run(f, sim, st, 0, n, sim.params, sim.iparams) for f in fns.values()]
        b, t = np.median(res["before"]), np.median(res["now"])
        print(f"{case}: {BEFORE} {b:.0f} us ({b / n * 1e3:.1f} ns/disk), now {t:.0f} us "
              f"({t / n * 1e3:.1f} ns/disk), now/before {t / b:.2f}, "
              f"{'the same bit for bit' if same(*outs) else 'DIFFERENT'}", flush=True)
    compare_cases(fns, bed)


def compare_cases(fns, bed):
    """The update passes ``fns`` on the cases a bench bed does not meet (``edge_cases``) and on
    a disk with an infinite force, from B1 after its contact pass: what each returns, and
    whether they write the same."""
    sim, st, n = settled(lambda: bench.from_state(bed, 1))
    P, I = sim.params, sim.iparams
    cases = edge_cases(sim, n)
    for name, params, iparams, lo, hi in cases:
        outs = [run(f, sim, st, lo, hi, params, iparams) for f in fns.values()]
        print(f"{name}: returns {outs[1][0]}, {'the same' if same(*outs) else 'DIFFERENT'}")
    sim._bundles()[0].force[777, 0] = np.inf
    outs = [run(f, sim, st, 0, n, P, I) for f in fns.values()]
    print(f"an infinite force on disk 777: returns {outs[1][0]}, "
          f"{'the same' if same(*outs) else 'DIFFERENT'}")


if __name__ == "__main__":
    main()
