"""Feature sets (`S+order+B+FF-AUTO`, ...) and their turning into a numeric design matrix.

The dataset views name their columns by role: `s_` the egocentric state S_t as the agent has it (own state, then
the believed agents most recently seen first, the thesis' initial order), `ord_` the same slots ordered by believed
distance (thesis 4.2), `unum_` slots by uniform number for the agents whose number the agent knew, `b_` the belief
predicates B_t (thesis 4.1) on the agent's world model. `oracle_` prefixes the omniscient versions of the same
columns (true positions, true numbers, a fresh view at every show), kept only for comparison. A feature set picks
columns by those prefixes, so a new belief in the domain file joins `B` without code. The goal parts (FF-*,
Cluster-*) are not columns of the view; `pylogmine.learn.goals` adds them.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace
from typing import Any, Iterable

import numpy as np
import pandas as pd
from sklearn.base import BaseEstimator, TransformerMixin

from ..errors import OptionError

STATE_PREFIX, ORDER_PREFIX, UNUM_PREFIX, BELIEF_PREFIX = "s_", "ord_", "unum_", "b_"
ORACLE_PREFIX = "oracle_"
GOAL_PARTS = ("FF-Perfect", "FF-AUTO", "Cluster-Perfect", "Cluster-AUTO")
PARTS = ("S", "order", "unum", "B", "oracle", "mirror", "prior", *GOAL_PARTS)


@dataclass(frozen=True)
class FeatureSet:
    """A parsed feature-set name: which column groups, which goal features, mirrored targets or not."""

    name: str
    state: bool
    order: bool
    beliefs: bool
    mirror: bool
    prior: bool
    ff: str | None  # None, "perfect" or "auto"
    cluster: str | None
    unum: bool = False
    oracle: bool = False  # S, order and B read the omniscient oracle_ columns instead

    @classmethod
    def parse(cls, name: str) -> "FeatureSet":
        parts = [p.strip() for p in name.split("+") if p.strip()]
        unknown = [p for p in parts if p not in PARTS]
        if unknown or not parts:
            raise OptionError(f"feature set {name!r}: unknown part(s) {unknown}; parts are {', '.join(PARTS)}")
        if len(set(parts)) != len(parts):
            raise OptionError(f"feature set {name!r} repeats a part")
        if "FF-Perfect" in parts and "FF-AUTO" in parts or "Cluster-Perfect" in parts and "Cluster-AUTO" in parts:
            raise OptionError(f"feature set {name!r}: a goal feature is either Perfect or AUTO")
        if not {"S", "order", "unum", "B"} & set(parts):
            raise OptionError(f"feature set {name!r} has no state features (S, order, unum or B)")
        ff = "perfect" if "FF-Perfect" in parts else "auto" if "FF-AUTO" in parts else None
        cluster = "perfect" if "Cluster-Perfect" in parts else "auto" if "Cluster-AUTO" in parts else None
        return cls("+".join(parts), "S" in parts, "order" in parts, "B" in parts, "mirror" in parts,
                   "prior" in parts, ff, cluster, "unum" in parts, "oracle" in parts)

    @property
    def base(self) -> "FeatureSet":
        """The same set without goal features: what the AUTO classifiers see (S+B in the thesis)."""
        parts = [p for p in self.name.split("+") if p not in GOAL_PARTS and p != "mirror"]
        return FeatureSet.parse("+".join(parts))


def _family(suffix: str) -> str:
    return re.sub(r"\d+", "#", suffix)


def perceived_slot_columns(columns: Iterable[str]) -> set[str]:
    """The s_ columns that describe perceived agents: those of a slot family the ord_ or unum_ columns also have.

    A family is a name with its slot numbers blanked (`s_tm3_dist` and `ord_tm1_dist` are both `tm#_dist`), so the
    recency-ordered slots match the distance- and number-ordered ones even when they number their slots
    differently. `order` and `unum` swap exactly these for their own slots; the own-state s_ columns (position,
    stamina, view, the ball and goals) have no such family and stay. Deriving the rule from the names keeps it right
    when the perception views add slots or fields.
    """
    columns = list(columns)
    families = {_family(c[len(prefix):]) for c in columns for prefix in (ORDER_PREFIX, UNUM_PREFIX)
                if c.startswith(prefix)}
    return {c for c in columns if c.startswith(STATE_PREFIX) and _family(c[len(STATE_PREFIX):]) in families}


def select_columns(columns: Iterable[str], fs: FeatureSet) -> list[str]:
    """The view columns a feature set uses, in the view's order (so runs are reproducible).

    Own state comes with any of S, order and unum; the recency slots (s_) with S unless order or unum replaces
    them; ord_ with order, unum_ with unum, b_ with B. With `oracle` the same rule picks among the oracle_ columns
    (the omniscient views) and none of the agent's own.
    """
    columns = list(columns)
    if fs.oracle:
        names = [c[len(ORACLE_PREFIX):] for c in columns if c.startswith(ORACLE_PREFIX)]
        return [ORACLE_PREFIX + c for c in select_columns(names, replace(fs, oracle=False))]
    columns = [c for c in columns if not c.startswith(ORACLE_PREFIX)]
    slots = perceived_slot_columns(columns)
    swapped = fs.order or fs.unum
    chosen: list[str] = []
    for column in columns:
        if column.startswith(STATE_PREFIX):
            if column in slots:
                if fs.state and not swapped:
                    chosen.append(column)
            elif fs.state or swapped:
                chosen.append(column)  # `order` or `unum` alone still carries the own state
        elif column.startswith(ORDER_PREFIX):
            if fs.order:
                chosen.append(column)
        elif column.startswith(UNUM_PREFIX):
            if fs.unum:
                chosen.append(column)
        elif column.startswith(BELIEF_PREFIX) and fs.beliefs:
            chosen.append(column)
    return chosen


def target_columns(targets: Iterable[str], columns: Iterable[str], mirror: bool) -> list[str]:
    """The target columns: with `mirror`, an angle parameter p is learned as p_mirror (thesis 4.3)."""
    columns = set(columns)
    return [f"{t}_mirror" if mirror and f"{t}_mirror" in columns else t for t in targets]


class Encoder(TransformerMixin, BaseEstimator):
    """Turns a frame's feature columns into a float matrix, with every statistic taken from the training rows.

    A scikit-learn transformer: `Encoder(columns).fit(train)` returns the encoder, `transform(frame)` the matrix,
    `get_feature_names_out()` its column names (so it also fits in a sklearn Pipeline or ColumnTransformer).
    `columns=None` encodes every column of the frame it is fitted on.

    Booleans become 0/1, text columns one-hot over the training categories, missing values (an nth-nearest
    teammate that is not perceived) the training median plus one indicator per distinct missing pattern (so the
    six fields of one slot share one indicator), then standard scaling. A column that is constant on the training
    rows once imputed is dropped: an all-missing slot, or a field with one value whenever it is present, carries no
    information a model could split on (its missing pattern, if any, still gets its indicator), and every dropped
    column is a column no fit has to scan. Fitting on the training rows only is what keeps the test split unseen.

    The numeric block is one float64 array (not per-column pandas operations): the flow encodes every team's
    training and test rows for each feature set, ~400 columns each.
    """

    max_categories = 30

    def __init__(self, columns: list[str] | None = None) -> None:
        self.columns = columns

    def fit(self, X: pd.DataFrame, y: Any = None) -> "Encoder":
        frame = X
        self.columns_ = list(frame.columns if self.columns is None else self.columns)
        numeric: list[str] = []
        self.categories_: dict[str, list[str]] = {}
        for column in self.columns_:
            values = frame[column]
            if pd.api.types.is_bool_dtype(values) or pd.api.types.is_numeric_dtype(values):
                numeric.append(column)
            else:
                cats = sorted(values.dropna().astype(str).unique())[: self.max_categories]
                if len(cats) > 1:
                    self.categories_[column] = cats
        values = self._values(frame, numeric)
        missing = np.isnan(values)
        present = ~missing.all(axis=0)
        filled = np.where(present, values, 0.0)  # all-missing columns: no NaN-slice warnings, dropped below
        varies = present & (np.nanmin(filled, axis=0) != np.nanmax(filled, axis=0))
        self.indicators_: list[str] = []
        seen: set[bytes] = set()
        for j, column in enumerate(numeric):
            if present[j] and missing[:, j].any():
                pattern = np.packbits(missing[:, j]).tobytes()
                if pattern not in seen:
                    seen.add(pattern)
                    self.indicators_.append(column)
        self.numeric_ = [c for c, keep in zip(numeric, varies) if keep]
        kept = values[:, varies]
        self.medians_ = np.nanmedian(kept, axis=0) if kept.shape[1] else np.zeros(0)
        raw = self._raw(frame)
        self.mean_ = raw.mean(axis=0)
        std = raw.std(axis=0)
        self.scale_ = np.where(std > 0, std, 1.0)
        return self

    @staticmethod
    def _values(frame: pd.DataFrame, columns: list[str]) -> np.ndarray:
        """The columns as float64, missing as NaN (nullable integers and booleans included)."""
        if not columns:
            return np.zeros((len(frame), 0))
        return frame[columns].to_numpy(dtype="float64", na_value=np.nan)

    def _raw(self, frame: pd.DataFrame) -> np.ndarray:
        values = self._values(frame, self.numeric_)
        blocks = [np.where(np.isnan(values), self.medians_, values)]
        if self.indicators_:
            blocks.append(np.isnan(self._values(frame, self.indicators_)).astype("float64"))
        for column, cats in self.categories_.items():
            text = frame[column].astype(str).to_numpy()
            blocks.append(np.stack([text == c for c in cats], axis=1).astype("float64"))
        return np.hstack(blocks)

    def transform(self, X: pd.DataFrame) -> np.ndarray:
        return (self._raw(X) - self.mean_) / self.scale_

    def get_feature_names_out(self, input_features: Any = None) -> np.ndarray:
        """The names of the columns `transform` returns, in order."""
        return np.asarray(self.feature_names_, dtype=object)

    @property
    def feature_names_(self) -> list[str]:
        names = list(self.numeric_) + [f"missing({c})" for c in self.indicators_]
        for column, cats in self.categories_.items():
            names += [f"{column}={c}" for c in cats]
        return names


def one_hot(labels: Iterable[object], categories: list[str]) -> np.ndarray:
    """Goal labels as indicator columns over the training categories (an unseen label is all zeros)."""
    values = np.asarray([str(v) for v in labels], dtype=object)
    if not categories:
        return np.zeros((len(values), 0))
    return np.stack([values == c for c in categories], axis=1).astype("float64")
