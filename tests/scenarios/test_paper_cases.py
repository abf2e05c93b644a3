"""paper-case1 and paper-case2, full SIL runs: the area sweeps of the paper's Figures 11 and 12."""

from __future__ import annotations

from collections.abc import Callable

import pytest
from silrun import SilRun

pytestmark = pytest.mark.slow

CASES = ("paper-case1", "paper-case2")


@pytest.mark.parametrize("scenario", CASES)
def test_the_area_sweep_completes_covered_and_without_collision(
    flights: Callable[..., SilRun], scenario: str
) -> None:
    """GIVEN the survey area with its obstacle(s) unknown to the planner
    WHEN flown
    THEN the mission completes with 0 collisions and at least 95 % of the free space covered."""
    result = flights(scenario).report
    assert result["completed"] is True
    assert result["collisions"] == 0
    assert result["min_clearance_m"] is not None and result["min_clearance_m"] >= 0.0
    assert result["coverage_fraction"] >= 0.95


def test_the_second_obstacle_changes_the_side_the_first_is_passed_on(
    flights: Callable[..., SilRun],
) -> None:
    """GIVEN the same area and first obstacle in both cases, plus a second obstacle next to it
    in case 2
    WHEN both are flown
    THEN the first obstacle is passed on opposite sides (left/right of its centre, seen along
    the lane in the direction of travel), as the paper observes of Figure 12 against Figure 11."""
    sides = {}
    for scenario in CASES:
        passes = flights(scenario).report["obstacle_passes"]
        assert passes[0] is not None, f"{scenario}: the first obstacle was never avoided"
        sides[scenario] = passes[0]["side"]
    assert sides["paper-case1"] != sides["paper-case2"], sides
