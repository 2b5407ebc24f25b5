"""`pylogmine demo`: generate a synthetic league with planted truth and run the whole pipeline on it."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.markup import escape

from .app import app, console, err_console

STAGE_TITLES = {
    "generate": "generate the league (rcg + rcl + truth)",
    "ingest": "ingest (strict)",
    "views": "build the views",
    "goals": "label kicks (fast-forward)",
    "mine": "count sequences",
    "summarize": "summarise (top-K)",
    "learn": "learn kick parameters",
    "report": "write the report",
}


@app.command()
def demo(
    out: Path = typer.Option(Path("pylogmine-demo"), "--out", help="folder for logs/, demo.duckdb and report.html"),
    matches: int = typer.Option(2, "--matches", min=1, help="matches in the synthetic league"),
    seed: int = typer.Option(0, "--seed", help="the league's seed (same seed, same files)"),
    cycles: int = typer.Option(6000, "--cycles", min=200, help="cycles per match (6000 is a full match)"),
    teams: int = typer.Option(2, "--teams", min=2, max=4, help="teams in the league (2 to 4 planted policies)"),
) -> None:
    """Generate a small synthetic league with planted truth, run every stage on it, and show what it recovered."""
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        SpinnerColumn,
        TextColumn,
        TimeElapsedColumn,
    )
    from rich.table import Column

    from ..pipeline import STAGES, run_demo

    if cycles % 2:
        cycles += 1
    class StageSpinner(SpinnerColumn):
        """Turns while a stage runs, so the display shows the demo is working even in a step that reports seldom;
        blank before the stage starts, a tick once it is done."""

        def render(self, task):  # type: ignore[no-untyped-def]
            return "" if not task.started else super().render(task)

    with Progress(StageSpinner(finished_text="[green]✓"), TextColumn("{task.description:<40}"), BarColumn(),
                  MofNCompleteColumn(), TimeElapsedColumn(),
                  TextColumn("{task.fields[step]}", markup=False, style="dim",
                             table_column=Column(no_wrap=True, overflow="ellipsis")),  # cut, never a second line
                  console=err_console, transient=False) as progress:
        bars = {s: progress.add_task(STAGE_TITLES[s], total=None, start=False, step="") for s in STAGES}

        def on_progress(stage: str, done: float, total: int | None, step: str) -> None:
            """The stage's bar, and what moved inside it (a view of the build, a team's greedy pick) beside it
            until the stage is done."""
            bar = bars[stage]
            progress.start_task(bar)
            progress.update(bar, completed=done, total=total, step="" if done == total else step)

        result = run_demo(out, matches=matches, seed=seed, cycles=cycles, n_teams=teams, progress=on_progress)

    console.print()
    console.print(f"[bold]{len(result.matches)} matches[/], {result.rows.get('env_state', 0):,} shows and "
                  f"{result.rows.get('agent_action', 0):,} commands loaded; {result.views} views; "
                  f"{result.patterns:,} frequent patterns.", highlight=False)
    console.print(f"Fast-forward labels realise the planted intent for [bold]{result.agreement_rate:.1%}[/] of "
                  f"{sum(n for _a, n in result.agreement.values()):,} kicks.", highlight=False)
    for team in sorted({x["team"] for x in result.learning}):
        s, sb = result.p1_r2(team, "S"), result.p1_r2(team, "S+B")
        if s is not None and sb is not None:
            style = result.policies.get(team, {}).get("style", "?")
            console.print(f"Kick power R^2 for {team} ({style} policy): state only [bold]{s:.2f}[/], "
                          f"state + beliefs [bold]{sb:.2f}[/].", highlight=False)
    for team, macro in sorted(result.macros.items()):
        rank = result.macro_rank.get(team)
        where = f"number [bold]{rank}[/] of the top {len(result.summaries.get(team, []))}" if rank else "not in the top K"
        console.print(f"{team}'s planted macro {macro[0]} is {where} of its summary.", highlight=False)
    for note in result.notes:
        err_console.print(f"[yellow]note:[/] {escape(note)}", highlight=False)
    console.print(f"\nWrote [bold]{escape(str(result.db))}[/] and [bold]{escape(str(result.report))}[/] "
                  f"(learning details in {escape(str(out / 'learn' / 'report.html'))}).", highlight=False)
    console.print("\n[bold]Try next[/]", highlight=False)
    console.print(f'  duckdb {escape(str(result.db))} -c "select team, label, count(*) as kicks from kick_outcome '
                  f'group by all order by all"', highlight=False, soft_wrap=True)
    console.print(f"  python -c \"import pylogmine; ws = pylogmine.open('{escape(str(result.db))}'); "
                  f"print(ws.sql('select team, p1, p2, b_opp_goal_mid_dist from kick_dataset limit 5'))\"",
                  highlight=False, soft_wrap=True)
    console.print("  pylogmine ingest YOUR.rcg YOUR.rcl --db mine.duckdb && "
                  "pylogmine learn --db mine.duckdb --action kick --out learn-out", highlight=False, soft_wrap=True)
