"""Print the Markdown of docs/ensembles.md's measured tables from a folder of ensembles.

    .venv/bin/python docs/scripts/ensemble_tables.py results/all/ensembles

For each ``<folder>/<name>/ensemble.json`` (written by ``crushsim ensemble``): the members that
completed, the cost per member, and every figure's table (both twins and the crushing effect),
as ``ensemble.md`` gives it; then one table of the costs of all of them.
"""

import json
import math
import sys
from pathlib import Path

from crushsim.analysis.statistics import effects_table


def mean_of(d: dict) -> float:
    value = d.get("mean") if d else None
    return math.nan if value is None else float(value)


def main(folder: Path) -> None:
    costs = []
    for path in sorted(folder.glob("*/ensemble.json")):
        result = json.loads(path.read_text())
        st = result["statistics"]
        w = st["wall_seconds"]
        c, u, s = (mean_of(w.get(k, {})) for k in ("crushable", "unbreakable", "sample"))
        costs.append((result["name"], st["completed_members"], result["samples"], c, u, s))
        print(f"#### {result['name']}: {st['completed_members']} of {result['samples']} samples\n")
        failed = [m["name"] for m in result["members"]
                  if any(m[t].get("status") != "completed" for t in ("crushable", "unbreakable"))]
        if failed:
            print(f"Left out: {', '.join(failed)} (see its ensemble.md).\n")
        header, rows = effects_table(st["figures"])
        print("| " + " | ".join(header) + " |")
        print("|" + "---|" * len(header))
        for row in rows:
            print("| " + " | ".join(row) + " |")
        print()
    print("| ensemble | completed | crushable s | unbreakable s | sample s | member, one core s |")
    print("|---|---|---|---|---|---|")
    for name, done, asked, c, u, s in costs:
        print(f"| {name} | {done} of {asked} | {c:.1f} | {u:.1f} | {s:.1f} | {c + u + s:.0f} |")


if __name__ == "__main__":
    main(Path(sys.argv[1]))
