"""Porosity, coordination and preparation time of the recorded samples of two ensembles, with
95 % bootstrap intervals of the mean, and their difference (unpaired: different samples)."""
import sys, json
from pathlib import Path
import numpy as np, h5py
from crushsim.output.states import load_state
from crushsim.measures import geometry

def packing(path):
    d, w, c, a = load_state(path)
    n = d.n
    x, y, r = d.pos[:n, 0], d.pos[:n, 1], d.radius[:n]
    width = float(w.seg[:, [0, 2]].max() - w.seg[:, [0, 2]].min())  # the box: side walls
    surface = float(np.median(np.sort(y + r)[-max(n // 20, 1):]))
    solid = geometry.disk_area_in_rect(x, y, r, 0.0, width, 0.0, surface).sum()
    npairs = int(c.rowptr[n])
    i = np.repeat(np.arange(n), np.diff(c.rowptr[: n + 1]))
    nw = int(c.wp_count[0]) if c.wp_count.ndim else int(c.wp_count)
    counts = geometry.contact_counts(n, i, c.col[:npairs], c.wp_disk[:nw], c.fn[:npairs], c.wp_fn[:nw])
    return {"porosity": geometry.porosity(solid, width * surface), "coordination": float(counts.mean()),
            "steps": float(a["step"])}

def boot(v, rng=np.random.default_rng(0), k=9999):
    v = np.asarray(v); means = rng.choice(v, (k, len(v))).mean(1)
    return v.mean(), np.percentile(means, 2.5), np.percentile(means, 97.5)

def main():
    sets = {}
    for folder in sys.argv[1:]:
        rows = [packing(p) for p in sorted(Path(folder, "runs").glob("*_sample.h5"))]
        ens = json.loads(Path(folder, "ensemble.json").read_text())
        sets[folder] = rows
        print(folder, len(rows), "samples")
        for key in ("porosity", "coordination", "steps"):
            m, lo, hi = boot([r[key] for r in rows])
            print(f"  {key}: {m:.4g} [{lo:.4g}, {hi:.4g}]")
    a, b = sets.values()
    for key in ("porosity", "coordination", "steps"):
        va, vb = np.array([r[key] for r in a]), np.array([r[key] for r in b])
        rng = np.random.default_rng(1)
        diffs = rng.choice(vb, (9999, len(vb))).mean(1) - rng.choice(va, (9999, len(va))).mean(1)
        print(f"difference {key}: {vb.mean() - va.mean():.4g} [{np.percentile(diffs, 2.5):.4g}, {np.percentile(diffs, 97.5):.4g}]")
    for folder in sys.argv[1:]:
        ens = json.loads(Path(folder, "ensemble.json").read_text())
        secs = [m["sample_seconds"] for m in ens["members"] if m.get("sample_seconds")]
        m, lo, hi = boot(secs)
        print(folder, f"sample_seconds {m:.3g} [{lo:.3g}, {hi:.3g}] (n={len(secs)})")
        for name, f in ens["statistics"]["figures"].items():
            for twin in ("crushable", "unbreakable"):
                s = f[twin]
                if s["n"]:
                    print(f"  {name} {twin}: {s['mean']:.4g} [{s['ci_low']:.4g}, {s['ci_high']:.4g}]")


if __name__ == "__main__":
    main()
