"""Experiment (not package code): direct-shear samples settled with frictionless disks, then
consolidated and sheared with mu restored; the crushable twin of seeds 1 to 8, compared sample
for sample with the same seeds of an ensemble of the file as it is.

    .venv/bin/python docs/scripts/frictionless_settling.py direct_shear_high OUT \\
        results/all/ensembles/direct_shear_high/ensemble.json

Writes OUT/seed=<s>_sample.h5 and OUT/seed=<s>.h5, prints one JSON line per sample and the
paired differences (frictionless-settled minus as filed) with their 95 % intervals.
"""

import dataclasses
import json
import sys
import time
from pathlib import Path

import numpy as np

import crushsim.protocols.direct_shear as protocol
from crushsim.analysis.report import member_figures
from crushsim.analysis.statistics import paired_effect
from crushsim.runner import record_sample
from crushsim.scenario import load
from crushsim.sweep import run_to_end

settle_as_filed = protocol.settle


def frictionless_settle(sim):
    mu = sim.disks.mu.copy()
    sim.disks.mu[:] = 0.0
    sim.rebuild()  # the pairs take their friction from the disks at a rebuild
    steps = settle_as_filed(sim)
    sim.disks.mu[:] = mu
    sim.rebuild()
    return steps


protocol.settle = frictionless_settle
name, out, ensemble = sys.argv[1], Path(sys.argv[2]), Path(sys.argv[3])
out.mkdir(parents=True, exist_ok=True)
rows = {}
for seed in range(1, 9):
    sc = load(f"scenarios/{name}.toml")
    sc = dataclasses.replace(sc, run=dataclasses.replace(sc.run, seed=seed))
    sample, path = out / f"seed={seed}_sample.h5", out / f"seed={seed}.h5"
    start = time.time()
    if not sample.exists():
        record_sample(sc, sample)
    done = run_to_end(sc, path, sample=sample)
    rows[seed] = member_figures(path) if "failed" not in done else {}
    print(json.dumps({"seed": seed, "wall": time.time() - start, **rows[seed]}), flush=True)

filed = {m["seed"]: m["crushable"] for m in json.loads(ensemble.read_text())["members"]}
for key in ("peak_friction", "residual_friction", "porosity_whole", "n_broken"):
    a = np.array([rows[s].get(key, np.nan) for s in rows])
    b = np.array([filed[s].get(key, np.nan) for s in rows])
    e = paired_effect(a, b)
    print(f"{key}: frictionless-settled median {np.nanmedian(a):.3f}, as filed median "
          f"{np.nanmedian(b):.3f}; paired {e['mean']:+.3f} [{e['ci_low']:+.3f}, "
          f"{e['ci_high']:+.3f}], p = {e['p_sign_flip']:.3f}, resolved: {e['resolved']}")
