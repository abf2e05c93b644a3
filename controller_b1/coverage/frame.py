"""The lane direction and the lane frame (paper section 3.1).

The lane direction is ``lane_heading_deg`` when given. By default it is the direction of the
longer side of the area's minimum-area bounding rectangle (for an axis-aligned rectangle, its
bounding box), so the lanes run along the area's longer side and the path has fewer turns. On a
tie (a square) the smaller of the two headings, taken in [0, 180), wins. A heading and its
reciprocal give the same lanes; the plan reports the heading in [0, 180).

The later stages work in the lane frame: s along the lanes, t across them (90 deg clockwise of
along), both in metres. Pure and standard library only (it runs on B1).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from controller_b1.coverage.validate import REL_TOL, normalised_lane_heading, validated_polygon
from controller_b1.geo import bearing_vector, distance_m
from controller_b1.planar import Point, cross


def default_lane_heading_deg(area_points: Sequence[Sequence[float]]) -> float:
    """The default lane direction, degrees in [0, 180): along the longer side of the area's
    minimum-area bounding rectangle (rotating calipers over the convex hull). For an axis-aligned
    rectangle, this is the longer side of its bounding box. On a tie, the smaller heading wins."""
    polygon = validated_polygon(area_points)
    return longer_side_heading_deg(polygon)


def longer_side_heading_deg(polygon: list[Point]) -> float:
    """Along the longer side of the minimum-area bounding rectangle, in [0, 180) degrees.

    The minimum-area rectangle has a side on a convex hull edge, so each hull edge is tried."""
    hull = _convex_hull(polygon)
    best: tuple[float, float] | None = None
    for i in range(len(hull)):
        a, b = hull[i], hull[(i + 1) % len(hull)]
        length = distance_m(*a, *b)
        ux, uy = (b[0] - a[0]) / length, (b[1] - a[1]) / length
        along = [p[0] * ux + p[1] * uy for p in hull]
        across = [-p[0] * uy + p[1] * ux for p in hull]
        extent_along = max(along) - min(along)
        extent_across = max(across) - min(across)
        area = extent_along * extent_across
        if best is None or area < best[0] * (1 - REL_TOL):
            edge_heading = _heading_of(ux, uy)
            other_heading = normalised_lane_heading(edge_heading + 90.0)
            if abs(extent_along - extent_across) <= REL_TOL * max(extent_along, extent_across):
                heading = min(edge_heading, other_heading)
            elif extent_along > extent_across:
                heading = edge_heading
            else:
                heading = other_heading
            best = (area, heading)
    assert best is not None
    return best[1]


def _heading_of(dx: float, dy: float) -> float:
    """The lane heading in [0, 180) of the direction (dx east, dy north)."""
    return normalised_lane_heading(math.degrees(math.atan2(dx, dy)))


def _convex_hull(points: list[Point]) -> list[Point]:
    """Andrew's monotone chain, counter-clockwise, collinear points dropped."""
    pts = sorted(set(points))
    lower: list[Point] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[Point] = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return lower[:-1] + upper[:-1]


def lane_frame(heading_deg: float) -> tuple[Point, Point]:
    """Unit vectors (east, north) along the lanes and across them (90 deg clockwise of along).
    Multiples of 90 deg are exact, so axis-aligned areas keep exact coordinates."""
    exact = {0.0: (0.0, 1.0), 90.0: (1.0, 0.0)}
    if heading_deg in exact:
        ux, uy = exact[heading_deg]
    else:
        ux, uy = bearing_vector(heading_deg)
    return (ux, uy), (uy, -ux)


def to_lane_frame(points: Sequence[Point], along: Point, across: Point) -> list[Point]:
    """World (x, y) to lane frame (s along the lanes, t across them)."""
    return [
        (p[0] * along[0] + p[1] * along[1], p[0] * across[0] + p[1] * across[1]) for p in points
    ]


def to_world(p: Point, along: Point, across: Point) -> Point:
    """Lane frame (s, t) to world (x, y)."""
    return (p[0] * along[0] + p[1] * across[0], p[0] * along[1] + p[1] * across[1])


def snapped_across(local: list[Point], tol: float) -> list[Point]:
    """Vertices whose t lie within ``tol`` of their group's lowest get that t, so near-parallel
    edges make one sweep event instead of a sliver cell. Moves no point by more than ``tol``."""
    order = sorted(range(len(local)), key=lambda i: local[i][1])
    snapped = list(local)
    representative = None
    for i in order:
        t = local[i][1]
        if representative is None or t - representative > tol:
            representative = t
        snapped[i] = (local[i][0], representative)
    return snapped
