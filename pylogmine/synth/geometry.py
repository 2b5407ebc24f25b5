"""Small plane-geometry helpers shared by the physics and the policies (degrees, as the server's logs use)."""

from __future__ import annotations

import math

FIELD_HALF_LENGTH = 52.5
FIELD_HALF_WIDTH = 34.0
PENALTY_AREA_X = 36.0  # 52.5 - 16.5
PENALTY_AREA_HALF_WIDTH = 20.16


def wrap180(angle: float) -> float:
    """An angle in degrees mapped to [-180, 180), the range the server uses for body directions."""
    return (angle + 180.0) % 360.0 - 180.0


def direction(dx: float, dy: float) -> float:
    """Direction of the vector (dx, dy) in degrees; positive angles turn from +x towards +y, as in the rcg."""
    return math.degrees(math.atan2(dy, dx))


def unit(angle_deg: float) -> tuple[float, float]:
    """The unit vector pointing at angle_deg."""
    r = math.radians(angle_deg)
    return math.cos(r), math.sin(r)


def clip(value: float, low: float, high: float) -> float:
    """value limited to [low, high]."""
    return low if value < low else high if value > high else value


def solve_kick(vin_x: float, vin_y: float, tx: float, ty: float, accel: float) -> tuple[float, float] | None:
    """Direction and resulting speed of a kick of magnitude `accel` that sends a moving ball along the unit vector (tx, ty).

    The server adds the kick's acceleration to the ball's current velocity, so a player who wants the ball to travel
    towards a target must aim the kick off the target line to cancel the ball's sideways motion (what real agents do).
    Returns (kick direction in degrees, global; speed along the target) or None when the kick is too weak to do it.
    """
    along = vin_x * tx + vin_y * ty
    perp2 = vin_x * vin_x + vin_y * vin_y - along * along
    disc = accel * accel - perp2
    if disc < 0.0:
        return None
    speed = along + math.sqrt(disc)
    if speed <= 1e-6:
        return None
    return direction(speed * tx - vin_x, speed * ty - vin_y), speed


def travel_distance(speed: float, decay: float) -> float:
    """Total distance a ball rolls from `speed` with no further touches (the geometric series of the decay)."""
    return speed / (1.0 - decay)


def speed_for_arrival(distance: float, arrival: float, decay: float) -> float:
    """Initial ball speed so that the ball still has speed `arrival` after rolling `distance` metres.

    After rolling d metres from v0 the speed is v0 - d * (1 - decay): each step loses (1 - decay) of the speed and moves
    the ball by that speed.
    """
    return arrival + distance * (1.0 - decay)
