"""Random instances: the SQL measures equal the definitions (reference.py), and the selection algorithms keep
their guarantees against the exact MILP optimum."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pylogmine.summary import reference as ref
from pylogmine.summary import select, store

SETTINGS = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def taxonomies(draw):
    """A two-level DAG over 2-5 ground symbols: inner nodes with one or more children, some children shared."""
    leaves = [f"g{i}" for i in range(draw(st.integers(2, 5)))]
    edges = []
    level1 = []
    for j in range(draw(st.integers(1, 3))):
        kids = draw(st.lists(st.sampled_from(leaves), min_size=1, max_size=len(leaves), unique=True))
        level1.append(f"m{j}")
        edges += [(kid, f"m{j}") for kid in kids]
    if draw(st.booleans()):
        kids = draw(st.lists(st.sampled_from(level1), min_size=1, max_size=len(level1), unique=True))
        edges += [(kid, "top") for kid in kids]
    nodes = sorted({n for e in edges for n in e} | set(leaves))
    return leaves, nodes, edges


@st.composite
def instances(draw):
    leaves, nodes, edges = draw(taxonomies())
    lengths = draw(st.lists(st.integers(1, 3), min_size=1, max_size=2, unique=True))
    data = draw(st.lists(
        st.sampled_from(lengths).flatmap(lambda n: st.tuples(*[st.sampled_from(leaves)] * n)),
        min_size=1, max_size=25,
    ))
    summary = draw(st.lists(
        st.tuples(
            st.sampled_from(lengths).flatmap(lambda n: st.tuples(*[st.sampled_from(nodes)] * n)),
            st.one_of(st.integers(0, 30), st.sampled_from([0.5, 2.25, 7.75])),
        ),
        min_size=0, max_size=4,
    ))
    return leaves, edges, data, summary


_CON = []


def sql_run(edges, data, summary):
    """One database for all examples (creating the views is the slow part): a new taxonomy, a new run."""
    items = {i for s in data for i in s} | {i for p, _ in summary for i in p}
    if not _CON:
        _CON.append(store.file_connection(edges, items))
    con = _CON[0]
    store.set_taxonomy(con, edges, items)
    run = store.new_run(con, [" ".join(s) for s in data])
    store.put_summary(con, run, [(" ".join(p), c) for p, c in summary])
    return con, run


@SETTINGS
@given(instances())
def test_sql_measures_equal_the_definitions(instance):
    _, edges, data, summary = instance
    con, run = sql_run(edges, data, summary)
    tax = ref.Taxonomy.from_edges(edges)
    d = ref.dataset(data)
    expected = ref.measures(summary, d, tax)
    got = store.measures(con, run)
    assert got["k"] == expected["k"] and got["n"] == expected["n"]
    assert got["coverage"] == expected["coverage"]
    for key in ("compactness", "relative_coverage", "accuracy"):
        assert got[key] == pytest.approx(float(expected[key]), abs=1e-9), key
    # the sets of eq. 8.5-8.8, not just the sums
    leaves = con.execute("select tuple_id, seq from internal.summary_leaves where run_id = ?", [run]).fetchall()
    for tuple_id, (pattern, _) in enumerate(summary, 1):
        mine = {tuple(s.split(" ")) for t, s in leaves if t == tuple_id}
        assert mine == ref.leaves(pattern, tax)
    ground = {(tuple(s.split(" ")), c) for s, c in con.execute(
        "select seq, cnt from internal.summary_ground where run_id = ?", [run]).fetchall()}
    assert sorted((s, round(c, 9)) for s, c in ground) == \
        sorted((s, round(float(c), 9)) for s, c in ref.ground(summary, tax))
    minimal = {tuple(s.split(" ")): c for s, c in con.execute(
        "select seq, cnt from internal.summary_minimal where run_id = ?", [run]).fetchall()}
    assert {s: round(float(c), 9) for s, c in ref.minimal(summary, d, tax).items()} == \
        {s: round(c, 9) for s, c in minimal.items()}
    full_route = con.execute("select coalesce(sum(psi_1), 0) from internal.summary_minimal where run_id = ?", [run]).fetchall()
    assert full_route[0][0] == pytest.approx(float(expected["accuracy"]), abs=1e-9)


@SETTINGS
@given(instances())
def test_pattern_counts_and_weights_equal_the_definitions(instance):
    """Freq(s, D) of every generalisation, and the selection objective = the SQL accuracy of what it chose."""
    _, edges, data, _ = instance
    con, run = sql_run(edges, data, [])
    tax = ref.Taxonomy.from_edges(edges)
    d = ref.dataset(data)
    counted = {tuple(p.split(" ")): (f, nl) for p, f, nl in con.execute(
        "select pattern, freq, n_leaves from internal.summary_pattern_count where run_id = ?", [run]).fetchall()}
    every = {tuple(p) for s in d for p in itertools.product(*(sorted(tax.ancestors(i)) for i in s))}
    assert set(counted) == every
    for pattern, (freq, n_leaves) in counted.items():
        assert freq == ref.frequency(pattern, d, tax)
        assert n_leaves == len(ref.leaves(pattern, tax))
    cands = store.candidates(con, run)
    view = {(p, q): w for p, q, w in con.execute(
        "select pattern, seq, weight from internal.summary_candidate_weight where run_id = ? and weight > 0", [run]).fetchall()}
    matrix = cands.weights.tocoo()
    assert view == {(cands.patterns[c], cands.ground[r]): w for r, c, w in zip(matrix.row, matrix.col, matrix.data)}
    sel = select.greedy(cands, 3)
    store.put_summary(con, run, [(cands.patterns[j], int(cands.freq[j])) for j in sel.chosen])
    assert store.measures(con, run)["accuracy"] == pytest.approx(sel.accuracy, abs=1e-9)
    expected = ref.accuracy([(tuple(cands.patterns[j].split(" ")), int(cands.freq[j])) for j in sel.chosen], d, tax)
    assert sel.accuracy == pytest.approx(float(expected), abs=1e-9)


def random_candidates(rng: np.random.Generator, n_ground: int, n_cand: int, density: float) -> select.Candidates:
    """A random facility-location instance with the structure of summaries: weights <= the ground frequency."""
    freq = rng.integers(1, 50, n_ground)
    mask = rng.random((n_ground, n_cand)) < density
    weights = np.where(mask, rng.random((n_ground, n_cand)) * freq[:, None], 0.0)
    return select.Candidates(
        patterns=[f"p{j}" for j in range(n_cand)], freq=weights.sum(axis=0), n_leaves=np.ones(n_cand),
        weights=weights, ground=[f"t{i}" for i in range(n_ground)], ground_freq=freq, n=int(freq.sum()),
        costs=rng.integers(1, 4, n_cand).astype(float),
    )


def plain_greedy(cands: select.Candidates, k: int) -> list[int]:
    chosen: list[int] = []
    for _ in range(k):
        base = cands.value(chosen)
        gains = [(cands.value(chosen + [j]) - base, -j) for j in range(cands.size) if j not in chosen]
        best = max(gains)
        if best[0] <= 1e-12:
            break
        chosen.append(-best[1])
    return chosen


RATIOS: list[float] = []


@pytest.mark.parametrize("seed", range(25))
def test_greedy_keeps_its_guarantee_against_the_milp(seed):
    rng = np.random.default_rng(seed)
    cands = random_candidates(rng, int(rng.integers(5, 40)), int(rng.integers(5, 30)), float(rng.uniform(0.1, 0.6)))
    k = int(rng.integers(1, 6))
    greedy = select.greedy(cands, k)
    assert greedy.chosen == plain_greedy(cands, k)  # lazy evaluation changes nothing
    opt = select.exact(cands, k=k)
    assert opt.optimum_is_exact and len(opt.chosen) <= k
    assert greedy.value <= opt.value + 1e-6
    assert greedy.value >= (1 - 1 / math.e) * opt.value - 1e-9
    RATIOS.append(greedy.value / opt.value if opt.value else 1.0)
    # knapsack with costs 1-3, both variants, against the knapsack optimum
    budget = float(rng.integers(2, 7))
    kopt = select.exact(cands, budget=budget)
    assert cands.costs[kopt.chosen].sum() <= budget + 1e-9
    for enumeration in (0, 3):
        ks = select.knapsack(cands, budget, enumeration=enumeration)
        assert cands.costs[ks.chosen].sum() <= budget + 1e-9
        assert ks.value <= kopt.value + 1e-6
        assert ks.value >= ks.guarantee * kopt.value - 1e-9


def test_typical_greedy_ratio_is_reported():
    """Runs after the parametrised cases: the ratio greedy / optimum they measured (printed with -s)."""
    if not RATIOS:  # run alone: measure a few instances here
        for seed in range(5):
            test_greedy_keeps_its_guarantee_against_the_milp(seed)
    print(f"greedy / MILP optimum over {len(RATIOS)} random instances: min {min(RATIOS):.4f}, "
          f"mean {np.mean(RATIOS):.4f}")
    assert min(RATIOS) >= 1 - 1 / math.e


@pytest.mark.parametrize("seed", range(15))
def test_cover_meets_its_target_and_its_bound(seed):
    rng = np.random.default_rng(100 + seed)
    cands = random_candidates(rng, int(rng.integers(5, 30)), int(rng.integers(5, 20)), float(rng.uniform(0.2, 0.7)))
    best = cands.value(range(cands.size)) / cands.n
    target = float(rng.uniform(0.2, 1.0)) * best
    greedy = select.cover(cands, target)
    assert greedy.extra["reached"] and greedy.accuracy >= target - 1e-9
    opt = select.exact_cover(cands, target)
    assert opt.accuracy >= target - 1e-9
    assert len(opt.chosen) <= len(greedy.chosen) <= math.ceil(greedy.guarantee * len(opt.chosen) + 1e-9)
    # and nothing smaller than the MILP's answer reaches the target
    if len(opt.chosen) > 1:
        assert all(cands.value(c) / cands.n < target - 1e-9
                   for c in itertools.combinations(range(cands.size), len(opt.chosen) - 1))


def test_cover_reports_an_unreachable_target():
    rng = np.random.default_rng(7)
    cands = random_candidates(rng, 10, 5, 0.3)
    best = cands.value(range(cands.size)) / cands.n
    assert not select.cover(cands, min(1.0, best + 0.01)).extra["reached"]
