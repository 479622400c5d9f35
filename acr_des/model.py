"""Wires one replicate: SimPy environment, the site's tunnels, robots, faulty robots, policy, records.

The model owns the environment and the random streams; robots borrow them. It is also the
one place where a robot's contact or push acts on another body (a faulty one through
``FaultyRobot.contact``, an active one by shifting it a cell), so the physics of nudges and
pushes is the same code whichever policy asked for it.

A site of several tunnels (``Params.tunnels``, acr_des/site.py) is a list of :class:`Bore`,
each its own lattice; a robot works in one per trip (``robot.bore``). Nothing here scans all
robots or all tunnels per event: a failure at a rate is one time per robot drawn at the start
of each trip, compared once per hop like a scheduled failure.
"""

from __future__ import annotations

import math
from collections.abc import Generator
from typing import Any

import numpy as np
import simpy

from acr_des.errors import ParamError
from acr_des.fault import FaultyRobot, placement_error
from acr_des.gc_tuning import gc_threshold_for
from acr_des.params import Params, PlacedFault, RobotFailure, StretchFailure
from acr_des.policies import make_policy
from acr_des.records import Deposit, MapRow, Records, TrajectoryRow
from acr_des.rng import Streams
from acr_des.robot import Robot, State
from acr_des.site import Bore, choose_learned, choose_uniform, learn
from acr_des.tunnel import Tunnel, body_cells, lattice_cells


class Model:
    """One replicate, ready to :meth:`run`. Deterministic given (params, seed)."""

    def __init__(self, params: Params, seed: int | np.random.SeedSequence) -> None:
        p = params
        self.params = p
        self.env = simpy.Environment()
        self.rng = Streams(seed)
        self.policy = make_policy(p)
        self.body_cells = body_cells(p.robot_length_cm, p.cell_cm)
        # Turning room: a body turning in place sweeps a disc of its diagonal. If that is wider
        # than a lane, the turn takes both lanes over the diagonal (the paper's tunnel is two
        # robots wide, so it does); the cells are centred on the body.
        diagonal = math.hypot(p.robot_length_cm, p.robot_width_cm)
        self.turn_cells = max(self.body_cells, math.ceil(diagonal / p.cell_cm - 1e-9))
        self.turn_both_lanes = diagonal > p.tunnel_width_cm / 2
        self.lane_change_s = float(p.lane_change_s)
        face_cells = round(p.face_zone_cm / p.cell_cm)
        self.bores: list[Bore] = []
        for k, length in enumerate(p.tunnel_lengths_cm):
            n_cells = lattice_cells(length, p.cell_cm, self.body_cells)
            self.bores.append(Bore(k, length, n_cells, n_cells - face_cells))
        self.n_tunnels = len(self.bores)
        self.learned_choice = p.tunnel_choice == "learned"
        self.failure_mean_s = 3600.0 / p.failure_rate_per_h if p.failure_rate_per_h > 0 else math.inf
        self.records = Records()
        self.pellets_dug = 0
        self.acr_activations = 0
        self.faults: list[FaultyRobot] = []
        self.failure_times: list[float] = []  # when active robots broke down
        self.fault_by_code: dict[int, FaultyRobot] = {}
        self.robots = [Robot(i, self) for i in range(p.n_robots)]
        # failures still to strike, earliest first; each robot hops with the earliest time that
        # could apply to it as its fail_at, so the hot path compares one float
        self.pending: list[RobotFailure | StretchFailure] = sorted(
            (f for f in p.faults if isinstance(f, (RobotFailure, StretchFailure))), key=lambda f: float(f.at_s)
        )
        for f in p.faults:
            if isinstance(f, PlacedFault):
                self._place_initial(f)
        if self.pending:
            self._update_fail_times()
        for r in self.robots:
            r.note()  # the timeline's row at t = 0 (nothing when it is off)
            self.env.process(r.run())
        if p.trajectory_dt_s:
            self.env.process(self._sample_trajectory(p.trajectory_dt_s))
        if p.map_snapshots_s and self.policy.uses_map:
            self.env.process(self._snapshot_maps(sorted(p.map_snapshots_s)))

    # --- the first tunnel, as a one-tunnel model names it ---------------------------------

    @property
    def tunnel(self) -> Tunnel:
        """The lattice of the first tunnel (the only one with one tunnel; tests read it)."""
        return self.bores[0].tunnel

    # --- the site ------------------------------------------------------------------------

    def start_trip(self, robot: Robot) -> None:
        """Start a robot's trip: pick its tunnel (site stream) and draw its failure time (failures stream)."""
        if self.n_tunnels > 1:
            k = (
                choose_learned(robot.q, self.params.entrance_initial, self.n_tunnels, self.rng.site)
                if self.learned_choice
                else choose_uniform(self.n_tunnels, self.rng.site)
            )
            robot.enter_bore(self.bores[k])
        robot.bore.trips += 1
        if self.failure_mean_s < math.inf:  # memoryless: a fresh draw per trip is a rate over trip time
            robot.rate_fail_at = self.env.now + self.rng.failures.exponential(self.failure_mean_s)
            robot.fail_at = min(robot.sched_fail_at, robot.rate_fail_at)

    def end_trip(self, robot: Robot, success: bool) -> None:
        """After a trip: the learned choice moves the robot's q for that tunnel like P_e."""
        if self.learned_choice and self.n_tunnels > 1:
            step = self.params.entrance_step
            learn(robot.q, robot.bore.index, self.params.entrance_initial, step if success else -step)

    # --- faults --------------------------------------------------------------------------

    def _new_fault(self, x_cm: float, theta: float, lane: int, bore: Bore) -> FaultyRobot:
        return FaultyRobot.for_params(len(self.faults), x_cm, theta, lane, bore.tunnel, self.params, bore.index)

    def _add_fault(self, f: FaultyRobot) -> None:
        self.faults.append(f)
        self.fault_by_code[f.code] = f
        self.bores[f.tunnel_index].faults.append(f)
        self.records.fault_moved(self.env.now, f)

    def _place_initial(self, spec: PlacedFault) -> None:
        bore = self.bores[spec.tunnel]
        f = self._new_fault(float(spec.x_cm), float(spec.theta_deg or 0.0), spec.lane, bore)
        why = placement_error(f, float(spec.x_cm))
        if why:  # Params checks the same (acr_des.params.placement), so this is a guard
            raise ParamError(why)
        self._add_fault(f)

    def _update_fail_times(self) -> None:
        """Scheduled failures changed (at the start, and when one strikes): each robot's earliest."""
        for r in self.robots:
            times = [float(f.at_s) for f in self.pending if not isinstance(f, RobotFailure) or f.robot == r.id]
            r.sched_fail_at = min(times) if times and not r.failed else math.inf
            r.fail_at = min(r.sched_fail_at, r.rate_fail_at) if not r.failed else math.inf

    def strike(self, robot: Robot) -> bool:
        """Turn an active robot into a faulty body where it stands, if a failure applies now.

        Its own failure at the rate comes first; else the first pending scheduled failure
        that matches it (its id, or a stretch of its tunnel it is in).
        """
        p, now = self.params, self.env.now
        x = (robot.lo + robot.len / 2) * p.cell_cm
        k = robot.bore.index
        spec: RobotFailure | StretchFailure | None = None
        if now < robot.rate_fail_at:
            spec = next(
                (
                    f
                    for f in self.pending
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
        tunnel = robot.bore.tunnel
        f = self._new_fault(x, theta, robot.lane, robot.bore)
        hi = robot.lo + robot.len
        tunnel.clear(robot.lane, robot.lo, hi, robot.id)
        if f.hi > tunnel.n_cells or not f.place():  # a mid-turn footprint must be clear
            tunnel.fill(robot.lane, robot.lo, hi, robot.id)
            return False
        robot.failed = True
        robot.state = State.FAULTY
        robot.fail_at = robot.rate_fail_at = math.inf
        self.failure_times.append(now)
        if spec is not None:
            self.pending.remove(spec)
            self._update_fail_times()
        self._add_fault(f)
        return True

    def passive_nudge(self, robot: Robot, code: int) -> None:
        """Let a default-maneuver contact nudge the body, by G's one geometric contact rule.

        Whether it moves at all is a draw whose probability depends on what the robot is
        doing, not on the policy (docs/model.md gives the reason for the two values).
        """
        fp = self.params.fault_physics
        prob = fp.nudge_going_to_dig if robot.state == State.GOING_TO_DIG else fp.nudge_going_home
        if self.rng.faults.uniform() < prob:
            f = self.fault_by_code[code]
            if f.contact(robot.lane, robot.heading, push=False):
                self.records.fault_moved(self.env.now, f)

    def push_fault(self, robot: Robot, code: int) -> None:
        """One push attempt on a faulty body: the same geometric rule, after a push_success draw."""
        f = self.fault_by_code[code]
        if self.rng.faults.uniform() < self.params.fault_physics.push_success and f.contact(
            robot.lane, robot.heading, push=True
        ):
            self.records.fault_moved(self.env.now, f)

    def push_robot(self, robot: Robot, other: Robot) -> None:
        """Make one push attempt by ``robot`` on the active robot ``other``.

        ``other`` senses a robot-robot contact, and after a push_success draw moves one cell along
        the pusher's heading if that cell is free (see :meth:`Robot.shift`).
        """
        other.hit(robot, robot.front_x_cm())
        if self.rng.faults.uniform() < self.params.fault_physics.push_success:
            other.shift(robot.heading)

    # --- records -------------------------------------------------------------------------

    def record_deposit(self, robot: Robot, pellets: int) -> None:
        """Count ``pellets`` brought home by ``robot`` for its tunnel and append a deposits row."""
        robot.bore.pellets += pellets
        self.records.deposits.append(Deposit(self.env.now, robot.id, pellets, robot.bore.index))

    def _sample_trajectory(self, dt: float) -> Generator[Any, Any, None]:
        rows = self.records.trajectory
        while True:
            now = self.env.now
            for r in self.robots:
                rows.append(TrajectoryRow(now, r.id, r.x_cm(), r.state.label, r.bore.index))
            yield self.env.timeout(dt)

    def _snapshot_maps(self, times: list[float]) -> Generator[Any, Any, None]:
        # a time at or past the end is taken by run() after the last event, not here
        for t in (t for t in times if t < self.params.duration_s):
            yield self.env.timeout(t - self.env.now)
            self._snapshot(t)

    def _snapshot(self, t: float) -> None:
        bin_cm = self.params.contact_map.bin_cm
        for r in self.robots:
            for k in sorted(r.maps):  # one map per tunnel the robot has worked in
                cmap = r.maps[k]
                c_r, c_w = cmap.dense(t)
                for b in range(cmap.n_bins):
                    x = (b + 0.5) * bin_cm
                    self.records.maps.append(MapRow(t, r.id, b, x, float(c_r[b]), float(c_w[b]), cmap.r_c(t, x), k))

    # --- running and checking ------------------------------------------------------------

    def run(self, until: float | None = None) -> None:
        """Run the replicate to ``until`` (s), by default to duration_s.

        A full run also takes the map snapshots due at duration_s and stops the robots writing timeline rows.
        """
        p = self.params
        with gc_threshold_for(len(self.robots)):
            self.env.run(until=p.duration_s if until is None else until)
        if until is None and self.policy.uses_map:
            for t in sorted(t for t in p.map_snapshots_s if t == p.duration_s):
                self._snapshot(t)
        if until is None:
            # The run is over: the robots' suspended generators run their ``finally`` blocks
            # whenever the garbage collector reaches them, and must not write rows then.
            for r in self.robots:
                r.detach_records()

    def check_invariants(self) -> None:
        """Raise AssertionError if any invariant of the model is broken (tests call this)."""
        for bore in self.bores:
            bodies = [(r.id, r.cells()) for r in self.robots if r.bore is bore]
            bodies += [(f.code, f.cells()) for f in bore.faults]
            bore.tunnel.check(bodies)
            assert 0 <= bore.diggers <= self.params.face_capacity, f"tunnel {bore.index}: {bore.diggers} diggers"
        assert sum(len(b.faults) for b in self.bores) == len(self.faults)
        deposited = sum(r.pellets for r in self.robots)
        assert deposited <= self.pellets_dug, f"deposited {deposited} > dug {self.pellets_dug}"
        for r in self.robots:
            assert 0.0 <= r.p_e <= 1.0, f"robot {r.id}: P_e = {r.p_e}"
            assert r.in_tunnel or r.lo == -r.len or r.failed, f"robot {r.id} off the lattice at lo = {r.lo}"
            assert r.lo + r.len <= r.bore.tunnel.n_cells, f"robot {r.id} past the face at lo = {r.lo}"
            assert r.side < 0 or r.turn_span is None, f"robot {r.id} turns while changing lane"
            if r.turn_span is not None:
                a, b = r.turn_span
                assert a <= r.lo and r.lo + r.len <= b, f"robot {r.id}: turning room {r.turn_span} misses its body"
        for f in self.faults:
            assert 0.0 <= f.theta_deg <= 90.0 and math.isfinite(f.x_cm)
