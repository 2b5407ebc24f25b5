"""Server and player-type parameters for synthetic matches.

The header lines come from a real rcssserver 19.0.0 game log (`data/rcssserver19_header.txt`: the server_param,
player_param and 18 player_type lines, verbatim). They are data, not code: the generator reads its physics constants
from the same lines it writes, so a synthetic log describes exactly the physics that produced it. The few values the
generator does not model are patched before writing, so that the header never claims noise the simulation did not add:
movement and kick noise (`ball_rand`, `player_rand`, `kick_rand` and each type's `kick_rand`) are 0, and the log
version and directories are those of the synthetic run.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

_PAIR = re.compile(r"\(([a-z_0-9]+) ((?:\"[^\"]*\")|[^()\s]+)\)")

#: Server parameters the generator does not simulate, and the values it writes instead (why: see the module doc).
SERVER_PATCH: dict[str, str] = {
    "ball_rand": "0",
    "player_rand": "0",
    "kick_rand": "0",
    "game_log_dir": '"./synth"',
    "text_log_dir": '"./synth"',
    "game_log_compression": "0",
    "text_log_compression": "0",
}


@dataclass(frozen=True)
class PlayerType:
    """The heterogeneous player type parameters the physics uses (one player_type line)."""

    id: int
    player_speed_max: float
    stamina_inc_max: float
    player_decay: float
    inertia_moment: float
    dash_power_rate: float
    player_size: float
    kickable_margin: float
    kick_power_rate: float
    extra_stamina: float
    effort_max: float
    effort_min: float

    def kickable_area(self, ball_size: float) -> float:
        """player_size + kickable_margin + ball_size: how far from the player's centre the ball can be kicked."""
        return self.player_size + self.kickable_margin + ball_size


def _read_header_lines() -> list[str]:
    text = resources.files("pylogmine.synth").joinpath("data/rcssserver19_header.txt").read_text(encoding="ascii")
    return [line for line in text.splitlines() if line]


def _pairs(line: str) -> list[tuple[str, str]]:
    return _PAIR.findall(line)


def _num(value: str) -> float:
    return float(value)


@dataclass(frozen=True)
class ServerParams:
    """Parsed header: the ordered (name, value) pairs of each line plus typed accessors for the physics."""

    server: tuple[tuple[str, str], ...]
    player: tuple[tuple[str, str], ...]
    types: tuple[tuple[tuple[str, str], ...], ...]

    @classmethod
    @lru_cache(maxsize=1)
    def load(cls) -> "ServerParams":
        lines = _read_header_lines()
        server = next(l for l in lines if l.startswith("(server_param "))
        player = next(l for l in lines if l.startswith("(player_param "))
        types = [l for l in lines if l.startswith("(player_type ")]
        if len(types) != 18:
            raise ValueError(f"expected 18 player_type lines in the header data, found {len(types)}")
        sp = tuple((k, SERVER_PATCH.get(k, v)) for k, v in _pairs(server))
        pt = []
        for line in types:
            pt.append(tuple((k, "0" if k == "kick_rand" else v) for k, v in _pairs(line)))
        return cls(server=sp, player=tuple(_pairs(player)), types=tuple(pt))

    def value(self, name: str) -> float:
        """A numeric server parameter by name."""
        return _num(dict(self.server)[name])

    def player_type(self, type_id: int) -> PlayerType:
        d = {k: v for k, v in self.types[type_id]}
        return PlayerType(
            id=int(d["id"]),
            player_speed_max=_num(d["player_speed_max"]),
            stamina_inc_max=_num(d["stamina_inc_max"]),
            player_decay=_num(d["player_decay"]),
            inertia_moment=_num(d["inertia_moment"]),
            dash_power_rate=_num(d["dash_power_rate"]),
            player_size=_num(d["player_size"]),
            kickable_margin=_num(d["kickable_margin"]),
            kick_power_rate=_num(d["kick_power_rate"]),
            extra_stamina=_num(d["extra_stamina"]),
            effort_max=_num(d["effort_max"]),
            effort_min=_num(d["effort_min"]),
        )

    def header_lines(self, version: int) -> list[str]:
        """The server_param, player_param and player_type lines as rcssserver writes them for ULG `version`."""
        server = [(k, str(version) if k == "game_log_version" else v) for k, v in self.server]
        out = ["(server_param " + "".join(f"({k} {v})" for k, v in server) + ")"]
        out.append("(player_param " + "".join(f"({k} {v})" for k, v in self.player) + ")")
        for t in self.types:
            out.append("(player_type " + "".join(f"({k} {v})" for k, v in t) + ")")
        return out
