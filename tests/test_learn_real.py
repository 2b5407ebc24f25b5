"""The learning flow on a real full match (conftest's full_match_db): the learning checks, single-match version.

Per team, with the random forest (the best of the three fast models on these logs): on the agent's own S_t and B_t
the beliefs do not lower kick R^2 beyond noise; on the omniscient views (`oracle`, the inputs this check was first
made on) the perfect fast-forward label lifts it clearly above S+B. benchmarks/learn.py runs the
same check on all the full and league matches with all three fast models.
"""

from __future__ import annotations

import duckdb
import pytest

from pylogmine.domain import load_domain
from pylogmine.learn import evaluate_groups, load_config
from pylogmine.learn.data import groups, load_dataset

MODEL = "RandomForestRegressor"


@pytest.fixture(scope="module")
def kick_groups(full_match_db):
    config = load_config(load_domain())
    with duckdb.connect(str(full_match_db), read_only=True) as con:
        frame = load_dataset(con, config.action("kick"), config, oracle=True)
    return config, groups(frame)


def test_kick_dataset_is_one_outfield_dataset_per_team(kick_groups):
    config, found = kick_groups
    assert [g.team for g in found] == ["HELIOS_base", "HeliosB"]
    for group in found:
        assert len(group.frame) > 500 and not group.frame["is_goalie"].any()
        assert group.frame["ff_label"].notna().all()
        assert {"dribble", "pass", "lost"} <= set(group.frame["ff_label"])


def test_fast_forward_labels_lift_kick_and_beliefs_do_not_hurt(kick_groups):
    config, found = kick_groups
    spec = config.action("kick")
    sets = ["S", "S+B", "S+B+oracle", "S+B+FF-Perfect+oracle"]
    # both teams' fits in one worker pool (records in team order, each fit seeded: the numbers of one team alone)
    result = evaluate_groups(found, spec, config, sets, [MODEL])
    assert [r["team"] for r in result.records] == [g.team for g in found for _fs in sets], result.records
    for group in found:
        r2 = {r["feature_set"]: r["r2"] for r in result.records if r["status"] == "ok" and r["team"] == group.team}
        assert len(r2) == 4, result.records
        assert 0.05 < r2["S"] < 0.6, (group.team, r2)
        assert r2["S+B"] >= r2["S"] - 0.03, (group.team, r2)
        assert r2["S+B+FF-Perfect+oracle"] >= r2["S+B+oracle"] + 0.04, (group.team, r2)
