"""The demo's own report, the page a newcomer opens first: the league, each stage's result next to what the
generator planted, as pictures on the page itself, with the command line behind each part.

Everything the page names (labels, taxonomy levels, teams, feature sets) is read from the run's data, so a changed
domain file changes the page, not this module.
"""

from __future__ import annotations

import json
import re
from collections import defaultdict
from pathlib import Path
from typing import Any

import jinja2
import pandas as pd

from .figures import plt, to_png
from .pitch import kick_map

TEMPLATES = Path(__file__).resolve().parent / "templates"
_NUMBER = re.compile(r"^-?\d+(\.\d+)?$")


def learning_chart(learning: list[dict[str, Any]], policies: dict[str, dict[str, Any]]) -> str | None:
    """Kick power R^2 on the held-out rows per team, one bar per feature set (best model), values written on."""
    if not learning:
        return None
    frame = pd.DataFrame(learning)
    best = frame.groupby(["team", "feature_set"], sort=False)["r2_p1"].max().unstack("feature_set")
    sets = list(dict.fromkeys(frame["feature_set"]))
    best = best[sets]
    fig, ax = plt.subplots(figsize=(1.2 + 1.9 * len(best) * max(1, len(sets)) / 2, 3.6))
    width = 0.8 / len(sets)
    colours = plt.get_cmap("Set2")
    for j, fs in enumerate(sets):
        xs = [i + (j - (len(sets) - 1) / 2) * width for i in range(len(best))]
        bars = ax.bar(xs, best[fs].fillna(0).clip(lower=0), width * 0.95, label=fs, color=colours(j % 8))
        for bar, value in zip(bars, best[fs]):
            if pd.notna(value):
                ax.text(bar.get_x() + bar.get_width() / 2, max(value, 0) + 0.02, f"{value:.2f}", ha="center",
                        va="bottom", fontsize=8)
    names = [f"{t}\n({policies.get(t, {}).get('style', '?')} policy)" for t in best.index]
    ax.set_xticks(range(len(best)), names, fontsize=9)
    ax.set_ylim(0, 1.12)
    ax.set_ylabel("R$^2$ of kick power (P1)")
    ax.axhline(1.0, color="#999", linewidth=0.6, linestyle=":")
    ax.legend(title="feature set", fontsize=8, title_fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    return to_png(fig, dpi=100)


def taxonomy_legend(edges: pd.DataFrame | None, symbols: dict[str, Any]) -> list[dict[str, Any]]:
    """Per action: its symbol's shape and, per parameter, the named levels with the finest values each covers.

    Read from taxonomy_edge: an edge that coarsens one parameter from a number to a name says the name covers
    that number; one from a name to another name makes the coarser name cover what the finer one covers.
    """
    if edges is None or edges.empty:
        return []
    sep, wildcard = str(symbols.get("separator", "#")), str(symbols.get("wildcard", "?"))
    covers: dict[tuple[str, int], dict[str, set[str]]] = defaultdict(lambda: defaultdict(set))
    finer: dict[tuple[str, int], dict[str, set[str]]] = defaultdict(lambda: defaultdict(set))
    for child, parent in zip(edges["child"].astype(str), edges["parent"].astype(str)):
        c, p = child.split(sep), parent.split(sep)
        if len(c) != len(p) or c[0] != p[0]:
            continue
        diff = [i for i in range(1, len(c)) if c[i] != p[i]]
        if len(diff) != 1 or p[diff[0]] == wildcard:
            continue
        i = diff[0]
        if _NUMBER.match(c[i]):
            covers[(c[0], i)][p[i]].add(c[i])
        elif c[i] != wildcard:
            finer[(c[0], i)][p[i]].add(c[i])
    for key, names in finer.items():  # a coarse name covers the values of the names below it
        for coarse, below in names.items():
            for name in below:
                covers[key][coarse] |= covers[key].get(name, set())
    actions = symbols.get("actions", {})
    out = []
    for action in sorted({a for a, _ in covers} | set(actions) & set(edges["child"].str.split(sep).str[0])):
        params = actions.get(action, [])
        shape = sep.join([action] + [str(p.get("scale", p.get("column", f"p{j + 1}"))) for j, p in
                                     enumerate(params)])
        scales = []
        for i in range(1, len(params) + 1):
            levels = covers.get((action, i), {})
            every = sorted(set().union(*levels.values()), key=float)
            scale = str(params[i - 1].get("scale", f"p{i}")) if i - 1 < len(params) else f"p{i}"
            if [str(p.get("scale")) for p in params].count(scale) > 1:  # move's x and y share a scale
                scale += f" ({params[i - 1].get('column', f'p{i}')})"
            scales.append({"scale": scale, "levels": [
                {"name": name, "covers": _covered(vals, every)}
                for name, vals in sorted(levels.items(), key=lambda kv: min(float(v) for v in kv[1]) if kv[1]
                                         else 0.0)]})
        out.append({"action": action, "shape": shape, "scales": scales})
    return out


def _covered(values: set[str], every: list[str] | None = None) -> str:
    """The finest values a level covers: all of them when few, else each run of them and how many.

    A run is a stretch of the parameter's values (`every`, sorted) that the level holds without a break, so a
    class made of two ranges (Fwd: 0 .. 89 and 270 .. 359) is not written as one range that seems to hold all."""
    ordered = sorted(values, key=float)
    if len(ordered) <= 6:
        return " ".join(ordered)
    position = {v: j for j, v in enumerate(every or ordered)}
    runs: list[list[str]] = []
    for value in ordered:
        if runs and position[value] == position[runs[-1][-1]] + 1:
            runs[-1].append(value)
        else:
            runs.append([value])
    shown = ", ".join(run[0] if len(run) == 1 else f"{run[0]} .. {run[-1]}" for run in runs)
    return f"{shown} ({len(ordered)} values)"


def _patterns(r: Any) -> list[dict[str, Any]]:
    teams = []
    for team, rows in sorted(r.summaries.items()):
        macro = r.macros.get(team, [])
        teams.append({"team": team, "macro": macro[0] if macro else None, "rank": r.macro_rank.get(team),
                      "rows": [{"rank": j, "symbols": p.split(" "), "freq": f,
                                "hit": j == r.macro_rank.get(team)}
                               for j, (p, f) in enumerate(rows, 1)]})
    return teams


def _team_summary(frame: pd.DataFrame | None) -> str:
    """The view's rows as columns (one per match and side), its columns as rows: 15 measures side by side fit
    the page, where 15 columns would not."""
    if frame is None or frame.empty:
        return ""
    frame = frame.copy()
    for column in frame.columns:
        if column.endswith("_share"):
            frame[column] = frame[column].map(lambda v: "-" if pd.isna(v) else f"{v:.0%}")
    keys = [c for c in ("match", "side", "team") if c in frame.columns]
    frame.index = [" · ".join(str(row[c]) for c in keys) for _i, row in frame.iterrows()]
    table = frame.drop(columns=keys).T
    table.index = [str(c).replace("_", " ") for c in table.index]
    return table.to_html(classes="scores", na_rep="-")


def render_demo_report(r: Any) -> str:
    """A self-contained HTML page: the league, and each stage's result next to what was planted.

    `r` is a pipeline.DemoResult, typed loosely because the pipeline imports this module."""
    labels = sorted({lab for c in r.confusion.values() for lab in c})
    stages = [(s, v) for s, v in r.seconds.items()]
    template = jinja2.Environment(loader=jinja2.FileSystemLoader(str(TEMPLATES)), autoescape=True,
                                  undefined=jinja2.StrictUndefined).get_template("demo.html.j2")
    return template.render(
        r=r,
        db=str(r.db),
        total_seconds=r.total_seconds,
        stages=stages,
        commands=r.commands,
        matches=[{"stem": m.stem, "rcg": m.rcg.name, "score": f"{m.score_l}-{m.score_r}", "kicks": m.kicks}
                 for m in r.matches],
        agreement=[{"team": t, "agree": a, "kicks": n, "rate": a / n if n else float("nan")}
                   for t, (a, n) in sorted(r.agreement.items())],
        labels=labels,
        confusion=[{"intent": i, "counts": [c.get(lab, 0) for lab in labels]} for i, c in sorted(r.confusion.items())],
        kick_map=kick_map(r.kicks, r.landmarks) if r.kicks is not None else None,
        team_summary=_team_summary(r.team_summary),
        learning_chart=learning_chart(r.learning, r.policies),
        learning=r.learning,
        patterns=_patterns(r),
        legend=taxonomy_legend(r.taxonomy, r.symbols),
        policies=[{"team": t, "json": json.dumps(p, indent=1)} for t, p in sorted(r.policies.items())],
        notes=r.notes,
    )
