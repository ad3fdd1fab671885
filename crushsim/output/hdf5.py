"""One HDF5 file per run: writer and readers.

Layout (docs/layout.md has the whole schema; ``crushsim.open_run`` reads it):

``/`` attrs ``format`` = "crushsim-run", ``format_version`` (``schema.FORMAT_VERSION``).
``/scenario``
    attrs ``toml`` (the resolved scenario text), ``crushsim_version`` and every item passed as
    ``attrs`` (seed, name, protocol, ...).
``/history/<key>``
    1-D datasets, resizable (``maxshape=(None,)``), all of the same length: one entry per
    history sample; int64 for counts and codes (``schema.INTEGER_HISTORY``), float64 else. The
    first row fixes the key set. ``/history/stage`` attrs ``stage_codes`` and ``stage_names``:
    the protocol stage each code covered, in the order they ran.
``/snapshots/NNNNNN``
    one group per snapshot, ``N`` the running snapshot index zero-padded to 6 digits; attrs
    ``step`` and ``t`` [s]; groups ``disks``, ``contacts`` (the loaded ones) and ``walls``, one
    dataset per array (``schema.SNAPSHOT``; gzip level 4 above 1000 elements).
``/<table>`` (e.g. ``/events/breakage``)
    columns of equal length, resizable along axis 0; each ``write_table`` call appends rows.

Every dataset has attrs ``units`` and ``description`` (and ``columns`` where its columns are
quantities of their own): ``crushsim.output.schema``.

History rows are buffered and written in blocks, at most ``flush_seconds`` (1 s by default)
apart: writing and flushing one row costs about 5 ms of h5py calls, several times the compiled
work between two rows of a small system. Snapshots, tables and attributes write the pending rows
first and flush at once. A run that is killed leaves a readable file holding everything up to at
most ``flush_seconds`` before the kill; a closed file holds every row.

The file is written under a temporary name, ``in_progress(path)`` (``<name>.h5.partial``), and
renamed into place when the run is over (``close(final=True)``): completed, at its step limit,
unstable or failed, with its ``/run`` status. A run interrupted (Ctrl-C, SIGTERM, a kill, a full
disk) leaves the partial file, which ``--resume`` goes on with; so a file at ``path`` is always
a whole run, and a run started with ``--overwrite`` leaves the file it replaces in place until it
is over.
"""

from __future__ import annotations

import errno
import fcntl
import os
import shutil
import time
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from crushsim import __version__
from crushsim.errors import DiskFull, InputError
from crushsim.output import schema

SNAPSHOTS = "snapshots"
HISTORY = "history"
SCENARIO = "scenario"
GZIP_MIN_SIZE = 1000
GZIP_LEVEL = 4
CHUNK_ROWS = 1024


def _attr_value(key: str, value: Any) -> Any:
    """Convert ``value`` to something h5py stores as an attribute; reject what it cannot."""
    if isinstance(value, (str, bool, int, float, np.generic)):
        return value
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, (list, tuple, np.ndarray)):
        arr = np.asarray(value)
        if arr.dtype.kind in "biuf":
            return arr
        if arr.dtype.kind in "US" or (arr.dtype == object and all(isinstance(v, str) for v in value)):
            return [str(v) for v in value]
    raise TypeError(f"attribute {key!r}: cannot store a value of type {type(value).__name__} in HDF5")


def _python_value(value: Any) -> Any:
    """HDF5 attribute value -> plain Python (str, int, float, bool) or numpy array."""
    if isinstance(value, bytes):
        return value.decode("utf-8")
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray) and value.dtype.kind in "OS":
        return [v.decode("utf-8") if isinstance(v, bytes) else v for v in value.tolist()]
    return value


#: the room a run keeps free on its device, bytes: a run stops (``DiskFull``) before a write
#: would leave less, so that closing its file (the /run attrs, HDF5's metadata) still fits
RESERVE = 1 << 20


def free_bytes(path: Path) -> int:
    """The bytes free on the device of ``path`` (of its nearest existing folder)."""
    folder = Path(path)
    while not folder.exists() and folder.parent != folder:
        folder = folder.parent
    return shutil.disk_usage(folder if folder.is_dir() else folder.parent).free


def check_room(path: Path, nbytes: int, what: str) -> None:
    """DiskFull unless writing ``nbytes`` more next to ``path`` leaves ``RESERVE`` free."""
    free = free_bytes(path)
    if free < nbytes + RESERVE:
        raise DiskFull(f"the device of {path} is full ({free / 1e6:.3g} MB free; writing {what} "
                       f"takes {nbytes / 1e6:.3g} MB, and {RESERVE / 1e6:.3g} MB are kept to "
                       "close the file); free some space or pick another --output")


def is_disk_full(exc: BaseException) -> bool:
    """Whether ``exc`` is the file system saying it has no room (h5py reports it as a
    RuntimeError or OSError whose text holds errno 28)."""
    return (isinstance(exc, OSError) and exc.errno == errno.ENOSPC) or (
        isinstance(exc, (OSError, RuntimeError)) and ("errno = 28" in str(exc)
                                                      or "No space left" in str(exc)))


class RunFileBusy(InputError):
    """Another process is writing the run file."""


def _take_lock(path: Path):
    """An exclusive lock on ``<file>.lock`` beside the run file, held while the returned file
    object stays open. It is taken before the run file is opened: HDF5 truncates a file opened
    for writing before it takes its own lock (and takes none where file locking is off), so a
    second run refused by HDF5 alone would already have emptied the first run's file.

    The holder removes the lock file as it lets go (``_release_lock``), so a lock taken on a
    file opened just before that removal guards nothing (a third run would create and lock a
    new one): a lock is kept only while the name still leads to the file it is on."""
    lock_path = path.with_name(path.name + ".lock")
    while True:
        lock = open(lock_path, "a")
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            lock.close()
            raise RunFileBusy(f"{path} is being written by another crushsim run (it holds "
                              f"{lock_path}); wait for that run to end, or pick another "
                              "--output")
        except OSError:  # a file system without locks: the run goes on unguarded, as before
            return lock
        try:
            if os.stat(lock_path).st_ino == os.fstat(lock.fileno()).st_ino:
                return lock
        except FileNotFoundError:
            pass
        lock.close()  # its holder removed it as we took it: take the one there now


def check_not_busy(path: Path) -> None:
    """RunFileBusy if another process holds the lock of the run file ``path`` now (a check
    before a run begins; the writer takes the lock for itself when it opens the file)."""
    if Path(path).exists():
        _release_lock(_take_lock(Path(path)))


def in_progress(path: Path) -> Path:
    """The name a run file has while it is written: ``<name>.h5.partial`` beside it."""
    path = Path(path)
    return path.with_name(path.name + ".partial")


def _open_locked(path: Path, mode: str, file: Path | None = None):
    """(lock, h5py file): ``file`` (default ``path``) opened in ``mode`` under the lock of the
    run file ``path`` (``_take_lock``)."""
    lock = _take_lock(path)
    try:
        return lock, h5py.File(file or path, mode)
    except BaseException:
        _release_lock(lock)
        raise


def _release_lock(lock) -> None:
    Path(lock.name).unlink(missing_ok=True)
    lock.close()


class RunWriter:
    """Write one run's HDF5 file (see the module docstring for the layout).

    ``RunWriter(path, scenario_toml, attrs, overwrite=False)`` creates the parent folders and
    the file, under its temporary name (``in_progress``); an existing file is refused unless
    ``overwrite=True``. ``close(final=True)`` renames it into place. Use as a context manager.
    """

    def __init__(self, path: Path, scenario_toml: str, attrs: dict | None = None, *,
                 overwrite: bool = False, flush_seconds: float = 1.0):
        self.path = Path(path)
        if self.path.exists() and not overwrite:
            raise FileExistsError(f"{self.path} already exists; pass --overwrite to replace it")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        check_room(self.path, 1 << 16, "a new run file")
        self.full = False  # the device filled up: a DiskFull was raised (see _room)
        self.file_path = in_progress(self.path)  # renamed to path when the run is over
        self._lock, self._file = _open_locked(self.path, "w", self.file_path)
        self._history_keys: tuple[str, ...] | None = None
        self._n_history = 0
        self._pending: list[list[float]] = []
        self._flush_seconds = flush_seconds
        self._last_flush = time.monotonic()
        self._n_snapshots = 0
        self._tables: dict[str, tuple[str, ...]] = {}
        self._stages: list[tuple[int, str]] = []  # (stage code, protocol stage name) seen
        self._stages_written = 0
        self._file.attrs["format"] = schema.RUN_FORMAT
        self._file.attrs["format_version"] = schema.FORMAT_VERSION
        self.set_attrs(SCENARIO, toml=scenario_toml, crushsim_version=__version__, **(attrs or {}))

    # -- history ---------------------------------------------------------------------------

    def append_history(self, row: dict[str, float], stage_name: str = "") -> None:
        """Append one sample to every ``/history/<key>`` dataset; the first row fixes the keys.
        ``stage_name``: the protocol stage under way, kept against the row's ``stage`` code."""
        keys = tuple(row)
        if self._history_keys is None:
            group = self._file.require_group(HISTORY)
            for key in keys:
                ds = group.create_dataset(key, shape=(0,), maxshape=(None,),
                                          dtype="i8" if key in schema.INTEGER_HISTORY else "f8",
                                          chunks=(CHUNK_ROWS,))
                schema.label(ds, schema.HISTORY, key)
            self._history_keys = keys
        elif set(keys) != set(self._history_keys):
            missing = sorted(set(self._history_keys) - set(keys))
            extra = sorted(set(keys) - set(self._history_keys))
            raise ValueError(f"history row keys differ from the first row's: missing {missing}, extra {extra}")
        self._pending.append([float(row[key]) for key in self._history_keys])
        if stage_name and "stage" in row and np.isfinite(row["stage"]):
            seen = (int(row["stage"]), str(stage_name))
            if seen not in self._stages:
                self._stages.append(seen)
        if time.monotonic() - self._last_flush >= self._flush_seconds:
            self.flush()

    def _room(self, nbytes: int, what: str) -> None:
        """Stop (DiskFull) before a write of about ``nbytes`` that would leave less than
        ``RESERVE`` free; once stopped, what closes the file (attrs, the last flush) uses the
        reserve."""
        if not self.full:
            try:
                check_room(self.path, nbytes, what)
            except DiskFull:
                self.full = True
                raise

    def flush(self) -> None:
        """Write the buffered history rows and flush the file to disk."""
        self._room(8 * len(self._pending) * len(self._history_keys or ()) + 8192,
                   "the history rows")
        if self._pending:
            block = np.array(self._pending, np.float64)
            group = self._file[HISTORY]
            n = self._n_history
            for k, key in enumerate(self._history_keys):
                ds = group[key]
                ds.resize((n + len(block),))
                ds[n:] = _column(block[:, k], ds.dtype, key)
            self._n_history = n + len(block)
            self._pending.clear()
        if len(self._stages) > self._stages_written and "stage" in self._file.get(HISTORY, {}):
            ds = self._file[HISTORY]["stage"]
            ds.attrs["stage_codes"] = np.array([c for c, _ in self._stages], np.int64)
            ds.attrs["stage_names"] = [name for _, name in self._stages]
            self._stages_written = len(self._stages)
        self._file.flush()
        self._last_flush = time.monotonic()

    # -- snapshots -------------------------------------------------------------------------

    def write_snapshot(self, step: int, t: float, arrays: dict[str, np.ndarray]) -> None:
        """Write ``/snapshots/NNNNNN`` with attrs ``step``, ``t`` and one dataset per array:
        ``arrays`` named by their schema paths (``disks/pos``) or by their in-memory names
        (``crushsim.books.snapshot_arrays``: x, y, r, pair_i, ...; ``schema.snapshot_datasets``).
        """
        datasets = schema.snapshot_datasets(arrays)
        self._room(sum(v.nbytes for v in datasets.values()) + 8192, "a snapshot")
        group = self._file.require_group(SNAPSHOTS).create_group(f"{self._n_snapshots:06d}")
        group.attrs["step"] = int(step)
        group.attrs["t"] = float(t)
        for name, arr in datasets.items():
            if arr.size > GZIP_MIN_SIZE:
                ds = group.create_dataset(name, data=arr, compression="gzip",
                                          compression_opts=GZIP_LEVEL)
            else:
                ds = group.create_dataset(name, data=arr)
            schema.label(ds, schema.SNAPSHOT, name)
        self._n_snapshots += 1
        self.flush()

    # -- tables ----------------------------------------------------------------------------

    def write_table(self, name: str, rows: dict[str, np.ndarray]) -> None:
        """Append rows to the table ``/<name>`` (one resizable dataset per column).

        All columns of one call must have the same length; the first call fixes the columns and
        their dtypes (later values are cast to them).
        """
        columns = {key: np.asarray(values) for key, values in rows.items()}
        lengths = {key: (arr.shape[0] if arr.ndim else 1) for key, arr in columns.items()}
        if len(set(lengths.values())) > 1:
            raise ValueError(f"table {name!r}: columns of unequal length {lengths}")
        columns = {key: (arr.reshape(1) if arr.ndim == 0 else arr) for key, arr in columns.items()}
        if name not in self._tables:
            if name in self._file:
                raise ValueError(f"table {name!r}: {name} already exists in {self.path}")
            group = self._file.require_group(name)
            for key, arr in columns.items():
                chunks = (CHUNK_ROWS,) + arr.shape[1:]
                ds = group.create_dataset(
                    key, shape=(0,) + arr.shape[1:], maxshape=(None,) + arr.shape[1:], dtype=arr.dtype, chunks=chunks
                )
                schema.label(ds, schema.TABLES.get(name, {}), key)
            self._tables[name] = tuple(columns)
        elif set(columns) != set(self._tables[name]):
            raise ValueError(f"table {name!r}: columns {sorted(columns)} differ from {sorted(self._tables[name])}")
        group = self._file[name]
        n_new = next(iter(lengths.values()), 0)
        for key, arr in columns.items():
            ds = group[key]
            n = ds.shape[0]
            ds.resize((n + n_new,) + ds.shape[1:])
            ds[n:] = arr
        self.flush()

    # -- checkpoints: what the file holds, and cutting it back to that ------------------------

    @classmethod
    def reopen(cls, path: Path, *, flush_seconds: float = 1.0) -> RunWriter:
        """Open an existing run file to go on writing it: the interrupted one (``in_progress``),
        or one at ``path`` itself (written before runs had a temporary name); ``truncate`` then
        sets where."""
        self = cls.__new__(cls)
        self.path = Path(path)
        self.full = False
        working = in_progress(self.path)
        self.file_path = working if working.exists() or not self.path.exists() else self.path
        self._lock, self._file = _open_locked(self.path, "r+", self.file_path)
        version = int(self._file.attrs.get("format_version", 1))
        if version != schema.FORMAT_VERSION:  # going on would mix two layouts in one file
            self._file.close()
            _release_lock(self._lock)
            raise InputError(f"{self.path} is a run file of format version {version}, this "
                             f"crushsim writes version {schema.FORMAT_VERSION}: it cannot go "
                             "on writing it; run it again with --overwrite")
        self._history_keys, self._n_history, self._pending = None, 0, []
        self._flush_seconds, self._last_flush = flush_seconds, time.monotonic()
        self._n_snapshots, self._tables = 0, {}
        stage = self._file.get(f"{HISTORY}/stage")
        codes = stage.attrs.get("stage_codes", []) if stage is not None else []
        names = stage.attrs.get("stage_names", []) if stage is not None else []
        self._stages = [(int(c), _python_value(n)) for c, n in zip(codes, names)]
        self._stages_written = len(self._stages)
        return self

    def counts(self) -> dict:
        """What the file holds (all pending rows written): history rows and their keys in order,
        snapshots, and the rows and columns of each table."""
        self.flush()
        return {"history": self._n_history, "history_keys": list(self._history_keys or ()),
                "snapshots": self._n_snapshots,
                "tables": {name: [list(cols), int(self._file[name][cols[0]].shape[0])]
                           for name, cols in self._tables.items()}}

    def truncate(self, counts: dict) -> None:
        """Cut the file back to ``counts`` (from ``counts()``): later history rows, snapshots,
        table rows and tables are removed, and writing goes on from there."""
        f = self._file
        keys = tuple(counts["history_keys"])
        if HISTORY in f and not keys:
            del f[HISTORY]
            self._stages, self._stages_written = [], 0  # named again as the rows come
        for key in keys:
            f[HISTORY][key].resize((counts["history"],))
        self._history_keys, self._n_history, self._pending = (keys or None), counts["history"], []
        for name in _snapshot_names(f)[counts["snapshots"]:]:
            del f[SNAPSHOTS][name]
        self._n_snapshots = counts["snapshots"]
        for name in _tables_in(f):
            if name not in counts["tables"]:
                del f[name]
        self._tables = {}
        for name, (cols, rows) in counts["tables"].items():
            for key in cols:
                ds = f[name][key]
                ds.resize((rows,) + ds.shape[1:])
            self._tables[name] = tuple(cols)
        self.flush()

    # -- attributes, closing ---------------------------------------------------------------

    def set_attrs(self, group: str, **attrs) -> None:
        """Set attributes on ``group`` (created if needed) and flush."""
        g = self._file.require_group(group)
        for key, value in attrs.items():
            g.attrs[key] = _attr_value(key, value)
        self.flush()

    def close(self, final: bool = False) -> None:
        """Flush and close the file; ``final`` (the run is over): rename it into place. Then
        release its lock. Idempotent."""
        if self._file.id.valid:
            self.flush()
            self._file.close()
        if final and self.file_path != self.path and self.file_path.exists():
            os.replace(self.file_path, self.path)
        if not self._lock.closed:
            _release_lock(self._lock)

    def __enter__(self) -> RunWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close(final=exc[0] is None)


def _column(values: np.ndarray, dtype: np.dtype, key: str) -> np.ndarray:
    """A block of history ``values`` (float64) as the column's ``dtype``: a count column
    (int64) takes only whole numbers."""
    if dtype.kind != "i":
        return values
    whole = np.isfinite(values) & (values == np.round(values))
    if not whole.all():
        raise ValueError(f"history column {key!r} is a count (int64) but got "
                         f"{values[~whole][0]!r}")
    return values.astype(np.int64)


# -- readers -------------------------------------------------------------------------------


def file_format(f: h5py.File) -> tuple[str, int]:
    """(format, format_version) of an open crushsim file; files written before the format was
    kept read as version 1, their format told by their groups."""
    version = int(f.attrs.get("format_version", 1))
    name = _python_value(f.attrs.get("format", ""))
    if not name:
        name = (schema.SAMPLE_FORMAT if "state" in f else
                schema.CHECKPOINT_FORMAT if "meta" in f.attrs else
                schema.RUN_FORMAT if SCENARIO in f else "")
    return name, version


def read_format(path: Path) -> tuple[str, int]:
    """(format, format_version) of the file ``path`` (see ``file_format``)."""
    with h5py.File(path, "r") as f:
        return file_format(f)


def read_history(path: Path) -> dict[str, np.ndarray]:
    """All ``/history`` datasets as stored: int64 for counts and codes, float64 else (empty
    dict when the run wrote none)."""
    with h5py.File(path, "r") as f:
        if HISTORY not in f:
            return {}
        return {key: ds[()] for key, ds in f[HISTORY].items()}


def _tables_in(f: h5py.File) -> list[str]:
    """Names of the tables ``write_table`` made: groups of resizable datasets outside history
    and snapshots."""
    found = []

    def visit(name, obj):
        if (isinstance(obj, h5py.Group) and name.split("/")[0] not in (HISTORY, SNAPSHOTS)
                and len(obj) and all(isinstance(v, h5py.Dataset) and v.maxshape[0] is None
                                     for v in obj.values())):
            found.append(name)

    f.visititems(visit)
    return found


def _snapshot_names(f: h5py.File) -> list[str]:
    return sorted(f[SNAPSHOTS]) if SNAPSHOTS in f else []


def snapshot_count(path: Path) -> int:
    """Number of snapshots in the file."""
    with h5py.File(path, "r") as f:
        return len(_snapshot_names(f))


def snapshot_datasets(group: h5py.Group) -> dict[str, np.ndarray]:
    """The datasets of one snapshot group by schema path (``disks/pos``, ...); a snapshot of
    format version 1 (flat ``x``, ``y``, ``r``, ...) is converted to them."""
    found: dict[str, np.ndarray] = {}
    group.visititems(lambda name, obj: found.__setitem__(name, obj[()])
                     if isinstance(obj, h5py.Dataset) else None)
    if any("/" in name for name in found):
        return found
    return schema.snapshot_datasets(
        {k: v for k, v in found.items() if k in schema.LEGACY_SNAPSHOT})


def read_snapshot(path: Path, index: int = -1) -> dict[str, np.ndarray]:
    """Arrays of snapshot ``index`` (Python indexing, -1 = last) by name (``pos``, ``vel``,
    ``radius``, ``ids``, ``pairs``, ``fn``, ``wp_disk``, ``seg``, ...; ``schema.flat_snapshot``,
    which also gives the flat names of format 1: ``x``, ``y``, ``r``, ``pair_i``, ``walls``,
    ...), plus ``step`` and ``t`` as floats."""
    with h5py.File(path, "r") as f:
        names = _snapshot_names(f)
        if not -len(names) <= index < len(names):
            raise IndexError(f"{path}: snapshot index {index} out of range ({len(names)} snapshots)")
        group = f[SNAPSHOTS][names[index]]
        snap: dict[str, Any] = schema.flat_snapshot(snapshot_datasets(group))
        snap["step"] = float(group.attrs["step"])
        snap["t"] = float(group.attrs["t"])
        return snap


def read_attrs(path: Path, group: str) -> dict:
    """Attributes of ``group`` as plain Python values (KeyError naming the group if absent)."""
    with h5py.File(path, "r") as f:
        if group not in f:
            raise KeyError(f"{path}: no group {group!r}")
        return {key: _python_value(value) for key, value in f[group].attrs.items()}


def read_run_attrs(path: Path) -> dict:
    """The ``/run`` attributes of a run file, {} while it has none (a run still going, or
    killed: they are written when it ends)."""
    try:
        return read_attrs(path, "run")
    except KeyError:
        return {}


def read_stages(path: Path) -> list[tuple[int, str]]:
    """(stage code, protocol stage name) of the history's ``stage`` column, in the order the
    stages ran ([] where the run has none, or was written before they were kept)."""
    with h5py.File(path, "r") as f:
        stage = f.get(f"{HISTORY}/stage")
        if stage is None:
            return []
        codes = stage.attrs.get("stage_codes", [])
        names = _python_value(stage.attrs.get("stage_names", np.array([], dtype="S1")))
        return [(int(c), str(n)) for c, n in zip(codes, names)]


def read_table(path: Path, name: str) -> dict[str, np.ndarray] | None:
    """The columns of table ``/<name>`` (written by ``RunWriter.write_table``), or None."""
    with h5py.File(path, "r") as f:
        if name not in f:
            return None
        return {key: ds[()] for key, ds in f[name].items()}
