"""``waypoints``: obstacles on lane ends and lane turns, so that waypoints fall inside them.

Each obstacle holds a waypoint of the plan B1 will fly (a lane end or start, or the middle of
the turn between two lanes) past the first lane, its centre up to a third of its size off it.
Lane ends lie on the area's edge, so these obstacles may
straddle it.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

from controller_b1.coverage import LANE_END, LANE_START
from controller_b1.planar import Point
from protocol.tomlconf import field
from sim.world import CircleObstacle, Obstacle, PolygonObstacle
from sim.worlds.base import AreaKnobs, Rules, WorldBuilder, area_size, rectangle_area
from sim.worlds.draw import Draw
from sim.worlds.shapes_geo import ellipse_polygon, place, rectangle

DESCRIPTION = "obstacles on lane ends and lane turns, waypoints inside them"
RULES = Rules(edge="across", overlap=False)


@dataclass(frozen=True)
class Knobs(AreaKnobs):
    """The ``waypoints`` family's knobs."""

    count: int | None = field(None, min=1, max=100)
    """Obstacles to place; absent: drawn from 2-6."""
    turn_fraction: float = field(0.3, min=0.0, max=1.0)
    """Share placed on the middle of a turn rather than on a lane end."""
    max_size_m: float = field(10.0, min=2.0, max=100.0)
    """Largest obstacle across, metres (the smallest is 3 m)."""


def targets(builder: WorldBuilder) -> tuple[list[Point], list[Point]]:
    """The lane ends and starts past the first lane, and the middles of the turns after it."""
    points = builder.plan.waypoints
    ends = [(w.x_m, w.y_m) for w in points[2:] if w.kind in (LANE_END, LANE_START)]
    turns = [
        (0.5 * (a.x_m + b.x_m), 0.5 * (a.y_m + b.y_m))
        for a, b in itertools.pairwise(points[1:])
        if a.kind == LANE_END and b.kind == LANE_START
    ]
    return ends, turns


def covering(builder: WorldBuilder, knobs: Knobs, point: Point) -> Obstacle:
    """An obstacle holding ``point``, its centre up to a third of its size away."""
    draw = builder.draw
    size = draw.uniform(3.0, knobs.max_size_m)
    off = draw.uniform(0.0, size / 3.0)
    heading = draw.angle_deg()
    ((x, y),) = place(((0.0, off),), point[0], point[1], heading)
    kind = draw.integer(0, 2)
    if kind == 0:
        return CircleObstacle((x, y), 0.5 * size)
    if kind == 1:
        local = rectangle(size, size * draw.uniform(0.6, 1.0))
    else:
        local = ellipse_polygon(0.5 * size, 0.45 * size, draw.integer(5, 8), draw.uniform(0, 6.3))
    return PolygonObstacle(place(local, x, y, draw.angle_deg()))


def make(draw: Draw, knobs: Knobs) -> WorldBuilder:
    """A waypoints world: at least one obstacle on a lane end, if the plan has one past the
    first lane."""
    builder = WorldBuilder("waypoints", rectangle_area(*area_size(draw, knobs)), draw, RULES)
    ends, turns = targets(builder)
    count = draw.integer(2, 6) if knobs.count is None else knobs.count
    for index in range(count):
        pool = turns if (index > 0 and turns and draw.chance(knobs.turn_fraction)) else ends
        if not pool:
            break
        builder.place(lambda pool=pool: covering(builder, knobs, draw.pick(pool)), tries=50)
    return builder
