"""The file schema: what every dataset of a run file, a recorded sample and a checkpoint is.

Each dataset is written with two attributes, ``units`` (SI: m, m/s, rad/s, N, N m, N/m, J, kg,
kg m^2, Pa, s; ``1`` for a dimensionless number, a count, a code, an id or a row index) and
``description``; a 2-D array whose columns are quantities of their own also has ``columns``
(their names). Each file's root has ``format`` (``crushsim-run``, ``crushsim-sample`` or
``crushsim-checkpoint``) and ``format_version`` (``FORMAT_VERSION``). Files written before the
version was kept (version 1) are read through ``legacy_snapshot``; docs/layout.md describes
the layout as a whole.

One set of names for the disks, contacts and walls in every kind of file: the names of the
``crushsim.state`` fields (``pos`` (n, 2), ``vel`` (n, 2), ``radius``, ``ids``, ...). A snapshot
holds ``disks/``, ``contacts/`` and ``walls/`` groups as a recorded sample's ``/state`` and a
checkpoint do; the snapshot's contacts are the loaded ones only (``pairs``, ``fn``, ``fs``,
``wp_*``), where a sample and a checkpoint hold the whole neighbour list.
"""

from __future__ import annotations

import numpy as np

FORMAT_VERSION = 2
RUN_FORMAT = "crushsim-run"
SAMPLE_FORMAT = "crushsim-sample"
CHECKPOINT_FORMAT = "crushsim-checkpoint"

#: the description of a dataset the schema does not know (a test finds none in a real file)
UNDESCRIBED = "not described (add it to crushsim.output.schema)"

XY = ("x", "y")

# --- the disks: one row per disk (crushsim.state.Disks) ---------------------------------------
#: name: (units, description[, columns])
DISKS = {
    "pos": ("m", "centre of each disk", XY),
    "vel": ("m/s", "velocity of each disk's centre", ("vx", "vy")),
    "force": ("N", "contact force on each disk in the last step (walls included)", ("fx", "fy")),
    "spin": ("rad/s", "angular velocity, counter-clockwise positive"),
    "torque": ("N m", "torque on each disk in the last step"),
    "radius": ("m", "disk radius"),
    "mass": ("kg", "real mass, the one gravity acts on (a disk of unit thickness, 1 m)"),
    "inertial_mass": ("kg", "mass resisting acceleration (the real mass unless density "
                      "scaling raised it)"),
    "inertia": ("kg m^2", "moment of inertia of the inertial mass, m_i r^2 / 2"),
    "kn": ("N/m", "normal spring stiffness of the disk"),
    "ks": ("N/m", "shear spring stiffness of the disk"),
    "mu": ("1", "friction coefficient of the disk"),
    "coord": ("1", "contacts carrying force (walls included)"),
    "wcoord": ("1", "contacts with walls carrying force"),
    "ids": ("1", "disk id, unique over the run (fragments take new ids)"),
    "generation": ("1", "generation: 0 for an original disk, a fragment's is its parent's + 1"),
    "parent": ("1", "id of the disk this one is a fragment of, -1 for an original disk"),
    "pos_ref": ("m", "centre at the last neighbour-list build", XY),
    "pmax": ("N", "largest normal contact force of the last step"),
    "pdir": ("1", "unit direction of that force", XY),
    "strength": ("Pa", "tensile strength sigma_max (inf where the disk never breaks)"),
    "born": ("1", "step the disk was made"),
    "util": ("1", "sigma_t / sigma_max at the last check (0 where the disk may not break)"),
    "marked": ("1", "1 for a disk of a marked strip or grid (inherited by fragments)"),
    "crushable": ("1", "1 for a disk that may break, 0 for one that never does"),
}

# --- the walls: segments grouped into rigid bodies (crushsim.state.Walls) ---------------------
SEG = ("x0", "y0", "x1", "y1")
WALLS = {
    "seg": ("m", "wall segments, end points (x0, y0) and (x1, y1)", SEG),
    "kn": ("N/m", "normal stiffness of each segment"),
    "ks": ("N/m", "shear stiffness of each segment"),
    "mu": ("1", "friction coefficient of each segment"),
    "body": ("1", "index of the rigid body each segment belongs to (in body_names)"),
    "force": ("N", "force of the disks on each segment in the last step", ("fx", "fy")),
    "vel": ("m/s", "prescribed velocity of each body", ("vx", "vy")),
    "disp": ("m", "displacement of each body since the start", ("dx", "dy")),
    "disp_ref": ("m", "displacement of each body at the last neighbour-list build",
                 ("dx", "dy")),
    "servo_axis": ("1", "unit axis into the sample of each servoed body (0: no servo)", XY),
    "servo_force": ("N", "servo target force along the axis"),
    "servo_vmax": ("m/s", "servo speed cap"),
    "cycle": ("1", "cyclic loading of each body: axis (unit), speed (m/s, 0 = off), upper and "
              "lower force (N), direction (+1 loading, -1 unloading)",
              ("axis_x", "axis_y", "speed", "upper", "lower", "direction")),
}

# --- the contacts of a recorded sample (Contacts.named_arrays) and of a checkpoint -------------
CONTACTS = {
    "rowptr": ("1", "row pointers of the half pair list (CSR): disk i's pairs are "
               "col[rowptr[i]:rowptr[i+1]]"),
    "col": ("1", "second disk (row) of each disk-disk pair of the neighbour list"),
    "fs": ("N", "shear force of each disk-disk pair, along the tangent"),
    "fn": ("N", "elastic normal force of each disk-disk pair (negative: a bond in tension)"),
    "mr": ("N m", "rolling moment of each disk-disk pair on its first disk"),
    "bn": ("N", "bond normal (tensile) strength of each pair (0: unbonded)"),
    "bs": ("N", "bond shear strength of each pair"),
    "kn_p": ("N/m", "normal stiffness of each pair (the disks' springs in series)"),
    "ks_p": ("N/m", "shear stiffness of each pair"),
    "mu_p": ("1", "friction coefficient of each pair (the smaller of the two)"),
    "wp_count": ("1", "number of disk-wall pairs in the wp_* arrays"),
    "wp_disk": ("1", "disk (row) of each disk-wall pair"),
    "wp_wall": ("1", "wall segment (row of the walls) of each disk-wall pair"),
    "wp_fs": ("N", "shear force of each disk-wall pair"),
    "wp_fn": ("N", "normal force of each disk-wall pair"),
    "wp_mr": ("N m", "rolling moment of each disk-wall pair"),
    "hist": ("1", "history row of each disk-disk pair; columns H_* of crushsim.kernels.layout "
             "(shear force N, normal force N, rolling moment N m, bond strengths N)"),
    "mat": ("1", "materials of each disk-disk pair; columns M_* of crushsim.kernels.layout "
            "(kn N/m, ks N/m, mu)", ("kn", "ks", "mu")),
    "wp_hist": ("1", "history row of each disk-wall pair, the columns of hist"),
}

# --- a snapshot: /snapshots/NNNNNN/{disks,contacts,walls}/<name> ------------------------------
SNAPSHOT = {
    **{f"disks/{k}": DISKS[k] for k in ("pos", "vel", "spin", "radius", "ids", "generation",
                                        "parent", "marked", "crushable")},
    "contacts/pairs": ("1", "the two disks (rows of disks/) of each loaded disk-disk contact",
                       ("i", "j")),
    "contacts/fn": ("N", "normal force of each loaded contact (negative: a bond in tension)"),
    "contacts/fs": ("N", "shear force of each loaded contact, along the tangent"),
    "contacts/wp_disk": ("1", "disk (row of disks/) of each loaded disk-wall contact"),
    "contacts/wp_wall": ("1", "wall segment (row of walls/seg) of each loaded disk-wall contact"),
    "contacts/wp_fn": ("N", "normal force of each loaded disk-wall contact"),
    "contacts/wp_fs": ("N", "shear force of each loaded disk-wall contact"),
    "walls/seg": WALLS["seg"],
}

#: the snapshot arrays as ``crushsim.books.snapshot_arrays`` names them in memory, and as
#: files of format version 1 stored them (flat): name -> (dataset, column or None)
LEGACY_SNAPSHOT = {
    "x": ("disks/pos", 0), "y": ("disks/pos", 1), "vx": ("disks/vel", 0),
    "vy": ("disks/vel", 1), "spin": ("disks/spin", None), "r": ("disks/radius", None),
    "id": ("disks/ids", None), "generation": ("disks/generation", None),
    "parent": ("disks/parent", None), "marked": ("disks/marked", None),
    "crushable": ("disks/crushable", None), "pair_i": ("contacts/pairs", 0),
    "pair_j": ("contacts/pairs", 1), "fn": ("contacts/fn", None), "fs": ("contacts/fs", None),
    "wall_i": ("contacts/wp_disk", None), "wall_w": ("contacts/wp_wall", None),
    "wall_fn": ("contacts/wp_fn", None), "wall_fs": ("contacts/wp_fs", None),
    "walls": ("walls/seg", None),
}
_WIDTH = {"disks/pos": 2, "disks/vel": 2, "contacts/pairs": 2}


def snapshot_datasets(arrays: dict) -> dict[str, np.ndarray]:
    """The datasets of a snapshot (``SNAPSHOT`` paths) from ``arrays``, named either by those
    paths or by their in-memory (format 1) names (``LEGACY_SNAPSHOT``: x and y become
    disks/pos, ...). ValueError for a name the schema does not know, or a vector given by
    one component."""
    out: dict[str, np.ndarray] = {}
    parts: dict[str, dict[int, np.ndarray]] = {}
    for name, value in arrays.items():
        if name in SNAPSHOT:
            out[name] = np.asarray(value)
        elif name in LEGACY_SNAPSHOT:
            path, column = LEGACY_SNAPSHOT[name]
            if column is None:
                out[path] = np.asarray(value)
            else:
                parts.setdefault(path, {})[column] = np.asarray(value)
        else:
            raise ValueError(f"snapshot array {name!r} is not in the file schema "
                             "(crushsim.output.schema.SNAPSHOT)")
    for path, columns in parts.items():
        if len(columns) != _WIDTH[path] or len({c.shape for c in columns.values()}) != 1:
            given = [k for k, (p, _) in LEGACY_SNAPSHOT.items() if p == path]
            raise ValueError(f"snapshot: {path} needs {' and '.join(given)} of one length")
        out[path] = np.column_stack([columns[k] for k in range(_WIDTH[path])])
    return out


def flat_snapshot(datasets: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """A snapshot's datasets by their names (``pos``, ``radius``, ``pairs``, ``seg``, ...) and,
    for code written against format 1, by the flat names of then (``x``, ``y``, ``r``,
    ``pair_i``, ``walls``, ...), which are views or copies of the same arrays."""
    snap = {path.split("/")[-1]: value for path, value in datasets.items()}
    for name, (path, column) in LEGACY_SNAPSHOT.items():
        if path in datasets:
            value = datasets[path]
            snap[name] = value if column is None else np.ascontiguousarray(value[:, column])
    return snap


# --- /history/<column> ------------------------------------------------------------------------
_ENERGY = "energy budget (crushsim.books), since the start of the run"
HISTORY = {
    "step": ("1", "step number"),
    "t": ("s", "simulated time"),
    "dt": ("s", "timestep"),
    "dt_crit": ("s", "critical timestep of the assembly"),
    "n_disks": ("1", "number of disks"),
    "coordination": ("1", "mean number of force-carrying contacts per disk, walls included"),
    "unbalanced_ratio": ("1", "mean unbalanced force over mean contact force"),
    "e_kin": ("J", "kinetic energy, translation and rotation"),
    "e_kin_rot": ("J", "rotational kinetic energy"),
    "e_strain": ("J", "energy in the contact springs (normal, shear, rolling)"),
    "w_boundary": ("J", f"work done by the walls and the driven disk on the disks; {_ENERGY}"),
    "w_gravity": ("J", f"work done by gravity; {_ENERGY}"),
    "d_friction": ("J", f"dissipated by contact sliding; {_ENERGY}"),
    "d_damping": ("J", f"dissipated by local damping; {_ENERGY}"),
    "d_viscous": ("J", f"dissipated by viscous contact damping; {_ENERGY}"),
    "d_bonds": ("J", f"spring energy released by contact bonds as they broke; {_ENERGY}"),
    "d_rolling": ("J", f"dissipated by rolling slip; {_ENERGY}"),
    "d_breakage": ("J", f"kinetic and strain energy taken out by breakage; {_ENERGY}"),
    "d_edits": ("J", f"energy taken out by construction edits (disks or walls removed); "
                f"{_ENERGY}"),
    "energy_error": ("1", "energy budget closure error over the energy that entered"),
    "n_gen0": ("1", "disks of generation 0 (original disks)"),
    "n_gen1": ("1", "disks of generation 1"),
    "n_gen2": ("1", "disks of generation 2"),
    "n_gen3plus": ("1", "disks of generation 3 or higher"),
    "n_broken": ("1", "disks broken so far"),
    "mass_removed": ("kg", "real mass the fragments lost so far"),
    "mass_added": ("kg", "inertial mass density scaling added so far"),
    "n_bonds": ("1", "contact bonds intact"),
    "bonds_lost": ("1", "contact bonds broken so far"),
    # the studies' columns (crushsim/protocols, each module's docstring)
    "stage": ("1", "stage code of the protocol (0: the sample's preparation, 1: the loading, "
              "2: the ring shear's shearing); attributes stage_codes and stage_names name the "
              "protocol stages each code covered"),
    "top_force": ("N", "force of the disks on the top wall, compressive positive"),
    "bottom_force": ("N", "force of the disks on the bottom wall, compressive positive"),
    "top_y": ("m", "height of the top wall (its base)"),
    "strain": ("1", "axial strain of the sample, compression positive"),
    "void_ratio": ("1", "void ratio of the sample (exact disk areas)"),
    "void_ratio_upper": ("1", "void ratio of the upper half of the sample"),
    "void_ratio_lower": ("1", "void ratio of the lower half of the sample"),
    "inertial_number": ("1", "inertial number of the loading, with the inertial mass's density"),
    "shear_displacement": ("m", "shear displacement"),
    "shear_force": ("N", "force the disks put on the moving part against its motion"),
    "normal_force": ("N", "normal force on the platen or top wall"),
    "sigma": ("Pa", "normal stress (force over the box length x 1 m)"),
    "tau": ("Pa", "shear stress (force over the box length x 1 m)"),
    "tau_over_sigma": ("1", "shear over normal stress: the mobilised friction"),
    "porosity_left": ("1", "porosity of the left half of the shear box"),
    "porosity_right": ("1", "porosity of the right half of the shear box"),
    "n_outside": ("1", "disks that left the box (must stay 0)"),
    "porosity": ("1", "porosity of the sheared layer (exact disk areas)"),
    "friction": ("1", "shear over normal force: the mobilised friction coefficient"),
    "fractal_dimension": ("1", "fractal dimension D of the count law N(R > r) ~ r^-D (NaN "
                          "with fewer than three sizes)"),
    "sigma_target": ("Pa", "confining stress the side walls are servoed to"),
    "sigma_xx": ("Pa", "horizontal stress (mean of the side walls)"),
    "sigma_yy": ("Pa", "vertical stress (top wall)"),
    "deviator": ("Pa", "deviator stress sigma_yy - sigma_xx"),
    "sin_phi": ("1", "sine of the mobilised friction angle, deviator / (sigma_yy + sigma_xx)"),
    "width": ("m", "distance between the side walls"),
    "axial_strain": ("1", "axial strain, compression positive"),
    "volumetric_strain": ("1", "area change over the area at the start of the shear, "
                          "compression positive"),
    "penetration": ("m", "pile penetration"),
    "tip_force": ("N", "upward force of the disks on the pile tip"),
    "shaft_force": ("N", "upward force of the disks on the pile shaft"),
    "pile_force": ("N", "tip plus shaft force"),
    "pile_side_force": ("N", "horizontal force of the disks on the shaft, both sides as "
                        "magnitudes"),
    "settlement": ("m", "settlement of the footing"),
    "footing_force": ("N", "upward force of the disks on the footing"),
    "footing_pressure": ("Pa", "footing force over its width x 1 m"),
    "cycle": ("1", "load cycle under way, from 1"),
    "sleeper_disp": ("m", "the sleepers' base below the reference level"),
    "sleeper_force": ("N", "upward force of the disks on the three sleepers"),
    "sleeper_force_1": ("N", "upward force of the disks on sleeper 1"),
    "sleeper_force_2": ("N", "upward force of the disks on sleeper 2"),
    "sleeper_force_3": ("N", "upward force of the disks on sleeper 3"),
    "permanent_deformation": ("m", "sleeper_disp at the end of the last completed cycle"),
    "pass": ("1", "wheel pass under way (0: the seating pass)"),
    "wheel_x": ("m", "x of the wheel's centre"),
    "wheel_y": ("m", "y of the wheel's centre"),
    "wheel_load": ("N", "vertical force of the asphalt on the wheel"),
    "surface_settlement": ("m", "mean drop of the asphalt's top row since the first pass began"),
    "shear_strain": ("1", "shear strain of the layer"),
}

#: history columns that are counts, codes or step numbers: stored as int64
INTEGER_HISTORY = frozenset({"step", "n_disks", "n_gen0", "n_gen1", "n_gen2", "n_gen3plus",
                             "n_broken", "n_bonds", "bonds_lost", "stage", "n_outside", "cycle",
                             "pass"})

# --- the events tables ------------------------------------------------------------------------
TABLES = {
    "events/breakage": {
        "step": ("1", "step of the break"),
        "t": ("s", "time of the break"),
        "id": ("1", "id of the disk that broke"),
        "parent": ("1", "id of its parent (-1 for an original disk)"),
        "generation": ("1", "its generation"),
        "r": ("m", "its radius"),
        "x": ("m", "x of its centre"),
        "y": ("m", "y of its centre"),
        "P": ("N", "the largest normal contact force on it"),
        "sigma_t": ("Pa", "its tensile stress (Brazilian test)"),
        "sigma_max": ("Pa", "its tensile strength"),
        "coordination": ("1", "its force-carrying contacts (as the breakage rule counts them)"),
        "mass_removed": ("kg", "real mass lost by the break"),
        "mass_added": ("kg", "inertial mass density scaling added to the fragments"),
    },
    "events/cycles": {
        "cycle": ("1", "load cycle completed"),
        "step": ("1", "step at its end"),
        "permanent_deformation": ("m", "sleeper displacement at its end, the force back to 0"),
        "max_disp": ("m", "largest sleeper displacement in it"),
        "n_broken": ("1", "disks broken so far"),
    },
    "events/passes": {
        "pass": ("1", "wheel pass"),
        "force": ("N", "wheel force of the pass"),
        "step": ("1", "step the pass began"),
        "n_broken": ("1", "breaks in the pass"),
        "surface_settlement": ("m", "surface settlement at its end"),
        "break_depth": ("m", "mean depth below the base surface of the fragments made in the "
                        "pass (NaN with none)"),
    },
}

# --- a recorded sample: /state --------------------------------------------------------------
STATE = {"energy": ("J", "the energy budget's running integrals since the start (in the order "
                    "of crushsim.kernels.layout: boundary work, gravity work, friction, "
                    "damping, viscous, bonds, rolling)", ("w_boundary", "w_gravity",
                    "d_friction", "d_damping", "d_viscous", "d_bonds", "d_rolling"))}

# --- a checkpoint ------------------------------------------------------------------------------
CHECKPOINT_ARRAYS = {
    "energy": STATE["energy"],
    "sample": ("1", "instantaneous sample of the last kernel call (crushsim.kernels.layout: "
               "energies J, force sums N, counts)"),
    "params": ("1", "the step loop's float parameters (crushsim.kernels.layout; SI units)"),
    "iparams": ("1", "the step loop's integer parameters and switches "
                "(crushsim.kernels.layout)"),
}


def describe(table: dict, name: str) -> dict:
    """The attributes (units, description and, where it has them, columns) of ``name`` in
    ``table``; unknown names get ``UNDESCRIBED``."""
    units, description, *columns = table.get(name, ("", UNDESCRIBED))
    attrs = {"units": units, "description": description}
    if columns:
        attrs["columns"] = list(columns[0])
    return attrs


def label(obj, table: dict, name: str) -> None:
    """Write ``describe(table, name)`` on the HDF5 object ``obj``."""
    for key, value in describe(table, name).items():
        obj.attrs[key] = value


#: units of the array fields of the stages' state dataclasses (the others are numbers, kept
#: as JSON attrs): pavement's ``top_row`` (disk ids), travel's ``start`` (body positions)
STAGE_FIELD_UNITS = {"top_row": "1", "start": "m"}
