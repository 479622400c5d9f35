"""Fuzzing: generated scenario TOML and --set values either validate or raise ParamError with one line.

Never another exception, and never a hang: every scenario that validates also runs a replicate
cut to a short simulated duration, under a wall-clock limit.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from acr_des import cli, run_replicate
from acr_des.errors import CliError, ParamError
from acr_des.params import Params, load_scenario
from acr_des.params.limits import _steps
from acr_des.sweep.timeout import ReplicateTimeout, wall_limit

NAMES = sorted(Params().flat()) + ["faults", "nope", "contact_map.nope", "sensing"]
FAULT_KEYS = ["x_cm", "theta_deg", "robot", "at_s", "lane", "x_range_cm", "bogus"]


def toml_value(v: Any) -> str:
    """A TOML literal for ``v`` (TOML spells nan and inf as nan, inf, -inf)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string for the printable text generated here
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


numbers = st.one_of(
    st.integers(min_value=-5, max_value=200),
    st.integers(min_value=-(10**400), max_value=10**400),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, 1e-300, 1e-20, 1e-6, 0.5, 1.0, 1e9, 1e12, 1e308, -1.0]),
)
scalars = st.one_of(numbers, st.booleans(), st.text(st.characters(min_codepoint=32, max_codepoint=126), max_size=8))
fault = st.dictionaries(st.sampled_from(FAULT_KEYS), st.one_of(numbers, st.lists(numbers, max_size=3)), max_size=4)
values = st.one_of(scalars, st.lists(scalars, max_size=3), st.lists(fault, max_size=2), fault)
overrides = st.dictionaries(st.sampled_from(NAMES), values, max_size=4)


def bounded_run(p: Params) -> None:
    """A replicate cut to a short duration and to a modest number of robot steps, under a wall limit."""
    short = p.with_overrides({"duration_s": min(p.duration_s, 30.0), "map_snapshots_s": []})
    steps = short.duration_s * short.n_robots / min(s for _, s in _steps(short))
    if steps > 2e5:  # valid but long: the bound itself is what the limits check guarantees
        return
    try:
        with wall_limit(20.0):
            run_replicate(short, 1)
    except ParamError as e:  # the model's own footprint checks
        assert "\n" not in str(e)
    except ReplicateTimeout:
        pytest.fail(f"a replicate of {short.flat()} did not finish in 20 s")


def one_line(e: ParamError) -> None:
    text = str(e)
    assert text and "\n" not in text, text


# settings that validate, so that many generated files load and what they load can be checked
valid = st.dictionaries(
    st.sampled_from(["n_robots", "duration_s", "reversal_probability", "contact_map.decay", "policy", "rest_s"]),
    st.sampled_from([1, 3, 0.25, 0.5, 60.0]),
    max_size=3,
).map(lambda d: {k: ("baseline" if k == "policy" else v) for k, v in d.items()})


def check_loaded(p: Params, data: dict[str, Any]) -> None:
    """A scenario that loads holds what its file says: every scalar written, and as the Python API has it."""
    written = {k: v for k, v in data.items() if k != "sensing"}  # a bare group name is not written
    flat = p.flat()
    for k, v in written.items():
        if k in flat and not isinstance(v, (list, dict)):
            assert flat[k] == v, (k, v, flat[k])
    assert p == Params().with_overrides(written), written


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.one_of(st.just({}), overrides), valid)  # random values, or (about one time in three) none
def test_scenario_toml_validates_or_raises_one_line(
    tmp_path: Path, random_data: dict[str, Any], valid_data: dict[str, Any]
) -> None:
    data = {**valid_data, **random_data}
    lines = []
    groups: dict[str, dict[str, Any]] = {}
    for k, v in data.items():
        head, _, tail = k.partition(".")
        if tail:
            groups.setdefault(head, {})[tail] = v
        elif k != "sensing":
            lines.append(f"{k} = {toml_value(v)}")
    for g, kv in groups.items():
        lines.append(f"[{g}]")
        lines += [f"{k} = {toml_value(v)}" for k, v in kv.items()]
    path = tmp_path / "s.toml"
    path.write_text("\n".join(lines) + "\n")
    try:
        p = load_scenario(path)
    except ParamError as e:
        one_line(e)
        event("refused")
        return
    event("loaded with settings" if data else "loaded, empty")  # pytest --hypothesis-show-statistics
    check_loaded(p, data)
    bounded_run(p)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(NAMES), values), max_size=3))
def test_set_values_validate_or_raise_one_line(pairs: list[tuple[str, Any]]) -> None:
    sets = [f"{k}={toml_value(v)}" for k, v in pairs]
    try:
        p = cli.build_params("paper", None, sets)
    except ParamError as e:
        one_line(e)
        return
    except CliError as e:
        assert "\n" not in str(e)
        return
    bounded_run(p)


@settings(max_examples=40, deadline=None)
@given(st.text(max_size=30))
def test_any_set_text_is_a_value_or_a_one_line_error(text: str) -> None:
    try:
        p = cli.build_params("paper", None, [f"reversal_probability={text}"])
    except (ParamError, CliError) as e:
        assert "\n" not in str(e)
        return
    assert 0.0 <= p.reversal_probability <= 1.0


def test_numpy_numbers_are_accepted_and_stored_as_python_numbers() -> None:
    import numpy as np

    p = Params(n_robots=np.int64(5), duration_s=np.float32(60.0), rest_s=np.int32(30))
    assert p == Params(n_robots=5, duration_s=60.0, rest_s=30.0)
    assert type(p.n_robots) is int and type(p.duration_s) is float and type(p.rest_s) is float
    with pytest.raises(ParamError, match="n_robots"):
        Params(n_robots=np.float64(2.5))


def test_integers_are_bounded_before_float_conversion() -> None:
    for name in ("n_robots", "duration_s", "tunnel_length_cm"):
        with pytest.raises(ParamError, match=f"{name} = 1000000000.*at most 2\\*\\*53"):
            Params(**{name: 10**400})
    assert Params(duration_s=60).duration_s == 60.0 and Params(duration_s=60) == Params(duration_s=60.0)
