"""How many of numba's threads each call of the step loop runs on.

The parallel passes are split into a fixed number of blocks (parameters.PARALLEL_BLOCKS), so the
thread count changes the speed of a run, never its results. ``ThreadChoice`` keeps the count
fixed where the scenario names one; with ``[numerics] threads = 0`` it measures the throughput
of every kernel call (seconds per particle-step) and runs the next on the count that has been
faster, trying the other again after PROBE_SECONDS of kernel time: a second thread that does
not pay (another process holds a core) is dropped, and taken back once it pays again.

Each trial costs one call on the losing count. Beside a competing process two threads run at
0.42 of one thread's speed (bench B5), so a trial of a call one thread does in 0.5 s takes
1.19 s: one every 15 s would cost 4 % for as long as the competitor stays. Each trial that
loses therefore doubles the wait before the next one, up to PROBE_MAX_SECONDS (one trial in
two minutes: 0.6 %); a trial that wins brings the wait back to PROBE_SECONDS. On an idle
machine the trials of one thread lose in the same way, and a competitor that arrives later is
noticed within PROBE_MAX_SECONDS.
"""

from __future__ import annotations

PROBE_SECONDS = 15.0  # kernel time between trials of the count not in use
PROBE_MAX_SECONDS = 120.0  # the longest wait, after trials that lost in a row
MIN_WORK = 1_000_000  # particle-steps: shorter calls are not measured (start-up dominates)
AGE = 0.5  # weight of the newest measurement in the running mean of a count


class ThreadChoice:
    """The thread count of the next kernel call (``current``): ``wanted`` always, or with
    ``adaptive`` the faster measured of ``wanted`` and one; ``auto`` says it was asked for."""

    def __init__(self, wanted: int, adaptive: bool):
        self.wanted = max(int(wanted), 1)
        self.auto = adaptive
        self.adaptive = adaptive and self.wanted > 1
        self.current = self.wanted
        self.rate: dict[int, float] = {}  # seconds per particle-step, a running mean per count
        self.since_probe = 0.0
        self.wait = PROBE_SECONDS  # kernel time from one trial to the next
        self.probing = False
        self.switches = 0

    def measured(self, seconds: float, particle_steps: int) -> None:
        """A kernel call on ``current`` threads took ``seconds`` for ``particle_steps``."""
        if not self.adaptive or particle_steps < MIN_WORK:
            return
        k = self.current
        r = seconds / particle_steps
        # a trial replaces what the count measured before: that is out of date
        fresh = k not in self.rate or self.probing
        self.rate[k] = r if fresh else AGE * r + (1.0 - AGE) * self.rate[k]
        self.since_probe += seconds
        other = 1 if k != 1 else self.wanted
        if not self.probing and (other not in self.rate or self.since_probe >= self.wait):
            choice, self.probing, self.since_probe = other, True, 0.0
        else:
            choice = min(self.rate, key=self.rate.get)
            if self.probing:  # the trial just measured: wait longer after each one that lost
                lost = choice != k
                self.wait = min(2.0 * self.wait, PROBE_MAX_SECONDS) if lost else PROBE_SECONDS
            self.probing = False
        self.switches += choice != k
        self.current = choice
