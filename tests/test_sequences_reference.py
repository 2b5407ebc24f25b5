"""The SQL counter against a brute-force reference that enumerates every embedding and every generalisation.

The reference is deliberately naive (pure Python, no pruning): for each sequence it lists every position tuple
with gaps <= gamma, replaces every position by every node that equals or generalises it, and counts each pattern
once per sequence (or once per window with occurrences). Random sequence sets over random DAG taxonomies (several
parents per node, several paths to one ancestor, items that are inner nodes) must give identical results.
"""

from __future__ import annotations

import itertools
import random
from collections import Counter
from pathlib import Path
from unittest.mock import patch

import pytest

from pylogmine.sequences.counting import MiningParams, PatternCounter
from pylogmine.sequences.formats import InputError, read_patterns
from pylogmine.sequences.from_files import mine_files


def random_dag(rng: random.Random, n_leaves: int) -> tuple[list[str], dict[str, set[str]]]:
    """Leaves a0.., then two or three levels of inner nodes; each node gets 1-3 parents on any higher level."""
    levels = [[f"a{i}" for i in range(n_leaves)]]
    for depth in range(rng.randint(2, 3)):
        size = max(1, len(levels[-1]) // rng.randint(2, 3))
        levels.append([f"{'BCD'[depth]}{i}" for i in range(size)])
    parents: dict[str, set[str]] = {}
    for depth, level in enumerate(levels[:-1]):
        higher = [n for lv in levels[depth + 1:] for n in lv]
        for node in level:
            if rng.random() < 0.1:
                continue  # a root below the top level
            parents[node] = set(rng.sample(higher, k=min(len(higher), rng.randint(1, 3))))
    return [n for lv in levels for n in lv], parents


def ancestors(parents: dict[str, set[str]]) -> dict[str, set[str]]:
    memo: dict[str, set[str]] = {}

    def up(node: str) -> set[str]:
        if node not in memo:
            found = {node}
            for parent in parents.get(node, ()):
                found |= up(parent)
            memo[node] = found
        return memo[node]

    nodes = set(parents) | {p for ps in parents.values() for p in ps}
    return {n: up(n) for n in nodes}


def brute_force(
    sequences: list[list[str]], parents: dict[str, set[str]], params: MiningParams
) -> dict[str, int]:
    anc = ancestors(parents)
    counts: Counter[str] = Counter()
    gap = params.gap
    for seq in sequences:
        seen: set[str] = set()
        for k in range(2, params.max_len + 1):
            for gaps in itertools.product(range(gap + 1), repeat=k - 1):
                for start in range(len(seq)):
                    positions = [start]
                    for g in gaps:
                        positions.append(positions[-1] + g + 1)
                    if positions[-1] >= len(seq):
                        continue
                    choices = [sorted(anc.get(seq[i], {seq[i]})) for i in positions]
                    for pattern in itertools.product(*choices):
                        text = " ".join(pattern)
                        if params.occurrences:
                            counts[text] += 1
                        else:
                            seen.add(text)
        if not params.occurrences:
            counts.update(seen)
    frequent = {p: c for p, c in counts.items() if c >= params.min_support}
    if params.closed:
        children: dict[str, set[str]] = {}
        for child, ps in parents.items():
            for p in ps:
                children.setdefault(p, set()).add(child)
        closed = {}
        for pattern, support in frequent.items():
            items = pattern.split(" ")
            specialised = (
                " ".join(items[:j] + [c] + items[j + 1:]) for j in range(len(items)) for c in children.get(items[j], ())
            )
            if not any(frequent.get(s) == support for s in specialised):
                closed[pattern] = support
        frequent = closed
    return frequent


def write_input(tmp_path: Path, sequences: list[list[str]], parents: dict[str, set[str]]) -> tuple[Path, Path]:
    seq = tmp_path / "in.seq"
    tax = tmp_path / "in.tax"
    seq.write_text("".join(" ".join(s) + "\n" for s in sequences))
    tax.write_text("".join(f"{c} {p}\n" for c, ps in sorted(parents.items()) for p in sorted(ps)))
    return seq, tax


CASES = [
    # seed, gap, max_len, min_support, occurrences, closed
    (1, 0, 2, 2, False, False),
    (2, 1, 3, 2, False, False),
    (3, 2, 3, 3, False, False),
    (4, 0, 4, 2, False, False),
    (5, 1, 4, 3, False, False),
    (6, 2, 4, 4, False, False),
    (7, 2, 2, 1, False, False),
    (8, 1, 3, 2, False, True),
    (9, 2, 4, 3, False, True),
    (10, 0, 3, 2, True, False),
    (11, 0, 4, 3, True, False),
    (12, 0, 3, 2, True, True),
]


@pytest.fixture(params=["packed", "text"])
def key_form(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> str:
    """Count with integer-packed keys, or with every key as text (what an engine without wide integers uses)."""
    if request.param == "text":
        monkeypatch.setattr(PatternCounter, "key_types", ())
        monkeypatch.setattr(PatternCounter, "text_past_widest", True)
    return request.param


@pytest.mark.parametrize("seed, gap, max_len, min_support, occurrences, closed", CASES)
def test_counts_equal_brute_force(
    tmp_path: Path, seed: int, gap: int, max_len: int, min_support: int, occurrences: bool, closed: bool,
    key_form: str,
) -> None:
    rng = random.Random(seed)
    nodes, parents = random_dag(rng, n_leaves=rng.randint(4, 8))
    leaves = [n for n in nodes if n.startswith("a")]
    inner = [n for n in nodes if not n.startswith("a")]
    sequences = []
    for _ in range(rng.randint(8, 14)):
        length = rng.randint(0, 9)
        # mostly leaves, sometimes an inner node (DESQ allows them in the input), repeats on purpose
        sequences.append([rng.choice(inner) if rng.random() < 0.1 else rng.choice(leaves[:5]) for _ in range(length)])
    params = MiningParams(min_support, gap, max_len, occurrences=occurrences, closed=closed)
    seq, tax = write_input(tmp_path, sequences, parents)

    with patch.object(PatternCounter, "run", autospec=True, side_effect=PatternCounter.run) as run:
        out = mine_files(seq, tax, params)
    assert run.call_args.args[0].text is (key_form == "text")
    got = dict(zip(out.patterns["pattern"], out.patterns["support"].astype(int)))
    expected = brute_force(sequences, parents, params)
    assert expected, "the case should have frequent patterns"
    assert got == expected
    # sorted by support descending, then pattern (byte order)
    rows = list(zip(out.patterns["pattern"], out.patterns["support"]))
    assert rows == sorted(rows, key=lambda r: (-r[1], r[0].encode()))
    assert out.stats.n_sequences == len(sequences)


def test_many_sequences_span_several_bitmap_blocks(tmp_path: Path) -> None:
    """600 sequences fill several 256-sequence blocks; supports must add up across blocks."""
    rng = random.Random(7)
    nodes, parents = random_dag(rng, n_leaves=6)
    sequences = [[rng.choice(nodes[:6]) for _ in range(rng.randint(1, 6))] for _ in range(600)]
    params = MiningParams(40, 1, 3)
    seq, tax = write_input(tmp_path, sequences, parents)
    out = mine_files(seq, tax, params)
    expected = brute_force(sequences, parents, params)
    assert max(expected.values()) > 300
    assert dict(zip(out.patterns["pattern"], out.patterns["support"].astype(int))) == expected


def test_small_example_by_hand(tmp_path: Path) -> None:
    sequences = [["a", "b", "a", "b"], ["a", "b"], ["b", "a"]]
    parents = {"a": {"X"}, "b": {"X"}}
    seq, tax = write_input(tmp_path, sequences, parents)
    out = mine_files(seq, tax, MiningParams(2, 0, 3))
    # only the first sequence has windows of 3, so no pattern of length 3 reaches support 2
    assert list(zip(out.patterns["pattern"], out.patterns["support"], out.patterns["length"])) == [
        ("X X", 3, 2), ("X a", 2, 2), ("X b", 2, 2), ("a X", 2, 2), ("a b", 2, 2), ("b X", 2, 2), ("b a", 2, 2),
    ]
    assert (out.stats.n_sequences, out.stats.n_items, out.stats.n_patterns) == (3, 8, 7)


def test_bad_settings_are_refused() -> None:
    with pytest.raises(ValueError, match="needs --gap 0"):
        MiningParams(1, 1, 3, occurrences=True).check()
    with pytest.raises(ValueError, match="at least 2"):
        MiningParams(1, 0, 1).check()
    with pytest.raises(ValueError, match="min support"):
        MiningParams(0, 0, 2).check()


@pytest.mark.parametrize(
    "seq_text, tax_text, message",
    [
        ("a b\na  b\n", "a X\n", r"in\.seq:2: empty item"),
        ("a b \n", "a X\n", r"in\.seq:1: empty item"),
        ("a\tb\n", "a X\n", r"in\.seq:1: item 'a\\tb' contains whitespace"),
        ("a b\n", "a X\nb\n", r"in\.tax:2: expected `child parent`"),
        ("a b\n", "a X\nb Y Z\n", r"in\.tax:2: expected `child parent`"),
        ("a b\n", "a a\n", r"in\.tax:1: 'a' is its own parent"),
        ("a b\n", "a X\nX Y\nY a\n", r"in\.tax:1: the taxonomy has a cycle .* \(lines 1, 2, 3\)"),
    ],
)
def test_malformed_files_name_file_and_line(tmp_path: Path, seq_text: str, tax_text: str, message: str) -> None:
    (tmp_path / "in.seq").write_text(seq_text)
    (tmp_path / "in.tax").write_text(tax_text)
    with pytest.raises(InputError, match=message):
        mine_files(tmp_path / "in.seq", tmp_path / "in.tax", MiningParams(1, 0, 2))


def test_patterns_file_round_trip(tmp_path: Path) -> None:
    sequences = [["a", "b", "c"], ["a", "c", "b"], ["a", "b"]]
    seq, tax = write_input(tmp_path, sequences, {"b": {"Y"}, "c": {"Y"}})
    out = mine_files(seq, tax, MiningParams(2, 1, 3))
    for name in ("out.tsv", "out.tsv.gz"):
        n = out.write(tmp_path / name)
        assert n == len(out.patterns)
        assert read_patterns(tmp_path / name) == list(zip(out.patterns["pattern"], out.patterns["support"]))


def test_wide_patterns_use_128_bit_keys(tmp_path: Path) -> None:
    """With 2^17 nodes a pattern of 4 items needs 72 bits: the 128-bit key path must count the same."""
    rng = random.Random(42)
    nodes, parents = random_dag(rng, n_leaves=6)
    sequences = [[rng.choice(nodes[:6]) for _ in range(rng.randint(3, 8))] for _ in range(10)]
    seq, tax = write_input(tmp_path, sequences, parents)
    with tax.open("a") as handle:  # unrelated nodes that only make the ids wide
        handle.write("".join(f"filler{i} Filler{i}\n" for i in range(66_000)))
    params = MiningParams(2, 1, 4, closed=True)
    out = mine_files(seq, tax, params)
    assert out.stats.n_nodes > 2**17
    assert dict(zip(out.patterns["pattern"], out.patterns["support"].astype(int))) == brute_force(
        sequences, parents, params
    )
