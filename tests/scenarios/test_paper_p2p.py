"""paper-p2p, a full SIL run: the point-to-point leg of the paper's Figures 6 to 10."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest
from silrun import SilRun

from controller_b1.mission import MissionConfig
from sim import load_scenario, report

pytestmark = pytest.mark.slow

LEFT_DEG = -5.0
"""A desired heading below this (drawn in (-180, 180]) is a turn to the left of north."""
ABOUT_NORTH_DEG = 15.0
""""About 0 deg": within this of north."""


@pytest.fixture(scope="module")
def p2p(flights: Callable[..., SilRun]) -> SilRun:
    return flights("paper-p2p")


def first_avoidance(decisions: report.Decisions) -> int:
    steering = [i for i, mode in enumerate(decisions.mode) if mode == "avoiding"]
    assert steering, f"no avoiding decision among {sorted(set(decisions.mode))}"
    return steering[0]


def test_paper_p2p_reaches_its_target_with_no_collision(p2p: SilRun) -> None:
    """GIVEN the point-to-point leg with one obstacle on the line
    WHEN flown
    THEN the mission completes with 0 collisions, the target is not among the attempted
    waypoints (an intermediate one inside the obstacle may be), and the path comes within the
    capture radius of the target."""
    result = p2p.report
    assert result["completed"] is True
    assert result["collisions"] == 0
    target = load_scenario("paper-p2p").target
    assert target is not None
    assert list(target) not in result["attempted_waypoints"]
    trajectory = p2p.trajectory()
    closest_m = float(np.hypot(trajectory.x_m - target[0], trajectory.y_m - target[1]).min())
    assert closest_m <= MissionConfig().capture_radius_m


def test_the_first_avoidance_decision_turns_left(p2p: SilRun) -> None:
    """GIVEN the obstacle centred right of the line WHEN B2 first steers round it THEN its
    desired heading is a left turn from north: in (180, 360) (the paper's 267.5 deg)."""
    decisions = p2p.decisions()
    answer = float(decisions.answer_heading_deg[first_avoidance(decisions)])
    assert 180.0 < answer < 360.0


def test_the_heading_comes_back_through_north_then_turns_right_to_the_target(p2p: SilRun) -> None:
    """GIVEN the run's desired heading per control step from the first avoidance on (drawn in
    (-180, 180] as Figure 9)
    WHEN followed
    THEN it is first left of north, later about 0 again, and after that turns right, at a step
    where the target lies to the right of north from the vehicle."""
    decisions = p2p.decisions()
    trajectory = p2p.trajectory()
    t0 = float(decisions.t_s[first_avoidance(decisions)])
    desired = report.heading_for_plot(trajectory.desired_heading_deg)
    steps = np.flatnonzero((trajectory.t_s >= t0) & np.isfinite(desired))
    left = [i for i in steps if desired[i] < LEFT_DEG]
    assert left, "never turned left"
    north = [i for i in steps if i > left[0] and abs(desired[i]) <= ABOUT_NORTH_DEG]
    assert north, f"never came back to within {ABOUT_NORTH_DEG} deg of north"
    right = [i for i in steps if i > north[0] and desired[i] > -LEFT_DEG]
    assert right, "never turned right after coming back to north"
    target = load_scenario("paper-p2p").target
    assert target is not None
    i = right[0]
    bearing = math.degrees(math.atan2(target[0] - trajectory.x_m[i], target[1] - trajectory.y_m[i]))
    assert 0.0 < bearing < 180.0, f"target bearing {bearing:.1f} deg at step {i}"
