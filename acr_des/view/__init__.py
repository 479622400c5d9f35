"""The trial view: one replicate drawn as a top view of the tunnel (a browser page, a GIF or an MP4).

This layer reads a finished :class:`acr_des.Result` (its tables and Params) and draws it; it
may import NumPy, pandas, matplotlib, the palette of ``acr_des.plots`` and the pure rules of
``acr_des.core`` (P_e's step, for the inspector), and asks the
engine for nothing but the records ``view_params`` switches on. Nothing in the simulator,
the sweep or the analysis imports it; the command line, the app, studies and notebooks do.
``frames`` is the pure geometry of one instant, ``player`` the browser page (data and a
canvas renderer), ``figure`` the matplotlib drawing for GIF and MP4, ``output`` the checks
and the atomic write. matplotlib is loaded only when a figure is drawn.

May import: ``numpy``, ``pandas``, ``matplotlib``, ``PIL``, ``acr_des.plots.palette``,
``acr_des.core.site`` (the P_e step the inspector replays), ``acr_des.errors``, ``acr_des.inputs``
(and the standard library).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from acr_des.view.colors import STATE_COLORS
from acr_des.view.frames import default_robot
from acr_des.view.output import animate, check_options, check_out, view_params
from acr_des.view.player import pellet_series, player_data, player_div, player_page

if TYPE_CHECKING:
    from acr_des.view.figure import TrialView, state_color

__all__ = [
    "STATE_COLORS",
    "TrialView",
    "animate",
    "check_options",
    "check_out",
    "default_robot",
    "pellet_series",
    "player_data",
    "player_div",
    "player_page",
    "state_color",
    "view_params",
]


def __getattr__(name: str) -> Any:
    # the matplotlib drawing, imported on first use
    if name in ("TrialView", "state_color"):
        from acr_des.view import figure

        return getattr(figure, name)
    raise AttributeError(f"module 'acr_des.view' has no attribute {name!r}")
