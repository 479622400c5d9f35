"""A site of several tunnels sharing one home area, and how a robot picks one per trip. No SimPy.

Each tunnel is its own two-lane lattice with its own face, diggers and faulty bodies
(:class:`Bore`). Occupant codes are global (robot ids, fault codes), so a cell read in any
tunnel names its body directly. Robots rest and decide at the one home area.

How P_e and the tunnel choice combine. At home a robot draws q < P_e as in the paper's
Algorithm 1 (the same draw on the same stream as a one-tunnel model); only if it enters does
it pick a tunnel, with a draw from the separate ``site`` stream (none at all with one tunnel,
so a one-tunnel site is the one-tunnel model bit for bit):

- ``uniform``: each tunnel with probability 1 / K.
- ``learned``: tunnel k with probability q_k / sum_j q_j, where q_k is the robot's own
  entrance probability for tunnel k. Every q_k starts at ``entrance_initial`` and after each
  trip *there* moves by +- ``entrance_step`` (clipped to [0, 1]) exactly as P_e does after the
  same trip. P_e still decides whether to go at all; q says where. If every q_k is 0 the
  choice falls back to uniform.

Only the tunnels a robot has visited keep a q_k (the rest share the initial value), so a
choice costs O(tunnels visited), not O(K): with 3,000 tunnels a robot visits a few.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from acr_des.core.tunnel import Tunnel

if TYPE_CHECKING:
    from acr_des.core.rng import Stream


class Bore:
    """One tunnel of the site: its lattice, face and diggers, and its counters for the tunnels table."""

    __slots__ = ("index", "length_cm", "tunnel", "face_cell", "diggers", "trips", "pellets", "contacts", "faults")

    def __init__(self, index: int, length_cm: float, n_cells: int, face_cell: int) -> None:
        self.index = index
        self.length_cm = length_cm
        self.tunnel = Tunnel(n_cells)
        self.face_cell = face_cell
        self.diggers = 0
        self.trips = 0
        self.pellets = 0
        self.contacts = 0
        self.faults: list = []  # type: ignore[type-arg]  # FaultyRobot, placed or struck here


def choose_uniform(n_tunnels: int, stream: Stream) -> int:
    """Return a tunnel index drawn uniformly from 0 .. n_tunnels - 1 with one uniform from ``stream``."""
    return min(int(stream.uniform() * n_tunnels), n_tunnels - 1)


def choose_learned(q: dict[int, float], q0: float, n_tunnels: int, stream: Stream) -> int:
    """Return tunnel k with probability q_k / sum q; ``q`` holds the visited tunnels, the rest have q0."""
    unvisited = n_tunnels - len(q)
    total = q0 * unvisited + sum(q.values())
    if total <= 0.0:
        return choose_uniform(n_tunnels, stream)
    u = stream.uniform() * total
    last = -1
    for k, w in q.items():  # insertion order: deterministic
        if u < w:
            return k
        u -= w
        last = k if w > 0.0 else last
    if unvisited == 0 or q0 <= 0.0:  # only rounding can land here
        return last if last >= 0 else choose_uniform(n_tunnels, stream)
    while True:  # uniform among the unvisited: rejection, expected n / unvisited draws
        k = choose_uniform(n_tunnels, stream)
        if k not in q:
            return k


def stepped(probability: float, step: float) -> float:
    """Return ``probability + step`` clipped to [0, 1]: how P_e and every q_k move after a trip.

    Rounded so that ten steps of 0.1 land on 0 exactly, not on 1e-16.
    """
    return round(min(max(probability + step, 0.0), 1.0), 12)


def learn(q: dict[int, float], k: int, q0: float, step: float) -> None:
    """After a trip to tunnel k: q_k +- step like P_e (step > 0 success, < 0 failure)."""
    q[k] = stepped(q.get(k, q0), step)
