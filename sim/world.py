"""The simulated seafloor: a survey area and the obstacles in it.

The area is a simple polygon (a rectangle is the common case; concave works). Obstacles are
polygons and circles anywhere in it; they may touch or straddle the area's edge, since seafloor
rocks do not respect survey lines. The area's edge is not a wall: the vehicle may cross it, and
the sonar sees it only when asked (``boundary=True``).

Two queries serve the simulator, both plain-float loops over edges precomputed here:

- :meth:`World.ray_m`: the distance along a ray to the nearest obstacle (the sonar's geometry);
- :meth:`World.signed_distance_m`: the distance from a point to the nearest obstacle, negative
  inside one (the vehicle's clearance is this minus its radius).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from controller_b1.geo import bearing_vector
from controller_b1.planar import Edge, Point, edges_of, point_in_polygon
from sim.geometry import (
    bounding_circle,
    counter_clockwise,
    polygon_signed_distance,
    ray_circle,
    ray_segment,
)


@dataclass(frozen=True)
class PolygonObstacle:
    """A polygonal obstacle; ``points`` counter-clockwise in world metres."""

    points: tuple[Point, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "points", counter_clockwise(self.points))


@dataclass(frozen=True)
class CircleObstacle:
    """A round obstacle (a boulder, a pillar) of ``radius_m`` around ``center`` (world metres)."""

    center: Point
    radius_m: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", (float(self.center[0]), float(self.center[1])))
        object.__setattr__(self, "radius_m", float(self.radius_m))


Obstacle = PolygonObstacle | CircleObstacle


@dataclass(frozen=True)
class _PolygonCache:
    cx: float
    cy: float
    r: float
    points: tuple[Point, ...]
    edges: tuple[Edge, ...]


@dataclass(frozen=True)
class World:
    """The area polygon (counter-clockwise after construction) and the obstacles, in order."""

    area: tuple[Point, ...]
    obstacles: tuple[Obstacle, ...] = ()
    _circles: tuple[tuple[float, float, float, int], ...] = field(
        init=False, repr=False, compare=False
    )
    _polygons: tuple[tuple[_PolygonCache, int], ...] = field(init=False, repr=False, compare=False)
    _area_edges: tuple[Edge, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        area = counter_clockwise(self.area)
        object.__setattr__(self, "area", area)
        object.__setattr__(self, "obstacles", tuple(self.obstacles))
        circles, polygons = [], []
        for index, obstacle in enumerate(self.obstacles):
            if isinstance(obstacle, CircleObstacle):
                cx, cy = obstacle.center
                circles.append((cx, cy, obstacle.radius_m, index))
            else:
                cx, cy, r = bounding_circle(obstacle.points)
                edges = edges_of(obstacle.points)
                polygons.append((_PolygonCache(cx, cy, r, obstacle.points, edges), index))
        object.__setattr__(self, "_circles", tuple(circles))
        object.__setattr__(self, "_polygons", tuple(polygons))
        object.__setattr__(self, "_area_edges", edges_of(area))

    def contains(self, x_m: float, y_m: float) -> bool:
        """True if the point lies inside the survey area (or on its edge)."""
        if point_in_polygon(x_m, y_m, self.area):
            return True
        return polygon_signed_distance(x_m, y_m, self.area, self._area_edges) == 0.0

    def ray_m(
        self,
        x_m: float,
        y_m: float,
        bearing_deg: float,
        max_range_m: float,
        boundary: bool = False,
    ) -> float | None:
        """Sonar geometry: distance in metres from (x_m, y_m) along world bearing
        ``bearing_deg`` to the nearest obstacle edge or circle (and, with ``boundary``, the area's
        edge), or None if nothing lies within ``max_range_m``. 0 when the ray starts inside or on
        an obstacle. A hit at exactly ``max_range_m`` counts."""
        dx, dy = bearing_vector(bearing_deg)
        hit = self.ray_along_m(x_m, y_m, dx, dy, max_range_m, boundary)
        return None if hit > max_range_m else hit

    def ray_along_m(
        self, ox: float, oy: float, dx: float, dy: float, limit_m: float, boundary: bool
    ) -> float:
        """:meth:`ray_m` along a unit vector (dx east, dy north); inf for no hit. Hits beyond
        ``limit_m`` may be reported or not (the caller cuts them off)."""
        best = math.inf
        for cx, cy, r, _ in self._circles:
            t = ray_circle(ox, oy, dx, dy, cx, cy, r)
            if t < best:
                best = t
        for poly, _ in self._polygons:
            wx, wy = poly.cx - ox, poly.cy - oy
            dist2 = wx * wx + wy * wy
            r2 = poly.r * poly.r
            if dist2 <= r2:
                if point_in_polygon(ox, oy, poly.points):
                    return 0.0
            else:
                along = wx * dx + wy * dy
                if along < 0.0:
                    continue
                perp2 = dist2 - along * along
                if perp2 > r2 or along - math.sqrt(r2 - perp2) > min(best, limit_m):
                    continue
            for edge in poly.edges:
                t = ray_segment(ox, oy, dx, dy, edge)
                if t < best:
                    best = t
        if boundary:
            for edge in self._area_edges:
                t = ray_segment(ox, oy, dx, dy, edge)
                if t < best:
                    best = t
        return best

    def signed_distance_m(self, x_m: float, y_m: float, cutoff_m: float = math.inf) -> float:
        """Distance in metres from the point to the nearest obstacle, negative inside one (its
        depth), inf in a world without obstacles. The area's edge does not count.

        With ``cutoff_m``, a distance of ``cutoff_m`` or more may come back as any value at or
        above it (an obstacle's bounding circle answers without its edges): callers that only
        need to know "nearer than cutoff, and how near" save the exact work.
        """
        best = cutoff_m
        for cx, cy, r, _ in self._circles:
            d = math.hypot(x_m - cx, y_m - cy) - r
            if d < best:
                best = d
        for poly, _ in self._polygons:
            if math.hypot(x_m - poly.cx, y_m - poly.cy) - poly.r >= best:
                continue
            d = polygon_signed_distance(x_m, y_m, poly.points, poly.edges)
            if d < best:
                best = d
        return best

    def obstacle_distances_m(self, x_m: float, y_m: float) -> tuple[float, ...]:
        """Signed distance from the point to each obstacle, in the order of :attr:`obstacles`."""
        out = [0.0] * len(self.obstacles)
        for cx, cy, r, index in self._circles:
            out[index] = math.hypot(x_m - cx, y_m - cy) - r
        for poly, index in self._polygons:
            out[index] = polygon_signed_distance(x_m, y_m, poly.points, poly.edges)
        return tuple(out)

    def clearance_m(
        self, x_m: float, y_m: float, radius_m: float, cutoff_m: float = math.inf
    ) -> float:
        """Clearance: the gap in metres between a disk of ``radius_m`` at the point and
        the nearest obstacle; negative when they overlap (a collision). ``cutoff_m`` as in
        :meth:`signed_distance_m`, for the clearance."""
        return self.signed_distance_m(x_m, y_m, cutoff_m + radius_m) - radius_m
