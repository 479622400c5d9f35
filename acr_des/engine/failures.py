"""Faulty robots: bodies placed at t = 0, failures scheduled for a robot or a stretch, failures at a rate.

Every robot carries one time, ``robot.fail_at``: the earliest moment a failure could strike it
(the earlier of its scheduled failures and its own breakdown at ``failure_rate_per_h``). Its
hop loop compares that one float; when it is due, :meth:`Failures.strike` decides which failure
it is and turns the robot into a faulty body where it stands (``physics.strike_body``). The
parts of that time (scheduled, at the rate) are kept here, per robot, not on the robot.

Nothing here scans all robots per event: a failure at a rate is one time per robot drawn at
the start of each trip (memoryless, so a fresh draw per trip is a rate over trip time); the
scheduled failures are re-spread over the robots only when one of them strikes.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from acr_des.core.geometry import Runs, placement_error, take
from acr_des.core.states import State
from acr_des.engine import physics
from acr_des.errors import ParamError
from acr_des.params import PlacedFault, RobotFailure, StretchFailure

if TYPE_CHECKING:
    from acr_des.engine.robot import Robot
    from acr_des.engine.world import World


class Failures:
    """The failures of one replicate: the placed bodies, the scheduled ones still to strike, the rate."""

    def __init__(self, world: World) -> None:
        p = world.params
        self.world = world
        self.mean_s = 3600.0 / p.failure_rate_per_h if p.failure_rate_per_h > 0 else math.inf
        # scheduled failures still to strike, earliest first
        self.scheduled: list[RobotFailure | StretchFailure] = sorted(
            (f for f in p.faults if isinstance(f, (RobotFailure, StretchFailure))), key=lambda f: float(f.at_s)
        )
        self.times: list[float] = []  # when active robots broke down
        n = p.n_robots
        self._scheduled_at = [math.inf] * n  # per robot: the earliest scheduled failure that could apply
        self._rate_at = [math.inf] * n  # per robot: its breakdown at the rate on this trip

    def place_initial(self) -> None:
        """Place the bodies present at t = 0 and give every robot its first failure time."""
        w = self.world
        taken: dict[int, Runs] = {}  # tunnel -> lane -> runs the bodies placed so far hold
        for spec in w.params.faults:
            if isinstance(spec, PlacedFault):
                bore = w.bores[spec.tunnel]
                f = w.new_fault(float(spec.x_cm), float(spec.theta_deg or 0.0), spec.lane, bore)
                runs = taken.setdefault(spec.tunnel, {})
                why = placement_error(f.spans, bore.tunnel.n_cells, runs, float(spec.x_cm))
                if why:  # Params made the same check (acr_des.params.placement), so this is a guard
                    raise ParamError(why)
                take(f.spans, runs)
                placed = f.place()  # the robots are at home, so only the bodies above hold cells
                assert placed, f"body {f.index} could not be placed on a free footprint"
                w.add_fault(f)
        if self.scheduled:
            self._spread()

    def _spread(self) -> None:
        """Scheduled failures changed (at the start, and when one strikes): each robot's earliest."""
        for r in self.world.robots:
            times = [float(f.at_s) for f in self.scheduled if not isinstance(f, RobotFailure) or f.robot == r.id]
            at = min(times) if times and not r.failed else math.inf
            self._scheduled_at[r.id] = at
            r.fail_at = min(at, self._rate_at[r.id]) if not r.failed else math.inf

    def trip_started(self, robot: Robot) -> None:
        """Draw the robot's breakdown at the rate for this trip (failures stream), if there is a rate."""
        if self.mean_s < math.inf:
            i = robot.id
            self._rate_at[i] = self.world.env.now + self.world.rng.failures.exponential(self.mean_s)
            robot.fail_at = min(self._scheduled_at[i], self._rate_at[i])

    def strike(self, robot: Robot) -> bool:
        """Turn an active robot into a faulty body where it stands, if a failure applies now.

        Its own failure at the rate comes first; else the first pending scheduled failure
        that matches it (its id, or a stretch of its tunnel it is in).
        """
        w = self.world
        now = w.env.now
        x = robot.x_cm()  # it is in the tunnel (lo >= 0: Robot.travel), so never the 0 of home
        k = robot.bore.index
        spec: RobotFailure | StretchFailure | None = None
        if now < self._rate_at[robot.id]:
            spec = next(
                (
                    f
                    for f in self.scheduled
                    if f.at_s <= now
                    and (
                        (f.robot == robot.id)
                        if isinstance(f, RobotFailure)
                        else (f.tunnel == k and f.x_range_cm[0] <= x < f.x_range_cm[1])
                    )
                ),
                None,
            )
            if spec is None:
                return False
        theta = (spec.theta_deg or 0.0) if spec is not None else 0.0  # a breakdown at the rate: parallel
        f = physics.strike_body(w, robot, x, theta)
        if f is None:  # a mid-turn footprint must be clear
            return False
        robot.failed = True
        robot.state = State.FAULTY
        robot.fail_at = self._rate_at[robot.id] = math.inf
        self.times.append(now)
        if spec is not None:
            self.scheduled.remove(spec)
            self._spread()
        w.add_fault(f)
        return True
