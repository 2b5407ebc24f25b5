"""Ingest: read match logs (rcg, rcl, JSONL; plain or gzip) into the raw tables, one transaction per match.

`source` reads and checks a file's text, `rcg` / `rcl` / `jsonl` parse one format each into staged rows, and
`load` pairs the files of a match and writes them.
"""

from .load import TABLES, IngestError, IngestResult, ingest_paths
from .source import LogFormatError

__all__ = ["TABLES", "IngestError", "IngestResult", "LogFormatError", "ingest_paths"]
