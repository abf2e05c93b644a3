"""``corners``: rectangles and sharp triangles whose convex corners point across the lanes.

Triangles are isosceles with their apex (30-90 deg, one per world within 5 deg of the smallest)
pointing across the lanes, exactly or turned by up to 30 deg; rectangles lie along the lanes or
turned 20-70 deg off them, so that a corner, not a face, meets the vehicle.
"""

from __future__ import annotations

from dataclasses import dataclass

from protocol.tomlconf import field
from sim.world import PolygonObstacle
from sim.worlds.base import AreaKnobs, Rules, WorldBuilder, area_size, rectangle_area
from sim.worlds.draw import Draw
from sim.worlds.shapes_geo import isosceles, place, rectangle

DESCRIPTION = "rectangles and sharp triangles (apex down to 30 deg) pointing across the lanes"
RULES = Rules(edge="inside", overlap=False)


@dataclass(frozen=True)
class Knobs(AreaKnobs):
    """The ``corners`` family's knobs."""

    count: int | None = field(None, min=1, max=200)
    """Obstacles to place; absent: drawn from 4-12. Our choice: a few per lane pass."""
    min_angle_deg: float = field(30.0, min=10.0, max=90.0)
    """The sharpest triangle apex, degrees (the issue: "down to about 30 deg")."""
    triangle_fraction: float = field(0.6, min=0.0, max=1.0)
    """Share of triangles; the first obstacle is always one."""
    rotated_fraction: float = field(0.5, min=0.0, max=1.0)
    """Share of obstacles turned off the lane axes (the issue: "axis-aligned and rotated")."""
    max_size_m: float = field(12.0, min=2.0, max=100.0)
    """Largest obstacle length, metres. Our choice: as ``clutter``'s largest rock."""


def triangle(builder: WorldBuilder, knobs: Knobs, sharpest: bool) -> PolygonObstacle:
    """A triangle pointing across the lanes, its apex from ``min_angle_deg`` to 90 deg (to
    ``min_angle_deg`` + 5 for the ``sharpest``)."""
    draw = builder.draw
    top = knobs.min_angle_deg + 5.0 if sharpest else 90.0
    apex = draw.uniform(knobs.min_angle_deg, max(knobs.min_angle_deg, top))
    height = draw.uniform(4.0, knobs.max_size_m)
    turn = draw.uniform(-30.0, 30.0) if draw.chance(knobs.rotated_fraction) else 0.0
    heading = builder.lane_heading_deg + draw.pick((90.0, 270.0)) + turn
    x, y = builder.random_point(height)
    return PolygonObstacle(place(isosceles(apex, height), x, y, heading))


def box(builder: WorldBuilder, knobs: Knobs) -> PolygonObstacle:
    """A rectangle along the lanes, or turned 20-70 deg off them."""
    draw = builder.draw
    along = draw.uniform(4.0, knobs.max_size_m)
    across = draw.uniform(2.0, max(2.0, 0.7 * along))
    turn = draw.uniform(20.0, 70.0) if draw.chance(knobs.rotated_fraction) else 0.0
    x, y = builder.random_point(along)
    return PolygonObstacle(place(rectangle(across, along), x, y, builder.lane_heading_deg + turn))


def make(draw: Draw, knobs: Knobs) -> WorldBuilder:
    """A corners world."""
    builder = WorldBuilder("corners", rectangle_area(*area_size(draw, knobs)), draw, RULES)
    count = draw.integer(4, 12) if knobs.count is None else knobs.count
    builder.place(lambda: triangle(builder, knobs, sharpest=True))
    for _ in range(count - 1):
        if draw.chance(knobs.triangle_fraction):
            builder.place(lambda: triangle(builder, knobs, sharpest=False))
        else:
            builder.place(lambda: box(builder, knobs))
    return builder
