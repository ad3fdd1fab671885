"""Against the source study: each study's published findings, and whether our ensembles agree.

The eight studies re-run those of Lobo-Guerrero's PFC2D study of this breakage model. Each
finding it reports that a run's figures can test is one ``Finding``: the scenario whose runs
test it, the figure (a key of ``analysis.report.member_figures``; the figures only a finding
needs come from the study's record, ``crushsim.study``), which twin (or the paired crushing
effect, absolute or relative) and the band of values that count as the source's figure.

How a band is drawn from the source's words (one rule for all):

- "about X": X +- 15 % (two PFC2D samples differ by as much);
- "between A and B": [A, B];
- "about r % more / less" (a relative effect): r +- 10 percentage points;
- "below", "no", "most": the half line or the range the words name.

The verdict compares the 95 % interval of the ensemble's mean with the band: **reproduced** when
the interval lies inside it, **not reproduced** when the interval misses it entirely, and **not
resolved** (at this sample count) when the interval straddles an edge or rests on fewer than
``MIN_SAMPLES`` (6) completed members. A scenario with one run
and no ensemble gets "one sample" and says on which side of the band its value falls: one run
of a chaotic sample decides nothing.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path


INF = math.inf
#: the fewest completed members a verdict rests on: an interval from fewer is no interval, and
#: six is where the paired sign-flip test can first reject at 5 %
MIN_SAMPLES = 6


@dataclass(frozen=True)
class Finding:
    protocol: str
    scenario: str                 #: the scenario file (and ensemble folder) that tests it
    text: str                     #: the source's finding, in its words
    figure: str                   #: a member figure (analysis.report.member_figures)
    of: str                       #: "crushable", "unbreakable", "effect" or "relative"
    band: tuple[float, float]     #: the values that count as the source's figure
    scale: float = 1.0            #: shown as value * scale ...
    unit: str = ""                #: ... in this unit
    compared: str = ""            #: how the words became this test, where not plain


def about(x: float, tolerance: float = 0.15) -> tuple[float, float]:
    lo, hi = sorted((x * (1 - tolerance), x * (1 + tolerance)))
    return lo, hi


def about_relative(r: float) -> tuple[float, float]:
    return r - 0.10, r + 0.10


FINDINGS: tuple[Finding, ...] = (
    # --- oedometer -------------------------------------------------------------------------
    Finding("oedometer", "oedometer", "crushing starts between 2e4 and 3e4 N of applied force",
            "first_break_top_force", "crushable", (2e4, 3e4), 1e-3, "kN",
            compared="the platen force at the first break"),
    Finding("oedometer", "oedometer", "crushing starts (the yield of the void-ratio curve) "
            "between 2e4 and 3e4 N", "yield_stress", "crushable", (4e5, 6e5), 1e-3, "kPa",
            compared="the yield of e against log stress (the two-segment fit) on the 5-cm "
            "platen: 2e4 to 3e4 N is 400 to 600 kPa"),
    Finding("oedometer", "oedometer", "the upper half's void ratio is always below the lower "
            "half's", "upper_minus_lower_void_ratio", "crushable", (-INF, 0.0),
            compared="the largest e_upper - e_lower once the top force passes a tenth of its "
            "largest value is below 0"),
    Finding("oedometer", "oedometer", "(what that implies) crushing makes the upper half the "
            "denser one", "final_upper_minus_lower_void_ratio", "effect", (-INF, 0.0),
            compared="e_upper - e_lower at the end, crushable minus unbreakable, is below 0"),
    Finding("oedometer", "oedometer", "crushing starts at the top and spreads down",
            "upper_share_first_breaks", "crushable", (0.5, 1.0),
            compared="more than half of the first 5 breaks lie in the upper half"),
    Finding("oedometer", "oedometer", "final fractal dimension about 1.0",
            "final_fractal_dimension", "crushable", about(1.0)),
    # --- direct shear ----------------------------------------------------------------------
    Finding("direct_shear", "direct_shear", "at 1.6e4 N: one break in shear", "n_broken",
            "crushable", (0.5, 2.0), compared="the twins start from the consolidated sample, so "
            "their breaks are the shear's; 'one' read as 0.5 to 2"),
    Finding("direct_shear", "direct_shear", "at 1.6e4 N: peak friction about 0.81",
            "peak_friction", "crushable", about(0.81)),
    Finding("direct_shear", "direct_shear_high", "at 3e4 N: several breaks in shear",
            "n_broken", "crushable", (2.0, INF)),
    Finding("direct_shear", "direct_shear_high", "at 3e4 N: peak friction about 0.65",
            "peak_friction", "crushable", about(0.65)),
    # --- ring shear ------------------------------------------------------------------------
    Finding("ring_shear", "ring_shear", "friction about 0.3 with crushing",
            "residual_friction", "crushable", about(0.3)),
    Finding("ring_shear", "ring_shear", "friction about 0.3 without crushing",
            "residual_friction", "unbreakable", about(0.3)),
    Finding("ring_shear", "ring_shear", "the crushable porosity falls with shear",
            "porosity_whole", "effect", (-INF, 0.0),
            compared="the crushable twin ends less porous than the unbreakable one"),
    Finding("ring_shear", "ring_shear", "D rises to about 1.06 at 15 cm",
            "final_fractal_dimension", "crushable", about(1.06)),
    # --- biaxial ---------------------------------------------------------------------------
    Finding("biaxial", "biaxial_isotropic", "in isotropic compression crushing starts between "
            "5e5 and 6e5 Pa", "first_break_mean_stress", "crushable", (5e5, 6e5), 1e-3, "kPa",
            compared="the mean stress at the first break"),
    Finding("biaxial", "biaxial_isotropic", "... then a normal compression line",
            "isotropic_yield_stress", "crushable", (5e5, 6e5), 1e-3, "kPa",
            compared="the yield of e against log mean stress (the two-segment fit)"),
    Finding("biaxial", "biaxial_100kPa", "no crushing at sigma3 = 1e5 Pa", "n_broken",
            "crushable", (0.0, 0.5)),
    Finding("biaxial", "biaxial_100kPa", "friction angle about 27 deg at 1e5 Pa", "phi_deg",
            "crushable", about(27.0), unit="deg"),
    Finding("biaxial", "biaxial_500kPa", "friction angle between those at 1e5 and 10e5 Pa",
            "phi_deg", "crushable", (20.5, 27.0), unit="deg"),
    Finding("biaxial", "biaxial_1000kPa", "friction angle about 20.5 deg at 10e5 Pa", "phi_deg",
            "crushable", about(20.5), unit="deg"),
    # --- pile ------------------------------------------------------------------------------
    Finding("pile", "pile", "mean tip resistance about 3.5e4 N unbreakable", "mean_tip_force",
            "unbreakable", about(3.5e4), 1e-3, "kN"),
    Finding("pile", "pile", "mean tip resistance about 2.9e4 N crushable", "mean_tip_force",
            "crushable", about(2.9e4), 1e-3, "kN"),
    Finding("pile", "pile", "crushing lowers the tip resistance (about 17 % less)",
            "mean_tip_force", "relative", about_relative(-0.17), 100, "%"),
    Finding("pile", "pile", "mean shaft resistance about 7.5e3 N unbreakable",
            "mean_shaft_force", "unbreakable", about(7.5e3), 1e-3, "kN"),
    Finding("pile", "pile", "mean shaft resistance about 6e3 N crushable", "mean_shaft_force",
            "crushable", about(6e3), 1e-3, "kN"),
    # --- footing ---------------------------------------------------------------------------
    Finding("footing", "footing", "capacity about 1.7e5 N unbreakable", "bearing_force",
            "unbreakable", about(1.7e5), 1e-3, "kN", compared="q_ult times the footing width "
            "(unit thickness)"),
    Finding("footing", "footing", "capacity about 1.35e5 N crushable", "bearing_force",
            "crushable", about(1.35e5), 1e-3, "kN"),
    Finding("footing", "footing", "crushing lowers the capacity by about 21 %", "bearing_force",
            "relative", about_relative(-0.21), 100, "%"),
    # --- ballast ---------------------------------------------------------------------------
    Finding("ballast", "ballast", "permanent settlement about 3.38 cm unbreakable after 200 "
            "cycles", "permanent_deformation", "unbreakable", about(0.0338), 100, "cm"),
    Finding("ballast", "ballast", "permanent settlement about 5.12 cm crushable after 200 "
            "cycles", "permanent_deformation", "crushable", about(0.0512), 100, "cm"),
    Finding("ballast", "ballast", "crushing adds about 51 % to the settlement",
            "permanent_deformation", "relative", about_relative(0.51), 100, "%"),
    # --- pavement --------------------------------------------------------------------------
    Finding("pavement", "pavement", "most breaks in passes 1 to 5", "breaks_share_passes_1_5",
            "crushable", (0.5, 1.0), compared="the share of the passes' breaks made in passes "
            "1 to 5 is over one half"),
    Finding("pavement", "pavement", "very few breaks after pass 11",
            "breaks_share_after_pass_11", "crushable", (0.0, 0.1),
            compared="at most a tenth of the breaks after pass 11"),
)


# --- verdicts --------------------------------------------------------------------------------
REPRODUCED, NOT_REPRODUCED, NOT_RESOLVED = "reproduced", "not reproduced", "not resolved"


def verdict(low: float, high: float, band: tuple[float, float]) -> str:
    """The verdict of a 95 % interval [low, high] against the source's band."""
    if not (math.isfinite(low) and math.isfinite(high)):
        return NOT_RESOLVED
    if band[0] <= low and high <= band[1]:
        return REPRODUCED
    if high < band[0] or low > band[1]:
        return NOT_REPRODUCED
    return NOT_RESOLVED


def _interval(stats: dict, of: str) -> tuple[float, float, float, int]:
    """(mean, low, high, n) of an ensemble statistic of one twin or of the effect."""
    if of == "relative":
        e = stats["effect"]
        lo, hi = e.get("relative_ci") or (None, None)
        return (_num(e.get("relative")), _num(lo), _num(hi), int(e.get("n") or 0))
    d = stats["effect" if of == "effect" else of]
    return _num(d.get("mean")), _num(d.get("ci_low")), _num(d.get("ci_high")), int(d.get("n") or 0)


def _num(x) -> float:
    return math.nan if x is None else float(x)


def _one_sample(value: float, band: tuple[float, float]) -> str:
    if not math.isfinite(value):
        return "one sample: no value"
    side = ("inside" if band[0] <= value <= band[1] else
            "below" if value < band[0] else "above")
    return f"one sample ({side} the band): not resolved"


def single_run_value(finding: Finding, figures: dict[str, dict]) -> float:
    """The value of ``finding`` from one run per twin ({twin: member figures})."""
    c = figures.get("crushable", {}).get(finding.figure, math.nan)
    u = figures.get("unbreakable", {}).get(finding.figure, math.nan)
    if finding.of == "effect":
        return c - u
    if finding.of == "relative":
        return (c - u) / abs(u) if u else math.nan
    return figures.get(finding.of, {}).get(finding.figure, math.nan)


def compare(folder: Path) -> list[dict]:
    """One row per finding: what ``folder`` holds to test it (an ensemble in
    ``folder/ensembles/<scenario>``, else the twins ``folder/<scenario>.h5`` and
    ``<scenario>_unbreakable.h5``), the figure with its interval, and the verdict."""
    from crushsim.analysis.report import member_figures
    from crushsim.runner import finished_run

    folder = Path(folder)
    ensembles: dict[str, dict | None] = {}
    singles: dict[str, dict] = {}
    rows = []
    for f in FINDINGS:
        if f.scenario not in ensembles:
            found = folder / "ensembles" / f.scenario / "ensemble.json"
            ensembles[f.scenario] = json.loads(found.read_text()) if found.is_file() else None
        ensemble = ensembles[f.scenario]
        row = {"finding": f, "n": 0, "mean": math.nan, "low": math.nan, "high": math.nan}
        stats = ensemble and ensemble["statistics"]["figures"].get(f.figure)
        if stats:
            row["mean"], row["low"], row["high"], row["n"] = _interval(stats, f.of)
            row["verdict"] = (verdict(row["low"], row["high"], f.band) if row["n"] >= MIN_SAMPLES
                              else f"{NOT_RESOLVED} ({row['n']} samples)")
            row["source"] = f"ensemble of {ensemble['statistics']['completed_members']}"
            rows.append(row)
            continue
        if f.scenario not in singles:
            singles[f.scenario] = {}
            for twin, path in (("crushable", folder / f"{f.scenario}.h5"),
                               ("unbreakable", folder / f"{f.scenario}_unbreakable.h5")):
                if path.is_file() and finished_run(path) is not None:
                    singles[f.scenario][twin] = member_figures(path)
        if singles[f.scenario]:
            row["mean"], row["n"] = single_run_value(f, singles[f.scenario]), 1
            row["verdict"] = _one_sample(row["mean"], f.band)
            row["source"] = "one sample"
        else:
            row["verdict"], row["source"] = "not run", "nothing in the folder"
        rows.append(row)
    return rows


def _show(x: float, scale: float) -> str:
    if not math.isfinite(x):
        return "-" if x != x else ("inf" if x > 0 else "-inf")
    return f"{x * scale:.3g}"


def table(rows: list[dict]) -> tuple[list[str], list[list[str]]]:
    """(header, rows) of the comparison for Markdown or HTML."""
    header = ["source study", "tested as", "band", "ours: mean [95 % CI]", "from", "verdict"]
    out = []
    for r in rows:
        f: Finding = r["finding"]
        unit = f" {f.unit}" if f.unit else ""
        what = f"{f.figure}, {f.of}" + (f" ({f.compared})" if f.compared else "")
        band = f"[{_show(f.band[0], f.scale)}, {_show(f.band[1], f.scale)}]{unit}"
        ours = _show(r["mean"], f.scale)
        if r["n"] >= 2:
            ours += f" [{_show(r['low'], f.scale)}, {_show(r['high'], f.scale)}]"
        out.append([f"{f.scenario}: {f.text}", what, band, ours + unit, r["source"],
                    r["verdict"]])
    return header, out


def markdown(rows: list[dict]) -> str:
    header, body = table(rows)
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return "\n".join(lines + ["| " + " | ".join(row) + " |" for row in body]) + "\n"
