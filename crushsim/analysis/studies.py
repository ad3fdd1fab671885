"""What analysis knows of each study, in one record per study: the only table of them.

A record says how the study is read: its title, its deformation axis and main curve (for the
twin and ensemble figures), the key figures the report shows (paths into ``summary.json``),
which key of its scenario table is its loading speed (for the study ladder of
``crushsim study``), the numbers it is run for (``summary(run)``), its headline figures
(``headlines(run, summary)``, the columns of studies, sweeps and ensembles) and the extra figures
its findings in the source study need (``findings_figures(run)``). ``analysis.report``,
``analysis.document``, ``analysis.source_study``, ``accuracy`` and ``ensemble`` read these
records; none of them lists the studies again. A new study is a record here (its run code is a
module of ``crushsim/protocols`` and its table a class of ``crushsim/scenario.py``).

``run`` is an ``analysis.report.RunFile``: the scenario, the ``/run`` attrs, the history (all of
it, and ``last_stage``) and the path, for the event tables.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from crushsim.analysis import strength
from crushsim.output.hdf5 import read_table


@dataclass(frozen=True)
class Axis:
    column: str   #: history column (or column of ``table``)
    label: str    #: axis label, with the unit after scaling
    scale: float = 1.0  #: shown as value * scale


@dataclass(frozen=True)
class Study:
    protocol: str
    title: str
    deformation: Axis            #: what the study's loading advances along
    main_curve: Axis             #: the response drawn against ``deformation``
    loading_speed: str           #: the key of its scenario table that sets the loading speed
    summary: Callable            #: summary(run) -> dict, the numbers the study is run for
    headlines: Callable          #: headlines(run, summary) -> {name: float}
    key_figures: tuple = ()      #: (label, path into summary.json, scale) for the report
    curve_table: str | None = None  #: main curve read from this events table, not the history
    findings_figures: Callable = field(default=lambda run: {})  #: for the source comparison
    #: compression(run) -> (stress in Pa, void ratio): the e - log stress curve of a compression
    #: test, labelled ``compression_label``; None for the other studies
    compression: Callable | None = None
    compression_label: str = ""
    #: region(run, snapshot) -> (x0, x1, y0, y1): where its packing is measured, None for the
    #: layer from y = 0 up to its surface across the box's width; a study whose walls move
    #: sideways says where they are
    region: Callable | None = None


def _events(run) -> dict:
    return read_table(run.path, "events/breakage") or {}


def _first_break_steps(run) -> np.ndarray:
    return np.asarray(_events(run).get("step", np.zeros(0)))


# --- oedometer ---------------------------------------------------------------------------------
#: the oedometer's halves are compared once the top force passes this share of its largest
LOADED = 0.1


def _oedometer_summary(run) -> dict:
    h = run.last_stage
    stress = h["top_force"] / run.scenario.box.width
    ok = stress > 0
    out = {"max_top_force": float(h["top_force"].max())}
    if ok.sum() >= 6:
        out["yield"] = strength.yield_point(stress[ok], h["void_ratio"][ok])
    return out


def _oedometer_headlines(run, summary: dict) -> dict:
    out = {}
    steps = _first_break_steps(run)
    if len(steps):
        out["first_break_top_force"] = float(np.interp(steps.min(), run.history["step"],
                                                       run.history["top_force"]))
    if "yield" in summary:
        out["yield_stress"] = summary["yield"]["stress"]
    return out


def _oedometer_findings(run) -> dict:
    h, out = run.history, {}
    # once the platen carries load: at first the upper band holds the platen's gap
    gap = np.asarray(h["void_ratio_upper"]) - np.asarray(h["void_ratio_lower"])
    force = np.nan_to_num(np.asarray(h["top_force"]))
    loaded = np.isfinite(gap) & (force >= LOADED * force.max()) & (force > 0)
    if loaded.any():
        out["upper_minus_lower_void_ratio"] = float(gap[loaded].max())
        out["final_upper_minus_lower_void_ratio"] = float(gap[loaded][-1])
    events = _events(run)
    steps = np.asarray(events.get("step", np.zeros(0)))
    if len(steps):
        first = np.argsort(steps, kind="stable")[:5]
        mid = 0.5 * np.interp(steps[first], h["step"], h["top_y"])
        out["upper_share_first_breaks"] = float(np.mean(np.asarray(events["y"])[first] > mid))
    return out


def _oedometer_compression(run) -> tuple[np.ndarray, np.ndarray]:
    h = run.last_stage
    return np.asarray(h["top_force"]) / run.scenario.box.width, h["void_ratio"]


# --- shear tests ---------------------------------------------------------------------------------
def _friction_summary(column: str) -> Callable:
    def summary(run) -> dict:
        h = run.last_stage
        return {"friction": strength.peak_and_residual(h["shear_displacement"], h[column])}
    return summary


def _friction_headlines(run, summary: dict) -> dict:
    return {"peak_friction": summary["friction"]["peak"],
            "residual_friction": summary["friction"]["residual"]}


FRICTION_FIGURES = (("peak {}", ("study", "friction", "peak"), 1.0),
                    ("residual {}", ("study", "friction", "residual"), 1.0))


def _friction_figures(what: str) -> tuple:
    return tuple((label.format(what), path, scale) for label, path, scale in FRICTION_FIGURES)


# --- biaxial ---------------------------------------------------------------------------------
def _biaxial_summary(run) -> dict:
    h = run.last_stage
    k = int(np.nanargmax(h["deviator"]))
    s3, s1 = float(h["sigma_xx"][k]), float(h["sigma_yy"][k])
    return {"peak_deviator": float(h["deviator"][k]), "sigma3": s3, "sigma1": s1,
            "axial_strain_at_peak": float(h["axial_strain"][k]),
            "phi_deg": math.degrees(math.asin((s1 - s3) / (s1 + s3)))}


def _biaxial_headlines(run, summary: dict) -> dict:
    """The friction angle at the peak; the isotropic test (no shear) has no peak to speak of:
    its void ratio at the end instead."""
    if run.scenario.biaxial.axial_strain == 0:
        return {"final_void_ratio": float(run.last_stage["void_ratio"][-1])}
    return {"phi_deg": summary["phi_deg"]}


def _biaxial_findings(run) -> dict:
    out = {}
    stress, e = _isotropic_compression(run)
    if len(stress) >= 6:  # the isotropic test: the yield of its e - log stress curve
        out["isotropic_yield_stress"] = strength.yield_point(stress, e)["stress"]
    steps = _first_break_steps(run)
    if len(steps):
        h = run.history
        mean_stress = 0.5 * (np.asarray(h["sigma_xx"]) + np.asarray(h["sigma_yy"]))
        out["first_break_mean_stress"] = float(np.interp(steps.min(), h["step"], mean_stress))
    return out


def _isotropic_compression(run):
    """The isotropic test (no axial strain): void ratio against the mean stress."""
    if run.scenario.biaxial.axial_strain != 0:
        return np.zeros(0), np.zeros(0)
    h = run.last_stage
    return 0.5 * (np.asarray(h["sigma_xx"]) + np.asarray(h["sigma_yy"])), h["void_ratio"]


def _biaxial_region(run, snap) -> tuple[float, float, float, float]:
    """Inside the walls of the last snapshot: the side walls move with the confining servo."""
    seg = np.asarray(snap["walls"], dtype=float).reshape(-1, 4)
    vertical = np.isclose(seg[:, 0], seg[:, 2])
    sides, ends = seg[vertical, 0], seg[~vertical][:, [1, 3]].mean(axis=1)
    return float(sides.min()), float(sides.max()), float(ends.min()), float(ends.max())


# --- field studies ---------------------------------------------------------------------------
PILE_FORCES = ("tip_force", "shaft_force", "pile_force")


def _pile_summary(run) -> dict:
    h = run.last_stage
    return {name: {"peak": float(np.nanmax(h[name])), "mean": float(np.nanmean(h[name])),
                   "final": float(h[name][-1])} for name in PILE_FORCES} | {
            "penetration": float(h["penetration"][-1])}


def _footing_summary(run) -> dict:
    h, width = run.last_stage, run.scenario.footing.width
    cap = strength.bearing_capacity(h["settlement"], h["footing_pressure"], width)
    gamma = run.run.get("unit_weight", math.nan)
    return {"bearing_capacity": cap, "unit_weight": gamma,
            "n_gamma": strength.n_gamma(cap["q_ult"], gamma, width)}


def _ballast_summary(run) -> dict:
    cycles = read_table(run.path, "events/cycles") or {}
    perm = cycles.get("permanent_deformation", np.zeros(0))
    return {"cycles": len(perm), "permanent_deformation": perm,
            "permanent_deformation_final": float(perm[-1]) if len(perm) else math.nan,
            "breaks_by_cycle": cycles.get("n_broken", np.zeros(0))}


PASS_COLUMNS = ("pass", "force", "n_broken", "surface_settlement", "break_depth")


def _pavement_summary(run) -> dict:
    passes = read_table(run.path, "events/passes") or {}
    return {k: passes.get(k, np.zeros(0)) for k in PASS_COLUMNS}


def _pavement_headlines(run, summary: dict) -> dict:
    settlement = summary["surface_settlement"]
    return {"surface_settlement": float(settlement[-1]) if len(settlement) else math.nan}


def _pavement_findings(run) -> dict:
    summary = _pavement_summary(run)
    if not len(summary["pass"]):
        return {}
    passes, breaks = np.asarray(summary["pass"]), np.asarray(summary["n_broken"], dtype=float)
    counted = passes >= 1  # pass 0 seats the wheel
    total = breaks[counted].sum()
    if total <= 0:
        return {}
    return {"breaks_share_passes_1_5": float(breaks[counted & (passes <= 5)].sum() / total),
            "breaks_share_after_pass_11": float(breaks[passes > 11].sum() / total)}


STUDIES: dict[str, Study] = {s.protocol: s for s in (
    Study("oedometer", "Oedometer (confined compression)",
          Axis("strain", "axial strain [-]"), Axis("top_force", "top wall force [kN]", 1e-3),
          "wall_speed", _oedometer_summary, _oedometer_headlines,
          (("largest top force [kN]", ("study", "max_top_force"), 1e-3),
           ("yield stress [kPa]", ("study", "yield", "stress"), 1e-3),
           ("first break: contact force P [N]", ("breakage", "first_break", "P"), 1.0),
           ("first break: axial strain", ("breakage", "first_break", "strain"), 1.0)),
          findings_figures=_oedometer_findings, compression=_oedometer_compression,
          compression_label="vertical stress [kPa]"),
    Study("direct_shear", "Direct shear",
          Axis("shear_displacement", "shear displacement [mm]", 1e3),
          Axis("tau_over_sigma", "tau / sigma [-]"), "shear_speed",
          _friction_summary("tau_over_sigma"), _friction_headlines,
          _friction_figures("tau / sigma")),
    Study("ring_shear", "Ring shear",
          Axis("shear_displacement", "shear displacement [cm]", 1e2),
          Axis("friction", "mobilised friction [-]"), "shear_speed",
          _friction_summary("friction"), _friction_headlines,
          _friction_figures("mobilised friction")),
    Study("biaxial", "Biaxial compression",
          Axis("axial_strain", "axial strain [-]"), Axis("deviator", "deviator stress [kPa]", 1e-3),
          "axial_speed", _biaxial_summary, _biaxial_headlines,
          (("peak deviator stress [kPa]", ("study", "peak_deviator"), 1e-3),
           ("mobilised friction angle at the peak [deg]", ("study", "phi_deg"), 1.0),
           ("axial strain at the peak", ("study", "axial_strain_at_peak"), 1.0)),
          findings_figures=_biaxial_findings, compression=_isotropic_compression,
          compression_label="mean stress [kPa]", region=_biaxial_region),
    Study("pile", "Driven pile",
          Axis("penetration", "penetration [cm]", 1e2), Axis("pile_force", "pile resistance [kN]",
                                                             1e-3),
          "speed", _pile_summary,
          lambda run, s: {"peak_tip_force": s["tip_force"]["peak"],
                          "mean_tip_force": s["tip_force"]["mean"]},
          (("tip force, peak [kN]", ("study", "tip_force", "peak"), 1e-3),
           ("tip force, mean [kN]", ("study", "tip_force", "mean"), 1e-3),
           ("shaft force, peak [kN]", ("study", "shaft_force", "peak"), 1e-3),
           ("shaft force, mean [kN]", ("study", "shaft_force", "mean"), 1e-3),
           ("penetration [m]", ("study", "penetration"), 1.0)),
          findings_figures=lambda run: {"mean_shaft_force": _pile_summary(run)[
              "shaft_force"]["mean"]}),
    Study("footing", "Strip footing",
          Axis("settlement", "settlement [mm]", 1e3),
          Axis("footing_pressure", "footing pressure [kPa]", 1e-3), "speed", _footing_summary,
          lambda run, s: {"bearing_capacity": s["bearing_capacity"]["q_ult"]},
          (("bearing capacity q_ult [kPa]", ("study", "bearing_capacity", "q_ult"), 1e-3),
           ("settlement at q_ult [mm]", ("study", "bearing_capacity", "settlement"), 1e3),
           ("N_gamma", ("study", "n_gamma"), 1.0)),
          findings_figures=lambda run: {"bearing_force": _footing_summary(run)[
              "bearing_capacity"]["q_ult"] * run.scenario.footing.width}),
    Study("ballast", "Railway ballast under cyclic sleeper loads",
          Axis("cycle", "load cycle"), Axis("permanent_deformation", "permanent deformation [mm]",
                                            1e3),
          "cycle_speed", _ballast_summary,
          lambda run, s: {"permanent_deformation": s["permanent_deformation_final"]},
          (("load cycles", ("study", "cycles"), 1.0),
           ("permanent deformation after the last cycle [mm]",
            ("study", "permanent_deformation_final"), 1e3)),
          curve_table="events/cycles"),
    Study("pavement", "Flexible pavement under a rolling wheel",
          Axis("pass", "wheel pass"), Axis("surface_settlement", "surface settlement [mm]", 1e3),
          "wheel_speed", _pavement_summary, _pavement_headlines,
          (("wheel passes (the first seats the wheel)", ("study", "pass", "count"), 1.0),
           ("surface settlement after the last pass [mm]", ("study", "surface_settlement", -1),
            1e3),
           ("breaks in the passes", ("study", "n_broken", "sum"), 1.0)),
          findings_figures=_pavement_findings),
)}
