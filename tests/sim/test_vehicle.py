"""AUH kinematics: speed, acceleration and yaw-rate limits, turning on the spot, drift."""

from __future__ import annotations

import itertools
import math

import pytest

from controller_b1.drivers import Vehicle
from sim.vehicle import Kinematics, SimVehicle, VehicleConfig, kinematics_step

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
