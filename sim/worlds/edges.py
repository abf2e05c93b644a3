"""``edges``: obstacles straddling the area's edge, and corners of the area blocked.

Rocks do not respect survey lines: 2-6 obstacles sit across the edge (their centre on it), and
1-3 corners other than the start's lie inside an obstacle, so the lane ends there are
unreachable.
"""

from __future__ import annotations

from dataclasses import dataclass

from controller_b1.planar import Point
from protocol.tomlconf import field
from sim.world import CircleObstacle, Obstacle, PolygonObstacle
from sim.worlds.base import AreaKnobs, Rules, WorldBuilder, area_size, rectangle_area
from sim.worlds.draw import Draw
from sim.worlds.shapes_geo import ellipse_polygon, place, rectangle

DESCRIPTION = "obstacles straddling the area's edge, and blocked corners"
RULES = Rules(edge="across", overlap=False)


@dataclass(frozen=True)
class Knobs(AreaKnobs):
    """The ``edges`` family's knobs."""

    count: int | None = field(None, min=0, max=100)
    """Obstacles across the edge; absent: drawn from 2-6."""
    blocked_corners: int | None = field(None, min=0, max=3)
    """Corners blocked (never the start's); absent: drawn from 1-3."""
    max_size_m: float = field(16.0, min=2.0, max=100.0)
    """Largest obstacle across, metres (the smallest is 4 m). Our choice: two lanes."""


def on_edge(builder: WorldBuilder, knobs: Knobs) -> Obstacle:
    """An obstacle centred on a random point of the area's edge."""
    draw = builder.draw
    area = builder.area
    i = draw.integer(0, len(area) - 1)
    (ax, ay), (bx, by) = area[i], area[(i + 1) % len(area)]
    f = draw.uniform(0.1, 0.9)
    return shape_at(builder, knobs, (ax + f * (bx - ax), ay + f * (by - ay)))


def shape_at(builder: WorldBuilder, knobs: Knobs, centre: Point) -> Obstacle:
    """A circle, rectangle or rounded rock 4 m to ``max_size_m`` across centred at ``centre``."""
    draw = builder.draw
    size = draw.uniform(4.0, knobs.max_size_m)
    kind = draw.integer(0, 2)
    if kind == 0:
        return CircleObstacle(centre, 0.5 * size)
    if kind == 1:
        local = rectangle(size, draw.uniform(0.5, 1.0) * size)
    else:
        local = ellipse_polygon(0.5 * size, 0.4 * size, draw.integer(5, 8), draw.uniform(0, 6.3))
    return PolygonObstacle(place(local, centre[0], centre[1], draw.angle_deg()))


def make(draw: Draw, knobs: Knobs) -> WorldBuilder:
    """An edges world: the blocked corners first (they matter most), then the edge rocks."""
    builder = WorldBuilder("edges", rectangle_area(*area_size(draw, knobs)), draw, RULES)
    corners = [p for p in builder.area if p != builder.corner]
    blocked = draw.integer(1, 3) if knobs.blocked_corners is None else knobs.blocked_corners
    for _ in range(min(blocked, len(corners))):
        corner = corners.pop(draw.integer(0, len(corners) - 1))
        builder.place(lambda c=corner: shape_at(builder, knobs, c))
    count = draw.integer(2, 6) if knobs.count is None else knobs.count
    for _ in range(count):
        builder.place(lambda: on_edge(builder, knobs))
    return builder
