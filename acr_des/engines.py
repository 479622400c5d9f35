"""The names of the two engines and their check, light enough for every ``--help``.

An engine chooses how robots move, not what happens (``acr_des.engine.model.Model``; both give
the same tables bit for bit), so the command line and the studies list and check it without
loading SimPy.

May import: ``acr_des.errors``.
"""

from __future__ import annotations

from acr_des.errors import ParamError

ENGINES = ("runs", "hops")  # the default first; both give the same sample paths (engine/freerun.py)


def check_engine(engine: object, where: str = "engine") -> str:
    """Return ``engine`` if it names an engine, else raise a one-line ParamError."""
    if not isinstance(engine, str) or engine not in ENGINES:
        raise ParamError(
            f"{where} = {engine!r} is not an engine: choose one of {', '.join(map(repr, ENGINES))} "
            "('runs': one event per free run, the default; 'hops': one event per cell, the reference)"
        )
    return engine
