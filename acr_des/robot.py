"""The robot controller: the paper's two-layer FSM as one SimPy generator process.

Top layer, each trip: enter with probability P_e (Active mode) or rest for T_r
(Conservative mode); P_e moves by +/- dr after each trip, clamped to [0, 1]. Bottom layer:
GoingToDig -> Digging -> GoingHome, with contact handling from every state but Resting.

A robot's body is the run of cells lo..lo+len-1 in one lane; cells below 0 are home. It
advances one cell per hop (one SimPy timeout). A hop into a held lane-cell is a contact
with whoever holds it; wall contacts arrive as a hazard accumulated per cell travelled.
There are no interrupts: a mid-run failure is a time compared once per hop.
"""

from __future__ import annotations

import math
from collections.abc import Generator
from enum import IntEnum
from typing import TYPE_CHECKING, Any

from acr_des.contact_map import ContactMap, share_maps
from acr_des.tunnel import FAULT_BASE, FREE, is_fault_code

if TYPE_CHECKING:
    from acr_des.model import Model

ProcessGen = Generator[Any, Any, Any]


class State(IntEnum):
    AT_HOME = 0
    RESTING = 1
    GOING_TO_DIG = 2
    DIGGING = 3
    GOING_HOME = 4
    FAULTY = 5

    @property
    def label(self) -> str:
        return _LABELS[self]


_LABELS = {s: s.name.lower() for s in State}

# what a hop ran into
WALL, ROBOT, FAULT = "wall", "robot", "fault"
# how a robot answered a contact
PASSIVE, REVERSAL, ACTIVE = "passive", "reversal", "acr"
# how a leg of a trip ended
AT_FACE, REACHED_HOME, GAVE_UP, BROKE_DOWN = range(4)
HOP_BATCH = 256  # hop times drawn at once per robot
WALL_CONTACT = FREE - 10**9  # travel's marker for "a wall contact ended the free run"; no body has this code


class Robot:
    """One active robot. Its process is :meth:`run`; the model owns the environment and RNG."""

    def __init__(self, index: int, model: Model) -> None:
        p = model.params
        self.id = index
        self.model = model
        self.env = model.env
        self.p = p
        self.len = model.body_cells
        self.lane = 0
        self.lo = -self.len  # wholly at home
        self.heading = 1
        self.state = State.AT_HOME
        self.p_e = p.entrance_initial
        self.map = ContactMap(p.contact_map, p.tunnel_length_cm, p.robot_length_cm) if model.policy.uses_map else None
        self.hazard = model.rng.contacts.exponential(1.0)
        self.fail_at = math.inf  # earliest time a pending failure could strike this robot (set by the model)
        self.failed = False
        # counters for the robots table
        self.trips = self.successes = self.pellets = 0
        self.hops = self.waits = self.n_contacts = 0
        # read on every contact: copied out of the nested parameter groups once
        self._misread = p.sensing.misread_probability
        self._position_sd = p.sensing.position_noise_cm
        self._cell_cm = p.cell_cm
        self._hop_times: list[float] = []
        self._ih = HOP_BATCH  # empty: the first hop draws a batch
        self.blocked_s = 0.0
        self.active_s = 0.0  # finished trips; active_time() adds the one under way
        self.beside_fault = False  # digging beside a faulty body in the face zone
        self._trip_start: float | None = None

    # --- geometry ----------------------------------------------------------------------

    @property
    def in_tunnel(self) -> bool:
        return self.lo + self.len > 0 and not self.failed

    def cells(self) -> set[tuple[int, int]]:
        if not self.in_tunnel:
            return set()
        n = self.model.tunnel.n_cells
        return {(self.lane, c) for c in range(max(self.lo, 0), min(self.lo + self.len, n))}

    def x_cm(self) -> float:
        """Centre of the body; 0 while at home."""
        return max((self.lo + self.len / 2) * self.p.cell_cm, 0.0)

    def next_cell(self) -> int:
        return self.lo + self.len if self.heading > 0 else self.lo - 1

    # --- process -------------------------------------------------------------------------

    def run(self) -> ProcessGen:
        p, decide = self.p, self.model.rng.decisions
        while True:
            if decide.uniform() < self.p_e:
                success = yield from self.trip()
                if success is None:  # broke down: this robot is now a faulty body
                    return
                step = p.entrance_step if success else -p.entrance_step
                # rounded so that ten steps of 0.1 land on 0 exactly, not on 1e-16
                self.p_e = round(min(max(self.p_e + step, 0.0), 1.0), 12)
            else:
                self.state = State.RESTING
                yield from self.wait(p.rest_s)

    def trip(self) -> Generator[Any, Any, bool | None]:
        """One Active-mode trip. True if it brought pellets home, None if it broke down."""
        p, env, m = self.p, self.env, self.model
        self.trips += 1
        t0 = self._trip_start = env.now
        self.state, self.heading, self.lo = State.GOING_TO_DIG, 1, -self.len
        self.lane = 0 if m.rng.decisions.uniform() < 0.5 else 1
        leg = yield from self.travel(t0)
        if leg == BROKE_DOWN:
            self._end_trip()
            return None
        carrying = 0
        while leg == AT_FACE and m.diggers >= p.face_capacity:  # room to dig: wait, within T_g
            if env.now - t0 > p.give_up_s:
                leg = GAVE_UP
                break
            yield from self.wait(self.maneuver_s())
        if leg == AT_FACE:
            self.state = State.DIGGING
            m.diggers += 1
            slowdown = p.fault_physics.dig_beside_slowdown if self.beside_fault else 1.0
            self.beside_fault = False
            yield from self.wait(slowdown * m.rng.digging.exponential(p.dig_mean_s))
            m.diggers -= 1
            if m.rng.digging.uniform() < p.dig_success_probability:
                carrying = p.pellets_per_success
                m.pellets_dug += carrying
        yield from self.wait(p.turn_s)
        self.state, self.heading = State.GOING_HOME, -1
        leg = yield from self.travel(t0)
        if leg == BROKE_DOWN:
            self._end_trip()
            return None
        self.state = State.AT_HOME
        if carrying:
            self.pellets += carrying
            self.successes += 1
            m.record_deposit(self, carrying)
        self._end_trip()
        return carrying > 0

    def active_time(self, now: float) -> float:
        """Time spent on trips up to ``now`` (a breakdown ends the robot's last trip)."""
        return self.active_s + (now - self._trip_start if self._trip_start is not None else 0.0)

    def _end_trip(self) -> None:
        self.active_s += self.env.now - self._trip_start  # type: ignore[operator]
        self._trip_start = None

    def wait(self, dt: float) -> ProcessGen:
        self.waits += 1
        yield self.env.timeout(dt)

    def maneuver_s(self) -> float:
        p = self.p
        return p.maneuver_min_s + (p.maneuver_max_s - p.maneuver_min_s) * self.model.rng.contacts.uniform()

    def travel(self, t0: float) -> Generator[Any, Any, int]:
        """Hop toward the face (heading +1) or home (-1) until the leg ends. The hot path.

        The inner loop hops while nothing happens, with its state in locals and hop times
        drawn in batches: per hop it does one occupancy read, two writes and one timeout.
        """
        m, env = self.model, self.env
        n, length, h, me = m.tunnel.n_cells, self.len, self.heading, self.id
        occ = m.tunnel.occ
        face_cell = m.face_cell
        rate, rate_face = self.p.wall_contact_rate, self.p.wall_contact_rate_face
        deadline = t0 + self.p.give_up_s if h > 0 else math.inf
        fail_at = self.fail_at
        limit = min(deadline, fail_at)  # before this time no clock check can end the leg
        timeout = env.timeout
        hazard, hops, ih = self.hazard, self._hop_times, self._ih
        try:
            while True:
                lo, row = self.lo, occ[self.lane]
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
                            if m.strike(self):
                                return BROKE_DOWN
                            fail_at = self.fail_at  # another robot may have taken the pending failure
                            limit = min(deadline, fail_at)
                    if h > 0:
                        code = row[nxt]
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
                                break
                            row[nxt] = me
                        row[lo + length - 1] = FREE
                        lo -= 1
                    self.lo = lo
                    self.hops += 1
                    if ih == HOP_BATCH:
                        hops, ih = self._draw_hop_times(), 0
                    yield timeout(hops[ih])
                    ih += 1
                    if nxt >= 0:  # walls are inside the tunnel; the home area has room
                        hazard -= rate_face if nxt >= face_cell else rate
                    if hazard <= 0.0:
                        code = WALL_CONTACT
                        break
                if code == WALL_CONTACT:
                    hazard = m.rng.contacts.exponential(1.0)
                    if (yield from self.contact(WALL, FREE)) == REVERSAL:
                        return GAVE_UP
                else:
                    true_type = FAULT if is_fault_code(code) else ROBOT
                    if (yield from self.contact(true_type, code)) == REVERSAL:
                        return GAVE_UP
                    if h > 0 and self._beside_fault_at_face():
                        self.beside_fault = True
                        return AT_FACE
        finally:  # runs when a leg ends; a leg cut off by the end of the run needs nothing saved
            self.hazard, self._hop_times, self._ih = hazard, hops, ih

    def _beside_fault_at_face(self) -> bool:
        """Still blocked by a faulty body inside the face zone, with room to dig: dig beside it.

        A body at the face must leave some way to dig, or every policy would score zero; the
        dig beside it is slower (``fault_physics.dig_beside_slowdown``), and every approach is
        a contact with it first (map, reversal draw, nudge), so it still obstructs.
        """
        m = self.model
        nxt = self.lo + self.len
        if not m.face_cell <= nxt < m.tunnel.n_cells or m.diggers >= self.p.face_capacity:
            return False
        return is_fault_code(m.tunnel.occ[self.lane][nxt])

    def _draw_hop_times(self) -> list[float]:
        p = self.p
        u = self.model.rng.motion.batch(HOP_BATCH)
        return ((p.cell_cm / p.speed_cm_s) * (1.0 + p.hop_jitter * (2.0 * u - 1.0))).tolist()

    # --- contacts ------------------------------------------------------------------------

    def contact(self, true_type: str, code: int) -> Generator[Any, Any, str]:
        """Sense, update the map, choose a response (Algorithm 2) and carry it out."""
        m, p, env = self.model, self.p, self.env
        start = env.now
        sensing = m.rng.sensing
        sensed_robot = true_type != WALL
        if sensing.uniform() < self._misread:
            sensed_robot = not sensed_robot
        x_true = (self.lo + self.len if self.heading > 0 else self.lo) * self._cell_cm
        est_x = x_true + self._position_sd * sensing.normal()
        r_c = math.nan
        if self.map is not None:
            r_c = self.map.update(start, est_x, sensed_robot)
        u = m.rng.decisions.uniform()
        if self.state == State.GOING_TO_DIG and sensed_robot and u < p.reversal_probability:
            response = REVERSAL
        elif self.state == State.GOING_HOME and sensed_robot and m.policy.pushes(r_c, u):
            response = ACTIVE
        else:
            response = PASSIVE
        if true_type == FAULT and response != ACTIVE:
            m.passive_nudge(self, code)
        elif true_type == ROBOT and m.policy.shares_maps:
            other = m.robots[code]
            if self.map is not None and other.map is not None:
                share_maps(self.map, other.map, start, p.share_weight)
        self.n_contacts += 1
        m.records.contacts.append(  # columns: records.COLUMNS["contacts"]
            (
                start,
                self.id,
                _LABELS[self.state],
                true_type,
                "robot" if sensed_robot else "wall",
                x_true,
                est_x,
                r_c,
                response,
            )
        )
        if response == PASSIVE:
            yield from self.wait(self.maneuver_s())
            if true_type != WALL:
                yield from self.get_around()
        elif response == ACTIVE:
            m.acr_activations += 1
            yield from self.push_until_clear()
        self.blocked_s += env.now - start
        return response

    def get_around(self) -> ProcessGen:
        """After a default maneuver: change lane, or squeeze past a two-lane faulty body.

        Squeezing past moves the body over the other's cells at once (all or nothing, so no
        one can slip in), then takes the time those cells would take at cruising speed.
        """
        m = self.model
        code = m.tunnel.occupant(self.lane, self.next_cell())
        if code == FREE:
            return
        if is_fault_code(code):
            fault = m.fault_by_code[code]
            if fault.blocks_both_lanes:
                if m.rng.faults.uniform() < fault.squeeze_probability():
                    cells = self.squeeze_past(fault.lo, fault.hi)
                    if cells:
                        self.hops += cells
                        yield from self.wait(cells * self.p.cell_cm / self.p.speed_cm_s)
                return
        self.change_lane()

    def change_lane(self) -> bool:
        t, other = self.model.tunnel, 1 - self.lane
        hi = self.lo + self.len
        if not t.span_free(other, self.lo, hi):
            return False
        t.clear(self.lane, self.lo, hi, self.id)
        t.fill(other, self.lo, hi, self.id)
        self.lane = other
        return True

    def squeeze_past(self, f_lo: int, f_hi: int) -> int:
        """Jump to the far side of cells f_lo..f_hi-1; the number of cells moved (0: no room)."""
        t = self.model.tunnel
        # past a body that reaches into the home area, a robot going home is simply home
        new_lo = f_hi if self.heading > 0 else max(f_lo - self.len, -self.len)
        if not t.span_free(self.lane, new_lo, new_lo + self.len):
            return 0
        t.clear(self.lane, self.lo, self.lo + self.len, self.id)
        t.fill(self.lane, new_lo, new_lo + self.len, self.id)
        moved = abs(new_lo - self.lo)
        self.lo = new_lo
        return moved

    def push_until_clear(self) -> ProcessGen:
        """Active Contact Response: push toward home until the way is clear or T_g passes."""
        m, p, env = self.model, self.p, self.env
        start = env.now
        push_s, tunnel = p.fault_physics.push_s, m.tunnel
        while True:  # one attempt per push_s; this loop is a third of a paper run's events
            self.waits += 1
            yield env.timeout(push_s)
            code = tunnel.occupant(self.lane, self.next_cell())
            if code <= FAULT_BASE:  # a faulty body: push it
                m.active_push(self, code)
                code = tunnel.occupant(self.lane, self.next_cell())
            if code == FREE:
                return
            if env.now - start >= p.give_up_s:  # no progress: fall back to the default maneuver
                yield from self.wait(self.maneuver_s())
                yield from self.get_around()
                return
