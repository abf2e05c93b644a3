"""controller_b1.coverage.frame: the lane direction, along the longer side by default or as
configured."""

from __future__ import annotations

from itertools import pairwise

import pytest
from coverage_cases import (
    L_AREA,
    U_AREA,
    Point,
    RECT_100x40,
    across_offset_m,
    lane_direction_deg,
    rectangle,
)

from controller_b1.coverage import (
    LANE_END,
    LANE_START,
    TRANSIT,
    default_lane_heading_deg,
    plan_coverage,
)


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
