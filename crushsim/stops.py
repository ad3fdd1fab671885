"""Stops asked for from outside a run: a signal's stop request, a step limit.

A stop request (``request_stop``, safe in a signal handler: it only appends to a list) makes
every running Simulation raise ``Interrupted`` at its next chunk boundary, so the state is
always that of a whole step; ``crushsim.cli`` installs the handlers, a library caller may call
it itself.
"""


class StepLimit(Exception):
    """The run reached the step limit set for it (``Simulation.step_limit``)."""


class Interrupted(Exception):
    """A stop was asked for from outside (a signal: ``request_stop``); raised between chunks, so
    the state is always that of a whole step."""


_stop_requests: list[str] = []  # process-wide, as signals are


def request_stop(reason: str) -> None:
    """Ask every running Simulation to stop at its next chunk boundary (safe in a signal
    handler: it only appends to a list)."""
    _stop_requests.append(reason)


def clear_stop_requests() -> None:
    _stop_requests.clear()


def stop_pending() -> bool:
    return bool(_stop_requests)
