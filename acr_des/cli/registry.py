"""The policy names the command line, the app and the notebook offer, read in this one place.

Until the policy registry (``acr_des.policies``) lands they come from
``acr_des.params.POLICY_NAMES``; switching is the one import line below.
"""

from __future__ import annotations

from acr_des.params import POLICY_NAMES


def policy_names() -> tuple[str, ...]:
    """Every policy a run can use, in the registry's order."""
    return tuple(POLICY_NAMES)
