"""The NED <-> ours conversions: exact inverses, and the axes the right way round."""

from __future__ import annotations

import math

from hypothesis import given
from hypothesis import strategies as st

from controller_b1.geo import signed_diff_deg
from controller_b1.hardware import frames

metres = st.floats(-1e5, 1e5, allow_nan=False)
degrees = st.floats(-1e4, 1e4, allow_nan=False)


@given(metres, metres)
def test_positions_round_trip(x_m: float, y_m: float) -> None:
    assert frames.ned_to_local(*frames.local_to_ned(x_m, y_m)) == (x_m, y_m)


def test_north_is_our_y_and_east_our_x() -> None:
    """GIVEN 3 m north and 4 m east in NED THEN ours is x = 4 (east), y = 3 (north)."""
    assert frames.ned_to_local(3.0, 4.0) == (4.0, 3.0)


@given(degrees)
def test_headings_round_trip_through_yaw(heading_deg: float) -> None:
    yaw = frames.heading_to_yaw_rad(heading_deg)
    assert -math.pi < yaw <= math.pi + 1e-12
    back = frames.yaw_to_heading_deg(yaw)
    assert 0.0 <= back < 360.0
    assert abs(signed_diff_deg(back, heading_deg)) < 1e-6


def test_yaw_is_clockwise_from_north() -> None:
    """GIVEN ATTITUDE yaw +pi/2 (turned clockwise a quarter) THEN heading 90 (east); -pi/2 is
    270 (west)."""
    assert frames.yaw_to_heading_deg(math.pi / 2) == 90.0
    assert frames.yaw_to_heading_deg(-math.pi / 2) == 270.0


@given(st.floats(0.0, 5.0), degrees)
def test_velocity_along_the_heading_is_all_surge(speed_mps: float, heading_deg: float) -> None:
    north, east = frames.velocity_ned(speed_mps, heading_deg)
    assert math.isclose(math.hypot(north, east), speed_mps, abs_tol=1e-9)
    assert math.isclose(frames.surge_mps(north, east, heading_deg), speed_mps, abs_tol=1e-9)
    x, y = frames.ned_to_local(north, east)
    if speed_mps > 1e-3:
        bearing = math.degrees(math.atan2(x, y))
        assert abs(signed_diff_deg(bearing, heading_deg)) < 1e-6


def test_heading_east_moves_east() -> None:
    north, east = frames.velocity_ned(1.0, 90.0)
    assert abs(north) < 1e-12 and math.isclose(east, 1.0)
