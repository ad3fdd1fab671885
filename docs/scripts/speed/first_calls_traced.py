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
    """``ThreadChoice.measured``, each call's row kept in ``log`` first."""
    row = [self.current, ended_on, round(particle_steps / seconds / 1e6, 2)]
    if trial is not None:
        row.append(tuple(round(trial.work / s / 1e6, 1) if s else None
                         for s in (trial.one_seconds, trial.many_seconds, trial.watch_seconds)))
    log.append(row)
    return _measured(self, seconds, particle_steps, ended_on, trial)


def traced_run(bed, threads, steps):
    """A fresh B1 (history every 1,000 steps) on ``threads`` (0: automatic), one step to load
    the loop, then ``steps`` timed: (M particle-steps/s, each call's row)."""
    log.clear()
    sim = bench.from_state(bed, threads, every=1000)
    sim.run(1)
    t0 = time.perf_counter()
    sim.run(steps)
    return sim.disks.n * steps / (time.perf_counter() - t0) / 1e6, list(log)


def main():
    T.ThreadChoice.measured = measured
    bed = Path(os.environ["BED"])
    with bench.competitor():
        for k in range(int(os.environ.get("ROUNDS", 5))):
            runs = {th: traced_run(bed, th, 3000) for th in ((0, 1) if k % 2 == 0 else (1, 0))}
            (auto, trace), (one, _) = runs[0], runs[1]
            print(f"round {k}: automatic {auto:.2f}, one thread {one:.2f}, ratio "
                  f"{auto / one:.2f}; calls {trace}", flush=True)


if __name__ == "__main__":
    main()
