"""Where the host keeps the two vCPUs, against two threads over one: before and after each pair
of B1 calls (200 steps on one thread, then on two: ``bench.alternate``), the round trip of a
cache line between CPU 0 and CPU 1 (``pingpong.c``, best of its five rounds, ns); ``PAIRS``
(default 30) pairs in one run:

    BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/placement.py
"""
import os
import subprocess
import tempfile
from pathlib import Path

from crushsim import bench

HERE = Path(__file__).resolve().parent


def round_trip(binary):
    out = subprocess.run([binary], capture_output=True, text=True, check=True).stdout
    return min(int(x) for x in out.split()[:5])


def main():
    with tempfile.TemporaryDirectory() as tmp:
        binary = str(Path(tmp) / "pingpong")
        subprocess.run(["gcc", "-O2", "-pthread", str(HERE / "pingpong.c"), "-o", binary],
                       check=True)
        sim = bench.from_state(Path(os.environ["BED"]), 2)
        sim.run(200)
        for _ in range(int(os.environ.get("PAIRS", 30))):
            before = round_trip(binary)
            one, two = bench.alternate(sim, 1, 200)[0]
            after = round_trip(binary)
            print(f"{before:4d} {after:4d} ns   {one:.1f} {two:.1f}  ratio {two / one:.2f}",
                  flush=True)


if __name__ == "__main__":
    main()
