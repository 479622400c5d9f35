"""Baseline: passive contact response and reversal only; no contact map."""

from __future__ import annotations

from acr_des.policies.base import Policy


class Baseline(Policy):
    """Passive contact response and reversal only; no contact map."""

    name = "baseline"
