"""A protocol is a list of stages; ``Simulation.run_stages`` runs them.

A stage is a record of short functions of the simulation:

- ``begin(sim) -> int``: its edits (a wall placed, disks deleted, bonds made) and its controls
  (a body translated at a velocity, servoed to a force, cycled between bounds, a disk driven:
  the ``Simulation`` methods of ``crushsim.editing``); returns the most steps the stage may take;
- ``until(sim) -> bool``: its stop condition, checked every ``check_every`` steps (default the
  history interval); without one the stage runs its steps;
- ``observe(sim) -> dict``: the protocol's columns of each history row written during it;
- ``fraction(sim)``: how far along it is, in [0, 1], for the progress line (None: unknown);
- ``on_turn(sim)``: after each reversal of a cyclically loaded body;
- ``end(sim, finished)``: after its steps (``finished``: its stop condition held): its checks
  (raise ``PreparationFailure`` when it did not reach its end) and what it reports
  (``sim.notes``, an events row, a snapshot).

``state`` holds the dataclasses those functions read and change (a streak counted by ``until``,
what ``begin`` measured for ``observe``). A checkpoint saves their fields with the stage index
and the step the stage runs to, and ``--resume`` rebuilds the protocol's stage list from the
scenario, sets the fields back and goes on inside that stage: ``begin`` is not called again, so
anything the later functions need from it must be in ``state``, never in a local variable.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass
from typing import Callable


@dataclass
class Stage:
    """One stage of a protocol: its name (progress line, log) and its functions (above)."""

    name: str
    begin: Callable[..., int]
    until: Callable[..., bool] | None = None
    check_every: int | None = None
    observe: Callable[..., dict] | None = None
    fraction: Callable[..., float] | None = None
    on_turn: Callable[..., None] | None = None
    end: Callable[..., None] | None = None
    state: tuple = ()


@dataclass
class Tally:
    """A number a stage's check carries from one check to the next (a streak, a peak)."""

    value: float = 0.0


def edit(name: str, change: Callable[..., None]) -> Stage:
    """A stage of no steps: ``change(sim)``, an edit between two stages that run."""

    def begin(sim) -> int:
        change(sim)
        return 0

    return Stage(name, begin)


def observed(observe: Callable[..., dict], test, stages: list[Stage]) -> list[Stage]:
    """``stages`` observed by ``observe(test, sim)``, which reads (and may change) the dataclass
    ``test``: it is kept with each stage's state."""
    return [dataclasses.replace(s, observe=functools.partial(observe, test),
                                state=(*s.state, test)) for s in stages]


def saved(stages: list[Stage]) -> dict:
    """The fields of every stage's state: {"k.i": {field: value}} (stage k, its i-th dataclass)."""
    return {f"{k}.{i}": {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)}
            for k, s in enumerate(stages) for i, obj in enumerate(s.state)}


def set_saved(stages: list[Stage], fields: dict) -> None:
    """Set the stages' state back to ``saved(stages)`` as a checkpoint held it."""
    expected = {f"{k}.{i}" for k, s in enumerate(stages) for i in range(len(s.state))}
    if set(fields) != expected:
        raise ValueError("the checkpoint holds the state of other stages: it was written by "
                         "other code")
    for name, values in fields.items():
        k, i = (int(p) for p in name.split("."))
        for field, value in values.items():
            setattr(stages[k].state[i], field, value)
