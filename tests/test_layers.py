"""The package's layers as folders: each imports only what its ``__init__`` says, and no module imports cycle back.

The import graph is built from the AST of every module of acr_des: every import statement,
at module level or inside a function (an import inside a function runs when it is called,
and a cycle through it is a cycle all the same), with the imports under ``if TYPE_CHECKING:``
kept apart (they never run). Each layer (a folder of acr_des, or a module at its top) says in
its docstring, in a paragraph beginning ``May import:``, the packages and modules it may
import, each in double backticks; the standard library and the layer's own modules are
always allowed.
"""

from __future__ import annotations

import ast
import importlib
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "acr_des"


def module_name(path: Path) -> str:
    """Dotted name of the module at ``path`` (a package's ``__init__`` is the package)."""
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _targets(node: ast.Import | ast.ImportFrom, here: str, is_package: bool) -> list[str]:
    """The modules an import statement loads (``from a import b``: a.b if that is an acr_des module, else a)."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    base = node.module or ""
    if node.level:
        pkg = here.split(".") if is_package else here.split(".")[:-1]
        pkg = pkg[: len(pkg) - node.level + 1]
        base = ".".join([*pkg, *([node.module] if node.module else [])])
    out = []
    for a in node.names:
        sub = f"{base}.{a.name}"
        out.append(sub if sub in MODULES else base)
    return out


def import_statements(tree: ast.Module, name: str, is_package: bool) -> list[tuple[str, int, bool]]:
    """(module imported, line, under TYPE_CHECKING) for every import statement of ``tree``, functions included."""
    out: list[tuple[str, int, bool]] = []

    def visit(node: ast.AST, typing_only: bool) -> None:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            out.extend((t, node.lineno, typing_only) for t in _targets(node, name, is_package))
            return
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            for child in node.body:
                visit(child, True)
            for child in node.orelse:
                visit(child, typing_only)
            return
        for child in ast.iter_child_nodes(node):
            visit(child, typing_only)

    visit(tree, False)
    return out


def _statements(name: str) -> list[tuple[str, int, bool]]:
    path = MODULES[name]
    return import_statements(ast.parse(path.read_text(), filename=str(path)), name, path.name == "__init__.py")


def imports(name: str) -> tuple[set[str], set[str]]:
    """(imports that run, at module level or in a function; under TYPE_CHECKING) of ``name``: acr_des modules."""
    found = [(t, tc) for t, _, tc in _statements(name) if t in MODULES and t != name]
    return {t for t, tc in found if not tc}, {t for t, tc in found if tc}


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """Return one cycle of ``graph`` as a list of nodes (first == last), or None if it is acyclic."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def dfs(u: str) -> list[str] | None:
        state[u] = 1
        stack.append(u)
        for v in sorted(graph.get(u, ())):
            if state.get(v) == 1:
                return stack[stack.index(v) :] + [v]
            if v not in state and (found := dfs(v)):
                return found
        stack.pop()
        state[u] = 2
        return None

    for u in sorted(graph):
        if u not in state and (found := dfs(u)):
            return found
    return None


def test_find_cycle_finds_one_and_only_one() -> None:
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b", "c"}, "b": {"c"}, "c": set()}) is None


def test_no_import_cycle_in_the_package() -> None:
    """Function-level imports count: ``a`` importing ``b`` that imports ``a`` in a function is still a knot."""
    graph = {m: imports(m)[0] for m in MODULES}
    cycle = find_cycle(graph)
    assert cycle is None, "import cycle: " + " -> ".join(cycle or [])


def test_type_checking_imports_are_reported_and_stay_out_of_the_lower_layers() -> None:
    """Imports for annotations only are listed (``pytest -s``), not counted as cycles.

    The engine's modules annotate each other (a robot and its world), which is fine; but no
    module of the core, the policies or the parameters may name the engine or anything above
    it, even for an annotation.
    """
    typing_only = {m: imports(m)[1] for m in MODULES}
    report = sorted(f"{m} -> {t}" for m, ts in typing_only.items() for t in ts)
    print(f"{len(report)} TYPE_CHECKING-only imports:", *report, sep="\n  ")
    lower = ("acr_des.core", "acr_des.policies", "acr_des.params", "acr_des.errors")
    bad = [f"{m} -> {t}" for m, ts in typing_only.items() if m.startswith(lower) for t in ts if not t.startswith(lower)]
    assert not bad, bad


CORE = sorted(m for m in MODULES if m.startswith("acr_des.core."))


def test_the_core_imports_no_simpy_and_nothing_above_it() -> None:
    below = ("acr_des.core", "acr_des.params", "acr_des.errors")
    bad = []
    for m in CORE:
        runtime, typing_only = imports(m)
        bad += [f"{m} imports {t}" for t in runtime | typing_only if not t.startswith(below)]
        text = MODULES[m].read_text()
        assert "import simpy" not in text and "from simpy" not in text, m
    assert not bad, bad


def test_loading_the_core_loads_no_simpy() -> None:
    code = "import sys\n" + "".join(f"import {m}\n" for m in CORE) + "print('simpy' in sys.modules)\n"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    assert out.stdout.strip() == "False", out.stdout + out.stderr


LAYERS = sorted(p.parent.name for p in PACKAGE.glob("*/__init__.py"))


def test_the_layer_folders_are_the_ones_the_readme_names() -> None:
    layout = (ROOT / "README.md").read_text().split("## Layout", 1)[1]
    assert all(f"acr_des/{layer}/" in layout for layer in LAYERS), LAYERS


# A layer: a folder of acr_des (its __init__ holds the rule), a module at the top, or the package itself.
UNITS = {
    "acr_des": PACKAGE / "__init__.py",
    **{f"acr_des.{p.parent.name}": p for p in sorted(PACKAGE.glob("*/__init__.py"))},
    **{f"acr_des.{p.stem}": p for p in sorted(PACKAGE.glob("*.py")) if p.stem != "__init__"},
}


def unit_of(module: str) -> str:
    """The layer ``module`` belongs to: acr_des.core.fault -> acr_des.core, acr_des.seeds -> itself."""
    return ".".join(module.split(".")[:2])


def may_import(doc: str) -> set[str] | None:
    """The names in double backticks of the docstring's ``May import:`` paragraph (None: no such paragraph)."""
    for para in re.split(r"\n\s*\n", doc):
        if para.lstrip().startswith("May import:"):
            return set(re.findall(r"``([\w.]+)``", para))
    return None


def allowed(target: str, own: str, rule: set[str]) -> bool:
    """May a module of layer ``own`` with ``rule`` import ``target`` (a dotted module name)?"""
    top = target.split(".")[0]
    if top == "acr_des":
        return unit_of(target) == own or any(target == r or target.startswith(r + ".") for r in rule)
    return top in sys.stdlib_module_names or top in rule


def violations(tree: ast.Module, name: str, is_package: bool, rule: set[str], where: str) -> list[str]:
    """One line per import of module ``name`` (its ``tree``) that ``rule`` does not allow, TYPE_CHECKING aside."""
    own = unit_of(name)
    found = dict.fromkeys((t, line) for t, line, tc in import_statements(tree, name, is_package) if not tc)
    return [
        f"{where}:{line}: imports {t}, outside {own}'s 'May import:' list"
        for t, line in found
        if not allowed(t, own, rule)
    ]


def rule_of(unit: str) -> set[str]:
    doc = ast.get_docstring(ast.parse(UNITS[unit].read_text())) or ""
    rule = may_import(doc)
    assert rule is not None, f"{UNITS[unit].relative_to(ROOT)}: its docstring has no 'May import:' paragraph"
    return rule


@pytest.mark.parametrize("unit", sorted(UNITS))
def test_every_layer_imports_only_what_its_docstring_allows(unit: str) -> None:
    rule = rule_of(unit)
    bad = []
    for m, path in MODULES.items():
        if unit_of(m) == unit:
            tree = ast.parse(path.read_text(), filename=str(path))
            bad += violations(tree, m, path.name == "__init__.py", rule, str(path.relative_to(ROOT)))
    assert not bad, "\n".join(bad)


def test_the_layer_check_catches_imports_in_functions_and_skips_type_checking() -> None:
    doc = "Layer.\n\nMay import: ``numpy``, ``acr_des.errors`` (and the standard library).\n"
    assert may_import(doc) == {"numpy", "acr_des.errors"}
    assert may_import("Layer rule in words only.") is None
    src = (
        "from typing import TYPE_CHECKING\nimport numpy\nfrom acr_des.errors import ParamError\n"
        "from acr_des.core import states\n"
        "if TYPE_CHECKING:\n    from acr_des.params import Params\n"
        "def f():\n    import pandas\n    from acr_des.engine.model import Model\n"
        "class C:\n    def g(self):\n        from acr_des import sweep\n"
    )
    got = violations(ast.parse(src), "acr_des.core.x", False, {"numpy", "acr_des.errors"}, "x.py")
    assert [g.split(":")[1] for g in got] == ["8", "9", "12"], got
    assert "acr_des.engine.model" in got[1] and "acr_des.sweep" in got[2]


def test_the_allowed_lists_name_real_modules() -> None:
    """A list naming a module that does not exist (a typo, a module moved) allows nothing and hides a rule."""
    bad = [f"{u}: {r}" for u in UNITS for r in rule_of(u) if r.startswith("acr_des") and r not in MODULES]
    assert not bad, bad


LIGHT_COMMANDS = [
    "--help",
    "params",
    "scenarios",
    *(f"{c} --help" for c in ("run", "sweep", "compare", "animate", "app")),
]
HEAVY = ("simpy", "pandas", "matplotlib", "scipy")
_COUNT = """
import contextlib, io, sys
from acr_des.cli import main
for command in sys.argv[1:]:
    with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(SystemExit):
        main(command.split())
    print(command, len(sys.modules), *sorted({{m.split(".")[0] for m in sys.modules}} & {heavy}), sep="|")
"""


def test_params_scenarios_and_every_help_load_no_simpy_and_no_pandas() -> None:
    """``acr-des params``, ``scenarios`` and each ``--help`` answer without the simulator or the tables.

    One fresh interpreter runs them one after another and lists the modules loaded after each
    (they only add up, so a heavy module any of them loads shows from there on). About 320
    modules in all, against 721 when ``ENGINES`` lived beside the SimPy model.
    """
    code = _COUNT.format(heavy=set(HEAVY))
    out = subprocess.run(
        [sys.executable, "-c", code, *LIGHT_COMMANDS], capture_output=True, text=True, cwd=ROOT, check=True
    ).stdout
    rows = [line.split("|") for line in out.splitlines()]
    assert [r[0] for r in rows] == LIGHT_COMMANDS, out
    heavy = {r[0]: r[2:] for r in rows if r[2:]}
    assert not heavy, heavy
    print("modules loaded:", {r[0]: int(r[1]) for r in rows})


def test_the_lazy_sweep_package_lists_each_name_in_all_and_loads_it() -> None:
    """``acr_des.sweep`` names its exports three times (typing imports, ``_HOME``, ``__all__``): they may not drift."""
    import acr_des.sweep as sweep

    assert set(sweep.__all__) == {"SweepError", "Terminated", *sweep._HOME}
    tree = ast.parse((PACKAGE / "sweep" / "__init__.py").read_text())
    typed = {a.asname or a.name for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)
             and node.module and node.module.startswith("acr_des.sweep.") for a in node.names}  # fmt: skip
    assert typed == set(sweep._HOME)
    for name in sweep._HOME:
        assert getattr(importlib.import_module(f"acr_des.sweep.{sweep._HOME[name]}"), name) is getattr(sweep, name)
