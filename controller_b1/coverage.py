"""Boustrophedon coverage planner and point-to-point legs (paper sections 2.1, 3.1 and 3.2).

Pure and standard library only (it runs on B1). World frame: x east, y north, metres; headings
clockwise from north in degrees.

**Lanes.** The area is swept by straight, parallel lanes spaced exactly w_t = 2(1 - eta) w apart
(paper section 3.1: w is the one-side swath, eta the overlap rate, 20 % in the paper). The lane
direction is ``lane_heading_deg`` when given. By default it is the direction of the longer side
of the area's minimum-area bounding rectangle (for an axis-aligned rectangle, its bounding box),
so the lanes run along the area's longer side and the path has fewer turns. On a tie (a square)
the smaller of the two headings, taken in [0, 180), wins. A heading and its reciprocal give
the same lanes; the plan reports the heading in [0, 180).

**Cells.** A concave area is split by boustrophedon cell decomposition. A sweep line parallel to
the lanes moves across the area. Cells are split where the number of crossings changes, and also
where a floor or ceiling jumps along an edge parallel to the lanes: that is the degenerate form of
the same event, common in rectilinear areas. Inside a cell every slice is one interval between a
continuous floor and ceiling, both runs of the area's boundary. Each cell gets its own lanes.

**Edge rule.** A cell that is D deep across the lanes gets n = ceil(D / w_t) lanes (at least one),
spaced exactly w_t and centred. The first and last lanes then sit g = (D - (n - 1) w_t) / 2 from
the cell's two edges, with 0 < g <= w_t / 2 = (1 - eta) w <= w. Every strip gets a lane: the last
partial strip is never dropped. The spare depth is split evenly between the two edge strips, so
the outer swaths reach past the edges by at least eta w, the margin by which adjacent swaths
overlap. An area narrower than w_t gets one lane down its middle. Example: 41 m across with
w = 5 m and eta = 0.2 (w_t = 8 m) gives 6 lanes at 0.5, 8.5, ..., 40.5 m.

**Guarantee.** Every point of the area lies within w of the planned path (lanes, connecting
moves and boundary excursions). Where the boundary runs perpendicular to the lanes (rectangles
swept along a side, rectilinear areas), every point even lies within w_t / 2 of a lane. The path
never leaves the area: lanes are slices of their cell, connecting moves follow the boundary, and
moves between cells take the shortest path inside the area. The proof is in
:func:`_interior_strip_needs_excursion` and :func:`_end_strip_needs_excursion`.

**Waypoints** are the key points at the lane ends (paper Figures 3b and 5b), in boustrophedon order
from the start corner. Between two lanes the path follows the boundary, so boundary vertices on the
way become ``transit`` waypoints. Where a stretch of boundary would otherwise be left farther than
w from the path (boundary slanted steeply against the lanes, or bent), the path runs along it and
back, again as ``transit`` waypoints. The cells are visited in the order that makes the whole path
shortest. The search is exact for up to :data:`EXACT_ORDER_MAX_CELLS` cells. Above that, the
nearest cell goes first and the order is then improved by local search.

The first waypoint is at the start corner. Getting there from the start pose, for example with
:func:`straight_leg`, is the mission's business. :func:`planned_length_m` measures the plan from
the start pose.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from itertools import pairwise
from typing import Literal, NamedTuple

LANE_START = "lane_start"
LANE_END = "lane_end"
TRANSIT = "transit"
TARGET = "target"
WaypointKind = Literal["lane_start", "lane_end", "transit", "target"]

DEFAULT_OVERLAP = 0.2
"""eta, the overlap rate of adjacent swaths: 20 % in the paper (section 3.1)."""

DEFAULT_LEG_SPACING_M = 10.0
"""Longest spacing of the intermediate waypoints on a point-to-point leg, metres. The paper
(section 3.2) gives no figure. 10 m is our choice: it is shorter than the 15 m detection range of
Table 1."""

EXACT_ORDER_MAX_CELLS = 8
"""Up to this many cells, the cell order is searched exhaustively (dynamic programming over
subsets, about 2^n (4n)^2 steps). Above it, the nearest unvisited cell comes next, and runs of
cells are then reversed or moved while that shortens the path."""

CORNERS = ("sw", "se", "nw", "ne")
"""Named start corners: the corners of the area's bounding box."""

_REL_TOL = 1e-9
"""Geometric tolerance, relative to the area's size: vertices closer than this across the lanes
are one sweep event, and points this close to the boundary count as on it."""

_SLOPE_TOL = 1e-9
"""Boundary slopes (metres along the lanes per metre across) below this count as flat."""

Point = tuple[float, float]
_Move = Callable[[int, int, int, int], float]


@dataclass(frozen=True)
class Waypoint:
    """One waypoint of a plan, world metres. ``kind`` is ``lane_start``, ``lane_end`` (the key
    points of paper Fig. 3b/5b), ``transit`` (a connecting move) or ``target`` (the end of a
    point-to-point leg)."""

    x_m: float
    y_m: float
    kind: WaypointKind


@dataclass(frozen=True)
class Lane:
    """One boustrophedon lane, in the direction it is flown, world metres. ``cell`` is the index
    of the decomposition cell it covers."""

    start_x_m: float
    start_y_m: float
    end_x_m: float
    end_y_m: float
    cell: int

    @property
    def length_m(self) -> float:
        """The lane's length in metres."""
        return math.hypot(self.end_x_m - self.start_x_m, self.end_y_m - self.start_y_m)


@dataclass(frozen=True)
class CoveragePlan:
    """A coverage plan: the waypoints in flying order, the lanes in flying order, the lane spacing
    w_t in metres, the lane heading in [0, 180) degrees and the number of cells."""

    waypoints: tuple[Waypoint, ...]
    lanes: tuple[Lane, ...]
    lane_spacing_m: float
    lane_heading_deg: float
    cell_count: int


@dataclass(frozen=True)
class _Cell:
    """A decomposition cell in the lane frame (s along the lanes, t across). ``floor`` and
    ``ceiling`` are the boundary runs at the cell's low-s and high-s sides, as vertices in
    ascending t from ``t_lo`` to ``t_hi``."""

    t_lo: float
    t_hi: float
    floor: tuple[Point, ...]
    ceiling: tuple[Point, ...]


@dataclass(frozen=True)
class _Route:
    """One way of covering one cell, in the lane frame: points with their kinds, the lanes as
    (start, end), the length, and the corner indices it enters and leaves by (2 * end + side:
    end 0 is the cell's low-t lane, side 0 its floor)."""

    points: tuple[tuple[float, float, WaypointKind], ...]
    lanes: tuple[tuple[Point, Point], ...]
    length_m: float
    entry_corner: int
    exit_corner: int


def lane_spacing_m(swath_m: float, overlap: float = DEFAULT_OVERLAP) -> float:
    """Paper section 3.1: lane spacing w_t = 2(1 - eta) w, metres, from the one-side swath w
    (``swath_m``, metres, > 0) and the overlap rate eta (``overlap``, in [0, 1))."""
    _check_swath_and_overlap(swath_m, overlap)
    return 2.0 * (1.0 - float(overlap)) * float(swath_m)


def default_lane_heading_deg(area_points: Sequence[Sequence[float]]) -> float:
    """The default lane direction, degrees in [0, 180): along the longer side of the area's
    minimum-area bounding rectangle (rotating calipers over the convex hull). For an axis-aligned
    rectangle, this is the longer side of its bounding box. On a tie, the smaller heading wins."""
    polygon = _validated_polygon(area_points)
    return _longer_side_heading_deg(polygon)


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
    polygon = _validated_polygon(area_points)
    spacing_m = lane_spacing_m(swath_m, overlap)
    swath_m = float(swath_m)
    start_xy = _checked_point(start, "start")
    if lane_heading_deg is None:
        heading_deg = _longer_side_heading_deg(polygon)
    else:
        heading_deg = _checked_heading(lane_heading_deg)
    corner_xy = _start_corner_point(start_corner, polygon, start_xy)

    along, across = _lane_frame(heading_deg)
    tol = _REL_TOL * _size(polygon)
    local = _snapped_across(_to_lane_frame(polygon, along, across), tol)
    cells = _decompose(local)
    routes = [_cell_routes(cell, swath_m, spacing_m, tol) for cell in cells]

    corner_local = _to_lane_frame([corner_xy], along, across)[0]
    first = _first_route(routes, corner_local)
    corners = [_corner_points(cell_routes) for cell_routes in routes]
    geodesic = _Geodesic(local, [p for cell_corners in corners for p in cell_corners], tol)
    order = _order_cells(routes, geodesic, first)
    return _assemble(routes, order, geodesic, along, across, spacing_m, heading_deg)


def straight_leg(
    start: Sequence[float], target: Sequence[float], spacing_m: float = DEFAULT_LEG_SPACING_M
) -> tuple[Waypoint, ...]:
    """Paper section 3.2: waypoints along the straight line from ``start`` to ``target`` (world
    metres). The line is cut into the fewest equal steps no longer than ``spacing_m`` (default
    :data:`DEFAULT_LEG_SPACING_M`). Returns the ``transit`` waypoints at the cuts, then ``target``
    as the last waypoint (kind ``target``). The start itself is not a waypoint."""
    x0, y0 = _checked_point(start, "start")
    x1, y1 = _checked_point(target, "target")
    if not (_is_number(spacing_m) and math.isfinite(spacing_m) and spacing_m > 0):
        raise ValueError(f"spacing_m: must be a finite number > 0, got {spacing_m!r}")
    distance_m = math.hypot(x1 - x0, y1 - y0)
    steps = max(1, math.ceil(distance_m / spacing_m - _REL_TOL))
    cuts = tuple(
        Waypoint(x0 + (x1 - x0) * k / steps, y0 + (y1 - y0) * k / steps, TRANSIT)
        for k in range(1, steps)
    )
    return (*cuts, Waypoint(x1, y1, TARGET))


def planned_length_m(waypoints: Sequence[Waypoint], start: Sequence[float]) -> float:
    """The length in metres of the planned polyline: from ``start`` (x, y, world metres) through
    every waypoint in order. 0 for no waypoints."""
    x, y = _checked_point(start, "start")
    total_m = 0.0
    for waypoint in waypoints:
        total_m += math.hypot(waypoint.x_m - x, waypoint.y_m - y)
        x, y = waypoint.x_m, waypoint.y_m
    return total_m


# ---------------------------------------------------------------------------------------------
# Input checks


def _check_swath_and_overlap(swath_m: float, overlap: float) -> None:
    """Reject a swath that is not a finite number > 0, or an overlap outside [0, 1)."""
    if not (_is_number(swath_m) and math.isfinite(swath_m) and swath_m > 0):
        raise ValueError(f"swath_m: must be a finite number > 0, got {swath_m!r}")
    if not (_is_number(overlap) and 0.0 <= overlap < 1.0):
        raise ValueError(f"overlap: must be in [0, 1), got {overlap!r}")


def _is_number(value: object) -> bool:
    """A real number that is not a bool (ints, floats and numeric scalars of other libraries)."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _checked_point(point: Sequence[float], name: str) -> Point:
    """``point`` as (x, y) floats, or ValueError naming ``name``."""
    try:
        x, y = point
        xy = (float(x), float(y))
    except (TypeError, ValueError):
        raise ValueError(f"{name}: must be a pair of finite numbers, got {point!r}") from None
    if not all(math.isfinite(c) for c in xy):
        raise ValueError(f"{name}: must be a pair of finite numbers, got {point!r}")
    return xy


def _checked_heading(heading_deg: float) -> float:
    """A lane heading in [0, 180) degrees, snapped to a multiple of 90 when within 1e-9 of one."""
    if not (_is_number(heading_deg) and math.isfinite(heading_deg)):
        raise ValueError(f"lane_heading_deg: must be a finite number, got {heading_deg!r}")
    return _normalised_lane_heading(float(heading_deg))


def _normalised_lane_heading(heading_deg: float) -> float:
    heading_deg %= 180.0
    nearest = round(heading_deg / 90.0) * 90.0
    if abs(heading_deg - nearest) < 1e-9:
        heading_deg = nearest
    return 0.0 if heading_deg >= 180.0 else heading_deg


def _validated_polygon(area_points: Sequence[Sequence[float]]) -> list[Point]:
    """The area as a counter-clockwise list of distinct (x, y) floats. A repeated closing point
    and repeated consecutive points are dropped. Raises ValueError ``area_points: ...`` when
    fewer than 3 points remain, the area is zero, or the boundary crosses or touches itself."""
    try:
        raw = [_checked_point(p, "area_points") for p in area_points]
    except TypeError:
        raise ValueError("area_points: must be a sequence of (x, y) points") from None
    points: list[Point] = []
    for p in raw:
        if not points or p != points[-1]:
            points.append(p)
    while len(points) > 1 and points[0] == points[-1]:
        points.pop()
    if len(points) < 3:
        raise ValueError(f"area_points: needs at least 3 distinct points, got {len(points)}")
    size = _size(points)
    area = _signed_area(points)
    if abs(area) <= _REL_TOL * size * size:
        raise ValueError("area_points: the polygon has zero area")
    crossing = _first_self_intersection(points, _REL_TOL * size)
    if crossing is not None:
        i, j = crossing
        raise ValueError(f"area_points: self-intersecting (edge {i} meets edge {j})")
    return points if area > 0 else points[::-1]


def _first_self_intersection(points: list[Point], tol: float) -> tuple[int, int] | None:
    """The first pair of edges (edge i runs from point i to point i + 1) that meet although
    they are not neighbours, or neighbours that fold back onto each other; None if simple."""
    n = len(points)
    edges = [(points[i], points[(i + 1) % n]) for i in range(n)]
    for i in range(n):
        a, b = edges[i]
        for j in range(i + 1, n):
            c, d = edges[j]
            if j == i + 1 or (i == 0 and j == n - 1):
                shared, far_i, far_j = (b, a, d) if j == i + 1 else (a, b, c)
                if _folds_back(shared, far_i, far_j, tol):
                    return i, j
            elif _segments_meet(a, b, c, d, tol):
                return i, j
    return None


def _folds_back(shared: Point, p: Point, q: Point, tol: float) -> bool:
    """Two edges from ``shared`` to ``p`` and to ``q`` lie on one another (a zero-angle spike)."""
    ux, uy = p[0] - shared[0], p[1] - shared[1]
    vx, vy = q[0] - shared[0], q[1] - shared[1]
    cross = ux * vy - uy * vx
    dot = ux * vx + uy * vy
    return abs(cross) <= tol * max(math.hypot(ux, uy), math.hypot(vx, vy)) and dot > 0


def _segments_meet(a: Point, b: Point, c: Point, d: Point, tol: float) -> bool:
    """Closed segments ab and cd share a point (within ``tol``)."""
    if (
        max(a[0], b[0]) + tol < min(c[0], d[0])
        or max(c[0], d[0]) + tol < min(a[0], b[0])
        or max(a[1], b[1]) + tol < min(c[1], d[1])
        or max(c[1], d[1]) + tol < min(a[1], b[1])
    ):
        return False
    return (
        _point_segment_distance(a, c, d) <= tol
        or _point_segment_distance(b, c, d) <= tol
        or _point_segment_distance(c, a, b) <= tol
        or _point_segment_distance(d, a, b) <= tol
        or _segments_cross(a, b, c, d)
    )


def _segments_cross(a: Point, b: Point, c: Point, d: Point) -> bool:
    """Segments ab and cd cross at a point interior to both (strict orientation test)."""
    d1 = _cross(c, d, a)
    d2 = _cross(c, d, b)
    d3 = _cross(a, b, c)
    d4 = _cross(a, b, d)
    return ((d1 > 0 > d2) or (d1 < 0 < d2)) and ((d3 > 0 > d4) or (d3 < 0 < d4))


def _start_corner_point(
    start_corner: str | Sequence[float] | None, polygon: list[Point], start_xy: Point
) -> Point:
    """The point the path should begin nearest: the named bounding-box corner, the given point,
    or the start pose."""
    if start_corner is None:
        return start_xy
    if isinstance(start_corner, str):
        if start_corner not in CORNERS:
            raise ValueError(
                f"start_corner: must be one of {', '.join(CORNERS)} or a point, "
                f"got {start_corner!r}"
            )
        xs = [p[0] for p in polygon]
        ys = [p[1] for p in polygon]
        return (
            min(xs) if start_corner[1] == "w" else max(xs),
            min(ys) if start_corner[0] == "s" else max(ys),
        )
    return _checked_point(start_corner, "start_corner")


# ---------------------------------------------------------------------------------------------
# Plane geometry


def _cross(o: Point, a: Point, b: Point) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _signed_area(points: Sequence[Point]) -> float:
    n = len(points)
    return 0.5 * sum(
        points[i][0] * points[(i + 1) % n][1] - points[(i + 1) % n][0] * points[i][1]
        for i in range(n)
    )


def _size(points: Sequence[Point]) -> float:
    """A length scale of the area (its bounding-box diagonal, at least 1 m) for tolerances."""
    xs = [p[0] for p in points]
    ys = [p[1] for p in points]
    return max(1.0, math.hypot(max(xs) - min(xs), max(ys) - min(ys)))


def _distance(a: Point, b: Point) -> float:
    return math.hypot(b[0] - a[0], b[1] - a[1])


def _point_segment_distance(p: Point, a: Point, b: Point) -> float:
    dx, dy = b[0] - a[0], b[1] - a[1]
    length2 = dx * dx + dy * dy
    if length2 == 0.0:
        return _distance(p, a)
    u = max(0.0, min(1.0, ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / length2))
    return math.hypot(p[0] - a[0] - u * dx, p[1] - a[1] - u * dy)


Edge = tuple[float, float, float, float]


def _edges(polygon: Sequence[Point]) -> list[Edge]:
    """The polygon's edges as (ax, ay, bx, by), edge i from vertex i to vertex i + 1."""
    n = len(polygon)
    return [(*polygon[i], *polygon[(i + 1) % n]) for i in range(n)]


def _inside_or_on(p: Point, edges: Sequence[Edge], tol: float) -> bool:
    """``p`` is inside the polygon or within ``tol`` of its boundary (crossing number)."""
    px, py = p
    inside = False
    for ax, ay, bx, by in edges:
        if (
            min(ax, bx) - tol <= px <= max(ax, bx) + tol
            and min(ay, by) - tol <= py <= max(ay, by) + tol
            and _point_segment_distance(p, (ax, ay), (bx, by)) <= tol
        ):
            return True
        if (ay > py) != (by > py) and px < ax + (py - ay) * (bx - ax) / (by - ay):
            inside = not inside
    return inside


def _segment_inside(p: Point, q: Point, edges: Sequence[Edge], tol: float) -> bool:
    """The closed segment pq lies inside the polygon or on its boundary (within ``tol``).

    The segment is cut wherever it meets the boundary. Between two cuts it is wholly inside or
    wholly outside, so the midpoint of each piece decides. A clean crossing of an edge (more
    than ``tol`` from both segments' ends, at an angle) answers at once: one side is outside."""
    px, py = p
    dx, dy = q[0] - px, q[1] - py
    length2 = dx * dx + dy * dy
    if length2 == 0.0:
        return _inside_or_on(p, edges, tol)
    length = math.sqrt(length2)
    lo_x, hi_x = min(px, q[0]) - tol, max(px, q[0]) + tol
    lo_y, hi_y = min(py, q[1]) - tol, max(py, q[1]) + tol
    cuts = [0.0, 1.0]
    for ax, ay, bx, by in edges:
        if max(ax, bx) < lo_x or min(ax, bx) > hi_x or max(ay, by) < lo_y or min(ay, by) > hi_y:
            continue
        ex, ey = bx - ax, by - ay
        denom = dx * ey - dy * ex
        wx, wy = ax - px, ay - py
        edge_length = math.hypot(ex, ey)
        if abs(denom) > 1e-12 * length * edge_length:
            lam = (wx * ey - wy * ex) / denom
            mu = (wx * dy - wy * dx) / denom
            if -1e-12 <= lam <= 1 + 1e-12 and -1e-12 <= mu <= 1 + 1e-12:
                sine = abs(denom) / (length * edge_length)
                if (
                    min(lam, 1.0 - lam) * length * sine > 2.0 * tol
                    and min(mu, 1.0 - mu) * edge_length * sine > 2.0 * tol
                ):
                    return False
                cuts.append(min(1.0, max(0.0, lam)))
        elif abs(dx * wy - dy * wx) <= tol * length:
            for cx, cy in ((ax, ay), (bx, by)):
                lam = ((cx - px) * dx + (cy - py) * dy) / length2
                if 0.0 < lam < 1.0:
                    cuts.append(lam)
    cuts.sort()
    for lam0, lam1 in pairwise(cuts):
        if lam1 - lam0 > 1e-12:
            mid = 0.5 * (lam0 + lam1)
            if not _inside_or_on((px + mid * dx, py + mid * dy), edges, tol):
                return False
    return True


# ---------------------------------------------------------------------------------------------
# Lane direction and the lane frame


def _longer_side_heading_deg(polygon: list[Point]) -> float:
    """Along the longer side of the minimum-area bounding rectangle, in [0, 180) degrees.

    The minimum-area rectangle has a side on a convex hull edge, so each hull edge is tried."""
    hull = _convex_hull(polygon)
    best: tuple[float, float] | None = None
    for i in range(len(hull)):
        a, b = hull[i], hull[(i + 1) % len(hull)]
        length = _distance(a, b)
        ux, uy = (b[0] - a[0]) / length, (b[1] - a[1]) / length
        along = [p[0] * ux + p[1] * uy for p in hull]
        across = [-p[0] * uy + p[1] * ux for p in hull]
        extent_along = max(along) - min(along)
        extent_across = max(across) - min(across)
        area = extent_along * extent_across
        if best is None or area < best[0] * (1 - _REL_TOL):
            edge_heading = _heading_of(ux, uy)
            other_heading = _normalised_lane_heading(edge_heading + 90.0)
            if abs(extent_along - extent_across) <= _REL_TOL * max(extent_along, extent_across):
                heading = min(edge_heading, other_heading)
            elif extent_along > extent_across:
                heading = edge_heading
            else:
                heading = other_heading
            best = (area, heading)
    assert best is not None
    return best[1]


def _heading_of(dx: float, dy: float) -> float:
    """The lane heading in [0, 180) of the direction (dx east, dy north)."""
    return _normalised_lane_heading(math.degrees(math.atan2(dx, dy)))


def _convex_hull(points: list[Point]) -> list[Point]:
    """Andrew's monotone chain, counter-clockwise, collinear points dropped."""
    pts = sorted(set(points))
    lower: list[Point] = []
    for p in pts:
        while len(lower) >= 2 and _cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[Point] = []
    for p in reversed(pts):
        while len(upper) >= 2 and _cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return lower[:-1] + upper[:-1]


def _lane_frame(heading_deg: float) -> tuple[Point, Point]:
    """Unit vectors (east, north) along the lanes and across them (90 deg clockwise of along).
    Multiples of 90 deg are exact, so axis-aligned areas keep exact coordinates."""
    exact = {0.0: (0.0, 1.0), 90.0: (1.0, 0.0)}
    if heading_deg in exact:
        ux, uy = exact[heading_deg]
    else:
        rad = math.radians(heading_deg)
        ux, uy = math.sin(rad), math.cos(rad)
    return (ux, uy), (uy, -ux)


def _to_lane_frame(points: Sequence[Point], along: Point, across: Point) -> list[Point]:
    """World (x, y) to lane frame (s along the lanes, t across them)."""
    return [
        (p[0] * along[0] + p[1] * along[1], p[0] * across[0] + p[1] * across[1]) for p in points
    ]


def _to_world(p: Point, along: Point, across: Point) -> Point:
    """Lane frame (s, t) to world (x, y)."""
    return (p[0] * along[0] + p[1] * across[0], p[0] * along[1] + p[1] * across[1])


def _snapped_across(local: list[Point], tol: float) -> list[Point]:
    """Vertices whose t lie within ``tol`` of their group's lowest get that t, so near-parallel
    edges make one sweep event instead of a sliver cell. Moves no point by more than ``tol``."""
    order = sorted(range(len(local)), key=lambda i: local[i][1])
    snapped = list(local)
    representative = None
    for i in order:
        t = local[i][1]
        if representative is None or t - representative > tol:
            representative = t
        snapped[i] = (local[i][0], representative)
    return snapped


# ---------------------------------------------------------------------------------------------
# Boustrophedon cell decomposition


class _Trapezoid(NamedTuple):
    """One interval of the slices between t0 and t1: its floor runs from lo0 to lo1 along
    edge ``lo_edge``, its ceiling from hi0 to hi1 along ``hi_edge``."""

    t0: float
    t1: float
    lo0: float
    lo1: float
    hi0: float
    hi1: float
    lo_edge: int
    hi_edge: int


def _decompose(local: list[Point]) -> list[_Cell]:
    """Boustrophedon cell decomposition (paper section 2.1) of the area in the lane frame.

    The polygon is cut into slabs between consecutive vertex t values. Within a slab no vertex
    lies, so each slice is the same set of intervals, each between one floor and one ceiling
    edge: a trapezoid. A trapezoid joins the cell of the trapezoid below when its bottom interval
    is that one's top interval exactly. Otherwise the crossings changed (split or merge) or a
    floor or ceiling jumped along an edge parallel to the lanes, and a new cell starts. Cells are
    returned in order of (t_lo, floor s at t_lo)."""
    n = len(local)
    edges = [(local[i], local[(i + 1) % n], i) for i in range(n)]
    levels = sorted({p[1] for p in local})
    open_cells: dict[int, list[_Trapezoid]] = {}
    finished: list[list[_Trapezoid]] = []
    previous: list[tuple[_Trapezoid, int]] = []
    for t0, t1 in pairwise(levels):
        mid = 0.5 * (t0 + t1)
        crossing = sorted(
            (_s_at(a, b, mid), _s_at(a, b, t0), _s_at(a, b, t1), index)
            for a, b, index in edges
            if a[1] != b[1] and min(a[1], b[1]) <= t0 and max(a[1], b[1]) >= t1
        )
        current: list[tuple[_Trapezoid, int]] = []
        for lo, hi in zip(crossing[0::2], crossing[1::2], strict=True):
            piece = _Trapezoid(t0, t1, lo[1], lo[2], hi[1], hi[2], lo[3], hi[3])
            bottom = (piece.lo0, piece.hi0)
            cell_id = next((c for below, c in previous if (below.lo1, below.hi1) == bottom), None)
            if cell_id is None:
                cell_id = len(open_cells) + len(finished)
                open_cells[cell_id] = []
            open_cells[cell_id].append(piece)
            current.append((piece, cell_id))
        continuing = {cell_id for _, cell_id in current}
        for _, cell_id in previous:
            if cell_id not in continuing:
                finished.append(open_cells.pop(cell_id))
        previous = current
    finished.extend(open_cells.values())
    cells = [_cell_of(pieces) for pieces in finished]
    return sorted(cells, key=lambda c: (c.t_lo, c.floor[0][0]))


def _s_at(a: Point, b: Point, t: float) -> float:
    """The s of edge ab at across-coordinate t (exact at the edge's own end points)."""
    if t == a[1]:
        return a[0]
    if t == b[1]:
        return b[0]
    return a[0] + (b[0] - a[0]) * (t - a[1]) / (b[1] - a[1])


def _cell_of(pieces: list[_Trapezoid]) -> _Cell:
    """A cell from its trapezoids (ascending t): floor and ceiling runs with a vertex only
    where the boundary edge changes."""
    floor: list[Point] = [(pieces[0].lo0, pieces[0].t0)]
    ceiling: list[Point] = [(pieces[0].hi0, pieces[0].t0)]
    for piece, after in zip(pieces, [*pieces[1:], None], strict=True):
        if after is None or after.lo_edge != piece.lo_edge:
            floor.append((piece.lo1, piece.t1))
        if after is None or after.hi_edge != piece.hi_edge:
            ceiling.append((piece.hi1, piece.t1))
    return _Cell(pieces[0].t0, pieces[-1].t1, tuple(floor), tuple(ceiling))


def _chain_at(chain: Sequence[Point], t: float) -> float:
    """The s of a floor or ceiling run at across-coordinate t (t within the run)."""
    for (s0, t0), (s1, t1) in pairwise(chain):
        if t <= t1 or (s1, t1) == chain[-1]:
            if t1 == t0:
                return s1
            u = min(1.0, max(0.0, (t - t0) / (t1 - t0)))
            return s0 + (s1 - s0) * u
    return chain[-1][0]


def _chain_between(chain: Sequence[Point], t_from: float, t_to: float, tol: float) -> list[Point]:
    """The run's vertices strictly between t_from and t_to, in order from t_from to t_to."""
    lo, hi = min(t_from, t_to), max(t_from, t_to)
    inner = [p for p in chain if lo + tol < p[1] < hi - tol]
    return inner if t_to >= t_from else inner[::-1]


def _chain_piece(chain: Sequence[Point], t_from: float, t_to: float, tol: float) -> list[Point]:
    """The run from t_from to t_to as a polyline, both ends included."""
    return [
        (_chain_at(chain, t_from), t_from),
        *_chain_between(chain, t_from, t_to, tol),
        (_chain_at(chain, t_to), t_to),
    ]


# ---------------------------------------------------------------------------------------------
# Lanes of one cell and the coverage proof


def _lane_positions(cell: _Cell, spacing_m: float, tol: float) -> list[float]:
    """The edge rule: n = ceil(D / w_t) lanes (at least 1) across a cell D deep, exactly w_t
    apart and centred, so the end lanes sit g = (D - (n - 1) w_t) / 2 in (0, w_t / 2] from the
    cell's edges. Returns the lanes' t in ascending order."""
    depth = cell.t_hi - cell.t_lo
    count = max(1, math.ceil((depth - tol) / spacing_m))
    gap = 0.5 * (depth - (count - 1) * spacing_m)
    return [cell.t_lo + gap + k * spacing_m for k in range(count)]


def _slopes(piece: list[Point]) -> list[float]:
    """ds/dt of each segment of a polyline given in the order it is walked (t signed)."""
    slopes = []
    for (s0, t0), (s1, t1) in pairwise(piece):
        dt = t1 - t0
        if dt != 0.0:
            slopes.append((s1 - s0) / dt)
        elif s1 != s0:
            slopes.append(math.copysign(math.inf, s1 - s0))
    return slopes


def _interior_strip_needs_excursion(
    chain: Sequence[Point], t_a: float, t_b: float, swath_m: float, tol: float
) -> bool:
    """Does the untraversed boundary run of the strip between two adjacent lanes need flying?

    Proof of coverage. Take the strip R between lanes at t_a and t_b, W = |t_b - t_a| = w_t <=
    2w apart. The path flies both lanes and the boundary run on one side (the connecting move).
    The run X on the other side is the question. Take a point p = (s, t) of R at distance a from
    lane t_a and b = W - a from lane t_b. Walk from p across the lanes (constant s) towards either
    lane. The walk stays in R until it meets a lane or the boundary. If X is flown, whatever it
    meets is on the path, so p is within min(a, b) <= W / 2 <= w of it. If X is monotone (its
    s never turns back) with slopes at most k, say it moves inwards towards t_b (the other case is
    the mirror image), let c = sqrt(1 + k^2). The walk towards t_a never meets X, so p is within a
    of the path. If p lies beyond where lane t_b ends, the lane's end point is within
    sqrt((k b)^2 + b^2) = c b. Otherwise the walk towards t_b never meets X either, and p is within
    b. So p is within min(a, c b) <= W c / (1 + c). When that is <= w, X need not be flown. For
    a run at right angles to the lanes (k = 0) the bound is W / 2, which always holds. A
    non-monotone run is flown. Returns True when X must be flown."""
    width = abs(t_b - t_a)
    slopes = _slopes(_chain_piece(chain, t_a, t_b, tol))
    monotone = all(k >= -_SLOPE_TOL for k in slopes) or all(k <= _SLOPE_TOL for k in slopes)
    if not monotone:
        return True
    c = math.sqrt(1.0 + max((k * k for k in slopes), default=0.0))
    return width * c / (1.0 + c) > swath_m + tol


def _end_strip_needs_excursion(
    chain: Sequence[Point], side: int, t_lane: float, t_edge: float, swath_m: float, tol: float
) -> bool:
    """Does a boundary run of the strip between a cell's end lane and the cell's edge need flying?

    Proof of coverage. The strip lies between the lane at t_lane and the cell's edge at t_edge,
    g = |t_edge - t_lane| <= w_t / 2 <= w apart. On the path are the lane and whichever of the two
    runs (floor and ceiling) are flown; the edge itself may be open (a split line). Take a point
    p = (s, t) of the strip, and say a run moves inwards when the strip narrows away from the lane.
    If s lies within the lane's extent, walk from p towards the lane at constant s. A run that is
    monotone (inwards or outwards) stays beyond s all the way, so the walk meets only the lane or a
    flown run: p is within g. If s lies beyond the lane's floor end, the floor must move outwards
    somewhere. If it is flown, the walk meets it or the lane within g (the ceiling stays beyond s,
    as before). If it is monotone with slopes at most k, the lane's floor end point is within
    sqrt((k g)^2 + g^2) = c g, c = sqrt(1 + k^2). The ceiling is the mirror image. So a run need
    not be flown when it only moves inwards, or when it moves monotonically outwards with
    c g <= w. A run that bends both ways is flown. ``side`` is 0 for the floor (outwards = lower s)
    and 1 for the ceiling. Returns True when the run must be flown."""
    gap = abs(t_edge - t_lane)
    if gap <= tol:
        return False
    outward = -1.0 if side == 0 else 1.0
    direction = 1.0 if t_edge > t_lane else -1.0
    # Outward slope per metre walked away from the lane: > 0 means the strip widens off the lane.
    slopes = [outward * direction * k for k in _slopes(_chain_piece(chain, t_lane, t_edge, tol))]
    if all(k <= _SLOPE_TOL for k in slopes):
        return False
    if not all(k >= -_SLOPE_TOL for k in slopes):
        return True
    c = math.sqrt(1.0 + max(k * k for k in slopes))
    return c * gap > swath_m + tol


def _cell_routes(cell: _Cell, swath_m: float, spacing_m: float, tol: float) -> list[_Route]:
    """The four ways to cover a cell: entering at its low-t or high-t lane, from the floor or
    the ceiling side. Indexed by entry corner 2 * end + side."""
    lane_ts = _lane_positions(cell, spacing_m, tol)
    return [
        _cell_route(cell, lane_ts, end, side, swath_m, tol) for end in (0, 1) for side in (0, 1)
    ]


def _cell_route(
    cell: _Cell, lane_ts: list[float], end: int, side: int, swath_m: float, tol: float
) -> _Route:
    """Paper Figs. 3b and 5b: back-and-forth lanes over one cell, starting at lane end ``end``
    (0: low t) on side ``side`` (0: floor). Consecutive lanes are joined along the boundary on
    the side where the lane ended. Boundary runs that the coverage proofs say must be flown are
    flown out and back from the nearest lane end."""
    ts = lane_ts if end == 0 else lane_ts[::-1]
    t_near = cell.t_lo if end == 0 else cell.t_hi
    t_far = cell.t_hi if end == 0 else cell.t_lo
    chains = (cell.floor, cell.ceiling)
    points: list[tuple[float, float, WaypointKind]] = []
    lanes: list[tuple[Point, Point]] = []

    def excursion(lane_side: int, t_from: float, t_to: float) -> None:
        chain = chains[lane_side]
        out = _chain_piece(chain, t_from, t_to, tol)
        for s, t in out[1:] + out[-2::-1]:
            _append(points, (s, t, TRANSIT))

    last = len(ts) - 1
    for k, t in enumerate(ts):
        start_side = side if k % 2 == 0 else 1 - side
        end_side = 1 - start_side
        start = (_chain_at(chains[start_side], t), t)
        finish = (_chain_at(chains[end_side], t), t)
        _append(points, (*start, TRANSIT))
        if k == 0 and _end_strip_needs_excursion(
            chains[start_side], start_side, t, t_near, swath_m, tol
        ):
            excursion(start_side, t, t_near)
        if k == last and _end_strip_needs_excursion(
            chains[start_side], start_side, t, t_far, swath_m, tol
        ):
            excursion(start_side, t, t_far)
        _append(points, (*start, LANE_START))
        _append(points, (*finish, LANE_END))
        lanes.append((start, finish))
        if k == 0 and _end_strip_needs_excursion(
            chains[end_side], end_side, t, t_near, swath_m, tol
        ):
            excursion(end_side, t, t_near)
        if k > 0 and _interior_strip_needs_excursion(chains[end_side], t, ts[k - 1], swath_m, tol):
            excursion(end_side, t, ts[k - 1])
        if k == last and _end_strip_needs_excursion(
            chains[end_side], end_side, t, t_far, swath_m, tol
        ):
            excursion(end_side, t, t_far)
        if k < last:
            for s, t_mid in _chain_between(chains[end_side], t, ts[k + 1], tol):
                _append(points, (s, t_mid, TRANSIT))
    length = sum(_distance(p[:2], q[:2]) for p, q in pairwise(points))
    exit_side = side if len(ts) % 2 == 0 else 1 - side
    return _Route(tuple(points), tuple(lanes), length, 2 * end + side, 2 * (1 - end) + exit_side)


def _append(
    points: list[tuple[float, float, WaypointKind]], point: tuple[float, float, WaypointKind]
) -> None:
    """Append a waypoint; a repeat of the last position keeps one waypoint, preferring the lane
    end kinds over ``transit`` (a zero-length lane keeps both its ends)."""
    if points and points[-1][:2] == point[:2]:
        if points[-1][2] == TRANSIT:
            points[-1] = point
            return
        if point[2] == TRANSIT:
            return
    points.append(point)


def _corner_points(routes: list[_Route]) -> list[Point]:
    """A cell's four corners (low-t lane floor end, its ceiling end, high-t lane floor end,
    its ceiling end), each the first point of the route that enters there."""
    by_corner = {route.entry_corner: route for route in routes}
    return [by_corner[corner].lanes[0][0] for corner in range(4)]


# ---------------------------------------------------------------------------------------------
# Moves between cells and the cell order


class _Geodesic:
    """Shortest paths inside the area between the cells' corners (lane frame).

    A shortest path inside a simple polygon bends only at its vertices, so it is found on the
    visibility graph of the vertices: Floyd-Warshall between vertices, then the best first and
    last vertex for each pair of corners."""

    def __init__(self, polygon: list[Point], corners: list[Point], tol: float) -> None:
        self.polygon = polygon
        self.corners = corners
        self._pairs: dict[tuple[int, int], tuple[float, list[Point]]] = {}
        self._reach: dict[int, tuple[list[float], list[int]]] = {}
        self._edges = _edges(polygon)
        if len(corners) <= 4:
            return
        n = len(polygon)
        inf = math.inf
        dist = [[0.0 if i == j else inf for j in range(n)] for i in range(n)]
        hop = [[j for j in range(n)] for _ in range(n)]
        for i in range(n):
            for j in range(i + 1, n):
                if _segment_inside(polygon[i], polygon[j], self._edges, tol):
                    dist[i][j] = dist[j][i] = _distance(polygon[i], polygon[j])
        for m in range(n):
            row_m = dist[m]
            for i in range(n):
                d_im = dist[i][m]
                if d_im == inf:
                    continue
                row_i = dist[i]
                hop_i = hop[i]
                hop_im = hop[i][m]
                for j in range(n):
                    candidate = d_im + row_m[j]
                    if candidate < row_i[j]:
                        row_i[j] = candidate
                        hop_i[j] = hop_im
        self._dist = dist
        self._hop = hop
        self._tol = tol
        self._seen_from: dict[int, list[int]] = {}

    def distance(self, a: int, b: int) -> float:
        """Length of the shortest path inside the area from corner a to corner b."""
        return self._path(a, b)[0]

    def via(self, a: int, b: int) -> list[Point]:
        """The area vertices the shortest path from corner a to corner b bends at, in order."""
        return self._path(a, b)[1]

    def _path(self, a: int, b: int) -> tuple[float, list[Point]]:
        if a == b:
            return 0.0, []
        if (a, b) in self._pairs:
            return self._pairs[(a, b)]
        pa, pb = self.corners[a], self.corners[b]
        direct = _segment_inside(pa, pb, self._edges, self._tol)
        best = (_distance(pa, pb), -1) if direct else (math.inf, -1)
        reach, first_hop = self._from(a)
        for v in self._seen(b):
            candidate = reach[v] + _distance(self.polygon[v], pb)
            if candidate < best[0]:
                best = (candidate, v)
        length, v = best
        bends: list[Point] = []
        if v >= 0:
            chain = [first_hop[v]]
            while chain[-1] != v:
                chain.append(self._hop[chain[-1]][v])
            bends = [self.polygon[i] for i in chain]
        self._pairs[(a, b)] = (length, bends)
        self._pairs[(b, a)] = (length, bends[::-1])
        return length, bends

    def _seen(self, a: int) -> list[int]:
        """The area vertices in straight view of corner a inside the area."""
        if a not in self._seen_from:
            pa = self.corners[a]
            self._seen_from[a] = [
                v
                for v, pv in enumerate(self.polygon)
                if _segment_inside(pa, pv, self._edges, self._tol)
            ]
        return self._seen_from[a]

    def _from(self, a: int) -> tuple[list[float], list[int]]:
        """From corner a to each vertex v: the shortest length, and the first vertex seen from a
        on the way."""
        if a not in self._reach:
            pa = self.corners[a]
            n = len(self.polygon)
            reach = [math.inf] * n
            first_hop = [-1] * n
            for u in self._seen(a):
                head = _distance(pa, self.polygon[u])
                row = self._dist[u]
                for v in range(n):
                    candidate = head + row[v]
                    if candidate < reach[v]:
                        reach[v] = candidate
                        first_hop[v] = u
            self._reach[a] = (reach, first_hop)
        return self._reach[a]


def _first_route(routes: list[list[_Route]], corner: Point) -> tuple[int, int]:
    """The (cell, entry corner) whose entry lies nearest the start corner; ties go to the lowest
    cell, then the lowest corner."""
    best: tuple[float, int, int] | None = None
    for c, cell_routes in enumerate(routes):
        for route in cell_routes:
            d = _distance(route.lanes[0][0], corner)
            if best is None or d < best[0]:
                best = (d, c, route.entry_corner)
    assert best is not None
    return best[1], best[2]


def _order_cells(
    routes: list[list[_Route]], geodesic: _Geodesic, first: tuple[int, int]
) -> list[tuple[int, int]]:
    """The cells' flying order as (cell, entry corner), starting with ``first``, minimising the
    path length: the in-cell routes plus the shortest moves inside the area between cells.

    Up to EXACT_ORDER_MAX_CELLS cells the search is exhaustive. Above that, the nearest cell
    comes next, and the order is then improved by reversing or moving runs of cells while that
    shortens the path. For each order tried, the best entry corners come from :func:`_entries`."""
    count = len(routes)
    if count == 1:
        return [first]

    def move(c: int, entry: int, c2: int, entry2: int) -> float:
        return geodesic.distance(4 * c + routes[c][entry].exit_corner, 4 * c2 + entry2)

    if count <= EXACT_ORDER_MAX_CELLS:
        return _exact_order(routes, move, first)
    cells = [c for c, _ in _nearest_first_order(routes, move, first)]
    best_cost, best = _entries(routes, move, cells, first[1])
    improved = True
    while improved:
        improved = False
        for i in range(1, count - 1):
            for j in range(i + 1, count):
                reversed_run = cells[:i] + cells[i : j + 1][::-1] + cells[j + 1 :]
                moved = cells[:i] + cells[i + 1 : j + 1] + [cells[i]] + cells[j + 1 :]
                for candidate in (reversed_run, moved):
                    cost, order = _entries(routes, move, candidate, first[1])
                    if cost < best_cost - 1e-9:
                        best_cost, best, cells, improved = cost, order, candidate, True
    return best


def _exact_order(
    routes: list[list[_Route]], move: _Move, first: tuple[int, int]
) -> list[tuple[int, int]]:
    """Dynamic programming over (cells visited, last cell, its entry corner)."""
    count = len(routes)
    c0, e0 = first
    State = tuple[int, int, int]
    layer: dict[State, tuple[float, State | None]] = {
        (1 << c0, c0, e0): (routes[c0][e0].length_m, None)
    }
    table = dict(layer)
    for _ in range(count - 1):
        grown: dict[State, tuple[float, State | None]] = {}
        for state in sorted(layer):
            mask, c, e = state
            cost = layer[state][0]
            for c2 in range(count):
                if mask & (1 << c2):
                    continue
                for e2 in range(4):
                    total = cost + move(c, e, c2, e2) + routes[c2][e2].length_m
                    key = (mask | (1 << c2), c2, e2)
                    if key not in grown or total < grown[key][0]:
                        grown[key] = (total, state)
        layer = grown
        table.update(grown)
    state: State | None = min(sorted(layer), key=lambda s: layer[s][0])
    order = []
    while state is not None:
        order.append((state[1], state[2]))
        state = table[state][1]
    return order[::-1]


def _nearest_first_order(
    routes: list[list[_Route]], move: _Move, first: tuple[int, int]
) -> list[tuple[int, int]]:
    """From ``first``, the unvisited cell with the shortest move (then the shortest route) next."""
    order = [first]
    left = set(range(len(routes))) - {first[0]}
    while left:
        c, e = order[-1]
        _, _, nxt, entry = min(
            (move(c, e, c2, e2), routes[c2][e2].length_m, c2, e2)
            for c2 in sorted(left)
            for e2 in range(4)
        )
        order.append((nxt, entry))
        left.remove(nxt)
    return order


def _entries(
    routes: list[list[_Route]], move: _Move, cells: list[int], first_entry: int
) -> tuple[float, list[tuple[int, int]]]:
    """For cells flown in the order ``cells`` (the first entered at ``first_entry``): the best
    entry corner of each (Viterbi over the four corners) and the path length it gives."""
    costs = {first_entry: routes[cells[0]][first_entry].length_m}
    back: list[dict[int, int]] = []
    for previous, c in pairwise(cells):
        step: dict[int, float] = {}
        choice: dict[int, int] = {}
        for e in range(4):
            cost, k = min((costs[k] + move(previous, k, c, e), k) for k in sorted(costs))
            step[e] = cost + routes[c][e].length_m
            choice[e] = k
        costs = step
        back.append(choice)
    total, e = min((costs[k], k) for k in sorted(costs))
    entries = [e]
    for choice in reversed(back):
        entries.append(choice[entries[-1]])
    return total, list(zip(cells, entries[::-1], strict=True))


def _assemble(
    routes: list[list[_Route]],
    order: list[tuple[int, int]],
    geodesic: _Geodesic,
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
                _append(points, (s, t, TRANSIT))
        for point in route.points:
            _append(points, point)
        for start, finish in route.lanes:
            (x0, y0), (x1, y1) = _to_world(start, along, across), _to_world(finish, along, across)
            lanes.append(Lane(x0, y0, x1, y1, c))
        previous = (c, entry)
    waypoints = []
    for s, t, kind in points:
        x, y = _to_world((s, t), along, across)
        waypoints.append(Waypoint(x, y, kind))
    return CoveragePlan(tuple(waypoints), tuple(lanes), spacing_m, heading_deg, len(routes))
