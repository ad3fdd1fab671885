"""The chunk loop: run the compiled step loop in chunks sized by the next event.

A ``Simulation`` owns the state arrays and calls ``kernels.step.advance`` for as many steps as
remain before the next event (a history sample, a snapshot, a protocol check), then handles
the events in a fixed order: capacity growth, instability, history writer, snapshot writer,
protocol check. Python runs once per chunk, never per step.

Energy budget (J), sampled with every history row at the last step of the chunk:

    E_kin + E_strain + D_friction + D_damping + D_viscous + D_bonds + D_breakage + D_edits
        + D_rolling - W_boundary - W_gravity = E_0

E_0 is the kinetic plus strain energy at the start (E_strain: normal, shear and rolling
springs); D_rolling what rolling slip dissipated (under [contact] rolling = "spring"); D_bonds the spring energy released by
contact bonds as they broke; D_breakage the kinetic and strain energy that breakage took out
(the removed mass, the parent's contacts); D_edits what construction steps took out (deleting
disks or a wall, lifting the wheel out). W_boundary includes the work of the force and the
speed constraint on a driven disk. The closure error reported is the
left-hand side minus E_0, divided by E_0 + |W_boundary| + |W_gravity| (the energy that entered
the system); it measures the time-integration error of the run.
"""

import time
from dataclasses import dataclass, fields
from typing import Callable

import numba
import numpy as np

from crushsim.breakage import break_batch, strengths
from crushsim.editing import Editing
from crushsim.errors import RunFailure
from crushsim.kernels import layout as L
from crushsim.kernels.contacts import series_of
from crushsim.kernels.energy import strain_energy
from crushsim.kernels.neighbours import relabel_pairs
from crushsim.kernels.step import advance, rebuild
from crushsim.scenario import Scenario
from crushsim.state import (Contacts, Disks, Walls, grow_pairs, grow_wall_pairs, make_contacts,
                            permute_disks, widen_history)


PARALLEL_MIN_DISKS = 2000  # measured on the B1 bed: 1 thread wins below ~1800 disks (README)
SORT_EVERY = 20_000  # steps between spatial sorts of the disk arrays (systems of that size)
MAX_BREAK_OVERLAP = 1.0 / 6.0  # of the radius: a breaking disk's fragments must fit (_break)


#: the scalar attributes of a Simulation that its state_dict carries (besides e0, driven_id and
#: step_limit, which may be None)
_SCALARS = ("step", "t", "kernel_seconds", "particle_steps", "dt_crit", "dt", "dt0", "dt_crit0",
            "d_breakage", "mass_removed", "mass_added", "n_broken", "d_edits", "turns",
            "records_bonds", "stage", "sorted_at", "calls")


class UnstableRun(RunFailure):
    """The run went numerically unstable; the message says how and what to change."""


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


@dataclass
class Tally:
    """A number a protocol's check carries from one check to the next (a streak, a peak);
    register it with ``Simulation.keep`` so that checkpoints carry it too."""

    value: float = 0.0


@dataclass(frozen=True)
class Every:
    """A writer trigger: due at every multiple of ``interval`` steps."""

    interval: int

    def steps_to_next(self, step: int) -> int:
        return self.interval - step % self.interval

    def due(self, step: int) -> bool:
        return step % self.interval == 0


def effective_stiffness(disks: Disks, walls: Walls) -> tuple[np.ndarray, np.ndarray]:
    """Each disk's normal and shear stiffness in series with the stiffest body it can touch
    (any disk or wall), N/m: two arrays (n,)."""
    n = disks.n
    kn_max = max(disks.kn[:n].max(), walls.kn.max(initial=0.0))
    ks_max = max(disks.ks[:n].max(), walls.ks.max(initial=0.0))
    return series_of(disks.kn[:n], kn_max), series_of(disks.ks[:n], ks_max)


def critical_timestep(disks: Disks, walls: Walls) -> float:
    """min over disks of sqrt(m / k_n) (translation) and sqrt(I / (k_s r^2)) (rotation), s,
    with the stiffnesses of ``effective_stiffness``."""
    n = disks.n
    kn, ks = effective_stiffness(disks, walls)
    dt = np.sqrt(disks.mass[:n] / kn).min()
    rot = ks > 0
    if rot.any():
        r = disks.radius[:n][rot]
        dt = min(dt, np.sqrt(disks.inertia[:n][rot] / (ks[rot] * r * r)).min())
    return float(dt)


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
        self.kernel_seconds = 0.0
        self.particle_steps = 0  # sum over kernel calls of disks x steps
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
        self.e0: float | None = e0  # set when the first step is taken: see mechanical_energy()
        self.params = np.zeros(L.N_PARAMS)
        self.iparams = np.zeros(L.N_IPARAMS, np.int64)
        self._set_params()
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
        self.records_bonds = False  # history has bond columns (set by a protocol that bonds)
        self.stage = ""
        self.fraction: Callable[["Simulation"], float] | None = None
        # the strength law construction stages compare forces with: the scenario's, or (set by
        # the caller) the crushable twin's while its shared sample is made with breakage off
        self.strength_model = sc.breakage
        if sc.breakage is not None:  # keyed by seed and id: a resumed state gets the same
            self._assign_strengths(0, disks.n)
        self.rebuild()
        self.sorted_at = self.step
        if disks.n >= PARALLEL_MIN_DISKS:
            self.sort_spatially()
        # checkpoints (crushsim.checkpoints.Checkpoints or None): written from run(), and on a
        # resume they replay the protocol's calls of run() up to the one that was under way
        self.checkpoints = None
        self.calls = 0  # calls of run() so far: how a replay finds its place
        self.kept: dict[str, object] = {}  # protocol state that changes inside run(): keep()

    # --- set-up -------------------------------------------------------------------------------
    def _assign_strengths(self, lo: int, hi: int) -> None:
        """Tensile strengths of disks lo..hi-1 from [breakage]; inf where not crushable."""
        d = self.disks
        s = strengths(self.sc.breakage, self.sc.run.seed, d.radius[lo:hi], d.ids[lo:hi])
        d.strength[lo:hi] = np.where(d.crushable[lo:hi] == 1, s, np.inf)

    def _set_params(self) -> None:
        sc, p = self.sc, self.params
        p[L.DT] = self.dt
        p[L.GY] = -sc.gravity.g if sc.gravity is not None else 0.0
        p[L.ALPHA] = sc.damping.alpha if sc.damping is not None else 0.0
        p[L.BETA_N] = sc.viscous.beta_n if sc.viscous is not None else 0.0
        self._set_models()
        p[L.SKIN] = sc.numerics.skin_over_radius * float(self.disks.radius[: self.disks.n].mean())
        p[L.MAX_OVERLAP] = sc.numerics.max_overlap_over_radius
        p[L.PERIOD] = sc.box.width if sc.periodic is not None else 0.0
        b, ip = sc.breakage, self.iparams
        if b is not None:
            p[L.MIN_BREAK_RADIUS] = b.min_radius_over_radius * sc.disks.radius
            ip[L.BREAK_ON] = 1
            ip[L.MAX_COORD] = b.max_coordination
            ip[L.COUNT_WALLS] = int(b.count_walls)
            ip[L.CHECK_EVERY] = b.check_every
            ip[L.FRAGMENT_DELAY] = b.fragment_delay
        p[L.DRIVEN_VX] = np.nan
        ip[L.DRIVEN] = -1
        self.set_threads()
        self.iparams[L.SERVO_ON] = int(self.walls.servo_axis.any())  # a resumed state's servos
        self.iparams[L.CYCLIC_ON] = int((self.walls.cycle[:, 2] > 0).any())

    def _set_models(self) -> None:
        """The contact sub-models of [contact] as kernel codes and constants, with the history
        columns they need; bonds count as on once the scene has them (``use_bonds``)."""
        contact, ip = self.sc.contact, self.iparams
        chosen = contact.models(self.sc.viscous)
        for mode, index in L.MODEL_INDEX.items():
            ip[index] = L.MODELS[mode][chosen[mode]]
        ip[L.BONDS_MODEL] = L.BONDS_CONTACT if self.contacts.bonded else L.BONDS_NONE
        for key, index in L.MODEL_PARAMS.items():
            self.params[index] = getattr(contact, key)
        widen_history(self.contacts, L.hist_width(ip))

    def use_bonds(self) -> None:
        """Switch the bond sub-model on: the history gets its bond columns (all unbonded)."""
        self.iparams[L.BONDS_MODEL] = L.BONDS_CONTACT
        widen_history(self.contacts, L.hist_width(self.iparams))

    def set_servo(self, body: str, axis: tuple[float, float], force: float, max_speed: float,
                  gain: float) -> None:
        """Drive ``body`` along the unit ``axis`` (pointing into the sample) so that the disks
        push back with ``force`` (N), at most ``max_speed`` (m/s); see kernels.step.servo."""
        b = self.walls.body_index(body)
        a = np.asarray(axis, np.float64)
        self.walls.servo_axis[b] = a / np.hypot(*a)
        self.walls.servo_force[b] = force
        self.walls.servo_vmax[b] = max_speed
        self.params[L.SERVO_GAIN] = gain
        self.iparams[L.SERVO_ON] = 1

    def release_servo(self, body: str) -> None:
        """Stop servo control of ``body``; it keeps its velocity across the axis, none along."""
        w = self.walls
        b = w.body_index(body)
        a = w.servo_axis[b]
        w.vel[b] -= (w.vel[b] @ a) * a
        w.servo_axis[b] = 0.0
        if not w.servo_axis.any():
            self.iparams[L.SERVO_ON] = 0

    def servo_force(self, body: str) -> float:
        """The force the disks exert on ``body`` along its servo axis, N (compressive > 0)."""
        b = self.walls.body_index(body)
        return float(-(self.walls.body_force(body) @ self.walls.servo_axis[b]))

    def set_threads(self) -> None:
        """Serial below PARALLEL_MIN_DISKS disks, where thread start-up costs more than it
        saves; otherwise [numerics] threads, 0 meaning all of numba's threads."""
        # asked always: it also starts numba's threading layer, which the compiled step loop
        # links to; loaded from the cache without it, that loop crashes (seen with threads = 1)
        available = numba.get_num_threads()
        wanted = self.sc.numerics.threads or available
        auto = self.sc.numerics.threads == 0
        self.iparams[L.THREADS] = 1 if auto and self.disks.n < PARALLEL_MIN_DISKS else wanted

    def update_timestep(self) -> None:
        """Recompute dt_crit (after breakage made smaller disks) and, unless fixed, dt."""
        self.dt_crit = critical_timestep(self.disks, self.walls)
        if self.sc.numerics.dt is None:
            self.dt = self.sc.numerics.safety * self.dt_crit
        self.params[L.DT] = self.dt

    def mass_floor(self) -> float:
        """Mass scaling: the smallest mass of a uniform disk (I = m r^2 / 2) whose critical
        timestep is still the initial assembly's, dt_crit0, kg. From critical_timestep:
        m >= k_n dt^2 and m >= 2 k_s dt^2."""
        kn, ks = effective_stiffness(self.disks, self.walls)
        return float(max(kn.max(), 2.0 * ks.max()) * self.dt_crit0**2)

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

    def mechanical_energy(self) -> float:
        """Kinetic energy of the current velocities plus the energy in the contact springs, J."""
        d = self.disks
        n = d.n
        kinetic = 0.5 * float((d.mass[:n] * (d.vel[:n] ** 2).sum(axis=1)).sum()
                              + (d.inertia[:n] * d.spin[:n] ** 2).sum())
        return kinetic + strain_energy(n, *self._bundles(), self.params, self.iparams)

    # --- checkpoint state ------------------------------------------------------------------------
    def keep(self, name: str, obj):
        """Register ``obj`` (a dataclass of numbers, strings and arrays) as protocol state that
        changes while run() goes (a counter in an ``until`` check, what an ``observe`` or
        ``on_turn`` updates): checkpoints save its fields and a resume restores them. Returns
        ``obj``; a later call with the same name replaces the registration."""
        self.kept[name] = obj
        return obj

    def state_dict(self) -> dict:
        """Everything the future of the run depends on, as plain arrays and numbers: the disk,
        wall and contact arrays at their full capacity, the step loop's parameters and books,
        and the kept protocol state. Callables (observe, until, on_turn) are not in it: a resume
        recreates them by replaying the protocol."""
        scalars = {k: getattr(self, k) for k in _SCALARS}
        scalars.update(e0=np.nan if self.e0 is None else self.e0,
                       driven_id=-1 if self.driven_id is None else self.driven_id,
                       step_limit=-1 if self.step_limit is None else self.step_limit)
        return {
            "disks": {f.name: getattr(self.disks, f.name) for f in fields(Disks)},
            "walls": {f.name: getattr(self.walls, f.name) for f in fields(Walls)},
            "contacts": {f.name: getattr(self.contacts, f.name) for f in fields(Contacts)},
            "arrays": {k: getattr(self, k) for k in ("energy", "sample", "params", "iparams")},
            "scalars": scalars,
            "notes": dict(self.notes),
            "kept": {name: {f.name: getattr(obj, f.name) for f in fields(obj)}
                     for name, obj in self.kept.items()},
        }

    def restore(self, state: dict) -> None:
        """Set this simulation to a ``state_dict``: arrays are set on the existing disk, wall and
        contact objects (a protocol's local names for them stay valid), kept objects get their
        fields back; nothing is rebuilt, so the run goes on exactly as it would have."""
        for obj, saved in ((self.disks, state["disks"]), (self.walls, state["walls"]),
                           (self.contacts, state["contacts"])):
            for name, value in saved.items():
                setattr(obj, name, value)
        for name, value in state["arrays"].items():
            setattr(self, name, value)
        sc = dict(state["scalars"])
        e0 = float(sc.pop("e0"))
        self.e0 = None if np.isnan(e0) else e0
        driven, limit = int(sc.pop("driven_id")), int(sc.pop("step_limit"))
        self.driven_id = None if driven < 0 else driven
        self.step_limit = None if limit < 0 else limit
        for name, value in sc.items():
            setattr(self, name, type(getattr(self, name))(value))
        self.notes = dict(state["notes"])
        missing = sorted(set(state["kept"]) - set(self.kept))
        if missing:
            raise RuntimeError(f"the checkpoint keeps protocol state {missing} that this replay "
                               "did not register: it was written by other code")
        for name, saved in state["kept"].items():
            for key, value in saved.items():
                setattr(self.kept[name], key, value)
        self.__dict__.pop("_break_forces", None)  # caches of the state replaced

    # --- the loop -------------------------------------------------------------------------------
    def _advance(self, n_steps: int) -> None:
        d = self.disks
        if self.e0 is None:
            self.e0 = self.mechanical_energy()
        remaining = n_steps
        while remaining > 0:
            if self.driven_id is not None:  # its row changes as disks are sorted or break
                self.iparams[L.DRIVEN] = int(np.flatnonzero(d.ids[: d.n] == self.driven_id)[0])
            t0 = time.perf_counter()
            self.iparams[L.STEP0] = self.step
            done, code, info = advance(remaining, d.n, *self._bundles(), self.params,
                                       self.iparams, self.energy, self.sample)
            self.kernel_seconds += time.perf_counter() - t0
            self.particle_steps += done * d.n
            self.step += done
            self.t += done * self.dt
            remaining -= done
            if code in (L.GROW_PAIRS, L.GROW_WALL_PAIRS):
                self._grow(code, info)
                self.rebuild()
            elif code == L.BREAK:
                self._break()
                if d.n >= PARALLEL_MIN_DISKS:  # fragments were appended far from their place
                    self.sort_spatially()
            elif code == L.TURN:
                self.turns += 1
                if self.on_turn is not None:
                    self.on_turn(self)
            elif code != L.DONE:
                raise UnstableRun(self._instability_message(code, info))
            if d.n >= PARALLEL_MIN_DISKS and self.step - self.sorted_at >= SORT_EVERY:
                self.sort_spatially()

    def _check_fragments_fit(self) -> None:
        """Fragments are inscribed in the parent as it stands: under an overlap of more than
        MAX_BREAK_OVERLAP of its radius a third-size fragment would sit across the contact
        (half its own radius or more inside the partner), which is no sound state. The overlap is
        estimated from the largest force with the stiffest partner, a lower bound."""
        d = self.disks
        over = np.flatnonzero(d.util[: d.n] > 1.0)
        k, _ = effective_stiffness(d, self.walls)
        overlap = d.pmax[over] / k[over]
        bad = overlap > MAX_BREAK_OVERLAP * d.radius[over]
        if bad.any():
            i = over[np.argmax(overlap / d.radius[over])]
            raise UnstableRun(
                f"unstable run: disk {int(d.ids[i])} (r = {d.radius[i]:.3g} m) meets the breakage "
                f"criterion under an overlap of {float(d.pmax[i] / k[i]):.3g} m, more than "
                f"{MAX_BREAK_OVERLAP:.3g} of its radius: its fragments would sit across its "
                f"contacts (step {self.step}); set a comminution limit ([breakage] "
                "min_radius_over_radius) or lower the loads")

    def _break(self) -> None:
        """Replace the overloaded disks, book energy and mass, rebuild, update dt, log events."""
        cfg = self.sc.breakage
        self._check_fragments_fit()
        before = self.mechanical_energy()
        floor = self.mass_floor() if cfg.mass_scaling else 0.0
        # the step that found the break is complete: it belongs to the step before self.step
        rows = break_batch(self.disks, self.contacts, cfg, self.sc.run.seed, self.step - 1,
                           self.t - self.dt, floor)
        self.rebuild()
        self.d_breakage += before - self.mechanical_energy()
        self.mass_removed += float(rows["mass_removed"].sum())
        self.mass_added += float(rows["mass_added"].sum())
        self.n_broken += len(rows["id"])
        self.last_events = rows
        self.update_timestep()
        self.set_threads()
        if self.writer is not None:
            self.writer.write_table("events/breakage", rows)

    def _instability_message(self, code: int, i: int) -> str:
        where = f"disk {int(self.disks.ids[i])} at step {self.step}, t = {self.t:.6g} s"
        if code == L.UNSTABLE_NAN:
            d = self.disks
            g = np.array([0.0, self.params[L.GY]])
            v = d.vel[i] + (d.force[i] / d.mass[i] + g) * self.dt
            if np.isfinite(v).all():
                what = (f"a disk would move {float(np.hypot(*v)) * self.dt:.3g} m in one step, more "
                        f"than half the neighbour-list skin ({0.5 * self.params[L.SKIN]:.3g} m), "
                        "past contacts the list cannot see coming")
            else:
                what = "a velocity became NaN or infinite"
        else:
            what = (f"an overlap exceeded {self.sc.numerics.max_overlap_over_radius:g} of the disk "
                    "radius")
        return (f"unstable run: {what} ({where}, dt = {self.dt:.4g} s, dt_crit = {self.dt_crit:.4g} s);"
                " lower [numerics] safety or dt, or slow the loading")

    def run(self, max_steps: int, until: Callable[["Simulation"], bool] | None = None,
            check_every: int | None = None) -> bool:
        """Advance up to ``max_steps`` steps; stop early, returning True, once ``until(sim)``
        holds at a check (every ``check_every`` steps, default the history interval). With
        ``checkpoints`` set, checkpoints are written between chunks, and during a resume the
        call is replayed instead (crushsim.checkpoints)."""
        check = Every(check_every or self.history_every.interval)
        self.calls += 1
        call, start, target = self.calls, self.step, self.step + max_steps
        cp = self.checkpoints
        if cp is not None and cp.replaying:  # a resume: this call done before, or under way
            done, value = cp.replay(self, call, start, max_steps)
            if done:
                return value
            target = value
        finished = False
        while self.step < target:
            if cp is not None and cp.due(self):
                cp.save(self, call, start, target)
            if _stop_requests:
                if cp is not None:  # so that --resume goes on from exactly here
                    cp.save(self, call, start, target)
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
                finished = True
                break
        if cp is not None:
            cp.called(self, call, start, finished)
        return finished

    def _steps_to_limit(self) -> int:
        return self.step_limit - self.step if self.step_limit is not None else 1 << 62

    # --- measures ---------------------------------------------------------------------------------
    def budget(self) -> dict[str, float]:
        """The energy budget at the last sample (see the module docstring), J."""
        s, own = self.sample, L.N_SAMPLE_OWN
        e = {
            "e_kin": s[L.E_KIN_TRANS] + s[L.E_KIN_ROT],
            "e_kin_rot": s[L.E_KIN_ROT],
            "e_strain": sum((s[i] for i in L.STRAIN[1:]), s[L.STRAIN[0]]),
            "w_boundary": s[own + L.W_BOUNDARY],
            "w_gravity": s[own + L.W_GRAVITY],
        }
        for column, index, model in L.DISSIPATION:  # a model's column only where it is on
            if model is None or self.iparams[model[0]] == model[1]:
                e[column] = s[own + index]
        e0 = self.e0 or 0.0
        e["d_breakage"] = self.d_breakage
        e["d_edits"] = self.d_edits
        held = e["e_kin"] + e["e_strain"]
        for column in [c for c, _, _ in L.DISSIPATION if c in e] + ["d_breakage", "d_edits"]:
            held += e[column]
        supplied = e0 + e["w_boundary"] + e["w_gravity"]
        scale = e0 + abs(e["w_boundary"]) + abs(e["w_gravity"])
        e["energy_error"] = (held - supplied) / scale if scale > 0 else 0.0
        return {k: float(v) for k, v in e.items()}

    def unbalanced_ratio(self) -> float:
        """Mean unbalanced force over mean contact force at the last sample (inf with no contact)."""
        s = self.sample
        if s[L.N_CONTACTS] == 0 or s[L.SUM_CONTACT] == 0:
            return float("inf")
        return float((s[L.SUM_UNBALANCED] / self.disks.n) / (s[L.SUM_CONTACT] / s[L.N_CONTACTS]))

    def coordination(self) -> float:
        """Mean number of force-carrying contacts per disk, walls included."""
        return float(self.disks.coord[: self.disks.n].mean())

    def history_row(self) -> dict[str, float]:
        row = {"step": float(self.step), "t": self.t, "dt": self.dt, "dt_crit": self.dt_crit,
               "n_disks": float(self.disks.n), "coordination": self.coordination(),
               "unbalanced_ratio": self.unbalanced_ratio()}
        row.update(self.budget())
        if self.sc.breakage is not None:
            gen = self.disks.generation[: self.disks.n]
            row.update({f"n_gen{g}": float((gen == g).sum()) for g in range(3)})
            row.update({"n_gen3plus": float((gen >= 3).sum()), "n_broken": float(self.n_broken),
                        "mass_removed": self.mass_removed, "mass_added": self.mass_added})
        if self.contacts.bonded or self.records_bonds:
            row["n_bonds"] = float(self.n_bonds)
            row["bonds_lost"] = float(self.iparams[L.BONDS_LOST])
        if self.observe is not None:
            row.update(self.observe(self))
        return row

    def record(self, check: bool = True) -> None:
        """Write a history row; stop the run if the energy budget no longer closes."""
        row = self.history_row()
        if self.writer is not None:
            self.writer.append_history(row)
        limit = self.sc.numerics.max_energy_error
        if check and abs(row["energy_error"]) > limit:
            raise UnstableRun(
                f"unstable run: the energy budget closure error is {row['energy_error']:.3g}, beyond "
                f"[numerics] max_energy_error = {limit:g} (step {self.step}, dt = {self.dt:.4g} s); "
                "lower [numerics] safety or dt, or slow the loading")

    def snapshot_arrays(self) -> dict[str, np.ndarray]:
        d, c, w = self.disks, self.contacts, self.walls
        n = d.n
        n_pairs = int(c.rowptr[n])
        pair_i = np.repeat(np.arange(n), np.diff(c.rowptr[: n + 1]))
        live = c.fn[:n_pairs] != 0  # bonds carry tension
        nw = int(c.wp_count[0])
        wlive = c.wp_fn[:nw] > 0
        return {
            "x": d.pos[:n, 0].copy(), "y": d.pos[:n, 1].copy(), "r": d.radius[:n].copy(),
            "vx": d.vel[:n, 0].copy(), "vy": d.vel[:n, 1].copy(), "spin": d.spin[:n].copy(),
            "id": d.ids[:n].copy(), "generation": d.generation[:n].copy(),
            "parent": d.parent[:n].copy(), "marked": d.marked[:n].copy(),
            "crushable": d.crushable[:n].copy(),
            "pair_i": pair_i[live], "pair_j": c.col[:n_pairs][live].copy(),
            "fn": c.fn[:n_pairs][live].copy(), "fs": c.fs[:n_pairs][live].copy(),
            "wall_i": c.wp_disk[:nw][wlive].copy(), "wall_w": c.wp_wall[:nw][wlive].copy(),
            "wall_fn": c.wp_fn[:nw][wlive].copy(), "wall_fs": c.wp_fs[:nw][wlive].copy(),
            "walls": w.seg.copy(),
        }

    def snapshot(self) -> None:
        if self.writer is not None:
            self.writer.write_snapshot(self.step, self.t, self.snapshot_arrays())
