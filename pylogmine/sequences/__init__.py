"""Hierarchical sequence counting (thesis Part II, ch. 7-8.1).

`mine_files` counts a LASH/DESQ .seq/.tax pair; `mine_database` counts a database's own `action_symbol` sequences
into its `pattern` table. Both run the same engine (counting.PatternCounter): bulk SQL in DuckDB over integer-packed
patterns and per-word sequence bitmaps, pruned level by level with apriori on the taxonomy.
"""

from .counting import MiningParams, MiningStats, PatternCounter
from .formats import InputError
from .from_files import MiningOutput, mine_files

__all__ = ["InputError", "PatternCounter", "MiningOutput", "MiningParams", "MiningStats", "mine_files"]
