"""One replicate: ``run_replicate(params, seed) -> Result``. Picklable, so sweeps only map it."""

from __future__ import annotations

import math
import time
from collections import Counter
from collections.abc import Mapping
from functools import cached_property
from typing import Any

import numpy as np
import pandas as pd

from acr_des import provenance as _provenance
from acr_des.core.rng import as_seed_sequence
from acr_des.engine.model import Model, check_engine
from acr_des.engine.records import Records, RobotRow, TunnelRow, frame
from acr_des.errors import ParamError, ParamTypeError, brief
from acr_des.params import Params

SUMMARY_DOC: dict[str, str] = {
    "total_pellets": "pellet clumps deposited over the whole run",
    "pellets_at_10min": "pellet clumps deposited by t = 600 s",
    "pellets_at_30min": "pellet clumps deposited by t = 1800 s",
    "fault_x0_cm": "first faulty robot's centre when it appeared (cm; NaN if none)",
    "fault_theta0_deg": "its angle when it appeared (deg; NaN if none)",
    "fault_x_cm": "its centre at the end (cm; negative if it left the tunnel; NaN if none)",
    "fault_theta_deg": "its angle at the end (deg; NaN if none)",
    "fault_exited": "it left the tunnel (pushed, or nudged, past home)",
    "n_faults": "faulty robots that appeared (present at the start plus mid-run failures), out of the tunnel or not",
    "faults_exited": "faulty robots pushed out of the tunnel",
    "faults_pending": "scheduled failures that never struck (the robot never re-entered or had already failed, "
    "or no robot passed the stretch)",
    "first_failure_s": "time of the first mid-run failure (s; NaN if none)",
    "contacts_robot": "contacts with an active robot (both robots sense one: two rows)",
    "contacts_fault": "contacts with a faulty robot",
    "contacts_wall": "contacts with a wall",
    "acr_activations": "active pushes begun",
    "trips": "trips begun in Active mode, all robots",
    "blocked_fraction": "share of all robot-time (resting included) spent handling contacts",
    "blocked_fraction_active": "share of the time robots spent on trips (in Active mode) that went to contacts",
    "mean_p_e_final": "mean entrance probability at the end",
    "n_events": "cell moves plus waits: the timeouts the hop engine schedules (the free-run engine needs fewer; "
    "the same count under either engine, so summaries match)",
    "cell_moves": "cells travelled by all robots (hops, and the cells a squeeze past a faulty robot covers)",
    "tunnels_with_pellets": "tunnels of the site that brought home at least one pellet clump",
    "tunnels_blocked": "tunnels a faulty body holds both lanes of at the end (tunnels table, blocked_at_end)",
    "wall_s": "wall-clock time of the run (s)",
}


class Result:
    """What one replicate produced: a summary dict and tidy tables (columns in records.COLUMNS).

    The tables are built on first access: a sweep that keeps only summaries never pays for
    pandas (building the frames costs about as much as simulating a paper replicate).
    """

    def __init__(
        self,
        params: Params,
        seed: Any,
        summary: dict[str, Any],
        records: Records,
        robot_rows: list[RobotRow],
        tunnel_rows: list[TunnelRow] | None = None,
        engine: str | None = None,
    ):
        self.params = params
        self.engine = engine  # the engine that ran it (results do not depend on it)
        self.seed = seed
        self.summary = summary
        self._records = records
        self._robot_rows = robot_rows
        self._tunnel_rows = tunnel_rows or []

    @cached_property
    def provenance(self) -> dict[str, Any]:
        """Version, source revision, libraries, seed and full parameters: enough to rerun it exactly."""
        return provenance(self.params, self.seed, self.engine)

    @cached_property
    def deposits(self) -> pd.DataFrame:
        """One row per pellet deposit at home: time_s, robot, pellets, tunnel (:data:`acr_des.engine.records.DOCS`)."""
        return frame("deposits", self._records.deposits)

    @cached_property
    def contacts(self) -> pd.DataFrame:
        """One row per contact a robot sensed (a robot-robot contact gives one row per robot).

        Columns: time_s, robot, state, true_type, sensed_type, x_cm, est_x_cm, r_c, response, tunnel.
        """
        return frame("contacts", self._records.contacts)

    @cached_property
    def fault_track(self) -> pd.DataFrame:
        """A faulty body's pose when it appears and after each move.

        Columns: time_s, fault, x_cm, theta_deg, lanes, y_cm, tunnel.
        """
        return frame("fault_track", self._records.fault_track)

    @cached_property
    def robots(self) -> pd.DataFrame:
        """One row per active robot at the end of the run.

        Columns: robot, trips, successes, pellets, p_e_final, contacts, blocked_s, active_s, hops, failed.
        """
        return frame("robots", self._robot_rows)

    @cached_property
    def tunnels(self) -> pd.DataFrame:
        """One row per tunnel of the site (one row with one tunnel)."""
        return frame("tunnels", self._tunnel_rows)

    @cached_property
    def trajectory(self) -> pd.DataFrame | None:
        """Robot positions every trajectory_dt_s (time_s, robot, x_cm, state, tunnel); None without trajectory_dt_s."""
        return frame("trajectory", self._records.trajectory) if self.params.trajectory_dt_s else None

    @cached_property
    def maps(self) -> pd.DataFrame | None:
        """Each robot's map at the map_snapshots_s times, a row per bin; None without snapshots.

        Columns: time_s, robot, bin, x_cm, c_r, c_w, r_c, tunnel.
        """
        return frame("maps", self._records.maps) if self._records.maps else None

    @cached_property
    def timeline(self) -> pd.DataFrame | None:
        """Every change of a robot's (front cell, lane, heading, state); None unless Params.record_timeline."""
        return frame("timeline", self._records.timeline) if self.params.record_timeline else None

    def tables(self) -> dict[str, pd.DataFrame]:
        """Return the run's tables by name: the five always kept, and trajectory, maps, timeline if recorded."""
        out = {
            "deposits": self.deposits,
            "contacts": self.contacts,
            "fault_track": self.fault_track,
            "robots": self.robots,
            "tunnels": self.tunnels,
        }
        if self.trajectory is not None:
            out["trajectory"] = self.trajectory
        if self.maps is not None:
            out["maps"] = self.maps
        if self.timeline is not None:
            out["timeline"] = self.timeline
        return out

    def __repr__(self) -> str:
        """Show policy, seed and total pellets."""
        return f"Result(policy={self.params.policy!r}, seed={self.seed!r}, pellets={self.summary['total_pellets']})"


def _ratio(a: float, b: float) -> float:
    return a / b if b > 0 else math.nan


def seed_label(seed: int | np.random.SeedSequence) -> Any:
    """Return ``seed`` as JSON-friendly provenance: the int, or a SeedSequence's entropy and spawn key."""
    if isinstance(seed, np.random.SeedSequence):
        return {"entropy": int(seed.entropy), "spawn_key": list(seed.spawn_key)}  # type: ignore[arg-type]
    return int(seed)


def run_replicate(params: Params, seed: int | np.random.SeedSequence = 0, *, engine: str = "runs") -> Result:
    """Run one replicate. Same (params, seed) gives identical tables in any process, with either engine.

    ``engine``: ``"runs"`` (default, one event per free run) or ``"hops"`` (one event per cell,
    the reference); they give the same tables (acr_des/engine/freerun.py).

    ``params`` must be a :class:`~acr_des.params.Params` and ``seed`` an integer >= 0 or a NumPy
    ``SeedSequence``; anything else is a one-line :class:`~acr_des.errors.ParamTypeError` (or a
    ParamError for a negative seed) before any work.
    """
    if not isinstance(params, Params):
        hint = " (Params.from_dict(table) builds one from a dict)" if isinstance(params, Mapping) else ""
        raise ParamTypeError(
            f"run_replicate: params = {brief(params)} must be a Params, e.g. load_scenario('paper'){hint}, "
            f"got {type(params).__name__}"
        )
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer, np.random.SeedSequence)):
        raise ParamTypeError(
            f"run_replicate: seed = {brief(seed)} must be an integer >= 0 or a numpy SeedSequence, "
            f"got {type(seed).__name__}"
        )
    try:
        ss = as_seed_sequence(seed)
    except ValueError as e:  # a negative integer
        raise ParamError(f"run_replicate: {e}") from None
    wall0 = time.perf_counter()
    model = Model(params, ss, engine=check_engine(engine, "run_replicate: engine"))
    model.run()
    wall = time.perf_counter() - wall0
    return _result(model, seed, wall)


def _result(model: Model, seed: Any, wall_s: float) -> Result:
    """Return the Result with its summary computed in plain Python over the raw records (no pandas here)."""
    p, rec, now = model.params, model.records, model.env.now
    robot_rows = [
        RobotRow(
            r.id,
            r.trips,
            r.successes,
            r.pellets,
            r.p_e,
            r.n_contacts,
            r.blocked_s,
            r.active_time(now),
            r.hops,
            r.failed,
        )
        for r in model.robots
    ]
    tunnel_rows = [
        TunnelRow(
            b.index,
            float(b.length_cm),
            b.trips,
            b.pellets,
            b.contacts,
            len(b.faults),
            any(f.blocks_both_lanes and not f.exited for f in b.faults),
        )
        for b in model.bores
    ]
    first = model.faults[0] if model.faults else None
    f0 = next((row for row in rec.fault_track if row.fault == 0), None)
    by_type = Counter(c.true_type for c in rec.contacts)
    hops = sum(r.hops for r in model.robots)
    nan = math.nan
    summary: dict[str, Any] = {
        "total_pellets": sum(d.pellets for d in rec.deposits),
        "pellets_at_10min": sum(d.pellets for d in rec.deposits if d.time_s <= 600.0),
        "pellets_at_30min": sum(d.pellets for d in rec.deposits if d.time_s <= 1800.0),
        "fault_x0_cm": float(f0.x_cm) if f0 is not None else nan,
        "fault_theta0_deg": float(f0.theta_deg) if f0 is not None else nan,
        "fault_x_cm": float(first.x_cm) if first is not None else nan,
        "fault_theta_deg": float(first.theta_deg) if first is not None else nan,
        "fault_exited": bool(first.exited) if first is not None else False,
        "n_faults": len(model.faults),
        "faults_exited": sum(f.exited for f in model.faults),
        "faults_pending": len(model.scheduled_failures),
        "first_failure_s": min(model.failure_times) if model.failure_times else nan,
        "contacts_robot": by_type["robot"],
        "contacts_fault": by_type["fault"],
        "contacts_wall": by_type["wall"],
        "acr_activations": int(model.acr_activations),
        "trips": sum(r.trips for r in model.robots),
        "blocked_fraction": sum(r.blocked_s for r in model.robots) / (p.duration_s * p.n_robots),
        "blocked_fraction_active": _ratio(
            sum(r.blocked_s for r in model.robots), sum(r.active_time(now) for r in model.robots)
        ),
        "mean_p_e_final": sum(r.p_e for r in model.robots) / len(model.robots),
        "n_events": hops + sum(r.waits for r in model.robots),
        "cell_moves": hops,
        "tunnels_with_pellets": sum(t.pellets > 0 for t in tunnel_rows),
        "tunnels_blocked": sum(t.blocked_at_end for t in tunnel_rows),
        "wall_s": float(wall_s),
    }
    return Result(p, seed_label(seed), summary, rec, robot_rows, tunnel_rows, model.engine)


def provenance(params: Params, seed: Any, engine: str | None = None) -> dict[str, Any]:
    """Return the provenance record of one replicate (:func:`acr_des.provenance.record`, kind ``run``)."""
    return _provenance.record(
        "run",
        params=params,
        seed=seed_label(seed) if not isinstance(seed, dict) else seed,
        seed_rule="run_replicate(params, seed): numpy SeedSequence(seed), one named stream per stochastic element",
        engine=engine,
    )
