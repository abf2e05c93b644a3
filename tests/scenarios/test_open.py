"""open, a full SIL run: the area of the paper cases with no obstacles (Figure 5b)."""

from __future__ import annotations

from collections.abc import Callable

import pytest
from silrun import SilRun

pytestmark = pytest.mark.slow


def test_an_open_area_is_covered_entirely_along_the_plan(flights: Callable[..., SilRun]) -> None:
    """GIVEN the area with nothing in it
    WHEN flown
    THEN coverage is at least 99.9 %, no waypoint is attempted, and the path is within 1 % of
    the planned boustrophedon length."""
    result = flights("open").report
    assert result["completed"] is True
    assert result["attempted_waypoints"] == []
    assert result["coverage_fraction"] >= 0.999
    planned = result["planned_length_m"]
    assert abs(result["path_length_m"] - planned) <= 0.01 * planned
