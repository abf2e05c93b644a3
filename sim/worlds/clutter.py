"""``clutter``: 3-15 convex polygons and circles, 2-12 m across, anywhere in a rectangle.

Rocks on a seafloor: they may overlap each other (a cluster of two is a concave rock), never the
area's edge, and never the start.
"""

from __future__ import annotations

from dataclasses import dataclass

from protocol.tomlconf import field
from sim.world import CircleObstacle, Obstacle, PolygonObstacle
from sim.worlds.base import AreaKnobs, Rules, WorldBuilder, area_size, rectangle_area
from sim.worlds.draw import Draw
from sim.worlds.shapes_geo import ellipse_polygon, place

DESCRIPTION = "3-15 convex polygons and circles, 2-12 m across"
RULES = Rules(edge="inside", overlap=True)


@dataclass(frozen=True)
class Knobs(AreaKnobs):
    """The ``clutter`` family's knobs."""

    count: int | None = field(None, min=0, max=200)
    """Obstacles to place; absent: drawn from 3-15 (the issue's range)."""
    min_size_m: float = field(2.0, min=0.5, max=100.0)
    """Smallest obstacle across, metres (the issue: 2 m)."""
    max_size_m: float = field(12.0, min=0.5, max=100.0)
    """Largest obstacle across, metres (the issue: 12 m)."""
    circle_fraction: float = field(0.3, min=0.0, max=1.0)
    """Share of circles among the obstacles. Our choice: round boulders are the minority."""

    def __post_init__(self) -> None:
        if self.min_size_m > self.max_size_m:
            raise ValueError(
                f"min_size_m ({self.min_size_m}) must not exceed max_size_m ({self.max_size_m})"
            )


def rock(builder: WorldBuilder, min_size_m: float, max_size_m: float, circles: float) -> Obstacle:
    """One convex rock (a polygon on an ellipse, or a circle) at a random point of the area."""
    draw = builder.draw
    size = draw.uniform(min_size_m, max_size_m)
    x, y = builder.random_point(0.5 * size)
    if draw.chance(circles):
        return CircleObstacle((x, y), 0.5 * size)
    local = ellipse_polygon(
        0.5 * size, 0.5 * size * draw.uniform(0.5, 1.0), draw.integer(3, 8), draw.uniform(0, 6.3)
    )
    return PolygonObstacle(place(local, x, y, draw.angle_deg()))


def make(draw: Draw, knobs: Knobs) -> WorldBuilder:
    """A clutter world."""
    builder = WorldBuilder("clutter", rectangle_area(*area_size(draw, knobs)), draw, RULES)
    count = draw.integer(3, 15) if knobs.count is None else knobs.count
    for _ in range(count):
        builder.place(
            lambda: rock(builder, knobs.min_size_m, knobs.max_size_m, knobs.circle_fraction)
        )
    return builder
