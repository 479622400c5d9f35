"""Layout helpers: titles that fit the figure, and point labels that do not collide."""

from __future__ import annotations

import textwrap
from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.transforms import Bbox


def wrap_to_width(text: str, width_in: float, fontsize: float) -> str:
    """``text`` with every line wrapped to fit ``width_in`` inches at ``fontsize`` points.

    An average character of DejaVu Sans is about 0.6 em wide; 0.62 leaves a little slack.
    """
    chars = max(10, int(width_in * 72.0 / (0.62 * fontsize)))
    return "\n".join(textwrap.fill(line, chars) for line in text.split("\n"))


def _overlap(a: Bbox, b: Bbox) -> float:
    w = min(a.x1, b.x1) - max(a.x0, b.x0)
    h = min(a.y1, b.y1) - max(a.y0, b.y0)
    return w * h if w > 0 and h > 0 else 0.0


# offsets (points) and alignments tried in turn: right, left, above, below, then further out
_CANDIDATES = [
    (dx * k, dy * k, ha, va)
    for k in (1, 2, 3)
    for dx, dy, ha, va in (
        (7, 0, "left", "center"),
        (-7, 0, "right", "center"),
        (0, 8, "center", "bottom"),
        (0, -8, "center", "top"),
        (7, 8, "left", "bottom"),
        (-7, 8, "right", "bottom"),
        (7, -8, "left", "top"),
        (-7, -8, "right", "top"),
    )
]


def place_labels(ax: Axes, xy: Sequence[tuple[float, float]], texts: Sequence[str], *, fontsize: float = 8) -> None:
    """Label data points ``xy`` with ``texts`` so that no label overlaps another or a point.

    Greedy: each label takes the first offset (right, left, above, below, then further out)
    whose box lies inside the axes and clear of the labels already placed and of every
    marker; if none is clear, the least-overlapping one. The figure is drawn once first so
    that the layout (and so the data-to-pixel scale) is final.
    """
    fig = ax.figure
    assert isinstance(fig, Figure)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    frame = ax.get_window_extent(renderer)
    pts = ax.transData.transform(np.asarray(xy, float).reshape(-1, 2))
    r = 5.0 * fig.dpi / 72.0  # marker radius (px) to keep clear of
    markers = [Bbox.from_extents(x - r, y - r, x + r, y + r) for x, y in pts]
    placed: list[Bbox] = []
    for (x, y), text in zip(xy, texts, strict=True):
        best, best_cost = None, np.inf
        for dx, dy, ha, va in _CANDIDATES:
            ann = ax.annotate(text, (x, y), xytext=(dx, dy), textcoords="offset points", ha=ha, va=va,
                              fontsize=fontsize)  # fmt: skip
            box = ann.get_window_extent(renderer)
            outside = box.width * box.height - _overlap(box, frame)
            cost = 10 * outside + sum(_overlap(box, b) for b in placed + markers)
            if cost < best_cost:
                if best is not None:
                    best[0].remove()
                best, best_cost = (ann, box), cost
            else:
                ann.remove()
            if cost == 0:
                break
        assert best is not None
        placed.append(best[1])


def cluster_points(xy: np.ndarray, radius: float) -> list[list[int]]:
    """Return the indices of ``xy`` grouped: a point within ``radius`` of a group's first point joins it."""
    groups: list[list[int]] = []
    heads: list[np.ndarray] = []
    for i, p in enumerate(np.asarray(xy, float)):
        for g, h in zip(groups, heads, strict=True):
            if np.hypot(*(p - h)) <= radius:
                g.append(i)
                break
        else:
            groups.append([i])
            heads.append(p)
    return groups
