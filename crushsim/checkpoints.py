"""Checkpoints of a run, and resuming from them (``crushsim run --resume``).

A run's checkpoints live in the folder ``<run file stem>.checkpoints`` beside the run file: one
file, ``latest.h5``, written every ``[output] checkpoint_every`` steps and when Ctrl-C or
SIGTERM stops the run, each replacing the last under a temporary name renamed when complete
(a kill never leaves half a checkpoint).

It holds ``state_dict(sim)``: every array at full capacity, the step loop's parameters and
books, the index of the stage under way and the step it runs to, and the fields of the stages'
state (crushsim.stages); and, as attrs, the scenario, the sample the run started from and how
many history rows, snapshots and table rows the run file held then. A resume sets a simulation
to that state, cuts the run file back to what it held, rebuilds the protocol's stage list from
the scenario and goes on inside the stage under way: nothing is replayed, and the finished file
equals an uninterrupted run's dataset for dataset.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from crushsim import __version__
from crushsim.errors import InputError
from crushsim.kernels import layout as L
from crushsim.output.checkpoints import read_meta, read_state, write_state
from crushsim.stages import saved, set_saved
from crushsim.state import Contacts, Disks, Walls

LATEST = "latest.h5"


class ResumeError(InputError):
    """A run cannot be resumed (no checkpoint, another scenario or sample, other code)."""


def folder_of(run_file: Path) -> Path:
    return run_file.with_name(f"{run_file.stem}.checkpoints")


def remove_folder(folder: Path) -> None:
    """Delete the checkpoint files in ``folder``, and the folder once empty; anything else in
    it (a user's folder of that name) is left as it is."""
    if not folder.is_dir():
        return
    for path in folder.iterdir():
        if path.name in (LATEST, LATEST + ".partial") and path.is_file():
            path.unlink()
    try:
        folder.rmdir()
    except OSError:  # it holds files crushsim did not write
        pass


# --- where to resume --------------------------------------------------------------------------------

@dataclass(frozen=True)
class ResumePoint:
    """The last checkpoint of a run: taken at ``step`` in stage ``stage``."""

    path: Path
    step: int
    stage: int
    threads: int  # the thread count the run had when it wrote the checkpoint (-1: not kept)


def resume_point(folder: Path, scenario_toml: str, origin: str) -> ResumePoint | None:
    """The checkpoint in ``folder`` (None if there is none); refuses one written for another
    scenario or from another start (``origin``: the SHA-256 of the recorded sample the run
    starts from, "" for a scene built from the scenario)."""
    path = folder / LATEST
    if not path.is_file():
        return None
    meta = read_meta(path)
    if meta["scenario"] != scenario_toml:
        raise ResumeError(f"the checkpoints in {folder} were written for another scenario (the "
                          "scenario file changed since); run it again with --overwrite")
    if meta.get("origin") != origin:
        raise ResumeError(f"the checkpoints in {folder} were written for a run from another "
                          "sample (it was recorded again since); run it again with --overwrite")
    if "stage" not in meta:
        raise ResumeError(f"the checkpoint {path} was written by crushsim "
                          f"{meta.get('crushsim_version', '?')}, which replayed protocols; "
                          "run it again with --overwrite")
    return ResumePoint(path=path, step=int(meta["step"]), stage=int(meta["stage"]),
                       threads=int(meta.get("threads", -1)))


def resume_from(sim, point: ResumePoint, writer) -> None:
    """Set ``sim`` (with its stage list, ``sim.stages``) to the checkpoint ``point`` and cut
    the run file (``writer``) back to what it held then."""
    state, meta = read_state(point.path)
    restore(sim, state)
    try:
        set_saved(sim.stages, state["stages"])
    except ValueError as exc:
        raise ResumeError(f"{point.path}: {exc}; run it again with --overwrite") from None
    writer.truncate(meta["counts"])


# --- while the run goes ------------------------------------------------------------------------------

class Checkpoints:
    """``Simulation.checkpoints``: writes a run's checkpoint every ``interval`` steps into
    ``folder``; ``writer`` is the run file's ``RunWriter``."""

    def __init__(self, folder: Path, interval: int, writer, scenario_toml: str, origin: str,
                 start_step: int):
        self.folder = folder
        self.interval = interval
        self.writer = writer
        self.scenario_toml = scenario_toml
        self.origin = origin
        self.last_step = start_step
        folder.mkdir(parents=True, exist_ok=True)

    def due(self, sim) -> bool:
        return sim.step - self.last_step >= self.interval

    def save(self, sim) -> None:
        """The checkpoint now (between two chunks of the stage under way)."""
        meta = {"scenario": self.scenario_toml, "origin": self.origin,
                "crushsim_version": __version__, "step": sim.step, "stage": sim.stage_index,
                "target": sim.stage_target, "counts": self.writer.counts(),
                "threads": sim.threads.wanted}
        write_state(self.folder / LATEST, state_dict(sim), meta)
        self.last_step = sim.step

    def remove(self) -> None:
        """The run is over: its checkpoints are no longer needed."""
        remove_folder(self.folder)


# --- what a checkpoint holds -------------------------------------------------------------------
#: the scalar attributes of a Simulation that its state_dict carries (besides e0, driven_id and
#: step_limit, which may be None)
_SCALARS = ("step", "t", "kernel_seconds", "particle_steps", "dt_crit", "dt", "dt0", "dt_crit0",
            "d_breakage", "mass_removed", "mass_added", "n_broken", "d_edits", "turns",
            "stage", "sorted_at", "stage_index", "stage_target")


def state_dict(sim) -> dict:
    """Everything the future of the run depends on, as plain arrays and numbers: the disk,
    wall and contact arrays at their full capacity, the step loop's parameters and books,
    and the fields of the stages' state. The stages' functions are not in it: a resume
    rebuilds them from the scenario."""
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
        "stages": saved(sim.stages),
    }


def restore(sim, state: dict) -> None:
    """Set the simulation to a ``state_dict``: arrays are set on the existing disk, wall and
    contact objects; nothing is rebuilt, so the run goes on exactly as it would have."""
    for obj, values in ((sim.disks, state["disks"]), (sim.walls, state["walls"]),
                        (sim.contacts, state["contacts"])):
        for name, value in values.items():
            setattr(obj, name, value)
    for name, value in state["arrays"].items():
        if name == "iparams" and len(value) < L.N_IPARAMS:  # an older crushsim's checkpoint:
            value = np.concatenate([value, np.zeros(L.N_IPARAMS - len(value), np.int64)])  # off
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
    sim.derived.clear()  # figures of the state replaced
