"""Energy stored in the contact springs of the current configuration (J).

Used for the initial energy E_0 of the budget; during a run the step loop samples the same
quantity itself. Each touching contact (and each bonded one, which stores energy in tension
too) adds what ``forces.add_stored_energy`` says its springs hold.
"""

import math

from crushsim.kernels import layout as L
from crushsim.kernels._jit import jit
from crushsim.kernels.contacts import rolling_radius, series
from crushsim.kernels.forces import add_stored_energy
from crushsim.kernels.neighbours import min_image, segment_closest_point


@jit
def strain_energy(n, d, w, p, params, iparams):
    total = 0.0
    pos, radius, kn, ks = d.pos, d.radius, d.kn, d.ks
    bonds = iparams[L.BONDS_MODEL] != L.BONDS_NONE
    for i in range(n):
        for k in range(p.rowptr[i], p.rowptr[i + 1]):
            j = p.col[k]
            dist = math.hypot(min_image(pos[j, 0] - pos[i, 0], params[L.PERIOD]),
                              pos[j, 1] - pos[i, 1])
            overlap = radius[i] + radius[j] - dist
            if overlap > 0.0 or (bonds and p.hist[k, L.H_BN] > 0.0):
                total = add_stored_energy(total, p.hist, k, overlap, series(kn[i], kn[j]),
                                          series(ks[i], ks[j]),
                                          rolling_radius(radius[i], radius[j]), params, iparams)
    seg = w.seg
    for k in range(p.wp_count[0]):
        i = p.wp_disk[k]
        s = p.wp_wall[k]
        qx, qy = segment_closest_point(pos[i, 0], pos[i, 1], seg[s, 0], seg[s, 1], seg[s, 2],
                                       seg[s, 3])
        overlap = radius[i] - math.hypot(qx - pos[i, 0], qy - pos[i, 1])
        if overlap > 0.0:
            total = add_stored_energy(total, p.wp_hist, k, overlap, series(kn[i], w.kn[s]),
                                      series(ks[i], w.ks[s]), radius[i], params, iparams)
    return total
