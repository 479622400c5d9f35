"""One rule for root seeds, shared by ``acr-des run``, ``acr-des sweep``, ``sweep.run`` and the studies.

A root seed is an integer in ``[0, 2**64)``: NumPy's ``SeedSequence`` would take any size, but
a sweep records the seed in an int64/uint64 parquet column and in JSON read by other tools, so
a larger one is refused before any work starts, with one line naming the option.

May import: ``numpy``, ``acr_des.errors`` (and the standard library).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from acr_des.errors import AcrError, brief

MAX_SEED = 2**64 - 1


def check_seed(v: Any, name: str = "root_seed", error: type[AcrError] = AcrError) -> int:
    """Return ``v`` as a Python int if it is a root seed in ``[0, 2**64)``, else raise ``error`` (one line).

    Booleans, floats (even ``3.0``), strings and NumPy arrays are refused; NumPy integers are accepted.
    """
    if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)):
        raise error(f"{name} = {brief(v)} must be an integer in [0, 2**64), got {type(v).__name__}")
    if not 0 <= v <= MAX_SEED:
        raise error(f"{name} = {brief(v)} must be an integer in [0, 2**64) (0 to {MAX_SEED})")
    return int(v)
