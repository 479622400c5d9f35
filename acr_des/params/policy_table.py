"""The ``[policy]`` table: the chosen policy's name and its own parameters, and the old flat keys.

The policies are :data:`acr_des.policies.REGISTRY` (the one list of them); each policy's
parameters are its ``Config`` dataclass, addressed as ``policy.<parameter>``. Scenarios and
sweep folders written before the table existed used flat keys (``fixed_push_probability``):
they are moved into the table on reading, and refused with a one-line note in overrides.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import fields
from typing import Any

from acr_des.errors import ParamError, brief
from acr_des.params.fields import _check_fields, _reject_unknown
from acr_des.policies import REGISTRY, PolicyConfig, policy_class

DEFAULT_POLICY = "acr"


def resolve_policy(name: Any, config: Any) -> tuple[str, PolicyConfig]:
    """Return (policy name, its Config) from ``Params.policy`` and ``Params.policy_config`` as given; check both.

    ``name`` may be the ``[policy]`` table (its name and parameters); ``config`` None (the
    policy's defaults), a table of its parameters, or its Config.
    """
    if isinstance(name, Mapping):  # {"name": "push_fixed", "probability": 0.3}, the [policy] table
        table = dict(name)
        if "name" not in table:
            raise ParamError(f"policy: the [policy] table needs a name: one of {', '.join(REGISTRY)}")
        if config is not None:
            raise ParamError("policy: give a policy's parameters in its [policy] table or as policy_config, not both")
        name, config = table.pop("name"), table
    if not isinstance(name, str):
        raise ParamError(f"policy = {brief(name)} is unknown: allowed {', '.join(REGISTRY)}")
    try:
        cls = policy_class(name)
    except KeyError as e:
        raise ParamError(e.args[0]) from None
    if config is None:
        config = cls.Config()
    elif isinstance(config, Mapping):
        known = {f.name for f in fields(cls.Config)}
        for key in config:
            owners = [n for n, c in REGISTRY.items() if key in {f.name for f in fields(c.Config)}]
            if key not in known and owners:
                takes = ", ".join(f"policy.{k}" for k in sorted(known)) or "none"
                raise ParamError(
                    f"policy.{key} is a parameter of {', '.join(owners)}, not of policy {name} (which takes {takes})"
                )
        _reject_unknown(config, known, "policy.")
        config = cls.Config(**config)
    elif type(config) is not cls.Config:
        raise ParamError(
            f"policy_config = {brief(config)} is not the parameters of policy {name} ({cls.Config.__name__})"
        )
    _check_fields(config, prefix="policy.")
    return name, config


def _override_policy(d: dict[str, Any], tail: str, value: Any) -> None:
    """Apply one override of the policy (``policy``, ``policy.name`` or ``policy.<parameter>``) to ``d``."""
    table = d["policy"]
    if tail in ("", "name") and not isinstance(value, Mapping):
        if value != table["name"]:  # another policy: its own parameters, at their defaults
            d["policy"] = {"name": value}
    elif tail == "" and isinstance(value, Mapping):
        d["policy"] = dict(value) if value.get("name", table["name"]) != table["name"] else {**table, **value}
    elif tail:
        table[tail] = value  # Params checks the name against the chosen policy's parameters
    else:
        raise ParamError(f"policy = {brief(value)} must be a policy name or a [policy] table")


def _legacy_policy_keys() -> dict[str, tuple[str, str]]:
    """Old flat keys of a policy's parameters -> (policy, its parameter now), from the registry."""
    return {old: (cls.name, new) for cls in REGISTRY.values() for old, new in cls.legacy_keys.items()}


def _reject_legacy_policy_key(key: str) -> None:
    """Raise a one-line ParamError saying where an old flat policy parameter went."""
    moved = _legacy_policy_keys().get(key)
    if moved:
        pol, new = moved
        raise ParamError(
            f"{key} is now policy.{new}, a parameter of policy {pol} in its [policy] table "
            f"(set policy.{new}, e.g. --set policy.{new}=...)"
        )


def _move_legacy_policy_keys(d: dict[str, Any]) -> None:
    """Read a scenario or sweep folder written before the [policy] table, in place.

    An old flat key (``fixed_push_probability``, ``share_weight``) becomes the parameter of
    its policy when that policy is chosen and is dropped otherwise (it had no effect then).
    """
    for old, (pol, new) in _legacy_policy_keys().items():
        if old not in d:
            continue
        value = d.pop(old)
        chosen = d.get("policy", DEFAULT_POLICY)
        name = chosen.get("name") if isinstance(chosen, Mapping) else chosen
        if name == pol:
            table = dict(chosen) if isinstance(chosen, Mapping) else {"name": name}
            table.setdefault(new, value)
            d["policy"] = table
