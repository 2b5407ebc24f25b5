"""Synthetic RoboCup 2D league with planted truth, written in the real rcg (ULG5/ULG6) and rcl formats.

`generate_match(out_dir, seed)` and `generate_league(out_dir, n_matches, seed)` write matches that the same strict
ingest reads as real rcssserver 19 logs, plus `STEM.truth.json` beside each: every kick's cycle, kicker and intent
(pass, dribble, shot, clear), the planted policy functions with their parameters, and the planted macros. Tests and
the demo use this to check that fast-forward labels, kick learning and sequence mining recover what was planted.
"""

from .league import TEAM_POOL, MatchFiles, generate_league, generate_match
from .policies import INTENT_LABELS, POLICIES

__all__ = ["INTENT_LABELS", "POLICIES", "TEAM_POOL", "MatchFiles", "generate_league", "generate_match"]
