"""The tests run on the pandas a user gets: nothing the dev extras pull in caps pandas.

``pip install -e .`` resolves the newest pandas the base dependencies allow; if a package of an
extra (as lifelines did, ``pandas<3``) capped it, ``pip install -e ".[dev]"`` would downgrade it
and the tests would run on a pandas the users do not have. .ci/run compares the two installs'
pandas major; this test finds a cap without installing anything, from the installed metadata.
"""

from __future__ import annotations

import tomllib
from importlib import metadata
from pathlib import Path

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

ROOT = Path(__file__).resolve().parents[1]


def _project_requirements() -> list[Requirement]:
    """The base dependencies and those of the dev extra, its self-references (acr_des[...]) expanded."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    extras = project["optional-dependencies"]
    reqs, todo, seen = [Requirement(r) for r in project["dependencies"]], ["dev"], set()
    while todo:
        extra = todo.pop()
        if extra in seen:
            continue
        seen.add(extra)
        for spec in extras[extra]:
            req = Requirement(spec)
            if canonicalize_name(req.name) == canonicalize_name(project["name"]):
                todo.extend(req.extras)
            else:
                reqs.append(req)
    return reqs


def _pandas_caps(reqs: list[Requirement]) -> list[str]:
    """Every requirement on pandas with an upper bound, among ``reqs`` and what they need (installed ones)."""
    caps, seen, todo = [], set(), [(None, r) for r in reqs]
    while todo:
        parent, req = todo.pop()
        name = canonicalize_name(req.name)
        if name == "pandas":
            if any(s.operator in ("<", "<=", "==", "~=", "===") for s in req.specifier):
                caps.append(f"{parent or 'pyproject.toml'} requires {req}")
            continue
        if name in seen:
            continue
        seen.add(name)
        try:
            requires = metadata.requires(req.name) or []
        except metadata.PackageNotFoundError:
            continue  # not installed here: .ci/run's comparison of the two installs still covers it
        for spec in requires:
            sub = Requirement(spec)
            if sub.marker is None or any(sub.marker.evaluate({"extra": e}) for e in ("", *req.extras)):
                todo.append((req.name, sub))
    return caps


def test_no_dependency_of_the_dev_install_caps_pandas():
    assert _pandas_caps(_project_requirements()) == []


def test_a_cap_is_found():
    # the check itself can fail: a direct cap is reported with where it comes from
    assert _pandas_caps([Requirement("pandas<3")]) == ["pyproject.toml requires pandas<3"]
