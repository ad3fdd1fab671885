"""Variants of the pair pass (kernels/forces.py's pair_forces) timed against it in one process,
alternating, median of 7 rounds of 30 calls, B1 and B2, one thread:

- locals: disk i's position and radius held in locals across its row;
- selects: the largest-force bookkeeping by selects and unconditional stores;
- pretest: both, plus a squared-distance test before the square root, the open-pair path one
  inlined function;
- notrack: without the breakage bookkeeping (coordination, largest force, its direction);
- specialised: the scene's sub-models (no bonds, rolling, dashpot, period) as constants, and
  specialised_notrack both.

usage: NUMBA_NUM_THREADS=1 BED=path/to/bed_15000.h5 python pair_variants.py [variant ...]
The variant modules are written into a temporary folder from the tree's own forces.py.
"""

import importlib
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import crushsim.kernels.forces as forces
from crushsim import bench
from crushsim.kernels._jit import jit
from crushsim.kernels.parallel import _clear

SOURCE = Path(forces.__file__).read_text()

LOCALS = [('''        for k in range(rowptr[i], rowptr[i + 1]):
            j = col[k]
            dx = min_image(pos[j, 0] - pos[i, 0], period)
            dy = pos[j, 1] - pos[i, 1]
            dist = math.sqrt(dx * dx + dy * dy)
            overlap = radius[i] + radius[j] - dist''', '''        x_i, y_i, r_i = pos[i, 0], pos[i, 1], radius[i]
        for k in range(rowptr[i], rowptr[i + 1]):
            j = col[k]
            dx = min_image(pos[j, 0] - x_i, period)
            dy = pos[j, 1] - y_i
            dist = math.sqrt(dx * dx + dy * dy)
            overlap = r_i + radius[j] - dist''')]
SELECTS = [('''    if fn_el > pmax[i]:
        pmax[i] = fn_el
        pdir[i, 0] = nx
        pdir[i, 1] = ny''', '''    big = fn_el > pmax[i]
    pmax[i] = fn_el if big else pmax[i]
    pdir[i, 0] = nx if big else pdir[i, 0]
    pdir[i, 1] = ny if big else pdir[i, 1]''')]
PRETEST = SELECTS + [('''@jit
def dashpot_beta(''', '''@jit_inline
def _open_pair(hist, mat, k, r_i, r_j, rolling, k_roll):
    lost, lost_r = 0.0, 0.0
    if hist[k, L.H_FS] != 0.0 or (rolling and hist[k, L.H_MR] != 0.0):
        k_s = mat[k, L.M_KS]
        m_old, k_r = 0.0, 0.0
        if rolling:
            r_roll = rolling_radius(r_i, r_j)
            m_old, k_r = hist[k, L.H_MR], k_roll * k_s * r_roll * r_roll
            hist[k, L.H_MR] = 0.0
        lost, lost_r = separate(hist[k, L.H_FS], k_s, m_old, k_r)
        hist[k, L.H_FS] = 0.0
    hist[k, L.H_FN] = 0.0
    return lost, lost_r


@jit
def dashpot_beta('''), ('''        for k in range(rowptr[i], rowptr[i + 1]):
            j = col[k]
            dx = min_image(pos[j, 0] - pos[i, 0], period)
            dy = pos[j, 1] - pos[i, 1]
            dist = math.sqrt(dx * dx + dy * dy)
            overlap = radius[i] + radius[j] - dist
            bonded = bonds and hist[k, L.H_BN] > 0.0
            if dist == 0.0:''', '''        x_i, y_i, r_i = pos[i, 0], pos[i, 1], radius[i]
        for k in range(rowptr[i], rowptr[i + 1]):
            j = col[k]
            dx = min_image(pos[j, 0] - x_i, period)
            dy = pos[j, 1] - y_i
            d2 = dx * dx + dy * dy
            reach = r_i + radius[j]
            bonded = bonds and hist[k, L.H_BN] > 0.0
            if d2 >= reach * reach and not bonded:
                lost, lost_r = _open_pair(hist, mat, k, r_i, radius[j], rolling, k_roll)
                friction += lost
                roll_loss += lost_r
                continue
            dist = math.sqrt(d2)
            overlap = reach - dist
            if dist == 0.0:''')]
NOTRACK = [("            coord[i] += 1\n            _keep_largest(i, fn_el, nx, ny, pmax, pdir)\n", ""),
           ("                coord[j] += 1\n                _keep_largest(j, fn_el, nx, ny, pmax, pdir)\n", ""),
           ("                hcoord[h] += 1\n                _keep_largest(h, fn_el, nx, ny, hpmax, hpdir)\n", "")]
# the scene's sub-models as constants (no bonds, rolling, dashpot or period): what a kernel
# specialised to the scene would compile to
TAILORED = [("""    period = params[L.PERIOD]
    max_overlap = params[L.MAX_OVERLAP]
    beta_n = dashpot_beta(params, iparams)
    bonds = iparams[L.BONDS_MODEL] == L.BONDS_CONTACT
    rolling = iparams[L.ROLLING_MODEL] == L.ROLLING_SPRING""", """    period = 0.0
    max_overlap = params[L.MAX_OVERLAP]
    beta_n = 0.0
    bonds = False
    rolling = False""")]
VARIANTS = {"locals": LOCALS, "selects": SELECTS, "pretest": PRETEST, "notrack": NOTRACK,
            "specialised": TAILORED, "specialised_notrack": TAILORED + NOTRACK}


def variant_module(name: str, folder: Path):
    text = SOURCE
    for old, new in VARIANTS.get(name, []):
        if old not in text:
            sys.exit(f"variant {name}: forces.py has changed, the edit no longer applies")
        text = text.replace(old, new)
    (folder / f"forces_{name}.py").write_text(text)
    return importlib.import_module(f"forces_{name}")


def wrap(pf):
    @jit
    def run(n, d, p, energy, sample, params, iparams, last):
        _clear(0, n, d)
        halo = (d.force, d.torque, d.coord, d.pmax, d.pdir)
        return pf(0, n, n, d, p, halo, energy, sample, params, iparams, last)
    return run


def main(names: list[str]) -> None:
    folder = Path(tempfile.mkdtemp())
    sys.path.insert(0, str(folder))
    fns = {name: wrap(variant_module(name, folder).pair_forces) for name in ["unchanged", *names]}
    bed = Path(os.environ.get("BED", "results/bench/bed_15000.h5"))
    for case, make in (("B1", lambda: bench.from_state(bed, 1)),
                       ("B2", lambda: bench.b2_simulation(bed, 1))):
        sim = make()
        sim.run(200)
        d, w, p = sim._bundles()
        n = sim.disks.n
        h0 = p.hist.copy()
        res = {k: [] for k in fns}
        for _ in range(7):
            for k, f in fns.items():
                p.hist[:] = h0
                e, s = sim.energy.copy(), sim.sample.copy()
                f(n, d, p, e, s, sim.params, sim.iparams, False)
                t0 = time.perf_counter()
                for _ in range(30):
                    f(n, d, p, e, s, sim.params, sim.iparams, False)
                res[k].append((time.perf_counter() - t0) / 30 * 1e6)
        print(case, " | ".join(f"{k}: {np.median(v):.0f} us" for k, v in res.items()), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:] or list(VARIANTS))
