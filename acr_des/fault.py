"""The faulty robot: footprint, squeeze-past probability, passive nudges, active pushes. No SimPy.

A stopped body at centre ``x_cm`` with angle ``theta_deg`` (0 = parallel to the tunnel axis)
covers ``L cos(theta) + W sin(theta)`` along x. Below ``two_lane_deg`` it lies along one
wall and blocks one lane over that run; at or above it blocks both lanes over a shorter run.
Every move is all-or-nothing: the new footprint must be free of other bodies (the cells
"behind it" when pushed), or nothing changes. Pushed past x = 0 it has left the tunnel.
"""

from __future__ import annotations

import math

from acr_des.params import FaultPhysicsParams
from acr_des.tunnel import LANES, Tunnel, fault_code


def reflect_angle(theta: float) -> float:
    """Fold any angle into [0, 90]: a body's obstruction depends only on |sin| and |cos|."""
    theta = abs(theta) % 180.0
    return 180.0 - theta if theta > 90.0 else theta


class FaultyRobot:
    """One faulty robot on the lattice. ``lanes``, ``lo`` and ``hi`` are its cells."""

    def __init__(
        self,
        index: int,
        x_cm: float,
        theta_deg: float,
        lane: int,
        tunnel: Tunnel,
        physics: FaultPhysicsParams,
        cell_cm: float,
        robot_length_cm: float,
        robot_width_cm: float,
    ) -> None:
        self.index = index
        self.code = fault_code(index)
        self.tunnel = tunnel
        self.physics = physics
        self.cell_cm = cell_cm
        self.length_cm = robot_length_cm
        self.width_cm = robot_width_cm
        self.exited = False
        self.x_cm = x_cm
        self.theta_deg = theta_deg
        self.lane = lane
        self.lanes, self.lo, self.hi = self.footprint(x_cm, theta_deg, lane)

    # --- geometry ----------------------------------------------------------------------

    def footprint(self, x_cm: float, theta_deg: float, lane: int) -> tuple[tuple[int, ...], int, int]:
        """(lanes, lo, hi): the cells lo..hi-1 of each lane that a body at (x, theta) covers."""
        t = math.radians(theta_deg)
        extent = self.length_cm * math.cos(t) + self.width_cm * math.sin(t)
        n = max(1, round(extent / self.cell_cm))
        lo = math.floor(x_cm / self.cell_cm - n / 2 + 0.5)
        lanes = tuple(range(LANES)) if theta_deg >= self.physics.two_lane_deg else (lane,)
        return lanes, lo, lo + n

    @property
    def blocks_both_lanes(self) -> bool:
        return len(self.lanes) == LANES

    def cells(self) -> set[tuple[int, int]]:
        if self.exited:
            return set()
        return {(ln, c) for ln in self.lanes for c in range(max(self.lo, 0), min(self.hi, self.tunnel.n_cells))}

    def squeeze_probability(self) -> float:
        """Chance per maneuver that a blocked robot squeezes past; falls as theta grows.

        Only a two-lane body needs squeezing: past a one-lane body a robot changes lane.
        """
        p = self.physics
        if not self.blocks_both_lanes:
            return 1.0
        span = 90.0 - p.two_lane_deg
        frac = 1.0 if span <= 0 else (self.theta_deg - p.two_lane_deg) / span
        return p.squeeze_at_threshold + (p.squeeze_perpendicular - p.squeeze_at_threshold) * frac

    # --- moves -------------------------------------------------------------------------

    def place(self) -> bool:
        """Claim the current footprint at the start (or at a mid-run failure); False if not free."""
        if not all(self.tunnel.span_free(ln, self.lo, self.hi, allow=self.code) for ln in self.lanes):
            return False
        for ln in self.lanes:
            self.tunnel.fill(ln, self.lo, self.hi, self.code)
        return True

    def try_set(self, x_cm: float, theta_deg: float, lane: int) -> bool:
        """Move to (x, theta, lane) if the new footprint is free; True if anything changed."""
        if self.exited:
            return False
        theta_deg = reflect_angle(theta_deg)
        if x_cm < 0.0:  # pushed past home: it has left the tunnel
            for ln in self.lanes:
                self.tunnel.clear(ln, self.lo, self.hi, self.code)
            self.exited = True
            self.x_cm, self.theta_deg = x_cm, theta_deg
            return True
        lanes, lo, hi = self.footprint(x_cm, theta_deg, lane)
        if hi > self.tunnel.n_cells:  # the face is a dead end
            return False
        if not all(self.tunnel.span_free(ln, lo, hi, allow=self.code) for ln in lanes):
            return False
        for ln in self.lanes:
            self.tunnel.clear(ln, self.lo, self.hi, self.code)
        for ln in lanes:
            self.tunnel.fill(ln, lo, hi, self.code)
        changed = (x_cm, theta_deg, lanes) != (self.x_cm, self.theta_deg, self.lanes)
        self.x_cm, self.theta_deg, self.lane = x_cm, theta_deg, lane
        self.lanes, self.lo, self.hi = lanes, lo, hi
        return changed

    def nudge(self, direction: int, rotation_deg: float, lane_if_parallel: int) -> bool:
        """Passive contact: about a cell in the contacting robot's direction, a small rotation."""
        return self.try_set(
            self.x_cm + direction * self.cell_cm, self.theta_deg + rotation_deg, self._lane(lane_if_parallel)
        )

    def push(self, lane_if_parallel: int) -> bool:
        """Active Contact Response: one cell toward home and ``push_rotation_deg`` toward parallel."""
        theta = max(self.theta_deg - self.physics.push_rotation_deg, 0.0)
        return self.try_set(self.x_cm - self.cell_cm, theta, self._lane(lane_if_parallel))

    def _lane(self, lane_if_parallel: int) -> int:
        # A body already along one wall stays there; one that comes down to parallel settles
        # along the wall the caller drew (its pushed end swings to either side).
        return self.lane if not self.blocks_both_lanes else lane_if_parallel
