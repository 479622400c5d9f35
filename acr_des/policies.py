"""Contact-response policies behind one protocol: Baseline, ACR and ACR with map sharing.

The policies differ only in whether robots keep a contact map, whether a robot going home
answers a sensed robot-robot contact with an active push (with probability R_c), and, for
``acr_share``, whether two robots that touch blend their maps. Everything else (motion,
sensing, reversal, the physics of nudges) is the same code for all of them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol


class Policy(Protocol):
    @property
    def name(self) -> str: ...

    @property
    def uses_map(self) -> bool:
        """Robots keep a contact map (and compute R_c)."""
        ...

    @property
    def shares_maps(self) -> bool:
        """Two active robots that touch blend their maps."""
        ...

    def pushes(self, r_c: float, u: float) -> bool:
        """Given R_c and a U(0, 1) draw, does a robot going home push (Active Contact Response)?"""
        ...


@dataclass(frozen=True)
class Baseline:
    """Passive contact response and reversal only; no contact map."""

    name: str = "baseline"
    uses_map: bool = False
    shares_maps: bool = False

    def pushes(self, r_c: float, u: float) -> bool:
        return False


@dataclass(frozen=True)
class ACR:
    """Active Contact Response: push with probability R_c when going home (Algorithm 2)."""

    name: str = "acr"
    uses_map: bool = True
    shares_maps: bool = False

    def pushes(self, r_c: float, u: float) -> bool:
        return u < r_c


@dataclass(frozen=True)
class ACRShare(ACR):
    """ACR plus local information exchange: robots that touch blend their contact maps."""

    name: str = "acr_share"
    shares_maps: bool = True


POLICIES: dict[str, Policy] = {p.name: p for p in (Baseline(), ACR(), ACRShare())}


def make_policy(name: str) -> Policy:
    try:
        return POLICIES[name]
    except KeyError:
        raise ValueError(f"policy = {name!r} is unknown: allowed {', '.join(POLICIES)}") from None
