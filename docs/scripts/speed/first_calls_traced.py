"""first_calls.py with each kernel call's thread choice traced: a fresh B1 from the bench bed
beside a Python busy loop, its first 3,000 steps on the automatic choice and on one thread (in
turn first), ``ROUNDS`` (default 5) rounds; per round the two rates, their ratio, and for each
call of the automatic run [count it began on, count it ended on, M particle-steps/s, and for a
call that held a trial (window on one thread, window on all, watched windows that sent it
back), M/s]:

    BED=<bench cache>/bed_15000.h5 python docs/scripts/speed/first_calls_traced.py
"""
import os
import time
from pathlib import Path

from crushsim import bench
from crushsim import threads as T

log = []
_measured = T.ThreadChoice.measured


def measured(self, seconds, particle_steps, ended_on, trial=None):
    row = [self.current, ended_on, round(particle_steps / seconds / 1e6, 2)]
    if trial is not None:
        row.append(tuple(round(trial.work / s / 1e6, 1) if s else None
                         for s in (trial.one_seconds, trial.many_seconds, trial.watch_seconds)))
    log.append(row)
    return _measured(self, seconds, particle_steps, ended_on, trial)


def main():
    T.ThreadChoice.measured = measured
    bed = Path(os.environ["BED"])
    with bench.competitor():
        for k in range(int(os.environ.get("ROUNDS", 5))):
            rates = {}
            for threads in ((0, 1) if k % 2 == 0 else (1, 0)):
                log.clear()
                sim = bench.from_state(bed, threads, every=1000)
                sim.run(1)
                t0 = time.perf_counter()
                sim.run(3000)
                rates[threads] = sim.disks.n * 3000 / (time.perf_counter() - t0) / 1e6
                if threads == 0:
                    trace = list(log)
            print(f"round {k}: automatic {rates[0]:.2f}, one thread {rates[1]:.2f}, ratio "
                  f"{rates[0] / rates[1]:.2f}; calls {trace}", flush=True)


if __name__ == "__main__":
    main()
