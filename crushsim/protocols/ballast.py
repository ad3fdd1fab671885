"""Railway ballast under cyclic sleeper loads.

``prepare``: settle the ballast; compact it with a temporary top wall until the largest contact
force is ``compact_to`` of the break force, unload, delete the wall (construct.compact); embed
three sleepers (``sleeper_width`` x ``sleeper_height``, ``sleeper_gap`` apart and
``sleeper_margin`` from the side walls, bases at ``bed`` above the bottom), one rigid body,
deleting the disks they overlap; seat them: down at ``seat_speed`` until the largest contact
force is ``seat_to`` of the break force, then up until they carry no force. Their base level
then is the reference level. The state after it is the recorded sample.
``load``: ``cycles`` load cycles (kernels.motion.cycle_loading): down at ``cycle_speed`` until
the total force reaches ``cycle_force``, up at the same speed until it is zero; the kernel turns
the sleepers in the step a bound is reached.

History columns: stage, cycle (the cycle under way, from 1), sleeper_disp (the sleepers' base
below the reference level, m), sleeper_force (the upward force of the disks on the three, N),
sleeper_force_1..3 (each sleeper's), permanent_deformation (sleeper_disp at the end of the last
completed cycle, when the force returned to zero, m). Table ``events/cycles``: cycle, step,
permanent_deformation, max_disp (m), n_broken (disks broken so far).
"""

import math
from dataclasses import dataclass

import numpy as np

from crushsim.assembly.walls import rectangle
from crushsim.engine import Simulation
from crushsim.protocols.budget import travel_steps
from crushsim.protocols.construct import (ConstructionError, compact_to_force, container, embed,
                                          force_ratio, layer_report)
from crushsim.protocols.settle import deposit, settle
from crushsim.stages import Stage, edit, observed
from crushsim.scenario import Scenario, Speed, key
from crushsim.study import Axis, Curve, FigureSpec, Panel, Study, register

SLEEPERS = "sleepers"
SEGMENTS_PER_SLEEPER = 4  # build.walls.rectangle


_COMPACT_TO = "compact until the largest contact force is this fraction of the break force"


@dataclass(frozen=True)
class BallastTable:
    """[ballast]: a ballast bed compacted by a temporary top wall; three sleepers, one rigid
    body, seated and then loaded cyclically between zero and a total force."""
    compact_speed: Speed = key("temporary top wall speed, m/step or m/s", Speed(1e-7, "m/step"))
    compact_to: float = key(_COMPACT_TO, 0.9, gt=0.0, le=1.0)
    sleeper_width: float = key("sleeper width, m", 0.3, gt=0.0)
    sleeper_height: float = key("sleeper height, m", 0.15, gt=0.0)
    sleeper_gap: float = key("clear distance between sleepers, m", 0.3, ge=0.0)
    sleeper_margin: float = key("clear distance of the outer sleepers from the side walls, m",
                                 0.3, ge=0.0)
    bed: float = key("height of the sleepers' base above the bottom, m", 0.45, gt=0.0)
    seat_speed: Speed = key("seating speed, m/step or m/s", Speed(1e-7, "m/step"))
    seat_to: float = key("seat until the largest contact force is this fraction of the break "
                          "force", 0.5, gt=0.0, le=1.0)
    cycle_speed: Speed = key("speed of the sleepers in the cycles, m/step or m/s",
                              Speed(5e-7, "m/step"))
    cycle_force: float = key("total sleeper force at which a cycle turns back, N", 62e3, gt=0.0)
    cycles: int = key("number of load cycles", 200, ge=1)

    def check(self, sc) -> None:
        span = 2 * self.sleeper_margin + 3 * self.sleeper_width + 2 * self.sleeper_gap
        if span > sc.box.width * (1 + 1e-9):
            raise ValueError(f"[ballast] sleepers: 2 sleeper_margin + 3 sleeper_width + 2 "
                             f"sleeper_gap = {span:g} m is wider than [box] width = "
                             f"{sc.box.width:g} m; narrow them or widen the box")
        if self.bed >= sc.box.height:
            raise ValueError(f"[ballast] bed = {self.bed!r}: must be less than [box] height = "
                             f"{sc.box.height:g} m")


@dataclass
class Cycles:
    reference: float  # base level of the sleepers after seating, m
    stage: int = 0
    completed: int = 0
    permanent: float = np.nan
    max_disp: float = 0.0


def build(sc: Scenario) -> tuple:
    return container(sc)


def base_level(sim: Simulation) -> float:
    """Height of the sleepers' base, m."""
    return float(sim.walls.segments(SLEEPERS)[:, [1, 3]].min())


def observe(test: Cycles, sim: Simulation) -> dict[str, float]:
    w = sim.walls
    row = {"stage": float(test.stage), "cycle": float(test.completed + 1), "sleeper_disp": np.nan,
           "sleeper_force": np.nan, "permanent_deformation": test.permanent,
           **{f"sleeper_force_{k + 1}": np.nan for k in range(3)}}
    if SLEEPERS in w.body_names:
        forces = w.force[w.body == w.body_index(SLEEPERS), 1].reshape(-1, SEGMENTS_PER_SLEEPER)
        each = forces.sum(axis=1)
        row["sleeper_disp"] = test.reference - base_level(sim)
        row["sleeper_force"] = float(each.sum())
        row.update({f"sleeper_force_{k + 1}": float(f) for k, f in enumerate(each)})
        test.max_disp = max(test.max_disp, row["sleeper_disp"])
    return row


def sleeper_segments(cfg) -> list:
    """The three sleepers' rectangles (the scenario check made sure they fit the box)."""
    segments = []
    for k in range(3):
        x0 = cfg.sleeper_margin + k * (cfg.sleeper_width + cfg.sleeper_gap)
        segments += rectangle(x0, cfg.bed, x0 + cfg.sleeper_width, cfg.bed + cfg.sleeper_height)
    return segments


def seat(sc) -> list[Stage]:
    """Seat the sleepers: down until the largest contact force is ``seat_to`` of the break
    force, back up until they carry no force, stopped."""
    cfg = sc.study

    def move(direction: float):
        def begin(sim: Simulation) -> int:
            speed = cfg.seat_speed.per_second(sim.dt0)
            sim.move_body(SLEEPERS, 0.0, direction * speed)
            return travel_steps(cfg.bed, speed, sim.dt0)
        return begin

    return [Stage("seat", move(-1.0), until=lambda s: force_ratio(s) >= cfg.seat_to,
                  check_every=10),
            Stage("seat: lift", move(1.0), until=lambda s: s.walls.body_force(SLEEPERS)[1] <= 0.0,
                  check_every=10),
            edit("seated", lambda s: s.move_body(SLEEPERS, 0.0, 0.0))]


def prepare(sc: Scenario) -> list[Stage]:
    cfg = sc.study

    def embed_sleepers(sim: Simulation) -> None:
        sim.notes.update(layer_report(sim, sc.box.width, sc.gravity.g if sc.gravity else 0.0))
        sim.notes["embedding_deleted"] = embed(sim, SLEEPERS, sleeper_segments(cfg))

    def reference(sim: Simulation) -> None:
        sim.notes["reference_level"] = base_level(sim)
        sim.notes["seat_travel"] = cfg.bed - base_level(sim)

    stages = [*deposit(sc), *compact_to_force(sc), settle(sc),
              edit("embed the sleepers", embed_sleepers), settle(sc), *seat(sc), settle(sc),
              edit("reference level", reference)]
    return observed(observe, Cycles(reference=np.nan), stages)


def load(sc: Scenario) -> list[Stage]:
    cfg = sc.study
    test = Cycles(reference=np.nan, stage=1)

    def begin(sim: Simulation) -> int:
        test.reference = float(sim.notes["reference_level"])
        speed = cfg.cycle_speed.per_second(sim.dt0)
        sim.set_cycle(SLEEPERS, (0.0, -1.0), speed, cfg.cycle_force, 0.0)
        sim.snapshot()
        stroke = int(0.1 * cfg.bed / (speed * sim.dt0))  # a generous bound on one way of a cycle
        return 2 * stroke * cfg.cycles * 50

    def turned(s: Simulation) -> None:  # one events/cycles row per cycle, the force back to 0
        if s.cycle_direction(SLEEPERS) < 0:  # turned back at the top force
            return
        test.completed += 1
        test.permanent = test.reference - base_level(s)
        row = {"cycle": test.completed, "step": s.step, "permanent_deformation": test.permanent,
               "max_disp": test.max_disp, "n_broken": s.n_broken}
        s.write_events("events/cycles", row)
        s.record(check=False)
        test.max_disp = 0.0
        if test.completed >= cfg.cycles:
            s.stop_cycle(SLEEPERS)

    def end(s: Simulation, finished: bool) -> None:
        if not finished:
            raise ConstructionError(f"{cfg.cycles} load cycles did not complete; lower "
                                    "cycle_force")

    return observed(observe, test, [Stage(
        "load cycles", begin, until=lambda s: test.completed >= cfg.cycles,
        fraction=lambda s: test.completed / cfg.cycles, on_turn=turned, end=end)])


# --- how the study is read ----------------------------------------------------------------
def summary(run) -> dict:
    cycles = run.table("events/cycles")
    perm = cycles.get("permanent_deformation", np.zeros(0))
    return {"cycles": len(perm), "permanent_deformation": perm,
            "permanent_deformation_final": float(perm[-1]) if len(perm) else math.nan,
            "breaks_by_cycle": cycles.get("n_broken", np.zeros(0))}


STUDY = register(Study(
    "ballast", BallastTable, "sleepers and load cycles", build, prepare, load,
    "Railway ballast under cyclic sleeper loads", Axis("cycle", "load cycle"),
    Axis("permanent_deformation", "permanent deformation [mm]", 1e3), "cycle_speed", summary,
    lambda run, s: {"permanent_deformation": s["permanent_deformation_final"]},
    (("load cycles", ("study", "cycles"), 1.0),
     ("permanent deformation after the last cycle [mm]",
      ("study", "permanent_deformation_final"), 1e3)),
    columns=("stage", "cycle", "permanent_deformation", "sleeper_disp", "sleeper_force",
             "sleeper_force_1", "sleeper_force_2", "sleeper_force_3"),
    figures=(FigureSpec("ballast", (
        Panel(Axis("sleeper_disp", "sleeper displacement [mm] (down > 0)", 1e3),
              (Curve("sleeper_force", scale=1e-3),), "sleeper force [kN]", kind="coloured",
              by="cycle"),
        Panel(Axis("cycle", "cycle"), (Curve("permanent_deformation", scale=1e3),),
              "permanent deformation [mm]", rows="all", kind="last_of", by="cycle")),
        needs=("sleeper_force", "sleeper_disp", "cycle", "permanent_deformation")),),
    curve_table="events/cycles"))
