"""The progress line of a run on the terminal (rich) and its log file beside the output.

``Reporter(sim)`` is a ``Simulation.progress`` callback: on a terminal (not with ``--quiet``,
nor when stderr is a pipe or file) it redraws, at most ``REFRESH`` times a second, one line: the stage, a bar with percent and ETA where the stage knows how far along it
is (``Simulation.fraction``), the step, steps per second (the running average of the stage),
dt and dt / dt_crit, the breaks so far and the physical state (``state_text``: the study's
deformation and response, as its plug-in names them, from the last history row); the percent
never falls within a stage. Each stage change is a line in the log.
"""

from __future__ import annotations

import math
import re
import time
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, Progress, TaskProgressColumn, TextColumn, TimeRemainingColumn

REFRESH = 4.0  # redraws a second at most


def _axis_text(axis, row: dict) -> str | None:
    """``axis`` (a study's ``Axis``: column, "label [unit]", scale) read off ``row``:
    "label value unit", or None where the row has no finite value."""
    value = row.get(axis.column)
    if value is None or not math.isfinite(value):
        return None
    m = re.fullmatch(r"(.*?)\s*\[(.*)\]", axis.label)
    name, unit = (m.group(1), m.group(2)) if m else (axis.label, "")
    unit = "" if unit in ("-", "") else f" {unit}"
    return f"{name} {value * axis.scale:.4g}{unit}"


def state_text(sim) -> str:
    """The physical state of the run for the progress line: the study's deformation and main
    response (``Study.deformation``, ``Study.main_curve``) in the last history row, where it
    has them (a preparation stage often has neither)."""
    from crushsim.study import registry

    study = registry().get(sim.sc.run.protocol)
    row = getattr(sim, "last_row", None) or {}
    if study is None or not row:
        return ""
    parts = [_axis_text(axis, row) for axis in (study.deformation, study.main_curve)]
    return ", ".join(p for p in parts if p)


class Reporter:
    """``log``: the log file, opened (appended to) when the run begins (``begin``, or the first
    progress call): lines written before that wait, so a run refused before it began leaves no
    log, nor a line in one."""

    def __init__(self, log: Path | None, quiet: bool = False):
        self.log_path = log
        self.log = None
        self.waiting: list[str] = []
        console = Console(stderr=True)
        # no bar when asked, or when stderr is not a terminal (a pipe, a batch job's log)
        self.bar = None if quiet or not console.is_terminal else Progress(
            TextColumn("{task.description}"), BarColumn(), TaskProgressColumn(),
            TimeRemainingColumn(), TextColumn("{task.fields[info]}"), console=console,
            transient=False)
        self.task = None
        self.stage = None
        self.last = 0.0
        self.stage_start = (0.0, 0)  # wall time and step when the stage began
        self.done = 0.0  # the largest fraction of the stage shown so far, percent

    @property
    def begun(self) -> bool:
        return self.log is not None or self.log_path is None

    def begin(self) -> None:
        """The run has begun: open the log and write the lines waiting."""
        if self.log is None and self.log_path is not None:
            self.log = open(self.log_path, "a", encoding="utf-8")
            self.log.writelines(self.waiting)
            self.log.flush()
            self.waiting.clear()

    def write(self, line: str) -> None:
        """One line into the log (once the run has begun), with the wall-clock time."""
        text = f"{time.strftime('%Y-%m-%d %H:%M:%S')} {line}\n"
        if self.log is not None:
            try:
                self.log.write(text)
                self.log.flush()
            except OSError:  # a full device: the log is best effort, the terminal says it all
                pass
        elif self.log_path is not None:
            self.waiting.append(text)

    def __call__(self, sim) -> None:
        self.begin()
        now = time.perf_counter()
        if sim.stage != self.stage:
            self.stage = sim.stage
            self.stage_start = (now, sim.step)
            self.done = 0.0
            self.write(f"stage {sim.stage or '(unnamed)'} begins at step {sim.step}, "
                       f"t = {sim.t:.6g} s, {sim.disks.n} disks, {sim.n_broken} breaks")
            if self.bar is not None:
                if self.task is not None:
                    self.bar.stop_task(self.task)
                self.task = self.bar.add_task(sim.stage or "run", total=None, info="")
        elif now - self.last < 1.0 / REFRESH:
            return
        self.last = now
        if self.bar is None:
            return
        wall, step0 = self.stage_start
        rate = (sim.step - step0) / (now - wall) if now > wall else 0.0
        info = (f"step {sim.step}  {rate:.3g} steps/s  dt {sim.dt:.3g} s = "
                f"{sim.dt / sim.dt_crit:.2g} dt_crit  {sim.n_broken} breaks")
        state = state_text(sim)
        if state:
            info += f"  {state}"
        done = self.shown_fraction(sim)
        self.bar.update(self.task, total=100.0 if done is not None else None,
                        completed=done or 0.0, info=info)

    def shown_fraction(self, sim) -> float | None:
        """How far along the stage is, percent, as the bar shows it: the stage's own fraction
        (``Simulation.fraction``; None: unknown), clipped to [0, 100] and never below what was
        shown before in the stage (a fraction read off a force falls at every break)."""
        if sim.fraction is None:
            return None
        self.done = max(self.done, 100.0 * min(max(float(sim.fraction(sim)), 0.0), 1.0))
        return self.done

    def __enter__(self) -> Reporter:
        if self.bar is not None:
            self.bar.start()
        return self

    def __exit__(self, *exc) -> None:
        if self.bar is not None:
            self.bar.stop()
        if self.log:
            try:
                self.log.close()
            except OSError:
                pass
