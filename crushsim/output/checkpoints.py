"""Checkpoint files: a ``checkpoints.state_dict`` and where it was taken, in HDF5 (see
crushsim.checkpoints for what they are for). Written under a temporary name and renamed when
complete, so a kill never leaves half a file.

Layout: root attrs ``format`` = "crushsim-checkpoint", ``format_version``, and ``meta``,
``scalars``, ``notes`` (JSON); groups ``disks``, ``walls`` and ``contacts`` (every array of
``crushsim.state``'s dataclasses by field name, at full capacity: the first ``n`` disk rows
are live), ``arrays`` (the step loop's energy, sample, params, iparams) and ``stages/<k.i>``
(the fields of stage k's i-th state dataclass; scalars as JSON attrs). Every dataset has attrs
``units`` and ``description`` (``crushsim.output.schema``)."""

import json
import os
from pathlib import Path

import h5py
import numpy as np

from crushsim.output import schema
from crushsim.output.hdf5 import check_room

_TABLES = {"disks": schema.DISKS, "walls": schema.WALLS, "contacts": schema.CONTACTS,
           "arrays": schema.CHECKPOINT_ARRAYS}


def _plain(value):
    return value.item() if isinstance(value, np.generic) else value


def write_state(path: Path, state: dict, meta: dict) -> None:
    """``state`` (a checkpoints.state_dict) and ``meta`` into ``path``, atomically."""
    partial = path.with_name(path.name + ".partial")
    check_room(path, sum(v.nbytes for part in ("disks", "walls", "contacts", "arrays")
                         for v in state[part].values() if isinstance(v, np.ndarray)),
               "a checkpoint")
    try:
        _write(partial, state, meta)
    except BaseException:
        partial.unlink(missing_ok=True)  # the last whole checkpoint stays as it was
        raise
    os.replace(partial, path)


def _write(partial: Path, state: dict, meta: dict) -> None:
    with h5py.File(partial, "w") as f:
        f.attrs["format"] = schema.CHECKPOINT_FORMAT
        f.attrs["format_version"] = schema.FORMAT_VERSION
        f.attrs["meta"] = json.dumps(meta)
        for part in ("disks", "walls", "contacts", "arrays"):
            g = f.create_group(part)
            for name, value in state[part].items():
                if isinstance(value, np.ndarray):
                    ds = g.create_dataset(name, data=value, compression="gzip" if value.size >
                                          1000 else None,
                                          compression_opts=1 if value.size > 1000 else None)
                    schema.label(ds, _TABLES[part], name)
                else:  # n, body_names
                    g.attrs[name] = json.dumps(value)
        f.attrs["scalars"] = json.dumps({k: _plain(v) for k, v in state["scalars"].items()})
        f.attrs["notes"] = json.dumps({k: _plain(v) for k, v in state["notes"].items()})
        stages = f.create_group("stages")
        for name, obj in state["stages"].items():
            g = stages.create_group(name)
            for key, value in obj.items():
                if isinstance(value, np.ndarray):
                    ds = g.create_dataset(key, data=value)
                    ds.attrs["units"] = schema.STAGE_FIELD_UNITS.get(key, "1")
                    ds.attrs["description"] = (f"field {key!r} of the state of stage "
                                               f"{name.split('.')[0]} (its dataclass "
                                               f"{name.split('.')[1]}: crushsim.stages.saved)")
                else:
                    g.attrs[key] = json.dumps(_plain(value))


def read_state(path: Path) -> tuple[dict, dict]:
    """(state, meta) of a checkpoint file."""
    with h5py.File(path, "r") as f:
        state = {}
        for part in ("disks", "walls", "contacts", "arrays"):
            g = f[part]
            state[part] = {k: ds[()] for k, ds in g.items()}
            state[part].update({k: json.loads(v) for k, v in g.attrs.items()})
        state["scalars"] = json.loads(f.attrs["scalars"])
        state["notes"] = json.loads(f.attrs["notes"])
        state["stages"] = {name: {**{k: ds[()] for k, ds in g.items()},
                                **{k: json.loads(v) for k, v in g.attrs.items()}}
                         for name, g in f["stages"].items()}
        meta = json.loads(f.attrs["meta"])
    return state, meta


def read_meta(path: Path) -> dict:
    with h5py.File(path, "r") as f:
        return json.loads(f.attrs["meta"])
