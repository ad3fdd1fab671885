"""Where a step's time goes on B1 and B2, one thread, serial passes (best of 5 blocks of 40 calls).
usage: NUMBA_NUM_THREADS=1 python profile_step.py BED"""
import sys, time
from pathlib import Path
import numpy as np
from crushsim import bench
from crushsim.kernels import layout as L
from crushsim.kernels.parallel import serial_contact_forces
from crushsim.kernels.forces import new_scratch, wall_forces
from crushsim.kernels.step import rebuild
bed = Path(sys.argv[1])  # the bench bed: crushsim bench --cache DIR makes DIR/bed_15000.h5

def best(f, blocks=5, calls=40, reset=lambda: None):
    """The best of ``blocks`` blocks of ``calls`` calls; ``reset`` before each block (the contact
    pass turns the shear springs on every call: left alone, every contact ends up slipping)."""
    f()
    out = []
    for _ in range(blocks):
        reset()
        t0 = time.perf_counter()
        for _ in range(calls):
            f()
        out.append((time.perf_counter() - t0) / calls)
    return min(out)

for case, make in (("B1", lambda: bench.from_state(bed, 1)), ("B2", lambda: bench.b2_simulation(bed, 1))):
    sim = make(); sim.run(200)
    d, w, p = sim._bundles()
    n = sim.disks.n
    npairs = sim.contacts.rowptr[n]
    touching = int((sim.contacts.hist[:npairs, L.H_FN] != 0).sum())
    e, s = sim.energy.copy(), sim.sample.copy()
    h0 = p.hist.copy()
    scratch = new_scratch(1, n, p)
    t_c = best(lambda: serial_contact_forces(n, d, p, e, s, sim.params, sim.iparams, False, True,
                                             scratch),
               reset=lambda: p.hist.__setitem__(slice(None), h0))
    kb = np.zeros(w.vel.shape[0])
    t_w = best(lambda: wall_forces(d, w, p, kb, e, s, sim.params, sim.iparams, False, True))
    t_r = best(lambda: rebuild(n, d, w, p, sim.params, sim.iparams), blocks=3, calls=5)
    sim2 = make(); sim2.run(200)
    r0 = sim2.rebuild_count; t0 = time.perf_counter(); sim2.run(2000); tt = time.perf_counter() - t0
    per = tt / 2000
    rb = (sim2.rebuild_count - r0) / 2000
    print(f"{case}: n={n} pairs={npairs} ({npairs/n:.2f}/disk) touching={touching} ({touching/n:.2f}/disk)")
    rest = per - t_c - t_w - t_r * rb
    print(f"  step {per*1e6:.0f} us ({n/per/1e6:.2f} M/s); contacts {t_c*1e6:.0f} us ({t_c/npairs*1e9:.1f} ns/pair), "
          f"walls {t_w*1e6:.0f} us, rebuilds {t_r*1e6:.0f} us x {rb:.4f}/step = {t_r*rb*1e6:.0f} us, "
          f"the rest (the update pass, servo, bookkeeping) {rest*1e6:.0f} us")
