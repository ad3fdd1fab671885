"""Error against run time: ``crushsim study``, a ladder of the usual speed-ups from one sample.

Every control a DEM user reaches for buys time with accuracy: a larger timestep (``[numerics]
safety``), faster loading (the protocol's loading speed times 2, 5, 10), mass scaling
(``[breakage] mass_scaling``) and a comminution limit (``[breakage] min_radius_over_radius``).
From one recorded sample (``runner.record_sample``) the reference run uses the finest settings:
safety 0.1, the file's loading speed, no mass scaling and the file's comminution limit; each
other run
changes one control from the reference, and a "noise floor" run changes the timestep by 0.1 %:
granular assemblies are chaotic, so two runs that differ by round-off drift apart, and an error
below the noise floor's is not a measured effect of the control. For every run the study's headline figures (HEADLINES)
are compared with the reference's: the relative error of each and their largest, next to the
energy-closure error, the inertial number of the loading and the run's wall-clock time.

A run that goes unstable is kept in the table as such, with the reason: a setting that gives
nonsense is reported, not averaged in.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from crushsim.analysis.report import headlines, json_safe, open_run
from crushsim.engine import UnstableRun
from crushsim.output.plots import save_figure
from crushsim.output.report_figures import work_precision_figure
from crushsim.runner import record_sample, run_scenario
from crushsim.scenario import Scenario, Speed

#: the loading speed of each protocol: its table's field
LOADING_SPEED = {"oedometer": "wall_speed", "direct_shear": "shear_speed",
                 "ring_shear": "shear_speed", "biaxial": "axial_speed", "pile": "speed",
                 "footing": "speed", "ballast": "cycle_speed", "pavement": "wheel_speed"}
SAFETIES = (0.8, 0.4, 0.2)
REFERENCE_SAFETY = 0.1
NOISE = 1e-3  # relative change of the timestep of the noise-floor run
SPEED_FACTORS = (2.0, 5.0, 10.0)
# disks below the limit do not break. Finer limits than the file's are tried too, but with a break
# force P = pi r sigma_max that does not shrink with r (sigma ~ 1/r) and a contact stiffness that
# does not either, a fragment smaller than about 6 P / k overlaps its partner by more than a
# sixth of its radius when it meets the criterion: such runs stop (engine.MAX_BREAK_OVERLAP).
COMMINUTION = (("none", 0.0), ("R/36", 1.0 / 36.0 + 1e-9), ("R/6", 1.0 / 6.0 + 1e-9),
               ("0.6 R", 0.6))


@dataclass(frozen=True)
class Variant:
    control: str  # "reference", "safety", "speed", "mass scaling", "comminution"
    setting: str
    scenario: Scenario


def _with(sc: Scenario, table: str, **changes) -> Scenario:
    return dataclasses.replace(sc, **{table: dataclasses.replace(getattr(sc, table), **changes)})


def variants(sc: Scenario) -> list[Variant]:
    """The reference and one variant per rung of each control."""
    ref = _with(sc, "numerics", safety=REFERENCE_SAFETY, dt=None)
    limit = ""
    if ref.breakage is not None:
        ref = _with(ref, "breakage", mass_scaling=False)
        limit = f", comminution limit {ref.breakage.min_radius_over_radius:g} R"
    out = [Variant("reference", f"safety {REFERENCE_SAFETY:g}, speed x1, no mass scaling{limit}",
                   ref)]
    # a change too small to matter: how far a run drifts from the reference by chaos alone
    out.append(Variant("noise floor", f"safety {REFERENCE_SAFETY * (1 + NOISE):g}",
                       _with(ref, "numerics", safety=REFERENCE_SAFETY * (1 + NOISE))))
    out += [Variant("safety", f"{s:g}", _with(ref, "numerics", safety=s)) for s in SAFETIES]
    protocol = sc.run.protocol
    speed: Speed = getattr(getattr(sc, protocol), LOADING_SPEED[protocol])
    out += [Variant("speed", f"x{f:g}", _with(ref, protocol, **{
        LOADING_SPEED[protocol]: Speed(speed.value * f, speed.unit)})) for f in SPEED_FACTORS]
    if ref.breakage is not None:
        out.append(Variant("mass scaling", "on", _with(ref, "breakage", mass_scaling=True)))
        out += [Variant("comminution", label, _with(ref, "breakage", min_radius_over_radius=v))
                for label, v in COMMINUTION if v != ref.breakage.min_radius_over_radius]
    return out


def inertial_number(path: Path) -> float:
    """The median inertial number of the loading stage when the protocol records it (its
    largest is a transient: the platen meeting the sample)."""
    h = open_run(path).last_stage
    return float(np.nanmedian(h["inertial_number"])) if "inertial_number" in h else math.nan


def relative_errors(figures: dict, reference: dict) -> dict[str, float]:
    """|x - x_ref| / |x_ref| for each headline figure both runs have (NaN where either lacks)."""
    out = {}
    for k, ref in reference.items():
        x = figures.get(k, math.nan)
        out[k] = abs(x - ref) / abs(ref) if ref and math.isfinite(ref) and math.isfinite(x) else math.nan
    return out


def run_study(sc: Scenario, out: Path, progress=lambda message: None) -> dict:
    """Record the sample, run every variant from it, compare; writes ``study.json`` and
    ``study.md`` into ``out`` and returns the rows."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    sample = record_sample(sc, out / f"{sc.run.name}_sample.h5")
    rows = []
    for k, v in enumerate(variants(sc)):
        path = out / f"{sc.run.name}_{k:02d}.h5"
        progress(f"{v.control} {v.setting}: {path}")
        start = time.perf_counter()
        row = {"control": v.control, "setting": v.setting, "file": str(path)}
        try:
            summary = run_scenario(v.scenario, path, overwrite=True, plots=False, sample=sample,
                                   checkpoints=False)  # (writing them would blur the timings)
            row.update(status=summary.status, energy_error=summary.energy_error,
                       steps=summary.steps, headlines=headlines(path),
                       inertial_number=inertial_number(path))
        except UnstableRun as exc:
            row.update(status="unstable", message=str(exc), headlines={})
        row["wall_seconds"] = time.perf_counter() - start
        rows.append(row)
    compare(rows)
    (out / "study.json").write_text(json.dumps(json_safe(rows), indent=1))
    (out / "study.md").write_text(markdown(sc, rows))
    save_figure(work_precision_figure(rows, sc.run.name), out / "study.png")
    return {"rows": rows, "sample": str(sample)}


def compare(rows: list[dict]) -> None:
    """Add to each row its relative errors against the reference (the first row), the largest,
    and ``beyond_noise``: the largest ratio of an error to the noise floor's error of the same
    figure (below 1: not told apart from chaos)."""
    reference = rows[0]["headlines"]
    for row in rows:
        row["errors"] = relative_errors(row["headlines"], reference) if row["headlines"] else {}
        finite = [e for e in row["errors"].values() if math.isfinite(e)]
        row["max_error"] = max(finite) if finite else math.nan
    noise = next((r["errors"] for r in rows if r["control"] == "noise floor"), {})
    for row in rows:
        ratios = [e / noise[k] for k, e in row["errors"].items()
                  if math.isfinite(e) and noise.get(k) and math.isfinite(noise[k])]
        row["beyond_noise"] = max(ratios) if ratios else math.nan


def markdown(sc: Scenario, rows: list[dict]) -> str:
    names = list(rows[0]["headlines"])
    head = ["control", "setting", "wall s", "energy error", "inertial number", "max error",
            "x noise"]
    lines = [f"# Error against run time: {sc.run.name}", "",
             "Relative error of each headline figure against the reference run (the first row); "
             "x noise: the largest ratio of an error to the noise floor's for the same figure.",
             "", "| " + " | ".join(head + names) + " |", "|" + "---|" * (len(head) + len(names))]
    for r in rows:
        if r["status"] == "unstable":
            cells = [r["control"], r["setting"], f"{r['wall_seconds']:.1f}",
                     "unstable: " + r["message"].split(";")[0]] + [""] * (len(head) - 4 + len(names))
        else:
            cells = [r["control"], r["setting"], f"{r['wall_seconds']:.1f}",
                     f"{r['energy_error']:.2e}", f"{r['inertial_number']:.2e}",
                     f"{r['max_error']:.3f}", f"{r['beyond_noise']:.2f}"]
            cells += [f"{r['headlines'].get(k, math.nan):.4g} ({r['errors'].get(k, math.nan):.3f})"
                      for k in names]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
