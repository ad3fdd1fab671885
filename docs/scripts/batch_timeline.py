"""When each run of a batch started and ended, from its log: minutes from the batch's start, the
wall seconds its last line gives (``*``: from the log's first and last time stamps, a sample's
log has no wall time), its steps and how it ended:

    python docs/scripts/batch_timeline.py results/all START

START is the batch's start as ``date`` prints it (e.g. "Thu Dec 17 06:49:33 UTC 2026").
"""
import re
import sys
from datetime import datetime
from pathlib import Path


def main(results: Path, start: str):
    t0 = datetime.strptime(start.strip(), "%a %b %d %H:%M:%S %Z %Y")
    rows = []
    for log in sorted(results.glob("*.log")):
        lines = log.read_text().splitlines()
        stamps = [datetime.strptime(x[:19], "%Y-%m-%d %H:%M:%S") for x in lines
                  if re.match(r"\d{4}-\d\d-\d\d ", x)]
        if not stamps:
            continue
        last = lines[-1]
        steps = re.search(r"(\d+) steps", last)
        wall = re.search(r"([\d.]+) s$", last)
        ended = ("unstable" if "unstable" in last else "sample" if "wrote" in last
                 else "completed" if "completed" in last else last[20:80])
        rows.append(((stamps[0] - t0).total_seconds() / 60, (stamps[-1] - t0).total_seconds() / 60,
                     log.stem, wall.group(1) if wall else
                     f"{(stamps[-1] - stamps[0]).total_seconds():.0f}*",
                     steps.group(1) if steps else "", ended))
    for r in sorted(rows):
        print(f"{r[0]:5.1f} - {r[1]:5.1f}  {r[2]:32s} {r[3]:>8s} s {r[4]:>9s} {r[5]}")


if __name__ == "__main__":
    main(Path(sys.argv[1]), sys.argv[2])
