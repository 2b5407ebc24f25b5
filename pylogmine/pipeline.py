"""The whole pipeline on a synthetic league whose truth is known: what `pylogmine demo` runs.

A newcomer with no logs of their own sees every stage work, and sees it recover what the generator planted:
fast-forward labels against the planted intents, the planted kick-power function learned with and without beliefs,
and the dribbling team's planted macro in its top-K summary. The same function backs tests/test_demo.py.
"""

from __future__ import annotations

import collections
import json
import math
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

from .domain.scales import Scale, parse_scale
from .progress import Progress as LibraryProgress, prefixed
from .synth.league import MatchFiles, generate_league

#: (stage, done, total, step) -> None: one bar per stage of STAGES; total is None while a stage cannot say how long
#: it is; step names what moved inside the stage (a view of the build, a pattern length; "" when nothing finer)
Progress = Callable[[str, float, "int | None", str], None]

STAGES = ("generate", "ingest", "views", "goals", "mine", "summarize", "learn", "report")

#: DuckDB's memory for the demo's connection, so the demo's processes stay within 1 GB: the build stores the
#: sightings, not agent_view's ~800 columns, one match at a time; learn computes its rows under it one match at a
#: time (benchmarks/demo.py).
DEMO_MEMORY_LIMIT = "400MB"
#: learn's fitting workers in the demo: its few fits (a model per team and feature set, then each team's best once
#: more) gain little from a second worker, whose ~200 MB took the process tree past 1 GB (1,057 MB with two)
DEMO_WORKERS = 1

@dataclass
class DemoResult:
    """What the demo produced, with the headline figures it prints and the report shows."""

    out: Path
    db: Path
    report: Path
    matches: list[MatchFiles]
    rows: dict[str, int] = field(default_factory=dict)
    views: int = 0
    labels: dict[str, dict[str, int]] = field(default_factory=dict)  # team -> label -> kicks
    agreement: dict[str, tuple[int, int]] = field(default_factory=dict)  # team -> (agreeing kicks, kicks)
    confusion: dict[str, dict[str, int]] = field(default_factory=dict)  # intent -> label -> kicks
    patterns: int = 0
    summaries: dict[str, list[tuple[str, int]]] = field(default_factory=dict)  # team -> [(pattern, freq)]
    macros: dict[str, list[str]] = field(default_factory=dict)  # team -> planted macro pattern
    macro_rank: dict[str, int | None] = field(default_factory=dict)  # team -> 1-based rank in its summary
    learning: list[dict[str, Any]] = field(default_factory=list)  # team, feature_set, model, r2_p1, n_train, n_test
    policies: dict[str, dict[str, Any]] = field(default_factory=dict)  # team -> truth's policy description
    kicks: Any = None  # DataFrame: team, label, ax, ay, goal_width of every labelled kick (the attacking frame)
    landmarks: dict[str, Any] = field(default_factory=dict)  # the domain's pitch geometry, for the drawn pitch
    team_summary: Any = None  # DataFrame: the team_summary view
    taxonomy: Any = None  # DataFrame: taxonomy_edge (child, parent), for the report's legend
    symbols: dict[str, Any] = field(default_factory=dict)  # the domain's [symbols]: separator, wildcard, actions
    commands: dict[str, str] = field(default_factory=dict)  # stage -> the command line that does the same
    window: int = 3  # actions per summarised window
    k: int = 10  # patterns per team summary
    seconds: dict[str, float] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)  # stages that ran but could not finish everything

    @property
    def total_seconds(self) -> float:
        return sum(self.seconds.values())

    @property
    def agreement_rate(self) -> float:
        agree = sum(a for a, _ in self.agreement.values())
        total = sum(n for _, n in self.agreement.values())
        return agree / total if total else float("nan")

    def p1_r2(self, team: str, feature_set: str) -> float | None:
        """The best model's kick-power R^2 for a team and feature set."""
        vals = [r["r2_p1"] for r in self.learning if r["team"] == team and r["feature_set"] == feature_set]
        return max(vals) if vals else None


def _scale_values(scale: Scale, low: float, high: float) -> list[float]:
    """Values standing for every finest bin that [low, high] touches: its ends, every step of the resolution and
    every class boundary between them (a class is an interval, so these reach every class the range meets)."""
    step = scale.resolution
    values = {low, high}
    v = math.floor(low / step) * step
    while v < high:
        if v > low:
            values.add(v)
        v += step
    for edge in scale.edges:  # the scale's boundaries, shifted by whole periods on a wrapped scale
        for shift in ((-scale.wrap, 0.0, scale.wrap) if scale.wrap else (0.0,)):
            if low <= edge + shift <= high:
                values.add(edge + shift)
    return sorted(values)


def _extension(scale: Scale, level: int, label: str) -> frozenset[str]:
    """The finest labels of a class: the leaves under `label` at `level` (0 = the finest level)."""
    leaves = _scale_values(scale, scale.low, scale.high - (scale.resolution if scale.wrap else 0.0))
    return frozenset(ls[0] for ls in (scale.labels_of(v) for v in leaves) if ls[level] == label)


def _macro_scales(domain: Mapping[str, Any]) -> tuple[dict[str, list[Scale]], str, str]:
    """Each action's symbol scales in parameter order, the separator and the wildcard (the domain's [symbols])."""
    symbols = domain.get("symbols", {})
    sep, wildcard = symbols.get("separator", "#"), symbols.get("wildcard", "?")
    tables = domain.get("taxonomy", {}).get("scales", {})
    scales = {name: parse_scale(name, table, f"taxonomy.scales.{name}", reserved={sep, wildcard})
              for name, table in tables.items()}
    actions = {a: [scales[p["scale"]] for p in spec.get("params", []) if "scale" in p]
               for a, spec in domain.get("actions", {}).items()}
    return actions, sep, wildcard


def macro_classes(domain: Mapping[str, Any], ranges: list[dict[str, Any]]) -> str:
    """The planted macro as the classes that contain every value the generator can draw (thesis 7.1, Fig. 7-1).

    `ranges`: one step per action, each parameter's [low, high] as the server receives it (policies.macros()).
    Per parameter, the finest level at which every drawn value has one label; among the levels with that same set
    of leaves, the named class (MAX rather than the leaf 100); the wildcard when no level but the top holds them all.
    """
    actions, sep, wildcard = _macro_scales(domain)
    out = []
    for step in ranges:
        scales = actions[step["action"]]
        if len(step["params"]) != len(scales):
            raise ValueError(f"{step['action']}: {len(step['params'])} ranges for {len(scales)} symbol parameters")
        parts = [step["action"]]
        for scale, (low, high) in zip(scales, step["params"]):
            labels = [scale.labels_of(v) for v in _scale_values(scale, float(low), float(high))]
            shared = [i for i in range(len(labels[0])) if len({ls[i] for ls in labels}) == 1]
            if not shared:
                parts.append(wildcard)
                continue
            level = shared[0]
            leaves = _extension(scale, level, labels[0][level])
            while level + 1 < len(labels[0]) and _extension(scale, level + 1, labels[0][level + 1]) == leaves:
                level += 1
            parts.append(labels[0][level])
        out.append(sep.join(parts))
    return " ".join(out)


def same_classes(domain: Mapping[str, Any], a: str, b: str) -> bool:
    """Whether two patterns name the same classes symbol by symbol (the same leaves per parameter: `dash#100#Fwd`
    and `dash#MAX#Fwd` are one class on the power scale, whose MAX holds the value 100 alone)."""
    actions, sep, wildcard = _macro_scales(domain)
    xs, ys = a.split(" "), b.split(" ")
    if len(xs) != len(ys):
        return False
    for x, y in zip(xs, ys):
        (ax, *px), (ay, *py) = x.split(sep), y.split(sep)
        if ax != ay or len(px) != len(py) or ax not in actions:
            return False
        for scale, u, v in zip(actions[ax], px, py):
            if u == v:
                continue
            if wildcard in (u, v):
                return False
            ext = [next((e for e in (_extension(scale, i, lab) for i in range(len(scale.levels) + 1)) if e), None)
                   for lab in (u, v)]
            if ext[0] is None or ext[0] != ext[1]:
                return False
    return True


def run_demo(out: str | Path, matches: int = 2, seed: int = 0, cycles: int = 6000, n_teams: int = 2,
             window: int = 3, k: int = 10,
             progress: Progress | None = None, learn_models: tuple[str, ...] = ("HistGradientBoostingRegressor",),
             feature_sets: tuple[str, ...] = ("S", "S+B"), memory_limit: str = DEMO_MEMORY_LIMIT) -> DemoResult:
    """Generate a league into OUT/logs, load it into OUT/demo.duckdb, run every stage, write OUT/report.html.

    The database is rebuilt from scratch each time (the demo is meant to be rerun); outside OUT only DuckDB's
    spill folder is written, in the system temp directory, and removed at the end. The connection runs under
    `memory_limit` so the demo's memory does not grow with the league.
    """
    import pylogmine

    def report(stage: str, done: float, total: int | None, step: str = "") -> None:
        if progress is not None:
            progress(stage, done, total, step)

    def folded(stage: str) -> LibraryProgress:
        """A library's progress callable (pylogmine.progress) moving the one bar of `stage`: done and total are the
        sums over the library's stages of known size (one of unknown size shows as the step only)."""
        parts: dict[str, tuple[float, int]] = {}
        unknown: set[str] = set()

        def on_progress(inner: str, done: float, total: int | None) -> None:
            if total is None or inner in unknown:
                unknown.add(inner)
            else:
                parts[inner] = (done, total)
            report(stage, sum(d for d, _t in parts.values()), sum(t for _d, t in parts.values()) if parts else None,
                   f"{inner} {done:,.{0 if done == int(done) else 1}f}/{'?' if total is None else f'{total:,}'}")

        return on_progress

    out = Path(out)
    logs = out / "logs"
    db = out / "demo.duckdb"
    if logs.exists():
        shutil.rmtree(logs)
    for stale in (db, db.with_name(db.name + ".wal")):
        if stale.exists():
            stale.unlink()
    out.mkdir(parents=True, exist_ok=True)
    result = DemoResult(out=out, db=db, report=out / "report.html", matches=[], window=window, k=k)
    clock = time.perf_counter()

    def lap(stage: str) -> None:
        nonlocal clock
        now = time.perf_counter()
        result.seconds[stage] = result.seconds.get(stage, 0.0) + now - clock
        clock = now

    # 1. a league in the real formats, with its truth
    report("generate", 0, matches)
    result.matches = generate_league(logs, matches, seed=seed, n_teams=n_teams, cycles=cycles,
                                     on_match=lambda i, _m: report("generate", i + 1, matches))
    lap("generate")
    truths = [json.loads(m.truth.read_text()) for m in result.matches]
    planted: dict[str, list[dict[str, Any]]] = {}  # team -> its macro's steps, the ranges the generator draws from
    for t in truths:
        for team in t["teams"].values():
            result.policies.setdefault(team["name"], team["policy"])
            for macro in team["macros"]:
                planted[team["name"]] = macro["ranges"]

    with pylogmine.open(db) as ws:  # its spill files go to the process's own temp folder (pylogmine.db)
        ws.con.execute("set memory_limit = ?", [memory_limit])
        for team, ranges in planted.items():  # the classes that hold every value the generator draws
            result.macros[team] = [macro_classes(ws.domain, ranges)]
        # 2. strict ingest (no lenient mode): the generated logs must load like real ones
        report("ingest", 0, None)
        for r in ws.ingest([f for m in result.matches for f in (m.rcg, m.rcl)], progress=folded("ingest")):
            for table, n in r.rows.items():
                result.rows[table] = result.rows.get(table, 0) + n
        lap("ingest")
        # 3. every view of the domain, each view's matches and commits on one bar
        report("views", 0, None)
        result.views = len(ws.build_views(progress=folded("views")))
        lap("views")
        # 4. fast-forward labels against the planted intents
        report("goals", 0, 1)
        frame = ws.sql("select l.stem, o.cycle, o.side, o.unum, o.team, o.label, o.ax, o.ay, o.goal_width "
                       "from kick_outcome as o join log as l using (log_id)")
        result.kicks = frame[["team", "label", "ax", "ay", "goal_width"]].copy()
        result.landmarks = dict(ws.domain.get("landmarks", {}))
        result.team_summary = ws.sql("select l.stem as match, s.* exclude (log_id) from team_summary as s "
                                     "join log as l using (log_id) order by l.stem, s.side")
        labels = {(r.stem, int(r.cycle), r.side, int(r.unum)): r.label for r in frame.itertuples()}
        counts: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
        for r in frame.itertuples():
            counts[r.team][r.label] += 1
        result.labels = {t: dict(c) for t, c in counts.items()}
        agree: dict[str, list[int]] = collections.defaultdict(lambda: [0, 0])
        confusion: dict[str, collections.Counter] = collections.defaultdict(collections.Counter)
        for t in truths:
            for kick in t["kicks"]:
                label = labels.get((t["stem"], kick["cycle"], kick["side"], kick["unum"]), "missing")
                agree[kick["team"]][1] += 1
                agree[kick["team"]][0] += label in t["intent_labels"][kick["intent"]]
                confusion[kick["intent"]][label] += 1
        result.agreement = {team: (a, n) for team, (a, n) in agree.items()}
        result.confusion = {i: dict(c) for i, c in confusion.items()}
        report("goals", 1, 1)
        lap("goals")
        # 5. generalised sequence counts over every player's action symbols
        report("mine", 0, None)
        min_support = max(20, 25 * matches)
        result.patterns = len(ws.mine(min_support=min_support, gap=1, max_len=window, progress=folded("mine")))
        lap("mine")
        # 6. top-K summaries of each team's action windows
        teams = sorted({m.team_l for m in result.matches} | {m.team_r for m in result.matches})
        result.taxonomy = ws.sql("select child, parent from taxonomy_edge")
        # the legend reads each action's symbol parameters (those with a scale) from its [actions.<name>] table
        result.symbols = {**ws.domain.get("symbols", {}), "actions": {
            action: [p for p in spec.get("params", []) if "scale" in p]
            for action, spec in ws.domain.get("actions", {}).items()}}
        report("summarize", 0, None)
        summarising = folded("summarize")  # each team's stages, under its name, on one bar
        for team in teams:
            summary = ws.summarize(team, window, k=k, progress=prefixed(summarising, f"{team}: "))
            rows = [(str(p), int(f)) for p, f in zip(summary["pattern"], summary["freq"])]
            result.summaries[team] = rows
            for macro in result.macros.get(team, []):
                ranks = [j + 1 for j, (p, _f) in enumerate(rows) if same_classes(ws.domain, p, macro)]
                result.macro_rank[team] = ranks[0] if ranks else None
        lap("summarize")
        # 7. the kick's parameters, learned per team with and without beliefs
        steps = {"done": 0, "total": None}

        def learn_total(n: int) -> None:
            steps["total"] = n
            report("learn", 0, n)

        def learn_step(n: int, what: str) -> None:
            steps["done"] += n
            report("learn", steps["done"], steps["total"], what)

        report("learn", 0, None)  # the bar runs while the rows load and the workers start
        learned = ws.learn(("kick",), feature_sets=list(feature_sets), models=list(learn_models),
                           clustering=False, states=False, workers=DEMO_WORKERS, progress=learn_step,
                           total=learn_total, explain=True)
        for rec in learned.records:
            if rec.get("r2_per_target"):
                result.learning.append({"team": rec["team"], "feature_set": rec["feature_set"],
                                        "model": rec["model"], "r2_p1": float(rec["r2_per_target"][0]),
                                        "n_train": rec.get("n_train"), "n_test": rec.get("n_test")})
        learned.write(out / "learn")
        lap("learn")
    result.commands = _commands(out, matches=matches, seed=seed, cycles=cycles, n_teams=n_teams, window=window,
                                k=k, min_support=min_support, teams=teams, feature_sets=feature_sets,
                                models=learn_models)
    # 8. the reports
    report("report", 0, 2)
    try:
        from .report import write_report

        write_report(learned, out / "learn", command=result.commands["learn"])
    except Exception as error:  # the learning report is extra; the demo's own report says what failed
        result.notes.append(f"the learning report could not be written: {error!r}")
    report("report", 1, 2)
    lap("report")
    from .report.demo import render_demo_report

    result.report.write_text(render_demo_report(result), encoding="utf-8")
    report("report", 2, 2)
    lap("report")
    return result


def _commands(out: Path, *, matches: int, seed: int, cycles: int, n_teams: int, window: int, k: int,
              min_support: int, teams: list[str], feature_sets: tuple[str, ...],
              models: tuple[str, ...]) -> dict[str, str]:
    """The command lines that make each part of the report from a shell (the demo runs them through Python)."""
    import shlex

    db, logs = shlex.quote(str(out / "demo.duckdb")), shlex.quote(str(out / "logs"))
    summaries = "\n".join(f"pylogmine summarize --db {db} --team {shlex.quote(t)} --length {window} --k {k}"
                           for t in teams)
    return {
        "demo": f"pylogmine demo --out {shlex.quote(str(out))} --matches {matches} --seed {seed} "
                f"--cycles {cycles} --teams {n_teams}",
        "ingest": f"pylogmine ingest {logs}/*.rcg {logs}/*.rcl --db {db}",
        "goals": f'duckdb {db} -c "select team, label, count(*) as kicks from kick_outcome group by all order by all"',
        "team_summary": f'duckdb {db} -c "select * from team_summary order by log_id, side"',
        "mine": f"pylogmine mine --db {db} --min-support {min_support} --gap 1 --max-len {window}",
        "summarize": summaries,
        "learn": f"pylogmine learn --db {db} --action kick --feature-sets {','.join(feature_sets)} "
                 f"--models {','.join(models)} --no-states --workers {DEMO_WORKERS} "
                 f"--out {shlex.quote(str(out / 'learn'))}",
    }
