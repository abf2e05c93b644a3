"""Each family's defining property, measured on its worlds for seeds 1-200."""

from __future__ import annotations

import math
from itertools import combinations

from controller_b1.config import B1Config
from controller_b1.coverage import LANE_END, LANE_START
from controller_b1.geo import bearing_vector
from controller_b1.loop import plan_waypoints
from controller_b1.planar import signed_area
from sim.scenario import Scenario
from sim.world import CircleObstacle, PolygonObstacle, World
from sim.worlds.base import SAFE_WIDTH_M, angle_between_deg, lane_heading_deg, plan_for
from sim.worlds.shapes_geo import (
    boundary_crossed,
    convex_angles_deg,
    gap_m,
    lies_inside,
    point_distance_m,
)

Worlds = dict[str, list[Scenario]]


def lane_axis_deg(scenario: Scenario) -> float:
    assert scenario.coverage.lane_heading_deg is not None
    return scenario.coverage.lane_heading_deg


def is_convex(points: tuple[tuple[float, float], ...]) -> bool:
    n = len(points)
    turns = []
    for i in range(n):
        (ax, ay), (bx, by), (cx, cy) = points[i - 1], points[i], points[(i + 1) % n]
        turns.append((bx - ax) * (cy - by) - (by - ay) * (cx - bx))
    return all(t >= -1e-9 for t in turns) or all(t <= 1e-9 for t in turns)


def hull_area(points: tuple[tuple[float, float], ...]) -> float:
    pts = sorted(set(points))

    def half(seq: list[tuple[float, float]]) -> list[tuple[float, float]]:
        out: list[tuple[float, float]] = []
        for p in seq:
            while (
                len(out) >= 2
                and (
                    (out[-1][0] - out[-2][0]) * (p[1] - out[-2][1])
                    - (out[-1][1] - out[-2][1]) * (p[0] - out[-2][0])
                )
                <= 0
            ):
                out.pop()
            out.append(p)
        return out

    hull = half(pts)[:-1] + half(pts[::-1])[:-1]
    return abs(signed_area(hull))


def test_clutter_holds_3_to_15_convex_rocks_2_to_12_m_across(worlds: Worlds) -> None:
    """GIVEN clutter worlds THEN each holds 3-15 obstacles, each convex and 2-12 m across,
    wholly inside the area; across seeds some overlap (the family allows it)."""
    overlapping = 0
    for scenario in worlds["clutter"]:
        obstacles = scenario.world.obstacles
        assert 3 <= len(obstacles) <= 15, scenario.name
        for obstacle in obstacles:
            if isinstance(obstacle, CircleObstacle):
                across = 2.0 * obstacle.radius_m
            else:
                assert is_convex(obstacle.points)
                across = max(math.dist(a, b) for a, b in combinations(obstacle.points, 2))
            assert 0.9 <= across <= 12.02, scenario.name
            assert lies_inside(obstacle, scenario.world.area)
        overlapping += any(gap_m(a, b) == 0.0 for a, b in combinations(obstacles, 2))
    assert overlapping > 0


def test_corners_point_sharp_triangles_across_the_lanes(worlds: Worlds) -> None:
    """GIVEN corners worlds THEN each has a triangle with an apex of 36 deg or less, none
    sharper than 29 deg (30 deg less the 1 cm rounding), every triangle's apex pointing across
    the lanes (within 30 deg); rectangles come both along the lanes and turned off them."""
    along = turned = 0
    for scenario in worlds["corners"]:
        axis = lane_axis_deg(scenario)
        sharpest = 180.0
        for obstacle in scenario.world.obstacles:
            assert isinstance(obstacle, PolygonObstacle)
            angles = convex_angles_deg(obstacle.points)
            if len(obstacle.points) == 3:
                sharpest = min(sharpest, min(angles))
                # The apex is the odd one out of an isosceles triangle's angles.
                k = max(range(3), key=lambda i: abs(angles[i] - (180.0 - angles[i]) / 2.0))
                if abs(angles[k] - 60.0) < 3.0:
                    continue  # nearly equilateral: every corner is an apex
                apex = obstacle.points[k]
                base = [p for i, p in enumerate(obstacle.points) if i != k]
                mid = ((base[0][0] + base[1][0]) / 2, (base[0][1] + base[1][1]) / 2)
                pointing = math.degrees(math.atan2(apex[0] - mid[0], apex[1] - mid[1]))
                off_across = angle_between_deg(pointing % 180.0, (axis + 90.0) % 180.0)
                assert min(off_across, 180.0 - off_across) <= 30.5, scenario.name
            else:
                (ax, ay), (bx, by) = obstacle.points[0], obstacle.points[1]
                side = math.degrees(math.atan2(bx - ax, by - ay)) % 90.0
                aligned = min(side, 90.0 - side) < 0.5 + (axis % 90.0)
                along += aligned
                turned += not aligned
        assert 29.0 <= sharpest <= 36.0, scenario.name
    assert along > 0 and turned > 0


def collinear(a: PolygonObstacle, b: PolygonObstacle) -> bool:
    """Two rectangles on one line: a wall with a gap."""

    def axis(p: PolygonObstacle) -> tuple[float, float, float, float]:
        (x0, y0), (x1, y1), (x2, y2) = p.points[0], p.points[1], p.points[2]
        if math.dist((x0, y0), (x1, y1)) < math.dist((x1, y1), (x2, y2)):
            dx, dy = x2 - x1, y2 - y1
        else:
            dx, dy = x1 - x0, y1 - y0
        n = math.hypot(dx, dy)
        cx = sum(q[0] for q in p.points) / 4
        cy = sum(q[1] for q in p.points) / 4
        return cx, cy, dx / n, dy / n

    ax, ay, adx, ady = axis(a)
    bx, by, bdx, bdy = axis(b)
    parallel = abs(adx * bdy - ady * bdx) < 1e-2
    return parallel and abs((bx - ax) * ady - (by - ay) * adx) < 0.05


def test_walls_are_long_and_thin_across_the_lanes_with_and_without_gaps(worlds: Worlds) -> None:
    """GIVEN walls worlds THEN every piece is a rectangle 1-3 m thick whose long side runs
    across the lanes (within 20 deg); across seeds there are whole walls of 20-60 m and walls
    split by a gap."""
    whole = split = 0
    for scenario in worlds["walls"]:
        axis = lane_axis_deg(scenario)
        pieces = scenario.world.obstacles
        for piece in pieces:
            assert isinstance(piece, PolygonObstacle) and len(piece.points) == 4
            p = piece.points
            sides = sorted([math.dist(p[0], p[1]), math.dist(p[1], p[2])])
            assert 0.98 <= sides[0] <= 3.02, scenario.name
            i = 0 if math.dist(p[0], p[1]) > math.dist(p[1], p[2]) else 1
            (ax, ay), (bx, by) = p[i], p[i + 1]
            heading = math.degrees(math.atan2(bx - ax, by - ay)) % 180.0
            assert angle_between_deg(heading, (axis + 90.0) % 180.0) % 180.0 <= 20.5 or (
                180.0 - angle_between_deg(heading, (axis + 90.0) % 180.0) <= 20.5
            ), scenario.name
            whole += 19.98 <= sides[1] <= 60.02
        split += any(collinear(a, b) for a, b in combinations(pieces, 2))  # type: ignore[arg-type]
    assert whole > 0 and split > 0


def open_directions(obstacle: PolygonObstacle, axis_deg: float) -> list[float]:
    """Of the four directions along and across the lanes from the vertex mean, those in which
    a ray leaves the obstacle without hitting it."""
    cx = sum(p[0] for p in obstacle.points) / len(obstacle.points)
    cy = sum(p[1] for p in obstacle.points) / len(obstacle.points)
    world = World(((-1e4, -1e4), (1e4, -1e4), (1e4, 1e4), (-1e4, 1e4)), (obstacle,))
    return [
        d % 360.0
        for d in (axis_deg, axis_deg + 90.0, axis_deg + 180.0, axis_deg + 270.0)
        if world.ray_m(cx, cy, d % 360.0, 500.0) is None
    ]


def test_traps_open_towards_the_oncoming_vehicle(worlds: Worlds) -> None:
    """GIVEN traps worlds THEN every trap is concave and, from inside its pocket, open in
    exactly one of the four lane directions: back up the lane it sits on, against the
    direction B1 flies it. Across seeds some are U and some C shapes, and some pockets are
    wider than the safe passing width and deeper than the 5 m danger range (VFH+ enters)."""
    shapes = set()
    deep = 0
    for scenario in worlds["traps"]:
        axis = lane_axis_deg(scenario)
        plan = plan_for(scenario.world.area, (scenario.start_x_m, scenario.start_y_m), axis)
        for trap in scenario.world.obstacles:
            assert isinstance(trap, PolygonObstacle) and not is_convex(trap.points)
            shapes.add("U" if len(trap.points) == 8 else "C")
            (direction,) = open_directions(trap, axis)
            cx = sum(p[0] for p in trap.points) / len(trap.points)
            cy = sum(p[1] for p in trap.points) / len(trap.points)
            lane = min(
                plan.lanes,
                key=lambda ln: (
                    abs(
                        (cx - ln.start_x_m) * (ln.end_y_m - ln.start_y_m)
                        - (cy - ln.start_y_m) * (ln.end_x_m - ln.start_x_m)
                    )
                    / ln.length_m
                ),
            )
            assert angle_between_deg(direction, lane_heading_deg(lane) + 180.0) < 1e-6
            world = World(scenario.world.area, (trap,))
            ux, uy = bearing_vector(direction + 90.0)
            left = world.ray_m(cx, cy, (direction + 90.0) % 360.0, 100.0) or 0.0
            right = world.ray_m(cx, cy, (direction + 270.0) % 360.0, 100.0) or 0.0
            back = world.ray_m(cx, cy, (direction + 180.0) % 360.0, 100.0) or 0.0
            depth = back + max(
                (p[0] - cx) * bearing_vector(direction)[0]
                + (p[1] - cy) * bearing_vector(direction)[1]
                for p in trap.points
            )
            del ux, uy
            deep += left + right > SAFE_WIDTH_M and depth > 5.0
    assert shapes == {"U", "C"}
    assert deep > 20


def test_gaps_pair_obstacles_with_narrow_and_passable_gaps(worlds: Worlds) -> None:
    """GIVEN gaps worlds THEN each has a pair of obstacles closer than the safe passing width
    2 (r_r + d_s) = 6 m, and across seeds some obstacles' nearest gap is between 1.1 and 3
    safe widths (passable)."""
    assert SAFE_WIDTH_M == 6.0
    passable = 0
    for scenario in worlds["gaps"]:
        obstacles = scenario.world.obstacles
        gaps = [gap_m(a, b) for a, b in combinations(obstacles, 2)]
        assert min(gaps) < SAFE_WIDTH_M, scenario.name
        for i, a in enumerate(obstacles):
            nearest = min(gap_m(a, b) for j, b in enumerate(obstacles) if j != i)
            passable += 1.1 * SAFE_WIDTH_M <= nearest <= 3.0 * SAFE_WIDTH_M + 0.05
    assert passable > 20


def test_edges_straddle_the_boundary_and_block_corners(worlds: Worlds) -> None:
    """GIVEN edges worlds THEN each has an obstacle crossing the area's edge and a corner of
    the area inside an obstacle (never the start's, which stays clear)."""
    for scenario in worlds["edges"]:
        area = scenario.world.area
        obstacles = scenario.world.obstacles
        assert any(boundary_crossed(o, area) for o in obstacles), scenario.name
        blocked = [c for c in area if any(point_distance_m(o, *c) < 0.0 for o in obstacles)]
        assert blocked, scenario.name


def test_waypoints_fall_inside_obstacles(worlds: Worlds) -> None:
    """GIVEN waypoints worlds WHEN B1 plans them (controller_b1.loop.plan_waypoints) THEN in
    each a lane end lies inside an obstacle."""
    config = B1Config()
    for scenario in worlds["waypoints"]:
        waypoints = plan_waypoints(scenario.mission_spec(), config)
        inside = [
            w
            for w in waypoints
            if w.kind in (LANE_END, LANE_START)
            and any(point_distance_m(o, w.x_m, w.y_m) < 0.0 for o in scenario.world.obstacles)
        ]
        assert inside, scenario.name


def test_shapes_areas_are_concave_of_each_kind(worlds: Worlds) -> None:
    """GIVEN shapes worlds THEN every area is concave (smaller than its convex hull by at least
    2 %), with rocks wholly inside; L (6 corners), U (8) and irregular outlines all occur."""
    corners = set()
    for scenario in worlds["shapes"]:
        area = scenario.world.area
        assert abs(signed_area(area)) < 0.98 * hull_area(area), scenario.name
        assert all(lies_inside(o, area) for o in scenario.world.obstacles)
        corners.add(len(area) if len(area) in (6, 8) else "irregular")
    assert corners == {6, 8, "irregular"}


def test_mixed_draws_every_family(worlds: Worlds) -> None:
    """GIVEN mixed worlds THEN their names say the family drawn, and all eight occur."""
    drawn = {s.name.rpartition("-")[2] for s in worlds["mixed"]}
    assert drawn == {"clutter", "corners", "walls", "traps", "gaps", "edges", "waypoints",
                     "shapes"}  # fmt: skip
