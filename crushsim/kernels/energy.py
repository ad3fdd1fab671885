"""Energy stored in the contact springs of the current configuration (J).

Used for the initial energy E_0 of the budget; during a run the step loop samples the same
quantity itself. Normal springs from the overlaps of the current positions, 0.5 k_n overlap^2;
shear springs from the stored shear forces, fs^2 / (2 k_s); a bonded pair (``bn`` non-empty and
``bn[k] > 0``) stores energy in tension too.
"""

import math

from crushsim.kernels._jit import jit
from crushsim.kernels.contacts import series, spring_energy
from crushsim.kernels.neighbours import min_image, segment_closest_point


@jit
def strain_energy(n, pos, radius, kn, ks, rowptr, col, fs, bn, n_wp, wp_disk, wp_wall, wp_fs, seg,
                  wkn, wks, period):
    total = 0.0
    has_bonds = bn.shape[0] > 0
    for i in range(n):
        for k in range(rowptr[i], rowptr[i + 1]):
            j = col[k]
            dist = math.hypot(min_image(pos[j, 0] - pos[i, 0], period), pos[j, 1] - pos[i, 1])
            overlap = radius[i] + radius[j] - dist
            if overlap > 0.0 or (has_bonds and bn[k] > 0.0):
                total += 0.5 * series(kn[i], kn[j]) * overlap * overlap
                total += spring_energy(fs[k], series(ks[i], ks[j]))
    for k in range(n_wp):
        i = wp_disk[k]
        w = wp_wall[k]
        qx, qy = segment_closest_point(pos[i, 0], pos[i, 1], seg[w, 0], seg[w, 1], seg[w, 2], seg[w, 3])
        overlap = radius[i] - math.hypot(qx - pos[i, 0], qy - pos[i, 1])
        if overlap > 0.0:
            total += 0.5 * series(kn[i], wkn[w]) * overlap * overlap
            total += spring_energy(wp_fs[k], series(ks[i], wks[w]))
    return total
