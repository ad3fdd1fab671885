"""What protocols change between calls of the step loop, as methods of ``Simulation``.

Construction edits: wall bodies and disks added or deleted, bonds made, friction switched;
each edit rebuilds the neighbour lists and books the mechanical energy it takes out as
``D_edits`` (``edit``), so the energy budget still closes. Loads the kernels apply: cyclic
loading of a wall body (kernels.motion.cycle_loading) and a driven disk (kernels.motion.integrate).
"""

from contextlib import contextmanager

import numpy as np

from crushsim.kernels import layout as L
from crushsim.kernels.disks import disk_mass
from crushsim.kernels.neighbours import min_image_of, relabel_pairs
from crushsim.state import add_body, delete_disks, grow_disks, remove_body


class Editing:
    """Mixed into ``engine.Simulation``; uses its state arrays, params and rebuild."""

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

    def begin_stage(self, name: str, fraction=None) -> None:
        """Name the stage under way (progress display, log) and how far along it is."""
        self.stage = name
        self.fraction = fraction

    @contextmanager
    def edit(self):
        """A construction step by hand (disks or walls added, deleted or placed): the neighbour
        lists are rebuilt afterwards and the mechanical energy it took out is booked as
        D_edits, so the energy budget still closes."""
        before = self.mechanical_energy()
        yield
        self.rebuild()
        self.update_timestep()
        self.set_threads()
        if self.e0 is not None:  # before the first step, E_0 (taken then) includes the edit
            self.d_edits += before - self.mechanical_energy()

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
            d.mass[new] = disk_mass(density, r)
            d.inertia[new] = 0.5 * d.mass[new] * r**2
            d.kn[new], d.ks[new], d.mu[new] = kn, ks, mu
            d.ids[new] = int(d.ids[:n0].max(initial=-1)) + 1 + np.arange(k)
            d.generation[new], d.parent[new], d.born[new] = 0, -1, self.step
            d.marked[new], d.util[new], d.crushable[new] = 0, 0.0, int(crushable)
            d.strength[new] = np.inf
            c.rowptr[n0 + 1 : n0 + k + 1] = c.rowptr[n0]  # no pairs yet
            d.n = n0 + k
            if self.sc.breakage is not None:
                self._assign_strengths(n0, n0 + k)
        return d.ids[new].copy()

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

    def set_friction(self, mu: float) -> None:
        """Set every disk's friction coefficient (a frictionless compaction stage and back);
        contacts above the new slip limit slip in the next step, the loss booked as friction."""
        self.disks.mu[: self.disks.n] = mu
        self.rebuild()
