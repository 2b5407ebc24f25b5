"""The domain file: what the thesis asks a domain expert for, as data (pylogmine/domains/<name>.toml).

Templates in sql/ read it; users edit it without touching code. `load_domain` reads and checks a file into a frozen
`Domain`: the raw sections (read as a Mapping, `domain["perception"]`) and the SQL compiled from them
(`domain.compiled`, `domain.symbols_sql`, `domain.goals_sql`).

- model.py: the Domain value and its compiled parts;
- load.py: finding, parsing and checking a file;
- checks.py: the checks of each section; symbols.py: [symbols] and [taxonomy];
- expressions.py: the sqlglot sandbox every expression passes; sql.py: the only ways a string becomes SQL text;
- columns.py: the columns expressions may use, read from the `<view>.columns.toml` files beside the views.
"""

from ..errors import DomainError
from .checks import (
    ANGLE_TARGET_SUFFIXES,
    BELIEF_TYPES,
    DATASET_IDENTITY_COLUMNS,
    ESTIMATOR_PARAMS,
    landmark_columns,
)
from .columns import columns_for, view_columns
from .expressions import ALLOWED_FUNCTIONS, MACROS, compile_expression
from .load import DEFAULT_DOMAIN, domain_path, load_domain, parse_domain
from .model import Compiled, Domain
from .sql import Sql

#: Columns the views provide to domain expressions (read from sql/**/<view>.columns.toml).
SERVER_PARAM_COLUMNS = columns_for("landmarks")
PERCEPTION_COLUMNS = columns_for("agent_view")
BELIEF_COLUMNS = columns_for("beliefs")
KICK_GOAL_COLUMNS = columns_for("goals.kick")
TACKLE_GOAL_COLUMNS = columns_for("goals.tackle")

__all__ = [
    "ALLOWED_FUNCTIONS",
    "ANGLE_TARGET_SUFFIXES",
    "BELIEF_COLUMNS",
    "BELIEF_TYPES",
    "DATASET_IDENTITY_COLUMNS",
    "DEFAULT_DOMAIN",
    "ESTIMATOR_PARAMS",
    "KICK_GOAL_COLUMNS",
    "MACROS",
    "PERCEPTION_COLUMNS",
    "SERVER_PARAM_COLUMNS",
    "TACKLE_GOAL_COLUMNS",
    "Compiled",
    "Domain",
    "DomainError",
    "Sql",
    "columns_for",
    "compile_expression",
    "domain_path",
    "landmark_columns",
    "load_domain",
    "parse_domain",
    "view_columns",
]
