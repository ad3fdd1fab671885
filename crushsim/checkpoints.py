"""Checkpoints of a run, and resuming from them (``crushsim run --resume``).

A run's checkpoints live in the folder ``<run file stem>.checkpoints`` beside the run file:

``latest.h5``
    the state in the middle of a call of ``Simulation.run``, written every ``[output]
    checkpoint_every`` steps and when Ctrl-C or SIGTERM stops the run; each replaces the last.
``call_NNNNNN.h5``
    the state at the end of call N of ``Simulation.run``, for every call of at least a tenth of
    the checkpoint interval; all are kept until the run ends.

Each holds ``state_dict(sim)`` (every array at full capacity, the books, the protocol
state registered with ``Simulation.keep``) and, as attrs, where in the run it was taken and how
many history rows, snapshots and table rows the run file held then. Every file is written under
a temporary name and renamed when complete, so a kill never leaves half a checkpoint.

A protocol is Python code that calls ``Simulation.run`` between its own steps (placing a wall,
deleting disks), and its local variables are not state that can be saved. A resume therefore
replays the protocol from the run's start (the built scene or the recorded sample) with the run
file detached: a call that has an end-of-call checkpoint is not computed but set to its saved
end state; a short call without one is computed again; at the call under way at the last
checkpoint, the saved state is set, the run file is cut back to what it held then and attached,
and the run goes on. The code between calls sees the same state as the first time, so it does
the same, and the finished file equals an uninterrupted run's dataset for dataset.
"""

from __future__ import annotations

import re
import shutil
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from crushsim import __version__
from crushsim.errors import InputError
from crushsim.output.checkpoints import read_meta, read_state, write_state
from crushsim.state import Contacts, Disks, Walls

LATEST = "latest.h5"
ENTRY = "call_{:06d}.h5"
ENTRY_PATTERN = re.compile(r"call_(\d{6})\.h5$")
ENTRY_FRACTION = 10  # calls of at least interval / ENTRY_FRACTION steps get an end checkpoint


class ResumeError(InputError):
    """A run cannot be resumed (no checkpoint, another scenario, diverging replay)."""


def folder_of(run_file: Path) -> Path:
    return run_file.with_name(f"{run_file.stem}.checkpoints")


# --- where to resume --------------------------------------------------------------------------------

@dataclass(frozen=True)
class ResumePoint:
    """The last checkpoint of a run: call ``call``, in its middle or at its ``end``."""

    call: int
    end: bool
    path: Path
    step: int
    entries: dict[int, Path]  # end-of-call checkpoints before it


def resume_point(folder: Path, scenario_toml: str, origin: str) -> ResumePoint | None:
    """The latest checkpoint in ``folder`` (None if there is none); refuses one written for
    another scenario or from another start (``origin``: the SHA-256 of the recorded sample the
    run starts from, "" for a scene built from the scenario)."""
    if not folder.is_dir():
        return None
    candidates = [(int(m.group(1)), True, p) for p in folder.iterdir()
                  if (m := ENTRY_PATTERN.match(p.name))]
    if (folder / LATEST).is_file():
        candidates.append((read_meta(folder / LATEST)["call"], False, folder / LATEST))
    if not candidates:
        return None
    call, end, path = max(candidates, key=lambda c: (c[0], c[1]))
    meta = read_meta(path)
    if meta["scenario"] != scenario_toml:
        raise ResumeError(f"the checkpoints in {folder} were written for another scenario (the "
                          "scenario file changed since); run it again with --overwrite")
    if meta.get("origin") != origin:
        raise ResumeError(f"the checkpoints in {folder} were written for a run from another "
                          "sample (it was recorded again since); run it again with --overwrite")
    entries = {c: p for c, e, p in candidates if e and c < call}
    return ResumePoint(call=call, end=end, path=path, step=int(meta["step"]), entries=entries)


# --- while the run goes ------------------------------------------------------------------------------

class Checkpoints:
    """``Simulation.checkpoints``: writes a run's checkpoints and, given a ``ResumePoint``,
    replays the run up to it (``replaying`` until then). ``writer`` is the run file's
    ``RunWriter``; while replaying, the simulation has none."""

    def __init__(self, folder: Path, interval: int, writer, scenario_toml: str, origin: str,
                 start_step: int, point: ResumePoint | None = None):
        self.folder = folder
        self.interval = interval
        self.entry_steps = max(interval // ENTRY_FRACTION, 1)
        self.writer = writer
        self.scenario_toml = scenario_toml
        self.origin = origin
        self.last_step = start_step
        self.point = point
        self.replaying = point is not None
        folder.mkdir(parents=True, exist_ok=True)

    def due(self, sim) -> bool:
        return not self.replaying and sim.step - self.last_step >= self.interval

    def _write(self, path: Path, sim, **where) -> None:
        meta = {"scenario": self.scenario_toml, "origin": self.origin,
                "crushsim_version": __version__, "step": sim.step,
                "counts": self.writer.counts(), **where}
        write_state(path, state_dict(sim), meta)
        self.last_step = sim.step

    def save(self, sim, call: int, start: int, target: int) -> None:
        """The checkpoint in the middle of call ``call`` (begun at step ``start``, to end at
        ``target``)."""
        if not self.replaying:  # (the file and the state are not yet those of the run)
            self._write(self.folder / LATEST, sim, call=call, start=start, target=target)

    def called(self, sim, call: int, start: int, finished: bool) -> None:
        """Call ``call`` of run() returned ``finished``: an end checkpoint if it was long."""
        if not self.replaying and sim.step - start >= self.entry_steps:
            self._write(self.folder / ENTRY.format(call), sim, call=call, start=start,
                        returned=finished)

    def replay(self, sim, call: int, start: int, max_steps: int) -> tuple[bool, int | bool]:
        """Call ``call`` of run() during a replay: (True, what it returned) when it is set to its
        saved end, or (False, the step it is to run to) when it is to be computed, again (before
        the resume point) or on from the resume point (which ends the replay)."""
        p = self.point
        if call < p.call and call not in p.entries:
            return False, start + max_steps
        path = p.path if call == p.call else p.entries[call]
        state, meta = read_state(path)
        if meta["call"] != call or meta["start"] != start:
            raise ResumeError(f"the replay reached call {call} of the step loop at step {start}, "
                              f"but {path} was taken in call {meta['call']} begun at step "
                              f"{meta['start']}: it was written by other code; run it again "
                              "with --overwrite")
        restore(sim, state)
        if call == p.call:
            self.writer.truncate(meta["counts"])
            sim.writer = self.writer
            self.replaying = False
            self.last_step = sim.step
        if "returned" in meta:  # an end-of-call checkpoint: the call is done
            return True, meta["returned"]
        return False, meta["target"]

    def remove(self) -> None:
        """The run is over: its checkpoints are no longer needed."""
        shutil.rmtree(self.folder, ignore_errors=True)


# --- what a checkpoint holds -------------------------------------------------------------------
#: the scalar attributes of a Simulation that its state_dict carries (besides e0, driven_id and
#: step_limit, which may be None)
_SCALARS = ("step", "t", "kernel_seconds", "particle_steps", "dt_crit", "dt", "dt0", "dt_crit0",
            "d_breakage", "mass_removed", "mass_added", "n_broken", "d_edits", "turns",
            "stage", "sorted_at", "calls")


def state_dict(sim) -> dict:
    """Everything the future of the run depends on, as plain arrays and numbers: the disk,
    wall and contact arrays at their full capacity, the step loop's parameters and books,
    and the kept protocol state. Callables (observe, until, on_turn) are not in it: a resume
    recreates them by replaying the protocol."""
    scalars = {k: getattr(sim, k) for k in _SCALARS}
    scalars.update(e0=np.nan if sim.e0 is None else sim.e0,
                   driven_id=-1 if sim.driven_id is None else sim.driven_id,
                   step_limit=-1 if sim.step_limit is None else sim.step_limit)
    return {
        "disks": {f.name: getattr(sim.disks, f.name) for f in fields(Disks)},
        "walls": {f.name: getattr(sim.walls, f.name) for f in fields(Walls)},
        "contacts": {f.name: getattr(sim.contacts, f.name) for f in fields(Contacts)},
        "arrays": {k: getattr(sim, k) for k in ("energy", "sample", "params", "iparams")},
        "scalars": scalars,
        "notes": dict(sim.notes),
        "kept": {name: {f.name: getattr(obj, f.name) for f in fields(obj)}
                 for name, obj in sim.kept.items()},
    }


def restore(sim, state: dict) -> None:
    """Set the simulation to a ``state_dict``: arrays are set on the existing disk, wall and
    contact objects (a protocol's local names for them stay valid), kept objects get their
    fields back; nothing is rebuilt, so the run goes on exactly as it would have."""
    for obj, saved in ((sim.disks, state["disks"]), (sim.walls, state["walls"]),
                       (sim.contacts, state["contacts"])):
        for name, value in saved.items():
            setattr(obj, name, value)
    for name, value in state["arrays"].items():
        setattr(sim, name, value)
    sc = dict(state["scalars"])
    e0 = float(sc.pop("e0"))
    sim.e0 = None if np.isnan(e0) else e0
    driven, limit = int(sc.pop("driven_id")), int(sc.pop("step_limit"))
    sim.driven_id = None if driven < 0 else driven
    sim.step_limit = None if limit < 0 else limit
    for name, value in sc.items():
        setattr(sim, name, type(getattr(sim, name))(value))
    sim.notes = dict(state["notes"])
    missing = sorted(set(state["kept"]) - set(sim.kept))
    if missing:
        raise RuntimeError(f"the checkpoint keeps protocol state {missing} that this replay "
                           "did not register: it was written by other code")
    for name, saved in state["kept"].items():
        for key, value in saved.items():
            setattr(sim.kept[name], key, value)
    sim.__dict__.pop("_break_forces", None)  # caches of the state replaced
