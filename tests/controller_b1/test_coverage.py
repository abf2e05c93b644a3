"""controller_b1.coverage: lane spacing, the edge rule, coverage of dense point grids, paths that
stay inside the area, the start corner, lane direction, cell order, legs, lengths and errors."""

from __future__ import annotations

import math
import random
from collections.abc import Sequence
from itertools import pairwise

import pytest

from controller_b1.coverage import (
    LANE_END,
    LANE_START,
    TARGET,
    TRANSIT,
    CoveragePlan,
    Lane,
    Waypoint,
    default_lane_heading_deg,
    lane_spacing_m,
    plan_coverage,
    planned_length_m,
    straight_leg,
)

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


def _distance_to_polyline(np: object, pts: object, polyline: Sequence[Point]) -> object:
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
    return float(_distance_to_polyline(np, grid, polyline).max())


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
    return float(_distance_to_polyline(np, outside, ring).max())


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


# ---------------------------------------------------------------------------------------------
# Lane spacing and the edge rule


@pytest.mark.parametrize(
    ("swath_m", "overlap", "expected_m"),
    [(5.0, 0.2, 8.0), (5.0, 0.0, 10.0), (2.5, 0.5, 2.5), (10.0, 0.9, 2.0)],
)
def test_lane_spacing_is_two_one_minus_eta_w(
    swath_m: float, overlap: float, expected_m: float
) -> None:
    """GIVEN a swath w and overlap eta WHEN planning a rectangle THEN the spacing is 2(1 - eta)w
    and adjacent lanes sit exactly that far apart."""
    assert lane_spacing_m(swath_m, overlap) == pytest.approx(expected_m, abs=1e-12)
    plan = plan_coverage(RECT_100x40, swath_m, (0.0, 0.0), overlap=overlap)
    assert plan.lane_spacing_m == pytest.approx(expected_m, abs=1e-12)
    offsets = [lane.start_y_m for lane in plan.lanes]
    assert all(lane.start_y_m == lane.end_y_m for lane in plan.lanes)
    gaps = [b - a for a, b in pairwise(offsets)]
    assert gaps and all(g == pytest.approx(expected_m, abs=1e-9) for g in gaps)


def test_default_overlap_is_the_papers_twenty_percent() -> None:
    """GIVEN no overlap WHEN planning with w = 5 m THEN lanes are 8 m apart (eta = 0.2)."""
    assert plan_coverage(RECT_100x40, 5.0, (0.0, 0.0)).lane_spacing_m == pytest.approx(8.0)


@pytest.mark.parametrize(
    ("depth_m", "lanes"),
    [
        (40.0, 5),
        (41.0, 6),
        (48.0, 6),
        (47.9, 6),
        (48.1, 7),
        (5.0, 1),
        (8.0, 1),
        (8.1, 2),
        (64.0, 8),
    ],
)
def test_lane_count_never_drops_the_partial_strip(depth_m: float, lanes: int) -> None:
    """GIVEN an area depth_m deep across lanes 8 m apart WHEN planning THEN it gets
    ceil(depth / 8) lanes (at least one), centred: both end lanes sit (depth - (n-1) 8) / 2 <= 4 m
    from the edges, so the last partial strip is never dropped."""
    area = [(0.0, 0.0), (100.0, 0.0), (100.0, depth_m), (0.0, depth_m)]
    plan = plan_coverage(area, 5.0, (0.0, 0.0), lane_heading_deg=90.0)
    offsets = sorted(lane.start_y_m for lane in plan.lanes)
    assert len(offsets) == lanes
    edge_m = (depth_m - (lanes - 1) * 8.0) / 2
    assert 0.0 < edge_m <= 4.0
    assert offsets[0] == pytest.approx(edge_m, abs=1e-9)
    assert depth_m - offsets[-1] == pytest.approx(edge_m, abs=1e-9)


def test_area_narrower_than_the_spacing_gets_one_lane_down_its_middle() -> None:
    """GIVEN a 100 m x 3 m strip and lanes 8 m apart WHEN planning THEN one lane runs along the
    middle, end to end, and covers the whole strip."""
    area = [(0.0, 0.0), (100.0, 0.0), (100.0, 3.0), (0.0, 3.0)]
    plan = plan_coverage(area, 5.0, (0.0, 0.0))
    assert len(plan.lanes) == 1
    lane = plan.lanes[0]
    assert (lane.start_x_m, lane.start_y_m, lane.end_x_m, lane.end_y_m) == pytest.approx(
        (0.0, 1.5, 100.0, 1.5)
    )
    assert worst_gap_m(area, path_of(plan), 0.25) <= 1.5 + 1e-9


# ---------------------------------------------------------------------------------------------
# Coverage: every point within w of the path


@pytest.mark.parametrize(
    ("depth_m", "swath_m", "overlap"),
    [(40.0, 5.0, 0.2), (41.0, 5.0, 0.2), (45.5, 5.0, 0.2), (6.0, 5.0, 0.2), (33.3, 3.0, 0.0),
     (50.0, 4.0, 0.5)],
)  # fmt: skip
def test_open_rectangle_is_covered_within_the_spacing_half(
    depth_m: float, swath_m: float, overlap: float
) -> None:
    """GIVEN an axis-aligned rectangle, widths multiple and not of w_t, WHEN planning THEN every
    grid point lies within w_t / 2 = (1 - eta) w <= w of the path."""
    area = [(0.0, 0.0), (90.0, 0.0), (90.0, depth_m), (0.0, depth_m)]
    plan = plan_coverage(area, swath_m, (0.0, 0.0))
    gap = worst_gap_m(area, path_of(plan), 0.25)
    assert gap <= plan.lane_spacing_m / 2 + 1e-9
    assert gap <= swath_m
    assert_inside(area, plan)


@pytest.mark.parametrize("heading_deg", [30.0, 117.0, 200.5])
def test_rotated_rectangle_is_covered_along_its_long_side(heading_deg: float) -> None:
    """GIVEN a 120 m x 45 m rectangle rotated to heading_deg WHEN planning with defaults THEN the
    lanes run along its long side and every grid point lies within w_t / 2 of the path."""
    area = rectangle(60.0, 60.0, 120.0, 45.0, heading_deg)
    plan = plan_coverage(area, 5.0, area[0])
    assert plan.lane_heading_deg == pytest.approx(heading_deg % 180, abs=1e-9)
    assert worst_gap_m(area, path_of(plan), 0.3) <= 4.0 + 1e-6
    assert_inside(area, plan)


@pytest.mark.parametrize(
    ("area", "heading_deg"),
    [
        (RECT_100x40, 30.0),
        (rectangle(60.0, 60.0, 120.0, 45.0, 30.0), 75.0),
        ([(0.0, 0.0), (80.0, 10.0), (30.0, 60.0)], None),
        ([(0.0, 0.0), (80.0, 10.0), (30.0, 60.0)], 5.0),
        ([(0.0, 0.0), (60.0, 0.0), (75.0, 30.0), (60.0, 60.0), (0.0, 60.0), (-15.0, 30.0)], 10.0),
        ([(0.0, 0.0), (120.0, 0.0), (120.0 - 40 * 1.3, 40.0), (40 * 1.3, 40.0)], 90.0),
        ([(0.0, 0.0), (120.0, 0.0), (120.0 - 40 * 1.4, 40.0), (40 * 1.4, 40.0)], 90.0),
    ],
    ids=["rect-oblique", "rotated-rect-oblique", "triangle", "triangle-5deg", "hexagon-10deg",
         "trapezoid-below-threshold", "trapezoid-above-threshold"],
)  # fmt: skip
def test_slanted_edges_are_covered_within_w(area: list[Point], heading_deg: float | None) -> None:
    """GIVEN edges slanted against the lanes WHEN planning THEN every grid point still lies within
    w of the path (boundary runs are flown where the lanes alone would leave a gap) and the path
    stays inside. The trapezoids' sides (1.3 and 1.4 m along per m across) straddle the slope
    4/3 above which a side between two lanes must be flown (w = 5 m, w_t = 8 m)."""
    plan = plan_coverage(area, 5.0, area[0], lane_heading_deg=heading_deg)
    assert worst_gap_m(area, path_of(plan), 0.25) <= 5.0 + 1e-9
    assert_inside(area, plan)


def test_steep_slant_needs_the_boundary_run_and_gets_it() -> None:
    """GIVEN a rectangle swept at 30 deg to its sides WHEN planning THEN the lanes alone would
    leave points farther than w, and the flown path (with its boundary runs) leaves none."""
    plan = plan_coverage(RECT_100x40, 5.0, (0.0, 0.0), lane_heading_deg=30.0)
    np = pytest.importorskip("numpy")
    gx, gy = np.meshgrid(np.arange(0.0, 100.01, 0.5), np.arange(0.0, 40.01, 0.5))
    grid = np.c_[gx.ravel(), gy.ravel()]
    lanes = [[(ln.start_x_m, ln.start_y_m), (ln.end_x_m, ln.end_y_m)] for ln in plan.lanes]
    nearest = np.min([_distance_to_polyline(np, grid, lane) for lane in lanes], axis=0)
    gap_lanes_only = float(nearest.max())
    assert gap_lanes_only > 5.0
    assert any(w.kind == TRANSIT for w in plan.waypoints)
    assert worst_gap_m(RECT_100x40, path_of(plan), 0.25) <= 5.0 + 1e-9


@pytest.mark.parametrize(
    ("area", "heading_deg", "cells"),
    [
        (L_AREA, None, 2),
        (L_AREA, 0.0, 2),
        (L_AREA, 45.0, None),
        (U_AREA, None, 3),
        (U_AREA, 0.0, 3),
        (U_AREA, 20.0, None),
        (comb(5), None, 6),
        (comb(5), 0.0, 9),
        (comb(5), 33.0, None),
    ],
    ids=["L", "L-north", "L-45", "U", "U-north", "U-20", "comb", "comb-north", "comb-33"],
)
def test_concave_areas_are_covered_and_never_left(
    area: list[Point], heading_deg: float | None, cells: int | None
) -> None:
    """GIVEN an L, a U or a comb WHEN planning THEN the area splits into cells, every grid point
    lies within w of the path, and no lane or connecting move leaves the area."""
    plan = plan_coverage(area, 4.0, (0.0, 0.0), lane_heading_deg=heading_deg)
    if cells is not None:
        assert plan.cell_count == cells
    assert worst_gap_m(area, path_of(plan), 0.4) <= 4.0 + 1e-9
    assert_inside(area, plan)


def test_random_star_polygons_are_covered_and_never_left() -> None:
    """GIVEN seeded random star-shaped areas (convex and concave), swaths, overlaps and lane
    headings WHEN planning THEN every grid point lies within w and the path stays inside."""
    seed = 20240611
    rng = random.Random(seed)
    for trial in range(12):
        n = rng.randint(3, 11)
        area = [
            (50 + r * math.cos(a), 50 + r * math.sin(a))
            for k in range(n)
            for a, r in [(2 * math.pi * (k + rng.uniform(-0.4, 0.4)) / n, rng.uniform(10, 45))]
        ]
        swath_m = rng.uniform(2.5, 8.0)
        overlap = rng.choice([0.0, 0.2, 0.5])
        heading = rng.choice([None, rng.uniform(0.0, 360.0)])
        plan = plan_coverage(area, swath_m, (0.0, 0.0), overlap=overlap, lane_heading_deg=heading)
        context = f"seed={seed} trial={trial} area={area} w={swath_m} eta={overlap} h={heading}"
        assert worst_gap_m(area, path_of(plan), 0.5) <= swath_m + 1e-9, context
        assert crossings(area, path_of(plan), 1e-6) == 0, context
        assert worst_excursion_m(area, path_of(plan), 0.5) <= 1e-6, context


# ---------------------------------------------------------------------------------------------
# Waypoints, start corner and direction


def test_waypoints_are_the_lane_end_key_points_in_boustrophedon_order() -> None:
    """GIVEN the 100 m x 40 m rectangle WHEN planning from its south-west corner THEN the
    waypoints are exactly the lane ends (Fig. 5b), alternating east and west, joined along the
    east and west edges."""
    plan = plan_coverage(RECT_100x40, 5.0, (0.0, 0.0))
    expected = []
    for k, y in enumerate([4.0, 12.0, 20.0, 28.0, 36.0]):
        ends = [(0.0, y), (100.0, y)] if k % 2 == 0 else [(100.0, y), (0.0, y)]
        expected += [(*ends[0], LANE_START), (*ends[1], LANE_END)]
    assert [(w.x_m, w.y_m, w.kind) for w in plan.waypoints] == expected
    assert [lane_direction_deg(lane) for lane in plan.lanes] == pytest.approx([90, 270] * 2 + [90])


@pytest.mark.parametrize(
    ("start", "first"),
    [((-3.0, -2.0), (0.0, 4.0)), ((103.0, -1.0), (100.0, 4.0)), ((99.0, 45.0), (100.0, 36.0)),
     ((2.0, 39.0), (0.0, 36.0))],
)  # fmt: skip
def test_start_corner_defaults_to_nearest_the_start_pose(start: Point, first: Point) -> None:
    """GIVEN a start pose near one corner WHEN planning THEN the first waypoint is the lane end
    at that corner."""
    plan = plan_coverage(RECT_100x40, 5.0, start)
    assert plan.waypoints[0].kind == LANE_START
    assert (plan.waypoints[0].x_m, plan.waypoints[0].y_m) == pytest.approx(first)


@pytest.mark.parametrize(
    ("corner", "first"),
    [("sw", (0.0, 4.0)), ("se", (100.0, 4.0)), ("nw", (0.0, 36.0)), ("ne", (100.0, 36.0)),
     ((90.0, 30.0), (100.0, 36.0))],
)  # fmt: skip
def test_start_corner_is_configurable(corner: str | Point, first: Point) -> None:
    """GIVEN a start pose at the south-west WHEN a start corner is named or given as a point
    THEN the path begins at the lane end nearest that corner instead."""
    plan = plan_coverage(RECT_100x40, 5.0, (0.0, 0.0), start_corner=corner)
    assert (plan.waypoints[0].x_m, plan.waypoints[0].y_m) == pytest.approx(first)


@pytest.mark.parametrize(
    ("area", "heading_deg"),
    [(RECT_100x40, 90.0), ([(0.0, 0.0), (30.0, 0.0), (30.0, 100.0), (0.0, 100.0)], 0.0),
     (rectangle(0.0, 0.0, 200.0, 50.0, 30.0), 30.0),
     (rectangle(0.0, 0.0, 200.0, 50.0, 150.0), 150.0),
     ([(0.0, 0.0), (50.0, 0.0), (50.0, 50.0), (0.0, 50.0)], 0.0), (L_AREA, 90.0),
     ([(0.0, 0.0), (30.0, 0.0), (30.0, 70.0), (100.0, 70.0), (100.0, 120.0), (0.0, 120.0)], 0.0),
     (U_AREA, 90.0)],
    ids=["wide", "tall", "rot30", "rot150", "square", "L", "tall-L", "U"],
)  # fmt: skip
def test_default_lanes_run_along_the_longer_side(area: list[Point], heading_deg: float) -> None:
    """GIVEN an area WHEN no lane heading is given THEN the lanes run along the longer side of
    its minimum-area bounding rectangle (a square: the smaller heading, 0)."""
    assert default_lane_heading_deg(area) == pytest.approx(heading_deg, abs=1e-9)
    plan = plan_coverage(area, 5.0, area[0])
    assert plan.lane_heading_deg == pytest.approx(heading_deg, abs=1e-9)
    for lane in plan.lanes:
        if lane.length_m > 1e-6:
            assert lane_direction_deg(lane) % 180 == pytest.approx(heading_deg, abs=1e-6)


@pytest.mark.parametrize(("requested", "reported"), [(45.0, 45.0), (225.0, 45.0), (270.0, 90.0),
                                                     (-30.0, 150.0), (0.0, 0.0)])  # fmt: skip
def test_lane_direction_is_configurable(requested: float, reported: float) -> None:
    """GIVEN a lane heading WHEN planning THEN every lane runs along it or its reciprocal, lanes
    alternate direction, adjacent parallel lanes are w_t apart, and the plan reports the heading
    in [0, 180)."""
    plan = plan_coverage(RECT_100x40, 5.0, (0.0, 0.0), lane_heading_deg=requested)
    assert plan.lane_heading_deg == pytest.approx(reported)
    directions = [lane_direction_deg(lane) for lane in plan.lanes if lane.length_m > 1e-6]
    assert all(
        min(abs(d - reported), abs(d - reported - 180), abs(d - reported + 180)) < 1e-6
        for d in directions
    )
    offsets = [across_offset_m(lane, reported) for lane in plan.lanes]
    gaps = [abs(b - a) for a, b in pairwise(offsets)]
    assert all(g == pytest.approx(8.0, abs=1e-9) for g in gaps)
    kinds = [w.kind for w in plan.waypoints if w.kind != TRANSIT]
    assert kinds == [LANE_START, LANE_END] * len(plan.lanes)


def test_cells_are_each_finished_before_the_next_and_the_comb_is_flown_tooth_by_tooth() -> None:
    """GIVEN a five-tooth comb and a start at its south-west corner WHEN planning THEN the base is
    flown first, then the teeth in order from one end to the other, each cell once."""
    area = comb(5)
    plan = plan_coverage(area, 5.0, (0.0, 0.0))
    order: list[int] = []
    for lane in plan.lanes:
        if not order or order[-1] != lane.cell:
            order.append(lane.cell)
    assert sorted(order) == list(range(plan.cell_count))
    centres = []
    for cell in order:
        xs = [x for ln in plan.lanes if ln.cell == cell for x in (ln.start_x_m, ln.end_x_m)]
        centres.append((min(xs) + max(xs)) / 2)
    assert centres[0] == pytest.approx(45.0)  # the base spans the whole comb
    teeth = centres[1:]
    assert teeth in (sorted(teeth), sorted(teeth, reverse=True))


def test_u_cells_are_ordered_for_the_shortest_path() -> None:
    """GIVEN the U from its south-west corner (base lanes end at (60, 18)) WHEN planning THEN the
    base, then the east arm entered at its far corner (40, 47), then the west arm at (20, 23).
    Moves between cells: |(60,18)-(40,47)| + 3 + 20 + 3 = 61.23 m, shorter than entering the east
    arm at its near corner (5 + |(60,47)-(40,20)| + 20 + 3 = 61.60 m)."""
    plan = plan_coverage(U_AREA, 5.0, (0.0, 0.0))
    by_cell: dict[int, list[Lane]] = {}
    for lane in plan.lanes:
        by_cell.setdefault(lane.cell, []).append(lane)
    order = list(by_cell)
    firsts = [(by_cell[c][0].start_x_m, by_cell[c][0].start_y_m) for c in order]
    assert firsts == [(0.0, 2.0), (40.0, 47.0), (20.0, 23.0)]
    lanes_m = sum(lane.length_m for lane in plan.lanes)
    joins_m = 2 * 8.0 + 3 * 8.0 + 3 * 8.0
    moves_m = planned_length_m(plan.waypoints, (0.0, 2.0)) - lanes_m - joins_m
    assert moves_m == pytest.approx(math.hypot(20.0, 29.0) + 26.0, abs=1e-9)


def test_many_cells_are_ordered_by_local_search() -> None:
    """GIVEN the comb swept north-south (9 cells, above the exhaustive limit) WHEN planning from
    its south-west corner THEN the cells are flown west to east, each entered where the last
    ended: every move between cells is the 2 m step to the next cell's first lane."""
    plan = plan_coverage(comb(5), 5.0, (0.0, 0.0), lane_heading_deg=0.0)
    assert plan.cell_count == 9
    starts = {}
    for lane in plan.lanes:
        starts.setdefault(lane.cell, lane.start_x_m)
    assert list(starts.values()) == sorted(starts.values())
    moves = [
        math.hypot(b.start_x_m - a.end_x_m, b.start_y_m - a.end_y_m)
        for a, b in pairwise(plan.lanes)
        if a.cell != b.cell
    ]
    assert moves == pytest.approx([2.0] * 8)


def test_moves_between_cells_are_short() -> None:
    """GIVEN the comb WHEN planning THEN each move between cells stays within its own tooth and
    the neighbouring one: no move is longer than the tooth height plus a tooth pitch."""
    area = comb(5)
    plan = plan_coverage(area, 5.0, (0.0, 0.0))
    waypoints = plan.waypoints
    longest = 0.0
    index = 0
    while index < len(waypoints):
        if waypoints[index].kind == LANE_END:
            nxt = index + 1
            while nxt < len(waypoints) and waypoints[nxt].kind == TRANSIT:
                nxt += 1
            if nxt < len(waypoints):
                legs = waypoints[index : nxt + 1]
                longest = max(longest, planned_length_m(legs[1:], (legs[0].x_m, legs[0].y_m)))
            index = nxt
        else:
            index += 1
    assert longest <= 60.0 + 20.0


def test_point_to_point_leg_has_evenly_spaced_intermediate_waypoints() -> None:
    """GIVEN a 70 m leg north WHEN cut at 10 m THEN 6 transit waypoints every 10 m, then the
    target, and no waypoint at the start."""
    leg = straight_leg((20.0, 5.0), (20.0, 75.0), 10.0)
    assert [w.kind for w in leg] == [TRANSIT] * 6 + [TARGET]
    assert [w.x_m for w in leg] == pytest.approx([20.0] * 7)
    assert [w.y_m for w in leg] == pytest.approx([15.0 + 10 * k for k in range(7)])


def test_point_to_point_leg_uses_equal_steps_no_longer_than_the_spacing() -> None:
    """GIVEN a 25 m diagonal leg and 10 m spacing WHEN cut THEN three equal steps of 8.33 m, the
    target last; a leg shorter than the spacing is the target alone; so is a zero leg."""
    leg = straight_leg((0.0, 0.0), (15.0, 20.0), 10.0)
    steps = [math.hypot(b.x_m - a.x_m, b.y_m - a.y_m) for a, b in pairwise(leg)]
    assert len(leg) == 3
    assert steps == pytest.approx([25 / 3] * 2)
    assert math.hypot(leg[0].x_m, leg[0].y_m) == pytest.approx(25 / 3)
    assert leg[-1] == Waypoint(15.0, 20.0, TARGET)
    assert straight_leg((0.0, 0.0), (3.0, 4.0)) == (Waypoint(3.0, 4.0, TARGET),)
    assert straight_leg((1.0, 1.0), (1.0, 1.0)) == (Waypoint(1.0, 1.0, TARGET),)


def test_default_leg_spacing_is_ten_metres() -> None:
    """GIVEN a 40 m leg WHEN cut with the default spacing THEN steps of 10 m."""
    assert len(straight_leg((0.0, 0.0), (40.0, 0.0))) == 4


def test_planned_length_runs_from_the_start_through_every_waypoint() -> None:
    """GIVEN a start and waypoints WHEN measuring THEN the polyline length from the start; for the
    rectangle plan from (0, 0): 4 m to the first lane, 5 lanes of 100 m, 4 joins of 8 m."""
    waypoints = [Waypoint(3.0, 4.0, TRANSIT), Waypoint(3.0, 10.0, TARGET)]
    assert planned_length_m(waypoints, (0.0, 0.0)) == pytest.approx(11.0)
    assert planned_length_m([], (1.0, 2.0)) == 0.0
    plan = plan_coverage(RECT_100x40, 5.0, (0.0, 0.0))
    assert planned_length_m(plan.waypoints, (0.0, 0.0)) == pytest.approx(4 + 500 + 32)


def test_output_is_deterministic_and_plain_floats() -> None:
    """GIVEN the same inputs twice WHEN planning THEN identical plans, with plain float fields."""
    for area in (RECT_100x40, U_AREA, comb(5)):
        first = plan_coverage(area, 4.0, (1.0, 1.0), lane_heading_deg=None)
        assert first == plan_coverage(area, 4.0, (1.0, 1.0), lane_heading_deg=None)
        assert all(type(w.x_m) is float and type(w.y_m) is float for w in first.waypoints)
        assert all(
            type(v) is float
            for lane in first.lanes
            for v in (lane.start_x_m, lane.start_y_m, lane.end_x_m, lane.end_y_m)
        )
        assert type(first.lane_spacing_m) is float and type(first.lane_heading_deg) is float


def test_orientation_and_a_repeated_closing_point_do_not_matter() -> None:
    """GIVEN the area clockwise, counter-clockwise, and closed with its first point again WHEN
    planning THEN the same plan."""
    reference = plan_coverage(U_AREA, 5.0, (0.0, 0.0))
    assert plan_coverage(U_AREA[::-1], 5.0, (0.0, 0.0)) == reference
    assert plan_coverage([*U_AREA, U_AREA[0]], 5.0, (0.0, 0.0)) == reference


def test_integer_input_is_accepted() -> None:
    """GIVEN integer coordinates and swath WHEN planning THEN floats out, as with float input."""
    plan = plan_coverage([(0, 0), (100, 0), (100, 40), (0, 40)], 5, (0, 0))
    assert plan == plan_coverage(RECT_100x40, 5.0, (0.0, 0.0))


# ---------------------------------------------------------------------------------------------
# Errors


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"area_points": [(0, 0), (1, 0)]}, "area_points: needs at least 3 distinct points, got 2"),
        ({"area_points": [(0, 0), (1, 0), (1, 0), (0, 0)]},
         "area_points: needs at least 3 distinct points, got 2"),
        ({"area_points": [(0, 0), (1, 1), (2, 2)]}, "area_points: the polygon has zero area"),
        ({"area_points": [(0, 0), (10, 10), (10, 0), (0, 8)]},
         "area_points: self-intersecting (edge 0 meets edge 2)"),
        ({"area_points": [(0, 0), (10, 0), (10, 10), (5, 0), (0, 10)]},
         "area_points: self-intersecting (edge 0 meets edge 2)"),
        ({"area_points": [(0, 0), (10, 0), (10, 10), (10, 5), (0, 10)]},
         "area_points: self-intersecting (edge 1 meets edge 2)"),
        ({"area_points": [(0, 0), (10, float("nan")), (0, 10)]},
         "area_points: must be a pair of finite numbers, got (10, nan)"),
        ({"area_points": [(0, 0, 1), (10, 0), (0, 10)]},
         "area_points: must be a pair of finite numbers, got (0, 0, 1)"),
        ({"swath_m": 0.0}, "swath_m: must be a finite number > 0, got 0.0"),
        ({"swath_m": -5.0}, "swath_m: must be a finite number > 0, got -5.0"),
        ({"swath_m": float("inf")}, "swath_m: must be a finite number > 0, got inf"),
        ({"overlap": 1.0}, "overlap: must be in [0, 1), got 1.0"),
        ({"overlap": -0.01}, "overlap: must be in [0, 1), got -0.01"),
        ({"overlap": float("nan")}, "overlap: must be in [0, 1), got nan"),
        ({"lane_heading_deg": float("nan")}, "lane_heading_deg: must be a finite number, got nan"),
        ({"start": (0.0,)}, "start: must be a pair of finite numbers, got (0.0,)"),
        ({"start_corner": "north"},
         "start_corner: must be one of sw, se, nw, ne or a point, got 'north'"),
        ({"start_corner": (1.0, "x")},
         "start_corner: must be a pair of finite numbers, got (1.0, 'x')"),
    ],
)  # fmt: skip
def test_bad_input_raises_value_error_naming_the_argument(
    kwargs: dict[str, object], message: str
) -> None:
    """GIVEN one bad argument WHEN planning THEN ValueError with a message naming it."""
    arguments: dict[str, object] = {"area_points": RECT_100x40, "swath_m": 5.0, "start": (0, 0)}
    arguments.update(kwargs)
    with pytest.raises(ValueError) as raised:
        plan_coverage(**arguments)  # type: ignore[arg-type]
    assert str(raised.value) == message


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (((0, 0), (1, 1), 0.0), "spacing_m: must be a finite number > 0, got 0.0"),
        (((0, 0), (1, 1), float("nan")), "spacing_m: must be a finite number > 0, got nan"),
        (((0, 0), (1,), 10.0), "target: must be a pair of finite numbers, got (1,)"),
        ((None, (1, 1), 10.0), "start: must be a pair of finite numbers, got None"),
    ],
)
def test_bad_leg_input_raises_value_error_naming_the_argument(
    args: tuple[object, object, float], message: str
) -> None:
    """GIVEN a bad leg argument WHEN cutting the leg THEN ValueError naming it."""
    with pytest.raises(ValueError) as raised:
        straight_leg(*args)  # type: ignore[arg-type]
    assert str(raised.value) == message


def test_lane_spacing_rejects_bad_swath_and_overlap() -> None:
    """GIVEN a bad swath or overlap WHEN computing w_t THEN ValueError naming the argument."""
    with pytest.raises(ValueError, match=r"^swath_m: must be a finite number > 0, got -1$"):
        lane_spacing_m(-1, 0.2)
    with pytest.raises(ValueError, match=r"^overlap: must be in \[0, 1\), got 1$"):
        lane_spacing_m(5.0, 1)
