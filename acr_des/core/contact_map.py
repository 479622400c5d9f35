"""The contact map M and the likelihood R_c (paper Algorithms 1 and 2). No SimPy here.

M has two rows, robot-robot (c_r) and robot-wall (c_w), and one column per bin along x.
The map is sparse and decays lazily: each touched bin stores its values and the decay tick
at which they were written, and a read subtracts beta once per tick since. With the floor at
0 this equals applying ``M = max(M - beta, 0)`` every dC seconds (the floor composes), and
without it untouched bins read ``-beta * tick``, exactly as the paper's ``M = M - beta``.
Memory and time per contact are O(window), not O(tunnel length): a 2 km tunnel costs no more.

Decay only during trips (``decay_during = "trips"``, the paper's Algorithm 1, whose decay
step sits inside the two trip loops): the owner calls :meth:`ContactMap.pause` when a trip
ends and :meth:`ContactMap.resume` when one begins. The decay clock is the algorithm's
t_prev: while running, one decay each dC after the last one; while paused, none; on resume,
one decay at once if dC has passed since the last one (the loop's first check of
t - t_prev > dC), then every dC from there. The count of decays so far is the tick, so
reading stays lazy and exact. ``decay_during = "always"`` makes pause and resume no-ops.

The weights w_r and w_w are the sensor's accuracy 1 - misread unless set
(:func:`acr_des.params.map_weights`); build a robot's map with :meth:`ContactMap.for_params`.
"""

from __future__ import annotations

import math

import numpy as np

from acr_des.params import ContactMapParams, Params, SensingParams, map_weights


def logistic(d: float) -> float:
    """exp(S_r) / (exp(S_r) + exp(S_w)) written as a logistic of d = S_r - S_w: never overflows."""
    if d >= 0.0:
        return 1.0 / (1.0 + math.exp(-d))
    e = math.exp(d)
    return e / (1.0 + e)


class ContactMap:
    """One robot's map. Positions in cm, times in s."""

    __slots__ = ("_p", "n_bins", "window_bins", "_cells", "w_robot", "w_wall", "_dc", "_t_prev", "_k", "_paused")

    def __init__(
        self,
        params: ContactMapParams,
        tunnel_length_cm: float,
        robot_length_cm: float,
        weights: tuple[float, float] | None = None,
        start_s: float = 0.0,
    ) -> None:
        self._p = params
        self.n_bins = max(1, math.ceil(tunnel_length_cm / params.bin_cm))
        # R_c sums over the bins the robot's projected length covers around l
        self.window_bins = max(1, round(robot_length_cm / params.bin_cm))
        self._cells: dict[int, list[float]] = {}  # bin -> [c_r, c_w, tick written]
        # without weights from a Params, unset weights follow the default sensor
        self.w_robot, self.w_wall = map_weights(params, SensingParams()) if weights is None else weights
        self._dc = params.decay_interval_s
        self._t_prev = start_s  # Algorithm 1's t_prev: time of the last decay (or of the start)
        self._k = 0  # decays before t_prev, inclusive
        self._paused = False

    @classmethod
    def for_params(cls, p: Params, tunnel_length_cm: float | None = None, start_s: float = 0.0) -> ContactMap:
        """Return a robot's map for a replicate's parameters (weights from the sensor unless set).

        ``tunnel_length_cm`` is the mapped tunnel's (default: ``p.tunnel_length_cm``); ``start_s`` starts
        its decay clock.
        """
        length = p.tunnel_length_cm if tunnel_length_cm is None else tunnel_length_cm
        return cls(p.contact_map, length, p.robot_length_cm, p.map_weights, start_s)

    def tick(self, t: float) -> int:
        """Decays applied by time ``t`` (t at or after the last pause or resume)."""
        if self._paused:
            return self._k
        return self._k + int((t - self._t_prev) // self._dc)

    @property
    def paused(self) -> bool:
        """True while the decay clock is stopped (between trips, with decay_during = "trips")."""
        return self._paused

    def pause(self, t: float) -> None:
        """Stop the decay clock at ``t`` (s), when a trip ends, until :meth:`resume` (decay_during = "trips").

        The decays due by ``t`` are kept; with decay_during = "always" this does nothing.
        """
        if self._paused or self._p.decay_during == "always":
            return
        n = int((t - self._t_prev) // self._dc)
        self._k += n
        self._t_prev += n * self._dc
        self._paused = True

    def resume(self, t: float) -> None:
        """Restart the decay clock at ``t`` (s), when a trip begins: one decay now if dC has passed, then every dC."""
        if not self._paused:
            return
        if t - self._t_prev >= self._dc:
            self._k += 1
            self._t_prev = t
        self._paused = False

    def bin_of(self, x_cm: float) -> int:
        """Return the bin holding position ``x_cm`` (cm), clipped to the tunnel's bins."""
        return min(max(int(x_cm // self._p.bin_cm), 0), self.n_bins - 1)

    def _read(self, b: int, tick: int) -> tuple[float, float]:
        cell = self._cells.get(b)
        if cell is None:
            cr = cw = 0.0
            k = 0
        else:
            cr, cw, k = cell[0], cell[1], int(cell[2])
        loss = self._p.decay * (tick - k)
        if self._p.floor_at_zero:
            return max(cr - loss, 0.0), max(cw - loss, 0.0)
        return cr - loss, cw - loss

    def add(self, t: float, x_cm: float, sensed_robot: bool) -> None:
        """Algorithm 2's update for one contact sensed at estimated position ``x_cm``."""
        self._add(self.tick(t), self.bin_of(x_cm), sensed_robot)

    def _add(self, k: int, b: int, sensed_robot: bool) -> None:
        p = self._p
        cr, cw = self._read(b, k)
        w = self.w_robot if sensed_robot else 1.0 - self.w_wall
        self._cells[b] = [cr + w * p.weight, cw + (1.0 - w) * p.weight, float(k)]

    def _window(self, x_cm: float) -> tuple[int, int]:
        return self._window_at(self.bin_of(x_cm))

    def _window_at(self, centre: int) -> tuple[int, int]:
        # the robot's length around l, shifted inward at either end so it always spans
        # window_bins bins (unless the tunnel is shorter than that)
        lo = max(0, min(centre - self.window_bins // 2, self.n_bins - self.window_bins))
        return lo, min(lo + self.window_bins, self.n_bins)

    def sums(self, t: float, x_cm: float) -> tuple[float, float]:
        """(S_r, S_w) over the window of bins centred on ``x_cm`` (R_c itself uses their difference)."""
        k = self.tick(t)
        lo, hi = self._window(x_cm)
        rows = [self._read(b, k) for b in range(lo, hi)]
        return sum(r[0] for r in rows), sum(r[1] for r in rows)

    def r_c(self, t: float, x_cm: float) -> float:
        """Likelihood that a robot-robot contact at ``x_cm`` comes from a faulty robot."""
        return self._r_c(self.tick(t), self.bin_of(x_cm))

    def _r_c(self, k: int, centre: int) -> float:
        # R_c depends on S_r - S_w only, summed bin by bin: an untouched bin adds nothing (both
        # rows read 0 with the floor, both -beta * k without), and without the floor the decay
        # cancels in every bin. Bin-wise differences also keep huge maps from giving inf - inf.
        lo, hi = self._window_at(centre)
        get, decay = self._cells.get, self._p.decay
        d = 0.0
        if self._p.floor_at_zero:
            for b in range(lo, hi):
                cell = get(b)
                if cell is not None:
                    loss = decay * (k - cell[2])
                    cr, cw = cell[0] - loss, cell[1] - loss
                    d += (cr if cr > 0.0 else 0.0) - (cw if cw > 0.0 else 0.0)
        else:
            for b in range(lo, hi):
                cell = get(b)
                if cell is not None:
                    d += cell[0] - cell[1]
        if d != d:
            return 0.5  # infinite entries in both rows: no evidence either way
        return logistic(d)

    def update(self, t: float, x_cm: float, sensed_robot: bool) -> float:
        """Add one contact sensed at ``x_cm`` (Algorithm 2's update) and return R_c at the same place."""
        k, b = self.tick(t), self.bin_of(x_cm)
        self._add(k, b, sensed_robot)
        return self._r_c(k, b)

    def dense(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(c_r, c_w) for every bin at time ``t``, for figures and tests."""
        k = self.tick(t)
        rows = np.array([self._read(b, k) for b in range(self.n_bins)], dtype=float)
        return rows[:, 0], rows[:, 1]

    def set_bin(self, t: float, b: int, c_r: float, c_w: float) -> None:
        """Overwrite one bin (tests and map sharing)."""
        self._cells[b] = [float(c_r), float(c_w), float(self.tick(t))]

    def touched_bins(self) -> list[int]:
        """Return the bins a contact or :meth:`set_bin` has written, in ascending order."""
        return sorted(self._cells)


def share_maps(a: ContactMap, b: ContactMap, t: float, weight: float) -> None:
    """acr_share: each map becomes (1 - weight) * own + weight * other's, bin by bin at time t.

    Both are read before either is written, so the rule is symmetric. Only bins either map
    has touched can differ from the decayed background, so it costs O(touched bins).
    """
    ka, kb = a.tick(t), b.tick(t)  # each map keeps its own decay clock
    new_a, new_b = {}, {}
    for n in set(a._cells) | set(b._cells):
        ar, aw = a._read(n, ka)
        br, bw = b._read(n, kb)
        new_a[n] = [(1 - weight) * ar + weight * br, (1 - weight) * aw + weight * bw, float(ka)]
        new_b[n] = [(1 - weight) * br + weight * ar, (1 - weight) * bw + weight * aw, float(kb)]
    a._cells.update(new_a)
    b._cells.update(new_b)
