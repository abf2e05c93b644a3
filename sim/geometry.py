"""Plane geometry for the simulated world: polygons, circles, rays and distances.

Plain Python floats on purpose: a world has a few dozen edges, and a loop over precomputed edge
tuples beats a numpy call per ray at that size (see ``sim.backend`` for the measured cost).
World frame: x east, y north, metres; bearings in degrees clockwise from north.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

# Re-exported: the project's one definition of the angle convention.
from controller_b1.geo import signed_diff_deg as signed_diff_deg
from controller_b1.geo import wrap_deg as wrap_deg

Point = tuple[float, float]
Edge = tuple[float, float, float, float]
"""One polygon edge as ``(ax, ay, ex, ey)``: its start point and the vector to its end."""

EDGE_TOLERANCE = 1e-9
"""How far past an edge's end (as a fraction of its length) a ray still counts as hitting it.
Lets a ray that grazes a vertex hit it although ``sin`` and ``cos`` of 45 deg differ in the last
bit; far below any length that matters (1 nm on a 1 m edge)."""


def bearing_vector(bearing_deg: float) -> Point:
    """Unit vector (east, north) of a bearing clockwise from north."""
    rad = math.radians(bearing_deg)
    return math.sin(rad), math.cos(rad)


def signed_area(points: Sequence[Point]) -> float:
    """Shoelace area in m^2: positive for a counter-clockwise polygon."""
    total = 0.0
    n = len(points)
    for i in range(n):
        x0, y0 = points[i]
        x1, y1 = points[(i + 1) % n]
        total += x0 * y1 - x1 * y0
    return 0.5 * total


def counter_clockwise(points: Sequence[Point]) -> tuple[Point, ...]:
    """The same polygon with its vertices in counter-clockwise order."""
    pts = tuple((float(x), float(y)) for x, y in points)
    return pts if signed_area(pts) >= 0.0 else pts[::-1]


def edges_of(points: Sequence[Point]) -> tuple[Edge, ...]:
    """The closed polygon's edges as ``(ax, ay, ex, ey)`` tuples."""
    n = len(points)
    out = []
    for i in range(n):
        ax, ay = points[i]
        bx, by = points[(i + 1) % n]
        out.append((ax, ay, bx - ax, by - ay))
    return tuple(out)


def bounding_circle(points: Sequence[Point]) -> tuple[float, float, float]:
    """A circle ``(cx, cy, r)`` holding every vertex (centred on the vertex mean, not minimal):
    a cheap reject test for rays and distances."""
    cx = sum(p[0] for p in points) / len(points)
    cy = sum(p[1] for p in points) / len(points)
    r = max(math.hypot(x - cx, y - cy) for x, y in points)
    return cx, cy, r


def point_in_polygon(x: float, y: float, points: Sequence[Point]) -> bool:
    """Crossing-number test; points exactly on an edge may fall either way (use
    :func:`polygon_signed_distance` when the boundary matters)."""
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
    ax, ay, ex, ey = edge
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
    ax, ay, ex, ey = edge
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


def segments_cross(p: Point, q: Point, a: Point, b: Point) -> bool:
    """True if the open segments pq and ab cross at a single interior point of both."""

    def orient(u: Point, v: Point, w: Point) -> float:
        return (v[0] - u[0]) * (w[1] - u[1]) - (v[1] - u[1]) * (w[0] - u[0])

    d1, d2 = orient(a, b, p), orient(a, b, q)
    d3, d4 = orient(p, q, a), orient(p, q, b)
    return d1 * d2 < 0.0 and d3 * d4 < 0.0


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
