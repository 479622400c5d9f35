"""One-at-a-time sensitivity: what each parameter's range of levels does to the output."""

from __future__ import annotations

import math

import pandas as pd

from acr_des.analysis._columns import check_columns


def tornado_table(oat: pd.DataFrame, *, by: str = "parameter") -> pd.DataFrame:
    """Per parameter: the output at its lowest and highest level and the range over all its levels.

    Parameters
    ----------
    oat
        One row per (parameter, level) with ``by``, ``level``, ``default`` (the parameter's
        default level), ``mean`` (the output there) and ``ci`` (its 95% half-width), e.g. from
        :func:`acr_des.analysis.means.mean_ci` for one policy.

    Returns
    -------
    DataFrame, one row per parameter, largest ``span`` first (ties in order of appearance):
    ``parameter``, ``low_level``, ``low``, ``high_level``, ``high`` (level and output at either
    end), ``at_default`` (output at the default level; NaN if it was not run), ``min``, ``max``,
    ``span`` (max - min over all levels), ``ci_typical`` (median half-width) and ``low_ci``,
    ``high_ci``, ``at_default_ci`` (the 95% half-widths at either end and at the default).
    """
    check_columns(oat, [by, "level", "default", "mean", "ci"], "tornado_table")
    rows = []
    for name, g in oat.groupby(by, sort=False):
        g = g.sort_values("level")
        at_default = g.loc[g.level == g.default, "mean"]
        rows.append(
            {
                "parameter": name,
                "low_level": g.level.iloc[0],
                "low": g["mean"].iloc[0],
                "high_level": g.level.iloc[-1],
                "high": g["mean"].iloc[-1],
                "at_default": float(at_default.iloc[0]) if len(at_default) else math.nan,
                "min": g["mean"].min(),
                "max": g["mean"].max(),
                "span": g["mean"].max() - g["mean"].min(),
                "ci_typical": g.ci.median(),
                "low_ci": g.ci.iloc[0],
                "high_ci": g.ci.iloc[-1],
                "at_default_ci": float(g.loc[g.level == g.default, "ci"].iloc[0]) if len(at_default) else math.nan,
            }
        )
    return pd.DataFrame(rows).sort_values("span", ascending=False, kind="stable").reset_index(drop=True)
