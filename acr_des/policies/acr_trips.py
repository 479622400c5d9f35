"""acr_trips: ACR whose map counts the trips that met something at a place, not the contacts.

Why this variant. The paper's map cannot tell the faulty body from active robots because
robots queue behind the body: within one trip a robot touches the robot ahead of it again and
again at nearly the same place, and each touch adds W to the same bins, so R_c at a queue is as
high as at the body. What differs is *across* trips: a stationary body is met at the same place
trip after trip, active robots at places that change from trip to trip. So the map here admits
at most one contact of each sensed type per place per trip: a contact enters the map (the
paper's Algorithm 2 update, weights, window, decay) only if the robot has not already mapped a
contact of the same sensed type within ``policy.radius_cm`` of its estimated position on this
trip; otherwise R_c is only read there. The robot needs nothing it does not know: its own trip
count, its odometry estimate and its sensed contact type. The alternative (an active robot
pushed back moves on its own, a body does not) needs the outcome of a push, which the engine's
push physics does not report to the policy; this one needs no change to the physics.

The push rule is ACR's: u < R_c on a triggering contact while going home. The per-robot memory
(:class:`TripMemory`) holds the current trip's number and the positions mapped on it.
"""

from __future__ import annotations

from dataclasses import dataclass

from acr_des.policies.acr import ACR
from acr_des.policies.base import PolicyConfig, Sensed, SensedContact, knob


@dataclass(frozen=True)
class ACRTripsConfig(PolicyConfig):
    """Parameters of ``acr_trips``."""

    radius_cm: float = knob(
        16.0,
        "cm",
        0.0,
        None,
        "acr_trips: a contact is mapped unless one of the same sensed type was mapped this close on the same trip",
        source="judgement",
    )


class TripMemory:
    """One robot's memory: the trip under way and the estimated positions it mapped on it, by sensed type."""

    __slots__ = ("robot", "trip", "wall")

    def __init__(self) -> None:
        self.trip = -1
        self.robot: list[float] = []
        self.wall: list[float] = []


class ACRTrips(ACR):
    """ACR with a map of trips: one contact of each sensed type per place (``radius_cm``) and trip enters the map."""

    name = "acr_trips"
    Config = ACRTripsConfig

    def new_memory(self) -> TripMemory:
        """Return a robot's memory at the start: no trip, nothing mapped."""
        return TripMemory()

    def admit(self, memory: TripMemory, contact: SensedContact) -> bool:
        """Return True (remembering its position) unless one of its sensed type was mapped within radius on its trip."""
        if contact.trip != memory.trip:
            memory.trip = contact.trip
            memory.robot.clear()
            memory.wall.clear()
        seen = memory.robot if contact.sensed is Sensed.ROBOT else memory.wall
        radius: float = self.config.radius_cm  # type: ignore[attr-defined]
        x_cm = contact.x_cm
        for x in seen:
            if abs(x - x_cm) < radius:
                return False
        seen.append(x_cm)
        return True
