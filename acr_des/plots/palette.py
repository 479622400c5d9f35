"""The one palette: every policy keeps its colour and label in every figure.

Baseline is orange and ACR teal; ACR with map sharing is purple. The two push ablations of
ACR have hues of their own, a blue (push at every contact) and a magenta (push with a fixed
probability): in a panel where ACR and both ablations lie close together (the failure-rate
figure), three shades of one teal could not be told apart. They are ACR's kin in marker and line
style instead (dashed and dotted). ACR with a map of trips is an olive green, and the oracle (an
upper bound, not a robot) black. A policy not listed gets a colour from a fixed list chosen by a
hash of its name, so it too keeps its colour from figure to figure.
"""

from __future__ import annotations

import zlib
from collections.abc import Iterable, Sequence
from typing import Any

import pandas as pd

POLICY_LABELS = {
    "baseline": "Baseline",
    "acr": "ACR",
    "acr_share": "ACR + map sharing",
    "push_always": "ACR, always push",
    "push_fixed": "ACR, fixed push probability",
    "oracle": "oracle (upper bound)",
    "acr_trips": "ACR, map of trips",
}
POLICY_COLORS = {
    "baseline": "#d95f02",
    "acr": "#1b9e77",
    "acr_share": "#7570b3",
    "push_always": "#1f78b4",
    "push_fixed": "#e7298a",
    "oracle": "#000000",
    "acr_trips": "#6a9f3a",
}
# ACR's kin: their own hue, and a marker and line style that say they are ACR variants
POLICY_MARKERS = {"baseline": "o", "acr": "s", "acr_share": "D", "push_always": "^", "push_fixed": "v"}
POLICY_LINESTYLES = {"baseline": "-", "acr": "-", "acr_share": "-.", "push_always": "--", "push_fixed": ":"}
POLICY_ORDER = tuple(POLICY_LABELS)
# spares for a policy without a colour of its own, each at least 0.25 (RGB distance) from every
# named colour (tests/test_figures.py checks it): no browns that pass for Baseline's orange
_SPARE_COLORS = ("#e6ab02", "#666666", "#a6cee3", "#b2df8a")

STATE_COLORS = {"going_to_dig": "#1f78b4", "digging": "#6a3d9a", "going_home": "#33a02c", "resting": "#b2b2b2"}
SEQUENCE_CMAP = "viridis"
DIVERGING_CMAP = "RdBu"


def policy_color(policy: Any) -> str:
    """Return the colour of ``policy`` (a hex string), the same in every figure."""
    name = str(policy)
    if name in POLICY_COLORS:
        return POLICY_COLORS[name]
    return _SPARE_COLORS[zlib.crc32(name.encode()) % len(_SPARE_COLORS)]


def policy_marker(policy: Any) -> str:
    """Return the marker of ``policy`` (a matplotlib marker), the same in every figure that uses one."""
    return POLICY_MARKERS.get(str(policy), "o")


def policy_linestyle(policy: Any) -> str:
    """Return the line style of ``policy`` (a matplotlib line style), the same in every figure that uses one."""
    return POLICY_LINESTYLES.get(str(policy), "-")


def policy_label(policy: Any) -> str:
    """Return the display name of ``policy`` (the name itself for a policy without one)."""
    return POLICY_LABELS.get(str(policy), str(policy))


def ordered_levels(values: Iterable[Any], preferred: Iterable[Any]) -> list[Any]:
    """Return the distinct ``values``: those in ``preferred`` first, in its order, then the rest sorted."""
    present = set(values)
    known = [v for v in dict.fromkeys(preferred) if v in present]
    return known + sorted(present - set(known), key=str)


def ordered_policies(values: Iterable[Any]) -> list[Any]:
    """Return the distinct policies in ``values``, in the palette's order (Baseline, ACR, its variants, others)."""
    return ordered_levels(values, POLICY_ORDER)


def need_columns(df: pd.DataFrame, cols: Sequence[str], what: str) -> None:
    """Raise ``ValueError`` naming the plot (``what``) and every column of ``cols`` missing from ``df``."""
    missing = [c for c in cols if c not in df.columns]
    if missing:
        raise ValueError(f"{what}: missing column(s) {', '.join(missing)}")
