"""Lanes of one cell, the connecting moves along its boundary, and the boundary excursions the
coverage proof asks for (paper section 3.1, Figs. 3b and 5b).

**Lanes.** The area is swept by straight, parallel lanes spaced exactly w_t = 2(1 - eta) w apart
(paper section 3.1: w is the one-side swath, eta the overlap rate, 20 % in the paper).

**Edge rule.** A cell that is D deep across the lanes gets n = ceil(D / w_t) lanes (at least one),
spaced exactly w_t and centred. The first and last lanes then sit g = (D - (n - 1) w_t) / 2 from
the cell's two edges, with 0 < g <= w_t / 2 = (1 - eta) w <= w. Every strip gets a lane: the last
partial strip is never dropped. The spare depth is split evenly between the two edge strips, so
the outer swaths reach past the edges by at least eta w, the margin by which adjacent swaths
overlap. An area narrower than w_t gets one lane down its middle. Example: 41 m across with
w = 5 m and eta = 0.2 (w_t = 8 m) gives 6 lanes at 0.5, 8.5, ..., 40.5 m.

**Excursions.** Between two lanes the path follows the boundary, so boundary vertices on the way
become ``transit`` waypoints. Where a stretch of boundary would otherwise be left farther than w
from the path (boundary slanted steeply against the lanes, or bent), the path runs along it and
back, again as ``transit`` waypoints. The proofs are in :func:`_interior_strip_needs_excursion`
and :func:`_end_strip_needs_excursion`.

Pure and standard library only (it runs on B1). Lane frame: s along the lanes, t across, metres.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import pairwise

from controller_b1.coverage.decompose import Cell, chain_at, chain_between, chain_piece
from controller_b1.coverage.plan import LANE_END, LANE_START, TRANSIT, WaypointKind
from controller_b1.coverage.validate import check_swath_and_overlap
from controller_b1.geo import distance_m
from controller_b1.planar import Point

DEFAULT_OVERLAP = 0.2
"""eta, the overlap rate of adjacent swaths: 20 % in the paper (section 3.1)."""

_SLOPE_TOL = 1e-9
"""Boundary slopes (metres along the lanes per metre across) below this count as flat."""


@dataclass(frozen=True)
class Route:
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
    check_swath_and_overlap(swath_m, overlap)
    return 2.0 * (1.0 - float(overlap)) * float(swath_m)


def cell_routes(cell: Cell, swath_m: float, spacing_m: float, tol: float) -> list[Route]:
    """The four ways to cover a cell: entering at its low-t or high-t lane, from the floor or
    the ceiling side. Indexed by entry corner 2 * end + side."""
    lane_ts = _lane_positions(cell, spacing_m, tol)
    return [
        _cell_route(cell, lane_ts, end, side, swath_m, tol) for end in (0, 1) for side in (0, 1)
    ]


def _cell_route(
    cell: Cell, lane_ts: list[float], end: int, side: int, swath_m: float, tol: float
) -> Route:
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
        out = chain_piece(chain, t_from, t_to, tol)
        for s, t in out[1:] + out[-2::-1]:
            append_point(points, (s, t, TRANSIT))

    last = len(ts) - 1
    for k, t in enumerate(ts):
        start_side = side if k % 2 == 0 else 1 - side
        end_side = 1 - start_side
        start = (chain_at(chains[start_side], t), t)
        finish = (chain_at(chains[end_side], t), t)
        append_point(points, (*start, TRANSIT))
        if k == 0 and _end_strip_needs_excursion(
            chains[start_side], start_side, t, t_near, swath_m, tol
        ):
            excursion(start_side, t, t_near)
        if k == last and _end_strip_needs_excursion(
            chains[start_side], start_side, t, t_far, swath_m, tol
        ):
            excursion(start_side, t, t_far)
        append_point(points, (*start, LANE_START))
        append_point(points, (*finish, LANE_END))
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
            for s, t_mid in chain_between(chains[end_side], t, ts[k + 1], tol):
                append_point(points, (s, t_mid, TRANSIT))
    length = sum(distance_m(p[0], p[1], q[0], q[1]) for p, q in pairwise(points))
    exit_side = side if len(ts) % 2 == 0 else 1 - side
    return Route(tuple(points), tuple(lanes), length, 2 * end + side, 2 * (1 - end) + exit_side)


def append_point(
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


def corner_points(routes: list[Route]) -> list[Point]:
    """A cell's four corners (low-t lane floor end, its ceiling end, high-t lane floor end,
    its ceiling end), each the first point of the route that enters there."""
    by_corner = {route.entry_corner: route for route in routes}
    return [by_corner[corner].lanes[0][0] for corner in range(4)]


def _lane_positions(cell: Cell, spacing_m: float, tol: float) -> list[float]:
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
    slopes = _slopes(chain_piece(chain, t_a, t_b, tol))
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
    slopes = [outward * direction * k for k in _slopes(chain_piece(chain, t_lane, t_edge, tol))]
    if all(k <= _SLOPE_TOL for k in slopes):
        return False
    if not all(k >= -_SLOPE_TOL for k in slopes):
        return True
    c = math.sqrt(1.0 + max(k * k for k in slopes))
    return c * gap > swath_m + tol
