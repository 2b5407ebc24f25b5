"""The match simulator: rcssserver's simple physics, a referee, shared off-ball behaviour and the planted policies.

One step follows the server's order: the commands a player sent at cycle T (decided on the show of T) are applied,
then every object moves (pos += vel; vel *= decay) and the referee looks at the result, which is the show of T+1.
A kick at T therefore shows in show T+1 as the KICK bit, the kicker's raised kick counter and the new ball velocity,
exactly the alignment real logs have. The numbers follow the match's own server_param and player_type lines
(params.py), so the header of a synthetic log describes the physics that made it.

What is simplified, and why it does not matter for the logs' consumers: no movement or kick noise (the header says
so), no collisions, no tackles, fouls, offside or goalie catches; goalies save by kicking.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .geometry import (
    FIELD_HALF_LENGTH,
    FIELD_HALF_WIDTH,
    PENALTY_AREA_HALF_WIDTH,
    PENALTY_AREA_X,
    clip,
    direction,
    unit,
    wrap180,
)
from .params import ServerParams
from .player import STATE_GOALIE, STATE_KICK, STATE_STAND, Player
from .policies import (
    GoaliePolicy,
    KickDecision,
    KickGeometry,
    TeamPolicy,
    nearest_teammate,
)
from .writer import format_show

# command counters, in the order of the show's (c ...) block
KICK, DASH, TURN, CATCH, MOVE, TURN_NECK, CHANGE_VIEW, SAY, TACKLE, POINTTO, ATTENTIONTO, CHANGE_FOCUS = range(12)


#: 4-4-2 home positions in the own frame (unum 1..11), the base of every team's formation
HOME: dict[int, tuple[float, float]] = {
    1: (-50.0, 0.0), 2: (-36.0, -21.0), 3: (-38.0, -7.0), 4: (-38.0, 7.0), 5: (-36.0, 21.0),
    6: (-19.0, -19.0), 7: (-21.0, -6.5), 8: (-21.0, 6.5), 9: (-19.0, 19.0), 10: (-5.0, -8.0), 11: (-5.0, 8.0),
}
KICKOFF_TAKER = 10
#: cycles a goalie needs to react to a shot (a planted weakness, so that goals happen)
GOALIE_DELAY = 5
#: a defender reaches only for balls slower than this (m/cycle); fast passes go through (a planted weakness)
OPP_CATCH_SPEED = 0.8
#: off-ball players stop running within DRIFT_STOP m of their spot (they start at their policy's drift_start)
DRIFT_STOP = 1.0
#: how close (m) the defender nearest the ball closes down, between ball and own goal, without tackling
PRESS_DISTANCE = 7.0
#: stamina below which off-ball players stop running unless far out of position
TIRED = 3500.0
RESTART_MODES = ("kick_off", "kick_in", "corner_kick", "goal_kick")


@dataclass
class Command:
    """One command as the player sends it: name and the exact (already rounded) parameters the server applies."""

    name: str
    args: tuple[Any, ...] = ()

    def text(self) -> str:
        if not self.args:
            return f"({self.name})"
        return "(" + self.name + " " + " ".join(_fmt_arg(a) for a in self.args) + ")"


def _fmt_arg(a: Any) -> str:
    if isinstance(a, str):
        return a
    if isinstance(a, int):
        return str(a)
    return "%.6g" % (a + 0.0)


def r3(x: float) -> float:
    """Command parameters are sent with three decimals, and the server applies what was sent."""
    v = round(x, 3)
    return v + 0.0 if v != 0 else 0.0


@dataclass
class MatchSpec:
    """What one synthetic match is: teams, policies, length, log version and seed."""

    team_l: str
    team_r: str
    policy_l: TeamPolicy
    policy_r: TeamPolicy
    seed: int
    cycles: int = 6000
    version: int = 6
    start_time: str = "20260601120000"  # YYYYMMDDhhmmss, written into the file name and the result message


@dataclass
class KickRecord:
    cycle: int
    stopped: int
    side: str
    unum: int
    team: str
    intent: str
    kind: str
    power: float
    direction: float
    target: tuple[float, float]
    receiver: int | None
    playmode: str
    features: dict[str, float]
    outcome: str | None = None  # what the generator saw happen next (diagnostics; tests use the logs)


@dataclass
class MatchResult:
    rcg_lines: list[str]
    rcl_lines: list[str]
    kicks: list[KickRecord]
    macros: list[dict[str, Any]]
    score_l: int
    score_r: int
    events: list[dict[str, Any]] = field(default_factory=list)


class Match:
    """Simulates one match and collects its rcg and rcl lines."""

    def __init__(self, spec: MatchSpec, params: ServerParams | None = None) -> None:
        self.spec = spec
        self.sp = params or ServerParams.load()
        self.rng = random.Random(spec.seed)
        sp = self.sp
        self.ball_decay = sp.value("ball_decay")
        self.ball_speed_max = sp.value("ball_speed_max")
        self.ball_accel_max = sp.value("ball_accel_max")
        self.ball_size = sp.value("ball_size")
        self.stamina_max = sp.value("stamina_max")
        self.goal_half_width = sp.value("goal_width") / 2.0
        self.side_dash_rate = sp.value("side_dash_rate")
        self.visible_distance = sp.value("visible_distance")
        self.back_dash_rate = sp.value("back_dash_rate")
        self.version = spec.version
        v = sp.value
        self._rec = (v("recover_dec_thr") * self.stamina_max, v("recover_min"), v("recover_dec"),
                     v("effort_dec_thr") * self.stamina_max, v("effort_dec"), v("effort_inc_thr") * self.stamina_max,
                     v("effort_inc"))
        capacity = sp.value("stamina_capacity")
        types = list(range(1, 18))
        self.rng.shuffle(types)
        self.players: list[Player] = []
        for side, team in (("l", spec.team_l), ("r", spec.team_r)):
            for unum in range(1, 12):
                type_id = 0 if unum == 1 else types[(unum - 2 + (0 if side == "l" else 7)) % 17]
                self.players.append(Player(side, unum, team, sp.player_type(type_id), self.ball_size, capacity,
                                           len(self.players)))
        self.policies = {1.0: spec.policy_l, -1.0: spec.policy_r}
        self.goalie_policy = GoaliePolicy()
        self.ball_x = self.ball_y = self.ball_vx = self.ball_vy = 0.0
        self.mode = "before_kick_off"
        self.mode_since = 0
        self.score = {1.0: 0, -1.0: 0}
        self.last_touch: Player | None = None
        self.last_kick: KickRecord | None = None
        self.dribbler: Player | None = None
        self.shot_active = False
        self.clear_active = False  # a clearance is meant to go out: the clearing side does not chase it
        self.shot_cycle = -100
        self.taker: Player | None = None
        self.taker_wait = 0
        self.restart_kicked = False
        self.rcg: list[str] = []
        self.rcl: list[str] = []
        self.kicks: list[KickRecord] = []
        self.macro_runs: list[dict[str, Any]] = []
        self.events: list[dict[str, Any]] = []
        self._pending_rcg: list[str] = []
        self._decay_pow = self.ball_decay ** np.arange(0, 61, dtype=float)
        self._geom = (1.0 - self._decay_pow) / (1.0 - self.ball_decay)
        self._steps = np.arange(0, 61, dtype=float)
        self._kr = np.array([p.kr for p in self.players])[:, None]
        self._outfield_rows = {sign: [q.idx for q in self.players if q.sign == sign and not q.goalie]
                               for sign in (1.0, -1.0)}
        self._plan: tuple[Player | None, Player | None, str] = (None, None, "own")
        self._intercepts: dict[int, tuple[float, float]] = {}

    # ---------------------------------------------------------------------------------------------------------
    # small queries the policies use
    def team_players(self, sign: float) -> list[Player]:
        return self.players[:11] if sign > 0 else self.players[11:]

    def goalie_of(self, sign: float) -> Player | None:
        return self.team_players(sign)[0]

    def ball_speed(self) -> float:
        return math.hypot(self.ball_vx, self.ball_vy)

    def ball_dist(self, p: Player) -> float:
        return math.hypot(self.ball_x - p.x, self.ball_y - p.y)

    def kickable(self, p: Player) -> bool:
        return self.ball_dist(p) <= p.kr

    def kick_geometry(self, p: Player) -> KickGeometry:
        """The server's effective kick power factor for this player and the ball where it is now."""
        dist = self.ball_dist(p)
        dir_diff = abs(wrap180(direction(self.ball_x - p.x, self.ball_y - p.y) - p.body)) if dist > 1e-9 else 0.0
        dist_ball = max(0.0, dist - p.ptype.player_size - self.ball_size)
        eff = 1.0 - 0.25 * dir_diff / 180.0 - 0.25 * dist_ball / p.ptype.kickable_margin
        return KickGeometry(eff=eff, kick_power_rate=p.ptype.kick_power_rate, accel_max=self.ball_accel_max)

    def lane_open(self, x0: float, y0: float, x1: float, y1: float, opp_sign: float, width: float) -> bool:
        """No player of side opp_sign within `width` of the segment (x0, y0) -> (x1, y1)."""
        dx, dy = x1 - x0, y1 - y0
        n2 = dx * dx + dy * dy or 1.0
        for q in self.team_players(opp_sign):
            t = clip(((q.x - x0) * dx + (q.y - y0) * dy) / n2, 0.0, 1.0)
            if math.hypot(x0 + t * dx - q.x, y0 + t * dy - q.y) < width:
                return False
        return True

    # ---------------------------------------------------------------------------------------------------------
    # output
    def _rcl(self, cycle: int, stopped: int, text: str) -> None:
        self.rcl.append(f"{cycle},{stopped}\t{text}")

    def _referee(self, cycle: int, stopped: int, event: str) -> None:
        self._rcl(cycle, stopped, f"(referee {event})")

    def _playmode_rcg(self, cycle: int, mode: str) -> None:
        self._pending_rcg.append(f"(playmode {cycle} {mode})")

    def _team_rcg(self, cycle: int) -> None:
        self._pending_rcg.append(
            f"(team {cycle} {self.spec.team_l} {self.spec.team_r} {self.score[1.0]} {self.score[-1.0]})")

    def _show(self, cycle: int) -> None:
        self.rcg.extend(self._pending_rcg)
        self._pending_rcg.clear()
        self.rcg.append(format_show(cycle, self))
        for p in self.players:
            p.state = STATE_STAND | (STATE_GOALIE if p.goalie else 0)

    # ---------------------------------------------------------------------------------------------------------
    # the whole match
    def run(self) -> MatchResult:
        spec = self.spec
        half = spec.cycles // 2
        self._before_kick_off(0, "l")
        self._team_rcg(1)
        self.t = 0
        t = 1
        while True:
            # clock-running cycle t: show, decide, step
            self._show(t)
            if t == spec.cycles:
                break
            self._play_cycle(t)
            t += 1
            if self.mode in ("goal_l", "goal_r") and t != half and t != spec.cycles:
                t = self._goal_stoppage(t)
                continue
            if t == half and spec.cycles > 1:
                self._half_time(t)
                t += 1
                continue
            if t == spec.cycles:
                self._referee(t, 0, "time_up")
                self._referee(t, 0, "time_over")
                self.mode = "time_over"
                self._playmode_rcg(t, "time_over")
                for p in self.players:
                    self._rcl(t, 0, f"Recv {p.name}: (bye)")
        self._finish(t)
        return MatchResult(self.rcg, self.rcl, self.kicks, self.macro_runs, self.score[1.0], self.score[-1.0],
                           self.events)

    def _finish(self, t: int) -> None:
        date = self.spec.start_time[:12]
        self.rcg.append(f'(msg {t} 1 "(result {date} {self.spec.team_l}_{self.score[1.0]}-vs-'
                        f'{self.spec.team_r}_{self.score[-1.0]})")')
        self.rcg.append(f"(team {t} {self.spec.team_l} {self.spec.team_r} {self.score[1.0]} {self.score[-1.0]})")

    # ---------------------------------------------------------------------------------------------------------
    # stoppages
    def _kickoff_position(self, p: Player, kicking: bool) -> tuple[float, float]:
        hx, hy = HOME[p.unum]
        if p.goalie:
            return hx, hy
        if kicking and p.unum == KICKOFF_TAKER:
            return -0.4, 0.0
        x = min(hx * 0.55 - 2.0, -1.0)
        if not kicking and math.hypot(x, hy) < 10.0:
            x = -10.5
        return x, hy

    def _move_all(self, cycle: int, stopped: int, kicking_side: str) -> None:
        """Every player moves to its kick-off position (own frame) and faces the opponent goal."""
        order = list(self.players)
        self.rng.shuffle(order)
        for p in order:
            mx, my = self._kickoff_position(p, p.side == kicking_side)
            cmds = [Command("move", (r3(mx), r3(my)))]
            p.x, p.y = p.sign * mx, p.sign * my
            p.vx = p.vy = 0.0
            p.counts[MOVE] += 1
            turn = r3(wrap180((0.0 if p.sign > 0 else 180.0) - p.body))
            if abs(turn) > 0.5:
                cmds.append(Command("turn", (turn,)))
            if p.neck != 0:
                cmds.append(Command("turn_neck", (-p.neck,)))
                p.counts[TURN_NECK] += 1
                p.neck = 0
            self._rcl(cycle, stopped, f"Recv {p.name}: " + "".join(c.text() for c in cmds) + "(done)")
            if len(cmds) > 1 and cmds[1].name == "turn":
                p.counts[TURN] += 1
                p.body = wrap180(p.body + cmds[1].args[0])
        for coach in (self.spec.team_l, self.spec.team_r):
            self._rcl(cycle, stopped, f"Recv {coach}_Coach: (done)")

    def _idle_all(self, cycle: int, stopped: int) -> None:
        order = list(self.players)
        self.rng.shuffle(order)
        for p in order:
            self._rcl(cycle, stopped, f"Recv {p.name}: (done)")
            self._recover(p)
        for coach in (self.spec.team_l, self.spec.team_r):
            self._rcl(cycle, stopped, f"Recv {coach}_Coach: (done)")

    def _before_kick_off(self, cycle: int, kicking_side: str) -> None:
        """Cycle 0: the clients connect (init lines), move to their kick-off positions, then the referee starts."""
        s = 0
        for team in (self.spec.team_l, self.spec.team_r):
            for p in self.team_players(1.0 if team == self.spec.team_l else -1.0):
                s += 1
                goalie = " (goalie)" if p.goalie else ""
                self._rcl(cycle, s, f"Recv {p.name}: (init {team} (version 18){goalie})")
                view = "wide" if p.goalie else "normal"
                self._rcl(cycle, s, f"Recv {p.name}: (change_view {view})(done)")
                p.view_width = 180 if p.goalie else 120
                p.counts[CHANGE_VIEW] += 1
            s += 1
            self._rcl(cycle, s, f"Recv {team}_Coach: (init {team} (version 18))")
        s += 1
        self._move_all(cycle, s, kicking_side)
        for _ in range(self.rng.randint(20, 40)):
            s += 1
            self._idle_all(cycle, s)
        s += 1
        self._start_kick_off(cycle, s, kicking_side)

    def _start_kick_off(self, cycle: int, stopped: int, side: str) -> None:
        self._referee(cycle, stopped, f"kick_off_{side}")
        self._set_mode(f"kick_off_{side}", cycle + 1)
        self.ball_x = self.ball_y = self.ball_vx = self.ball_vy = 0.0
        self.last_touch = None
        self.dribbler = None
        self.shot_active = False
        self.clear_active = False

    def _half_time(self, t: int) -> None:
        """Half time: referee lines, players move back (no shows while before_kick_off), kick-off for the right."""
        self._referee(t, 0, "half_time")
        self._referee(t, 0, "before_kick_off")
        self.mode = "before_kick_off"
        self._move_all(t, 0, "r")
        n = self.rng.randint(40, 50)
        for s in range(1, n):
            self._idle_all(t, s)
        self._start_kick_off(t, n, "r")
        self._idle_all(t, n)

    def _goal_stoppage(self, t: int) -> int:
        """After a goal the clock stops: 51 shows of cycle t, players walk back by move commands, then kick-off."""
        scored_by = "l" if self.mode == "goal_l" else "r"
        kicking = "r" if scored_by == "l" else "l"
        self.ball_vx = self.ball_vy = 0.0
        for s in range(0, 51):
            self._show_stopped(t, s)
            if s == 0:
                self._move_all(t, s, kicking)
            else:
                self._idle_all(t, s)
        self._start_kick_off(t, 51, kicking)
        return t + 1

    def _show_stopped(self, t: int, s: int) -> None:
        self._show(t)

    # ---------------------------------------------------------------------------------------------------------
    def _set_mode(self, mode: str, rcg_cycle: int) -> None:
        self.mode = mode
        self.mode_since = rcg_cycle
        self._playmode_rcg(rcg_cycle, mode)
        self.restart_kicked = False
        if mode.startswith(RESTART_MODES):
            side_sign = 1.0 if mode.endswith("_l") else -1.0
            self.taker = self._choose_taker(side_sign, mode)
            self.taker_wait = self.rng.randint(6, 22) if not mode.startswith("kick_off") else self.rng.randint(3, 25)
            self.dribbler = None
            self.shot_active = False
            self.clear_active = False
        else:
            self.taker = None

    def _choose_taker(self, sign: float, mode: str) -> Player:
        team = self.team_players(sign)
        if mode.startswith("goal_kick"):
            return team[0]
        if mode.startswith("kick_off"):
            return team[KICKOFF_TAKER - 1]
        return min(team[1:], key=lambda p: self.ball_dist(p))

    # ---------------------------------------------------------------------------------------------------------
    # one clock-running cycle
    def _play_cycle(self, t: int) -> None:
        self.t = t
        cmds: dict[int, list[Command]] = {p.idx: [] for p in self.players}
        kick: tuple[Player, KickDecision] | None = None
        restart = self.mode.startswith(RESTART_MODES) and not self.restart_kicked
        if restart:
            kick = self._decide_restart(cmds)
        else:
            kick = self._decide_play(cmds)
        for p in self.players:
            self._neck_and_view(p, cmds[p.idx])
        # log the commands (arrival order shuffled, as a real server interleaves its clients)
        order = list(self.players)
        self.rng.shuffle(order)
        play_on_after: Player | None = None
        if kick is not None and restart and not self.mode.startswith("goal_kick"):
            play_on_after = kick[0]
        for p in order:
            line = "".join(c.text() for c in cmds[p.idx])
            self._rcl(t, 0, f"Recv {p.name}: {line}(done)")
            if p is play_on_after:
                self._referee(t, 0, "play_on")
        for coach in (self.spec.team_l, self.spec.team_r):
            self._rcl(t, 0, f"Recv {coach}_Coach: (done)")
        if kick is not None:
            self._record_kick(t, kick[0], kick[1])
        self._step(cmds, kick)
        if play_on_after is not None:
            self._set_mode("play_on", t + 1)
        elif kick is not None and restart:
            self.restart_kicked = True
        self._referee_after_step(t + 1)

    def _record_kick(self, t: int, p: Player, k: KickDecision) -> None:
        rec = KickRecord(t, 0, p.side, p.unum, p.team, k.intent, k.kind, k.power, k.direction,
                         (round(k.target[0], 4), round(k.target[1], 4)), k.receiver, self.mode,
                         {n: round(v, 4) for n, v in k.features.items()})
        if self.last_kick is not None and self.last_kick.outcome is None:
            prev = self.last_kick
            if p.side != prev.side:
                prev.outcome = "shot_saved" if prev.intent == "shot" else "lost"
            elif p.unum == prev.unum:
                prev.outcome = "dribble"
            else:
                prev.outcome = "pass"
        self.kicks.append(rec)
        self.last_kick = rec
        for q in self.players:  # another touch ends any dribble macro in progress
            q.macro = None
            if q is not p:
                q.dribble_reps = 0
        p.dribble_reps = p.dribble_reps + 1 if k.kind == "dribble" else 0
        self.last_touch = p
        p.cooldown = 0 if k.intent == "dribble" else 10
        self.dribbler = p if k.intent == "dribble" else None
        self.shot_active = k.intent == "shot"
        self.clear_active = k.intent == "clear"
        self.shot_cycle = t
        if k.kind == "dribble":
            p.macro = "turn"
            p.planned_turn = k.features.get("planned_turn", 0.0)
            self.macro_runs.append({"side": p.side, "unum": p.unum, "kick_cycle": t})

    # ---------------------------------------------------------------------------------------------------------
    # decisions
    def _policy(self, p: Player) -> TeamPolicy:
        return self.goalie_policy if p.goalie else self.policies[p.sign]

    def _decide_restart(self, cmds: dict[int, list[Command]]) -> tuple[Player, KickDecision] | None:
        taker = self.taker
        assert taker is not None
        kick = None
        if self.kickable(taker) and self.taker_wait <= 0 and self.t + 1 != self.spec.cycles // 2:
            dec = self._policy(taker).on_ball(self, taker, restart=True)
            cmds[taker.idx].append(Command("kick", (r3(dec.power), r3(dec.direction))))
            dec.power, dec.direction = r3(dec.power), r3(dec.direction)
            kick = (taker, dec)
        else:
            self.taker_wait -= 1
            if not self.kickable(taker) or self.ball_dist(taker) > taker.kr - 0.25:
                self._go_to(taker, self.ball_x, self.ball_y, cmds[taker.idx], tolerance=0.3, fast=True)
            else:
                self._face(taker, self._attack_point(taker), cmds[taker.idx])
        restart_sign = 1.0 if self.mode.endswith("_l") else -1.0
        for p in self.players:
            if p is taker:
                continue
            tx, ty = self._formation_target(p, attacking=p.sign == restart_sign)
            if p.sign != restart_sign:
                dx, dy = tx - self.ball_x, ty - self.ball_y
                dd = math.hypot(dx, dy)
                if dd < 10.0:
                    if dd < 1e-6:
                        dx, dy, dd = -p.sign, 0.0, 1.0
                    tx, ty = self.ball_x + dx / dd * 10.0, self.ball_y + dy / dd * 10.0
            self._drift_to(p, tx, ty, cmds[p.idx])
        return kick

    def _attack_point(self, p: Player) -> tuple[float, float]:
        return FIELD_HALF_LENGTH * p.sign, 0.0

    def _decide_play(self, cmds: dict[int, list[Command]]) -> tuple[Player, KickDecision] | None:
        for p in self.players:
            if p.cooldown > 0:
                p.cooldown -= 1
        own_chaser, opp_chaser, winner = self._race()
        self._presser = {sign: min((q for q in self.team_players(sign) if not q.goalie), key=self.ball_dist)
                         for sign in (1.0, -1.0)}
        kicker: Player | None = None
        first = own_chaser if winner == "own" else opp_chaser
        if (first is not None and self.kickable(first) and first.macro not in ("turn", "dash0")
                and self.t + 1 != self.spec.cycles // 2):  # the step into half time is never shown: no kick
            kicker = first
        # only the race's winner goes for the ball; the other side's best player closes down instead
        if winner == "own":
            opp_chaser = None
        else:
            own_chaser = None
        kick = None
        if kicker is not None:
            dec = self._policy(kicker).on_ball(self, kicker, restart=False)
            if dec.intent == "hold":  # turn with the ball at the feet: a body turn, no kick
                cmds[kicker.idx].append(self._turn_to(kicker, dec.direction))
            else:
                dec.power, dec.direction = r3(dec.power), r3(dec.direction)
                cmds[kicker.idx].append(Command("kick", (dec.power, dec.direction)))
                kick = (kicker, dec)
        for p in self.players:
            if p is kicker:
                continue
            c = cmds[p.idx]
            if p.macro == "turn":
                c.append(Command("turn", (r3(p.planned_turn),)))
                p.macro = "dash0"
                if self.macro_runs and self.macro_runs[-1]["unum"] == p.unum and self.macro_runs[-1]["side"] == p.side:
                    self.macro_runs[-1]["turn_cycle"] = self.t
                continue
            if p is own_chaser or p is opp_chaser:
                ix, iy = self._intercepts.get(p.idx, (self.ball_x, self.ball_y))
                if p is self.dribbler:
                    self._dribble_dash(p, ix, iy, c)
                    p.macro = "dash" if p.macro in ("dash0", "dash") else p.macro
                else:
                    self._go_to(p, ix, iy, c, tolerance=0.2, fast=True)
                continue
            if p.macro == "dash":
                p.macro = None
            self._position(p, own_chaser, opp_chaser, winner, c)
        return kick

    def _race(self) -> tuple[Player | None, Player | None, str]:
        """Who reaches the ball first on its predicted path, for the team that last touched it and for the other.

        The other team gives away `reaction` cycles (its policy's passiveness): lost balls happen when a pass is so
        poor that an opponent still gets there first.
        """
        self._intercepts.clear()
        poss_sign = self.last_touch.sign if self.last_touch is not None else 1.0
        geom = self._geom
        bx = self.ball_x + self.ball_vx * geom
        by = self.ball_y + self.ball_vy * geom
        out = (np.abs(bx) > FIELD_HALF_LENGTH) | (np.abs(by) > FIELD_HALF_WIDTH)
        k_out = int(np.argmax(out)) if out.any() else len(bx)
        players = self.players
        px = np.fromiter((p.x for p in players), float, 22)[:, None]
        py = np.fromiter((p.y for p in players), float, 22)[:, None]
        sp = np.fromiter((p.vx * p.vx + p.vy * p.vy for p in players), float, 22)[:, None]
        dist = np.hypot(bx[None, :] - px, by[None, :] - py) - self._kr
        ok = dist <= np.maximum(0.0, self._steps[None, :] - 0.8 + 0.5 * np.sqrt(sp))
        ok[:, k_out:] = False
        # the planted defence only picks up balls slower than OPP_CATCH_SPEED (goalies take any ball)
        slow = (self.ball_speed() * self._decay_pow) < OPP_CATCH_SPEED
        opp_rows = self._outfield_rows[-poss_sign]
        ok[opp_rows] &= slow[None, :]
        any_ok = ok.any(axis=1)
        first = np.argmax(ok, axis=1)
        best: dict[float, tuple[Player | None, int]] = {1.0: (None, 10**6), -1.0: (None, 10**6)}
        for p in players:
            if not any_ok[p.idx]:
                continue
            tk = int(first[p.idx])
            if p.goalie:
                ox, oy = p.sign * float(bx[tk]), p.sign * float(by[tk])
                if not (ox < -PENALTY_AREA_X and abs(oy) < PENALTY_AREA_HALF_WIDTH):
                    continue
            if p.sign == poss_sign:
                if self.shot_active or self.clear_active:
                    continue
                if self.dribbler is not None and p is not self.dribbler:
                    continue
                if p.cooldown > 0 and p is not self.dribbler:
                    continue
                if p is self.last_touch and self.dribbler is None and self.last_kick is not None:
                    continue  # a passer does not chase his own pass
            else:
                if self.shot_active and (not p.goalie or self.t - self.shot_cycle < GOALIE_DELAY):
                    continue
            if tk < best[p.sign][1]:
                best[p.sign] = (p, tk)
        for sign, (p, tk) in best.items():
            if p is None:
                continue
            if sign == poss_sign and p is not self.dribbler:
                # a receiver waits where the path passes nearest to him instead of running back at the ball
                tk = int(np.argmin(np.where(ok[p.idx], dist[p.idx], np.inf)))
            self._intercepts[p.idx] = (float(bx[tk]), float(by[tk]))
        own, t_own = best[poss_sign]
        opp, t_opp = best[-poss_sign]
        self._last_race = (t_own, t_opp)
        if self.dribbler is not None and own is None:
            self.dribbler = None
        reaction = self.policies[-poss_sign].reaction if opp is not None and not opp.goalie else 1
        if opp is not None and (own is None or t_opp + reaction < t_own):
            return own, opp, "opp"
        return own, opp, "own"

    # ---------------------------------------------------------------------------------------------------------
    # movement primitives
    def _turn_to(self, p: Player, rel: float) -> Command:
        """The turn moment that rotates the body by `rel` given the player's inertia at its current speed."""
        moment = clip(rel * (1.0 + p.ptype.inertia_moment * p.speed()), -180.0, 180.0)
        return Command("turn", (r3(moment),))

    def _face(self, p: Player, point: tuple[float, float], c: list[Command]) -> None:
        rel = wrap180(direction(point[0] - p.x, point[1] - p.y) - p.body)
        if abs(rel) > 10.0:
            c.append(self._turn_to(p, rel))

    def _go_to(self, p: Player, tx: float, ty: float, c: list[Command], tolerance: float = 1.0,
               fast: bool = False) -> None:
        dx, dy = tx - p.x, ty - p.y
        dist = math.hypot(dx, dy)
        if dist <= tolerance:
            return
        rel = wrap180(direction(dx, dy) - p.body)
        limit = 40.0 if fast else 25.0
        if abs(rel) > limit and dist > 1.5:
            c.append(self._turn_to(p, rel))
            return
        if fast:
            power = 100.0
        else:
            power = clip(round(dist * 18.0), 20.0, 100.0)
        if p.stamina < 1500.0 and not fast:
            power = min(power, 40.0)
        dash_dir = float(round(rel)) if abs(rel) > 3.0 else 0.0
        c.append(Command("dash", (int(power),) if dash_dir == 0.0 else (int(power), int(dash_dir))))

    def _drift_to(self, p: Player, tx: float, ty: float, c: list[Command]) -> None:
        """Off-ball movement in bursts: start running when the target is more than drift_start m away, turn to it,
        run at full power (steering by the dash direction within 30 degrees), stop within DRIFT_STOP m and stand (no
        command) until the target moves away again; tired players rest."""
        dist = math.hypot(tx - p.x, ty - p.y)
        if not p.moving:
            if dist <= self.policies[p.sign].drift_start:
                return
            p.moving = True
        if dist <= DRIFT_STOP:
            p.moving = False
            return
        if p.stamina < TIRED and dist < 15.0:  # a tired player rests unless far out of position
            p.moving = False
            return
        rel = wrap180(direction(tx - p.x, ty - p.y) - p.body)
        if abs(rel) > 30.0:
            c.append(self._turn_to(p, rel))
            return
        dash_dir = int(round(rel)) if abs(rel) >= 1.0 else 0
        c.append(Command("dash", (100, dash_dir) if dash_dir else (100,)))

    def _dribble_dash(self, p: Player, tx: float, ty: float, c: list[Command]) -> None:
        """The macro's dash: full power after the ball, steering with the dash direction only (within +-14)."""
        rel = wrap180(direction(tx - p.x, ty - p.y) - p.body)
        dash_dir = int(round(clip(rel, -14.0, 14.0)))
        c.append(Command("dash", (100, dash_dir)) if dash_dir != 0 else Command("dash", (100,)))

    def _formation_target(self, p: Player, attacking: bool) -> tuple[float, float]:
        """Formation anchored to the ball (own frame): lines sit behind, level with and ahead of the ball."""
        hx, hy = HOME[p.unum]
        bx, by = self.ball_x * p.sign, self.ball_y * p.sign
        if not p.goalie:  # the formation shifts in zones, not with every metre the ball moves
            zone = self.policies[p.sign].zone
            bx, by = round(bx / zone) * zone, round(by / zone) * zone
        if p.goalie:
            return p.sign * -50.5, p.sign * clip(round(by / 12.0) * 1.5, -3.0, 3.0)
        line = 0 if p.unum <= 5 else 1 if p.unum <= 9 else 2
        if attacking:
            x = (clip(bx - 22.0, -40.0, 18.0), clip(bx - 5.0, -30.0, 36.0), clip(bx + 11.0, -12.0, 43.0))[line]
            y = hy * 1.05 + 0.2 * by
        else:
            x = (clip(bx - 20.0, -45.0, -10.0), clip(bx - 12.0, -40.0, 0.0), clip(bx + 8.0, -25.0, 25.0))[line]
            y = hy * 0.75 + 0.35 * by
        return p.sign * x, p.sign * clip(y, -31.0, 31.0)

    def _position(self, p: Player, own_chaser: Player | None, opp_chaser: Player | None, winner: str,
                  c: list[Command]) -> None:
        poss_sign = self.last_touch.sign if self.last_touch is not None else 1.0
        attacking = p.sign == poss_sign
        if not attacking and not p.goalie and (own_chaser is not None or opp_chaser is not None):
            # the defender nearest the ball closes down to PRESS_DISTANCE, between ball and own goal
            if self._presser.get(p.sign) is p:
                gx = -FIELD_HALF_LENGTH * p.sign
                dx, dy = gx - self.ball_x, -self.ball_y
                n = math.hypot(dx, dy) or 1.0
                self._drift_to(p, self.ball_x + dx / n * PRESS_DISTANCE, self.ball_y + dy / n * PRESS_DISTANCE, c)
                return
        tx, ty = self._formation_target(p, attacking)
        if p.goalie:  # the goalie steps across only when the ball has moved him well out of line
            if math.hypot(tx - p.x, ty - p.y) > 2.0:
                self._go_to(p, tx, ty, c, tolerance=0.5, fast=True)
        else:
            self._drift_to(p, tx, ty, c)

    def _neck_and_view(self, p: Player, c: list[Command]) -> None:
        """Look at the ball in 30-degree steps (straight ahead when it is close, or at the nearest teammate for
        teams whose policy says so), widen the view when the ball is far."""
        d = self.ball_dist(p)
        if d < 3.0 and not p.goalie and self.policies[p.sign].look_at_mate:
            # with the ball at the feet, look (in 30-degree steps) at the nearest teammate further up the field
            mate = nearest_teammate(self, p, ahead=2.0)
            rel = wrap180(direction(mate.x - p.x, mate.y - p.y) - p.body)
            target = int(clip(round(rel / 30.0) * 30.0, -90.0, 90.0))
        elif d < 3.0:
            target = 0
        else:
            rel = wrap180(direction(self.ball_x - p.x, self.ball_y - p.y) - p.body)
            if abs(rel - p.neck) <= self.policies[p.sign].neck_slack or abs(rel) > 135.0:
                target = p.neck  # still in view, or behind: keep the neck where it is
            else:
                target = int(clip(round(rel / 30.0) * 30.0, -90.0, 90.0))
        if target != p.neck:
            c.append(Command("turn_neck", (target - p.neck,)))
        if not p.goalie:
            if p.view_width == 120 and d > 40.0:
                c.append(Command("change_view", ("wide",)))
            elif p.view_width == 180 and d < 35.0:
                c.append(Command("change_view", ("normal",)))

    # ---------------------------------------------------------------------------------------------------------
    # physics
    def _step(self, cmds: dict[int, list[Command]], kick: tuple[Player, KickDecision] | None) -> None:
        # the kick first, on the ball as it is now (the positions of show T)
        if kick is not None:
            p, dec = kick
            geo = self.kick_geometry(p)
            accel = geo.accel(dec.power)
            ux, uy = unit(p.body + dec.direction)
            self.ball_vx += accel * ux
            self.ball_vy += accel * uy
            sp = self.ball_speed()
            if sp > self.ball_speed_max:
                self.ball_vx *= self.ball_speed_max / sp
                self.ball_vy *= self.ball_speed_max / sp
            p.counts[KICK] += 1
            p.state |= STATE_KICK
        for p in self.players:
            for cmd in cmds[p.idx]:
                n = cmd.name
                if n == "dash":
                    self._apply_dash(p, float(cmd.args[0]), float(cmd.args[1]) if len(cmd.args) > 1 else 0.0)
                elif n == "turn":
                    moment = clip(float(cmd.args[0]), -180.0, 180.0)
                    p.body = wrap180(p.body + moment / (1.0 + p.ptype.inertia_moment * p.speed()))
                    p.counts[TURN] += 1
                elif n == "turn_neck":
                    p.neck = int(clip(p.neck + cmd.args[0], -90, 90))
                    p.counts[TURN_NECK] += 1
                elif n == "change_view":
                    p.view_width = 180 if cmd.args[0] == "wide" else 120 if cmd.args[0] == "normal" else 60
                    p.counts[CHANGE_VIEW] += 1
            # move
            sp = p.speed()
            vmax = p.ptype.player_speed_max
            if sp > vmax:
                p.vx *= vmax / sp
                p.vy *= vmax / sp
            p.x = clip(p.x + p.vx, -57.5, 57.5)
            p.y = clip(p.y + p.vy, -39.0, 39.0)
            p.vx *= p.ptype.player_decay
            p.vy *= p.ptype.player_decay
            self._recover(p)
        self._prev_ball = (self.ball_x, self.ball_y)
        self.ball_x += self.ball_vx
        self.ball_y += self.ball_vy
        self.ball_vx *= self.ball_decay
        self.ball_vy *= self.ball_decay

    def _apply_dash(self, p: Player, power: float, dash_dir: float) -> None:
        power = clip(power, 0.0, 100.0)
        available = p.stamina + p.ptype.extra_stamina
        if power > available:
            power = max(0.0, available)
        p.stamina = max(0.0, p.stamina - power)
        a = abs(dash_dir)
        if a > 90.0:
            rate = self.back_dash_rate - (self.back_dash_rate - self.side_dash_rate) * (1.0 - (a - 90.0) / 90.0)
        else:
            rate = self.side_dash_rate + (1.0 - self.side_dash_rate) * (1.0 - a / 90.0)
        accel = min(power * p.ptype.dash_power_rate * p.effort * rate, 1.0)
        ux, uy = unit(p.body + dash_dir)
        p.vx += accel * ux
        p.vy += accel * uy
        p.counts[DASH] += 1

    def _recover(self, p: Player) -> None:
        """Stamina recovery from the capacity (server 13+), with effort falling when the player is exhausted."""
        r = self._rec
        if p.stamina <= r[0]:
            p.recovery = max(r[1], p.recovery - r[2])
        if p.stamina <= r[3]:
            p.effort = max(p.ptype.effort_min, p.effort - r[4])
        elif p.stamina >= r[5] and p.effort < p.ptype.effort_max:
            p.effort = min(p.ptype.effort_max, p.effort + r[6])
        inc = min(p.recovery * p.ptype.stamina_inc_max, self.stamina_max - p.stamina, p.capacity)
        if inc > 0:
            p.stamina += inc
            p.capacity -= inc

    # ---------------------------------------------------------------------------------------------------------
    # referee
    def _referee_after_step(self, t: int) -> None:
        bx, by = self.ball_x, self.ball_y
        if self.mode.startswith("goal_kick") and self.restart_kicked:
            ox = bx * (1.0 if self.mode.endswith("_l") else -1.0)
            inside = ox < -PENALTY_AREA_X and abs(by) < PENALTY_AREA_HALF_WIDTH
            if not inside and abs(bx) <= FIELD_HALF_LENGTH and abs(by) <= FIELD_HALF_WIDTH:
                self._referee(t, 0, "play_on")
                self._set_mode("play_on", t)
                return
        if abs(bx) <= FIELD_HALF_LENGTH and abs(by) <= FIELD_HALF_WIDTH:
            if self.shot_active and self.ball_speed() < 0.3:
                self.shot_active = False
            if self.clear_active and self.ball_speed() < 0.5:
                self.clear_active = False
            return
        px, py = self._prev_ball
        last_sign = self.last_touch.sign if self.last_touch is not None else 1.0
        if abs(bx) > FIELD_HALF_LENGTH:
            frac = (math.copysign(FIELD_HALF_LENGTH, bx) - px) / (bx - px) if bx != px else 1.0
            y_cross = py + frac * (by - py)
            if abs(y_cross) < self.goal_half_width:
                scorer = 1.0 if bx > 0 else -1.0
                self.score[scorer] += 1
                side = "l" if scorer > 0 else "r"
                self._referee(t, 0, f"goal_{side}_{self.score[scorer]}")
                self.mode = f"goal_{side}"
                self._playmode_rcg(t, f"goal_{side}")
                self._team_rcg(t)
                self.events.append({"cycle": t, "event": f"goal_{side}"})
                self._close_kick("goal" if self.last_kick and (1.0 if self.last_kick.side == "l" else -1.0) == scorer
                                 else "own_goal")
                self.dribbler = None
                self.shot_active = False
                self.clear_active = False
                return
            attack_sign = 1.0 if bx > 0 else -1.0  # the side attacking that goal line
            if last_sign == attack_sign:
                mode = f"goal_kick_{'r' if attack_sign > 0 else 'l'}"
                self.ball_x, self.ball_y = math.copysign(FIELD_HALF_LENGTH - 5.5, bx), math.copysign(9.16, by)
            else:
                mode = f"corner_kick_{'l' if attack_sign > 0 else 'r'}"
                self.ball_x, self.ball_y = math.copysign(FIELD_HALF_LENGTH - 1.0, bx), math.copysign(FIELD_HALF_WIDTH - 1.0, by)
        else:
            frac = (math.copysign(FIELD_HALF_WIDTH, by) - py) / (by - py) if by != py else 1.0
            x_cross = clip(px + frac * (bx - px), -FIELD_HALF_LENGTH, FIELD_HALF_LENGTH)
            mode = f"kick_in_{'r' if last_sign > 0 else 'l'}"
            self.ball_x, self.ball_y = x_cross, math.copysign(FIELD_HALF_WIDTH, by)
        self.ball_vx = self.ball_vy = 0.0
        self._referee(t, 0, mode)
        self._set_mode(mode, t)
        self.events.append({"cycle": t, "event": mode})
        self._close_kick("out" if not mode.endswith("_" + (self.last_kick.side if self.last_kick else "x")) else "out_own")

    def _close_kick(self, outcome: str) -> None:
        if self.last_kick is not None and self.last_kick.outcome is None:
            self.last_kick.outcome = outcome
        self.last_kick = None
