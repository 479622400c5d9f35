"""Record types of one replicate and the tidy tables built from them.

Each table's row is a NamedTuple whose fields are its columns; the column docs live beside
the fields in :data:`DOCS`, and :data:`COLUMNS` is derived from both, so a column cannot move
or be renamed without the docs (and the tests holding the tables to them) noticing. Rows are
appended during the run (a NamedTuple costs about what a tuple costs) and turned into typed
DataFrames once at the end.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import pandas as pd

if TYPE_CHECKING:
    from acr_des.core.fault import FaultyRobot


class Deposit(NamedTuple):
    """A row of the deposits table: pellets a robot brought home (columns in :data:`DOCS`)."""

    time_s: float
    robot: int
    pellets: int
    tunnel: int


class Contact(NamedTuple):
    """A row of the contacts table: one contact as one robot sensed it (columns in :data:`DOCS`)."""

    time_s: float
    robot: int
    state: str
    true_type: str
    sensed_type: str
    x_cm: float
    est_x_cm: float
    r_c: float
    response: str
    tunnel: int


class FaultTrack(NamedTuple):
    """A row of the fault_track table: a faulty body's pose after a change (columns in :data:`DOCS`)."""

    time_s: float
    fault: int
    x_cm: float
    theta_deg: float
    lanes: int
    y_cm: float
    tunnel: int


class RobotRow(NamedTuple):
    """A row of the robots table: one active robot's totals at the end (columns in :data:`DOCS`)."""

    robot: int
    trips: int
    successes: int
    pellets: int
    p_e_final: float
    contacts: int
    blocked_s: float
    active_s: float
    hops: int
    failed: bool
    joined_s: float


class TrajectoryRow(NamedTuple):
    """A row of the trajectory table: one robot at one sample time (columns in :data:`DOCS`)."""

    time_s: float
    robot: int
    x_cm: float
    state: str
    tunnel: int


class MapRow(NamedTuple):
    """A row of the maps table: one bin of one robot's map at a snapshot time (columns in :data:`DOCS`)."""

    time_s: float
    robot: int
    bin: int
    x_cm: float
    c_r: float
    c_w: float
    r_c: float
    tunnel: int


class TimelineRow(NamedTuple):
    """A row of the timeline table: a robot's position, lane, heading or state changed (columns in :data:`DOCS`)."""

    time_s: float
    robot: int
    x_cm: float
    lane: int
    heading: int
    state: str
    tunnel: int


class TunnelRow(NamedTuple):
    """A row of the tunnels table: one tunnel's totals at the end (columns in :data:`DOCS`)."""

    tunnel: int
    length_cm: float
    trips: int
    pellets: int
    contacts: int
    faults: int
    blocked_at_end: bool


ROW_TYPES: dict[str, type[tuple]] = {  # type: ignore[type-arg]
    "deposits": Deposit,
    "contacts": Contact,
    "fault_track": FaultTrack,
    "robots": RobotRow,
    "trajectory": TrajectoryRow,
    "maps": MapRow,
    "timeline": TimelineRow,
    "tunnels": TunnelRow,
}

DOCS: dict[str, dict[str, str]] = {
    "deposits": {
        "time_s": "simulated time of the deposit (s)",
        "robot": "index of the active robot",
        "pellets": "pellet clumps deposited",
        "tunnel": "tunnel of the trip that brought them (0 with one tunnel)",
    },
    "contacts": {
        "time_s": "simulated time of the contact (s)",
        "robot": "index of the robot that sensed it (a robot-robot contact gives one row per robot)",
        "state": "its state when it sensed it: going_to_dig, digging, going_home, turning or pushing",
        "true_type": "what it really touched: robot, fault (a faulty robot) or wall",
        "sensed_type": "what its sensors said: robot or wall",
        "x_cm": "true position of the contact point (cm)",
        "est_x_cm": "the position the robot estimated and mapped (cm)",
        "r_c": "R_c at the contact after the map update (NaN without a map)",
        "response": "passive (default maneuver), reversal (gave up) or acr (active push); a robot hit "
        "while busy carries it out at its next decision point",
        "tunnel": "tunnel of the site it happened in (0 with one tunnel)",
    },
    "fault_track": {
        "time_s": "simulated time of the change (s)",
        "fault": "index of the faulty robot",
        "x_cm": "its centre (cm); negative once it has left the tunnel",
        "theta_deg": "its angle to the tunnel axis (deg, 0 = parallel)",
        "lanes": "lanes it blocks (1 or 2; 0 once out of the tunnel)",
        "y_cm": "its lateral centre across the tunnel (cm, 0 = wall of lane 0)",
        "tunnel": "tunnel of the site it lies in (0 with one tunnel)",
    },
    "robots": {
        "robot": "index of the active robot",
        "trips": "trips begun in Active mode",
        "successes": "trips that brought pellets home",
        "pellets": "pellet clumps deposited",
        "p_e_final": "entrance probability at the end",
        "contacts": "contacts it sensed (as the mover or as the body hit)",
        "blocked_s": "time spent handling contacts: maneuvers, pushes, lane changes, waits for room (s)",
        "active_s": "time spent on trips, from entering to coming home or breaking down (s)",
        "hops": "cells travelled (hops, cells backed up or pushed back, and the cells a squeeze covers)",
        "failed": "it became a faulty robot during the run",
        "joined_s": "when it joined the site (s): 0 for the n_robots there from t = 0, else its arrivals.at_s; "
        "a rate per robot divides by duration_s - joined_s, the time it was there",
    },
    "trajectory": {
        "time_s": "sample time (s)",
        "robot": "index of the active robot",
        "x_cm": "centre of its body (cm; 0 at home)",
        "state": "its state",
        "tunnel": "tunnel of its current trip (of its last one while at home; 0 before the first)",
    },
    "maps": {
        "time_s": "snapshot time (s)",
        "robot": "index of the robot whose map it is",
        "bin": "map bin along the tunnel",
        "x_cm": "bin centre (cm)",
        "c_r": "robot-robot row M(c_r, l)",
        "c_w": "robot-wall row M(c_w, l)",
        "r_c": "R_c a contact there would get",
        "tunnel": "tunnel the map is of (a robot keeps one per tunnel it has worked in)",
    },
    "timeline": {
        "time_s": "simulated time of the change (s)",
        "robot": "index of the active robot",
        "x_cm": "centre of its body (cm; 0 while at home)",
        "lane": "its lane, 0 or 1 (a lane change writes a row at its start and one at its end)",
        "heading": "+1 toward the face, -1 toward home",
        "state": "its state label",
        "tunnel": "tunnel of its current trip (of its last one while at home; 0 before the first)",
    },
    "tunnels": {
        "tunnel": "index of the tunnel in the site (0 .. tunnels - 1)",
        "length_cm": "its length (cm)",
        "trips": "trips begun into it",
        "pellets": "pellet clumps brought home from it",
        "contacts": "contacts sensed in it (a robot-robot contact counts once per robot that sensed it)",
        "faults": "faulty robots in it: present at the start, scheduled or at the failure rate (out of it or not)",
        "blocked_at_end": "a faulty body holds both of its lanes at the end of the run",
    },
}


def _columns() -> dict[str, dict[str, str]]:
    out = {}
    for name, row in ROW_TYPES.items():
        docs = DOCS[name]
        fields = row._fields  # type: ignore[attr-defined]
        if set(fields) != set(docs):
            raise RuntimeError(f"records: table {name} has fields {fields} but docs for {sorted(docs)}")
        out[name] = {f: docs[f] for f in fields}
    return out


COLUMNS: dict[str, dict[str, str]] = _columns()
FLOAT_COLUMNS: tuple[str, ...] = ("time_s", "x_cm", "est_x_cm", "r_c", "theta_deg", "y_cm", "blocked_s", "active_s")
FLOAT_COLUMNS += ("p_e_final", "c_r", "c_w", "length_cm", "joined_s")


class Records:
    """Append-only row lists filled during the run."""

    def __init__(self) -> None:
        self.deposits: list[Deposit] = []
        self.contacts: list[Contact] = []
        self.fault_track: list[FaultTrack] = []
        self.trajectory: list[TrajectoryRow] = []
        self.maps: list[MapRow] = []
        self.timeline: list[TimelineRow] = []

    def fault_moved(self, t: float, f: FaultyRobot) -> None:
        """Append a fault_track row for ``f`` at time ``t`` (s): its pose, lanes held (0 once it has left), tunnel."""
        lanes = 0 if f.exited else len(f.lanes)
        self.fault_track.append(FaultTrack(t, f.index, f.x_cm, f.theta_deg, lanes, float(f.y_cm), f.tunnel_index))


def frame(name: str, rows: list) -> pd.DataFrame:  # type: ignore[type-arg]
    """Return ``rows`` as a DataFrame with the documented columns of table ``name``, in order (floats as float)."""
    cols = list(COLUMNS[name])
    df = pd.DataFrame.from_records(rows, columns=cols)
    for c in FLOAT_COLUMNS:
        if c in df.columns:
            df[c] = df[c].astype(float)
    return df
