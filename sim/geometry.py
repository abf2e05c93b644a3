"""Plane geometry for the simulated world: rays, circles and polygon checks of scenario files.

Plain Python floats on purpose: a world has a few dozen edges, and a loop over precomputed edge
tuples beats a numpy call per ray at that size (see ``sim.backend`` for the measured cost).
World frame: x east, y north, metres; bearings in degrees clockwise from north.

The polygon primitives (edges, areas, point in polygon, segment distance and crossing) are B1's
:mod:`controller_b1.planar`, and the angle helpers :mod:`controller_b1.geo`: both are imported
here and re-exported under the same names, so there is one copy of each. What stays here only
the simulator needs.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

# Re-exported: the project's one definition of the angle convention and of the planar helpers.
from controller_b1.geo import bearing_vector as bearing_vector
from controller_b1.geo import signed_diff_deg as signed_diff_deg
from controller_b1.geo import wrap_deg as wrap_deg
from controller_b1.planar import Edge as Edge
from controller_b1.planar import Point as Point
from controller_b1.planar import edges_of as edges_of
from controller_b1.planar import point_in_polygon as point_in_polygon
from controller_b1.planar import segment_distance as segment_distance
from controller_b1.planar import segments_cross as segments_cross
from controller_b1.planar import signed_area as signed_area

EDGE_TOLERANCE = 1e-9
"""How far past an edge's end (as a fraction of its length) a ray still counts as hitting it.
Lets a ray that grazes a vertex hit it although ``sin`` and ``cos`` of 45 deg differ in the last
bit; far below any length that matters (1 nm on a 1 m edge)."""


def counter_clockwise(points: Sequence[Point]) -> tuple[Point, ...]:
    """The same polygon with its vertices in counter-clockwise order."""
    pts = tuple((float(x), float(y)) for x, y in points)
    return pts if signed_area(pts) >= 0.0 else pts[::-1]


def bounding_circle(points: Sequence[Point]) -> tuple[float, float, float]:
    """A circle ``(cx, cy, r)`` holding every vertex (centred on the vertex mean, not minimal):
    a cheap reject test for rays and distances."""
    cx = sum(p[0] for p in points) / len(points)
    cy = sum(p[1] for p in points) / len(points)
    r = max(math.hypot(x - cx, y - cy) for x, y in points)
    return cx, cy, r


def polygon_signed_distance(
    px: float, py: float, points: Sequence[Point], edges: Sequence[Edge]
) -> float:
    """Distance from (px, py) to the polygon's boundary, negative inside, 0 on the boundary."""
    best = math.inf
    for edge in edges:
        d = segment_distance(px, py, edge)
        if d < best:
            best = d
    if best > 0.0 and point_in_polygon(px, py, points):
        return -best
    return best


def ray_segment(ox: float, oy: float, dx: float, dy: float, edge: Edge) -> float:
    """Distance along the unit ray (o, d) to the segment ``edge``, or inf if it misses.

    A ray lying along the edge hits the edge's nearer end (0 if it starts on the edge).
    """
    ax, ay, bx, by = edge
    ex, ey = bx - ax, by - ay
    wx, wy = ax - ox, ay - oy
    denom = dx * ey - dy * ex
    length = math.hypot(ex, ey)
    if abs(denom) <= 1e-12 * length:
        if abs(wx * dy - wy * dx) > EDGE_TOLERANCE * max(length, 1.0):
            return math.inf
        ta = wx * dx + wy * dy
        tb = ta + ex * dx + ey * dy
        near, far = (ta, tb) if ta <= tb else (tb, ta)
        if far < 0.0:
            return math.inf
        return near if near > 0.0 else 0.0
    t = (wx * ey - wy * ex) / denom
    s = (wx * dy - wy * dx) / denom
    if t < 0.0 or s < -EDGE_TOLERANCE or s > 1.0 + EDGE_TOLERANCE:
        return math.inf
    return t


def ray_circle(ox: float, oy: float, dx: float, dy: float, cx: float, cy: float, r: float) -> float:
    """Distance along the unit ray (o, d) to the circle, 0 if o is inside it, inf if it misses.

    A tangent ray hits at its tangent point.
    """
    wx, wy = cx - ox, cy - oy
    dist2 = wx * wx + wy * wy
    r2 = r * r
    if dist2 <= r2:
        return 0.0
    along = wx * dx + wy * dy
    if along < 0.0:
        return math.inf
    half_chord2 = r2 - (dist2 - along * along)
    if half_chord2 < 0.0:
        return math.inf
    return along - math.sqrt(half_chord2)


def first_self_crossing(points: Sequence[Point]) -> tuple[int, int] | None:
    """The first pair of non-adjacent edges (i, j) of the closed polygon that cross, or None."""
    n = len(points)
    for i in range(n):
        p, q = points[i], points[(i + 1) % n]
        for j in range(i + 2, n):
            if i == 0 and j == n - 1:
                continue
            if segments_cross(p, q, points[j], points[(j + 1) % n]):
                return i, j
    return None


def interior_point(points: Sequence[Point]) -> Point:
    """A point strictly inside a simple polygon (the midpoint of the shortest piece that a
    horizontal line through the vertices' mean height cuts out of it)."""
    ys = sorted({p[1] for p in points})
    mean_y = sum(p[1] for p in points) / len(points)
    # A line through a vertex would be ambiguous: cut halfway between two vertex heights.
    candidates = [0.5 * (lo + hi) for lo, hi in itertools.pairwise(ys)]
    y = min(candidates, key=lambda c: abs(c - mean_y)) if candidates else mean_y
    xs = []
    n = len(points)
    for i in range(n):
        (x0, y0), (x1, y1) = points[i], points[(i + 1) % n]
        if (y0 > y) != (y1 > y):
            xs.append(x0 + (y - y0) * (x1 - x0) / (y1 - y0))
    xs.sort()
    return 0.5 * (xs[0] + xs[1]), y


def polygons_overlap(a: Sequence[Point], b: Sequence[Point]) -> bool:
    """True if the interiors of two simple polygons share some area (touching is not overlap)."""
    for i in range(len(a)):
        for j in range(len(b)):
            if segments_cross(a[i], a[(i + 1) % len(a)], b[j], b[(j + 1) % len(b)]):
                return True
    edges_a, edges_b = edges_of(a), edges_of(b)
    probes_a = [interior_point(a), *_edge_midpoints(a)]
    probes_b = [interior_point(b), *_edge_midpoints(b)]
    if any(polygon_signed_distance(x, y, b, edges_b) < 0.0 for x, y in probes_a):
        return True
    return any(polygon_signed_distance(x, y, a, edges_a) < 0.0 for x, y in probes_b)


def _edge_midpoints(points: Sequence[Point]) -> list[Point]:
    n = len(points)
    return [
        (
            0.5 * (points[i][0] + points[(i + 1) % n][0]),
            0.5 * (points[i][1] + points[(i + 1) % n][1]),
        )
        for i in range(n)
    ]
