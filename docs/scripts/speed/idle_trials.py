"""The automatic choice on an idle machine: a fresh B1 from the bench bed, 6,000 steps (calls of
1,000) on the automatic choice, then on two fixed threads, ``ROUNDS`` (default 3) rounds, each
call traced as in first_calls_traced.py. ``PROBE`` (default 0) sets the kernel seconds between
trials (0: a trial in every call, to see whether the watch ever sends a right choice back):

    BED=<bench cache>/bed_15000.h5 PROBE=15 python docs/scripts/speed/idle_trials.py
"""
import os
import time
from pathlib import Path

from crushsim import bench
from crushsim import threads as T

log = []
_measured = T.ThreadChoice.measured


def measured(self, seconds, particle_steps, ended_on, trial=None):
    row = [self.current, ended_on, round(particle_steps / seconds / 1e6, 1)]
    if trial is not None:
        row.append(tuple(round(trial.work / s / 1e6, 1) if s else None
                         for s in (trial.one_seconds, trial.many_seconds, trial.watch_seconds)))
    log.append(row)
    return _measured(self, seconds, particle_steps, ended_on, trial)


def main():
    T.ThreadChoice.measured = measured
    T.PROBE_SECONDS = T.PROBE_MAX_SECONDS = float(os.environ.get("PROBE", 0.0))
    bed = Path(os.environ["BED"])
    for k in range(int(os.environ.get("ROUNDS", 3))):
        rates = {}
        for threads in (0, 2):
            log.clear()
            sim = bench.from_state(bed, threads, every=1000)
            sim.run(1)
            t0 = time.perf_counter()
            sim.run(6000)
            rates[threads] = sim.disks.n * 6000 / (time.perf_counter() - t0) / 1e6
            if threads == 0:
                trace = list(log)
        print(f"round {k}: automatic {rates[0]:.2f}, two threads {rates[2]:.2f}, ratio "
              f"{rates[0] / rates[2]:.2f}; calls {trace}", flush=True)


if __name__ == "__main__":
    main()
