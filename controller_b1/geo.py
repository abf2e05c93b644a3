"""Angles and bearings in the project's convention: degrees clockwise from north, in [0, 360)."""

from __future__ import annotations

import math


def wrap_deg(angle_deg: float) -> float:
    """``angle_deg`` folded into [0, 360)."""
    wrapped = math.fmod(angle_deg, 360.0)
    if wrapped < 0.0:
        wrapped += 360.0
    return 0.0 if wrapped >= 360.0 else wrapped


def signed_diff_deg(to_deg: float, from_deg: float) -> float:
    """The shortest turn from ``from_deg`` to ``to_deg``, in (-180, 180]; positive = clockwise."""
    diff = math.fmod(to_deg - from_deg, 360.0)
    if diff <= -180.0:
        diff += 360.0
    elif diff > 180.0:
        diff -= 360.0
    return diff


def bearing_deg(from_x_m: float, from_y_m: float, to_x_m: float, to_y_m: float) -> float:
    """World bearing from one point to another (x east, y north), clockwise from north."""
    return wrap_deg(math.degrees(math.atan2(to_x_m - from_x_m, to_y_m - from_y_m)))


def bearing_vector(bearing_deg: float) -> tuple[float, float]:
    """Unit vector (east, north) of a bearing clockwise from north."""
    rad = math.radians(bearing_deg)
    return math.sin(rad), math.cos(rad)


def distance_m(ax_m: float, ay_m: float, bx_m: float, by_m: float) -> float:
    """Distance in metres between two points (x east, y north)."""
    return math.hypot(bx_m - ax_m, by_m - ay_m)
