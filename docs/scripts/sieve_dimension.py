"""The fractal dimension of an ensemble's crushable runs by the sieve (mass) form with the 3D
convention, M(< r) / M = (r / r_max)^(3 - D3), beside the count-law D that crushsim reports.

    .venv/bin/python docs/scripts/sieve_dimension.py results/all/ensembles/oedometer
"""

import sys
from pathlib import Path

import numpy as np

from crushsim.measures.grading import material_radii
from crushsim.output.hdf5 import read_snapshot
from crushsim.measures import grading

rows = []
for path in sorted(Path(sys.argv[1]).glob("runs/seed=*.h5")):
    if "_" in path.stem:  # the samples and the unbreakable twins
        continue
    r = material_radii(read_snapshot(path, -1))
    sizes = np.unique(r)
    finer = np.array([(r[r <= s] ** 2).sum() for s in sizes]) / (r ** 2).sum()
    below = finer < 1.0  # the largest size holds the rest by definition
    slope = (np.polyfit(np.log(sizes[below] / sizes.max()), np.log(finer[below]), 1)[0]
             if below.sum() >= 2 else np.nan)
    rows.append((grading.fractal_fit(r).D, 3.0 - slope))
a = np.array(rows)
print(f"{len(a)} crushable runs: count-law D {a[:, 0].mean():.3f} (sd {a[:, 0].std(ddof=1):.3f}); "
      f"sieve form, 3D convention: {np.nanmean(a[:, 1]):.3f} (sd {np.nanstd(a[:, 1], ddof=1):.3f})")
