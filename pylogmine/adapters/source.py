"""Reading a log file's text: gzip or plain, strictly UTF-8, with errors that name the file and line.

The whole text is read once in Python (zlib and the UTF-8 decoder are C) and handed to DuckDB as one
string; every per-line step after that is set-based SQL.
"""

from __future__ import annotations

import hashlib
import zlib
from dataclasses import dataclass
from pathlib import Path


def stage(kind: str) -> str:
    """Where parsed rows of one file kind wait, typed and checked, until one transaction writes the match.

    An in-memory database that every cursor of the connection sees, so the rcg and the rcl are parsed side
    by side; one per kind because a transaction sees a database as it was when it first read from it, and
    the rcg's rows are written while the rcl's are still being made.
    """
    return f"pylogmine_{kind}_stage"


class LogFormatError(ValueError):
    """A log file that cannot be loaded as it is; the message names the file and the line."""

    def __init__(self, path: Path | str, line: int | None, reason: str) -> None:
        self.path = Path(path)
        self.line = line
        self.reason = reason
        where = f"{self.path}:{line}" if line is not None else f"{self.path}"
        super().__init__(f"{where}: {reason}")


@dataclass(frozen=True)
class SourceText:
    path: Path
    text: str
    digest: str
    skipped: tuple[tuple[int, str], ...] = ()   # lenient mode: the cut-off end of a truncated gzip file


class TruncatedGzip(LogFormatError):
    """The gzip stream stops early; `complete` holds the decompressed text up to the last whole line."""

    def __init__(self, path: Path, complete: bytes) -> None:
        lines = complete.count(b"\n")
        super().__init__(path, lines + 1, f"truncated gzip file: the stream ends after {lines} complete lines")
        self.complete = complete


def _gunzip(path: Path, data: bytes) -> bytes:
    inflater = zlib.decompressobj(wbits=47)  # gzip or zlib header, auto-detected
    try:
        out = inflater.decompress(data)
    except zlib.error as error:
        raise LogFormatError(path, None, f"corrupt gzip data ({error})") from error
    if not inflater.eof:
        raise TruncatedGzip(path, out[: out.rfind(b"\n") + 1])
    if inflater.unused_data.startswith(b"\x1f\x8b"):  # concatenated members, as `cat a.gz b.gz` makes
        out += _gunzip(path, inflater.unused_data)
    return out


def read_source(path: Path, lenient: bool = False) -> SourceText:
    """Decompress (if gzip) and decode a log file; refuse empty files and non-UTF-8 bytes.

    Lenient mode loads a truncated gzip file up to its last complete line and reports the cut.
    """
    try:
        data = path.read_bytes()
    except OSError as error:
        raise LogFormatError(path, None, f"cannot read file ({error.strerror})") from error
    skipped: tuple[tuple[int, str], ...] = ()
    if data[:2] == b"\x1f\x8b":
        try:
            data = _gunzip(path, data)
        except TruncatedGzip as cut:
            if not lenient:
                raise
            data, skipped = cut.complete, ((cut.line, cut.reason),)
    if not data.strip():
        raise LogFormatError(path, None, "empty file")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        line = data.count(b"\n", 0, error.start) + 1
        raise LogFormatError(path, line, f"not UTF-8 text (byte 0x{data[error.start]:02x})") from error
    if "\x00" in text:
        line = text.count("\n", 0, text.index("\x00")) + 1
        raise LogFormatError(path, line, "binary data (NUL byte) in a text log")
    return SourceText(path, text, hashlib.blake2b(data, digest_size=16).hexdigest(), skipped)


def match_stem(path: Path) -> str:
    """The name a match's files share: without .gz and the format suffix."""
    name = path.name
    if name.endswith(".gz"):
        name = name[:-3]
    for suffix in (".rcg", ".rcl", ".jsonl"):
        if name.endswith(suffix):
            return name[: -len(suffix)]
    return name


def file_kind(path: Path) -> str:
    """'rcg', 'rcl' or 'jsonl' from the file name."""
    name = path.name[:-3] if path.name.endswith(".gz") else path.name
    for kind in ("rcg", "rcl", "jsonl"):
        if name.endswith("." + kind):
            return kind
    raise LogFormatError(path, None, "neither an .rcg, .rcl nor .jsonl file (plain or .gz)")


def report_bad_lines(source: SourceText, bad: list[tuple[int, str]], lenient: bool, skipped: list[tuple[int, str]]) -> None:
    """Fail on the first bad line, or (lenient) remember them all; a bad unterminated last line is a cut file."""
    if not bad:
        return
    last = source.text.count("\n") + 1
    if not source.text.endswith("\n"):
        bad[:] = [(n, f"truncated last line ({r})" if n == last and "truncated" not in r else r) for n, r in bad]
    if not lenient:
        line, reason = bad[0]
        more = f" ({len(bad) - 1} more bad lines)" if len(bad) > 1 else ""
        raise LogFormatError(source.path, line, reason + more)
    skipped.extend(bad)
