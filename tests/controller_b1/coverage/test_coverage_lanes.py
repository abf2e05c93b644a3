"""controller_b1.coverage.lanes: lane spacing, the edge rule, coverage within w of the path,
the boundary excursions, and the boustrophedon key points of one cell."""

from __future__ import annotations

from itertools import pairwise

import pytest
from coverage_cases import (
    Point,
    RECT_100x40,
    assert_inside,
    distance_to_polyline,
    lane_direction_deg,
    path_of,
    rectangle,
    worst_gap_m,
)

from controller_b1.coverage import LANE_END, LANE_START, TRANSIT, lane_spacing_m, plan_coverage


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
    nearest = np.min([distance_to_polyline(np, grid, lane) for lane in lanes], axis=0)
    gap_lanes_only = float(nearest.max())
    assert gap_lanes_only > 5.0
    assert any(w.kind == TRANSIT for w in plan.waypoints)
    assert worst_gap_m(RECT_100x40, path_of(plan), 0.25) <= 5.0 + 1e-9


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
