"""Wires one replicate: SimPy environment, random streams, policy, world, robots, failures, recorders.

``Model(params, seed)`` builds the replicate and schedules nothing: the world (tunnels,
robots, the bodies present at t = 0) is in place, no process exists and no event is pending,
so a test can drive robots by hand on ``model.env``. :meth:`Model.start` schedules the robots'
processes and the recorders; :meth:`Model.run` starts the model if that has not happened and
runs it. The model owns the environment and the random streams; robots borrow them through
the world (engine/world.py). Physics (engine/physics.py) and failures (engine/failures.py)
act on the world; nothing calls back into the model.

A site of several tunnels (``Params.tunnels``, acr_des/core/site.py) is a list of Bores,
each its own lattice; a robot works in one per trip (``robot.bore``). Nothing here scans all
robots or all tunnels per event.
"""

from __future__ import annotations

import math
from operator import attrgetter

import numpy as np
import simpy

from acr_des.core.fault import FaultyRobot
from acr_des.core.rng import Streams
from acr_des.core.site import Bore
from acr_des.core.tunnel import Tunnel
from acr_des.engine import freerun, recorders
from acr_des.engine.gc_tuning import gc_threshold_for
from acr_des.engine.records import Records
from acr_des.engine.robot import Robot
from acr_des.engine.world import World
from acr_des.engines import ENGINES as ENGINES  # re-exported: tests and benches name it here
from acr_des.engines import check_engine
from acr_des.params import Params, RobotFailure, StretchFailure
from acr_des.policies import Policy, make_policy

MIN_FREE_RUN_JITTER = 1e-6  # below it robots hop one cell per event whatever the engine


class Model:
    """One replicate, ready to :meth:`start` and :meth:`run`. Deterministic given (params, seed).

    ``engine`` chooses how robots move, not what happens: ``"runs"`` (the default) spends one
    event on a whole free run of cells, ``"hops"`` one event per cell (the reference); both give
    the same tables bit for bit (tests/test_engines.py), so the engine is not a parameter of the
    model and is not in its hash.
    """

    def __init__(self, params: Params, seed: int | np.random.SeedSequence, engine: str = "runs") -> None:
        p = params
        self.params = p
        self.engine = check_engine(engine)
        self.env = simpy.Environment()
        self.rng = Streams(seed)
        self.policy: Policy = make_policy(p)
        self.records = Records()
        self.world = w = World(p, self.env, self.rng, self.policy, self.records)
        # free runs need continuous hop times: with no jitter (or one too small to tell hop times
        # apart) robots' hops coincide, and SimPy's order of simultaneous events would then
        # depend on when each was scheduled, which a free run changes
        w.free_runs = self.engine == "runs" and p.hop_jitter >= MIN_FREE_RUN_JITTER
        # every robot, those that join later too (Params.arrivals), is made now: its first draws
        # come after those of the robots there from t = 0, so those draw what they drew before
        w.robots.extend(Robot(i, w, t) for i, t in enumerate(p.joined_s))
        self.failures = w.failures
        self.failures.place_initial()
        self.started = False

    def start(self) -> None:
        """Schedule every robot's process and the recorders (once); the timeline's rows at t = 0."""
        if self.started:
            raise RuntimeError("the model has been started already")
        self.started = True
        p, w, env = self.params, self.world, self.env
        for r in w.robots:
            if r.joined_s == 0.0:
                r.note()  # the timeline's row at t = 0 (nothing when it is off)
                env.process(r.run())
        if p.trajectory_dt_s:
            env.process(recorders.sample_trajectory(w, p.trajectory_dt_s))
        if p.map_snapshots_s and self.policy.uses_map:
            env.process(recorders.snapshot_maps(w, sorted(p.map_snapshots_s)))
        for r in w.robots:  # robots that join later: a process each, idle until its time
            if r.joined_s > 0.0:
                env.process(r.arrive())

    # --- what the world holds, as the results and tests read it ------------------------

    @property
    def robots(self) -> list[Robot]:
        """The active robots (and those that failed), by id."""
        return self.world.robots

    @property
    def bores(self) -> list[Bore]:
        """The site's tunnels."""
        return self.world.bores

    @property
    def tunnel(self) -> Tunnel:
        """The lattice of the first tunnel (the only one with one tunnel; tests read it)."""
        return self.world.bores[0].tunnel

    @property
    def faults(self) -> list[FaultyRobot]:
        """Every faulty body, placed at t = 0 or struck during the run, by index."""
        return self.world.faults

    @property
    def fault_by_code(self) -> dict[int, FaultyRobot]:
        """Faulty bodies by their lattice code."""
        return self.world.fault_by_code

    @property
    def pellets_dug(self) -> int:
        """Pellets grabbed at the faces so far."""
        return self.world.pellets_dug

    @property
    def acr_activations(self) -> int:
        """Active Contact Responses carried out so far."""
        return self.world.acr_activations

    @property
    def failure_times(self) -> list[float]:
        """When active robots broke down."""
        return self.failures.times

    @property
    def scheduled_failures(self) -> list[RobotFailure | StretchFailure]:
        """Scheduled failures that have not struck (yet)."""
        return self.failures.scheduled

    # --- running and checking ------------------------------------------------------------

    def run(self, until: float | None = None) -> None:
        """Run the replicate to ``until`` (s), by default to duration_s, starting it first if needed.

        A full run also takes the map snapshots due at duration_s and stops the robots writing timeline rows.
        """
        p = self.params
        if not self.started:
            self.start()
        end = float(p.duration_s if until is None else until)
        if end <= self.env.now:  # as SimPy's own run(until=...)
            raise ValueError(f"until ({end}) must be greater than the current simulation time")
        with gc_threshold_for(len(self.robots)):
            # the stop at the absolute time ``end``: SimPy's own ``until`` adds ``end - now`` to
            # now, which after a stop can land one ulp off the run's end
            self.env.run(until=freerun.stop_at(self.env, end))
        # robots asleep in a free run are put where they are now (no event at the stop time is
        # processed, hence strict), and the timeline rows of their runs, and of squeezes past a
        # body (physics.squeeze_through), into time order (a stable sort: O(n) where in order)
        freerun.wake_all(self.world, strict=True)
        if self.records.timeline:
            self.records.timeline.sort(key=attrgetter("time_s"))
        if until is None and self.policy.uses_map:
            for t in sorted(t for t in p.map_snapshots_s if t == p.duration_s):
                recorders.snapshot(self.world, t)
        if until is None:
            # The run is over: the robots' suspended generators run their ``finally`` blocks
            # whenever the garbage collector reaches them, and must not write rows then.
            for r in self.robots:
                r.detach_records()

    def check_invariants(self) -> None:
        """Raise AssertionError if any invariant of the model is broken (tests call this)."""
        freerun.wake_all(self.world)  # a sleeping robot's reservation is not its body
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
