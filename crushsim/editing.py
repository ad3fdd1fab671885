"""What protocols change between calls of the step loop, as methods of ``Simulation``: a
protocol controls and edits the system only through these, never by writing its arrays.

Controls the kernels apply: a wall body moved at a velocity (``move_body``), servoed to a force
(``set_servo``, kernels.motion.servo), loaded cyclically (``set_cycle``,
kernels.motion.cycle_loading); a driven disk (``drive_disk``, kernels.motion.integrate).
Construction edits: wall bodies and disks added, deleted or placed, walls cut, bonds made,
friction switched, disks marked; each edit that moves matter rebuilds the neighbour lists and
books the mechanical energy it takes out as ``D_edits`` (``edit``), so the energy budget still
closes. Events tables go to the run file through ``write_events``.
"""

from contextlib import contextmanager

import numpy as np

from crushsim.books import mechanical_energy
from crushsim.breakage import assign_strengths
from crushsim.kernels import layout as L
from crushsim.kernels.disks import disk_mass
from crushsim.kernels.neighbours import min_image_of, relabel_pairs
from crushsim.parameters import contact_models, set_threads
from crushsim.state import (add_body, delete_disks, forget_contacts, grow_disks, remove_body,
                            widen_history)


class Editing:
    """Mixed into ``engine.Simulation``; uses its state arrays, params and rebuild."""

    def move_body(self, body: str, vx: float | None = None, vy: float | None = None) -> None:
        """Move wall ``body`` at the velocity (vx, vy), m/s, from now on; a component left None
        keeps its value (a servo may be driving it)."""
        b = self.walls.body_index(body)
        if vx is not None:
            self.walls.vel[b, 0] = vx
        if vy is not None:
            self.walls.vel[b, 1] = vy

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

    def retarget_servo(self, body: str, force: float) -> None:
        """Set the force (N) the servo on ``body`` holds, keeping its axis, cap and gain."""
        self.walls.servo_force[self.walls.body_index(body)] = force

    def servo_target(self, body: str) -> float:
        """The force (N) the servo on ``body`` holds."""
        return float(self.walls.servo_force[self.walls.body_index(body)])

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

    def cut_body(self, body: str, top: float, above: float = -np.inf) -> None:
        """Set the upper end of every segment of ``body`` whose upper end lies above ``above``
        (m) to the height ``top`` (m): side walls cut to the box or raised above a sample (a
        placement, not a motion: no work is booked)."""
        w = self.walls
        w.seg[(w.body == w.body_index(body)) & (w.seg[:, 3] > above), 3] = top

    def mark(self, marks: np.ndarray) -> None:
        """Mark the live disks (``marks``: (n,) integers, 0 unmarked) for the snapshots' colours;
        fragments inherit their parent's mark."""
        self.disks.marked[: self.disks.n] = marks

    def place_disk(self, row: int, x: float, y: float) -> None:
        """Lift disk ``row`` out and set it at rest at (x, y): its contacts are forgotten and
        the energy it held is booked as D_edits."""
        d = self.disks
        with self.edit():
            forget_contacts(self.contacts, d.n, np.array([row]))
            d.pos[row] = (x, y)
            d.pos_ref[row] = d.pos[row]
            d.vel[row], d.spin[row] = 0.0, 0.0

    def write_events(self, table: str, row: dict) -> None:
        """Append one row to the events table ``table`` of the run file (if it has one)."""
        if self.writer is not None:
            self.writer.write_table(table, {k: np.array([v]) for k, v in row.items()})

    def set_cycle(self, body: str, axis: tuple[float, float], speed: float, upper: float,
                  lower: float = 0.0) -> None:
        """Load ``body`` cyclically along the unit ``axis`` (into the sample) at ``speed`` (m/s):
        forward until the disks push back with ``upper`` (N), back until that falls to
        ``lower``, and so on; the kernel turns it in the step a bound is reached
        (kernels.motion.cycle_loading) and ``on_turn`` is called after each turn."""
        b = self.walls.body_index(body)
        a = np.asarray(axis, np.float64)
        self.walls.cycle[b] = (*(a / np.hypot(*a)), speed, upper, lower, 1.0)
        self.iparams[L.CYCLIC_ON] = 1

    def cycle_direction(self, body: str) -> float:
        """+1 while cyclically loaded ``body`` moves into the sample, -1 on its way back."""
        return float(self.walls.cycle[self.walls.body_index(body), 5])

    def stop_cycle(self, body: str) -> None:
        """End cyclic loading of ``body``; it stops."""
        w = self.walls
        b = w.body_index(body)
        w.cycle[b] = 0.0
        w.vel[b] = 0.0
        self.iparams[L.CYCLIC_ON] = int((w.cycle[:, 2] > 0).any())

    def drive_disk(self, disk_id: int, force: tuple[float, float], vx: float | None) -> None:
        """Apply ``force`` (N) to disk ``disk_id`` every step and, unless ``vx`` is None, hold its
        x velocity at ``vx`` (m/s); it stays free to spin (a wheel)."""
        self.driven_id = int(disk_id)
        self.params[L.DRIVEN_FX], self.params[L.DRIVEN_FY] = force
        self.params[L.DRIVEN_VX] = np.nan if vx is None else vx

    def stop_drive(self) -> None:
        self.driven_id = None
        self.iparams[L.DRIVEN] = -1
        self.params[L.DRIVEN_FX] = self.params[L.DRIVEN_FY] = 0.0
        self.params[L.DRIVEN_VX] = np.nan

    @contextmanager
    def edit(self):
        """A construction step by hand (disks or walls added, deleted or placed): the neighbour
        lists are rebuilt afterwards and the mechanical energy it took out is booked as
        D_edits, so the energy budget still closes."""
        before = mechanical_energy(self)
        yield
        self.rebuild()
        self.update_timestep()
        set_threads(self)
        if self.e0 is not None:  # before the first step, E_0 (taken then) includes the edit
            self.d_edits += before - mechanical_energy(self)

    def delete_disks(self, gone: np.ndarray) -> int:
        """Delete the disks where ``gone`` (bool, (n,)) holds; returns how many."""
        gone = np.asarray(gone, bool)
        with self.edit():
            delete_disks(self.disks, self.contacts, gone, relabel_pairs)
        return int(gone.sum())

    def add_disks(self, x, y, r, density: float, kn: float, ks: float, mu: float,
                  crushable: bool = True) -> np.ndarray:
        """Append disks at rest; returns their ids (continuing from the largest in use)."""
        d, c = self.disks, self.contacts
        k = len(r)
        n0 = d.n
        grow_disks(d, c, n0 + k)
        new = slice(n0, n0 + k)
        r = np.asarray(r, np.float64)
        with self.edit():
            d.pos[new, 0], d.pos[new, 1] = x, y
            d.pos_ref[new] = d.pos[new]
            d.vel[new], d.spin[new], d.force[new], d.torque[new] = 0.0, 0.0, 0.0, 0.0
            d.radius[new] = r
            d.set_mass(new, disk_mass(density, r), r)
            d.kn[new], d.ks[new], d.mu[new] = kn, ks, mu
            d.ids[new] = int(d.ids[:n0].max(initial=-1)) + 1 + np.arange(k)
            d.generation[new], d.parent[new], d.born[new] = 0, -1, self.step
            d.marked[new], d.util[new], d.crushable[new] = 0, 0.0, int(crushable)
            d.strength[new] = np.inf
            c.rowptr[n0 + 1 : n0 + k + 1] = c.rowptr[n0]  # no pairs yet
            d.n = n0 + k
            if self.sc.breakage is not None:
                assign_strengths(self, n0, n0 + k)
        return d.ids[new].copy()

    def use_bonds(self) -> None:
        """Switch the bond sub-model on: the history gets its bond columns (all unbonded)."""
        self.iparams[L.BONDS_MODEL] = L.BONDS_CONTACT
        widen_history(self.contacts, L.hist_width(self.iparams))

    def bond(self, disk_ids: np.ndarray, normal_strength: float, shear_strength: float,
             gap: float) -> int:
        """Bond every pair of the disks ``disk_ids`` whose surfaces are less than ``gap`` (m)
        apart (or overlap); returns the number of bonds. The bond columns are made here: a scene
        that never bonds has none; under ``[contact] bonds = "none"`` nothing is bonded."""
        if self.sc.contact.bonds == "none":
            return 0
        d = self.disks
        self.use_bonds()
        c = self.contacts
        self.rebuild()
        n = d.n
        pick = np.isin(d.ids[:n], disk_ids)
        n_pairs = int(c.rowptr[n])
        i = np.repeat(np.arange(n), np.diff(c.rowptr[: n + 1]))
        j = c.col[:n_pairs]
        dx = min_image_of(d.pos[j, 0] - d.pos[i, 0], self.params[L.PERIOD])
        dist = np.hypot(dx, d.pos[j, 1] - d.pos[i, 1])
        near = pick[i] & pick[j] & (dist - d.radius[i] - d.radius[j] < gap)
        c.bn[:n_pairs][near] = normal_strength
        c.bs[:n_pairs][near] = shear_strength
        return int(near.sum())

    @property
    def n_bonds(self) -> int:
        """Intact contact bonds."""
        c = self.contacts
        return int((c.bn[: c.rowptr[self.disks.n]] > 0).sum()) if c.bonded else 0

    def add_body(self, name: str, segments: list, kn: float, ks: float, mu: float) -> None:
        """Add a rigid wall body at rest (a pile, a footing, sleepers, a temporary platen)."""
        with self.edit():
            self.walls = add_body(self.walls, name, segments, kn, ks, mu)

    def remove_body(self, name: str) -> None:
        """Delete a wall body and its contacts."""
        with self.edit():
            self.walls = remove_body(self.walls, self.contacts, name)
            self.iparams[L.SERVO_ON] = int(self.walls.servo_axis.any())
            self.iparams[L.CYCLIC_ON] = int((self.walls.cycle[:, 2] > 0).any())

    def set_dashpot(self, beta_n: float | None) -> None:
        """A normal dashpot of ``beta_n`` (fraction of critical damping) on every contact from
        now on, its loss booked as D_viscous; None: back to the scenario's ([viscous], or
        none)."""
        if beta_n is None:
            sc = self.sc
            self.params[L.BETA_N] = sc.viscous.beta_n if sc.viscous is not None else 0.0
            contact_models(self)
        else:
            self.params[L.BETA_N] = beta_n
            self.iparams[L.DAMPING_MODEL] = L.DAMPING_VISCOUS

    def set_local_damping(self, alpha: float | None) -> None:
        """Local (Cundall) damping of ``alpha`` from now on, its loss booked as D_damping; None:
        back to the scenario's ([damping] alpha, or none)."""
        sc = self.sc
        self.params[L.ALPHA] = (alpha if alpha is not None else
                                sc.damping.alpha if sc.damping is not None else 0.0)

    def set_gravity(self, factor: float | None) -> None:
        """Gravity ``factor`` times the scenario's [gravity] g from now on (the weight, and the
        work of gravity, booked under it); None: back to the scenario's."""
        g = self.sc.gravity.g if self.sc.gravity is not None else 0.0
        self.params[L.GY] = -g * (factor if factor is not None else 1.0)

    def set_friction(self, mu: float) -> None:
        """Set every disk's friction coefficient (a frictionless compaction stage and back);
        contacts above the new slip limit slip in the next step, the loss booked as friction."""
        self.disks.mu[: self.disks.n] = mu
        self.rebuild()
