"""Shapes and spatial checks of the world generator: obstacle outlines in a local frame placed
into the world, and the distances and containment tests that placement and validation use.

World frame: x east, y north, metres; headings in degrees clockwise from north. A local frame
``(u, v)`` at a pose has u across (90 deg clockwise of the heading) and v along the heading.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from controller_b1.geo import bearing_vector
from controller_b1.planar import Point, edges_of, point_in_polygon, segments_cross
from sim.geometry import bounding_circle, polygon_signed_distance, polygons_overlap
from sim.world import CircleObstacle, Obstacle, PolygonObstacle


def place(local: Sequence[Point], x_m: float, y_m: float, heading_deg: float) -> tuple[Point, ...]:
    """Points of a local outline (u across, v along ``heading_deg``) at (x_m, y_m)."""
    ax, ay = bearing_vector(heading_deg)
    cx, cy = bearing_vector(heading_deg + 90.0)
    return tuple((x_m + u * cx + v * ax, y_m + u * cy + v * ay) for u, v in local)


def rectangle(across_m: float, along_m: float) -> tuple[Point, ...]:
    """A rectangle centred on the origin, ``across_m`` wide (u) and ``along_m`` long (v)."""
    a, b = 0.5 * across_m, 0.5 * along_m
    return ((-a, -b), (a, -b), (a, b), (-a, b))


def ellipse_polygon(
    radius_u_m: float, radius_v_m: float, vertices: int, phase_rad: float
) -> tuple[Point, ...]:
    """A convex polygon with ``vertices`` corners on an ellipse (a rounded rock)."""
    step = 2.0 * math.pi / vertices
    return tuple(
        (radius_u_m * math.cos(phase_rad + k * step), radius_v_m * math.sin(phase_rad + k * step))
        for k in range(vertices)
    )


def isosceles(apex_deg: float, height_m: float) -> tuple[Point, ...]:
    """A triangle with its apex of ``apex_deg`` at (0, height/2) pointing along +v, its base at
    v = -height/2."""
    half_base = height_m * math.tan(math.radians(0.5 * apex_deg))
    h = 0.5 * height_m
    return ((0.0, h), (-half_base, -h), (half_base, -h))


def u_shape(inner_m: float, depth_m: float, wall_m: float) -> tuple[Point, ...]:
    """A U open towards +v: an inner pocket ``inner_m`` wide and ``depth_m`` deep (its floor at
    v = 0, its mouth at v = depth_m), walls ``wall_m`` thick."""
    a, t, d = 0.5 * inner_m, wall_m, depth_m
    outer = ((-a - t, -t), (a + t, -t), (a + t, d), (a, d))
    return (*outer, (a, 0.0), (-a, 0.0), (-a, d), (-a - t, d))


def c_shape(
    inner_radius_m: float, wall_m: float, mouth_half_deg: float, arc_points: int = 12
) -> tuple[Point, ...]:
    """A C (an annular arc) round the origin, open towards +v over +-``mouth_half_deg``."""
    outer = inner_radius_m + wall_m
    # Angles measured from +v towards +u; the arc runs from one side of the mouth to the other.
    first = math.radians(mouth_half_deg)
    last = 2.0 * math.pi - first
    angles = [first + (last - first) * k / arc_points for k in range(arc_points + 1)]
    out = [(outer * math.sin(a), outer * math.cos(a)) for a in angles]
    out += [(inner_radius_m * math.sin(a), inner_radius_m * math.cos(a)) for a in reversed(angles)]
    return tuple(out)


def convex_angles_deg(points: Sequence[Point]) -> list[float]:
    """Interior angle at each vertex of a convex polygon, degrees."""
    out = []
    n = len(points)
    for i in range(n):
        (px, py), (x, y), (nx, ny) = points[i - 1], points[i], points[(i + 1) % n]
        a = math.atan2(py - y, px - x)
        b = math.atan2(ny - y, nx - x)
        angle = abs(math.degrees(a - b)) % 360.0
        out.append(min(angle, 360.0 - angle))
    return out


def obstacle_points(obstacle: Obstacle, circle_vertices: int = 24) -> tuple[Point, ...]:
    """The outline of an obstacle (a circle as an inscribed polygon, for crossing tests)."""
    if isinstance(obstacle, PolygonObstacle):
        return obstacle.points
    (cx, cy), r = obstacle.center, obstacle.radius_m
    step = 2.0 * math.pi / circle_vertices
    return tuple(
        (cx + r * math.cos(k * step), cy + r * math.sin(k * step)) for k in range(circle_vertices)
    )


def point_distance_m(obstacle: Obstacle, x_m: float, y_m: float) -> float:
    """Signed distance from the point to the obstacle (negative inside)."""
    if isinstance(obstacle, CircleObstacle):
        return math.hypot(x_m - obstacle.center[0], y_m - obstacle.center[1]) - obstacle.radius_m
    return polygon_signed_distance(x_m, y_m, obstacle.points, edges_of(obstacle.points))


def bounds(obstacle: Obstacle) -> tuple[float, float, float]:
    """A circle (cx, cy, r) holding the obstacle."""
    if isinstance(obstacle, CircleObstacle):
        return obstacle.center[0], obstacle.center[1], obstacle.radius_m
    return bounding_circle(obstacle.points)


def apart(a: Obstacle, b: Obstacle) -> bool:
    """True if the two obstacles neither touch nor overlap (bounding circles first: most pairs
    of a world are far apart, and the exact test is a loop over every pair of edges)."""
    ax, ay, ar = bounds(a)
    bx, by, br = bounds(b)
    if math.hypot(ax - bx, ay - by) > ar + br:
        return True
    return gap_m(a, b) > 0.0


def gap_m(a: Obstacle, b: Obstacle) -> float:
    """The free gap between two obstacles in metres; 0 when they touch or overlap."""
    if isinstance(a, CircleObstacle) and isinstance(b, CircleObstacle):
        d = math.dist(a.center, b.center) - a.radius_m - b.radius_m
        return max(0.0, d)
    if isinstance(a, CircleObstacle):
        a, b = b, a
    assert isinstance(a, PolygonObstacle)
    if isinstance(b, CircleObstacle):
        return max(0.0, point_distance_m(a, *b.center) - b.radius_m)
    if polygons_overlap(a.points, b.points):
        return 0.0
    # Two disjoint polygons are nearest at a vertex of one against an edge of the other.
    best = min(point_distance_m(b, x, y) for x, y in a.points)
    best = min(best, *(point_distance_m(a, x, y) for x, y in b.points))
    return max(0.0, best)


def boundary_crossed(obstacle: Obstacle, area: Sequence[Point]) -> bool:
    """True if the obstacle reaches across the area's edge (part of it lies outside)."""
    if isinstance(obstacle, CircleObstacle):
        d = polygon_signed_distance(*obstacle.center, area, edges_of(area))
        return d > -obstacle.radius_m
    points = obstacle.points
    if any(not point_in_polygon(x, y, area) for x, y in points):
        return True
    n, m = len(points), len(area)
    return any(
        segments_cross(points[i], points[(i + 1) % n], area[j], area[(j + 1) % m])
        for i in range(n)
        for j in range(m)
    )


def lies_inside(obstacle: Obstacle, area: Sequence[Point], margin_m: float = 0.0) -> bool:
    """True if the obstacle lies wholly inside the area, at least ``margin_m`` from its edge."""
    if boundary_crossed(obstacle, area):
        return False
    if margin_m <= 0.0:
        return True
    edges = edges_of(area)
    if isinstance(obstacle, CircleObstacle):
        d = polygon_signed_distance(*obstacle.center, area, edges)
        return -d - obstacle.radius_m >= margin_m
    if any(-polygon_signed_distance(x, y, area, edges) < margin_m for x, y in obstacle.points):
        return False
    # A concave area's reflex corner can poke between two vertices: it must be clear too.
    return all(point_distance_m(obstacle, x, y) >= margin_m for x, y in area)
