"""Saved states (recorded samples) as HDF5, never pickle: opening one runs no code.

The root has attrs ``format`` = "crushsim-sample" and ``format_version``. ``/state`` holds the
disk arrays (``disks/<field>``, the first n rows, named as ``crushsim.state.Disks`` names them:
pos, vel, radius, ids, ...; the names of a snapshot's ``disks/``), the walls and their bodies
(``walls/<field>``), the contact lists with their shear history and bonds (``contacts/``), the
energy integrals, and attrs n, step, t, dt0 (the timestep of the initial unbroken assembly,
which converts m/step speeds), e0, d_edits, scenario, crushsim_version; ``/state/notes`` attrs
the construction figures. Every dataset has attrs ``units`` and ``description``
(``crushsim.output.schema``).
"""

import hashlib
import os
from dataclasses import fields
from pathlib import Path

import h5py
import numpy as np

from crushsim import __version__
from crushsim.output import schema
from crushsim.state import (Contacts, Disks, Walls, contacts_from_arrays, disks_from_arrays,
                            walls_from_arrays)


def save_state(path: Path, disks: Disks, walls: Walls, contacts: Contacts, *, step: int,
               t: float, dt0: float, scenario_toml: str, energy: np.ndarray, e0: float,
               d_edits: float = 0.0, notes: dict | None = None,
               dt_crit0: float | None = None) -> None:
    """Write the state; ``energy`` (the budget's integrals), ``e0`` and ``d_edits`` let a resumed
    run carry its energy budget on from this point; ``notes`` (name: number, the figures of the
    construction stages) go to ``/state/notes`` attrs."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    n = disks.n
    partial = path.with_name(path.name + ".partial")  # renamed when complete: never half a file
    with h5py.File(partial, "w") as f:
        f.attrs["format"] = schema.SAMPLE_FORMAT
        f.attrs["format_version"] = schema.FORMAT_VERSION
        g = f.create_group("state")
        g.attrs.update(n=n, step=step, t=t, dt0=dt0, crushsim_version=__version__,
                       scenario=scenario_toml, e0=e0, d_edits=d_edits,
                       dt_crit0=dt_crit0 if dt_crit0 is not None else np.nan)
        g.create_group("notes").attrs.update(notes or {})
        schema.label(g.create_dataset("energy", data=energy), schema.STATE, "energy")
        for name, a in disks.arrays().items():
            schema.label(g.create_dataset(f"disks/{name}", data=a[:n]), schema.DISKS, name)
        for fld in fields(Walls):
            if fld.name != "body_names":
                schema.label(g.create_dataset(f"walls/{fld.name}", data=getattr(walls, fld.name)),
                             schema.WALLS, fld.name)
        g.attrs["body_names"] = walls.body_names
        for name, a in contacts.named_arrays().items():
            schema.label(g.create_dataset(f"contacts/{name}",
                                          data=a[: n + 1] if name == "rowptr" else a),
                         schema.CONTACTS, name)
    os.replace(partial, path)


def load_state(path: Path) -> tuple[Disks, Walls, Contacts, dict]:
    """(disks, walls, contacts, attrs) of a saved state."""
    with h5py.File(path, "r") as f:
        g = f["state"]
        attrs = {k: (v.item() if isinstance(v, np.generic) else v) for k, v in g.attrs.items()}
        disks = disks_from_arrays(int(attrs["n"]), {k: v[()] for k, v in g["disks"].items()})
        walls = walls_from_arrays({k: v[()] for k, v in g["walls"].items()},
                                  [str(b) for b in attrs["body_names"]])
        contacts = contacts_from_arrays({k: v[()] for k, v in g["contacts"].items()},
                                        disks.capacity)
        attrs["energy"] = g["energy"][()]
        attrs["notes"] = dict(g["notes"].attrs) if "notes" in g else {}
        attrs.setdefault("d_edits", 0.0)
        dt_crit0 = float(attrs.get("dt_crit0", np.nan))  # states saved before it was kept
        attrs["dt_crit0"] = dt_crit0 if np.isfinite(dt_crit0) else None
    return disks, walls, contacts, attrs


def file_digest(path: Path) -> str:
    """SHA-256 of a file, to say in each twin which sample it started from."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def sample_scenario_text(path: Path) -> tuple[str | None, str]:
    """(what is wrong with ``path`` as a recorded sample or None, the scenario text it holds):
    a file that HDF5 cannot open (text, empty, truncated), an HDF5 file without ``/state`` (a
    run file, someone else's) or a state that lacks what ``load_state`` reads."""
    path = Path(path)
    try:
        with h5py.File(path, "r") as f:
            if "state" not in f:
                return ("is a run file of `crushsim run`" if "run" in f and "scenario" in f else
                        "is an HDF5 file but not a recorded sample (it has no /state)"), ""
            version = int(f.attrs.get("format_version", 1))
            if version > schema.FORMAT_VERSION:
                return (f"is a recorded sample of format version {version}, written by a newer "
                        f"crushsim (this one reads up to {schema.FORMAT_VERSION}); record it "
                        "again with `crushsim sample`"), ""
            g = f["state"]
            missing = [k for k in ("disks", "walls", "contacts", "energy") if k not in g]
            missing += [k for k in ("n", "step", "t", "dt0", "scenario") if k not in g.attrs]
            if missing:
                return (f"is a recorded sample that lacks {', '.join(missing)} (written by other "
                        "code, or cut short)"), ""
            text = g.attrs["scenario"]
    except OSError as exc:
        return ("is empty" if path.stat().st_size == 0 else
                f"is not a readable HDF5 file ({exc})"), ""
    return None, text.decode() if isinstance(text, bytes) else str(text)
