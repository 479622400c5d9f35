"""The policy protocol: what a contact-response strategy is, and the one registry of them.

Every policy answers one question, :meth:`Policy.respond`: given the robot's memory, the time,
its state, what its sensors said it touched, R_c (NaN without a map) and one U(0, 1) draw,
which response (Algorithm 2)? After the response the robot tells the policy what happened
(:meth:`Policy.observe`), so a policy that adapts per robot keeps what it learns in the memory
it made for that robot (:meth:`Policy.new_memory`), not in a slot of the robot.

A policy class is registered by being defined with a class attribute ``name``
(``__init_subclass__``): :data:`REGISTRY` maps names to classes in the order the modules of
this package are imported (alphabetical), and it is the only list of policies there is. Its
parameters are a frozen dataclass ``Config`` whose fields carry the same metadata as
``Params``' fields (:func:`knob`: unit, range, meaning, source), validated and listed by
``acr_des.params`` as ``policy.<field>``. Which contacts trigger reversal and pushing
(``Params.contact_trigger``) and P_r (``Params.reversal_probability``) are shared by every policy.

Two hooks exist for the policies beyond the paper, each behind a class flag the engine reads:

- ``filters_map``: the policy decides, per contact, whether it enters the robot's contact map
  (:meth:`Policy.admit`, given the robot's trip number and the estimated position, both known
  to the robot); a contact left out still gets R_c read at its place. ``acr_trips`` uses it.
- ``needs_truth``: the policy's :meth:`Policy.respond` receives ``truth``, what the contact
  really was (``"wall"``, ``"robot"`` or ``"fault"``). **No implementable policy may read it**:
  a robot cannot know it. Only ``oracle`` (an upper bound on what discrimination is worth)
  sets the flag; every other policy gets ``truth = None`` (tests/test_discrimination_policies.py).

This module imports only :mod:`acr_des.core.states`: ``acr_des.params`` reads the registry.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Any, ClassVar

from acr_des.core.states import State


class Response(Enum):
    """What a robot does about one sensed contact (the ``response`` column of the contacts table)."""

    PASSIVE = "passive"  # the default maneuver (Passive Contact Response)
    REVERSAL = "reversal"  # give up the trip and go home (Reversal Behavior)
    ACTIVE = "acr"  # push whatever is in front toward home (Active Contact Response)


class Sensed(Enum):
    """What the robot's sensors said it touched: another robot or the wall."""

    ROBOT = "robot"
    WALL = "wall"


SOURCES = ("paper", "calibrated", "judgement")  # as acr_des.params.SOURCES


def knob(
    default: float, unit: str, lo: float | None, hi: float | None, doc: str, *, source: str, open_lo: bool = False
) -> Any:
    """Return a dataclass field of a policy's ``Config``: unit, range [lo, hi] ((lo, hi] if open_lo), meaning, source.

    The metadata is the form ``acr_des.params`` validates and documents every parameter with.
    """
    assert source in SOURCES, source
    meta = {"unit": unit, "lo": lo, "hi": hi, "open_lo": open_lo, "doc": doc, "source": source}
    return field(default=default, metadata=meta)


@dataclass(frozen=True)
class PolicyConfig:
    """A policy's own parameters (none here). Subclass it with :func:`knob` fields."""


REGISTRY: dict[str, type[Policy]] = {}


@dataclass(frozen=True)
class Policy:
    """Base strategy: reversal while going to dig, never a push. Subclasses override :meth:`pushes`.

    Parameters
    ----------
    config
        The policy's own parameters (an instance of its ``Config``).
    reversal_probability
        P_r, the chance of giving up on a triggering contact while going to dig.
    trigger_any
        True if every contact triggers (``Params.contact_trigger == "any"``), else only the
        contacts sensed as robot-robot.
    """

    config: PolicyConfig
    reversal_probability: float
    trigger_any: bool = False

    name: ClassVar[str]
    Config: ClassVar[type[PolicyConfig]] = PolicyConfig
    uses_map: ClassVar[bool] = False  # robots keep a contact map (R_c is finite)
    shares_maps: ClassVar[bool] = False  # robots that touch blend their maps (weight: blend_weight)
    filters_map: ClassVar[bool] = False  # admit() decides which contacts enter the map
    # respond() receives the contact's true type: not implementable on a robot (oracle only)
    needs_truth: ClassVar[bool] = False
    # old flat Params keys (before the [policy] table) -> the Config field they became
    legacy_keys: ClassVar[dict[str, str]] = {}

    def __init_subclass__(cls, **kwargs: Any) -> None:
        """Register a class that defines ``name`` in :data:`REGISTRY` (a name is taken once)."""
        super().__init_subclass__(**kwargs)
        name = cls.__dict__.get("name")
        if name is None:
            return
        if name in REGISTRY:
            raise TypeError(f"policy {name!r} is defined twice ({REGISTRY[name].__qualname__}, {cls.__qualname__})")
        REGISTRY[name] = cls

    def __post_init__(self) -> None:
        """Check that ``config`` is this policy's ``Config``."""
        if type(self.config) is not self.Config:
            raise TypeError(f"policy {self.name}: config must be {self.Config.__name__}, got {self.config!r}")

    @property
    def blend_weight(self) -> float:
        """Weight of the other robot's map when two robots that touch blend maps (``shares_maps``)."""
        return 0.0

    def new_memory(self) -> Any:
        """Return a fresh per-robot memory (None: this policy remembers nothing)."""
        return None

    def observe(self, memory: Any, now: float, sensed: Sensed, response: Response) -> None:
        """Learn from one sensed contact after responding to it (here: nothing)."""

    def admit(self, memory: Any, trip: int, x_cm: float, sensed: Sensed) -> bool:
        """Return True if a contact sensed at estimated ``x_cm`` on trip ``trip`` enters the map (here: always).

        Read only for a policy with ``filters_map``; it may remember the contact in ``memory``.
        """
        return True

    def reversal_probability_now(self, memory: Any, now: float) -> float:
        """Return P_r for a robot with ``memory`` at ``now`` (here: the fixed P_r)."""
        return self.reversal_probability

    def pushes(self, r_c: float, u: float) -> bool:
        """Return True if a robot going home pushes, given R_c and a U(0, 1) draw ``u`` (here: never)."""
        return False

    def respond(
        self, memory: Any, now: float, state: State, sensed: Sensed, r_c: float, u: float, truth: str | None = None
    ) -> Response:
        """Algorithm 2's choice for one sensed contact. Pure: the same inputs, the same answer.

        ``truth`` (the contact's true type) is given only to a policy with ``needs_truth`` and
        is ignored here: no implementable policy may read it.
        """
        if sensed is Sensed.ROBOT or self.trigger_any:
            if state == State.GOING_TO_DIG:
                p_r = self.reversal_probability_now(memory, now)
                return Response.REVERSAL if u < p_r else Response.PASSIVE
            if state == State.GOING_HOME and self.pushes(r_c, u):
                return Response.ACTIVE
        return Response.PASSIVE
