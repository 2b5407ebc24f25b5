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


def test_a_domain_is_frozen_and_says_which_bytes_it_was_read_from(tmp_path) -> None:
    import copy
    import dataclasses
    import hashlib
    import pickle

    import pytest

    domain = pylogmine.domain.load_domain()
    assert domain.sha256 == hashlib.sha256(domain.path.read_bytes()).hexdigest()
    assert domain["perception"]["visible_distance"] == 3.0 and "compiled" not in domain and "_path" not in domain
    with pytest.raises(dataclasses.FrozenInstanceError):
        domain.path = tmp_path  # type: ignore[misc]
    with pytest.raises(TypeError):
        domain["perception"] = {}  # type: ignore[index]
    assert pickle.loads(pickle.dumps(domain)) == domain == copy.deepcopy(domain)
    edited = tmp_path / "robocup.toml"
    edited.write_bytes(domain.path.read_bytes() + b"\n# a comment changes the hash, not the meaning\n")
    other = pylogmine.domain.load_domain(edited)
    assert other != domain and other.sha256 != domain.sha256 and dict(other) == dict(domain)
    assert pylogmine.domain.load_domain(domain) is domain
