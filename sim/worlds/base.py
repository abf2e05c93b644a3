"""The world builder every family uses: the area and its size distribution, the coverage plan
and the start on it, obstacle placement by rejection, and the scenario table it all becomes.

A family draws obstacle outlines; :meth:`WorldBuilder.add` keeps one only if it obeys the
family's :class:`Rules` (inside the area or across its edge, overlapping others or not) and
leaves the start clear by the vehicle's disk plus the safety distance. Coordinates are rounded
to 1 cm before the checks, so the file holds exactly what was checked.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any, Literal

from controller_b1.config import VehicleConfig as B1VehicleConfig
from controller_b1.coverage import CoveragePlan, Lane, plan_coverage
from controller_b1.geo import bearing_deg, bearing_vector
from controller_b1.planar import Point, edges_of
from protocol.tomlconf import field
from sim.geometry import polygon_signed_distance, polygons_overlap
from sim.scenario import CoverageConfig
from sim.vehicle import VehicleConfig
from sim.world import CircleObstacle, Obstacle, PolygonObstacle
from sim.worlds.draw import Draw
from sim.worlds.shapes_geo import apart, boundary_crossed, lies_inside, point_distance_m

MIN_SIZE_M = (60.0, 40.0)
"""The smallest drawn area, longer by shorter side (the issue's 60 x 40 m)."""
MAX_SIZE_M = (300.0, 200.0)
"""The largest drawn area (the issue's "at least 300 x 200 m")."""
SIZE_EXPONENT = 3.0
"""Sizes go as t = u ** 3 for u uniform: median t = 1/8 (about 90 x 60 m), mean 1/4, and one
world in six longer than 200 m, so a campaign is mostly small and medium worlds."""
START_INSET_M = 2.0
"""The start lies on the first lane this far in from its start, as in the built-ins (4, 2)."""
ROUND_M = 0.01
"""Coordinates are written to 1 cm."""
PLACE_TRIES = 200
"""Draws per obstacle before a family gives up on it (the world then has fewer)."""

RADIUS_M = VehicleConfig().radius_m
"""r_r: the scenario's default vehicle radius (Table 1: diameter 2 m)."""
SAFETY_M = B1VehicleConfig().safety_distance_m
"""d_s: B1's default safety distance, which it sends B2 in HELLO."""
SAFE_WIDTH_M = 2.0 * (RADIUS_M + SAFETY_M)
"""The safe passing width 2 (r_r + d_s) (README, coverage scoring): VFH+ refuses narrower gaps."""
START_CLEAR_M = RADIUS_M + SAFETY_M
"""Every obstacle keeps this far from the start point: the vehicle's disk plus d_s."""
LANE_SPACING_M = CoverageConfig().lane_spacing_m
"""w_t of the default coverage settings (8 m)."""


@dataclass(frozen=True)
class Rules:
    """Where a family's obstacles may lie: ``edge`` "inside" (wholly in the area) or "across"
    (they may straddle its edge); ``overlap``: whether they may overlap each other."""

    edge: Literal["inside", "across"] = "inside"
    overlap: bool = False


@dataclass(frozen=True)
class AreaKnobs:
    """The knobs every family takes: the area's size (absent: drawn, see :data:`SIZE_EXPONENT`)."""

    width_m: float | None = field(None, min=20.0, max=2000.0)
    """Area width (x, east) in metres; absent: drawn from 60-300 m (or 40-200 m if turned)."""
    height_m: float | None = field(None, min=20.0, max=2000.0)
    """Area height (y, north) in metres; absent: drawn with the width."""


def area_size(draw: Draw, knobs: AreaKnobs) -> tuple[float, float]:
    """(width, height) in whole metres: t = u ** 3, the longer side 60 + 240 t, the shorter
    (40 + 160 t) times 0.8-1.0 (at least 40), turned either way round with equal odds."""
    t = draw.unit() ** SIZE_EXPONENT
    long_m = round(MIN_SIZE_M[0] + (MAX_SIZE_M[0] - MIN_SIZE_M[0]) * t)
    short_m = (MIN_SIZE_M[1] + (MAX_SIZE_M[1] - MIN_SIZE_M[1]) * t) * draw.uniform(0.8, 1.0)
    short_m = max(MIN_SIZE_M[1], round(short_m))
    width, height = (long_m, short_m) if draw.chance(0.5) else (short_m, long_m)
    return (
        float(width if knobs.width_m is None else knobs.width_m),
        float(height if knobs.height_m is None else knobs.height_m),
    )


def rectangle_area(width_m: float, height_m: float) -> tuple[Point, ...]:
    """The area polygon of a width x height rectangle from the origin."""
    return ((0.0, 0.0), (width_m, 0.0), (width_m, height_m), (0.0, height_m))


def rounded(value: float) -> float:
    """``value`` to :data:`ROUND_M`, as a float that prints short."""
    return round(round(value / ROUND_M) * ROUND_M, 6)


def rounded_obstacle(obstacle: Obstacle) -> Obstacle:
    """The obstacle with every coordinate rounded to :data:`ROUND_M`."""
    if isinstance(obstacle, CircleObstacle):
        cx, cy = obstacle.center
        return CircleObstacle((rounded(cx), rounded(cy)), rounded(obstacle.radius_m))
    return PolygonObstacle(tuple((rounded(x), rounded(y)) for x, y in obstacle.points))


def lane_heading_deg(lane: Lane) -> float:
    """The bearing a lane is flown on, degrees clockwise from north."""
    return bearing_deg(lane.start_x_m, lane.start_y_m, lane.end_x_m, lane.end_y_m)


def plan_for(area: Sequence[Point], start: Point, heading_deg: float | None = None) -> CoveragePlan:
    """The plan B1 flies for this area and start, with the default coverage settings (as
    ``controller_b1.loop.plan_waypoints`` calls the planner)."""
    coverage = CoverageConfig()
    return plan_coverage(
        area,
        swath_m=coverage.swath_m,
        overlap=coverage.overlap,
        start=start,
        lane_heading_deg=heading_deg,
    )


class WorldBuilder:
    """One world being built: the area, the start on the first lane of the plan from
    ``corner``, the plan B1 will fly from that start, and the obstacles placed so far."""

    def __init__(
        self,
        family: str,
        area: Sequence[Point],
        draw: Draw,
        rules: Rules,
        corner: Point | None = None,
    ) -> None:
        self.family = family
        self.area = tuple((float(x), float(y)) for x, y in area)
        self.draw = draw
        self.rules = rules
        if corner is None:
            xs = [p[0] for p in self.area]
            ys = [p[1] for p in self.area]
            corner = (draw.pick((min(xs), max(xs))), draw.pick((min(ys), max(ys))))
        self.corner = corner
        # The plan from the corner is the plan B1 flies from the start: the start lies on its
        # first lane, nearer that lane's start than any other lane end (validate checks it).
        self.plan = plan_for(self.area, corner)
        first = self.plan.lanes[0]
        self.start_heading_deg = round(lane_heading_deg(first), 6) % 360.0
        inset = min(START_INSET_M, 0.25 * first.length_m)
        fx = (first.end_x_m - first.start_x_m) / first.length_m
        fy = (first.end_y_m - first.start_y_m) / first.length_m
        self.start = (
            rounded(first.start_x_m + inset * fx),
            rounded(first.start_y_m + inset * fy),
        )
        self.obstacles: list[Obstacle] = []

    @property
    def lane_heading_deg(self) -> float:
        """The lane direction in [0, 180) degrees."""
        return self.plan.lane_heading_deg

    def fits(self, obstacle: Obstacle) -> bool:
        """Would the (rounded) obstacle obey the rules next to those placed so far?"""
        if point_distance_m(obstacle, *self.start) < START_CLEAR_M:
            return False
        if self.rules.edge == "inside":
            if not lies_inside(obstacle, self.area):
                return False
        elif not _reaches_in(obstacle, self.area):
            return False
        if not self.rules.overlap:
            return all(apart(obstacle, other) for other in self.obstacles)
        return True

    def add(self, obstacles: Obstacle | Iterable[Obstacle]) -> bool:
        """Place the obstacle (or a group, all or none) if every one fits; True if placed."""
        single = isinstance(obstacles, (CircleObstacle, PolygonObstacle))
        group = [rounded_obstacle(o) for o in ([obstacles] if single else obstacles)]
        placed: list[Obstacle] = []
        for obstacle in group:
            if not self.fits(obstacle) or (
                not self.rules.overlap and not all(apart(obstacle, o) for o in placed)
            ):
                return False
            placed.append(obstacle)
        self.obstacles.extend(placed)
        return True

    def place(
        self, make: Callable[[], Obstacle | Iterable[Obstacle]], tries: int = PLACE_TRIES
    ) -> bool:
        """Draw with ``make`` until a draw fits (see :meth:`add`), at most ``tries`` times."""
        return any(self.add(make()) for _ in range(tries))

    def lane_point(self, low: float, high: float) -> tuple[Lane, Point]:
        """A lane of the plan drawn at random and a point on it between the fractions ``low``
        and ``high`` of its length."""
        lane = self.draw.pick(self.plan.lanes)
        f = self.draw.uniform(low, high)
        return lane, (
            lane.start_x_m + f * (lane.end_x_m - lane.start_x_m),
            lane.start_y_m + f * (lane.end_y_m - lane.start_y_m),
        )

    def across_extent_m(self) -> float:
        """The area's extent across the lanes, metres."""
        cx, cy = bearing_vector(self.lane_heading_deg + 90.0)
        t = [x * cx + y * cy for x, y in self.area]
        return max(t) - min(t)

    def random_point(self, margin_m: float = 0.0) -> Point:
        """A point uniform over the area's bounding box shrunk by ``margin_m``."""
        xs = [p[0] for p in self.area]
        ys = [p[1] for p in self.area]
        return (
            self.draw.uniform(min(xs) + margin_m, max(xs) - margin_m),
            self.draw.uniform(min(ys) + margin_m, max(ys) - margin_m),
        )

    def table(self, name: str, seed: int) -> dict[str, Any]:
        """The scenario as a TOML-shaped table, for ``sim.scenario.scenario_from_table``."""
        return {
            "name": name,
            "seed": seed,
            "area": {"points": [list(p) for p in self.area]},
            "start": {
                "x_m": self.start[0],
                "y_m": self.start[1],
                "heading_deg": self.start_heading_deg,
            },
            "coverage": {"lane_heading_deg": self.lane_heading_deg},
            "obstacles": [obstacle_table(o) for o in self.obstacles],
        }


def obstacle_table(obstacle: Obstacle) -> dict[str, Any]:
    """One ``[[obstacles]]`` table."""
    if isinstance(obstacle, CircleObstacle):
        return {"type": "circle", "center": list(obstacle.center), "radius_m": obstacle.radius_m}
    return {"type": "polygon", "points": [list(p) for p in obstacle.points]}


def knob_names(knobs: type[AreaKnobs]) -> list[str]:
    """The knobs of a family's ``Knobs`` class, in order."""
    return [f.name for f in dataclasses.fields(knobs)]


def _reaches_in(obstacle: Obstacle, area: Sequence[Point]) -> bool:
    """The loader's rule for an obstacle that may cross the edge: some of it is inside."""
    return not boundary_crossed(obstacle, area) or _overlaps_area(obstacle, area)


def _overlaps_area(obstacle: Obstacle, area: Sequence[Point]) -> bool:
    if isinstance(obstacle, CircleObstacle):
        d = polygon_signed_distance(*obstacle.center, area, edges_of(area))
        return d < obstacle.radius_m
    return polygons_overlap(obstacle.points, area)


def angle_between_deg(a_deg: float, b_deg: float) -> float:
    """The unsigned angle between two directions, in [0, 180]."""
    d = abs(a_deg - b_deg) % 360.0
    return min(d, 360.0 - d)
