"""The loaded domain file as one typed, frozen value.

Every stage takes `(con, domain)`; what it needs from the file is either a raw section (`domain["perception"]`,
read-only) or a checked SQL fragment compiled once at load (`domain.compiled`, `domain.symbols_sql`,
`domain.goals_sql`), so no stage re-checks, and no code adds keys to the file's data.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .sql import Sql


class ReadOnly(Mapping[str, Any]):
    """A mapping that cannot be changed through it (unlike MappingProxyType it pickles and deep-copies, which a
    policy that keeps its Domain needs for `save` and scikit-learn's `clone`)."""

    __slots__ = ("_data",)

    def __init__(self, data: Mapping[str, Any]) -> None:
        object.__setattr__(self, "_data", dict(data))

    def __getitem__(self, key: str) -> Any:
        return self._data[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._data)

    def __len__(self) -> int:
        return len(self._data)

    def __repr__(self) -> str:
        return f"ReadOnly({self._data!r})"

    def __getstate__(self) -> dict[str, Any]:
        return self._data

    def __setstate__(self, state: dict[str, Any]) -> None:
        object.__setattr__(self, "_data", state)


@dataclass(frozen=True)
class Landmark:
    """A landmark column of belief_context: its name and its checked SQL."""

    name: str
    sql: Sql


@dataclass(frozen=True)
class Belief:
    """One [[beliefs]] entry, checked: the column b_<name> of the belief view."""

    name: str
    type: str
    description: str
    sql: Sql


@dataclass(frozen=True)
class Compiled:
    """Checked SQL fragments of the world-model and dataset views (`domain.compiled.*` in the templates)."""

    landmarks: tuple[Landmark, ...]
    beliefs: tuple[Belief, ...]
    perceived: Sql
    #: per learned action, the identity and target columns its *_dataset view takes from action_target (the contract)
    target_columns: Mapping[str, Sql]


@dataclass(frozen=True)
class GoalRule:
    """One fast-forward rule of [[goals.kick]] / [[goals.tackle]]: a label and its checked condition."""

    label: str
    sql: Sql


@dataclass(frozen=True)
class SymbolParam:
    """One parameter of an action's symbol: its value (with the default applied), its finest bin and its level
    labels, fine to coarse, the wildcard last."""

    value: Sql
    bin: Sql
    levels: tuple[Sql, ...]


@dataclass(frozen=True)
class SymbolAction:
    name: str
    literal: Sql
    params: tuple[SymbolParam, ...]


@dataclass(frozen=True)
class Symbols:
    """[symbols] and [taxonomy.scales] as the sequence views render them (`domain.symbols_sql`)."""

    separator: Sql
    wildcard: Sql
    min_sequence_length: int
    actions: tuple[SymbolAction, ...]
    #: the most parameters any action's symbol has
    n_slots: int


@dataclass(frozen=True, eq=False)
class Domain(Mapping[str, Any]):
    """A checked domain file. As a Mapping it is the file's raw sections (read-only); the rest are fields.

    Two Domains are equal when they were read from the same path with the same bytes (the content hash).
    """

    path: Path
    #: sha256 of the file's bytes: what a stored result records to say which domain produced it
    sha256: str
    sections: Mapping[str, Any] = field(repr=False)
    compiled: Compiled = field(repr=False)
    #: None when the file has no [symbols] section (sequence counting is then unavailable)
    symbols_sql: Symbols | None = field(default=None, repr=False)
    #: per kind ("kick", "tackle"), the fast-forward rules in rank order; empty without a [goals] section
    goals_sql: Mapping[str, tuple[GoalRule, ...]] = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        # The sections are the parsed TOML (nested dicts and lists, as the readers expect): read them, never
        # change them; the top level cannot be changed at all.
        object.__setattr__(self, "sections", ReadOnly(self.sections))
        object.__setattr__(self, "goals_sql", ReadOnly(self.goals_sql))

    def __getitem__(self, key: str) -> Any:
        return self.sections[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self.sections)

    def __len__(self) -> int:
        return len(self.sections)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Domain):
            return NotImplemented
        return (self.path, self.sha256) == (other.path, other.sha256)

    def __hash__(self) -> int:
        return hash((self.path, self.sha256))

    @property
    def name(self) -> str:
        """The domain's name ([domain] name), or the file's stem."""
        return str(self.sections.get("domain", {}).get("name", self.path.stem))

    @property
    def actions(self) -> Mapping[str, Any]:
        """The [actions.<name>] tables, raw."""
        return self.sections.get("actions", {})

    @property
    def learned_actions(self) -> tuple[str, ...]:
        """The actions with a learning table, in file order: each has a <name>_dataset view."""
        return tuple(name for name, spec in self.actions.items() if "learning" in spec)
