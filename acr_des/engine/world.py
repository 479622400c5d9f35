"""The shared state of one replicate that every robot reads, and the robots' one config.

:class:`World` holds what robots share: the environment and random streams (borrowed from the
model), the policy, the site's tunnels (:class:`~acr_des.core.site.Bore`), robots by id, faulty
bodies by code, the records and the counters. Robots read it and the engine's modules act on
it (``physics`` moves bodies, ``failures`` turns robots into bodies); nothing in it calls back
into the model. :class:`RobotConfig` is the few numbers a robot reads, copied once from
``Params`` (and a few derived from it), one frozen object shared by every robot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from acr_des.core.contact_map import ContactMap
from acr_des.core.fault import FaultyRobot
from acr_des.core.site import Bore, choose_learned, choose_uniform, learn
from acr_des.core.tunnel import body_cells, lattice_cells
from acr_des.engine.failures import Failures
from acr_des.params import ContactMapParams, Params

if TYPE_CHECKING:
    import simpy

    from acr_des.core.rng import Streams
    from acr_des.engine.records import Records
    from acr_des.engine.robot import Robot
    from acr_des.policies import Policy


@dataclass(frozen=True, slots=True)
class RobotConfig:
    """What a robot reads of the parameters, copied once (``from_params``); shared by every robot."""

    cell_cm: float
    speed_cm_s: float
    hop_jitter: float
    wall_contact_rate: float
    wall_contact_rate_face: float
    give_up_s: float
    wait_limit_s: float  # inf: waits without a bound (wait_limit_s = None, the rule before issue 17)
    rest_s: float
    maneuver_min_s: float
    maneuver_max_s: float
    turn_s: float
    dig_mean_s: float
    dig_success_probability: float
    pellets_per_success: int
    entrance_initial: float
    entrance_step: float
    face_capacity: int
    push_s: float
    push_episodes: bool  # fault_physics.push_contacts == "episode"
    push_force: bool  # fault_physics.push_law == "force"
    push_stalls: bool  # fault_physics.push_timing == "stalls": no advance faster than the pusher's drive
    push_stall_s: float  # the mean stall of push_timing = stalls
    nudge_steps: int  # contact steps of one nudge: fault_physics.nudge_cm in cells, at least one
    body_resistance: float
    robot_hold: float
    follow_steps: int  # cells a pusher drives on after its body, fault_physics.push_follow_cm in cells
    squeeze: bool  # passing == "squeeze"
    compliant: bool  # passing == "compliant"
    still_clock: bool  # wait_clock == "position": the going-home bound reads the time since the last move
    escape_reverse_out: bool
    escape_forward: bool
    escape_backoff: bool
    room_poll_s: float  # nan: a default maneuver (room_poll_s = None, the rule before issue 24)
    misread_probability: float
    position_noise_cm: float
    record_timeline: bool
    # the map a robot keeps (ContactMap's arguments) and when it decays
    contact_map: ContactMapParams
    map_weights: tuple[float, float]
    robot_length_cm: float
    tunnel_length_cm: float
    decay_always: bool
    # derived geometry: body and turning room in cells, time of a lane change
    body_cells: int
    turn_cells: int
    turn_both_lanes: bool
    lane_change_s: float

    @classmethod
    def from_params(cls, p: Params) -> RobotConfig:
        """Return the robots' config for ``p``."""
        cells = body_cells(p.robot_length_cm, p.cell_cm)
        # Turning room: a body turning in place sweeps a disc of its diagonal. If that is wider
        # than a lane, the turn takes both lanes over the diagonal (the paper's tunnel is two
        # robots wide, so it does); the cells are centred on the body.
        diagonal = math.hypot(p.robot_length_cm, p.robot_width_cm)
        fp = p.fault_physics
        return cls(
            cell_cm=p.cell_cm,
            speed_cm_s=p.speed_cm_s,
            hop_jitter=p.hop_jitter,
            wall_contact_rate=p.wall_contact_rate,
            wall_contact_rate_face=p.wall_contact_rate_face,
            give_up_s=p.give_up_s,
            wait_limit_s=math.inf if p.wait_limit_s is None else p.wait_limit_s,
            rest_s=p.rest_s,
            maneuver_min_s=p.maneuver_min_s,
            maneuver_max_s=p.maneuver_max_s,
            turn_s=p.turn_s,
            dig_mean_s=p.dig_mean_s,
            dig_success_probability=p.dig_success_probability,
            pellets_per_success=p.pellets_per_success,
            entrance_initial=p.entrance_initial,
            entrance_step=p.entrance_step,
            face_capacity=p.face_capacity,
            push_s=p.fault_physics.push_s,
            push_episodes=p.fault_physics.push_contacts == "episode",
            push_force=p.fault_physics.push_law == "force",
            push_stalls=fp.push_timing == "stalls",
            push_stall_s=fp.push_stall_s,
            nudge_steps=max(1, round(fp.nudge_cm / p.cell_cm)),
            body_resistance=p.fault_physics.body_resistance,
            robot_hold=fp.body_resistance if fp.robot_hold is None else fp.robot_hold,
            follow_steps=round(fp.push_follow_cm / p.cell_cm),
            squeeze=p.passing == "squeeze",
            compliant=p.passing == "compliant",
            still_clock=p.wait_clock == "position",
            escape_reverse_out=p.escape_reverse_out,
            escape_forward=p.escape_forward,
            escape_backoff=p.escape_backoff,
            room_poll_s=math.nan if p.room_poll_s is None else p.room_poll_s,
            misread_probability=p.sensing.misread_probability,
            position_noise_cm=p.sensing.position_noise_cm,
            record_timeline=p.record_timeline,
            contact_map=p.contact_map,
            map_weights=p.map_weights,
            robot_length_cm=p.robot_length_cm,
            tunnel_length_cm=p.tunnel_length_cm,
            decay_always=p.contact_map.decay_during == "always",
            body_cells=cells,
            turn_cells=max(cells, math.ceil(diagonal / p.cell_cm - 1e-9)),
            turn_both_lanes=diagonal > p.tunnel_width_cm / 2,
            lane_change_s=float(p.lane_change_s),
        )

    def new_map(self, tunnel_length_cm: float | None = None, start_s: float = 0.0) -> ContactMap:
        """Return a robot's map of a tunnel (default length: ``tunnel_length_cm``), decaying from ``start_s``."""
        length = self.tunnel_length_cm if tunnel_length_cm is None else tunnel_length_cm
        return ContactMap(self.contact_map, length, self.robot_length_cm, self.map_weights, start_s)


class World:
    """The state of one replicate shared by its robots: site, bodies, policy, records, counters."""

    def __init__(self, params: Params, env: simpy.Environment, rng: Streams, policy: Policy, records: Records) -> None:
        p = params
        self.params = p
        self.env = env
        self.rng = rng
        self.policy = policy
        self.records = records
        self.config = RobotConfig.from_params(p)
        face_cells = round(p.face_zone_cm / p.cell_cm)
        self.bores: list[Bore] = []
        for k, length in enumerate(p.tunnel_lengths_cm):
            n_cells = lattice_cells(length, p.cell_cm, self.config.body_cells)
            self.bores.append(Bore(k, length, n_cells, n_cells - face_cells))
        self.n_tunnels = len(self.bores)
        self.learned_choice = p.tunnel_choice == "learned"
        self.robots: list[Robot] = []  # by id
        self.faults: list[FaultyRobot] = []  # by index, in the order they appeared
        self.fault_by_code: dict[int, FaultyRobot] = {}
        self.failures = Failures(self)  # engine/failures.py: reads the robots once they are in
        # free runs (engine/freerun.py): on for engine "runs" with jittered hop times; ids asleep per tunnel
        self.free_runs = False
        self.sleeping: list[set[int]] = [set() for _ in self.bores]
        # counters
        self.pellets_dug = 0
        self.acr_activations = 0

    # --- faulty bodies -------------------------------------------------------------------

    def new_fault(self, x_cm: float, theta: float, lane: int, bore: Bore) -> FaultyRobot:
        """Return the next faulty body, at (``x_cm``, ``theta``) in ``lane`` of ``bore`` (not yet placed)."""
        return FaultyRobot.for_params(len(self.faults), x_cm, theta, lane, bore.tunnel, self.params, bore.index)

    def add_fault(self, f: FaultyRobot) -> None:
        """Count a placed faulty body in, by code and in its tunnel, and record its pose."""
        self.faults.append(f)
        self.fault_by_code[f.code] = f
        self.bores[f.tunnel_index].faults.append(f)
        self.records.fault_moved(self.env.now, f)

    # --- the site ------------------------------------------------------------------------

    def start_trip(self, robot: Robot) -> None:
        """Start a robot's trip: pick its tunnel (site stream), then its failure time at the rate (failures stream)."""
        if self.n_tunnels > 1:
            k = (
                choose_learned(robot.q, self.config.entrance_initial, self.n_tunnels, self.rng.site)
                if self.learned_choice
                else choose_uniform(self.n_tunnels, self.rng.site)
            )
            robot.enter_bore(self.bores[k])
        robot.bore.trips += 1
        self.failures.trip_started(robot)

    def end_trip(self, robot: Robot, success: bool) -> None:
        """After a trip: the learned choice moves the robot's q for that tunnel like P_e."""
        if self.learned_choice and self.n_tunnels > 1:
            step = self.config.entrance_step
            learn(robot.q, robot.bore.index, self.config.entrance_initial, step if success else -step)
