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


#: the README's tour loads the first full match; the test runs the same commands on a short real match (1000 cycles)
TOUR_MATCH = "robocup/full/20261212192240-HELIOS_base_2-vs-HeliosB_1"
SHORT_MATCH = "robocup/league/20261213192826-Cyrus2DBase_0-vs-HELIOS_base_0"


def _tour_commands() -> list[str]:
    """Every line of every fenced shell block from "A short tour" on, in order."""
    text = (ROOT / "README.md").read_text()
    tour = text[text.index("## A short tour"):]
    blocks = re.findall(r"```(?:bash|sh)\n(.*?)```", tour, flags=re.S)
    return [line.strip() for block in blocks for line in block.splitlines() if line.strip()]


def test_the_tour_runs_literally(tmp_path: Path) -> None:
    import os

    from conftest import SHARED_DATA

    commands = _tour_commands()
    assert commands[0].startswith("pylogmine ingest ../shared/data/" + TOUR_MATCH)
    assert any(c.startswith("duckdb logs.duckdb") for c in commands) and any("pylogmine learn" in c for c in commands)
    bin_dir = str(Path(sys.executable).parent)
    env = {**os.environ, "PATH": bin_dir + os.pathsep + os.environ.get("PATH", "")}
    for command in commands:
        line = command.replace(TOUR_MATCH, SHORT_MATCH).replace("../shared/data", str(SHARED_DATA))
        run = subprocess.run(["bash", "-c", line], cwd=tmp_path, env=env, capture_output=True, text=True,
                             timeout=900)
        assert run.returncode == 0, f"README command failed ({run.returncode}): {command}\n{run.stderr[-2000:]}"


def test_the_duckdb_cli_claim_is_the_cli_s_own_version() -> None:
    import shutil

    from pylogmine.db import STORAGE_COMPATIBILITY

    text = " ".join((ROOT / "README.md").read_text().split())
    claim = re.search(r"\(`pip install duckdb-cli`, (v[\d.]+) here; files are written with storage compatibility "
                      r"(v[\d.]+) so the (\d+\.\d+)\.x CLI opens them\)", text)
    assert claim, "the README's duckdb CLI sentence changed"
    cli = shutil.which("duckdb") or str(Path(sys.executable).parent / "duckdb")
    reported = subprocess.run([cli, "--version"], capture_output=True, text=True, check=True).stdout.split()[0]
    assert reported == claim.group(1)
    assert claim.group(2) == STORAGE_COMPATIBILITY and reported.startswith(f"v{claim.group(3)}.")
