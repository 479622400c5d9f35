"""What the trial view shows at one instant: pure geometry from a Result's tables, no drawing.

``scene(tables, t)`` turns the event tables of one replicate into a :class:`Scene` at time
``t``: every active robot's body (corners in cm, its nose, its state), every faulty body at
its true angle, the contacts of the last moments, the pellet count. The drawing in
:mod:`acr_des.view.figure` only paints these shapes, so the tests can check positions here in cm
and on the rendered image in pixels.

Coordinates: x along the tunnel (0 = home end, L = face), y across it (0 = wall of lane 0,
W = the other wall). Lane k's centre is at y = (k + 1/2) W / 2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

TIMELINE_COLUMNS = ("time_s", "robot", "x_cm", "lane", "heading", "state")
HOME_STATES = frozenset({"at_home", "resting"})
# states that move toward home; used by the fallback only (the timeline records heading)
_HOMEWARD = frozenset({"going_home", "pushing"})


@dataclass(frozen=True)
class Geometry:
    """Sizes of the drawing, all in cm."""

    length_cm: float
    width_cm: float
    robot_length_cm: float
    robot_width_cm: float
    face_zone_cm: float

    @property
    def home_cm(self) -> float:
        """Depth of the home area drawn before x = 0: the entrance queue (two bodies) and the home column."""
        return 3.25 * self.robot_length_cm

    @property
    def home_x_cm(self) -> float:
        """Centre x of the column where robots at home are drawn: behind the entrance queue, so no box overlaps."""
        return -2.625 * self.robot_length_cm

    def lane_y(self, lane: float) -> float:
        """Return the y (cm) of the middle of ``lane``; a fractional lane is a robot mid-change."""
        return (lane + 0.5) * self.width_cm / 2.0

    @classmethod
    def of(cls, params: Any) -> Geometry:
        """Return the drawing's sizes from a replicate's Params."""
        return cls(
            float(params.tunnel_length_cm),
            float(params.tunnel_width_cm),
            float(params.robot_length_cm),
            float(params.robot_width_cm),
            float(params.face_zone_cm),
        )


@dataclass(frozen=True)
class RobotShape:
    """One robot as drawn at one time: its pose, state and polygons (cm)."""

    robot: int
    state: str
    x_cm: float  # centre of the body
    y_cm: float
    heading: int
    at_home: bool
    body: np.ndarray  # 4 x 2 corners (cm)
    nose: np.ndarray  # 3 x 2 triangle at the front (cm)


@dataclass(frozen=True)
class FaultShape:
    """One faulty body as drawn at one time: its pose and outline (cm)."""

    fault: int
    x_cm: float
    y_cm: float
    theta_deg: float
    exited: bool
    body: np.ndarray  # 4 x 2 corners (cm)


@dataclass(frozen=True)
class ContactMark:
    """One recent contact as drawn: where, by whom, what was sensed and done, and how faded."""

    time_s: float
    robot: int
    x_cm: float
    y_cm: float
    sensed_type: str
    true_type: str
    response: str
    age: float  # 0 = just now, 1 = about to fade out


@dataclass
class Scene:
    """Everything drawn at ``time_s``: robots, faulty bodies, recent contacts and pellets so far."""

    time_s: float
    robots: list[RobotShape] = field(default_factory=list)
    faults: list[FaultShape] = field(default_factory=list)
    contacts: list[ContactMark] = field(default_factory=list)
    pellets: int = 0


def rectangle(cx: float, cy: float, length: float, width: float, theta_deg: float = 0.0) -> np.ndarray:
    """Corners (4 x 2, counter-clockwise) of a length x width body centred at (cx, cy), turned by theta."""
    t = math.radians(theta_deg)
    u = np.array([math.cos(t), math.sin(t)])  # along the body
    v = np.array([-math.sin(t), math.cos(t)])  # across it
    hl, hw = length / 2.0, width / 2.0
    c = np.array([cx, cy])
    return np.array([c - hl * u - hw * v, c + hl * u - hw * v, c + hl * u + hw * v, c - hl * u + hw * v])


def nose(cx: float, cy: float, length: float, width: float, heading: int) -> np.ndarray:
    """Return a triangle (3 x 2) in the front third of a body, pointing where it heads (+1: face, -1: home)."""
    tip = cx + heading * length / 2.0
    base = tip - heading * length / 3.0
    return np.array([[base, cy - width / 3.0], [tip, cy], [base, cy + width / 3.0]])


def default_robot(result: Any) -> int:
    """Return the robot that touched a faulty body most (its map has the most to show), else robot 0."""
    c = result.contacts
    touched = c[c.true_type == "fault"]
    return int(touched.robot.value_counts().idxmax()) if len(touched) else 0


# --- the tables the view reads ---------------------------------------------------------------


def timeline_from_trajectory(trajectory: pd.DataFrame) -> pd.DataFrame:
    """FALLBACK for results without ``timeline``: sampled positions as timeline rows.

    The trajectory is sampled at a fixed dt and has no lane: every robot is put in lane 0
    and its heading is guessed from its state. Only for runs made before the engine
    recorded ``Result.timeline``.
    """
    t = trajectory.sort_values(["time_s", "robot"], kind="stable")
    heading = np.where(t.state.isin(list(_HOMEWARD)), -1, 1)
    out = pd.DataFrame(
        {
            "time_s": t.time_s.to_numpy(float),
            "robot": t.robot.to_numpy(int),
            "x_cm": t.x_cm.to_numpy(float),
            "lane": 0,
            "heading": heading,
            "state": t.state.to_numpy(object),
        }
    )
    return out.reset_index(drop=True)


def with_breakdowns(timeline: pd.DataFrame, result: Any) -> pd.DataFrame:
    """``timeline`` with a ``faulty`` row where each robot that broke down became a faulty body.

    The engine writes no timeline row at a breakdown: the robot's last row (mid-trip) would
    keep it drawn beside the body it became. A failed robot (``robots.failed``) is matched to
    the first faulty body that appears (its fault_track begins after t = 0) at or after its
    last row, in its tunnel and within a body length of it.
    """
    robots, ft = getattr(result, "robots", None), getattr(result, "fault_track", None)
    if not (isinstance(robots, pd.DataFrame) and "failed" in robots.columns and isinstance(ft, pd.DataFrame)):
        return timeline
    failed = robots.robot[robots.failed.astype(bool)].astype(int).tolist()
    born = ft.sort_values("time_s", kind="stable").groupby("fault").head(1)
    born = born[born.time_s > 0]
    if not failed or not len(born) or not len(timeline):
        return timeline
    last = timeline.groupby("robot").tail(1).set_index("robot")
    length = float(result.params.robot_length_cm)
    used: set[int] = set()
    rows = []
    for rid in sorted((r for r in failed if r in last.index), key=lambda r: float(last.time_s[r])):
        row = last.loc[rid]
        near = born[(born.time_s >= row.time_s - 1e-9) & ((born.x_cm - row.x_cm).abs() <= length)]
        near = near[~near.fault.isin(used)]
        if "tunnel" in near.columns and "tunnel" in row.index:
            near = near[near.tunnel == row.tunnel]
        if len(near):
            body = near.iloc[0]
            used.add(int(body.fault))
            rows.append({**row.to_dict(), "robot": rid, "time_s": float(body.time_s), "state": "faulty"})
    if not rows:
        return timeline
    return pd.concat([timeline, pd.DataFrame(rows)[list(timeline.columns)]], ignore_index=True)


def timeline_of(result: Any) -> tuple[pd.DataFrame, bool]:
    """(timeline, is_fallback): the recorded timeline, else the trajectory converted."""
    tl = getattr(result, "timeline", None)
    if isinstance(tl, pd.DataFrame):
        missing = [c for c in TIMELINE_COLUMNS if c not in tl.columns]
        if missing:
            raise ValueError(f"timeline: missing column(s) {', '.join(missing)}")
        return with_breakdowns(tl, result).sort_values(["time_s", "robot"], kind="stable").reset_index(drop=True), False
    traj = getattr(result, "trajectory", None)
    if isinstance(traj, pd.DataFrame):
        return timeline_from_trajectory(traj), True
    raise ValueError(
        "the view needs Result.timeline (Params.record_timeline = true) or, as a fallback, "
        "Result.trajectory (trajectory_dt_s)"
    )


class Tables:
    """A replicate's tables indexed for fast lookups by time (one frame costs O(robots log rows))."""

    def __init__(self, result: Any) -> None:
        self.geometry = Geometry.of(result.params)
        self.timeline, self.fallback = timeline_of(result)
        self.duration_s = float(result.params.duration_s)
        self._robots: dict[int, tuple[np.ndarray, pd.DataFrame]] = {}
        for rid, g in self.timeline.groupby("robot", sort=True):
            g = g.reset_index(drop=True)
            self._robots[int(rid)] = (g.time_s.to_numpy(float), g)
        self.fault_track = result.fault_track.sort_values(["time_s"], kind="stable").reset_index(drop=True)
        self.contacts = result.contacts.sort_values("time_s", kind="stable").reset_index(drop=True)
        dep = result.deposits.sort_values("time_s", kind="stable")
        self._dep_t = dep.time_s.to_numpy(float)
        self._dep_cum = np.cumsum(dep.pellets.to_numpy(int))

    @property
    def robot_ids(self) -> list[int]:
        """The robots the timeline knows, in ascending order."""
        return sorted(self._robots)

    def robot_at(self, rid: int, t: float) -> tuple[float, float, int, str] | None:
        """(x_cm, lane, heading, state) of robot ``rid`` at t; the lane interpolated mid-change."""
        times, g = self._robots[rid]
        i = int(np.searchsorted(times, t, side="right")) - 1
        if i < 0:
            return None
        row = g.iloc[i]
        lane = float(row.lane)
        if i + 1 < len(g):
            nxt = g.iloc[i + 1]
            if int(nxt.lane) != int(row.lane) and nxt.time_s > row.time_s:
                frac = (t - row.time_s) / (nxt.time_s - row.time_s)
                lane = float(row.lane) + (float(nxt.lane) - float(row.lane)) * frac
        return float(row.x_cm), lane, int(row.heading), str(row.state)

    def pellets_at(self, t: float) -> int:
        """Return the pellets deposited at home by time ``t`` (s), inclusive."""
        i = int(np.searchsorted(self._dep_t, t, side="right"))
        return int(self._dep_cum[i - 1]) if i > 0 else 0

    def fault_rows_at(self, t: float) -> list[pd.Series]:
        """Return each faulty body's last fault_track row at or before ``t`` (s), by fault index."""
        ft = self.fault_track[self.fault_track.time_s <= t]
        return [g.iloc[-1] for _, g in ft.groupby("fault", sort=True)]


def scene(tables: Tables, t: float, *, flash_s: float = 2.0) -> Scene:
    """Everything visible at time ``t``. Contacts stay for ``flash_s`` seconds, fading."""
    geo = tables.geometry
    sc = Scene(time_s=t, pellets=tables.pellets_at(t))
    at_home: list[tuple[int, str, int]] = []
    inside: list[tuple[int, float, float, int, str]] = []
    for rid in tables.robot_ids:
        now = tables.robot_at(rid, t)
        if now is None:
            continue
        x, lane, heading, state = now
        if state == "faulty":  # drawn from fault_track at its true pose
            continue
        if state in HOME_STATES:
            at_home.append((rid, state, heading))
        else:
            inside.append((rid, *now))
    for rid, x, lane, heading, state in entrance_queue(geo, inside):
        y = geo.lane_y(lane)
        sc.robots.append(
            RobotShape(
                rid,
                state,
                x,
                y,
                heading,
                False,
                rectangle(x, y, geo.robot_length_cm, geo.robot_width_cm),
                nose(x, y, geo.robot_length_cm, geo.robot_width_cm, heading),
            )
        )
    sc.robots += home_shapes(geo, at_home)
    for row in tables.fault_rows_at(t):
        exited = int(row.lanes) == 0 or float(row.x_cm) < 0.0
        y = float(row.y_cm) if "y_cm" in row.index and not pd.isna(row.y_cm) else _fault_y(geo, int(row.lanes))
        x = float(row.x_cm)
        sc.faults.append(
            FaultShape(
                int(row.fault),
                x,
                y,
                float(row.theta_deg),
                exited,
                rectangle(x, y, geo.robot_length_cm, geo.robot_width_cm, float(row.theta_deg)),
            )
        )
    c = tables.contacts
    recent = c[(c.time_s <= t) & (c.time_s > t - flash_s)]
    for r in recent.itertuples(index=False):
        where = tables.robot_at(int(r.robot), float(r.time_s)) if int(r.robot) in tables.robot_ids else None
        y = geo.lane_y(where[1]) if where is not None else geo.lane_y(0)
        sc.contacts.append(
            ContactMark(
                float(r.time_s),
                int(r.robot),
                float(r.x_cm),
                y,
                str(r.sensed_type),
                str(r.true_type),
                str(r.response),
                (t - float(r.time_s)) / flash_s,
            )
        )
    return sc


def entrance_queue(
    geo: Geometry, robots: list[tuple[int, float, float, int, str]]
) -> list[tuple[int, float, float, int, str]]:
    """(robot, x, lane, heading, state) with the x of robots waiting at the entrance (x <= 0) set where they are drawn.

    The timeline writes x = 0 until a body is in; a waiting robot is drawn with its front at
    the mouth, or a body length behind the rearmost robot of its lane near the mouth, so
    that no two boxes overlap (the order of the robot ids, as the timeline gives no more).
    """
    rear: dict[int, float] = {}  # lane -> the x of the rearmost body drawn in it
    for _, x, lane, _, _ in robots:
        if x > 0.0:
            rear[round(lane)] = min(rear.get(round(lane), math.inf), x)
    out = []
    for rid, x, lane, heading, state in robots:
        if x <= 0.0:  # outside the tunnel a lane change is drawn as a jump at its middle: no box across two queues
            k = round(lane)
            x = min(-geo.robot_length_cm / 2.0, rear.get(k, math.inf) - geo.robot_length_cm)
            rear[k], lane = x, float(k)
        out.append((rid, x, lane, heading, state))
    return out


def _fault_y(geo: Geometry, lanes: int) -> float:
    # before fault_track had y_cm: a two-lane body lies across the middle, a one-lane one in lane 0
    return geo.width_cm / 2.0 if lanes == 2 else geo.lane_y(0)


def home_shapes(geo: Geometry, robots: list[tuple[int, str, int]]) -> list[RobotShape]:
    """Robots at home, side by side across the home area (it has room for everyone)."""
    out: list[RobotShape] = []
    n = len(robots)
    if n == 0:
        return out
    slot = geo.width_cm / n
    length = geo.robot_length_cm
    width = min(geo.robot_width_cm, 0.9 * slot)
    cx = geo.home_x_cm
    for k, (rid, state, heading) in enumerate(robots):
        cy = (k + 0.5) * slot
        body = rectangle(cx, cy, length, width)
        out.append(RobotShape(rid, state, 0.0, cy, heading, True, body, nose(cx, cy, length, width, 1)))
    return out


def frame_times(duration_s: float, fps: float, speed: float, *, max_frames: int = 2000) -> np.ndarray:
    """Return the simulated times (s) of the frames: ``speed`` simulated seconds per second of playback."""
    if not fps > 0:
        raise ValueError(f"fps = {fps!r} must be > 0 frames per second")
    if not speed > 0:
        raise ValueError(f"speed = {speed!r} must be > 0 simulated seconds per second of playback")
    dt = speed / fps
    if not math.isfinite(dt):  # fps = 1e-308: one frame at 0 times an infinite step is nan
        raise ValueError(f"fps = {fps:g} at speed = {speed:g}: the time between frames is infinite (raise fps)")
    steps = duration_s / dt + 1e-9  # a float: infinite for fps = 1e308, so compared before int()
    if not steps < max_frames:  # floor(steps) + 1 > max_frames
        count = (
            f"{math.floor(steps) + 1}" if steps < 1e15 else f"about {steps:.3g}" if steps < math.inf else "over 1e308"
        )
        raise ValueError(
            f"fps = {fps:g} at speed = {speed:g} makes {count} frames of a {duration_s:g} s run: "
            f"allowed at most {max_frames} (raise speed or lower fps)"
        )
    n = int(math.floor(steps)) + 1
    return np.arange(n) * dt
