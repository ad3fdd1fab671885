"""How many of numba's threads each call of the step loop runs on.

The parallel passes are split into a fixed number of blocks (parameters.PARALLEL_BLOCKS), so the
thread count changes the speed of a run, never its results. ``ThreadChoice`` keeps the count
fixed where the scenario names one. With ``[numerics] threads = 0`` the choice is measured, by
trials within a kernel call: the call runs a window of 2 TRIAL_WORK particle-steps on the
other count (one thread, or all of them), then one as long on the count it began on, times the
second half of each window by the compiled loop itself (the first lets the count settle), and
goes on with the faster (``kernels.step._trial_turn``). A second thread that does not pay
(another process holds a core) is dropped within the first call, and taken back once a later
trial finds that it pays again. A trial can still misjudge (timed from its first step, one in
five kept two threads beside a busy process, docs/performance.md, session 14); a call whose
steps after the trial ran slower than the count it dropped did in its window therefore goes
back to that count.

A trial costs one window on the losing count. Beside a competing process two threads run at
0.44 to 0.47 of one thread's speed (bench B5), so a window on two threads takes as long as 2.2
windows on one: 1.2 windows lost; on the 15,000 disks of B1 a window is 68 steps, about 60 ms.
Trials come after PROBE_SECONDS of kernel time, each one that loses doubling the wait before
the next, up to PROBE_MAX_SECONDS; one that wins brings the wait back to PROBE_SECONDS. A call
that runs SLOWDOWN times slower per particle-step than its count did in the last trial (a
competitor has come) has the next call hold a trial at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

TRIAL_WORK = 500_000  # particle-steps timed in each window of a trial (as many settle first)
MIN_TRIAL_STEPS = 4  # the shortest window, steps
PROBE_SECONDS = 15.0  # kernel time between trials
PROBE_MAX_SECONDS = 120.0  # the longest wait, after trials that lost in a row
SLOWDOWN = 1.3  # a call this much slower than its count's trial brings the next trial forward
MIN_WORK = 1_000_000  # particle-steps: shorter calls are not compared (start-up dominates)


@dataclass
class Trial:
    """What a kernel call's trial measured: seconds of the timed part of the window on the other
    count and of the window on the count the call began on, ``work`` particle-steps each (None:
    the call ended before both windows were over)."""

    other_seconds: float | None
    base_seconds: float | None
    work: int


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

    @property
    def other(self) -> int:
        """The count a trial tries: one thread from ``wanted``, ``wanted`` from one."""
        return 1 if self.current != 1 else self.wanted

    def trial_steps(self, disks: int, steps: int) -> int:
        """Steps timed in each window of a trial in a call of up to ``steps`` steps of
        ``disks`` disks: 0 where none is due or the call is too short for one (a step first,
        then the two windows, each twice the steps it times)."""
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
            ended_on = self._trial(began, ended_on, trial, seconds, particle_steps)
        elif (particle_steps >= MIN_WORK and began in self.rate
              and seconds / particle_steps > SLOWDOWN * self.rate[began]):
            self.due = True  # slower than its trial measured: try the other count again
        self.since_probe += seconds
        if self.since_probe >= self.wait:
            self.due = True
        self.switches += ended_on != began
        self.current = ended_on

    def _trial(self, began: int, ended_on: int, trial: Trial, seconds: float,
               particle_steps: int) -> int:
        """Take in a trial's windows (the call took ``seconds`` for ``particle_steps``);
        returns the count to go on with: the one the call began on where the trial was cut
        short, and the one the trial dropped where the call's steps after the windows (each
        window twice its timed part) ran slower than that count did in its window (the trial
        misjudged)."""
        self.trials += 1
        self.due = False
        self.since_probe = 0.0
        complete = trial.other_seconds is not None and trial.base_seconds is not None
        if complete:
            other = self.other  # of ``began``: ``current`` is not yet moved on
            self.rate[other] = trial.other_seconds / trial.work
            self.rate[began] = trial.base_seconds / trial.work
            dropped = other if ended_on == began else began
            rest = particle_steps - 4 * trial.work
            rest_seconds = seconds - 2.0 * (trial.other_seconds + trial.base_seconds)
            if rest >= 2 * trial.work and rest_seconds / rest > self.rate[dropped]:
                self.rate[ended_on] = rest_seconds / rest
                ended_on = dropped
        # one that lost, or that the call cut short (a break, a full list): wait longer
        won = complete and ended_on != began
        self.wait = PROBE_SECONDS if won else min(2.0 * self.wait, PROBE_MAX_SECONDS)
        return ended_on if complete else began
