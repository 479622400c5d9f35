"""Scenarios: TOML files of parameters, built in (acr_des/scenarios/) or given by path."""

from __future__ import annotations

import tomllib
from pathlib import Path

from acr_des.errors import ParamError
from acr_des.params.params import Params

SCENARIO_DIR = Path(__file__).resolve().parent.parent / "scenarios"  # package data: a wheel install has them


def scenario_names() -> list[str]:
    """Names of the built-in scenarios (TOML files under acr_des/scenarios/)."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))


def load_scenario(name_or_path: str | Path) -> Params:
    """Return the Params of a built-in scenario by name, or of a TOML file of the same form by path."""
    path = Path(name_or_path)
    if not path.suffix and not path.exists():
        path = SCENARIO_DIR / f"{name_or_path}.toml"
        if not path.exists():
            raise ParamError(
                f"scenario {str(name_or_path)!r} is unknown: built-in {', '.join(scenario_names())}, or a .toml path"
            )
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ParamError(f"scenario file {str(path)!r} does not exist") from None
    except (IsADirectoryError, PermissionError, UnicodeDecodeError) as e:
        raise ParamError(f"scenario {str(path)!r} cannot be read as a TOML file ({type(e).__name__})") from None
    except tomllib.TOMLDecodeError as e:
        raise ParamError(f"scenario {path.name}: malformed TOML: {e}") from None
    data.pop("description", None)
    return Params.from_dict(data)


def scenario_description(name: str) -> str:
    """Return the description line of the built-in scenario ``name`` (empty if it has none)."""
    data = tomllib.loads((SCENARIO_DIR / f"{name}.toml").read_text())
    return str(data.get("description", ""))
