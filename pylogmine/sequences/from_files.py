"""File mode: count the patterns of a LASH/DESQ .seq/.tax pair, without a pylogmine database.

The files are read into a private in-memory DuckDB, the taxonomy closure comes from the same view file the database
uses (sql/sequences/taxonomy_closure.sql, over the file's edges), and the engine counts.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import duckdb
import numpy as np

from ..progress import Progress, Steps, tracking
from .counting import DECODE, LOAD, MiningParams, MiningStats, PatternCounter
from .formats import READ_TAXONOMY, Vocabulary, read_sequences, read_taxonomy, write_patterns
from .session import closure_sql, mining_connection

if TYPE_CHECKING:
    import pandas as pd


@dataclass
class MiningOutput:
    """The frequent patterns (pattern, length, support), sorted by support desc then pattern, and run sizes.

    The rows are plain tuples so the command line writes them without loading pandas (a third of its start-up);
    `patterns` gives them as a DataFrame.
    """

    rows: list[tuple[str, int, int]]
    stats: MiningStats

    @property
    def patterns(self) -> "pd.DataFrame":
        import pandas as pd

        frame = pd.DataFrame(self.rows, columns=["pattern", "length", "support"])
        return frame.astype({"length": "int64", "support": "int64"})

    def write(self, out: str | Path) -> int:
        """Write `items<TAB>support` lines, the LASH/DESQ output format; return how many."""
        return write_patterns(((pattern, support) for pattern, _, support in self.rows), out)


def load_files(con: duckdb.DuckDBPyConnection, sequences: str | Path, taxonomy: str | Path,
               progress: Progress | None = None) -> tuple[int, int]:
    """Fill the engine's input tables from the two files; return (number of nodes, number of sequences).

    `progress` hears of READ_SEQUENCES (lines), READ_TAXONOMY (one step) and LOAD (the engine's 4 tables)."""
    vocabulary = Vocabulary()
    seqs = read_sequences(sequences, vocabulary, progress)
    steps = Steps(con, progress, {READ_TAXONOMY: 1, LOAD: 4})
    tax = read_taxonomy(taxonomy, vocabulary)
    steps.advance(READ_TAXONOMY)
    nodes = {"id": np.arange(1, len(vocabulary.ids) + 1, dtype=np.uint32),
             "name": np.asarray(vocabulary.names, dtype=object)}
    for name, columns in (("_seq_arrays", {"sid": seqs.sid, "pos": seqs.pos, "item": seqs.item}),
                          ("_edge_arrays", {"child": tax.child, "parent": tax.parent}),
                          ("_node_arrays", nodes)):
        con.register(name, columns)
    steps.run(LOAD, "create or replace temp table _mine_seq as select sid, pos, item from _seq_arrays")
    steps.run(LOAD, "create or replace temp table _mine_edge as select child, parent from _edge_arrays")
    steps.run(LOAD, "create or replace temp table _mine_node as select id, name::varchar as name from _node_arrays")
    for name in ("_seq_arrays", "_edge_arrays", "_node_arrays"):
        con.unregister(name)
    steps.run(LOAD, f"""
        create or replace temp table _mine_anc as
        select item, ancestor from ({closure_sql('_mine_edge')})
        union
        select id, id from _mine_node
        """)
    return len(vocabulary.ids), seqs.n_sequences


def mine_files(
    sequences: str | Path,
    taxonomy: str | Path,
    params: MiningParams,
    threads: int | None = None,
    progress: Progress | None = None,
) -> MiningOutput:
    """Count every frequent generalised pattern of a .seq file over a .tax taxonomy.

    `progress(stage, done, total)` (pylogmine.progress) hears of reading and loading the files (load_files),
    the counting's stages (PatternCounter.run) and DECODE (the patterns as text, sorted)."""
    params.check()
    with mining_connection(threads=threads) as con, tracking(con, progress):
        n_nodes, n_sequences = load_files(con, sequences, taxonomy, progress)
        counter = PatternCounter(con, n_nodes, params)
        stats = counter.run(progress)
        # empty lines are sequences too, though they have no rows in _mine_seq
        stats.n_sequences = n_sequences
        decode = Steps(con, progress, {DECODE: 1})
        rows = decode.run(
            DECODE, f"select pattern, length, support from ({counter.decoded()}) order by support desc, pattern"
        ).fetchall()
    return MiningOutput(rows, stats)
