"""The garbage collector's gen-0 threshold, scaled to the number of robots during a run.

Why: every robot always has one pending SimPy event, and each pending event keeps about five
GC-tracked objects alive (the timeout, its callbacks list, the bound resume method, the heap
entry, a sub-generator). They are young when a gen-0 collection runs, so every gen-0
collection walks O(robots) objects; and collections are triggered every 700 net allocations
(record rows, new contact maps), which also come faster with more robots. GC time per event
therefore grows with the number of robots (measured: at 10,000 robots a gen-0 collection
took 5-8 ms, a fifth of the run). A threshold proportional to the robots keeps the work per
allocation constant. The model creates almost no reference cycles (refcounting frees its
garbage), so the memory cost is bounded by the threshold. The old thresholds come back
when the run ends, also on an error.
"""

from __future__ import annotations

import gc
from collections.abc import Iterator
from contextlib import contextmanager

ALLOCATIONS_PER_ROBOT = 10  # ~2x the young objects each robot's pending event keeps alive


@contextmanager
def gc_threshold_for(n_robots: int) -> Iterator[None]:
    """Raise the gen-0 threshold to ``ALLOCATIONS_PER_ROBOT * n_robots`` (never lower it)."""
    old = gc.get_threshold()
    if old[0] == 0:  # collection switched off by the caller: leave it so
        yield
        return
    gc.set_threshold(max(old[0], ALLOCATIONS_PER_ROBOT * n_robots), *old[1:])
    try:
        yield
    finally:
        gc.set_threshold(*old)
