"""``walls``: long thin obstacles (20-60 m by 1-3 m) across several lanes, with and without a gap.

A wall runs across the lanes (turned up to 20 deg off square), no longer than 80 % of the area's
extent across them. A wall with a gap is two collinear pieces; the gap is from 0.5 to 2.5 times
the safe passing width, so some let the vehicle through and some do not.
"""

from __future__ import annotations

from dataclasses import dataclass

from protocol.tomlconf import field
from sim.world import PolygonObstacle
from sim.worlds.base import SAFE_WIDTH_M, AreaKnobs, Rules, WorldBuilder, area_size, rectangle_area
from sim.worlds.draw import Draw
from sim.worlds.shapes_geo import place, rectangle

DESCRIPTION = "long thin walls (20-60 m by 1-3 m) across the lanes, with and without a gap"
RULES = Rules(edge="inside", overlap=False)


@dataclass(frozen=True)
class Knobs(AreaKnobs):
    """The ``walls`` family's knobs."""

    count: int | None = field(None, min=1, max=50)
    """Walls to place; absent: drawn from 1-3. Our choice: more would wall the area off."""
    min_length_m: float = field(20.0, min=2.0, max=1000.0)
    """Shortest wall, metres (the issue: 20 m, two and a half lanes)."""
    max_length_m: float = field(60.0, min=2.0, max=1000.0)
    """Longest wall, metres (the issue: 60 m)."""
    min_thickness_m: float = field(1.0, min=0.1, max=20.0)
    """Thinnest wall, metres (the issue: 1 m)."""
    max_thickness_m: float = field(3.0, min=0.1, max=20.0)
    """Thickest wall, metres (the issue: 3 m)."""
    gap_prob: float = field(0.5, min=0.0, max=1.0)
    """Chance that a wall has a gap (the issue: "with and without a gap")."""
    gap_factor: float | None = field(None, min=0.05, max=10.0)
    """The gap as a multiple of the safe passing width; absent: drawn from 0.5-2.5."""

    def __post_init__(self) -> None:
        if self.min_length_m > self.max_length_m:
            raise ValueError("min_length_m must not exceed max_length_m")
        if self.min_thickness_m > self.max_thickness_m:
            raise ValueError("min_thickness_m must not exceed max_thickness_m")


def wall(builder: WorldBuilder, knobs: Knobs) -> list[PolygonObstacle]:
    """One wall across the lanes at a random place: one piece, or two with a gap."""
    draw = builder.draw
    longest = max(knobs.min_length_m, min(knobs.max_length_m, 0.8 * builder.across_extent_m()))
    length = draw.uniform(knobs.min_length_m, longest)
    thick = draw.uniform(knobs.min_thickness_m, knobs.max_thickness_m)
    heading = builder.lane_heading_deg + 90.0 + draw.uniform(-20.0, 20.0)
    x, y = builder.random_point(0.5 * length)
    if not draw.chance(knobs.gap_prob):
        return [PolygonObstacle(place(rectangle(thick, length), x, y, heading))]
    factor = draw.uniform(0.5, 2.5) if knobs.gap_factor is None else knobs.gap_factor
    gap = min(factor * SAFE_WIDTH_M, 0.5 * length)
    # The gap's centre along the wall, from the middle half; v runs along the wall here.
    centre = draw.uniform(-0.25, 0.25) * length
    lo, hi = -0.5 * length, 0.5 * length
    pieces = []
    for a, b in ((lo, centre - 0.5 * gap), (centre + 0.5 * gap, hi)):
        # A stub shorter than twice the thickness is no wall piece: leave it out.
        if b - a >= 2.0 * thick:
            local = rectangle(thick, b - a)
            shifted = tuple((u, v + 0.5 * (a + b)) for u, v in local)
            pieces.append(PolygonObstacle(place(shifted, x, y, heading)))
    return pieces


def make(draw: Draw, knobs: Knobs) -> WorldBuilder:
    """A walls world."""
    builder = WorldBuilder("walls", rectangle_area(*area_size(draw, knobs)), draw, RULES)
    count = draw.integer(1, 3) if knobs.count is None else knobs.count
    for _ in range(count):
        builder.place(lambda: wall(builder, knobs))
    return builder
