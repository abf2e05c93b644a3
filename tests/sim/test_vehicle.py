"""AUH kinematics: speed, acceleration and yaw-rate limits, turning on the spot, drift."""

from __future__ import annotations

import itertools
import math
import statistics

import pytest

from controller_b1.drivers import Vehicle
from sim.geometry import signed_diff_deg
from sim.vehicle import Kinematics, SimVehicle, VehicleConfig, damping_ratio, kinematics_step

STEP_S = 0.02


def run(vehicle: SimVehicle, seconds: float) -> list[Kinematics]:
    """Step the vehicle for ``seconds`` at the backend's default step; the states after each."""
    states = []
    start = vehicle.state().t_s
    for k in range(1, round(seconds / STEP_S) + 1):
        states.append(vehicle.step(STEP_S, start + k * STEP_S))
    return states


def test_implements_the_vehicle_interface_with_table1_defaults() -> None:
    """GIVEN the default configuration
    WHEN a vehicle is built
    THEN it is a controller_b1 Vehicle with Table 1's 0.8 m/s and 1 m radius, 30 deg/s yaw."""
    vehicle = SimVehicle(VehicleConfig(), 0.0, 0.0, 0.0)
    assert isinstance(vehicle, Vehicle)
    assert (vehicle.max_speed_mps, vehicle.radius_m, vehicle.max_yaw_rate_dps) == (0.8, 1.0, 30.0)


def test_speed_and_acceleration_limits() -> None:
    """GIVEN a vehicle at rest heading east, commanded to 2 m/s
    WHEN it runs for 10 s
    THEN speed never exceeds 0.8 m/s, rises by at most 0.2 m/s^2 (0.4 m/s at 2 s), reaches 0.8
    at 4 s, and the distance is the trapezoid's 1.6 m + 6 s * 0.8 m/s = 6.4 m."""
    vehicle = SimVehicle(VehicleConfig(), 0.0, 0.0, 90.0)
    vehicle.command(2.0, 90.0)
    states = run(vehicle, 10.0)
    speeds = [0.0] + [s.speed_mps for s in states]
    assert max(speeds) == pytest.approx(0.8)
    assert max(speeds) <= 0.8
    assert all(b - a <= 0.2 * STEP_S + 1e-12 for a, b in itertools.pairwise(speeds))
    assert speeds[100] == pytest.approx(0.4)
    assert speeds[200] == pytest.approx(0.8) and speeds[199] < 0.8
    assert states[-1].x_m == pytest.approx(6.4, abs=1e-9)
    assert states[-1].y_m == pytest.approx(0.0, abs=1e-9)


def test_deceleration_is_limited_too() -> None:
    """GIVEN a vehicle cruising at 0.8 m/s
    WHEN it is told to hold
    THEN it slows by 0.2 m/s^2 (stopped after 4 s, 1.6 m further) and keeps its heading."""
    vehicle = SimVehicle(VehicleConfig(), 0.0, 0.0, 0.0)
    vehicle.command(0.8, 0.0)
    run(vehicle, 5.0)
    y0 = vehicle.state().y_m
    vehicle.hold()
    states = run(vehicle, 5.0)
    assert states[99].speed_mps == pytest.approx(0.4)
    assert states[199].speed_mps == pytest.approx(0.0, abs=1e-12)
    assert states[-1].y_m - y0 == pytest.approx(1.6, abs=1e-9)
    assert all(s.heading_deg == 0.0 for s in states)


def test_yaw_rate_limit_and_no_overshoot() -> None:
    """GIVEN a vehicle heading 0 deg, commanded to 90 deg
    WHEN it turns
    THEN the heading moves at 30 deg/s (30 deg after 1 s), reaches 90 deg at 3 s (to rounding),
    lands exactly on it one step later and stays."""
    vehicle = SimVehicle(VehicleConfig(), 0.0, 0.0, 0.0)
    vehicle.command(0.0, 90.0)
    states = run(vehicle, 5.0)
    assert states[49].heading_deg == pytest.approx(30.0)
    assert states[49].yaw_rate_dps == pytest.approx(30.0)
    assert states[149].heading_deg == pytest.approx(90.0, abs=1e-9)
    assert all(s.heading_deg == 90.0 for s in states[150:])
    assert all(s.heading_deg <= 90.0 for s in states)
    assert states[-1].heading_deg == 90.0 and states[-1].yaw_rate_dps == 0.0
    steps = [0.0] + [s.heading_deg for s in states]
    assert all(b - a <= 30.0 * STEP_S + 1e-9 for a, b in itertools.pairwise(steps))


def test_turns_the_shortest_way_across_north() -> None:
    """GIVEN a vehicle heading 10 deg, commanded to 350 deg
    WHEN it turns for 0.5 s
    THEN it has turned anticlockwise through north to 355 deg (not clockwise to 25 deg)."""
    vehicle = SimVehicle(VehicleConfig(), 0.0, 0.0, 10.0)
    vehicle.command(0.0, 350.0)
    states = run(vehicle, 0.5)
    assert states[-1].heading_deg == pytest.approx(355.0)
    assert states[-1].yaw_rate_dps == pytest.approx(-30.0)
    assert all(0.0 <= s.heading_deg < 360.0 for s in states)


def test_turn_on_the_spot_moves_the_centre_by_zero() -> None:
    """GIVEN a hovering vehicle at (3, 4)
    WHEN it turns a full 180 deg and back
    THEN its centre has not moved at all."""
    vehicle = SimVehicle(VehicleConfig(), 3.0, 4.0, 0.0)
    vehicle.command(0.0, 180.0)
    run(vehicle, 7.0)
    vehicle.command(0.0, 0.0)
    states = run(vehicle, 7.0)
    assert all((s.x_m, s.y_m) == (3.0, 4.0) for s in states)
    assert vehicle.state().heading_deg == 0.0


def test_current_drifts_a_hovering_vehicle() -> None:
    """GIVEN a constant current of 0.1 m/s east and 0.05 m/s south
    WHEN the vehicle hovers for 10 s
    THEN it drifts 1 m east and 0.5 m south, heading unchanged, surge speed 0."""
    config = VehicleConfig(current_east_mps=0.1, current_north_mps=-0.05)
    vehicle = SimVehicle(config, 0.0, 0.0, 45.0)
    vehicle.hold()
    run(vehicle, 10.0)
    state = vehicle.state()
    assert (state.x_m, state.y_m) == (pytest.approx(1.0), pytest.approx(-0.5))
    assert state.heading_deg == 45.0 and state.speed_mps == 0.0


def test_a_vehicle_keeping_station_takes_up_the_current_in_its_time_constant() -> None:
    """GIVEN the same current and station keeping with a 3 s time constant
    WHEN the vehicle hovers for 60 s, then surges at 0.5 m/s north for 10 s
    THEN the hover sets it 0.1 * 3 m east and 0.05 * 3 m south (the integral of the decaying
    set, to 1 %), and under way the current sets it in full again (1 m east in 10 s)."""
    config = VehicleConfig(current_east_mps=0.1, current_north_mps=-0.05, hold_time_constant_s=3.0)
    vehicle = SimVehicle(config, 0.0, 0.0, 0.0)
    vehicle.hold()
    run(vehicle, 60.0)
    held = vehicle.state()
    assert held.x_m == pytest.approx(0.3, rel=1e-2)
    assert held.y_m == pytest.approx(-0.15, rel=1e-2)
    vehicle.command(0.5, 0.0)
    run(vehicle, 10.0)
    assert vehicle.state().x_m - held.x_m == pytest.approx(1.0, rel=1e-6)


def test_moving_while_turning_follows_the_arc() -> None:
    """GIVEN a vehicle at full speed turning at the full 30 deg/s
    WHEN it completes a 360 deg turn
    THEN it is back at its start within 1 mm (the arc of radius 0.8 / 0.5236 = 1.53 m)."""
    state = Kinematics(0.0, 0.0, 0.0, 0.8, 0.0)
    config = VehicleConfig()
    radius = 0.8 / math.radians(30.0)
    far = 0.0
    for k in range(600):
        state = kinematics_step(state, 0.8, state.heading_deg + 90.0, STEP_S, config)
        far = max(far, math.hypot(state.x_m, state.y_m))
        assert k < 599 or math.hypot(state.x_m, state.y_m) < 1e-3
    assert far == pytest.approx(2.0 * radius, rel=1e-3)


def test_bad_commands_are_refused() -> None:
    """GIVEN a vehicle
    WHEN it is commanded a negative or non-finite speed, or a NaN heading
    THEN it raises ValueError naming the problem; a speed above the maximum is clipped."""
    vehicle = SimVehicle(VehicleConfig(), 0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="speed_mps must be >= 0"):
        vehicle.command(-0.1, 0.0)
    with pytest.raises(ValueError, match="must be finite"):
        vehicle.command(math.inf, 0.0)
    with pytest.raises(ValueError, match="must be finite"):
        vehicle.command(0.5, math.nan)
    vehicle.command(5.0, 0.0)
    assert max(s.speed_mps for s in run(vehicle, 10.0)) == 0.8


def heading_errors(config: VehicleConfig, step_deg: float, seconds: float) -> list[float]:
    """A vehicle at rest heading north, commanded ``step_deg`` clockwise: its heading error
    from the start after each step."""
    vehicle = SimVehicle(config, 0.0, 0.0, 0.0)
    vehicle.command(0.0, step_deg)
    return [signed_diff_deg(s.heading_deg, 0.0) for s in run(vehicle, seconds)]


@pytest.mark.parametrize("overshoot_pct", [5.0, 10.0, 25.0])
def test_the_second_order_autopilot_overshoots_by_the_configured_amount(
    overshoot_pct: float,
) -> None:
    """GIVEN the second-order autopilot with a 1 s time constant and 5, 10 or 25 % overshoot
    WHEN it is commanded a 10 deg step (small enough that the 30 deg/s limit never binds)
    THEN the heading peaks at 10 deg plus that percentage (to 0.01 deg: the step is integrated
    exactly), the envelope decays with the time constant (the error left after 4 s is within
    the overshoot times e^-4 of the step, about 2 %), and it settles on the command."""
    config = VehicleConfig(heading_time_constant_s=1.0, heading_overshoot_pct=overshoot_pct)
    errors = heading_errors(config, 10.0, 20.0)
    assert max(errors) == pytest.approx(10.0 * (1.0 + overshoot_pct / 100.0), abs=0.01)
    after_4s = errors[round(4.0 / STEP_S) :]
    envelope = 10.0 * math.exp(-4.0) / math.sqrt(1.0 - damping_ratio(overshoot_pct) ** 2)
    assert max(abs(e - 10.0) for e in after_4s) <= envelope + 1e-9
    assert errors[-1] == pytest.approx(10.0, abs=1e-6)


def test_the_second_order_autopilot_keeps_the_yaw_rate_limit() -> None:
    """GIVEN the second-order autopilot (1 s, 10 %)
    WHEN it is commanded a 90 deg turn
    THEN it never turns faster than 30 deg/s, overshoots by more than the small-step share
    (the rate limit winds the response up), and ends on the command."""
    config = VehicleConfig(heading_time_constant_s=1.0, heading_overshoot_pct=10.0)
    vehicle = SimVehicle(config, 0.0, 0.0, 0.0)
    vehicle.command(0.0, 90.0)
    states = run(vehicle, 20.0)
    assert max(abs(s.yaw_rate_dps) for s in states) <= 30.0 + 1e-9
    assert 90.5 < max(s.heading_deg for s in states) < 99.0
    assert states[-1].heading_deg == pytest.approx(90.0, abs=1e-4)


def test_the_ideal_vehicle_draws_nothing_and_lands_exactly() -> None:
    """GIVEN the ideal vehicle and one with heading noise and a drawn current, from two seeds
    WHEN each turns and runs
    THEN the ideal one is the same whatever the seed and lands exactly on its command (the
    exact slew), while the noisy ones differ by seed."""

    def final(config: VehicleConfig, seed: int) -> Kinematics:
        vehicle = SimVehicle(config, 0.0, 0.0, 0.0, seed=seed)
        vehicle.command(0.5, 33.0)
        return run(vehicle, 10.0)[-1]

    ideal = VehicleConfig()
    assert final(ideal, 1) == final(ideal, 2) and final(ideal, 1).heading_deg == 33.0
    noisy = VehicleConfig(heading_noise_sd_deg=0.5, current_speed_max_mps=0.1)
    assert final(noisy, 1) != final(noisy, 2)
    assert final(noisy, 1) == final(noisy, 1)


def test_heading_noise_has_its_standard_deviation_about_the_autopilots_heading() -> None:
    """GIVEN 0.5 deg of heading noise with a 2 s correlation time on the exact slew
    WHEN the vehicle holds north for 2000 s
    THEN the heading wanders with a standard deviation of 0.5 deg (within 15 %: 2000 s hold
    about 500 correlation times, so the estimate's own spread is about 5 %) and a mean of 0."""
    config = VehicleConfig(heading_noise_sd_deg=0.5, heading_noise_time_s=2.0)
    vehicle = SimVehicle(config, 0.0, 0.0, 0.0, seed=9)
    errors = [signed_diff_deg(s.heading_deg, 0.0) for s in run(vehicle, 2000.0)]
    assert statistics.pstdev(errors) == pytest.approx(0.5, rel=0.15)
    assert abs(statistics.fmean(errors)) < 0.1


def test_a_drawn_current_drifts_at_the_drawn_speed_and_direction() -> None:
    """GIVEN a current drawn in [0.05, 0.15] m/s in a direction drawn from the seed, for 50 seeds,
    then one fixed to 0.1 m/s towards 45 deg on top of the old 0.05 m/s east
    WHEN a hovering vehicle drifts for 100 s
    THEN it moves by exactly the drawn current times 100 s, each speed within its range and the
    directions spread round the circle; the fixed one moves towards 45 deg at 0.1 m/s plus the
    east part."""
    config = VehicleConfig(current_speed_min_mps=0.05, current_speed_max_mps=0.15)
    directions = []
    for seed in range(50):
        vehicle = SimVehicle(config, 0.0, 0.0, 0.0, seed=seed)
        end = run(vehicle, 100.0)[-1]
        east, north = vehicle.drawn_current_mps
        assert (end.x_m, end.y_m) == pytest.approx((100.0 * east, 100.0 * north), abs=1e-9)
        assert 0.05 <= math.hypot(east, north) <= 0.15
        directions.append(math.degrees(math.atan2(east, north)) % 360.0)
    quadrants = {int(d // 90.0) for d in directions}
    assert quadrants == {0, 1, 2, 3}
    fixed = VehicleConfig(
        current_east_mps=0.05,
        current_speed_min_mps=0.1,
        current_speed_max_mps=0.1,
        current_direction_deg=45.0,
    )
    end = run(SimVehicle(fixed, 0.0, 0.0, 0.0, seed=3), 100.0)[-1]
    assert end.x_m == pytest.approx(100.0 * (0.05 + 0.1 * math.sqrt(0.5)))
    assert end.y_m == pytest.approx(100.0 * 0.1 * math.sqrt(0.5))


def test_the_current_varies_slowly_about_its_mean() -> None:
    """GIVEN a fixed 0.1 m/s current north with a 0.02 m/s variation of 60 s correlation time
    WHEN a hovering vehicle drifts for 3600 s
    THEN its mean drift is about the current (within 0.01 m/s: 60 correlation times), and
    its 1 s drift speeds spread by about 0.02 m/s east, and change little from one second to
    the next (a slow variation, not noise)."""
    config = VehicleConfig(
        current_north_mps=0.1, current_variation_sd_mps=0.02, current_variation_time_s=60.0
    )
    vehicle = SimVehicle(config, 0.0, 0.0, 0.0, seed=2)
    states = run(vehicle, 3600.0)
    assert states[-1].y_m / 3600.0 == pytest.approx(0.1, abs=0.01)
    per_second = states[49::50]
    east = [b.x_m - a.x_m for a, b in itertools.pairwise(per_second)]
    assert statistics.pstdev(east) == pytest.approx(0.02, rel=0.3)
    jumps = [abs(b - a) for a, b in itertools.pairwise(east)]
    assert statistics.fmean(jumps) < 0.2 * statistics.pstdev(east)


def test_a_bad_current_range_is_refused_naming_the_keys() -> None:
    """GIVEN a minimum current speed above the maximum
    WHEN the config is built
    THEN it is refused naming both keys."""
    with pytest.raises(ValueError, match="current_speed_min_mps: must be <= current_speed_max"):
        VehicleConfig(current_speed_min_mps=0.2, current_speed_max_mps=0.1)
