"""DuckDB's hash() of a row of values, in Python, so another engine can draw the same pseudo-random numbers.

The perception views draw whether an object's team, number or velocity reaches an observer from
hash(seed, log, show, observer, object, what) / 2^64 (sql/macros/perception.sql). Spark has no such function (its
hash() is a 32-bit Murmur3 of other bytes), so the Spark dialect calls this one as a Python UDF
(pylogmine.engines.spark registers it), told each argument's Spark type (an array of typeof()), which the templates keep equal to
DuckDB's: an integer of up to 32 bits, a BIGINT, a string, a boolean or a double (never an ENUM, which DuckDB hashes
by its index: the templates write the index).

After DuckDB's src/common/types/hash.cpp and vector_hash.cpp: an integer is MurmurHash64 of its unsigned bits (32
for INTEGER and narrower, 64 for BIGINT), a string the Murmur-style mix of its UTF-8 bytes in little-endian 8-byte
blocks, NULL a constant, and the columns combine left to right. `check()` compares this port with the installed
DuckDB, so a DuckDB that changed its hash is an error, not a different draw.
"""

from __future__ import annotations

import math
import struct
from functools import lru_cache
from typing import TYPE_CHECKING, Any, Optional, Sequence

if TYPE_CHECKING:
    import numpy as np
    import pandas as pd

_MASK = (1 << 64) - 1
_MUL = 0xD6E8FEB86659FD93
_NULL_HASH = 0xBF58476D1CE4E5B9
#: Spark's typeof() names of the types hashed as a 32-bit integer
_INT32 = ("tinyint", "smallint", "int")


@lru_cache(maxsize=1 << 16)
def murmur64(x: int) -> int:
    """(Cached: a view hashes the same cycles, numbers and sides over and over, one Python call per row.)"""
    x ^= x >> 32
    x = (x * _MUL) & _MASK
    x ^= x >> 32
    x = (x * _MUL) & _MASK
    return x ^ (x >> 32)


def hash_bytes(data: bytes) -> int:
    """DuckDB's hash of a string's bytes."""
    h = 0xE17A1465 ^ ((len(data) * 0xC6A4A7935BD1E995) & _MASK)
    for start in range(0, len(data), 8):
        h ^= int.from_bytes(data[start:start + 8], "little")  # the last block zero-padded
        h = (h * _MUL) & _MASK
    return murmur64(h)


@lru_cache(maxsize=1 << 12)
def hash_text(text: str) -> int:
    """DuckDB's hash of a string (cached: the same match ids and object names come on every row)."""
    return hash_bytes(text.encode("utf-8"))


def hash_value(kind: str, value: Any) -> int:
    """DuckDB's hash of one value whose Spark type name (typeof()) is `kind`."""
    if value is None:
        return _NULL_HASH
    if kind == "string":
        return hash_text(str(value))
    if kind in _INT32 or kind == "boolean":
        return murmur64(int(value) & 0xFFFFFFFF)
    if kind == "bigint":
        return murmur64(int(value) & _MASK)
    if kind == "double":
        value = 0.0 if value == 0 else float("nan") if math.isnan(value) else float(value)
        return murmur64(struct.unpack("<Q", struct.pack("<d", value))[0])
    raise ValueError(f"hash() of a {kind}: not hashed as DuckDB does (integers, strings, booleans, doubles only)")


def duckdb_hash(kinds: Sequence[str], *values: Any) -> int:
    """DuckDB's hash(v1, v2, ...): `kinds` names the values' types (Spark's typeof())."""
    names = list(kinds)
    if len(names) != len(values):
        raise ValueError(f"hash(): {len(values)} values but the types {', '.join(names)}")
    h: Optional[int] = None
    for kind, value in zip(names, values):
        v = hash_value(kind, value)
        if h is None:
            h = v
        else:
            h ^= h >> 32
            h = ((h * _MUL) & _MASK) ^ v
    if h is None:
        raise ValueError("hash() of no values")
    return h


def _murmur_array(x: "np.ndarray") -> "np.ndarray":
    import numpy as np

    mul = np.uint64(_MUL)
    with np.errstate(over="ignore"):  # the products wrap modulo 2^64, as DuckDB's do
        x = x ^ (x >> np.uint64(32))
        x = x * mul
        x = x ^ (x >> np.uint64(32))
        x = x * mul
        return x ^ (x >> np.uint64(32))


def _hash_column(kind: str, column: "pd.Series") -> "np.ndarray":
    """DuckDB's hash of each value of one column (as a Spark pandas UDF gets it: integers with NULLs as floats)."""
    import numpy as np
    import pandas as pd

    nulls = column.isna().to_numpy()
    if kind == "string":
        codes, uniques = pd.factorize(column)
        hashes = np.array([hash_text(str(u)) for u in uniques] + [_NULL_HASH], dtype=np.uint64)
        return hashes[codes]  # code -1 (NULL) takes the last
    if kind in _INT32 or kind == "boolean" or kind == "bigint":
        if kind == "bigint" and column.dtype.kind == "f" and (column.abs() > 2**53).any():
            raise ValueError("hash() of a BIGINT column with NULLs and values past 2^53: exact only up to 2^53")
        ints = column.astype(object).where(~nulls, 0).astype(np.int64).to_numpy()
        bits = ints.view(np.uint64) if kind == "bigint" else ints.astype(np.uint64) & np.uint64(0xFFFFFFFF)
        hashed = _murmur_array(bits)
    elif kind == "double":
        values = column.to_numpy(dtype=np.float64, na_value=0.0)
        values = np.where(values == 0, 0.0, np.where(np.isnan(values), np.nan, values))
        hashed = _murmur_array(values.view(np.uint64))
    else:
        raise ValueError(f"hash() of a {kind}: not hashed as DuckDB does (integers, strings, booleans, doubles only)")
    hashed[nulls] = np.uint64(_NULL_HASH)
    return hashed


def duckdb_hash_columns(kinds: Sequence[str], *columns: "pd.Series") -> "np.ndarray":
    """duckdb_hash of each row of the columns at once (a Spark pandas UDF's batch): uint64s."""
    import numpy as np

    if len(kinds) != len(columns):
        raise ValueError(f"hash(): {len(columns)} values but the types {', '.join(kinds)}")
    if not columns:
        raise ValueError("hash() of no values")
    h = _hash_column(kinds[0], columns[0])
    with np.errstate(over="ignore"):
        for kind, column in zip(kinds[1:], columns[1:]):
            h = ((h ^ (h >> np.uint64(32))) * np.uint64(_MUL)) ^ _hash_column(kind, column)
    return h


#: values whose hash the port must give as the installed DuckDB does (each kind, NULL, a negative INTEGER, strings
#: around the 8- and 12-byte boundaries of DuckDB's inlined strings, a non-ASCII one): DuckDB's SQL, the Spark
#: types comma-separated, the values
CHECKS: tuple[tuple[str, str, tuple[Any, ...]], ...] = (
    ("1::integer, NULL::integer, -7::integer", "int,int,int", (1, None, -7)),
    ("-7::bigint, 9007199254740993::bigint", "bigint,bigint", (-7, 9007199254740993)),
    ("'', 'l', 'abcdefgh', 'abcdefghijkl', 'abcdefghijklm'", "string,string,string,string,string",
     ("", "l", "abcdefgh", "abcdefghijkl", "abcdefghijklm")),
    ("'20200428141309-HELIOS_base_2-vs-null', 'ü→ß'", "string,string", ("20200428141309-HELIOS_base_2-vs-null", "ü→ß")),
    ("true, false, -0.0::double, 1.5::double", "boolean,boolean,double,double", (True, False, -0.0, 1.5)),
    ("17::tinyint, -3::smallint, 'x'", "tinyint,smallint,string", (17, -3, "x")),
)


def check() -> None:
    """Raise if the installed DuckDB hashes any of CHECKS otherwise than this port (both its forms)."""
    import duckdb
    import pandas as pd

    con = duckdb.connect()
    for sql, kinds, values in CHECKS:
        want = con.execute(f"select hash({sql})").fetchone()[0]
        got = duckdb_hash(kinds.split(","), *values)
        if want == got:  # and the batch form, on the row as one-row columns
            got = int(duckdb_hash_columns(kinds.split(","), *(pd.Series([v]) for v in values))[0])
        if want != got:
            raise RuntimeError(
                f"DuckDB {duckdb.__version__} hashes ({sql}) to {want}, pylogmine's port to {got}: the perception "
                "draws on another engine would differ"
            )
