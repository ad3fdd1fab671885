"""``crushsim analyze``: run files -> summary.json, summary.md and figures, twins side by side.

For each run file ``<stem>.h5`` the folder ``<out>/<stem>/`` receives ``summary.json`` (every
number below), ``summary.md`` (the same, short) and the figures: the standard set of
``output.plots.plot_run`` (the study's curves, the last snapshot coloured by generation or by the
marked strip or grid with its force chains, velocity vectors, the size distribution), the size
distributions by count and by mass with the fractal fit, D against the study's deformation
measure, and an animation of the snapshots (GIF). A crushable run and its unbreakable twin (the
same recorded sample, by SHA-256) get ``<out>/twins_<stem>/`` with their numbers side by side and
the study curve of both on one plot; biaxial runs of several confining stresses (same twin
variant) get their Mohr-Coulomb envelope in ``<out>/mohr_coulomb.json``.

Measures come from ``measures.grading``, ``analysis.strength`` and ``measures.geometry``
(exact disk-region areas, coordination).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict
from pathlib import Path

import numpy as np

from crushsim.measures import strength
from crushsim.measures import geometry, grading
from crushsim.measures.grading import material_radii
from crushsim.study import registry
from crushsim.output.hdf5 import read_snapshot, read_table
from crushsim.output.plots import mark_partial, partial_label, plot_run
from crushsim.output.plots import save_figure as _save_figure
from crushsim.output.report_figures import (twin_compression_figure, twin_figure,
                                            write_animation)
from crushsim.runfile import RunFile, open_run  # noqa: F401 (the reader; callers import it here)

ANIMATION_FRAMES = 40  # at most, spread evenly over the snapshots
RATTLER_CONTACTS = 2  # disks with fewer force-carrying contacts are rattlers (Thornton 2000)


def json_safe(value):
    """JSON-safe: numpy scalars to Python, NaN and inf to None."""
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [json_safe(v) for v in value]
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.bool_):
        return bool(value)
    return value


# --- measures of one run ----------------------------------------------------------------------
def grading_summary(rf: RunFile, cutoff: float) -> dict:
    """Fractal fit of every snapshot; Hardin, B10, Einav from the first to the last."""
    fits = []
    for k in range(rf.snapshots):
        snap = read_snapshot(rf.path, k)
        r = material_radii(snap)
        fit = grading.fractal_fit(r)
        fits.append({"step": snap["step"], **asdict(fit),
                     "d10": grading.percentile_diameter(r, 10.0),
                     "d50": grading.percentile_diameter(r, 50.0)})
    out = {"snapshots": fits}
    if rf.snapshots >= 2:
        r0 = material_radii(read_snapshot(rf.path, 0))
        r1 = material_radii(read_snapshot(rf.path, -1))
        out.update(hardin_breakage=grading.hardin_breakage(r0, r1, cutoff),
                   hardin_cutoff=cutoff, b10=grading.b10(r0, r1),
                   einav_breakage=grading.einav_breakage(r0, r1),
                   mass_exponent_last=grading.mass_exponent(fits[-1]["D"]),
                   D_3d_equivalent_last=fits[-1]["D"] + 1.0)
    return out


def breakage_summary(rf: RunFile) -> dict:
    """Breaks by generation, broken fraction, mass removed, the first break."""
    events = read_table(rf.path, "events/breakage")
    n_initial = int(rf.history["n_disks"][0]) if "n_disks" in rf.history else 0
    out = {"n_broken": int(rf.run.get("n_broken", 0)),
           "mass_removed": rf.run.get("mass_removed", 0.0),
           "mass_conserved": rf.run.get("mass_conserved", False),
           "broken_fraction_of_initial": (int(rf.run.get("n_broken", 0)) / n_initial
                                          if n_initial else math.nan)}
    if events is not None and len(events["step"]):
        gens, counts = np.unique(events["generation"], return_counts=True)
        out["broken_by_generation"] = {int(g): int(c) for g, c in zip(gens, counts)}
        first = int(np.argmin(events["step"]))
        out["first_break"] = {k: events[k][first] for k in ("step", "t", "x", "y", "r", "P",
                                                            "coordination")}
        x_name = registry()[rf.protocol].deformation.column
        h = rf.history
        if x_name in h:
            out["first_break"][x_name] = float(np.interp(events["step"][first], h["step"],
                                                         h[x_name]))
    return out


def packing_summary(rf: RunFile) -> dict:
    """Porosity and void ratio of the last snapshot (the layer from y = 0 up to its surface, the
    median top of its highest 5 % of disks, across the box, or the region the study's record
    names, e.g. inside the moving walls of the biaxial test; whole and by lower and upper half,
    exact areas; a structure inside the layer counts as void) and coordination with and
    without rattlers."""
    if rf.snapshots == 0:
        return {}
    snap = read_snapshot(rf.path, -1)
    x, y, r = snap["x"], snap["y"], snap["r"]
    region = registry()[rf.protocol].region
    if region is not None:
        left, right, bottom, top = region(rf, snap)
    else:
        surface = float(np.median(np.sort(y + r)[-max(len(r) // 20, 1):]))  # the top 5 %
        left, right, bottom, top = 0.0, rf.scenario.box.width, 0.0, min(surface,
                                                                         float((y + r).max()))
    width, mid = right - left, 0.5 * (bottom + top)
    out = {"surface": top}
    for name, (y0, y1) in {"whole": (bottom, top), "lower": (bottom, mid),
                           "upper": (mid, top)}.items():
        solid = geometry.disk_area_in_rect(x, y, r, left, right, y0, y1).sum()
        area = width * (y1 - y0)
        out[f"porosity_{name}"] = geometry.porosity(solid, area)
        out[f"void_ratio_{name}"] = geometry.void_ratio(solid, area)
    contacts = geometry.contact_counts(len(r), snap["pair_i"], snap["pair_j"], snap["wall_i"],
                                       snap["fn"], snap["wall_fn"])
    out["coordination"] = float(contacts.mean())
    held = contacts >= RATTLER_CONTACTS
    out["rattler_fraction"] = float(1.0 - held.mean())
    out["coordination_without_rattlers"] = float(contacts[held].mean()) if held.any() else math.nan
    return out


def study_summary(rf: RunFile) -> dict:
    """The numbers each study is run for (its record's ``summary``; {} before it began)."""
    h = rf.last_stage
    if not h or "step" not in h or not len(h["step"]):
        return {}
    return registry()[rf.protocol].summary(rf)


def summarize(rf: RunFile, cutoff: float) -> dict:
    run = rf.run
    kernel = run.get("kernel_seconds", 0.0)
    return json_safe({
        "file": str(rf.path), "name": rf.scenario.run.name, "protocol": rf.protocol,
        "twin": run.get("twin", ""), "status": run.get("status"), "steps": run.get("steps"),
        "n_disks": run.get("n_disks"), "wall_seconds": run.get("wall_seconds"),
        "particle_steps_per_second": run.get("particle_steps", 0) / kernel if kernel else None,
        "energy_error": run.get("energy_error"),
        "construction": {k: run[k] for k in ("layer_thickness", "unit_weight",
                                             "embedding_deleted", "compaction_travel",
                                             "n_bonds") if k in run},
        "breakage": breakage_summary(rf), "grading": grading_summary(rf, cutoff),
        "packing": packing_summary(rf), "study": study_summary(rf),
    })


def headlines(path: Path) -> dict[str, float]:
    """The study's headline figures of one run file (the error study's and a sweep's columns)."""
    rf = open_run(path)
    return _headlines(rf, study_summary(rf))


def _headlines(rf: RunFile, study: dict) -> dict[str, float]:
    out = dict(registry()[rf.protocol].headlines(rf, study)) if study else {}
    if rf.scenario.breakage is not None and rf.snapshots:
        out["final_fractal_dimension"] = grading.fractal_fit(
            material_radii(read_snapshot(rf.path, -1))).D
    return out


def member_figures(path: Path, cutoff: float = grading.HARDIN_CUTOFF) -> dict[str, float]:
    """An ensemble member's figures: the headlines, and breaks, Hardin's relative breakage,
    porosity and coordination of the last snapshot (the same for both twins, so that each
    has its paired difference), and the figures the source comparison tests
    (``analysis.source_study``, from the study's record)."""
    rf = open_run(path)
    study = study_summary(rf)  # once: the headlines and the findings' figures both need it
    out = _headlines(rf, study)
    out["n_broken"] = float(rf.run.get("n_broken", 0))
    if rf.snapshots >= 2:
        r0 = material_radii(read_snapshot(path, 0))
        r1 = material_radii(read_snapshot(path, -1))
        out["hardin_breakage"] = float(grading.hardin_breakage(r0, r1, cutoff))
    packing = packing_summary(rf)
    for key in ("porosity_whole", "coordination"):
        if key in packing:
            out[key] = float(packing[key])
    return out | (registry()[rf.protocol].findings_figures(rf) if study else {})


# --- figures ----------------------------------------------------------------------------------
def main_curve(rf: RunFile) -> tuple[np.ndarray, np.ndarray]:
    """The study's main curve (x, y) in the units of its deformation and main-curve axes; the ballast's
    comes from its per-cycle table (a history row's cycle is the one under way)."""
    study = registry()[rf.protocol]
    xk, xscale = study.deformation.column, study.deformation.scale
    yk, yscale = study.main_curve.column, study.main_curve.scale
    table = read_table(rf.path, study.curve_table) if study.curve_table else None
    h = table if table is not None else rf.last_stage
    if xk not in h or yk not in h:
        return np.zeros(0), np.zeros(0)
    return np.asarray(h[xk]) * xscale, np.asarray(h[yk]) * yscale


def compression_curve(rf: RunFile) -> tuple[np.ndarray, np.ndarray]:
    """Void ratio against the compressive stress (kPa) of a compression test (its record's
    ``compression``); empty for the other studies. Every member of an ensemble reaches the same
    stress, where they reach the stop force at different strains."""
    curve = registry()[rf.protocol].compression
    stress, e = curve(rf) if curve is not None else (np.zeros(0), np.zeros(0))
    stress, e = np.asarray(stress, dtype=float), np.asarray(e, dtype=float)
    ok = np.isfinite(e) & np.isfinite(stress) & (stress > 0)
    return stress[ok] * 1e-3, e[ok]


GRADING_STATES = 5  # at most, spread evenly over the snapshots


def _loading_at(rf: RunFile, steps) -> tuple[np.ndarray, str]:
    """The study's loading measure (its deformation axis, in the axis's units) at ``steps``,
    and its label; the step itself where the history lacks the column."""
    axis = registry()[rf.protocol].deformation
    h = rf.history
    steps = np.asarray(steps, dtype=float)
    if axis.column in h and "step" in h and len(h["step"]):
        values = np.asarray(h[axis.column], dtype=float)
        ok = np.isfinite(values)
        if ok.any():
            return np.interp(steps, h["step"][ok], values[ok]) * axis.scale, axis.label
    return steps, "step"


def _state_labels(rf: RunFile, steps) -> list[str]:
    """A label for the state at each of ``steps``: the stress of a compression test
    (``Study.compression``), else the study's loading measure."""
    from crushsim.output.style import value_text

    study = registry()[rf.protocol]
    if study.compression is not None:
        stress, _ = study.compression(rf)
        h = rf.last_stage
        stress = np.asarray(stress, dtype=float)
        if len(stress) and len(stress) == len(h.get("step", ())):
            at = np.interp(steps, h["step"], np.nan_to_num(stress)) * 1e-3
            return [value_text(study.compression_label, max(s, 0.0)) for s in at]
    x, label = _loading_at(rf, steps)
    return [value_text(label, v) if label != "step" else f"step {int(v)}" for v in x]


def _stage_starts(rf: RunFile) -> dict:
    """{time: "stage k"} where each stage after the first begins (a history with ``stage``)."""
    h = rf.history
    if "stage" not in h or "t" not in h or len(h["stage"]) < 2:
        return {}
    stage = np.nan_to_num(np.asarray(h["stage"], dtype=float), nan=-1.0)
    change = np.flatnonzero(np.diff(stage) != 0) + 1
    return {float(h["t"][k]): f"stage {int(stage[k])}" for k in change}


def _yield_kpa(rf: RunFile, summary: dict) -> float | None:
    """The yield stress (kPa) of a compression test that broke disks, from the e - log stress
    curve (measures.strength.yield_point); None where no disk broke (the fit means nothing)."""
    if not int(rf.run.get("n_broken", 0) or 0):
        return None
    found = (summary.get("study") or {}).get("yield")
    if isinstance(found, dict) and "stress" in found:  # the study's own (None: it has none)
        value = found["stress"]
        return value * 1e-3 if value is not None and math.isfinite(value) else None
    stress, e = compression_curve(rf)
    if len(stress) < 6:
        return None
    value = strength.yield_point(stress, e)["stress"]
    return value if math.isfinite(value) else None


def run_figures(rf: RunFile, summary: dict, out: Path) -> list[Path]:
    """The figures of one run into ``out``: ``plot_run``'s, then the gradings at up to
    ``GRADING_STATES`` states with their fractal fits (``_grading``), D and Hardin's Br against
    the loading (``_fractal_dimension``), the energy budget against time (``_energy``), the
    break map (``_break_map``) and the animation (GIF). A figure with nothing to show (no disk
    broke) is not made; ``summary["figures_not_made"]`` says which and why."""
    from crushsim.output import figures_run

    written = list(plot_run(rf.path, out))  # marked there where the run stopped early
    stem = rf.path.stem
    save_figure = _marked(_partial(rf))
    not_made = summary.setdefault("figures_not_made", {})
    events = rf.table("events/breakage")
    n_events = len(events.get("step", ()))
    broke = n_events > 0 or int(rf.run.get("n_broken", 0) or 0) > 0
    why = ("an unbreakable run: no disk broke" if rf.scenario.breakage is None
           else "no disk broke in this run")
    if rf.snapshots:
        picks = np.unique(np.linspace(0, rf.snapshots - 1,
                                      min(rf.snapshots, GRADING_STATES)).astype(int))
        if not broke:
            picks = picks[:1]
        snaps = [read_snapshot(rf.path, int(k)) for k in picks]
        labels = _state_labels(rf, [s["step"] for s in snaps])
        states = []
        for snap, label in zip(snaps, labels):
            r = material_radii(snap)
            states.append({"label": label if broke else f"{label} (throughout)", "r": r,
                           "fit": grading.fractal_fit(r),
                           "by_mass": grading.size_distribution(r, by="mass")})
        written.append(save_figure(figures_run.grading_figure(states, broke=broke),
                                   out / f"{stem}_grading.png"))
        if broke and rf.snapshots >= 2:
            fits = summary["grading"]["snapshots"]
            steps = np.array([f["step"] for f in fits], dtype=float)
            x, xlabel = _loading_at(rf, steps)
            D = np.array([np.nan if f["D"] is None else f["D"] for f in fits])
            cutoff = summary["grading"].get("hardin_cutoff") or grading.HARDIN_CUTOFF
            r0 = material_radii(read_snapshot(rf.path, 0))
            Br = np.array([grading.hardin_breakage(r0, material_radii(read_snapshot(rf.path, k)),
                                                   cutoff) for k in range(rf.snapshots)])
            h = rf.history
            breaks = (np.interp(steps, h["step"], np.nan_to_num(h["n_broken"]))
                      if "n_broken" in h else None)
            written.append(save_figure(
                figures_run.breakage_evolution_figure(x, D, Br, xlabel, breaks),
                out / f"{stem}_fractal_dimension.png"))
        elif not broke:
            not_made[f"{stem}_fractal_dimension"] = f"{why}: D and Br keep their initial values"
        else:
            not_made[f"{stem}_fractal_dimension"] = "one snapshot: nothing to follow"
    if {"t", "e_kin", "e_strain"} <= set(rf.history) and len(rf.history["t"]) >= 2:
        written.append(save_figure(figures_run.energy_figure(rf.history, _stage_starts(rf)),
                                   out / f"{stem}_energy.png"))
    else:
        not_made[f"{stem}_energy"] = "the history holds no energy budget"
    if n_events and rf.snapshots:
        loading, xlabel = _loading_at(rf, events["step"])
        written.append(save_figure(
            figures_run.break_map_figure(events, read_snapshot(rf.path, -1), loading, xlabel),
            out / f"{stem}_break_map.png"))
    else:
        not_made[f"{stem}_break_map"] = why if not broke else "no snapshot to draw it on"
    if rf.snapshots >= 2:
        picks = np.unique(np.linspace(0, rf.snapshots - 1,
                                      min(rf.snapshots, ANIMATION_FRAMES)).astype(int))
        frames = (read_snapshot(rf.path, int(k)) for k in picks)
        written.append(write_animation(frames, rf.scenario.run.name,
                                       out / f"{stem}_animation.gif", note=_partial(rf)))
    return written


# --- markdown ---------------------------------------------------------------------------------
def _fmt(value) -> str:
    if value is None:
        return "n/a"
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, list):
        if len(value) > 8:
            return f"{len(value)} values, last {_fmt(value[-1])}"
        return ", ".join(_fmt(v) for v in value)
    return str(value)


def _flat(d: dict, prefix: str = "") -> list[tuple[str, object]]:
    rows = []
    for k, v in d.items():
        if isinstance(v, dict):
            rows += _flat(v, f"{prefix}{k}.")
        else:
            rows.append((f"{prefix}{k}", v))
    return rows


def markdown(summary: dict, figures: list[Path]) -> str:
    lines = [f"# {summary['name']} ({summary['protocol']}, {summary['twin'] or 'single run'})", "",
             f"{summary['status']}: {summary['steps']} steps, {summary['n_disks']} disks at the "
             f"end, {_fmt(summary['wall_seconds'])} s, energy closure error "
             f"{_fmt(summary['energy_error'])}.", ""]
    for section in ("construction", "study", "breakage", "packing"):
        if summary.get(section):
            lines += [f"## {section}", "", "| measure | value |", "|---|---|"]
            lines += [f"| {k} | {_fmt(v)} |" for k, v in _flat(summary[section])]
            lines.append("")
    g = summary["grading"]
    if g["snapshots"]:
        last = g["snapshots"][-1]
        lines += ["## grading", "", f"Last snapshot: D = {_fmt(last['D'])} (R² = "
                  f"{_fmt(last['r_squared'])}, {last['n_disks']} disks, r in "
                  f"[{_fmt(last['r_min'])}, {_fmt(last['r_max'])}] m)."]
        for k in ("hardin_breakage", "b10", "einav_breakage", "D_3d_equivalent_last"):
            if k in g:
                lines.append(f"- {k}: {_fmt(g[k])}")
        lines.append("")
    lines += ["## figures", ""] + [f"- {p.name}" for p in figures]
    lines += [f"- {name}: not made, {why}" for name, why in
              summary.get("figures_not_made", {}).items()]
    return "\n".join(lines) + "\n"


def side_by_side(a: dict, b: dict) -> str:
    rows = {}
    for label, s in (("a", a), ("b", b)):
        for k, v in _flat({"study": s.get("study", {}), "breakage": s.get("breakage", {}),
                           "packing": s.get("packing", {})}):
            rows.setdefault(k, {})[label] = v
    lines = [f"# {a['name']}: {a['twin']} against {b['twin']}", "",
             f"| measure | {a['twin']} | {b['twin']} |", "|---|---|---|"]
    lines += [f"| {k} | {_fmt(v.get('a'))} | {_fmt(v.get('b'))} |" for k, v in rows.items()]
    return "\n".join(lines) + "\n"


# --- the command ------------------------------------------------------------------------------
def analyze(paths: list[Path], out: Path, cutoff: float = grading.HARDIN_CUTOFF,
            format: str | None = None, dpi: int | None = None) -> list[Path]:
    """Analyse ``paths`` into ``out``; returns every file written. The figures are written as
    ``format`` ("png", "pdf" or "svg"; the animation is a GIF whatever it is) at ``dpi``
    (None: as ``output.style.output`` stands, PNG at 200 dpi unless told)."""
    from crushsim.output import style

    with style.output(format, dpi):
        return _analyze(paths, out, cutoff)


def _analyze(paths: list[Path], out: Path, cutoff: float) -> list[Path]:
    out = Path(out)
    runs = [open_run(p) for p in paths]
    written: list[Path] = []
    summaries = {}
    for rf in runs:
        folder = out / rf.path.stem
        folder.mkdir(parents=True, exist_ok=True)
        summary = summarize(rf, cutoff)
        figures = run_figures(rf, summary, folder)
        summary["figures"] = [p.name for p in figures]
        summaries[rf.path] = summary
        (folder / "summary.json").write_text(json.dumps(summary, indent=1))
        (folder / "summary.md").write_text(markdown(summary, figures))
        written += [folder / "summary.json", folder / "summary.md", *figures]
    for a, b in twin_pairs(runs):
        folder = out / f"twins_{a.path.stem}"
        folder.mkdir(parents=True, exist_ok=True)
        sa, sb = summaries[a.path], summaries[b.path]
        (folder / "summary.json").write_text(json.dumps({"crushable": sa, "unbreakable": sb},
                                                        indent=1))
        (folder / "summary.md").write_text(side_by_side(sa, sb))
        save_figure = _marked("; ".join(f"{rf.run['twin']} twin: {_partial(rf)}" for rf in (a, b)
                                        if _partial(rf)))
        fig = twin_figure([main_curve(a), main_curve(b)], [a.run["twin"], b.run["twin"]],
                          registry()[a.protocol].deformation.label,
                          registry()[a.protocol].main_curve.label)
        written += [folder / "summary.json", folder / "summary.md",
                    save_figure(fig, folder / f"{a.path.stem}_twins.png")]
        curves = [compression_curve(a), compression_curve(b)]
        if all(len(s) for s, _ in curves):  # a compression test: e - log stress of both
            study = registry()[a.protocol]
            yields = [_yield_kpa(rf, summaries[rf.path]) for rf in (a, b)]
            fig = twin_compression_figure(curves, [a.run["twin"], b.run["twin"]],
                                          study.compression_label, yields)
            written.append(save_figure(fig, folder / f"{a.path.stem}_twins_compression.png"))
    envelope = mohr_coulomb_envelopes(runs, summaries)
    if envelope:
        (out / "mohr_coulomb.json").write_text(json.dumps(json_safe(envelope), indent=1))
        written.append(out / "mohr_coulomb.json")
    return written


def _partial(rf: RunFile) -> str:
    """What the figures of a run that stopped early must say (``plots.partial_label``), ""
    for a whole one."""
    steps = rf.history.get("step")
    return partial_label(rf.run, int(steps[-1]) if steps is not None and len(steps) else None)


def _marked(label: str):
    """``save_figure``, writing ``label`` above each figure first where it is not "" (so that
    a figure of a run that stopped early is never taken for one of a whole run)."""
    def save(fig, path: Path) -> Path:
        if label:
            mark_partial(fig, label)
        return _save_figure(fig, path)

    return save


def twin_pairs(runs: list[RunFile]) -> list[tuple[RunFile, RunFile]]:
    """(crushable, unbreakable) pairs of one scenario that started from the same recorded sample
    (two scenarios may share a sample: ring_shear_150kN starts from ring_shear's)."""
    by_sample: dict[tuple[str, str], dict[str, RunFile]] = {}
    for rf in runs:
        sha = rf.run.get("sample_sha256")
        if sha and rf.run.get("twin"):
            by_sample.setdefault((sha, rf.scenario.run.name), {})[rf.run["twin"]] = rf
    return [(v["crushable"], v["unbreakable"]) for v in by_sample.values()
            if {"crushable", "unbreakable"} <= set(v)]


def mohr_coulomb_envelopes(runs: list[RunFile], summaries: dict) -> dict:
    """The Mohr-Coulomb envelope of the biaxial peaks, per twin variant, with two or more tests
    (isotropic compressions, axial_strain = 0, have no peak and are left out)."""
    groups: dict[str, list[dict]] = {}
    for rf in runs:
        if (rf.protocol == "biaxial" and rf.scenario.biaxial.axial_strain > 0
                and summaries[rf.path]["study"]):
            groups.setdefault(rf.run.get("twin") or "single", []).append(summaries[rf.path]["study"])
    return {variant: strength.mohr_coulomb([s["sigma3"] for s in peaks],
                                           [s["sigma1"] for s in peaks])
            for variant, peaks in groups.items() if len(peaks) >= 2}
