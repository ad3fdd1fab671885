"""Scenario files: TOML text -> frozen dataclasses, checked once, the TOML key in every message.

All quantities are SI (m, kg, s, N); disks are 2D with unit thickness L = 1 m. Required tables
([run], [box], [disks]) must be in the file; settings tables ([walls], [numerics], [settle],
[output]) are filled with defaults when left out; mode tables ([gravity], [damping], [viscous])
are None when left out, which switches that feature off, and present (even empty) means on with
the defaults; a study's table ([oedometer]) is required exactly when run.protocol names it, and
its fields are declared by the study (crushsim.study: the registry).

    [run]       name ^[A-Za-z0-9_.-]+$, protocol a registered study (both required), seed >= 0 = 0
    [box]       width, height > 0 [m] (required)
    [disks]     count in [1, 10^7], radius > 0 [m, mean] (both required); radius_spread in [0, 0.5] = 0
                (radii uniform in radius*(1 +- spread)); density = 2500 [kg/m^3];
                kn = 1e8, ks = 1e8 [N/m]; mu = 0.7
    [walls]     kn = 1e9, ks = 1e9 [N/m]; mu = 0.7
    [gravity]   g = 9.8 [m/s^2], acting in -y
    [damping]   alpha in [0, 1) = 0.7 (local non-viscous damping, F -= alpha*|F|*sign(v))
    [viscous]   beta_n in [0, 1) = 0.05 (normal dashpot, fraction of critical damping)
    [contact]   one sub-model per mode: normal = "linear"; tangential = "coulomb"; damping =
                "viscous" | "none" (default: "viscous" with a [viscous] table, which "viscous"
                needs and "none" refuses); rolling = "none" | "spring" (rolling_friction =
                0.1, rolling_stiffness = 1.0: k_r = 1.0 k_s r^2);
                bonds = "contact" | "none" (the pavement's asphalt bonds)
    [breakage]  sigma_ref = 3e6 [Pa], r_ref = 1e-3 [m], size_exponent = 1, weibull_modulus (optional),
                max_coordination = 3, count_walls = true, check_every = 1, fragment_delay = 100
                [steps], min_radius_over_radius = 0.4, conserve_mass = false, mass_scaling = false,
                mass_scaling_dt = 1.0
    [periodic]  (no keys) the x axis is periodic with period [box] width (a periodic study's
                only: ring_shear, simple_shear)
    [numerics]  safety in (0, 1] = 0.2 (dt = safety*dt_crit); dt [s] (fixed; default automatic);
                skin_over_radius = 0.5 [mean radii]; max_overlap_over_radius in (0, 1] = 1.0
                (of the smaller radius); max_energy_error = 0.05 (relative budget closure error);
                threads = 0 (above PARALLEL_MIN_DISKS disks; 0: numba's, or one thread where a
                trial within the kernel call finds it faster; the results do not depend on it)
    [settle]    ratio = 1e-3 (mean unbalanced / mean contact force at quiescence);
                max_steps = 5000000, check_every = 1000 [steps]; beta_n in [0, 1) = 0 (a normal
                dashpot while settling only); alpha in [0, 1) (local damping while settling
                only; left out: [damping] alpha); gravity_factor in [1, 100] = 1 (gravity
                times this while the sample is deposited, then settled again under g)
    [output]    history_every = 200, snapshot_every = 20000, checkpoint_every = 100000 (0: none)
                [steps]
    [<study>]   the study's own table, named as run.protocol: its keys are documented in its
                module of crushsim/protocols (and `crushsim check` lists them resolved)

A speed is a string with a unit, "1e-7 m/step" or "0.025 m/s"; m/step is converted once with
the timestep of the initial unbroken assembly (Speed.per_second). Each field's metadata holds
its doc (meaning, unit) and checks (ge/gt/le/lt bounds, choices, pattern); one small builder
walks dataclasses.fields. Dataclasses made in Python (dataclasses.replace) are not re-checked;
loads(dump(sc)) checks them.
"""

import difflib
import math
import operator
import re
import tomllib
from dataclasses import MISSING, dataclass, field, fields, replace
from pathlib import Path
from typing import Any, get_args

import numpy as np
import tomli_w

import crushsim.kernels.layout as L
from crushsim.errors import InputError
from crushsim.study import registry

SPEED_UNITS = ("m/step", "m/s")
DENSEST_PACKING = math.pi / (2.0 * math.sqrt(3.0))  # 0.9069: hexagonal packing of equal disks
NAME_PATTERN = r"[A-Za-z0-9_.-]+"
SPEED_EXAMPLE = 'write e.g. "1e-7 m/step" or "0.025 m/s"'
#: the largest integer a key takes: a 64-bit integer, what the kernels and run files hold
MAX_INTEGER = 2**63 - 1
#: the longest run name: it names the output files (a file name has at most 255 bytes)
MAX_NAME_LENGTH = 100
#: the most disks a scenario may ask for
MAX_DISKS = 10_000_000
#: the memory a run takes per disk of [disks] count, bytes: its disk, contact and wall arrays at
#: their starting capacity (measured: 1.5 kB), with room for the neighbour lists and buffers
BYTES_PER_DISK = 2048
#: the smallest timestep, s: below it a run could not move (1e12 steps a simulated second)
MIN_TIMESTEP = 1e-12
#: the deepest nesting of tables and arrays in a scenario (its tables hold values, one deep)
MAX_DEPTH = 8
#: the largest scenario file, bytes: a scenario is a page of text
MAX_FILE_BYTES = 1 << 20
#: the slowest speed of each unit, and why: slower, a run could never end (its step budget is
#: no longer a number)
SLOWEST = {"m/step": (1e-15, "a wall would take over 1e12 steps to move a millimetre"),
           "m/s": (1e-12, "a wall would take over 1e9 s of simulated time to move a "
                          "millimetre")}


class ScenarioError(InputError):
    """A scenario defect. The message is one line: source, table and key, value, and the fix."""


class _Problem(Exception):
    """A defect found while reading; loads() prefixes the source name and re-raises."""


def key(doc: str, default: Any = MISSING, **checks: Any) -> Any:
    """A table field: its doc (meaning, unit) and checks (ge, gt, le, lt, choices, pattern).
    A study's table (crushsim/protocols) is made of these too."""
    return field(default=default, metadata={"doc": doc, **checks})


_key = key


_SPEED_RE = re.compile(r"\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*")


@dataclass(frozen=True)
class Speed:
    """A loading speed: ``value`` > 0 in ``unit`` ("m/step" or "m/s")."""
    value: float
    unit: str

    def __post_init__(self) -> None:
        if self.unit not in SPEED_UNITS:
            raise ValueError(f"unknown unit {self.unit!r}; allowed units: {', '.join(SPEED_UNITS)}")
        if not (math.isfinite(self.value) and self.value > 0):
            raise ValueError(f"speed must be a finite number > 0, got {self.value!r}")
        slowest, why = SLOWEST[self.unit]
        if self.value < slowest:
            raise ValueError(f"speed must be at least {slowest:g} {self.unit} (slower, {why}); "
                             f"{SPEED_EXAMPLE}")

    @classmethod
    def parse(cls, text: str) -> "Speed":
        """Speed from its TOML form "<number> <unit>"; ValueError saying the fix otherwise."""
        m = _SPEED_RE.fullmatch(text)
        if m is None:
            raise ValueError(f"not a speed; {SPEED_EXAMPLE}")
        if not m[2]:
            raise ValueError(f"a speed needs a unit; {SPEED_EXAMPLE}")
        return cls(float(m[1]), m[2])

    def per_second(self, dt0: float) -> float:
        """Speed in m/s; m/step is divided by dt0 (s), the timestep of the initial assembly."""
        if self.unit == "m/s":
            return self.value
        if not dt0 > 0:
            raise ValueError(f"dt0 must be > 0 to convert {self} to m/s, got {dt0!r}")
        return self.value / dt0

    def __str__(self) -> str:
        return f"{self.value!r} {self.unit}"


@dataclass(frozen=True)
class Run:
    """[run]: what to run."""
    name: str = _key("run name, used in output file names", pattern=NAME_PATTERN)
    protocol: str = _key("loading protocol: a study's name", choices=lambda: tuple(registry()))
    seed: int = _key("random seed of the initial packing", 0, ge=0)


@dataclass(frozen=True)
class Box:
    """[box]: the container, its lower left corner at the origin."""
    width: float = _key("inner width of the box, m", gt=0.0)
    height: float = _key("inner height of the box, m", gt=0.0)


@dataclass(frozen=True)
class Disks:
    """[disks]: the initial sample and the disk material."""
    count: int = _key("number of disks", ge=1)
    radius: float = _key("mean disk radius, m", gt=0.0)
    radius_spread: float = _key("radii uniform in radius*(1 +- spread)", 0.0, ge=0.0, le=0.5)
    density: float = _key("disk density, kg/m^3", 2500.0, gt=0.0)
    kn: float = _key("disk normal stiffness, N/m", 1e8, gt=0.0)
    ks: float = _key("disk shear stiffness, N/m", 1e8, ge=0.0)
    mu: float = _key("disk friction coefficient", 0.7, ge=0.0)


@dataclass(frozen=True)
class Walls:
    """[walls]: wall material."""
    kn: float = _key("wall normal stiffness, N/m", 1e9, gt=0.0)
    ks: float = _key("wall shear stiffness, N/m", 1e9, ge=0.0)
    mu: float = _key("wall friction coefficient", 0.7, ge=0.0)


@dataclass(frozen=True)
class Gravity:
    """[gravity]: gravity acting in -y; left out means no gravity."""
    g: float = _key("gravitational acceleration, m/s^2, acting in -y", 9.8, ge=0.0)


@dataclass(frozen=True)
class Damping:
    """[damping]: local non-viscous damping, F -= alpha*|F|*sign(v); left out means none."""
    alpha: float = _key("local damping coefficient", 0.7, ge=0.0, lt=1.0)


@dataclass(frozen=True)
class Viscous:
    """[viscous]: viscous dashpot on the normal contact force; left out means none."""
    beta_n: float = _key("normal dashpot, fraction of critical damping", 0.05, ge=0.0, lt=1.0)


@dataclass(frozen=True)
class Contact:
    """[contact]: the contact law as one named sub-model per physical mode (kernels.layout
    MODELS), and the constants of those that have some."""
    normal: str = _key("normal law: 'linear' (a spring, no tension)", "linear",
                       choices=tuple(L.MODELS["normal"]))
    tangential: str = _key("tangential law: 'coulomb' (an incremental spring capped at mu fn)",
                           "coulomb", choices=tuple(L.MODELS["tangential"]))
    damping: str | None = _key(
        "contact damping: 'viscous' (the [viscous] normal dashpot) or 'none'; left out: "
        "'viscous' where the file has a [viscous] table, 'none' otherwise", None,
        choices=tuple(L.MODELS["damping"]))
    rolling: str = _key("rolling resistance: 'none' or 'spring' (an elastic-plastic rolling "
                        "spring)", "none", choices=tuple(L.MODELS["rolling"]))
    rolling_friction: float = _key(
        "rolling friction mu_r: the rolling moment is capped at mu_r * rolling radius * fn",
        0.1, ge=0.0)
    rolling_stiffness: float = _key(
        "rolling stiffness k_r = rolling_stiffness * k_s * (rolling radius)^2", 1.0, gt=0.0)
    bonds: str = _key("contact bonds: 'contact' (where a study makes them: the pavement's "
                      "asphalt) or 'none' (the study's bonds are left out)", "contact",
                      choices=tuple(L.MODELS["bonds"]))

    def models(self, viscous: "Viscous | None") -> dict[str, str]:
        """The sub-model of each mode in force; damping left out follows the [viscous] table."""
        chosen = {mode: getattr(self, mode) for mode in L.MODELS}
        chosen["damping"] = self.damping or ("viscous" if viscous is not None else "none")
        return chosen


@dataclass(frozen=True)
class Periodic:
    """[periodic]: the x axis is periodic with period [box] width; left out: not periodic."""


@dataclass(frozen=True)
class Numerics:
    """[numerics]: timestep, neighbour list and stability limits."""
    safety: float = _key("timestep = safety * critical timestep", 0.2, gt=0.0, le=1.0)
    dt: float | None = _key("fixed timestep, s (left out: automatic; below 1e-12 s a run could "
                             "not move)", None, ge=MIN_TIMESTEP)
    skin_over_radius: float = _key("neighbour-list skin, in mean radii", 0.5, gt=0.0)
    max_overlap_over_radius: float = _key(
        "overlap beyond this fraction of the smaller radius stops the run", 1.0, gt=0.0, le=1.0)
    max_energy_error: float = _key(
        "relative energy-budget closure error that stops the run", 0.05, gt=0.0)
    threads: int = _key("threads for the contact and update passes of systems large enough to "
                        "gain from them (0: numba's, or one where a trial within the kernel call "
                        "finds one faster); results do not depend on it", 0, ge=0)


@dataclass(frozen=True)
class Settle:
    """[settle]: settling under gravity to quiescence."""
    ratio: float = _key("quiescent when mean unbalanced / mean contact force < ratio", 1e-3, gt=0.0)
    max_steps: int = _key("most steps spent settling", 5_000_000, ge=1)
    check_every: int = _key("steps between quiescence checks", 1000, ge=1)
    beta_n: float = _key("normal contact dashpot while settling only, fraction of critical "
                         "damping (0: none; [viscous] sets the whole run's)", 0.0, ge=0.0,
                         lt=1.0)
    alpha: float | None = _key("local damping while settling only (left out: [damping] alpha; "
                               "0: none)", None, ge=0.0, lt=1.0)
    gravity_factor: float = _key(
        "gravity multiplied by this while the sample is deposited (its first settling) only, "
        "after which it settles again under [gravity] g (1: no boost)", 1.0, ge=1.0, le=100.0)


@dataclass(frozen=True)
class Output:
    """[output]: how often the writers run."""
    history_every: int = _key("steps between history samples", 200, ge=1)
    snapshot_every: int = _key("steps between particle snapshots", 20_000, ge=1)
    checkpoint_every: int = _key("steps between checkpoints, which `run --resume` continues "
                                 "from (0: none)", 100_000, ge=0)


@dataclass(frozen=True)
class Breakage:
    """[breakage]: disks break as in a Brazilian test; left out: unbreakable."""
    sigma_ref: float = _key("tensile strength of a disk of radius r_ref, Pa", 3e6, gt=0.0)
    r_ref: float = _key("reference radius of sigma_ref, m", 1e-3, gt=0.0)
    size_exponent: float = _key("b in sigma_max = sigma_ref * (r / r_ref)^-b", 1.0, ge=0.0)
    weibull_modulus: float | None = _key(
        "Weibull modulus of the strength scatter (left out: no scatter)", None, gt=0.0)
    max_coordination: int = _key("only disks with at most this many contacts may break", 3, ge=0)
    count_walls: bool = _key("wall contacts count in the coordination number", True)
    check_every: int = _key("steps between breakage checks", 1, ge=1)
    fragment_delay: int = _key(
        "steps a fragment must exist before it may break (the load redistributes after a split)",
        100, ge=0)
    min_radius_over_radius: float = _key(
        "comminution limit: disks smaller than this times [disks] radius do not break", 0.4,
        ge=0.0, lt=1.0)
    conserve_mass: bool = _key(
        "scale fragment density by 6/5 so the fragments keep the parent's mass "
        "(default: they keep 5/6 of it, as the source model)", False)
    mass_scaling: bool = _key(
        "density scaling: raise the inertial mass of fragments whose critical timestep would "
        "fall below mass_scaling_dt times the initial one (gravity keeps acting on their real "
        "mass)", False)
    mass_scaling_dt: float = _key(
        "with mass_scaling, the critical timestep it holds, as a fraction of the initial one "
        "(1: the initial; 1/3: fragments may lower it threefold before it acts)", 1.0, gt=0.0,
        le=1.0)


def _table(kind: str, doc: str, cls: type | None = None) -> Any:
    """A Scenario field: kind is required, settings (default cls()), mode or protocol (None)."""
    md = {"kind": kind, "doc": doc}
    if kind == "required":
        return field(metadata=md)
    if kind == "settings":
        return field(default_factory=cls, metadata=md)
    return field(default=None, metadata=md)


@dataclass(frozen=True)
class Scenario:
    """A fully resolved scenario: one attribute per TOML table."""
    run: Run = _table("required", "run name, protocol and seed")
    box: Box = _table("required", "box width and height, m")
    disks: Disks = _table("required", "disk count, mean radius (m) and material")
    walls: Walls = _table("settings", "wall stiffness and friction", Walls)
    gravity: Gravity | None = _table("mode", "gravity; left out means none")
    damping: Damping | None = _table("mode", "local damping; left out means none")
    viscous: Viscous | None = _table("mode", "viscous contact damping; left out means none")
    contact: Contact = _table("settings", "the contact sub-models", Contact)
    breakage: Breakage | None = _table("mode", "disk breakage; left out means unbreakable")
    periodic: Periodic | None = _table("mode", "periodic x axis; left out means walls only")
    numerics: Numerics = _table("settings", "timestep and stability limits", Numerics)
    settle: Settle = _table("settings", "settling to quiescence", Settle)
    output: Output = _table("settings", "history and snapshot intervals", Output)
    #: the study's own table, [<run.protocol>] (the registry's ``Study.table``); read it by the
    #: study's name, ``sc.oedometer``, which is None for every other study's name
    study: Any = field(default=None, metadata={"kind": "study", "doc": "the study's table"})

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_") or name not in registry():
            raise AttributeError(f"a Scenario has no table {name!r}")
        return self.study if name == self.run.protocol else None

    def with_table(self, name: str, table: Any) -> "Scenario":
        """This scenario with table ``name`` (a settings, mode or the study's table) replaced."""
        if name == self.run.protocol:
            return replace(self, study=table)
        return replace(self, **{name: table})


def periodic_needed(sc: Scenario) -> str | None:
    """The message for a study whose strip is periodic in x (its table's ``check``) when the
    file has no [periodic] table; None when it has one."""
    if sc.periodic is None:
        return (f"run.protocol = {sc.run.protocol!r} needs a [periodic] table (the strip is "
                "periodic in x); add [periodic]")
    return None


def tables() -> dict[str, type]:
    """Every table a scenario file may hold and its class: the general ones, then each study's
    (its name: [oedometer])."""
    out = {f.name: _base(f.type) for f in fields(Scenario) if f.name != "study"}
    return out | {name: study.table for name, study in registry().items()}


def table_names(sc: Scenario) -> list[str]:
    """The names of the tables ``sc`` has (the study's under its name), in file order."""
    return [f.name if f.name != "study" else sc.run.protocol for f in fields(Scenario)]


def table_of(sc: Scenario, name: str) -> Any:
    return sc.study if name == sc.run.protocol else getattr(sc, name)


_BOUNDS = {"ge": (operator.ge, ">="), "gt": (operator.gt, ">"),
           "le": (operator.le, "<="), "lt": (operator.lt, "<")}


def _base(tp: Any) -> Any:
    """The type inside ``X | None``; X itself otherwise."""
    args = [a for a in get_args(tp) if a is not type(None)]
    return args[0] if args else tp


def _show(value: Any) -> str:
    """A value as one short line, booleans as TOML writes them."""
    if isinstance(value, bool):
        return "true" if value else "false"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


show = _show  # for the messages of other modules


def _suggest(word: str, options: list[str], fmt: str, label: str) -> str:
    close = difflib.get_close_matches(word, options, n=1)
    if close:
        return f"did you mean {fmt.format(close[0])}?"
    return f"valid {label}: " + ", ".join(fmt.format(o) for o in options)


def _range_text(md: dict) -> str:
    lo = next((k for k in ("ge", "gt") if k in md), None)
    hi = next((k for k in ("le", "lt") if k in md), None)
    if lo and hi:
        left, right = "[" if lo == "ge" else "(", "]" if hi == "le" else ")"
        return f"in {left}{md[lo]:g}, {md[hi]:g}{right}"
    k = lo or hi
    return f"{_BOUNDS[k][1]} {md[k]:g}"


def _value(f: Any, value: Any, where: str) -> Any:
    """Convert and check one TOML value for dataclass field f; where is "[table] key"."""
    tp, md = _base(f.type), f.metadata
    shown = f"{where} = {_show(value)}"
    if tp is Speed:
        if not isinstance(value, str):
            raise _Problem(f"{shown}: a speed is a string with a unit; {SPEED_EXAMPLE}")
        try:
            return Speed.parse(value)
        except ValueError as e:
            raise _Problem(f"{shown}: {e}") from None
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise _Problem(f"{shown}: expected a number ({md['doc']})")
        value = float(value)
        if not math.isfinite(value):
            raise _Problem(f"{shown}: must be a finite number ({md['doc']})")
    elif tp is int and (isinstance(value, bool) or not isinstance(value, int)):
        raise _Problem(f"{shown}: expected an integer ({md['doc']})")
    elif tp is int and abs(value) > MAX_INTEGER:
        raise _Problem(f"{shown}: must be at most 2^63 - 1 = {MAX_INTEGER} in size (a 64-bit "
                       f"integer, what the kernels and the run files hold; {md['doc']})")
    elif tp is bool and not isinstance(value, bool):
        raise _Problem(f"{shown}: expected true or false ({md['doc']})")
    elif tp is str and not isinstance(value, str):
        raise _Problem(f"{shown}: expected a string ({md['doc']})")
    if any(k in md and not op(value, md[k]) for k, (op, _) in _BOUNDS.items()):
        raise _Problem(f"{shown}: must be {_range_text(md)} ({md['doc']})")
    allowed = md["choices"]() if callable(md.get("choices")) else md.get("choices")
    if allowed is not None and value not in allowed:
        choices = ", ".join(repr(c) for c in allowed)
        close = difflib.get_close_matches(value, allowed, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise _Problem(f"{shown}: must be one of {choices}{hint}")
    if "pattern" in md and not re.fullmatch(md["pattern"], value):
        raise _Problem(f"{shown}: use only letters, digits, '_', '.' and '-' (^{md['pattern']}$)")
    if "pattern" in md and len(value) > MAX_NAME_LENGTH:
        raise _Problem(f"{shown}: {len(value)} characters; use at most {MAX_NAME_LENGTH} (it "
                       "names the output files, and a file name has at most 255 bytes)")
    return value


def _build(cls: type, table: dict, name: str) -> Any:
    """One table dataclass from its TOML dict: unknown, missing, mistyped, out-of-range keys."""
    known = {f.name: f for f in fields(cls)}
    for key in table:
        if key not in known:
            hint = _suggest(key[:60], list(known), "'{}'", "keys")
            raise _Problem(f"unknown key {_show(key)} in [{name}]; {hint}")
    values = {}
    for f in fields(cls):
        if f.name in table:
            values[f.name] = _value(f, table[f.name], f"[{name}] {f.name}")
        elif f.default is MISSING:
            raise _Problem(f"[{name}] missing required key {f.name!r} ({f.metadata['doc']})")
    return cls(**values)


def _resolve(doc: dict) -> Scenario:
    general = {f.name: f for f in fields(Scenario) if f.name != "study"}
    studies = registry()
    all_tables = tables()
    known = list(all_tables)
    for name, value in doc.items():
        shown = _show(name)[1:-1] if len(name) > 60 else name
        if name not in known and isinstance(value, dict):
            hint = _suggest(name[:60], known, "[{}]", "tables")
            raise _Problem(f"unknown table [{shown}]; {hint}")
        if name not in known:
            owners = [t for t, cls in all_tables.items() if name in {k.name for k in fields(cls)}]
            where = f"put it under [{owners[0]}]" if owners else "every key belongs in a table"
            raise _Problem(f"{shown} = {_show(value)} is outside any table; {where}")
        if not isinstance(value, dict):
            raise _Problem(f"{name} = {_show(value)}: [{name}] must be a table, written [{name}]")
    values = {}
    for name, f in general.items():
        if name in doc:
            values[name] = _build(_base(f.type), doc[name], name)
        elif f.metadata["kind"] == "required":
            raise _Problem(f"missing table [{name}] ({f.metadata['doc']})")
    proto = values["run"].protocol
    for name in studies:
        if name in doc and name != proto:
            raise _Problem(f"[{name}] given but run.protocol = {proto!r}; "
                           f"remove [{name}] or set run.protocol = {name!r}")
    study = studies[proto]
    if proto not in doc:
        raise _Problem(f"missing table [{proto}]: run.protocol = {proto!r} needs it "
                       f"({study.table_doc})")
    values["study"] = _build(study.table, doc[proto], proto)
    sc = Scenario(**values)
    _check(sc)
    return sc


def _check(sc: Scenario) -> None:
    """Checks across keys and tables: disks that fit, the contact models, the study's own."""
    d, box = sc.disks, sc.box
    if d.count > MAX_DISKS:
        raise _Problem(f"[disks] count = {d.count}: more than the {MAX_DISKS} disks a scenario may "
                       f"ask for (their arrays alone would take about "
                       f"{d.count * BYTES_PER_DISK / 1e9:.3g} GB, and placing them minutes); "
                       "lower [disks] count")
    diameter = 2.0 * d.radius * (1.0 + d.radius_spread)
    if diameter >= box.width:
        raise _Problem(f"[disks] radius = {d.radius!r}: the largest disk diameter "
                       f"2*radius*(1+radius_spread) = {diameter:g} m must be smaller than "
                       f"[box] width = {box.width:g} m")
    disk_area = math.pi * d.radius**2 * (1.0 + d.radius_spread**2 / 3.0)  # mean of pi*r^2
    room = DENSEST_PACKING * box.width * box.height
    if d.count * disk_area > room:
        raise _Problem(f"[disks] count = {d.count}: {d.count} disks of mean radius {d.radius:g} m "
                       f"cannot fit at all in the {box.width:g} m x {box.height:g} m box (densest "
                       f"packing holds at most {int(room // disk_area)}); lower [disks] count or "
                       f"radius, or enlarge [box]")
    dt = timestep_estimate(sc)
    if not (math.isfinite(dt) and dt >= MIN_TIMESTEP):
        raise _Problem(f"[disks] kn = {d.kn:g}, ks = {d.ks:g}, density = {d.density:g}, radius = "
                       f"{d.radius:g} with [walls] kn = {sc.walls.kn:g}, ks = {sc.walls.ks:g}: "
                       f"the timestep would be {dt:.3g} s, below {MIN_TIMESTEP:g} s, and the run "
                       "could not move; lower the stiffnesses or raise the disks' mass")
    if sc.contact.damping == "none" and sc.viscous is not None:
        raise _Problem("[contact] damping = 'none' but the file has a [viscous] table (a normal "
                       "dashpot); remove [viscous] or set [contact] damping = 'viscous'")
    if sc.contact.damping == "viscous" and sc.viscous is None:
        raise _Problem("[contact] damping = 'viscous' but the file has no [viscous] table, so "
                       "the dashpot would have beta_n = 0 and damp nothing; add [viscous] "
                       "(beta_n = 0.05 when left out) or set [contact] damping = 'none'")
    check = getattr(sc.study, "check", None)
    if check is not None:
        try:
            check(sc)
        except ValueError as e:
            raise _Problem(str(e)) from None
    if sc.periodic is not None and not _needs_periodic(sc, check):
        raise _Problem(f"[periodic] given, but run.protocol = {sc.run.protocol!r} is not periodic "
                       "(its box has side walls, and the table would change nothing); remove "
                       "[periodic]")


def _needs_periodic(sc: Scenario, check) -> bool:
    """Whether the study of ``sc`` is periodic in x: its check asks for [periodic]."""
    if check is None:
        return False
    bare = replace(sc, periodic=None)
    try:
        check(bare)
    except ValueError as e:
        return str(e) == periodic_needed(bare)
    return False


def timestep_estimate(sc: Scenario) -> float:
    """The timestep (s) the run would start with, as timestep.critical_timestep computes it (the
    smallest disk against the stiffest body, in the same float arithmetic, overflow and all),
    or the fixed [numerics] dt."""
    if sc.numerics.dt is not None:
        return sc.numerics.dt
    d, w = sc.disks, sc.walls
    r = d.radius * (1.0 - d.radius_spread)
    mass = d.density * math.pi * r * r
    # translation sqrt(m / kn); rotation sqrt(I / (ks r^2)) = sqrt(m / (2 ks)) for I = m r^2 / 2
    dts = []
    with np.errstate(all="ignore"):
        for k, k_max, share in ((d.kn, max(d.kn, w.kn), 1.0), (d.ks, max(d.ks, w.ks), 0.5)):
            a, b = np.float64(k), np.float64(k_max)
            series = a * b / (a + b) if a + b > 0 else 0.0
            if series > 0:
                dts.append(np.sqrt(share * mass / series))
    return float(sc.numerics.safety * min(dts, default=np.inf))


def loads(text: str, source: str = "<string>") -> Scenario:
    """Scenario from TOML text; ScenarioError (one line, starting with source) on any defect."""
    try:
        text = text.removeprefix("\ufeff")  # a byte order mark some editors write
        try:
            doc = tomllib.loads(text)
        except tomllib.TOMLDecodeError as e:
            raise _Problem(f"not valid TOML: {e}") from None
        except RecursionError:
            raise _Problem(f"tables or arrays nested too deep (a scenario nests at most "
                           f"{MAX_DEPTH} levels)") from None
        if depth(doc) > MAX_DEPTH:
            raise _Problem(f"tables or arrays nested {depth(doc)} levels deep; a scenario nests "
                           f"at most {MAX_DEPTH} (its tables hold values)")
        return _resolve(doc)
    except _Problem as p:
        raise ScenarioError(f"{source}: {p}".replace("\r", " ").replace("\n", " ")) from None


def depth(value, limit: int = 64) -> int:
    """How deep tables and arrays nest in ``value`` (a scalar: 0), counted up to ``limit``."""
    if limit <= 0 or not isinstance(value, (dict, list)):
        return 0
    items = value.values() if isinstance(value, dict) else value
    return 1 + max((depth(v, limit - 1) for v in items), default=0)


def read_text(path: Path, what: str = "scenario file") -> str:
    """The text of a small TOML file: a regular file (not a FIFO, not a device) of at most
    MAX_FILE_BYTES; OSError, UnicodeDecodeError or ValueError (saying why) otherwise."""
    if path.exists() and not path.is_file():
        raise ValueError(f"not a regular file (a folder, a FIFO or a device); give the {what}")
    with open(path, "rb") as f:
        data = f.read(MAX_FILE_BYTES + 1)
    if len(data) > MAX_FILE_BYTES:
        raise ValueError(f"larger than {MAX_FILE_BYTES // 1024} kB; a {what} is a page of text")
    return data.decode("utf-8")


def load(path: str | Path) -> Scenario:
    """Scenario from a TOML file; the path is the source named in error messages."""
    path = Path(path)
    try:
        text = read_text(path)
    except UnicodeDecodeError as e:
        raise ScenarioError(f"{path}: not UTF-8 text (byte {e.object[e.start]:#04x} at offset "
                            f"{e.start}); save the scenario file as UTF-8") from None
    except OSError as e:
        raise ScenarioError(f"{path}: cannot read scenario file: {e.strerror or e}; check the "
                            "path") from None
    except ValueError as e:
        raise ScenarioError(f"{path}: {e}") from None
    return loads(text, source=str(path))


def with_settings(sc: Scenario, settings: list[str], source: str = "--set") -> Scenario:
    """``sc`` with ``table.key=value`` settings (value in TOML syntax, e.g. ``ballast.cycles=20``
    or ``oedometer.wall_speed="2e-7 m/step"``), checked as the file is."""
    doc = tomllib.loads(dump(sc))
    for item in settings:
        key, sep, value = item.partition("=")
        table, dot, name = key.strip().partition(".")
        if not (sep and dot and table and name):
            raise ScenarioError(f"{source} {_show(item)}: write table.key=value, e.g. "
                                "ballast.cycles=20")
        shown = _show(item)
        if "\n" in item or "\r" in item:
            raise ScenarioError(f"{source} {shown}: one setting a --set, on one line; give each "
                                "key its own --set")
        try:
            parsed_doc = tomllib.loads(f"v = {value.strip()}")
        except tomllib.TOMLDecodeError:
            raise ScenarioError(f"{source} {shown}: the value is not TOML; quote strings, e.g. "
                                f'{table}.{name}="2e-7 m/step"') from None
        except RecursionError:
            raise ScenarioError(f"{source} {shown}: the value nests too deep") from None
        if list(parsed_doc) != ["v"]:
            raise ScenarioError(f"{source} {shown}: one value a --set; give each key its own "
                                "--set")
        parsed = parsed_doc["v"]
        doc.setdefault(table, {})[name] = parsed
    return loads(tomli_w.dumps(doc), source=f"{source} {' '.join(settings)}")


def dump(sc: Scenario) -> str:
    """Fully resolved TOML text: every default written, None tables and keys left out."""
    doc = {}
    for name in table_names(sc):
        table = table_of(sc, name)
        if table is None:
            continue
        items = ((k.name, getattr(table, k.name)) for k in fields(table))
        doc[name] = {k: str(v) if isinstance(v, Speed) else v for k, v in items if v is not None}
    return tomli_w.dumps(doc)
