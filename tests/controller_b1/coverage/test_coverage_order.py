"""controller_b1.coverage.order: the cell order and the start corner: each cell finished before
the next, the shortest order, local search above the exhaustive limit, where the path begins."""

from __future__ import annotations

import math
from itertools import pairwise

import pytest
from coverage_cases import U_AREA, Point, RECT_100x40, comb

from controller_b1.coverage import LANE_START, Lane, plan_coverage, planned_length_m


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
