"""`pylogmine learn`: the thesis' Part I flow on a database's dataset views."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from .app import SEED, app, err_console, fail, open_workspace, out_folder, print_plain


@app.command()
def learn(
    ctx: typer.Context,
    db: Path = typer.Option(..., "--db", help="a pylogmine database with the dataset views (pylogmine ingest)"),
    action: str = typer.Option("kick", "--action", help="action(s), comma-separated: kick, tackle, dash, turn, "
                                                        "turn_neck, or all"),
    out: Path = typer.Option(..., "--out", help="folder for results.json, timings.json and report.html"),
    team: Optional[list[str]] = typer.Option(None, "--team", help="only this team (repeat for several)"),
    feature_sets: Optional[str] = typer.Option(
        None, "--feature-sets", help="comma-separated, parts joined by '+': S, order, unum, B, oracle, mirror, prior, "
                                     "FF-Perfect, FF-AUTO, Cluster-Perfect, Cluster-AUTO (default: the domain's list, "
                                     "thesis Fig. 6-1)"),
    models: str = typer.Option("fast", "--models", help="fast (HistGradientBoosting, ExtraTrees, RandomForest), all "
                                                        "(the >= 30-estimator sweep) or a comma-separated list"),
    seed: Optional[int] = typer.Option(None, "--seed", min=0, max=SEED, help="split, sampling and model seed "
                                                                         "(default: domain's)"),
    domain: Optional[Path] = typer.Option(None, "--domain", help="domain file (default: robocup)"),
    goalie: bool = typer.Option(False, "--goalie", help="also learn each team's goalie as its own dataset"),
    time_budget: Optional[float] = typer.Option(None, "--time-budget", help="seconds per fit before a model is "
                                                                            "reported as timeout"),
    no_states: bool = typer.Option(False, "--no-states", help="skip the execution-state model"),
    no_write: bool = typer.Option(False, "--no-write", help="do not write cluster labels to the database"),
    prior_run: Optional[int] = typer.Option(None, "--prior-run", help="summary run whose next-action prior the "
                                                                       "`prior` feature sets use (default: latest)"),
    workers: Optional[int] = typer.Option(None, "--workers", min=0, help="processes fitting side by side (default "
                                                                          "and most: one per core; 0: fit in this "
                                                                          "process)"),
) -> None:
    """Fit and score action-parameter models per team; write results.json and report.html."""
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
    )

    from ..learn.flow import best_by_team
    from ..report import write_report

    out_folder(out)
    with open_workspace(db, domain=domain) as ws:
        known = list(ws.domain.learned_actions)
        actions = known if action == "all" else [a.strip() for a in action.split(",") if a.strip()]
        unknown = [a for a in actions if a not in known]
        if unknown:
            raise fail(f"unknown action(s) {', '.join(unknown)}; the domain's learned actions are {', '.join(known)}")
        chosen_models: str | list[str] = models if models in ("fast", "all") else [
            m.strip() for m in models.split(",") if m.strip()]
        sets = [f.strip() for f in feature_sets.split(",") if f.strip()] if feature_sets else None
        from ..learn.flow import build_inputs

        try:  # a set that cannot run is refused here, before the progress bar and any worker
            build_inputs(ws.con, ws.domain, actions, sets, team or None, prior_run)
        except (KeyError, LookupError, ValueError) as error:
            raise fail(str(error).strip("'\""))
        with Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                      console=err_console, transient=True) as progress:
            bar = progress.add_task("loading datasets", total=None)
            result = ws.learn(
                actions=actions, teams=team or None, feature_sets=sets, models=chosen_models, seed=seed,
                roles=("outfield", "goalie") if goalie else ("outfield",), states=not no_states,
                write_clusters=not no_write, time_budget=time_budget, prior_run=prior_run, workers=workers,
                explain=True,  # the report's predicted-vs-actual plot and importances of each team's best model
                progress=lambda n, text: progress.update(bar, advance=n, description=text[:90]),
                total=lambda n: progress.update(bar, total=n, description="fitting"),
            )
        result.write(out)
        report = write_report(result, out, command=_command_line(ctx))
    best = best_by_team(result.records)
    if not best.empty:
        key = best.pivot_table(index=["action", "task", "feature_set"], columns="team", values="r2")
        print_plain(key.round(3).to_string())
    failed = sum(1 for r in result.records if r.get("status") != "ok")
    print_plain(f"{len(result.records)} records ({failed} failed, timed out or skipped) -> "
                f"{out / 'results.json'}, {report}", stderr=True)


def _command_line(ctx: typer.Context) -> str:
    """This invocation as a shell line (the options given, defaults left out), for the top of the report."""
    import shlex

    words = ["pylogmine", ctx.info_name or "learn"]
    for param in ctx.command.params:
        value = ctx.params.get(param.name)
        if value is None or value == param.default or value == [] or not param.opts[0].startswith("--"):
            continue
        if getattr(param, "is_flag", False):
            words.append(param.opts[0])
        else:
            for item in value if isinstance(value, (list, tuple)) else [value]:
                words += [param.opts[0], str(item)]
    return shlex.join(words)
