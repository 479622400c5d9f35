"""The 1D two-lane lattice: which body holds each lane-cell. No SimPy here.

Cell ``c`` spans [c * dx, (c + 1) * dx) along the tunnel; home is x < 0 and the face is at
x = n_cells * dx. Cells below 0 are the home area, which has room for everyone, so they are
not stored and always read as free. A lane-cell holds at most one body: :meth:`Tunnel.fill`,
the one method that places a body, refuses cells another body holds (its callers look first,
with :meth:`Tunnel.span_free`); the hop loop and the free runs, which write ``occ`` themselves
for speed, read the cells first; and :meth:`Tunnel.check` verifies the whole grid.
"""

from __future__ import annotations

from collections.abc import Iterable

FREE = -1  # occupant code of an empty lane-cell; robots are 0..N-1, faults are FAULT_BASE - j
FAULT_BASE = -2
LANES = 2


def fault_code(j: int) -> int:
    """Return the occupant code of faulty robot ``j`` (FAULT_BASE - j: -2, -3, ...)."""
    return FAULT_BASE - j


def is_fault_code(code: int) -> bool:
    """Return True if ``code`` is a faulty robot's (not a robot's and not FREE)."""
    return code <= FAULT_BASE


def lattice_cells(length_cm: float, cell_cm: float, body_cells: int) -> int:
    """Cells of a tunnel of ``length_cm``: at least two bodies long, so a robot always fits."""
    return max(body_cells * 2, round(length_cm / cell_cm))


def body_cells(robot_length_cm: float, cell_cm: float) -> int:
    """Cells one robot's body covers along the tunnel."""
    return max(1, round(robot_length_cm / cell_cm))


def body_centre_cm(lo: int, length: int, cell_cm: float) -> float:
    """Return the centre along the tunnel of a robot's body on cells lo..lo+length-1 (0 while at home)."""
    return max((lo + length / 2) * cell_cm, 0.0)


class Tunnel:
    """Lane-cell occupancy. ``occ[lane][cell]`` is FREE or the code of the body there.

    The lists are public on purpose: the robot process reads them on its hot path, where a
    method call per hop would cost more than the rest of the hop's logic.
    """

    def __init__(self, n_cells: int) -> None:
        if n_cells < 1:
            raise ValueError("a tunnel needs at least one cell")
        self.n_cells = n_cells
        self.occ: list[list[int]] = [[FREE] * n_cells for _ in range(LANES)]

    def occupant(self, lane: int, cell: int) -> int:
        """Who holds (lane, cell); FREE in the home area and beyond the face never holds anyone."""
        if 0 <= cell < self.n_cells:
            return self.occ[lane][cell]
        return FREE

    def span_free(self, lane: int, lo: int, hi: int, allow: int = FREE) -> bool:
        """Return True if cells lo..hi-1 of ``lane`` are free (or held by ``allow``) and none is past the face."""
        if hi > self.n_cells:
            return False
        seg = self.occ[lane][max(lo, 0) : max(hi, 0)]  # slices and list.count run in C
        free = seg.count(FREE)
        if allow != FREE:
            free += seg.count(allow)
        return free == len(seg)

    def fill(self, lane: int, lo: int, hi: int, code: int) -> None:
        """Mark cells lo..hi-1 of ``lane`` (clipped to the tunnel) as held by ``code``.

        Each cell must be free or ``code``'s already: a fill over another body is a bug of its
        caller, so it raises (two counts over a few cells; fills are not on the hop path).
        """
        a, b = max(lo, 0), min(hi, self.n_cells)
        if b > a:
            row = self.occ[lane]
            seg = row[a:b]
            if seg.count(FREE) + seg.count(code) != b - a:
                raise AssertionError(f"fill by {code}: lane {lane} cells {a}..{b - 1} hold another body ({seg})")
            row[a:b] = [code] * (b - a)

    def clear(self, lane: int, lo: int, hi: int, code: int) -> None:
        """Free the cells lo..hi-1 of ``lane`` that ``code`` holds."""
        row = self.occ[lane]
        a, b = max(lo, 0), min(hi, self.n_cells)
        if b <= a:
            return
        seg = row[a:b]
        if seg.count(code) == b - a:  # the usual case: the whole run is this body's
            row[a:b] = [FREE] * (b - a)
            return
        for c in range(a, b):
            if row[c] == code:
                row[c] = FREE

    def cells_of(self, code: int) -> set[tuple[int, int]]:
        """Return the (lane, cell) pairs held by ``code`` (a full scan; for tests and checks)."""
        return {(lane, c) for lane in range(LANES) for c, o in enumerate(self.occ[lane]) if o == code}

    def check(self, bodies: Iterable[tuple[int, set[tuple[int, int]]]]) -> None:
        """Assert that the grid holds exactly the given bodies' cells, each cell at most once."""
        expected: dict[tuple[int, int], int] = {}
        for code, cells in bodies:
            for cell in cells:
                if cell in expected:
                    raise AssertionError(f"lane-cell {cell} claimed by {expected[cell]} and {code}")
                expected[cell] = code
        for lane in range(LANES):
            for c, o in enumerate(self.occ[lane]):
                if expected.get((lane, c), FREE) != o:
                    raise AssertionError(f"lane-cell {(lane, c)} holds {o}, expected {expected.get((lane, c), FREE)}")
