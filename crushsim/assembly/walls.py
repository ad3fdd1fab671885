"""Wall geometry: rigid line segments grouped into named bodies."""

import math

Segment = tuple[float, float, float, float]


def open_box(width: float, height: float) -> dict[str, list[Segment]]:
    """A box of ``width`` with its bottom at y = 0 and side walls ``height`` tall, as three
    bodies ``bottom``, ``left``, ``right`` (each can be moved or weighed on its own)."""
    return {
        "bottom": [(0.0, 0.0, width, 0.0)],
        "left": [(0.0, 0.0, 0.0, height)],
        "right": [(width, 0.0, width, height)],
    }


def platen(x0: float, x1: float, y: float) -> list[Segment]:
    """A horizontal platen from x0 to x1 at height y."""
    return [(x0, y, x1, y)]


def rectangle(x0: float, y0: float, x1: float, y1: float) -> list[Segment]:
    """A closed rectangle, counter-clockwise from its lower left corner."""
    return [(x0, y0, x1, y0), (x1, y0, x1, y1), (x1, y1, x0, y1), (x0, y1, x0, y0)]


def pile(x: float, tip_y: float, width: float, tip_angle_deg: float,
         length: float) -> list[Segment]:
    """A closed-ended pile with its axis at x: two tip planes at ``tip_angle_deg`` to the
    vertical meeting at (x, tip_y), then two vertical shaft sides up to ``length`` above the
    tip, closed at the top. Segments 0-1 are the tip, 2-3 the shaft, 4 the head."""
    half = 0.5 * width
    shoulder = tip_y + half / math.tan(math.radians(tip_angle_deg))
    head = tip_y + length
    return [(x, tip_y, x - half, shoulder), (x, tip_y, x + half, shoulder),
            (x - half, shoulder, x - half, head), (x + half, shoulder, x + half, head),
            (x - half, head, x + half, head)]
