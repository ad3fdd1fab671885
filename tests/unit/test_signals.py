"""Signals belong to the command line: crushsim.runner installs no handler, so a program that
calls it (a test process, a Dask worker) keeps its own; the command line turns the first SIGINT
or SIGTERM into a clean stop (tests/studies/test_robust_runs.py runs that through a process)."""

import signal
from pathlib import Path

import pytest

from crushsim.runner import RunInterrupted, run_scenario
from crushsim.scenario import load
from helpers import stop_at


def test_a_library_run_keeps_the_callers_handlers_and_a_stop_request_is_used_up(tiny, tmp_path):
    seen = []

    def mine(signum, frame):
        raise AssertionError("not called")

    def progress(sim):
        seen.append((signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)))
        stop_at(200)(sim)

    before = {s: signal.signal(s, mine) for s in (signal.SIGTERM, signal.SIGINT)}
    try:
        with pytest.raises(RunInterrupted):
            run_scenario(load(tiny.scenario), tmp_path / "a.h5", plots=False, sample=tiny.sample,
                         progress=progress)
        assert seen and all(handlers == (mine, mine) for handlers in seen)
        # the request stopped the run it was made in, not the next one
        done = run_scenario(load(tiny.scenario), tmp_path / "b.h5", plots=False,
                            sample=tiny.sample, max_steps=300)
        assert done.status == "step limit reached"
    finally:
        for s, handler in before.items():
            signal.signal(s, handler)


def test_the_command_line_turns_a_signal_into_a_stop_request_and_restores_the_handlers():
    from crushsim.cli import stop_on_signals
    from crushsim.stops import stop_pending

    before = signal.getsignal(signal.SIGTERM)
    with stop_on_signals():
        assert signal.getsignal(signal.SIGTERM) is not before
        signal.raise_signal(signal.SIGTERM)  # the first asks the run to stop
        assert stop_pending()
        with pytest.raises(KeyboardInterrupt):  # the second does not wait
            signal.raise_signal(signal.SIGTERM)
    assert signal.getsignal(signal.SIGTERM) is before and not stop_pending()


def test_a_second_signal_inside_a_finalizer_leaves_the_pending_stop_to_end_the_run():
    """Raised inside a finalizer (``__del__``, a weak reference's callback in the stdlib's
    weakref.py), KeyboardInterrupt would be swallowed and printed; there the second signal
    leaves the first one's stop to end the run, anywhere else it raises at once."""
    import sys

    from crushsim.cli import _ask_to_stop, stop_on_signals
    from crushsim.stops import stop_pending

    frames = {}

    class Held:
        def __del__(self):
            frames["__del__"] = sys._getframe()

    Held().__del__()
    space = {}  # a function compiled as if it were weakref.py's own (its callbacks' file)
    exec(compile("import sys\ndef remove():\n    return sys._getframe()\n",
                 str(Path(sys.modules["weakref"].__file__)), "exec"), space)
    frames["weakref.py"] = space["remove"]()
    with stop_on_signals():
        signal.raise_signal(signal.SIGTERM)  # the first asks the run to stop
        for where, frame in frames.items():
            try:
                _ask_to_stop(signal.SIGTERM, frame)  # no raise there
            except KeyboardInterrupt:
                pytest.fail(f"the second signal raised inside {where}")
            assert stop_pending(), where
        with pytest.raises(KeyboardInterrupt):
            _ask_to_stop(signal.SIGTERM, sys._getframe())  # this test's own frame
    assert not stop_pending()


def test_in_the_program_a_stopped_command_ignores_further_signals_until_the_process_ends():
    """Where the ``crushsim`` program runs the command (not a test's CliRunner), the handlers
    are not put back once a signal has stopped it: a second signal soon after the first must not
    end the process with -15 instead of the command's 130 while it ends (test_robust_runs.py
    sends the two to a process). Without a signal, the handlers before come back there too."""
    from crushsim import cli

    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    cli._program.set()
    try:
        with cli.stop_on_signals():
            pass
        assert {s: signal.getsignal(s) for s in before} == before
        with cli.stop_on_signals():
            signal.raise_signal(signal.SIGTERM)  # the first asks the run to stop
        assert all(signal.getsignal(s) == signal.SIG_IGN for s in before)
        signal.raise_signal(signal.SIGTERM)  # ignored: this process goes on
    finally:
        cli._program.clear()
        cli._signalled.clear()
        for s, handler in before.items():
            signal.signal(s, handler)
