"""The README's figure tables are what benchmarks/readme.py makes from the committed results files (no benchmark
runs here: the files are read as they are)."""

from __future__ import annotations

import copy
import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _readme_script():
    spec = importlib.util.spec_from_file_location("benchmarks_readme", ROOT / "benchmarks" / "readme.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


readme = _readme_script()


def test_readme_tables_are_generated_from_the_results_files() -> None:
    text = (ROOT / "README.md").read_text()
    results = readme.load_results()
    # the sections whose figures come from a results file: removing a marker must not pass unnoticed
    assert {"ingest", "learn_check", "learn_check:r2", "league:stages", "league:projection",
            "league:limits", "demo", "demo:waits", "demo:targets", "learn_fast", "learn_fast:timing",
            "learn_fast:r2", "learn_sweep", "learn_sweep:models", "goals", "goals:budget"} <= set(readme.blocks(text))
    regenerated = readme.rewrite(text, results)
    stale = [name for name, old, new in zip(readme.blocks(text), readme.BLOCK.findall(text),
                                            readme.BLOCK.findall(regenerated)) if old != new]
    assert not stale, f"run `python benchmarks/readme.py`: README tables differ from their results: {stale}"
    assert regenerated == text


def test_a_table_says_its_command_date_and_load() -> None:
    record = readme.load_results()["ingest"]
    block = readme.render(record, None)
    first = block.splitlines()[0]
    assert first.startswith(f"`{record['command']}`, {record['when'][:10]} ")
    assert f"load {record['load_start']:.1f} at the start" in first
    # one row per measured step, each with its wall and CPU seconds
    rows = [line for line in block.splitlines() if line.startswith("| ") and "---" not in line][1:]
    assert len(rows) == len(record["steps"])
    for row, step in zip(rows, record["steps"]):
        cells = [c.strip() for c in row.strip("|").split("|")]
        assert cells[:3] == [step["label"], f"{step['wall']:.2f}", f"{step['cpu']:.2f}"]


def test_a_runs_note_ends_its_captions() -> None:
    record = dict(readme.load_results()["ingest"], note="N = 16 not run: it would take an hour")
    for table in (None, "r2"):
        if table:
            record["tables"] = {"r2": {"columns": [{"name": "x", "format": ""}], "rows": [[1]]}}
        first = readme.render(record, table).splitlines()[0]
        assert first.endswith("; N = 16 not run: it would take an hour:")


def test_a_changed_figure_or_a_missing_file_is_caught() -> None:
    text = (ROOT / "README.md").read_text()
    results = readme.load_results()
    changed = copy.deepcopy(results)
    changed["ingest"]["steps"][0]["wall"] += 1.0
    assert readme.rewrite(text, changed) != text
    changed = copy.deepcopy(results)
    changed["learn_check"]["tables"]["r2"]["rows"][0][2] = 0.999
    assert readme.rewrite(text, changed) != text
    with pytest.raises(readme.FiguresError, match=r"README.md:\d+: no results file ingest.json"):
        readme.rewrite(text, {k: v for k, v in results.items() if k != "ingest"})
    with pytest.raises(readme.FiguresError, match="no table 'nope'"):
        readme.rewrite("<!-- figures:ingest:nope -->\n<!-- /figures -->", results)
    # a results file from before the harness recorded its command cannot make a table that says how it was made
    old = {k: v for k, v in results["ingest"].items() if k != "command"}
    with pytest.raises(readme.FiguresError, match="lack command"):
        readme.rewrite("<!-- figures:ingest -->\n<!-- /figures -->", {"ingest": old})
