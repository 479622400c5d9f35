"""Recorders: the processes and writes that sample a replicate without changing it.

Robots write their own contact and timeline rows as they go (engine/robot.py); what is
sampled from outside (robot positions every ``trajectory_dt_s``, every map at the
``map_snapshots_s`` times) and the deposits home are written here. No recorder draws a random
number or touches the lattice, so switching them on or off changes no other table.
"""

from __future__ import annotations

from collections.abc import Generator, Iterable
from typing import TYPE_CHECKING, Any

from acr_des.engine import freerun
from acr_des.engine.records import Deposit, MapRow, TrajectoryRow

if TYPE_CHECKING:
    from acr_des.engine.robot import Robot
    from acr_des.engine.world import World


def record_deposit(world: World, robot: Robot, pellets: int) -> None:
    """Count ``pellets`` brought home by ``robot`` for its tunnel and append a deposits row."""
    robot.bore.pellets += pellets
    world.records.deposits.append(Deposit(world.env.now, robot.id, pellets, robot.bore.index))


def sample_trajectory(world: World, dt: float) -> Generator[Any, Any, None]:
    """Process: a trajectory row per robot in the site every ``dt`` seconds from t = 0."""
    rows, env = world.records.trajectory, world.env
    x_now = freerun.x_cm
    while True:
        now = env.now
        for r in world.robots:
            if r.joined_s > now:  # not in the site yet (Params.arrivals)
                continue
            # read where it is now, in a free run or squeezing past a body too, without waking it
            x = x_now(r, now)
            rows.append(TrajectoryRow(now, r.id, x, r.state.label, r.bore.index))
        yield env.timeout(dt)


def snapshot_maps(world: World, times: list[float]) -> Generator[Any, Any, None]:
    """Process: copy every map at each of ``times`` (sorted) before the end of the run."""
    # a time at or past the end is taken by Model.run() after the last event, not here
    for t in (t for t in times if t < world.params.duration_s):
        yield world.env.timeout(t - world.env.now)
        snapshot(world, t)


def snapshot(world: World, t: float) -> None:
    """Append a maps row per bin of every map of every robot at time ``t``."""
    bin_cm = world.params.contact_map.bin_cm
    for r in world.robots:
        if r.joined_s > t:  # not in the site yet: no map to show
            continue
        for k in sorted(r.maps):  # one map per tunnel the robot has worked in
            cmap = r.maps[k]
            c_r, c_w = cmap.dense(t)
            for b in range(cmap.n_bins):
                x = (b + 0.5) * bin_cm
                world.records.maps.append(MapRow(t, r.id, b, x, float(c_r[b]), float(c_w[b]), cmap.r_c(t, x), k))


def longest_stays(rows: Iterable[tuple[float, int, str]], end_s: float) -> dict[str, float]:
    """Longest continuous stay (s) in each state over every robot, from timeline (time_s, robot, state) rows.

    The rows must be in time order. A robot's stay in a state lasts from the row that entered
    it to the robot's next row in another state, or to ``end_s`` (the end of the run); its
    position may change meanwhile (a robot waiting for turning room backs up in ``turning``).
    """
    since: dict[int, tuple[str, float]] = {}
    best: dict[str, float] = {}
    for t, robot, state in rows:
        cur = since.get(robot)
        if cur is None or cur[0] != state:
            if cur is not None:
                best[cur[0]] = max(best.get(cur[0], 0.0), t - cur[1])
            since[robot] = (state, t)
    for state, t0 in since.values():
        best[state] = max(best.get(state, 0.0), end_s - t0)
    return best
