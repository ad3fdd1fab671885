"""The thread choice of each kernel call (crushsim.threads), on made-up timings."""

from crushsim.threads import MIN_WORK, PROBE_MAX_SECONDS, PROBE_SECONDS, ThreadChoice

WORK = 10 * MIN_WORK


def calls(choice: ThreadChoice, seconds_per_call: dict, n: int) -> list[int]:
    """The counts ``n`` calls ran on, each taking ``seconds_per_call[count]``."""
    used = []
    for _ in range(n):
        used.append(choice.current)
        choice.measured(seconds_per_call[choice.current], WORK)
    return used


def test_a_second_thread_that_does_not_pay_is_dropped_and_tried_again_later():
    choice = ThreadChoice(2, adaptive=True)
    busy = {2: 3.0, 1: 1.0}  # another process holds a core: two threads are slower
    used = calls(choice, busy, 6)
    assert used[:2] == [2, 1]  # starts on two, tries one at once
    assert used[2:] == [1, 1, 1, 1]
    probes = calls(choice, busy, int(PROBE_SECONDS / 1.0) + 2)
    assert 2 in probes and probes.count(2) == 1  # one trial of two, then back to one
    idle = {2: 0.55, 1: 1.0}  # the other process ended
    later = calls(choice, idle, 3 * int(PROBE_SECONDS) + 4)
    assert later[-1] == 2 and later[-3:] == [2, 2, 2]


def test_short_calls_are_not_measured_and_a_named_count_is_kept():
    choice = ThreadChoice(2, adaptive=True)
    choice.measured(1.0, MIN_WORK - 1)
    assert choice.current == 2 and not choice.rate
    pinned = ThreadChoice(2, adaptive=False)
    assert calls(pinned, {2: 5.0, 1: 1.0}, 5) == [2] * 5
    single = ThreadChoice(1, adaptive=True)
    assert calls(single, {1: 1.0}, 3) == [1, 1, 1]


def test_trials_that_keep_losing_come_ever_more_rarely_and_a_winning_one_resets_the_wait():
    choice = ThreadChoice(2, adaptive=True)
    busy = {2: 2.0, 1: 1.0}
    clock, trials = 0.0, []
    for _ in range(600):
        if choice.current == 2:
            trials.append(clock)
        clock += busy[choice.current]
        choice.measured(busy[choice.current], WORK)
    # the first call (2 s) and the first trial of one thread, 15 s of one thread; then each
    # trial of two that loses doubles the wait (counted from the trial's start): 30, 60, 120 s
    gaps = [b - a for a, b in zip(trials, trials[1:])]
    assert gaps[:6] == [2.0 + PROBE_SECONDS, 2 * PROBE_SECONDS, 4 * PROBE_SECONDS,
                        PROBE_MAX_SECONDS, PROBE_MAX_SECONDS, PROBE_MAX_SECONDS]
    assert choice.wait == PROBE_MAX_SECONDS
    # the competitor leaves: the next trial wins, and the wait is back to its start
    idle = {2: 0.55, 1: 1.0}
    for _ in range(int(PROBE_MAX_SECONDS) + 1):
        choice.measured(idle[choice.current], WORK)
        if choice.current == 2 and not choice.probing:
            break
    assert choice.current == 2 and choice.wait == PROBE_SECONDS  # kept after a winning trial
    # and on two threads the trials of one thread, which lose, back off in their turn
    calls(choice, idle, int(PROBE_SECONDS / 0.55) + 4)
    assert choice.current == 2 and choice.wait == 2 * PROBE_SECONDS
