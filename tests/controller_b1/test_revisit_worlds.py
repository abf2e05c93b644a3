"""controller_b1.revisit on the campaign's generated worlds (traps, corners, mixed): the main plan
flown with a hole wherever it comes within r_rs of an obstacle (where a detour would leave one),
every obstacle's outline met as echoes; the revisits must keep r_rs from the true outlines all
along and cover more than the lanes did."""

from __future__ import annotations

import itertools
import math

import pytest

from controller_b1.coverage import plan_coverage
from controller_b1.covermap import CoverMap
from controller_b1.planar import edges_of, point_in_polygon, segment_distance
from controller_b1.revisit import Geometry, RevisitConfig, cover_map, plan_revisits
from sim.world import CircleObstacle, Obstacle
from sim.worlds.generate import generate

R_R, D_S = 1.0, 2.0
R_RS = R_R + D_S
HALF_DIAGONAL_M = 0.5 * math.sqrt(2.0) * RevisitConfig().cell_m
SLACK_M = RevisitConfig().centre_slack_m
SAMPLE_M = 0.25


def outline(obstacle: Obstacle) -> list[tuple[float, float]]:
    """Echo positions every SAMPLE_M along the obstacle's outline."""
    if isinstance(obstacle, CircleObstacle):
        (cx, cy), r = obstacle.center, obstacle.radius_m
        n = max(8, math.ceil(2 * math.pi * r / SAMPLE_M))
        angles = (2 * math.pi * k / n for k in range(n))
        return [(cx + r * math.cos(a), cy + r * math.sin(a)) for a in angles]
    points = []
    for ax, ay, bx, by in edges_of(obstacle.points):
        n = max(1, math.ceil(math.hypot(bx - ax, by - ay) / SAMPLE_M))
        points += [(ax + (bx - ax) * k / n, ay + (by - ay) * k / n) for k in range(n)]
    return points


def clearance(obstacles: tuple[Obstacle, ...], x: float, y: float) -> float:
    """Signed distance to the nearest true obstacle (negative inside)."""
    best = math.inf
    for ob in obstacles:
        if isinstance(ob, CircleObstacle):
            d = math.hypot(x - ob.center[0], y - ob.center[1]) - ob.radius_m
        else:
            d = min(segment_distance(x, y, e) for e in edges_of(ob.points))
            d = -d if point_in_polygon(x, y, ob.points) else d
        best = min(best, d)
    return best


def polyline(points: list[tuple[float, float]], step: float) -> list[tuple[float, float]]:
    """Points every ``step`` metres along the polyline, its corners included."""
    out = [points[0]]
    for (ax, ay), (bx, by) in itertools.pairwise(points):
        n = max(1, math.ceil(math.hypot(bx - ax, by - ay) / step))
        out += [(ax + (bx - ax) * k / n, ay + (by - ay) * k / n) for k in range(1, n + 1)]
    return out


def fly(cmap: CoverMap, points: list[tuple[float, float]], swath_m: float) -> None:
    for (ax, ay), (bx, by) in itertools.pairwise(points):
        cmap.mark_swept(ax, ay, bx, by, swath_m)


@pytest.mark.parametrize("family", ["traps", "corners", "mixed"])
@pytest.mark.parametrize("seed", [1, 3])
def test_revisits_keep_r_rs_from_the_true_outlines_and_add_coverage(family: str, seed: int) -> None:
    """GIVEN a generated world, its lanes flown with holes near the obstacles and the outlines
    met as echoes WHEN revisits are planned from the plan's end THEN every point of their path
    keeps r_rs from the true obstacles, less half a route cell's diagonal (r_rs at the cells'
    centres) and the echoes' 0.25 m sampling, and flying them covers more of the area."""
    scenario = generate(family, seed)
    spec = scenario.mission_spec()
    obstacles = scenario.world.obstacles
    start = (spec.start_x_m, spec.start_y_m)
    main = plan_coverage(spec.area_points, spec.swath_m, start, spec.overlap, spec.lane_heading_deg)
    cmap = cover_map(spec.area_points, fence_margin_m=2.0)
    for ob in obstacles:
        for p in outline(ob):
            cmap.mark_echo(*p)
            cmap.mark_echo(*p)
    track: list[tuple[float, float]] = []
    for p in polyline([(wp.x_m, wp.y_m) for wp in main.waypoints], 0.5):
        if clearance(obstacles, *p) >= R_RS:
            track.append(p)
        else:
            fly(cmap, track, spec.swath_m)
            track = []
    fly(cmap, track, spec.swath_m)
    before = cmap.covered_fraction()
    end = (main.waypoints[-1].x_m, main.waypoints[-1].y_m)
    geometry = Geometry(R_R, D_S, spec.swath_m, main.lane_spacing_m, main.lane_heading_deg)
    plan = plan_revisits(cmap, end, geometry)
    path = polyline([end, *((wp.x_m, wp.y_m) for wp in plan.waypoints)], SAMPLE_M)
    worst = min(clearance(obstacles, *p) for p in path)
    assert worst >= R_RS - SLACK_M - HALF_DIAGONAL_M - 0.01, f"{family}-{seed}: {worst:.3f} m"
    fly(cmap, path, spec.swath_m)
    if plan.regions:
        assert cmap.covered_fraction() > before, f"{family}-{seed}"
    assert all(u.reason in ("narrow", "fence", "enclosed") for u in plan.unreachable)
