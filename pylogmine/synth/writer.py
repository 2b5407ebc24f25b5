"""rcg show lines and file output, formatted the way rcssserver 19 writes them.

rcssserver prints doubles through a C++ ostream with the default precision (6 significant digits, like C's %g) after
rounding positions and velocities to 4 decimals and body angles to 3; the neck is a whole number of degrees, the STATE
bits are hex with a 0x prefix except that zero prints as `0`, and `-0` appears when a tiny negative value rounds away.
ULG5 and ULG6 differ only in the focus point `(fp DIST DIR)` and the 12th counter (change_focus).
"""

from __future__ import annotations

import gzip
from pathlib import Path
from typing import Iterable, Protocol, Sequence

from .player import Player


class ShowSource(Protocol):
    """What a show line prints of a match (the engine's Match is one)."""

    version: int
    ball_x: float
    ball_y: float
    ball_vx: float
    ball_vy: float
    players: Sequence[Player]

_P6 = ("((%s %d) %d %s %g %g %g %g %g %d (v h %d) (fp 0 0) (s %g %g %g %g) "
       "(c %d %d %d %d %d %d %d %d %d %d %d %d))")
_P5 = ("((%s %d) %d %s %g %g %g %g %g %d (v h %d) (s %g %g %g %g) "
       "(c %d %d %d %d %d %d %d %d %d %d %d))")


def state_hex(state: int) -> str:
    """STATE bits as the server prints them: `0x9`, and zero as `0`."""
    return "0x%x" % state if state else "0"


def format_show(cycle: int, m: ShowSource) -> str:
    """One `(show ...)` line for the match's current state."""
    parts = ["(show %d ((b) %g %g %g %g)" % (cycle, round(m.ball_x, 4), round(m.ball_y, 4),
                                            round(m.ball_vx, 4), round(m.ball_vy, 4))]
    v6 = m.version >= 6
    fmt = _P6 if v6 else _P5
    for p in m.players:
        c = p.counts
        head = (p.side, p.unum, p.ptype.id, state_hex(p.state), round(p.x, 4), round(p.y, 4), round(p.vx, 4),
                round(p.vy, 4), round(p.body, 3), p.neck, p.view_width, p.stamina, p.effort, p.recovery,
                p.capacity)
        parts.append(fmt % (head + tuple(c if v6 else c[:11])))
    return " ".join(parts) + ")"


def write_lines(path: Path, lines: Iterable[str], gz: bool) -> Path:
    """Write text lines (LF endings, as the server does); gzip without a timestamp so the bytes are reproducible."""
    data = ("\n".join(lines) + "\n").encode("ascii")
    if gz:
        path = path.with_name(path.name + ".gz")
        with open(path, "wb") as raw, gzip.GzipFile(filename="", mode="wb", fileobj=raw, mtime=0) as f:
            f.write(data)
    else:
        path.write_bytes(data)
    return path
