"""controller_b1.coverage.assemble: the plan as a whole, deterministic and in plain floats."""

from __future__ import annotations

from coverage_cases import U_AREA, RECT_100x40, comb

from controller_b1.coverage import plan_coverage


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
