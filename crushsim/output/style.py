"""The one style of every figure crushsim draws: fonts, sizes, colours, line widths, and how a
figure is saved (format and resolution).

A figure function builds its ``matplotlib.figure.Figure`` inside ``styled()`` (or is decorated
with ``@styled``): the rc settings below hold while its artists are made, and again while
``save`` renders it. Sizes are for a journal page: ``COLUMN`` (one column, 3.5 in) and
``PAGE`` (two columns, 7.2 in) wide, text at ``FONT_SIZE`` pt when printed at that size.

``save(fig, path)`` writes ``fig`` in the format and at the resolution in force: PNG at
``DEFAULT_DPI`` unless ``output(format=..., dpi=...)`` (``crushsim run`` and ``crushsim
analyze`` with ``--format png|pdf|svg`` and ``--dpi``) says otherwise; the file takes that
format's suffix. Every file says crushsim wrote it (PNG "Software", PDF and SVG "Creator"),
which ``written_by`` reads back.
"""

from __future__ import annotations

import functools
import os
import re
import sys
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np
from matplotlib import rc_context
from matplotlib.figure import Figure

from crushsim import __version__

FORMATS = ("png", "pdf", "svg")
DEFAULT_FORMAT = "png"
DEFAULT_DPI = 200
#: what every file crushsim writes says of its maker (PNG "Software", PDF and SVG "Creator")
SOFTWARE = f"crushsim {__version__}"

COLUMN = 3.5  # in, one journal column
PAGE = 7.2  # in, two columns
FONT_SIZE = 9.0  # pt: labels; ticks and legends one step smaller
SMALL_SIZE = 8.0
LINE_WIDTH = 1.0  # pt, data curves
THIN = 0.6  # pt, grid, reference lines, outlines
MARKER_SIZE = 4.0

#: colour-blind-safe cycle (Okabe and Ito 2008): blue, vermilion, bluish green, orange, sky
#: blue, reddish purple, yellow, black
PALETTE = ("#0072B2", "#D55E00", "#009E73", "#E69F00", "#56B4E9", "#CC79A7", "#F0E442", "#000000")
TWIN_COLOURS = {"crushable": "#D55E00", "unbreakable": "#0072B2", "": "#000000"}
PEAK_COLOUR = "#000000"  # a peak, a yield point
RESIDUAL_COLOUR = "#000000"  # a residual
BREAK_COLOUR = "#CC79A7"  # the first break
#: face colour of a disk by generation: 0 white, 1 light grey, 2 dark grey, >= 3 black
GENERATION_COLOURS = ("white", "0.75", "0.4", "black")
#: colours of the generations in plots of events (a break map), 0, 1, 2, >= 3
GENERATION_MARKS = ("#0072B2", "#E69F00", "#D55E00", "#000000")
SEQUENTIAL = "viridis"  # a colour map for one ordered quantity

RC = {
    "font.family": "DejaVu Sans",
    "font.size": FONT_SIZE,
    "axes.titlesize": FONT_SIZE,
    "axes.labelsize": FONT_SIZE,
    "axes.linewidth": THIN,
    "axes.prop_cycle": matplotlib.cycler(color=PALETTE),
    "axes.grid": False,
    "axes.titlelocation": "left",
    "grid.linewidth": 0.4,
    "grid.alpha": 0.5,
    "grid.color": "0.8",
    "lines.linewidth": LINE_WIDTH,
    "lines.markersize": MARKER_SIZE,
    "xtick.labelsize": SMALL_SIZE,
    "ytick.labelsize": SMALL_SIZE,
    "xtick.direction": "in",
    "ytick.direction": "in",
    "xtick.major.width": THIN,
    "ytick.major.width": THIN,
    "xtick.minor.width": 0.4,
    "ytick.minor.width": 0.4,
    "xtick.top": True,
    "ytick.right": True,
    "legend.fontsize": SMALL_SIZE,
    "legend.frameon": True,
    "legend.framealpha": 0.85,
    "legend.edgecolor": "0.8",
    "legend.handlelength": 1.8,
    "figure.dpi": 100,
    "figure.constrained_layout.use": True,
    "savefig.bbox": "tight",
    "savefig.pad_inches": 0.03,
    "pdf.fonttype": 42,  # TrueType in PDF: editable text
    "svg.fonttype": "none",  # text as text in SVG
    "image.cmap": SEQUENTIAL,
}


@dataclass(frozen=True)
class Output:
    format: str = DEFAULT_FORMAT
    dpi: int = DEFAULT_DPI


_output = Output()


def current() -> Output:
    """The format and resolution figures are saved in now."""
    return _output


@contextmanager
def output(format: str | None = None, dpi: int | None = None):
    """Within the block, ``save`` writes ``format`` ("png", "pdf" or "svg") at ``dpi`` (None:
    as before); a bad format or dpi is a ValueError."""
    global _output
    fmt = (format or _output.format).lower()
    if fmt not in FORMATS:
        raise ValueError(f"figure format {format!r}: give one of {', '.join(FORMATS)}")
    res = _output.dpi if dpi is None else int(dpi)
    if res < 10:
        raise ValueError(f"figure dpi {dpi}: give at least 10")
    before, _output = _output, Output(fmt, res)
    try:
        yield _output
    finally:
        _output = before


@contextmanager
def styled_context():
    with rc_context(RC):
        yield


def styled(function):
    """Decorator: the function builds its figure under the house style."""
    @functools.wraps(function)
    def wrapper(*args, **kwargs):
        with rc_context(RC):
            return function(*args, **kwargs)
    return wrapper


def figure(width: float = COLUMN, height: float | None = None) -> Figure:
    """A new figure ``width`` x ``height`` inches (height: 3/4 of the width), constrained
    layout, no pyplot; call inside ``styled``."""
    with rc_context(RC):
        return Figure(figsize=(width, 0.75 * width if height is None else height),
                      layout="constrained")


def grid(ax, which: str = "major", axis: str = "both") -> None:
    ax.grid(True, which=which, axis=axis, linewidth=0.4, color="0.85")
    ax.set_axisbelow(True)


def note(ax, text: str, **kwargs) -> None:
    """A sentence in the middle of the axes (e.g. why a figure has nothing to draw)."""
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", wrap=True,
            fontsize=FONT_SIZE, color="0.25",
            bbox={"boxstyle": "round,pad=0.4", "facecolor": "white", "edgecolor": "0.7"}, **kwargs)


def log_ticks(axis, low: float, high: float) -> None:
    """Plain-number labels on a log ``axis`` (an ``ax.xaxis``) spanning ``low`` to ``high``:
    every decade, or 1-2-5 within two decades, or 1-1.5-2-3-5-7 within one; unlabelled minor
    ticks, so that labels never run into each other."""
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

    decades = np.log10(high / low) if low > 0 and high > low else 1.0
    subs = (1.0,) if decades > 2.2 else (1.0, 2.0, 5.0) if decades > 0.9 else (
        1.0, 1.5, 2.0, 3.0, 5.0, 7.0)
    axis.set_major_locator(LogLocator(base=10.0, subs=subs))
    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_locator(LogLocator(base=10.0, subs=np.arange(1.0, 10.0)))
    axis.set_minor_formatter(NullFormatter())


def unit_of(label: str) -> str:
    """The unit in the last brackets of an axis label ("shear displacement [mm]" -> "mm"); ""
    for "[-]" or none."""
    if "[" not in label or not label.rstrip().endswith("]"):
        return ""
    unit = label.rstrip()[label.rindex("[") + 1:-1].strip()
    return "" if unit == "-" else unit


def quantity_of(label: str) -> str:
    """An axis label without its unit ("shear displacement [mm]" -> "shear displacement")."""
    return label[:label.rindex("[")].strip() if "[" in label else label.strip()


def value_text(label: str, value: float) -> str:
    """"shear displacement 3.1 mm" from an axis label and a value in its unit."""
    unit = unit_of(label)
    return f"{quantity_of(label)} {number(value)}{' ' + unit if unit else ''}"


def number(value: float) -> str:
    """Three significant digits, never in exponent form from 1000 up (1280, not 1.28e+03)."""
    return f"{value:.0f}" if abs(value) >= 1000 else f"{value:.3g}"


def caption(fig: Figure, text: str) -> None:
    """A small caption under the axes, wrapped to the figure's width."""
    import textwrap

    chars = max(int(fig.get_figwidth() * 72 / (0.55 * SMALL_SIZE)), 30)
    fig.supxlabel(textwrap.fill(text, chars), fontsize=SMALL_SIZE, color="0.25", ha="center")


def suffixed(path: Path, fmt: str | None = None) -> Path:
    """``path`` with the suffix of ``fmt`` (the format in force by default)."""
    return Path(path).with_suffix("." + (fmt or _output.format))


#: the PNG text naming where each axes lies in the image: JSON [[left, top, right, bottom],
#: ...] as fractions of the image's width and height from its top left corner
AXES_KEY = "crushsim axes"


def _layout(fig: Figure) -> tuple:
    """The figure laid out: the box it is saved in (its tight box, padded; inches) and each
    visible axes' box in it as fractions from the top left."""
    from matplotlib.transforms import Bbox

    fig.draw_without_rendering()
    renderer = fig._get_renderer()
    tight = fig.get_tightbbox(renderer).padded(RC["savefig.pad_inches"])
    boxes = []
    for ax in fig.axes:
        if not ax.get_visible():
            continue
        b = Bbox(ax.get_window_extent(renderer)).transformed(fig.dpi_scale_trans.inverted())
        boxes.append([round((b.x0 - tight.x0) / tight.width, 5),
                      round((tight.y1 - b.y1) / tight.height, 5),
                      round((b.x1 - tight.x0) / tight.width, 5),
                      round((tight.y1 - b.y0) / tight.height, 5)])
    return tight, boxes


def axes_boxes(path: Path) -> list[list[float]]:
    """The axes boxes a PNG crushsim wrote records (``AXES_KEY``), [] where none."""
    import json

    from PIL import Image

    with Image.open(path) as image:
        return json.loads(image.text.get(AXES_KEY, "[]"))


def save(fig: Figure, path: Path) -> Path:
    """Write ``fig`` to ``path`` (its suffix set to the format in force) at the dpi in force,
    whole or not at all (written beside it, then renamed), creating the parent folder; the
    figure is released. Returns the path written."""
    fmt, dpi = _output.format, _output.dpi
    path = suffixed(path, fmt)
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(path.name + ".partial")
    try:
        with rc_context(RC):
            import json

            box, axes = _layout(fig)
            metadata = ({"Software": SOFTWARE, AXES_KEY: json.dumps(axes)} if fmt == "png"
                        else {"Creator": SOFTWARE})
            fig.savefig(partial, dpi=dpi, format=fmt, metadata=metadata, bbox_inches=box)
        os.replace(partial, path)
    finally:
        partial.unlink(missing_ok=True)
    if "matplotlib.pyplot" in sys.modules:  # a figure made through pyplot is registered there
        sys.modules["matplotlib.pyplot"].close(fig)
    fig.clear()
    return path


def written_by(path: Path) -> bool:
    """Whether the figure file ``path`` (PNG, PDF or SVG) says crushsim wrote it."""
    try:
        with open(path, "rb") as f:
            head = f.read(8192)
            f.seek(0, os.SEEK_END)
            size = f.tell()
            f.seek(max(size - 8192, 0))
            tail = f.read()
    except OSError:
        return False
    if head.startswith(b"\x89PNG"):
        return b"Software\x00crushsim" in head
    if head.startswith(b"%PDF"):
        return b"/Creator (crushsim" in tail or b"/Creator (crushsim" in head
    if b"<svg" in head:
        return re.search(rb"<dc:creator>\s*<cc:Agent>\s*<dc:title>crushsim ", head) is not None
    return False
