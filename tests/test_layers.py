"""The package's layers as folders: the core imports no SimPy, and no module imports cycle back.

The import graph is built from the AST of every module of acr_des: module-level imports only
(an import inside a function runs when it is called, not when the module loads), with the
imports under ``if TYPE_CHECKING:`` kept apart (they never run).
"""

from __future__ import annotations

import ast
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
    """The acr_des modules an import statement loads (``from a import b``: a.b if that is a module, else a)."""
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


def imports(name: str) -> tuple[set[str], set[str]]:
    """(module-level imports, imports under TYPE_CHECKING) of acr_des module ``name``, as acr_des modules."""
    path = MODULES[name]
    tree = ast.parse(path.read_text(), filename=str(path))
    runtime: set[str] = set()
    typing_only: set[str] = set()

    def visit(body: list[ast.stmt], into: set[str]) -> None:
        for node in body:
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                into.update(t for t in _targets(node, name, path.name == "__init__.py") if t in MODULES)
            elif isinstance(node, ast.If):
                visit(node.body, typing_only if _is_type_checking(node.test) else into)
                visit(node.orelse, into)
            elif isinstance(node, ast.Try):
                for part in (node.body, node.orelse, node.finalbody, *[h.body for h in node.handlers]):
                    visit(part, into)
            # def and class bodies: not run at import

    visit(tree.body, runtime)
    return runtime - {name}, typing_only - {name}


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


@pytest.mark.parametrize("layer", LAYERS)
def test_every_layer_folder_says_what_it_may_import(layer: str) -> None:
    doc = ast.get_docstring(ast.parse((PACKAGE / layer / "__init__.py").read_text()))
    assert doc and "import" in doc, layer
