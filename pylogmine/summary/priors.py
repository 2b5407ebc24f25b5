"""Next-action priors from a summary (thesis ch. 10), and how well they predict a held-out match.

The thesis' example: (Kick#100#30; Turn#90) seen 300 times and (Kick#100#30; TurnNeck#270) 100 times give
P(Turn#90 | Kick#100#30) = 0.75 and P(TurnNeck#270 | Kick#100#30) = 0.25, a prior for Part I's models when
the agent's beliefs and goals say nothing.

A summary of windows of length L is read as a model of D the way eq. 8.6 reads it: a tuple (s, c) says each
ground sequence in Leaves(s) occurs c / |Leaves(s)| times. A ground sequence covered by several tuples takes
the count of the most specific one (fewest leaves; the one that says most about it; ties: the larger count),
since Minimal (eq. 8.8) needs D's true counts and a prior must not. For a prefix h (L - 1 ground symbols):

    P(a | h) = count(h a) / sum over b of count(h b),

over the ground symbols a under the last item of the tuples whose first L - 1 items cover h. A prefix no
tuple covers gets no prior (``None``); callers fall back to their baseline.
"""

from __future__ import annotations

from collections import Counter, defaultdict
from dataclasses import dataclass
from typing import Iterable, Sequence

import duckdb
import pandas as pd

from ..errors import OptionError


@dataclass
class _Tuple:
    prefix: tuple[str, ...]
    last: str
    count: float
    n_leaves: float


class NextActionPrior:
    """P(next ground symbol | previous L - 1 ground symbols) implied by a summary of windows of length L."""

    def __init__(self, tuples: Iterable[tuple[str, float]], ancestors: dict[str, set[str]],
                 leaves: dict[str, list[str]]) -> None:
        self.ancestors = ancestors
        self.leaves = leaves
        self.tuples: list[_Tuple] = []
        for pattern, count in tuples:
            items = tuple(pattern.split(" "))
            if len(items) < 2:
                continue
            n_leaves = 1.0
            for item in items:
                n_leaves *= len(leaves.get(item, [item]))
            self.tuples.append(_Tuple(items[:-1], items[-1], float(count), n_leaves))
        lengths = {len(t.prefix) for t in self.tuples}
        if len(lengths) > 1:
            raise OptionError(f"a prior needs tuples of one length, got prefixes of {sorted(lengths)}")
        self.prefix_length = lengths.pop() if lengths else 0
        self._cache: dict[tuple[str, ...], list[tuple[str, float]] | None] = {}

    @classmethod
    def from_connection(cls, con: duckdb.DuckDBPyConnection, tuples: Iterable[tuple[str, float]]) -> "NextActionPrior":
        """Taxonomy from the connection's taxonomy_closure / internal.summary_node_leaf views."""
        ancestors: dict[str, set[str]] = defaultdict(set)
        for item, ancestor in con.execute("select item, ancestor from taxonomy_closure").fetchall():
            ancestors[item].add(ancestor)
        leaves: dict[str, list[str]] = defaultdict(list)
        for node, leaf in con.execute("select node, leaf from internal.summary_node_leaf order by node, leaf").fetchall():
            leaves[node].append(leaf)
        return cls(tuples, dict(ancestors), dict(leaves))

    def _covers(self, pattern: tuple[str, ...], prefix: tuple[str, ...]) -> bool:
        return all(p == h or p in self.ancestors.get(h, ()) for p, h in zip(pattern, prefix))

    def distribution(self, prefix: Sequence[str]) -> list[tuple[str, float]] | None:
        """[(next symbol, probability)], most probable first (ties by symbol), or None when no tuple covers."""
        prefix = tuple(prefix)
        if prefix in self._cache:
            return self._cache[prefix]
        best: dict[str, tuple[float, float]] = {}  # symbol -> (n_leaves, count)
        for t in self.tuples:
            if len(prefix) != len(t.prefix) or not self._covers(t.prefix, prefix):
                continue
            share = t.count / t.n_leaves
            for leaf in self.leaves.get(t.last, [t.last]):
                old = best.get(leaf)
                if old is None or (t.n_leaves, -share) < (old[0], -old[1]):
                    best[leaf] = (t.n_leaves, share)
        total = sum(share for _, share in best.values())
        if not best or total <= 0:
            out = None
        else:
            out = sorted(((a, share / total) for a, (_, share) in best.items() if share > 0),
                         key=lambda x: (-x[1], x[0]))
        self._cache[prefix] = out
        return out

    def probability(self, prefix: Sequence[str], symbol: str) -> float | None:
        dist = self.distribution(prefix)
        if dist is None:
            return None
        return dict(dist).get(symbol, 0.0)


def priors_for_run(con: duckdb.DuckDBPyConnection, run_id: int,
                   prefixes: Iterable[Sequence[str]] | None = None) -> pd.DataFrame:
    """The prior of a stored summary (summary_tuple) as rows (prefix, next, probability, rank).

    Prefixes default to those of the run's own dataset (the first L - 1 items of each distinct element)."""
    tuples = con.execute("select pattern, cnt from summary_tuple where run_id = ? order by tuple_id",
                         [run_id]).fetchall()
    prior = NextActionPrior.from_connection(con, tuples)
    if prefixes is None:
        seqs = con.execute("select distinct seq from internal.summary_ground_count where run_id = ?", [run_id]).fetchall()
        prefixes = sorted({tuple(s.split(" ")[:-1]) for (s,) in seqs})
    rows = []
    for prefix in prefixes:
        dist = prior.distribution(prefix) or []
        for rank, (symbol, p) in enumerate(dist, 1):
            rows.append((run_id, " ".join(prefix), symbol, p, rank))
    return pd.DataFrame(rows, columns=["run_id", "prefix", "next", "probability", "rank"])


def prior_features(prior: NextActionPrior, prefixes: Sequence[Sequence[str]],
                   symbols: Sequence[str]) -> pd.DataFrame:
    """One row per example: the prior probability of each candidate next symbol (NaN where no tuple covers),
    the columns Part I's classifiers can take next to beliefs and goals."""
    data = {}
    for symbol in symbols:
        values = []
        for prefix in prefixes:
            p = prior.probability(prefix, symbol)
            values.append(float("nan") if p is None else p)
        data[f"prior_{symbol}"] = values
    return pd.DataFrame(data)


@dataclass
class PriorEvaluation:
    """Top-1 / top-3 next-symbol accuracy on held-out windows: the summary's prior against baselines."""

    n: int
    covered: float
    prior_top1: float
    prior_top3: float
    baseline_top1: float
    baseline_top3: float
    ngram_top1: float
    ngram_top3: float

    def as_dict(self) -> dict[str, float]:
        return dict(self.__dict__)


def evaluate(prior: NextActionPrior, train: Iterable[str], test: Iterable[str]) -> PriorEvaluation:
    """Predict the last symbol of each held-out window from its first L - 1.

    - prior: the summary's distribution; where no tuple covers the prefix, the frequency baseline;
    - baseline: the most frequent last symbols of the training windows, whatever the prefix;
    - ngram: the exact (L - 1)-gram model of the training windows (what SDS_GT, all |SDS_GT| tuples,
      would give), with the same fallback: an upper reference, not a competitor of a K-tuple summary.
    """
    train = [tuple(w.split(" ")) for w in train]
    freq = Counter(w[-1] for w in train)
    baseline = [a for a, _ in sorted(freq.items(), key=lambda x: (-x[1], x[0]))]
    ngram: dict[tuple[str, ...], Counter] = defaultdict(Counter)
    for w in train:
        ngram[w[:-1]][w[-1]] += 1
    hits = Counter()
    n = covered = 0
    for window in (tuple(w.split(" ")) for w in test):
        prefix, truth = window[:-1], window[-1]
        n += 1
        dist = prior.distribution(prefix)
        if dist is not None:
            covered += 1
            ranked = [a for a, _ in dist]
            ranked += [a for a in baseline[:3] if a not in ranked[:3]]
        else:
            ranked = baseline
        hits["prior1"] += truth in ranked[:1]
        hits["prior3"] += truth in ranked[:3]
        hits["base1"] += truth in baseline[:1]
        hits["base3"] += truth in baseline[:3]
        seen = ngram.get(prefix)
        ranked = [a for a, _ in sorted(seen.items(), key=lambda x: (-x[1], x[0]))] if seen else []
        ranked += [a for a in baseline[:3] if a not in ranked[:3]]
        hits["ngram1"] += truth in ranked[:1]
        hits["ngram3"] += truth in ranked[:3]
    if n == 0:
        raise OptionError("no held-out windows")
    return PriorEvaluation(n, covered / n, hits["prior1"] / n, hits["prior3"] / n, hits["base1"] / n,
                           hits["base3"] / n, hits["ngram1"] / n, hits["ngram3"] / n)
