"""Putting datasets, taxonomies and summaries where the sql/summary views read them, and reading results.

A *run* is one dataset D (its elements in ``summary_element``), optionally a summary of it
(``summary_tuple``) and how that summary was chosen (``summary_run``). The views are keyed by ``run_id``, so
many summaries of many matches live side by side in one database and SQL users can compare them.

File mode (LASH/DESQ files, ``pylogmine score-summary`` / ``summarize --sequences``) works on an in-memory
database: the taxonomy file becomes a ``taxonomy_closure`` table with the same columns as the
``taxonomy_closure`` view of sql/sequences (item, ancestor, distance, the item itself at distance 0).
"""

from __future__ import annotations

import graphlib
from pathlib import Path
from typing import Any, Iterable

import duckdb
import numpy as np
import pandas as pd
import scipy.sparse as sp

from .. import db, views
from ..errors import InputError, NotFoundError, OptionError
from ..progress import Progress, Steps
from ..sequences import formats
from ..sequences.session import private_connection
from .select import Candidates

STAGE = "summary"
#: Progress stages: estimating a run's work, and computing its candidates (4 queries)
CHECK = "check the work"
CANDIDATES = "candidates"


def summary_view_names() -> list[str]:
    return [name for name, f in views.catalog().items() if f.stage == STAGE]


def create_summary_views(con: duckdb.DuckDBPyConnection, domain: dict[str, Any] | None = None) -> list[str]:
    """Create the sql/summary objects that this database can have, in dependency order.

    ``views.create_views`` would also create whatever they reference in other stages (the
    ``taxonomy_closure`` view over action symbols), which a file-mode database does not have: there the
    closure is a table loaded from the taxonomy file, and summary_action_window (over action_symbol) is
    left out.
    """
    names = summary_view_names()
    rendered = {name: views.render(name, domain or {}) for name in names}
    existing = {r[0] for r in con.execute("select table_name from information_schema.tables").fetchall()}
    while True:  # leave out what reads relations this database lacks (action_symbol in file mode)
        missing = [n for n, v in rendered.items() if any(r not in rendered and r not in existing for r in v.refs)]
        if not missing:
            break
        for name in missing:
            del rendered[name]
    graph = {name: [r for r in view.refs if r in rendered] for name, view in rendered.items()}
    order = list(graphlib.TopologicalSorter(graph).static_order())
    for name in order:
        view = rendered[name]
        views.check(view)
        views.create_schema(con, view)
        con.execute(views._statement(view))
    return order


def read_sequences(path: str | Path, progress: Progress | None = None) -> list[str]:
    """D's lines: one sequence per line, items separated by single spaces (formats.sequence_lines' rules)."""
    return [" ".join(items) for items in formats.read_sequence_items(path, progress)]


def read_taxonomy(path: str | Path) -> list[tuple[str, str]]:
    """``child parent`` per line, a DAG (formats.taxonomy_edges refuses cycles with their lines)."""
    return [(child, parent) for child, parent, _ in formats.taxonomy_edges(path)]


def read_summary(path: str | Path) -> list[tuple[str, int]]:
    """``items separated by spaces<TAB>count`` per line, the count a non-negative integer."""
    tuples = formats.read_patterns(path)
    if not tuples:
        raise InputError(f"{path}: the summary has no tuples")
    return tuples


def write_summary(path: str | Path, frame: pd.DataFrame) -> None:
    """One ``pattern<TAB>Freq`` line per tuple, in the order chosen (.gz to compress)."""
    formats.write_patterns(zip(frame["pattern"], (int(f) for f in frame["freq"])), path)


def windows(sequences: Iterable[str], length: int | None) -> list[str]:
    """Elements of D: each line as is (``length`` None), or every window of ``length`` consecutive items."""
    if length is None:
        return list(sequences)
    out = []
    for seq in sequences:
        items = seq.split(" ")
        out.extend(" ".join(items[i:i + length]) for i in range(len(items) - length + 1))
    return out


def summary_connection() -> duckdb.DuckDBPyConnection:
    """A private in-memory database with the summary tables: a memory limit, spill files in the system temp dir."""
    con = private_connection()
    db.migrate(con)
    return con


def file_connection(edges: Iterable[tuple[str, str]], extra_items: Iterable[str] = ()) -> duckdb.DuckDBPyConnection:
    """An in-memory database with the taxonomy closure as a table and the summary views on top."""
    con = summary_connection()
    con.execute("create table taxonomy_closure (item varchar, ancestor varchar, distance integer)")
    set_taxonomy(con, edges, extra_items)
    create_summary_views(con)
    return con


def closure_connection(closure: pd.DataFrame) -> duckdb.DuckDBPyConnection:
    """An in-memory database over a given taxonomy closure (item, ancestor, distance), e.g. a workspace's."""
    con = summary_connection()
    con.register("closure_input", closure)
    con.execute("create table taxonomy_closure as select item::varchar as item, ancestor::varchar as ancestor, "
                "distance::integer as distance from closure_input")
    con.unregister("closure_input")
    create_summary_views(con)
    return con


def set_taxonomy(con: duckdb.DuckDBPyConnection, edges: Iterable[tuple[str, str]],
                 extra_items: Iterable[str] = ()) -> None:
    """Replace the file-mode taxonomy_closure table's rows.

    The closure is sql/sequences/taxonomy_closure.sql (the database's own view file) run over the file's
    edges; items of D (or of a summary) that the taxonomy does not mention are ground symbols and get
    their distance-0 row here, so that every item generalises-or-equals itself.
    """
    con.register("edge_input", pd.DataFrame(list(edges), columns=["child", "parent"]))
    con.register("item_input", pd.DataFrame({"item": sorted(set(extra_items))}))
    con.execute("create or replace temp table taxonomy_edge as select child::varchar as child, "
                "parent::varchar as parent from edge_input")
    closure = views.render("taxonomy_closure", {}).sql
    con.execute("delete from taxonomy_closure")
    con.execute(
        f"""
        insert into taxonomy_closure
        with closure as ({closure})
        select item, ancestor, distance from closure
        union all
        select item, item, 0 from item_input
        where item not in (select item from closure)
        """
    )
    con.execute("drop table taxonomy_edge")
    con.unregister("edge_input")
    con.unregister("item_input")


#: The most (distinct element of D, position, class containing its item) rows a run may need: the posting lists that
#: measuring and integrated counting read (sql/summary/summary_posting.sql). Windows of 100 on one match need ~10^8.
MAX_POSTING_ROWS = 30_000_000
#: The most (element, generalisation) pairs the candidate enumeration may make (summary_generalisation: every
#: position replaced by itself or an ancestor, so a product over the element's items).
MAX_GENERALISATIONS = 30_000_000


def check_work(con: duckdb.DuckDBPyConnection, run_id: int, generalisations: bool,
               progress: Progress | None = None) -> None:
    """Estimate a run's work from D and the closure (one linear pass) and refuse it, with what to change, when too big.

    The posting lists bound every measure; enumerating candidates (`generalisations`) is a product per element.
    `progress` hears of CHECK (one query).
    """
    posting, general, n_ground, length = Steps(con, progress, {CHECK: 1}).run(
        CHECK,
        """
        with anc as (select item, count(*) as n from taxonomy_closure group by item),
        ground as (select seq, length from internal.summary_ground_count where run_id = ?),
        slot as (select seq, length, unnest(string_split(seq, ' ')) as item from ground),
        per_element as (
            select seq, any_value(length) as length, sum(coalesce(a.n, 1)) as posting,
                sum(ln(coalesce(a.n, 1))) as log_general
            from slot left join anc as a using (item)
            group by seq
        )
        select sum(posting), sum(exp(least(log_general, 700))), count(*), max(length) from per_element
        """,
        [run_id],
    ).fetchone()
    if not n_ground:
        return
    if posting > MAX_POSTING_ROWS:
        raise InputError(
            f"D's {n_ground:,} distinct elements of up to {length} items need {posting:,.0f} (element, position, class) "
            f"rows to be measured (at most {MAX_POSTING_ROWS:,}): use a smaller --length "
            f"(about {max(1, int(length * MAX_POSTING_ROWS / posting))})"
        )
    if generalisations and general > MAX_GENERALISATIONS:
        raise InputError(
            f"D's {n_ground:,} distinct elements generalise into about {general:,.3g} candidate patterns (at most "
            f"{MAX_GENERALISATIONS:,}): use a smaller --length, or plain top-K (--method greedy --k K without "
            "--candidates, --cost or --compare-exact), which counts only the patterns it can choose"
        )


def new_run(con: duckdb.DuckDBPyConnection, elements: Iterable[str] | None = None, **fields: Any) -> int:
    """Register a run (and its dataset D, when given); returns its id."""
    run_id = con.execute("select coalesce(max(run_id), 0) + 1 from summary_run").fetchall()[0][0]
    columns = ["run_id", *fields]
    con.execute(
        f"insert into summary_run ({', '.join(columns)}) values ({', '.join('?' * len(columns))})",
        [run_id, *fields.values()],
    )
    if elements is not None:
        frame = pd.DataFrame({"run_id": run_id, "seq": list(elements)})
        con.register("element_input", frame)
        con.execute("insert into summary_element select run_id::integer, seq from element_input")
        con.unregister("element_input")
    return run_id


def put_summary(con: duckdb.DuckDBPyConnection, run_id: int, tuples: Iterable[tuple[str, float]],
                gains: Iterable[float] | None = None) -> None:
    """Store a summary's tuples for a run (replacing any it had)."""
    tuples = list(tuples)
    gains = list(gains) if gains is not None else [None] * len(tuples)
    frame = pd.DataFrame(
        {
            "run_id": run_id,
            "tuple_id": np.arange(1, len(tuples) + 1),
            "pattern": [p for p, _ in tuples],
            "cnt": [float(c) for _, c in tuples],
            "rank": np.arange(1, len(tuples) + 1),
            "gain": gains,
        }
    )
    con.execute("delete from summary_tuple where run_id = ?", [run_id])
    con.register("tuple_input", frame)
    con.execute(
        "insert into summary_tuple select run_id::integer, tuple_id::integer, pattern, cnt, rank::integer, "
        "gain::double from tuple_input"
    )
    con.unregister("tuple_input")


def measures(con: duckdb.DuckDBPyConnection, run_id: int) -> dict[str, Any]:
    """The row of summary_measure for a run, as plain Python values."""
    row = con.execute(
        "select k, n, compactness, coverage, relative_coverage, accuracy from summary_measure where run_id = ?",
        [run_id],
    ).fetchall()
    if not row:
        raise NotFoundError(f"run {run_id} has no dataset")
    k, n, compactness, coverage, rc, acc = row[0]
    return {"compactness": float(compactness), "coverage": int(coverage), "relative_coverage": float(rc),
            "accuracy": float(acc), "k": int(k), "n": int(n)}


def candidates(
    con: duckdb.DuckDBPyConnection,
    run_id: int,
    limit: int | None = None,
    min_freq: int = 1,
    cost: str = "unit",
    progress: Progress | None = None,
) -> Candidates:
    """Candidate tuples (s, Freq(s, D)) for a run: every generalisation of D's elements with
    Freq >= min_freq, the ``limit`` most frequent (ties by pattern), with their weight matrix.
    `progress` hears of CANDIDATES (4 queries)."""
    limit_sql = "" if limit is None else f"limit {int(limit)}"
    steps = Steps(con, progress, {CANDIDATES: 4})
    # one pass over the generalisations (materialised once), then Freq per pattern, then the weights of
    # the picked patterns only: the same numbers as the summary_candidate_weight view, without its window
    steps.run(
        CANDIDATES,
        "create or replace temp table candidate_gen as "
        "select seq, freq, pattern, n_leaves from internal.summary_generalisation where run_id = ?",
        [run_id],
    )
    steps.run(
        CANDIDATES,
        f"""
        create or replace temp table candidate_pick as
        select row_number() over (order by freq desc, pattern) - 1 as col, pattern, freq, n_leaves
        from (
            select pattern, sum(freq) as freq, any_value(n_leaves) as n_leaves
            from candidate_gen
            group by pattern
            having sum(freq) >= ?
            order by freq desc, pattern
            {limit_sql}
        )
        """,
        [min_freq],
    )
    steps.run(
        CANDIDATES,
        "create or replace temp table candidate_weight as "
        "select g.seq, p.col, internal.psi_1_correct(g.freq, p.freq / p.n_leaves) as weight "
        "from candidate_gen as g inner join candidate_pick as p using (pattern)"
    )
    picked = con.execute("select pattern, freq, n_leaves from candidate_pick order by col").fetchnumpy()
    ground = con.execute(
        "select seq, freq from internal.summary_ground_count where run_id = ? order by seq", [run_id]
    ).fetchnumpy()
    n = int(ground["freq"].sum())
    con.register("ground_order", pd.DataFrame({"seq": ground["seq"], "row": np.arange(len(ground["seq"]))}))
    triples = steps.run(
        CANDIDATES,
        """
        select g.row, w.col, w.weight
        from candidate_weight as w
        inner join ground_order as g using (seq)
        where w.weight > 0
        """
    ).fetchnumpy()
    con.unregister("ground_order")
    for name in ("candidate_weight", "candidate_pick", "candidate_gen"):
        con.execute(f"drop table {name}")
    shape = (len(ground["seq"]), len(picked["pattern"]))
    weights = sp.csc_matrix(
        (triples["weight"].astype(float), (triples["row"].astype(np.int64), triples["col"].astype(np.int64))),
        shape=shape,
    )
    patterns = [str(p) for p in picked["pattern"]]
    return Candidates(
        patterns=patterns,
        freq=picked["freq"].astype(np.int64),
        n_leaves=picked["n_leaves"].astype(float),
        weights=weights,
        ground=[str(s) for s in ground["seq"]],
        ground_freq=ground["freq"].astype(np.int64),
        n=n,
        costs=pattern_costs(patterns, cost),
    )


def pattern_costs(patterns: list[str], cost: str) -> np.ndarray:
    """Cost of a tuple for the knapsack version: ``unit`` (= top-K), ``length`` (items in the pattern),
    or ``specific`` (1 + the number of items that are not ``?`` at some parameter: specific tuples say
    more and cost more)."""
    if cost == "unit":
        return np.ones(len(patterns))
    if cost == "length":
        return np.array([len(p.split(" ")) for p in patterns], dtype=float)
    if cost == "specific":
        return np.array([1 + sum("?" not in item for item in p.split(" ")) for p in patterns], dtype=float)
    raise OptionError(f"unknown cost {cost!r}: unit, length or specific")
