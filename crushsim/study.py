"""What a study declares, and the registry of studies: one record per protocol module.

A study is one module of ``crushsim/protocols`` that ends in ``register(Study(...))``. Its
record holds everything the rest of crushsim knows of it:

- its scenario table: a frozen dataclass of ``scenario.key`` fields (with, if it needs one, a
  ``check(sc)`` that raises ValueError for a combination of keys the fields cannot check);
- its run code: ``build(sc) -> (disks, walls)``, ``prepare(sc)`` (its stages up to the recorded
  sample that twins share) and ``load(sc)`` (the loading's stages), each a list of
  ``crushsim.stages.Stage`` built from the scenario alone;
- its history columns (what its observer adds to each row);
- how it is read: title, deformation axis and main curve, the scenario key of its loading
  speed (the study ladder), ``summary(run) -> dict`` (the numbers it is run for),
  ``headlines(run, summary)`` (the columns of studies, sweeps and ensembles), the report's key
  figures, the extra figures its source-study findings need, its compression curve, the region
  where its packing is measured;
- its figures, as data (``FigureSpec``) that ``output.plots.draw`` draws.

``scenario.py``, ``runner.py``, ``output/plots.py``, ``analysis/report.py``,
``analysis/document.py``, ``accuracy.py`` and ``ensemble.py`` iterate over ``registry()``; none
lists the studies. A new study is one module, one line in ``crushsim/protocols/__init__.py``
and one scenario file.

``run`` in the reading functions is an ``analysis.report.RunFile``: ``scenario``, ``run`` (the
``/run`` attrs), ``history`` (all rows), ``last_stage`` (the loading's rows), ``path`` and
``table(name)`` (an events table, {} where there is none).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Callable


@dataclass(frozen=True)
class Axis:
    column: str   #: history column (or column of the study's ``curve_table``)
    label: str    #: axis label, with the unit after scaling
    scale: float = 1.0  #: shown as value * scale


@dataclass(frozen=True)
class Curve:
    """One curve of a panel: a history column (or a derived one), its legend label, a scale;
    ``relative``: drawn from its first value in the panel's rows."""
    column: str
    label: str = ""
    scale: float = 1.0
    relative: bool = False


@dataclass(frozen=True)
class Panel:
    """One axes of a figure: ``curves`` against ``x`` over the rows ``rows`` selects.

    rows: "all", "last" (the last stage, the loading) or a stage number. ``relative``: x from
    its first value in those rows. ``kind``: "line"; "coloured" (one line
    coloured by the ``by`` column, with a colour bar); "last_of" (a point at the last row of
    each value of the ``by`` column, x = that value); "increase_of" (bars: how much the curve
    grew over each value of ``by``). ``mark_peak``: a dot at the peak of the first curve, with
    this legend entry (formatted with the peak's ``x`` and ``y``, e.g. "peak {y:.4g} kPa").
    ``mark``: what else is marked on the first curve: "peak_residual" (its peak, and its
    residual, the mean over the last 20 % of the x range: ``measures.strength.
    peak_and_residual``), "yield" (the yield point of a compression curve on a log stress axis,
    ``measures.strength.yield_point``, and the first break; where no disk broke in the rows
    drawn the axes say so, a fit having no meaning there). ``xscale``: "linear" or "log" (rows
    with x <= 0 left out).
    """
    x: Axis
    curves: tuple[Curve, ...]
    ylabel: str
    rows: str | int = "last"
    relative: bool = False
    kind: str = "line"
    by: str = ""
    mark_peak: str = ""
    xscale: str = "linear"
    mark: str = ""


@dataclass(frozen=True)
class FigureSpec:
    """A figure ``<run>_<suffix>.png``: its panels side by side (or stacked, ``stacked``),
    drawn when the history has the ``needs`` columns."""
    suffix: str
    panels: tuple[Panel, ...]
    needs: tuple[str, ...] = ()
    stacked: bool = False


@dataclass(frozen=True)
class Study:
    name: str                    #: run.protocol, and its scenario table's name
    table: type                  #: the scenario table [name]
    table_doc: str               #: what the table holds (for the missing-table message)
    build: Callable              #: build(sc) -> (disks, walls)
    prepare: Callable            #: prepare(sc) -> [Stage]: up to the recorded sample
    load: Callable               #: load(sc) -> [Stage]: the loading
    title: str
    deformation: Axis            #: what the study's loading advances along
    main_curve: Axis             #: the response drawn against ``deformation``
    loading_speed: str           #: the key of its scenario table that sets the loading speed
    summary: Callable            #: summary(run) -> dict, the numbers the study is run for
    headlines: Callable          #: headlines(run, summary) -> {name: float}
    key_figures: tuple = ()      #: (label, path into summary.json, scale) for the report
    #: the history columns its observer adds to the engine's (crushsim.books.ENGINE_COLUMNS)
    columns: tuple[str, ...] = ()
    #: it makes contact bonds: the history has the bond columns from its first row on (the
    #: columns of a run file are fixed by its first row)
    makes_bonds: bool = False
    figures: tuple[FigureSpec, ...] = ()  #: its own figures (output.plots.draw)
    #: columns the figures use that the history does not hold: name -> f(history, scenario)
    #: -> array (scenario None where the run file's scenario cannot be read)
    derived: dict = field(default_factory=dict)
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

    @property
    def protocol(self) -> str:
        return self.name


_REGISTRY: dict[str, Study] = {}


def register(study: Study) -> Study:
    """Add a study to the registry (its module calls this once, at import)."""
    if study.name in _REGISTRY and _REGISTRY[study.name] is not study:
        raise ValueError(f"two studies are named {study.name!r}")
    _REGISTRY[study.name] = study
    return study


def registry() -> dict[str, Study]:
    """Every study by name, in the order ``crushsim/protocols/__init__.py`` imports them. The
    protocol modules register themselves when that package is first imported: the one place
    the ground floor reaches up, at run time, to find its plug-ins."""
    if not _REGISTRY:
        importlib.import_module("crushsim.protocols")
    return _REGISTRY
