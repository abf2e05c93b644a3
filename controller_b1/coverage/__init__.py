"""Boustrophedon coverage planner and point-to-point legs (paper sections 2.1, 3.1 and 3.2).

Pure and standard library only (it runs on B1). World frame: x east, y north, metres; headings
clockwise from north in degrees.

The planner is a pipeline, one module per stage, run in this order by :func:`plan_coverage`:

1. :mod:`.validate`: input checks; bad input raises ValueError naming the argument.
2. :mod:`.frame`: the lane direction (by default along the longer side of the area's
   minimum-area bounding rectangle) and the lane frame, s along the lanes and t across.
3. :mod:`.decompose`: boustrophedon cell decomposition of a concave area.
4. :mod:`.lanes`: each cell's lanes, exactly w_t = 2(1 - eta) w apart by the edge rule, the
   connecting moves along the boundary, and the boundary excursions the coverage proof asks for.
5. :mod:`.geodesic` and :mod:`.order`: the shortest moves inside the area between cells, and the
   cell order that makes the whole path shortest.
6. :mod:`.assemble`: the pipeline itself and the plan in world coordinates, as the types of
   :mod:`.plan`.

:mod:`.legs` holds the point-to-point legs and the planned length. This package re-exports the
public names of all of them.

**Guarantee.** Every point of the area lies within w of the planned path (lanes, connecting
moves and boundary excursions). Where the boundary runs perpendicular to the lanes (rectangles
swept along a side, rectilinear areas), every point even lies within w_t / 2 of a lane. The path
never leaves the area: lanes are slices of their cell, connecting moves follow the boundary, and
moves between cells take the shortest path inside the area. The proof is in
``lanes._interior_strip_needs_excursion`` and ``lanes._end_strip_needs_excursion``.

**Waypoints** are the key points at the lane ends (paper Figures 3b and 5b), in boustrophedon order
from the start corner, with ``transit`` waypoints where the path follows or runs along the
boundary and where moves between cells bend. The first waypoint is at the start corner. Getting
there from the start pose, for example with :func:`straight_leg`, is the mission's business.
:func:`planned_length_m` measures the plan from the start pose.
"""

from controller_b1.coverage.assemble import plan_coverage
from controller_b1.coverage.frame import default_lane_heading_deg
from controller_b1.coverage.lanes import DEFAULT_OVERLAP, lane_spacing_m
from controller_b1.coverage.legs import DEFAULT_LEG_SPACING_M, planned_length_m, straight_leg
from controller_b1.coverage.order import EXACT_ORDER_MAX_CELLS
from controller_b1.coverage.plan import (
    LANE_END,
    LANE_START,
    TARGET,
    TRANSIT,
    CoveragePlan,
    Lane,
    Waypoint,
    WaypointKind,
)
from controller_b1.coverage.validate import CORNERS

__all__ = [
    "CORNERS",
    "DEFAULT_LEG_SPACING_M",
    "DEFAULT_OVERLAP",
    "EXACT_ORDER_MAX_CELLS",
    "LANE_END",
    "LANE_START",
    "TARGET",
    "TRANSIT",
    "CoveragePlan",
    "Lane",
    "Waypoint",
    "WaypointKind",
    "default_lane_heading_deg",
    "lane_spacing_m",
    "plan_coverage",
    "planned_length_m",
    "straight_leg",
]
