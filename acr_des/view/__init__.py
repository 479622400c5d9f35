"""The trial view: one replicate drawn as a top view of the tunnel (a browser page, a GIF or an MP4).

This layer reads a finished :class:`acr_des.Result` (its tables and Params) and draws it; it
may import NumPy, pandas, matplotlib and the parameter layer (``acr_des.params``), and the
engine only to ask a run for what the view needs (``view_params``). Nothing in the simulator,
the sweep or the analysis imports it; the command line (``acr_des.cli``), the app, studies and
notebooks do. ``frames`` is the pure geometry of one instant, ``figure`` the matplotlib
drawing, ``html`` the page.
"""

from acr_des.view.figure import STATE_COLORS, TrialView, animate, check_out, default_robot, state_color, view_params

__all__ = ["STATE_COLORS", "TrialView", "animate", "check_out", "default_robot", "state_color", "view_params"]
