"""Energy stored in the contact springs of the current configuration (J).

Used for the initial energy E_0 of the budget; during a run the step loop samples the same
quantity itself. Normal springs from the overlaps of the current positions, 0.5 k_n overlap^2;
shear and rolling springs from the stored shear force and rolling moment, f^2 / (2 k); a bonded
pair stores energy in tension too.
"""

import math

from crushsim.kernels import layout as L
from crushsim.kernels._jit import jit
from crushsim.kernels.contacts import rolling_radius, series, spring_energy
from crushsim.kernels.neighbours import min_image, segment_closest_point


@jit
def _rolling_energy(h, k, k_s, r_roll, params, iparams):
    if iparams[L.ROLLING_MODEL] == L.ROLLING_NONE:
        return 0.0
    return spring_energy(h[k, L.H_MR], params[L.K_ROLL] * k_s * r_roll * r_roll)


@jit
def strain_energy(n, d, w, p, params, iparams):
    total = 0.0
    pos, radius, kn, ks = d.pos, d.radius, d.kn, d.ks
    hist = p.hist
    bonds = iparams[L.BONDS_MODEL] != L.BONDS_NONE
    for i in range(n):
        for k in range(p.rowptr[i], p.rowptr[i + 1]):
            j = p.col[k]
            dist = math.hypot(min_image(pos[j, 0] - pos[i, 0], params[L.PERIOD]),
                              pos[j, 1] - pos[i, 1])
            overlap = radius[i] + radius[j] - dist
            if overlap > 0.0 or (bonds and hist[k, L.H_BN] > 0.0):
                k_s = series(ks[i], ks[j])
                total += 0.5 * series(kn[i], kn[j]) * overlap * overlap
                total += spring_energy(hist[k, L.H_FS], k_s)
                total += _rolling_energy(hist, k, k_s, rolling_radius(radius[i], radius[j]),
                                         params, iparams)
    seg = w.seg
    for k in range(p.wp_count[0]):
        i = p.wp_disk[k]
        s = p.wp_wall[k]
        qx, qy = segment_closest_point(pos[i, 0], pos[i, 1], seg[s, 0], seg[s, 1], seg[s, 2],
                                       seg[s, 3])
        overlap = radius[i] - math.hypot(qx - pos[i, 0], qy - pos[i, 1])
        if overlap > 0.0:
            k_s = series(ks[i], w.ks[s])
            total += 0.5 * series(kn[i], w.kn[s]) * overlap * overlap
            total += spring_energy(p.wp_hist[k, L.H_FS], k_s)
            total += _rolling_energy(p.wp_hist, k, k_s, radius[i], params, iparams)
    return total
