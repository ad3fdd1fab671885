"""What a run refuses before it writes anything: an output that would collide with a file of its
own or of the user's, and a recorded sample that does not belong to the scenario.

A run file ``<stem>.h5`` has sidecars under its stem, beside it: its log ``<stem>.log``, the
XDMF ``<stem>.xdmf``, the checkpoint folder ``<stem>.checkpoints/``, the lock
``<stem>.h5.lock`` and the figures ``<stem>_<figure>.png`` (``run --twins`` adds
``<stem>_unbreakable.h5`` and the sample ``<stem>_sample.h5``, each with sidecars of its own).
``check_output`` refuses, before the log is opened (so a refused run neither creates nor appends
it):

- an output that is a folder, whose folder is a file, or whose folder cannot be written;
- an output that is the recorded sample the run starts from;
- an output that exists, unless ``--overwrite`` or ``--resume``;
- a sidecar path taken by something that cannot be one (a folder where the log or the XDMF
  goes, a file where the checkpoint folder goes), or by a file of the same name that crushsim did
  not write (a user's ``<stem>.xdmf``, ``<stem>_snapshot.png``, ``<stem>.log``), unless
  ``--overwrite``;
- ``<stem>.h5`` beside ``<stem>.hdf5``: they would share every sidecar.

``check_sample`` reads a ``--sample`` file before the run uses it: a file that is not HDF5
(text, empty, truncated), an HDF5 file that is not a recorded sample (a run file, someone
else's), and a sample recorded for another protocol, box, disks or walls are refused, with a
message that blames the sample, never the output.

Every refusal is an ``InputError`` (exit status 2) naming the option, the path and the fix.
"""

from __future__ import annotations

import os
import re
import tomllib
from pathlib import Path

from crushsim.errors import InputError

#: what a run file's name may end in: its log, XDMF sidecar, checkpoint folder and figures
#: take its stem, so any other ending could name one of them (or the file itself)
RUN_FILE_SUFFIXES = (".h5", ".hdf5")
#: the tables of a scenario that a recorded sample fixes: a run from it must have the same
SAMPLE_TABLES = ("box", "disks", "walls", "periodic")
#: the first line of a log crushsim wrote (progress.Reporter): time, then "crushsim <version>"
LOG_START = re.compile(rb"\d{4}-\d\d-\d\d \d\d:\d\d:\d\d crushsim ")


class OutputRefused(InputError):
    """The output path, or a sidecar of it, is in the way (the message says how)."""


class SampleRefused(InputError):
    """The ``--sample`` file cannot start this scenario (the message says why)."""


def run_file_name(path: Path, option: str = "--output") -> Path:
    """``path`` as given, refused unless it names an HDF5 file (.h5, .hdf5)."""
    path = Path(path)
    if path.suffix.lower() not in RUN_FILE_SUFFIXES:
        raise OutputRefused(
            f"{option} {path}: the file crushsim writes must end in .h5 (or .hdf5): its log, "
            f"XDMF sidecar, checkpoint folder and figures go beside it under its stem "
            f"({path.with_suffix('.log').name}, ...); give a name like "
            f"{path.with_suffix('.h5')}")
    return path


def sidecars(path: Path, protocol: str | None = None, plots: bool = True) -> dict[str, Path]:
    """What a run into ``path`` writes beside it, by what it is: "log", "xdmf", "checkpoints",
    "lock", "partial" (the run file while it is written) and, with ``plots``, each figure of
    the study ``protocol`` by its file name."""
    from crushsim.checkpoints import folder_of
    from crushsim.output.plots import figure_names

    out = {"log": path.with_suffix(".log"), "xdmf": path.with_suffix(".xdmf"),
           "checkpoints": folder_of(path), "lock": path.with_name(path.name + ".lock"),
           "partial": path.with_name(path.name + ".partial")}
    if plots:
        out.update({name: path.with_name(name) for name in figure_names(protocol, path.stem)})
    return out


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.exists() and b.exists() and os.path.samefile(a, b)
    except OSError:
        return False


def _writable_folder(path: Path, option: str) -> None:
    """The folder of ``path`` is (or can be made) a folder crushsim may write into."""
    existing = path.parent
    while not existing.exists():
        if existing.parent == existing:
            break
        existing = existing.parent
    if existing.exists() and not existing.is_dir():
        raise OutputRefused(f"{option} {path}: {existing} is a file, not a folder; give a path "
                            "in a folder (or remove that file)")
    if existing.exists() and not os.access(existing, os.W_OK | os.X_OK):
        raise OutputRefused(f"{option} {path}: cannot write into {existing} (permission "
                            "denied); pick another folder")
    if path.is_dir():
        raise OutputRefused(f"{option} {path}: is a folder; give a file in it, e.g. "
                            f"{path / 'run.h5'}")


def _room_for_a_run(path: Path, option: str) -> None:
    """The device of ``path`` has room for a run to begin: twice what it keeps free to close
    its file (crushsim.output.hdf5.RESERVE)."""
    from crushsim.output.hdf5 import RESERVE, free_bytes

    free = free_bytes(path)
    if free < 2 * RESERVE:
        raise OutputRefused(f"{option} {path}: its device has {free / 1e6:.3g} MB free, less than "
                            f"the {2 * RESERVE / 1e6:.3g} MB a run needs to begin; free some "
                            "space or pick another --output")


def _own_log(log: Path) -> bool:
    with open(log, "rb") as f:
        first = f.read(200)
    return not first or LOG_START.match(first) is not None


def _foreign(kind: str, side: Path, path: Path) -> bool:
    """Whether the existing file ``side`` (the sidecar ``kind`` of ``path``) is not crushsim's."""
    from crushsim.output import plots, xdmf

    try:
        if kind == "log":
            return not _own_log(side)
        if kind == "xdmf":
            return not xdmf.written_by_crushsim(side, path)
        if side.suffix == ".png":
            return not plots.written_by_crushsim(side)
    except OSError:
        return True
    return False


def check_output(path: Path, *, overwrite: bool = False, resume: bool = False,
                 protocol: str | None = None, plots: bool = True, sample: Path | None = None,
                 option: str = "--output") -> None:
    """Refuse (OutputRefused) a run into ``path`` that would lose or change a file unasked or
    collide with its own sidecars (see the module docstring). ``resume``: an existing run file
    is gone on with, and its sidecars are its own."""
    path = Path(path)
    run_file_name(path, option)
    _writable_folder(path, option)
    if sample is not None and _same_file(path, Path(sample)):
        raise OutputRefused(f"{option} {path} is the --sample the run starts from: the run "
                            "would write over it; give another --output")
    for suffix in RUN_FILE_SUFFIXES:
        other = path.with_suffix(suffix)
        if other.suffix != path.suffix and other.exists():
            raise OutputRefused(f"{option} {path}: {other} is beside it, and the two would share "
                                f"the log, XDMF, checkpoints and figures under the stem "
                                f"{path.stem!r}; pick another --output name")
    _room_for_a_run(path, option)
    from crushsim.output.hdf5 import in_progress

    working = in_progress(path)
    if working.exists() and not (overwrite or resume):
        raise OutputRefused(f"{working} holds an interrupted run into {path}; pass --resume to "
                            "go on with it or --overwrite to begin again")
    exists = path.exists()
    if exists and not (overwrite or resume):
        raise OutputRefused(f"{path} already exists; pass --overwrite to replace it"
                            + (" or --resume to go on with it" if option == "--output" else ""))
    if exists:
        from crushsim.output.hdf5 import check_not_busy
        from crushsim.output.states import sample_scenario_text

        check_not_busy(path)  # another run writing it: refused before anything is touched
        if path.is_file() and sample_scenario_text(path)[0] is None:
            raise OutputRefused(f"{option} {path} is a recorded sample (runs start from it), "
                                "not a run file: --overwrite replaces run files only; delete it "
                                "yourself or pick another --output")
    for kind, side in sidecars(path, protocol, plots).items():
        if kind == "checkpoints":
            if side.exists() and not side.is_dir():
                raise OutputRefused(f"{option} {path}: {side} is a file, where the run keeps "
                                    "its checkpoints; move it away or pick another --output")
            continue
        if side.is_dir():
            what = {"log": "log", "xdmf": "xdmf", "lock": "lock",
                    "partial": "file while it runs"}.get(kind, "figure")
            raise OutputRefused(f"{option} {path}: {side} is a folder, where the run writes its "
                                f"{what}; move it away or pick another --output")
        ours = resume and exists  # a run gone on with: what is beside it is its own
        if side.is_file() and not (overwrite or ours) and _foreign(kind, side, path):
            raise OutputRefused(f"{option} {path}: {side} exists and crushsim did not write it "
                                f"(the run would {'append to' if kind == 'log' else 'replace'} "
                                "it); move it away, pick another --output, or pass --overwrite")


def check_sample_output(path: Path, *, overwrite: bool = False) -> None:
    """Refuse (OutputRefused) ``crushsim sample -o path`` where it would lose a file unasked:
    an existing sample (unless ``overwrite``), a folder in the way, a log not crushsim's."""
    path = Path(path)
    run_file_name(path)
    _writable_folder(path, "--output")
    from crushsim.output.states import sample_scenario_text

    _room_for_a_run(path, "--output")
    if path.exists() and not overwrite:
        raise OutputRefused(f"{path} already exists; pass --overwrite to replace it")
    if path.is_file() and sample_scenario_text(path)[0] == "is a run file of `crushsim run`":
        raise OutputRefused(f"--output {path} is a run file of `crushsim run`, not a recorded "
                            "sample: --overwrite replaces samples only; delete it yourself or "
                            "pick another --output")
    log = path.with_suffix(".log")
    if log.is_dir():
        raise OutputRefused(f"--output {path}: {log} is a folder, where the log goes; move it "
                            "away or pick another --output")
    if log.is_file() and not overwrite and _foreign("log", log, path):
        raise OutputRefused(f"--output {path}: {log} exists and crushsim did not write it (the "
                            "run would append to it); move it away, pick another --output, or "
                            "pass --overwrite")


# --- memory ------------------------------------------------------------------------------------

#: what a run takes besides its disks: the interpreter, numpy, numba and h5py, bytes
BASE_MEMORY = 300 << 20


def machine_memory() -> int | None:
    """The bytes of memory this process may use: the machine's, or its control group's limit
    where that is lower; None where neither can be read."""
    found = []
    try:
        found.append(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        pass
    for limit in ("/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"):
        try:
            text = Path(limit).read_text().strip()
        except OSError:
            continue
        if text.isdigit():
            found.append(int(text))
    return min(found) if found else None


def memory_estimate(sc) -> int:
    """The bytes a run of ``sc`` takes, about: scenario.BYTES_PER_DISK a disk of [disks]
    count, and BASE_MEMORY."""
    from crushsim.scenario import BYTES_PER_DISK

    return BASE_MEMORY + sc.disks.count * BYTES_PER_DISK


def check_memory(sc) -> None:
    """Refuse (InputError) a run that would need more memory than the machine has, before it
    allocates any: naming the estimate and the machine's figure."""
    need, have = memory_estimate(sc), machine_memory()
    if have is not None and need > have:
        raise InputError(f"[disks] count = {sc.disks.count}: the run would need about "
                         f"{need / 1e9:.3g} GB of memory, more than the {have / 1e9:.3g} GB "
                         "this machine lets it have; lower [disks] count, or run it on a "
                         "larger machine")


# --- the sample --------------------------------------------------------------------------------

def _sample_fix(sample: Path) -> str:  # noqa: ARG001
    return ("give a *_sample.h5 file written by `crushsim sample`, or record one with "
            "`crushsim sample <scenario>`")


def sample_scenario(sample: Path) -> dict:
    """The scenario (TOML as a dict) a recorded sample was recorded for; SampleRefused if
    ``sample`` is not a readable recorded sample."""
    from crushsim.output.states import sample_scenario_text

    sample = Path(sample)
    where = f"--sample {sample}"
    if not sample.is_file():
        raise SampleRefused(f"{where}: no such file; record one with `crushsim sample "
                            "<scenario>`")
    problem, text = sample_scenario_text(sample)
    if problem is not None:
        raise SampleRefused(f"{where} {problem}; {_sample_fix(sample)}")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SampleRefused(f"{where}: the scenario it holds is not TOML ({exc}); "
                            f"{_sample_fix(sample)}") from None


def check_sample(sc, sample: Path) -> None:
    """Refuse (SampleRefused) a recorded sample that cannot start ``sc``: unreadable, not a
    sample, or recorded for another protocol, box, disks, walls or periodicity."""
    from crushsim.scenario import dump, show

    recorded = sample_scenario(sample)
    where = f"--sample {sample}"
    fix = ("record a sample of this scenario (`crushsim sample <scenario>`), or run the "
           "scenario it was recorded for")
    was = recorded.get("run", {}).get("protocol")
    if was != sc.run.protocol:
        raise SampleRefused(f"{where} was recorded for run.protocol = {was!r}, and the scenario "
                            f"has run.protocol = {sc.run.protocol!r}; {fix}")
    now = tomllib.loads(dump(sc))
    for table in SAMPLE_TABLES:
        a, b = recorded.get(table), now.get(table)
        if a == b:
            continue
        if a is None or b is None:
            had = "has a" if a is not None else "has no"
            raise SampleRefused(f"{where} was recorded for a scenario that {had} [{table}] "
                                f"table, and this one {'has none' if b is None else 'has one'};"
                                f" {fix}")
        key = next(k for k in sorted({*a, *b}) if a.get(k) != b.get(k))
        raise SampleRefused(f"{where} was recorded for [{table}] {key} = {show(a.get(key))}, "
                            f"and the scenario has [{table}] {key} = {show(b.get(key))}; {fix}")
