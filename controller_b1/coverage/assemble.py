"""The coverage pipeline end to end: input checks, the lane frame, the cell decomposition, each
cell's routes, the cell order, and the plan in world coordinates (paper sections 2.1 and 3.1).

Pure and standard library only (it runs on B1). World frame: x east, y north, metres; headings
clockwise from north in degrees.
"""

from __future__ import annotations

from collections.abc import Sequence

from controller_b1.coverage.decompose import decompose
from controller_b1.coverage.frame import (
    lane_frame,
    longer_side_heading_deg,
    snapped_across,
    to_lane_frame,
    to_world,
)
from controller_b1.coverage.geodesic import Geodesic
from controller_b1.coverage.lanes import (
    DEFAULT_OVERLAP,
    Route,
    append_point,
    cell_routes,
    corner_points,
    lane_spacing_m,
)
from controller_b1.coverage.order import first_route, order_cells
from controller_b1.coverage.plan import TRANSIT, CoveragePlan, Lane, Waypoint, WaypointKind
from controller_b1.coverage.validate import (
    REL_TOL,
    checked_heading,
    checked_point,
    size_of,
    start_corner_point,
    validated_polygon,
)
from controller_b1.planar import Point


def plan_coverage(
    area_points: Sequence[Sequence[float]],
    swath_m: float,
    start: Sequence[float],
    overlap: float = DEFAULT_OVERLAP,
    lane_heading_deg: float | None = None,
    start_corner: str | Sequence[float] | None = None,
) -> CoveragePlan:
    """Paper sections 2.1 and 3.1: the boustrophedon coverage path of an area.

    ``area_points``: the area polygon, world metres, either orientation, convex or concave, no
    holes. ``swath_m``: the one-side swath w, metres. ``start``: the start pose (x, y), metres.
    ``overlap``: eta. ``lane_heading_deg``: the lane direction (default: along the longer side,
    see :func:`default_lane_heading_deg`). ``start_corner``: where the path begins. It takes a
    point (x, y) or one of :data:`CORNERS`, and the path then begins at the lane end nearest it.
    By default that is the lane end nearest the start pose.

    Returns a :class:`CoveragePlan`. Raises ValueError naming the argument on bad input.
    """
    polygon = validated_polygon(area_points)
    spacing_m = lane_spacing_m(swath_m, overlap)
    swath_m = float(swath_m)
    start_xy = checked_point(start, "start")
    if lane_heading_deg is None:
        heading_deg = longer_side_heading_deg(polygon)
    else:
        heading_deg = checked_heading(lane_heading_deg)
    corner_xy = start_corner_point(start_corner, polygon, start_xy)

    along, across = lane_frame(heading_deg)
    tol = REL_TOL * size_of(polygon)
    local = snapped_across(to_lane_frame(polygon, along, across), tol)
    cells = decompose(local)
    routes = [cell_routes(cell, swath_m, spacing_m, tol) for cell in cells]

    corner_local = to_lane_frame([corner_xy], along, across)[0]
    first = first_route(routes, corner_local)
    corners = [corner_points(options) for options in routes]
    geodesic = Geodesic(local, [p for cell_corners in corners for p in cell_corners], tol)
    order = order_cells(routes, geodesic, first)
    return _assemble(routes, order, geodesic, along, across, spacing_m, heading_deg)


def _assemble(
    routes: list[list[Route]],
    order: list[tuple[int, int]],
    geodesic: Geodesic,
    along: Point,
    across: Point,
    spacing_m: float,
    heading_deg: float,
) -> CoveragePlan:
    """The plan in world coordinates: each cell's route in order, joined by shortest moves
    inside the area (their bends as ``transit`` waypoints)."""
    points: list[tuple[float, float, WaypointKind]] = []
    lanes: list[Lane] = []
    previous: tuple[int, int] | None = None
    for c, entry in order:
        route = routes[c][entry]
        if previous is not None:
            pc, pe = previous
            exit_id = 4 * pc + routes[pc][pe].exit_corner
            for s, t in geodesic.via(exit_id, 4 * c + entry):
                append_point(points, (s, t, TRANSIT))
        for point in route.points:
            append_point(points, point)
        for start, finish in route.lanes:
            (x0, y0), (x1, y1) = to_world(start, along, across), to_world(finish, along, across)
            lanes.append(Lane(x0, y0, x1, y1, c))
        previous = (c, entry)
    waypoints = []
    for s, t, kind in points:
        x, y = to_world((s, t), along, across)
        waypoints.append(Waypoint(x, y, kind))
    return CoveragePlan(tuple(waypoints), tuple(lanes), spacing_m, heading_deg, len(routes))
