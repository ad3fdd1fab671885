"""B5 from the bench's own functions, without B1-B4: B1 beside a Python busy loop, 10,000 steps
after 200 (history every 500), ``ROUNDS`` (default 5) rounds of one thread and the automatic
choice (each first in turn) and two fixed threads; per run M particle-steps/s, the automatic
choice's trials and switches, the count it ended on and the rates its last trial measured:

    BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/b5_rounds.py
"""
import os
from pathlib import Path

from crushsim import bench


def run(bed, threads):
    sim = bench.from_state(bed, threads, every=500)
    r = bench.timed("B5", "crushsim", sim, 10_000)
    t = sim.threads
    rates = {k: round(1e-6 / v, 2) for k, v in t.rate.items()}
    return r.particle_steps_per_second / 1e6, t.trials, t.switches, t.current, rates


def main():
    bed = Path(os.environ["BED"])
    with bench.competitor():
        for k in range(int(os.environ.get("ROUNDS", 5))):
            for threads in ((1, 0, 2) if k % 2 == 0 else (0, 1, 2)):
                rate, trials, switches, ended, rates = run(bed, threads)
                print(f"round {k} threads {threads}: {rate:.2f} M/s, trials {trials}, switches "
                      f"{switches}, ended on {ended}, last trial {rates}", flush=True)


if __name__ == "__main__":
    main()
