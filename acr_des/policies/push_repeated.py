"""push_repeated: push on the way home only at the k-th robot-sensed contact at one place within one trip.

Why this rule. A stationary body stays where it is, so a robot that keeps running into
something at the same place on one trip is likely stuck behind it; a robot that meets another
once, at a place it has not met anything before, is likely passing a moving robot. So a robot
going home pushes on a triggering contact only if this contact makes at least ``policy.k``
contacts sensed as robot-robot within ``policy.place_radius_cm`` of its estimated position on
this trip (this one included, if it is sensed as robot-robot); otherwise it maneuvers. Contacts
in every state count (going to dig, digging, turning, going home, pushing); a new trip starts
from none. No map and no draw: the push is decided by the count alone (with ``k = 1`` the policy
is push_always, draw for draw; reversal while going to dig is every policy's).

It reads only what the robot knows, all from the contact record: its trip number, its estimated
position and its sensed type. The per-robot memory (:class:`PlaceMemory`) holds the current
trip's number and the estimated positions of its robot-sensed contacts on it.
"""

from __future__ import annotations

from dataclasses import dataclass

from acr_des.policies.base import Policy, PolicyConfig, Response, Sensed, SensedContact, knob


@dataclass(frozen=True)
class PushRepeatedConfig(PolicyConfig):
    """Parameters of ``push_repeated``."""

    k: int = knob(
        2,
        "",
        1,
        None,
        "push_repeated: robot-sensed contacts at one place within one trip before a robot going home pushes",
        source="judgement",
        unitless=True,
    )
    place_radius_cm: float = knob(
        16.0,
        "cm",
        0.0,
        None,
        "push_repeated: contacts at most this far apart (estimated positions) are at one place",
        source="judgement",
    )


class PlaceMemory:
    """One robot's memory: the trip under way and the estimated positions of its robot-sensed contacts on it."""

    __slots__ = ("positions", "trip")

    def __init__(self) -> None:
        self.trip = -1
        self.positions: list[float] = []


class PushRepeated(Policy):
    """Push on the way home only at the k-th robot-sensed contact within ``place_radius_cm`` on one trip."""

    name = "push_repeated"
    Config = PushRepeatedConfig

    def new_memory(self) -> PlaceMemory:
        """Return a robot's memory at the start: no trip, no contact."""
        return PlaceMemory()

    def pushes(self, memory: PlaceMemory, contact: SensedContact) -> bool:
        """Return True if this contact makes ``k`` robot-sensed contacts at its place on its trip."""
        radius: float = self.config.place_radius_cm  # type: ignore[attr-defined]
        n = 1 if contact.sensed is Sensed.ROBOT else 0
        if contact.trip == memory.trip:
            n += sum(1 for x in memory.positions if abs(x - contact.x_cm) <= radius)
        return n >= self.config.k  # type: ignore[attr-defined, no-any-return]

    def observe(self, memory: PlaceMemory, contact: SensedContact, response: Response) -> None:
        """Remember the estimated position of a robot-sensed contact; a new trip forgets the last one's."""
        if contact.trip != memory.trip:
            memory.trip = contact.trip
            memory.positions.clear()
        if contact.sensed is Sensed.ROBOT:
            memory.positions.append(contact.x_cm)
