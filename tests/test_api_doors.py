"""Every door of the parameters' Python API gives one error type: an acr_des error with one line.

run_replicate, Params.with_overrides, Params.from_dict, Fault and load_scenario take anything a
caller might pass; the answer is a result or a ParamError (a ParamTypeError, also a TypeError,
for an argument of the wrong type) whose message is one line naming the argument.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from acr_des import Fault, Params, Result, load_scenario, run_replicate
from acr_des.errors import AcrError, ParamError, ParamTypeError, brief
from acr_des.params.faults import FAULT_KEYS

SHORT = Params(duration_s=2.0, n_robots=2)  # a replicate that runs in milliseconds

# --- the doors, one by one (before: an AttributeError, TypeError or ValueError traceback) --------


@pytest.mark.parametrize(
    ("call", "kind", "names"),
    [
        (lambda: run_replicate({}), ParamTypeError, "run_replicate: params = {}"),
        (lambda: run_replicate(None), ParamTypeError, "run_replicate: params = None"),
        (lambda: run_replicate(SHORT, seed="x"), ParamTypeError, "run_replicate: seed = 'x'"),
        (lambda: run_replicate(SHORT, seed=1.5), ParamTypeError, "run_replicate: seed = 1.5"),
        (lambda: run_replicate(SHORT, seed=None), ParamTypeError, "run_replicate: seed = None"),
        (lambda: run_replicate(SHORT, seed=True), ParamTypeError, "run_replicate: seed = True"),
        (lambda: run_replicate(SHORT, seed=-1), ParamError, "run_replicate: seed = -1"),
        (lambda: SHORT.with_overrides([("n_robots", 3)]), ParamTypeError, "with_overrides: overrides = [("),
        (lambda: SHORT.with_overrides(None), ParamTypeError, "with_overrides: overrides = None"),
        (lambda: SHORT.with_overrides({1: 2}), ParamTypeError, "with_overrides: 1 is not a parameter name"),
        (lambda: SHORT.with_overrides({"faults": [{1: 2}]}), ParamError, "faults: 1 is not a parameter name"),
        (lambda: SHORT.with_overrides({"policy": 10**5000}), ParamError, "policy = <a int too long to print>"),
        (lambda: Params.from_dict(None), ParamTypeError, "Params.from_dict: d = None"),
        (lambda: Params.from_dict([("n_robots", 3)]), ParamTypeError, "Params.from_dict: d = [("),
        (lambda: Params.from_dict({"sensing": {1: 2}}), ParamTypeError, "sensing: 1 is not a parameter name"),
        (lambda: Params.from_dict({"policy": {"name": "acr", 1: 2}}), ParamTypeError, "policy: 1 is not"),
        (lambda: Fault(x_cm="a"), ParamError, "faults.x_cm = 'a'"),
        (lambda: Fault(x_cm=float("nan")), ParamError, "faults.x_cm = nan"),
        (lambda: Fault(x_cm=1.0, bogus=2), ParamError, "unknown parameter 'faults.bogus'"),
        (lambda: Fault(x_cm=1.0, lane=np.array([0, 1])), ParamError, "faults.lane = array([0, 1])"),
        (lambda: load_scenario(None), ParamTypeError, "load_scenario: name_or_path = None"),
        (lambda: load_scenario(3), ParamTypeError, "load_scenario: name_or_path = 3"),
        (lambda: load_scenario(b"paper"), ParamTypeError, "load_scenario: name_or_path = b'paper'"),
        (lambda: load_scenario(""), ParamError, "load_scenario: name_or_path = '' is empty"),
        (lambda: load_scenario("x" * 5000 + ".toml"), ParamError, "cannot be read as a TOML file (OSError)"),
        (lambda: load_scenario("a\x00b.toml"), ParamError, "cannot be read as a TOML file (ValueError)"),
    ],
)
def test_each_door_names_the_argument_in_one_line(call: Any, kind: type, names: str) -> None:
    with pytest.raises(kind) as e:
        call()
    text = str(e.value)
    assert isinstance(e.value, AcrError) and "\n" not in text and names in text, text
    if kind is ParamTypeError:
        assert isinstance(e.value, TypeError) and isinstance(e.value, ParamError)


def test_missing_file_and_folder_are_one_line_param_errors(tmp_path: Path) -> None:
    with pytest.raises(ParamError, match=r"scenario file .*nope\.toml' does not exist"):
        load_scenario(tmp_path / "nope.toml")
    with pytest.raises(ParamError, match="cannot be read as a TOML file"):
        load_scenario(tmp_path)
    with pytest.raises(ParamError, match="is unknown: built-in .*paper"):
        load_scenario("no_such_scenario")


def test_a_byte_order_mark_in_a_toml_scenario_is_accepted(tmp_path: Path) -> None:
    """Before: "malformed TOML: Invalid statement (at line 1, column 1)"."""
    text = 'policy = "baseline"\nn_robots = 2\n[sensing]\nmisread_probability = 0.2\n'
    plain, bom = tmp_path / "plain.toml", tmp_path / "bom.toml"
    plain.write_text(text, encoding="utf-8")
    bom.write_bytes(b"\xef\xbb\xbf" + text.encode("utf-8"))
    assert load_scenario(bom) == load_scenario(plain)
    assert load_scenario(bom).n_robots == 2 and load_scenario(bom).sensing.misread_probability == 0.2
    # a BOM anywhere else is not a BOM: still a one-line error naming the file
    (tmp_path / "mid.toml").write_bytes(b"n_robots = 2\n\xef\xbb\xbf")
    with pytest.raises(ParamError, match="mid.toml: malformed TOML"):
        load_scenario(tmp_path / "mid.toml")
    (tmp_path / "latin1.toml").write_bytes('description = "caf\xe9"\n'.encode("latin-1"))
    with pytest.raises(ParamError, match="cannot be read as a TOML file"):
        load_scenario(tmp_path / "latin1.toml")


# --- random values at every door ----------------------------------------------------------

anything = st.recursive(
    st.one_of(
        st.none(),
        st.booleans(),
        st.integers(-5, 5),
        st.sampled_from([10**400, -(10**400), 2**53 + 1, 2**64]),
        st.floats(allow_nan=True, allow_infinity=True),
        st.sampled_from([1e-20, -1e-20, 1e308, 0.0, -0.0]),
        st.text(max_size=12),
        st.binary(max_size=8),
    ),
    lambda inner: st.one_of(
        st.lists(inner, max_size=3),
        st.tuples(inner, inner),
        st.dictionaries(st.one_of(st.text(max_size=8), st.integers(0, 3)), inner, max_size=3),
    ),
    max_leaves=6,
)
NAMES = sorted(SHORT.flat()) + ["policy", "contact_map", "faults", "nope", "policy.probability", "sensing.nope"]
names = st.one_of(st.sampled_from(NAMES), st.text(max_size=10), st.integers(0, 3), st.none())
fault_tables = st.dictionaries(st.one_of(st.sampled_from(FAULT_KEYS), st.text(max_size=4)), anything, max_size=4)


def answer(call: Any) -> Any:
    """The call's result, or None after an acr_des error of one line; any other exception fails the test."""
    try:
        return call()
    except AcrError as e:
        assert "\n" not in str(e), str(e)
        return None


@settings(max_examples=150, deadline=None)
@given(st.data())
def test_random_values_give_a_result_or_an_acr_error(data: st.DataObject) -> None:
    value = data.draw(anything, label="value")
    table = data.draw(st.dictionaries(names, anything, max_size=3), label="table")
    p = answer(lambda: SHORT.with_overrides(value))
    assert p is None or isinstance(p, Params)
    p = answer(lambda: SHORT.with_overrides(table))
    assert p is None or isinstance(p, Params)
    q = answer(lambda: Params.from_dict(value))
    assert q is None or isinstance(q, Params)
    q = answer(lambda: Params.from_dict(table))
    assert q is None or isinstance(q, Params)
    f = answer(lambda: Fault(**data.draw(fault_tables, label="fault")))
    assert f is None or isinstance(f, Fault)
    assert answer(lambda: Fault(value)) is None or value is not None
    s = answer(lambda: load_scenario(value))
    assert s is None or isinstance(s, Params)
    assert answer(lambda: run_replicate(value)) is None  # never a Params: always refused
    r = answer(lambda: run_replicate(SHORT, value))  # a valid seed runs the 2 s replicate
    assert r is None or (isinstance(r, Result) and r.params == SHORT)


# values a scenario file can set, each with its TOML text
SETTINGS = st.fixed_dictionaries(
    {},
    optional={
        "n_robots": st.integers(1, 30),
        "duration_s": st.floats(1.0, 1e5),
        "reversal_probability": st.floats(0.0, 1.0),
        "contact_map.decay": st.floats(0.0, 1.0),
    },
)
COMMENT = st.text(st.characters(blacklist_categories=("Cs", "Cc")), max_size=40)  # what a TOML comment may hold


def scenario_text(values: dict[str, Any]) -> str:
    top = [f"{k} = {v!r}" for k, v in values.items() if "." not in k]
    groups = [f"[{k.split('.')[0]}]\n{k.split('.')[1]} = {v!r}" for k, v in values.items() if "." in k]
    return "\n".join(top + groups) + "\n"


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(values=SETTINGS, tail=st.text(max_size=40), commented=st.booleans(), bom=st.booleans())
def test_random_scenario_files_give_what_they_say_or_an_acr_error(
    tmp_path: Path, values: dict[str, Any], tail: str, commented: bool, bom: bool
) -> None:
    """A file of valid settings and a random tail: the settings it holds, or (a bad tail) a one-line error.

    A tail written as a comment cannot make a file invalid, so then the file must load; whatever
    loads holds exactly the values written, and with a comment tail every other parameter is the default.
    """
    if commented:
        tail = "# " + "".join(c for c in tail if c.isprintable())
    path = tmp_path / "s.toml"
    text = scenario_text(values) + tail
    path.write_bytes((b"\xef\xbb\xbf" if bom else b"") + text.encode("utf-8", "surrogatepass"))
    p = answer(lambda: load_scenario(path))
    if commented:
        assert p is not None, text
    if p is not None:
        flat, default = p.flat(), Params().flat()
        assert {k: flat[k] for k in values} == values, text
        if commented:
            assert {k: v for k, v in flat.items() if k not in values} == {
                k: v for k, v in default.items() if k not in values
            }, text


def test_a_valid_override_still_works_and_runs() -> None:
    """The override of a named robot's failure arrives: that robot, and only it, breaks down, not before at_s."""
    p = SHORT.with_overrides(
        {
            "n_robots": 3,
            "contact_map.decay": 0.1,
            "duration_s": 60.0,
            "entrance_initial": 1.0,  # every robot enters at once, so robot 0 is in the tunnel after 1 s
            "faults": [{"robot": 0, "at_s": 1.0}],
        }
    )
    assert p.n_robots == 3 and math.isclose(p.contact_map.decay, 0.1)
    res = run_replicate(p, np.int64(3))
    assert res.summary["n_faults"] == 1
    assert res.robots.failed.tolist() == [True, False, False]
    struck = res.fault_track.time_s.iloc[0]
    assert 1.0 <= struck < p.duration_s and math.isclose(struck, res.robots.active_s.iloc[0])
    # a NumPy integer seed is the same seed as the int
    assert {k: v for k, v in run_replicate(p, 3).summary.items() if k != "wall_s"} == {
        k: v for k, v in res.summary.items() if k != "wall_s"
    }


def test_a_value_is_quoted_in_one_short_line() -> None:
    """errors.brief, the one short repr every message uses: long values cut, with their length, on one line."""

    class Lines:
        def __repr__(self) -> str:
            return "a\n   b"

    class Broken:
        def __repr__(self) -> str:
            raise RuntimeError

    assert brief("abc") == "'abc'" and brief(Lines()) == "a b"
    long = repr(list(range(100)))
    assert brief(list(range(100))) == long[:48] + f"...({len(long)} chars)"
    assert len(brief(list(range(100)))) <= 62 and brief(10**5000) == "<a int too long to print>"
    assert brief(Broken()) == "<a Broken too long to print>"
    with pytest.raises(ParamError) as err:
        Params(n_robots=10**400)
    assert str(err.value).startswith(f"n_robots = {brief(10**400)} ")
