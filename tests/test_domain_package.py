"""The domain package is a leaf: every stage reads it, it reads no stage (no import cycle through it)."""

from __future__ import annotations

import ast
from pathlib import Path

import pylogmine.domain

ALLOWED = {"pylogmine.errors", "pylogmine.resources"}


def _imports(path: Path) -> set[str]:
    """Every pylogmine module a file imports, at module level or inside a function."""
    package = "pylogmine.domain"
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                found.add(f"{base}.{node.module}" if node.module else base)
            elif node.module and node.module.startswith("pylogmine"):
                found.add(node.module)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.startswith("pylogmine"))
    return found


def test_the_domain_package_imports_only_errors_and_resources() -> None:
    folder = Path(pylogmine.domain.__file__).parent
    files = sorted(folder.glob("*.py"))
    assert {f.stem for f in files} >= {"__init__", "load", "model", "checks", "symbols", "expressions", "sql",
                                       "columns"}
    for path in files:
        outside = {m for m in _imports(path) if not m.startswith("pylogmine.domain")} - ALLOWED
        assert not outside, f"{path.name} imports {sorted(outside)}"


def test_the_sequence_stage_reads_the_compiled_symbols_from_the_domain() -> None:
    domain = pylogmine.domain.load_domain()
    symbols = domain.symbols_sql
    assert [a.name for a in symbols.actions] == ["kick", "tackle", "dash", "turn", "turn_neck", "catch", "move"]
    assert symbols.n_slots == 2 and symbols.separator == "'#'" and symbols.wildcard == "'?'"
    kick = symbols.actions[0]
    assert [p.value for p in kick.params] == ["p1", "p2"] and len(kick.params[0].levels) == 3  # 10s, Low.., ?
    dash = symbols.actions[2]
    assert dash.params[1].value == "coalesce(p2, 0.0)"
    assert [len(a.params) for a in symbols.actions] == [2, 1, 2, 1, 1, 1, 2]  # tackle's foul flag is no symbol part
