"""oracle: pushes only the true faulty body when going home. NOT IMPLEMENTABLE ON A ROBOT.

An upper bound on what discrimination is worth, not a controller: the policy reads the
contact's true type (``SensedContact.truth``, filled by the engine because the class sets
``needs_truth``), which no robot can sense. It is ACR with a perfect R_c: a push at a contact
with a faulty body, none at one with an active robot or a wall. Everything else is the
protocol's: the same trigger (``Params.contact_trigger``: by default only contacts *sensed* as
robot-robot can lead to a push, so a body contact misread as a wall is not pushed, as under
ACR), the same reversal while going to dig, the same physics and cost of a push, no contact
map. Against push_always (which pushes at every triggering contact on the way home) it leaves
out exactly the pushes of active robots and of misread walls; against ACR it replaces R_c by the
truth (``u < 1`` always, ``u < 0`` never: the same decisions as ACR given R_c = 1 or 0).
"""

from __future__ import annotations

from typing import Any

from acr_des.policies.base import Policy, SensedContact

# the engine's name of a contact with a faulty body (acr_des.engine.robot.FAULT; this layer may
# not import the engine, tests/test_discrimination_policies.py checks the two agree)
TRUE_FAULT = "fault"


class Oracle(Policy):
    """Upper bound, not implementable on a robot: push only the true faulty body when going home (R_c = truth)."""

    name = "oracle"
    needs_truth = True

    def pushes(self, memory: Any, contact: SensedContact) -> bool:
        """Return True if the contact truly was a faulty body; its ``truth`` is required."""
        if contact.truth is None:
            raise ValueError("policy oracle needs the contact's true type (truth); the engine gives it")
        return contact.truth == TRUE_FAULT
