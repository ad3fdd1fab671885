"""Run one scenario from start to finish: output file, protocol, timing, plots; and twins.

The HDF5 file is flushed as it goes; whatever stops the run (its end, the step limit, an
instability, a stop request) the file is closed with ``/run`` attrs saying how it ended.

A stop request is ``crushsim.stops.request_stop``: the run stops at its next chunk boundary
and raises RunInterrupted. This module installs no signal handler, so a library caller (a test
process, a Dask worker) keeps its own; the command line turns SIGINT and SIGTERM into stop
requests (``crushsim.cli.stop_on_signals``). A request is used up by the run it stops.

Twins: the crushable run and its unbreakable twin start from one recorded
sample, the state after the protocol's ``prepare`` stages, settled with breakage off and saved
to ``<name>_sample.h5``; each twin's ``/run`` attrs name the sample file and its SHA-256.

A plain run (no ``sample``) prepares its sample the same way, in memory: the ``prepare``
stages with breakage off (the construction stages comparing forces with the scenario's
strength law), recorded into the run file as stage rows; then, from that state handed over as a
recorded sample would hand it (``prepared_start``), a new simulation with the scenario's
breakage runs the ``load`` stages. Its loading is the crushable twin's bit for bit: the rows,
snapshots and events from the sample's step on, and the ``/run`` attrs but the timings, the
step counts (a plain run counts its preparation too) and the twin's sample attrs.
"""

import dataclasses
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from crushsim import books
from crushsim.engine import Simulation, UnstableRun
from crushsim.stops import Interrupted, StepLimit, clear_stop_requests
from crushsim.checkpoints import (Checkpoints, ResumeError, folder_of, remove_folder, resume_from,
                                  resume_point)
from crushsim.output.hdf5 import RunWriter, free_bytes, in_progress, is_disk_full, read_attrs
from crushsim.output.plots import plot_run
from crushsim.output.states import file_digest, load_state, save_state
from crushsim.output.xdmf import write_xdmf
from crushsim.study import registry
from crushsim.errors import DiskFull, InputError, RunInterrupted  # noqa: F401 (callers use it)
from crushsim.guards import SampleRefused, check_memory, check_output, check_sample
from crushsim.scenario import Scenario, ScenarioError, dump
from crushsim.stages import Stage
from crushsim.state import Walls, contacts_from_arrays, disks_from_arrays, walls_from_arrays


@dataclass(frozen=True)
class RunSummary:
    path: Path
    status: str
    steps: int
    n_disks: int
    particle_steps: int
    n_broken: int
    wall_seconds: float
    kernel_seconds: float
    energy_error: float
    figures: tuple[Path, ...]
    notes: tuple[str, ...] = ()  # what the user should know about the run (a resume's threads)

    @property
    def particle_steps_per_second(self) -> float:
        return self.particle_steps / self.kernel_seconds if self.kernel_seconds > 0 else 0.0


def run_scenario(sc: Scenario, path: Path, overwrite: bool = False, plots: bool = True,
                 max_steps: int | None = None, sample: Path | None = None,
                 attrs: dict | None = None, progress=None, resume: bool = False,
                 checkpoints: bool = True) -> RunSummary:
    """Run ``sc`` writing ``path``, from scratch or from a recorded ``sample``; ``max_steps``
    caps the total steps (smoke runs); ``progress(sim)`` is called after every chunk. With
    ``checkpoints``, checkpoints every ``[output] checkpoint_every`` steps, which ``resume``
    goes on from (see crushsim.checkpoints): a finished run is left as it is, one not begun is
    begun. Raises UnstableRun or RunInterrupted (Ctrl-C, SIGTERM) after closing the file."""
    protocol = registry()[sc.run.protocol]
    start = time.perf_counter()
    folder = folder_of(path)
    point = None
    check_output(path, overwrite=overwrite, resume=resume, protocol=sc.run.protocol,
                 plots=plots, sample=sample)
    check_memory(sc)
    if sample is not None:
        check_sample(sc, sample)
    origin = file_digest(sample) if sample is not None else ""
    if resume and (path.exists() or in_progress(path).exists()):
        # an interrupted run is gone on with, even where an older whole one is in place
        done = None if in_progress(path).exists() else finished_run(path)
        if done is not None:
            if read_attrs(path, "scenario")["toml"] != dump(sc):
                raise ResumeError(f"{path} is a finished run of another scenario (the scenario "
                                  "changed since); run it again with --overwrite")
            return done
        point = resume_point(folder, dump(sc), origin)
        if point is None:
            raise ResumeError(_no_checkpoint(path, sc))
    # built before the file is opened: a scene that cannot run leaves no file
    if sample is None:  # prepared as the twins' sample is, then loaded as they are
        prep = preparation(sc)
        stages, n_prep = prep + protocol.load(sc), len(prep)
        if point is None or point.stage < n_prep:
            sim = preparing(sc)
        else:  # resumed in the loading: every array is set back from the checkpoint
            sim = Simulation(sc, *protocol.build(sc))
        start_state = {}
    else:
        attrs = {**twin_attrs(sc, sample, path), **(attrs or {})}
        disks, walls, contacts, saved = read_sample(sample)
        start_state = sample_state(contacts, saved)
        stages, n_prep = protocol.load(sc), 0
        sim = Simulation(sc, disks, walls, **start_state)
    check_timestep(sim)
    if point is not None:
        writer = RunWriter.reopen(path)
    else:
        writer = RunWriter(path, dump(sc), {"name": sc.run.name, "protocol": sc.run.protocol,
                                            "seed": sc.run.seed}, overwrite=overwrite or resume)
        remove_folder(folder)  # the checkpoints of a run this one replaces
    sim.writer = writer
    # "failed" until the run ends one of the known ways: a run killed by an unexpected error
    # must not read as completed (a sweep or an ensemble would skip it, analyze would use it)
    status, failure, unexpected, cp = "failed", None, None, None
    ended, energy_error = False, float("nan")  # ended: the run is over (its checkpoints too)
    first_step = start_state.get("step", 0)
    try:
        sim.progress = progress
        sim.step_limit = None if max_steps is None else first_step + max_steps
        if checkpoints and sc.output.checkpoint_every > 0:
            cp = Checkpoints(folder, sc.output.checkpoint_every, writer, dump(sc), origin,
                             sim.step)
            sim.checkpoints = cp
        first, target = 0, None
        if point is not None:
            sim.stages = stages[:n_prep] if point.stage < n_prep else stages
            resume_from(sim, point, writer)
            if max_steps is not None:  # this call's steps, not the checkpoint's limit
                sim.step_limit = sim.step + max_steps
            if cp is not None:
                cp.last_step = sim.step
            first, target = point.stage, sim.stage_target
        if first < n_prep:  # a plain run's preparation, breakage off
            sim.run_stages(stages[:n_prep], first=first, target=target)
            sim = loading(sc, sim)
            first, target = n_prep, None
        sim.run_stages(stages, first=first, target=target)
        status, ended = "completed", True
    except ResumeError:
        sim = None  # refused before it went on: the file is left as it was
        raise
    except StepLimit:
        status, ended = "step limit reached", True
    except UnstableRun as exc:
        status, failure, ended = "unstable", exc, True
    except (Interrupted, KeyboardInterrupt) as exc:
        clear_stop_requests()  # served: the next run starts afresh
        status = "interrupted"
        where = f"at step {sim.step}, t = {sim.t:.6g} s"
        then = "; run it again with --resume to go on from there" if cp is not None else ""
        failure = RunInterrupted(f"interrupted by {exc or 'SIGINT'} {where}; "
                                 f"{writer.file_path} holds the run up to there{then}")
    except Exception as exc:  # recorded as failed in the file, then raised as it was
        if not (isinstance(exc, DiskFull) or is_disk_full(exc)):
            unexpected = exc
            raise
        status = "failed"  # the device filled up: a failure of its own, resumable
        then = ("; once there is room, run it again with --resume to go on from its last "
                "checkpoint" if cp is not None else "")
        failure = DiskFull(f"{exc if isinstance(exc, DiskFull) else _no_room(path, exc)}; "
                           f"{writer.file_path} holds the run up to there{then}")
    finally:
        full = writer.full or isinstance(failure, DiskFull)
        if sim is not None:
            if not full and sim.step > first_step and not sim.history_every.due(sim.step):
                sim.record(check=False)
            if not full and not sim.snapshot_every.due(sim.step):
                sim.snapshot()
            energy_error = sim.budget()["energy_error"]
            _closing(full, lambda: writer.set_attrs(
                "run", status=status, steps=sim.step - first_step, n_disks=sim.disks.n,
                n_broken=sim.n_broken, mass_removed=sim.mass_removed, mass_added=sim.mass_added,
                mass_conserved=bool(sc.breakage and sc.breakage.conserve_mass),
                wall_seconds=time.perf_counter() - start, kernel_seconds=sim.kernel_seconds,
                compile_seconds=sim.compile_seconds, particle_steps=sim.particle_steps,
                threads=sim.threads.wanted,
                thread_switches=sim.threads.switches, dt0=sim.dt0, dt=sim.dt,
                dt_crit=sim.dt_crit, energy_error=energy_error,
                message=(str(failure) if failure else
                         f"{type(unexpected).__name__}: {unexpected}" if unexpected else ""),
                resumed_at_step=point.step if point is not None else -1,
                threads_at_checkpoint=point.threads if point is not None else -1,
                **sim.notes, **(attrs or {})))
        # over (completed, step limit, unstable, a crash): the file goes into place; one that
        # can go on (interrupted, a full device) or was refused stays under its partial name
        whole = sim is not None and status != "interrupted" and not full
        _closing(full, lambda: writer.close(final=whole))
        if cp is not None and ended:
            cp.remove()
        if whole:
            _closing(full, lambda: write_xdmf(path))  # lets ParaView open the snapshots
    plotted = plots and status not in ("interrupted", "failed")
    figures = tuple(plot_run(path, path.parent)) if plotted else ()
    if failure is not None:
        failure.run_file = path  # which run (a twin's) holds the run up to the failure
        raise failure
    return RunSummary(path=path, status=status, steps=sim.step - first_step, n_disks=sim.disks.n,
                      particle_steps=sim.particle_steps, n_broken=sim.n_broken,
                      wall_seconds=time.perf_counter() - start,
                      kernel_seconds=sim.kernel_seconds, energy_error=energy_error,
                      figures=figures, notes=_resume_notes(point, sim.threads.wanted))


def _resume_notes(point, threads: int) -> tuple[str, ...]:
    """A resume on another thread count than the run had says so (the results do not change:
    the parallel passes sum in fixed blocks, the same on any count)."""
    if point is None or point.threads in (-1, threads):
        return ()
    return (f"note: resumed on {threads} thread(s), the run began on {point.threads}: the "
            "results are the same bit for bit on any thread count",)


#: below this timestep (s) a run could not move: it would take 1e12 steps a simulated second
MIN_DT = 1e-12


def check_timestep(sim) -> None:
    """Refuse (InputError) a scene whose timestep is not a usable number (too stiff, too light:
    the series stiffness overflows, or a disk has no mass), naming the keys that set it."""
    if math.isfinite(sim.dt) and sim.dt >= MIN_DT:
        return
    d, w = sim.sc.disks, sim.sc.walls
    raise InputError(f"the timestep would be {sim.dt:.3g} s (the critical timestep of the sample "
                     f"is {sim.dt_crit:.3g} s), below {MIN_DT:g} s: the run could not move. It "
                     f"comes from [disks] kn = {d.kn:g}, ks = {d.ks:g}, density = {d.density:g}, "
                     f"radius = {d.radius:g} and [walls] kn = {w.kn:g}; lower the stiffnesses "
                     "or raise the disks' mass")


def _closing(full: bool, close) -> None:
    """``close()``; on a full device, a write that still fails is let go: the run file holds
    what it held, and the DiskFull says so."""
    try:
        close()
    except (OSError, RuntimeError) as exc:
        if not (full and is_disk_full(exc)):
            raise


def _no_room(path: Path, exc: BaseException) -> str:
    return (f"the device of {path} is full ({free_bytes(path) / 1e6:.3g} MB free; "
            f"{type(exc).__name__}: {str(exc).splitlines()[0][:200]}); free some space or pick "
            "another --output")


def read_sample(sample: Path):
    """``load_state`` of a recorded sample; a file it cannot read is the sample's fault."""
    try:
        return load_state(sample)
    except (OSError, KeyError, ValueError, TypeError) as exc:
        raise SampleRefused(f"--sample {sample}: cannot read the recorded state ({exc}); record "
                            "it again with `crushsim sample <scenario>`") from None


def sample_state(contacts, saved: dict) -> dict:
    """What ``Simulation`` takes besides the disks and walls to go on from a recorded sample
    (``read_sample``'s contacts and saved figures)."""
    return dict(contacts=contacts, step=int(saved["step"]), t=float(saved["t"]),
                dt0=float(saved["dt0"]), energy=saved["energy"], e0=float(saved["e0"]),
                d_edits=float(saved["d_edits"]), notes=saved["notes"],
                dt_crit0=saved["dt_crit0"])


def _no_checkpoint(path: Path, sc: Scenario) -> str:
    """Why a run file that is not finished cannot be resumed, and what to do."""
    try:
        run = read_attrs(path, "run")
    except (KeyError, OSError):
        run = {}
    if run.get("status") == "failed":
        return (f"{path} is a run that failed ({run.get('message', '')}) before its first "
                "checkpoint; fix the cause and run it again with --overwrite")
    return (f"{path} has no checkpoint to resume from (it stopped before the first, which "
            f"comes after [output] checkpoint_every = {sc.output.checkpoint_every} steps); "
            "run it again with --overwrite")


FINAL = ("completed", "step limit reached", "unstable")  # /run status of a run that is over


def finished_run(path: Path) -> RunSummary | None:
    """The summary of the run in ``path`` if it is over (None if it stopped midway)."""
    try:
        run = read_attrs(path, "run")
    except (KeyError, OSError):
        return None
    if run.get("status") not in FINAL:
        return None
    return RunSummary(path=path, status=run["status"], steps=int(run["steps"]),
                      n_disks=int(run["n_disks"]), particle_steps=int(run["particle_steps"]),
                      n_broken=int(run["n_broken"]), wall_seconds=float(run["wall_seconds"]),
                      kernel_seconds=float(run["kernel_seconds"]),
                      energy_error=float(run["energy_error"]), figures=())


def preparing(sc: Scenario) -> Simulation:
    """The scene of ``sc`` built with breakage off, as a recorded sample is made: its
    construction stages compare forces with the scenario's strength law all the same."""
    unbroken = dataclasses.replace(sc, breakage=None)
    sim = Simulation(unbroken, *registry()[sc.run.protocol].build(unbroken))
    sim.strength_model = sc.breakage
    return sim


def preparation(sc: Scenario) -> list[Stage]:
    """The protocol's ``prepare`` stages of ``sc`` with breakage off, as a sample is recorded.
    In a crushable plain run their history rows carry the breakage columns too (no disk
    breaks yet), so that one ``/history`` holds the preparation and the loading."""
    stages = registry()[sc.run.protocol].prepare(dataclasses.replace(sc, breakage=None))
    if sc.breakage is None:
        return stages
    return [dataclasses.replace(s, observe=_with_breakage_columns(s.observe)) for s in stages]


def _with_breakage_columns(observe):
    """``observe`` and the columns ``books.history_row`` adds when breakage is on."""
    def columns(sim) -> dict[str, float]:
        row = dict(observe(sim)) if observe is not None else {}
        row.update(books.breakage_columns(sim))
        return row
    return columns


def prepared_start(sim: Simulation) -> tuple:
    """(disks, walls, start) of the prepared ``sim`` as ``save_state`` then ``read_sample``
    hand them to the twins, without the file: the disk arrays cut to the disks there are (the
    capacity made again), the walls, the contact lists (their row pointers cut to the disks)
    and the books; ``Simulation(sc, disks, walls, **start)`` is the twins' start."""
    d, n = sim.disks, sim.disks.n
    disks = disks_from_arrays(n, {k: a[:n].copy() for k, a in d.arrays().items()})
    walls = walls_from_arrays({f.name: np.array(getattr(sim.walls, f.name))
                               for f in dataclasses.fields(Walls) if f.name != "body_names"},
                              [str(b) for b in sim.walls.body_names])
    named = sim.contacts.named_arrays()
    contacts = contacts_from_arrays(
        {k: np.array(a[: n + 1] if k == "rowptr" else a) for k, a in named.items()},
        disks.capacity)
    start = dict(contacts=contacts, step=int(sim.step), t=float(sim.t), dt0=float(sim.dt0),
                 energy=sim.energy.copy(), e0=float(sim.e0), d_edits=float(sim.d_edits),
                 notes=dict(sim.notes), dt_crit0=sim.dt_crit0)
    return disks, walls, start


def loading(sc: Scenario, prepared: Simulation) -> Simulation:
    """The simulation that loads ``sc`` from the ``prepared`` one (a plain run), started as
    a twin starts from its recorded sample; it takes over the run file, the progress, the
    step limit, the checkpoints and the step and kernel-time counts."""
    disks, walls, start = prepared_start(prepared)
    sim = Simulation(sc, disks, walls, **start)
    check_timestep(sim)
    for name in ("writer", "progress", "step_limit", "checkpoints", "kernel_seconds",
                 "compile_seconds", "particle_steps"):
        setattr(sim, name, getattr(prepared, name))
    return sim


def record_sample(sc: Scenario, path: Path, progress=None) -> Path:
    """Build and ``prepare`` the scenario with breakage off; save the state to ``path``."""
    protocol = registry()[sc.run.protocol]
    check_memory(sc)
    unbroken = dataclasses.replace(sc, breakage=None)
    sim = preparing(sc)
    check_timestep(sim)
    sim.progress = progress
    try:
        sim.run_stages(protocol.prepare(unbroken))
    except (Interrupted, KeyboardInterrupt) as exc:
        clear_stop_requests()
        raise RunInterrupted(f"interrupted by {exc or 'SIGINT'} while recording the sample "
                             f"{path} (step {sim.step}); nothing was saved") from None
    save_state(path, sim.disks, sim.walls, sim.contacts, step=sim.step, t=sim.t, dt0=sim.dt0,
               scenario_toml=dump(sc), energy=sim.energy, e0=sim.e0, d_edits=sim.d_edits,
               notes=sim.notes, dt_crit0=sim.dt_crit0)
    return path


def twin_attrs(sc: Scenario, sample: Path, run_file: Path | None = None) -> dict:
    """What a run from a recorded sample says of it in ``/run`` attrs: the sample file
    (relative to the folder of ``run_file``, so that a folder moved whole still finds it:
    ``crushsim.open_run(...).sample_path``), its SHA-256 (by which ``analyze`` pairs twins)
    and which twin it is."""
    where = (str(sample) if run_file is None else
             os.path.relpath(Path(sample).resolve(), Path(run_file).resolve().parent))
    return {"sample": where, "sample_sha256": file_digest(sample),
            "twin": "crushable" if sc.breakage is not None else "unbreakable"}


def run_twins(sc: Scenario, path: Path, overwrite: bool = False, plots: bool = True,
              max_steps: int | None = None, progress=None,
              resume: bool = False, sample: Path | None = None) -> list[RunSummary]:
    """The crushable run (``path``) and its unbreakable twin (``<stem>_unbreakable.h5``) from
    one recorded sample: ``sample`` if given, else one recorded into ``<stem>_sample.h5``;
    ``resume`` keeps a recorded sample and resumes (or leaves, if finished) each twin."""
    if sc.breakage is None:
        raise ScenarioError("--twins needs a [breakage] table: the scenario is unbreakable "
                            "already; add [breakage] or run without --twins")
    twin = path.with_name(f"{path.stem}_unbreakable{path.suffix}")
    unbroken = dataclasses.replace(sc, breakage=None)
    for target in (path, twin):
        check_output(target, overwrite=overwrite, resume=resume, protocol=sc.run.protocol,
                     plots=plots, sample=sample)
    if sample is not None:
        check_sample(sc, sample)
    else:
        sample = path.with_name(f"{path.stem}_sample{path.suffix}")
        if sample.exists() and not (overwrite or resume):
            raise FileExistsError(f"{sample} already exists; pass --overwrite to replace it or "
                                  "--resume to go on with it (a recorded sample is kept)")
        if not (resume and sample.is_file()):
            record_sample(sc, sample, progress)
    return [run_scenario(scenario, target, overwrite=overwrite, plots=plots, max_steps=max_steps,
                         sample=sample, progress=progress, resume=resume)
            for scenario, target in ((sc, path), (unbroken, twin))]
