"""Reading a log file's text: gzip or plain, strictly UTF-8, with errors that name the file and line.

Python reads the bytes once to hash them (and inflates gzip); DuckDB takes the text from there, reading a
plain file itself, checks it is UTF-8 and splits it into numbered lines. Every per-line step after that is
set-based SQL.
"""

from __future__ import annotations

import hashlib
import zlib
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import duckdb

from ..errors import LogFormatError


def stage(kind: str) -> str:
    """Where parsed rows of one file kind wait, typed and checked, until one transaction writes the match.

    An in-memory database that every cursor of the connection sees, so the rcg and the rcl are parsed side
    by side; one per kind because a transaction sees a database as it was when it first read from it, and
    the rcg's rows are written while the rcl's are still being made.
    """
    return f"pylogmine_{kind}_stage"


@dataclass(frozen=True)
class SourceText:
    path: Path
    digest: str
    head: str                        # the start of the text (an rcg's version line)
    size: int                        # bytes of text (after gunzip)
    data: bytes | None = None        # a gzip file's text; None: DuckDB reads the plain file itself
    skipped: tuple[tuple[int, str], ...] = ()   # lenient mode: the cut-off end of a truncated gzip file

    def raw(self) -> bytes:
        """The text's bytes in Python, only to explain a bad file."""
        return self.path.read_bytes() if self.data is None else self.data

    @cached_property
    def text(self) -> str:
        return self.raw().decode("utf-8", "replace")  # DuckDB has checked it is UTF-8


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
    rest = inflater.unused_data
    if rest.startswith(b"\x1f\x8b"):  # concatenated members, as `cat a.gz b.gz` makes
        out += _gunzip(path, rest)
    elif rest:
        raise LogFormatError(path, None, f"{len(rest)} bytes of junk after the gzip stream (a damaged or appended file)")
    return out


def read_file(path: Path) -> bytes:
    """A log file's bytes as stored."""
    try:
        return path.read_bytes()
    except OSError as error:
        raise LogFormatError(path, None, f"cannot read file ({error.strerror})") from error


def file_hash(data: bytes) -> str:
    """The hash of a file's bytes as stored: what "already loaded" is looked up by, before any inflating."""
    return hashlib.blake2b(data, digest_size=16).hexdigest()


def read_source(path: Path, lenient: bool = False, data: bytes | None = None) -> SourceText:
    """Read (unless `data` holds the file's bytes) and hash a log file's text, inflating gzip; refuse empty
    files, NUL bytes, carriage returns and junk after a gzip stream.

    Lenient mode loads a truncated gzip file up to its last complete line and reports the cut.
    """
    if data is None:
        data = read_file(path)
    skipped: tuple[tuple[int, str], ...] = ()
    gzipped = data[:2] == b"\x1f\x8b"
    if gzipped:
        try:
            data = _gunzip(path, data)
        except TruncatedGzip as cut:
            if not lenient:
                raise
            data, skipped = cut.complete, ((cut.line, cut.reason),)
    if not data[:4096].strip() and not data.strip():
        raise LogFormatError(path, None, "empty file")
    nul = data.find(b"\x00")
    if nul >= 0:
        raise LogFormatError(path, data.count(b"\n", 0, nul) + 1, "binary data (NUL byte) in a text log")
    cr = data.find(b"\r")
    if cr >= 0:  # no simulator writes one; a file copied through Windows has them on every line
        line = data.count(b"\n", 0, cr) + 1
        if data[cr + 1: cr + 2] == b"\n":
            raise LogFormatError(path, line, "CRLF line endings: convert the file to LF endings (dos2unix)")
        raise LogFormatError(path, line, "carriage return (\\r) inside a line")
    # DuckDB reads a plain file itself unless its name would be taken for a glob pattern
    keep = gzipped or any(c in str(path) for c in "*?[")
    return SourceText(path, hashlib.blake2b(data, digest_size=16).hexdigest(), data[:256].decode("utf-8", "replace"),
                      len(data), data if keep else None, skipped)


#: bytes of text per piece a gzip file's text is handed to DuckDB in: pieces are split into lines side by side
PIECE_BYTES = 1 << 22


def pieces(data: bytes, size: int = PIECE_BYTES) -> tuple[list[int], list[bytes]]:
    """The text cut at newlines into pieces of about `size` bytes (the newlines between them dropped), with the
    number of each piece's first line: splitting every piece at its newlines gives the text's lines in order."""
    starts, parts, pos, line = [], [], 0, 1
    while True:
        cut = data.find(b"\n", pos + size) if pos + size < len(data) else -1
        end = len(data) if cut < 0 else cut
        starts.append(line)
        parts.append(data[pos:end])
        if cut < 0:
            return starts, parts
        line += data.count(b"\n", pos, end) + 1
        pos = end + 1


def stage_lines(con: duckdb.DuckDBPyConnection, source: SourceText, table: str, temp: bool = False,
                derived: str = "") -> None:
    """`table` (line_no, line, then the `derived` columns: SQL over `line`, say what a JSON line's type is): the
    file's lines, numbered from 1, without the empty string after a final newline.

    DuckDB reads a plain file itself and checks it is UTF-8, far faster than taking a 20 MB string from Python;
    a gzip file's text comes as bytes in pieces of a few MB cut at newlines (one 200 MB value costs 1.5x as much
    to take in, and a piece is decoded and split on its own thread), each piece with the number of its first line.
    `derived` columns are made in the same pass, so the lines are not copied into a second table for them.
    """
    kind = "temp table" if temp else "table"
    columns = f", {derived}" if derived else ""
    try:
        if source.data is None:
            # the size check catches a file that grew since it was hashed (the log of a game still running)
            text = ("(select 1 as start, content from read_text($path) where case when size = $size then true "
                    "else error('the file changed while it was read') end)")
            params: dict[str, object] = {"path": str(source.path.absolute()), "size": source.size}
        else:
            starts, parts = pieces(source.data, PIECE_BYTES)
            # decoded after the unnest, not inside it: decode(unnest(...)) costs 3x
            text = ("(select start, decode(part) as content "
                    "from (select unnest($starts) as start, unnest($parts) as part))")
            params = {"starts": starts, "parts": parts}
        con.execute(
            f"""
            create or replace {kind} {table} as
            with
            split as (select start, string_split(content, chr(10)) as lines from {text}),
            numbered as (select (start + unnest(range(len(lines))))::integer as line_no, unnest(lines) as line
                         from split)
            select *{columns} from numbered
            """,
            params,
        )
    except duckdb.Error as error:  # DuckDB says the text is not UTF-8, Python says where
        raw = source.raw()
        try:
            raw.decode("utf-8")
        except UnicodeDecodeError as bad:
            line = raw.count(b"\n", 0, bad.start) + 1
            raise LogFormatError(source.path, line, f"not UTF-8 text (byte 0x{raw[bad.start]:02x})") from bad
        raise LogFormatError(source.path, None, f"cannot read the text ({error})") from error
    con.execute(f"delete from {table} where line_no = (select max(line_no) from {table}) and line = ''")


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
