"""A direct Python transcription of the thesis' summary measures (eq. 8.1-8.9), for checking the SQL.

The SQL views in sql/summary/ are what users run; this module is deliberately naive (it expands every
generalised sequence into all its leaves, it uses exact fractions) so that a property test can compare the
two on random instances. It is not meant to be fast.

Conventions shared with the SQL:
- a sequence is a tuple of item names; a pattern ``s`` generalises-or-equals a ground sequence ``t`` iff
  ``len(s) == len(t)`` and every ``s[i]`` is ``t[i]`` or an ancestor of it;
- a *leaf* (ground symbol) is a node of the taxonomy with no child; an item that the taxonomy does not
  mention is a ground symbol too (its only leaf is itself);
- ``Minimal`` (eq. 8.8) keeps one count per ground sequence, the one with the highest psi_1 (ties: the
  smaller count). The thesis' set-builder would keep two tuples when two different counts tie on psi_1
  and then count that sequence twice in eq. 8.9; its text ("we leave only the most accurate counts")
  means one per sequence, which is what is implemented.
"""

from __future__ import annotations

import itertools
from collections import Counter, defaultdict
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Iterable, Mapping

Sequence = tuple[str, ...]
Summary = list[tuple[Sequence, Fraction | int | float]]


@dataclass
class Taxonomy:
    """A DAG of ``child -> parent`` edges over item names."""

    parents: dict[str, set[str]] = field(default_factory=lambda: defaultdict(set))
    children: dict[str, set[str]] = field(default_factory=lambda: defaultdict(set))

    @classmethod
    def from_edges(cls, edges: Iterable[tuple[str, str]]) -> "Taxonomy":
        tax = cls()
        for child, parent in edges:
            tax.parents[child].add(parent)
            tax.children[parent].add(child)
        return tax

    def ancestors(self, item: str) -> set[str]:
        """The item and every node above it."""
        seen = {item}
        stack = [item]
        while stack:
            for parent in self.parents.get(stack.pop(), ()):
                if parent not in seen:
                    seen.add(parent)
                    stack.append(parent)
        return seen

    def leaves(self, node: str) -> set[str]:
        """Ground symbols under ``node`` (the node itself when it has no child)."""
        kids = self.children.get(node)
        if not kids:
            return {node}
        out: set[str] = set()
        for kid in kids:
            out |= self.leaves(kid)
        return out

    def generalises(self, pattern: Sequence, ground: Sequence) -> bool:
        """``pattern == ground`` or ``pattern ~> ground`` (thesis 8.1.2): equal length, position-wise."""
        return len(pattern) == len(ground) and all(
            p in self.ancestors(g) for p, g in zip(pattern, ground)
        )


def frequency(pattern: Sequence, data: Mapping[Sequence, int], tax: Taxonomy) -> int:
    """Freq(s, D) = |D(s)|: elements of D that ``pattern`` equals or generalises."""
    return sum(n for g, n in data.items() if tax.generalises(pattern, g))


def compactness(summary: Summary, data: Mapping[Sequence, int]) -> Fraction:
    """Eq. 8.1: |SDS| / |SDS_GT|, where SDS_GT has one tuple per distinct ground sequence of D."""
    return Fraction(len(summary), len([g for g, n in data.items() if n > 0]))


def coverage(summary: Summary, data: Mapping[Sequence, int], tax: Taxonomy) -> int:
    """Eq. 8.2: elements of D (with multiplicity) that some tuple equals or generalises, each once."""
    return sum(n for g, n in data.items() if any(tax.generalises(s, g) for s, _ in summary))


def relative_coverage(summary: Summary, data: Mapping[Sequence, int], tax: Taxonomy) -> Fraction:
    """Eq. 8.3: Coverage(SDS, D) / Coverage(SDS_GT, D); the latter is |D|."""
    return Fraction(coverage(summary, data, tax), sum(data.values()))


def psi_1(seq: Sequence, count: Fraction, data: Mapping[Sequence, int]) -> Fraction:
    """Eq. 8.4: the share of correct predictions implied by the tuple (seq, count)."""
    freq = data.get(seq, 0)
    size = sum(data.values())
    count = Fraction(count)
    if count < freq:
        return count / size
    return max(Fraction(0), 2 * freq - count) / size


def leaves(pattern: Sequence, tax: Taxonomy) -> set[Sequence]:
    """Eq. 8.5: every ground sequence the taxonomy generates from ``pattern``, in D or not."""
    return set(itertools.product(*(sorted(tax.leaves(item)) for item in pattern)))


def gts(pattern: Sequence, count: Fraction | int | float, tax: Taxonomy) -> set[tuple[Sequence, Fraction]]:
    """Eq. 8.6: the ground tuple set; the count spread uniformly over Leaves(pattern)."""
    generated = leaves(pattern, tax)
    share = Fraction(count) / len(generated)
    return {(g, share) for g in generated}


def ground(summary: Summary, tax: Taxonomy) -> set[tuple[Sequence, Fraction]]:
    """Eq. 8.7: the union of the ground tuple sets of all tuples of the summary."""
    out: set[tuple[Sequence, Fraction]] = set()
    for pattern, count in summary:
        out |= gts(pattern, count, tax)
    return out


def minimal(summary: Summary, data: Mapping[Sequence, int], tax: Taxonomy) -> dict[Sequence, Fraction]:
    """Eq. 8.8: for each ground sequence of Ground(SDS), its most accurate count."""
    best: dict[Sequence, Fraction] = {}
    for seq, count in sorted(ground(summary, tax)):
        if seq not in best:
            best[seq] = count
            continue
        old = best[seq]
        new_psi, old_psi = psi_1(seq, count, data), psi_1(seq, old, data)
        if new_psi > old_psi or (new_psi == old_psi and count < old):
            best[seq] = count
    return best


def accuracy(summary: Summary, data: Mapping[Sequence, int], tax: Taxonomy) -> Fraction:
    """Eq. 8.9: the sum of psi_1 over Minimal(SDS, D)."""
    return sum(
        (psi_1(seq, count, data) for seq, count in minimal(summary, data, tax).items()), Fraction(0)
    )


def measures(summary: Summary, data: Mapping[Sequence, int], tax: Taxonomy) -> dict[str, Fraction | int]:
    """All the measures ``pylogmine score-summary`` prints, computed from the definitions."""
    return {
        "k": len(summary),
        "n": sum(data.values()),
        "compactness": compactness(summary, data),
        "coverage": coverage(summary, data, tax),
        "relative_coverage": relative_coverage(summary, data, tax),
        "accuracy": accuracy(summary, data, tax),
    }


def dataset(sequences: Iterable[Sequence]) -> Counter[Sequence]:
    """D as a multiset of ground sequences."""
    return Counter(tuple(s) for s in sequences)
