"""Contact-response policies: strategy objects that decide, the robot only carries out.

Layer rule: a policy module imports only :mod:`acr_des.policies.base` (and through it
:mod:`acr_des.core.states`) and other policy modules; never SimPy, the engine or the parameters
(``acr_des.params`` reads :data:`REGISTRY` to validate ``policy`` and its ``[policy]`` table;
:func:`make_policy` names ``Params`` in its annotation only, under ``TYPE_CHECKING``).

Every module of this package except ``base`` is imported here, in alphabetical order, and each
class that defines ``name`` registers itself: adding a policy is adding one module. The
policies differ only in whether robots keep a contact map, in when a robot going home pushes,
and (``adaptive_reversal``) in how P_r moves per robot; motion, sensing, reversal and the
physics of contacts are the same engine code for all of them.

| policy            | map | a robot going home pushes on a triggering contact when    |
|-------------------|-----|-----------------------------------------------------------|
| baseline          | no  | never                                                     |
| acr               | yes | u < R_c (the paper's ACR)                                 |
| acr_share         | yes | u < R_c, and robots that touch blend their maps           |
| push_always       | no  | always (ACR without a map: R_c = 1)                       |
| push_fixed        | no  | u < ``policy.probability``                                |
| acr_trips         | yes | u < R_c, the map admitting one contact per type, place    |
|                   |     | and trip (``policy.radius_cm``)                           |
| oracle            | no  | the contact truly was the faulty body (reads ``truth``:   |
|                   |     | an upper bound, NOT implementable on a robot)             |
| adaptive_reversal | no  | never (P_r rises by ``policy.step`` after each robot      |
|                   |     | contact and relaxes back, per robot)                      |

Which contacts trigger reversal and pushing is ``Params.contact_trigger``: ``"robot_sensed"``
(contacts sensed as robot-robot, the paper's figure caption) or ``"any"`` (the pseudo-code's
ContactDetected). A robot going to dig (including one waiting for room at the face) reverses
on a triggering contact with probability P_r; in every other state (digging, turning,
pushing) the response is the default maneuver.

May import: ``acr_des.core.states`` (and the standard library).
"""

from __future__ import annotations

import importlib
import pkgutil
from typing import TYPE_CHECKING

from acr_des.policies.base import REGISTRY, Policy, PolicyConfig, Response, Sensed, knob

if TYPE_CHECKING:
    from acr_des.params import Params

for _module in sorted(m.name for m in pkgutil.iter_modules(__path__)):
    if _module != "base" and not _module.startswith("_"):
        importlib.import_module(f"{__name__}.{_module}")

__all__ = ["REGISTRY", "Policy", "PolicyConfig", "Response", "Sensed", "knob", "make_policy", "names", "policy_class"]


def names() -> tuple[str, ...]:
    """Return the names of every registered policy, in registry order."""
    return tuple(REGISTRY)


def policy_class(name: str) -> type[Policy]:
    """Return the policy class called ``name``; raise KeyError (naming the allowed ones) if there is none."""
    try:
        return REGISTRY[name]
    except (KeyError, TypeError):
        raise KeyError(f"policy = {name!r} is unknown: allowed {', '.join(REGISTRY)}") from None


def make_policy(p: Params) -> Policy:
    """Return the policy ``p.policy`` with its own parameters ``p.policy_config`` and the shared P_r and trigger."""
    return policy_class(p.policy)(p.policy_config, p.reversal_probability, p.contact_trigger == "any")
