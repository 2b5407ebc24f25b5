"""Summaries of sequence datasets (thesis ch. 8-10): quality measures in SQL, selection in Python.

- measures: sql/summary/ views (compactness, coverage, relative coverage, accuracy, and the sets Leaves,
  gts, Ground, Minimal they are built from), run through :mod:`pylogmine.summary.store`;
- :mod:`pylogmine.summary.reference`: the same formulas in plain Python, for tests;
- :mod:`pylogmine.summary.select`: top-K (lazy greedy), knapsack, exact MILP, Minimal Accuracy Summary;
- :mod:`pylogmine.summary.api`: the functions the CLI and the Workspace call, returning DataFrames.
"""
