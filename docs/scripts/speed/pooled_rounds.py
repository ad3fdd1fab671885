"""The ratios of several benches' rounds pooled: `python pooled_rounds.py BENCH.json ...` (files
written by `crushsim bench --lammps --json`). For each ratio the bench prints by round, every
round of every file: their count, median, and mean with its 95 % interval (Student's t, as the
bench gives each bench's own rounds). The rounds of one bench share its spell of the host, so
the interval is, if anything, too narrow. Then crushsim's two threads over one beside LAMMPS's
two ranks over one, in the rounds where LAMMPS's ranks gave at least 1.85 times one rank and in
those where they gave less than 1.7. Then, from the benches that record it (session 21 on), each
code's two over one in the rounds where the host took less than 0.5 % of the CPUs' time (its
steal) during both of that code's runs, and in the others."""
import json
import sys

import numpy as np

from crushsim.analysis.statistics import t_interval
from crushsim.bench import ROUND_RATIOS


def pooled(files):
    """For each case and each of the bench's by-round ratios that every round of it holds, in
    every file: (rounds, median, mean, low, high)."""
    rounds = [json.load(open(f))["rounds"] for f in files]
    out = {}
    for case in dict.fromkeys(c for b in rounds for c in b):
        for top, bottom, label in ROUND_RATIOS:
            x = [r[top] / r[bottom] for b in rounds for r in b.get(case, [])
                 if top in r and bottom in r]
            if len(x) > 2:
                out[f"{case}, {label}"] = (len(x), float(np.median(x)), float(np.mean(x)),
                                           *t_interval(x))
    return out


def by_host(files, quiet=1.85, loud=1.7):
    """Two threads over one, crushsim's and LAMMPS's, in the rounds where LAMMPS's two ranks
    gave at least ``quiet`` times one rank (the host gave two whole cores, by the reference
    code's own measure) and in those where they gave less than ``loud``: (case, group, rounds,
    crushsim's median, LAMMPS's median)."""
    rows = []
    for case in ("B1 dense bed", "B2 crushed bed"):
        both = [(r["crushsim 2"] / r["crushsim 1"], r["LAMMPS 2"] / r["LAMMPS 1"])
                for f in files for r in json.load(open(f))["rounds"].get(case, [])
                if "LAMMPS 2" in r]
        for group, keep in ((f"LAMMPS >= {quiet}", lambda lam: lam >= quiet),
                            (f"LAMMPS < {loud}", lambda lam: lam < loud)):
            sel = [(c, lam) for c, lam in both if keep(lam)]
            if sel:
                rows.append((case, group, len(sel), float(np.median([c for c, _ in sel])),
                             float(np.median([lam for _, lam in sel]))))
    return rows


def by_steal(files, quiet=0.005):
    """Two threads over one of each code, in the rounds where the host's steal during both of
    its runs (one thread and two, one rank and two) was below ``quiet`` and in those where it
    was not; only rounds that record it: (case, code, group, rounds, median)."""
    rows = []
    for case in ("B1 dense bed", "B2 crushed bed"):
        runs = [r for f in files for r in json.load(open(f))["rounds"].get(case, [])]
        for code in ("crushsim", "LAMMPS"):
            keys = [f"steal {code} 1", f"steal {code} 2"]
            held = [(r[f"{code} 2"] / r[f"{code} 1"], max(r[k] for k in keys)) for r in runs
                    if all(k in r for k in keys)]
            for group, keep in ((f"steal < {100 * quiet:g} %", lambda x: x < quiet),
                                (f"steal >= {100 * quiet:g} %", lambda x: x >= quiet)):
                sel = [ratio for ratio, x in held if keep(x)]
                if sel:
                    rows.append((case, code, group, len(sel), float(np.median(sel))))
    return rows


if __name__ == "__main__":
    print("| ratio | rounds | median | mean, 95 % CI |")
    print("|---|---|---|---|")
    for label, (n, med, mean, low, high) in pooled(sys.argv[1:]).items():
        print(f"| {label} | {n} | {med:.2f} | {mean:.2f} [{low:.2f}, {high:.2f}] |")
    print()
    print("| bed | rounds where | rounds | crushsim 2 / 1, median | LAMMPS 2 / 1, median |")
    print("|---|---|---|---|---|")
    for case, group, n, c, lam in by_host(sys.argv[1:]):
        print(f"| {case} | {group} | {n} | {c:.2f} | {lam:.2f} |")
    steal = by_steal(sys.argv[1:])
    if steal:
        print()
        print("| bed | code | rounds where | rounds | 2 / 1, median |")
        print("|---|---|---|---|---|")
        for case, code, group, n, med in steal:
            print(f"| {case} | {code} | {group} | {n} | {med:.2f} |")
