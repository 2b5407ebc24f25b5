"""Generalised sequence counting in DuckDB: every pattern of length 2..lambda over a taxonomy DAG, exactly.

Semantics (DESQ's for these settings): a sequence T supports P = p1..pk when positions i1 < ... < ik exist
with i(j+1) - i(j) - 1 <= gamma and every pj equal to T[ij] or one of its ancestors; the support of P is the number
of input sequences that support it. With `occurrences` the count is instead the thesis' Freq(P, D) (8.1.3), where D
is the multiset of all windows of k consecutive items: every window P equals or generalises counts once.

How it stays small (a join of every generalisation of every window is far too large):

* Items and patterns are integers. Node ids are 1..n, a pattern of length k is its ids packed into one unsigned
  integer, B bits each, p1 in the highest bits; ids start at 1 so the packing also encodes the length, and prefixes and
  suffixes are one shift or mask away. An engine whose widest integer is too narrow for lambda items (Spark's
  BIGINT) writes a key as text instead, each id in a fixed number of digits: prefixes and suffixes are then left()
  and right(). Every key operation goes through the `_key_*` fragments, so the steps are the same for both forms.
* Sets of sequences are bitmaps in blocks of WORDS 64-bit words: one row (pattern, w, b0..b3) says which of the
  sequences 256w..256w+255 support the pattern. Sequences are renumbered longest first so the many patterns of the
  long sequences share blocks. A union of sequence sets is `bit_or` grouped by (pattern, w), a support is the sum
  of `bit_count`s; both are plain vectorised aggregates, and their cost is per row, so few wide rows beat many
  narrow ones (one 64-bit word per row was twice as slow on the real 2018 log).
* Level k starts from the ground k-tuples that occur with gaps <= gamma (`lead()` columns, one union branch per gap
  vector, so no range join), and generalises one position at a time, from the last to the first. After position j
  is generalised, the suffix pj..pk is a pattern in its own right and must be frequent (apriori: every sequence that
  supports P supports its suffixes and prefixes); after position 1 the prefix p1..p(k-1) must be frequent too.
  Each step is one equi-join on the packed window against a small precomputed table (`_allowed`: which frequent
  pattern a window whose first item is still ground can become), so no row is made only to be filtered out.
* Occurrence counts use the same steps with a count per row instead of bitmaps (gap 0, so every window's prefixes
  and suffixes are windows too, and apriori holds for counts).
"""

from __future__ import annotations

import itertools
import time
from contextlib import AbstractContextManager
from dataclasses import dataclass, field

import duckdb

from ..errors import OptionError
from ..progress import Progress, Steps, tracking

#: the key type of patterns written as text
TEXT_KEY = "varchar"

#: A row's sequence set is a block of WORDS 64-bit words (columns b0..), i.e. 64 * WORDS consecutive sequences.
#: Wider blocks mean fewer rows per pattern (the aggregates' cost is per row) but more bytes per row.
WORDS = 4


@dataclass(frozen=True)
class MiningParams:
    """What to count: sigma, gamma, lambda, and the two variants (occurrences instead of sequences, closed only)."""

    min_support: int
    gap: int
    max_len: int
    occurrences: bool = False
    closed: bool = False

    def check(self) -> None:
        """Refuse settings the semantics do not define, with a message a CLI user can act on."""
        if self.min_support < 1:
            raise OptionError(f"min support must be at least 1, got {self.min_support}")
        if self.gap < 0:
            raise OptionError(f"gap must be 0 or more, got {self.gap}")
        if self.max_len < 2:
            raise OptionError(f"max length must be at least 2 (patterns have 2 or more items), got {self.max_len}")
        if self.occurrences and self.gap != 0:
            # Freq counts fixed windows of k consecutive items; with gaps one window would count once per embedding,
            # which is neither the thesis' D nor anti-monotone, so the apriori pruning would be wrong.
            raise OptionError("--occurrences counts windows of consecutive items: it needs --gap 0")


@dataclass
class MiningStats:
    """Sizes and times of one run, for the run table and the benchmark."""

    n_sequences: int = 0
    n_items: int = 0
    n_nodes: int = 0
    frequent_items: int = 0
    patterns_by_length: dict[int, int] = field(default_factory=dict)
    seconds: float = 0.0

    @property
    def n_patterns(self) -> int:
        return sum(self.patterns_by_length.values())


#: Progress stages of a count: loading the input tables (file and database mode), PatternCounter.run's own, and
#: turning the packed patterns back into text
LOAD = "load into DuckDB"
PREPARE = "prepare counting"
CLOSED = "closed patterns"
DECODE = "decode patterns"


def length_stage(k: int) -> str:
    """The progress stage counting the patterns of length k."""
    return f"count length {k}"


#: The most ground k-tuples (with their gaps) one level may start from, estimated before any is made: one row each,
#: and every generalisation step multiplies them; past this DuckDB runs out of memory or for minutes.
MAX_GROUND_TUPLES = 100_000_000
#: The most gap vectors of one level (one SQL union branch each).
MAX_GAP_VECTORS = 4096


def ground_tuples(n_items: int, gap: int, length: int) -> int:
    """An upper bound of the ground patterns of `length` items: every item can start (gap + 1)^(length - 1) of them."""
    return n_items * (gap + 1) ** (length - 1)


def bounded(params: MiningParams, n_items: int, longest: int) -> MiningParams:
    """The settings with the gap capped where it cannot matter, or an OptionError when the work is too large.

    A gap of more items than the longest sequence has between its first and last item allows nothing more than
    that, so it is capped there (the result is the same); a level whose ground tuples would exceed
    MAX_GROUND_TUPLES is refused before it starts, with the largest settings that fit.
    """
    gap = min(params.gap, max(longest - 2, 0))
    max_len = min(params.max_len, max(longest, 2))

    def fits(g: int, k: int) -> bool:
        return ground_tuples(n_items, g, k) <= MAX_GROUND_TUPLES and (g + 1) ** (k - 1) <= MAX_GAP_VECTORS

    if not fits(gap, max_len):
        best_len = max((k for k in range(2, max_len + 1) if fits(gap, k)), default=None)
        best_gap = max((g for g in range(0, gap + 1) if fits(g, max_len)), default=None)
        options = [f"--max-len {best_len}" if best_len else None, f"--gap {best_gap}" if best_gap is not None else None]
        raise OptionError(
            f"--gap {params.gap} --max-len {params.max_len} would start from up to "
            f"{ground_tuples(n_items, gap, max_len):,} ground patterns ({n_items:,} items x {gap + 1}^{max_len - 1} "
            f"gap choices; at most {MAX_GROUND_TUPLES:,}): use "
            + " or ".join(o for o in options if o)
        )
    return MiningParams(params.min_support, gap, params.max_len, params.occurrences, params.closed)


class PatternCounter:
    """Counts the patterns of encoded sequences already loaded into a DuckDB connection.

    Input (temporary tables the caller fills, ids 1..n_nodes):
      `_mine_seq(sid, pos, item)` one row per item of every sequence (pos increasing within a sequence),
      `_mine_anc(item, ancestor)` the reflexive-transitive closure of the taxonomy over every node,
      `_mine_edge(child, parent)` the taxonomy edges (only read for `closed`).
    Output: `_mine_result(key, length, support)`, one row per frequent pattern.

    Every statement goes through `_create`, `_value` and `_drop`, and every type through `key_types`,
    `word_type` and `small_type`: another engine (pylogmine.engines.spark_counting) runs the same SQL by
    overriding those alone.
    """

    #: the key types by the widest key each holds, narrowest first
    key_types: tuple[tuple[int, str], ...] = ((64, "ubigint"), (128, "uhugeint"))
    #: a key too wide for every key type: written as text (TEXT_KEY) if True, refused if False
    text_past_widest = False
    #: a bitmap word and a count
    word_type = "ubigint"
    #: a sequence's rank and a block number
    small_type = "uinteger"

    def __init__(self, con: duckdb.DuckDBPyConnection, n_nodes: int, params: MiningParams,
                 key_type: str | None = None) -> None:
        """`key_type` forces one of `key_types`' names or TEXT_KEY (to decode the keys another counter wrote)."""
        params.check()
        self.con = con
        self.params = params
        self.bits = max(1, n_nodes.bit_length())
        #: a text key's digits per item
        self.digits = len(str(n_nodes))
        width = self.bits * params.max_len
        fitting = [name for widest, name in self.key_types if width <= widest]
        if key_type is not None:
            if key_type not in (TEXT_KEY, *fitting):
                raise OptionError(f"key type {key_type!r} does not hold {params.max_len} items of {self.bits} bits")
            fitting = [key_type]
        if not fitting and self.text_past_widest:
            fitting = [TEXT_KEY]
        if not fitting:
            widest = self.key_types[-1][0]
            raise OptionError(
                f"--max-len {params.max_len} is too long for {n_nodes:,} taxonomy nodes: a pattern is packed into "
                f"{widest} bits, {self.bits} bits an item, so --max-len can be at most {widest // self.bits}"
            )
        self.key_type = fitting[0]
        self.text = self.key_type == TEXT_KEY
        #: the type of an item where it is read as (part of) a key: the key type, or an integer for text keys
        self.item_type = "bigint" if self.text else self.key_type
        self.item_mask = (1 << self.bits) - 1
        self.stats = MiningStats(n_nodes=n_nodes)
        self._allowed_tables: set[str] = set()
        self.words = WORDS

    # -- SQL fragments: keys -------------------------------------------------------------------------------------
    def _lit(self, value: int) -> str:
        return f"{value}::{self.key_type}"

    def _key_of(self, item: str) -> str:
        """The key of a one-item pattern (`item` typed item_type)."""
        return f"lpad({item}::varchar, {self.digits}, '0')" if self.text else item

    def _key_concat(self, head: str, tail: str, tail_items: int) -> str:
        """The pattern `head` followed by `tail`, a pattern of tail_items items."""
        return f"({head} || {tail})" if self.text else f"(({head} << {tail_items * self.bits}) | {tail})"

    def _key_suffix(self, key: str, n_items: int) -> str:
        """The last n items of a pattern (its suffix of length n)."""
        if self.text:
            return f"right({key}, {n_items * self.digits})"
        return f"({key} & {self._lit((1 << (n_items * self.bits)) - 1)})"

    def _key_prefix(self, key: str, length: int, n_items: int) -> str:
        """The first n items of a pattern of `length` items."""
        if self.text:
            return f"left({key}, {n_items * self.digits})"
        return f"({key} >> {(length - n_items) * self.bits})"

    def _key_item(self, key: str, length: str, slot: str) -> str:
        """Item `slot` (0 first; SQL expressions) of a pattern of `length` items, typed item_type."""
        if self.text:
            return f"substring({key}, ({slot}) * {self.digits} + 1, {self.digits})::bigint"
        shift = f"((({length}) - 1 - ({slot})) * {self.bits})::{self.key_type}"
        return f"(({key} >> {shift}) & {self._lit(self.item_mask)})"

    def _key_replace(self, key: str, length: str, slot: str, item: str) -> str:
        """The pattern with item `slot` (0 first) replaced by `item` (typed item_type)."""
        if self.text:
            return (f"(left({key}, ({slot}) * {self.digits}) || {self._key_of(item)} || "
                    f"substring({key}, (({slot}) + 1) * {self.digits} + 1))")
        shift = f"((({length}) - 1 - ({slot})) * {self.bits})::{self.key_type}"
        return f"(({key} & ~({self._lit(self.item_mask)} << {shift})) | ({item} << {shift}))"

    # -- SQL fragments: payload ----------------------------------------------------------------------------------
    def _payload(self) -> tuple[str, str]:
        """(columns carried per row, their aggregate), for the support and the occurrence count."""
        if self.params.occurrences:
            return "cnt", f"sum(cnt)::{self.word_type} as cnt"
        words = range(self.words)
        return "w, " + ", ".join(f"b{i}" for i in words), "w, " + ", ".join(f"bit_or(b{i}) as b{i}" for i in words)

    def _total(self) -> str:
        if self.params.occurrences:
            return "sum(cnt)"
        return "sum(" + " + ".join(f"bit_count(b{i})" for i in range(self.words)) + ")"

    # -- the engine: every statement runs through these ---------------------------------------------------------
    def _create(self, name: str, query: str, steps: Steps | None = None, stage: str = "") -> None:
        """Materialise `query` as the work table `name` (one step of `stage` when `steps` counts them)."""
        sql = f"create or replace temp table {name} as {query}"
        if steps is None:
            self.con.execute(sql)
        else:
            steps.run(stage, sql)

    def _rows(self, sql: str) -> list[tuple]:
        """The rows of a (small) query."""
        return self.con.execute(sql).fetchall()

    def _value(self, sql: str) -> tuple:
        """The first row of a query."""
        return self._rows(sql)[0]

    def _drop(self, name: str) -> None:
        self.con.execute(f"drop table {name}")

    def _tracking(self, progress: Progress | None) -> AbstractContextManager[None]:
        return tracking(self.con, progress)

    def _steps(self, progress: Progress | None, totals: dict[str, int | None]) -> Steps:
        return Steps(self.con, progress, totals)

    # -- steps ---------------------------------------------------------------------------------------------------
    def run(self, progress: Progress | None = None) -> MiningStats:
        """Count every level; return the sizes. The caller reads `_mine_result`.

        `progress` (pylogmine.progress) hears of "prepare counting" (the item counts and the windows, 5 queries),
        "count length k" for k = 2..max_len (k + 1 queries: the ground tuples, one generalisation per position, the
        supports; a length ends at once when the one before it found nothing) and "closed patterns" with --closed.
        """
        started = time.perf_counter()
        p = self.params
        n_seq, n_items, longest = self._value(
            "select count(distinct sid), count(*), coalesce(max(pos) + 1, 0) from _mine_seq"
        )
        self.stats.n_sequences, self.stats.n_items = int(n_seq), int(n_items)
        p = self.params = bounded(p, int(n_items), int(longest))
        totals: dict[str, int | None] = {PREPARE: 5, **{length_stage(k): k + 1 for k in range(2, p.max_len + 1)}}
        if p.closed:
            totals[CLOSED] = 1
        steps = self._steps(progress, totals)

        with self._tracking(progress):
            self._prepare(steps)
            for k in range(2, p.max_len + 1):
                found = self._level(k, steps)
                self.stats.patterns_by_length[k] = found
                if found == 0:  # apriori: no longer pattern can be frequent
                    for rest in range(k + 1, p.max_len + 1):
                        steps.finish(length_stage(rest))
                    break
            levels = " union all ".join(
                f"select key, {k}::integer as length, support from _mine_f{k}" for k in self.stats.patterns_by_length
            )
            self._create("_mine_result", levels)
            if p.closed:
                self._keep_closed(steps)
                self.stats.patterns_by_length = {
                    int(k): int(n) for k, n in self._rows("select length, count(*) from _mine_result group by length")
                }
        self.stats.seconds = time.perf_counter() - started
        return self.stats

    def _prepare(self, steps: Steps) -> None:
        """The frequent items, their lifted classes and one row of windows per position (stage PREPARE)."""
        p, it = self.params, self.item_type
        # Longest sequences first, so the patterns they share fall into few bitmap words.
        self._create("_mine_rank", f"""
            select sid, (row_number() over (order by count(*) desc, sid) - 1)::{self.small_type} as rid
            from _mine_seq group by sid
            """, steps, PREPARE)
        if p.occurrences:
            item_counts = "select a.ancestor as key, count(*) as support from _mine_seq as s " \
                          "join _mine_anc as a on a.item = s.item group by a.ancestor"
        else:
            item_counts = "select ancestor as key, count(*) as support from (select distinct s.sid, a.ancestor " \
                          "from (select distinct sid, item from _mine_seq) as s join _mine_anc as a " \
                          "on a.item = s.item) group by ancestor"
        self._create(
            "_mine_f1",
            f"select {self._key_of(f'key::{it}')} as key, key::{it} as item, support from ({item_counts}) "
            f"where support >= {p.min_support}",
            steps, PREPARE,
        )
        self._create("_mine_fanc", f"""
            select a.item::{it} as item, a.ancestor::{it} as ancestor
            from _mine_anc as a semi join _mine_f1 as f on f.item = a.ancestor
            """, steps, PREPARE)
        self.stats.frequent_items = self._value("select count(*) from _mine_f1")[0]
        # An item whose frequent ancestors all lie above one of them, m (F(item) = F(m), m in F(item)), matches
        # exactly the frequent items m matches, so the windows carry m instead: the fine leaves of the taxonomy
        # (a turn by 37 degrees) become the class they are counted under, and far fewer distinct keys are grouped.
        # (n by a window, not a CTE joined twice: DuckDB took 40x longer over the same 21k rows that way)
        self._create("_mine_lift", """
            with n_freq as (select item, ancestor, count(*) over (partition by item) as n from _mine_fanc)
            select a.item, min(a.ancestor) as lifted
            from n_freq as a
            join (select distinct item, n from n_freq) as nm on nm.item = a.ancestor and nm.n = a.n
            group by a.item
            having count(*) = 1
            """, steps, PREPARE)

        # One row per position with the items 1..D positions later; items without a frequent ancestor are NULL
        # (they still take their place, so the gaps stay right, but no pattern can use them).
        span = (p.max_len - 1) * (p.gap + 1)
        leads = ",\n".join(f"lead(item, {d}) over w as i{d}" for d in range(1, span + 1))
        # (the rows without a first item are dropped after the window, which needs them for the gaps)
        self._create("_mine_win", f"""
            select * from (
                select r.rid, item as i0{',' if leads else ''}
                {leads}
                from (
                    select s.sid, s.pos, case when f.item is not null then coalesce(l.lifted, s.item::{it}) end as item
                    from _mine_seq as s
                    left join (select distinct item from _mine_fanc) as f on f.item = s.item::{it}
                    left join _mine_lift as l on l.item = s.item::{it}
                ) as t
                join _mine_rank as r on r.sid = t.sid
                window w as (partition by t.sid order by t.pos)
            ) as windows
            where i0 is not null
            """, steps, PREPARE)

    def _ground(self, k: int) -> str:
        """The ground k-tuples with gaps <= gamma, packed, one union branch per gap vector."""
        p = self.params
        branches = []
        for offsets in itertools.product(range(1, p.gap + 2), repeat=k - 1):
            columns = ["i0"] + [f"i{c}" for c in itertools.accumulate(offsets)]
            key = self._key_of(columns[0])
            for column in columns[1:]:
                key = self._key_concat(key, self._key_of(column), 1)
            not_null = " and ".join(f"{c} is not null" for c in columns[1:])
            if p.occurrences:
                branches.append(f"select {key} as key from _mine_win where {not_null}")
            else:
                branches.append(f"select {key} as key, rid from _mine_win where {not_null}")
        tuples = "\nunion all\n".join(branches)
        if p.occurrences:
            return f"select key, count(*)::{self.word_type} as cnt from ({tuples}) group by key"
        block_shift = 6 + (self.words - 1).bit_length()
        words = ", ".join(
            f"bit_or(case when (rid >> 6) & {self.words - 1} = {i} then 1::{self.word_type} << (rid & 63) "
            f"else 0::{self.word_type} end)"
            f" as b{i}"
            for i in range(self.words)
        )
        return f"select key, (rid >> {block_shift})::{self.small_type} as w, {words} from ({tuples}) group by key, w"

    def _allowed(self, m: int) -> str:
        """A table mapping a window of m items whose first is still ground to the frequent patterns it can become.

        Row (from_key, to_key): to_key is a frequent pattern of length m and from_key the same pattern with its first
        item replaced by a descendant (or itself). Generalising a position by joining this table only produces
        rows whose window is frequent, instead of producing every ancestor and filtering afterwards.
        """
        name = f"_mine_allow{m}"
        if name not in self._allowed_tables:
            if m == 1:
                self._create(name, f"select {self._key_of('item')} as from_key, {self._key_of('ancestor')} as to_key "
                                   "from _mine_fanc")
            else:
                from_key = self._key_concat(self._key_of("a.item"), self._key_suffix("f.key", m - 1), m - 1)
                self._create(
                    name,
                    f"""
                    select {from_key} as from_key, f.key as to_key
                    from _mine_f{m} as f
                    join _mine_fanc as a on a.ancestor = {self._key_item('f.key', str(m), '0')}
                    """
                )
            self._allowed_tables.add(name)
        return name

    def _generalise(self, source: str, k: int, j: int) -> str:
        """Replace position j (1-based) of every row by each ancestor that keeps the row's apriori window frequent.

        The window is the suffix j..k (which must be a frequent pattern once position j is general) or, for j = 1,
        the prefix 1..k-1 (the suffix 2..k was checked one step earlier).
        """
        carried, aggregate = self._payload()
        if j > 1:  # the suffix j..k (j = k: the item alone), after the k - m items before it
            m = k - j + 1
            window = self._key_suffix("c.key", m)
            key = self._key_concat(self._key_prefix("c.key", k, k - m), "a.to_key", m)
        else:  # the prefix 1..k-1 (k = 2: the first item alone), before the last item
            m = max(k - 1, 1)
            window = self._key_prefix("c.key", k, m)
            key = self._key_concat("a.to_key", self._key_suffix("c.key", 1), 1)
        columns = ", ".join(f"c.{c.strip()}" for c in carried.split(","))
        expanded = (
            f"select {key} as key, {columns} "
            f"from {source} as c join {self._allowed(m)} as a on a.from_key = {window}"
        )
        return f"select key, {aggregate} from ({expanded}) group by all"

    def _level(self, k: int, steps: Steps) -> int:
        stage = length_stage(k)
        current = f"_mine_g{k}_{k}"  # the level's rows with positions k+1.. generalised (none yet)
        self._create(current, self._ground(k), steps, stage)
        for j in range(k, 1, -1):
            self._create(f"_mine_g{k}_{j - 1}", self._generalise(current, k, j), steps, stage)
            self._drop(current)
            current = f"_mine_g{k}_{j - 1}"
        self._create(
            f"_mine_f{k}",
            f"""
            select key, {self._total()}::{self.word_type} as support
            from ({self._generalise(current, k, 1)})
            group by key
            having {self._total()} >= {self.params.min_support}
            """,
            steps, stage,
        )
        self._drop(current)
        return int(self._value(f"select count(*) from _mine_f{k}")[0])

    def _keep_closed(self, steps: Steps) -> None:
        """Drop a pattern when replacing one of its items by a child gives a pattern with the same support.

        A descendant further down with the same support implies a child on its path with the same support
        (supports only shrink downwards), so children are enough.
        """
        self._create(
            "_mine_result",
            f"""
            with positions as (
                select r.key, r.length, r.support, unnest(range(r.length)) as slot
                from _mine_result as r
            ),
            specialised as (
                select
                    p.key,
                    {self._key_replace('p.key', 'p.length', 'p.slot', f'e.child::{self.item_type}')} as child_key,
                    p.support,
                from positions as p
                join _mine_edge as e
                    on e.parent::{self.item_type} = {self._key_item('p.key', 'p.length', 'p.slot')}
            ),
            not_closed as (
                select distinct s.key
                from specialised as s
                join _mine_result as r on r.key = s.child_key and r.support = s.support
            )
            select r.* from _mine_result as r anti join not_closed as n on n.key = r.key
            """,
            steps, CLOSED,
        )

    def decoded(self, names_table: str = "_mine_node") -> str:
        """SQL giving (pattern, length, support, items) for `_mine_result`; names_table has (id, name)."""
        return f"""
            with slots as (
                select key, length, support, unnest(range(length)) as slot from _mine_result
            ),
            named as (
                select s.key, s.length, s.support, s.slot, n.name
                from slots as s
                join {names_table} as n
                    on n.id::{self.item_type} = {self._key_item('s.key', 's.length', 's.slot')}
            )
            select
                string_agg(name, ' ' order by slot) as pattern,
                any_value(length) as length,
                any_value(support) as support,
                list(name order by slot) as items,
            from named
            group by key
        """
