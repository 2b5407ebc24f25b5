"""The domain file's [symbols] and [taxonomy] sections, checked and turned into the SQL the sequence views use.

The expert writes each scale as nested partitions of the value range (numbers and class labels, pylogmine.sequences.
scales checks that they nest); the SQL of every level is generated from them, so no text of the domain file becomes
SQL. The result is what sql/sequences/*.sql read as `domain.symbols_sql`.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any, Mapping

from .scales import bin_sql, level_sql, parse_scale

#: Raw columns a symbol parameter may read (agent_action's numeric parameters).
PARAM_COLUMNS = ("p1", "p2")
#: The views build symbols from at most this many parameters (the raw schema has two numeric ones).
MAX_PARAMS = 2

_NAME = re.compile(r"^[a-z][a-z0-9_]*$")
_LABEL = re.compile(r"^[^\s']+$")


def sql_literal(text: str) -> str:
    """A SQL string literal (the callers also refuse quotes, so this is belt and braces)."""
    return "'" + text.replace("'", "''") + "'"


def compile_symbols(domain: Mapping[str, Any], path: str | Path) -> dict[str, Any]:
    """Check [symbols] and [taxonomy.scales]; return the SQL fragments the sequence views render.

    {'separator': literal, 'wildcard': literal, 'min_sequence_length': int,
     'actions': [{'name': str, 'literal': str, 'params': [{'value': sql, 'bin': sql, 'levels': [sql, ...]}, ...]}],
     'n_slots': the most parameters any action has}
    where `bin` is the finest bin (a double) of the raw value `v` and each level a varchar over that bin `b`, fine
    to coarse, the wildcard last.
    """
    from ..domain import DomainError

    symbols = domain.get("symbols")
    scales = domain.get("taxonomy", {}).get("scales")
    where = f"{path}: symbols"
    if not isinstance(symbols, Mapping) or not isinstance(scales, Mapping):
        raise DomainError(f"{path}: sequence counting needs the [symbols] and [taxonomy.scales] sections")
    separator = symbols.get("separator", "#")
    wildcard = symbols.get("wildcard", "?")
    for key, value in (("separator", separator), ("wildcard", wildcard)):
        if not isinstance(value, str) or not _LABEL.match(value):
            raise DomainError(f"{where}.{key}: a non-empty string without spaces or quotes, got {value!r}")
    min_length = symbols.get("min_sequence_length", 2)
    if not isinstance(min_length, int) or isinstance(min_length, bool) or min_length < 1:
        raise DomainError(f"{where}.min_sequence_length: a positive integer, got {min_length!r}")

    compiled_scales: dict[str, dict[str, Any]] = {}
    for name, table in scales.items():
        swhere = f"{path}: taxonomy.scales.{name}"
        if not _NAME.match(name):
            raise DomainError(f"{swhere}: scale names are lower-case identifiers")
        scale = parse_scale(name, table, swhere, reserved={wildcard, separator})
        compiled_scales[name] = {"bin": bin_sql(scale, "v"), "levels": level_sql(scale, "b") + [sql_literal(wildcard)]}

    actions = symbols.get("actions")
    if not isinstance(actions, Mapping) or not actions:
        raise DomainError(f"{where}.actions: name at least one action")
    compiled_actions = []
    for action, params in actions.items():
        awhere = f"{where}.actions.{action}"
        if not _NAME.match(action):
            raise DomainError(f"{awhere}: action names are lower-case identifiers")
        if not isinstance(params, list) or len(params) > MAX_PARAMS:
            raise DomainError(f"{awhere}: a list of at most {MAX_PARAMS} parameters")
        compiled_params = []
        for j, param in enumerate(params):
            pwhere = f"{awhere}[{j}]"
            column = param.get("column") if isinstance(param, Mapping) else None
            if column not in PARAM_COLUMNS:
                raise DomainError(f"{pwhere}: column must be one of {', '.join(PARAM_COLUMNS)}, got {column!r}")
            scale = param.get("scale")
            if scale not in compiled_scales:
                raise DomainError(f"{pwhere}: scale {scale!r} is not in taxonomy.scales ({', '.join(compiled_scales)})")
            value = column
            if "default" in param:
                default = param["default"]
                if not isinstance(default, (int, float)) or isinstance(default, bool):
                    raise DomainError(f"{pwhere}: default must be a number, got {default!r}")
                value = f"coalesce({column}, {float(default)!r})"
            compiled_params.append({"value": value, **compiled_scales[scale]})
        compiled_actions.append({"name": action, "literal": sql_literal(action), "params": compiled_params})
    return {
        "separator": sql_literal(separator),
        "wildcard": sql_literal(wildcard),
        "min_sequence_length": min_length,
        "actions": compiled_actions,
        "n_slots": max(len(a["params"]) for a in compiled_actions),
    }
