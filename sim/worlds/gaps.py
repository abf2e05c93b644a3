"""``gaps``: pairs of obstacles either side of a lane, their gap 0.5 to 3 times the safe passing
width 2 (r_r + d_s) (6 m with the defaults).

The gap is centred on a lane, so the vehicle coming down it must pass through or go round.
The first pair of every world is narrower than the safe width (0.5-0.95x: VFH+ must refuse it);
the others are drawn over the whole range, so across worlds some are passable and some not.
"""

from __future__ import annotations

from dataclasses import dataclass

from controller_b1.geo import bearing_vector
from protocol.tomlconf import field
from sim.world import CircleObstacle, Obstacle, PolygonObstacle
from sim.worlds.base import SAFE_WIDTH_M, AreaKnobs, Rules, WorldBuilder, area_size, rectangle_area
from sim.worlds.base import lane_heading_deg as lane_bearing_deg
from sim.worlds.draw import Draw
from sim.worlds.shapes_geo import place, rectangle

DESCRIPTION = "pairs of obstacles with gaps of 0.5-3x the safe passing width across a lane"
RULES = Rules(edge="inside", overlap=False)
MIN_FACTOR = 0.5
"""The narrowest gap, in safe widths (the issue's 0.5x)."""
MAX_FACTOR = 3.0
"""The widest gap, in safe widths (the issue's 3x)."""
FIRST_MAX_FACTOR = 0.95
"""The first pair's widest gap, in safe widths: below 1 with room for the 1 cm rounding."""


@dataclass(frozen=True)
class Knobs(AreaKnobs):
    """The ``gaps`` family's knobs."""

    count: int | None = field(None, min=1, max=50)
    """Pairs to place; absent: drawn from 1-4."""
    gap_factor: float | None = field(None, min=0.05, max=10.0)
    """Every gap as this multiple of the safe passing width; absent: the first drawn from
    0.5-0.95, the others from 0.5-3."""
    max_size_m: float = field(10.0, min=1.0, max=100.0)
    """Largest obstacle of a pair, metres (the smallest is 3 m). Our choice: a lane or so."""


def side(
    builder: WorldBuilder, knobs: Knobs, x: float, y: float, offset: float, heading: float
) -> Obstacle:
    """One obstacle of a pair, its near side ``offset`` metres across the lane from (x, y)
    (negative: to port)."""
    draw = builder.draw
    size = draw.uniform(3.0, knobs.max_size_m)
    sign = 1.0 if offset > 0 else -1.0
    cx, cy = bearing_vector(heading + 90.0)
    if draw.chance(0.4):
        r = 0.5 * size
        d = offset + sign * r
        return CircleObstacle((x + d * cx, y + d * cy), r)
    along = draw.uniform(3.0, knobs.max_size_m)
    d = offset + sign * 0.5 * size
    return PolygonObstacle(place(rectangle(size, along), x + d * cx, y + d * cy, heading))


def pair(builder: WorldBuilder, knobs: Knobs, low: float, high: float) -> list[Obstacle]:
    """Two obstacles either side of a lane with a gap of ``low``-``high`` safe widths."""
    draw = builder.draw
    factor = draw.uniform(low, high) if knobs.gap_factor is None else knobs.gap_factor
    gap = factor * SAFE_WIDTH_M
    lane, (x, y) = builder.lane_point(0.2, 0.8)
    heading = lane_bearing_deg(lane)
    return [
        side(builder, knobs, x, y, -0.5 * gap, heading),
        side(builder, knobs, x, y, 0.5 * gap, heading),
    ]


def make(draw: Draw, knobs: Knobs) -> WorldBuilder:
    """A gaps world."""
    builder = WorldBuilder("gaps", rectangle_area(*area_size(draw, knobs)), draw, RULES)
    count = draw.integer(1, 4) if knobs.count is None else knobs.count
    builder.place(lambda: pair(builder, knobs, MIN_FACTOR, FIRST_MAX_FACTOR))
    for _ in range(count - 1):
        builder.place(lambda: pair(builder, knobs, MIN_FACTOR, MAX_FACTOR))
    return builder
