"""Materialising the feature chain: perception -> agent_view / belief -> the *_dataset views, each computed once.

Each view is computed from the already materialised one before it (a temp table of the same name shadows the view
inside DuckDB), which is what makes a full match take seconds instead of recomputing perception for every dataset.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Iterable, Optional

import duckdb

#: The views `features` materialises by default, in dependency order: the chain the learning flow reads.
FEATURE_VIEWS: tuple[str, ...] = (
    "see_event",
    "perception",
    "world_model",
    "agent_view",
    "belief_context",
    "belief",
    "action_target",
    "kick_dataset",
    "dash_dataset",
    "turn_dataset",
    "turn_neck_dataset",
    "tackle_dataset",
)


@dataclass(frozen=True)
class Materialised:
    name: str
    rows: int
    columns: int
    seconds: float
    #: process CPU seconds (all DuckDB threads): comparable across runs when other work shares the machine
    cpu_seconds: float


def materialize(
    con: duckdb.DuckDBPyConnection,
    names: Iterable[str] = FEATURE_VIEWS,
    into_schema: Optional[str] = None,
) -> list[Materialised]:
    """Compute each named view once, in the given (dependency) order, as a temp table that shadows the view.

    Later views in the chain read the earlier temp tables instead of recomputing them. With `into_schema` each
    result is also stored as a table `<schema>.<name>` in the database file. Temp tables vanish with the connection;
    the views themselves are untouched.
    """
    done: list[Materialised] = []
    catalog = con.execute("select current_database()").fetchone()[0]
    # Row order carries no meaning in these tables; not preserving it lets DuckDB write them in parallel.
    preserve = con.execute("select current_setting('preserve_insertion_order')").fetchone()[0]
    con.execute("set preserve_insertion_order = false")
    try:
        target = f'"{catalog}"."{into_schema}"' if into_schema is not None else None
        if target is not None:
            con.execute(f"create schema if not exists {target}")
        for name in names:
            start, cpu = time.perf_counter(), time.process_time()
            con.execute(f'create or replace temp table "{name}" as select * from "{catalog}".main."{name}"')
            if target is not None:
                con.execute(f'create or replace table {target}."{name}" as select * from temp."{name}"')
            seconds, cpu = time.perf_counter() - start, time.process_time() - cpu
            rows = con.execute(f'select count(*) from temp."{name}"').fetchone()[0]
            columns = len(con.execute(f'select * from temp."{name}" limit 0').description)
            done.append(Materialised(name, rows, columns, seconds, cpu))
    finally:
        con.execute(f"set preserve_insertion_order = {'true' if preserve else 'false'}")
    return done


def drop_materialised(con: duckdb.DuckDBPyConnection, names: Iterable[str]) -> None:
    """Drop the temp tables materialize() made, so the names resolve to the views again."""
    for name in names:
        con.execute(f'drop table if exists temp."{name}"')
