"""The physics of bodies: how a contact or a push moves a body, how a robot gets around one.

Every move of a body that a contact, a response or a failure causes, whichever policy asked
for it (a robot's own hops are not here: they are the hop loop's, ``Robot.travel``, and the free
runs', engine/freerun.py; so are its turning room, ``Robot.turn``, and the bodies placed at t = 0,
engine/failures.py):

- a faulty body is moved by ``FaultyRobot.contact`` (one geometric rule, acr_des/core/fault.py)
  after a draw on the faults stream: :func:`passive_nudge` (a default-maneuver contact; its
  probability depends on what the robot is doing) and :func:`push_fault` (one push attempt);
- an active robot pushed moves one cell along the pusher's heading if that cell is free, when
  the push law says it yields: :func:`push_robot`, :func:`shift`;
- a robot's own ways around a body after a default maneuver: :func:`get_around`, which changes
  lane (:func:`change_lane`), or with ``passing = "squeeze"`` (the rule before issue 24)
  squeezes past a body that holds both lanes (:func:`squeeze_past`); and the going-home
  escape :func:`back_off`;
- an Active Contact Response, :func:`push`: by force balance (``push_law = "force"``: the body
  moves at the speed the pusher's drive leaves it, cell by cell at exponential times; an
  active robot driving against the push, or holding its place, stalls it), or one attempt per
  ``push_s`` (``"attempts"``, the rule before issue 24);
- a failure: the robot's body becomes a faulty one where it stands, :func:`strike_body`.

The generators here run inside the robot's process (``yield from``); they use the robot's own
waits, so their time counts as the robot's.
"""

from __future__ import annotations

import math
from collections.abc import Generator
from typing import TYPE_CHECKING, Any

from acr_des.core.fault import FaultyRobot
from acr_des.core.states import State
from acr_des.core.tunnel import FREE, is_fault_code
from acr_des.engine import freerun

if TYPE_CHECKING:
    from acr_des.engine.robot import Robot
    from acr_des.engine.world import World

ProcessGen = Generator[Any, Any, Any]
# the states in which a robot drives its wheels along its heading (unless in a default maneuver)
_DRIVING = frozenset((State.GOING_TO_DIG, State.GOING_HOME, State.PUSHING))
# A body whose near edge is less than this ahead of a robot's front is still in front of it (after
# a default maneuver it gets around it; a push goes on), not a free way that it drives on into a
# new contact. A length, so the contacts per pass do not follow the cell (issue 24): a body holds a
# cell where it covers its centre, so the one-cell look reached dx / 2, and a body nudged a few cm
# counted as gone after the maneuver in 38 % of the looks at 4 cm cells but 50 % at 2 cm (one
# Baseline robot, 300 runs). 2 cm is the reach of the default 4 cm lattice (judgement; docs/model.md).
REACH_CM = 2.0


# --- contacts that act on another body ---------------------------------------------------


def passive_nudge(world: World, robot: Robot, code: int) -> None:
    """Let a default-maneuver contact nudge the body, by the one geometric contact rule.

    Whether it moves at all is a draw whose probability depends on what the robot is
    doing, not on the policy (docs/model.md gives the reason for the two values).
    """
    fp = world.params.fault_physics
    prob = fp.nudge_going_to_dig if robot.state == State.GOING_TO_DIG else fp.nudge_going_home
    if world.rng.faults.uniform() < prob:
        f = world.fault_by_code[code]
        # a nudge is a distance (fault_physics.nudge_cm), made of one contact step per cell
        for _ in range(robot.cfg.nudge_steps):
            _wake_near_body(world, robot, f)
            if not f.contact(robot.lane, robot.heading, push=False):
                break
            world.records.fault_moved(world.env.now, f)


def push_fault(world: World, robot: Robot, code: int) -> None:
    """One push attempt on a faulty body: the same geometric rule, after a push_success draw."""
    f = world.fault_by_code[code]
    if world.rng.faults.uniform() < world.params.fault_physics.push_success:
        _wake_near_body(world, robot, f)
        if f.contact(robot.lane, robot.heading, push=True):
            world.records.fault_moved(world.env.now, f)


def _wake_near_body(world: World, robot: Robot, f: FaultyRobot) -> None:
    """Wake the free runs holding cells the body could move into (engine/freerun.py).

    One contact moves the body's centre by at most a cell along the tunnel and turns it a
    little; its new cells lie within its length plus its width (in cells) of the old ones.
    """
    cfg = robot.cfg
    margin = math.ceil((f.length_cm + f.width_cm) / cfg.cell_cm) + 2
    freerun.wake_near(world, robot.bore, f.lo, f.hi, margin)


def push_robot(world: World, robot: Robot, other: Robot) -> None:
    """Make one push attempt by ``robot`` on the active robot ``other`` (``push_law = "attempts"``).

    ``other`` senses a robot-robot contact at every attempt (``push_contacts = "per_attempt"``)
    or not at all (``"episode"``: it sensed the contact that began the push, once), and after a
    push_success draw moves one cell along the pusher's heading if that cell is free (see :func:`shift`).
    """
    if not robot.cfg.push_episodes:  # per attempt: every attempt is a new contact for ``other``
        other.hit(robot, robot.front_x_cm())
    if world.rng.faults.uniform() < world.params.fault_physics.push_success:
        shift(other, robot.heading)


def yields_to_push(other: Robot, direction: int) -> float:
    """Return the share of a robot's drive that is left to move ``other`` pushed along ``direction``.

    Force balance between two equal robots (docs/model.md, "Pushes by force balance"): one
    driving against the push (on its way, or pushing back) resists with its whole drive, so
    the two stall (0); one driving the same way moves on by itself and is not pushed (0); one
    that drives nothing (digging, turning or waiting for room, in a default maneuver) holds
    its place with ``robot_hold`` of its drive, and is moved at 1 - robot_hold of the speed.
    """
    driving = not other.maneuvering and other.state in _DRIVING
    if driving:
        return 0.0
    return 1.0 - other.cfg.robot_hold


def strike_body(world: World, robot: Robot, x_cm: float, theta: float) -> FaultyRobot | None:
    """Put a faulty body at the robot's centre ``x_cm`` and angle ``theta`` in place of its body.

    Return the body (placed, not yet counted in: ``World.add_fault``), or None, the robot
    untouched, if its footprint is not free (a mid-turn footprint must be clear).
    """
    tunnel = robot.bore.tunnel
    freerun.wake_bore(world, robot.bore)  # the body may take cells a free run holds
    f = world.new_fault(x_cm, theta, robot.lane, robot.bore)
    hi = robot.lo + robot.len
    tunnel.clear(robot.lane, robot.lo, hi, robot.id)
    if f.hi > tunnel.n_cells or not f.place():
        tunnel.fill(robot.lane, robot.lo, hi, robot.id)
        return None
    return f


# --- a robot's own moves -----------------------------------------------------------------


def get_around(robot: Robot) -> ProcessGen:
    """After a default maneuver: change lane if the other lane is free beside the robot.

    What it gets around is what is in front (:func:`in_front`: a body within ``REACH_CM``, not
    just the holder of the next cell); with nothing there it drives on.

    A body that holds both lanes leaves no gap a robot fits through (each lane is one robot
    wide): with ``passing = "gaps"`` the robot does not pass it; it has nudged it (the contact),
    and waits, pushes or backs off as its controller says. With ``passing = "squeeze"`` (the
    rule before issue 24) it may squeeze past: the robot's body moves over the other's cells at
    once (all or nothing, so no one can slip in), then takes the time those cells would take
    at cruising speed. With ``passing = "compliant"`` it squeezes past by the same draw, as
    motion the body feels (:func:`squeeze_through`).
    """
    w, cfg = robot.world, robot.cfg
    code = in_front(robot)
    if code == FREE:
        return
    if is_fault_code(code):
        fault = w.fault_by_code[code]
        if fault.blocks_both_lanes:
            chance = fault.squeeze_probability(robot.lane)
            if robot.state == State.GOING_HOME and robot.env.now - robot.still_since() >= cfg.wait_limit_s:
                chance = 1.0  # bounded waits: after the bound it forces its way past (docs/model.md)
            if w.rng.faults.uniform() >= chance:
                return
            if cfg.compliant:  # the squeeze as motion that the body feels
                yield from squeeze_through(robot, fault)
            elif not cfg.squeeze:  # no gap to pass through: it shoulders the body aside
                yield from push_aside(robot, fault)
            else:
                cells = squeeze_past(robot, *fault.span(robot.lane))
                if cells:
                    robot.hops += cells
                    yield from robot.wait(cells * cfg.cell_cm / cfg.speed_cm_s)
            return
    yield from change_lane(robot)


def in_front(robot: Robot) -> int:
    """Who is in front of ``robot``: the holder of its next cell, or else a body within ``REACH_CM`` (FREE: none).

    A faulty body's distance is to its true edge in the robot's lane (``FaultyRobot.gap_ahead_cm``),
    a robot's to the cells it holds. A lattice whose half cell is at least the reach looks at the
    next cell only (the default, 4 cm: the rule as it was, bit for bit).
    """
    w, cfg, bore, lane, h = robot.world, robot.cfg, robot.bore, robot.lane, robot.heading
    nxt = robot.next_cell()
    code = freerun.look(w, bore, lane, nxt)
    if code != FREE or REACH_CM <= cfg.cell_cm / 2:
        return code
    # a faulty body's edge lies within half a cell of where its cells begin
    for i in range(1, int(REACH_CM / cfg.cell_cm + 0.5) + 1):
        code = freerun.look(w, bore, lane, nxt + i * h)
        if code == FREE:
            continue
        if is_fault_code(code):
            gap = w.fault_by_code[code].gap_ahead_cm(lane, robot.front_x_cm(), h)
        else:
            gap = i * cfg.cell_cm
        return code if gap < REACH_CM else FREE
    return FREE


def push_aside(robot: Robot, f: FaultyRobot) -> ProcessGen:
    """Shoulder a body that holds both lanes out of the robot's lane (``passing = "gaps"``).

    The compliant jostling the squeeze law stood for, as real motion of the body: the robot
    drives into the body's part in its lane, and each advance of its nose moves the body by
    the one contact rule (it translates, turns and, with friction, slides toward the far
    wall, as far as the walls allow), at the force law's rate against ``body_resistance``,
    until a cell of its lane ahead is free (it then drives on through it, hop by hop), the
    body will move no further, or T_g has passed. Whether a robot tries is the squeeze law's
    draw per maneuver (``squeeze_no_gap`` when the body leaves no gap).
    """
    w, cfg, env = robot.world, robot.cfg, robot.env
    rate = cfg.speed_cm_s / cfg.cell_cm * (1.0 - cfg.body_resistance)
    if rate <= 0.0:
        return
    deadline = env.now + cfg.give_up_s
    while in_front(robot) == f.code:
        dt = advance_s(robot, rate, cfg.body_resistance)
        if env.now + dt >= deadline:
            yield from robot.wait(deadline - env.now)
            return
        yield from robot.wait(dt)
        if in_front(robot) != f.code:
            return
        _wake_near_body(w, robot, f)
        if not f.contact(robot.lane, robot.heading):
            return  # no room to move it: the robot gives up, as after a failed nudge
        w.records.fault_moved(env.now, f)


def change_lane(robot: Robot) -> Generator[Any, Any, bool]:
    """Slide into the other lane: it must be free over the body; the slide takes lane_change_s.

    The robot holds both lanes while it slides (the exclusion invariant holds throughout).
    If another robot runs into its target-lane cells meanwhile (both sense it), the change
    fails: the robot slides back when its time is up and answers that contact.
    """
    t, other = robot.bore.tunnel, 1 - robot.lane
    lo, hi = robot.lo, robot.lo + robot.len
    freerun.wake_span(robot.world, robot.bore, other, lo, hi)
    if not t.span_free(other, lo, hi):
        return False
    t.fill(other, lo, hi, robot.id)
    robot.side, robot.side_hit = other, False
    robot.note(force=True)
    yield from robot.wait(robot.cfg.lane_change_s)
    robot.side = -1
    if robot.side_hit:
        t.clear(other, lo, hi, robot.id)
        return False
    t.clear(robot.lane, lo, hi, robot.id)
    robot.lane = other
    robot.moved_s = robot.env.now
    robot.note()
    return True


def squeeze_through(robot: Robot, f: FaultyRobot) -> ProcessGen:
    """Squeeze past a body that holds both lanes, as motion (``passing = "compliant"``): no jump.

    The compliant squeeze of the squeeze law, with both bodies feeling it. The robot drives into
    the body, which feels that as one more passive contact (:func:`passive_nudge`: the same draw
    by what the robot is doing, the same nudge of ``nudge_cm`` by the contact rule, as far as the
    walls allow). If the body is then out of the way the robot drives on; if it leaves
    the other lane free beside the robot, the robot changes lane; if it still holds both lanes,
    the robot passes it at its own speed, dx / v a cell, holding for the whole pass the span
    where it began and the one where it ends (all or nothing, so no one can slip in, as in
    ``squeeze_past``), while its position steps a cell at a time, each cell taken as it begins
    to move into it, as a hop's: its timeline has a row per cell, dx / v apart, and the
    trajectory reads it where it is (:func:`acr_des.engine.freerun.body_lo`).
    No room beyond the body: it does not pass (it has nudged the body).
    """
    w, cfg, env = robot.world, robot.cfg, robot.env
    passive_nudge(w, robot, f.code)
    if in_front(robot) != f.code:
        return  # moved out of the way: it drives on
    if not f.blocks_both_lanes:
        yield from change_lane(robot)
        return
    new_lo = _far_side(robot, *f.span(robot.lane))
    if new_lo is None:
        return
    t, lane, n = robot.bore.tunnel, robot.lane, robot.len
    t.fill(lane, new_lo, new_lo + n, robot.id)
    lo0, cells, step_s, t0 = robot.lo, abs(new_lo - robot.lo), cfg.cell_cm / cfg.speed_cm_s, env.now
    robot.passing = (lo0, t0, step_s)
    robot.lo = new_lo
    robot.hops += cells
    yield from robot.wait(cells * step_s)
    robot.passing = None
    t.clear(lane, lo0, lo0 + n, robot.id)
    robot.moved_s = env.now
    robot.note_steps(lo0, (t0 + j * step_s for j in range(cells)))  # each cell as it began to move into it


def _far_side(robot: Robot, f_lo: int, f_hi: int) -> int | None:
    """Return the ``lo`` just beyond cells f_lo..f_hi-1 of the robot's lane if that span is free, else None.

    Sleepers holding the span are woken first (engine/freerun.py).
    """
    # past a body that reaches into the home area, a robot going home is simply home
    new_lo = f_hi if robot.heading > 0 else max(f_lo - robot.len, -robot.len)
    freerun.wake_span(robot.world, robot.bore, robot.lane, new_lo, new_lo + robot.len)
    return new_lo if robot.bore.tunnel.span_free(robot.lane, new_lo, new_lo + robot.len) else None


def squeeze_past(robot: Robot, f_lo: int, f_hi: int) -> int:
    """Jump to the far side of cells f_lo..f_hi-1; the number of cells moved (0: no room)."""
    t = robot.bore.tunnel
    new_lo = _far_side(robot, f_lo, f_hi)
    if new_lo is None:
        return 0
    t.clear(robot.lane, robot.lo, robot.lo + robot.len, robot.id)
    t.fill(robot.lane, new_lo, new_lo + robot.len, robot.id)
    moved = abs(new_lo - robot.lo)
    robot.lo = new_lo
    robot.moved_s = robot.env.now
    robot.note()
    return moved


def shift(robot: Robot, direction: int) -> bool:
    """Move one cell along ``direction`` (pushed, or backing up) if the cell there is free."""
    if robot.side >= 0 or robot.turn_span is not None or not robot.in_tunnel or robot.passing is not None:
        return False
    t = robot.bore.tunnel
    row = t.occ[robot.lane]
    if direction < 0:
        new = robot.lo - 1
        if new >= 0:
            if freerun.look(robot.world, robot.bore, robot.lane, new) != FREE:
                return False
            row[new] = robot.id
        row[robot.lo + robot.len - 1] = FREE
    else:
        new = robot.lo + robot.len
        if new >= t.n_cells or freerun.look(robot.world, robot.bore, robot.lane, new) != FREE:
            return False
        row[new] = robot.id
        if robot.lo >= 0:
            row[robot.lo] = FREE
    robot.lo += direction
    robot.hops += 1
    robot.moved_s = robot.env.now
    robot.note()
    return True


def back_off(robot: Robot) -> Generator[Any, Any, bool]:
    """Back off (the going-home escape): drive back toward the face a cell at a time, up to a body length.

    A robot that has stood still for ``wait_limit_s`` on its way home (``escape_backoff``) makes
    room for what holds it to move, then tries again; it stops early where the way back is held.
    True if it moved at all (boxed in, it stays, and goes on as its controller says).
    """
    step_s = robot.cfg.cell_cm / robot.cfg.speed_cm_s
    moved = False
    for _ in range(robot.len):
        if not shift(robot, -robot.heading):
            break
        moved = True
        robot.waits += 1
        yield robot.env.timeout(step_s)
    return moved


def push(robot: Robot) -> ProcessGen:
    """Active Contact Response: push what is in front, one attempt per push_s.

    Stops when the way is clear, when the body pushed has moved away (something else is
    in front, or nothing), or after T_g without that (then the default maneuver). With
    ``push_contacts = "episode"`` a push with nothing in front (a wall contact sensed as a
    robot) costs the default maneuver, the motion that frees a robot from a wall whatever it
    decided, instead of one push_s attempt.
    """
    w, cfg, env = robot.world, robot.cfg, robot.env
    start = env.now
    resume = robot.state
    robot.set_state(State.PUSHING)
    push_s = cfg.push_s
    target = in_front(robot)
    try:
        if target == FREE and cfg.push_episodes:  # a push into nothing: the wall contact's own maneuver
            yield from robot.maneuver()
            return
        if cfg.push_force:
            yield from _push_by_force(robot, target, start, resume)
            return
        while True:
            yield from robot.wait(push_s)
            code = in_front(robot)
            if code == FREE or code != target:
                return
            if is_fault_code(code):
                push_fault(w, robot, code)
            else:
                push_robot(w, robot, w.robots[code])
            if in_front(robot) != target:
                return
            if env.now - start >= cfg.give_up_s:  # no progress: fall back to the default maneuver
                robot.set_state(resume)
                yield from robot.maneuver()
                yield from get_around(robot)
                return
    finally:
        robot.set_state(resume)


def _standstill_bound(robot: Robot, state: State) -> float:
    """When a robot going home reaches the standstill bound, T_g + wait_limit_s after its last move (inf: no bound).

    A push that began after the robot had already stood still a while would carry the stay
    past the bound: it ends at the bound (the back-off follows), and a push given up at T_g
    ends its default maneuver there (the forced pass or the back-off follows).
    """
    cfg = robot.cfg
    if state != State.GOING_HOME or not (cfg.escape_backoff and cfg.still_clock):
        return math.inf
    return robot.still_since() + cfg.give_up_s + cfg.wait_limit_s


def _push_by_force(robot: Robot, target: int, start: float, resume: State) -> ProcessGen:
    """Push by force balance: the body in front advances cell by cell while the pusher drives.

    Unloaded, the pusher would advance a cell every dx / v; against a load of a share rho of
    its drive it advances at rate (v / dx)(1 - rho) (a motor's linear force-speed law), at
    exponential times (the floor's random stalls). The faulty body's load is constant
    (``body_resistance``): the time of the next advance is drawn at once, one event. An active
    robot's load changes with what it does (:func:`yields_to_push`), so its advances are
    thinned: candidates at the unloaded rate, each accepted with the share left at that
    moment; no step, and exact for a load that changes between candidates (under ``push_timing
    = "stalls"``, :func:`advance_s`: the load as the advance begins sets its stalls, and one
    driving against the push at its end is not moved; stalled, it is looked at again after
    dx / v). Each advance moves
    the body by the one contact rule (acr_des/core/fault.py) or the robot by a cell
    (:func:`shift`); it may fail where the body has no room, and the pusher keeps pushing. The
    pusher follows at once into a cell the advance freed, so a push is one contact however
    far it goes. The push ends when something else (or nothing) is in front, or after T_g
    without that (then the default maneuver, as under the attempts rule).
    """
    w, cfg, env = robot.world, robot.cfg, robot.env
    bore = robot.bore
    unloaded = cfg.speed_cm_s / cfg.cell_cm  # advances per second with nothing to push
    body = is_fault_code(target)
    other = None if body else w.robots[target]
    rate = unloaded * (1.0 - cfg.body_resistance) if body else unloaded
    give_up = start + cfg.give_up_s
    while True:
        # going home, the push may not outlast the standstill bound (one still ahead: a boxed-in
        # robot whose back-off failed pushes for T_g, so it cannot loop in zero time)
        bound = _standstill_bound(robot, resume)
        deadline = bound if start < bound < give_up else give_up
        dt = _next_advance_s(robot, other, rate)
        if env.now + dt >= deadline:  # no advance before T_g: give up, the default maneuver
            yield from robot.wait(deadline - env.now)
            if in_front(robot) != target:
                return
            if deadline < give_up:
                return  # at the standstill bound: the back-off is next (Robot.travel), no maneuver first
            robot.set_state(resume)
            yield from robot.maneuver(end_by=bound)
            yield from get_around(robot)
            return
        yield from robot.wait(dt)
        # in contact (the usual case) the look suffices: no generator for the follow on this path
        if in_front(robot) != target and not (yield from _follow(robot, target, deadline)):
            return  # it moved away by itself, or something else is in front
        if other is None:
            f = w.fault_by_code[target]
            _wake_near_body(w, robot, f)
            if f.contact(robot.lane, robot.heading, push=True):
                w.records.fault_moved(env.now, f)
        elif _yields_now(robot, other):
            shift(other, robot.heading)
        if freerun.look(w, bore, robot.lane, robot.next_cell()) == FREE:
            # the two advance together: the pusher takes the cell the push freed, in the same
            # motion (the advance's time was the pair's), and pushes on: one contact per push,
            # not one per cell (so no count of contacts, map entries or decisions follows dx)
            if not shift(robot, robot.heading):
                return
        if in_front(robot) != target and not (yield from _follow(robot, target, deadline)):
            return


def _next_advance_s(robot: Robot, other: Robot | None, rate: float) -> float:
    """Time to the next advance of a push on the faulty body (``other`` None) or on the robot ``other``.

    A robot's candidates come at the unloaded rate ``rate``; under ``push_timing = "stalls"`` its
    load as the advance begins sets the stalls, and one with no share left to move (driving
    against the push) is looked at again after dx / v.
    """
    cfg = robot.cfg
    if other is None:
        return advance_s(robot, rate, cfg.body_resistance)
    if not cfg.push_stalls:
        return advance_s(robot, rate, 0.0)
    share = yields_to_push(other, robot.heading)
    return advance_s(robot, rate * share, 1.0 - share) if share > 0.0 else 1.0 / rate


def _yields_now(robot: Robot, other: Robot) -> bool:
    """Return whether the robot ``other`` gives way to this advance: a draw on its share, or (stalls) any share left."""
    share = yields_to_push(other, robot.heading)
    if robot.cfg.push_stalls:  # its stalls were drawn with its load as the advance began
        return share > 0.0
    return robot.world.rng.faults.uniform() < share


def advance_s(robot: Robot, rate: float, load: float) -> float:
    """Time until a pusher next advances a cell against ``load`` (a share of its drive); ``rate`` = (v / dx)(1 - load).

    The mean is 1 / rate either way (the motor's linear force-speed law). ``push_timing =
    "poisson"``: exponential times, so a run of short ones outruns the pusher's own speed (a
    trajectory jump), and the spread of the time over a distance grows with the cell.
    ``"stalls"``: the pusher drives the cell at its own speed, dx / v, and stalls strike while it
    drives at rate lam = load / ((1 - load) tau), each lasting Exp(tau) (tau = ``push_stall_s``):
    a compound Poisson process, so the time to cover a distance has the same law however it is
    cut into cells, and no advance is faster than the drive. Unloaded: dx / v, no draw.
    """
    cfg = robot.cfg
    if rate <= 0.0:
        return math.inf
    faults = robot.world.rng.faults
    if not cfg.push_stalls:
        return faults.exponential(1.0 / rate)
    step_s = cfg.cell_cm / cfg.speed_cm_s
    if load <= 0.0:
        return step_s
    tau = cfg.push_stall_s
    between = tau * (1.0 - load) / load  # mean driving time between two stalls, 1 / lam
    out, at = step_s, faults.exponential(between)
    while at < step_s:  # memoryless: each cell's stalls start afresh
        out += faults.exponential(tau)
        at += faults.exponential(between)
    return out


def _follow(robot: Robot, target: int, deadline: float) -> Generator[Any, Any, bool]:
    """Drive on after a pushed body that has moved out of reach; True if it is in front again.

    Called when the look found something other than the body in front (the caller's fast path).

    A push is a drive against what is in front: when an advance (or the body's own motion)
    leaves a gap, the pusher's wheels still turn, so it closes the gap at its own speed, a
    cell per dx / v like any move, for up to ``push_follow_cm`` and not past the push's
    deadline. Without it a push would end at the first look that finds the body beyond
    ``REACH_CM``, and how often that happens depends on the cell (a body moved a few cm is in
    reach on a coarse lattice and out of it on a fine one). It stops where something else,
    or a wall of the lattice, is in front.
    """
    step_s = robot.cfg.cell_cm / robot.cfg.speed_cm_s
    env = robot.env
    for _ in range(robot.cfg.follow_steps):
        code = in_front(robot)
        if code != FREE or env.now + step_s > deadline:
            return code == target
        if not shift(robot, robot.heading):
            return False
        yield from robot.wait(step_s)
    return in_front(robot) == target
