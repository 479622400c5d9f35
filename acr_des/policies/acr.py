"""ACR: Active Contact Response, the paper's policy (Algorithm 2)."""

from __future__ import annotations

from typing import Any

from acr_des.policies.base import Policy, SensedContact


class ACR(Policy):
    """Active Contact Response: push with probability R_c when going home (Algorithm 2)."""

    name = "acr"
    uses_map = True

    def pushes(self, memory: Any, contact: SensedContact) -> bool:
        """Return True (a push) when the draw ``u`` falls below R_c."""
        return contact.u < contact.r_c
