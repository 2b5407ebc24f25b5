"""The LASH/DESQ text formats: sequences (.seq), taxonomies (.tax) and pattern lists (.tsv), plain or gzipped.

A .seq file has one sequence per line, items separated by single spaces; a .tax file one `child parent` edge per
line, a DAG; a pattern list (a mined result, or a summary) one `items<TAB>count` line per pattern, the count a
non-negative integer. This module is the one reader and writer of the three for every command (mine, summarize,
score-summary, export-sequences), so a file one command refuses no other command accepts: a malformed line is
reported with its file and line number, and so is a cycle of the taxonomy.

Reading is the one step done in Python rather than SQL: the messages need the line numbers, and for counting the
items become integer ids (1..n, the engine packs them into pattern keys) on the way.
"""

from __future__ import annotations

import gzip
import io
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Hashable, Iterable, Iterator, TypeVar

import numpy as np

from ..errors import InputError
from ..progress import Progress, report

Node = TypeVar("Node", bound=Hashable)

_GZIP_MAGIC = b"\x1f\x8b"
#: The progress stages of reading a .seq file (lines read) and a .tax file (one step)
READ_SEQUENCES = "read sequences"
READ_TAXONOMY = "read taxonomy"
#: Whitespace that may not appear inside an item (checked per line before the slower per-item test).
_OTHER_SPACE = "\t\r\x0b\x0c\x85\xa0\u2028\u2029"


def _read_text(path: Path) -> str:
    """The whole file as text, gunzipped when it is gzip (by content, not by name)."""
    try:
        raw = path.read_bytes()
    except OSError as error:
        raise InputError(f"{path}: {error.strerror or error}") from error
    if raw[:2] == _GZIP_MAGIC:
        try:
            raw = gzip.decompress(raw)
        except (OSError, EOFError) as error:
            raise InputError(f"{path}: not a readable gzip file ({error})") from error
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as error:
        line = raw.count(b"\n", 0, error.start) + 1
        raise InputError(f"{path}:{line}: not UTF-8 text ({error.reason})") from error


def _line_list(path: Path) -> list[str]:
    """The file's lines, ends of line kept as in the text; a final newline does not make an empty last line."""
    lines = _read_text(path).split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    return lines


def _lines(path: Path, lines: list[str] | None = None) -> Iterator[tuple[int, str]]:
    """(1-based line number, line without its end of line), of the file or of its `lines` read already."""
    for number, line in enumerate(_line_list(path) if lines is None else lines, 1):
        yield number, line[:-1] if line.endswith("\r") else line


def _check_items(path: Path, number: int, line: str, items: list[str]) -> None:
    if "" in items:
        raise InputError(
            f"{path}:{number}: empty item (items are separated by single spaces, with none at the start or end): "
            f"{line[:80]!r}"
        )
    for item in items:
        if any(ch.isspace() for ch in item):
            raise InputError(f"{path}:{number}: item {item[:40]!r} contains whitespace other than the separator")


@dataclass
class Vocabulary:
    """Item names and their ids 1..n, in order of first appearance."""

    ids: dict[str, int] = field(default_factory=dict)

    def id(self, name: str) -> int:
        found = self.ids.get(name)
        if found is None:
            found = self.ids[name] = len(self.ids) + 1
        return found

    @property
    def names(self) -> list[str]:
        return list(self.ids)


@dataclass
class EncodedSequences:
    """Sequences as three parallel arrays (sid, pos, item id), as the engine's `_mine_seq` wants them."""

    sid: np.ndarray
    pos: np.ndarray
    item: np.ndarray
    n_sequences: int


@dataclass
class EncodedTaxonomy:
    child: np.ndarray
    parent: np.ndarray


def sequence_lines(path: str | Path, progress: Progress | None = None) -> Iterator[tuple[int, list[str]]]:
    """(line number, items) per line of a .seq file; an empty line is an empty sequence (no items).

    `progress` hears of READ_SEQUENCES: lines read of the file's lines, about every hundredth."""
    path = Path(path)
    lines = _line_list(path)
    total = len(lines)
    every = max(1, total // 100)
    report(progress, READ_SEQUENCES, 0, total)
    for number, line in _lines(path, lines):
        if number % every == 0:
            report(progress, READ_SEQUENCES, number, total)
        if not line:
            yield number, []
            continue
        tokens = line.split(" ")
        if "" in tokens or any(ch in line for ch in _OTHER_SPACE):
            _check_items(path, number, line, tokens)
        yield number, tokens
    report(progress, READ_SEQUENCES, total, total)


def read_sequences(path: str | Path, vocabulary: Vocabulary, progress: Progress | None = None) -> EncodedSequences:
    """Read a .seq file; every line is one sequence (an empty line is an empty sequence)."""
    path = Path(path)
    sids: list[int] = []
    positions: list[int] = []
    items: list[int] = []
    lookup = vocabulary.id
    n = 0
    for number, tokens in sequence_lines(path, progress):
        n += 1
        ids = [lookup(t) for t in tokens]
        items.extend(ids)
        sids.extend([number - 1] * len(ids))
        positions.extend(range(len(ids)))
    if not items:
        raise InputError(f"{path}: no sequences (the file has no items)")
    return EncodedSequences(
        np.asarray(sids, dtype=np.uint32),
        np.asarray(positions, dtype=np.uint32),
        np.asarray(items, dtype=np.uint32),
        n,
    )


def read_sequence_items(path: str | Path, progress: Progress | None = None) -> list[list[str]]:
    """Every non-empty sequence of a .seq file as its items (the summaries' D; an empty line has no window)."""
    found = [tokens for _, tokens in sequence_lines(path, progress) if tokens]
    if not found:
        raise InputError(f"{path}: no sequences (the file has no items)")
    return found


def taxonomy_edges(path: str | Path) -> list[tuple[str, str, int]]:
    """(child, parent, line number) per edge of a .tax file, each edge once; refuse self-loops and cycles."""
    path = Path(path)
    edges: dict[tuple[str, str], int] = {}
    for number, line in _lines(path):
        if not line.strip():
            continue
        tokens = line.split(" ")
        if len(tokens) != 2:
            raise InputError(
                f"{path}:{number}: expected `child parent` (two items separated by one space), got {line[:80]!r}"
            )
        _check_items(path, number, line, tokens)
        child, parent = tokens
        if child == parent:
            raise InputError(f"{path}:{number}: {child!r} is its own parent")
        edges.setdefault((child, parent), number)
    _refuse_cycles(path, edges)
    check_taxonomy_shape(path, edges)
    return [(c, p, number) for (c, p), number in edges.items()]


def read_taxonomy(path: str | Path, vocabulary: Vocabulary) -> EncodedTaxonomy:
    """Read a .tax file of `child parent` lines as integer ids (see taxonomy_edges)."""
    pairs = np.asarray([(vocabulary.id(c), vocabulary.id(p)) for c, p, _ in taxonomy_edges(path)],
                       dtype=np.uint32).reshape(-1, 2)
    return EncodedTaxonomy(pairs[:, 0].copy(), pairs[:, 1].copy())


#: A taxonomy deeper than this, or an item with more parents, makes every window generalise into more patterns than
#: any count or summary can hold (the thesis' taxonomy is 5 steps deep with 2 parents a node).
MAX_TAXONOMY_DEPTH = 64
MAX_TAXONOMY_PARENTS = 64


def check_taxonomy_shape(path: Path, edges: dict[tuple[str, str], int]) -> None:
    """Refuse a taxonomy too deep or too wide to count over, before any closure is computed (edges form a DAG)."""
    parents: dict[str, list[str]] = defaultdict(list)
    for child, parent in edges:
        parents[child].append(parent)
    for child, found in parents.items():
        if len(found) > MAX_TAXONOMY_PARENTS:
            line = edges[(child, found[MAX_TAXONOMY_PARENTS])]
            raise InputError(
                f"{path}:{line}: {child!r} has {len(found):,} parents (at most {MAX_TAXONOMY_PARENTS}): "
                "every window would generalise into too many patterns; coarsen the taxonomy"
            )
    depth: dict[str, int] = {}
    for start in parents:
        stack = [(start, iter(parents[start]))]
        while stack:  # longest path up from each node, iteratively (a 5,000-deep chain must not recurse)
            node, pending = stack[-1]
            parent = next(pending, None)
            if parent is None:
                stack.pop()
                depth[node] = 1 + max((depth.get(p, 0) for p in parents.get(node, [])), default=-1)
                if depth[node] > MAX_TAXONOMY_DEPTH:
                    deepest = max(parents[node], key=lambda p: depth.get(p, 0))
                    raise InputError(
                        f"{path}:{edges[(node, deepest)]}: the taxonomy is more than {MAX_TAXONOMY_DEPTH} levels deep "
                        f"above {node!r} (at most {MAX_TAXONOMY_DEPTH}): every window would generalise into too many "
                        "patterns"
                    )
            elif parent not in depth and parent in parents:
                stack.append((parent, iter(parents[parent])))


def find_cycle(pairs: Iterable[tuple[Node, Node]]) -> list[Node] | None:
    """A cycle of (child, parent) edges as its nodes, first repeated last, or None for a DAG.

    Kahn's algorithm from the items up; when nodes remain, walk down among them until one repeats. Each remaining
    node still has a remaining child (that is why it remains), so the walk down always closes a cycle; walking up
    would not: the ancestors of a cycle remain too, and the walk would end at a root above it.
    """
    parents: dict[Node, list[Node]] = defaultdict(list)
    children: dict[Node, list[Node]] = defaultdict(list)
    indegree: dict[Node, int] = defaultdict(int)
    for child, parent in pairs:
        parents[child].append(parent)
        children[parent].append(child)
        indegree[parent] += 1
        indegree.setdefault(child, 0)
    ready = [node for node, d in indegree.items() if d == 0]
    done = 0
    while ready:
        node = ready.pop()
        done += 1
        for parent in parents[node]:
            indegree[parent] -= 1
            if indegree[parent] == 0:
                ready.append(parent)
    if done == len(indegree):
        return None
    remaining = {node for node, d in indegree.items() if d > 0}
    node = min(remaining)  # deterministic, whatever the hash seed
    seen: list[Node] = []
    while node not in seen:
        seen.append(node)
        node = min(c for c in children[node] if c in remaining)
    down = seen[seen.index(node):] + [node]
    return down[::-1]  # child -> parent order


def _refuse_cycles(path: Path, edges: dict[tuple[str, str], int]) -> None:
    cycle = find_cycle(edges)
    if cycle is None:
        return
    lines = [edges[(a, b)] for a, b in zip(cycle, cycle[1:])]
    raise InputError(
        f"{path}:{min(lines)}: the taxonomy has a cycle {' -> '.join(cycle)} (lines {', '.join(map(str, sorted(lines)))})"
    )


def open_text_out(path: str | Path) -> io.TextIOBase:
    """A text file to write, gzipped when its name ends in .gz."""
    path = Path(path)
    if path.suffix == ".gz":
        return io.TextIOWrapper(gzip.open(path, "wb", compresslevel=6), encoding="utf-8", newline="\n")
    return open(path, "w", encoding="utf-8", newline="\n")


def write_patterns(rows: Iterable[tuple[str, int]], out: str | Path) -> int:
    """Write `pattern<TAB>support` lines (the caller has sorted them); return how many."""
    n = 0
    with open_text_out(out) as handle:
        for pattern, support in rows:
            handle.write(f"{pattern}\t{support}\n")
            n += 1
    return n


def read_patterns(path: str | Path) -> list[tuple[str, int]]:
    """Read a pattern list (`items<TAB>count`: a mined result, a summary, the fixture's reference files).

    The items are separated by single spaces, as in a .seq line; the count is a non-negative integer."""
    path = Path(path)
    rows = []
    for number, line in _lines(path):
        pattern, tab, count = line.partition("\t")
        if not tab or not pattern:
            raise InputError(f"{path}:{number}: expected `items<TAB>count`, got {line[:80]!r}")
        if not (count.isascii() and count.isdigit()):
            raise InputError(f"{path}:{number}: the count must be a non-negative integer, got {count[:40]!r}")
        items = pattern.split(" ")
        if "" in items or any(ch in pattern for ch in _OTHER_SPACE):
            _check_items(path, number, line, items)
        rows.append((pattern, int(count)))
    return rows
