"""Free runs: a robot on a free stretch spends one SimPy event on a whole run of cells.

The hop engine (``engine = "hops"``, the reference) spends a timeout on every cell. Here a
robot that has just made a hop plans ahead from its own drawn hop times: it keeps going while
the cell in front is free now, its wall-contact hazard stays positive, no clock check (give-up
deadline, a failure) falls due, it does not arrive and its batch of hop times lasts. It then
sleeps until the first hop where one of those could change (one event), holding in the
lattice every cell it will pass through: its **reservation**.

Nothing else can act on it unseen, because every move of another body reads the lattice first
(a hop's look at the cell in front, a lane change's look at the other lane, a turn's room, a
push, a squeeze, a fault placed or moved). A look that meets a sleeping robot's code **wakes**
it: the robot is put where the hop engine has it at that moment (the hops that began by now
made, the rest of the reservation freed) and will resume at the end of the hop it is in, by
moving its pending callback to a new event at that time (not a SimPy interrupt, which costs
about ten timeouts). From there it goes on hop by hop, exactly as the hop engine would, and
may plan again. So a free run changes when events happen, never what happens: same draws from
the same streams at the same simulated times, same tables (tests/test_engines.py).

Hop times are continuous (hop_jitter > 0), so no two robots' hops fall at the same instant
and the order of simultaneous events (SimPy's insertion order) never decides anything a free
run could change. With hop_jitter = 0 (or below ``MIN_FREE_RUN_JITTER``, engine/model.py,
where hop times could still coincide) they would, so robots then move hop by hop.

A caller that steps ``model.env`` itself and reads positions between steps must call
:func:`wake_all` first (``Model.run`` and ``Model.check_invariants`` do), or read them with
:func:`body_lo` and :func:`x_cm`, which do not wake anyone (the trajectory sampler does).
"""

from __future__ import annotations

import math
from array import array
from bisect import bisect_left, bisect_right
from heapq import heappush
from itertools import islice
from typing import TYPE_CHECKING, Any

from simpy.events import NORMAL, URGENT, Event

from acr_des.core.tunnel import FREE, LANES, body_centre_cm

if TYPE_CHECKING:
    import simpy

    from acr_des.core.site import Bore
    from acr_des.engine.robot import Robot
    from acr_des.engine.world import World

HOP_BATCH = 256  # hop times drawn at once per robot (robot.py draws them)


class WakeUp(Event):
    """An event that fires at an absolute time ``at`` (a Timeout would add ``at - now`` to now and round)."""

    def __init__(self, env: simpy.Environment, at: float) -> None:
        # as Timeout.__init__ does, without its float arithmetic; SimPy's queue holds
        # (time, priority, event id, event)
        self.env = env
        self.callbacks: list[Any] = []
        self._value = None
        self._ok = True
        heappush(env._queue, (at, NORMAL, next(env._eid), self))  # type: ignore[attr-defined]


def stop_at(env: simpy.Environment, at: float) -> Event:
    """Return an event at the absolute time ``at``, before any other event then, for ``env.run(until=...)``.

    As SimPy's own stop for a time (urgent priority, so no other event at ``at`` runs), but at
    ``at`` exactly.
    """
    ev = Event(env)
    ev._ok, ev._value = True, None
    heappush(env._queue, (at, URGENT, next(env._eid), ev))  # type: ignore[attr-defined]
    return ev


class FreeRun:
    """A planned run: hop 0 made at ``times[0] - dt``; hops 1..k-1 reserved; the robot wakes at ``times[k-1]``.

    ``times[j - 1]`` is when hop j begins (hop j - 1 ends), computed by the same sums the hop
    engine's timeouts make. ``lo1`` is the body's ``lo`` after hop 0, ``ua..ub`` the cells held
    (body and reservation), ``r`` the hop after whose end the robot resumes (k, or fewer if woken).
    """

    __slots__ = ("event", "hazard0", "hazard_last", "heading", "ih0", "k", "lo1", "proc", "r", "times", "ua", "ub")
    event: Event
    hazard0: float
    hazard_last: float
    heading: int
    ih0: int
    k: int
    lo1: int
    proc: Any
    r: int
    times: array[float]
    ua: int
    ub: int

    def __init__(self) -> None:
        self.r = 0


def plan(
    robot: Robot,
    lo: int,
    nxt: int,
    h: int,
    hazard: float,
    hops: object,
    ih: int,
    limit: float,
    deadline: float,
    fail_at: float,
) -> FreeRun | None:
    """Plan a free run from the hop the robot has just begun (into ``nxt``, its body now at ``lo``).

    Mirrors the hop loop of ``Robot.travel`` without yielding: return the run (its wake-up
    scheduled, its cells reserved), or None if the run would be this one hop.
    """
    cfg = robot.cfg
    env = robot.env
    bore = robot.bore
    row = bore.tunnel.occ[robot.lane]
    n, length = bore.tunnel.n_cells, robot.len
    face_cell = bore.face_cell
    rate, rate_face = cfg.wall_contact_rate, cfg.wall_contact_rate_face
    robots = robot.world.robots
    clock = limit != math.inf
    now = t = env.now
    times = array("d")  # 8 bytes a hop, not a float object's 32: thousands of robots sleep at once
    append = times.append
    haz = before = hazard
    # Hop j ends (hop j + 1 begins) at times[j]; every check that ends the run at hop j
    # ends it at the same moment, so their order here is free. The run ends by hop jmax at
    # the latest: the face or home is reached, or the batch of hop times runs out.
    c = nxt  # the cell of the hop under way
    if h > 0:
        last = ih + min(n - nxt, HOP_BATCH - ih) - 1
        for i in range(ih, last + 1):
            t = t + hops[i]  # type: ignore[index]
            append(t)
            before = haz
            haz -= rate_face if c >= face_cell else rate
            if haz <= 0.0 or i == last:
                break
            c += 1
            if clock and t >= limit and (t > deadline or (t >= fail_at and c >= length)):
                break
            if row[c] != FREE and not _left(robots, row, c, now):
                break
    else:
        last = ih + min(lo + length + 1, HOP_BATCH - ih) - 1
        for i in range(ih, last + 1):
            t = t + hops[i]  # type: ignore[index]
            append(t)
            before = haz
            if c >= 0:
                haz -= rate_face if c >= face_cell else rate
            if haz <= 0.0 or i == last:
                break
            c -= 1
            if clock and t >= limit and (t > deadline or (t >= fail_at and c >= -1)):
                break
            if c >= 0 and row[c] != FREE and not _left(robots, row, c, now):
                break
    k = len(times)
    if k < 2:
        return None
    run = FreeRun()
    run.times, run.k, run.lo1, run.heading, run.ih0 = times, k, lo, h, ih
    run.hazard0, run.hazard_last = hazard, before
    me = robot.id
    if h > 0:  # reserve x_1 .. x_{k-1}
        a, b = lo + length, lo + length + k - 1
        run.ua, run.ub = lo, b
    else:
        a, b = max(lo - k + 1, 0), max(lo, 0)
        run.ua, run.ub = lo - k + 1, lo + length
    if b > a:
        row[a:b] = [me] * (b - a)
    run.proc = env.active_process
    run.event = WakeUp(env, times[-1])
    robot.free_run = run
    robot.world.sleeping[bore.index].add(me)
    return run


def _begun(run: FreeRun, now: float) -> int:
    """How many of the run's reserved hops (1..k-1) have begun by ``now``."""
    return bisect_right(run.times, now, 0, run.k - 1)


def _left(robots: list[Robot], row: list[int], c: int, now: float) -> bool:
    """Whether cell ``c``, held now, is one a sleeper has left (then it is freed)."""
    code = row[c]
    if code < 0 or robots[code].free_run is None:
        return False
    sync(robots[code], now)
    return row[c] == FREE


def _settle(robot: Robot, run: FreeRun, r: int) -> None:
    """Put the robot where it is once hop r - 1 has begun: its body there, the rest of its cells freed."""
    h, length = run.heading, robot.len
    lo_r = run.lo1 + h * (r - 1)
    bore = robot.bore
    row = bore.tunnel.occ[robot.lane]
    n = bore.tunnel.n_cells
    for a, b in ((run.ua, lo_r), (lo_r + length, run.ub)):
        a, b = max(a, 0), min(b, n)
        if b > a:
            row[a:b] = [FREE] * (b - a)
    robot.lo = lo_r
    robot.hops += r - 1
    if r > 1:  # the rows of hops 1 .. r - 1, at the times they began
        robot.note_steps(run.lo1, islice(run.times, r - 1))
    run.r = r
    robot.free_run = None
    robot.world.sleeping[bore.index].discard(robot.id)


def sync(robot: Robot, now: float) -> None:
    """Free the cells a sleeping robot has left behind by ``now`` (its run goes on undisturbed).

    A look that meets only such a cell needs no wake-up: in the hop engine the cell is free.
    """
    run = robot.free_run
    if run is None:
        return
    lo_m = run.lo1 + run.heading * _begun(run, now)
    row = robot.bore.tunnel.occ[robot.lane]
    if run.heading > 0:
        a, b = max(run.ua, 0), max(lo_m, 0)
        run.ua = max(run.ua, lo_m)
    else:
        a, b = max(lo_m + robot.len, 0), max(run.ub, 0)
        run.ub = min(run.ub, lo_m + robot.len)
    if b > a:
        row[a:b] = [FREE] * (b - a)


def body_lo(robot: Robot, now: float) -> int:
    """Where a robot's body is (its ``lo``) at ``now``, asleep or not."""
    run = robot.free_run
    if run is None:
        if robot.passing is not None:  # squeezing past a body (physics.squeeze_through)
            lo0, t0, step_s = robot.passing  # a cell is taken as it begins to move into it, as a hop's
            return lo0 + robot.heading * min(int((now - t0) / step_s) + 1, abs(robot.lo - lo0))
        return robot.lo
    return run.lo1 + run.heading * _begun(run, now)


def x_cm(robot: Robot, now: float) -> float:
    """Where a robot's centre is at ``now``, asleep or not, as :meth:`Robot.x_cm` reads once it is woken.

    A reader that only looks (the trajectory sampler) need not wake a sleeper: a wake-up ends its
    run and leaves the run's event in SimPy's queue until its time, so a sampler that woke every
    robot each ``trajectory_dt_s`` would cut every run to that length and fill the queue.
    """
    return body_centre_cm(body_lo(robot, now), robot.len, robot.cfg.cell_cm)


def settle_look(world: World, code: int, row: list[int], cell: int) -> int:
    """Return who holds ``cell`` of ``row`` as the hop engine has it, after a look there met ``code``, a sleeper.

    A cell it has left is freed; a cell of its body or of the run still ahead of it wakes it
    (whoever looks may act on it or take the cell).
    """
    robot = world.robots[code]
    now = world.env.now
    sync(robot, now)
    if row[cell] == code:
        wake(robot, now)
    return row[cell]


def wake(robot: Robot, now: float, strict: bool = False) -> None:
    """Make a sleeping robot real at ``now``; it resumes at the end of the hop it is in.

    The hops that began at or before ``now`` are made (before it, if ``strict``: the end of a run,
    where SimPy processes no event at the stop time).
    """
    run = robot.free_run
    if run is None:
        return
    r = 1 + (bisect_left(run.times, now, 0, run.k - 1) if strict else _begun(run, now))
    _settle(robot, run, r)
    if r < run.k:  # resume earlier: move the process's callback to an event at the end of hop r - 1
        proc = run.proc
        run.event.callbacks.remove(proc._resume)
        ev = WakeUp(robot.env, run.times[r - 1])
        ev.callbacks.append(proc._resume)
        proc._target = ev
        run.event = ev


def resume(robot: Robot, run: FreeRun) -> tuple[int, int, float, int]:
    """At the wake-up: return the hop loop's (lo, ih, hazard, nxt) right after hop r - 1 ended.

    ``hazard`` is before that hop's decrement, which the hop loop makes next, as after a timeout.
    """
    if robot.free_run is run:  # not woken: the whole run was made
        _settle(robot, run, run.k)
    r, h = run.r, run.heading
    nxt = run.lo1 + (r - 2 + robot.len if h > 0 else -(r - 1))
    if r == run.k:
        hazard = run.hazard_last
    else:  # woken early: the same decrements as the hop loop's, in the same order
        cfg, face_cell = robot.cfg, robot.bore.face_cell
        hazard = run.hazard0
        for j in range(r - 1):
            c = run.lo1 + (j - 1 + robot.len if h > 0 else -j)
            if c >= 0:
                hazard -= cfg.wall_contact_rate_face if c >= face_cell else cfg.wall_contact_rate
    # the hop loop's own lo: a push may have shifted the body since it was woken; the hop loop
    # compares it with robot.lo and goes on from the body, as after a hop's timeout
    return run.lo1 + h * (r - 1), run.ih0 + r, hazard, nxt


# --- looks at the lattice: a look that meets a sleeping robot wakes it first --------------


def look(world: World, bore: Bore, lane: int, cell: int) -> int:
    """Return who holds (lane, cell), as the hop engine has it now."""
    code = bore.tunnel.occupant(lane, cell)
    if code >= 0 and world.robots[code].free_run is not None:
        code = settle_look(world, code, bore.tunnel.occ[lane], cell)
    return code


def wake_span(world: World, bore: Bore, lane: int, lo: int, hi: int) -> None:
    """Wake every sleeping robot holding one of the cells lo..hi-1 of ``lane``."""
    if not world.sleeping[bore.index]:
        return
    robots, now = world.robots, world.env.now
    row = bore.tunnel.occ[lane]
    a, b = max(lo, 0), max(hi, 0)
    for code in set(row[a:b]):
        if code >= 0 and robots[code].free_run is not None:
            sync(robots[code], now)
            if code in row[a:b]:
                wake(robots[code], now)


def wake_bore(world: World, bore: Bore) -> None:
    """Wake every sleeping robot in ``bore`` (before a faulty body moves or appears there)."""
    ids = world.sleeping[bore.index]
    if ids:
        now = world.env.now
        for i in sorted(ids):
            wake(world.robots[i], now)


def wake_near(world: World, bore: Bore, lo: int, hi: int, margin: int) -> None:
    """Wake the sleepers in ``bore`` holding a cell of lo - margin .. hi + margin - 1 in either lane."""
    if world.sleeping[bore.index]:
        for lane in range(LANES):
            wake_span(world, bore, lane, lo - margin, hi + margin)


def wake_all(world: World, strict: bool = False) -> None:
    """Wake every sleeping robot (before positions are read from outside, and at the end of a run)."""
    now = world.env.now
    for ids in world.sleeping:
        for i in sorted(ids):
            wake(world.robots[i], now, strict)
