"""One simulated player: its physical state and the command counters a show line prints.

A module of its own so that the engine (which moves players), the policies (which read them) and the writer
(which prints them) share it without importing each other.
"""

from __future__ import annotations

import math

from .params import PlayerType

STATE_STAND, STATE_KICK, STATE_GOALIE = 0x1, 0x2, 0x8


class Player:
    """One player's physical state, command counters and the little memory the shared behaviour needs."""

    __slots__ = ("side", "sign", "unum", "team", "ptype", "kr", "goalie", "x", "y", "vx", "vy", "body", "neck",
                 "view_width", "stamina", "effort", "recovery", "capacity", "counts", "state", "cooldown",
                 "macro", "planned_turn", "dribble_reps", "moving", "idx")

    def __init__(self, side: str, unum: int, team: str, ptype: PlayerType, ball_size: float, capacity: float,
                 idx: int) -> None:
        self.side = side
        self.sign = 1.0 if side == "l" else -1.0
        self.unum = unum
        self.team = team
        self.ptype = ptype
        self.kr = ptype.kickable_area(ball_size)
        self.goalie = unum == 1
        self.x, self.y = -3.0 * unum * self.sign, -37.0
        self.vx = self.vy = 0.0
        self.body = 0.0 if side == "l" else -180.0
        self.neck = 0
        self.view_width = 120
        self.stamina = 8000.0
        self.effort = ptype.effort_max
        self.recovery = 1.0
        self.capacity = capacity
        self.counts = [0] * 12
        self.state = STATE_STAND | (STATE_GOALIE if self.goalie else 0)
        self.cooldown = 0
        self.macro: str | None = None
        self.planned_turn = 0.0
        self.dribble_reps = 0
        self.moving = False
        self.idx = idx

    @property
    def name(self) -> str:
        return f"{self.team}_{self.unum}"

    def speed(self) -> float:
        return math.hypot(self.vx, self.vy)
