"""The domain file's [symbols] and [taxonomy] sections, checked and turned into the SQL the sequence views use.

The expert writes each scale as nested partitions of the value range (numbers and class labels, pylogmine.domain.
scales checks that they nest); the SQL of every level is generated from them, so no text of the domain file becomes
SQL. The result is what sql/sequences/*.sql read as `domain.symbols_sql`.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..errors import DomainError
from .expressions import NAME
from .model import SymbolAction, SymbolParam, Symbols
from .scales import bin_sql, level_sql, parse_scale
from .sql import Sql, literal

#: Raw columns a symbol parameter may read (agent_action's numeric parameters).
PARAM_COLUMNS = ("p1", "p2")
#: The views build symbols from at most this many parameters (the raw schema has two numeric ones).
MAX_PARAMS = 2

_NAME = NAME
_LABEL = re.compile(r"^[^\s']+$")


def compile_symbols(domain: Mapping[str, Any], path: str | Path) -> Symbols:
    """Check [symbols] and [taxonomy.scales]; return the SQL fragments the sequence views render.

    Each parameter gets its finest bin (a double over the raw value `v`) and one varchar label per level over that
    bin `b`, fine to coarse, the wildcard last; the separator, the wildcard and the action names are string
    literals quoted by sqlglot.
    """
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

    compiled_scales: dict[str, tuple[Sql, tuple[Sql, ...]]] = {}
    for name, table in scales.items():
        swhere = f"{path}: taxonomy.scales.{name}"
        if not _NAME.match(name):
            raise DomainError(f"{swhere}: scale names are lower-case identifiers")
        scale = parse_scale(name, table, swhere, reserved={wildcard, separator})
        compiled_scales[name] = (Sql(bin_sql(scale, "v")),
                                 (*(Sql(level) for level in level_sql(scale, "b")), literal(wildcard)))

    actions = domain.get("actions")
    if not isinstance(actions, Mapping) or not actions:
        raise DomainError(f"{path}: actions: sequence counting needs at least one [actions.<name>] table")
    compiled_actions = []
    for action, spec in actions.items():
        awhere = f"{path}: actions.{action}"
        if not _NAME.match(action):
            raise DomainError(f"{awhere}: action names are lower-case identifiers")
        params = [(j, p) for j, p in enumerate(spec.get("params", [])) if isinstance(p, Mapping) and "scale" in p]
        if len(params) > MAX_PARAMS:
            raise DomainError(f"{awhere}: at most {MAX_PARAMS} parameters name a scale")
        compiled_params = []
        for j, param in params:
            pwhere = f"{awhere}.params[{j}]"
            column = param.get("column")
            if column not in PARAM_COLUMNS:
                raise DomainError(f"{pwhere}: column must be one of {', '.join(PARAM_COLUMNS)}, got {column!r}")
            scale = param.get("scale")
            if scale not in compiled_scales:
                raise DomainError(f"{pwhere}: scale {scale!r} is not in taxonomy.scales ({', '.join(compiled_scales)})")
            value = Sql(column)
            if "default" in param:
                default = param["default"]
                if not isinstance(default, (int, float)) or isinstance(default, bool):
                    raise DomainError(f"{pwhere}: default must be a number, got {default!r}")
                value = Sql(f"coalesce({column}, {float(default)!r})")
            compiled_params.append(SymbolParam(value, *compiled_scales[scale]))
        compiled_actions.append(SymbolAction(action, literal(action), tuple(compiled_params)))
    return Symbols(
        separator=literal(separator),
        wildcard=literal(wildcard),
        min_sequence_length=min_length,
        actions=tuple(compiled_actions),
        n_slots=max(len(a.params) for a in compiled_actions),
    )
