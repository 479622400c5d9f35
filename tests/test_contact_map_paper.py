"""The contact map as the paper states it: weights from the sensor, decay only inside trips, R_c."""

from __future__ import annotations

import math

import numpy as np
import pytest

from acr_des import ParamError, Params
from acr_des.core.contact_map import ContactMap, share_maps
from acr_des.params import ContactMapParams, one_contact_r_c


def robot_map(**overrides: object) -> ContactMap:
    return ContactMap.for_params(Params().with_overrides(dict(overrides)))


# --- weights -----------------------------------------------------------------------------------


def test_weights_default_to_the_sensor_accuracy() -> None:
    assert Params().map_weights == (0.9, 0.9)
    assert Params().with_overrides({"sensing.misread_probability": 0.25}).map_weights == (0.75, 0.75)
    set_one = Params().with_overrides({"sensing.misread_probability": 0.25, "contact_map.w_robot": 0.95})
    assert set_one.map_weights == (0.95, 0.75)
    m = ContactMap.for_params(set_one)
    assert (m.w_robot, m.w_wall) == (0.95, 0.75)


def test_unset_weights_survive_overrides_of_the_sensor() -> None:
    """The weights stay unset in the parameters, so a later misread override still moves them."""
    p = Params().with_overrides({"sensing.misread_probability": 0.2})
    assert p.contact_map.w_robot is None and p.to_dict()["contact_map"]["w_robot"] is None
    q = Params.from_dict(p.to_dict()).with_overrides({"sensing.misread_probability": 0.3})
    assert q.map_weights == pytest.approx((0.7, 0.7))


def test_update_uses_the_resolved_weights() -> None:
    m = robot_map(**{"sensing.misread_probability": 0.2})
    m.add(0.0, 41.0, sensed_robot=True)
    m.add(0.0, 81.0, sensed_robot=False)
    c_r, c_w = m.dense(0.0)
    assert (c_r[10], c_w[10]) == pytest.approx((0.8, 0.2))
    assert (c_r[20], c_w[20]) == pytest.approx((0.2, 0.8))


def test_map_without_params_falls_back_to_the_default_sensor() -> None:
    m = ContactMap(ContactMapParams(), 300.0, 32.0)
    assert (m.w_robot, m.w_wall) == (0.9, 0.9)


# --- R_c ---------------------------------------------------------------------------------------


def test_r_c_is_the_papers_ratio_of_exponentials() -> None:
    m = robot_map(**{"contact_map.decay": 0.0})
    rng = np.random.default_rng(3)
    for x, robot in zip(rng.uniform(100, 200, 25), rng.uniform(size=25) < 0.6, strict=True):
        r = m.update(0.0, float(x), bool(robot))
        s_r, s_w = m.sums(0.0, float(x))
        assert r == pytest.approx(math.exp(s_r) / (math.exp(s_r) + math.exp(s_w)), rel=1e-12)


def test_fixed_push_probability_is_r_c_after_one_robot_contact() -> None:
    p = Params()
    r_c = ContactMap.for_params(p).update(0.0, 150.0, sensed_robot=True)
    w_r, _ = p.map_weights
    paper = math.exp(w_r * 1.0) / (math.exp(w_r * 1.0) + math.exp((1 - w_r) * 1.0))  # Algorithm 2, one bin
    assert r_c == pytest.approx(paper, rel=1e-12)
    fixed = Params(policy="push_fixed").policy_config.probability  # type: ignore[attr-defined]
    assert fixed == pytest.approx(r_c, rel=1e-12)
    assert one_contact_r_c(0.9) == pytest.approx(r_c, rel=1e-12)
    # push_fixed writes the number out (policies import no parameters): equal to the last bit
    assert fixed == one_contact_r_c(1.0 - p.sensing.misread_probability, p.contact_map.weight)
    assert round(fixed, 2) == 0.69


# --- decay only during trips ---------------------------------------------------------------------


def test_no_decay_while_paused() -> None:
    m = robot_map()
    m.add(0.0, 100.0, True)
    m.pause(5.0)
    assert m.paused
    assert m.dense(5.0)[0][25] == pytest.approx(0.9)
    assert m.dense(1e5)[0][25] == pytest.approx(0.9)
    assert m.r_c(1e5, 100.0) == m.r_c(5.0, 100.0)


def test_exact_decay_across_pause_and_resume() -> None:
    """dC = 10, beta = 0.05: decays at 10, 20, 30; paused 35..100; one at 100 (t - t_prev = 70 >= dC,
    Algorithm 1's first check in the new trip); then at 110 and 120."""
    m = robot_map()
    m.add(0.0, 100.0, True)  # c_r = 0.9
    m.pause(35.0)
    assert m.tick(60.0) == 3
    m.resume(100.0)
    assert m.tick(100.0) == 4 and m.tick(109.9) == 4 and m.tick(110.0) == 5
    assert m.dense(125.0)[0][25] == pytest.approx(0.9 - 6 * 0.05)
    always = robot_map(**{"contact_map.decay_during": "always"})
    always.add(0.0, 100.0, True)
    always.pause(35.0)  # a no-op
    always.resume(100.0)
    assert always.dense(125.0)[0][25] == pytest.approx(0.9 - 12 * 0.05)


def test_short_pause_gives_no_extra_decay() -> None:
    m = robot_map()
    m.pause(35.0)
    m.resume(38.0)  # 38 - 30 < dC: no decay on resuming; the next one at 40 as if never paused
    assert m.tick(39.9) == 3 and m.tick(40.0) == 4


def test_lazy_decay_equals_algorithm_1_stepped() -> None:
    """Against a brute-force run of Algorithm 1's loops on a 0.5 s clock: same map at every step."""
    dt, dc, beta = 0.5, 10.0, 0.05
    rng = np.random.default_rng(11)
    m = robot_map()
    ref = np.zeros((2, m.n_bins))
    t_prev, active = 0.0, True
    for step in range(1, 2400):
        t = step * dt
        u = rng.uniform()
        if active and t - t_prev >= dc:  # the decay step inside the trip loops
            ref = np.maximum(ref - beta, 0.0)
            t_prev = t
        if active and u < 0.01:  # the trip ends (after its loop's last pass)
            m.pause(t)
            active = False
        elif not active and u < 0.03:  # a trip begins: its loop's first pass checks at once
            m.resume(t)
            active = True
            if t - t_prev >= dc:
                ref = np.maximum(ref - beta, 0.0)
                t_prev = t
        if active and rng.uniform() < 0.05:
            x = float(rng.uniform(0, 300))
            robot = bool(rng.uniform() < 0.5)
            b = m.bin_of(x)
            w = 0.9 if robot else 0.1
            ref[0, b] += w
            ref[1, b] += 1 - w
            m.add(t, x, robot)
        if step % 37 == 0:
            c_r, c_w = m.dense(t)
            np.testing.assert_allclose(c_r, ref[0], atol=1e-12)
            np.testing.assert_allclose(c_w, ref[1], atol=1e-12)


def test_pause_and_resume_are_idempotent() -> None:
    m = robot_map()
    m.resume(3.0)  # already running
    m.pause(12.0)
    m.pause(50.0)  # already paused: the clock stays at 12
    m.resume(55.0)
    assert m.tick(55.0) == 2 and m.tick(64.9) == 2 and m.tick(65.0) == 3


def test_share_maps_reads_each_map_on_its_own_clock() -> None:
    a, b = robot_map(), robot_map()
    a.add(0.0, 100.0, True)
    b.add(0.0, 100.0, True)
    a.pause(5.0)  # a rests, b keeps decaying
    share_maps(a, b, 40.0, 0.5)
    want = 0.5 * 0.9 + 0.5 * (0.9 - 4 * 0.05)
    assert a.dense(40.0)[0][25] == pytest.approx(want) and b.dense(40.0)[0][25] == pytest.approx(want)


def test_bad_choices_name_the_field() -> None:
    for key, value in (("contact_map.decay_during", "sometimes"), ("contact_trigger", "wall")):
        with pytest.raises(ParamError, match=key.replace(".", r"\.") + ".*allowed") as e:
            Params().with_overrides({key: value})
        assert "\n" not in str(e.value)
