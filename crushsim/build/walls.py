"""Wall geometry: rigid line segments grouped into named bodies."""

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
