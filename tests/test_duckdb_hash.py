"""The Python port of DuckDB's hash() (what Spark runs for the perception draws) gives DuckDB's numbers."""

from __future__ import annotations

import random

import duckdb
import pytest

from pylogmine.engines.duckdb_hash import check, duckdb_hash

#: DuckDB's type of each value kind the port takes, by Spark's typeof() name
DUCKDB_TYPES = {"tinyint": "tinyint", "smallint": "smallint", "int": "integer", "bigint": "bigint",
                "string": "varchar", "boolean": "boolean", "double": "double"}


def _value(rng: random.Random, kind: str):
    if rng.random() < 0.1:
        return None
    if kind == "string":
        return "".join(rng.choice("ab_-0é→") for _ in range(rng.randint(0, 30)))
    if kind == "boolean":
        return rng.random() < 0.5
    if kind == "double":
        return rng.choice([0.0, -0.0, 1.5, -2.25e300, rng.uniform(-1e6, 1e6)])
    bits = {"tinyint": 7, "smallint": 15, "int": 31, "bigint": 63}[kind]
    return rng.randint(-(1 << bits), (1 << bits) - 1)


def test_port_gives_duckdbs_hash_of_random_rows() -> None:
    rng = random.Random(5)
    con = duckdb.connect()
    kinds = list(DUCKDB_TYPES)
    for _ in range(300):
        row = [rng.choice(kinds) for _ in range(rng.randint(1, 8))]
        values = [_value(rng, k) for k in row]
        params = ", ".join(f"?::{DUCKDB_TYPES[k]}" for k in row)
        assert duckdb_hash(row, *values) == con.execute(f"select hash({params})", values).fetchone()[0]


def test_check_passes_on_the_installed_duckdb_and_other_types_are_refused() -> None:
    check()
    with pytest.raises(ValueError, match="hash\\(\\) of a decimal"):
        duckdb_hash(["decimal(10,2)"], 1)
    with pytest.raises(ValueError, match="2 values but the types int"):
        duckdb_hash(["int"], 1, 2)


def test_batch_form_gives_the_ports_hash_of_every_row() -> None:
    """What Spark's pandas UDF runs: whole columns at once, integers with NULLs arriving as floats, as the row port."""
    import numpy as np
    import pandas as pd

    from pylogmine.engines.duckdb_hash import duckdb_hash_columns

    rng = random.Random(9)
    kinds = list(DUCKDB_TYPES)
    for _ in range(40):
        row_kinds = [rng.choice(kinds) for _ in range(rng.randint(1, 8))]
        # (a BIGINT column with NULLs comes as floats: exact to 2^53, which the batch form checks below)
        rows = [[v >> 10 if k == "bigint" and v is not None else v for k, v in zip(row_kinds, map(
            lambda k: _value(rng, k), row_kinds))] for _ in range(50)]
        columns = [pd.Series([r[i] for r in rows]) for i in range(len(row_kinds))]
        got = duckdb_hash_columns(row_kinds, *columns)
        assert got.dtype == np.uint64
        assert [int(h) for h in got] == [duckdb_hash(row_kinds, *r) for r in rows], row_kinds
    with pytest.raises(ValueError, match="past 2\\^53"):
        duckdb_hash_columns(["bigint"], pd.Series([2.0**60, None]))
