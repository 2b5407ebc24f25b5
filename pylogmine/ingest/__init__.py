"""Ingest: read match logs (rcg, rcl, JSONL; plain or gzip) into the raw tables, one transaction per match.

`source` reads and checks a file's text, `rcg` / `rcl` / `jsonl` are one adapter each (parse into staged rows),
`checks` holds the value rules every format's rows pass, and `load` does the rest once for all formats: the
match's id (the hash of its text), "already loaded", --replace, pairing an rcg with its rcl, the transaction.
The formats and rules are written out in docs/INGEST.md.
"""

from .load import TABLES, IngestError, IngestResult, ingest_paths
from .source import LogFormatError

__all__ = ["TABLES", "IngestError", "IngestResult", "LogFormatError", "ingest_paths"]
