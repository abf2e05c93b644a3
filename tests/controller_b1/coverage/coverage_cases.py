"""Areas and measures the coverage tests share: test areas (rectangles, the L, the U, combs), how
far the area is from the path, and whether the path ever leaves the area."""

from __future__ import annotations

import math
from collections.abc import Sequence
from itertools import pairwise

import pytest

from controller_b1.coverage import CoveragePlan, Lane

Point = tuple[float, float]

RECT_100x40 = [(0.0, 0.0), (100.0, 0.0), (100.0, 40.0), (0.0, 40.0)]
L_AREA = [(0.0, 0.0), (100.0, 0.0), (100.0, 30.0), (30.0, 30.0), (30.0, 80.0), (0.0, 80.0)]
U_AREA = [
    (0.0, 0.0),
    (60.0, 0.0),
    (60.0, 50.0),
    (40.0, 50.0),
    (40.0, 20.0),
    (20.0, 20.0),
    (20.0, 50.0),
    (0.0, 50.0),
]


def comb(
    teeth: int, tooth_m: float = 10.0, base_m: float = 20.0, top_m: float = 80.0
) -> list[Point]:
    """A comb: a base strip along y = 0 with ``teeth`` teeth pointing north, gaps as wide as
    the teeth."""
    width = (2 * teeth - 1) * tooth_m
    points = [(0.0, 0.0), (width, 0.0)]
    x = width
    for k in range(teeth):
        points += [(x, top_m), (x - tooth_m, top_m)]
        if k < teeth - 1:
            points += [(x - tooth_m, base_m), (x - 2 * tooth_m, base_m)]
        x -= 2 * tooth_m
    return points


def rectangle(cx: float, cy: float, length: float, width: float, heading_deg: float) -> list[Point]:
    """A rectangle centred at (cx, cy), its long side (``length``) along ``heading_deg``."""
    a = math.radians(heading_deg)
    u = (math.sin(a), math.cos(a))
    v = (math.cos(a), -math.sin(a))
    return [
        (cx + su * length / 2 * u[0] + sv * width / 2 * v[0],
         cy + su * length / 2 * u[1] + sv * width / 2 * v[1])
        for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1))
    ]  # fmt: skip


def path_of(plan: CoveragePlan) -> list[Point]:
    return [(w.x_m, w.y_m) for w in plan.waypoints]


def _inside_mask(np: object, polygon: Sequence[Point], pts: object) -> object:
    """Crossing-number test, vectorised: True where a point is strictly inside."""
    inside = np.zeros(len(pts), bool)
    n = len(polygon)
    for i in range(n):
        (ax, ay), (bx, by) = polygon[i], polygon[(i + 1) % n]
        straddles = (ay > pts[:, 1]) != (by > pts[:, 1])
        with np.errstate(divide="ignore", invalid="ignore"):
            x_cross = ax + (pts[:, 1] - ay) * (bx - ax) / (by - ay)
        inside ^= straddles & (pts[:, 0] < x_cross)
    return inside


def distance_to_polyline(np: object, pts: object, polyline: Sequence[Point]) -> object:
    best = np.full(len(pts), np.inf)
    for (ax, ay), (bx, by) in pairwise(polyline):
        a = np.array([ax, ay])
        d = np.array([bx - ax, by - ay])
        length2 = float(d @ d)
        u = np.zeros(len(pts)) if length2 == 0 else np.clip(((pts - a) @ d) / length2, 0, 1)
        best = np.minimum(best, np.hypot(*(pts - a - u[:, None] * d).T))
    return best


def worst_gap_m(polygon: Sequence[Point], polyline: Sequence[Point], step_m: float) -> float:
    """The largest distance from a grid point inside the area (grid step ``step_m``) to the
    polyline: the area is covered by swath w when this is <= w."""
    np = pytest.importorskip("numpy")
    xs = [p[0] for p in polygon]
    ys = [p[1] for p in polygon]
    gx, gy = np.meshgrid(
        np.arange(min(xs), max(xs) + step_m / 2, step_m),
        np.arange(min(ys), max(ys) + step_m / 2, step_m),
    )
    grid = np.c_[gx.ravel(), gy.ravel()]
    grid = grid[_inside_mask(np, polygon, grid)]
    assert len(grid) > 100
    return float(distance_to_polyline(np, grid, polyline).max())


def worst_excursion_m(polygon: Sequence[Point], polyline: Sequence[Point], step_m: float) -> float:
    """How far outside the area the polyline gets: 0 when every point of it (sampled every
    ``step_m``, and every waypoint) is inside or on the boundary; else the largest distance
    from an outside sample to the boundary."""
    np = pytest.importorskip("numpy")
    samples = []
    for (ax, ay), (bx, by) in pairwise(polyline):
        count = max(1, math.ceil(math.hypot(bx - ax, by - ay) / step_m))
        u = np.linspace(0.0, 1.0, count + 1)
        samples.append(np.c_[ax + u * (bx - ax), ay + u * (by - ay)])
    pts = np.vstack(samples)
    outside = pts[~_inside_mask(np, polygon, pts)]
    if len(outside) == 0:
        return 0.0
    ring = [*polygon, polygon[0]]
    return float(distance_to_polyline(np, outside, ring).max())


def crossings(polygon: Sequence[Point], polyline: Sequence[Point], margin_m: float) -> int:
    """How many times the polyline crosses an area edge cleanly (more than ``margin_m`` from the
    ends of both): a path inside the area never does."""
    count = 0
    n = len(polygon)
    for p, q in pairwise(polyline):
        for i in range(n):
            a, b = polygon[i], polygon[(i + 1) % n]
            d = (q[0] - p[0], q[1] - p[1])
            e = (b[0] - a[0], b[1] - a[1])
            len_d, len_e = math.hypot(*d), math.hypot(*e)
            denom = d[0] * e[1] - d[1] * e[0]
            if abs(denom) <= 1e-9 * len_d * len_e:
                continue  # parallel: running along an edge is not a crossing
            w = (a[0] - p[0], a[1] - p[1])
            along_d = (w[0] * e[1] - w[1] * e[0]) / denom * len_d
            along_e = (w[0] * d[1] - w[1] * d[0]) / denom * len_e
            if margin_m < along_d < len_d - margin_m and margin_m < along_e < len_e - margin_m:
                count += 1
    return count


def assert_inside(polygon: Sequence[Point], plan: CoveragePlan) -> None:
    path = path_of(plan)
    assert crossings(polygon, path, 1e-6) == 0
    assert worst_excursion_m(polygon, path, 0.2) <= 1e-6


def lane_direction_deg(lane: Lane) -> float:
    return (
        math.degrees(math.atan2(lane.end_x_m - lane.start_x_m, lane.end_y_m - lane.start_y_m)) % 360
    )


def across_offset_m(lane: Lane, heading_deg: float) -> float:
    """The lane's offset across the lane direction (its t coordinate)."""
    a = math.radians(heading_deg)
    return lane.start_x_m * math.cos(a) - lane.start_y_m * math.sin(a)
