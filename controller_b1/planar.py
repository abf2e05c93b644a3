"""Plane geometry in plain floats: polygons, their edges, segment tests and distances.

The one copy of these helpers: B1's coverage planner uses them (so standard library only) and
the simulator's world, sonar and scenario checks import them from here. Where the simulator needs
them over a whole raster at once, ``sim.metrics`` has numpy twins, tested against these.
Any planar frame (world or lane frame), metres. Bearings and the angle convention live in
:mod:`controller_b1.geo`.

The order of floating-point operations is part of each function's contract: plans, simulated
ranges and the runs' trajectories depend on the last bit, so a rewrite must keep it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

Point = tuple[float, float]

Edge = tuple[float, float, float, float]
"""One polygon edge as ``(ax, ay, bx, by)``: from vertex a to the next vertex b (see
:func:`edges_of`). The end points are kept, not the vector between them, because the tests with
a tolerance box an edge by its end points, and ``ax + (bx - ax)`` need not give back ``bx``."""


def cross(o: Point, a: Point, b: Point) -> float:
    """The z component of (a - o) x (b - o): > 0 when o, a, b turn counter-clockwise, 0 when
    they are collinear."""
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def signed_area(points: Sequence[Point]) -> float:
    """Shoelace area in m^2: positive for a counter-clockwise polygon.

    Summed left to right on purpose (not ``sum()``, which compensates from Python 3.12 on), so
    every Python gives the same bits."""
    total = 0.0
    n = len(points)
    for i in range(n):
        x0, y0 = points[i]
        x1, y1 = points[(i + 1) % n]
        total += x0 * y1 - x1 * y0
    return 0.5 * total


def edges_of(points: Sequence[Point]) -> tuple[Edge, ...]:
    """The closed polygon's edges: edge i from vertex i to vertex i + 1 (the last back to 0)."""
    n = len(points)
    return tuple((*points[i], *points[(i + 1) % n]) for i in range(n))


def point_in_polygon(x: float, y: float, points: Sequence[Point]) -> bool:
    """Crossing-number test; points exactly on an edge may fall either way (boundary-aware
    tests add a distance check, as ``sim.geometry.polygon_signed_distance`` does).

    Each crossing is computed from the edge's vertex that comes later in ``points``. Walking the
    polygon the other way rounds the crossings differently, which matters only for points within
    rounding of an edge; a caller that must keep its results bit for bit keeps its walk."""
    inside = False
    n = len(points)
    x0, y0 = points[n - 1]
    for i in range(n):
        x1, y1 = points[i]
        if (y1 > y) != (y0 > y) and x < (x0 - x1) * (y - y1) / (y0 - y1) + x1:
            inside = not inside
        x0, y0 = x1, y1
    return inside


def segment_distance(px: float, py: float, edge: Edge) -> float:
    """Distance in metres from point (px, py) to the segment ``edge``."""
    ax, ay, bx, by = edge
    ex, ey = bx - ax, by - ay
    length2 = ex * ex + ey * ey
    qx, qy = px - ax, py - ay
    if length2 > 0.0:
        s = (qx * ex + qy * ey) / length2
        if s > 1.0:
            s = 1.0
        elif s < 0.0:
            s = 0.0
        qx -= s * ex
        qy -= s * ey
    return math.hypot(qx, qy)


def segments_cross(a: Point, b: Point, c: Point, d: Point) -> bool:
    """True if the open segments ab and cd cross at a single point interior to both (strict
    orientation test: touching, overlapping and collinear segments do not cross).

    The signs are compared, not their product, which underflows to 0 for orientations below
    about 1e-162 and would miss such a crossing."""
    d1, d2 = cross(c, d, a), cross(c, d, b)
    d3, d4 = cross(a, b, c), cross(a, b, d)
    return ((d1 > 0 > d2) or (d1 < 0 < d2)) and ((d3 > 0 > d4) or (d3 < 0 < d4))
