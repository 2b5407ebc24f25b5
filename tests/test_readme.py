"""The README's promises: its first two commands, CI running the second, and a quick command line."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _fenced_commands() -> list[str]:
    text = (ROOT / "README.md").read_text()
    return [block.strip() for block in re.findall(r"```(?:bash|sh)?\n(.*?)```", text, flags=re.S)]


def test_first_command_is_the_demo_and_second_the_tests() -> None:
    first, second = _fenced_commands()[:2]
    assert first == "pip install -e . && pylogmine demo"
    assert second == "pip install -e '.[test]' && pytest"
    assert second in (ROOT / ".ci" / "run").read_text()


def test_command_line_starts_without_loading_the_heavy_libraries(tmp_path: Path) -> None:
    # `pylogmine ingest` must start fast: pandas, scikit-learn, matplotlib and sqlglot (the view renderer) load only
    # in the commands that use them, and parsing the options must not load pydantic (typer 0.29 coerces every
    # parameter through it: 0.2 s)
    heavy = ('pandas', 'sklearn', 'matplotlib', 'hdbscan', 'scipy', 'sqlglot', 'jinja2', 'pydantic')
    db = tmp_path / "missing.duckdb"
    code = ("import sys; from pylogmine.cli import main; sys.argv = ['pylogmine', 'info', '--db', sys.argv[1]]\n"
            "try:\n    main()\nexcept SystemExit as exit:\n    assert exit.code == 1, exit.code\n"
            f"print(sorted(m for m in {heavy!r} if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code, str(db)], capture_output=True, text=True, check=True)
    assert "no such database" in out.stderr
    assert out.stdout.strip() == "[]"
