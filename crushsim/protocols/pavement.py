"""Flexible pavement under a rolling wheel.

``prepare``: settle the granular base; compact it with a temporary top wall until
``compact_breaks`` base disks meet the breakage criterion (the shared sample is made with
breakage off, so the disks are counted, not broken), unload and delete the wall; lay the asphalt:
``asphalt_rows`` rows of a hexagonal packing of disks of ``asphalt_radius`` across the section
(rows of width / 2r and width / 2r - 1 disks), just above the base, every touching pair bonded
(``bond_normal``, ``bond_shear``), not crushable; let it settle onto the base. The state after
it is the recorded sample.
``load``: a wheel (a disk of ``wheel_radius``, not crushable, free to spin) is set on the
asphalt ``wheel_margin`` from the left wall; its vertical force rises to the pass force over
``ramp_steps`` with the wheel held in x, then it travels right at ``wheel_speed`` (held by the
speed constraint of kernels.motion.integrate) until it is ``wheel_margin`` from the right wall,
where it is lifted out and set back at the left (its contacts' energy booked as D_edits). Pass 0
at ``seating_force`` is not counted; passes 1..``passes`` at ``wheel_force``.

History columns: stage, pass, wheel_x, wheel_y (m), wheel_load (the vertical force of the
asphalt on the wheel, N), surface_settlement (the mean drop of the asphalt's top row since the
first pass began, m). Table ``events/passes``: pass, force, step, n_broken (breaks in that pass),
surface_settlement (at its end, m), break_depth (mean depth below the base surface of the
fragments made in that pass, m; NaN with none).
"""

import math
from dataclasses import dataclass

import numpy as np

from crushsim.engine import Simulation
from crushsim.protocols.budget import travel_steps
from crushsim.protocols.construct import compact, container, layer_report, overloaded
from crushsim.protocols.settle import deposit, settle
from crushsim.stages import Stage, edit, observed
from crushsim.scenario import Scenario, Speed, key
from crushsim.study import Axis, Curve, FigureSpec, Panel, Study, register

BOND_GAP = 1e-9  # m: hexagonal neighbours touch; bond every pair closer than this
RAMP_CHUNKS = 20


@dataclass(frozen=True)
class PavementTable:
    """[pavement]: a granular base compacted until disks break, a bonded hexagonal asphalt layer
    on it, and a wheel rolling across under a constant vertical force, pass after pass."""
    compact_speed: Speed = key("temporary top wall speed, m/step or m/s", Speed(1e-7, "m/step"))
    compact_breaks: int = key("compact until this many base disks meet the breakage criterion",
                               3, ge=1)
    asphalt_rows: int = key("rows of the hexagonal asphalt layer", 9, ge=1)
    asphalt_radius: float = key("radius of the asphalt disks, m", 0.003, gt=0.0)
    bond_normal: float = key("tensile strength of the asphalt bonds, N", 5e4, gt=0.0)
    bond_shear: float = key("shear strength of the asphalt bonds, N", 5e4, gt=0.0)
    wheel_radius: float = key("wheel radius, m", 0.03, gt=0.0)
    wheel_density: float = key("wheel density, kg/m^3", 2500.0, gt=0.0)
    wheel_kn: float = key("wheel normal stiffness, N/m", 1e8, gt=0.0)
    wheel_ks: float = key("wheel shear stiffness, N/m", 1e8, ge=0.0)
    wheel_mu: float = key("wheel friction coefficient", 0.7, ge=0.0)
    seating_force: float = key("vertical wheel force of the first, uncounted pass, N", 30e3,
                                gt=0.0)
    wheel_force: float = key("vertical wheel force of the counted passes, N", 75e3, gt=0.0)
    passes: int = key("counted passes", 17, ge=1)
    wheel_speed: Speed = key("horizontal wheel speed, m/step or m/s", Speed(1e-5, "m/step"))
    wheel_margin: float = key("clear distance of the wheel from the side walls at the start "
                               "and end of a pass, m", 0.04, ge=0.0)
    ramp_steps: int = key("steps over which the wheel force rises at the start of a pass",
                           4000, ge=1)

    def check(self, sc) -> None:
        w = sc.box.width
        if 2 * (self.wheel_margin + self.wheel_radius) >= w:
            raise ValueError(f"[pavement] wheel_margin = {self.wheel_margin!r}: the wheel "
                             f"(radius {self.wheel_radius:g} m) has no room to roll between "
                             f"margins of that size in [box] width = {w:g} m; lower wheel_margin")
        if 2 * self.asphalt_radius > w:
            raise ValueError(f"[pavement] asphalt_radius = {self.asphalt_radius!r}: a row needs "
                             f"at least one disk across [box] width = {w:g} m")


@dataclass
class Passes:
    top_row: np.ndarray  # ids of the asphalt's top row
    wheel: int = -1  # id of the wheel disk
    stage: int = 0
    current: int = 0
    surface0: float = np.nan
    broken0: int = 0  # breaks before the current pass
    step0: int = 0  # the step it began at


def build(sc: Scenario) -> tuple:
    return container(sc)


def hexagonal_layer(width: float, r: float, rows: int, y0: float) -> tuple[np.ndarray, ...]:
    """Centres (x, y) of a hexagonal packing of disks of radius r across [0, width], its lowest
    row's centres at y0: even rows width // 2r disks from x = r, odd rows one fewer from x = 2r;
    returns (x, y, row)."""
    per_row = int(np.floor(width / (2.0 * r) + 1e-9))
    xs, ys, row = [], [], []
    for k in range(rows):
        count = per_row - (k % 2)
        xs.append(r * (1 + k % 2) + 2.0 * r * np.arange(count))
        ys.append(np.full(count, y0 + k * np.sqrt(3.0) * r))
        row.append(np.full(count, k))
    return np.concatenate(xs), np.concatenate(ys), np.concatenate(row)


def rows_of(sim: Simulation, ids: np.ndarray) -> np.ndarray:
    """Rows of the live disks with the given ids."""
    return np.flatnonzero(np.isin(sim.disks.ids[: sim.disks.n], ids))


def observe(test: Passes, sim: Simulation) -> dict[str, float]:
    d = sim.disks
    row = {"stage": float(test.stage), "pass": float(test.current), "wheel_x": np.nan,
           "wheel_y": np.nan, "wheel_load": np.nan, "surface_settlement": np.nan}
    if test.stage == 1:
        k = rows_of(sim, [test.wheel])[0]
        top = rows_of(sim, test.top_row)
        row.update(wheel_x=float(d.pos[k, 0]), wheel_y=float(d.pos[k, 1]),
                   wheel_load=float(d.force[k, 1]),
                   surface_settlement=test.surface0 - float(d.pos[top, 1].mean()))
    return row


def prepare(sc: Scenario) -> list[Stage]:
    cfg = sc.study

    def lay_asphalt(sim: Simulation) -> None:
        sim.notes.update(layer_report(sim, sc.box.width, sc.gravity.g if sc.gravity else 0.0))
        sim.notes["base_surface"] = sim.notes["layer_thickness"]
        r = cfg.asphalt_radius
        x, y, rows = hexagonal_layer(sc.box.width, r, cfg.asphalt_rows,
                                     sim.disks.highest_point() + r + 0.1 * r)
        d = sc.disks
        ids = sim.add_disks(x, y, np.full(len(x), r), d.density, d.kn, d.ks, d.mu,
                            crushable=False)
        sim.notes["n_asphalt"] = len(ids)
        sim.notes["n_bonds"] = sim.bond(ids, cfg.bond_normal, cfg.bond_shear, BOND_GAP * r)
        sim.notes["asphalt_top_row_first_id"] = int(ids[rows == rows.max()][0])

    stages = [*deposit(sc), *compact(sc, lambda s: overloaded(s) >= cfg.compact_breaks,
                                   sc.box.width),
              settle(sc), edit("lay the asphalt", lay_asphalt), settle(sc)]
    return observed(observe, Passes(top_row=np.zeros(0, np.int64)), stages)


def place_wheel(sim: Simulation, test: Passes) -> None:
    """Set the wheel, at rest, on the asphalt ``wheel_margin`` from the left wall."""
    cfg = sim.sc.study
    d = sim.disks
    R = cfg.wheel_radius
    x = cfg.wheel_margin + R
    near = np.abs(d.pos[: d.n, 0] - x) < R
    near[rows_of(sim, [test.wheel])] = False
    y = float((d.pos[: d.n, 1] + d.radius[: d.n])[near].max()) + R + 0.1 * cfg.asphalt_radius
    sim.place_disk(rows_of(sim, [test.wheel])[0], x, y)


def wheel_pass(sc: Scenario, test: Passes, p: int, force: float) -> list[Stage]:
    """Pass ``p`` at ``force``: place the wheel, ramp the force up in RAMP_CHUNKS steps with the
    wheel held, roll it to the right; then one events/passes row and a snapshot."""
    cfg, width = sc.study, sc.box.width
    chunk = max(cfg.ramp_steps // RAMP_CHUNKS, 1)
    end = width - cfg.wheel_margin - cfg.wheel_radius

    def ramp(k: int):
        def begin(sim: Simulation) -> int:
            if k == 1:
                test.current = p
                place_wheel(sim, test)
                test.broken0, test.step0 = sim.n_broken, sim.step
            sim.drive_disk(test.wheel, (0.0, -force * k / RAMP_CHUNKS), 0.0)
            return chunk
        return begin

    def roll(sim: Simulation) -> int:
        speed = cfg.wheel_speed.per_second(sim.dt0)
        sim.drive_disk(test.wheel, (0.0, -force), speed)
        return travel_steps(end - cfg.wheel_margin, speed, sim.dt0)

    def rolled(sim: Simulation, _) -> None:
        d = sim.disks
        new = (d.born[: d.n] >= test.step0) & (d.generation[: d.n] > 0)  # this pass's fragments
        depth = (float(np.mean(sim.notes["base_surface"] - d.pos[: d.n, 1][new])) if new.any()
                 else np.nan)
        top = rows_of(sim, test.top_row)
        sim.write_events("events/passes", {
            "pass": test.current, "force": force, "step": test.step0,
            "n_broken": sim.n_broken - test.broken0,
            "surface_settlement": test.surface0 - float(sim.disks.pos[top, 1].mean()),
            "break_depth": depth})
        sim.snapshot()

    def progress(s: Simulation) -> float:
        return test.current / (cfg.passes + 1)

    return [*(Stage(f"wheel pass {p}: ramp", ramp(k), fraction=progress)
              for k in range(1, RAMP_CHUNKS + 1)),
            Stage(f"wheel pass {p}", roll, check_every=50, fraction=progress, end=rolled,
                  until=lambda s: s.disks.pos[rows_of(s, [test.wheel])[0], 0] >= end)]


def load(sc: Scenario) -> list[Stage]:
    cfg = sc.study
    test = Passes(top_row=np.zeros(0, np.int64), stage=1)

    def wheel_on(sim: Simulation) -> None:
        first_top = int(sim.notes["asphalt_top_row_first_id"])
        per_row = int(np.floor(sc.box.width / (2.0 * cfg.asphalt_radius) + 1e-9))
        test.top_row = np.arange(first_top, first_top + per_row - ((cfg.asphalt_rows - 1) % 2))
        test.surface0 = float(sim.disks.pos[rows_of(sim, test.top_row), 1].mean())
        test.wheel = int(sim.add_disks(
            [cfg.wheel_margin + cfg.wheel_radius], [sim.disks.highest_point()
                                                    + 2 * cfg.wheel_radius],
            [cfg.wheel_radius], cfg.wheel_density, cfg.wheel_kn, cfg.wheel_ks, cfg.wheel_mu,
            crushable=False)[0])
        sim.snapshot()

    stages = [edit("the wheel", wheel_on)]
    for p in range(cfg.passes + 1):
        stages += wheel_pass(sc, test, p, cfg.seating_force if p == 0 else cfg.wheel_force)
    return observed(observe, test, stages)


# --- how the study is read ----------------------------------------------------------------
PASS_COLUMNS = ("pass", "force", "n_broken", "surface_settlement", "break_depth")


def summary(run) -> dict:
    passes = run.table("events/passes")
    return {k: passes.get(k, np.zeros(0)) for k in PASS_COLUMNS}


def headlines(run, summary: dict) -> dict:
    settlement = summary["surface_settlement"]
    return {"surface_settlement": float(settlement[-1]) if len(settlement) else math.nan}


def findings(run) -> dict:
    passes = summary(run)
    if not len(passes["pass"]):
        return {}
    number, breaks = np.asarray(passes["pass"]), np.asarray(passes["n_broken"], dtype=float)
    counted = number >= 1  # pass 0 seats the wheel
    total = breaks[counted].sum()
    if total <= 0:
        return {}
    return {"breaks_share_passes_1_5": float(breaks[counted & (number <= 5)].sum() / total),
            "breaks_share_after_pass_11": float(breaks[number > 11].sum() / total)}


PASS = Axis("pass", "pass")
STUDY = register(Study(
    "pavement", PavementTable, "asphalt layer and wheel passes", build, prepare, load,
    "Flexible pavement under a rolling wheel", Axis("pass", "wheel pass"),
    Axis("surface_settlement", "surface settlement [mm]", 1e3), "wheel_speed", summary,
    headlines,
    (("wheel passes (the first seats the wheel)", ("study", "pass", "count"), 1.0),
     ("surface settlement after the last pass [mm]", ("study", "surface_settlement", -1), 1e3),
     ("breaks in the passes", ("study", "n_broken", "sum"), 1.0)),
    makes_bonds=True,
    columns=("stage", "pass", "surface_settlement", "wheel_load", "wheel_x", "wheel_y"),
    figures=(FigureSpec("pavement", (
        Panel(PASS, (Curve("n_broken"),), "grains broken in the pass", kind="increase_of",
              by="pass"),
        Panel(PASS, (Curve("surface_settlement", scale=1e3),), "surface settlement [mm]",
              kind="last_of", by="pass")),
        needs=("surface_settlement", "pass")),),
    findings_figures=findings))
