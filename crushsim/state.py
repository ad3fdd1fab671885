"""The simulation state as plain numpy arrays: disks, walls, contacts.

This module is the only code that allocates or resizes these arrays. All are float64 or int64
and keep their ndim for the life of a run, so the compiled kernels never recompile.

Disks (``Disks``, capacity C, the first ``n`` rows live): ``pos, vel, force`` (C, 2) in m, m/s, N;
``spin`` (C,) rad/s, ``torque`` (C,) N m; ``radius`` m, ``mass`` kg, ``inertia`` kg m^2 (a disk of
unit thickness L = 1 m: m = rho pi r^2 L, I = m r^2 / 2); ``kn, ks`` N/m, ``mu``; ``coord`` contacts
carrying force, ``wcoord`` those of them with walls; ``ids, generation, parent`` (int64; parent
-1 for an original disk); ``pos_ref`` positions at the last neighbour-list build. Breakage:
``pmax`` the largest normal contact force of the last step (N) and ``pdir`` (C, 2) its
direction, ``strength`` the tensile strength sigma_max (Pa), ``born`` the step the disk was
made, ``util`` sigma_t / sigma_max at the last check (0 where the disk may not break);
``marked`` 1 for disks of a marked strip or grid (plots show the deformation), inherited by
fragments; ``crushable`` 0 for disks that never break (a bonded asphalt layer, a wheel).

Walls (``Walls``, W segments grouped into B rigid bodies): ``seg`` (W, 4) x0, y0, x1, y1 in m;
``kn, ks, mu`` (W,); ``body`` (W,) index of the rigid body; ``force`` (W, 2) force exerted on the
segment by the disks in the last step, N; per body ``vel`` (B, 2) prescribed velocity, ``disp``
(B, 2) displacement since the start, ``disp_ref`` (B, 2) at the last build; servo ``servo_axis,
servo_force, servo_vmax``; cyclic loading ``cycle`` (B, 6): axis x, y (unit, into the sample),
speed (m/s, 0 = off), upper and lower force (N) and the current direction (+1 loading along the
axis, -1 unloading); ``body_names`` (B,).

Contacts (``Contacts``): the half pair list in CSR rows (``rowptr`` (C+1,), ``col``) with the
shear force ``fs`` and elastic normal force ``fn`` of each pair; disk-wall pairs ``wp_disk,
wp_wall, wp_fs, wp_fn`` with their count in ``wp_count[0]``. Contact bonds: ``bn, bs`` the
normal (tensile) and shear strength of each pair's bond, N, 0 for an unbonded pair; both are
empty (length 0) in a scene without bonds, which is how the kernels know to skip them.
"""

from dataclasses import dataclass, field, fields

import numpy as np

from crushsim.kernels.disks import THICKNESS, disk_mass  # noqa: F401 (THICKNESS: for importers)


@dataclass
class Disks:
    n: int
    pos: np.ndarray
    vel: np.ndarray
    spin: np.ndarray
    force: np.ndarray
    torque: np.ndarray
    radius: np.ndarray
    mass: np.ndarray
    inertia: np.ndarray
    kn: np.ndarray
    ks: np.ndarray
    mu: np.ndarray
    coord: np.ndarray
    ids: np.ndarray
    generation: np.ndarray
    parent: np.ndarray
    pos_ref: np.ndarray
    wcoord: np.ndarray
    pmax: np.ndarray
    pdir: np.ndarray
    strength: np.ndarray
    born: np.ndarray
    util: np.ndarray
    marked: np.ndarray
    crushable: np.ndarray

    @property
    def capacity(self) -> int:
        return self.radius.shape[0]

    def highest_point(self) -> float:
        """The top of the highest disk, m."""
        return float((self.pos[: self.n, 1] + self.radius[: self.n]).max())

    def arrays(self) -> dict[str, np.ndarray]:
        """Every per-disk array by field name."""
        return {k: v for k, v in vars(self).items() if isinstance(v, np.ndarray)}


def make_disks(x, y, r, density, kn, ks, mu, spare=0.0) -> Disks:
    """Disks at rest at (x, y) with radii r; ``spare`` extra capacity as a fraction of n."""
    n = len(r)
    cap = max(int(n * (1.0 + spare)), 1)

    def zeros(*shape, dtype=np.float64):
        return np.zeros((cap, *shape), dtype)

    d = Disks(
        n=n, pos=zeros(2), vel=zeros(2), spin=zeros(), force=zeros(2), torque=zeros(),
        radius=zeros(), mass=zeros(), inertia=zeros(), kn=zeros(), ks=zeros(), mu=zeros(),
        coord=zeros(dtype=np.int64), ids=zeros(dtype=np.int64),
        generation=zeros(dtype=np.int64), parent=np.full(cap, -1, np.int64), pos_ref=zeros(2),
        wcoord=zeros(dtype=np.int64), pmax=zeros(), pdir=zeros(2), strength=np.full(cap, np.inf),
        born=zeros(dtype=np.int64), util=zeros(), marked=zeros(dtype=np.int64),
        crushable=np.ones(cap, np.int64),
    )
    d.pos[:n, 0] = x
    d.pos[:n, 1] = y
    d.radius[:n] = r
    d.mass[:n] = disk_mass(density, r)
    d.inertia[:n] = 0.5 * d.mass[:n] * np.asarray(r) ** 2
    d.kn[:n] = kn
    d.ks[:n] = ks
    d.mu[:n] = mu
    d.ids[:n] = np.arange(n)
    d.pos_ref[:n] = d.pos[:n]
    return d


@dataclass
class Walls:
    seg: np.ndarray
    kn: np.ndarray
    ks: np.ndarray
    mu: np.ndarray
    body: np.ndarray
    force: np.ndarray
    vel: np.ndarray
    disp: np.ndarray
    disp_ref: np.ndarray
    servo_axis: np.ndarray  # (B, 2) unit vector into the sample; zero: no servo
    servo_force: np.ndarray  # (B,) target force along the axis, N
    servo_vmax: np.ndarray  # (B,) speed cap, m/s
    cycle: np.ndarray  # (B, 6) cyclic loading: axis x, y, speed, upper, lower force, direction
    body_names: list[str] = field(default_factory=list)

    @property
    def n(self) -> int:
        return self.seg.shape[0]

    def body_index(self, name: str) -> int:
        return self.body_names.index(name)

    def segments(self, name: str) -> np.ndarray:
        """The segments (k, 4) of body ``name`` (a copy)."""
        return self.seg[self.body == self.body_index(name)]

    def body_force(self, name: str) -> np.ndarray:
        """Total force (2,) the disks exert on the segments of body ``name``, N."""
        return self.force[self.body == self.body_index(name)].sum(axis=0)

    def translate_body(self, name: str, dx: float, dy: float) -> None:
        """Move a body by (dx, dy) at once (a placement, not a motion: no work is booked)."""
        sel = self.body == self.body_index(name)
        self.seg[sel] += (dx, dy, dx, dy)


def make_walls(bodies: dict[str, list[tuple[float, float, float, float]]], kn, ks, mu) -> Walls:
    """Walls from ``{body name: [segment (x0, y0, x1, y1), ...]}``, all of one material."""
    segs, owner = [], []
    for b, segments in enumerate(bodies.values()):
        segs.extend(segments)
        owner.extend([b] * len(segments))
    w, nb = len(segs), len(bodies)
    return Walls(
        seg=np.array(segs, np.float64).reshape(w, 4), kn=np.full(w, float(kn)),
        ks=np.full(w, float(ks)), mu=np.full(w, float(mu)), body=np.array(owner, np.int64),
        force=np.zeros((w, 2)), vel=np.zeros((nb, 2)), disp=np.zeros((nb, 2)),
        disp_ref=np.zeros((nb, 2)), servo_axis=np.zeros((nb, 2)), servo_force=np.zeros(nb),
        servo_vmax=np.zeros(nb), cycle=np.zeros((nb, 6)), body_names=list(bodies),
    )


@dataclass
class Contacts:
    rowptr: np.ndarray
    col: np.ndarray
    fs: np.ndarray
    fn: np.ndarray
    kn_p: np.ndarray
    ks_p: np.ndarray
    mu_p: np.ndarray
    wp_count: np.ndarray
    wp_disk: np.ndarray
    wp_wall: np.ndarray
    wp_fs: np.ndarray
    wp_fn: np.ndarray
    bn: np.ndarray
    bs: np.ndarray

    @property
    def bonded(self) -> bool:
        """Whether this scene has contact bonds (the bond arrays are allocated)."""
        return self.bn.shape[0] > 0


def make_contacts(disk_capacity: int, pairs_per_disk: int = 8, wall_pairs: int = 64) -> Contacts:
    """Empty lists with room for ``pairs_per_disk`` pairs a disk and ``wall_pairs`` wall pairs."""
    p = max(pairs_per_disk * disk_capacity, 16)
    return Contacts(
        rowptr=np.zeros(disk_capacity + 1, np.int64), col=np.zeros(p, np.int64),
        fs=np.zeros(p), fn=np.zeros(p), kn_p=np.zeros(p), ks_p=np.zeros(p), mu_p=np.zeros(p),
        wp_count=np.zeros(1, np.int64),
        wp_disk=np.zeros(wall_pairs, np.int64), wp_wall=np.zeros(wall_pairs, np.int64),
        wp_fs=np.zeros(wall_pairs), wp_fn=np.zeros(wall_pairs), bn=np.zeros(0), bs=np.zeros(0),
    )


def _grown(a: np.ndarray, size: int) -> np.ndarray:
    out = np.zeros((size, *a.shape[1:]), a.dtype)
    out[: a.shape[0]] = a
    return out


def grow_disks(d: Disks, c: "Contacts", needed: int) -> None:
    """Double the disk capacity (and the pair list's row pointers) until it holds ``needed``."""
    size = d.capacity
    if size >= needed:
        return
    while size < needed:
        size *= 2
    for name, a in d.arrays().items():
        setattr(d, name, _grown(a, size))
    rowptr = np.full(size + 1, c.rowptr[d.n], np.int64)
    rowptr[: d.n + 1] = c.rowptr[: d.n + 1]
    c.rowptr = rowptr


def grow_pairs(c: Contacts, needed: int) -> None:
    """Double the disk-disk pair capacity until it holds ``needed`` pairs (history kept)."""
    size = c.col.shape[0]
    while size < needed:
        size *= 2
    c.col, c.fs, c.fn = _grown(c.col, size), _grown(c.fs, size), _grown(c.fn, size)
    c.kn_p, c.ks_p, c.mu_p = _grown(c.kn_p, size), _grown(c.ks_p, size), _grown(c.mu_p, size)
    if c.bonded:
        c.bn, c.bs = _grown(c.bn, size), _grown(c.bs, size)


def allocate_bonds(c: Contacts) -> None:
    """Give the pair list its (empty) bond arrays: the scene has bonds from now on."""
    if not c.bonded:
        c.bn, c.bs = np.zeros_like(c.fs), np.zeros_like(c.fs)


def grow_wall_pairs(c: Contacts, needed: int) -> None:
    """Double the disk-wall pair capacity until it holds ``needed`` pairs (history kept)."""
    size = c.wp_disk.shape[0]
    while size < needed:
        size *= 2
    c.wp_disk, c.wp_wall = _grown(c.wp_disk, size), _grown(c.wp_wall, size)
    c.wp_fs, c.wp_fn = _grown(c.wp_fs, size), _grown(c.wp_fn, size)


def disks_from_arrays(n: int, arrays: dict[str, np.ndarray], spare: float = 0.5) -> Disks:
    """Disks from saved per-disk arrays (the first ``n`` rows), with ``spare`` extra capacity."""
    cap = max(int(n * (1.0 + spare)), n + 8)
    arrays = dict(arrays)
    arrays.setdefault("marked", np.zeros(n, np.int64))  # states saved before marking existed
    arrays.setdefault("crushable", np.ones(n, np.int64))
    return Disks(n=n, **{k: _grown(np.asarray(v)[:n], cap) for k, v in arrays.items()})


def walls_from_arrays(arrays: dict[str, np.ndarray], body_names: list[str]) -> Walls:
    arrays = dict(arrays)
    nb = len(body_names)
    arrays.setdefault("servo_axis", np.zeros((nb, 2)))
    arrays.setdefault("servo_force", np.zeros(nb))
    arrays.setdefault("servo_vmax", np.zeros(nb))
    arrays.setdefault("cycle", np.zeros((nb, 6)))
    return Walls(**{k: np.array(v) for k, v in arrays.items()}, body_names=list(body_names))


def contacts_from_arrays(arrays: dict[str, np.ndarray], disk_capacity: int) -> Contacts:
    """Contacts from saved arrays; row pointers extended to the disks' capacity."""
    arrays = dict(arrays)
    for name in ("kn_p", "ks_p", "mu_p"):  # derived: the next rebuild fills them
        arrays.setdefault(name, np.zeros_like(arrays["fs"]))
    for name in ("bn", "bs"):
        arrays.setdefault(name, np.zeros(0))
    c = Contacts(**{k: np.array(v) for k, v in arrays.items()})
    n = c.rowptr.shape[0] - 1
    rowptr = np.full(disk_capacity + 1, c.rowptr[-1], np.int64)
    rowptr[: n + 1] = c.rowptr
    c.rowptr = rowptr
    return c


def permute_disks(d: Disks, c: Contacts, order: np.ndarray, relabel) -> None:
    """Reorder the live disks: new row k holds old disk ``order[k]``. The pair lists are renamed
    with ``relabel`` (kernels.neighbours.relabel_pairs), shear history and bonds kept."""
    n = d.n
    for a in d.arrays().values():
        a[:n] = a[:n][order]
    new_of = np.empty(n, np.int64)
    new_of[order] = np.arange(n)
    rowptr = np.zeros_like(c.rowptr)
    col, source = np.zeros_like(c.col), np.zeros_like(c.col)
    n_pairs = relabel(n, new_of, c.rowptr, c.col, rowptr, col, source)
    rowptr[n + 1:] = rowptr[n]
    c.rowptr, c.col = rowptr, col
    for name in ("fs", "fn") + (("bn", "bs") if c.bonded else ()):
        a = getattr(c, name)
        a[:n_pairs] = a[source[:n_pairs]]
    n_wp = int(c.wp_count[0])
    disk = new_of[c.wp_disk[:n_wp]]
    by = np.lexsort((c.wp_wall[:n_wp], disk))
    c.wp_disk[:n_wp] = disk[by]
    for a in (c.wp_wall, c.wp_fs, c.wp_fn):
        a[:n_wp] = a[:n_wp][by]


def delete_disks(d: Disks, c: Contacts, gone: np.ndarray, relabel) -> None:
    """Remove the live disks where ``gone`` (bool, (n,)) holds; the others keep their order, their
    contacts' shear history and their bonds; the pairs of removed disks go with them."""
    keep = np.flatnonzero(~gone)
    m = len(keep)
    permute_disks(d, c, np.concatenate([keep, np.flatnonzero(gone)]), relabel)
    rows = np.repeat(np.arange(m), np.diff(c.rowptr[: m + 1]))
    stay = c.col[: c.rowptr[m]] < m
    per_pair = ("col", "fs", "fn", "kn_p", "ks_p", "mu_p") + (("bn", "bs") if c.bonded else ())
    for name in per_pair:
        a = getattr(c, name)
        kept = a[: c.rowptr[m]][stay]
        a[: len(kept)] = kept
    c.rowptr[: m + 1] = np.concatenate([[0], np.cumsum(np.bincount(rows[stay], minlength=m))])
    c.rowptr[m + 1:] = c.rowptr[m]
    n_wp = int(c.wp_count[0])
    wstay = c.wp_disk[:n_wp] < m
    for a in (c.wp_disk, c.wp_wall, c.wp_fs, c.wp_fn):
        kept = a[:n_wp][wstay]
        a[: len(kept)] = kept
    c.wp_count[0] = int(wstay.sum())
    d.n = m


def add_body(w: Walls, name: str, segments: list, kn: float, ks: float, mu: float) -> Walls:
    """The walls with a new rigid body ``name`` of ``segments`` appended, at rest (the existing
    segments keep their indices, so the disk-wall history stays valid)."""
    if name in w.body_names:
        raise ValueError(f"a wall body named {name!r} exists already")
    new = make_walls({name: segments}, kn, ks, mu)
    nb = len(w.body_names)
    arrays = {}
    for fld in fields(Walls):
        if fld.name == "body_names":
            continue
        a, b = getattr(w, fld.name), getattr(new, fld.name)
        arrays[fld.name] = np.concatenate([a, b + nb if fld.name == "body" else b])
    return Walls(**arrays, body_names=w.body_names + [name])


def remove_body(w: Walls, c: Contacts, name: str) -> Walls:
    """The walls without body ``name``; its disk-wall pairs are dropped and the others renumbered
    (their order by (disk, wall) is kept, so their history stays valid)."""
    b = w.body_index(name)
    seg_keep = w.body != b
    body_keep = np.arange(len(w.body_names)) != b
    new_index = np.cumsum(seg_keep) - 1
    arrays = {}
    for fld in fields(Walls):
        if fld.name == "body_names":
            continue
        a = getattr(w, fld.name)
        arrays[fld.name] = a[seg_keep] if fld.name in _SEGMENT_FIELDS else a[body_keep]
    arrays["body"] = np.where(arrays["body"] > b, arrays["body"] - 1, arrays["body"])
    n_wp = int(c.wp_count[0])
    stay = seg_keep[c.wp_wall[:n_wp]]
    c.wp_wall[:n_wp] = new_index[c.wp_wall[:n_wp]]
    for a in (c.wp_disk, c.wp_wall, c.wp_fs, c.wp_fn):
        kept = a[:n_wp][stay]
        a[: len(kept)] = kept
    c.wp_count[0] = int(stay.sum())
    return Walls(**arrays, body_names=[n for n in w.body_names if n != name])


_SEGMENT_FIELDS = ("seg", "kn", "ks", "mu", "body", "force")


def forget_contacts(c: Contacts, n: int, disks: np.ndarray) -> None:
    """Zero the shear history of every contact of ``disks`` (rows < n): they are about to be
    replaced or moved."""
    n_pairs = int(c.rowptr[n])
    rows = np.repeat(np.arange(n), np.diff(c.rowptr[: n + 1]))
    gone = np.isin(rows, disks) | np.isin(c.col[:n_pairs], disks)
    c.fs[:n_pairs][gone] = 0.0
    c.fn[:n_pairs][gone] = 0.0
    n_wp = int(c.wp_count[0])
    wgone = np.isin(c.wp_disk[:n_wp], disks)
    c.wp_fs[:n_wp][wgone] = 0.0
    c.wp_fn[:n_wp][wgone] = 0.0
