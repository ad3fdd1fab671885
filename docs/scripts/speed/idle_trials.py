"""The automatic choice on an idle machine: a fresh B1 from the bench bed, 6,000 steps (calls of
1,000) on the automatic choice, then on two fixed threads, ``ROUNDS`` (default 3) rounds, each
call traced as in first_calls_traced.py. ``PROBE`` (default 0) sets the kernel seconds between
trials (0: a trial in every call, to see whether the watch ever sends a right choice back):

    BED=<bench cache>/bed_15000.h5 PROBE=15 python docs/scripts/speed/idle_trials.py
"""
import os
from pathlib import Path

from first_calls_traced import measured, traced_run  # this folder: the same trace

from crushsim import threads as T


def main():
    T.ThreadChoice.measured = measured
    T.PROBE_SECONDS = T.PROBE_MAX_SECONDS = float(os.environ.get("PROBE", 0.0))
    bed = Path(os.environ["BED"])
    for k in range(int(os.environ.get("ROUNDS", 3))):
        (auto, trace), (two, _) = traced_run(bed, 0, 6000), traced_run(bed, 2, 6000)
        print(f"round {k}: automatic {auto:.2f}, two threads {two:.2f}, ratio {auto / two:.2f}; "
              f"calls {trace}", flush=True)


if __name__ == "__main__":
    main()
