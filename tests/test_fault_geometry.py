"""The faulty body's geometry (acr_des/core/fault.py): footprint, squeeze law and the one contact rule."""

from __future__ import annotations

import math

import numpy as np
import pytest

from acr_des import ParamError, Params
from acr_des.core.fault import FaultyRobot, mean_radius, squeeze_law
from acr_des.core.geometry import fold_phi, half_across
from acr_des.core.tunnel import Tunnel, body_cells, lattice_cells
from acr_des.params import Fault, FaultPhysicsParams

L, W, T, DX, N = 32.0, 20.0, 40.0, 4.0, 75


def body(
    x: float = 150.0,
    theta: float = 90.0,
    lane: int = 0,
    y: float | None = None,
    tunnel_width: float = T,
    physics: FaultPhysicsParams | None = None,
    tunnel: Tunnel | None = None,
) -> FaultyRobot:
    physics = physics or FaultPhysicsParams(friction=0.0)  # no lateral force unless a test gives one
    f = FaultyRobot(0, x, theta, lane, tunnel or Tunnel(N), physics, DX, L, W, tunnel_width, y)
    assert f.place()
    return f


def top_end(f: FaultyRobot) -> tuple[float, float]:
    """Midpoint of the body's end nearer the wall of lane 1."""
    t = math.radians(f.phi_deg)
    s = 1.0 if math.sin(t) >= 0 else -1.0
    return f.x_cm + s * L / 2 * math.cos(t), f.y_cm + s * L / 2 * math.sin(t)


def state(f: FaultyRobot) -> tuple:
    return (f.x_cm, f.y_cm, f.phi_deg, f.spans, f.exited, f.tunnel.cells_of(f.code))


# --- footprint -------------------------------------------------------------------------------


def test_parallel_holds_one_lane_perpendicular_both() -> None:
    par = body(theta=0.0, lane=0)
    assert par.y_cm == 10.0 and par.lanes == (0,) and par.span(0) == (34, 42)  # [136, 168) = 150 +- 16
    assert not par.blocks_both_lanes
    assert body(theta=0.0, lane=1).lanes == (1,)
    perp = body(theta=90.0, lane=0)
    assert perp.y_cm == 16.0 and perp.blocks_both_lanes
    assert perp.span(0) == perp.span(1) == (35, 40)  # 20 cm along x: [140, 160)
    perp.tunnel.check([(perp.code, perp.cells())])
    assert perp.cells() == {(ln, c) for ln in (0, 1) for c in range(35, 40)}


def test_span_across_the_tunnel_is_continuous_and_peaks_at_the_diagonal() -> None:
    thetas = np.linspace(0.0, 90.0, 901)
    across = np.array([2 * half_across(L, W, t) for t in thetas])
    assert across[0] == pytest.approx(W) and across[-1] == pytest.approx(L)
    steps = np.abs(np.diff(across))
    assert steps.max() <= math.hypot(L, W) * math.radians(0.1) + 1e-12  # Lipschitz: no jump
    peak = math.degrees(math.atan2(L, W))
    rising, falling = across[thetas <= peak], across[thetas >= peak]
    assert np.all(np.diff(rising) > 0) and np.all(np.diff(falling) < 0)
    assert across.max() == pytest.approx(math.hypot(L, W), abs=1e-4)  # the diagonal, 37.7 cm < 40


def test_footprint_changes_by_at_most_a_cell_per_small_turn() -> None:
    """No threshold angle: turning by 0.5 deg moves each end of each lane's run by <= 1 cell,
    and the run in the other lane grows from nothing (a body against the wall of lane 0)."""
    prev = None
    runs_1 = []
    for theta in np.arange(0.0, 90.01, 0.5):
        f = body(theta=float(theta), lane=0)
        runs_1.append(f.span(1)[1] - f.span(1)[0])
        if prev is not None:
            for ln in (0, 1):
                (a0, b0), (a1, b1) = prev.spans[ln], f.spans[ln]
                if b0 > a0 and b1 > a1:
                    assert abs(a1 - a0) <= 1 and abs(b1 - b0) <= 1, (theta, ln, prev.spans, f.spans)
        prev = f
    assert runs_1[0] == 0 and runs_1[-1] == 5 and max(runs_1) <= 9
    first = next(i for i, n in enumerate(runs_1) if n > 0)
    assert runs_1[first] <= 9 and 0 < first  # appears after a finite turn, not at once at 0


def test_gap_beside_the_body() -> None:
    f = body(theta=90.0, lane=0)
    assert f.gap_cm(0) == 0.0 and f.gap_cm(1) == pytest.approx(T - L)  # 8 cm beside a perpendicular body
    c = body(theta=90.0, y=20.0)
    assert c.gap_cm(0) == pytest.approx(4.0) and c.gap_cm(1) == pytest.approx(4.0)
    p = body(theta=0.0, lane=0)
    assert p.gap_cm(1) == pytest.approx(T - W)  # a whole lane beside a parallel body


def test_gap_ahead_is_to_the_true_edge_not_to_the_cells() -> None:
    perp = body(theta=90.0, lane=0)  # x in [140, 160] in both lanes
    assert perp.gap_ahead_cm(0, 138.5, +1) == pytest.approx(1.5)  # a robot toward the face, front at 138.5
    assert perp.gap_ahead_cm(1, 163.0, -1) == pytest.approx(3.0)  # one going home, from the face side
    turned = body(theta=60.0, lane=0)
    lo, _ = turned.span(0)
    gap = turned.gap_ahead_cm(0, lo * DX, +1)
    assert -DX / 2 <= gap < DX / 2 and gap != 0.0  # the cells begin within half a cell of the edge
    par = body(theta=0.0, lane=0)
    assert par.gap_ahead_cm(1, 100.0, +1) == math.inf  # no run in the free lane


# --- squeeze law -----------------------------------------------------------------------------


def test_squeeze_law_endpoints_and_linearity() -> None:
    assert squeeze_law(0.0, W, 0.2) == 0.2
    assert squeeze_law(W, W, 0.2) == 1.0 and squeeze_law(2 * W, W, 0.2) == 1.0
    assert squeeze_law(W / 2, W, 0.2) == pytest.approx(0.6)
    assert squeeze_law(-1.0, W, 0.3) == 0.3


def test_squeeze_probability_of_a_body_by_lane() -> None:
    ph = FaultPhysicsParams(squeeze_no_gap=0.2)
    perp = body(theta=90.0, lane=0, physics=ph)
    assert perp.squeeze_probability(0) == pytest.approx(0.2)  # against that wall: no gap
    assert perp.squeeze_probability(1) == pytest.approx(0.2 + 0.8 * 8.0 / 20.0)  # nearly total obstruction
    par = body(theta=0.0, lane=0, physics=ph)
    assert par.squeeze_probability(1) == 1.0  # a free lane
    assert par.squeeze_probability(0) == pytest.approx(0.2)


# --- the contact rule ------------------------------------------------------------------------


def test_friction_radius_is_the_mean_distance_of_the_footprint() -> None:
    n = 1000
    xs = (np.arange(n) + 0.5) / n * L - L / 2
    ys = (np.arange(n) + 0.5) / n * W - W / 2
    grid = np.hypot(*np.meshgrid(xs, ys)).mean()
    assert mean_radius(L, W) == pytest.approx(grid, rel=1e-5)
    assert body().friction_radius_cm == mean_radius(L, W)
    assert body(physics=FaultPhysicsParams(friction_radius_cm=7.0)).friction_radius_cm == 7.0


def test_central_contact_only_translates_one_cell() -> None:
    f = body(theta=0.0, lane=0)  # y = 10 = the centre of lane 0: lever arm 0
    assert f.contact_motion(0, -1) == (-DX, 0.0)
    assert f.contact(0, -1, push=True)
    assert (f.x_cm, f.phi_deg, f.span(0)) == (146.0, 0.0, (33, 41))
    f.tunnel.check([(f.code, f.cells())])


def test_off_centre_contact_turns_like_a_lever() -> None:
    """Perpendicular against wall 0 (y = 16); a robot in lane 1 meets it at y = (20 + 32) / 2 = 26."""
    f = body(theta=90.0, lane=0)
    c2 = mean_radius(L, W) ** 2
    e = 26.0 - 16.0
    shift, turn = f.contact_motion(1, -1)  # going home
    assert shift == pytest.approx(-DX * c2 / (c2 + e * e))
    assert turn == pytest.approx(math.degrees(DX * e / (c2 + e * e)))
    top_before = top_end(f)
    assert f.contact(1, -1)
    top_after = top_end(f)
    # the pressed end (the top, in lane 1) goes with the robot, further than the centre does
    assert top_after[0] - top_before[0] < shift < 0.0
    assert f.theta_deg == pytest.approx(90.0 - turn)  # toward parallel


@pytest.mark.parametrize("lane", [0, 1])
@pytest.mark.parametrize("y", [16.0, 20.0, 24.0])
def test_push_home_turns_a_perpendicular_body_toward_parallel(lane: int, y: float) -> None:
    f = body(theta=90.0, y=y)
    assert f.contact_point_y(lane) != f.y_cm  # off-centre in every case here
    assert f.contact(lane, -1, push=True) and f.theta_deg < 90.0


def test_symmetric_contacts_give_zero_mean_rotation() -> None:
    f = body(theta=90.0, y=20.0)  # centred: the lanes meet it at +-10 cm
    (s0, t0), (s1, t1) = f.contact_motion(0, -1), f.contact_motion(1, -1)
    assert t0 == pytest.approx(-t1) and t0 != 0.0 and s0 == pytest.approx(s1)
    for d in (-1, 1):
        assert f.contact_motion(0, d)[1] == pytest.approx(-f.contact_motion(1, d)[1])
    tilted = body(theta=30.0, y=20.0)
    assert tilted.contact_motion(0, 1)[1] + tilted.contact_motion(1, 1)[1] == pytest.approx(0.0, abs=1e-12)
    # the opposite direction turns it the opposite way
    assert f.contact_motion(1, 1)[1] == pytest.approx(-f.contact_motion(1, -1)[1])


def test_walls_keep_the_body_inside() -> None:
    f = body(theta=90.0, lane=0)
    for _ in range(6):  # turn it through the diagonal: the wall moves it off y = 16
        assert f.contact(1, -1)
        h = f.half_across_cm
        assert h - 1e-9 <= f.y_cm <= T - h + 1e-9
    narrow = body(theta=90.0, lane=0, tunnel_width=36.0)  # the diagonal (37.7 cm) does not fit in 36
    before = state(narrow)
    moved = [narrow.contact(1, -1) for _ in range(20)]
    assert narrow.theta_deg > 60.0 and not moved[-1]  # it jams short of the diagonal
    assert state(narrow) != before


def test_moves_are_all_or_nothing() -> None:
    f = body(theta=90.0, lane=0)
    f.tunnel.fill(0, f.span(0)[0] - 1, f.span(0)[0], 3)  # a robot right behind it in lane 0
    before = state(f)
    assert not f.contact(0, -1, push=True)  # central enough to need that cell: refused whole
    assert state(f) == before
    assert f.contact(0, +1)  # the other way is free
    assert f.x_cm > 150.0


def test_blocked_move_changes_nothing_in_the_tunnel() -> None:
    t = Tunnel(N)
    f = body(theta=0.0, lane=0, tunnel=t)
    lo, _ = f.span(0)
    t.fill(0, lo - 1, lo, 7)
    grid = [row[:] for row in t.occ]
    assert not f.contact(0, -1)
    assert t.occ == grid and (f.x_cm, f.phi_deg) == (150.0, 0.0)


def test_face_is_a_dead_end() -> None:
    f = body(x=N * DX - 12.0, theta=90.0, lane=0)
    for _ in range(10):
        f.contact(0, +1)
    assert f.hi == N and not f.exited  # pressed against the face, it stops there
    before = state(f)
    f2_moved = f.contact(0, +1)
    assert not f2_moved and state(f) == before


def test_pushed_past_home_it_has_left() -> None:
    f = body(x=18.0, theta=0.0, lane=0)  # lo = 0: touching the home end
    moved = 0
    while not f.exited:
        assert f.contact(0, -1, push=True)
        moved += 1
        assert moved < 10
    assert f.x_cm < 0.0 and f.cells() == set() and f.tunnel.cells_of(f.code) == set()
    assert f.lanes == () and not f.contact(0, -1) and not f.contact(0, 1)  # gone for good


def test_fold_phi() -> None:
    assert [fold_phi(a) for a in (0.0, 90.0, -90.0, 100.0, -100.0, 180.0, 270.0)] == [0, 90, 90, -80, 80, 0, 90]


# --- parameters ------------------------------------------------------------------------------


def test_tunnel_width_must_hold_two_robots() -> None:
    with pytest.raises(ParamError, match="tunnel_width_cm = 30.*allowed >= 2 \\* robot_width_cm = 40") as e:
        Params().with_overrides({"tunnel_width_cm": 30.0})
    assert "\n" not in str(e.value)


def test_a_fault_must_fit_across_the_tunnel() -> None:
    with pytest.raises(ParamError, match="faults.theta_deg = 60") as e:
        Params().with_overrides(
            {"tunnel_width_cm": 36.0, "robot_width_cm": 18.0, "faults": [{"x_cm": 150.0, "theta_deg": 60.0}]}
        )
    assert "\n" not in str(e.value)
    Params().with_overrides({"faults": [{"x_cm": 150.0, "theta_deg": 60.0}]})  # fits in 40 cm


def test_lane_change_time_is_sideways_travel_over_a_lane() -> None:
    p = Params()
    assert p.lane_change_s == p.tunnel_width_cm / 2 / p.speed_cm_s == 2.0


def test_the_model_gives_the_body_the_tunnels_width() -> None:
    """A wider tunnel is wider for the faulty body too (the model passes tunnel_width_cm on)."""
    from acr_des import load_scenario
    from acr_des.engine.model import Model

    wide = load_scenario("paper").with_overrides({"tunnel_width_cm": 50.0})
    (f,) = Model(wide, 0).faults
    assert f.tunnel_width_cm == 50.0


@pytest.mark.parametrize(
    ("faults", "message"),
    [
        ([Fault(x_cm=5.0, theta_deg=0.0)], "reach into the home area"),
        ([Fault(x_cm=299.0, theta_deg=0.0)], "reach past the face"),
        ([Fault(x_cm=100.0, theta_deg=90.0), Fault(x_cm=104.0, theta_deg=90.0)], "overlaps another faulty robot"),
    ],
)
def test_params_rejects_the_placements_the_model_would(faults, message) -> None:
    """Footprint checks are one pure function (geometry.placement_error): Params and Model agree."""
    from acr_des import ParamError, load_scenario

    with pytest.raises(ParamError, match=message):
        load_scenario("paper").with_overrides({"faults": faults})


def test_placement_error_checks_and_takes_nothing() -> None:
    """Checking a footprint must not claim it: the runs held are the same after the check, either way."""
    from acr_des.core.geometry import footprint, placement_error, take

    p = Params()
    n = lattice_cells(p.tunnel_length_cm, p.cell_cm, body_cells(p.robot_length_cm, p.cell_cm))
    spans = footprint(150.0, 90.0, 0, p.cell_cm, p.robot_length_cm, p.robot_width_cm, p.tunnel_width_cm)
    taken: dict[int, list[tuple[int, int]]] = {}
    assert placement_error(spans, n, taken, 150.0) is None and taken == {}
    take(spans, taken)
    held = {k: list(v) for k, v in taken.items()}
    assert len(held) == 2  # a perpendicular body holds both lanes
    assert "overlaps" in (placement_error(spans, n, taken, 150.0) or "") and taken == held


# --- friction at the contact point (fault_physics.friction; issue 17, item 3) ---------------

MU = FaultPhysicsParams(friction=0.5)


def test_friction_slides_the_body_away_from_the_pushing_lane_exactly() -> None:
    """Perpendicular, centred (y = 20): lane 0 meets it at y = (4 + 20) / 2 = 12, e = -8."""
    f = body(theta=90.0, y=20.0, physics=MU)
    c2 = mean_radius(L, W) ** 2
    shift, turn = f.contact_motion(0, -1)
    assert shift == pytest.approx(-DX * c2 / (c2 + 64.0))
    assert f.contact_lateral(0, shift) == pytest.approx(0.5 * DX * c2 / (c2 + 64.0))
    assert f.contact(0, -1, push=True)
    assert f.x_cm == pytest.approx(150.0 + shift) and f.phi_deg == pytest.approx(90.0 + turn)
    assert f.y_cm == pytest.approx(20.0 + 0.5 * abs(shift))  # toward the wall of lane 1
    f.tunnel.check([(f.code, f.cells())])


def test_friction_is_symmetric_between_the_lanes() -> None:
    f = body(theta=90.0, y=20.0, physics=MU)
    for d in (-1, 1):
        s0, s1 = f.contact_motion(0, d)[0], f.contact_motion(1, d)[0]
        assert f.contact_lateral(0, s0) == pytest.approx(-f.contact_lateral(1, s1)) != 0.0
    tilted = body(theta=30.0, y=20.0, physics=MU)
    s0, s1 = tilted.contact_motion(0, -1)[0], tilted.contact_motion(1, -1)[0]
    assert tilted.contact_lateral(0, s0) == pytest.approx(-tilted.contact_lateral(1, s1))


def test_friction_off_or_a_central_contact_moves_nothing_sideways() -> None:
    f = body(theta=0.0, lane=0, physics=MU)  # y = 10: lane 0 meets it at its centre line
    assert f.contact_lateral(0, -DX) == 0.0
    assert f.contact(0, -1, push=True) and f.y_cm == 10.0
    g = body(theta=90.0, y=20.0)  # mu = 0 (body()'s default)
    assert g.contact_lateral(0, -DX) == 0.0
    assert g.contact(0, -1, push=True) and g.y_cm == 20.0


def test_the_wall_stops_the_slide() -> None:
    """Against the wall of lane 1 (y = T - h), a push from lane 0 slides it no further: y = T - h(new angle)."""
    f = body(theta=90.0, y=24.0, physics=MU)
    assert f.contact(0, -1, push=True)
    assert f.y_cm == pytest.approx(T - half_across(L, W, f.phi_deg))


def test_friction_widens_the_gap_on_the_pushing_side() -> None:
    """A parallel body across the middle (y = 20) leaves 10 cm each side; a push from lane 0 with
    friction widens lane 0's gap more than the same push without (it also turns the body)."""
    gaps = []
    for mu in (0.0, 1.0):
        f = body(x=200.0, theta=0.0, y=20.0, physics=FaultPhysicsParams(friction=mu))
        assert f.gap_cm(0) == pytest.approx(10.0)
        assert f.contact(0, -1, push=True)
        gaps.append(f.gap_cm(0))
    assert gaps[1] > gaps[0]
