"""Point-to-point legs (paper section 3.2) and the length of a planned path.

Pure and standard library only (it runs on B1). World frame: x east, y north, metres.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from controller_b1.coverage.plan import TARGET, TRANSIT, Waypoint
from controller_b1.coverage.validate import REL_TOL, checked_point, is_number
from controller_b1.geo import distance_m

DEFAULT_LEG_SPACING_M = 10.0
"""Longest spacing of the intermediate waypoints on a point-to-point leg, metres. The paper
(section 3.2) gives no figure. 10 m is our choice: it is shorter than the 15 m detection range of
Table 1."""


def straight_leg(
    start: Sequence[float], target: Sequence[float], spacing_m: float = DEFAULT_LEG_SPACING_M
) -> tuple[Waypoint, ...]:
    """Paper section 3.2: waypoints along the straight line from ``start`` to ``target`` (world
    metres). The line is cut into the fewest equal steps no longer than ``spacing_m`` (default
    :data:`DEFAULT_LEG_SPACING_M`). Returns the ``transit`` waypoints at the cuts, then ``target``
    as the last waypoint (kind ``target``). The start itself is not a waypoint."""
    x0, y0 = checked_point(start, "start")
    x1, y1 = checked_point(target, "target")
    if not (is_number(spacing_m) and math.isfinite(spacing_m) and spacing_m > 0):
        raise ValueError(f"spacing_m: must be a finite number > 0, got {spacing_m!r}")
    length_m = distance_m(x0, y0, x1, y1)
    steps = max(1, math.ceil(length_m / spacing_m - REL_TOL))
    cuts = tuple(
        Waypoint(x0 + (x1 - x0) * k / steps, y0 + (y1 - y0) * k / steps, TRANSIT)
        for k in range(1, steps)
    )
    return (*cuts, Waypoint(x1, y1, TARGET))


def planned_length_m(waypoints: Sequence[Waypoint], start: Sequence[float]) -> float:
    """The length in metres of the planned polyline: from ``start`` (x, y, world metres) through
    every waypoint in order. 0 for no waypoints."""
    x, y = checked_point(start, "start")
    total_m = 0.0
    for waypoint in waypoints:
        total_m += distance_m(x, y, waypoint.x_m, waypoint.y_m)
        x, y = waypoint.x_m, waypoint.y_m
    return total_m
