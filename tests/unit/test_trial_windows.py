"""The step loop's trial of its two thread settings (kernels.step._trial_turn), driven step by
step from here with steps played by sleeps: ``ONE`` or ``MANY`` seconds a step on the calling
thread alone (``THREADED`` 0) or on numba's threads (1), as a call's steps would run them."""

import time

import numpy as np
import pytest

from crushsim.kernels import layout as L
from crushsim.kernels.step import _trial_turn

T = 4  # steps timed in each window


def play(one: float, many: float, steps: int, after: float | None = None, began: int = 1):
    """Steps 1 .. ``steps`` of a call that began on setting ``began``; ``after``: what a step on
    numba's threads costs once the two windows are over (a window that flattered them).
    Returns iparams, the trial's state and the setting of each step."""
    iparams = np.zeros(L.N_IPARAMS, np.int64)
    iparams[L.CLOCK] = time.CLOCK_MONOTONIC
    iparams[L.THREADED] = began
    for slot in (L.TRIAL_NS_ONE, L.TRIAL_NS_MANY, L.TRIAL_BACK, L.TRIAL_NS_WATCH):
        iparams[slot] = -1
    ts = np.zeros(L.N_TRIAL_STATE, np.int64)
    settings = []
    for step in range(1, steps + 1):
        if ts[L.T_PHASE] != L.T_OVER:
            _trial_turn(step, T, ts, iparams)
        threaded = iparams[L.THREADED]
        settings.append(int(threaded))
        cost = one if threaded == 0 else many
        if threaded == 1 and after is not None and step > 1 + 4 * T:
            cost = after
        time.sleep(cost)
    return iparams, ts, settings


@pytest.mark.kernels
def test_a_trial_times_one_thread_then_all_and_keeps_the_faster():
    iparams, ts, settings = play(one=0.004, many=0.002, steps=1 + 8 * T, began=0)
    assert settings[: 2 * T] == [0] * (2 * T)  # steps 1 .. 2T on one thread
    assert settings[2 * T:] == [1] * (len(settings) - 2 * T)  # then on numba's, kept
    assert iparams[L.TRIAL_NS_MANY] < iparams[L.TRIAL_NS_ONE]
    assert iparams[L.TRIAL_NS_ONE] == pytest.approx(T * 0.004e9, rel=0.5)
    assert ts[L.T_PHASE] == L.T_WATCH and iparams[L.TRIAL_BACK] == -1  # still watching
    # the faster one thread: back to it after the second window, and watched (windows of 16 and
    # 22 ms: a margin a busy test run does not close, as it once closed 8 against 10 ms; and
    # under the 48 ms that would stop the threads' window early)
    iparams, ts, settings = play(one=0.004, many=0.0055, steps=1 + 8 * T)
    assert settings[2 * T: 4 * T] == [1] * (2 * T) and settings[4 * T:] == [0] * (4 * T + 1)
    assert iparams[L.TRIAL_BACK] == -1 and iparams[L.TRIAL_NS_WATCH] == -1


@pytest.mark.kernels
def test_a_window_on_threads_over_one_and_a_half_times_slower_stops_early():
    iparams, ts, settings = play(one=0.002, many=0.010, steps=1 + 6 * T)
    on_many = settings.count(1)
    # three times window 1's timed part (24 ms) is over after three steps of 10 ms
    assert 2 <= on_many <= 4 and settings[2 * T + on_many:] == [0] * (len(settings) - 2 * T - on_many)
    assert ts[L.T_PHASE] == L.T_OVER  # no watch: one thread it is
    assert iparams[L.TRIAL_NS_MANY] == pytest.approx(T * 0.010e9, rel=0.5)  # scaled to T steps


@pytest.mark.kernels
def test_the_watch_undoes_a_window_that_flattered_the_threads():
    """Threads that won their window at 1 ms a step and then run at 6 ms, against 3 ms on one
    thread: two watched windows slower than one thread's, and the call goes back to it."""
    iparams, ts, settings = play(one=0.003, many=0.001, after=0.006, steps=1 + 10 * T)
    back = iparams[L.TRIAL_BACK]
    assert back == 1 + 6 * T  # two windows of T steps after the trial's
    assert settings[4 * T: 6 * T] == [1] * (2 * T) and set(settings[6 * T:]) == {0}
    assert iparams[L.TRIAL_NS_WATCH] == pytest.approx(T * 0.006e9, rel=0.5)
    assert ts[L.T_PHASE] == L.T_OVER
