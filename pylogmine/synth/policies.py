"""Planted team policies: the behaviour the generator knows and the learning and mining stages must recover.

Each policy decides what a player does with the ball at his feet (kick power and direction, and the intent behind
it: pass, dribble, shot or clear) from the state of the show on which he decides, in his own frame (the right team
sees the field rotated by 180 degrees, as the belief views do). The functions are written down in `describe()` so
truth.json can state them as text with their parameters; tests compare what the pipeline learns and mines with that.

Off-ball movement (formation, pressing, chasing) is shared by all teams and lives in the engine: only what a policy
plants is meant to be recovered.
"""

from __future__ import annotations

import math
import random
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any, Callable, Protocol

from .geometry import (
    FIELD_HALF_LENGTH,
    FIELD_HALF_WIDTH,
    clip,
    direction,
    solve_kick,
    speed_for_arrival,
    travel_distance,
    unit,
    wrap180,
)
from .player import Player

#: Intents a kick can have, and the fast-forward labels (the kick_outcome view's) that realise each one.
INTENT_LABELS: dict[str, tuple[str, ...]] = {
    "pass": ("pass",),
    "dribble": ("dribble",),
    "shot": ("shot", "goal"),
    "clear": ("out",),
}

GOAL_POST_Y = 7.01


@dataclass
class KickDecision:
    """One kick as the policy chose it: the command's parameters, the intent, and the facts it was computed from."""

    intent: str
    kind: str
    power: float
    direction: float  # relative to the body, degrees, as the rcl writes it
    target: tuple[float, float]  # global coordinates
    receiver: int | None = None
    features: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class KickGeometry:
    """What the server's kick model gives this player for this ball: effective power factor and its inputs."""

    eff: float
    kick_power_rate: float
    accel_max: float

    def accel(self, power: float) -> float:
        return min(power * self.kick_power_rate * self.eff, self.accel_max)

    def power_for(self, accel: float) -> float:
        return accel / (self.kick_power_rate * self.eff)


class MatchView(Protocol):
    """What a policy reads of the match (the engine's Match is one): the ball, the players, the server's kick
    model and the match's random stream. Policies see this, not the engine, so neither imports the other."""

    rng: random.Random
    ball_x: float
    ball_y: float
    ball_vx: float
    ball_vy: float
    ball_decay: float
    ball_speed_max: float

    def team_players(self, sign: float) -> list[Player]: ...

    def goalie_of(self, sign: float) -> Player | None: ...

    def ball_speed(self) -> float: ...

    def kick_geometry(self, p: Player) -> KickGeometry: ...

    def lane_open(self, x0: float, y0: float, x1: float, y1: float, opp_sign: float, width: float) -> bool: ...


def goal_features(match: MatchView, p: Player) -> dict[str, float]:
    """Distance and body-relative angle to the opponent goal middle, in the player's own frame.

    These are the quantities of the belief predicates `opp_goal_mid_dist` and `opp_goal_mid_angle` (thesis Table 4.1):
    the planted power function of the power team is written in them.
    """
    ox, oy = p.sign * p.x, p.sign * p.y
    body_own = wrap180(p.body + (0.0 if p.sign > 0 else 180.0))
    d = math.hypot(FIELD_HALF_LENGTH - ox, -oy)
    rel = wrap180(direction(FIELD_HALF_LENGTH - ox, -oy) - body_own)
    return {"d_goal": d, "angle_goal_body": rel, "x_own": ox, "y_own": oy}


class TeamPolicy(ABC):
    """Base class: shared helpers for aiming kicks; subclasses plant the decision rule."""

    style = "base"
    #: cycles an opponent of this team gives away in a race for a loose ball (how passive its defence is)
    reaction = 8
    #: with the ball at the feet, turn the neck towards the nearest teammate (else look straight ahead)
    look_at_mate = False
    #: off-ball: the formation follows the ball in zones of this size (m), and a player starts running to his
    #: spot only when it is more than drift_start m away
    zone = 15.0
    drift_start = 7.0
    #: the neck follows the ball only once it is this many degrees off the current neck direction
    neck_slack = 55.0

    def __init__(self, params: dict[str, float] | None = None) -> None:
        self.params = dict(self.default_params())
        if params:
            self.params.update(params)

    # -- to override ---------------------------------------------------------------------------------------
    @classmethod
    def default_params(cls) -> dict[str, float]:
        return {}

    @abstractmethod
    def on_ball(self, match: MatchView, p: Player, restart: bool) -> KickDecision:
        """What the player on the ball does: every team has its own planted policy."""

    @abstractmethod
    def describe(self) -> dict[str, Any]:
        """The policy as truth.json states it (formulas as text, parameters)."""

    def macros(self) -> list[dict[str, Any]]:
        """Planted command macros (symbol sequences) of this team; empty for teams without one."""
        return []

    # -- shared aiming ---------------------------------------------------------------------------------------
    def aim(self, match: MatchView, p: Player, target: tuple[float, float], power: float,
            geo: KickGeometry) -> float | None:
        """Kick direction (relative to body) that sends the ball at `target` with the given power, or None."""
        tx, ty = target[0] - match.ball_x, target[1] - match.ball_y
        n = math.hypot(tx, ty) or 1.0
        sol = solve_kick(match.ball_vx, match.ball_vy, tx / n, ty / n, geo.accel(power))
        if sol is None:
            return None
        return wrap180(sol[0] - p.body)

    def pass_by_speed(self, match: MatchView, p: Player, target: tuple[float, float], arrival: float,
                      geo: KickGeometry) -> tuple[float, float]:
        """Power and direction for a pass that reaches `target` at speed `arrival` (physics-based passing)."""
        tx, ty = target[0] - match.ball_x, target[1] - match.ball_y
        dist = math.hypot(tx, ty) or 1.0
        v0 = min(speed_for_arrival(dist, arrival, match.ball_decay), match.ball_speed_max)
        ax, ay = v0 * tx / dist - match.ball_vx, v0 * ty / dist - match.ball_vy
        accel = math.hypot(ax, ay)
        power = geo.power_for(min(accel, geo.accel_max))
        if power > 100.0:
            power = 100.0
            d = self.aim(match, p, target, power, geo)
            if d is not None:
                return power, d
        return power, wrap180(direction(ax, ay) - p.body)

    def full_power_shot(self, match: MatchView, p: Player, geo: KickGeometry, feats: dict[str, float],
                        restart: bool, dir_sigma: float) -> KickDecision | None:
        """A power-100 shot at the far side of the goal when within shot_range (not from a restart)."""
        if restart or feats["d_goal"] > self.params["shot_range"]:
            return None
        target = self.shot_target(match, p)
        d = self.aim(match, p, target, 100.0, geo)
        if d is None:
            return None
        return KickDecision("shot", "shot", 100.0, wrap180(d + match.rng.gauss(0.0, dir_sigma)), target, None, feats)

    def shot_target(self, match: MatchView, p: Player) -> tuple[float, float]:
        """A point inside the opponent goal, on the side away from its goalie (global coordinates)."""
        gx = FIELD_HALF_LENGTH * p.sign
        keeper = match.goalie_of(-p.sign)
        ky = keeper.y if keeper is not None else 0.0
        aim_y = -5.0 if ky > 0 else 5.0
        return gx, aim_y


def open_receiver(match: MatchView, p: Player, max_dist: float, lane: float,
                  score: Callable[[Player], float]) -> Player:
    """The outfield teammate 6 m to max_dist away with an open lane that scores highest, else the nearest one.

    The wing and direct teams differ only in the reach, the lane width and what makes a receiver best.
    """
    best, best_score = None, -1e9
    for mate in match.team_players(p.sign):
        if mate is p or mate.goalie:
            continue
        dist = math.hypot(mate.x - p.x, mate.y - p.y)
        if dist < 6.0 or dist > max_dist or not match.lane_open(p.x, p.y, mate.x, mate.y, -p.sign, lane):
            continue
        if score(mate) > best_score:
            best, best_score = mate, score(mate)
    return best if best is not None else nearest_teammate(match, p)


def nearest_teammate(match: MatchView, p: Player, exclude_goalie: bool = True, ahead: float | None = None) -> Player:
    """The nearest teammate; with `ahead`, the nearest one at least that far up the field (own frame), if any."""
    best, best_d = None, 1e9
    for q in match.team_players(p.sign):
        if q is p or (exclude_goalie and q.goalie):
            continue
        if ahead is not None and q.sign * q.x < p.sign * p.x + ahead:
            continue
        d = math.hypot(q.x - p.x, q.y - p.y)
        if d < best_d:
            best, best_d = q, d
    if best is None:
        return nearest_teammate(match, p, exclude_goalie)
    return best


def nearest_seen_teammate(match: MatchView, p: Player) -> tuple[Player, bool]:
    """The nearest teammate the player can see and tell apart (in the view cone around body + neck; what is only
    felt within visible_distance has no team), as the belief `nearest_teammate_dist` perceives it; the nearest of
    all when none is seen."""
    face = p.body + p.neck
    half = p.view_width / 2.0
    best, best_d = None, 1e9
    for q in match.team_players(p.sign):
        if q is p:
            continue
        d = math.hypot(q.x - p.x, q.y - p.y)
        if d < best_d and abs(wrap180(direction(q.x - p.x, q.y - p.y) - face)) <= half:
            best, best_d = q, d
    if best is None:
        return nearest_teammate(match, p, exclude_goalie=False), False
    return best, True


def nearest_opponent_distance(match: MatchView, p: Player) -> float:
    return min(math.hypot(q.x - p.x, q.y - p.y) for q in match.team_players(-p.sign))


class PowerPolicy(TeamPolicy):
    """Team A: kick power is a planted function of beliefs: the distance and body-relative angle to the opponent
    goal and the distance of the nearest teammate it can see.

    power = clip(a0 + a1 * d_goal + a4 * max(0, near_goal - d_goal) + a2 * cos(angle_goal_body) + a3 * mate_dist
                 + N(0, sigma^2), p_min, p_max)
    for every kick (harder near the goal). The direction follows that teammate's bearing (a pass), the
    goal (a shot), or the nearest touch line (a clearance, in the own third under pressure), each aimed so that the
    moving ball ends up travelling at its target (the kick adds to the ball's velocity).
    """

    style = "power"
    reaction = 8
    look_at_mate = True

    @classmethod
    def default_params(cls) -> dict[str, float]:
        return {"a0": 15.0, "a1": 0.25, "a4": 3.0, "near_goal": 30.0, "a2": 15.0, "a3": 3.0, "sigma": 2.0, "p_min": 5.0, "p_max": 100.0,
                "dir_sigma": 2.0, "shot_range": 25.0, "clear_x": -25.0, "clear_pressure": 8.0}

    def power(self, match: MatchView, feats: dict[str, float]) -> float:
        q = self.params
        raw = (q["a0"] + q["a1"] * feats["d_goal"] + q["a4"] * max(0.0, q["near_goal"] - feats["d_goal"])
               + q["a2"] * math.cos(math.radians(feats["angle_goal_body"])) + q["a3"] * feats["mate_dist"])
        return clip(raw + match.rng.gauss(0.0, q["sigma"]), q["p_min"], q["p_max"])

    def on_ball(self, match: MatchView, p: Player, restart: bool) -> KickDecision:
        q = self.params
        geo = match.kick_geometry(p)
        feats = goal_features(match, p)
        mate, seen = nearest_seen_teammate(match, p)
        feats["mate_dist"] = math.hypot(mate.x - p.x, mate.y - p.y)
        feats["mate_seen"] = 1.0 if seen else 0.0
        power = self.power(match, feats)
        noise = match.rng.gauss(0.0, q["dir_sigma"])
        speed_out = geo.accel(power)
        # within shot_range, a shot at the far side of the goal when this power carries the ball over the line
        if not restart and feats["d_goal"] <= q["shot_range"]:
            target = self.shot_target(match, p)
            d = self.aim(match, p, target, power, geo)
            tx, ty = target[0] - match.ball_x, target[1] - match.ball_y
            dist = math.hypot(tx, ty) or 1.0
            sol = solve_kick(match.ball_vx, match.ball_vy, tx / dist, ty / dist, speed_out)
            if (d is not None and sol is not None
                    and travel_distance(min(sol[1], match.ball_speed_max), match.ball_decay) > dist * 1.05 + 1.0):
                return KickDecision("shot", "shot", power, wrap180(d + noise), target, None, feats)
        # a clearance into touch when pressed deep in the own half
        if (not restart and feats["x_own"] < q["clear_x"]
                and nearest_opponent_distance(match, p) < q["clear_pressure"]):
            side_y = math.copysign(FIELD_HALF_WIDTH + 3.0, p.y if p.y != 0 else 1.0)
            target = (p.x + p.sign * 12.0, side_y)
            dist = abs(side_y - match.ball_y)
            d = self.aim(match, p, target, power, geo)
            if d is not None and travel_distance(speed_out, match.ball_decay) > dist * 1.3 + 3.0:
                return KickDecision("clear", "clear", power, wrap180(d + noise), target, None, feats)
        target = (mate.x, mate.y)
        d = self.aim(match, p, target, power, geo)
        if d is None:  # too weak to cancel the ball's motion: kick straight at the mate's bearing
            d = wrap180(direction(mate.x - p.x, mate.y - p.y) - p.body)
        return KickDecision("pass", "restart" if restart else "pass", power, wrap180(d + noise), target, mate.unum, feats)

    def describe(self) -> dict[str, Any]:
        return {
            "style": self.style,
            "kick_power": "clip(a0 + a1 * d_goal + a4 * max(0, near_goal - d_goal) + a2 * cos(angle_goal_body) "
                          "+ a3 * mate_dist + N(0, sigma^2), p_min, p_max), for every kick",
            "kick_direction": "pass: bearing of the nearest teammate it sees (the nearest overall if none), "
                              "aimed so that the moving ball travels at him; "
                              "shot: a point 5 m inside the post away from the goalie, when d_goal <= shot_range "
                              "and the power carries the ball over the line; clear: towards the nearest touch line "
                              "(when the power carries the ball there), "
                              "when x_own < clear_x and an opponent is within clear_pressure; + N(0, dir_sigma^2)",
            "features": {"d_goal": "distance from the kicker to the opponent goal middle (52.5, 0) in its own frame",
                         "angle_goal_body": "direction of that point relative to the kicker's body, degrees",
                         "mate_dist": "distance to the nearest teammate in the kicker's view cone (body + neck +- "
                                      "view width / 2): the belief nearest_teammate_dist; "
                                      "mate_seen = 0 marks kicks where none was seen (the nearest of all is used)"},
            "parameters": dict(self.params),
        }


class DribblePolicy(TeamPolicy):
    """Team B: dribbles with a planted macro and passes otherwise.

    With free space ahead and the goal roughly in front, the player kicks the ball low just ahead
    (kick ~ power_low, direction ~ 0), turns (~ turn_moment) and dashes after it at full power (dash 100, steering by
    the dash direction within +-14 degrees); repeated until pressed, turned away, or near goal. Otherwise it passes to
    the most advanced teammate with an open lane, with the power that makes the ball arrive at `arrival` m/cycle, and
    shoots at full power within shot_range.
    """

    style = "dribble"
    reaction = 12
    zone = 25.0  # a team that keeps its shape and lets the dribbler work
    drift_start = 12.0
    neck_slack = 85.0

    @classmethod
    def default_params(cls) -> dict[str, float]:
        return {"power_low": 10.0, "power_sigma": 1.5, "dir_sigma": 4.0, "turn_moment": 20.0, "turn_sigma": 1.5,
                "dash_power": 100.0, "space_ahead": 2.0, "shot_range": 27.0,
                "arrival": 0.6, "dribble_max_x": 42.0, "max_ball_speed": 1.2, "max_goal_angle": 20.0,
                "keep_goal_angle": 75.0, "max_reps": 12, "shot_sigma": 4.0}

    def macros(self) -> list[dict[str, Any]]:
        q = self.params
        return [{
            "name": "dribble",
            "symbols": [f"kick#{int(round(q['power_low'] / 10) * 10)}#0", f"turn#{int(math.floor(q['turn_moment'] / 30 + 0.5) * 30)}",
                        f"dash#{int(q['dash_power'])}#0"],
            "description": "kick low -> turn -> dash (repeated; further dashes until the ball is kickable again)",
            # every value the generator can draw for each step's parameters, as the server receives them (the
            # clips of macro_kick, turn_moment and the dash): the demo states the macro as the classes that hold them
            "ranges": [
                {"action": "kick", "params": [[q["power_low"] - 4.4, q["power_low"] + 4.4], [-14.0, 14.0]]},
                {"action": "turn", "params": [[q["turn_moment"] - 4.0, q["turn_moment"] + 4.0]]},
                {"action": "dash", "params": [[q["dash_power"], q["dash_power"]], [-14.0, 14.0]]},
            ],
        }]

    def space_ahead(self, match: MatchView, p: Player, goal_ward: bool = False) -> bool:
        """No opponent within 3 m, nor in a cone space_ahead + 2 m deep ahead (towards the goal when goal_ward)."""
        if goal_ward:
            gx = FIELD_HALF_LENGTH * p.sign
            n = math.hypot(gx - p.x, -p.y) or 1.0
            hx, hy = (gx - p.x) / n, -p.y / n
        else:
            hx, hy = unit(p.body)
        for q in match.team_players(-p.sign):
            dx, dy = q.x - p.x, q.y - p.y
            along = dx * hx + dy * hy
            if 0.0 < along < self.params["space_ahead"] + 2.0 and abs(dx * hy - dy * hx) < along * 0.8 + 1.0:
                return False
            if math.hypot(dx, dy) < 2.5:
                return False
        return True

    def on_ball(self, match: MatchView, p: Player, restart: bool) -> KickDecision:
        q = self.params
        geo = match.kick_geometry(p)
        feats = goal_features(match, p)
        shot = self.full_power_shot(match, p, geo, feats, restart, q["shot_sigma"])
        if shot is not None:
            return shot
        if not restart and feats["x_own"] < q["dribble_max_x"] and self.space_ahead(match, p, goal_ward=True):
            speed = match.ball_speed()
            if speed > 0.15 and (p.dribble_reps == 0 or p.dribble_reps >= q["max_reps"]
                                 or self.macro_kick(match, p, geo, feats, dry=True) is None):
                # control the ball first: a kick that cancels its velocity (the player touches it next)
                stop = geo.power_for(speed)
                if stop <= 100.0:
                    d = wrap180(direction(-match.ball_vx, -match.ball_vy) - p.body)
                    return KickDecision("dribble", "trap", stop, d, (match.ball_x, match.ball_y), p.unum, feats)
            elif abs(feats["angle_goal_body"]) > q["max_goal_angle"] and p.dribble_reps == 0:
                # turn with the ball at the feet until the goal is in front (no kick)
                return KickDecision("hold", "turn", 0.0, feats["angle_goal_body"], (match.ball_x, match.ball_y),
                                    p.unum, feats)
            elif p.dribble_reps < q["max_reps"] and abs(feats["angle_goal_body"]) <= q["keep_goal_angle"]:
                dec = self.macro_kick(match, p, geo, feats)
                if dec is not None:
                    return dec
        mate = self.pass_target(match, p)
        power, d = self.pass_by_speed(match, p, (mate.x, mate.y), q["arrival"], geo)
        return KickDecision("pass", "restart" if restart else "pass", power, d, (mate.x, mate.y), mate.unum, feats)

    def macro_kick(self, match: MatchView, p: Player, geo: KickGeometry, feats: dict[str, float],
                   dry: bool = False) -> KickDecision | None:
        """The macro's low kick, towards where the body will point after the macro's turn (always within +-14
        degrees, so its symbol stays `kick#20#0`), or None when the ball would leave faster than max_ball_speed."""
        q = self.params
        if dry:  # would the mean kick be possible? (no random draws, so a check leaves the match unchanged)
            power, moment, noise = q["power_low"], q["turn_moment"], 0.0
        else:
            power = clip(q["power_low"] + match.rng.gauss(0.0, q["power_sigma"]), q["power_low"] - 4.4,
                         q["power_low"] + 4.4)
            moment = self.turn_moment(match)
            noise = match.rng.gauss(0.0, q["dir_sigma"])
        turn_effect = moment / (1.0 + p.ptype.inertia_moment * p.speed() * p.ptype.player_decay)
        d = clip(turn_effect + noise, -14.0, 14.0)
        ax, ay = unit(p.body + d)
        accel = geo.accel(power)
        vx, vy = match.ball_vx + accel * ax, match.ball_vy + accel * ay
        if math.hypot(vx, vy) > q["max_ball_speed"]:
            return None
        n = math.hypot(vx, vy) or 1.0
        hx, hy = vx / n, vy / n
        dec = KickDecision("dribble", "dribble", power, d, (p.x + hx * 6.0, p.y + hy * 6.0), p.unum, feats)
        dec.features = dict(feats, planned_turn=moment)
        return dec

    def pass_target(self, match: MatchView, p: Player) -> Player:
        """The most advanced teammate (own frame) whose passing lane no opponent is within 2.5 m of."""
        best, best_score = None, -1e9
        for mate in match.team_players(p.sign):
            if mate is p or mate.goalie:
                continue
            dist = math.hypot(mate.x - p.x, mate.y - p.y)
            if dist < 5.0 or dist > 32.0:
                continue
            if not match.lane_open(p.x, p.y, mate.x, mate.y, -p.sign, 2.5):
                continue
            score = mate.sign * mate.x - 0.3 * dist
            if score > best_score:
                best, best_score = mate, score
        return best if best is not None else nearest_teammate(match, p)

    def turn_moment(self, match: MatchView) -> float:
        q = self.params
        return clip(q["turn_moment"] + match.rng.gauss(0.0, q["turn_sigma"]), q["turn_moment"] - 4.0,
                    q["turn_moment"] + 4.0)

    def describe(self) -> dict[str, Any]:
        return {
            "style": self.style,
            "dribble_when": "x_own < dribble_max_x, no opponent within 2.5 m nor in the cone space_ahead + 2 m deep "
                            "towards the goal; a moving ball is first trapped (a kick cancelling its velocity, "
                            "intent dribble), the player turns with it until |angle_goal_body| <= max_goal_angle, "
                            "then repeats the macro up to max_reps times while |angle_goal_body| <= "
                            "keep_goal_angle (trapping again when the macro's kick is not possible)",
            "dribble_kick": "power = clip(power_low + N(0, power_sigma^2), power_low +- 4.4); "
                            "direction = clip(turn_moment / (1 + inertia_moment * speed * player_decay) "
                            "+ N(0, dir_sigma^2), -14, 14): towards where the body will point after the turn; no "
                            "dribble kick when the ball would leave faster than max_ball_speed",
            "dribble_turn": "moment = clip(turn_moment + N(0, turn_sigma^2), turn_moment +- 4), the cycle after "
                            "the kick",
            "dribble_dash": "dash dash_power, direction = bearing of the ball's interception point clipped to +-14",
            "pass": "to the most advanced teammate 5-32 m away with an open lane (no opponent within 2.5 m); power "
                    "so that the ball arrives at `arrival` m/cycle",
            "shot": "power 100 at a point 5 m inside the post away from the goalie when d_goal <= shot_range, "
                    "direction + N(0, shot_sigma^2)",
            "parameters": dict(self.params),
        }


class WingPolicy(TeamPolicy):
    """Team C: switches play to the wings; pass power grows with the receiver's distance (P1 = b0 + b1 * dist)."""

    style = "wing"
    reaction = 8

    @classmethod
    def default_params(cls) -> dict[str, float]:
        return {"b0": 18.0, "b1": 2.1, "sigma": 2.0, "shot_range": 25.0, "dir_sigma": 2.0}

    def on_ball(self, match: MatchView, p: Player, restart: bool) -> KickDecision:
        q = self.params
        geo = match.kick_geometry(p)
        feats = goal_features(match, p)
        shot = self.full_power_shot(match, p, geo, feats, restart, q["dir_sigma"])
        if shot is not None:
            return shot
        mate = open_receiver(match, p, 30.0, 2.5, lambda m: abs(m.y) + 0.5 * m.sign * m.x)
        dist = math.hypot(mate.x - match.ball_x, mate.y - match.ball_y)
        power = clip(q["b0"] + q["b1"] * dist + match.rng.gauss(0.0, q["sigma"]), 5.0, 100.0)
        d = self.aim(match, p, (mate.x, mate.y), power, geo)
        if d is None:
            d = wrap180(direction(mate.x - p.x, mate.y - p.y) - p.body)
        feats = dict(feats, receiver_dist=dist)
        return KickDecision("pass", "restart" if restart else "pass", power, wrap180(d + match.rng.gauss(0.0, q["dir_sigma"])),
                            (mate.x, mate.y), mate.unum, feats)

    def describe(self) -> dict[str, Any]:
        return {
            "style": self.style,
            "kick_power": "pass: clip(b0 + b1 * receiver_dist + N(0, sigma^2), 5, 100); shot: 100",
            "kick_direction": "the teammate 6-30 m away with an open lane maximising |y| + 0.5 * x_own (the wings)",
            "parameters": dict(self.params),
        }


class DirectPolicy(TeamPolicy):
    """Team D: plays the ball forward early: the most advanced teammate, arriving fast (arrival speed a0)."""

    style = "direct"
    reaction = 7

    @classmethod
    def default_params(cls) -> dict[str, float]:
        return {"arrival": 1.2, "shot_range": 24.0, "dir_sigma": 1.5}

    def on_ball(self, match: MatchView, p: Player, restart: bool) -> KickDecision:
        q = self.params
        geo = match.kick_geometry(p)
        feats = goal_features(match, p)
        shot = self.full_power_shot(match, p, geo, feats, restart, q["dir_sigma"])
        if shot is not None:
            return shot
        mate = open_receiver(match, p, 35.0, 3.0, lambda m: m.sign * m.x)
        power, d = self.pass_by_speed(match, p, (mate.x, mate.y), q["arrival"], geo)
        return KickDecision("pass", "restart" if restart else "pass", power, d, (mate.x, mate.y), mate.unum, feats)

    def describe(self) -> dict[str, Any]:
        return {
            "style": self.style,
            "kick_power": "pass: the power that makes the ball arrive at `arrival` m/cycle; shot: 100",
            "kick_direction": "the most advanced teammate 6-35 m away with an open lane (no opponent within 3 m)",
            "parameters": dict(self.params),
        }


class GoaliePolicy(TeamPolicy):
    """Every team's goalie: stops a fast ball when it can, then passes to the nearest defender; deflects otherwise."""

    style = "goalie"
    #: an opponent closer than this (m) makes the goalie clear the ball over his own goal line
    clear_pressure = 12.0

    def over_goal_line(self, match: MatchView, p: Player, geo: KickGeometry, feats: dict[str, float],
                       kind: str) -> KickDecision | None:
        """A full-power kick whose straight path crosses the own goal line 11 m from the middle, well wide of the
        post on the ball's side: out for a corner, never an own goal."""
        gx = -FIELD_HALF_LENGTH * p.sign
        yc = math.copysign(11.0, match.ball_y if abs(match.ball_y) > 1e-6 else 1.0)
        dx, dy = gx - match.ball_x, yc - match.ball_y
        n = math.hypot(dx, dy) or 1.0
        target = (gx + dx / n * 3.0, yc + dy / n * 3.0)
        d = self.aim(match, p, target, 100.0, geo)
        if d is None:
            return None
        return KickDecision("clear", kind, 100.0, d, target, None, feats)

    def on_ball(self, match: MatchView, p: Player, restart: bool) -> KickDecision:
        geo = match.kick_geometry(p)
        feats = goal_features(match, p)
        speed = match.ball_speed()
        if not restart and speed > 0.6:
            stop = geo.power_for(speed)
            if speed < 1.5 and stop <= 100.0:  # a trap: cancel the ball's velocity; the goalie touches it next
                d = wrap180(direction(-match.ball_vx, -match.ball_vy) - p.body)
                return KickDecision("dribble", "trap", stop, d, (match.ball_x, match.ball_y), p.unum, feats)
            # too fast to stop: push it wide of the post over the own goal line (a corner for the attackers)
            dec = self.over_goal_line(match, p, geo, feats, "deflect")
            if dec is not None:
                return dec
        if not restart and nearest_opponent_distance(match, p) < self.clear_pressure:
            # pressed with the ball at the feet: concede a corner rather than risk a pass
            dec = self.over_goal_line(match, p, geo, feats, "corner_clear")
            if dec is not None:
                return dec
        mate = None
        best = 1e9
        for q in match.team_players(p.sign):
            if q is p:
                continue
            ox = q.sign * q.x
            if ox < -35.0 and abs(q.y) < 20.0:  # inside the own penalty area: a goal kick must leave it
                continue
            d_ = math.hypot(q.x - p.x, q.y - p.y)
            if d_ < best and match.lane_open(p.x, p.y, q.x, q.y, -p.sign, 3.0):
                mate, best = q, d_
        if mate is None:
            mate = nearest_teammate(match, p)
        power, d = self.pass_by_speed(match, p, (mate.x, mate.y), 0.9, geo)
        return KickDecision("pass", "restart" if restart else "pass", power, d, (mate.x, mate.y), mate.unum, feats)

    def describe(self) -> dict[str, Any]:
        return {"style": self.style,
                "kick": "trap a ball of 0.6-1.5 m/cycle when power <= 100 stops it (intent dribble), else deflect "
                        "it over the own goal line 11 m wide of the middle (clear); with the ball at the feet and an "
                        "opponent within clear_pressure m, clear it the same way (a corner); otherwise pass to the "
                        "nearest teammate outside the penalty area, arriving at 0.9 m/cycle",
                "parameters": {"clear_pressure": self.clear_pressure}}


POLICIES: dict[str, type[TeamPolicy]] = {
    "power": PowerPolicy,
    "dribble": DribblePolicy,
    "wing": WingPolicy,
    "direct": DirectPolicy,
}
