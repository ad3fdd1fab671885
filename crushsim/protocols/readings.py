"""How studies are read, where several share a rule: shear friction, the first break.

``run`` is an ``analysis.report.RunFile`` (see crushsim.study).
"""

from typing import Callable

import numpy as np

from crushsim.measures import strength


def first_break_steps(run) -> np.ndarray:
    """The steps of the breakage events (empty for an unbreakable run)."""
    return np.asarray(run.table("events/breakage").get("step", np.zeros(0)))


def breaks_in_loading(run) -> int:
    """How many disks broke during the loading (the last stage's rows on)."""
    h = run.last_stage
    return int(np.count_nonzero(first_break_steps(run) >= h["step"][0])) if len(h["step"]) else 0


def friction_summary(column: str) -> Callable:
    """summary(run): the peak and residual of ``column`` against the shear displacement."""
    def summary(run) -> dict:
        h = run.last_stage
        return {"friction": strength.peak_and_residual(h["shear_displacement"], h[column])}
    return summary


def friction_headlines(run, summary: dict) -> dict:
    return {"peak_friction": summary["friction"]["peak"],
            "residual_friction": summary["friction"]["residual"]}


def friction_figures(what: str) -> tuple:
    """The report's key figures of a shear test whose friction measure is ``what``."""
    return ((f"peak {what}", ("study", "friction", "peak"), 1.0),
            (f"residual {what}", ("study", "friction", "residual"), 1.0))
