"""Choosing a summary: top-K (ch. 9), knapsack, exact optimum by MILP, and Minimal Accuracy Summary (ch. 10).

Accuracy (eq. 8.9) of a summary whose tuples carry their own frequency, ``(s, Freq(s, D))``, is a weighted
facility-location function: ground sequence ``t`` of D is "served" by the tuple that predicts it best,

    psi(S) * |D| = sum_t max_{s in S} w(t, s),     w(t, s) = psi_1(t, Freq(s, D) / |Leaves(s)|) * |D| >= 0,

so it is monotone and submodular, and every algorithm here works on the sparse matrix ``W`` (rows: distinct
ground sequences of D, columns: candidate patterns) that sql/summary/summary_candidate_weight.sql computes.

Guarantees (all of them are also *measured*: ``exact`` gives the optimum or HiGHS' dual bound, and every
greedy result can report its gap to it):
- ``greedy``: lazy greedy (Minoux' accelerated greedy) for |S| <= K, ratio >= 1 - 1/e (Nemhauser-Wolsey-Fisher
  1978). Lazy evaluation returns exactly the plain greedy's set (ties broken by candidate order).
- ``knapsack``: sum of costs <= budget. With ``enumeration=3`` this is Sviridenko's (2004) algorithm
  (every feasible seed of up to 3 elements, completed by cost-benefit greedy), ratio >= 1 - 1/e, in
  O(n^5) evaluations; usable for a few dozen candidates. The default for larger inputs is the faster
  "modified greedy" of Khuller, Moss and Naor (1999): the better of cost-benefit greedy and the best
  feasible single element, ratio >= (1 - 1/e) / 2; ``enumeration=1`` also tries every single element as a
  seed (never worse than the modified greedy, same proven bound).
- ``cover``: the smallest S with psi(S) >= target, greedy on the truncated function min(f, target)
  (Wolsey 1982): |S_greedy| <= (1 + ln(target / (target - f(S_{T-1})))) * OPT, the factor reported per run.

Libraries considered: apricot-select (last release 2021-02; its facility location is over a square
sample-by-sample similarity, ours is rectangular: candidate patterns serve distinct ground sequences, and it
has no cover solver) and submodlib-py (0.0.3, pre-1.0; a rectangular facility location only with a dense
|D| x |candidates| kernel: 12,445 x 100,000 doubles is 10 GB for one real match). Neither has knapsack with
a proven bound plus cover plus an exact counterpart, and the whole lazy greedy is ~40 lines of numpy on a
CSC matrix, so none is used.
"""

from __future__ import annotations

import heapq
import itertools
import math
import time
from dataclasses import dataclass, field
from typing import Callable, Iterable, Iterator, Sequence

import numpy as np
import pandas as pd
import scipy.sparse as sp
from scipy.optimize import Bounds, LinearConstraint, milp

from ..errors import RunError
from ..progress import Progress, Steps, clocked

#: The progress stages of choosing a summary: one step a tuple chosen (a knapsack: a summary tried), and the MILP's
#: seconds of its time limit
CHOOSE = "choose tuples"
EXACT = "MILP (s of its time limit)"

GREEDY_BOUND = 1.0 - 1.0 / math.e
MODIFIED_GREEDY_BOUND = (1.0 - 1.0 / math.e) / 2.0


@dataclass
class Candidates:
    """Candidate tuples (pattern, Freq) and the correct predictions each makes per ground sequence of D.

    ``weights`` is CSC with one column per candidate; rows are distinct ground sequences of D, ordered as
    ``ground``. Values are in units of elements of D (psi_1 x |D|), so accuracy = value / n.
    """

    patterns: list[str]
    freq: np.ndarray
    n_leaves: np.ndarray
    weights: sp.csc_matrix
    ground: list[str]
    ground_freq: np.ndarray
    n: int
    costs: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.weights = sp.csc_matrix(self.weights)
        self.weights.sort_indices()
        if self.costs is None:
            self.costs = np.ones(len(self.patterns))

    @property
    def size(self) -> int:
        return len(self.patterns)

    def value(self, chosen: Sequence[int]) -> float:
        """Correct predictions (psi x |D|) of the summary made of these candidates."""
        if len(chosen) == 0:
            return 0.0
        return float(np.asarray(self.weights[:, list(chosen)].max(axis=1).todense()).sum())

    def subset(self, keep: Sequence[int]) -> "Candidates":
        keep = list(keep)
        return Candidates(
            [self.patterns[i] for i in keep], self.freq[keep], self.n_leaves[keep],
            self.weights[:, keep], self.ground, self.ground_freq, self.n, self.costs[keep],
        )


@dataclass
class Selection:
    """A chosen summary and what is known about its quality."""

    method: str
    chosen: list[int]
    gains: list[float]
    value: float
    n: int
    guarantee: float | None = None
    optimum: float | None = None
    optimum_is_exact: bool = False
    seconds: float = 0.0
    extra: dict = field(default_factory=dict)

    @property
    def accuracy(self) -> float:
        return self.value / self.n

    @property
    def ratio(self) -> float | None:
        """Achieved / optimum (or / HiGHS' upper bound when the MILP was stopped early)."""
        if self.optimum is None or self.optimum <= 0:
            return None
        return self.value / self.optimum

    def frame(self, cands: Candidates) -> pd.DataFrame:
        """The summary as a DataFrame: one row per tuple, in the order chosen."""
        return pd.DataFrame(
            {
                "rank": np.arange(1, len(self.chosen) + 1),
                "pattern": [cands.patterns[i] for i in self.chosen],
                "freq": cands.freq[self.chosen].astype(np.int64),
                "gain": np.asarray(self.gains, dtype=float) / self.n,
                "cost": cands.costs[self.chosen],
            }
        )


def exact_gain(weights: np.ndarray, current: np.ndarray) -> float:
    """sum(max(0, w - current)), correctly rounded (math.fsum): the same value whatever the order of the
    rows, so two algorithms that see one candidate's column in different orders make the same choices."""
    diff = weights - current
    return math.fsum(diff[diff > 0].tolist())


class _Served:
    """How well each ground sequence is served by the current set; marginal gains of columns."""

    def __init__(self, cands: Candidates) -> None:
        w = cands.weights
        self.indptr, self.indices, self.data = w.indptr, w.indices, w.data
        self.cur = np.zeros(w.shape[0])

    def gain(self, j: int) -> float:
        lo, hi = self.indptr[j], self.indptr[j + 1]
        return exact_gain(self.data[lo:hi], self.cur[self.indices[lo:hi]])

    def all_gains(self) -> np.ndarray:
        """Every column's gain at once; only a bound for the heap (inflated past any rounding), since the
        gain that decides a choice is always recomputed exactly by :meth:`gain`."""
        diff = np.maximum(self.data - self.cur[self.indices], 0.0)
        sums = np.concatenate([[0.0], np.cumsum(diff)])
        raw = sums[self.indptr[1:]] - sums[self.indptr[:-1]]
        return np.where(raw > 0, raw * (1 + 1e-9) + 1e-9 * (1 + sums[-1]), 0.0)

    def add(self, j: int) -> None:
        lo, hi = self.indptr[j], self.indptr[j + 1]
        rows = self.indices[lo:hi]
        np.maximum.at(self.cur, rows, self.data[lo:hi])


def _lazy_greedy(
    cands: Candidates,
    max_items: int | None = None,
    budget: float | None = None,
    ratio: bool = False,
    target: float | None = None,
    seed: Sequence[int] = (),
    on_pick: Callable[[], None] | None = None,
) -> tuple[list[int], list[float], float]:
    """Accelerated greedy: a candidate's last gain bounds its next one (submodularity), so most are never
    re-evaluated. ``ratio`` ranks by gain / cost (knapsack); ``target`` truncates the function (cover);
    ``on_pick`` is called after each candidate chosen (a progress step)."""
    served = _Served(cands)
    costs = cands.costs
    chosen: list[int] = []
    gains: list[float] = []
    spent = 0.0
    value = 0.0
    for j in seed:
        g = served.gain(j)
        served.add(j)
        chosen.append(j)
        gains.append(g)
        spent += costs[j]
        value += g
    initial = served.all_gains()
    taken = set(chosen)

    def key(g: float, j: int) -> float:
        if target is not None:
            g = min(g, target - value)
        return g / costs[j] if ratio else g

    heap = [(-key(initial[j], j), j) for j in range(cands.size) if j not in taken and initial[j] > 0]
    heapq.heapify(heap)
    while heap:
        if max_items is not None and len(chosen) >= max_items:
            break
        if target is not None and value >= target:
            break
        _, j = heapq.heappop(heap)
        if budget is not None and spent + costs[j] > budget + 1e-12:
            continue  # the remaining budget only shrinks: never feasible again
        g = served.gain(j)
        if g <= 0:
            continue
        entry = (-key(g, j), j)
        if heap and entry > heap[0]:
            heapq.heappush(heap, entry)
            continue
        served.add(j)
        chosen.append(j)
        gains.append(g)
        spent += costs[j]
        value += g
        if on_pick is not None:
            on_pick()
    return chosen, gains, value


def greedy(cands: Candidates, k: int, progress: Progress | None = None) -> Selection:
    """Top-K summary by lazy greedy; accuracy >= (1 - 1/e) x optimum. `progress` hears of CHOOSE: the K picks."""
    start = time.perf_counter()
    steps = Steps(None, progress, {CHOOSE: k})
    chosen, gains, value = _lazy_greedy(cands, max_items=k, on_pick=lambda: steps.advance(CHOOSE))
    steps.finish(CHOOSE)
    return Selection("greedy", chosen, gains, value, cands.n, GREEDY_BOUND,
                     seconds=time.perf_counter() - start)


def knapsack(cands: Candidates, budget: float, enumeration: int | str = "auto",
             progress: Progress | None = None) -> Selection:
    """Maximise accuracy with sum of costs <= budget (see the module docstring for the bounds).

    `progress` hears of CHOOSE: one step per summary tried (the cost-benefit greedy, the best single tuple) and per
    seed of the enumeration looked at."""
    start = time.perf_counter()
    costs = cands.costs
    if enumeration == "auto":
        enumeration = 3 if cands.size <= 24 else 0
    enumeration = int(enumeration)
    feasible = [j for j in range(cands.size) if costs[j] <= budget + 1e-12]
    best: tuple[float, list[int], list[float]] = (0.0, [], [])
    n = len(feasible)
    seeds = n + math.comb(n, 2) + math.comb(n, 3) if enumeration >= 3 else n if enumeration >= 1 else 0
    steps = Steps(None, progress, {CHOOSE: 2 + seeds})

    def consider(chosen: list[int], gains: list[float], value: float) -> None:
        nonlocal best
        if value > best[0] + 1e-12:
            best = (value, chosen, gains)

    def looked_at(seeds: Iterable[tuple[int, ...]]) -> Iterator[tuple[int, ...]]:
        for seed in seeds:
            yield seed
            steps.advance(CHOOSE)

    chosen, gains, value = _lazy_greedy(cands, budget=budget, ratio=True)
    consider(chosen, gains, value)
    steps.advance(CHOOSE)
    if feasible:
        served = _Served(cands)
        bounds = served.all_gains()
        top = max(bounds[feasible])
        near = [i for i in feasible if bounds[i] >= top * (1 - 1e-6)]  # the exact best is among these
        j = max(near, key=lambda i: (served.gain(i), -i))
        consider([j], [served.gain(j)], served.gain(j))
    steps.advance(CHOOSE)
    if enumeration >= 3:
        for size in (1, 2):
            for seed in looked_at(itertools.combinations(feasible, size)):
                if costs[list(seed)].sum() <= budget + 1e-12:
                    consider(list(seed), [], cands.value(seed))
        for seed in looked_at(itertools.combinations(feasible, 3)):
            if costs[list(seed)].sum() <= budget + 1e-12:
                consider(*_lazy_greedy(cands, budget=budget, ratio=True, seed=seed))
        guarantee = GREEDY_BOUND
    else:
        if enumeration >= 1:
            for (j,) in looked_at((j,) for j in feasible):
                consider(*_lazy_greedy(cands, budget=budget, ratio=True, seed=(j,)))
        guarantee = MODIFIED_GREEDY_BOUND
    steps.finish(CHOOSE)
    value, chosen, gains = best
    if len(gains) != len(chosen):  # a directly evaluated seed: recompute the gains in order
        gains = _gains_in_order(cands, chosen)
    return Selection(f"knapsack(enumeration={enumeration})", chosen, gains, value, cands.n, guarantee,
                     seconds=time.perf_counter() - start)


def _gains_in_order(cands: Candidates, chosen: Sequence[int]) -> list[float]:
    served = _Served(cands)
    gains = []
    for j in chosen:
        gains.append(served.gain(j))
        served.add(j)
    return gains


def cover(cands: Candidates, min_accuracy: float, progress: Progress | None = None) -> Selection:
    """Minimal Accuracy Summary by greedy submodular cover; Wolsey's factor is in ``guarantee``.

    `progress` hears of CHOOSE: the picks, of a total not known until the target is reached."""
    start = time.perf_counter()
    target = min_accuracy * cands.n
    steps = Steps(None, progress, {CHOOSE: None})
    chosen, gains, value = _lazy_greedy(cands, target=target - 1e-9 * cands.n, on_pick=lambda: steps.advance(CHOOSE))
    steps.finish(CHOOSE)
    reached = value >= target - 1e-9 * cands.n
    factor = None
    if reached and chosen:
        before_last = value - gains[-1]
        factor = 1.0 + math.log(target / max(target - before_last, 1e-300))
    sel = Selection("cover", chosen, gains, value, cands.n, factor, seconds=time.perf_counter() - start)
    sel.extra["reached"] = reached
    sel.extra["target"] = min_accuracy
    return sel


def _facility_model(cands: Candidates) -> tuple[int, int, sp.csr_matrix, sp.csr_matrix, np.ndarray]:
    """Variables [x_s (candidates, binary) | y_ts (one per nonzero weight)]; rows: sum_s y_ts <= 1 per
    ground sequence, and y_ts <= x_s per pair (the strong facility-location formulation)."""
    w = cands.weights.tocoo()
    keep = w.data > 0
    rows, cols, vals = w.row[keep], w.col[keep], w.data[keep]
    n_x, n_y = cands.size, len(vals)
    y_idx = np.arange(n_y)
    assign = sp.csr_matrix((np.ones(n_y), (rows, n_x + y_idx)), shape=(w.shape[0], n_x + n_y))
    link = sp.csr_matrix(
        (np.concatenate([np.ones(n_y), -np.ones(n_y)]),
         (np.concatenate([y_idx, y_idx]), np.concatenate([n_x + y_idx, cols]))),
        shape=(n_y, n_x + n_y),
    )
    return n_x, n_y, assign, link, vals


def lagrangian_bound(cands: Candidates, k: int, lower: float, iterations: int = 400,
                     start: np.ndarray | None = None) -> tuple[float, np.ndarray]:
    """An upper bound on the best value with |S| <= k, and each candidate's bound when forced into S.

    Relaxing "each ground sequence is served once" with multipliers lam >= 0 gives
    L(lam) = sum(lam) + (the k largest of c_s(lam)), c_s(lam) = sum over t of max(0, w(t, s) - lam_t),
    an upper bound for every lam; subgradient steps (Polyak's rule towards ``lower``, a known feasible
    value) bring it close to the LP bound of the facility-location MILP in milliseconds per step. Forcing
    s into S bounds every summary that contains s by L - (k-th largest c) + c_s when s is not among the k.
    """
    w = cands.weights
    rows, data = w.indices, w.data
    cols = np.repeat(np.arange(cands.size), np.diff(w.indptr))
    lam = np.zeros(w.shape[0]) if start is None else start.astype(float).copy()
    k = min(k, cands.size)
    best, best_lam = math.inf, lam.copy()
    theta, stall = 1.0, 0
    for _ in range(iterations):
        red = np.maximum(data - lam[rows], 0.0)
        cbar = np.bincount(cols, weights=red, minlength=cands.size)
        top = np.argpartition(-cbar, k - 1)[:k] if k < cands.size else np.arange(cands.size)
        value = lam.sum() + cbar[top].sum()
        if value < best - 1e-9:
            best, best_lam, stall = value, lam.copy(), 0
        else:
            stall += 1
            if stall >= 20:
                theta, stall = theta / 2, 0
        in_top = np.zeros(cands.size, dtype=bool)
        in_top[top] = True
        served = np.bincount(rows[in_top[cols] & (red > 0)], minlength=w.shape[0])
        grad = 1.0 - served
        grad[(lam <= 0) & (grad > 0)] = 0.0
        norm = float(grad @ grad)
        if norm == 0 or best - lower <= 1e-9 * max(1.0, lower):
            break
        lam = np.maximum(0.0, lam - theta * (value - lower) / norm * grad)
    lam = best_lam
    cbar = np.bincount(cols, weights=np.maximum(data - lam[rows], 0.0), minlength=cands.size)
    order = np.sort(cbar)[::-1]
    kth = order[k - 1]
    bound = lam.sum() + order[:k].sum()
    forced = np.where(cbar >= kth, bound, bound - kth + cbar)
    return float(bound), forced


def exact(
    cands: Candidates,
    k: int | None = None,
    budget: float | None = None,
    time_limit: float = 60.0,
    progress: Progress | None = None,
) -> Selection:
    """The optimum summary by MILP (HiGHS through scipy.optimize.milp). With a time limit it returns the
    best summary found and the best upper bound known as ``optimum`` (``optimum_is_exact`` False).
    HiGHS reports nothing while it runs: `progress` hears of EXACT, the seconds it ran of its time limit.

    For the cardinality version the MILP only sees the candidates that can beat the greedy summary:
    a candidate whose Lagrangian bound when forced in (:func:`lagrangian_bound`, from the greedy's
    assignment) is below the greedy's value is in no optimal summary, so it is fixed out (reduced-cost
    fixing). It is cheap but seldom removes much: 0-8 of 80 candidates on random instances, none of
    2,000 on the real 2018 windows, where the bound after 200 subgradient steps is 0.693 against the
    LP's 0.675 and HiGHS needs minutes for the root LP. Stopped by the time limit, the result is the
    better of the greedy and HiGHS' incumbent, with min(Lagrangian bound, HiGHS dual bound) as
    ``optimum``, so a gap is still certified."""
    start = time.perf_counter()
    keep = np.arange(cands.size)
    upper = None
    incumbent: list[int] = []
    if k is not None and cands.size > 2 * k:
        greedy_sel = _lazy_greedy(cands, max_items=k)
        incumbent, lower = greedy_sel[0], greedy_sel[2]
        served = np.asarray(cands.weights[:, incumbent].max(axis=1).todense()).ravel() if incumbent else None
        upper, forced = lagrangian_bound(cands, k, lower, iterations=200, start=served)
        keep = np.flatnonzero(forced >= lower - 1e-9 * max(1.0, lower))
        keep = np.union1d(keep, incumbent)
    sub = cands if len(keep) == cands.size else cands.subset(keep)
    n_x, n_y, assign, link, vals = _facility_model(sub)
    if k is not None:
        cap_row, cap = np.ones(n_x), float(k)
    else:
        cap_row, cap = sub.costs.astype(float), float(budget)
    capacity = sp.csr_matrix(np.concatenate([cap_row, np.zeros(n_y)])[None, :])
    constraints = [
        LinearConstraint(assign, -np.inf, 1.0),
        LinearConstraint(link, -np.inf, 0.0),
        LinearConstraint(capacity, -np.inf, cap),
    ]
    c = np.concatenate([np.zeros(n_x), -vals])
    integrality = np.concatenate([np.ones(n_x), np.zeros(n_y)])
    remaining = max(1.0, time_limit - (time.perf_counter() - start))
    with clocked(progress, EXACT, remaining):
        res = milp(c, constraints=constraints, integrality=integrality, bounds=Bounds(0, 1),
                   options={"time_limit": remaining, "mip_rel_gap": 1e-9, "disp": False})
    if res.x is None and not incumbent:
        raise RunError(f"MILP found no solution: {res.message}")
    chosen = [int(keep[j]) for j in range(n_x) if res.x[j] > 0.5] if res.x is not None else []
    if not chosen or cands.value(chosen) < cands.value(incumbent):
        chosen = list(incumbent) if incumbent and res.status != 0 else chosen
    value = cands.value(chosen)
    optimal = res.status == 0
    if optimal:
        bound = value
    else:
        dual = getattr(res, "mip_dual_bound", None)
        bounds = [b for b in (upper, None if dual is None else -dual) if b is not None and np.isfinite(b)]
        bound = min(bounds) if bounds else None
    sel = Selection("exact", chosen, _gains_in_order(cands, chosen), value, cands.n, 1.0 if optimal else None,
                    optimum=bound, optimum_is_exact=optimal, seconds=time.perf_counter() - start)
    sel.extra["status"] = res.message
    sel.extra["milp_candidates"] = int(n_x)
    if upper is not None:
        sel.extra["lagrangian_bound"] = upper
    return sel


def exact_cover(cands: Candidates, min_accuracy: float, time_limit: float = 60.0,
                progress: Progress | None = None) -> Selection:
    """The smallest summary with accuracy >= min_accuracy, by MILP (for small instances). Stopped by the
    time limit, ``chosen`` is the best summary known and ``optimum`` HiGHS' lower bound on the size.
    `progress` hears of EXACT, as in :func:`exact`."""
    start = time.perf_counter()
    n_x, n_y, assign, link, vals = _facility_model(cands)
    served = sp.csr_matrix(np.concatenate([np.zeros(n_x), vals])[None, :])
    target = min_accuracy * cands.n - 1e-9 * cands.n
    constraints = [
        LinearConstraint(assign, -np.inf, 1.0),
        LinearConstraint(link, -np.inf, 0.0),
        LinearConstraint(served, target, np.inf),
    ]
    c = np.concatenate([np.ones(n_x), np.zeros(n_y)])
    integrality = np.concatenate([np.ones(n_x), np.zeros(n_y)])
    with clocked(progress, EXACT, time_limit):
        res = milp(c, constraints=constraints, integrality=integrality, bounds=Bounds(0, 1),
                   options={"time_limit": time_limit, "disp": False})
    lower = getattr(res, "mip_dual_bound", None)
    lower = None if lower is None or not np.isfinite(lower) else lower
    if res.x is None:
        greedy_sel = cover(cands, min_accuracy)
        if res.status == 2 or not greedy_sel.extra["reached"]:
            raise RunError(f"no summary reaches accuracy {min_accuracy}: {res.message}")
        chosen = greedy_sel.chosen  # stopped before an incumbent: the greedy cover is the best known
    else:
        chosen = [j for j in range(n_x) if res.x[j] > 0.5]
    value = cands.value(chosen)
    optimal = res.status == 0
    size = float(len(chosen)) if optimal else (float(math.ceil(lower - 1e-6)) if lower is not None else None)
    sel = Selection("exact_cover", chosen, _gains_in_order(cands, chosen), value, cands.n,
                    optimum=size, optimum_is_exact=optimal, seconds=time.perf_counter() - start)
    sel.extra["status"] = res.message
    sel.extra["target"] = min_accuracy
    return sel
