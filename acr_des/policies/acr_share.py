"""ACR with local information exchange: robots that touch blend their contact maps."""

from __future__ import annotations

from dataclasses import dataclass

from acr_des.policies.acr import ACR
from acr_des.policies.base import PolicyConfig, knob


@dataclass(frozen=True)
class ACRShareConfig(PolicyConfig):
    """Parameters of ``acr_share``."""

    share_weight: float = knob(
        0.5, "", 0.0, 1.0, "acr_share: weight of the other robot's map in the blend", source="judgement"
    )


class ACRShare(ACR):
    """ACR plus local information exchange: robots that touch blend their contact maps."""

    name = "acr_share"
    Config = ACRShareConfig
    shares_maps = True
    legacy_keys = {"share_weight": "share_weight"}

    @property
    def blend_weight(self) -> float:
        """The configured ``share_weight``."""
        return self.config.share_weight  # type: ignore[attr-defined, no-any-return]
