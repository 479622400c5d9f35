"""Scenarios: TOML files of parameters, built in (acr_des/scenarios/) or given by path."""

from __future__ import annotations

import os
import tomllib
from pathlib import Path

from acr_des.errors import ParamError, ParamTypeError, brief
from acr_des.inputs import NotRegularFile, loads_toml, read_text
from acr_des.params.params import Params

SCENARIO_DIR = Path(__file__).resolve().parent.parent / "scenarios"  # package data: a wheel install has them


def scenario_names() -> list[str]:
    """Names of the built-in scenarios (TOML files under acr_des/scenarios/)."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))


def load_scenario(name_or_path: str | os.PathLike[str]) -> Params:
    """Return the Params of a built-in scenario by name, or of a TOML file of the same form by path.

    The file is read as UTF-8, a byte-order mark at its start allowed (editors on Windows write
    one). Anything that is not a name or a readable TOML file of parameters is a one-line
    ParamError (a ParamTypeError for an argument that is neither a string nor a path).
    """
    if not isinstance(name_or_path, (str, os.PathLike)):
        raise ParamTypeError(
            f"load_scenario: name_or_path = {brief(name_or_path)} must be a scenario name "
            f"({', '.join(scenario_names())}) or the path of a .toml file, got {type(name_or_path).__name__}"
        )
    if isinstance(name_or_path, str) and not name_or_path.strip():
        raise ParamError(
            f"load_scenario: name_or_path = {name_or_path!r} is empty: give a scenario name "
            f"({', '.join(scenario_names())}) or the path of a .toml file"
        )
    try:
        path = Path(name_or_path)
        if not path.suffix and not path.exists():
            path = SCENARIO_DIR / f"{name_or_path}.toml"
            if not path.exists():
                raise ParamError(
                    f"scenario {brief(str(name_or_path))} is unknown: built-in {', '.join(scenario_names())}, "
                    "or a .toml path"
                )
        text = read_text(path)  # a regular file only: a named pipe would block, a device never end
        data = loads_toml(text)
    except FileNotFoundError:
        raise ParamError(f"scenario file {brief(str(path), 240)} does not exist") from None
    except NotRegularFile as e:
        where = brief(str(name_or_path), 240)
        raise ParamError(f"scenario {where} cannot be read as a TOML file: it {e.strerror}") from None
    except (OSError, UnicodeDecodeError, ValueError) as e:  # a folder, no permission, not UTF-8, a NUL byte
        if isinstance(e, tomllib.TOMLDecodeError):
            raise ParamError(f"scenario {path.name}: malformed TOML: {e}") from None
        if isinstance(e, ParamError):
            raise
        where = brief(str(name_or_path), 240)
        raise ParamError(f"scenario {where} cannot be read as a TOML file ({type(e).__name__})") from None
    data.pop("description", None)
    return Params.from_dict(data)


def scenario_description(name: str) -> str:
    """Return the description line of the built-in scenario ``name`` (empty if it has none)."""
    data = tomllib.loads((SCENARIO_DIR / f"{name}.toml").read_text(encoding="utf-8-sig"))
    return str(data.get("description", ""))
