"""oracle: pushes only the true faulty body when going home. NOT IMPLEMENTABLE ON A ROBOT.

An upper bound on what discrimination is worth, not a controller: the policy reads the
contact's true type (``truth``, given to it by the engine because the class sets
``needs_truth``), which no robot can sense. It is ACR with a perfect R_c: 1 at a contact with a
faulty body, 0 at one with an active robot or a wall. Everything else is ACR's: the same
trigger (``Params.contact_trigger``: by default only contacts *sensed* as robot-robot can lead
to a push, so a body contact misread as a wall is not pushed, as under ACR), the same reversal
while going to dig, the same physics and cost of a push, no contact map. Against push_always
(which pushes at every triggering contact on the way home) it leaves out exactly the pushes of
active robots and of misread walls; against ACR it replaces R_c by the truth.
"""

from __future__ import annotations

from typing import Any

from acr_des.core.states import State
from acr_des.policies.acr import ACR
from acr_des.policies.base import Response, Sensed

# the engine's name of a contact with a faulty body (acr_des.engine.robot.FAULT; this layer may
# not import the engine, tests/test_discrimination_policies.py checks the two agree)
TRUE_FAULT = "fault"


class Oracle(ACR):
    """Upper bound, not implementable on a robot: push only the true faulty body when going home (R_c = truth)."""

    name = "oracle"
    uses_map = False
    needs_truth = True

    def respond(
        self, memory: Any, now: float, state: State, sensed: Sensed, r_c: float, u: float, truth: str | None = None
    ) -> Response:
        """ACR's choice with R_c = 1 if the contact truly was a faulty body, else 0; ``truth`` is required."""
        if truth is None:
            raise ValueError("policy oracle needs the contact's true type (truth); the engine gives it")
        return super().respond(memory, now, state, sensed, 1.0 if truth == TRUE_FAULT else 0.0, u)
