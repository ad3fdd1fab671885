"""What a run records of itself, read from a ``Simulation``: the energy budget, the history row,
the snapshot arrays. Nothing here changes the simulation.

Energy budget (J), sampled with every history row at the last step of the chunk:

    E_kin + E_strain + D_friction + D_damping + D_viscous + D_bonds + D_breakage + D_edits
        + D_rolling - W_boundary - W_gravity = E_0

E_0 is the kinetic plus strain energy at the start (E_strain: normal, shear and rolling
springs); D_rolling what rolling slip dissipated (under [contact] rolling = "spring"); D_bonds
the spring energy released by contact bonds as they broke; D_breakage the kinetic and strain energy that breakage took out
(the removed mass, the parent's contacts); D_edits what construction steps took out (deleting
disks or a wall, lifting the wheel out). W_boundary includes the work of the force and the
speed constraint on a driven disk. The closure error reported is the
left-hand side minus E_0, divided by E_0 + |W_boundary| + |W_gravity| (the energy that entered
the system); it measures the time-integration error of the run.
"""

import math
from dataclasses import dataclass

import numpy as np

from crushsim.kernels import layout as L
from crushsim.kernels.contacts import series
from crushsim.kernels.energy import strain_energy
from crushsim.kernels.neighbours import min_image, segment_closest_point
from crushsim.study import registry


#: every column the engine may write in a history row (a study's observer adds its own); the
#: breakage columns come with [breakage], the bond columns where a study makes bonds, a
#: sub-model's dissipation where it is on
ENGINE_COLUMNS = ("step", "t", "dt", "dt_crit", "n_disks", "coordination", "unbalanced_ratio",
                  "e_kin", "e_kin_rot", "e_strain", "w_boundary", "w_gravity",
                  *(column for column, _, _ in L.DISSIPATION), "d_breakage", "d_edits",
                  "energy_error", "n_gen0", "n_gen1", "n_gen2", "n_gen3plus", "n_broken",
                  "mass_removed", "mass_added", "n_bonds", "bonds_lost")


def mechanical_energy(sim) -> float:
    """Kinetic energy of the current velocities plus the energy in the contact springs, J."""
    d = sim.disks
    n = d.n
    kinetic = 0.5 * float((d.inertial_mass[:n] * (d.vel[:n] ** 2).sum(axis=1)).sum()
                          + (d.inertia[:n] * d.spin[:n] ** 2).sum())
    return kinetic + strain_energy(n, *sim._bundles(), sim.params, sim.iparams)


def budget(sim) -> dict[str, float]:
    """The energy budget at the last sample (see the module docstring), J."""
    s, own = sim.sample, L.N_SAMPLE_OWN
    e = {
        "e_kin": s[L.E_KIN_TRANS] + s[L.E_KIN_ROT],
        "e_kin_rot": s[L.E_KIN_ROT],
        "e_strain": sum((s[i] for i in L.STRAIN[1:]), s[L.STRAIN[0]]),
        "w_boundary": s[own + L.W_BOUNDARY],
        "w_gravity": s[own + L.W_GRAVITY],
    }
    for column, index, model in L.DISSIPATION:  # a model's column only where it is on
        if model is None or sim.iparams[model[0]] == model[1]:
            e[column] = s[own + index]
    e0 = sim.e0 or 0.0
    e["d_breakage"] = sim.d_breakage
    e["d_edits"] = sim.d_edits
    held = e["e_kin"] + e["e_strain"]
    for column in [c for c, _, _ in L.DISSIPATION if c in e] + ["d_breakage", "d_edits"]:
        held += e[column]
    supplied = e0 + e["w_boundary"] + e["w_gravity"]
    scale = e0 + abs(e["w_boundary"]) + abs(e["w_gravity"])
    e["energy_error"] = (held - supplied) / scale if scale > 0 else 0.0
    return {k: float(v) for k, v in e.items()}

def unbalanced_ratio(sim) -> float:
    """Mean unbalanced force over mean contact force at the last sample (inf with no contact)."""
    s = sim.sample
    if s[L.N_CONTACTS] == 0 or s[L.SUM_CONTACT] == 0:
        return float("inf")
    return float((s[L.SUM_UNBALANCED] / sim.disks.n) / (s[L.SUM_CONTACT] / s[L.N_CONTACTS]))

def coordination(sim) -> float:
    """Mean number of force-carrying contacts per disk, walls included."""
    return float(sim.disks.coord[: sim.disks.n].mean())


def breakage_columns(sim) -> dict[str, float]:
    """The history columns of a crushable run: disks by generation, breaks, the mass books."""
    gen = sim.disks.generation[: sim.disks.n]
    row = {f"n_gen{g}": float((gen == g).sum()) for g in range(3)}
    row.update({"n_gen3plus": float((gen >= 3).sum()), "n_broken": float(sim.n_broken),
                "mass_removed": sim.mass_removed, "mass_added": sim.mass_added})
    return row


def history_row(sim) -> dict[str, float]:
    row = {"step": float(sim.step), "t": sim.t, "dt": sim.dt, "dt_crit": sim.dt_crit,
           "n_disks": float(sim.disks.n), "coordination": coordination(sim),
           "unbalanced_ratio": unbalanced_ratio(sim)}
    row.update(budget(sim))
    if sim.sc.breakage is not None:
        row.update(breakage_columns(sim))
    study = registry().get(sim.sc.run.protocol)
    if sim.contacts.bonded or (study is not None and study.makes_bonds):
        row["n_bonds"] = float(sim.n_bonds)
        row["bonds_lost"] = float(sim.iparams[L.BONDS_LOST])
    if sim.observe is not None:
        row.update(sim.observe(sim))
    return row


def snapshot_arrays(sim) -> dict[str, np.ndarray]:
    d, c, w = sim.disks, sim.contacts, sim.walls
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


#: an overlap that would have taken more than this many periods of its contact to form, at the
#: rate its two bodies approach when the run stops, was pressed in by a sustained load, not by
#: an impact (``overlap_cause``)
QUASI_STATIC_PERIODS = 10


@dataclass
class Overlap:
    """Disk row ``disk``'s deepest contact as the run stopped: the partner (a disk's row, or
    the wall segment), the overlap and the smaller radius (m), the contact's normal stiffness
    (N/m), the rate the two approach (m/s, positive closing) and their reduced inertial mass
    (kg)."""
    disk: int
    partner: int
    wall: bool
    overlap: float
    radius: float
    stiffness: float
    approach: float
    mass: float

    @property
    def force(self) -> float:
        """The normal spring force at this overlap, N."""
        return self.stiffness * self.overlap

    def steps_to_form(self, dt: float) -> float:
        """Steps the overlap would take to form at the present approach (inf: not closing)."""
        step = self.approach * dt
        return self.overlap / step if step > 0.0 else math.inf

    def period_steps(self, dt: float) -> float:
        """The contact's period of oscillation, 2 pi sqrt(m / k), in steps."""
        return 2.0 * math.pi * math.sqrt(self.mass / self.stiffness) / dt


def deepest_contact(sim, i: int) -> Overlap | None:
    """Disk row i's contact, in its row of the pair list (the kernel names a pair's first disk)
    or its wall contacts, whose overlap over the smaller radius is largest; None where it
    touches nothing."""
    d, c, w = sim.disks, sim.contacts, sim.walls
    period = sim.params[L.PERIOD]
    best, worst = None, -math.inf
    for k in range(int(c.rowptr[i]), int(c.rowptr[i + 1])):
        j = int(c.col[k])
        dx = float(min_image(d.pos[j, 0] - d.pos[i, 0], period))
        dy = float(d.pos[j, 1] - d.pos[i, 1])
        dist = math.hypot(dx, dy)
        small = float(min(d.radius[i], d.radius[j]))
        overlap = float(d.radius[i] + d.radius[j]) - dist
        if dist > 0.0 and overlap / small > worst:
            m_i, m_j = float(d.inertial_mass[i]), float(d.inertial_mass[j])
            dv = d.vel[i] - d.vel[j]
            worst = overlap / small
            best = Overlap(i, j, False, overlap, small, float(c.mat[k, L.M_KN]),
                           float(dv[0] * dx + dv[1] * dy) / dist, m_i * m_j / (m_i + m_j))
    for k in range(int(c.wp_count[0])):
        if c.wp_disk[k] != i:
            continue
        s = int(c.wp_wall[k])
        qx, qy = segment_closest_point(d.pos[i, 0], d.pos[i, 1], *w.seg[s])
        dx, dy = float(qx - d.pos[i, 0]), float(qy - d.pos[i, 1])
        dist = math.hypot(dx, dy)
        overlap = float(d.radius[i]) - dist
        if dist > 0.0 and overlap / d.radius[i] > worst:
            dv = d.vel[i] - w.vel[w.body[s]]
            worst = overlap / d.radius[i]
            best = Overlap(i, s, True, overlap, float(d.radius[i]),
                           float(series(d.kn[i], w.kn[s])),
                           float(dv[0] * dx + dv[1] * dy) / dist, float(d.inertial_mass[i]))
    return best


def overlap_cause(sim, got: Overlap | None) -> str | None:
    """Why the deepest contact ``got`` (``deepest_contact``) grew past the limit, where a
    sustained load pressed it in: the force, and what to change (a smaller step cannot help);
    None where it came fast enough (in fewer than QUASI_STATIC_PERIODS periods of its contact)
    to be the dynamics', or from the start (it would have taken longer than the run has run)."""
    if got is None:
        return None
    i = got.disk
    steps = got.steps_to_form(sim.dt)
    if not QUASI_STATIC_PERIODS * got.period_steps(sim.dt) < steps <= sim.step:
        return None
    d = sim.disks
    ids = d.ids
    limit = sim.params[L.MIN_BREAK_RADIUS]
    fragment = sim.iparams[L.BREAK_ON] == 1 and got.radius < limit
    small = i if got.wall or d.radius[i] <= d.radius[got.partner] else got.partner
    what = f"disk {int(ids[small])} (r = {got.radius:.3g} m"
    what += (f", too small to break: the comminution limit is r = {limit:.3g} m)" if fragment
             else ")")
    if got.wall:
        what += f" is pressed into wall segment {got.partner}"
    else:
        other = got.partner if small == i else i
        what += f" is pressed into disk {int(ids[other])} (r = {float(d.radius[other]):.3g} m)"
    fixes = ["raise [disks] kn (dt falls as 1 / sqrt(kn))", "lower the load"]
    if fragment:
        fixes.insert(0, "raise [breakage] min_radius_over_radius (now "
                        f"{sim.sc.breakage.min_radius_over_radius:g}; a fragment can be as small "
                        "as a sixth of the smallest disk that breaks)")
    return (f"{what} by {got.force:.4g} N, what a contact of stiffness {got.stiffness:.3g} N/m "
            f"carries at an overlap of {got.overlap:.3g} m; the overlap grows "
            f"{got.approach * sim.dt:.3g} m a step ({steps:,.0f} steps to form it, the "
            f"contact's period {got.period_steps(sim.dt):.3g} steps): the load overran the "
            "disk, not the step, so a smaller dt will not help: " + ", ".join(fixes[:-1])
            + f", or {fixes[-1]}")


def instability_message(sim, code: int, i: int) -> str:
    """Why the step loop stopped as unstable (code, disk row i), and what to change."""
    where = f"disk {int(sim.disks.ids[i])} at step {sim.step}, t = {sim.t:.6g} s"
    fix = "lower [numerics] safety or dt, or slow the loading"
    if code == L.UNSTABLE_NAN:
        d = sim.disks
        g = np.array([0.0, sim.params[L.GY]])
        v = d.vel[i] + (d.force[i] + d.mass[i] * g) / d.inertial_mass[i] * sim.dt
        if np.isfinite(v).all():
            what = (f"a disk would move {float(np.hypot(*v)) * sim.dt:.3g} m in one step, more "
                    f"than half the neighbour-list skin ({0.5 * sim.params[L.SKIN]:.3g} m), "
                    "past contacts the list cannot see coming")
        else:
            what = "a velocity became NaN or infinite"
    else:
        limit = sim.sc.numerics.max_overlap_over_radius
        what = f"an overlap exceeded {limit:g} of the disk radius"
        got = deepest_contact(sim, i)
        if got is not None and got.wall and got.overlap <= limit * got.radius:
            what = "a disk's centre came within a step of a wall (pressed on, it would cross it)"
        fix = overlap_cause(sim, got) or fix
    return (f"unstable run: {what} ({where}, dt = {sim.dt:.4g} s, dt_crit = {sim.dt_crit:.4g} s);"
            f" {fix}")
