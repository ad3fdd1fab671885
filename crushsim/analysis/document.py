"""``crushsim report RESULTS_DIR``: every study in one document, Markdown and HTML.

From whatever finished runs the folder holds (``make all`` writes them to results/all), it runs
``crushsim analyze`` into ``RESULTS_DIR/analysis`` and writes ``RESULTS_DIR/report.md`` and
``report.html``: one section per study, in the order of docs/studies.md, and within it
one part per scenario file: what was run (the scenario file's own description and its key numbers),
the crushable run against its unbreakable twin (the study's key figures, breakage, grading,
packing, cost), and the figures of ``analyze`` (both twins' main curve, snapshot, study plot,
grading). The studies with no run in the folder are named in one line.

A report to share: the folder holds all it shows. The scenario files the runs ran are copied
into ``RESULTS_DIR/scenarios`` and linked there; every link and image is relative to the
report, and no path of the machine it was written on appears in it (the folder is "this
folder"). The HTML has one id per heading, each unique, and draws the texts' `code` spans as
code. A figure that does not apply to a run (no crushing yield where no disk broke) reads
"none", with the reason under the table.
"""

from __future__ import annotations

import html
import json
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

from crushsim import __version__
from crushsim.analysis import source_study
from crushsim.analysis.report import analyze, open_run
from crushsim.scenario import loads
from crushsim.study import registry



def titles() -> dict[str, str]:
    """The studies in the registry's order: protocol -> title."""
    return {p: study.title for p, study in registry().items()}


#: the isotropic compression (biaxial, axial_strain = 0): from its history
ISOTROPIC_FIGURES = [
    ("isotropic stress reached [kPa]", lambda h: float(h["sigma_target"].max()), 1e-3),
    ("void ratio at the start", lambda h: float(h["void_ratio"][0]), 1.0),
    ("void ratio at the end", lambda h: float(h["void_ratio"][-1]), 1.0),
]
#: units of the construction figures the field studies report
CONSTRUCTION_UNITS = {"layer_thickness": "m", "unit_weight": "N/m³", "compaction_travel": "m",
                      "embedding_deleted": "disks", "n_bonds": "bonds"}
COMMON_FIGURES = [
    ("breaks", ("breakage", "n_broken"), 1.0),
    ("fractal dimension D, last snapshot", ("grading", "snapshots", -1, "D"), 1.0),
    ("Hardin relative breakage Br", ("grading", "hardin_breakage"), 1.0),
    ("Einav breakage B", ("grading", "einav_breakage"), 1.0),
    ("porosity at the end", ("packing", "porosity_whole"), 1.0),
    ("coordination without rattlers", ("packing", "coordination_without_rattlers"), 1.0),
    ("disks at the end", ("n_disks",), 1.0),
    ("steps", ("steps",), 1.0),
    ("wall time [s]", ("wall_seconds",), 1.0),
    ("energy closure error", ("energy_error",), 1.0),
]


def lookup(summary: dict, path: tuple):
    """The value at ``path`` in a summary (None where absent); "count" and "sum" of a list."""
    value = summary
    for key in path:
        if isinstance(value, list) and key in ("count", "sum"):
            value = len(value) if key == "count" else sum(v for v in value if v is not None)
        elif isinstance(value, list) and isinstance(key, int):
            value = value[key] if value else None
        elif isinstance(value, dict):
            value = value.get(key)
        else:
            return None
        if value is None:
            return None
    return value


def number(value, scale: float = 1.0) -> str:
    if value is None or isinstance(value, (dict, list)):
        return "–"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return str(value)
    v = value * scale
    if not math.isfinite(v):
        return "–"
    if float(v).is_integer() and abs(v) < 1e9:
        return f"{int(v)}"
    return f"{v:.4g}"


def figure(summary: dict, path: tuple, scale: float = 1.0) -> str:
    """The figure at ``path`` as a table cell: "none" where the summary says it does not
    apply (its dict holds ``none``, the reason: e.g. no crushing yield), else ``number``."""
    value = lookup(summary, path)
    if value is None and none_reason(summary, path):
        return "none"
    return number(value, scale)


def none_reason(summary: dict, path: tuple) -> str:
    """Why the figure at ``path`` does not apply ("" where it does, or is only absent)."""
    parent = lookup(summary, path[:-1]) if len(path) > 1 else None
    return str(parent.get("none", "")) if isinstance(parent, dict) else ""


# --- a small document model, drawn as Markdown and as HTML -----------------------------------------
CODE = re.compile(r"`([^`]+)`")


def inline(text: str) -> str:
    """Text as HTML: escaped, its `code` spans drawn as code (the Markdown's only markup)."""
    return CODE.sub(lambda m: f"<code>{m.group(1)}</code>", html.escape(text))


def plain(text: str) -> str:
    """Text without its code marks (for attributes: alt texts, titles)."""
    return CODE.sub(lambda m: m.group(1), text)

@dataclass
class Document:
    blocks: list = field(default_factory=list)

    def heading(self, level: int, text: str, anchor: str = "") -> None:
        self.blocks.append(("h", level, text, anchor))

    def para(self, text: str, link: tuple[str, str] | None = None) -> None:
        self.blocks.append(("p", text, link))

    def table(self, header: list[str], rows: list[list[str]]) -> None:
        self.blocks.append(("table", header, rows))

    def images(self, items: list[tuple[str, str]]) -> None:  # (relative path, caption)
        if items:
            self.blocks.append(("img", items))

    def markdown(self) -> str:
        out = []
        for b in self.blocks:
            if b[0] == "h":
                out.append(f"{'#' * b[1]} {b[2]}")
            elif b[0] == "p":
                text, link = b[1], b[2]
                out.append(text + (f" [{link[0]}]({link[1]})" if link else ""))
            elif b[0] == "table":
                out.append("| " + " | ".join(b[1]) + " |")
                out.append("|" + "---|" * len(b[1]))
                out += ["| " + " | ".join(r) + " |" for r in b[2]]
            else:
                out += [f"![{caption}]({src})" for src, caption in b[1]]
            out.append("")
        return "\n".join(out)

    def html(self, title: str) -> str:
        """The document as one HTML page: a heading's anchor its id (made unique: a second
        use gets "-2", and so on), the texts' `code` spans as code, links and images as
        given (relative to the page)."""
        e = html.escape
        out = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
               f"<title>{e(plain(title))}</title>",
               "<style>body{font-family:sans-serif;max-width:72em;margin:2em auto;padding:0 1em}"
               "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;"
               "padding:.25em .6em;text-align:right}td:first-child,th:first-child{text-align:"
               "left}figure{display:inline-block;margin:.5em;vertical-align:top}img{max-width:"
               "34em;border:1px solid #ddd}figcaption{font-size:.85em;color:#444}"
               "code{font-size:.9em;background:#f3f3f3;padding:0 .2em}</style>"
               "</head><body>"]
        used: dict[str, int] = {}
        for b in self.blocks:
            if b[0] == "h":
                anchor = ""
                if b[3]:
                    used[b[3]] = used.get(b[3], 0) + 1
                    unique = b[3] if used[b[3]] == 1 else f"{b[3]}-{used[b[3]]}"
                    anchor = f" id='{e(unique)}'"
                out.append(f"<h{b[1]}{anchor}>{inline(b[2])}</h{b[1]}>")
            elif b[0] == "p":
                text, link = b[1], b[2]
                extra = f" <a href='{e(link[1])}'>{inline(link[0])}</a>" if link else ""
                out.append(f"<p>{inline(text)}{extra}</p>")
            elif b[0] == "table":
                out.append("<table><tr>" + "".join(f"<th>{inline(h)}</th>" for h in b[1])
                           + "</tr>")
                out += ["<tr>" + "".join(f"<td>{inline(c)}</td>" for c in r) + "</tr>"
                        for r in b[2]]
                out.append("</table>")
            else:
                out += [f"<figure><img src='{e(src)}' alt='{e(plain(caption))}'><figcaption>"
                        f"{inline(caption)}</figcaption></figure>" for src, caption in b[1]]
        out.append("</body></html>")
        return "\n".join(out)


# --- the report -------------------------------------------------------------------------------------

def finished_runs(folder: Path) -> tuple[list[Path], list[str]]:
    """The run files in ``folder`` that finished (completed, or stopped by a step limit), and a
    line for each other .h5 file left out."""
    runs, left_out = [], []
    for path in sorted(folder.glob("*.h5")):
        if path.stem.endswith("_sample"):
            continue
        try:
            status = open_run(path).run.get("status")
        except (OSError, KeyError) as exc:  # the message names the file by its path: not shown
            left_out.append(f"{path.name}: not readable as a run ({type(exc).__name__})")
            continue
        if status in ("completed", "step limit reached"):
            runs.append(path)
        else:
            left_out.append(f"{path.name}: {status or 'no status (still running, or killed)'}")
    return runs, left_out


def scenario_description(toml_file: Path) -> str:
    """The leading comment of a scenario file: what the test is, in its own words."""
    lines = []
    for line in toml_file.read_text(encoding="utf-8").splitlines():
        if not line.startswith("#"):
            break
        lines.append(line.lstrip("#").strip())
    return " ".join(lines)


def _rel(path: Path, start: Path) -> str:
    return Path(os.path.relpath(path, start)).as_posix()


#: where the report keeps the scenario files of its runs, inside the results folder
SCENARIOS = "scenarios"


def copy_scenario(name: str, scenarios: Path, folder: Path, ran: str | None = None) -> str | None:
    """Copy the scenario file ``scenarios/<name>.toml`` beside the report (into
    ``folder/scenarios``) and return its link, relative to the report; None where there is
    nothing to copy. ``ran``: the scenario the run file holds (resolved TOML): where the file
    is missing or says something else (edited since), that is copied instead, with a line
    saying so."""
    source = scenarios / f"{name}.toml"
    target = folder / SCENARIOS / f"{name}.toml"
    text = source.read_text(encoding="utf-8") if source.is_file() else None
    if ran is not None:
        try:
            same = text is not None and loads(text) == loads(ran)
        except ValueError:
            same = False
        if not same:
            text = (f"# {name}: the scenario as its run file holds it (every default filled "
                    f"in); the scenario file {name}.toml is not there or differs from it\n"
                    + ran)
    if text is None:
        return None
    target.parent.mkdir(parents=True, exist_ok=True)
    if not (target.exists() and source.is_file() and target.samefile(source)):
        target.write_text(text, encoding="utf-8")
    return _rel(target, folder)


def write_report(folder: Path, scenarios: Path = Path("scenarios"),
                 analysis: Path | None = None) -> tuple[Path, Path]:
    """Analyse the finished runs in ``folder`` and write report.md and report.html there."""
    folder = Path(folder)
    analysis = analysis or folder / "analysis"
    runs, left_out = finished_runs(folder)
    if runs:
        analyze(runs, analysis)
    summaries = {p: json.loads((analysis / p.stem / "summary.json").read_text()) for p in runs}
    by_study: dict[str, dict[str, dict[str, tuple[Path, dict]]]] = {}
    for path, s in summaries.items():
        variant = s["twin"] or ("crushable" if open_run(path).scenario.breakage is not None
                                else "unbreakable")
        by_study.setdefault(s["protocol"], {}).setdefault(s["name"], {})[variant] = (path, s)

    doc = Document()
    title = "crushsim: the studies, crushable against unbreakable"
    doc.heading(1, title, anchor="top")
    total = sum(s.get("wall_seconds") or 0.0 for s in summaries.values())
    doc.para(f"Written by crushsim {__version__} (`crushsim report RESULTS`, RESULTS this "
             f"folder) from the {len(runs)} finished run files in this folder. The runs' own "
             f"wall time adds up to {total / 60:.1f} min (recording the samples not counted). "
             "Each crushable run and its unbreakable twin start from one recorded sample (the "
             "same SHA-256). Figures and summaries per run are in analysis/, the scenario "
             f"files the runs ran in {SCENARIOS}/.")
    for line in left_out:
        doc.para(f"Left out: {line}.")
    ensembles = ensembles_in(folder)
    studies = {p: t for p, t in titles().items() if _names(p, by_study, ensembles)}
    if studies:
        doc.table(["study", "scenario files"],
                  [[title_of, ", ".join(_listed(n, by_study.get(p, {}), ensembles)
                                        for n in _names(p, by_study, ensembles))]
                   for p, title_of in studies.items()])
    not_run = [t for p, t in titles().items() if p not in studies]
    if not_run:
        doc.para(f"Not run in this folder: {', '.join(not_run)} (`make all` runs every "
                 "scenario file).")
    against = source_study.compare(folder)
    for protocol, study_title in studies.items():
        doc.heading(2, study_title, anchor=f"study-{protocol}")
        names = _names(protocol, by_study, ensembles)
        for name in names:
            if name in by_study.get(protocol, {}):
                _scenario_part(doc, protocol, name, by_study[protocol][name], folder, scenarios,
                               analysis)
            else:
                _ensemble_only_part(doc, name, folder, scenarios)
        if protocol == "biaxial" and (analysis / "mohr_coulomb.json").is_file():
            _mohr_coulomb(doc, json.loads((analysis / "mohr_coulomb.json").read_text()))
        _source_part(doc, protocol, [r for r in against if r["finding"].protocol == protocol])
    md, page = folder / "report.md", folder / "report.html"
    md.write_text(doc.markdown(), encoding="utf-8")
    page.write_text(doc.html(title), encoding="utf-8")
    return md, page


def _scenario_part(doc: Document, protocol: str, name: str, twins: dict, folder: Path,
                   scenarios: Path, analysis: Path) -> None:
    doc.heading(3, name, anchor=f"scenario-{name}")
    variants = [v for v in ("crushable", "unbreakable") if v in twins]
    first = twins[variants[0]][1]
    runs = {v: open_run(twins[v][0]) for v in variants}
    source = scenarios / f"{name}.toml"
    link = copy_scenario(name, scenarios, folder, runs[variants[0]].attrs.get("toml"))
    description = scenario_description(source) if source.is_file() else ""
    if description or link:
        doc.para(description or f"The scenario {name}.",
                 link=("scenario file", link) if link else None)
    shared = {rf.run.get("sample_sha256") for rf in runs.values()}
    if len(variants) == 2 and len(shared) == 1 and None not in shared:
        sample = Path(str(runs["crushable"].run["sample"])).name  # no folder: none of this machine
        doc.para(f"Both twins start from the recorded sample {sample}"
                 f" (SHA-256 {next(iter(shared))[:12]}…).")
    construction = first.get("construction") or {}
    if construction:
        doc.para("Construction: " + ", ".join(
            f"{k.replace('_', ' ')} {number(v)} {CONSTRUCTION_UNITS.get(k, '')}".rstrip()
            for k, v in construction.items()) + ".")
    if protocol == "biaxial" and runs[variants[0]].scenario.biaxial.axial_strain == 0:
        rows = [[label, *(number(pick(runs[v].history), scale) for v in variants)]
                for label, pick, scale in ISOTROPIC_FIGURES]  # no shear: no peak
    else:
        rows = [[label, *(figure(twins[v][1], path, scale) for v in variants)]
                for label, path, scale in registry()[protocol].key_figures]
    rows += [[label, *(figure(twins[v][1], path, scale) for v in variants)]
             for label, path, scale in COMMON_FIGURES]
    doc.table(["", *(f"{v} (one sample)" for v in variants)], rows)
    for label, path, _ in [*registry()[protocol].key_figures, *COMMON_FIGURES]:
        for v in variants:
            why = none_reason(twins[v][1], path)
            if why and lookup(twins[v][1], path) is None:
                doc.para(f"{label.split(' [')[0].capitalize()}, {v}: none, {why}.")
    _ensemble_part(doc, name, folder)
    figures = []
    stem = twins[variants[0]][0].stem
    twin_plot = analysis / f"twins_{stem}" / f"{stem}_twins.png"
    if twin_plot.is_file():
        figures.append((_rel(twin_plot, folder), f"{name}: both twins' main curve"))
    for variant in variants:
        path, summary = twins[variant]
        for suffix, what in ((f"_{_study_plot(summary)}", "study plot"),
                             ("_snapshot", "last snapshot"), ("_grading", "grading")):
            png = analysis / path.stem / f"{path.stem}{suffix}.png"
            if png.is_file() and (variant == "crushable" or suffix == "_snapshot"):
                figures.append((_rel(png, folder), f"{name}, {variant}: {what}"))
    doc.images(figures)


def ensembles_in(folder: Path) -> dict[str, dict]:
    """The ensembles ``folder/ensembles/<name>/ensemble.json`` holds: name -> its summary."""
    found = {}
    for path in sorted((folder / "ensembles").glob("*/ensemble.json")):
        try:
            found[path.parent.name] = json.loads(path.read_text())
        except ValueError:
            continue  # being written, or damaged: the report goes on without it
    return found


def _names(protocol: str, by_study: dict, ensembles: dict) -> list[str]:
    """The scenarios of a study with single runs or an ensemble in the folder."""
    names = set(by_study.get(protocol, {})) | {n for n, e in ensembles.items()
                                                if e.get("protocol") == protocol}
    return sorted(names, key=_natural)


def _listed(name: str, runs: dict, ensembles: dict) -> str:
    what = (["one sample"] if name in runs else []) + (
        [f"ensemble of {ensembles[name]['statistics']['completed_members']}"]
        if name in ensembles else [])
    return f"{name} ({', '.join(what)})"


def _ensemble_only_part(doc: Document, name: str, folder: Path, scenarios: Path) -> None:
    doc.heading(3, name, anchor=f"scenario-{name}")
    source = scenarios / f"{name}.toml"
    link = copy_scenario(name, scenarios, folder)
    if source.is_file():
        doc.para(scenario_description(source), link=("scenario file", link))
    doc.para("No single run of this scenario in this folder, only its ensemble.")
    _ensemble_part(doc, name, folder)


def _ensemble_part(doc: Document, name: str, folder: Path) -> None:
    """The scenario's ensemble, where ``folder/ensembles/<name>`` holds one (crushsim
    ensemble ... --out there; make ensembles): every figure with its interval and the crushing
    effect with its verdict, and the ensemble's figures."""
    from crushsim.analysis.statistics import RESAMPLES, effects_table

    found = folder / "ensembles" / name / "ensemble.json"
    if not found.is_file():
        doc.para("No ensemble of this scenario in this folder: the figures above are of one "
                 f"sample (`crushsim ensemble scenarios/{name}.toml --samples N --out "
                 f"RESULTS/ensembles/{name}` gives their spread).")
        return
    result = json.loads(found.read_text())
    st = result["statistics"]
    doc.para(f"Ensemble: {st['completed_members']} of {result['samples']} samples completed "
             f"(seeds {result['seeds'][0]} to {result['seeds'][-1]}), both twins on each. "
             f"95 % bootstrap intervals ({RESAMPLES} resamples); the effect is crushable minus "
             "unbreakable on each sample, resolved when its interval excludes zero and the "
             "sign-flip test gives p < 0.05.", link=("ensemble.md", _rel(found.with_suffix(".md"),
                                                                           folder)))
    header, rows = effects_table(st["figures"])
    doc.table(header, rows)
    doc.images([(_rel(png, folder), f"{name}, ensemble: {what}")
                for png, what in ((found.parent / "ensemble_curve.png", "mean curves, 95 % band"),
                                  (found.parent / "ensemble_compression.png",
                                   "void ratio against stress, 95 % band"),
                                  (found.parent / "ensemble_effects.png", "crushing effects"))
                if png.is_file()])


def _source_part(doc: Document, protocol: str, rows: list[dict]) -> None:
    """The study's findings in the source study against this folder's runs, with verdicts."""
    doc.heading(3, "Against the source study", anchor=f"source-{protocol}")
    if not any(f.protocol == protocol for f in source_study.FINDINGS):
        doc.para("The source study has no test of this kind: nothing to hold these runs "
                 "against.")
        return
    if not rows:
        return
    doc.para("Each finding of the source study (Lobo-Guerrero's PFC2D study of this breakage "
             "model) as a band of values, against the 95 % interval of our ensemble's mean: "
             "reproduced when the interval lies inside the band, not reproduced when it misses "
             "the band, not resolved when it straddles an edge or rests on fewer than 6 "
             "samples; a single run decides nothing "
             "('one sample'). 'About X' is X +- 15 %, a relative effect of about r is r +- 10 "
             "points.")
    doc.table(*source_study.table(rows))


def _natural(name: str) -> list:
    """Sort key with the numbers in a name compared as numbers (biaxial_100kPa first)."""
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", name)]


def _study_plot(summary: dict) -> str:
    """The suffix of plot_run's study figure among a run's figures (e.g. pile, shear)."""
    stem = Path(summary["file"]).stem
    generic = {"snapshot", "velocity", "size_distribution", "grading", "fractal_dimension",
               "animation"}
    for name in summary.get("figures", []):
        suffix = Path(name).stem[len(stem) + 1:]
        if name.endswith(".png") and suffix and suffix not in generic:
            return suffix
    return "none"


def _mohr_coulomb(doc: Document, envelopes: dict) -> None:
    doc.heading(3, "Mohr–Coulomb envelope of the biaxial peaks", anchor="mohr-coulomb")
    variants = [v for v in ("crushable", "unbreakable", "single") if v in envelopes]
    rows = [[label, *(number(envelopes[v].get(key), scale) for v in variants)]
            for label, key, scale in (("friction angle phi [deg]", "phi_deg", 1.0),
                                      ("cohesion c [kPa]", "cohesion", 1e-3),
                                      ("r² of the fit", "r_squared", 1.0),
                                      ("phi with c = 0 [deg]", "phi_deg_cohesionless", 1.0))]
    doc.table(["", *variants], rows)
