"""One replicate: ``run_replicate(params, seed) -> Result``. Picklable, so sweeps only map it."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from acr_des import __version__
from acr_des.model import Model
from acr_des.params import Params
from acr_des.records import frame
from acr_des.rng import as_seed_sequence

SUMMARY_DOC: dict[str, str] = {
    "total_pellets": "pellet clumps deposited over the whole run",
    "pellets_at_10min": "pellet clumps deposited by t = 600 s",
    "pellets_at_30min": "pellet clumps deposited by t = 1800 s",
    "fault_x0_cm": "first faulty robot's centre when it appeared (cm; NaN if none)",
    "fault_theta0_deg": "its angle when it appeared (deg; NaN if none)",
    "fault_x_cm": "its centre at the end (cm; negative if it left the tunnel; NaN if none)",
    "fault_theta_deg": "its angle at the end (deg; NaN if none)",
    "fault_exited": "it was pushed out of the tunnel",
    "n_faults": "faulty robots at the end (present at the start plus mid-run failures)",
    "contacts_robot": "contacts with an active robot",
    "contacts_fault": "contacts with a faulty robot",
    "contacts_wall": "contacts with a wall",
    "acr_activations": "active pushes begun",
    "trips": "trips begun in Active mode, all robots",
    "blocked_fraction": "share of robot-time spent handling contacts",
    "mean_p_e_final": "mean entrance probability at the end",
    "n_events": "SimPy timeouts the robots scheduled (hops plus waits)",
    "cell_moves": "cells travelled by all robots",
    "wall_s": "wall-clock time of the run (s)",
}


@dataclass
class Result:
    """What one replicate produced: a summary dict and tidy tables (columns in records.COLUMNS)."""

    params: Params
    seed: Any
    summary: dict[str, Any]
    deposits: pd.DataFrame
    contacts: pd.DataFrame
    fault_track: pd.DataFrame
    robots: pd.DataFrame
    trajectory: pd.DataFrame | None = None
    maps: pd.DataFrame | None = None
    provenance: dict[str, Any] = field(default_factory=dict)

    def tables(self) -> dict[str, pd.DataFrame]:
        out = {"deposits": self.deposits, "contacts": self.contacts, "fault_track": self.fault_track, "robots": self.robots}
        if self.trajectory is not None:
            out["trajectory"] = self.trajectory
        if self.maps is not None:
            out["maps"] = self.maps
        return out

    def pellets_by(self, t_s: float) -> int:
        return int(self.deposits.loc[self.deposits.time_s <= t_s, "pellets"].sum())


def seed_label(seed: int | np.random.SeedSequence) -> Any:
    if isinstance(seed, np.random.SeedSequence):
        return {"entropy": int(seed.entropy), "spawn_key": list(seed.spawn_key)}  # type: ignore[arg-type]
    return int(seed)


def run_replicate(params: Params, seed: int | np.random.SeedSequence = 0) -> Result:
    """Run one replicate. Same (params, seed) gives identical tables in any process."""
    ss = as_seed_sequence(seed)
    wall0 = time.perf_counter()
    model = Model(params, ss)
    model.run()
    wall = time.perf_counter() - wall0
    return _result(model, seed, wall)


def _result(model: Model, seed: Any, wall_s: float) -> Result:
    p, rec = model.params, model.records
    deposits = frame("deposits", rec.deposits)
    contacts = frame("contacts", rec.contacts)
    track = frame("fault_track", rec.fault_track)
    robots = frame(
        "robots",
        [
            (r.id, r.trips, r.successes, r.pellets, r.p_e, r.n_contacts, r.blocked_s, r.hops, r.failed)
            for r in model.robots
        ],
    )
    first = model.faults[0] if model.faults else None
    f0 = track[track.fault == 0].iloc[0] if first is not None else None
    true_type = contacts.true_type
    hops = sum(r.hops for r in model.robots)
    summary: dict[str, Any] = {
        "total_pellets": int(deposits.pellets.sum()),
        "pellets_at_10min": int(deposits.loc[deposits.time_s <= 600.0, "pellets"].sum()),
        "pellets_at_30min": int(deposits.loc[deposits.time_s <= 1800.0, "pellets"].sum()),
        "fault_x0_cm": float(f0.x_cm) if f0 is not None else math.nan,
        "fault_theta0_deg": float(f0.theta_deg) if f0 is not None else math.nan,
        "fault_x_cm": float(first.x_cm) if first is not None else math.nan,
        "fault_theta_deg": float(first.theta_deg) if first is not None else math.nan,
        "fault_exited": bool(first.exited) if first is not None else False,
        "n_faults": len(model.faults),
        "contacts_robot": int((true_type == "robot").sum()),
        "contacts_fault": int((true_type == "fault").sum()),
        "contacts_wall": int((true_type == "wall").sum()),
        "acr_activations": int(model.acr_activations),
        "trips": int(robots.trips.sum()),
        "blocked_fraction": float(robots.blocked_s.sum() / (p.duration_s * p.n_robots)),
        "mean_p_e_final": float(robots.p_e_final.mean()),
        "n_events": int(hops + sum(r.waits for r in model.robots)),
        "cell_moves": int(hops),
        "wall_s": float(wall_s),
    }
    return Result(
        params=p,
        seed=seed_label(seed),
        summary=summary,
        deposits=deposits,
        contacts=contacts,
        fault_track=track,
        robots=robots,
        trajectory=frame("trajectory", rec.trajectory) if p.trajectory_dt_s else None,
        maps=frame("maps", rec.maps) if rec.maps else None,
        provenance=provenance(p, seed),
    )


def provenance(params: Params, seed: Any) -> dict[str, Any]:
    """Version, seed and full parameters: enough to rerun the result exactly."""
    import platform

    import simpy

    return {
        "package": "acr_des",
        "version": __version__,
        "seed": seed_label(seed) if not isinstance(seed, dict) else seed,
        "params": params.to_dict(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "simpy": simpy.__version__,
        "pandas": pd.__version__,
    }
