"""The package's shape: no import cycles among crane_mj's modules, argparse only in the CLI.

The import graph is read from the source (every ``import`` statement, at module
level or inside a function), so a lazy import cannot hide a cycle.
"""

from __future__ import annotations

import ast
from pathlib import Path

import crane_mj

ROOT = Path(crane_mj.__file__).resolve().parent


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _sources() -> dict[str, ast.Module]:
    return {_module_name(p): ast.parse(p.read_text(), str(p)) for p in sorted(ROOT.rglob("*.py"))}


def _imported(name: str, tree: ast.Module, modules: set[str]) -> set[str]:
    """What a module imports: crane_mj names resolved to the module they live in,
    plus the packages whose ``__init__`` the import runs first (but not the
    importer's own packages: they run before the importer anyway)."""
    package = name if _is_package(name) else name.rpartition(".")[0]
    explicit: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            explicit.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[: len(parts) - node.level + 1] + ([base] if base else []))
            for alias in node.names:
                full = f"{base}.{alias.name}"
                explicit.add(full if full in modules else base)
    ancestors = {".".join(name.split(".")[:i]) for i in range(1, name.count(".") + 1)}
    resolved = set(explicit)
    for target in explicit:
        parts = target.split(".")
        resolved.update(".".join(parts[:i]) for i in range(1, len(parts)))
    resolved -= ancestors - explicit
    resolved.discard(name)
    return resolved


def _is_package(name: str) -> bool:
    return (ROOT.parent / Path(*name.split(".")) / "__init__.py").is_file()


def _graph() -> dict[str, set[str]]:
    sources = _sources()
    modules = set(sources)
    return {name: _imported(name, tree, modules) for name, tree in sources.items()}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, ()):
            if w not in graph:
                continue
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_reader_sees_function_level_and_relative_imports() -> None:
    modules = {"crane_mj", "crane_mj.rig", "crane_mj.rig.params", "crane_mj.rig.identify"}
    source = "def f():\n    from crane_mj.rig import params\n    from . import identify\n"
    imported = _imported("crane_mj.rig.generator", ast.parse(source), modules)
    assert imported == {"crane_mj.rig.params", "crane_mj.rig.identify"}
    # a name from a package's __init__ is a dependency on that package
    imported = _imported("crane_mj.cli.drop", ast.parse("from crane_mj.cli import main"), modules)
    assert imported == {"crane_mj.cli"}


def test_finds_a_cycle() -> None:
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_cycles() -> None:
    assert _cycles(_graph()) == []


def test_params_imports_nothing_from_crane_mj() -> None:
    assert not {m for m in _graph()["crane_mj.rig.params"] if m.startswith("crane_mj")}


def test_argparse_only_in_cli() -> None:
    users = [name for name, imported in _graph().items() if "argparse" in imported]
    assert users
    assert [name for name in users if not name.startswith("crane_mj.cli")] == []
