"""Ablation push_always: ACR without a map, R_c = 1."""

from __future__ import annotations

from typing import Any

from acr_des.policies.base import Policy, SensedContact


class PushAlways(Policy):
    """Ablation: ACR without a map, R_c = 1 (every triggering contact on the way home is a push)."""

    name = "push_always"

    def pushes(self, memory: Any, contact: SensedContact) -> bool:
        """Return True: every triggering contact on the way home is a push."""
        return True
