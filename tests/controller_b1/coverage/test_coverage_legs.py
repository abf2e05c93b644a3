"""controller_b1.coverage.legs: point-to-point legs and the planned length."""

from __future__ import annotations

import math
from itertools import pairwise

import pytest
from coverage_cases import RECT_100x40

from controller_b1.coverage import (
    TARGET,
    TRANSIT,
    Waypoint,
    plan_coverage,
    planned_length_m,
    straight_leg,
)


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
