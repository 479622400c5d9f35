"""A body's geometry on the lattice, on numbers only: its footprint and whether it can stand there.

The one home of the arithmetic that both the core's ``FaultyRobot`` (acr_des/core/fault.py,
whose docstring gives the geometry) and the check of ``Params`` before anything is built
(acr_des/params/placement.py) use, so the two cannot drift apart. It imports only
:mod:`acr_des.core.tunnel` (which imports nothing of acr_des), so the parameters may import it
without loading the rest of the core.

The body is an L x W rectangle at signed axis angle phi, against the wall of its lane
(centre y = h(phi) in lane 0, T - h(phi) in lane 1). Its footprint in lane k is the cells
``lo..hi-1`` whose centres the x-run of the rectangle clipped to that lane's band covers.
"""

from __future__ import annotations

import bisect
import math

from acr_des.core.tunnel import LANES

EPS_CM = 1e-9  # cm: overlaps thinner than this are touching, not overlapping

Spans = tuple[tuple[int, int], ...]
Runs = dict[int, list[tuple[int, int]]]  # lane -> sorted, disjoint (lo, hi) runs held there


def fold_phi(phi_deg: float) -> float:
    """Return a signed axis angle (deg) folded into (-90, 90] (an axis has no head or tail)."""
    phi = (phi_deg + 90.0) % 180.0 - 90.0
    return 90.0 if phi == -90.0 else phi


def half_across(length_cm: float, width_cm: float, phi_deg: float) -> float:
    """h(phi): half the body's span across the tunnel."""
    t = math.radians(phi_deg)
    return 0.5 * (length_cm * abs(math.sin(t)) + width_cm * abs(math.cos(t)))


def clip_x_range(corners: list[tuple[float, float]], y0: float, y1: float) -> tuple[float, float] | None:
    """x-range of the convex polygon ``corners`` clipped to the band y0 <= y <= y1 (None: no overlap)."""
    xs: list[float] = []
    n = len(corners)
    for i in range(n):
        (xa, ya), (xb, yb) = corners[i], corners[(i + 1) % n]
        if y0 <= ya <= y1:
            xs.append(xa)
        for yc in (y0, y1):  # where the edge crosses a band boundary
            if (ya - yc) * (yb - yc) < 0.0:
                xs.append(xa + (xb - xa) * (yc - ya) / (yb - ya))
    if not xs:
        return None
    return min(xs), max(xs)


def body_corners(
    x_cm: float, y_cm: float, phi_deg: float, length_cm: float, width_cm: float
) -> list[tuple[float, float]]:
    """Return the four corners (x, y) in cm of a body at pose (``x_cm``, ``y_cm``, ``phi_deg``), going round it."""
    t = math.radians(phi_deg)
    ux, uy = math.cos(t), math.sin(t)
    a, b = length_cm / 2.0, width_cm / 2.0
    return [
        (x_cm + sa * a * ux - sb * b * uy, y_cm + sa * a * uy + sb * b * ux)
        for sa, sb in ((1, 1), (-1, 1), (-1, -1), (1, -1))
    ]


def lane_spans(
    corners: list[tuple[float, float]], tunnel_width_cm: float, cell_cm: float, lane_width_cm: float | None = None
) -> Spans:
    """(lo, hi) per lane: the cells whose centres the body's run in that lane covers ((0, 0): no cell).

    Lane k's band is the strip a robot driving in it needs: ``lane_width_cm`` (a robot's width;
    default half the tunnel) against wall k, so a body holds a cell of lane k where it leaves
    less than a robot's width between itself and that wall. In a tunnel wider than two robots the
    strip between the bands is clearance that blocks no one.
    """
    band = tunnel_width_cm / 2.0 if lane_width_cm is None else min(lane_width_cm, tunnel_width_cm)
    bands = ((0.0, band), (tunnel_width_cm - band, tunnel_width_cm))
    spans = []
    for k in range(LANES):
        run = clip_x_range(corners, bands[k][0] + EPS_CM, bands[k][1] - EPS_CM)
        if run is None:
            spans.append((0, 0))
            continue
        lo = math.floor(run[0] / cell_cm + 0.5)
        hi = max(math.floor(run[1] / cell_cm + 0.5), lo)
        spans.append((lo, hi) if hi > lo else (0, 0))
    return tuple(spans)


def footprint(
    x_cm: float, theta_deg: float, lane: int, cell_cm: float, length_cm: float, width_cm: float, tunnel_width_cm: float
) -> Spans:
    """(lo, hi) per lane of a body at ``x_cm``, ``theta_deg``, against the wall of ``lane`` ((0, 0): no cell).

    The pose and arithmetic of a new ``FaultyRobot`` (its ``spans``), without a lattice.
    """
    phi = fold_phi(theta_deg)
    h = half_across(length_cm, width_cm, phi)
    y_cm = h if lane == 0 else tunnel_width_cm - h
    return lane_spans(body_corners(x_cm, y_cm, phi, length_cm, width_cm), tunnel_width_cm, cell_cm, width_cm)


def placement_error(spans: Spans, n_cells: int, taken: Runs, x_cm: float) -> str | None:
    """Why a body with ``spans`` cannot stand in a tunnel of ``n_cells`` beside the bodies ``taken``, or None.

    The one placement check (Params before the run, the model as it places the bodies).
    ``taken`` holds the runs the bodies already standing in that tunnel hold (what :func:`take`
    builds). A check only: nothing is added to ``taken``.
    """
    held = [(k, lo, hi) for k, (lo, hi) in enumerate(spans) if hi > lo]
    inside = "(allowed: its footprint inside the tunnel)"
    if min((lo for _, lo, _ in held), default=0) < 0:
        return f"faults.x_cm = {x_cm:g}: the body would reach into the home area {inside}"
    if max((hi for _, _, hi in held), default=0) > n_cells:
        return f"faults.x_cm = {x_cm:g}: the body would reach past the face {inside}"
    for k, lo, hi in held:
        runs = taken.get(k, [])
        i = bisect.bisect_left(runs, (lo, hi))
        if (i > 0 and runs[i - 1][1] > lo) or (i < len(runs) and runs[i][0] < hi):
            return f"faults.x_cm = {x_cm:g}: overlaps another faulty robot (allowed: disjoint footprints)"
    return None


def take(spans: Spans, taken: Runs) -> None:
    """Add the runs of a body that stands (``placement_error`` gave None) to ``taken``, kept sorted."""
    for k, (lo, hi) in enumerate(spans):
        if hi > lo:
            bisect.insort(taken.setdefault(k, []), (lo, hi))
