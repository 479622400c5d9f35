"""Ablation push_fixed: pushes with a constant probability, no map."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from acr_des.policies.base import Policy, PolicyConfig, SensedContact, knob

# R_c after one robot-robot contact on an empty map with the default sensor (w_r = 1 - 0.1, W = 1):
# acr_des.params.one_contact_r_c(0.9, 1.0), written out so that this layer needs no import of
# the parameters; tests/test_contact_map_paper.py checks the two are equal to the last bit
ONE_CONTACT_R_C = 0.6899744811276125


@dataclass(frozen=True)
class PushFixedConfig(PolicyConfig):
    """Parameters of ``push_fixed``."""

    probability: float = knob(
        ONE_CONTACT_R_C,
        "",
        0.0,
        1.0,
        "push_fixed: push probability (default: R_c after one robot contact on an empty map)",
        source="judgement",
    )


class PushFixed(Policy):
    """Ablation: pushes with a constant probability, no map."""

    name = "push_fixed"
    Config = PushFixedConfig
    legacy_keys = {"fixed_push_probability": "probability"}

    def pushes(self, memory: Any, contact: SensedContact) -> bool:
        """Return True (a push) when the draw ``u`` falls below the fixed probability."""
        return contact.u < self.config.probability  # type: ignore[attr-defined, no-any-return]
