"""The thread choice of each kernel call (crushsim.threads), on made-up timings: ``call`` plays
the step loop's part (kernels.step._trial_turn): a trial's two windows, one thread then two, the
second cut short once it is over 1.5 times slower, the faster count for the rest of the call,
watched against the dropped count's window."""

from crushsim.threads import (PROBE_MAX_SECONDS, PROBE_SECONDS, SLOWDOWN, TRIAL_WORK,
                              ThreadChoice, Trial)

DISKS = 15_000
STEPS = 500
BUSY = {2: 2.2e-7, 1: 1e-7}  # seconds a particle-step: another process holds a core
IDLE = {2: 0.55e-7, 1: 1e-7}


def call(choice: ThreadChoice, cost: dict, steps: int = STEPS,
         seen: dict | None = None) -> tuple[int, int, float]:
    """One kernel call of ``steps`` steps at ``cost[k]`` seconds a particle-step on k threads
    (a trial's windows timed as ``seen``, default ``cost``): (the count it began on, the one it
    ended on, its seconds)."""
    seen = seen or cost
    began, many = choice.current, choice.wanted
    timed = choice.trial_steps(DISKS, steps)
    trial, ended = None, began
    seconds = cost[began] * steps * DISKS
    if timed:
        work = timed * DISKS
        one_s, many_s = seen[1] * work, seen[many] * work
        watch = None
        if 2 * many_s > 3 * one_s:  # window 2 stops at three times window 1's timed part
            ended, spent = 1, 2 * one_s + 3 * one_s
            seconds = spent + cost[1] * (steps - 2 * timed) * DISKS
        else:
            chosen = many if many_s < one_s else 1
            dropped = 1 if chosen == many else many
            ended, rest = chosen, cost[chosen] * (steps - 4 * timed) * DISKS
            if cost[chosen] > seen[dropped]:  # the watch: two windows slower, then back
                ended, watch = dropped, cost[chosen] * work
                rest = (2 * cost[chosen] * timed + cost[dropped] * (steps - 6 * timed)) * DISKS
            seconds = 2 * one_s + 2 * many_s + rest
        trial = Trial(one_s, many_s, work, watch)
    choice.measured(seconds, steps * DISKS, ended, trial)
    return began, ended, seconds


def test_the_first_call_tries_one_thread_and_drops_a_second_that_does_not_pay():
    choice = ThreadChoice(2, adaptive=True)
    assert choice.trial_steps(DISKS, STEPS) == -(-TRIAL_WORK // DISKS)  # 34 steps a window
    assert call(choice, BUSY)[:2] == (2, 1)  # within the first call
    assert choice.rate == {1: BUSY[1], 2: BUSY[2]} and choice.current == 1
    # no trial until PROBE_SECONDS of kernel time have passed; then one of two threads, lost
    ended = [call(choice, BUSY)[1] for _ in range(int(PROBE_SECONDS / 0.75) + 2)]
    assert ended == [1] * len(ended) and choice.trials == 2 and choice.wait == 2 * PROBE_SECONDS


def test_trials_that_keep_losing_come_ever_more_rarely_and_a_winning_one_resets_the_wait():
    choice = ThreadChoice(2, adaptive=True)
    clock, trials = 0.0, []
    for _ in range(1500):
        if choice.trial_steps(DISKS, STEPS):
            trials.append(clock)
        clock += call(choice, BUSY)[2]
    gaps = [b - a for a, b in zip(trials, trials[1:])]
    # kernel time from a trial's call to the next trial: 15, 30, 60, 120 s, 120 s ..., each
    # to within a call (0.75 s, and the trial's window of two threads, 0.2 s)
    waits = [PROBE_SECONDS, 2 * PROBE_SECONDS, 4 * PROBE_SECONDS] + [PROBE_MAX_SECONDS] * 5
    assert len(gaps) >= len(waits) and choice.current == 1
    assert all(w <= g < w + 0.96 for g, w in zip(gaps, waits)), gaps
    for _ in range(int(PROBE_MAX_SECONDS / 0.75) + 1):  # the competitor leaves
        if call(choice, IDLE)[1] == 2:
            break
    assert choice.current == 2 and choice.wait == PROBE_SECONDS  # the trial won
    for _ in range(int(PROBE_SECONDS / 0.4) + 2):  # on two threads, a trial of one, lost
        call(choice, IDLE)
    assert choice.current == 2 and choice.wait == 2 * PROBE_SECONDS


def test_a_call_much_slower_than_its_trial_brings_the_next_trial_forward():
    choice = ThreadChoice(2, adaptive=True)
    call(choice, IDLE)
    assert choice.current == 2 and not choice.due
    slower = {2: IDLE[2] * 0.99 * SLOWDOWN, 1: IDLE[1]}
    call(choice, slower)
    assert not choice.due  # within SLOWDOWN of its trial: no trial yet
    call(choice, BUSY)  # a competitor has come
    assert choice.due
    assert call(choice, BUSY)[:2] == (2, 1)


def test_a_slow_call_on_one_thread_brings_no_trial_forward():
    """On one thread, a call slower than its trial has lost its core's time to something
    else: a second thread would find no core free either, so the trial waits its turn."""
    choice = ThreadChoice(2, adaptive=True)
    call(choice, BUSY)
    assert choice.current == 1 and not choice.due
    crowded = {2: BUSY[2] * 2, 1: BUSY[1] * 2 * SLOWDOWN}  # a second competitor
    for _ in range(3):
        call(choice, crowded)
        assert not choice.due and choice.trials == 1


def test_a_trial_that_misjudged_is_undone_within_its_call():
    """Beside a busy process a second thread can win its window and lose the call: the watch
    sends the call back to one thread, and the rate of two is the watched one. A right choice
    is kept."""
    choice = ThreadChoice(2, adaptive=True)
    assert call(choice, BUSY, seen={2: 0.8e-7, 1: 1e-7})[:2] == (2, 1)  # chose two, went back
    assert choice.current == 1 and choice.switches == 1
    assert choice.rate == {1: 1e-7, 2: BUSY[2]}  # two threads' rate: the watched windows'
    assert call(choice, BUSY)[:2] == (1, 1)
    idle = ThreadChoice(2, adaptive=True)
    assert call(idle, IDLE)[:2] == (2, 2) and idle.rate == {1: IDLE[1], 2: IDLE[2]}


def test_a_trial_cut_short_keeps_the_count_and_waits_longer():
    choice = ThreadChoice(2, adaptive=True)
    window = choice.trial_steps(DISKS, STEPS)
    choice.measured(0.01, 5 * DISKS, 1, Trial(None, None, window * DISKS))  # a break at step 5
    assert choice.current == 2 and choice.wait == 2 * PROBE_SECONDS and not choice.rate


def test_short_calls_hold_no_trial_and_a_named_count_is_kept():
    choice = ThreadChoice(2, adaptive=True)
    timed = choice.trial_steps(DISKS, STEPS)
    assert choice.trial_steps(DISKS, 4 * timed) == 0 and choice.trial_steps(DISKS, 4 * timed + 1)
    assert choice.trial_steps(10, STEPS) == 0  # 50,000 steps a window: longer than the call
    pinned = ThreadChoice(2, adaptive=False)
    assert [call(pinned, BUSY)[1] for _ in range(5)] == [2] * 5 and pinned.trials == 0
    single = ThreadChoice(1, adaptive=True)
    assert [call(single, BUSY)[1] for _ in range(3)] == [1, 1, 1] and single.trials == 0
