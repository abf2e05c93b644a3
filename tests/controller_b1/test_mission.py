"""controller_b1.mission: sequencing, attempted waypoints, guidance target."""

from __future__ import annotations

import math

import pytest

from controller_b1.mission import Mission, MissionConfig


def _mission(**config: float) -> Mission:
    return Mission(((0.0, 10.0), (10.0, 10.0)), (0.0, 0.0), 0.8, MissionConfig(**config))


def test_waypoints_are_reached_inside_the_capture_radius_only() -> None:
    mission = _mission(capture_radius_m=0.5)
    assert mission.update(1.0, 0.0, 9.49) is None
    assert mission.update(2.0, 0.0, 9.5) == "reached"
    assert mission.current == (10.0, 10.0)
    assert mission.update(3.0, 10.0, 10.0) == "reached"
    assert mission.done and mission.progress.reached == (0, 1)


def test_a_leg_over_its_budget_is_attempted_and_the_mission_goes_on() -> None:
    mission = _mission(leg_time_factor=2.0, leg_time_slack_s=10.0)
    budget = 2.0 * 10.0 / 0.8 + 10.0
    assert mission.leg_budget_s() == pytest.approx(budget)
    assert mission.update(budget - 0.1, 0.0, 2.0) is None
    assert mission.update(budget + 0.1, 0.0, 2.0) == "attempted"
    assert mission.progress.attempted == (0,)
    # The next leg starts where the vehicle gave up, not at the unreached waypoint.
    assert mission.progress.leg_from == (0.0, 2.0)
    # Where the leg was to end is kept as a stall, until the next leg ends.
    assert mission.stalled_at == (0.0, 10.0)
    assert mission.update(budget + 1.0, 10.0, 10.0) == "reached"
    assert mission.stalled_at is None


def test_the_guidance_target_runs_ahead_on_the_leg_and_stops_at_its_end() -> None:
    mission = _mission(lookahead_m=4.0)
    assert mission.guidance_target(3.0, 2.0) == pytest.approx((0.0, 6.0))
    assert mission.guidance_target(0.0, 7.0) == (0.0, 10.0)


def test_a_waypoint_against_a_sensed_obstacle_is_unreachable() -> None:
    """GIVEN a clearance r_rs = 3 m WHEN an echo lands 2.9 m from the current waypoint THEN the
    waypoint is unreachable once a second echo confirms it; an echo 3.4 m away does not make it
    so, confirmed or not."""
    mission = Mission(
        ((0.0, 10.0), (10.0, 10.0)), (0.0, 0.0), 0.8, MissionConfig(), clearance_m=3.0
    )
    assert not mission.note_echo(0.0, 13.4)
    assert not mission.note_echo(0.1, 13.4)
    assert not mission.current_unreachable()
    assert not mission.note_echo(2.7, 10.0)  # one echo: it could be spurious
    assert not mission.current_unreachable()
    assert mission.note_echo(2.7, 10.1)
    assert mission.current_unreachable()
    mission.attempt_current(5.0, 0.0, 5.0)
    assert not mission.current_unreachable()  # the next waypoint is clear of both echoes


def test_an_echo_beyond_the_waypoint_by_r_rs_is_beyond_the_leg_end() -> None:
    """GIVEN r_rs = 3 m and the vehicle at (0, 6) bound for the waypoint (0, 10) THEN a rock
    3.5 m past the waypoint, 3.2 m past it and 1 m aside, or 3.5 m aside level with it lies
    beyond the leg's end (the leg comes nearest to it at the waypoint); one 2.9 m past it, or
    one beside the leg short of the waypoint, does not."""
    mission = Mission(
        ((0.0, 10.0), (10.0, 10.0)), (0.0, 0.0), 0.8, MissionConfig(), clearance_m=3.0
    )
    assert mission.beyond_leg_end(0.0, 6.0, (0.0, 13.5))
    assert mission.beyond_leg_end(0.0, 6.0, (1.0, 13.2))
    assert not mission.beyond_leg_end(0.0, 6.0, (0.0, 12.9))
    assert mission.beyond_leg_end(0.0, 6.0, (3.5, 10.0))
    assert not mission.beyond_leg_end(0.0, 6.0, (3.5, 8.0))
    mission.attempt_current(5.0, 0.0, 6.0)
    # The next leg runs east: the same rock is now beside it, not beyond its end.
    assert not mission.beyond_leg_end(0.0, 10.0, (0.0, 13.5))
    # A pass-through waypoint is flown past, towards whatever lies beyond it.
    through = Mission(
        ((0.0, 10.0), (0.0, 20.0)),
        (0.0, 0.0),
        0.8,
        MissionConfig(),
        clearance_m=3.0,
        pass_through=(True, False),
    )
    assert not through.beyond_leg_end(0.0, 6.0, (0.0, 13.5))


def test_a_lane_whose_end_lies_against_an_obstacle_is_flown_up_to_r_rs_short_of_it() -> None:
    """GIVEN a lane from (0, 0) to (0, 10) and a rock confirmed at (0, 11), 1 m past its end,
    with r_rs = 3 m WHEN the waypoint is found against it THEN the leg ends 2 m short, at
    (0, 8), the first point back along the lane 3 m clear of the rock: the guidance target
    stops there, and reaching it attempts the waypoint (it was not reached) and starts the
    next leg from the waypoint, on whose line the vehicle rejoins. Once the vehicle is past
    that point, there is nothing to shorten."""
    mission = Mission(
        ((0.0, 10.0), (10.0, 10.0)), (0.0, 0.0), 0.8, MissionConfig(), clearance_m=3.0
    )
    mission.note_echo(0.0, 11.0)
    assert mission.note_echo(0.05, 11.0)
    assert mission.shorten_current(0.0, 1.0) == pytest.approx(2.0)
    assert mission.current == pytest.approx((0.0, 8.0))
    assert not mission.current_unreachable()
    assert mission.guidance_target(0.0, 4.5) == pytest.approx((0.0, 8.0))
    assert mission.update(10.0, 0.0, 7.4) is None
    assert mission.update(10.0, 0.0, 7.6) == "attempted"
    assert mission.progress.attempted == (0,)
    assert mission.progress.leg_from == (0.0, 10.0)
    assert mission.stalled_at is None  # given up for the rock, not for the time
    assert mission.current == (10.0, 10.0)
    # From (0, 7.6) the target runs along y = 10, past the rock (r_rs from it), not to (10, 10).
    assert mission.guidance_target(0.0, 7.6) == pytest.approx((4.0, 10.0))
    late = Mission(((0.0, 10.0),), (0.0, 0.0), 0.8, MissionConfig(), clearance_m=3.0)
    late.note_echo(0.0, 11.0)
    late.note_echo(0.05, 11.0)
    assert late.shorten_current(0.0, 7.8) is None


def test_holding_does_not_use_up_the_leg_budget() -> None:
    mission = _mission(leg_time_factor=2.0, leg_time_slack_s=10.0)
    budget = mission.leg_budget_s()
    mission.pause(100.0)
    assert mission.update(budget + 50.0, 0.0, 2.0) is None
    assert mission.update(budget + 100.1, 0.0, 2.0) == "attempted"


def test_a_waypoint_blocked_for_long_is_attempted_and_a_heading_restarts_the_wait() -> None:
    """GIVEN a leg with a long budget WHEN B2 has answered blocked for longer than
    ``blocked_attempt_s`` without a break THEN the waypoint is attempted; an answer with a
    heading in between starts the wait again, and the next leg starts unblocked."""
    mission = _mission(leg_time_slack_s=10_000.0, blocked_attempt_s=600.0)
    mission.note_blocked(100.0, True)
    assert mission.update(650.0, 0.0, 2.0) is None
    mission.note_blocked(650.0, False)
    mission.note_blocked(660.0, True)
    assert mission.update(1250.0, 0.0, 2.0) is None
    assert mission.update(1260.1, 0.0, 2.0) == "attempted"
    assert mission.progress.attempted == (0,)
    mission.note_blocked(1260.2, True)
    assert mission.update(1800.0, 0.0, 2.0) is None


def test_blocked_attempt_zero_keeps_the_paper_rule_of_waiting_out_the_budget() -> None:
    mission = _mission(leg_time_slack_s=10_000.0, blocked_attempt_s=0.0)
    mission.note_blocked(0.0, True)
    assert mission.update(5000.0, 0.0, 2.0) is None


def test_a_pass_through_waypoint_counts_once_the_vehicle_is_beyond_it() -> None:
    """GIVEN the intermediate point (0, 10) of a leg from (0, 0) WHEN the vehicle detours 6 m to
    the side THEN the point counts as reached once the vehicle is beyond y = 10, not before."""
    mission = Mission(
        ((0.0, 10.0), (0.0, 20.0)), (0.0, 0.0), 0.8, MissionConfig(), pass_through=(True, False)
    )
    assert mission.update(1.0, -6.0, 9.9) is None
    assert mission.update(2.0, -6.0, 10.0) == "reached"
    assert mission.update(3.0, 3.0, 20.5) is None  # the last one must really be reached


def test_the_guidance_target_jumps_past_an_obstacle_on_the_lane() -> None:
    """GIVEN a lane north along x = 0 with a confirmed obstacle on it at y = 10 WHEN the vehicle
    is at y = 5 THEN the target is the first lane point r_rs = 3 m clear of it, beyond it."""
    mission = Mission(((0.0, 40.0),), (0.0, 0.0), 0.8, MissionConfig(), clearance_m=3.0)
    assert mission.guidance_target(0.0, 5.0) == pytest.approx((0.0, 9.0))
    for x in (-0.4, 0.0, 0.4):
        mission.note_echo(x, 10.2)
        mission.note_echo(x, 10.3)
    x, y = mission.guidance_target(0.0, 5.0)
    assert x == pytest.approx(0.0) and 13.0 <= y <= 14.0
    assert mission.guidance_target(0.0, 20.0) == pytest.approx((0.0, 24.0))  # past it: normal


def _cup_top_on_the_lane(*waypoints: tuple[float, float]) -> Mission:
    """A lane north along x = 0 and a confirmed obstacle across it at y = 10.2."""
    mission = Mission(waypoints, (0.0, 0.0), 0.8, MissionConfig(), clearance_m=3.0)
    for x in (-0.4, 0.0, 0.4):
        mission.note_echo(x, 10.2)
        mission.note_echo(x, 10.3)
    return mission


def test_a_target_that_b2_finds_no_way_to_jumps_past_the_obstacle_and_stays_there() -> None:
    """GIVEN a confirmed obstacle across the lane at y = 10.2, r_rs = 3 m, and the vehicle at
    y = 3, whose look-ahead point y = 7 is still 3.2 m clear of it WHEN B2 finds no way THEN
    the target jumps to the first lane point r_rs clear beyond the obstacle, and stays there
    when the vehicle backs away south (the shuttle it breaks)."""
    mission = _cup_top_on_the_lane((0.0, 40.0))
    assert mission.guidance_target(0.0, 3.0) == pytest.approx((0.0, 7.0))
    past = mission.pass_obstacle(10.0, 0.0, 3.0)
    assert past is not None and 13.3 <= past <= 14.0
    for y in (3.0, 0.5):
        x, target_y = mission.guidance_target(0.0, y)
        assert x == pytest.approx(0.0) and target_y == pytest.approx(past)
    assert mission.guidance_target(0.0, 20.0) == pytest.approx((0.0, 24.0))  # past it: normal


def test_a_second_blocked_answer_does_not_jump_past_the_next_obstacle_too() -> None:
    """GIVEN a second obstacle on the lane at y = 20, 17 m beyond the vehicle WHEN B2 answers
    blocked again after the jump THEN the target stays beyond the first: the next one is out
    of reach (look-ahead plus r_rs from the vehicle, not from the jump)."""
    mission = _cup_top_on_the_lane((0.0, 40.0))
    for x in (-0.4, 0.0, 0.4):
        mission.note_echo(x, 20.0)
        mission.note_echo(x, 20.1)
    past = mission.pass_obstacle(10.0, 0.0, 3.0)
    assert past is not None and past < 17.0
    assert mission.pass_obstacle(20.0, 0.0, 3.0) is None
    assert mission.guidance_target(0.0, 3.0)[1] == pytest.approx(past)


def test_the_jump_leaves_the_rest_of_the_leg_its_budget() -> None:
    """GIVEN a 40 m leg (budget 4 x 40 / 0.8 + 240 = 440 s) 400 s old WHEN the target jumps
    past the obstacle with the vehicle 37 m from the waypoint THEN the leg has the 425 s the
    rest of it is worth, not the 40 s that the time in the cup left."""
    mission = _cup_top_on_the_lane((0.0, 40.0))
    assert mission.pass_obstacle(400.0, 0.0, 3.0) is not None
    assert mission.update(824.0, -6.0, 10.0) is None
    assert mission.update(826.0, -6.0, 10.0) == "attempted"


def test_no_jump_without_an_obstacle_in_reach_or_with_one_against_the_waypoint() -> None:
    """GIVEN the same obstacle WHEN the vehicle is at y = 0, 10.2 m short of it (beyond the
    look-ahead plus r_rs), or the waypoint lies at y = 12, within the obstacle's clearance
    THEN there is nothing to jump to and the target stays the pure-pursuit point."""
    far = _cup_top_on_the_lane((0.0, 40.0))
    assert far.pass_obstacle(10.0, 0.0, 0.0) is None
    assert far.guidance_target(0.0, 0.0) == pytest.approx((0.0, 4.0))
    short = _cup_top_on_the_lane((0.0, 12.0))
    assert short.pass_obstacle(10.0, 0.0, 3.0) is None
    assert short.guidance_target(0.0, 3.0) == pytest.approx((0.0, 7.0))


def test_a_new_leg_forgets_the_jump() -> None:
    mission = _cup_top_on_the_lane((0.0, 40.0), (10.0, 40.0))
    assert mission.pass_obstacle(10.0, 0.0, 3.0) is not None
    assert mission.update(1.0, 0.0, 40.0) == "reached"
    assert mission.guidance_target(2.0, 40.0) == pytest.approx((6.0, 40.0))


def _fly_lane_in_a_cross_current(gain: float) -> float:
    """A point vehicle at 0.8 m/s heading for the guidance target, set east by 0.1 m/s, along a
    lane north: its cross-track error after 300 m."""
    mission = Mission(
        ((0.0, 1000.0),), (0.0, 0.0), 0.8, MissionConfig(lane_integral_gain=gain), clearance_m=3.0
    )
    x, y, dt = 0.0, 0.0, 0.1
    for k in range(3750):
        mission.track(k * dt, x, y, on_lane=True)
        tx, ty = mission.guidance_target(x, y)
        course = math.atan2(tx - x, ty - y)
        x += (0.8 * math.sin(course) + 0.1) * dt
        y += 0.8 * math.cos(course) * dt
    return mission.cross_track_m(x, y)


def test_ilos_cancels_a_steady_cross_current_that_pure_pursuit_leaves() -> None:
    """Pure pursuit settles beside the lane at lookahead x tan(drift) (4 m x 0.125 = 0.5 m, to the
    right of a lane north under an east current); ILOS brings it back onto the line."""
    assert _fly_lane_in_a_cross_current(0.0) == pytest.approx(-0.5, abs=0.03)
    assert abs(_fly_lane_in_a_cross_current(1.0)) < 0.02


def test_the_guidance_target_without_steering_lies_on_the_leg() -> None:
    """GIVEN ILOS's integral pushing the target right of a lane north WHEN asked without
    steering (an escape's goal) THEN the point lies on the leg itself, as far along."""
    mission = Mission(((0.0, 100.0),), (0.0, 0.0), 0.8, MissionConfig())
    mission.track(0.0, -1.0, 10.0, on_lane=True)
    mission.track(10.0, -1.0, 10.0, on_lane=True)
    steered = mission.guidance_target(-1.0, 10.0)
    assert steered[0] > 0.0
    assert mission.guidance_target(-1.0, 10.0, steer=False) == (0.0, steered[1])


def test_the_lane_integral_holds_while_avoiding_and_restarts_on_a_new_leg() -> None:
    mission = Mission(((0.0, 100.0), (8.0, 100.0)), (0.0, 0.0), 0.8, MissionConfig())
    mission.track(0.0, -1.0, 10.0, on_lane=True)
    mission.track(10.0, -1.0, 10.0, on_lane=True)
    offset = mission.lane_offset_m
    assert offset > 0.0  # left of a lane north: the target moves right
    mission.track(20.0, -1.5, 12.0, on_lane=False)
    assert mission.lane_offset_m == offset
    mission.update(30.0, 0.0, 100.0)  # waypoint 0 reached
    assert mission.lane_offset_m == 0.0
