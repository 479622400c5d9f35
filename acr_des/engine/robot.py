"""The robot controller: the paper's two-layer FSM as one SimPy generator process.

A robot's body is the run of cells lo..lo+len-1 in one lane; cells below 0 are home. It
advances one cell per hop: one SimPy timeout per hop with engine "hops", one event for a whole
free run of hops with engine "runs" (engine/freerun.py). A hop into a held lane-cell is a contact with
whoever holds it; wall contacts arrive as a hazard accumulated per cell travelled.

States and the paper's algorithms (Algorithm 1 = the trip loops, Algorithm 2 = the contact):

| state        | what the robot does                           | paper                               |
|--------------|-----------------------------------------------|-------------------------------------|
| at_home      | draws q < P_e: enter, else rest               | Alg. 1 ``if p < P_e(k)``            |
| resting      | waits T_r at home; senses nothing             | Conservative mode                   |
| going_to_dig | hops to the face; gives up after T_g;         | Alg. 1 ``while should_dig``,        |
|              | waits at the face for digging room            | ``t > T_g``                         |
| digging      | digs at the face (its lane's face cells)      | ``GrabsPellets``                    |
| turning      | claims its turning room (both lanes over its  | the turn between the two loops      |
|              | swept diagonal), backs up or waits for it     |                                     |
| going_home   | hops home; P_e +/- dr on arrival              | Alg. 1 ``while should_go_home``     |
| pushing      | Active Contact Response: pushes what is in    | Alg. 2 ``ActiveContactResponse()``  |
|              | front toward home, one attempt per push_s     |                                     |
| faulty       | a body on the lattice (fault.py)              |                                     |

Every contact, in every state but resting, is one pass of Algorithm 2: **sense** (type
misread, position noise), **map** (``ContactMap.update``), **respond** (``Policy.respond``:
reversal, push or the default maneuver, from the robot's policy ``memory``; then
``Policy.observe`` lets the policy learn from it), **physics** (the robot carries the response
out; engine/physics.py moves the bodies), **record** (one contacts row). A contact between two active
robots is sensed by both, each with its own draws, map and response; a wall or a faulty body
only by the active robot.

No interrupts (a SimPy interrupt costs about ten plain timeouts). A robot that is hit while
it sits in a timeout (mid-hop, digging, waiting for room, turning, maneuvering, pushing,
changing lane) senses, maps and records the contact at once, and its response is queued in
``pending``; it carries it out at its next decision point: the next hop of a leg, or the end
of its current dig, wait or turn. One response waits at a time: a reversal or a push queued
is kept, a default maneuver queued is replaced by a later response. A hit that lands on the
target lane of a lane change makes the change fail when its time is up (the robot slides back).
A mid-run failure is one time, ``fail_at``, compared once per hop (a scheduled failure, or one
at ``failure_rate_per_h`` drawn at the start of each trip: engine/failures.py), so a robot
breaks down at its next hop inside a tunnel.

A site of several tunnels: ``bore`` is the tunnel of the robot's current (or last) trip; the
world picks it when the trip starts (``World.start_trip``). The robot keeps one contact map
per tunnel (``maps``, made on its first trip there) and, for the learned choice, one entrance
probability per tunnel it has visited (``q``, acr_des/core/site.py).
"""

from __future__ import annotations

import math
from array import array
from collections.abc import Generator, Iterable
from enum import IntEnum
from typing import TYPE_CHECKING, Any

from acr_des.core.contact_map import ContactMap, share_maps
from acr_des.core.site import stepped
from acr_des.core.states import LABELS, State
from acr_des.core.tunnel import FREE, LANES, body_centre_cm, is_fault_code
from acr_des.engine import freerun, physics, recorders
from acr_des.engine.freerun import FreeRun
from acr_des.engine.records import Contact, TimelineRow
from acr_des.policies import Response, Sensed, SensedContact

if TYPE_CHECKING:
    from acr_des.engine.world import RobotConfig, World

__all__ = ["AT_FACE", "BROKE_DOWN", "FAULT", "GAVE_UP", "REACHED_HOME", "ROBOT", "WALL", "Leg", "Robot"]

ProcessGen = Generator[Any, Any, Any]

# what a contact really was
WALL, ROBOT, FAULT = "wall", "robot", "fault"


class Leg(IntEnum):
    """How a leg of a trip ended."""

    AT_FACE = 0
    REACHED_HOME = 1
    GAVE_UP = 2
    BROKE_DOWN = 3


AT_FACE, REACHED_HOME, GAVE_UP, BROKE_DOWN = Leg.AT_FACE, Leg.REACHED_HOME, Leg.GAVE_UP, Leg.BROKE_DOWN
PASSIVE, REVERSAL, ACTIVE = Response.PASSIVE, Response.REVERSAL, Response.ACTIVE
HOP_BATCH = freerun.HOP_BATCH  # hop times drawn at once per robot
# travel's markers for what ended a free run; no body has these codes
WALL_CONTACT = FREE - 10**9
PENDING = FREE - 10**9 - 1


class Robot:
    """One active robot. Its process is :meth:`run`; it reads the shared :class:`World` and its config ``cfg``."""

    # slots: a robot's attributes packed in one small block (thousands of robots share the caches)
    __slots__ = (
        "_hop_times",
        "_ih",
        "_last_row",
        "_timeline",
        "_trip_start",
        "active_s",
        "blocked_s",
        "bore",
        "cfg",
        "env",
        "fail_at",
        "failed",
        "free_run",
        "hazard",
        "heading",
        "hops",
        "id",
        "joined_s",
        "lane",
        "len",
        "lo",
        "maneuvering",
        "map",
        "maps",
        "memory",
        "moved_s",
        "n_contacts",
        "p_e",
        "passing",
        "pellets",
        "pending",
        "q",
        "side",
        "side_hit",
        "since",
        "state",
        "successes",
        "trips",
        "turn_request",
        "turn_span",
        "waits",
        "world",
    )
    # a class switch, not a parameter: skipping the quiet room polls changes no result
    # (Robot.next_room_poll); bench/bench_physics.py and a test turn it off to compare
    skip_quiet_polls = True

    def __init__(self, index: int, world: World, joined_s: float = 0.0) -> None:
        cfg: RobotConfig = world.config
        self.id = index
        self.joined_s = joined_s  # when it joins the site (Params.arrivals); 0.0 for those there from t = 0
        self.world = world
        self.env = world.env
        self.cfg = cfg
        self.len = cfg.body_cells
        self.lane = 0
        self.lo = -self.len  # wholly at home
        self.heading = 1
        self.state = State.AT_HOME
        self.since = 0.0  # when the robot entered its state (the state wait clock reads it)
        self.moved_s = 0.0  # when it last changed cell or lane (the position wait clock reads it)
        self.maneuvering = False  # in a default maneuver: yielding, not driving (a push's force law reads it)
        self.p_e = cfg.entrance_initial
        self.bore = world.bores[0]
        # one tunnel: the map exists from when the robot joins, empty; several: one is made on the
        # first trip to each. A robot that joins learns the body from its own contacts, as the
        # first ones did (a copy of another's map would be sharing, a policy's business: acr_share)
        one = world.policy.uses_map and world.n_tunnels == 1
        self.map: ContactMap | None = cfg.new_map(start_s=joined_s) if one else None
        self.maps: dict[int, ContactMap] = {0: self.map} if self.map is not None else {}
        self.q: dict[int, float] = {}  # learned tunnel choice: entrance probability per visited tunnel
        self.memory = world.policy.new_memory()  # what the policy keeps for this robot (None: nothing)
        self.hazard = world.rng.contacts.exponential(1.0)
        self.fail_at = math.inf  # earliest time a failure could strike this robot (engine/failures.py)
        self.failed = False
        # physical sub-states: the other lane held during a lane change, the turning room held
        self.side = -1
        self.side_hit = False  # a body met the target lane of the lane change under way
        self.turn_span: tuple[int, int] | None = None
        self.passing: tuple[int, float, float] | None = None  # squeezing past a body: (lo it began at, t0, s a cell)
        self.turn_request = math.inf  # when it began to wait for turning room (priority)
        self.pending: Response | None = None  # a response to a contact sensed while busy
        self.free_run: FreeRun | None = None  # the run it sleeps through (engine/freerun.py), if any
        # counters for the robots table
        self.trips = self.successes = self.pellets = 0
        self.hops = self.waits = self.n_contacts = 0
        self._hop_times: array[float] = array("d")
        self._ih = HOP_BATCH  # empty: the first hop draws a batch
        self.blocked_s = 0.0
        self.active_s = 0.0  # finished trips; active_time() adds the one under way
        self._trip_start: float | None = None
        self._timeline = world.records.timeline if cfg.record_timeline else None
        self._last_row: tuple[int, int, int, int] | None = None

    # --- geometry ----------------------------------------------------------------------

    @property
    def in_tunnel(self) -> bool:
        """True while some of the body is on the lattice and the robot has not failed."""
        return self.lo + self.len > 0 and not self.failed

    def enter_bore(self, bore: Any) -> None:
        """Work in tunnel ``bore`` from this trip on (at home): its lattice and its map."""
        self.bore = bore
        if self.world.policy.uses_map:
            cmap = self.maps.get(bore.index)
            if cmap is None:  # its decay clock starts with its first trip (or at 0 if it always decays)
                start = 0.0 if self.cfg.decay_always else self.env.now
                cmap = self.maps[bore.index] = self.cfg.new_map(bore.length_cm, start)
            self.map = cmap

    def detach_records(self) -> None:
        """Stop writing timeline rows (the run is over)."""
        self._timeline = None

    def cells(self) -> set[tuple[int, int]]:
        """Return the (lane, cell) pairs the body holds: both lanes over its turning room, two lanes mid-change."""
        if not self.in_tunnel:
            return set()
        n = self.bore.tunnel.n_cells
        if self.turn_span is not None:
            a, b = self.turn_span
            return {(ln, c) for ln in range(LANES) for c in range(max(a, 0), min(b, n))}
        lanes = (self.lane, self.side) if self.side >= 0 else (self.lane,)
        held = {(ln, c) for ln in lanes for c in range(max(self.lo, 0), min(self.lo + self.len, n))}
        if self.passing is not None:  # squeezing past a body: where it began too
            lo0 = self.passing[0]
            held |= {(self.lane, c) for c in range(max(lo0, 0), min(lo0 + self.len, n))}
        return held

    def x_cm(self) -> float:
        """Centre of the body; 0 while at home."""
        return body_centre_cm(self.lo, self.len, self.cfg.cell_cm)

    def next_cell(self) -> int:
        """Return the cell the body's front moves into on its next hop along its heading."""
        return self.lo + self.len if self.heading > 0 else self.lo - 1

    def front_x_cm(self) -> float:
        """Where its front is: the contact point of a hop that meets a body."""
        return (self.lo + self.len if self.heading > 0 else self.lo) * self.cfg.cell_cm

    # --- process -------------------------------------------------------------------------

    def arrive(self) -> ProcessGen:
        """Process of a robot that joins later: nothing until ``joined_s``, then its timeline row and :meth:`run`."""
        yield self.env.timeout(self.joined_s)
        self.since = self.env.now
        self.note()
        yield from self.run()

    def run(self) -> ProcessGen:
        """Run the robot's life as a SimPy process: enter with probability P_e, else rest; end if it breaks down.

        After each trip P_e moves up by entrance_step on a success and down on a failure (clipped to [0, 1]).
        """
        p, decide = self.cfg, self.world.rng.decisions
        while True:
            if decide.uniform() < self.p_e:
                success = yield from self.trip()
                if success is None:  # broke down: this robot is now a faulty body
                    return
                self.world.end_trip(self, success)
                self.p_e = stepped(self.p_e, p.entrance_step if success else -p.entrance_step)
            else:
                self.set_state(State.RESTING)
                yield from self.wait(p.rest_s)
                self.set_state(State.AT_HOME)

    def trip(self) -> Generator[Any, Any, bool | None]:
        """One Active-mode trip. True if it brought pellets home, None if it broke down."""
        p, env, m = self.cfg, self.env, self.world
        self.trips += 1
        m.start_trip(self)
        bore = self.bore
        t0 = self._trip_start = env.now
        if self.map is not None:
            self.map.resume(t0)  # Algorithm 1 decays the map inside the trip loops only
        self.heading, self.lo = 1, -self.len
        self.moved_s = t0
        self.lane = 0 if m.rng.decisions.uniform() < 0.5 else 1
        self.set_state(State.GOING_TO_DIG)
        leg = yield from self.travel(t0)
        if leg == BROKE_DOWN:
            self._end_trip()
            return None
        carrying = 0
        if leg == AT_FACE and (yield from self.settle()):
            leg = GAVE_UP
        while leg == AT_FACE and bore.diggers >= p.face_capacity:  # room to dig: wait, within T_g
            if env.now - t0 > p.give_up_s:
                leg = GAVE_UP
                break
            start = env.now
            yield from self.wait_for_room()
            self.blocked_s += env.now - start
            if (yield from self.settle()):
                leg = GAVE_UP
        if leg == AT_FACE:
            self.set_state(State.DIGGING)
            bore.diggers += 1
            yield from self.wait(m.rng.digging.exponential(p.dig_mean_s))
            bore.diggers -= 1
            if m.rng.digging.uniform() < p.dig_success_probability:
                carrying = p.pellets_per_success
                m.pellets_dug += carrying
            yield from self.settle()
        if self.pending is REVERSAL:  # already turning back
            self.pending = None
        yield from self.turn()
        self.set_state(State.GOING_HOME)
        leg = yield from self.travel(t0)
        if leg == BROKE_DOWN:
            self._end_trip()
            return None
        self.pending = None  # home: a contact on the last hop needs no answer
        self.set_state(State.AT_HOME)
        if carrying:
            self.pellets += carrying
            self.successes += 1
            recorders.record_deposit(m, self, carrying)
        self._end_trip()
        return carrying > 0

    def active_time(self, now: float) -> float:
        """Time spent on trips up to ``now`` (a breakdown ends the robot's last trip)."""
        return self.active_s + (now - self._trip_start if self._trip_start is not None else 0.0)

    def _end_trip(self) -> None:
        now = self.env.now
        self.active_s += now - self._trip_start  # type: ignore[operator]
        self._trip_start = None
        if self.map is not None:
            self.map.pause(now)

    def wait(self, dt: float) -> ProcessGen:
        """Hold for ``dt`` simulated seconds (one SimPy timeout, counted in ``waits``)."""
        self.waits += 1
        yield self.env.timeout(dt)

    def maneuver_s(self) -> float:
        """Return a default maneuver's duration (s), uniform in [maneuver_min_s, maneuver_max_s]."""
        p = self.cfg
        return p.maneuver_min_s + (p.maneuver_max_s - p.maneuver_min_s) * self.world.rng.contacts.uniform()

    def maneuver(self, end_by: float = math.inf) -> ProcessGen:
        """Make one default maneuver: a wait of :meth:`maneuver_s` during which the robot yields (drives nothing).

        ``end_by``: a time the maneuver may not outlast if it is still ahead (a bound on
        standing still); one already past does not shorten it, so a boxed-in robot cannot loop
        in zero time.
        """
        dt = self.maneuver_s()
        left = end_by - self.env.now
        if 0.0 < left < dt:
            dt = left
        self.maneuvering = True
        try:
            yield from self.wait(dt)
        finally:
            self.maneuvering = False

    def wait_for_room(self) -> ProcessGen:
        """Wait before looking again for turning or digging room: ``room_poll_s``, or a default maneuver."""
        poll = self.cfg.room_poll_s
        if poll != poll:  # nan: room_poll_s = None, the rule before issue 24
            yield from self.maneuver()
        else:
            yield from self.wait(poll)

    def next_room_poll(self, poll: float, start: float, thresholds: tuple[float, ...]) -> tuple[float, int]:
        """When the next room poll whose answer can differ from this one's falls due, and how many polls that is.

        A poll of the turning room reads the lattice, the other robots' states and the clock
        (``now - start`` against ``thresholds``), and writes nothing when it finds no room. With
        no robot asleep in this tunnel (a sleeper's body moves without events) the lattice and
        the states change only at an event, and the earliest anyone has is SimPy's ``peek``: the
        polls of the grid now + poll + poll ... before it and before a threshold is crossed
        would all answer as this one did, so they are skipped. The grid is kept to the bit
        (the same float sums), so the runs are those of polling every ``poll``, with fewer
        events; the polls skipped still count in ``waits`` (``n_events`` is the reference
        engine's count, the same with either engine, as for the hops of a free run).
        """
        env = self.env
        now = env.now
        t = now + poll
        horizon = env.peek()
        if not self.skip_quiet_polls or self.world.sleeping[self.bore.index] or horizon == math.inf:
            return t, 1
        ahead = [x for x in thresholds if not now - start >= x]  # a crossed one stays crossed
        polls = 1
        while t < horizon and all(t - start < x for x in ahead):
            t = t + poll
            polls += 1
        return t, polls

    def wait_until(self, t: float) -> ProcessGen:
        """Hold until simulated time ``t`` exactly (one SimPy timeout; its delay nudged so now + delay == t)."""
        now = self.env.now
        d = t - now
        while now + d < t:
            d = math.nextafter(d, math.inf)
        while now + d > t:
            d = math.nextafter(d, -math.inf)
        yield from self.wait(d)

    def still_since(self) -> float:
        """When the going-home wait bound started: the last move (wait_clock = position) or state change."""
        return self.moved_s if self.cfg.still_clock else self.since

    def settle(self) -> Generator[Any, Any, bool]:
        """Carry out a response queued while busy, at a decision point outside a leg. True: reversal."""
        resp = self.pending
        if resp is None:
            return False
        self.pending = None
        if resp is REVERSAL:
            return True
        start = self.env.now  # a default maneuver (a push needs a leg home: travel carries it out)
        yield from self.maneuver()
        self.blocked_s += self.env.now - start
        return False

    # --- timeline ----------------------------------------------------------------------

    def set_state(self, state: State) -> None:
        """Set the robot's state, writing a timeline row if it is recorded."""
        self.state = state
        self.since = self.env.now
        if self._timeline is not None:
            self.note()

    def note(self, force: bool = False) -> None:
        """Append a timeline row if (front cell, lane, heading, state) changed since the last one, or if ``force``."""
        if self._timeline is None:
            return
        front = self.lo + self.len - 1 if self.heading > 0 else self.lo
        key = (front, self.lane, self.heading, int(self.state))
        if key == self._last_row and not force:
            return
        self._last_row = key
        self._timeline.append(
            TimelineRow(
                self.env.now, self.id, self.x_cm(), self.lane, self.heading, LABELS[self.state], self.bore.index
            )
        )

    def note_steps(self, lo0: int, times: Iterable[float]) -> None:
        """Append a timeline row per cell of a run of moves from ``lo0``, a cell along the heading at each of ``times``.

        For moves made in one event and written afterwards (a free run, a squeeze past a body);
        the final sort of ``Model.run`` puts the rows in time order.
        """
        timeline = self._timeline
        if timeline is None:
            return
        h, n, lane, label, k, me = self.heading, self.len, self.lane, LABELS[self.state], self.bore.index, self.id
        cell, lo = self.cfg.cell_cm, lo0
        for at in times:
            lo += h
            timeline.append(TimelineRow(at, me, body_centre_cm(lo, n, cell), lane, h, label, k))
        if lo != lo0:
            self._last_row = (lo + n - 1 if h > 0 else lo, lane, h, int(self.state))

    # --- legs ----------------------------------------------------------------------------

    def travel(self, t0: float) -> Generator[Any, Any, Leg]:
        """Hop toward the face (heading +1) or home (-1) until the leg ends. The hot path.

        The inner loop hops while nothing happens, with its state in locals and hop times
        drawn in batches: per hop it does one occupancy read, two writes and one read of
        ``pending``, and waits one timeout, or (engine "runs", when ``freerun.plan`` finds a free
        stretch ahead) one event for the whole run of hops. Anything that stops the free run (a
        contact, a queued response) is handled outside it, and the run restarts from the
        robot's attributes, since a push or a lane change may have moved the robot meanwhile.
        """
        m, env = self.world, self.env
        bore = self.bore
        n, length, h, me = bore.tunnel.n_cells, self.len, self.heading, self.id
        occ = bore.tunnel.occ
        face_cell = bore.face_cell
        rate, rate_face = self.cfg.wall_contact_rate, self.cfg.wall_contact_rate_face
        deadline = t0 + self.cfg.give_up_s if h > 0 else math.inf
        fail_at = self.fail_at
        limit = min(deadline, fail_at)  # before this time no clock check can end the leg
        timeout = env.timeout
        timeline = self._timeline is not None
        robots = m.robots
        free = m.free_runs
        plan = freerun.plan
        hazard, hops, ih = self.hazard, self._hop_times, self._ih
        backoff, wait_limit = self.cfg.escape_backoff, self.cfg.wait_limit_s
        try:
            while True:
                while self.pending is not None:  # one queued response at a time; more may come meanwhile
                    start = env.now
                    resp = yield from self.carry_out_pending()
                    self.blocked_s += env.now - start
                    if resp is REVERSAL:
                        return GAVE_UP
                if h < 0 and backoff and env.now - self.still_since() >= wait_limit and self.lo + length > 0:
                    start = env.now  # stood still too long going home: back off and try again
                    moved = yield from physics.back_off(self)
                    self.blocked_s += env.now - start
                    if moved:
                        continue
                lo, row = self.lo, occ[self.lane]
                lo_start = lo
                code = FREE
                while True:  # free run; the two headings are written out to keep branches off it
                    if h > 0:
                        nxt = lo + length
                        if nxt >= n:
                            return AT_FACE
                    else:
                        if lo + length <= 0:
                            return REACHED_HOME
                        nxt = lo - 1
                    if limit < math.inf and env.now >= limit:
                        now = env.now
                        if now > deadline:
                            return GAVE_UP
                        if now >= fail_at and lo >= 0:
                            if m.failures.strike(self):
                                return BROKE_DOWN
                            fail_at = self.fail_at  # another robot may have taken the pending failure
                            limit = min(deadline, fail_at)
                    if h > 0:
                        code = row[nxt]
                        if code != FREE:
                            if code >= 0 and robots[code].free_run is not None:  # asleep: as it is now
                                code = freerun.settle_look(m, code, row, nxt)
                            if code != FREE:
                                break
                        row[nxt] = me
                        if lo >= 0:
                            row[lo] = FREE
                        lo += 1
                    else:
                        if nxt >= 0:  # a negative index would wrap to the face end of the list
                            code = row[nxt]
                            if code != FREE:
                                if code >= 0 and robots[code].free_run is not None:
                                    code = freerun.settle_look(m, code, row, nxt)
                                if code != FREE:
                                    break
                            row[nxt] = me
                        row[lo + length - 1] = FREE
                        lo -= 1
                    self.lo = lo
                    self.hops += 1
                    if timeline:
                        self.note()
                    if ih == HOP_BATCH:
                        hops, ih = self._draw_hop_times(), 0
                    run = plan(self, lo, nxt, h, hazard, hops, ih, limit, deadline, fail_at) if free else None
                    if run is None:
                        yield timeout(hops[ih])
                        ih += 1
                    else:  # one event for the whole run, then on as after its last hop's timeout
                        yield run.event
                        lo, ih, hazard, nxt = freerun.resume(self, run)
                    if nxt >= 0:  # walls are inside the tunnel; the home area has room
                        hazard -= rate_face if nxt >= face_cell else rate
                    if hazard <= 0.0:
                        code = WALL_CONTACT
                        break
                    if self.pending is not None or self.lo != lo:  # hit during the hop, or pushed along
                        # (a push attempt of fault_physics.push_contacts = "episode" moves a robot without
                        # a new contact): go on from where the body is, not from the loop's lo
                        code = PENDING
                        break
                if self.lo != lo_start:  # it moved on this run: its wait clock starts again
                    self.moved_s = env.now
                if code == PENDING:
                    continue
                if code == WALL_CONTACT:
                    hazard = m.rng.contacts.exponential(1.0)
                    resp = yield from self.contact(WALL, FREE)
                else:
                    resp = yield from self.contact(FAULT if is_fault_code(code) else ROBOT, code)
                if resp is REVERSAL:
                    return GAVE_UP
        finally:  # runs when a leg ends; a leg cut off by the end of the run needs nothing saved
            self.hazard, self._hop_times, self._ih = hazard, hops, ih

    def _draw_hop_times(self) -> array[float]:
        # a packed array of doubles: 2 kB a robot where a list of floats takes 8 kB, which at
        # thousands of robots is most of the memory a hop touches
        p = self.cfg
        u = self.world.rng.motion.batch(HOP_BATCH)
        return array("d", ((p.cell_cm / p.speed_cm_s) * (1.0 + p.hop_jitter * (2.0 * u - 1.0))).tobytes())

    # --- contacts: sense -> respond -> physics -> record ----------------------------------

    def sense(self, true_type: str, x_true: float) -> Response:
        """Sense one contact, update the map, choose the response (Algorithm 2), record it.

        The policy sees the contact as one :class:`SensedContact`; its true type only if the
        policy's class says ``needs_truth``. The draws come in the same order as ever: the
        sensing stream's two, then the decision (no hook draws anything).
        """
        m, now = self.world, self.env.now
        sensing = m.rng.sensing
        sensed_robot = true_type != WALL
        cfg = self.cfg
        if sensing.uniform() < cfg.misread_probability:
            sensed_robot = not sensed_robot
        est_x = x_true + cfg.position_noise_cm * sensing.normal()
        sensed = Sensed.ROBOT if sensed_robot else Sensed.WALL
        policy = m.policy
        u = m.rng.decisions.uniform()
        truth = true_type if policy.needs_truth else None  # oracle only: no robot knows what it touched
        state, lane, trip = self.state, self.lane, self.trips
        seen = SensedContact(now, state, sensed, math.nan, u, est_x, lane, trip, truth)
        cmap = self.map
        if cmap is not None:  # the map first: the policy answers with R_c after this contact
            if policy.admit(self.memory, seen):
                r_c = cmap.update(now, est_x, sensed_robot)
            else:
                r_c = cmap.r_c(now, est_x)  # left out of the map: R_c read at its place
            seen = SensedContact(now, state, sensed, r_c, u, est_x, lane, trip, truth)  # faster than _replace
        response = policy.respond(self.memory, seen)
        policy.observe(self.memory, seen, response)
        self.n_contacts += 1
        bore = self.bore
        bore.contacts += 1
        label = LABELS[state]
        m.records.contacts.append(
            Contact(now, self.id, label, true_type, sensed.value, x_true, est_x, seen.r_c, response.value, bore.index)
        )
        return response

    def contact(self, true_type: str, code: int) -> Generator[Any, Any, Response]:
        """Handle the mover's side of a contact: sense, let the other body feel it, carry out the response.

        Return the response; the time it took counts as blocked.
        """
        m, env = self.world, self.env
        start = env.now
        x_true = self.front_x_cm()
        response = self.sense(true_type, x_true)
        if true_type == ROBOT:
            other = m.robots[code]
            other.hit(self, x_true)
            if m.policy.shares_maps and self.map is not None and other.map is not None:
                share_maps(self.map, other.map, start, m.policy.blend_weight)
        elif true_type == FAULT and response is not ACTIVE:
            physics.passive_nudge(m, self, code)
        yield from self.carry_out(response, true_type != WALL)
        self.blocked_s += env.now - start
        return response

    def hit(self, mover: Robot, x_true: float) -> None:
        """Another robot ran into this one (or pushed it): sense now, answer at the next decision point."""
        response = self.sense(ROBOT, x_true)
        if self.pending is None or self.pending is PASSIVE:
            self.pending = response
        if self.side >= 0 and mover.lane == self.side:
            self.side_hit = True

    def carry_out(self, response: Response, body: bool) -> ProcessGen:
        """Carry out ``response``: a maneuver (and a way around a ``body``), a push, or nothing for a reversal."""
        if response is PASSIVE:
            yield from self.maneuver()
            if body:
                yield from physics.get_around(self)
        elif response is ACTIVE:
            self.world.acr_activations += 1
            yield from physics.push(self)
        # a reversal ends the leg: the caller turns the robot around

    def carry_out_pending(self) -> Generator[Any, Any, Response]:
        """Carry out the response queued while busy (a body is assumed in front) and return it."""
        resp = self.pending
        assert resp is not None
        self.pending = None
        yield from self.carry_out(resp, body=True)
        return resp

    # --- turning -------------------------------------------------------------------------

    def turn_room(self) -> tuple[int, int]:
        """Cells lo..hi-1 (both lanes) a turn in place sweeps: the swept diagonal around the centre."""
        extra = self.cfg.turn_cells - self.len
        a = self.lo - extra // 2
        if self.heading < 0:
            a -= extra % 2  # an odd extra cell goes to the front
        return a, a + self.cfg.turn_cells

    def turn(self) -> ProcessGen:
        """Turn around in place: claim the turning room in both lanes for turn_s, then head back.

        While the room is held by others the robot backs up a cell at a time (driving backward
        at cruising speed) if the body in the way will stay put, else waits a default maneuver
        for it to pass; either way it senses whatever runs into it. Two robots side by side at
        the face, both waiting to turn, would wait for each other: the one that asked later
        backs away. A robot that is still waiting after the longest default maneuver backs up
        whatever holds its room (what it waits for is stuck too). At home it turns freely.
        """
        cfg, env, tunnel = self.cfg, self.env, self.bore.tunnel
        start = env.now
        self.set_state(State.TURNING)
        self.turn_request = start
        occ, n, me = tunnel.occ, tunnel.n_cells, self.id
        robots = self.world.robots
        back_s = cfg.cell_cm / cfg.speed_cm_s
        both = cfg.turn_both_lanes
        limit = cfg.wait_limit_s  # inf unless bounded waits are on
        poll = cfg.room_poll_s  # nan: a default maneuver instead (the rule before issue 24)
        while True:
            a, b = self.turn_room()
            lo_c, hi_c = max(a, 0), min(b, n)
            if self.lo + self.len <= 0:  # wholly at home: room for everyone
                hi_c = lo_c
            lanes = range(LANES) if both else (self.lane,)
            blockers = set(occ[self.lane][lo_c:hi_c])  # sets and slices run in C: this is polled
            if both:
                blockers.update(occ[1 - self.lane][lo_c:hi_c])
            blockers.discard(FREE)
            blockers.discard(me)
            asleep = [o for o in blockers if o >= 0 and robots[o].free_run is not None]
            if asleep:  # a sleeper blocks with its body only, not with the cells its run holds
                now = env.now
                for o in asleep:
                    other = robots[o]
                    lo_o = freerun.body_lo(other, now)
                    if other.lane not in lanes or lo_o >= hi_c or lo_o + other.len <= lo_c:
                        blockers.discard(o)
                if not blockers:  # the room is taken now: the runs through it end where they are
                    for ln in lanes:
                        freerun.wake_span(self.world, self.bore, ln, lo_c, hi_c)
            if not blockers:
                break
            if env.now - start >= limit and cfg.escape_reverse_out:  # no room within the bound: reverse out
                yield from self._reverse_out(start)
                return
            stuck = env.now - start >= cfg.maneuver_max_s  # what it waits for is stuck as well
            if stuck or any(self._should_back_up(o) for o in blockers):
                # back up; with bounded waits, drive forward when the way back is held (either free way)
                if physics.shift(self, -self.heading) or (cfg.escape_forward and physics.shift(self, self.heading)):
                    self.waits += 1  # self.wait inlined: backing up is most of a turn's events
                    yield env.timeout(back_s)
                    continue
            if poll == poll:  # a room poll: skip the ones that would find the same (no-slower, issue 24)
                reverse_at = limit if cfg.escape_reverse_out else math.inf
                t, polls = self.next_room_poll(poll, start, (reverse_at, cfg.maneuver_max_s))
                self.waits += polls - 1  # the skipped polls (wait_until counts its one)
                yield from self.wait_until(t)
            else:
                yield from self.wait_for_room()
        self.turn_request = math.inf
        lanes = range(LANES) if both else (self.lane,)
        if hi_c > lo_c:
            for ln in lanes:
                tunnel.fill(ln, lo_c, hi_c, me)
            self.turn_span = (a, b)
        self.blocked_s += env.now - start
        self.note(force=True)
        yield from self.wait(cfg.turn_s)
        if self.turn_span is not None:
            for ln in lanes:
                tunnel.clear(ln, lo_c, hi_c, me)
            tunnel.fill(self.lane, self.lo, self.lo + self.len, me)
            self.turn_span = None
        self.heading = -self.heading
        self.moved_s = env.now  # a turn in place is a motion (it swept its room)
        self.note()

    def _reverse_out(self, start: float) -> ProcessGen:
        """Give up the turn (bounded waits): drive the way back in reverse gear, without turning room.

        On the lattice a robot's facing plays no part (moves, contacts, speed and sensing are
        the same either way), so driving home backward is the heading flipped without a turn.
        It takes no time by itself; the robot leaves at once.
        """
        self.turn_request = math.inf
        self.blocked_s += self.env.now - start
        self.heading = -self.heading
        self.note(force=True)
        yield from ()

    def _should_back_up(self, blocker: int) -> bool:
        """Back away from a body that will stay put; wait for one that is passing by.

        A faulty body, a digging or pushing robot, and a robot turning (or waiting to turn,
        if it asked first) stay where they are: backing up is the way out. A robot on the
        move will pass (backing up beside it would keep pace with it), and a robot waiting
        to turn that asked later backs away itself.
        """
        if is_fault_code(blocker):
            return True
        other = self.world.robots[blocker]
        if other.state == State.TURNING:
            return (other.turn_request, other.id) < (self.turn_request, self.id)
        return other.state not in (State.GOING_TO_DIG, State.GOING_HOME)
