"""adaptive_reversal: P_r that rises after robot contacts and relaxes back, per robot; no map, no push.

Each robot keeps its own excess of P_r over the base ``Params.reversal_probability`` in its
policy memory. After every contact it senses as robot-robot the excess grows by
``policy.step`` (P_r never above 1); between contacts it halves every ``policy.half_life_s``
seconds, so a robot that has met others lately gives up sooner and one left alone returns to
the paper's P_r. With ``step = 0`` the policy is the Baseline, draw for draw.

    P_r(t) = min(1, P_r0 + e * 2^(-(t - t_e) / half_life_s)),  e the excess set at time t_e.

The contact that raises P_r is answered with the P_r before it (respond, then observe).
"""

from __future__ import annotations

from dataclasses import dataclass

from acr_des.policies.base import Policy, PolicyConfig, Response, Sensed, SensedContact, knob


@dataclass(frozen=True)
class AdaptiveReversalConfig(PolicyConfig):
    """Parameters of ``adaptive_reversal``."""

    step: float = knob(
        0.1, "", 0.0, 1.0, "adaptive_reversal: rise of P_r after each robot-sensed contact", source="judgement"
    )
    half_life_s: float = knob(
        60.0,
        "s",
        0.0,
        None,
        "adaptive_reversal: time in which P_r's rise above its base halves",
        source="judgement",
        open_lo=True,
    )


class ReversalMemory:
    """One robot's memory: its excess of P_r over the base, as set at time ``t``."""

    __slots__ = ("excess", "t")

    def __init__(self, excess: float = 0.0, t: float = 0.0) -> None:
        self.excess = excess
        self.t = t


class AdaptiveReversal(Policy):
    """Reversal with a per-robot P_r that rises by ``step`` per robot contact and decays with ``half_life_s``."""

    name = "adaptive_reversal"
    Config = AdaptiveReversalConfig

    def new_memory(self) -> ReversalMemory:
        """Return a robot's memory at the start: no excess."""
        return ReversalMemory()

    def excess(self, memory: ReversalMemory, now: float) -> float:
        """Return the robot's excess of P_r over the base at ``now``, decayed since it was set."""
        if memory.excess == 0.0:
            return 0.0
        half_life: float = self.config.half_life_s  # type: ignore[attr-defined]
        return memory.excess * 2.0 ** (-(now - memory.t) / half_life)

    def reversal_probability_now(self, memory: ReversalMemory, now: float) -> float:
        """Return P_r0 + the decayed excess, at most 1."""
        return min(1.0, self.reversal_probability + self.excess(memory, now))

    def observe(self, memory: ReversalMemory, contact: SensedContact, response: Response) -> None:
        """After a contact sensed as robot-robot: the excess (decayed to its time) plus ``step``, P_r at most 1."""
        if contact.sensed is not Sensed.ROBOT:
            return
        step: float = self.config.step  # type: ignore[attr-defined]
        memory.excess = min(self.excess(memory, contact.t) + step, 1.0 - self.reversal_probability)
        memory.t = contact.t
