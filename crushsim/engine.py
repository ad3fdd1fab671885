"""The chunk loop: run the compiled step loop in chunks sized by the next event.

A ``Simulation`` owns the state arrays and calls ``kernels.step.advance`` for as many steps as
remain before the next event (a history sample, a snapshot, a protocol check), then handles
the events in a fixed order: capacity growth, instability, history writer, snapshot writer,
protocol check. Python runs once per chunk, never per step.

What a run records of itself (the energy budget, history rows, snapshots) is ``crushsim.books``;
what a checkpoint holds, ``crushsim.checkpoints``; breakage, ``crushsim.breakage``.
"""

import time
from dataclasses import dataclass
from typing import Callable

import numba
import numpy as np

from crushsim import books
from crushsim.breakage import assign_strengths, break_overloaded
from crushsim.editing import Editing
from crushsim.errors import UnstableRun  # noqa: F401 (raised here; callers import it here)
from crushsim.kernels import layout as L
from crushsim.kernels.neighbours import relabel_pairs
from crushsim.kernels.step import advance, rebuild
from crushsim.parameters import PARALLEL_MIN_DISKS, kernel_params
from crushsim.scenario import Scenario
from crushsim.stages import Stage
from crushsim.state import (Contacts, Disks, Walls, grow_pairs, grow_wall_pairs, make_contacts,
                            permute_disks)
from crushsim.threads import ThreadChoice, Trial
from crushsim.stops import Interrupted, StepLimit, _stop_requests
from crushsim.timestep import critical_timestep


SORT_EVERY = 20_000  # steps between spatial sorts of the disk arrays (systems of that size)


@dataclass(frozen=True)
class Every:
    """A writer trigger: due at every multiple of ``interval`` steps."""

    interval: int

    def steps_to_next(self, step: int) -> int:
        return self.interval - step % self.interval

    def due(self, step: int) -> bool:
        return step % self.interval == 0


def _trial(iparams, work: int) -> Trial:
    """The windows of a kernel call's trial of the thread counts (kernels.step._trial_turn)."""
    def seconds(slot):
        return iparams[slot] * 1e-9 if iparams[slot] >= 0 else None

    return Trial(seconds(L.TRIAL_NS_ONE), seconds(L.TRIAL_NS_MANY), work,
                 seconds(L.TRIAL_NS_WATCH))


class Simulation(Editing):
    """One DEM system and its chunked time loop.

    ``observe(sim) -> dict`` adds protocol columns to each history row; ``writer`` (an
    ``output.hdf5.RunWriter`` or None) receives history rows and snapshots.
    """

    def __init__(self, sc: Scenario, disks: Disks, walls: Walls, writer=None,
                 observe: Callable[["Simulation"], dict] | None = None,
                 contacts: Contacts | None = None, step: int = 0, t: float = 0.0,
                 dt0: float | None = None, energy: np.ndarray | None = None,
                 e0: float | None = None, d_edits: float = 0.0, notes: dict | None = None,
                 dt_crit0: float | None = None):
        """A new system, or (``contacts``, ``step``, ``t``, ``dt0``, ``energy``, ``e0``,
        ``d_edits`` given) a saved one resumed, its energy budget carried on; ``notes`` are the
        figures its construction stages reported; ``dt_crit0`` the critical timestep of the
        initial unbroken assembly (the mass-scaling target)."""
        self.sc = sc
        self.disks = disks
        self.walls = walls
        self.contacts: Contacts = contacts or make_contacts(disks.capacity,
                                                            wall_pairs=4 * disks.capacity)
        self.writer = writer
        self.observe = observe
        self.step = step
        self.step_limit: int | None = None  # total steps after which run() raises StepLimit
        self.t = t
        self.kernel_seconds = 0.0  # the steps' own time: compiling is kept out of it
        self.compile_seconds = 0.0  # compiling (or loading from numba's cache) the kernels
        self._warm = False  # the kernel has been called once with this system's types
        self.particle_steps = 0  # sum over kernel calls of disks x steps
        self.last_row: dict[str, float] = {}  # the last history row (the progress line's state)
        self.energy = np.zeros(L.N_ENERGY)
        if energy is not None:  # a state saved with fewer integrals has none of the later ones
            self.energy[: len(energy)] = energy
        self.sample = np.zeros(L.N_SAMPLE)
        self.history_every = Every(sc.output.history_every)
        self.snapshot_every = Every(sc.output.snapshot_every)
        self.dt_crit = critical_timestep(disks, walls)
        self.dt = sc.numerics.dt if sc.numerics.dt is not None else sc.numerics.safety * self.dt_crit
        self.dt0 = dt0 or self.dt  # timestep of the initial assembly: converts m/step speeds
        self.dt_crit0 = dt_crit0 or self.dt_crit  # critical timestep of the initial assembly
        self.e0: float | None = e0  # set when the first step is taken (books.mechanical_energy)
        self.params = np.zeros(L.N_PARAMS)
        self.iparams = np.zeros(L.N_IPARAMS, np.int64)
        self.threads: ThreadChoice | None = None  # threads of each kernel call (set_threads)
        kernel_params(self)
        # breakage books: energy taken out (J), mass removed and added by scaling (kg)
        self.d_breakage = 0.0
        self.mass_removed = 0.0
        self.mass_added = 0.0
        self.n_broken = 0
        self.d_edits = d_edits  # energy taken out by construction steps, J
        self.notes: dict[str, float] = dict(notes or {})  # construction figures, into /run attrs
        self.last_events: dict[str, np.ndarray] | None = None  # the last breakage batch
        self.driven_id: int | None = None  # id of the driven disk (the wheel)
        self.turns = 0  # reversals of cyclic loading so far
        self.on_turn: Callable[["Simulation"], None] | None = None  # called after each reversal
        # progress: ``progress(sim)`` after every chunk; protocols name the stage under way and,
        # where its end is known, how far along it is (``fraction(sim)`` in [0, 1])
        self.progress: Callable[["Simulation"], None] | None = None
        self.stage = ""
        self.fraction: Callable[["Simulation"], float] | None = None
        # the strength law construction stages compare forces with: the scenario's, or (set by
        # the caller) the crushable twin's while its shared sample is made with breakage off
        self.strength_model = sc.breakage
        if sc.breakage is not None:  # keyed by seed and id: a resumed state gets the same
            assign_strengths(self, 0, disks.n)
        self.rebuild()
        self.sorted_at = self.step
        if disks.n >= PARALLEL_MIN_DISKS:
            self.sort_spatially()
        # checkpoints (crushsim.checkpoints.Checkpoints or None), written from the step loop
        self.checkpoints = None
        self.stages: list[Stage] = []  # the protocol run_stages runs, and where it is in it
        self.stage_index = -1
        self.stage_target = 0  # the step the stage under way runs to at most
        # figures computed from the state that stage checks read often (the break forces of
        # protocols.construct), with the key they were computed for; cleared on a restore
        self.derived: dict[str, tuple] = {}

    # --- set-up -------------------------------------------------------------------------------
    def update_timestep(self) -> None:
        """Recompute dt_crit (after breakage made smaller disks) and, unless fixed, dt."""
        self.dt_crit = critical_timestep(self.disks, self.walls)
        if self.sc.numerics.dt is None:
            self.dt = self.sc.numerics.safety * self.dt_crit
        self.params[L.DT] = self.dt

    def rebuild(self) -> None:
        """Rebuild the neighbour lists now (after a wall or disk was placed by hand)."""
        while True:
            code, needed = rebuild(self.disks.n, *self._bundles(), self.params, self.iparams)
            if code == L.DONE:
                self.iparams[L.REBUILDS] += 1
                return
            self._grow(code, needed)

    def sort_spatially(self) -> None:
        """Renumber the disks row by row of a grid of cells 4 mean radii wide, so that
        neighbours sit near each other in memory (the contact pass reads both disks of a pair).
        Deterministic: it depends on the positions alone."""
        d = self.disks
        n = d.n
        cell = 4.0 * float(d.radius[:n].mean())
        x, y = d.pos[:n, 0], d.pos[:n, 1]
        cx = np.floor((x - x.min()) / cell).astype(np.int64)
        cy = np.floor((y - y.min()) / cell).astype(np.int64)
        order = np.lexsort((x, cx, cy))
        permute_disks(d, self.contacts, order, relabel_pairs)
        self.rebuild()
        self.sorted_at = self.step

    @property
    def rebuild_count(self) -> int:
        """Neighbour-list builds so far, in the kernel or asked for."""
        return int(self.iparams[L.REBUILDS])

    def _grow(self, code: int, needed: int) -> None:
        if code == L.GROW_PAIRS:
            grow_pairs(self.contacts, needed)
        else:
            grow_wall_pairs(self.contacts, needed)

    def _bundles(self) -> tuple[L.DiskArrays, L.WallArrays, L.PairArrays]:
        """The state arrays as the kernels take them (made afresh: arrays grow)."""
        return (self.disks.kernel_arrays(), self.walls.kernel_arrays(),
                self.contacts.kernel_arrays())

    # --- the loop -------------------------------------------------------------------------------
    def _advance(self, n_steps: int) -> None:
        d = self.disks
        if self.e0 is None:
            self.e0 = books.mechanical_energy(self)
        remaining = n_steps
        while remaining > 0:
            if self.driven_id is not None:  # its row changes as disks are sorted or break
                self.iparams[L.DRIVEN] = int(np.flatnonzero(d.ids[: d.n] == self.driven_id)[0])
            choice = self.threads
            # the parallel passes on ``wanted`` threads; on one, the blocked passes run instead
            numba.set_num_threads(choice.wanted)
            self.iparams[L.THREADED] = int(choice.current > 1)
            trial = choice.trial_steps(d.n, remaining)
            self.iparams[L.TRIAL_STEPS] = trial
            self.iparams[L.CLOCK] = time.CLOCK_MONOTONIC
            self.iparams[L.STEP0] = self.step
            if not self._warm:  # a call of no steps compiles (or loads) it, timed apart
                t0 = time.perf_counter()
                advance(0, d.n, *self._bundles(), self.params, self.iparams, self.energy,
                        self.sample)
                self.compile_seconds += time.perf_counter() - t0
                self._warm = True
            t0 = time.perf_counter()
            done, code, info = advance(remaining, d.n, *self._bundles(), self.params,
                                       self.iparams, self.energy, self.sample)
            seconds = time.perf_counter() - t0
            self.kernel_seconds += seconds
            choice.measured(seconds, done * d.n, choice.wanted if self.iparams[L.THREADED] else 1,
                            _trial(self.iparams, trial * d.n) if trial else None)
            self.particle_steps += done * d.n
            self.step += done
            self.t += done * self.dt
            remaining -= done
            if code in (L.GROW_PAIRS, L.GROW_WALL_PAIRS):
                self._grow(code, info)
                self.rebuild()
            elif code == L.BREAK:
                break_overloaded(self)
                if d.n >= PARALLEL_MIN_DISKS:  # fragments were appended far from their place
                    self.sort_spatially()
            elif code == L.TURN:
                self.turns += 1
                if self.on_turn is not None:
                    self.on_turn(self)
            elif code != L.DONE:
                raise UnstableRun(books.instability_message(self, code, info))
            if d.n >= PARALLEL_MIN_DISKS and self.step - self.sorted_at >= SORT_EVERY:
                self.sort_spatially()

    def run_stages(self, stages: list[Stage], first: int = 0, target: int | None = None) -> None:
        """Run ``stages`` (crushsim.stages) in turn from stage ``first``; with ``target`` (a
        resume) the first is already under way, to run to step ``target``: its ``begin`` is
        not called again."""
        self.stages = stages
        for k in range(first, len(stages)):
            s = stages[k]
            self.stage_index = k
            self.observe, self.on_turn, self.fraction = s.observe, s.on_turn, s.fraction
            if target is None or k != first:
                steps = s.begin(self)
                self.stage_target = self.step + steps
            else:
                self.stage_target = target
            self.stage = s.name
            finished = self._run_to(self.stage_target, s.until, s.check_every)
            if s.end is not None:
                s.end(self, finished)

    def run(self, max_steps: int, until: Callable[["Simulation"], bool] | None = None,
            check_every: int | None = None) -> bool:
        """Advance up to ``max_steps`` steps; stop early, returning True, once ``until(sim)``
        holds at a check (every ``check_every`` steps, default the history interval)."""
        return self._run_to(self.step + max_steps, until, check_every)

    def _run_to(self, target: int, until, check_every: int | None) -> bool:
        check = Every(check_every or self.history_every.interval)
        cp = self.checkpoints
        while self.step < target:
            if cp is not None and cp.due(self):
                cp.save(self)
            if _stop_requests:
                if cp is not None:  # so that --resume goes on from exactly here
                    cp.save(self)
                raise Interrupted(_stop_requests[-1])
            if self.step_limit is not None and self.step >= self.step_limit:
                raise StepLimit(f"step limit {self.step_limit} reached")
            n = min(target - self.step, self._steps_to_limit(),
                    self.history_every.steps_to_next(self.step),
                    self.snapshot_every.steps_to_next(self.step), check.steps_to_next(self.step))
            self._advance(n)
            if self.progress is not None:
                self.progress(self)
            if self.history_every.due(self.step):
                self.record()
            if self.snapshot_every.due(self.step):
                self.snapshot()
            if until is not None and check.due(self.step) and until(self):
                return True
        return False

    def _steps_to_limit(self) -> int:
        return self.step_limit - self.step if self.step_limit is not None else 1 << 62

    # --- what the run records of itself (crushsim.books) -----------------------------------------
    def budget(self) -> dict[str, float]:
        return books.budget(self)

    def unbalanced_ratio(self) -> float:
        return books.unbalanced_ratio(self)

    def coordination(self) -> float:
        return books.coordination(self)

    def record(self, check: bool = True) -> None:
        """Write a history row; stop the run if the energy budget no longer closes."""
        row = books.history_row(self)
        self.last_row = row
        if self.writer is not None:
            self.writer.append_history(row, stage_name=self.stage)
        limit = self.sc.numerics.max_energy_error
        if check and abs(row["energy_error"]) > limit:
            raise UnstableRun(
                f"unstable run: the energy budget closure error is {row['energy_error']:.3g}, beyond "
                f"[numerics] max_energy_error = {limit:g} (step {self.step}, dt = {self.dt:.4g} s); "
                "lower [numerics] safety or dt, or slow the loading")

    def snapshot(self) -> None:
        if self.writer is not None:
            self.writer.write_snapshot(self.step, self.t, books.snapshot_arrays(self))
