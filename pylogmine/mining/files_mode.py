"""File mode: count the patterns of a LASH/DESQ .seq/.tax pair, without a pylogmine database.

The files are read into a private in-memory DuckDB, the taxonomy closure comes from the same view file the database
uses (sql/sequences/taxonomy_closure.sql, over the file's edges), and the engine counts.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import duckdb
import pandas as pd

from .engine import Counter, MiningParams, MiningStats
from .files import Vocabulary, read_sequences, read_taxonomy, write_patterns
from .session import closure_sql, mining_connection


@dataclass
class MiningOutput:
    """The frequent patterns (pattern, length, support; sorted by support desc, then pattern) and run sizes."""

    patterns: pd.DataFrame
    stats: MiningStats

    def write(self, out: str | Path) -> int:
        """Write `items<TAB>support` lines, the LASH/DESQ output format; return how many."""
        return write_patterns(
            zip(self.patterns["pattern"].tolist(), self.patterns["support"].tolist()), out
        )


def load_files(con: duckdb.DuckDBPyConnection, sequences: str | Path, taxonomy: str | Path) -> tuple[int, int]:
    """Fill the engine's input tables from the two files; return (number of nodes, number of sequences)."""
    vocabulary = Vocabulary()
    seqs = read_sequences(sequences, vocabulary)
    tax = read_taxonomy(taxonomy, vocabulary)
    seq_frame = pd.DataFrame({"sid": seqs.sid, "pos": seqs.pos, "item": seqs.item})
    edge_frame = pd.DataFrame({"child": tax.child, "parent": tax.parent})
    node_frame = pd.DataFrame({"id": range(1, len(vocabulary.ids) + 1), "name": vocabulary.names})
    con.register("_seq_frame", seq_frame)
    con.register("_edge_frame", edge_frame)
    con.register("_node_frame", node_frame)
    con.execute("create or replace temp table _mine_seq as select sid::uinteger as sid, pos::uinteger as pos, "
                "item::uinteger as item from _seq_frame")
    con.execute("create or replace temp table _mine_edge as select child::uinteger as child, "
                "parent::uinteger as parent from _edge_frame")
    con.execute("create or replace temp table _mine_node as select id::uinteger as id, name from _node_frame")
    for name in ("_seq_frame", "_edge_frame", "_node_frame"):
        con.unregister(name)
    con.execute(
        f"""
        create or replace temp table _mine_anc as
        select item, ancestor from ({closure_sql('_mine_edge')})
        union
        select id, id from _mine_node
        """
    )
    return len(vocabulary.ids), seqs.n_sequences


def mine_files(
    sequences: str | Path,
    taxonomy: str | Path,
    params: MiningParams,
    threads: int | None = None,
) -> MiningOutput:
    """Count every frequent generalised pattern of a .seq file over a .tax taxonomy."""
    params.check()
    with mining_connection(threads=threads) as con:
        n_nodes, n_sequences = load_files(con, sequences, taxonomy)
        counter = Counter(con, n_nodes, params)
        stats = counter.run()
        # empty lines are sequences too, though they have no rows in _mine_seq
        stats.n_sequences = n_sequences
        frame = con.execute(
            f"select pattern, length, support from ({counter.decoded()}) order by support desc, pattern"
        ).df()
    return MiningOutput(frame, stats)
