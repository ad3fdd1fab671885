"""The ratios of several benches' rounds pooled: `python pooled_rounds.py BENCH.json ...` (files
written by `crushsim bench --lammps --json`). For each ratio the bench prints by round, every
round of every file: their count, median, and mean with its 95 % interval (Student's t, as the
bench gives each bench's own rounds). The rounds of one bench share its spell of the host, so
the interval is, if anything, too narrow."""
import json
import sys

import numpy as np

from crushsim.analysis.statistics import t_interval

RATIOS = {"B1 crushsim / LAMMPS, 1 thread / 1 rank": ("B1 dense bed", "crushsim 1", "LAMMPS 1"),
          "B2 crushsim / LAMMPS, 1 thread / 1 rank": ("B2 crushed bed", "crushsim 1", "LAMMPS 1"),
          "B1 crushsim / LAMMPS, 2 threads / 2 ranks": ("B1 dense bed", "crushsim 2", "LAMMPS 2"),
          "B2 crushsim / LAMMPS, 2 threads / 2 ranks": ("B2 crushed bed", "crushsim 2",
                                                        "LAMMPS 2"),
          "B1 crushsim, 2 threads / 1 thread": ("B1 dense bed", "crushsim 2", "crushsim 1"),
          "B2 crushsim, 2 threads / 1 thread": ("B2 crushed bed", "crushsim 2", "crushsim 1"),
          "B1 LAMMPS, 2 ranks / 1 rank": ("B1 dense bed", "LAMMPS 2", "LAMMPS 1"),
          "B2 LAMMPS, 2 ranks / 1 rank": ("B2 crushed bed", "LAMMPS 2", "LAMMPS 1"),
          "B5 automatic choice / 1 thread": ("B5 busy B1", "crushsim auto", "crushsim 1")}


def pooled(files):
    rounds = [json.load(open(f))["rounds"] for f in files]
    out = {}
    for label, (case, top, bottom) in RATIOS.items():
        x = [r[top] / r[bottom] for b in rounds for r in b.get(case, []) if top in r and bottom in r]
        if len(x) > 2:
            out[label] = (len(x), float(np.median(x)), float(np.mean(x)), *t_interval(x))
    return out


if __name__ == "__main__":
    print("| ratio | rounds | median | mean, 95 % CI |")
    print("|---|---|---|---|")
    for label, (n, med, mean, low, high) in pooled(sys.argv[1:]).items():
        print(f"| {label} | {n} | {med:.2f} | {mean:.2f} [{low:.2f}, {high:.2f}] |")
