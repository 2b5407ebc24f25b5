"""The scales of the action taxonomy: nested partitions of a parameter's value range (thesis 7.1, Fig. 7-1).

A scale turns a raw parameter value into one label per level, fine to coarse. The finest level is the value itself
at the scale's resolution (binned by floor); each coarser level is a partition whose classes are either intervals of
the value or unions of the classes of the level below. The levels must *nest*: every class of a level lies inside
one class of the next, so a leaf has exactly one parent per parameter and every class above a leaf contains the
leaf's value. The finest bins are cut at every coarser boundary too (a bin never straddles a class), and the loader
checks the rest over the whole value range before any SQL is written.

The SQL is generated here from numbers and checked labels only (no expression of the domain file is pasted in):
the finest label from the clamped or wrapped value, level 1 from the finest bin, every later level from the label
of the level below.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any, Mapping

from ..errors import DomainError

#: Class labels: a letter first (so no label looks like a finest-level number), no spaces, quotes or separators.
_CLASS_LABEL = re.compile(r"^[A-Za-z][A-Za-z0-9_+\-&]*$")
#: Most finest bins a scale may have (range / resolution): the leaf alphabet, and the loader's check, stay small.
MAX_BINS = 100_000
#: Most levels above the finest one.
MAX_LEVELS = 16


@dataclass(frozen=True)
class Level:
    """One coarser level: its classes in order, and what each value or label below maps to.

    ``intervals`` (level 1, or any level given by intervals): (label, low, high) with [low, high), a class of one
    value as low == high. ``parent_of``: label below -> label here (every level above the first).
    """

    labels: tuple[str, ...]
    intervals: tuple[tuple[str, float, float], ...]
    parent_of: Mapping[str, str]


@dataclass(frozen=True)
class Scale:
    name: str
    low: float
    high: float
    wrap: float | None
    resolution: float
    levels: tuple[Level, ...]

    @property
    def edges(self) -> list[float]:
        """Every boundary a coarser level puts inside the range (the finest bins are cut there too)."""
        found = {b for level in self.levels for _, lo, hi in level.intervals for b in (lo, hi)}
        return sorted(b for b in found if self.low < b < self.high)

    def leaf_of(self, value: float) -> float:
        """The finest bin's lower edge for a raw value (the value the finest label shows)."""
        w = self.normalise(value)
        cut = max([e for e in self.edges if e <= w], default=-math.inf)
        return max(math.floor(w / self.resolution) * self.resolution, cut, self.low)

    def normalise(self, value: float) -> float:
        if self.wrap is not None:
            w = value % self.wrap
            return 0.0 if w >= self.wrap else w
        return min(max(value, self.low), self.high)

    def labels_of(self, value: float) -> list[str]:
        """Every level's label of a raw value, fine to coarse (the wildcard not included): the loader's reference."""
        leaf = self.leaf_of(value)
        labels = [format_number(leaf)]
        for i, level in enumerate(self.levels):
            if i == 0:
                labels.append(_interval_class(level, leaf, self.high))
            else:
                labels.append(level.parent_of[labels[-1]])
        return labels


def format_number(x: float) -> str:
    """A finest label: integral values without a decimal point (75, not 75.0), as the SQL writes them."""
    if float(x).is_integer():
        return str(int(x))
    return repr(float(x))


def _interval_class(level: Level, value: float, top: float) -> str:
    for label, lo, hi in level.intervals:
        if lo == hi == value or lo <= value < hi or (value == top == hi and not _has_point(level, top)):
            return label
    raise KeyError(value)


def _has_point(level: Level, value: float) -> bool:
    return any(lo == hi == value for _, lo, hi in level.intervals)


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise DomainError(f"{where}: a finite number, got {value!r}")
    return float(value)


def parse_scale(name: str, table: Any, where: str, reserved: set[str]) -> Scale:
    """Check one `[taxonomy.scales.NAME]` table and return the scale; refuse levels that do not nest.

    ``reserved``: labels no class may take (the wildcard).
    """
    if not isinstance(table, Mapping):
        raise DomainError(f"{where}: a table with range (or wrap), resolution and levels")
    unknown = set(table) - {"range", "wrap", "resolution", "levels"}
    if unknown:
        raise DomainError(f"{where}: unknown keys {', '.join(sorted(unknown))} (range, wrap, resolution, levels)")
    wrap = None
    if "wrap" in table:
        if "range" in table:
            raise DomainError(f"{where}: give range or wrap, not both (a wrapped scale's range is [0, wrap))")
        wrap = _number(table["wrap"], f"{where}.wrap")
        if wrap <= 0:
            raise DomainError(f"{where}.wrap: a positive period, got {table['wrap']!r}")
        low, high = 0.0, wrap
    else:
        bounds = table.get("range")
        if not isinstance(bounds, list) or len(bounds) != 2:
            raise DomainError(f"{where}.range: [low, high], the values the parameter can take")
        low, high = (_number(b, f"{where}.range") for b in bounds)
        if not low < high:
            raise DomainError(f"{where}.range: low must be below high, got {bounds!r}")
    resolution = _number(table.get("resolution", 1), f"{where}.resolution")
    if resolution <= 0:
        raise DomainError(f"{where}.resolution: a positive step, got {table.get('resolution')!r}")
    if (high - low) / resolution > MAX_BINS:
        raise DomainError(
            f"{where}.resolution: {(high - low) / resolution:,.0f} finest bins over [{low:g}, {high:g}] "
            f"(at most {MAX_BINS:,}): use a coarser resolution"
        )
    raw_levels = table.get("levels", [])
    if not isinstance(raw_levels, list) or len(raw_levels) > MAX_LEVELS:
        raise DomainError(f"{where}.levels: a list of at most {MAX_LEVELS} levels, fine to coarse")
    seen: set[str] = set()
    levels: list[Level] = []
    for i, raw in enumerate(raw_levels, 1):
        lwhere = f"{where}.levels[{i}]"
        if not isinstance(raw, Mapping) or not raw:
            raise DomainError(f"{lwhere}: a table of classes (label = [from, to], a value, or labels below)")
        for label in raw:
            if not _CLASS_LABEL.match(label) or any(r in label for r in reserved):
                raise DomainError(
                    f"{lwhere}: class label {label!r} must start with a letter and hold only letters, digits, "
                    f"_ + - & (and not {' or '.join(sorted(reserved))})"
                )
            if label in seen:
                raise DomainError(f"{lwhere}: class label {label!r} is used on two levels")
        seen.update(raw)
        levels.append(_parse_level(raw, lwhere, low, high, wrap, levels[-1] if levels else None))
    return _check_nesting(Scale(name, low, high, wrap, resolution, tuple(levels)), where)


def _parse_level(raw: Mapping[str, Any], where: str, low: float, high: float, wrap: float | None,
                 below: Level | None) -> Level:
    kinds = {"labels" if isinstance(v, list) and v and all(isinstance(x, str) for x in v) else "values"
             for v in raw.values()}
    if kinds == {"labels"}:
        if below is None:
            raise DomainError(f"{where}: the first level's classes are intervals [from, to] of the value")
        parent_of: dict[str, str] = {}
        for label, children in raw.items():
            for child in children:
                if child not in below.labels:
                    raise DomainError(f"{where}: class {label!r} lists {child!r}, which is not a class of the level below")
                if child in parent_of:
                    raise DomainError(
                        f"{where}: the levels do not nest: {child!r} of the level below is in both "
                        f"{parent_of[child]!r} and {label!r}"
                    )
                parent_of[child] = label
        missing = [c for c in below.labels if c not in parent_of]
        if missing:
            raise DomainError(f"{where}: {', '.join(map(repr, missing))} of the level below is in no class")
        return Level(tuple(raw), (), parent_of)
    if kinds != {"values"}:
        raise DomainError(f"{where}: classes are all intervals [from, to] or all lists of the labels below")
    intervals = []
    for label, value in raw.items():
        cwhere = f"{where}.{label}"
        if isinstance(value, list):
            if len(value) != 2:
                raise DomainError(f"{cwhere}: [from, to] (from included, to not), got {value!r}")
            lo, hi = (_number(x, cwhere) for x in value)
            if not lo < hi:
                raise DomainError(f"{cwhere}: from must be below to, got {value!r}")
        else:
            lo = hi = _number(value, cwhere)
            if lo != high or wrap is not None:
                raise DomainError(f"{cwhere}: a class of one value is only allowed at the top of the range ({high:g})")
        if lo < low or hi > high:
            raise DomainError(f"{cwhere}: {value!r} is outside the scale's range [{low:g}, {high:g}]")
        intervals.append((label, lo, hi))
    return Level(tuple(raw), tuple(intervals), {})


def _sample_points(scale: Scale) -> list[float]:
    """One value per piece on which every level is constant: each boundary (with the top of a closed range)."""
    points = [scale.low, *scale.edges]
    if scale.wrap is None:
        points.append(scale.high)
    return points


def _check_nesting(scale: Scale, where: str) -> Scale:
    """Every value of the range in exactly one class of each level, and every class inside one class above.

    Each level is constant on the pieces between consecutive boundaries (all levels' boundaries together), so
    testing one value per piece tests the whole range. Returns the scale with each level's map from the labels
    below (the SQL computes every level from the one below).
    """
    points = _sample_points(scale)
    below: dict[float, str] = {}
    levels: list[Level] = []
    for i, level in enumerate(scale.levels, 1):
        here: dict[float, str] = {}
        for x in points:
            if not level.intervals:
                here[x] = level.parent_of[below[x]]
                continue
            hits = [label for label, lo, hi in level.intervals
                    if lo == hi == x or lo <= x < hi or (x == hi == scale.high and not _has_point(level, x))]
            if not hits:
                raise DomainError(f"{where}.levels[{i}]: the value {format_number(x)} is in no class")
            if len(hits) > 1:
                raise DomainError(
                    f"{where}.levels[{i}]: the value {format_number(x)} is in two classes, {hits[0]!r} and {hits[1]!r}"
                )
            here[x] = hits[0]
        parent_of: dict[str, str] = dict(level.parent_of)
        if i > 1 and level.intervals:
            first: dict[str, float] = {}
            for x in points:
                child, parent = below[x], here[x]
                if child in parent_of and parent_of[child] != parent:
                    raise DomainError(
                        f"{where}: level {i} does not nest in level {i - 1}: the values {format_number(first[child])}"
                        f" and {format_number(x)} are both in {child!r} of level {i - 1} but in "
                        f"{parent_of[child]!r} and {parent!r} of level {i}"
                    )
                parent_of.setdefault(child, parent)
                first.setdefault(child, x)
        unused = [label for label in level.labels if label not in here.values()]
        if unused:
            raise DomainError(f"{where}.levels[{i}]: class {unused[0]!r} holds no value of the range")
        levels.append(Level(level.labels, level.intervals, parent_of))
        below = here
    return Scale(scale.name, scale.low, scale.high, scale.wrap, scale.resolution, tuple(levels))


def _sql_number(x: float) -> str:
    return repr(float(x))


def _sql_label(label: str) -> str:
    return "'" + label.replace("'", "''") + "'"


def bin_sql(scale: Scale, value: str = "v") -> str:
    """The finest bin's lower edge (a double) of the raw value column: clamped or wrapped, then floored."""
    r = _sql_number(scale.resolution)
    if scale.wrap is not None:
        p = _sql_number(scale.wrap)
        # x - p * floor(x / p) can round up to p itself for a tiny negative x: that is 0 again
        w = f"(({value}) - {p} * floor(({value}) / {p}))"
        w = f"(case when {w} >= {p} then 0.0 else {w} end)"
    else:
        w = f"least(greatest(({value}), {_sql_number(scale.low)}), {_sql_number(scale.high)})"
    floored = f"floor({w} / {r}) * {r}"
    extra = [e for e in scale.edges if not (e / scale.resolution).is_integer()]
    if extra:
        cuts = " ".join(f"when {w} >= {_sql_number(e)} then {_sql_number(e)}" for e in reversed(extra))
        floored = f"greatest({floored}, case {cuts} else {_sql_number(scale.low)} end)"
    return f"greatest({floored}, {_sql_number(scale.low)})"


def level_sql(scale: Scale, b: str = "b") -> list[str]:
    """The varchar label of every level, fine to coarse (no wildcard), over the column `b` of bin_sql.

    Level 1 reads the bin (its classes contain whole bins), every later level the label of the level below.
    """
    expressions = [f"(case when {b} = floor({b}) then cast(cast({b} as bigint) as varchar) else cast({b} as varchar) end)"]
    for i, level in enumerate(scale.levels):
        if i == 0:
            arms = [f"when {b} = {_sql_number(lo)} then {_sql_label(label)}"
                    for label, lo, hi in level.intervals if lo == hi]
            for label, lo, hi in level.intervals:
                if lo < hi:
                    closed = hi == scale.high and scale.wrap is None and not _has_point(level, hi)
                    arms.append(f"when {b} >= {_sql_number(lo)} and {b} {'<=' if closed else '<'} {_sql_number(hi)} "
                                f"then {_sql_label(label)}")
            expressions.append(f"(case {' '.join(arms)} end)")
        else:
            arms = [f"when {_sql_label(c)} then {_sql_label(p)}" for c, p in level.parent_of.items()]
            expressions.append(f"(case {expressions[-1]} {' '.join(arms)} end)")
    return expressions
