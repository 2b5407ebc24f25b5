"""SQL dialects: the views are written for DuckDB; one class per engine writes them for that engine.

After splink's dialect classes: a `Dialect` knows its sqlglot name, the DuckDB functions it renames, and the AST
rewrites that keep a view's meaning where sqlglot's own translation would change it (Spark's arrays are 0-based
under `[]`, `array_position` answers 0 for "absent", `collect_list` drops NULLs and has no order, there is no ASOF
join, ...). A construct with no faithful translation is refused with a ViewError that names the view and the
construct; a translation that would silently compute something else is a bug.

The templates stay DuckDB-first. Reading conventions make them translatable without types: `len(x)` is the
length of a list (DuckDB also accepts a string there; write `length(s)` for strings); a list of structs that
list_sort or list_grade_up orders is built in the call (struct_pack in list_transform, list() or a literal), so the
rewrite sees the fields whose NULLs Spark would sort first; hash() takes integers, strings, booleans and doubles,
never an ENUM (DuckDB hashes an ENUM by its index: write the index).

Spark is checked against DuckDB row for row (tests marked `spark`); Trino's rewrites follow its documentation and
are not run against an engine here.
"""

from __future__ import annotations

from typing import Callable, ClassVar, Optional

import sqlglot
from sqlglot import exp
from sqlglot.dialects.duckdb import DuckDB
from sqlglot.errors import ErrorLevel, ParseError, UnsupportedError

from .errors import ViewError


class _Reader(DuckDB):
    """DuckDB as the templates are written: `len(x)` is a list's length (the only use the templates make of it)."""

    class Parser(DuckDB.Parser):
        FUNCTIONS = {
            **DuckDB.Parser.FUNCTIONS,
            "LEN": lambda args: exp.ArraySize(this=args[0]),
        }


Rule = Callable[[exp.Expression], Optional[exp.Expression]]


def _post_order(tree: exp.Expression, rule: Rule) -> exp.Expression:
    """Apply `rule` to every node, children before parents, so a rewrite embeds already rewritten children.

    (sqlglot's own transform is pre-order and does not descend into a node it replaced.)
    """
    root = tree
    for node in reversed(list(tree.dfs())):
        new = rule(node)
        if new is None or new is node:
            continue
        if node is root:
            root = new
        else:
            node.replace(new)
    return root


def _template(sql: str, read: str, **nodes: exp.Expression) -> exp.Expression:
    """Parse a snippet in the target dialect and put copies of `nodes` where columns named __<name>__ stand."""
    tree = sqlglot.parse_one(sql, read=read)
    for column in list(tree.find_all(exp.Column)):
        key = column.name
        if column.table == "" and key.startswith("__") and key.endswith("__") and key[2:-2] in nodes:
            column.replace(nodes[key[2:-2]].copy())
    return tree


def _int_literal(node: exp.Expression) -> Optional[int]:
    if isinstance(node, exp.Literal) and not node.is_string:
        try:
            return int(node.this)
        except ValueError:
            return None
    if isinstance(node, exp.Neg):
        inner = _int_literal(node.this)
        return None if inner is None else -inner
    return None


class Dialect:
    """One engine's SQL: renames, rewrites and refusals applied to a view's DuckDB syntax tree."""

    name: ClassVar[str] = "duckdb"
    #: sqlglot's name for the engine
    sqlglot_name: ClassVar[str] = "duckdb"
    #: DuckDB functions sqlglot passes through by name, and what this engine calls them
    renames: ClassVar[dict[str, str]] = {}

    def translate(self, sql: str, view: str = "query") -> str:
        """The view's DuckDB SQL in this engine's dialect; a ViewError names what cannot be carried over."""
        try:
            statements = [s for s in sqlglot.parse(sql, read=_Reader) if s is not None]
        except ParseError as error:
            raise ViewError(f"view {view} does not parse: {str(error).splitlines()[0]}") from error
        out = []
        for statement in statements:
            special = self.statement(statement, view)
            if special is not None:
                out.append(special)
                continue
            try:
                tree = self.rewrite_tree(statement, view)
                out.append(tree.sql(dialect=self.sqlglot_name, pretty=True, unsupported_level=ErrorLevel.RAISE))
            except UnsupportedError as error:  # from a rewrite or from sqlglot's generator: refused, not changed
                raise self.refuse(view, str(error).splitlines()[0]) from error
        return ";\n".join(out)

    def statement(self, statement: exp.Expression, view: str) -> Optional[str]:
        """A whole statement this engine writes its own way (a macro, say), or None to rewrite node by node."""
        return None

    def rewrite_tree(self, tree: exp.Expression, view: str) -> exp.Expression:
        """Every node rewritten, children first; what a rewrite must know of the DuckDB tree is noted before."""
        for node in tree.walk():
            self.note(node)
        return _post_order(tree, lambda node: self.rewrite(node, view))

    def note(self, node: exp.Expression) -> None:
        """Record in node.meta what the DuckDB form says and the rewritten children no longer show."""

    def rewrite(self, node: exp.Expression, view: str) -> Optional[exp.Expression]:
        """The node as this engine must read it, or None to keep it."""
        if isinstance(node, exp.Anonymous) and str(node.name).lower() in self.renames:
            return exp.Anonymous(this=self.renames[str(node.name).lower()], expressions=list(node.expressions))
        return None

    def refuse(self, view: str, construct: str) -> ViewError:
        return ViewError(f"view {view} cannot be written for {self.name}: {construct}")


class DuckDBDialect(Dialect):
    """The templates' own dialect: the SQL is returned as rendered."""

    def translate(self, sql: str, view: str = "query") -> str:
        return sql


class _PortableDialect(Dialect):
    """Rewrites Spark and Trino share: both lack ASOF joins, DuckDB's 1-based `[]` on a column index, HUGEINT and
    the `[not] materialized` hint of a CTE."""

    #: the function that reads a list element by a 1-based index, NULL when out of range
    element_at: ClassVar[str] = "ELEMENT_AT"
    #: a join on the integers __s__ .. __e__ - 1 as a one-column table {alias}, DuckDB's `, range(s, e) as u(i)`
    lateral_template: ClassVar[str] = ""

    def rewrite(self, node: exp.Expression, view: str) -> Optional[exp.Expression]:
        renamed = super().rewrite(node, view)
        if renamed is not None:
            return renamed
        if isinstance(node, exp.Anonymous) and str(node.name).lower() == "list_position":
            return self._list_position(node, view)
        if isinstance(node, exp.Bracket):
            return self._subscript(node, view)
        if isinstance(node, exp.ArraySlice):
            return self._slice(node, view)
        if isinstance(node, exp.DataType):
            return self._type(node, view)
        if isinstance(node, exp.Select) and any(_is_asof(j) for j in node.args.get("joins") or []):
            return _asof_join(node, view, self)
        if isinstance(node, exp.Star) and node.args.get("replace"):
            raise self.refuse(view, "* replace (...) (write * exclude (c), <expression> as c)")
        if isinstance(node, exp.With) and node.args.get("recursive"):
            return self._recursive(node, view)
        if isinstance(node, exp.CTE) and node.args.get("materialized") is not None:
            # DuckDB's `as not materialized` (inline an import CTE read twice, do not copy it) is a hint only
            plain = node.copy()
            plain.set("materialized", None)
            return plain
        if isinstance(node, exp.Join) and _lateral_range(node) is not None:
            return self._lateral_range(node, view)
        return None

    def _list_position(self, node: exp.Anonymous, view: str) -> exp.Expression:
        # array_position answers 0 where DuckDB's list_position answers NULL; it never matches a NULL element
        if len(node.expressions) != 2:
            raise self.refuse(view, "list_position takes a list and a value")
        if isinstance(node.expressions[1], exp.Null):
            raise self.refuse(view, "list_position(l, NULL) finds NULL elements in DuckDB only")
        return _template(
            "select nullif(array_position(__l__, __x__), 0)", self.sqlglot_name,
            l=node.expressions[0], x=node.expressions[1],
        ).selects[0]

    def _subscript(self, node: exp.Bracket, view: str) -> Optional[exp.Expression]:
        if len(node.expressions) != 1 or isinstance(node.expressions[0], exp.Slice):
            raise self.refuse(view, f"the subscript {node.sql('duckdb')} (a slice or several indices)")
        index = node.expressions[0]
        if isinstance(index, exp.Literal) and index.is_string:
            return None  # a struct field or a map key: no index arithmetic involved
        if _int_literal(index) == 0:
            return exp.Null()  # DuckDB's l[0] is NULL
        if _int_literal(index) is None:
            # element_at takes an INT (a BIGINT index is a type error in Spark)
            index = exp.cast(exp.Nullif(this=index.copy(), expression=exp.Literal.number(0)), "INT")
        # element_at is 1-based, counts negative indices from the end and (the try_ form) answers NULL out of
        # range, as DuckDB's [] does; sqlglot shifts only literal indices for 0-based engines
        return exp.Anonymous(this=self.element_at, expressions=[node.this.copy(), index])

    def _slice(self, node: exp.ArraySlice, view: str) -> exp.Expression:
        start, end = node.args.get("start"), node.args.get("end")
        if start is None or end is None or node.args.get("step") is not None:
            raise self.refuse(view, "list_slice needs a start and an end and no step")
        if (_int_literal(start) or 1) < 1 or (_int_literal(end) or 1) < 0:
            raise self.refuse(view, "list_slice with an index counted from the end")
        # DuckDB's list_slice(l, b, e) is inclusive of both ends; slice() takes a start and a length
        return _template(
            "select slice(__l__, __b__, greatest(__e__ - __b__ + 1, 0))", self.sqlglot_name,
            l=node.this, b=start, e=end,
        ).selects[0]

    def _type(self, node: exp.DataType, view: str) -> Optional[exp.Expression]:
        if node.this == exp.DataType.Type.INT128:
            return exp.DataType.build("DECIMAL(38, 0)")
        if node.this in (exp.DataType.Type.UINT128, exp.DataType.Type.UBIGINT, exp.DataType.Type.UINT):
            raise self.refuse(view, f"the unsigned type {node.sql('duckdb')}")
        return None

    def _recursive(self, node: exp.With, view: str) -> Optional[exp.Expression]:
        changed = False
        kept = []
        for cte in node.expressions:
            body = cte.this
            if (
                isinstance(body, exp.Select)
                and len(body.expressions) == 1
                and isinstance(body.expressions[0], exp.Star)
                and isinstance(body.args.get("from_"), exp.From)
                and isinstance(body.args["from_"].this, exp.Table)
                and body.args["from_"].this.name == cte.alias
                and not body.args.get("joins")
                and not body.args.get("where")
            ):
                # `x as (select * from x)` imports the relation x; under RECURSIVE other engines read it as a
                # self-reference. Dropping the CTE lets the name resolve to the relation itself: the same rows.
                changed = True
                continue
            if isinstance(body, exp.Union) and body.args.get("distinct") and _references(body, cte.alias):
                raise self.refuse(
                    view, f"recursive CTE {cte.alias} unions with UNION (DISTINCT); write UNION ALL"
                )
            kept.append(cte)
        if not changed:
            return None
        new = node.copy()
        new.set("expressions", [c.copy() for c in kept])
        return new

    def _lateral_range(self, node: exp.Join, view: str) -> exp.Expression:
        series, alias = _lateral_range(node)
        start = series.args.get("start") or exp.Literal.number(0)
        end = series.args.get("end")
        if series.args.get("step") is not None or not series.args.get("is_end_exclusive"):
            raise self.refuse(view, f"the table function {series.sql('duckdb')} (only range(a, b) is translated)")
        return self.lateral_series(start, end, alias)

    def lateral_series(self, start: exp.Expression, end: exp.Expression, alias: exp.TableAlias) -> exp.Expression:
        # sequence(a, b) is inclusive and counts down when b < a: guard the empty range
        sql = self.lateral_template.format(alias=alias.sql(self.sqlglot_name))
        return _template(sql, self.sqlglot_name, s=start, e=end).args["joins"][0]


def _element_fields(array: exp.Expression) -> Optional[list[str]]:
    """The field names of a list's struct elements where the DuckDB expression builds them in view (struct_pack in
    list_transform's lambda, in list(), or in a list literal); None for a list whose elements it does not show."""
    node = array.this if isinstance(array, exp.Filter) else array
    if isinstance(node, exp.ArrayAgg):
        element = node.this.this if isinstance(node.this, exp.Order) else node.this
    elif isinstance(node, exp.Transform) and isinstance(node.expression, exp.Lambda):
        element = node.expression.this
    elif isinstance(node, exp.Array) and node.expressions:
        element = node.expressions[0]
    else:
        return None
    if not isinstance(element, exp.Struct):
        return None
    names = []
    for field in element.expressions:
        if isinstance(field, exp.PropertyEQ):
            names.append(field.this.name)
        elif isinstance(field, exp.Alias):
            names.append(field.alias)
        else:
            return None
    return names


def _sort_key(var: str, fields: Optional[list[str]]) -> str:
    """named_struct fields that order like DuckDB's ascending sort of `var`: NULLs last, an element's and (for
    structs) each field's: Spark puts a NULL struct field first."""
    parts = [f"'n', {var} is null"]
    if fields is None:
        parts.append(f"'k', {var}")
    for i, name in enumerate(fields or []):
        ref = f"{var}.`{name.replace('`', '``')}`"
        parts.append(f"'n{i}', {ref} is null, 'k{i}', {ref}")
    return ", ".join(parts)


def _lambda_params(node: exp.Expression) -> list[str]:
    """The parameter names of a list function's lambda (list_transform, list_filter), empty without one."""
    lam = node.args.get("expression")
    return [p.name for p in lam.expressions] if isinstance(lam, exp.Lambda) else []


def _variable_uses(body: exp.Expression, name: str) -> list[exp.Identifier]:
    """The references to the lambda variable `name` in a lambda body: not field names (e.f, struct_pack's f :=)."""
    uses = []
    for ident in body.find_all(exp.Identifier):
        parent, key = ident.parent, ident.arg_key
        if ident.name != name or (isinstance(parent, exp.Dot) and key == "expression"):
            continue
        if isinstance(parent, exp.PropertyEQ) and key == "this":
            continue
        if isinstance(parent, exp.Lambda) and key == "expressions":
            continue
        uses.append(ident)
    return uses


def _is_function(node: exp.Expression, *names: str) -> bool:
    """A DuckDB function sqlglot passes through by name (exp.Anonymous)."""
    return isinstance(node, exp.Anonymous) and str(node.name).lower() in names


def _references(tree: exp.Expression, name: str) -> bool:
    return any(t.name == name and not t.db for t in tree.find_all(exp.Table))


def _lateral_range(node: exp.Join) -> Optional[tuple[exp.GenerateSeries, exp.TableAlias]]:
    """`, range(a, b) as u(i)` in a FROM: sqlglot reads it as a table of a GenerateSeries."""
    target = node.this
    if isinstance(target, exp.Table) and isinstance(target.this, exp.GenerateSeries):
        alias = target.args.get("alias")
        if isinstance(alias, exp.TableAlias) and len(alias.columns) == 1:
            return target.this, alias
    return None


def _conjuncts(condition: exp.Expression) -> list[exp.Expression]:
    if isinstance(condition, exp.And):
        return _conjuncts(condition.this) + _conjuncts(condition.expression)
    if isinstance(condition, exp.Paren):
        return _conjuncts(condition.this)
    return [condition]


def _is_asof(join: exp.Join) -> bool:
    return str(join.args.get("method") or "").upper() == "ASOF"


def _asof_join(select: exp.Select, view: str, dialect: Dialect) -> exp.Expression:
    """An ASOF join as an equi-join on the matched key, which every engine runs.

    `from l asof [left] join r on l.e = r.e and l.k >= r.k` picks, per row of l, the row of r with the greatest
    r.k <= l.k (one row, whichever of equal keys). Over one stream of both sides' keys, ordered by key with r's
    keys first at a tie, the running max of r's keys is that match for every key of l; r is reduced to one row per
    (e, k); then two equi-joins bring the matched r row. `>` puts l's keys first at a tie instead. `l.k <= r.k`
    and `l.k < r.k` look forward: the same stream in descending key order, and the running min.
    """
    node = select.args["joins"][0]
    if not _is_asof(node) or sum(_is_asof(j) for j in select.args["joins"]) > 1:
        raise dialect.refuse(view, "an ASOF join that is not the only and first join of its FROM")
    left = select.args["from_"].this
    right = node.this
    if not isinstance(left, exp.Table) or not isinstance(right, exp.Table) or isinstance(right.this, exp.Func):
        raise dialect.refuse(view, "an ASOF join of anything but two named relations")
    left_name, right_name = left.alias_or_name, right.alias_or_name
    if any(isinstance(e, exp.Star) for e in select.expressions) or any(
        isinstance(e, exp.Column) and isinstance(e.this, exp.Star) and e.table == right_name
        for e in select.expressions
    ):
        raise dialect.refuse(view, f"an ASOF join whose select takes * or {right_name}.*")
    side = str(node.args.get("side") or "").upper()
    if side not in ("", "LEFT"):
        raise dialect.refuse(view, f"a {side} ASOF join")

    def sides(cond: exp.Binary) -> Optional[tuple[exp.Expression, exp.Expression]]:
        a, b = cond.this, cond.expression
        tables_a = {c.table for c in a.find_all(exp.Column)}
        tables_b = {c.table for c in b.find_all(exp.Column)}
        if tables_a == {left_name} and tables_b == {right_name}:
            return a, b
        if tables_a == {right_name} and tables_b == {left_name}:
            return b, a
        return None

    equal: list[tuple[exp.Expression, exp.Expression]] = []
    inequality: Optional[tuple[exp.Expression, exp.Expression, bool]] = None
    for cond in _conjuncts(node.args["on"]):
        pair = sides(cond) if isinstance(cond, exp.Binary) else None
        if pair is None:
            raise dialect.refuse(view, f"the ASOF condition {cond.sql('duckdb')}")
        lhs, rhs = pair
        if isinstance(cond, exp.EQ):
            equal.append((lhs, rhs))
            continue
        flipped = cond.this is not lhs  # written as r.k <= l.k
        kind = type(cond)
        if flipped:
            kind = {exp.LTE: exp.GTE, exp.LT: exp.GT, exp.GTE: exp.LTE, exp.GT: exp.LT}.get(kind, kind)
        if kind not in (exp.GTE, exp.GT, exp.LTE, exp.LT) or inequality is not None:
            raise dialect.refuse(view, f"the ASOF condition {cond.sql('duckdb')} (one inequality of l.k and r.k)")
        inequality = (lhs, rhs, kind in (exp.GT, exp.LT), kind in (exp.LTE, exp.LT))
    if inequality is None:
        raise dialect.refuse(view, "an ASOF join without an inequality")
    lkey, rkey, strict, forward = inequality
    g = dialect.sqlglot_name

    def sql(e: exp.Expression) -> str:
        return e.sql(dialect=g)

    n = len(equal)
    eq_names = [f"__asof_e{i}" for i in range(n)]
    left_src, right_src = sql(left), sql(right)
    l_cols = ", ".join([f"{sql(a)} as {eq_names[i]}" for i, (a, _) in enumerate(equal)] + [f"{sql(lkey)} as __asof_k"])
    r_cols = ", ".join([f"{sql(b)} as {eq_names[i]}" for i, (_, b) in enumerate(equal)] + [f"{sql(rkey)} as __asof_k"])
    partition = f"partition by {', '.join(eq_names)} " if n else ""
    # at a tie of keys the r key (side 0) comes before the l key (side 1) for >= and <=, after it for > and <
    l_side, r_side = (0, 1) if strict else (1, 0)
    nearest, order = ("min", "__asof_k desc nulls last") if forward else ("max", "__asof_k nulls last")
    matched = (
        f"select {', '.join(eq_names + ['__asof_k'])}, __asof_match from ("
        f" select *, {nearest}(case when __asof_side = {r_side} then __asof_k end) over ({partition}"
        f"order by {order}, __asof_side rows between unbounded preceding and current row) as __asof_match from ("
        f" select distinct {l_cols}, {l_side} as __asof_side from {left_src}"
        f" union all select {r_cols}, {r_side} as __asof_side from {right_src}"
        f" ) as __asof_stream ) as __asof_ordered where __asof_side = {l_side}"
    )
    one_per_key = (
        f"select * from (select {right_name}.*, row_number() over (partition by "
        f"{', '.join([sql(b) for _, b in equal] + [sql(rkey)])} order by {sql(rkey)}) as __asof_rn "
        f"from {right_src}) as __asof_r where __asof_rn = 1"
    )
    join_side = "left " if side == "LEFT" else ""
    m_on = " and ".join(
        [f"{sql(a)} = __asof_m.{eq_names[i]}" for i, (a, _) in enumerate(equal)] + [f"{sql(lkey)} = __asof_m.__asof_k"]
    )
    r_on = " and ".join(
        [f"{right_name}.{_bare(b, right_name, dialect, view)} = __asof_m.{eq_names[i]}" for i, (_, b) in enumerate(equal)]
        + [f"{right_name}.{_bare(rkey, right_name, dialect, view)} = __asof_m.__asof_match"]
    )
    joins = sqlglot.parse_one(
        f"select 1 from {left_src} {join_side}join ({matched}) as __asof_m on {m_on} "
        f"{join_side}join ({one_per_key}) as {right_name} on {r_on}",
        read=g,
    ).args["joins"]
    # the ASOF join becomes the two joins; later joins keep their place after them
    new = select.copy()
    new.set("joins", joins + [j.copy() for j in select.args["joins"][1:]])
    return new


def _bare(key: exp.Expression, table: str, dialect: Dialect, view: str) -> str:
    """The column name of a key of the right-hand relation: the matched row is found by that column."""
    if not isinstance(key, exp.Column) or key.table != table:
        raise dialect.refuse(view, f"the ASOF key {key.sql('duckdb')} of {table} is not a plain column")
    return key.sql(dialect=dialect.sqlglot_name).split(".")[-1]


#: the Spark SQL function (a Python UDF, pylogmine.engines.spark.register_functions) that is DuckDB's hash()
SPARK_HASH = "PYLOGMINE_DUCKDB_HASH"


class SparkDialect(_PortableDialect):
    """Spark SQL (checked on Spark 4, ANSI mode on and off)."""

    name = "spark"
    sqlglot_name = "spark"
    renames: ClassVar[dict[str, str]] = {"round_even": "bround", "error": "raise_error"}
    element_at = "TRY_ELEMENT_AT"
    lateral_template = (
        "select * from t, lateral explode(if(__e__ - 1 < __s__, array(), sequence(__s__, __e__ - 1))) as {alias}"
    )

    def statement(self, statement: exp.Expression, view: str) -> Optional[str]:
        if isinstance(statement, exp.Create) and str(statement.args.get("kind") or "").upper() == "MACRO":
            return self._macro(statement, view)
        return None

    def _macro(self, statement: exp.Create, view: str) -> str:
        # A DuckDB scalar macro becomes a SQL function of the session; the macros here compute on numbers, so the
        # parameters are typed DOUBLE (a string argument is an error under ANSI, not a silent cast)
        udf = statement.this
        name = udf.this.name
        params = [p.name for p in udf.expressions]
        body = self.rewrite_tree(statement.expression.copy(), view)
        if any(isinstance(n, (exp.Select, exp.Subquery)) for n in body.walk()):
            raise self.refuse(view, f"the table macro {name}")
        text = body.sql(dialect="spark", unsupported_level=ErrorLevel.RAISE)
        return (
            f"CREATE OR REPLACE TEMPORARY FUNCTION {name}({', '.join(p + ' DOUBLE' for p in params)}) "
            f"RETURNS DOUBLE RETURN {text}"
        )

    def note(self, node: exp.Expression) -> None:
        # list_sort and list_grade_up of structs sort on each field with its NULLs last (Spark: first): the
        # rewrite needs the field names, which the DuckDB tree shows before the argument is rewritten
        if isinstance(node, exp.ArraySort):
            node.meta["element_fields"] = _element_fields(node.this)
        elif _is_function(node, "list_grade_up", "grade_up") and node.expressions:
            node.meta["element_fields"] = _element_fields(node.expressions[0])

    def rewrite(self, node: exp.Expression, view: str) -> Optional[exp.Expression]:
        done = super().rewrite(node, view)
        if done is not None:
            return done
        if isinstance(node, exp.ArraySize):
            # size(NULL) is -1 with ANSI off; array_size is NULL, as DuckDB's len
            return exp.Anonymous(this="ARRAY_SIZE", expressions=[node.this.copy()])
        if isinstance(node, exp.ArraySort):
            return self._sort(node, view)
        if _is_function(node, "list_grade_up", "grade_up"):
            return self._grade_up(node, view)
        if _is_function(node, "list_select"):
            return self._select(node, view)
        if isinstance(node, (exp.Transform, exp.ArrayFilter)) and len(_lambda_params(node)) == 2:
            return self._indexed(node, view)
        if _is_function(node, "hash"):
            return self._hash(node, view)
        if isinstance(node, exp.Filter) and isinstance(node.this, exp.ArrayAgg):
            return self._list(node.this, view, where=node.expression.this)
        if isinstance(node, exp.ArrayAgg) and not isinstance(node.parent, exp.Filter):
            return self._list(node, view)
        if isinstance(node, exp.Anonymous) and str(node.name).lower() == "product":
            return self._product(node, view)
        return None

    def _sort(self, node: exp.ArraySort, view: str) -> exp.Expression:
        asc = node.args.get("asc")
        descending = isinstance(asc, exp.Boolean) and not asc.this
        nulls_first = node.args.get("nulls_first")
        if isinstance(nulls_first, exp.Boolean) and nulls_first.this:
            raise self.refuse(view, "list_sort with NULLS FIRST")
        fields = node.meta.get("element_fields")
        if fields is not None:
            if descending:
                raise self.refuse(view, "list_sort of structs, descending (DuckDB puts a NULL field first there)")
            # structs: sort (element is null, each field is null, field, ...) keys, keep the elements
            return _template(
                f"select transform(array_sort(transform(__l__, __g -> named_struct({_sort_key('__g', fields)}, "
                "'v', __g))), __s -> __s.v)", "spark", l=node.this,
            ).selects[0]
        # DuckDB puts NULLs last either way: array_sort (ascending) and sort_array(l, false) do too
        if descending:
            return exp.Anonymous(this="SORT_ARRAY", expressions=[node.this.copy(), exp.false()])
        return exp.Anonymous(this="ARRAY_SORT", expressions=[node.this.copy()])

    def _grade_up(self, node: exp.Anonymous, view: str) -> exp.Expression:
        if len(node.expressions) != 1:
            raise self.refuse(view, "list_grade_up with an order or a NULL order (ascending, NULLs last only)")
        # the positions of the sorted elements: sort (key, position) structs; equal keys keep their positions'
        # order, as DuckDB's grade_up does, and transform's 0-based index becomes DuckDB's 1-based position
        key = _sort_key("__g", node.meta.get("element_fields"))
        return _template(
            f"select transform(array_sort(transform(__l__, (__g, __p) -> named_struct({key}, 'p', __p))), "
            "__s -> __s.p + 1)", "spark", l=node.expressions[0],
        ).selects[0]

    def _select(self, node: exp.Anonymous, view: str) -> exp.Expression:
        if len(node.expressions) != 2:
            raise self.refuse(view, "list_select takes a list and a list of indices")
        # DuckDB: NULL where an index is out of range (0 and negative ones too), an error for a NULL index, NULL
        # for a NULL list
        out = _template(
            "select case when __v__ is null then null else transform(__x__, __j -> case "
            "when __j is null then raise_error('list_select: NULLs are not allowed as indices') "
            "when __j >= 1 and __j <= array_size(__v__) then element_at(__v__, cast(__j as int)) end) end",
            "spark", v=node.expressions[0], x=node.expressions[1],
        ).selects[0]
        for size in list(out.find_all(exp.ArraySize)):  # sqlglot writes array_size as size()
            size.replace(exp.Anonymous(this="ARRAY_SIZE", expressions=[size.this]))
        return out

    def _hash(self, node: exp.Anonymous, view: str) -> exp.Expression:
        # Spark's hash() is another function; DuckDB's, ported to Python (pylogmine.engines.duckdb_hash), runs as a
        # UDF the runner registers, told each argument's type: DuckDB hashes an INTEGER and a BIGINT differently
        if not node.expressions:
            raise self.refuse(view, "hash() of no values")
        kinds = exp.Array(expressions=[exp.Anonymous(this="TYPEOF", expressions=[arg.copy()])
                                       for arg in node.expressions])
        return exp.Anonymous(this=SPARK_HASH, expressions=[kinds] + [arg.copy() for arg in node.expressions])

    def _indexed(self, node: exp.Expression, view: str) -> exp.Expression:
        # DuckDB's lambda (x, i) counts i from 1, Spark's transform and filter from 0
        new = node.copy()
        lam = new.args["expression"]
        index = lam.expressions[1].name
        for inner in lam.this.find_all(exp.Lambda):
            if index in [p.name for p in inner.expressions]:
                raise self.refuse(view, f"a lambda inside a lambda that binds the same name {index}")
        for use in _variable_uses(lam.this, index):
            use.replace(exp.Paren(this=exp.Add(this=use.copy(), expression=exp.Literal.number(1))))
        return new

    def _list(self, node: exp.ArrayAgg, view: str, where: Optional[exp.Expression] = None) -> exp.Expression:
        if node.find_ancestor(exp.Window) is not None:
            raise self.refuse(view, "list() as a window function")
        value = node.this
        keys: list[exp.Expression] = []
        if isinstance(value, exp.Order):
            for ordered in value.expressions:
                if ordered.args.get("desc") or ordered.args.get("nulls_first"):
                    raise self.refuse(view, "list(x order by k desc / nulls first)")
                keys.append(ordered.this)
            value = value.this
        if isinstance(value, exp.Distinct):
            raise self.refuse(view, "list(distinct x)")
        # collect_list drops NULLs and keeps no order: collect structs (never NULL) with the sort keys first,
        # NULL keys last as in DuckDB's default order, sort them, keep the values. A FILTER becomes a NULL struct
        # for the rows it leaves out (collect_list drops those), and no row at all gives NULL, as DuckDB's list()
        nodes = {"v": value, "w": where if where is not None else exp.true()}
        fields = []
        for i, key in enumerate(keys):
            nodes[f"k{i}"] = key
            fields.append(f"'n{i}', __k{i}__ is null, 'k{i}', __k{i}__")
        fields.append("'v', __v__")
        collected = f"collect_list(case when __w__ then named_struct({', '.join(fields)}) end)"
        if keys:
            collected = f"array_sort({collected})"
        return _template(
            f"select case when count(case when __w__ then 1 end) = 0 then null "
            f"else transform({collected}, __e -> __e.v) end",
            "spark", **nodes,
        ).selects[0]

    def _product(self, node: exp.Anonymous, view: str) -> exp.Expression:
        if node.find_ancestor(exp.Window) is not None or len(node.expressions) != 1:
            raise self.refuse(view, "product() as a window function")
        # Spark has no product aggregate: fold the collected values (collect_list skips NULLs, as product does)
        return _template(
            "select case when count(__x__) = 0 then null else "
            "aggregate(collect_list(cast(__x__ as double)), cast(1 as double), (acc, v) -> acc * v) end",
            "spark", x=node.expressions[0],
        ).selects[0]


class TrinoDialect(_PortableDialect):
    """Trino (rewrites after its documentation; not run against an engine here)."""

    name = "trino"
    sqlglot_name = "trino"
    #: round_even is half-to-even like the server's rint; Trino has no such rounding, so there exact ties round
    #: away from zero
    renames: ClassVar[dict[str, str]] = {"round_even": "round", "error": "fail"}
    lateral_template = (
        "select * from t cross join unnest(if(__e__ - 1 < __s__, array[], sequence(__s__, __e__ - 1))) as {alias}"
    )

    def statement(self, statement: exp.Expression, view: str) -> Optional[str]:
        if isinstance(statement, exp.Create) and str(statement.args.get("kind") or "").upper() == "MACRO":
            raise self.refuse(view, "a DuckDB macro")
        return None

    def rewrite(self, node: exp.Expression, view: str) -> Optional[exp.Expression]:
        done = super().rewrite(node, view)
        if done is not None:
            return done
        if isinstance(node, exp.Anonymous) and str(node.name).lower() == "product":
            raise self.refuse(view, "the product() aggregate")
        if _is_function(node, "list_grade_up", "grade_up", "list_select", "hash"):
            raise self.refuse(view, f"{node.name} (not written for Trino)")
        if isinstance(node, (exp.Transform, exp.ArrayFilter)) and len(_lambda_params(node)) == 2:
            raise self.refuse(view, "a lambda with an index (not written for Trino)")
        return None


DIALECTS: dict[str, Dialect] = {d.name: d for d in (DuckDBDialect(), SparkDialect(), TrinoDialect())}


def dialect(name: str) -> Dialect:
    """The dialect object for an engine name; a ViewError lists the known ones."""
    try:
        return DIALECTS[name]
    except KeyError:
        raise ViewError(f"unknown dialect {name!r}; choose one of {', '.join(DIALECTS)}") from None


def to_dialect(sql: str, name: str, view: str = "query") -> str:
    """Translate one view's DuckDB SQL to another engine's dialect (see Dialect.translate)."""
    return dialect(name).translate(sql, view)
