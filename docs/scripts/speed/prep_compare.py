"""Are two ways of preparing a study's samples the same material? Two ensembles of different
samples (seeds 1..N each), compared figure by figure, unpaired
(``crushsim.analysis.statistics.unpaired_difference``): the recorded samples (steps to prepare,
porosity and coordination as ``samples.py`` measures them, the construction notes: layer
thickness, unit weight, compaction figures) and the twins' member figures.

    crushsim ensemble FILE --samples 8 -o BASE                    # as the scenario prepares
    crushsim ensemble FILE --samples 8 -o NEW --set settle.beta_n=0.7
    python docs/scripts/speed/prep_compare.py BASE NEW [--crushable-base runs.json]

``--crushable-base`` takes BASE's crushable figures from a json of seed -> figures (the
crushable twins run again from BASE's samples with other settings, e.g. by
``density_scaling.py``) instead of BASE's ensemble.json. ``--samples-only`` compares the
recorded samples alone (folders of ``runs/seed=N_sample.h5`` written by ``crushsim sample``,
no ensemble.json). Prints a Markdown table.
"""

import json
import sys
from pathlib import Path

import h5py
import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from samples import packing  # noqa: E402

from crushsim.analysis.statistics import unpaired_difference  # noqa: E402

NOTES = ("layer_thickness", "unit_weight", "first_compaction_travel",
         "second_compaction_travel", "compaction_travel")


def sample_figures(folder: Path) -> dict[int, dict]:
    out = {}
    for path in sorted(Path(folder, "runs").glob("seed=*_sample.h5")):
        seed = int(path.name.split("=")[1].split("_")[0])
        row = {f"sample {k}": v for k, v in packing(path).items()}
        with h5py.File(path, "r") as f:
            notes = dict(f["state/notes"].attrs) if "notes" in f["state"] else {}
        row.update({f"sample {k}": float(notes[k]) for k in NOTES if k in notes})
        out[seed] = row
    return out


def twin_figures(folder: Path, crushable_json: Path | None) -> dict[int, dict]:
    ens = json.loads(Path(folder, "ensemble.json").read_text())
    out = {}
    other = json.loads(crushable_json.read_text()) if crushable_json else None
    for m in ens["members"]:
        row = {}
        crushable = other.get(str(m["seed"]), {}) if other is not None else m.get("crushable", {})
        for twin, figs in (("crushable", crushable), ("unbreakable", m.get("unbreakable", {}))):
            if figs.get("status") != "completed":
                continue
            row.update({f"{twin} {k}": float(v) for k, v in figs.items()
                        if isinstance(v, (int, float)) and k not in ("wall_seconds",)})
        out[m["seed"]] = row
    return out


def main(argv: list[str]) -> None:
    crushable_json = None
    if "--crushable-base" in argv:
        k = argv.index("--crushable-base")
        crushable_json = Path(argv[k + 1])
        argv = argv[:k] + argv[k + 2:]
    samples_only = "--samples-only" in argv
    argv = [a for a in argv if a != "--samples-only"]
    base, new = Path(argv[0]), Path(argv[1])
    groups = []
    for folder, cj in ((base, crushable_json), (new, None)):
        rows = sample_figures(folder)
        if not samples_only:
            for seed, figs in twin_figures(folder, cj).items():
                rows.setdefault(seed, {}).update(figs)
        groups.append(rows)
    names = list(dict.fromkeys(k for g in groups for r in g.values() for k in r))  # in order
    names = [k for k in names if all(any(k in r for r in g.values()) for g in groups)]
    print(f"{len(groups[0])} samples as {base.name}, {len(groups[1])} as {new.name}; means; the "
          "difference unpaired with its 95 % CI (bootstrap of each group, permutation test; a "
          "twin that did not complete is left out of its figures); ** resolved\n")
    print(f"| figure | {base.name} | {new.name} | {new.name} - {base.name} | relative | p |")
    print("|---|---|---|---|---|---|")
    for name in names:
        a = [g.get(name, float("nan")) for g in groups[0].values()]
        b = [g.get(name, float("nan")) for g in groups[1].values()]
        d = unpaired_difference(a, b)
        mark = "**" if d["resolved"] else ""
        rel = (f"{100 * d['relative']:+.1f} % [{100 * d['relative_ci'][0]:+.1f}, "
               f"{100 * d['relative_ci'][1]:+.1f}]" if d["relative"] == d["relative"] else "-")
        ma, mb = np.nanmean(a), np.nanmean(b)
        print(f"| {name} | {ma:.4g} | {mb:.4g} | {mark}{d['mean']:+.4g} [{d['ci_low']:+.4g}, "
              f"{d['ci_high']:+.4g}]{mark} | {rel} | {d['p_permutation']:.3f} |")


if __name__ == "__main__":
    main(sys.argv[1:])
