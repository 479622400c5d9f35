"""Ablation push_always: ACR without a map, R_c = 1."""

from __future__ import annotations

from acr_des.policies.base import Policy


class PushAlways(Policy):
    """Ablation: ACR without a map, R_c = 1 (every triggering contact on the way home is a push)."""

    name = "push_always"

    def pushes(self, r_c: float, u: float) -> bool:
        """Return True: every triggering contact on the way home is a push."""
        return True
