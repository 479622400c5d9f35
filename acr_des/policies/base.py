"""The policy protocol: what a contact-response strategy is, and the one registry of them.

Every sensed contact reaches the policy as one frozen record, :class:`SensedContact`: the time,
the robot's state, what its sensors said it touched, R_c (NaN without a map), the U(0, 1) draw
for the decision, the estimated position, the lane and the trip number, all things the robot
knows. Every hook takes it: :meth:`Policy.admit` (does the contact enter the robot's contact
map? asked before the map is updated, so ``r_c`` is NaN there), :meth:`Policy.respond` (which
response, Algorithm 2?) and, after the response, :meth:`Policy.observe` (learn from it). A
policy that adapts per robot keeps what it learns in the memory it made for that robot
(:meth:`Policy.new_memory`), not in a slot of the robot. So a policy that needs where or when a
robot was hit is one module: nothing in the engine changes for it.

``SensedContact.truth``, what the contact really was (``"wall"``, ``"robot"`` or ``"fault"``),
is filled only for a policy whose class sets ``needs_truth``; every other policy gets ``None``.
**No implementable policy may read it**: a robot cannot know it. Only ``oracle`` (an upper bound
on what discrimination is worth) sets it (tests/test_discrimination_policies.py).

A policy class is registered by being defined with a class attribute ``name``
(``__init_subclass__``): :data:`REGISTRY` maps names to classes in the order the modules of
this package are imported (alphabetical), and it is the only list of policies there is. Its
parameters are a frozen dataclass ``Config`` whose fields carry the same metadata as
``Params``' fields (:func:`knob`: unit, range, meaning, source), validated and listed by
``acr_des.params`` as ``policy.<field>``; a field name means one thing, so two policies that
define the same name are an error at definition (:data:`KNOBS`). Which contacts trigger
reversal and pushing (``Params.contact_trigger``) and P_r (``Params.reversal_probability``) are
shared by every policy.

This module imports only :mod:`acr_des.core.states`: ``acr_des.params`` reads the registry.
"""

from __future__ import annotations

from dataclasses import Field, dataclass, field, fields
from enum import Enum
from typing import Any, ClassVar, NamedTuple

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


class SensedContact(NamedTuple):
    """One sensed contact as the robot knows it: what every policy hook is given.

    A named tuple, not a frozen dataclass: one is made per contact (two for a map-keeping policy,
    before and after the map), and a named tuple of these nine fields costs about 1.2 us to make
    against 5.7 us for a frozen slotted dataclass (timeit, this machine); its fields read in C.
    """

    t: float  # when (s)
    state: State  # the robot's state when it sensed the contact
    sensed: Sensed  # what its sensors said it touched
    r_c: float  # R_c at the estimated position after mapping (NaN without a map, and in admit)
    u: float  # the U(0, 1) draw of the decision (reversal or push)
    x_cm: float  # the estimated position along the tunnel (odometry plus position noise)
    lane: int  # the robot's lane
    trip: int  # the robot's trip number (1 on its first trip)
    truth: str | None = None  # what it really was: only for a policy with needs_truth, else None


SOURCES = ("paper", "calibrated", "judgement")  # as acr_des.params.SOURCES


def knob(default: float, unit: str, lo: float | None, hi: float | None, doc: str, *, source: str, **flags: bool) -> Any:
    """Return a dataclass field of a policy's ``Config``: unit, range [lo, hi], meaning, source.

    The metadata is the form ``acr_des.params`` validates and documents every parameter with
    (``acr_des.params.fields._p``). ``flags``: ``open_lo`` (the range is (lo, hi]) and
    ``unitless`` (a count or weight outside [0, 1] that has no unit on purpose).
    """
    assert source in SOURCES and set(flags) <= {"open_lo", "unitless"}, (source, flags)
    assert not (flags.get("unitless") and unit), "a unitless knob has no unit"
    meta: dict[str, Any] = {"unit": unit, "lo": lo, "hi": hi, "open_lo": flags.get("open_lo", False)}
    meta.update(doc=doc, source=source)
    if flags.get("unitless"):
        meta["unitless"] = True
    return field(default=default, metadata=meta)


@dataclass(frozen=True)
class PolicyConfig:
    """A policy's own parameters (none here). Subclass it with :func:`knob` fields."""


REGISTRY: dict[str, type[Policy]] = {}
# policy.<knob> -> (the policy that defined it, its field): a knob name has one meaning and one
# row in ``acr-des params``; a subclass that keeps its parent's Config shares the same fields
KNOBS: dict[str, tuple[str, Field[Any]]] = {}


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
    # the contacts it is given carry their true type: not implementable on a robot (oracle only)
    needs_truth: ClassVar[bool] = False
    # old flat Params keys (before the [policy] table) -> the Config field they became
    legacy_keys: ClassVar[dict[str, str]] = {}

    def __init_subclass__(cls, **kwargs: Any) -> None:
        """Register a class that defines ``name`` in :data:`REGISTRY` (a name is taken once, a knob name too)."""
        super().__init_subclass__(**kwargs)
        name = cls.__dict__.get("name")
        if name is None:
            return
        if name in REGISTRY:
            raise TypeError(f"policy {name!r} is defined twice ({REGISTRY[name].__qualname__}, {cls.__qualname__})")
        knobs = fields(cls.Config)
        for f in knobs:  # all checked before anything is registered: a refused class leaves no trace
            owner, known = KNOBS.get(f.name, (name, f))
            if known is not f:
                raise TypeError(
                    f"policy {name!r}: knob policy.{f.name} is already a knob of policy {owner!r} "
                    "(a knob name has one meaning and one row in acr-des params: name it differently)"
                )
        for f in knobs:
            KNOBS.setdefault(f.name, (name, f))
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

    def admit(self, memory: Any, contact: SensedContact) -> bool:
        """Return True if ``contact`` enters the robot's contact map (here: always).

        Asked only of a policy with ``uses_map``, before the map is updated (``contact.r_c`` is
        NaN); a contact left out still gets R_c read at its place. It may remember the contact.
        """
        return True

    def observe(self, memory: Any, contact: SensedContact, response: Response) -> None:
        """Learn from one sensed contact after responding to it (here: nothing)."""

    def reversal_probability_now(self, memory: Any, now: float) -> float:
        """Return P_r for a robot with ``memory`` at ``now`` (here: the fixed P_r)."""
        return self.reversal_probability

    def pushes(self, memory: Any, contact: SensedContact) -> bool:
        """Return True if a robot going home pushes on this triggering contact (here: never)."""
        return False

    def respond(self, memory: Any, contact: SensedContact) -> Response:
        """Algorithm 2's choice for one sensed contact. Pure: the same inputs, the same answer.

        A triggering contact (one sensed as robot-robot, or any with ``trigger_any``) makes a
        robot going to dig reverse with probability P_r and a robot going home push if
        :meth:`pushes` says so; everything else is the default maneuver.
        """
        if contact.sensed is Sensed.ROBOT or self.trigger_any:
            state = contact.state
            if state == State.GOING_TO_DIG:
                p_r = self.reversal_probability_now(memory, contact.t)
                return Response.REVERSAL if contact.u < p_r else Response.PASSIVE
            if state == State.GOING_HOME and self.pushes(memory, contact):
                return Response.ACTIVE
        return Response.PASSIVE
