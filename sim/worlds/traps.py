"""``traps``: U- and C-shaped obstacles on a lane, open towards the vehicle coming down it.

Each trap sits on a lane of the plan with its mouth facing the lane's start, so the vehicle
flies straight into the pocket. The pocket is 0.8-2.5 times the safe passing width wide, so
most are wide enough for VFH+ to enter, and 0.6-2 times as deep as wide (up to 30 m, beyond the
sonar's 15 m): the deep ones are the dead ends a reactive planner alone walks into.
"""

from __future__ import annotations

from dataclasses import dataclass

from protocol.tomlconf import field
from sim.world import PolygonObstacle
from sim.worlds.base import SAFE_WIDTH_M, AreaKnobs, Rules, WorldBuilder, area_size, rectangle_area
from sim.worlds.base import lane_heading_deg as lane_bearing_deg
from sim.worlds.draw import Draw
from sim.worlds.shapes_geo import c_shape, place, u_shape

DESCRIPTION = "U- and C-shaped pockets on the lanes, open towards the oncoming vehicle"
RULES = Rules(edge="inside", overlap=False)


@dataclass(frozen=True)
class Knobs(AreaKnobs):
    """The ``traps`` family's knobs."""

    count: int | None = field(None, min=1, max=20)
    """Traps to place; absent: drawn from 1-3. Our choice: each one is a long detour."""
    c_fraction: float = field(0.4, min=0.0, max=1.0)
    """Share of C shapes (round pockets) among the traps; the rest are U shapes."""
    min_width_factor: float = field(0.8, min=0.1, max=10.0)
    """Narrowest pocket, as a multiple of the safe passing width. Our choice: some refused."""
    max_width_factor: float = field(2.5, min=0.1, max=10.0)
    """Widest pocket, as a multiple of the safe passing width (15 m)."""
    max_depth_ratio: float = field(2.0, min=0.2, max=10.0)
    """Deepest pocket, as a multiple of its width (the shallowest is 0.6)."""

    def __post_init__(self) -> None:
        if self.min_width_factor > self.max_width_factor:
            raise ValueError("min_width_factor must not exceed max_width_factor")
        if self.max_depth_ratio < 0.6:
            raise ValueError("max_depth_ratio must be at least 0.6")


def trap(builder: WorldBuilder, knobs: Knobs, scale: float) -> PolygonObstacle:
    """One trap on a random lane, its mouth towards the lane's start; ``scale`` shrinks it."""
    draw = builder.draw
    inner = scale * SAFE_WIDTH_M * draw.uniform(knobs.min_width_factor, knobs.max_width_factor)
    depth = inner * draw.uniform(0.6, knobs.max_depth_ratio)
    wall = draw.uniform(1.0, 2.0)
    lane, (x, y) = builder.lane_point(0.35, 0.75)
    depth = min(depth, 0.3 * lane.length_m)
    # Local +v points at the lane's start, where the vehicle comes from.
    mouth = lane_bearing_deg(lane) + 180.0
    if draw.chance(knobs.c_fraction):
        outline = c_shape(0.5 * inner, wall, draw.uniform(35.0, 70.0))
    else:
        outline = u_shape(inner, depth, wall)
    return PolygonObstacle(place(outline, x, y, mouth))


def make(draw: Draw, knobs: Knobs) -> WorldBuilder:
    """A traps world: at least one trap (smaller ones are tried if the drawn sizes do not fit)."""
    builder = WorldBuilder("traps", rectangle_area(*area_size(draw, knobs)), draw, RULES)
    count = draw.integer(1, 3) if knobs.count is None else knobs.count
    for index in range(count):
        scale = 1.0
        while not builder.place(lambda s=scale: trap(builder, knobs, s), tries=50):
            # Only the first trap matters enough to shrink until it fits.
            scale *= 0.7
            if index > 0 or scale < 0.05:
                break
    return builder
