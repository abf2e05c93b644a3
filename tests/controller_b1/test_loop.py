"""controller_b1.loop: the shell's helpers (the loop itself: test_control_loop.py)."""

from __future__ import annotations

from controller_b1.config import B1Config
from controller_b1.drivers import MissionSpec
from controller_b1.loop import plan_waypoints
from controller_b1.stats import summary as percentiles


def test_percentiles_are_nearest_rank() -> None:
    values = [float(v) for v in range(1, 101)]
    assert percentiles(values) == {"p50": 50.0, "p99": 99.0, "max": 100.0}
    assert percentiles([]) == {"p50": None, "p99": None, "max": None}


def test_a_target_gives_a_straight_leg_and_an_area_gives_lanes() -> None:
    """GIVEN a 25 m leg and 10 m transit spacing THEN three equal steps end at the target;
    GIVEN a 20 m x 10 m area THEN the plan is lanes (lane ends, inside the area)."""
    leg = plan_waypoints(MissionSpec("leg", (), 0.0, 0.0, 0.0, (0.0, 25.0), 5.0, 0.2), B1Config())
    assert [(w.x_m, round(w.y_m, 6)) for w in leg] == [
        (0.0, 8.333333),
        (0.0, 16.666667),
        (0.0, 25.0),
    ]
    assert [w.kind for w in leg][-1] == "target"
    area = ((0.0, 0.0), (20.0, 0.0), (20.0, 10.0), (0.0, 10.0))
    lanes = plan_waypoints(MissionSpec("area", area, 1.0, 1.0, 0.0, None, 2.0, 0.2), B1Config())
    assert len(lanes) >= 4
    assert all(0.0 <= w.x_m <= 20.0 and 0.0 <= w.y_m <= 10.0 for w in lanes)
