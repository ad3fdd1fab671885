"""Reading a run file: ``crushsim.open_run(path)``.

``open_run`` checks that ``path`` is a run file of ``crushsim run`` that this version reads
(a clear ``RunFileRefused`` otherwise: a missing file, a file HDF5 cannot open, a recorded
sample, a checkpoint, a newer format; ``RunFileDamaged`` for a history no run writes) and
returns a ``RunFile``::

    import crushsim

    rf = crushsim.open_run("results/oedometer.h5")
    rf.history["top_force"]          # the history, a dict of 1-D arrays (counts as int64)
    rf.history_table()               # the same as a numpy structured array, one row a sample
    rf.units("history/top_force")    # "N"; rf.description(...) says what it is
    rf.stage_names                   # {1: "compression"}: the history's stage codes named
    rf.last_stage                    # the rows of the last stage (the loading)
    snap = rf.snapshot(-1)           # the last snapshot: pos, vel, radius, ids, pairs, fn, ...
    for snap in rf.iter_snapshots(): ...
    rf.events                        # the breakage events table (dict of arrays; {} if none)
    rf.table("events/cycles")        # another table (ballast cycles, pavement passes)
    rf.run["status"], rf.attrs["seed"]   # the /run and /scenario attributes
    rf.sample_path                   # the recorded sample a twin started from (or None)

The file layout is in docs/layout.md; the names, units and descriptions of every dataset in
``crushsim.output.schema``. Files of format version 1 (written before the format was kept)
read the same: their snapshots' flat ``x``, ``y``, ``r``, ... become ``pos``, ``radius``, ...,
and a twin's ``sample`` path is taken as it was written (relative to where the run was
started). A snapshot dict also holds the flat names of version 1 (``x``, ``y``, ``r``, ``vx``,
``vy``, ``id``, ``pair_i``, ``pair_j``, ``wall_i``, ``wall_w``, ``wall_fn``, ``wall_fs``,
``walls``) for code written against them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

import numpy as np

from crushsim.errors import InputError
from crushsim.output import hdf5, schema
from crushsim.scenario import Scenario, loads

BREAKAGE_EVENTS = "events/breakage"


class RunFileRefused(InputError, OSError):
    """``open_run`` cannot read the file: the message says why and what to give instead (an
    input error, and an OSError for callers that skip the files they cannot read)."""


class RunFileDamaged(InputError):
    """A run file whose contents no run writes (its history's time not a number, steps going
    back): a batch over a folder stops on it, as on a scenario text that does not parse."""


@dataclass
class RunFile:
    """One run file, read by ``open_run`` (see the module docstring)."""

    path: Path
    scenario: Scenario
    run: dict  #: the /run attrs (status, steps, timings, a twin's sample, ...)
    history: dict  #: /history: column -> 1-D array (int64 for counts and codes)
    snapshots: int  #: how many snapshots the file holds
    attrs: dict = field(default_factory=dict)  #: the /scenario attrs (toml, seed, name, ...)
    format: str = schema.RUN_FORMAT
    format_version: int = schema.FORMAT_VERSION
    stages: list = field(default_factory=list)  #: (stage code, protocol stage name), in order

    @property
    def protocol(self) -> str:
        return self.scenario.run.protocol

    # --- history -------------------------------------------------------------------------
    def history_table(self) -> np.ndarray:
        """The history as a numpy structured array: one record per history sample, a field
        per column, each of its stored dtype."""
        dtype = [(key, value.dtype) for key, value in self.history.items()]
        n = len(next(iter(self.history.values()))) if self.history else 0
        table = np.zeros(n, dtype=dtype)
        for key, value in self.history.items():
            table[key] = value
        return table

    @property
    def stage_names(self) -> dict[int, str]:
        """Stage code -> the protocol stages it covered (", "-joined, in the order they ran)."""
        names: dict[int, list[str]] = {}
        for code, name in self.stages:
            names.setdefault(code, []).append(name)
        return {code: ", ".join(v) for code, v in names.items()}

    @property
    def last_stage(self) -> dict:
        """History rows of the last stage (the loading)."""
        h = self.history
        if "stage" not in h or not len(h["stage"]):
            return h
        keep = h["stage"] == np.nanmax(h["stage"])
        return {k: v[keep] for k, v in h.items()}

    # --- snapshots, tables -----------------------------------------------------------------
    def snapshot(self, index: int = -1) -> dict[str, np.ndarray]:
        """Snapshot ``index`` (-1: the last) by name (``output.hdf5.read_snapshot``), with its
        ``step`` and ``t``."""
        return hdf5.read_snapshot(self.path, index)

    def iter_snapshots(self) -> Iterator[dict[str, np.ndarray]]:
        """Every snapshot in order."""
        for k in range(self.snapshots):
            yield self.snapshot(k)

    def table(self, name: str) -> dict:
        """The events table ``name`` (e.g. "events/breakage"), {} where the run has none."""
        return hdf5.read_table(self.path, name) or {}

    @property
    def events(self) -> dict[str, np.ndarray]:
        """The breakage events: one row per disk broken (step, t, id, parent, generation, r, x,
        y, P, sigma_t, sigma_max, coordination, mass_removed, mass_added); {} with none."""
        return self.table(BREAKAGE_EVENTS)

    # --- what the datasets are -------------------------------------------------------------
    def dataset_attrs(self, name: str) -> dict:
        """The attrs (units, description, columns) of dataset ``name`` (e.g. "history/t",
        "events/breakage/P", "snapshots/000000/disks/pos")."""
        return hdf5.read_attrs(self.path, name)

    def units(self, name: str) -> str:
        return self.dataset_attrs(name).get("units", "")

    def description(self, name: str) -> str:
        return self.dataset_attrs(name).get("description", "")

    @property
    def sample_path(self) -> Path | None:
        """The recorded sample a twin started from, resolved against the run file's folder
        (against the working folder for a file of format version 1); None for a plain run."""
        sample = self.run.get("sample")
        if not sample:
            return None
        if self.format_version < 2:
            return Path(sample)
        return (self.path.parent / sample).resolve()


def open_run(path) -> RunFile:
    """Read the run file ``path`` (see the module docstring); ``RunFileRefused`` with the
    reason where it is not one this version reads."""
    path = Path(path)
    if not path.is_file():
        raise RunFileRefused(f"{path}: no such run file; give an .h5 file written by "
                             "crushsim run")
    try:
        name, version = hdf5.read_format(path)
    except OSError as exc:
        raise RunFileRefused(f"{path} is not a readable HDF5 file ({exc}); give an .h5 file "
                             "written by crushsim run") from None
    if name == schema.SAMPLE_FORMAT:
        raise RunFileRefused(f"{path} is a recorded sample (crushsim sample), not a run file; "
                             "give the run file of a run that started from it")
    if name == schema.CHECKPOINT_FORMAT:
        raise RunFileRefused(f"{path} is a checkpoint, not a run file; give the run file "
                             "beside its folder")
    if name != schema.RUN_FORMAT:
        raise RunFileRefused(f"{path} is an HDF5 file but not a run file of crushsim run (it "
                             "has no /scenario)")
    if version > schema.FORMAT_VERSION:
        raise RunFileRefused(f"{path} is a run file of format version {version}, written by a "
                             f"newer crushsim (this one reads up to {schema.FORMAT_VERSION}); "
                             "upgrade crushsim")
    attrs = hdf5.read_attrs(path, "scenario")
    run = hdf5.read_run_attrs(path)
    history = hdf5.read_history(path)
    damaged = _damage(history)
    if damaged:
        raise RunFileDamaged(f"{path} is damaged: {damaged}; run it again with --overwrite")
    return RunFile(path=path, scenario=loads(attrs["toml"], source=str(path)), run=run,
                   history=history, snapshots=hdf5.snapshot_count(path),
                   attrs=attrs, format=name, format_version=version,
                   stages=hdf5.read_stages(path))


def _damage(history: dict) -> str:
    """What no run writes in its history ("" if none of it): a time that is not a number,
    steps that go back."""
    t, step = history.get("t", np.zeros(0)), history.get("step", np.zeros(0))
    if not np.isfinite(t).all():
        return "its history's time /history/t holds NaN or inf"
    if (np.diff(step) < 0).any() or not np.isfinite(step).all():
        return "its history's steps /history/step go back or are not numbers"
    if len({len(v) for v in history.values()}) > 1:
        return "its history's columns are of different lengths"
    return ""
