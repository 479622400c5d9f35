"""Contact-response policies: strategy objects that decide, the robot only carries out.

Every policy answers one question, :meth:`Policy.respond`: given the robot's state, what its
sensors said it touched, R_c (NaN without a map) and one U(0, 1) draw, which response
(Algorithm 2)? The policies differ only in whether robots keep a contact map and in when a
robot going home pushes; motion, sensing, reversal and the physics of contacts are the same
code for all of them.

| policy       | map | a robot going home pushes on a triggering contact when |
|--------------|-----|--------------------------------------------------------|
| baseline     | no  | never                                                  |
| acr          | yes | u < R_c (the paper's ACR)                              |
| acr_share    | yes | u < R_c, and robots that touch blend their maps        |
| push_always  | no  | always (ACR without a map: R_c = 1)                    |
| push_fixed   | no  | u < ``fixed_push_probability``                         |

Which contacts trigger reversal and pushing is ``Params.contact_trigger``: ``"robot_sensed"``
(contacts sensed as robot-robot, the paper's figure caption) or ``"any"`` (the pseudo-code's
ContactDetected). A robot going to dig (including one waiting for room at the face) reverses
on a triggering contact with probability P_r; in every other state (digging, turning,
pushing) the response is the default maneuver.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from acr_des.params import Params
from acr_des.states import State


class Response(Enum):
    """What a robot does about one sensed contact (the ``response`` column of the contacts table)."""

    PASSIVE = "passive"  # the default maneuver (Passive Contact Response)
    REVERSAL = "reversal"  # give up the trip and go home (Reversal Behavior)
    ACTIVE = "acr"  # push whatever is in front toward home (Active Contact Response)


class Sensed(Enum):
    """What the robot's sensors said it touched: another robot or the wall."""

    ROBOT = "robot"
    WALL = "wall"


@dataclass(frozen=True)
class Policy:
    """Base strategy: reversal while going to dig, never a push. Subclasses override :meth:`pushes`."""

    reversal_probability: float = 0.36
    trigger_any: bool = False  # Params.contact_trigger == "any"
    name: str = "policy"
    uses_map: bool = False
    shares_maps: bool = False

    def pushes(self, r_c: float, u: float) -> bool:
        """Return True if a robot going home pushes, given R_c and a U(0, 1) draw ``u`` (here: never)."""
        return False

    def respond(self, state: State, sensed: Sensed, r_c: float, u: float) -> Response:
        """Algorithm 2's choice for one sensed contact. Pure: the same inputs, the same answer."""
        if sensed is Sensed.ROBOT or self.trigger_any:
            if state == State.GOING_TO_DIG:
                return Response.REVERSAL if u < self.reversal_probability else Response.PASSIVE
            if state == State.GOING_HOME and self.pushes(r_c, u):
                return Response.ACTIVE
        return Response.PASSIVE


@dataclass(frozen=True)
class Baseline(Policy):
    """Passive contact response and reversal only; no contact map."""

    name: str = "baseline"


@dataclass(frozen=True)
class ACR(Policy):
    """Active Contact Response: push with probability R_c when going home (Algorithm 2)."""

    name: str = "acr"
    uses_map: bool = True

    def pushes(self, r_c: float, u: float) -> bool:
        """Return True (a push) when the draw ``u`` falls below R_c."""
        return u < r_c


@dataclass(frozen=True)
class ACRShare(ACR):
    """ACR plus local information exchange: robots that touch blend their contact maps."""

    name: str = "acr_share"
    shares_maps: bool = True


@dataclass(frozen=True)
class PushAlways(Policy):
    """Ablation: ACR without a map, R_c = 1 (every triggering contact on the way home is a push)."""

    name: str = "push_always"

    def pushes(self, r_c: float, u: float) -> bool:
        """Return True: every triggering contact on the way home is a push."""
        return True


@dataclass(frozen=True)
class PushFixed(Policy):
    """Ablation: pushes with a constant probability, no map."""

    name: str = "push_fixed"
    probability: float = 0.69

    def pushes(self, r_c: float, u: float) -> bool:
        """Return True (a push) when the draw ``u`` falls below the fixed probability."""
        return u < self.probability


POLICY_TYPES: dict[str, type[Policy]] = {cls().name: cls for cls in (Baseline, ACR, ACRShare, PushAlways, PushFixed)}


def make_policy(p: Params | str) -> Policy:
    """Return the policy ``p.policy`` configured from ``p`` (a bare name uses the default parameters)."""
    params = Params(policy=p) if isinstance(p, str) else p
    try:
        cls = POLICY_TYPES[params.policy]
    except KeyError:
        raise ValueError(f"policy = {params.policy!r} is unknown: allowed {', '.join(POLICY_TYPES)}") from None
    kw: dict[str, object] = {
        "reversal_probability": params.reversal_probability,
        "trigger_any": params.contact_trigger == "any",
    }
    if cls is PushFixed:
        kw["probability"] = params.fixed_push_probability
    return cls(**kw)  # type: ignore[arg-type]
