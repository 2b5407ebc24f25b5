"""DIR/report.html for a learning run: the thesis' Part I figures for each action, in one self-contained file.

Sections per action and task: the sweep (box plots over teams per model, on the first feature set), the final
comparison of feature sets (best model per team, as Fig. 6-1), per-team tables, the goal classifiers' cross-fitted
scores (Fig. 5-2), the cluster plots for the expert (Fig. 5-4), the execution-state FSM, and every estimator that
failed, timed out or was skipped, so nothing is hidden.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import jinja2
import pandas as pd

from .figures import (
    MIN_TEAMS_FOR_BOX,
    all_noise,
    box_over_teams,
    cluster_grid,
    importance_bars,
    predicted_vs_actual,
    transition_heatmap,
)

TEMPLATES = Path(__file__).resolve().parent / "templates"
REGRESSION_METRICS = ("r2", "rmse", "mae", "mse", "explained_variance")
CLASSIFICATION_METRICS = ("f1", "precision", "recall")


def _explained(explained: list[dict[str, Any]], action: str, task: str) -> list[dict[str, Any]]:
    """The best model of each team for one (action, task): its predicted-vs-actual plot and importances."""
    out = []
    for e in sorted((e for e in explained if e["action"] == action and e["task"] == task),
                    key=lambda e: (str(e["team"]), str(e["role"]))):
        out.append({"team": e["team"], "role": e["role"], "model": e["model"], "feature_set": e["feature_set"],
                    "metric": e["metric"], "score": e["best_score"], "error": e.get("error"),
                    "scatter": predicted_vs_actual(e) if "predicted" in e else None,
                    "importance": importance_bars(e)})
    return out


def _task_sections(records: pd.DataFrame, meta: dict[str, Any],
                   explained: list[dict[str, Any]] | None = None) -> list[dict[str, Any]]:
    sections = []
    ok = records[records["status"] == "ok"] if "status" in records else records.iloc[0:0]
    for (action, task), part in ok.groupby(["action", "task"], sort=False):
        classification = part["kind"].eq("classifier").all()
        metrics = CLASSIFICATION_METRICS if classification else REGRESSION_METRICS
        first_fs = next((f for f in meta.get("feature_sets", []) if f in set(part["feature_set"])),
                        part["feature_set"].iloc[0])
        sweep = part[part["feature_set"] == first_fs]
        sweep_images = [img for m in metrics
                        if (img := box_over_teams(sweep, "model", m, f"{action} {task}: {m} per model over teams "
                                                                      f"({first_fs})"))]
        key = "f1" if classification else "r2"
        best_idx = part.groupby(["team", "role", "feature_set"])[key].idxmax()
        best = part.loc[best_idx.values]
        comparison_images = [img for m in (metrics[:3] if classification else ("r2", "rmse", "explained_variance"))
                             if (img := box_over_teams(best, "feature_set", m,
                                                       f"{action} {task}: best model per team, {m}",
                                                       order=list(meta.get("feature_sets", []))))]
        table = best.pivot_table(index="feature_set", columns="team", values=key, aggfunc="first")
        order = [f for f in meta.get("feature_sets", []) if f in table.index]
        table = table.reindex(order + [f for f in table.index if f not in order])
        models = best.pivot_table(index="feature_set", columns="team", values="model", aggfunc="first")
        models = models.reindex(table.index)
        sections.append({
            "action": action, "task": task, "targets": ", ".join(part["targets"].iloc[0]),
            "metric": key, "sweep_feature_set": first_fs, "n_models": int(sweep["model"].nunique()),
            "sweep_kind": ("box over teams" if sweep["team"].nunique() >= MIN_TEAMS_FOR_BOX
                           else "one point per team"),
            "sweep_images": sweep_images, "comparison_images": comparison_images,
            "table": table.round(3).to_html(classes="scores", na_rep="-"),
            "models": models.to_html(classes="scores", na_rep="-"),
            "sizes": part.groupby("team")[["n_train", "n_test"]].first().to_html(classes="scores"),
            "ordering_notes": _ordering_notes(table),
            "explained": _explained(explained or [], action, task),
        })
    return sections


def _ordering_notes(table: pd.DataFrame) -> list[str]:
    """Where the thesis' expected order FF-Perfect >= FF-AUTO >= S+B (or the Cluster one) does not hold."""
    notes = []
    for kind in ("FF", "Cluster"):
        names = {"perfect": None, "auto": None}
        for fs in table.index:
            if f"{kind}-Perfect" in fs and fs.replace(f"+{kind}-Perfect", "") == "S+B":
                names["perfect"] = fs
            if f"{kind}-AUTO" in fs and fs.replace(f"+{kind}-AUTO", "") == "S+B":
                names["auto"] = fs
        if "S+B" not in table.index or not all(names.values()):
            continue
        for team in table.columns:
            sb, auto, perfect = (table.loc[f, team] for f in ("S+B", names["auto"], names["perfect"]))
            if pd.isna(sb) or pd.isna(auto) or pd.isna(perfect):
                continue
            if not perfect >= auto:
                notes.append(f"{team}: {kind}-Perfect {perfect:.3f} < {kind}-AUTO {auto:.3f}")
            if not auto >= sb:
                notes.append(f"{team}: {kind}-AUTO {auto:.3f} < S+B {sb:.3f}")
    return notes


def _command(meta: dict[str, Any]) -> str:
    """The `pylogmine learn` line that repeats a run whose caller did not say how it was started."""
    parts = ["pylogmine learn --db DB", f"--action {','.join(meta.get('actions') or ['kick'])}"]
    if meta.get("feature_sets"):
        parts.append(f"--feature-sets {','.join(meta['feature_sets'])}")
    models = meta.get("models")
    if models:
        parts.append(f"--models {models if isinstance(models, str) else ','.join(models)}")
    for team in meta.get("teams") or []:
        parts.append(f"--team {team}")
    if "goalie" in (meta.get("roles") or []):
        parts.append("--goalie")
    if meta.get("seed") is not None:
        parts.append(f"--seed {meta['seed']}")
    return " ".join(parts + ["--out OUT"])


def _noise_notes(runs: list[Any]) -> list[str]:
    """Algorithms that put every row in noise: said in words, since an all-grey plot reads like a failure."""
    return [f"{r.action}: {r.team} ({r.role}): {algorithm} put all {len(r.values)} rows in noise (no cluster)"
            for r in runs for algorithm in r.labels if all_noise(r, algorithm)]


def render_report(result: Any, title: str = "pylogmine: learning action parameters",
                  command: str | None = None) -> str:
    """The report's HTML for a LearnResult (pylogmine.learn.flow); `command` is the line that produced it
    (default: the equivalent `pylogmine learn` line, from the run's settings)."""
    records = pd.DataFrame(result.records)
    if records.empty:
        records = pd.DataFrame(columns=["status", "action", "task", "kind", "feature_set", "team", "model"])
    problems = records[records["status"] != "ok"] if "status" in records else records
    problem_columns = [c for c in ("team", "role", "action", "task", "feature_set", "model", "status", "error")
                       if c in problems.columns]
    goal = pd.DataFrame([{**{k: g[k] for k in ("team", "action", "task", "feature_set", "goal", "classifier")},
                          **g["cross_fitted"], "labels": ", ".join(g["labels"])} for g in result.goal_classifiers])
    clusters = pd.DataFrame(result.clustering)
    if len(clusters) and {"status", "noise", "n_rows"} <= set(clusters.columns):
        every = (clusters["status"] == "ok") & (clusters["noise"] == clusters["n_rows"])
        clusters["note"] = every.map({True: "every point is noise", False: ""})
        # the short note beside the counts it explains, the long error text last
        clusters = clusters[[c for c in clusters.columns if c != "error"] + [c for c in ("error",) if c in clusters]]
        for column in ("n_clusters", "noise"):
            clusters[column] = clusters[column].astype("Int64")
    states = []
    for state in result.states:
        policies = pd.DataFrame([{
            "state": p.get("state"), "n_train": p.get("n_train"), "n_test": p.get("n_test"),
            "status": p.get("status"),
            "partial r2": p.get("partial", {}).get("r2"), "single r2": p.get("single", {}).get("r2"),
            "partial rmse": p.get("partial", {}).get("rmse"), "single rmse": p.get("single", {}).get("rmse"),
        } for p in state["partial_policies"]])
        states.append({"team": state["team"], "role": state["role"], "image": transition_heatmap(state),
                       "policies": policies.round(3).to_html(classes="scores", index=False, na_rep="-")})
    template = jinja2.Environment(loader=jinja2.FileSystemLoader(str(TEMPLATES)), autoescape=True,
                                  undefined=jinja2.StrictUndefined).get_template("learn.html.j2")
    return template.render(
        title=title,
        meta=result.meta,
        command=command or result.meta.get("command") or _command(result.meta),
        sections=_task_sections(records, result.meta, getattr(result, "explained", [])),
        noise_notes=_noise_notes(result.cluster_runs),
        problems=problems[problem_columns].to_html(classes="scores", index=False) if len(problems) else "",
        n_problems=len(problems),
        goal=goal.round(3).to_html(classes="scores", index=False) if len(goal) else "",
        clusters=clusters.to_html(classes="scores", index=False, na_rep="") if len(clusters) else "",
        cluster_images=[{"title": f"{r.action}: {r.team} ({r.role})", "image": cluster_grid(r)}
                        for r in result.cluster_runs],
        states=states,
    )


def write_report(result: Any, out: str | Path, command: str | None = None) -> Path:
    """OUT/report.html; `command` is the command line that produced the run, shown at the top of the page."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "report.html"
    path.write_text(render_report(result, command=command), encoding="utf-8")
    return path
