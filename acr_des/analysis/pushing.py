"""Time loaded robots spend pushing before they deposit. DataFrames in, DataFrames out.

Nothing here imports the simulator: the functions read the ``timeline`` (state changes),
``deposits`` and ``contacts`` tables of many runs, keyed by the caller's run columns.

Definition
----------
A robot's **loaded leg** is the stretch from the end of the dig that loaded it (the first
timeline row after its last ``digging`` row before the deposit) to the deposit itself. Its
**pushing time** is the time it spent in the ``pushing`` state inside that stretch (a state
lasts until the robot's next timeline row). Each pushing row is attributed to the true type
(``fault``, ``robot`` or ``wall``) of the robot's latest contact answered with an active push
(``response == "acr"``) at or before the row's time; a row with none is ``unknown``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from acr_des.analysis._columns import check_columns

TARGETS = ("fault", "robot", "wall", "unknown")


def loaded_pushing(
    timeline: pd.DataFrame,
    deposits: pd.DataFrame,
    contacts: pd.DataFrame,
    keys: Sequence[str] = ("replicate",),
) -> pd.DataFrame:
    """Pushing time on every loaded leg (definition in the module docstring).

    Parameters
    ----------
    timeline
        Columns ``keys`` + ``robot``, ``time_s``, ``state``, in the order the run wrote them.
    deposits
        Columns ``keys`` + ``robot``, ``time_s``.
    contacts
        Columns ``keys`` + ``robot``, ``time_s``, ``true_type``, ``response``.
    keys
        The columns that name one run.

    Returns
    -------
    DataFrame, one row per deposit, with ``keys``, ``robot``, ``deposit_s``, ``leg_start_s``
    (NaN if no dig precedes it), ``leg_s``, ``pushing_s`` and ``pushing_<target>_s`` for each
    target in :data:`TARGETS`.
    """
    keys = list(keys)
    check_columns(timeline, [*keys, "robot", "time_s", "state"], "loaded_pushing")
    check_columns(deposits, [*keys, "robot", "time_s"], "loaded_pushing")
    check_columns(contacts, [*keys, "robot", "time_s", "true_type", "response"], "loaded_pushing")
    by = [*keys, "robot"]
    pushes = {k: g for k, g in contacts[contacts.response == "acr"].groupby(by, sort=False)}
    lines = {k: g for k, g in timeline.groupby(by, sort=False)}
    rows = []
    for k, dep in deposits.groupby(by, sort=False):
        key = k if isinstance(k, tuple) else (k,)
        g = lines.get(k)
        p = pushes.get(k)
        pt = p.time_s.to_numpy(float) if p is not None else np.empty(0)
        order = np.argsort(pt, kind="stable")
        pt, ptype = pt[order], (p.true_type.to_numpy()[order] if p is not None else np.empty(0, object))
        t = g.time_s.to_numpy(float) if g is not None else np.empty(0)
        s = g.state.to_numpy() if g is not None else np.empty(0, object)
        nxt = np.append(t[1:], t[-1]) if len(t) else t
        for td in np.sort(dep.time_s.to_numpy(float)):
            out = dict(zip(by, (*key,), strict=True))
            out["deposit_s"] = td
            dig = np.flatnonzero((s == "digging") & (t <= td))
            if len(dig) == 0:
                rows.append({**out, "leg_start_s": np.nan, "leg_s": np.nan, "pushing_s": 0.0})
                continue
            after = np.flatnonzero((np.arange(len(t)) > dig[-1]) & (s != "digging"))
            start = float(t[after[0]]) if len(after) else td
            sel = np.flatnonzero((s == "pushing") & (t >= start) & (t < td))
            dur = np.minimum(nxt[sel], td) - t[sel]
            out.update(leg_start_s=start, leg_s=td - start, pushing_s=float(dur.sum()))
            j = np.searchsorted(pt, t[sel] + 1e-9, side="right") - 1
            who = np.where(j >= 0, ptype[np.maximum(j, 0)] if len(pt) else "unknown", "unknown")
            for target in TARGETS:
                out[f"pushing_{target}_s"] = float(dur[who == target].sum())
            rows.append(out)
    cols = [*by, "deposit_s", "leg_start_s", "leg_s", "pushing_s", *(f"pushing_{x}_s" for x in TARGETS)]
    return pd.DataFrame(rows).reindex(columns=cols).fillna({f"pushing_{x}_s": 0.0 for x in TARGETS})
