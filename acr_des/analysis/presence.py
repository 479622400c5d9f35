"""Per-robot rates over the time each robot was in the site (robots that join count from their arrival).

A robot that joins at ``joined_s`` (the robots table's column; 0 for the robots there from
t = 0) was present for ``duration_s - joined_s``; dividing its output by the whole run would
understate a latecomer's rate, so every rate here divides by the time present.
"""

from __future__ import annotations

import pandas as pd

from acr_des.analysis._columns import check_columns


def per_robot_rates(robots: pd.DataFrame, duration_s: float) -> pd.DataFrame:
    """Return ``robots`` with ``present_s``, ``pellets_per_h``, ``trips_per_h`` and ``active_share`` added.

    ``present_s`` = duration_s - joined_s (robots tables without ``joined_s``, from before
    arrivals existed, count every robot as present from t = 0); ``active_share`` = active_s / present_s.
    """
    check_columns(robots, ["robot", "pellets", "trips", "active_s"], "per_robot_rates")
    joined = robots["joined_s"] if "joined_s" in robots.columns else pd.Series(0.0, index=robots.index)
    present = duration_s - joined.astype(float)
    if (present <= 0).any():
        raise ValueError(f"per_robot_rates: duration_s = {duration_s} is not after every robot's joined_s")
    return robots.assign(
        present_s=present,
        pellets_per_h=robots.pellets / present * 3600.0,
        trips_per_h=robots.trips / present * 3600.0,
        active_share=robots.active_s / present,
    )
