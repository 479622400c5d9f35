"""The physics of bodies: how a contact or a push moves a body, how a robot gets around one.

Every move of a body that a contact, a response or a failure causes, whichever policy asked
for it (a robot's own hops are not here: they are the hop loop's, ``Robot.travel``, and the free
runs', engine/freerun.py; so are its turning room, ``Robot.turn``, and the bodies placed at t = 0,
engine/failures.py):

- a faulty body is moved by ``FaultyRobot.contact`` (one geometric rule, acr_des/core/fault.py)
  after a draw on the faults stream: :func:`passive_nudge` (a default-maneuver contact; its
  probability depends on what the robot is doing) and :func:`push_fault` (one push attempt);
- an active robot pushed senses the contact and moves one cell along the pusher's heading if
  that cell is free: :func:`push_robot`, :func:`shift`;
- a robot's own ways around a body after a default maneuver: :func:`get_around`, which changes
  lane (:func:`change_lane`) or squeezes past a body that holds both lanes (:func:`squeeze_past`);
- an Active Contact Response, one attempt per ``push_s``: :func:`push`;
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
        _wake_near_body(world, robot, f)
        if f.contact(robot.lane, robot.heading, push=False):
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
    """Make one push attempt by ``robot`` on the active robot ``other``.

    ``other`` senses a robot-robot contact at every attempt (``push_contacts = "per_attempt"``)
    or not at all (``"episode"``: it sensed the contact that began the push, once), and after a
    push_success draw moves one cell along the pusher's heading if that cell is free (see :func:`shift`).
    """
    if not robot.cfg.push_episodes:  # per attempt: every attempt is a new contact for ``other``
        other.hit(robot, robot.front_x_cm())
    if world.rng.faults.uniform() < world.params.fault_physics.push_success:
        shift(other, robot.heading)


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
    """After a default maneuver: change lane, or squeeze past a two-lane faulty body.

    Squeezing past moves the body over the other's cells at once (all or nothing, so no
    one can slip in), then takes the time those cells would take at cruising speed.
    """
    w, cfg = robot.world, robot.cfg
    code = freerun.look(w, robot.bore, robot.lane, robot.next_cell())
    if code == FREE:
        return
    if is_fault_code(code):
        fault = w.fault_by_code[code]
        if fault.blocks_both_lanes:
            chance = fault.squeeze_probability(robot.lane)
            if robot.state == State.GOING_HOME and robot.env.now - robot.since >= cfg.wait_limit_s:
                chance = 1.0  # bounded waits: after the bound it forces its way past (docs/model.md)
            if w.rng.faults.uniform() < chance:
                cells = squeeze_past(robot, *fault.span(robot.lane))
                if cells:
                    robot.hops += cells
                    yield from robot.wait(cells * cfg.cell_cm / cfg.speed_cm_s)
            return
    yield from change_lane(robot)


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
    robot.note()
    return True


def squeeze_past(robot: Robot, f_lo: int, f_hi: int) -> int:
    """Jump to the far side of cells f_lo..f_hi-1; the number of cells moved (0: no room)."""
    t = robot.bore.tunnel
    # past a body that reaches into the home area, a robot going home is simply home
    new_lo = f_hi if robot.heading > 0 else max(f_lo - robot.len, -robot.len)
    freerun.wake_span(robot.world, robot.bore, robot.lane, new_lo, new_lo + robot.len)
    if not t.span_free(robot.lane, new_lo, new_lo + robot.len):
        return 0
    t.clear(robot.lane, robot.lo, robot.lo + robot.len, robot.id)
    t.fill(robot.lane, new_lo, new_lo + robot.len, robot.id)
    moved = abs(new_lo - robot.lo)
    robot.lo = new_lo
    robot.note()
    return moved


def shift(robot: Robot, direction: int) -> bool:
    """Move one cell along ``direction`` (pushed, or backing up) if the cell there is free."""
    if robot.side >= 0 or robot.turn_span is not None or not robot.in_tunnel:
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
    robot.note()
    return True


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
    push_s, bore = cfg.push_s, robot.bore
    target = freerun.look(w, bore, robot.lane, robot.next_cell())
    try:
        if target == FREE and cfg.push_episodes:  # a push into nothing: the wall contact's own maneuver
            yield from robot.wait(robot.maneuver_s())
            return
        while True:
            yield from robot.wait(push_s)
            code = freerun.look(w, bore, robot.lane, robot.next_cell())
            if code == FREE or code != target:
                return
            if is_fault_code(code):
                push_fault(w, robot, code)
            else:
                push_robot(w, robot, w.robots[code])
            if freerun.look(w, bore, robot.lane, robot.next_cell()) != target:
                return
            if env.now - start >= cfg.give_up_s:  # no progress: fall back to the default maneuver
                robot.set_state(resume)
                yield from robot.wait(robot.maneuver_s())
                yield from get_around(robot)
                return
    finally:
        robot.set_state(resume)
