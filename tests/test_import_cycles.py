"""No import cycle inside the package, lazy ones included.

Every module is parsed (not imported) and every import statement counts, wherever it stands: at the top, inside a
function, under `if TYPE_CHECKING:`. A lazy import only hides a cycle from the interpreter; the two modules still
cannot be understood, tested or moved one without the other. An import names a module (a submodule when
`from pkg import name` names one, else the package itself); the parent packages the interpreter runs first are not
edges, or every module would reach the package's own __init__.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "pylogmine"

#: cycles being broken in other parts of the package (the typed domain; the demo report's rewrite), each one cycle
#: as a sorted tuple of its modules; a new cycle, or one of these growing, fails
KNOWN: set[tuple[str, ...]] = set()


def module_names() -> dict[str, Path]:
    names = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        names[".".join(parts)] = path
    return names


def _base(module: str, path: Path, level: int, name: str | None) -> str:
    """The absolute name of a relative import's target package or module."""
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    for _ in range(level - 1):
        package = package.rpartition(".")[0]
    return f"{package}.{name}" if name else package


def imports_of(module: str, path: Path, known: dict[str, Path]) -> set[str]:
    """The package's modules that `module` imports anywhere in its text."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = _base(module, path, node.level, node.module) if node.level else (node.module or "")
            targets = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in known else base for alias in node.names]
        else:
            continue
        for target in targets:
            while target and target not in known:  # `import pylogmine.x.y as z`, or a name inside a module
                target = target.rpartition(".")[0]
            if target and target != module:
                found.add(target)
    return found


def import_graph() -> dict[str, set[str]]:
    known = module_names()
    return {module: imports_of(module, path, known) for module, path in known.items()}


def cycles(graph: dict[str, set[str]]) -> list[tuple[str, ...]]:
    """The strongly connected components of more than one module (Tarjan), each as a sorted tuple."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[tuple[str, ...]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for nxt in sorted(graph.get(node, ())):
            if nxt not in index:
                visit(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in on_stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            component = []
            while True:
                top = stack.pop()
                on_stack.discard(top)
                component.append(top)
                if top == node:
                    break
            if len(component) > 1:
                found.append(tuple(sorted(component)))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return found


def test_the_cycle_finder_finds_a_lazy_cycle_and_resolves_relative_imports(tmp_path: Path) -> None:
    graph = {"p.a": {"p.b"}, "p.b": {"p.c"}, "p.c": {"p.a"}, "p.d": {"p.a"}, "p.e": {"p.e2"}, "p.e2": set()}
    assert cycles(graph) == [("p.a", "p.b", "p.c")]
    root = tmp_path / "pkg"
    (root / "sub").mkdir(parents=True)
    (root / "sub" / "m.py").write_text(
        "from __future__ import annotations\nfrom typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
        "    from ..top import X\n\ndef f():\n    from . import n\n    from .. import top\n    import pkg.sub.n as q\n")
    known = {"pkg": root / "__init__.py", "pkg.top": root / "top.py", "pkg.sub": root / "sub" / "__init__.py",
             "pkg.sub.m": root / "sub" / "m.py", "pkg.sub.n": root / "sub" / "n.py"}
    assert imports_of("pkg.sub.m", root / "sub" / "m.py", known) == {"pkg.top", "pkg.sub.n"}


def test_the_package_has_no_import_cycle() -> None:
    graph = import_graph()
    assert len(graph) > 40 and "pylogmine.workspace" in graph["pylogmine"]
    found = [c for c in cycles(graph) if c not in KNOWN]
    assert not found, "import cycles: " + "; ".join(" <-> ".join(c) for c in found)


@pytest.mark.parametrize("service", ["pylogmine.sequences.from_database", "pylogmine.summary.windows"])
def test_services_do_not_import_the_workspace(service: str) -> None:
    """Services take (con, domain); the Workspace is a facade over them that nothing imports back."""
    graph = import_graph()
    assert "pylogmine.workspace" not in graph[service] and "pylogmine" not in graph[service]
