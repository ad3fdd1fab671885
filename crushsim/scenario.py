"""Scenario files: TOML text -> frozen dataclasses, checked once, the TOML key in every message.

All quantities are SI (m, kg, s, N); disks are 2D with unit thickness L = 1 m. Required tables
([run], [box], [disks]) must be in the file; settings tables ([walls], [numerics], [settle],
[output]) are filled with defaults when left out; mode tables ([gravity], [damping], [viscous])
are None when left out, which switches that feature off, and present (even empty) means on with
the defaults; a protocol table ([oedometer]) is required exactly when run.protocol names it.

    [run]       name ^[A-Za-z0-9_.-]+$, protocol in PROTOCOL_NAMES (both required), seed >= 0 = 0
    [box]       width, height > 0 [m] (required)
    [disks]     count >= 1, radius > 0 [m, mean] (both required); radius_spread in [0, 0.5] = 0
                (radii uniform in radius*(1 +- spread)); density = 2500 [kg/m^3];
                kn = 1e8, ks = 1e8 [N/m]; mu = 0.7
    [walls]     kn = 1e9, ks = 1e9 [N/m]; mu = 0.7
    [gravity]   g = 9.8 [m/s^2], acting in -y
    [damping]   alpha in [0, 1) = 0.7 (local non-viscous damping, F -= alpha*|F|*sign(v))
    [viscous]   beta_n in [0, 1) = 0.05 (normal dashpot, fraction of critical damping)
    [contact]   one sub-model per mode: normal = "linear"; tangential = "coulomb"; damping =
                "viscous" | "none" (default: "viscous" with a [viscous] table); rolling = "none"
                | "spring" (rolling_friction = 0.1, rolling_stiffness = 1.0: k_r = 1.0 k_s r^2);
                bonds = "contact" | "none" (the pavement's asphalt bonds)
    [breakage]  sigma_ref = 3e6 [Pa], r_ref = 1e-3 [m], size_exponent = 1, weibull_modulus (optional),
                max_coordination = 3, count_walls = true, check_every = 1, fragment_delay = 100
                [steps], min_radius_over_radius = 0.4, conserve_mass = false, mass_scaling = false
    [periodic]  (no keys) the x axis is periodic with period [box] width
    [numerics]  safety in (0, 1] = 0.2 (dt = safety*dt_crit); dt [s] (fixed; default automatic);
                skin_over_radius = 0.5 [mean radii]; max_overlap_over_radius in (0, 1] = 1.0
                (of the smaller radius); max_energy_error = 0.05 (relative budget closure error);
                threads = 0 (0: all of numba's threads above PARALLEL_MIN_DISKS disks)
    [settle]    ratio = 1e-3 (mean unbalanced / mean contact force at quiescence);
                max_steps = 5000000, check_every = 1000 [steps]
    [output]    history_every = 200, snapshot_every = 20000, checkpoint_every = 100000 (0: none)
                [steps]
    [oedometer] wall_speed = "1e-7 m/step"; stop_force > 0 [N] and/or stop_strain in (0, 1)
                (axial strain); gap_over_radius = 0.5 [mean radii above the highest disk]
    [direct_shear] normal_force [N] (required); shear_speed = "5e-8 m/step";
                shear_distance = 0.005 [m]; split_over_height = 0.5; flange_over_radius = 2;
                servo_gain = 0.8; servo_max_speed = "1e-6 m/step"; tolerance = 0.01;
                gap_over_radius = 0.5
    [biaxial]   confining_stress [Pa] (required); axial_speed = "1e-7 m/step"; axial_strain =
                0.4 (0: isotropic compression only); platen_length = 0.07 [m]; servo_gain = 0.8;
                servo_max_speed = "1e-6 m/step"; tolerance = 0.01
    [ring_shear] normal_force [N] (required); raise_to [N] (optional); shear_speed =
                "5e-7 m/step"; shear_distance = 0.15 [m]; wave_length = 0.025, wave_height =
                0.005, wall_gap = 0.06 [m]; segments_per_wave = 16; strip_over_radius = 4;
                servo_gain = 0.8; servo_max_speed = "1e-6 m/step"; tolerance = 0.01
    [pile]      compact_speed = "1e-6 m/step"; compact_to = 0.9 [of the break force];
                width = 0.03 [m]; tip_angle = 45 [deg to the vertical]; speed = "1e-6 m/step";
                penetration = 0.45 [m]
    [footing]   compact_speed = "1e-6 m/step"; compact_to = 0.9; width = 0.2, embedment = 0.05,
                height = 0.15 [m]; speed = "5e-7 m/step"; settlement = 0.05 [m]; grid = 0.1 [m]
    [ballast]   compact_speed = "1e-7 m/step"; compact_to = 0.9; sleeper_width = 0.3,
                sleeper_height = 0.15, sleeper_gap = 0.3, sleeper_margin = 0.3, bed = 0.45 [m];
                seat_speed = "1e-7 m/step"; seat_to = 0.5 [of the break force]; cycle_speed =
                "5e-7 m/step"; cycle_force = 62000 [N]; cycles = 200
    [pavement]  compact_speed = "1e-7 m/step"; compact_breaks = 3; asphalt_rows = 9;
                asphalt_radius = 0.003 [m]; bond_normal = 5e4, bond_shear = 5e4 [N];
                wheel_radius = 0.03 [m]; wheel_density = 2500; wheel_kn = wheel_ks = 1e8;
                wheel_mu = 0.7; seating_force = 30000, wheel_force = 75000 [N]; passes = 17;
                wheel_speed = "1e-5 m/step"; wheel_margin = 0.04 [m]; ramp_steps = 4000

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
from dataclasses import MISSING, dataclass, field, fields
from pathlib import Path
from typing import Any, get_args

import tomli_w

from crushsim.errors import InputError

PROTOCOL_NAMES = ("oedometer", "direct_shear", "biaxial", "ring_shear", "pile", "footing",
                  "ballast", "pavement")
SPEED_UNITS = ("m/step", "m/s")
DENSEST_PACKING = math.pi / (2.0 * math.sqrt(3.0))  # 0.9069: hexagonal packing of equal disks
NAME_PATTERN = r"[A-Za-z0-9_.-]+"
SPEED_EXAMPLE = 'write e.g. "1e-7 m/step" or "0.025 m/s"'


class ScenarioError(InputError):
    """A scenario defect. The message is one line: source, table and key, value, and the fix."""


class _Problem(Exception):
    """A defect found while reading; loads() prefixes the source name and re-raises."""


def _key(doc: str, default: Any = MISSING, **checks: Any) -> Any:
    """A table field: its doc (meaning, unit) and checks (ge, gt, le, lt, choices, pattern)."""
    return field(default=default, metadata={"doc": doc, **checks})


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
    protocol: str = _key("loading protocol", choices=PROTOCOL_NAMES)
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
    """[contact]: the contact law as one named sub-model per physical mode."""
    normal: str = _key("normal law: 'linear' (a spring, no tension)", "linear",
                       choices=("linear",))
    tangential: str = _key("tangential law: 'coulomb' (an incremental spring capped at mu fn)",
                           "coulomb", choices=("coulomb",))
    damping: str | None = _key(
        "contact damping: 'viscous' (the [viscous] normal dashpot) or 'none'; left out: "
        "'viscous' where the file has a [viscous] table, 'none' otherwise", None,
        choices=("none", "viscous"))
    rolling: str = _key("rolling resistance: 'none' or 'spring' (an elastic-plastic rolling "
                        "spring)", "none", choices=("none", "spring"))
    rolling_friction: float = _key(
        "rolling friction mu_r: the rolling moment is capped at mu_r * rolling radius * fn",
        0.1, ge=0.0)
    rolling_stiffness: float = _key(
        "rolling stiffness k_r = rolling_stiffness * k_s * (rolling radius)^2", 1.0, gt=0.0)
    bonds: str = _key("contact bonds: 'contact' (where a study makes them: the pavement's "
                      "asphalt) or 'none' (the study's bonds are left out)", "contact",
                      choices=("none", "contact"))

    def damping_model(self, viscous: "Viscous | None") -> str:
        """The damping sub-model in force: the key, or what the [viscous] table implies."""
        return self.damping or ("viscous" if viscous is not None else "none")


@dataclass(frozen=True)
class Periodic:
    """[periodic]: the x axis is periodic with period [box] width; left out: not periodic."""


@dataclass(frozen=True)
class Numerics:
    """[numerics]: timestep, neighbour list and stability limits."""
    safety: float = _key("timestep = safety * critical timestep", 0.2, gt=0.0, le=1.0)
    dt: float | None = _key("fixed timestep, s (left out: automatic)", None, gt=0.0)
    skin_over_radius: float = _key("neighbour-list skin, in mean radii", 0.5, gt=0.0)
    max_overlap_over_radius: float = _key(
        "overlap beyond this fraction of the smaller radius stops the run", 1.0, gt=0.0, le=1.0)
    max_energy_error: float = _key(
        "relative energy-budget closure error that stops the run", 0.05, gt=0.0)
    threads: int = _key("threads for the contact and update passes (0: all of numba's, "
                        "for systems large enough to gain from them)", 0, ge=0)


@dataclass(frozen=True)
class Settle:
    """[settle]: settling under gravity to quiescence."""
    ratio: float = _key("quiescent when mean unbalanced / mean contact force < ratio", 1e-3, gt=0.0)
    max_steps: int = _key("most steps spent settling", 5_000_000, ge=1)
    check_every: int = _key("steps between quiescence checks", 1000, ge=1)


@dataclass(frozen=True)
class Output:
    """[output]: how often the writers run."""
    history_every: int = _key("steps between history samples", 200, ge=1)
    snapshot_every: int = _key("steps between particle snapshots", 20_000, ge=1)
    checkpoint_every: int = _key("steps between checkpoints, which `run --resume` continues "
                                 "from (0: none)", 100_000, ge=0)


@dataclass(frozen=True)
class Oedometer:
    """[oedometer]: confined uniaxial compression by a top wall moving down at constant speed."""
    wall_speed: Speed = _key("top wall speed, m/step or m/s", Speed(1e-7, "m/step"))
    stop_force: float | None = _key("stop when the top wall force reaches this, N", None, gt=0.0)
    stop_strain: float | None = _key("stop at this axial strain of the sample", None, gt=0.0, lt=1.0)
    gap_over_radius: float = _key(
        "initial clearance of the top wall above the highest disk, mean radii", 0.5, ge=0.0)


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
        "scale up the mass of disks whose critical timestep would fall below the initial one",
        False)


@dataclass(frozen=True)
class DirectShear:
    """[direct_shear]: a split box; the top platen servoed to a normal force, then the upper half
    (and the platen with it) moved sideways at constant speed."""
    normal_force: float = _key("normal force held on the top platen by its servo, N", gt=0.0)
    shear_speed: Speed = _key("speed of the upper half, m/step or m/s", Speed(5e-8, "m/step"))
    shear_distance: float = _key("shear displacement at the end, m", 0.005, gt=0.0)
    split_over_height: float = _key("height of the split over [box] height", 0.5, gt=0.0, lt=1.0)
    flange_over_radius: float = _key(
        "length of the lips that close the gap between the halves, in mean radii", 2.0, ge=0.0)
    servo_gain: float = _key("servo gain (PFC style)", 0.8, gt=0.0, le=1.0)
    servo_max_speed: Speed = _key("top platen speed cap, m/step or m/s", Speed(1e-6, "m/step"))
    tolerance: float = _key(
        "consolidated when the normal force is within this fraction of its target", 0.01,
        gt=0.0, lt=1.0)
    gap_over_radius: float = _key(
        "initial clearance of the top platen above the highest disk, mean radii", 0.5, ge=0.0)


@dataclass(frozen=True)
class Biaxial:
    """[biaxial]: isotropic compression by servos on the side walls and the top wall through the
    stress levels up to the confining stress, then the top wall down at constant speed while the
    side walls hold the confining stress."""
    confining_stress: float = _key("sigma3 of the test, Pa", gt=0.0)
    axial_speed: Speed = _key("top wall speed in the shear stage, m/step or m/s",
                              Speed(1e-7, "m/step"))
    axial_strain: float = _key("axial strain at the end (0: isotropic compression only)", 0.4,
                               ge=0.0, lt=1.0)
    platen_length: float = _key("length of the top and bottom walls, m", 0.07, gt=0.0)
    servo_gain: float = _key("servo gain (PFC style)", 0.8, gt=0.0, le=1.0)
    servo_max_speed: Speed = _key("side and top wall speed cap, m/step or m/s",
                                  Speed(1e-6, "m/step"))
    tolerance: float = _key("a stress is reached when every servo holds it within this fraction",
                            0.01, gt=0.0, lt=1.0)


@dataclass(frozen=True)
class RingShear:
    """[ring_shear]: a strip periodic in x between wavy walls; the top wall servoed to a vertical
    force, then moved sideways at constant speed."""
    normal_force: float = _key("vertical force held on the top wall, N", gt=0.0)
    raise_to: float | None = _key(
        "raise the vertical force to this before shearing, N (left out: keep normal_force)",
        None, gt=0.0)
    shear_speed: Speed = _key("speed of the top wall, m/step or m/s", Speed(5e-7, "m/step"))
    shear_distance: float = _key("shear displacement at the end, m", 0.15, gt=0.0)
    wave_length: float = _key("wave length of the rough walls, m", 0.025, gt=0.0)
    wave_height: float = _key("peak-to-peak height of the waves, m", 0.005, ge=0.0)
    wall_gap: float = _key("distance between the walls' mid-lines before generation, m", 0.06,
                           gt=0.0)
    segments_per_wave: int = _key("segments a wave length is made of", 16, ge=2)
    strip_over_radius: float = _key("width of the marked vertical strip, in mean radii", 4.0,
                                    gt=0.0)
    servo_gain: float = _key("servo gain (PFC style)", 0.8, gt=0.0, le=1.0)
    servo_max_speed: Speed = _key("top wall speed cap, m/step or m/s", Speed(1e-6, "m/step"))
    tolerance: float = _key(
        "consolidated when the vertical force is within this fraction of its target", 0.01,
        gt=0.0, lt=1.0)


_COMPACT_TO = "compact until the largest contact force is this fraction of the break force"


@dataclass(frozen=True)
class Pile:
    """[pile]: a container compacted twice (with friction, then without) by a temporary top
    wall; a closed-ended pile driven down at constant speed."""
    compact_speed: Speed = _key("temporary top wall speed, m/step or m/s", Speed(1e-6, "m/step"))
    compact_to: float = _key(_COMPACT_TO, 0.9, gt=0.0, le=1.0)
    width: float = _key("pile width, m", 0.03, gt=0.0)
    tip_angle: float = _key("angle of the two tip planes to the vertical, deg", 45.0, gt=0.0,
                            lt=90.0)
    speed: Speed = _key("driving speed, m/step or m/s", Speed(1e-6, "m/step"))
    penetration: float = _key("depth of the tip below the surface at the end, m", 0.45, gt=0.0)


@dataclass(frozen=True)
class Footing:
    """[footing]: a layer compacted without friction by a temporary top wall; a rigid footing
    embedded at mid width and pushed down at constant speed."""
    compact_speed: Speed = _key("temporary top wall speed, m/step or m/s", Speed(1e-6, "m/step"))
    compact_to: float = _key(_COMPACT_TO, 0.9, gt=0.0, le=1.0)
    width: float = _key("footing width B, m", 0.2, gt=0.0)
    embedment: float = _key("depth of the footing base below the surface, m", 0.05, ge=0.0)
    height: float = _key("footing height, m", 0.15, gt=0.0)
    speed: Speed = _key("footing speed, m/step or m/s", Speed(5e-7, "m/step"))
    settlement: float = _key("settlement at the end, m", 0.05, gt=0.0)
    grid: float = _key("cell size of the coloured grid of disks, m", 0.1, gt=0.0)


@dataclass(frozen=True)
class Ballast:
    """[ballast]: a ballast bed compacted by a temporary top wall; three sleepers, one rigid
    body, seated and then loaded cyclically between zero and a total force."""
    compact_speed: Speed = _key("temporary top wall speed, m/step or m/s", Speed(1e-7, "m/step"))
    compact_to: float = _key(_COMPACT_TO, 0.9, gt=0.0, le=1.0)
    sleeper_width: float = _key("sleeper width, m", 0.3, gt=0.0)
    sleeper_height: float = _key("sleeper height, m", 0.15, gt=0.0)
    sleeper_gap: float = _key("clear distance between sleepers, m", 0.3, ge=0.0)
    sleeper_margin: float = _key("clear distance of the outer sleepers from the side walls, m",
                                 0.3, ge=0.0)
    bed: float = _key("height of the sleepers' base above the bottom, m", 0.45, gt=0.0)
    seat_speed: Speed = _key("seating speed, m/step or m/s", Speed(1e-7, "m/step"))
    seat_to: float = _key("seat until the largest contact force is this fraction of the break "
                          "force", 0.5, gt=0.0, le=1.0)
    cycle_speed: Speed = _key("speed of the sleepers in the cycles, m/step or m/s",
                              Speed(5e-7, "m/step"))
    cycle_force: float = _key("total sleeper force at which a cycle turns back, N", 62e3, gt=0.0)
    cycles: int = _key("number of load cycles", 200, ge=1)


@dataclass(frozen=True)
class Pavement:
    """[pavement]: a granular base compacted until disks break, a bonded hexagonal asphalt layer
    on it, and a wheel rolling across under a constant vertical force, pass after pass."""
    compact_speed: Speed = _key("temporary top wall speed, m/step or m/s", Speed(1e-7, "m/step"))
    compact_breaks: int = _key("compact until this many base disks meet the breakage criterion",
                               3, ge=1)
    asphalt_rows: int = _key("rows of the hexagonal asphalt layer", 9, ge=1)
    asphalt_radius: float = _key("radius of the asphalt disks, m", 0.003, gt=0.0)
    bond_normal: float = _key("tensile strength of the asphalt bonds, N", 5e4, gt=0.0)
    bond_shear: float = _key("shear strength of the asphalt bonds, N", 5e4, gt=0.0)
    wheel_radius: float = _key("wheel radius, m", 0.03, gt=0.0)
    wheel_density: float = _key("wheel density, kg/m^3", 2500.0, gt=0.0)
    wheel_kn: float = _key("wheel normal stiffness, N/m", 1e8, gt=0.0)
    wheel_ks: float = _key("wheel shear stiffness, N/m", 1e8, ge=0.0)
    wheel_mu: float = _key("wheel friction coefficient", 0.7, ge=0.0)
    seating_force: float = _key("vertical wheel force of the first, uncounted pass, N", 30e3,
                                gt=0.0)
    wheel_force: float = _key("vertical wheel force of the counted passes, N", 75e3, gt=0.0)
    passes: int = _key("counted passes", 17, ge=1)
    wheel_speed: Speed = _key("horizontal wheel speed, m/step or m/s", Speed(1e-5, "m/step"))
    wheel_margin: float = _key("clear distance of the wheel from the side walls at the start "
                               "and end of a pass, m", 0.04, ge=0.0)
    ramp_steps: int = _key("steps over which the wheel force rises at the start of a pass",
                           4000, ge=1)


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
    oedometer: Oedometer | None = _table(
        "protocol", "wall_speed, and stop_force and/or stop_strain")
    biaxial: Biaxial | None = _table("protocol", "confining_stress (Pa) and the shear")
    ring_shear: RingShear | None = _table("protocol", "normal_force (N) and the shear")
    direct_shear: DirectShear | None = _table("protocol", "normal_force (N) and the shear")
    pile: Pile | None = _table("protocol", "pile geometry and driving")
    footing: Footing | None = _table("protocol", "footing geometry and loading")
    ballast: Ballast | None = _table("protocol", "sleepers and load cycles")
    pavement: Pavement | None = _table("protocol", "asphalt layer and wheel passes")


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
    elif tp is bool and not isinstance(value, bool):
        raise _Problem(f"{shown}: expected true or false ({md['doc']})")
    elif tp is str and not isinstance(value, str):
        raise _Problem(f"{shown}: expected a string ({md['doc']})")
    if any(k in md and not op(value, md[k]) for k, (op, _) in _BOUNDS.items()):
        raise _Problem(f"{shown}: must be {_range_text(md)} ({md['doc']})")
    if "choices" in md and value not in md["choices"]:
        choices = ", ".join(repr(c) for c in md["choices"])
        close = difflib.get_close_matches(value, md["choices"], n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise _Problem(f"{shown}: must be one of {choices}{hint}")
    if "pattern" in md and not re.fullmatch(md["pattern"], value):
        raise _Problem(f"{shown}: use only letters, digits, '_', '.' and '-' (^{md['pattern']}$)")
    return value


def _build(cls: type, table: dict, name: str) -> Any:
    """One table dataclass from its TOML dict: unknown, missing, mistyped, out-of-range keys."""
    known = {f.name: f for f in fields(cls)}
    for key in table:
        if key not in known:
            hint = _suggest(key, list(known), "'{}'", "keys")
            raise _Problem(f"unknown key {key!r} in [{name}]; {hint}")
    values = {}
    for f in fields(cls):
        if f.name in table:
            values[f.name] = _value(f, table[f.name], f"[{name}] {f.name}")
        elif f.default is MISSING:
            raise _Problem(f"[{name}] missing required key {f.name!r} ({f.metadata['doc']})")
    return cls(**values)


def _resolve(doc: dict) -> Scenario:
    tables = {f.name: f for f in fields(Scenario)}
    for name, value in doc.items():
        if name not in tables and isinstance(value, dict):
            hint = _suggest(name, list(tables), "[{}]", "tables")
            raise _Problem(f"unknown table [{name}]; {hint}")
        if name not in tables:
            owners = [t for t, f in tables.items() if name in {k.name for k in fields(_base(f.type))}]
            where = f"put it under [{owners[0]}]" if owners else "every key belongs in a table"
            raise _Problem(f"{name} = {_show(value)} is outside any table; {where}")
        if not isinstance(value, dict):
            raise _Problem(f"{name} = {_show(value)}: [{name}] must be a table, written [{name}]")
    values = {}
    for name, f in tables.items():
        if name in doc:
            values[name] = _build(_base(f.type), doc[name], name)
        elif f.metadata["kind"] == "required":
            raise _Problem(f"missing table [{name}] ({f.metadata['doc']})")
    sc = Scenario(**values)
    _check(sc)
    return sc


def _check(sc: Scenario) -> None:
    """Checks across keys and tables: the protocol table, disks that fit, a stop condition."""
    proto = sc.run.protocol
    for f in fields(Scenario):
        if f.metadata["kind"] != "protocol":
            continue
        given = getattr(sc, f.name) is not None
        if given and f.name != proto:
            raise _Problem(f"[{f.name}] given but run.protocol = {proto!r}; "
                           f"remove [{f.name}] or set run.protocol = {f.name!r}")
        if not given and f.name == proto:
            raise _Problem(f"missing table [{proto}]: run.protocol = {proto!r} needs it "
                           f"({f.metadata['doc']})")
    d, box = sc.disks, sc.box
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
    if proto == "oedometer" and sc.oedometer.stop_force is None and sc.oedometer.stop_strain is None:
        raise _Problem("[oedometer] has no stop condition: give stop_force (N) or "
                       "stop_strain (axial strain in (0, 1)), or both")
    if sc.contact.damping == "none" and sc.viscous is not None:
        raise _Problem("[contact] damping = 'none' but the file has a [viscous] table (a normal "
                       "dashpot); remove [viscous] or set [contact] damping = 'viscous'")
    if proto == "ring_shear" and sc.periodic is None:
        raise _Problem("run.protocol = 'ring_shear' needs a [periodic] table (the strip is "
                       "periodic in x); add [periodic]")
    _check_structures(sc)


def _check_structures(sc: Scenario) -> None:
    """The field studies' structures must fit their box."""
    w, h = sc.box.width, sc.box.height
    if sc.pile is not None and sc.pile.width >= w:
        raise _Problem(f"[pile] width = {sc.pile.width!r}: the pile must be narrower than "
                       f"[box] width = {w:g} m")
    if sc.footing is not None:
        f = sc.footing
        if f.width >= w:
            raise _Problem(f"[footing] width = {f.width!r}: the footing must be narrower than "
                           f"[box] width = {w:g} m")
        if f.embedment >= h:
            raise _Problem(f"[footing] embedment = {f.embedment!r}: must be less than [box] "
                           f"height = {h:g} m")
    if sc.ballast is not None:
        b = sc.ballast
        span = 2 * b.sleeper_margin + 3 * b.sleeper_width + 2 * b.sleeper_gap
        if span > w * (1 + 1e-9):
            raise _Problem(f"[ballast] sleepers: 2 sleeper_margin + 3 sleeper_width + 2 sleeper_gap"
                           f" = {span:g} m is wider than [box] width = {w:g} m; narrow them or "
                           "widen the box")
        if b.bed >= h:
            raise _Problem(f"[ballast] bed = {b.bed!r}: must be less than [box] height = {h:g} m")
    if sc.pavement is not None:
        p = sc.pavement
        if 2 * (p.wheel_margin + p.wheel_radius) >= w:
            raise _Problem(f"[pavement] wheel_margin = {p.wheel_margin!r}: the wheel (radius "
                           f"{p.wheel_radius:g} m) has no room to roll between margins of that "
                           f"size in [box] width = {w:g} m; lower wheel_margin")
        if 2 * p.asphalt_radius > w:
            raise _Problem(f"[pavement] asphalt_radius = {p.asphalt_radius!r}: a row needs at "
                           f"least one disk across [box] width = {w:g} m")


def loads(text: str, source: str = "<string>") -> Scenario:
    """Scenario from TOML text; ScenarioError (one line, starting with source) on any defect."""
    try:
        try:
            doc = tomllib.loads(text)
        except tomllib.TOMLDecodeError as e:
            raise _Problem(f"not valid TOML: {e}") from None
        return _resolve(doc)
    except _Problem as p:
        raise ScenarioError(f"{source}: {p}".replace("\r", " ").replace("\n", " ")) from None


def load(path: str | Path) -> Scenario:
    """Scenario from a TOML file; the path is the source named in error messages."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as e:
        raise ScenarioError(f"{path}: not UTF-8 text (byte {e.object[e.start]:#04x} at offset "
                            f"{e.start}); save the scenario file as UTF-8") from None
    except OSError as e:
        raise ScenarioError(f"{path}: cannot read scenario file: {e.strerror or e}; check the "
                            "path") from None
    return loads(text, source=str(path))


def with_settings(sc: Scenario, settings: list[str], source: str = "--set") -> Scenario:
    """``sc`` with ``table.key=value`` settings (value in TOML syntax, e.g. ``ballast.cycles=20``
    or ``oedometer.wall_speed="2e-7 m/step"``), checked as the file is."""
    doc = tomllib.loads(dump(sc))
    for item in settings:
        key, sep, value = item.partition("=")
        table, dot, name = key.strip().partition(".")
        if not (sep and dot and table and name):
            raise ScenarioError(f"{source} {item!r}: write table.key=value, e.g. ballast.cycles=20")
        try:
            parsed = tomllib.loads(f"v = {value.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            raise ScenarioError(f"{source} {item!r}: the value is not TOML; quote strings, e.g. "
                                f'{table}.{name}="2e-7 m/step"') from None
        doc.setdefault(table, {})[name] = parsed
    return loads(tomli_w.dumps(doc), source=f"{source} {' '.join(settings)}")


def dump(sc: Scenario) -> str:
    """Fully resolved TOML text: every default written, None tables and keys left out."""
    doc = {}
    for f in fields(Scenario):
        table = getattr(sc, f.name)
        if table is None:
            continue
        items = ((k.name, getattr(table, k.name)) for k in fields(table))
        doc[f.name] = {k: str(v) if isinstance(v, Speed) else v for k, v in items if v is not None}
    return tomli_w.dumps(doc)
