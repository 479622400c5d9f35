"""Contact-response policies: strategy objects that decide, the robot only carries out.

Layer rule: a policy module imports only :mod:`acr_des.policies.base` (and through it
:mod:`acr_des.core.states`) and other policy modules; never SimPy, the engine or the parameters
(``acr_des.params`` reads :data:`REGISTRY` to validate ``policy`` and its ``[policy]`` table;
:func:`make_policy` names ``Params`` in its annotation only, under ``TYPE_CHECKING``).

Every module of this package except ``base`` is imported here, in alphabetical order, and each
class that defines ``name`` registers itself: adding a policy is adding one module (and its
test). Policies differ in whether robots keep a contact map, in which contacts enter it
(``admit``), in when a robot going home pushes (``pushes``) and in how P_r moves (what they
learn per robot, ``observe``), each from the one contact record (``SensedContact``); motion,
sensing, reversal and the physics of contacts are the same engine code for all of them. The
table of every policy (its map, its ``policy.*`` parameters, its class's first docstring line)
is generated into docs/model.md from :data:`REGISTRY` (``python -m acr_des.params.docgen``), so
it cannot fall behind; each module's docstring says why the policy exists and what it reads.

Which contacts trigger reversal and pushing is ``Params.contact_trigger``: ``"robot_sensed"``
(contacts sensed as robot-robot, the paper's figure caption) or ``"any"`` (the pseudo-code's
ContactDetected). A robot going to dig (including one waiting for room at the face) reverses
on a triggering contact with probability P_r; in every other state (digging, turning,
pushing) the response is the default maneuver.
"""

from __future__ import annotations

import importlib
import pkgutil
from typing import TYPE_CHECKING

from acr_des.policies.base import KNOBS, REGISTRY, Policy, PolicyConfig, Response, Sensed, SensedContact, knob

if TYPE_CHECKING:
    from acr_des.params import Params

for _module in sorted(m.name for m in pkgutil.iter_modules(__path__)):
    if _module != "base" and not _module.startswith("_"):
        importlib.import_module(f"{__name__}.{_module}")

__all__ = [
    "KNOBS",
    "REGISTRY",
    "Policy",
    "PolicyConfig",
    "Response",
    "Sensed",
    "SensedContact",
    "knob",
    "make_policy",
    "names",
    "policy_class",
]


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
