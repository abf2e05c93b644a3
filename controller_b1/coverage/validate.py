"""Input checks of the coverage planner: numbers, points, the lane heading, the area polygon and
the start corner. Each raises ValueError naming the argument, before any planning starts.

Pure and standard library only (it runs on B1). World frame: x east, y north, metres.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence

from controller_b1.planar import Point, segment_distance, segments_cross, signed_area

REL_TOL = 1e-9
"""Geometric tolerance, relative to the area's size: vertices closer than this across the lanes
are one sweep event, and points this close to the boundary count as on it."""

CORNERS = ("sw", "se", "nw", "ne")
"""Named start corners: the corners of the area's bounding box."""


def check_swath_and_overlap(swath_m: float, overlap: float) -> None:
    """Reject a swath that is not a finite number > 0, or an overlap outside [0, 1)."""
    if not (is_number(swath_m) and math.isfinite(swath_m) and swath_m > 0):
        raise ValueError(f"swath_m: must be a finite number > 0, got {swath_m!r}")
    if not (is_number(overlap) and 0.0 <= overlap < 1.0):
        raise ValueError(f"overlap: must be in [0, 1), got {overlap!r}")


def is_number(value: object) -> bool:
    """A real number that is not a bool (ints, floats and numeric scalars of other libraries)."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def checked_point(point: Sequence[float], name: str) -> Point:
    """``point`` as (x, y) floats, or ValueError naming ``name``."""
    try:
        x, y = point
        xy = (float(x), float(y))
    except (TypeError, ValueError):
        raise ValueError(f"{name}: must be a pair of finite numbers, got {point!r}") from None
    if not all(math.isfinite(c) for c in xy):
        raise ValueError(f"{name}: must be a pair of finite numbers, got {point!r}")
    return xy


def checked_heading(heading_deg: float) -> float:
    """A lane heading in [0, 180) degrees, snapped to a multiple of 90 when within 1e-9 of one."""
    if not (is_number(heading_deg) and math.isfinite(heading_deg)):
        raise ValueError(f"lane_heading_deg: must be a finite number, got {heading_deg!r}")
    return normalised_lane_heading(float(heading_deg))


def normalised_lane_heading(heading_deg: float) -> float:
    """``heading_deg`` folded into [0, 180), snapped to a multiple of 90 within 1e-9 of one."""
    heading_deg %= 180.0
    nearest = round(heading_deg / 90.0) * 90.0
    if abs(heading_deg - nearest) < 1e-9:
        heading_deg = nearest
    return 0.0 if heading_deg >= 180.0 else heading_deg


def validated_polygon(area_points: Sequence[Sequence[float]]) -> list[Point]:
    """The area as a counter-clockwise list of distinct (x, y) floats. A repeated closing point
    and repeated consecutive points are dropped. Raises ValueError ``area_points: ...`` when
    fewer than 3 points remain, the area is zero, or the boundary crosses or touches itself."""
    try:
        raw = [checked_point(p, "area_points") for p in area_points]
    except TypeError:
        raise ValueError("area_points: must be a sequence of (x, y) points") from None
    points: list[Point] = []
    for p in raw:
        if not points or p != points[-1]:
            points.append(p)
    while len(points) > 1 and points[0] == points[-1]:
        points.pop()
    if len(points) < 3:
        raise ValueError(f"area_points: needs at least 3 distinct points, got {len(points)}")
    size = size_of(points)
    area = signed_area(points)
    if abs(area) <= REL_TOL * size * size:
        raise ValueError("area_points: the polygon has zero area")
    crossing = _first_self_intersection(points, REL_TOL * size)
    if crossing is not None:
        i, j = crossing
        raise ValueError(f"area_points: self-intersecting (edge {i} meets edge {j})")
    return points if area > 0 else points[::-1]


def _first_self_intersection(points: list[Point], tol: float) -> tuple[int, int] | None:
    """The first pair of edges (edge i runs from point i to point i + 1) that meet although
    they are not neighbours, or neighbours that fold back onto each other; None if simple."""
    n = len(points)
    edges = [(points[i], points[(i + 1) % n]) for i in range(n)]
    for i in range(n):
        a, b = edges[i]
        for j in range(i + 1, n):
            c, d = edges[j]
            if j == i + 1 or (i == 0 and j == n - 1):
                shared, far_i, far_j = (b, a, d) if j == i + 1 else (a, b, c)
                if _folds_back(shared, far_i, far_j, tol):
                    return i, j
            elif _segments_meet(a, b, c, d, tol):
                return i, j
    return None


def _folds_back(shared: Point, p: Point, q: Point, tol: float) -> bool:
    """Two edges from ``shared`` to ``p`` and to ``q`` lie on one another (a zero-angle spike)."""
    ux, uy = p[0] - shared[0], p[1] - shared[1]
    vx, vy = q[0] - shared[0], q[1] - shared[1]
    cross = ux * vy - uy * vx
    dot = ux * vx + uy * vy
    return abs(cross) <= tol * max(math.hypot(ux, uy), math.hypot(vx, vy)) and dot > 0


def _segments_meet(a: Point, b: Point, c: Point, d: Point, tol: float) -> bool:
    """Closed segments ab and cd share a point (within ``tol``)."""
    if (
        max(a[0], b[0]) + tol < min(c[0], d[0])
        or max(c[0], d[0]) + tol < min(a[0], b[0])
        or max(a[1], b[1]) + tol < min(c[1], d[1])
        or max(c[1], d[1]) + tol < min(a[1], b[1])
    ):
        return False
    return (
        segment_distance(*a, (*c, *d)) <= tol
        or segment_distance(*b, (*c, *d)) <= tol
        or segment_distance(*c, (*a, *b)) <= tol
        or segment_distance(*d, (*a, *b)) <= tol
        or segments_cross(a, b, c, d)
    )


def start_corner_point(
    start_corner: str | Sequence[float] | None, polygon: list[Point], start_xy: Point
) -> Point:
    """The point the path should begin nearest: the named bounding-box corner, the given point,
    or the start pose."""
    if start_corner is None:
        return start_xy
    if isinstance(start_corner, str):
        if start_corner not in CORNERS:
            raise ValueError(
                f"start_corner: must be one of {', '.join(CORNERS)} or a point, "
                f"got {start_corner!r}"
            )
        xs = [p[0] for p in polygon]
        ys = [p[1] for p in polygon]
        return (
            min(xs) if start_corner[1] == "w" else max(xs),
            min(ys) if start_corner[0] == "s" else max(ys),
        )
    return checked_point(start_corner, "start_corner")


def size_of(points: Sequence[Point]) -> float:
    """A length scale of the area (its bounding-box diagonal, at least 1 m) for tolerances."""
    xs = [p[0] for p in points]
    ys = [p[1] for p in points]
    return max(1.0, math.hypot(max(xs) - min(xs), max(ys) - min(ys)))
