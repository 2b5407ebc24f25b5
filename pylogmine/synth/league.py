"""Synthetic matches and leagues on disk: rcg + rcl named like real logs, with truth.json beside each match."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from datetime import datetime, timedelta
from pathlib import Path
from typing import Any, Callable, Sequence

from ..errors import OptionError
from . import engine
from .engine import Match, MatchSpec
from .params import ServerParams
from .policies import INTENT_LABELS, POLICIES, TeamPolicy
from .writer import write_lines

#: The league's teams: (name, planted policy style). Names contain `_`, as real team names often do.
TEAM_POOL: tuple[tuple[str, str], ...] = (
    ("Power_A", "power"),
    ("Dribble_B", "dribble"),
    ("Wing_C", "wing"),
    ("Direct_D", "direct"),
)

TRUTH_FORMAT = "pylogmine.synth.truth/1"


@dataclass(frozen=True)
class MatchFiles:
    """Where one generated match went, and its final score."""

    stem: str
    rcg: Path
    rcl: Path
    truth: Path
    team_l: str
    team_r: str
    score_l: int
    score_r: int
    kicks: int


def _start_time(seed: int, index: int) -> str:
    base = datetime(2026, 6, 1, 12, 0, 0) + timedelta(minutes=(seed * 37) % 10000, seconds=(seed * 13) % 60)
    return (base + timedelta(minutes=15 * index)).strftime("%Y%m%d%H%M%S")


def _policy(style: str, params: dict[str, float] | None = None) -> TeamPolicy:
    try:
        return POLICIES[style](params)
    except KeyError:
        raise OptionError(f"unknown policy style {style!r}; known: {', '.join(POLICIES)}") from None


def generate_match(out_dir: str | Path, seed: int, team_l: str = "Power_A", team_r: str = "Dribble_B",
                   style_l: str | None = None, style_r: str | None = None, cycles: int = 6000, version: int = 6,
                   gz: bool = False, start_time: str | None = None,
                   params_l: dict[str, float] | None = None,
                   params_r: dict[str, float] | None = None) -> MatchFiles:
    """Simulate one match and write `STEM.rcg`, `STEM.rcl` (optionally .gz) and `STEM.truth.json` into out_dir.

    Styles default to the pool's style for a pool team name. The same arguments always give the same bytes.
    """
    if version not in (5, 6):
        raise OptionError("version must be 5 or 6 (ULG5 / ULG6)")
    if cycles < 2 or cycles % 2:
        raise OptionError("cycles must be an even number >= 2 (two halves)")
    pool = dict(TEAM_POOL)
    style_l = style_l or pool.get(team_l)
    style_r = style_r or pool.get(team_r)
    if style_l is None or style_r is None:
        raise OptionError("give style_l/style_r for teams outside the pool")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    spec = MatchSpec(team_l, team_r, _policy(style_l, params_l), _policy(style_r, params_r), seed=seed,
                     cycles=cycles, version=version, start_time=start_time or _start_time(seed, 0))
    sp = ServerParams.load()
    result = Match(spec, sp).run()
    stem = f"{spec.start_time}-{team_l}_{result.score_l}-vs-{team_r}_{result.score_r}"
    rcg = write_lines(out / f"{stem}.rcg", [f"ULG{version}", *sp.header_lines(version), *result.rcg_lines], gz)
    rcl = write_lines(out / f"{stem}.rcl", result.rcl_lines, gz)
    truth = out / f"{stem}.truth.json"
    doc: dict[str, Any] = {
        "format": TRUTH_FORMAT,
        "stem": stem,
        "rcg": rcg.name,
        "rcl": rcl.name,
        "seed": seed,
        "cycles": cycles,
        "rcg_version": version,
        "score": {"l": result.score_l, "r": result.score_r},
        "teams": {
            side: {"name": name, "side": side, "policy": pol.describe(), "macros": pol.macros(),
                   "defence": {"reaction_cycles": pol.reaction, "catch_speed": engine.OPP_CATCH_SPEED,
                               "press_distance": engine.PRESS_DISTANCE, "goalie_delay": engine.GOALIE_DELAY},
                   "off_ball": {"zone": pol.zone, "drift_start": pol.drift_start, "drift_stop": engine.DRIFT_STOP,
                                "neck_slack": pol.neck_slack}}
            for side, name, pol in (("l", team_l, spec.policy_l), ("r", team_r, spec.policy_r))
        },
        "intent_labels": {k: list(v) for k, v in INTENT_LABELS.items()},
        "kick_alignment": "a kick logged in the rcl at cycle C executes in the step C -> C+1: show C+1 carries "
                          "the KICK bit, the kicker's raised kick counter and the new ball velocity",
        "kicks": [asdict(k) for k in result.kicks],
        "macro_runs": result.macros,
        "events": result.events,
    }
    truth.write_text(json.dumps(doc, indent=1, sort_keys=False) + "\n", encoding="utf-8")
    return MatchFiles(stem, rcg, rcl, truth, team_l, team_r, result.score_l, result.score_r, len(result.kicks))


def league_fixtures(n_matches: int, n_teams: int) -> list[tuple[int, int]]:
    """Pairings (left, right) as indexes into TEAM_POOL: a round robin, sides alternating, so every team plays
    on both sides (the right team's own frame is the field rotated by 180 degrees)."""
    if not 2 <= n_teams <= len(TEAM_POOL):
        raise OptionError(f"a league has 2 to {len(TEAM_POOL)} teams")
    pairs = [(a, b) for a in range(n_teams) for b in range(a + 1, n_teams)]
    out: list[tuple[int, int]] = []
    i = 0
    while len(out) < n_matches:
        a, b = pairs[i % len(pairs)]
        out.append((a, b) if (i // len(pairs)) % 2 == 0 else (b, a))
        i += 1
    if n_teams == 2 and n_matches >= 2:
        out = [(0, 1) if j % 2 == 0 else (1, 0) for j in range(n_matches)]
    return out


def generate_league(out_dir: str | Path, n_matches: int = 2, seed: int = 0, n_teams: int = 2, cycles: int = 6000,
                    gz: bool = False, versions: Sequence[int] = (6, 5),
                    on_match: Callable[[int, MatchFiles], None] | None = None) -> list[MatchFiles]:
    """A small league: n_matches between the first n_teams of TEAM_POOL, alternating ULG versions and sides.

    `on_match(i, files)` is called after each match (progress bars)."""
    files = []
    for i, (a, b) in enumerate(league_fixtures(n_matches, n_teams)):
        (ta, sa), (tb, sb) = TEAM_POOL[a], TEAM_POOL[b]
        files.append(generate_match(out_dir, seed * 1000 + i, ta, tb, sa, sb, cycles=cycles,
                                    version=versions[i % len(versions)], gz=gz, start_time=_start_time(seed, i)))
        if on_match is not None:
            on_match(i, files[-1])
    return files
