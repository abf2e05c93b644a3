"""MAVLink's local NED frame against ours, in one place.

Ours: x east, y north, metres; headings in degrees clockwise from north in [0, 360).
MAVLink's ``LOCAL_POSITION_NED``: x north, y east, z down, metres from the EKF origin;
``ATTITUDE.yaw``: radians about the down axis, so 0 is north and positive turns clockwise,
reported in (-pi, pi]. The conversions are exact inverses (up to floating point); the tests
check it with property tests, and the simulated autopilot (``sim.plant``) uses the same
functions, so a sign slip cannot hide on both sides.
"""

from __future__ import annotations

import math

from controller_b1.geo import wrap_deg


def ned_to_local(north_m: float, east_m: float) -> tuple[float, float]:
    """A NED (north, east) position or velocity as ours: (x east, y north)."""
    return east_m, north_m


def local_to_ned(x_m: float, y_m: float) -> tuple[float, float]:
    """Our (x east, y north) as NED (north, east)."""
    return y_m, x_m


def yaw_to_heading_deg(yaw_rad: float) -> float:
    """ATTITUDE yaw (radians, clockwise from north, any turn) as our heading in [0, 360)."""
    return wrap_deg(math.degrees(yaw_rad))


def heading_to_yaw_rad(heading_deg: float) -> float:
    """Our heading as a MAVLink yaw in radians, in (-pi, pi] as ArduPilot reports it."""
    wrapped = wrap_deg(heading_deg)
    if wrapped > 180.0:
        wrapped -= 360.0
    return math.radians(wrapped)


def velocity_ned(speed_mps: float, heading_deg: float) -> tuple[float, float]:
    """(north, east) velocity of ``speed_mps`` along a heading."""
    rad = math.radians(heading_deg)
    return speed_mps * math.cos(rad), speed_mps * math.sin(rad)


def surge_mps(north_mps: float, east_mps: float, heading_deg: float) -> float:
    """The part of a NED velocity along the heading (the body's forward axis)."""
    rad = math.radians(heading_deg)
    return north_mps * math.cos(rad) + east_mps * math.sin(rad)
