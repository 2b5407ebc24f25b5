"""Summaries of sequence datasets (thesis ch. 8-10): quality measures in SQL, selection in Python.

- sql/summary/: the measures as views keyed by run (compactness, coverage, relative coverage, accuracy in
  summary_measure, the one users query; the helpers it is computed from are kept in the schema `internal`: the
  sets Leaves, gts, Ground, Minimal of eq. 8.5-8.8 in internal.summary_leaves, summary_gts, summary_ground,
  summary_minimal, the Freq(s, D) of every generalised window (internal.summary_pattern_count) and the
  candidate weights the selection works on (internal.summary_candidate_weight));
- :mod:`.store`: files and runs in and out of those tables, candidates as a sparse matrix;
- :mod:`.reference`: the same formulas in plain Python with exact fractions, for the property tests;
- :mod:`.select`: top-K (lazy greedy), knapsack, exact MILP with a Lagrangian bound, Minimal Accuracy
  Summary (greedy cover and MILP);
- :mod:`.integrated`: counting driven by the selection (only the patterns that can still be chosen);
- :mod:`.priors`: P(next symbol | prefix) from a summary, and its held-out evaluation;
- :mod:`.api` (files) and :mod:`.windows` (a database's own action windows): what the CLI and
  ``Workspace.summarize`` call.

Figures (on this machine) come from ``python benchmarks/selection.py [--priors]``.
"""
