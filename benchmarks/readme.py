"""Rewrite the README's figure tables from the benchmarks' results files (benchmarks/results/*.json).

A table lives between two marker comments, `<!-- figures:NAME -->` and `<!-- /figures -->`: NAME is a results
file's stem (`ingest` for benchmarks/results/ingest.json) for the table of its measured steps, or NAME:TABLE for a
table the benchmark kept (`learn_check:r2`). Whatever is between the markers is replaced by a line saying the
command, the date and the load of the run, then the table; the prose around the markers is left alone.

    python benchmarks/readme.py           # rewrite README.md
    python benchmarks/readme.py --check   # exit 1, naming the tables, when README.md differs from what it would write

tests/test_readme_figures.py runs the check on the committed results files.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
RESULTS = ROOT / "benchmarks" / "results"
BLOCK = re.compile(r"(<!-- figures:(?P<name>[A-Za-z0-9_]+)(?::(?P<table>[A-Za-z0-9_]+))? -->\n)(?P<body>.*?)"
                   r"(<!-- /figures -->)", re.S)
#: the columns of a steps table: (header, Step field, format)
STEP_COLUMNS = [("wall s", "wall", ".2f"), ("CPU s", "cpu", ".2f"), ("peak RSS MB", "rss_mb", ",.0f"),
                ("load", "load", ".1f")]


class FiguresError(Exception):
    """A marker the results files cannot fill (no such file or table)."""


def load_results(folder: Path = RESULTS) -> dict[str, dict[str, Any]]:
    """Every results file of the folder, by stem."""
    return {path.stem: json.loads(path.read_text()) for path in sorted(folder.glob("*.json"))}


def _cell(value: Any, spec: str = "") -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (int, float)) and spec:
        return format(value, spec)
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, int):
        return f"{value:,}"
    return str(value).replace("|", "\\|")


def _markdown(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return lines + ["| " + " | ".join(row) + " |" for row in rows]


def caption(record: dict[str, Any], steps: bool) -> str:
    """Which command made the figures, when, and how busy the machine was (for a steps table: the reference loop
    its `x ref` column divides by), and the run's note (what it left out and why) when it has one."""
    when = record["when"]
    text = (f"`{record['command']}`, {when[:10]} {when[11:16]} {when[19:]}, {record['cpus']} CPUs, load "
            f"{record['load_start']:.1f} at the start and {record['load_end']:.1f} at the end")
    if steps:
        text += (f"; reference loop {record['reference_loop_s']:.2f} s at the start, "
                 f"{record['reference_loop_end_s']:.2f} s at the end (x ref = wall / the loop at the start)")
    if record.get("note"):
        text += f"; {record['note']}"
    return text + ":"


def steps_table(record: dict[str, Any]) -> list[str]:
    """One row per measured step: wall, CPU, peak RSS, load, x ref, then what else the steps recorded."""
    extras: list[str] = []
    for step in record["steps"]:  # nested details (a dict per relation, say) stay in the results file
        extras += [k for k, v in step["extra"].items() if k not in extras and not isinstance(v, (dict, list))]
    header = ["step", *(h for h, _, _ in STEP_COLUMNS), "x ref", *extras]
    rows = [[_cell(step["label"]), *(_cell(step[key], spec) for _, key, spec in STEP_COLUMNS),
             _cell(step["wall"] / record["reference_loop_s"], ".2f"),
             *(_cell(step["extra"].get(k)) for k in extras)] for step in record["steps"]]
    return _markdown(header, rows)


def kept_table(record: dict[str, Any], name: str) -> list[str]:
    """A table the benchmark kept (`Run.table`), each column in its own format."""
    if name not in record.get("tables", {}):
        raise FiguresError(f"results {record['script']} have no table {name!r} "
                           f"(they have: {', '.join(record.get('tables', {})) or 'none'})")
    table = record["tables"][name]
    specs = [c["format"] for c in table["columns"]]
    return _markdown([c["name"] for c in table["columns"]],
                     [[_cell(v, spec) for v, spec in zip(row, specs)] for row in table["rows"]])


#: what a results file must say for its tables to say how they were made (files the harness wrote before it
#: recorded these lack some)
REQUIRED = ("command", "when", "cpus", "load_start", "load_end", "reference_loop_s", "reference_loop_end_s", "steps")


def render(record: dict[str, Any], table: str | None) -> str:
    """The text between a block's markers."""
    missing = [key for key in REQUIRED if key not in record]
    if missing:
        raise FiguresError(f"results {record.get('script', '?')} lack {', '.join(missing)}: run the benchmark again")
    lines = steps_table(record) if table is None else kept_table(record, table)
    return "\n".join([caption(record, table is None), "", *lines]) + "\n"


def rewrite(text: str, results: dict[str, dict[str, Any]]) -> str:
    """The README text with every figure block made from `results`."""

    def fill(match: re.Match[str]) -> str:
        name, table = match["name"], match["table"]
        if name not in results:
            line = text.count("\n", 0, match.start()) + 1
            raise FiguresError(f"README.md:{line}: no results file {name}.json for <!-- figures:{name} -->")
        return match.group(1) + render(results[name], table) + match.group(5)

    return BLOCK.sub(fill, text)


def blocks(text: str) -> list[str]:
    """The markers' names (NAME or NAME:TABLE) in the order they appear."""
    return [m["name"] + (f":{m['table']}" if m["table"] else "") for m in BLOCK.finditer(text)]


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--check", action="store_true", help="only say whether README.md is up to date (exit 1 if not)")
    p.add_argument("--readme", type=Path, default=README)
    p.add_argument("--results", type=Path, default=RESULTS)
    args = p.parse_args()
    text = args.readme.read_text()
    try:
        new = rewrite(text, load_results(args.results))
    except FiguresError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    if args.check:
        stale = [b for b, old, now in zip(blocks(text), BLOCK.findall(text), BLOCK.findall(new)) if old != now]
        for name in stale:
            print(f"{args.readme}: the table <!-- figures:{name} --> differs from its results file", file=sys.stderr)
        return 1 if stale else 0
    if new != text:
        args.readme.write_text(new)
    print(f"{args.readme}: {len(blocks(text))} figure tables from {args.results}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
