"""One SeedSequence per replicate, spawned into a named, buffered stream per stochastic element.

Named streams mean Baseline and ACR under the same seed draw the same environment noise for
the same element (motion jitter, wall contacts, sensing, digging, fault mechanics) for as
long as their histories agree. Draws are buffered because a NumPy call per scalar costs
about a microsecond, more than the simulator's whole per-hop logic.
"""

from __future__ import annotations

import math

import numpy as np

# new streams go at the end: the i-th name is the i-th child, so earlier streams never change
STREAM_NAMES = ("motion", "contacts", "sensing", "decisions", "digging", "faults", "site", "failures")
_BUFFER = 512


def as_seed_sequence(seed: int | np.random.SeedSequence) -> np.random.SeedSequence:
    """Return ``seed`` as a SeedSequence (an int >= 0 seeds a new one); raise ValueError for anything else."""
    if isinstance(seed, np.random.SeedSequence):
        return seed
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed = {seed!r} must be an integer >= 0 or a numpy SeedSequence")
    return np.random.SeedSequence(int(seed))


def child(ss: np.random.SeedSequence, i: int) -> np.random.SeedSequence:
    """Return the i-th child of ``ss``, as ``ss.spawn`` would make it, without mutating ``ss``."""
    return np.random.SeedSequence(ss.entropy, spawn_key=(*ss.spawn_key, i), pool_size=ss.pool_size)


class Stream:
    """A buffered source of uniforms and standard normals from one Generator."""

    __slots__ = ("_gen", "_u", "_iu", "_z", "_iz")

    def __init__(self, ss: np.random.SeedSequence) -> None:
        self._gen = np.random.Generator(np.random.PCG64(ss))
        self._u: list[float] = []
        self._iu = 0
        self._z: list[float] = []
        self._iz = 0

    def uniform(self) -> float:
        """U(0, 1)."""
        i = self._iu
        if i == len(self._u):
            self._u = self._gen.random(_BUFFER).tolist()
            i = 0
        self._iu = i + 1
        return self._u[i]

    def normal(self) -> float:
        """N(0, 1)."""
        i = self._iz
        if i == len(self._z):
            self._z = self._gen.standard_normal(_BUFFER).tolist()
            i = 0
        self._iz = i + 1
        return self._z[i]

    def batch(self, n: int) -> np.ndarray:
        """Return ``n`` fresh U(0, 1) draws as an array (for callers that buffer a derived quantity)."""
        return self._gen.random(n)

    def exponential(self, mean: float) -> float:
        """Return an exponential draw with mean ``mean`` (by inversion of one uniform from this stream)."""
        # 1 - u lies in (0, 1], so the log is finite
        return -mean * math.log(1.0 - self.uniform())


class Streams:
    """The named streams of one replicate: ``Streams(seed).motion.uniform()``."""

    def __init__(self, seed: int | np.random.SeedSequence) -> None:
        ss = as_seed_sequence(seed)
        for i, name in enumerate(STREAM_NAMES):
            setattr(self, name, Stream(child(ss, i)))

    motion: Stream
    contacts: Stream
    sensing: Stream
    decisions: Stream
    digging: Stream
    faults: Stream
    site: Stream  # the tunnel a robot picks (drawn only with several tunnels)
    failures: Stream  # breakdowns at failure_rate_per_h (drawn only when it is > 0)
