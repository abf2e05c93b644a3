"""Dead ends: is the vehicle in a pocket whose free exits are all narrower than the safe passing
width 2 r_rs, and how does it get out (issue 13 item 5; the ``traps`` world family).

Pure and standard library only (it runs on B1). World metres.

**The way out.** From the vehicle, a Dijkstra search over the cells where it keeps r_r + d_s / 2
from every confirmed echo (or, if there is no such way, r_r: where its disk fits) to the nearest
``safe`` cell (r_rs from every echo) whose safe component holds a goal; then A* over the safe
cells to the goal of that component nearest (in a straight line) where it got out; both pulled
straight (:mod:`.gridpath`). Goals are the caller's (where the interrupted leg goes on past the
obstacle, then the remaining plan's next waypoints) or, if it gives none, the representative
points of the map's uncovered regions.

**Which goal.** The caller's goals are taken in its order: the first one in the safe component
the backing out reached. The nearest as the crow flies skipped what lay between: on a lane that
ran under a C's arm, the way out led to the far end of the next lane, 57 m off, past the rest
of both lanes and through the C's unseen back wall. Without goals of the caller's, the nearest
region to the way out is the one (no order is better than the transit's length).

**Trapped** means the first part, the backing out below the safe clearance, is longer than r_rs
plus a cell: a vehicle beside a wall in open water needs at most that to step away from it,
while in a pocket narrower than 2 r_rs every way out runs closer than r_rs to the walls until the
mouth. A pocket at least 2 r_rs wide is not a trap by this test: its way out is an ordinary
safe path, which :func:`find_escape` returns all the same (the vehicle facing the closed end of a
wide U needs it as much).
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from controller_b1.coverage.plan import TRANSIT, Waypoint
from controller_b1.covermap import CoverMap
from controller_b1.gridpath import (
    SQRT2,
    Router,
    clearance_mask,
    nearest_set_cell,
    path_length_m,
    pull_straight,
)
from controller_b1.gridruns import Components
from controller_b1.planar import Point
from controller_b1.revisit import DEFAULT_CONFIG, Geometry, RevisitConfig

BACKING_SHARES = (0.5, 0.0)
"""The clearance the backing out keeps, r_r plus these shares of d_s, the first that finds a
way: down the middle of a pocket if it has room (a 5 m pocket leaves a 1 m band at r_r + d_s /
2), along a wall at the body's own clearance only if it has not."""


@dataclass(frozen=True)
class Escape:
    """The way from the pose to a goal. ``waypoints``: all ``transit``, the last one the goal;
    ``trapped``: the vehicle is in a pocket whose free exits are all narrower than 2 r_rs;
    ``backing_m``: the length flown below the safe clearance before the safe cells are reached;
    ``length_m``: the whole way; ``goal``: the goal led to, world metres (the last waypoint is
    the goal itself if it keeps r_rs from every echo, else the nearest cell that does)."""

    waypoints: tuple[Waypoint, ...]
    trapped: bool
    backing_m: float
    length_m: float
    goal: Point


def find_escape(
    cmap: CoverMap,
    pose: Sequence[float],
    geometry: Geometry,
    goals: Sequence[Sequence[float]] = (),
    config: RevisitConfig = DEFAULT_CONFIG,
) -> Escape | None:
    """The way out from ``pose`` (x, y) to the first of ``goals`` it can reach (or to the
    nearest of the uncovered regions' points if ``goals`` is empty), within
    ``config.dead_end_window_m`` of the pose; None if no goal is reachable that way. Raises
    ValueError naming a bad argument."""
    geometry.check()
    start = (float(pose[0]), float(pose[1]))
    if not all(math.isfinite(v) for v in start):
        raise ValueError(f"pose: must be finite, got {pose!r}")
    hits = config.echo_min_hits
    r_rs = geometry.clearance_m
    # Out means where the revisit routes go (Geometry.centre_routes).
    safe = clearance_mask(cmap, r_rs, hits, centres=geometry.centre_routes)
    parts = Components(safe, cmap.rows, cmap.cols)
    targets = _goal_cells(cmap, safe, parts, goals, r_rs, config)
    if not targets:
        return None
    labels = {label for label, _ in targets.values()}
    window = max(1, math.ceil(config.dead_end_window_m / cmap.cell_m))
    found = None
    for share in BACKING_SHARES:
        clearance = geometry.radius_m + share * geometry.safety_m
        body = clearance_mask(cmap, clearance, hits)
        first = cmap.cell_of(*start)
        if first < 0 or not body[first]:
            first = nearest_set_cell(cmap, body, start[0], start[1], clearance + cmap.cell_m)
        if first >= 0:
            found = _backing(
                cmap, body, first, window, lambda cell: _label(parts, cmap, cell) in labels
            )
        if found is not None:
            break
    if found is None:
        return None
    cells = found
    skip = 1 if cmap.cell_of(*start) == cells[0] else 0
    centres = [cmap.centre_of(index) for index in cells[skip:]]
    backing = pull_straight(cmap, body, start, centres) if centres else []
    exit_point = backing[-1] if backing else start
    label = _label(parts, cmap, cells[-1])
    reached = [p for p, (lab, _) in targets.items() if lab == label]
    goal = reached[0] if goals else min(reached, key=lambda p: math.dist(exit_point, p))
    # The way out ends where the goal is reached from: the goal itself when it is safe, else its
    # nearest safe cell. An escape is flown inside r_rs by design (B1 steps on its own where VFH+
    # says "blocked"), so it must not lead on towards a goal that lies against an obstacle; once
    # it ends, the interrupted mission flies to that goal under its own rules (VFH+ and the leg
    # that ends r_rs short of an obstacle).
    onward = Router(cmap, safe, config.unknown_cost).route(exit_point, targets[goal][1])
    backing_m = path_length_m(start, backing)
    points = [*backing, *onward]
    return Escape(
        tuple(Waypoint(x, y, TRANSIT) for x, y in points),
        backing_m > r_rs + cmap.cell_m,
        backing_m,
        path_length_m(start, points),
        goal,
    )


def _label(parts: Components, cmap: CoverMap, cell: int) -> int:
    row, col = divmod(cell, cmap.cols)
    return parts.label_at(row, col)


def _goal_cells(
    cmap: CoverMap,
    safe: bytearray,
    parts: Components,
    goals: Sequence[Sequence[float]],
    r_rs: float,
    config: RevisitConfig,
) -> dict[Point, tuple[int, Point]]:
    """Each goal's safe component and the safe point it is reached from (itself if its cell is
    safe, else the nearest safe cell's centre within r_rs plus a cell); unreachable goals left
    out."""
    if goals:
        points = [(float(g[0]), float(g[1])) for g in goals]
    else:
        regions = cmap.uncovered_regions(config.min_region_m2, config.echo_min_hits)
        points = [r.point for r in regions]
    out: dict[Point, tuple[int, Point]] = {}
    for p in points:
        index = cmap.cell_of(*p)
        reach = p
        if index < 0 or not safe[index]:
            index = nearest_set_cell(cmap, safe, p[0], p[1], r_rs + cmap.cell_m)
            if index < 0:
                continue
            reach = cmap.centre_of(index)
        out[p] = (_label(parts, cmap, index), reach)
    return out


def _backing(
    cmap: CoverMap, body: bytearray, start: int, window: int, done: Callable[[int], bool]
) -> list[int] | None:
    """Dijkstra over ``body`` cells from ``start``, within ``window`` cells (Chebyshev), to the
    nearest cell for which ``done(cell)`` holds; the cell path, or None."""
    cols, rows = cmap.cols, cmap.rows
    si, sj = divmod(start, cols)
    cost: dict[int, float] = {start: 0.0}
    parent: dict[int, int] = {}
    heap = [(0.0, start)]
    while heap:
        g, cell = heapq.heappop(heap)
        if g > cost[cell]:
            continue
        if done(cell):
            path = [cell]
            while path[-1] != start:
                path.append(parent[path[-1]])
            path.reverse()
            return path
        i, j = divmod(cell, cols)
        for dj, di in ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)):
            ni, nj = i + di, j + dj
            if not (0 <= ni < rows and 0 <= nj < cols):
                continue
            if abs(ni - si) > window or abs(nj - sj) > window:
                continue
            nb = ni * cols + nj
            if not body[nb]:
                continue
            if di and dj and not (body[i * cols + nj] and body[ni * cols + j]):
                continue
            ng = g + (SQRT2 if di and dj else 1.0)
            if ng < cost.get(nb, math.inf):
                cost[nb] = ng
                parent[nb] = cell
                heapq.heappush(heap, (ng, nb))
    return None
