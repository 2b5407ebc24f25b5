"""Hierarchical sequence counting (thesis Part II, ch. 7-8.1; issue 5).

`mine_files` counts a LASH/DESQ .seq/.tax pair; `mine_database` counts a database's own `action_symbol` sequences
into its `pattern` table. Both run the same engine (engine.Counter): bulk SQL in DuckDB over integer-packed
patterns and per-word sequence bitmaps, pruned level by level with apriori on the taxonomy.
"""

from .engine import Counter, MiningParams, MiningStats
from .files import InputError
from .files_mode import MiningOutput, mine_files

__all__ = ["Counter", "InputError", "MiningOutput", "MiningParams", "MiningStats", "mine_files"]
