"""The pure core, without SimPy: tunnel lattice, contact map and R_c, faulty-robot mechanics, RNG streams."""

from __future__ import annotations

import math

import numpy as np
import pytest

from acr_des.core.contact_map import ContactMap, logistic, share_maps
from acr_des.core.fault import reflect_angle
from acr_des.core.rng import STREAM_NAMES, Stream, Streams, as_seed_sequence, child
from acr_des.core.tunnel import FREE, Tunnel, fault_code, is_fault_code
from acr_des.params import ContactMapParams

# --- tunnel --------------------------------------------------------------------------------


def test_tunnel_fill_clear_and_span() -> None:
    t = Tunnel(10)
    assert t.span_free(0, -5, 10) and not t.span_free(0, 0, 11)  # home is free, past the face is not
    t.fill(0, -3, 2, 7)  # clipped to cells 0, 1
    assert t.occ[0][:3] == [7, 7, FREE] and t.occupant(0, -1) == FREE and t.occupant(0, 10) == FREE
    assert not t.span_free(0, 1, 3) and t.span_free(0, 1, 3, allow=7) and t.span_free(1, 0, 10)
    t.clear(0, 0, 10, 8)  # someone else's cells are not cleared
    assert t.occ[0][:2] == [7, 7]
    t.clear(0, 0, 10, 7)
    assert t.occ[0] == [FREE] * 10
    with pytest.raises(ValueError):
        Tunnel(0)


def test_tunnel_fill_refuses_cells_another_body_holds() -> None:
    t = Tunnel(10)
    t.fill(0, 2, 5, 3)
    t.fill(0, 4, 7, 3)  # over its own cells and free ones: fine
    with pytest.raises(AssertionError, match="hold another body"):
        t.fill(0, 6, 8, fault_code(0))  # cell 6 is robot 3's
    assert t.occ[0] == [FREE, FREE, 3, 3, 3, 3, 3, FREE, FREE, FREE]  # nothing written
    t.fill(1, 6, 8, fault_code(0))  # the other lane is free


def test_tunnel_check_catches_double_claims_and_strays() -> None:
    t = Tunnel(6)
    t.fill(1, 2, 4, 0)
    t.check([(0, {(1, 2), (1, 3)})])
    with pytest.raises(AssertionError, match="claimed by"):
        t.check([(0, {(1, 2), (1, 3)}), (1, {(1, 3)})])
    with pytest.raises(AssertionError, match="holds 0"):
        t.check([(0, {(1, 2)})])  # the grid holds a cell nobody claims


def test_fault_codes_never_collide_with_robots_or_free() -> None:
    codes = [fault_code(j) for j in range(5)]
    assert all(is_fault_code(c) for c in codes) and len(set(codes)) == 5
    assert not is_fault_code(FREE) and not any(is_fault_code(i) for i in range(5))


# --- contact map and R_c -------------------------------------------------------------------


def cmap(**kw: float) -> ContactMap:
    return ContactMap(ContactMapParams(**kw), tunnel_length_cm=300.0, robot_length_cm=32.0)


def test_algorithm_2_update() -> None:
    m = cmap(weight=2.0, w_robot=0.9, w_wall=0.8, decay=0.0)
    m.add(0.0, 41.0, sensed_robot=True)  # bin 10
    m.add(0.0, 41.0, sensed_robot=False)
    c_r, c_w = m.dense(0.0)
    assert c_r[10] == pytest.approx(0.9 * 2 + 0.2 * 2) and c_w[10] == pytest.approx(0.1 * 2 + 0.8 * 2)
    assert c_r.sum() == pytest.approx(c_r[10]) and m.touched_bins() == [10]
    assert m.bin_of(-50.0) == 0 and m.bin_of(1e9) == m.n_bins - 1 == 74


def test_decay_every_interval_with_and_without_floor() -> None:
    floored = cmap(decay=0.3, decay_interval_s=10.0, w_robot=1.0)
    floored.add(5.0, 100.0, True)  # c_r = 1 at tick 0
    assert floored.dense(9.99)[0][25] == pytest.approx(1.0)
    assert floored.dense(10.0)[0][25] == pytest.approx(0.7)
    assert floored.dense(30.0)[0][25] == pytest.approx(0.1)
    assert floored.dense(40.0)[0][25] == 0.0 and floored.dense(1e6)[0].min() == 0.0
    raw = cmap(decay=0.3, decay_interval_s=10.0, w_robot=1.0, floor_at_zero=False)
    raw.add(5.0, 100.0, True)
    assert raw.dense(40.0)[0][25] == pytest.approx(1.0 - 4 * 0.3)
    assert raw.dense(40.0)[1][0] == pytest.approx(-4 * 0.3)  # the paper's M = M - beta everywhere


def test_lazy_decay_equals_eager_floor() -> None:
    """Reading a bin after k ticks equals k applications of max(M - beta, 0)."""
    m = cmap(decay=0.25, decay_interval_s=1.0, w_robot=0.7)
    m.add(0.0, 10.0, True)
    m.add(3.5, 10.0, True)
    eager = max(max(0.7 - 3 * 0.25, 0.0) + 0.7, 0.0)
    for k in range(4, 10):
        eager = max(eager - 0.25, 0.0)
        assert m.dense(float(k))[0][2] == pytest.approx(eager)


def test_r_c_window_is_the_robot_length() -> None:
    m = cmap(decay=0.0, w_robot=1.0, w_wall=1.0)
    assert m.window_bins == 8
    assert m.r_c(0.0, 150.0) == 0.5  # empty map: no evidence either way
    m.set_bin(0.0, 37, 3.0, 0.0)  # bin 37 covers [148, 152)
    assert m.sums(0.0, 150.0) == (3.0, 0.0)
    assert m.r_c(0.0, 150.0) == pytest.approx(math.exp(3) / (math.exp(3) + 1))
    assert m.sums(0.0, 150.0 + 5 * 4) == (0.0, 0.0)  # bin 42: window 38..45 misses 37
    assert m.sums(0.0, 150.0 - 3 * 4) == (3.0, 0.0)  # bin 34: window 30..37 holds it
    assert m.sums(0.0, 0.0) == (0.0, 0.0) and m.sums(0.0, 300.0) == (0.0, 0.0)


def test_logistic_is_the_stable_softmax() -> None:
    for sr, sw in [(0.0, 0.0), (1.0, 3.0), (-2.0, 5.0), (30.0, -4.0)]:
        assert logistic(sr - sw) == pytest.approx(math.exp(sr) / (math.exp(sr) + math.exp(sw)), rel=1e-12)
    assert logistic(1e6) == 1.0 and logistic(-1e6) == 0.0
    assert logistic(math.inf) == 1.0 and logistic(-math.inf) == 0.0


def test_r_c_finite_when_both_rows_are_huge() -> None:
    m = cmap(decay=0.0)
    m.set_bin(0.0, 10, 1e308, 1e308)
    m.set_bin(0.0, 11, 1e308, 1e308)
    r = m.r_c(0.0, 42.0)
    assert math.isfinite(r) and 0.0 <= r <= 1.0


def test_share_maps_blends_symmetrically() -> None:
    a, b = cmap(decay=0.0, w_robot=1.0), cmap(decay=0.0, w_robot=1.0)
    a.add(0.0, 10.0, True)
    b.add(0.0, 100.0, True)
    share_maps(a, b, 1.0, 0.25)
    assert a.dense(1.0)[0][2] == pytest.approx(0.75) and b.dense(1.0)[0][2] == pytest.approx(0.25)
    assert a.dense(1.0)[0][25] == pytest.approx(0.25) and b.dense(1.0)[0][25] == pytest.approx(0.75)
    assert a.dense(1.0)[0].sum() + b.dense(1.0)[0].sum() == pytest.approx(2.0)  # mass conserved


# --- faulty robot (its geometry: tests/test_fault_geometry.py) ----------------------------


def test_reflect_angle_folds_into_0_90() -> None:
    assert [reflect_angle(a) for a in (-10.0, 0.0, 45.0, 95.0, 180.0, 200.0, 370.0)] == [10, 0, 45, 85, 0, 20, 10]


# --- RNG streams ---------------------------------------------------------------------------


def test_streams_are_named_spawned_children() -> None:
    s = Streams(123)
    ss = np.random.SeedSequence(123)
    for i, name in enumerate(STREAM_NAMES):
        ref = np.random.Generator(np.random.PCG64(child(ss, i))).random(1100)
        got = [getattr(s, name).uniform() for _ in range(1100)]  # crosses the 512-draw buffer twice
        assert got == ref.tolist(), name
    assert child(ss, 2).spawn_key == np.random.SeedSequence(123).spawn(3)[2].spawn_key
    assert ss.n_children_spawned == 0  # child() does not mutate


def test_stream_normals_and_exponentials() -> None:
    ss = np.random.SeedSequence(5)
    z = [Stream(ss).normal() for _ in range(1)]
    ref = np.random.Generator(np.random.PCG64(ss)).standard_normal(600)
    st = Stream(ss)
    assert z[0] == ref[0] and [st.normal() for _ in range(600)] == ref.tolist()
    u = np.random.Generator(np.random.PCG64(ss)).random(3)
    st = Stream(ss)
    assert [st.exponential(20.0) for _ in range(3)] == pytest.approx((-20.0 * np.log1p(-u)).tolist(), rel=1e-12)


def test_streams_differ_and_seeds_are_validated() -> None:
    s = Streams(1)
    first = {name: getattr(s, name).uniform() for name in STREAM_NAMES}
    assert len(set(first.values())) == len(STREAM_NAMES)
    assert Streams(2).motion.uniform() != Streams(1).motion.uniform()
    assert Streams(np.random.SeedSequence(1)).motion.uniform() == Streams(1).motion.uniform()
    assert as_seed_sequence(np.int64(4)).entropy == 4
    for bad in (-1, 1.5, "3", True, None):
        with pytest.raises(ValueError, match="seed"):
            as_seed_sequence(bad)  # type: ignore[arg-type]
