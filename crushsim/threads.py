"""How many of numba's threads each call of the step loop runs on.

The parallel passes are split into a fixed number of blocks (parameters.PARALLEL_BLOCKS), so the
thread count changes the speed of a run, never its results. ``ThreadChoice`` keeps the count
fixed where the scenario names one. With ``[numerics] threads = 0`` the choice is measured, by
trials within a kernel call (``kernels.step._trial_turn``): the call runs a window of 2
TRIAL_WORK particle-steps on one thread, then one as long on all of them, times the second half
of each window by the compiled loop itself (the first lets the count settle), and goes on with
the faster. A second thread that does not pay (another process holds a core) is dropped within
the first call, and taken back once a later trial finds that it pays again.

Beside a busy process a window on two threads can run ten times slower than one thread (bench
B5's first calls, docs/performance.md, session 15), so it stops once it has taken three times
the one-thread window's timed steps. And a short window can flatter threads woken beside a busy
process (session 14: one trial in five kept two threads there); so the call watches the count
it chose, each TRIAL_WORK particle-steps against the dropped count's window, and after two
slower in a row goes back to the dropped count for the rest of the call.

A trial costs at most one window on the losing count. Beside a competing process two threads
run at 0.44 to 0.48 of one thread's speed (bench B5), so a window on two threads takes as long
as 2.2 windows on one; on the 15,000 disks of B1 a window is 68 steps, about 60 ms. Trials
come after PROBE_SECONDS of kernel time, each one that loses doubling the wait before the next,
up to PROBE_MAX_SECONDS; one that wins brings the wait back to PROBE_SECONDS. A call that runs
SLOWDOWN times slower per particle-step than its count did in the last trial (a competitor has
come) has the next call hold a trial at once, where that count is several threads: a call on
one thread that slows down has lost its core's time to something else, and a second thread
would find no free core either (in docs/performance.md, session 15, one of B5's automatic
runs held a second trial so: a window on two threads beside the busy process, lost).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

TRIAL_WORK = 500_000  # particle-steps timed in each window of a trial (as many settle first)
MIN_TRIAL_STEPS = 4  # the shortest window, steps
PROBE_SECONDS = 15.0  # kernel time between trials
PROBE_MAX_SECONDS = 120.0  # the longest wait, after trials that lost in a row
SLOWDOWN = 1.3  # a call on several threads this much slower than their trial: the next holds one
MIN_WORK = 1_000_000  # particle-steps: shorter calls are not compared (start-up dominates)


@dataclass
class Trial:
    """What a kernel call's trial measured: seconds of the timed part of the window on one
    thread and of the window on ``wanted`` threads, ``work`` particle-steps each (None: the call
    ended before both windows were over); ``watch_seconds``, the same for the watched windows
    that sent the call back to the count the trial dropped (None: it kept the trial's choice)."""

    one_seconds: float | None
    many_seconds: float | None
    work: int
    watch_seconds: float | None = None


class ThreadChoice:
    """The thread count of the next kernel call (``current``): ``wanted`` always, or with
    ``adaptive`` the faster measured of ``wanted`` and one; ``auto`` says it was asked for."""

    def __init__(self, wanted: int, adaptive: bool):
        self.wanted = max(int(wanted), 1)
        self.auto = adaptive
        self.adaptive = adaptive and self.wanted > 1
        self.current = self.wanted
        self.rate: dict[int, float] = {}  # seconds per particle-step of each count's last trial
        self.since_probe = 0.0  # kernel time since the last trial
        self.wait = PROBE_SECONDS  # kernel time from one trial to the next
        self.due = self.adaptive  # the next call long enough holds a trial
        self.trials = 0
        self.switches = 0

    def trial_steps(self, disks: int, steps: int) -> int:
        """Steps timed in each window of a trial in a call of up to ``steps`` steps of
        ``disks`` disks: 0 where none is due or the call is too short for one (a step first,
        then the two windows, each twice the steps it times; the watch needs no more)."""
        if not self.due:
            return 0
        timed = max(math.ceil(TRIAL_WORK / max(disks, 1)), MIN_TRIAL_STEPS)
        return timed if 1 + 4 * timed <= steps else 0

    def measured(self, seconds: float, particle_steps: int, ended_on: int,
                 trial: Trial | None = None) -> None:
        """A kernel call that began on ``current`` threads took ``seconds`` for
        ``particle_steps`` and ended on ``ended_on`` threads; ``trial`` if it held one."""
        if not self.adaptive:
            return
        began = self.current
        if trial is not None:
            ended_on = self._trial(began, ended_on, trial)
        elif (began > 1 and particle_steps >= MIN_WORK and began in self.rate
              and seconds / particle_steps > SLOWDOWN * self.rate[began]):
            self.due = True  # slower than its trial measured: try one thread again
        self.since_probe += seconds
        if self.since_probe >= self.wait:
            self.due = True
        self.switches += ended_on != began
        self.current = ended_on

    def _trial(self, began: int, ended_on: int, trial: Trial) -> int:
        """Take in a trial's windows; returns the count to go on with: the one the call ended
        on, or the one it began on where the trial was cut short."""
        self.trials += 1
        self.due = False
        self.since_probe = 0.0
        complete = trial.one_seconds is not None and trial.many_seconds is not None
        if complete:
            self.rate[1] = trial.one_seconds / trial.work
            self.rate[self.wanted] = trial.many_seconds / trial.work
            if trial.watch_seconds is not None:  # the chosen count, watched, ran slower
                chosen = self.wanted if ended_on == 1 else 1
                self.rate[chosen] = trial.watch_seconds / trial.work
        # one that lost, or that the call cut short (a break, a full list): wait longer
        won = complete and ended_on != began
        self.wait = PROBE_SECONDS if won else min(2.0 * self.wait, PROBE_MAX_SECONDS)
        return ended_on if complete else began
