"""The demo's own report: the league, and each stage's result next to what the generator planted."""

from __future__ import annotations

import html
import json
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ..pipeline import DemoResult


def _table(head: list[str], rows: list[list[Any]]) -> str:
    cells = "".join(f"<th>{html.escape(str(h))}</th>" for h in head)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table><tr>{cells}</tr>{body}</table>"


def render_demo_report(r: "DemoResult") -> str:
    """A self-contained HTML page: the league, and each stage's result next to what was planted."""
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'><title>pylogmine demo</title><style>"
        "body{font-family:system-ui,sans-serif;max-width:70em;margin:2em auto;padding:0 1em;color:#222}"
        "table{border-collapse:collapse;margin:.5em 0 1.5em}td,th{border:1px solid #ccc;padding:.25em .6em;"
        "text-align:left}th{background:#f3f3f3}.hit{background:#e3f6e3;font-weight:bold}code{background:#f5f5f5}"
        "</style></head><body><h1>pylogmine demo: a synthetic league with planted truth</h1>",
        f"<p>Database: <code>{html.escape(str(r.db))}</code> (open it with <code>duckdb {html.escape(str(r.db))}"
        f"</code>). Learning report: <a href='learn/report.html'>learn/report.html</a>.</p>",
        "<h2>Matches</h2>",
        _table(["match", "rcg", "score", "kicks in truth"],
               [[m.stem, m.rcg.name, f"{m.score_l}-{m.score_r}", m.kicks] for m in r.matches]),
        "<h2>Fast-forward labels vs planted intent</h2>",
        f"<p>{r.agreement_rate:.1%} of kicks get a label that realises their intent "
        "(pass &rarr; pass, dribble &rarr; dribble, shot &rarr; shot or goal, clear &rarr; out).</p>",
        _table(["team", "agreeing", "kicks", "rate"],
               [[t, a, n, f"{a / n:.1%}"] for t, (a, n) in sorted(r.agreement.items())]),
    ]
    labels = sorted({lab for c in r.confusion.values() for lab in c})
    parts.append(_table(["intent \\ label", *labels],
                        [[i, *[c.get(lab, 0) for lab in labels]] for i, c in sorted(r.confusion.items())]))
    parts.append("<h2>Kick power (P1): R<sup>2</sup> on the held-out 25%</h2>")
    parts.append(_table(["team", "feature set", "model", "R2 (P1)", "train", "test"],
                        [[x["team"], x["feature_set"], x["model"], f"{x['r2_p1']:.3f}", x["n_train"], x["n_test"]]
                         for x in r.learning]))
    parts.append("<h2>Top-K summaries of each team's action windows</h2>")
    for team, rows in sorted(r.summaries.items()):
        macro = r.macros.get(team, [])
        note = (f" The planted macro <code>{html.escape(macro[0])}</code> is number {r.macro_rank.get(team)}."
                if macro else "")
        parts.append(f"<h3>{html.escape(team)}</h3><p>{len(rows)} patterns.{note}</p><table><tr><th>#</th>"
                     "<th>pattern</th><th>Freq</th></tr>")
        for j, (p, f) in enumerate(rows, 1):
            cls = " class='hit'" if p in macro else ""
            parts.append(f"<tr{cls}><td>{j}</td><td>{html.escape(p)}</td><td>{f}</td></tr>")
        parts.append("</table>")
    parts.append("<h2>The planted policies (from truth.json)</h2>")
    for team, pol in sorted(r.policies.items()):
        parts.append(f"<h3>{html.escape(team)}</h3><pre>{html.escape(json.dumps(pol, indent=1))}</pre>")
    for note in r.notes:
        parts.append(f"<p><b>Note:</b> {html.escape(note)}</p>")
    parts.append("<h2>Time per stage</h2>")
    parts.append(_table(["stage", "seconds"], [[s, f"{v:.1f}"] for s, v in r.seconds.items()]))
    parts.append("</body></html>")
    return "\n".join(parts)
