"""The faulty robot: a rigid rectangle on the lattice, moved and turned by one contact rule. No SimPy.

Geometry. The tunnel's cross-section is y in [0, T] (``tunnel_width_cm``, two robots wide);
lane 0 is y in [0, T/2], lane 1 is y in [T/2, T]. The body is an L x W rectangle
(``robot_length_cm`` x ``robot_width_cm``) with centre (x, y) and signed angle phi in
(-90, 90] between its long axis and the tunnel axis; ``theta_deg = |phi|`` (0 = parallel,
90 = perpendicular). Across the tunnel it spans y +- h(phi), along it x +- g(phi), with

    h(phi) = (L |sin phi| + W cos phi) / 2,     g(phi) = (L cos phi + W |sin phi|) / 2.

Its footprint in lane k is the x-run of the rectangle clipped to that lane's band, so it
changes continuously with angle, length, width and T: a cell of lane k is the body's when
the run covers its centre. No threshold angle: a parallel body along a wall holds one lane,
a perpendicular one (32 cm in a 40 cm tunnel) holds both, and in between the run in the
other lane grows from nothing as the body turns.

Squeezing past. A robot in lane k blocked by the body has, beside it, the free gap between
the body and the wall of lane k: ``gap(0) = y - h``, ``gap(1) = T - y - h``. It squeezes past
with probability per maneuver ``p(gap) = p0 + (1 - p0) * min(gap / w, 1)`` (w the robot width,
p0 = ``squeeze_no_gap``): p0 when the body touches that wall (a compliant squeeze), 1 when a
whole robot width is free (a free lane). 1 also when the body holds no cell of lane k.

One contact rule (push and nudge alike). A robot in lane k moving in direction d (+1 toward
the face, -1 toward home) presses on the body with a force along x at the middle of the
overlap of its lane's band with the body's span across the tunnel, at lever arm
e = y_contact - y from the body's centre line. The body is a quasi-static slider with
friction radius c (``friction_radius_cm``; by default the mean distance of its footprint
from its centre, uniform floor pressure): advancing the contact point by one cell dx
translates the centre by ``dx c^2 / (c^2 + e^2)`` along d and turns it by
``dphi = -d dx e / (c^2 + e^2)`` radians. A central contact (e = 0) only translates it; an
off-centre contact turns it the way a lever would (the pressed end goes along d); contacts
at e and -e turn it by opposite angles. With friction at the contact point (coefficient mu,
``fault_physics.friction``, default 0) the force also has a lateral component mu |F| from the
contact point toward the body's centre line, so the centre slides ``mu |dx_centre|`` sideways,
away from the pushing robot's lane: a body can be pushed against a wall, freeing the other
lane. The walls keep it inside: y is moved into
[h, T - h] after the turn, and a turn at which the body would not fit across the tunnel
does not happen. Every move is all-or-nothing against the lattice: the new footprint must
be free of other bodies, or nothing changes. The face is a dead end (a footprint past it
is refused); pushed past x = 0 (its centre in the home area) the body has left the tunnel.

Physics both ways. The body is unpowered and only reacts: a contact that moves it is work
the contacting robot does (it advances one cell with it, at the caller's time cost, push_s
for a push); a contact that does not move it (a failed draw, blocked cells, the face)
stops the robot, which feels the full reaction and must maneuver. The body never moves a
robot. Whether a contact moves it at all (nudge probability by state, push success per
attempt) is the caller's draw; this class only applies the geometry.
"""

from __future__ import annotations

import math

from acr_des.core.geometry import EPS_CM, body_corners, clip_x_range, fold_phi, half_across, lane_spans
from acr_des.core.tunnel import LANES, Tunnel, fault_code
from acr_des.params import FaultPhysicsParams, Params


def reflect_angle(theta: float) -> float:
    """Fold any angle into [0, 90]: a body's obstruction depends only on |sin| and |cos|."""
    theta = abs(theta) % 180.0
    return 180.0 - theta if theta > 90.0 else theta


def mean_radius(length_cm: float, width_cm: float) -> float:
    """Mean distance of a uniform L x W rectangle's points from its centre (closed form).

    With a = L/2, b = W/2, d = sqrt(a^2 + b^2):
    (1 / (3ab)) * (a b d + a^3 ln((b + d) / a) / 2 + b^3 ln((a + d) / b) / 2) ... written as
    the integral of r over one quadrant divided by its area.
    """
    a, b = length_cm / 2.0, width_cm / 2.0
    d = math.hypot(a, b)
    integral = (2.0 * a * b * d + a**3 * math.log((b + d) / a) + b**3 * math.log((a + d) / b)) / 6.0
    return integral / (a * b)


def squeeze_law(gap_cm: float, robot_width_cm: float, p_no_gap: float) -> float:
    """p(gap) = p0 + (1 - p0) min(gap / w, 1): chance per maneuver of squeezing past."""
    frac = min(max(gap_cm / robot_width_cm, 0.0), 1.0)
    return p_no_gap + (1.0 - p_no_gap) * frac


class FaultyRobot:
    """One faulty robot on the lattice.

    Pose: ``x_cm`` (centre along the tunnel), ``y_cm`` (centre across it, 0 = wall of lane 0),
    ``phi_deg`` (signed axis angle) and ``theta_deg = |phi_deg|``; ``exited`` once it has left.
    Cells: ``spans[lane] = (lo, hi)`` (cells lo..hi-1 of that lane; lo == hi: none);
    ``lanes`` the lanes it holds, ``lo``/``hi`` the union of their runs.
    """

    def __init__(
        self,
        index: int,
        x_cm: float,
        theta_deg: float,
        lane: int,
        tunnel: Tunnel,
        physics: FaultPhysicsParams,
        cell_cm: float,
        robot_length_cm: float,
        robot_width_cm: float,
        tunnel_width_cm: float | None = None,
        y_cm: float | None = None,
    ) -> None:
        self.index = index
        self.code = fault_code(index)
        self.tunnel = tunnel
        self.tunnel_index = 0  # which tunnel of a site ``tunnel`` is (the model sets it)
        self.physics = physics
        self.cell_cm = cell_cm
        self.length_cm = robot_length_cm
        self.width_cm = robot_width_cm
        self.tunnel_width_cm = 2.0 * robot_width_cm if tunnel_width_cm is None else tunnel_width_cm
        c = physics.friction_radius_cm
        self.friction_radius_cm = mean_radius(robot_length_cm, robot_width_cm) if c is None else c
        self.exited = False
        phi = fold_phi(theta_deg)
        h = half_across(robot_length_cm, robot_width_cm, phi)
        if y_cm is None:  # lying against the wall of its lane (a failed robot: in its lane)
            y_cm = h if lane == 0 else self.tunnel_width_cm - h
        self.x_cm, self.y_cm, self.phi_deg = x_cm, y_cm, phi
        # footprints by pose: a push or nudge that fails tries the same pose again (about two
        # thirds of the lookups in a paper run), and the geometry is most of a push's cost
        self._footprints: dict[tuple[float, float, float], tuple[tuple[int, int], ...]] = {}
        self.spans = self.footprint(x_cm, y_cm, phi)

    @classmethod
    def for_params(
        cls, index: int, x_cm: float, theta_deg: float, lane: int, tunnel: Tunnel, p: Params, tunnel_index: int = 0
    ) -> FaultyRobot:
        """Return body ``index`` at (``x_cm``, ``theta_deg``) in ``lane`` of ``tunnel`` with a replicate's sizes.

        The one way the model and the validation of ``Params`` make a body, so both give it the same
        geometry (the tunnel's width included). ``tunnel_index`` is the tunnel's index in the site.
        """
        f = cls(
            index,
            x_cm,
            theta_deg,
            lane,
            tunnel,
            p.fault_physics,
            p.cell_cm,
            p.robot_length_cm,
            p.robot_width_cm,
            p.tunnel_width_cm,
        )
        f.tunnel_index = tunnel_index
        return f

    # --- geometry ----------------------------------------------------------------------

    @property
    def theta_deg(self) -> float:
        """The angle to the tunnel axis, ``|phi_deg|`` (deg, 0 = parallel)."""
        return abs(self.phi_deg)

    def corners(self, x_cm: float, y_cm: float, phi_deg: float) -> list[tuple[float, float]]:
        """Return the body's four corners (x, y) in cm at pose (``x_cm``, ``y_cm``, ``phi_deg``), going round it."""
        return body_corners(x_cm, y_cm, phi_deg, self.length_cm, self.width_cm)

    def footprint(self, x_cm: float, y_cm: float, phi_deg: float) -> tuple[tuple[int, int], ...]:
        """(lo, hi) per lane: the cells whose centres the body's run in that lane covers."""
        key = (x_cm, y_cm, phi_deg)
        spans = self._footprints.get(key)
        if spans is None:
            if len(self._footprints) >= 4096:  # a bound on memory for very long runs
                self._footprints.clear()
            spans = self._footprints[key] = lane_spans(
                self.corners(x_cm, y_cm, phi_deg), self.tunnel_width_cm, self.cell_cm, self.width_cm
            )
        return spans

    @property
    def lanes(self) -> tuple[int, ...]:
        """The lanes the body holds cells in, in order."""
        return tuple(ln for ln, (lo, hi) in enumerate(self.spans) if hi > lo)

    @property
    def lo(self) -> int:
        """The first cell of the union of its runs (0 when it holds none)."""
        return min((self.spans[ln][0] for ln in self.lanes), default=0)

    @property
    def hi(self) -> int:
        """The end (exclusive) of the union of its runs (0 when it holds none)."""
        return max((self.spans[ln][1] for ln in self.lanes), default=0)

    def span(self, lane: int) -> tuple[int, int]:
        """(lo, hi) of the body's cells in ``lane`` (lo == hi: it holds none there)."""
        return self.spans[lane]

    @property
    def blocks_both_lanes(self) -> bool:
        """True when the body holds cells in both lanes."""
        return len(self.lanes) == LANES

    @property
    def half_across_cm(self) -> float:
        """h(phi): half the body's span across the tunnel (cm) at its current angle."""
        return half_across(self.length_cm, self.width_cm, self.phi_deg)

    def cells(self) -> set[tuple[int, int]]:
        """Return the (lane, cell) pairs the body holds inside the tunnel (none once it has left)."""
        if self.exited:
            return set()
        n = self.tunnel.n_cells
        return {(ln, c) for ln, (lo, hi) in enumerate(self.spans) for c in range(max(lo, 0), min(hi, n))}

    def gap_cm(self, lane: int) -> float:
        """Free width between the body and the wall of ``lane``."""
        h = self.half_across_cm
        gap = self.y_cm - h if lane == 0 else self.tunnel_width_cm - self.y_cm - h
        return max(gap, 0.0)

    def gap_ahead_cm(self, lane: int, front_x_cm: float, heading: int) -> float:
        """Free length (cm) between a front at ``front_x_cm`` moving along ``heading`` and the body in ``lane``.

        Measured to the body's true edge (the x-run of its rectangle in the lane's band, as
        :func:`~acr_des.core.geometry.lane_spans` clips it), not to the cells it holds; inf when
        it has no run there.
        """
        if self.exited:
            return math.inf
        band_lo, band_hi = self.lane_band(lane)
        run = clip_x_range(self.corners(self.x_cm, self.y_cm, self.phi_deg), band_lo + EPS_CM, band_hi - EPS_CM)
        if run is None:
            return math.inf
        return run[0] - front_x_cm if heading > 0 else front_x_cm - run[1]

    def squeeze_probability(self, lane: int) -> float:
        """Chance per maneuver that a robot in ``lane`` blocked by the body squeezes past it.

        1.0 if the body holds no cell of that lane.
        """
        if self.exited or lane not in self.lanes:
            return 1.0
        return squeeze_law(self.gap_cm(lane), self.width_cm, self.physics.squeeze_no_gap)

    # --- moves -------------------------------------------------------------------------

    def can_place(self) -> bool:
        """Return True if the current footprint is free of other bodies (checks only; nothing moves)."""
        return self._free(self.spans)

    def place(self) -> bool:
        """Claim the current footprint at the start (or at a mid-run failure); False if not free."""
        if not self.can_place():
            return False
        for ln, (lo, hi) in enumerate(self.spans):
            self.tunnel.fill(ln, lo, hi, self.code)
        return True

    def _free(self, spans: tuple[tuple[int, int], ...]) -> bool:
        return all(hi <= lo or self.tunnel.span_free(ln, lo, hi, allow=self.code) for ln, (lo, hi) in enumerate(spans))

    def fits(self, phi_deg: float) -> bool:
        """Whether the body at this angle fits across the tunnel."""
        return 2.0 * half_across(self.length_cm, self.width_cm, phi_deg) <= self.tunnel_width_cm + EPS_CM

    def try_set(self, x_cm: float, phi_deg: float, y_cm: float) -> bool:
        """Move to (x, phi, y) if it fits and its footprint is free; True if anything changed."""
        if self.exited:
            return False
        phi = fold_phi(phi_deg)
        if not self.fits(phi):
            return False
        h = half_across(self.length_cm, self.width_cm, phi)
        y = min(max(y_cm, h), self.tunnel_width_cm - h)  # the walls hold it in
        if x_cm < 0.0:  # pushed past home: it has left the tunnel
            for ln, (lo, hi) in enumerate(self.spans):
                self.tunnel.clear(ln, lo, hi, self.code)
            self.exited = True
            self.x_cm, self.y_cm, self.phi_deg = x_cm, y, phi
            self.spans = ((0, 0),) * LANES
            return True
        spans = self.footprint(x_cm, y, phi)
        if max(hi for _, hi in spans) > self.tunnel.n_cells:  # the face is a dead end
            return False
        if not self._free(spans):
            return False
        for ln, (lo, hi) in enumerate(self.spans):
            self.tunnel.clear(ln, lo, hi, self.code)
        for ln, (lo, hi) in enumerate(spans):
            self.tunnel.fill(ln, lo, hi, self.code)
        changed = (x_cm, y, phi) != (self.x_cm, self.y_cm, self.phi_deg)
        self.x_cm, self.y_cm, self.phi_deg, self.spans = x_cm, y, phi, spans
        return changed

    def contact_point_y(self, lane: int) -> float:
        """Return where across the tunnel (cm) a robot in ``lane`` meets the body.

        That is the middle of the overlap of its lane's band with the body's span (the lane centre
        when the body fills the lane), or the body's nearest edge when they do not overlap.
        """
        band_lo, band_hi = self.lane_band(lane)
        h = self.half_across_cm
        lo, hi = max(band_lo, self.y_cm - h), min(band_hi, self.y_cm + h)
        if hi < lo:  # no overlap: the nearest point of the body
            return self.y_cm + h if band_lo >= self.y_cm else self.y_cm - h
        return 0.5 * (lo + hi)

    def lane_band(self, lane: int) -> tuple[float, float]:
        """(y_lo, y_hi) of the strip a robot in ``lane`` drives in: a robot's width against that lane's wall.

        Half the tunnel each when the tunnel is two robots wide (the default); a wider tunnel
        leaves clearance between the two strips (acr_des/core/geometry.lane_spans).
        """
        band = min(self.width_cm, self.tunnel_width_cm)
        return (0.0, band) if lane == 0 else (self.tunnel_width_cm - band, self.tunnel_width_cm)

    def contact_motion(self, lane: int, direction: int) -> tuple[float, float]:
        """(centre displacement along x in cm, turn in degrees) of one moving contact."""
        c2 = self.friction_radius_cm**2
        e = self.contact_point_y(lane) - self.y_cm
        dx = self.cell_cm
        shift = direction * dx * c2 / (c2 + e * e)
        turn = -direction * dx * e / (c2 + e * e)
        return shift, math.degrees(turn)

    def contact_lateral(self, lane: int, shift_cm: float) -> float:
        """Sideways move (cm, + toward the wall of lane 1) of a contact whose along-x move is ``shift_cm``.

        Friction at the contact point (coefficient mu, ``fault_physics.friction``) lets the
        force carry a lateral component of up to mu times its push along x. It points from
        the contact point toward the body's centre line (the body slides off the side of the
        robot's nose it is mostly on, away from the robot's lane): a quasi-static slider moves
        along the force, so the centre moves ``mu |shift|`` sideways. A central contact (e = 0)
        has no side to slide off: none. Contacts at e and -e move it by opposite amounts.
        """
        mu = self.physics.friction
        e = self.contact_point_y(lane) - self.y_cm
        if mu == 0.0 or abs(e) < EPS_CM:
            return 0.0
        return -math.copysign(mu * abs(shift_cm), e)

    def contact(self, lane: int, direction: int, push: bool = False) -> bool:
        """One contact that moves the body: by a robot in ``lane`` moving in ``direction``.

        The contact point advances one cell along ``direction``; the body translates and turns
        as the quasi-static slider above, and with friction at the contact point slides
        sideways (:meth:`contact_lateral`; the walls stop it). The same rule for a push and a
        nudge (``push`` only says which it was and changes nothing here). All or nothing; True
        if anything changed.
        """
        if self.exited:
            return False
        shift, turn = self.contact_motion(lane, direction)
        x, phi = self.x_cm + shift, self.phi_deg + turn
        if self.physics.friction != 0.0:  # off (the default): y is left exactly as it was
            dy = self.contact_lateral(lane, shift)
            # a body in the way stops the slide as a wall does: the move without it
            if dy != 0.0 and self.try_set(x, phi, self.y_cm + dy):
                return True
        return self.try_set(x, phi, self.y_cm)
