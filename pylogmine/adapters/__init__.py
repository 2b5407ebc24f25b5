"""Readers that turn one domain's log files into the raw tables (rcg, rcl, jsonl)."""
