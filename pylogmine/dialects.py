"""SQL dialects: the views are written for DuckDB, and sqlglot writes them for Spark and Trino.

sqlglot translates most of DuckDB's SQL; the few DuckDB functions it passes through by name are renamed here, in
one place, so a view ported to another engine computes what it computes in DuckDB.
"""

from __future__ import annotations

from .errors import OptionError

DIALECTS = ("duckdb", "spark", "trino")

#: DuckDB functions sqlglot 30 passes through by name, and what each target engine calls them. round_even is
#: half-to-even like the server's rint; Trino has no such rounding, so there exact ties round away from zero.
_FUNCTION_NAMES: dict[str, dict[str, str]] = {
    "spark": {"list_position": "array_position", "round_even": "bround"},
    "trino": {"list_position": "array_position", "round_even": "round"},
}

def to_dialect(sql: str, dialect: str) -> str:
    """Transpile one view's DuckDB SQL to another engine's dialect."""
    if dialect == "duckdb":
        return sql
    if dialect not in DIALECTS:
        raise OptionError(f"unknown dialect {dialect!r}; choose one of {', '.join(DIALECTS)}")
    import sqlglot
    from sqlglot import exp

    renames = _FUNCTION_NAMES.get(dialect, {})

    def rename(node: exp.Expression) -> exp.Expression:
        if isinstance(node, exp.Anonymous) and str(node.name).lower() in renames:
            node.set("this", renames[str(node.name).lower()])
        return node

    statements = sqlglot.parse(sql, read="duckdb")
    return ";\n".join(
        s.transform(rename).sql(dialect=dialect, pretty=True) for s in statements if s is not None
    )
