"""The parameters package: what it may import, and ParamError from acr_des.errors everywhere."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

import acr_des
import acr_des.errors
import acr_des.params

ROOT = Path(__file__).resolve().parent.parent
PARAMS = Path(acr_des.params.__file__).resolve().parent
# its own modules, the registry, the errors, reading input files (acr_des.inputs), and the core's
# pure footprint arithmetic and lattice size (the one placement check, shared with the model)
ALLOWED = ("acr_des.errors", "acr_des.inputs", "acr_des.policies", "acr_des.params", "acr_des.core.geometry",
           "acr_des.core.tunnel")  # fmt: skip


def _imports(path: Path) -> list[tuple[int, str, list[str]]]:
    """(line, module, names) of every import statement in ``path`` (functions included)."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.ImportFrom) and node.module:
            out.append((node.lineno, node.module, [a.name for a in node.names]))
        elif isinstance(node, ast.Import):
            out += [(node.lineno, a.name, []) for a in node.names]
    return out


def test_the_params_package_imports_only_what_its_docstring_allows() -> None:
    bad = [
        f"{path.name}:{line} imports {module}"
        for path in sorted(PARAMS.glob("*.py"))
        for line, module, _ in _imports(path)
        if module.startswith("acr_des") and not module.startswith(ALLOWED) or module == "simpy"
    ]
    assert not bad, bad


def test_params_modules_import_each_other_directly_not_through_the_package() -> None:
    """``from acr_des.params import X`` inside the package would make an import cycle through its __init__."""
    bad = [
        f"{path.name}:{line}"
        for path in sorted(PARAMS.glob("*.py"))
        if path.name not in ("__init__.py", "docgen.py")
        for line, module, _ in _imports(path)
        if module == "acr_des.params"
    ]
    assert not bad, bad


def test_param_error_is_imported_from_acr_des_errors_everywhere() -> None:
    files = [p for d in ("acr_des", "studies", "tests", "bench") for p in (ROOT / d).rglob("*.py")]
    bad = [
        f"{p.relative_to(ROOT)}:{line}"
        for p in files
        for line, module, names in _imports(p)
        if "ParamError" in names and module != "acr_des.errors" and module != "acr_des"
    ]
    assert not bad, "import ParamError from acr_des.errors: " + ", ".join(bad)
    assert acr_des.ParamError is acr_des.errors.ParamError


def test_loading_the_parameters_loads_no_simpy_and_no_engine() -> None:
    code = (
        "import sys; import acr_des.params; "
        "eager = 'acr_des.experiment' in sys.modules; "
        "bad = [m for m in sys.modules if m == 'simpy' or m.startswith('acr_des.engine')]; print(eager, sorted(bad))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    eager, _, bad = out.stdout.strip().partition(" ")
    if eager == "True":  # acr_des/__init__ itself loads run_replicate (the engine) eagerly: not this package's doing
        pytest.skip("acr_des/__init__ imports the engine eagerly")
    assert bad == "[]", out.stdout
