"""Parameters: scenarios, overrides, round trips and validation (one-line errors naming the field)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest

from acr_des import Fault, ParamError, Params, load_scenario, scenario_names
from acr_des.params import describe_fields
from acr_des.params.params import parameter_fields
from acr_des.policies import KNOBS, REGISTRY, Policy, PolicyConfig, knob
from acr_des.policies.push_fixed import PushFixed


def every_flat_name() -> set[str]:
    """Every dotted name a Params can have: the default's, plus each policy's own parameters."""
    return set().union(*(Params(policy=name).flat() for name in REGISTRY))


def test_paper_scenario_is_the_papers_experiment() -> None:
    p = load_scenario("paper")
    assert (p.n_robots, p.tunnel_length_cm, p.duration_s) == (3, 300.0, 1800.0)
    assert len(p.faults) == 1
    f = p.faults[0]
    assert f.present_at_start and f.x_cm == 150.0 and f.theta_deg == 90.0


def test_builtin_scenarios() -> None:
    names = scenario_names()
    assert {"paper", "no_fault", "midrun_failure"} <= set(names)
    assert load_scenario("no_fault").faults == ()
    mid = load_scenario("midrun_failure").faults
    assert len(mid) == 1 and not mid[0].present_at_start and mid[0].robot == 0 and mid[0].at_s == 600.0


def test_params_are_frozen_and_overrides_make_new_objects() -> None:
    p = load_scenario("paper")
    q = p.with_overrides({"policy": "baseline", "contact_map.decay": 0.1, "n_robots": 5})
    assert (p.policy, p.contact_map.decay, p.n_robots) != (q.policy, q.contact_map.decay, q.n_robots)
    assert (q.policy, q.contact_map.decay, q.n_robots) == ("baseline", 0.1, 5)
    assert q.faults == p.faults  # untouched fields carry over
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.n_robots = 4  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.contact_map.decay = 1.0  # type: ignore[misc]


def test_override_forms() -> None:
    p = Params()
    nested = p.with_overrides({"sensing": {"misread_probability": 0.2}})
    dotted = p.with_overrides({"sensing.misread_probability": 0.2})
    assert nested == dotted and nested.sensing.position_noise_cm == p.sensing.position_noise_cm
    faults = [Fault(x_cm=100.0, theta_deg=45.0), Fault(robot=0, at_s=600.0)]
    q = p.with_overrides({"faults": faults})
    assert q.faults == tuple(faults)
    assert p.with_overrides({"faults": [{"x_cm": 100.0, "theta_deg": 45.0}]}).faults == (faults[0],)
    assert q.with_overrides({"faults": []}).faults == ()


@pytest.mark.parametrize("name", ["paper", "no_fault", "midrun_failure"])
def test_dict_round_trip(name: str) -> None:
    p = load_scenario(name)
    assert Params.from_dict(p.to_dict()) == p
    flat = p.flat()
    assert flat["contact_map.decay"] == p.contact_map.decay
    assert flat["fault_physics.push_success"] == p.fault_physics.push_success
    assert all(not isinstance(v, dict) for v in flat.values())


def test_toml_file_scenario_equals_builtin(tmp_path: Path) -> None:
    text = (Path(__file__).resolve().parent.parent / "acr_des" / "scenarios" / "paper.toml").read_text()
    path = tmp_path / "mine.toml"
    path.write_text(text + "\n[sensing]\nmisread_probability = 0.25\n")
    p = load_scenario(path)
    assert p == load_scenario("paper").with_overrides({"sensing.misread_probability": 0.25})
    assert load_scenario(str(path)) == p


def test_every_parameter_is_documented() -> None:
    rows = describe_fields()
    names = [r[0] for r in rows]
    assert sorted(names) == sorted(every_flat_name()), "a parameter listed twice, or one missing"
    for (name, default, unit, rng, doc, _source), (_, f) in zip(rows, parameter_fields(), strict=True):
        assert doc, f"{name} has no meaning"
        if isinstance(default, (int, float)) and not isinstance(default, bool):
            assert rng, f"{name} has no allowed range"
            # a fraction in [0, 1] needs no unit; a count or weight says so in its field (unitless=True)
            assert unit or rng == "[0, 1]" or f.metadata.get("unitless"), f"{name} has no unit (or unitless=True)"


def test_a_knob_name_of_another_policy_is_a_one_line_error_naming_both() -> None:
    """Two meanings of policy.radius_cm would be two rows of acr-des params: refused where the class is defined."""

    @dataclasses.dataclass(frozen=True)
    class ReuseConfig(PolicyConfig):
        radius_cm: float = knob(1.0, "cm", 0.0, None, "a different radius", source="judgement")

    with pytest.raises(TypeError) as err:

        class Reuse(Policy):
            name = "knob_reuse_test"
            Config = ReuseConfig

    msg = str(err.value)
    assert "\n" not in msg and "'knob_reuse_test'" in msg and "'acr_trips'" in msg and "policy.radius_cm" in msg
    assert "knob_reuse_test" not in REGISTRY and KNOBS["radius_cm"][0] == "acr_trips"  # nothing registered


def test_a_policy_that_keeps_its_parents_config_shares_its_knobs() -> None:
    """The same fields reached through two policies are one knob, one row."""
    try:

        class Keeps(PushFixed):
            name = "keeps_config_test"

        assert [name for name, _ in parameter_fields()].count("policy.probability") == 1
    finally:
        REGISTRY.pop("keeps_config_test", None)


def test_unitless_parameters_are_marked_in_their_fields() -> None:
    """The mark the unit rule reads: counts and weights outside [0, 1], and nothing with a unit."""
    marked = {name for name, f in parameter_fields() if f.metadata.get("unitless")}
    assert {"n_robots", "face_capacity", "contact_map.weight", "fault_physics.friction"} <= marked
    assert not {name for name, f in parameter_fields() if f.metadata.get("unitless") and f.metadata["unit"]}


# (override, the field the message must name, a word of what is allowed)
BAD = [
    ({"reversal_probability": 1.5}, "reversal_probability", "[0, 1]"),
    ({"reversal_probability": -0.1}, "reversal_probability", "[0, 1]"),
    ({"sensing.misread_probability": 2.0}, "sensing.misread_probability", "[0, 1]"),
    ({"fault_physics.push_success": -1.0}, "fault_physics.push_success", "[0, 1]"),
    ({"contact_map.w_robot": 1.01}, "contact_map.w_robot", "[0, 1]"),
    ({"robot_length_cm": -3.0}, "robot_length_cm", "(0, inf)"),
    ({"tunnel_length_cm": -300.0}, "tunnel_length_cm", "(0, inf)"),
    ({"sensing.position_noise_cm": -1.0}, "sensing.position_noise_cm", "[0, inf)"),
    ({"cell_cm": 0.0}, "cell_cm", "(0, inf)"),
    ({"cell_cm": 40.0}, "cell_cm", "robot_length_cm"),
    ({"tunnel_length_cm": 20.0}, "tunnel_length_cm", "allowed"),
    ({"duration_s": 0.0}, "duration_s", "(0, inf)"),
    ({"duration_s": math.inf}, "duration_s", "(0, inf)"),
    ({"n_robots": 0}, "n_robots", "[1,"),
    ({"n_robots": 2.5}, "n_robots", "integer"),
    ({"speed_cm_s": "fast"}, "speed_cm_s", "number"),
    ({"contact_map.floor_at_zero": 1}, "contact_map.floor_at_zero", "true or false"),
    ({"maneuver_min_s": 9.0}, "maneuver_min_s", "maneuver_max_s"),
    ({"policy": "greedy"}, "policy", "baseline"),
    ({"faults": [Fault(x_cm=400.0, theta_deg=90.0)]}, "faults.x_cm", "(0, 300)"),
    ({"faults": [{"x_cm": -5.0}]}, "faults.x_cm", "(0, 300)"),
    ({"faults": [{"x_cm": 299.0, "theta_deg": 0.0}]}, "faults.x_cm", "face"),
    ({"faults": [{"x_cm": 150.0, "theta_deg": 100.0}]}, "faults.theta_deg", "[0, 90]"),
    ({"faults": [{"x_cm": 150.0, "lane": 2}]}, "faults.lane", "0 or 1"),
    ({"faults": [{"robot": 5, "at_s": 1.0}]}, "faults.robot", "0 to 2"),
    ({"faults": [{"robot": 0}]}, "faults.at_s", ">= 0"),
    ({"faults": [{"x_cm": 150.0, "bogus": 1}]}, "bogus", "unknown"),
    ({"nope": 1}, "nope", "unknown"),
    ({"contact_map.nope": 1}, "nope", "unknown"),
    ({"nope.x": 1}, "nope", "unknown"),
    ({"contact_map": 3}, "contact_map", "table"),
]


@pytest.mark.parametrize(("override", "field", "allowed"), BAD, ids=[str(b[0]) for b in BAD])
def test_bad_values_give_one_line_naming_the_field(override: dict, field: str, allowed: str) -> None:
    p = load_scenario("paper")
    with pytest.raises(ParamError) as e:
        # faults are checked against the tunnel when the model is built, others at construction
        from acr_des.engine.model import Model

        Model(p.with_overrides(override), 0)
    msg = str(e.value)
    assert "\n" not in msg
    assert field in msg and allowed in msg, msg


def test_close_misspelling_gets_a_hint() -> None:
    with pytest.raises(ParamError, match="did you mean reversal_probability"):
        Params().with_overrides({"reversal_probabilty": 0.5})


def test_unknown_and_malformed_scenarios(tmp_path: Path) -> None:
    with pytest.raises(ParamError, match="'nope' is unknown.*paper"):
        load_scenario("nope")
    bad = tmp_path / "bad.toml"
    bad.write_text('policy = "acr"\nn_robots = [\n')
    with pytest.raises(ParamError, match="malformed TOML"):
        load_scenario(bad)
    with pytest.raises(ParamError, match="does not exist"):
        load_scenario(tmp_path / "missing.toml")
    wrong = tmp_path / "wrong.toml"
    wrong.write_text('policy = "acr"\n[sensing]\nmisread_probability = 2.0\n')
    with pytest.raises(ParamError, match=r"sensing\.misread_probability = 2\.0 is out of range"):
        load_scenario(wrong)


def test_fault_needs_exactly_one_of_its_forms() -> None:
    with pytest.raises(ParamError, match="exactly one of x_cm"):
        Fault()
    with pytest.raises(ParamError, match="exactly one of x_cm"):
        Fault(x_cm=150.0, robot=0, at_s=1.0)
    with pytest.raises(ParamError, match="exactly one of x_cm"):
        Fault(robot=0, at_s=1.0, x_range_cm=(0.0, 100.0))
    with pytest.raises(ParamError, match="x_range_cm"):
        Fault(at_s=1.0, x_range_cm=(100.0, 50.0))
    with pytest.raises(ParamError, match="at_s"):
        Fault(x_range_cm=(0.0, 100.0))
    assert Fault(at_s=5.0, x_range_cm=[0, 100]).x_range_cm == (0.0, 100.0)
    assert Fault(robot=1, at_s=0.0).present_at_start is False
    assert Fault(x_cm=1.0).to_dict() == {"x_cm": 1.0, "lane": 0}


# --- core bugs found while writing these tests (see the report) ---------------------------


def test_faults_not_a_list_is_a_param_error() -> None:
    with pytest.raises(ParamError, match="faults"):
        Params().with_overrides({"faults": 3})


def test_map_snapshots_not_a_list_names_the_field() -> None:
    with pytest.raises(ParamError, match="map_snapshots_s"):
        Params().with_overrides({"map_snapshots_s": 5})


@pytest.mark.parametrize(
    "kwargs",
    [{"x_cm": True}, {"x_cm": 150.0, "theta_deg": True}, {"robot": 0, "at_s": True}, {"x_cm": 150.0, "lane": True}],
)
def test_fault_rejects_booleans(kwargs: dict) -> None:
    with pytest.raises(ParamError):
        Fault(**kwargs)


def test_scenario_directory_is_a_param_error(tmp_path: Path) -> None:
    with pytest.raises(ParamError):
        load_scenario(tmp_path)


@pytest.mark.parametrize(
    "overrides",
    [{"sensing": 0}, {"sensing": 0, "sensing.misread_probability": 0}, {"contact_map": "x", "contact_map.decay": 1}],
)
def test_a_group_set_to_a_plain_value_is_one_line(overrides):
    """Found by the fuzz test: a group replaced by a number, then a field of it, was a TypeError."""
    with pytest.raises(ParamError, match=r"^\w+ must be a table of parameters, got ") as e:
        Params().with_overrides(overrides)
    assert "\n" not in str(e.value)


# --- the [policy] table -----------------------------------------------------------------------


def test_policy_table_in_toml_and_the_flat_name_both_load(tmp_path: Path) -> None:
    table = tmp_path / "table.toml"
    table.write_text('[policy]\nname = "push_fixed"\nprobability = 0.3\n')
    p = load_scenario(table)
    assert p.policy == "push_fixed" and p.policy_config.probability == 0.3  # type: ignore[attr-defined]
    assert p.to_dict()["policy"] == {"name": "push_fixed", "probability": 0.3}
    assert p.flat()["policy"] == "push_fixed" and p.flat()["policy.probability"] == 0.3
    flat = tmp_path / "flat.toml"
    flat.write_text('policy = "push_fixed"\n')
    assert load_scenario(flat) == Params(policy="push_fixed")
    assert Params.from_dict(p.to_dict()) == p


def test_old_flat_policy_keys_still_load(tmp_path: Path) -> None:
    """A scenario or sweep folder from before the table: its knob goes to its policy, else it had no effect."""
    old = tmp_path / "old.toml"
    old.write_text('policy = "push_fixed"\nfixed_push_probability = 0.25\nshare_weight = 0.9\n')
    assert load_scenario(old) == Params(policy={"name": "push_fixed", "probability": 0.25})
    old.write_text('policy = "acr_share"\nfixed_push_probability = 0.25\nshare_weight = 0.9\n')
    assert load_scenario(old).policy_config.share_weight == 0.9  # type: ignore[attr-defined]
    old.write_text('policy = "acr"\nfixed_push_probability = 0.25\n')
    assert load_scenario(old) == Params()


def test_old_flat_policy_key_as_override_says_where_it_went() -> None:
    with pytest.raises(ParamError) as e:
        Params(policy="push_fixed").with_overrides({"fixed_push_probability": 0.3})
    msg = str(e.value)
    assert "\n" not in msg and "policy.probability" in msg and "push_fixed" in msg


def test_policy_overrides() -> None:
    p = Params(policy="push_fixed")
    q = p.with_overrides({"policy.probability": 0.3})
    assert q.policy_config.probability == 0.3  # type: ignore[attr-defined]
    assert q.with_overrides({"policy": "push_fixed"}) == q  # the same policy keeps its parameters
    assert q.with_overrides({"policy": "baseline"}) == Params(policy="baseline")  # another: its defaults
    assert q.with_overrides({"policy": "baseline"}).policy == "baseline"
    # the name first, whatever the order of the keys (a design with both columns)
    assert Params().with_overrides({"policy.probability": 0.3, "policy": "push_fixed"}) == q
    assert Params().with_overrides({"policy": {"name": "push_fixed", "probability": 0.3}}) == q
    assert Params().with_overrides({"policy.name": "push_fixed", "policy.probability": 0.3}) == q
    with pytest.raises(ParamError, match=r"policy\.probability is a parameter of push_fixed, not of policy acr"):
        Params().with_overrides({"policy.probability": 0.3})
    with pytest.raises(ParamError, match=r"policy\.probability = 1\.5 is out of range: allowed \[0, 1\]"):
        p.with_overrides({"policy.probability": 1.5})
    with pytest.raises(ParamError, match="unknown parameter 'policy.nope'"):
        p.with_overrides({"policy.nope": 1.0})
    with pytest.raises(ParamError, match="needs a name"):
        Params(policy={"probability": 0.3})  # type: ignore[arg-type]


def test_a_runs_hash_covers_only_its_policys_parameters() -> None:
    from acr_des import sweep

    for name, cls in REGISTRY.items():
        table = Params(policy=name).to_dict()["policy"]
        assert set(table) == {"name"} | {f.name for f in dataclasses.fields(cls.Config)}, name
    a = Params(policy="push_fixed")
    assert sweep.params_hash(a) != sweep.params_hash(a.with_overrides({"policy.probability": 0.3}))
    # acr's hash reads no knob of push_fixed or acr_share: it is the hash of a dict without them
    assert Params().to_dict()["policy"] == {"name": "acr"}
    assert not [k for k in Params().flat() if k.startswith("policy.")]
