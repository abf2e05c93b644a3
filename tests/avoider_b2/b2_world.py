"""Test helpers: an exact single-beam sonar over circles and segments, and protocol messages.

Kept apart from the code under test: the obstacles are geometry here and only reach B2 as
ranges, the way a real echo sounder's would.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from protocol import Decide, Hello, Ranges, float32_array, no_echo_m

MAX_RANGE_M = 15.0


@dataclass(frozen=True)
class Circle:
    x_m: float
    y_m: float
    radius_m: float


@dataclass(frozen=True)
class Segment:
    x1_m: float
    y1_m: float
    x2_m: float
    y2_m: float


Obstacle = Circle | Segment


def _hit_circle(x: float, y: float, sx: float, sy: float, c: Circle) -> float:
    fx, fy = x - c.x_m, y - c.y_m
    b = fx * sx + fy * sy
    disc = b * b - (fx * fx + fy * fy - c.radius_m * c.radius_m)
    if disc < 0.0:
        return math.inf
    root = math.sqrt(disc)
    for t in (-b - root, -b + root):
        if t >= 0.0:
            return t
    return math.inf


def _hit_segment(x: float, y: float, sx: float, sy: float, s: Segment) -> float:
    ex, ey = s.x2_m - s.x1_m, s.y2_m - s.y1_m
    denom = sx * ey - sy * ex
    if abs(denom) < 1e-12:
        return math.inf
    wx, wy = s.x1_m - x, s.y1_m - y
    t = (wx * ey - wy * ex) / denom
    u = (wx * sy - wy * sx) / denom
    return t if t >= 0.0 and 0.0 <= u <= 1.0 else math.inf


def cast(
    x_m: float, y_m: float, bearing_deg: float, obstacles: Iterable[Obstacle], max_range_m: float
) -> float:
    """The range a beam from (x, y) along ``bearing_deg`` reads: the nearest hit within
    ``max_range_m``, else the protocol's no-echo value."""
    theta = math.radians(bearing_deg)
    sx, sy = math.sin(theta), math.cos(theta)
    nearest = math.inf
    for obstacle in obstacles:
        if isinstance(obstacle, Circle):
            nearest = min(nearest, _hit_circle(x_m, y_m, sx, sy, obstacle))
        else:
            nearest = min(nearest, _hit_segment(x_m, y_m, sx, sy, obstacle))
    return nearest if nearest <= max_range_m else no_echo_m(max_range_m)


def sweep(
    x_m: float,
    y_m: float,
    obstacles: Sequence[Obstacle],
    bearings_deg: Iterable[float] = range(360),
    heading_deg: float = 0.0,
    seq: int = 1,
    max_range_m: float = MAX_RANGE_M,
) -> Ranges:
    """A RANGES of one ping per bearing from (x, y)."""
    bearings = [float(b) % 360.0 for b in bearings_deg]
    ranges = [cast(x_m, y_m, b, obstacles, max_range_m) for b in bearings]
    return Ranges(
        seq, 0, x_m, y_m, heading_deg, max_range_m, float32_array(bearings), float32_array(ranges)
    )


def hello(
    radius_m: float = 1.0,
    safety_m: float = 5.0,
    sectors: int = 360,
    yaw_rate_dps: float = 30.0,
    seq: int = 0,
) -> Hello:
    """B1's HELLO with Table 1's vehicle by default (diameter 2 m, danger range 5 m)."""
    return Hello(seq, 0, "test-b1", radius_m, safety_m, MAX_RANGE_M, sectors, yaw_rate_dps)


def decide(
    x_m: float,
    y_m: float,
    target_x_m: float,
    target_y_m: float,
    heading_deg: float = 0.0,
    speed_mps: float = 0.0,
    seq: int = 7,
    histograms: bool = True,
) -> Decide:
    return Decide(
        seq, 0, x_m, y_m, heading_deg, target_x_m, target_y_m, speed_mps, histograms=histograms
    )


def side(heading_deg: float) -> str:
    """ "right" for (0, 180), "left" for (180, 360), "ahead" or "behind" otherwise."""
    if heading_deg in (0.0, 180.0):
        return "ahead" if heading_deg == 0.0 else "behind"
    return "right" if 0.0 < heading_deg < 180.0 else "left"
