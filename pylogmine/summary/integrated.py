"""Integrated counting and top-K selection (thesis ch. 9-10 future work): count only what can be chosen.

The separate pipeline counts every generalised pattern of D (sql/summary/summary_pattern_count.sql: all of
them, 376,023 patterns for one match's windows of 3) and then keeps K. Here the counting is driven by the
lazy greedy itself, walking the pattern lattice from the most general patterns down:

- a pattern's marginal gain is at most its frequency: psi_1(t, x) <= Freq(t, D) for every t it covers, so
  gain(s | S) <= sum over covered t of Freq(t, D) = Freq(s, D);
- a specialisation (one position replaced by a child in the taxonomy) covers a subset of the ground
  sequences, so its frequency, hence its gain, is at most its parent's frequency.

So an uncounted pattern waits in the lazy-greedy heap with its parent's frequency as its bound, and is only
counted (its covered ground sequences intersected from the posting lists of sql/summary/summary_posting.sql)
when that bound reaches the top of the heap. Patterns below a parent whose frequency is smaller than the
K-th gain are never counted. The result is exactly the plain greedy's over all counted candidates: the heap
orders candidates by (gain, frequency, pattern), the same order as :func:`select.greedy` on
:func:`store.candidates`, and an uncounted entry sorts ahead of every pattern it bounds.
"""

from __future__ import annotations

import heapq
import itertools
import math
import sys
import time
from dataclasses import dataclass, field

import duckdb
import numpy as np

from ..errors import InputError, OptionError
from ..progress import Progress, Steps
from .select import CHOOSE, GREEDY_BOUND, Selection, exact_gain

#: The memory one search may hold, so that it ends with a message instead of growing until the kernel kills it
#: (windows of 100 items on one match grew past 15 GB): a covered element kept costs PAIR_BYTES (its row and its
#: weight), a queued pattern about ENTRY_BYTES plus a pointer an item. That estimate leaves out what each probed
#: pattern costs in Python (its tuple, its set and dict slots, two arrays' headers), which for windows of 10 was most
#: of it (4.8 GB held at an estimate under 2 GB), so the process's own peak growth is checked too, every
#: RSS_EVERY patterns probed.
MAX_BYTES = 2_000_000_000
RSS_EVERY = 1_000
#: The most most-general patterns a search may start from.
MAX_ROOTS = 1_000_000
PAIR_BYTES = 16
ENTRY_BYTES = 250
#: Progress stages of the integrated top-K, besides CHOOSE (one step a pick): the patterns counted on demand are
#: reported every COUNT_EVERY, of a total nobody knows before the K picks are made
POSTINGS = "read posting lists"
ROOTS = "count most general patterns"
ON_DEMAND = "count patterns on demand"
COUNT_EVERY = 10_000


def _peak_rss() -> int:
    """The process's peak resident memory in bytes so far (0 where the system does not say)."""
    try:
        import resource
    except ImportError:  # not a POSIX system: the estimate alone bounds the search
        return 0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak if sys.platform == "darwin" else peak * 1024  # bytes on macOS, kilobytes elsewhere


@dataclass
class CountingStats:
    """How much counting a run did: patterns whose covered set was computed, and (pattern, sequence) pairs."""

    patterns_counted: int = 0
    pairs: int = 0
    zero_probes: int = 0
    seconds: float = 0.0
    heap_pushes: int = 0
    extra: dict = field(default_factory=dict)


class _Lattice:
    """Posting lists and taxonomy structure of one run, read from the summary views."""

    #: above this many bytes the posting lists stay sorted arrays instead of one boolean row per list
    MASK_BYTES = 400_000_000

    def __init__(self, con: duckdb.DuckDBPyConnection, run_id: int, steps: Steps) -> None:
        con.execute(
            "create or replace temp table lattice_ground as select row_number() over (order by seq) - 1 as row, "
            "seq, freq, length from internal.summary_ground_count where run_id = ?",
            [run_id],
        )
        ground = con.execute("select freq, length from lattice_ground order by row").fetchnumpy()
        lengths = set(int(x) for x in ground["length"])
        if len(lengths) != 1:
            con.execute("drop table lattice_ground")
            raise OptionError(f"integrated counting needs elements of one length, run {run_id} has {sorted(lengths)}")
        self.length = lengths.pop()
        self.freq = ground["freq"].astype(np.int64)
        self.n = int(self.freq.sum())
        post = steps.run(
            POSTINGS,
            """
            select p.pos, p.node, list(g.row order by g.row) as rows
            from internal.summary_posting as p
            inner join lattice_ground as g using (seq)
            where p.run_id = ?
            group by p.pos, p.node
            """,
            [run_id],
        ).fetchall()
        con.execute("drop table lattice_ground")
        self.posting = {(int(pos), node): np.asarray(rows, dtype=np.int64) for pos, node, rows in post}
        self.masks: dict[tuple[int, str], np.ndarray] | None = None
        if len(self.posting) * len(self.freq) <= self.MASK_BYTES:
            self.masks = {}
            for key, rows in self.posting.items():
                mask = np.zeros(len(self.freq), dtype=bool)
                mask[rows] = True
                self.masks[key] = mask
        closure = con.execute("select item, ancestor from taxonomy_closure where distance = 1").fetchall()
        self.children: dict[str, list[str]] = {}
        has_parent = set()
        for item, ancestor in closure:
            self.children.setdefault(ancestor, []).append(item)
            has_parent.add(item)
        for kids in self.children.values():
            kids.sort()
        self.leaves = dict(con.execute("select node, n_leaves from internal.summary_node_leaf_count").fetchall())
        self.roots = {node for (_, node) in self.posting if node not in has_parent}

    def count(self, pattern: tuple[str, ...]) -> np.ndarray:
        """Rows of the ground sequences the pattern covers, from scratch."""
        rows = np.arange(len(self.freq))
        for pos, node in enumerate(pattern, 1):
            rows = self.restrict(rows, pos, node)
            if len(rows) == 0:
                break
        return rows

    def restrict(self, rows: np.ndarray, pos: int, node: str) -> np.ndarray:
        """The rows (of a parent pattern) whose item at ``pos`` is ``node`` or below it."""
        if self.masks is not None:
            mask = self.masks.get((pos, node))
            return rows[mask[rows]] if mask is not None else rows[:0]
        post = self.posting.get((pos, node))
        return np.intersect1d(rows, post, assume_unique=True) if post is not None else rows[:0]

    def n_leaves(self, pattern: tuple[str, ...]) -> float:
        out = 1
        for node in pattern:
            out *= self.leaves.get(node, 1)
        return float(out)

    def root_patterns(self) -> list[tuple[str, ...]]:
        """The most general patterns that cover some element, sorted: per element, the roots above its items.

        (Every combination of roots over the positions would be (number of roots)^length, far too many for long
        windows, and all but these cover nothing.)"""
        per_row: list[list[list[str]]] = [[[] for _ in range(self.length)] for _ in range(len(self.freq))]
        for (pos, node), rows in self.posting.items():
            if node in self.roots:
                for row in rows.tolist():
                    per_row[row][pos - 1].append(node)
        found: set[tuple[str, ...]] = set()
        for roots in per_row:
            if math.prod(len(r) for r in roots) > MAX_ROOTS:
                raise InputError(f"an element of D lies under more than {MAX_ROOTS:,} most general patterns: "
                                 "the taxonomy has too many roots above its items")
            found.update(itertools.product(*roots))
            if len(found) > MAX_ROOTS:
                raise InputError(f"D's elements lie under more than {MAX_ROOTS:,} most general patterns: use a "
                                 "smaller --length")
        return sorted(found)


def integrated_greedy(con: duckdb.DuckDBPyConnection, run_id: int, k: int, min_freq: int = 1,
                      progress: Progress | None = None) -> tuple[Selection, list[str], list[int], CountingStats]:
    """Top-K summary of a run by lazy greedy over the pattern lattice, counting patterns only on demand.

    An uncounted specialisation waits with its parent's *residual* as bound: the part of the parent's
    covered frequency not yet predicted, sum of max(0, Freq(t) - served(t)), which bounds the gain of every
    pattern below the parent (psi_1 <= Freq) and only shrinks as the summary grows. Counting it is one
    restriction of the parent's covered rows at the one position that changed.

    Returns the selection, the chosen patterns and their frequencies, and how much counting it did.
    `progress` (pylogmine.progress) hears of POSTINGS (one query), ROOTS (the most general patterns counted, about
    every hundredth), ON_DEMAND (every pattern counted, total None) and CHOOSE (the K picks; it ends early when
    fewer patterns cover anything)."""
    start = time.perf_counter()
    lat = _Lattice(con, run_id, Steps(con, progress, {POSTINGS: 1}))
    stats = CountingStats()
    stats.extra["load_seconds"] = time.perf_counter() - start
    cur = np.zeros(len(lat.freq))
    fl = lat.freq.astype(float)
    counted: dict[tuple[str, ...], tuple[np.ndarray, np.ndarray, int]] = {}
    seen: set[tuple[str, ...]] = set()
    tick = itertools.count()
    heap: list = []
    # entries: (-gain bound, -frequency bound, pattern text, tick, kind, pattern, round evaluated or parent)
    UNCOUNTED, COUNTED = 0, 1
    roots = lat.root_patterns()
    steps = Steps(con, progress, {ROOTS: len(roots), ON_DEMAND: None, CHOOSE: k})

    baseline = _peak_rss()

    def held() -> int:
        estimate = stats.pairs * PAIR_BYTES + stats.heap_pushes * (ENTRY_BYTES + 8 * lat.length)
        if stats.patterns_counted % RSS_EVERY:
            return estimate
        return max(estimate, _peak_rss() - baseline)

    def evaluate(pattern: tuple[str, ...], rows: np.ndarray) -> bool:
        stats.patterns_counted += 1
        if stats.patterns_counted % COUNT_EVERY == 0:
            steps.advance(ON_DEMAND, COUNT_EVERY)
        if held() > MAX_BYTES:
            raise InputError(
                f"the top-{k} search over windows of {lat.length} items stopped at its memory bound "
                f"({MAX_BYTES / 1e9:.0f} GB) after counting {stats.patterns_counted:,} patterns "
                f"({stats.pairs:,} covered elements kept, {stats.heap_pushes:,} queued): the pattern lattice of "
                "such windows is too large; use a smaller --length or --k"
            )
        if len(rows) == 0:
            stats.zero_probes += 1
            return False
        freq = int(lat.freq[rows].sum())
        if freq < min_freq:
            return False
        stats.pairs += len(rows)
        predicted = freq / lat.n_leaves(pattern)
        f = fl[rows]
        weights = np.where(predicted < f, predicted, np.maximum(0.0, 2 * f - predicted))
        counted[pattern] = (rows, weights, freq)
        return True

    def push_counted(pattern: tuple[str, ...], round_no: int) -> None:
        rows, weights, freq = counted[pattern]
        gain = exact_gain(weights, cur[rows])
        if gain > 0:
            heapq.heappush(heap, (-gain, -freq, " ".join(pattern), next(tick), COUNTED, pattern, round_no))
            stats.heap_pushes += 1

    def push_children(pattern: tuple[str, ...]) -> None:
        rows, _, freq = counted[pattern]
        residual = exact_gain(fl[rows], cur[rows]) * (1 + 1e-12)
        if residual <= 0:
            return
        # one entry for all its children: they share this bound, so they would leave the heap one after another;
        # counting them together keeps the heap at one entry per counted pattern (a child per entry queued 7
        # million for windows of 3 over 1-degree leaves). Counting a pattern earlier never changes the choice:
        # only counted, up-to-date gains are chosen.
        heapq.heappush(heap, (-residual, -freq, "", next(tick), UNCOUNTED, pattern, None))
        stats.heap_pushes += 1

    def expand(parent: tuple[str, ...]) -> None:
        """Count the children of a counted pattern not seen yet, and queue those that cover something."""
        rows = counted[parent][0]
        for pos, node in enumerate(parent):
            for child in lat.children.get(node, ()):
                spec = parent[:pos] + (child,) + parent[pos + 1:]
                if spec not in seen:
                    seen.add(spec)
                    if evaluate(spec, lat.restrict(rows, pos + 1, child)):
                        push_counted(spec, len(chosen))
                        push_children(spec)

    every = max(1, len(roots) // 100)
    for i, pattern in enumerate(roots, 1):
        seen.add(pattern)
        if evaluate(pattern, lat.count(pattern)):
            push_counted(pattern, 0)
            push_children(pattern)
        if i % every == 0:
            steps.advance(ROOTS, every)
    steps.finish(ROOTS)

    chosen: list[tuple[str, ...]] = []
    gains: list[float] = []
    while heap and len(chosen) < k:
        entry = heapq.heappop(heap)
        kind, pattern, info = entry[4], entry[5], entry[6]
        if kind == UNCOUNTED:
            expand(pattern)
            continue
        if info != len(chosen):
            push_counted(pattern, len(chosen))
            continue
        rows, weights, _ = counted[pattern]
        np.maximum.at(cur, rows, weights)
        chosen.append(pattern)
        gains.append(-entry[0])
        steps.advance(CHOOSE)
    steps.finish(ON_DEMAND, stats.patterns_counted)
    steps.finish(CHOOSE)
    stats.seconds = time.perf_counter() - start
    patterns = [" ".join(p) for p in chosen]
    freqs = [counted[p][2] for p in chosen]
    sel = Selection("integrated-greedy", list(range(len(chosen))), gains, float(sum(gains)), lat.n,
                    GREEDY_BOUND, seconds=stats.seconds)
    return sel, patterns, freqs, stats
