"""Record types of one replicate and the tidy tables built from them.

Rows are appended as plain tuples during the run (cheap) and turned into typed DataFrames
once at the end. Every column is documented in COLUMNS; the tests hold the tables to it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import pandas as pd

if TYPE_CHECKING:
    from acr_des.fault import FaultyRobot

COLUMNS: dict[str, dict[str, str]] = {
    "deposits": {
        "time_s": "simulated time of the deposit (s)",
        "robot": "index of the active robot",
        "pellets": "pellet clumps deposited",
    },
    "contacts": {
        "time_s": "simulated time of the contact (s)",
        "robot": "index of the robot that sensed it",
        "state": "its state: going_to_dig or going_home (only a moving robot senses a contact)",
        "true_type": "what it really touched: robot, fault (a faulty robot) or wall",
        "sensed_type": "what its sensors said: robot or wall",
        "x_cm": "true position of the robot's front (cm)",
        "est_x_cm": "the position the robot estimated and mapped (cm)",
        "r_c": "R_c at the contact after the map update (NaN without a map)",
        "response": "passive (default maneuver), reversal (gave up) or acr (active push)",
    },
    "fault_track": {
        "time_s": "simulated time of the change (s)",
        "fault": "index of the faulty robot",
        "x_cm": "its centre (cm); negative once it has left the tunnel",
        "theta_deg": "its angle to the tunnel axis (deg, 0 = parallel)",
        "lanes": "lanes it blocks (1 or 2; 0 once out of the tunnel)",
    },
    "robots": {
        "robot": "index of the active robot",
        "trips": "trips begun in Active mode",
        "successes": "trips that brought pellets home",
        "pellets": "pellet clumps deposited",
        "p_e_final": "entrance probability at the end",
        "contacts": "contacts it sensed",
        "blocked_s": "time spent handling contacts (s)",
        "active_s": "time spent on trips, from entering to coming home or breaking down (s)",
        "hops": "cells travelled (hops, and the cells a squeeze covers)",
        "failed": "it became a faulty robot during the run",
    },
    "trajectory": {
        "time_s": "sample time (s)",
        "robot": "index of the active robot",
        "x_cm": "centre of its body (cm; 0 at home)",
        "state": "its state",
    },
    "maps": {
        "time_s": "snapshot time (s)",
        "robot": "index of the robot whose map it is",
        "bin": "map bin along the tunnel",
        "x_cm": "bin centre (cm)",
        "c_r": "robot-robot row M(c_r, l)",
        "c_w": "robot-wall row M(c_w, l)",
        "r_c": "R_c a contact there would get",
    },
}


class Records:
    """Append-only row lists filled during the run."""

    def __init__(self) -> None:
        self.deposits: list[tuple] = []
        self.contacts: list[tuple] = []
        self.fault_track: list[tuple] = []
        self.trajectory: list[tuple] = []
        self.maps: list[tuple] = []

    def fault_moved(self, t: float, f: FaultyRobot) -> None:
        self.fault_track.append((t, f.index, f.x_cm, f.theta_deg, 0 if f.exited else len(f.lanes)))


def frame(name: str, rows: list[tuple]) -> pd.DataFrame:
    """A typed DataFrame with the documented columns of table ``name``."""
    cols = list(COLUMNS[name])
    df = pd.DataFrame.from_records(rows, columns=cols)
    for c in ("time_s", "x_cm", "est_x_cm", "r_c", "theta_deg", "blocked_s", "active_s", "p_e_final", "c_r", "c_w"):
        if c in df.columns:
            df[c] = df[c].astype(float)
    return df
