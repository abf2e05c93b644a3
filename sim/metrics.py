"""Coverage and safety metrics of a travelled path, as the README's section "SIL runs and what
they leave" defines coverage.

Pure functions of the world, the path and the parameters, on a raster of square cells sampled at
their centres (``resolution_m``, 0.25 m by default: 16 cells per square metre, so a cell is
1/20 of the vehicle's radius and the raster error on the fractions below stays under 1 %):

- F, the free space to cover: the area minus the obstacles, eroded by the vehicle radius (a cell
  counts if its centre is at least ``radius_m`` from every obstacle and, unless
  ``erode_area_edge=False``, from the area's edge), restricted to the cells reachable from the
  start through F (a 4-connected flood fill: a pocket that the vehicle cannot enter without
  touching an obstacle is not asked of it);
- swept: every cell within ``swath_m`` (w, the one-side swath) of the travelled polyline, split
  into the larboard (left of the direction of travel) and starboard parts the paper's Figure 5b
  shades in two colours; a cell can be on both sides of different legs;
- ``fraction = |F n swept| / |F|``.

The masks are rasterised row by row (:mod:`sim.raster`): each cell gets the answer of the direct
test at its centre, and a 400 x 300 m mission of 200 000 legs is scored in about a second.
Plus the path length and the clearance along a trajectory. numpy only.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np

from sim.raster import (
    Raster,
    component,
    nearest_cell,
    polygon_mask,
    raster_for,
    side_masks,
    swept_mask,
    window_bands,
)
from sim.world import CircleObstacle, Obstacle, World

__all__ = [
    "DEFAULT_RESOLUTION_M",
    "Coverage",
    "Raster",
    "boundary_distance",
    "clear_space",
    "contact_episodes",
    "coverage",
    "free_space",
    "inside_polygon",
    "obstacle_distance",
    "path_length_m",
    "raster_for",
    "signed_distance",
    "swept_masks",
    "trajectory_clearance_m",
]

DEFAULT_RESOLUTION_M = 0.25
"""Raster cell size for coverage (see the module docstring)."""


@dataclass(frozen=True)
class Coverage:
    """The coverage of one path: the masks (all of ``raster.shape``) and their measures."""

    raster: Raster
    free: np.ndarray
    """F: free, eroded and reachable cells."""
    swept: np.ndarray
    """Cells within w of the path."""
    fraction: float
    """|F n swept| / |F|."""
    free_m2: float
    covered_m2: float
    """|F n swept| in square metres."""
    path: np.ndarray
    """The scored polyline, (n, 2) metres, without consecutive repeats."""
    swath_m: float
    """w, the one-side swath."""
    reach: Any = None
    """What the report adds: the reachable area and what is not (:class:`sim.reach.Reach`)."""

    @cached_property
    def _sides(self) -> tuple[np.ndarray, np.ndarray]:
        return side_masks(self.path, self.swath_m, self.raster)

    @property
    def larboard(self) -> np.ndarray:
        """Swept cells on the left of the direction of travel (of some leg); computed when first
        asked for, since only the map shades the sides."""
        return self._sides[0]

    @property
    def starboard(self) -> np.ndarray:
        """Swept cells on the right of the direction of travel (of some leg)."""
        return self._sides[1]


def inside_polygon(
    x: np.ndarray, y: np.ndarray, points: Sequence[tuple[float, float]]
) -> np.ndarray:
    """Crossing-number point-in-polygon test over arrays of points: the numpy twin of
    :func:`controller_b1.planar.point_in_polygon` (tests/sim/test_geometry.py holds them equal)."""
    inside = np.zeros(np.shape(x), dtype=bool)
    n = len(points)
    for i in range(n):
        x1, y1 = points[i]
        x0, y0 = points[i - 1]
        if y0 == y1:
            continue
        crosses = (y1 > y) != (y0 > y)
        x_cross = (x0 - x1) * (y - y1) / (y0 - y1) + x1
        inside ^= crosses & (x < x_cross)
    return inside


def boundary_distance(
    x: np.ndarray, y: np.ndarray, points: Sequence[tuple[float, float]]
) -> np.ndarray:
    """Distance from each point to the polygon's boundary (unsigned), metres: the numpy twin of
    the smallest :func:`controller_b1.planar.segment_distance` over the polygon's edges
    (tests/sim/test_geometry.py holds them equal)."""
    best = np.full(np.shape(x), np.inf)
    n = len(points)
    for i in range(n):
        ax, ay = points[i]
        bx, by = points[(i + 1) % n]
        np.minimum(best, _segment_distance(x, y, ax, ay, bx, by), out=best)
    return best


def _segment_distance(
    x: np.ndarray, y: np.ndarray, ax: float, ay: float, bx: float, by: float
) -> np.ndarray:
    ex, ey = bx - ax, by - ay
    length2 = ex * ex + ey * ey
    qx, qy = x - ax, y - ay
    if length2 == 0.0:
        return np.hypot(qx, qy)
    s = np.clip((qx * ex + qy * ey) / length2, 0.0, 1.0)
    return np.hypot(qx - s * ex, qy - s * ey)


def obstacle_distance(world: World, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Signed distance from each point to the nearest obstacle (negative inside), inf if none."""
    best = np.full(np.shape(x), np.inf)
    for obstacle in world.obstacles:
        np.minimum(best, signed_distance(obstacle, x, y), out=best)
    return best


def signed_distance(obstacle: Obstacle, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Signed distance from each point to one obstacle (negative inside), metres: the numpy
    twin of :meth:`sim.world.World.obstacle_distances_m`."""
    if isinstance(obstacle, CircleObstacle):
        cx, cy = obstacle.center
        return np.hypot(x - cx, y - cy) - obstacle.radius_m
    d = boundary_distance(x, y, obstacle.points)
    return np.where(inside_polygon(x, y, obstacle.points), -d, d)


def _clear_near(
    free: np.ndarray,
    raster: Raster,
    bounds: tuple[float, float, float, float],
    reach_m: float,
    distance: Callable[[np.ndarray, np.ndarray], np.ndarray],
) -> None:
    """Clear the cells of ``free`` whose ``distance`` (to a shape inside ``bounds`` = (x_lo,
    y_lo, x_hi, y_hi)) is below ``reach_m``: only cells within ``reach_m`` of the bounds can
    be, so only that window is computed."""
    x_lo, y_lo, x_hi, y_hi = bounds
    rows, cols = raster.window(x_lo - reach_m, x_hi + reach_m, y_lo - reach_m, y_hi + reach_m)
    if rows.start >= rows.stop or cols.start >= cols.stop:
        return
    for band, columns, x, y in window_bands(raster, rows, cols):
        free[band, columns] &= distance(x, y) >= reach_m


def _bounds(points: Sequence[tuple[float, float]]) -> tuple[float, float, float, float]:
    xs = [p[0] for p in points]
    ys = [p[1] for p in points]
    return min(xs), min(ys), max(xs), max(ys)


def clear_space(
    world: World, radius_m: float, raster: Raster, erode_area_edge: bool = True
) -> np.ndarray:
    """Cells inside the area and at least ``radius_m`` from every obstacle (and from the area's
    edge if ``erode_area_edge``), connected or not. Each obstacle and each edge is tested only in
    the window of cells it can reach, with the same distances as :func:`obstacle_distance` and
    :func:`boundary_distance`."""
    free = polygon_mask(raster, [world.area])
    for obstacle in world.obstacles:
        if isinstance(obstacle, CircleObstacle):
            (cx, cy), r = obstacle.center, obstacle.radius_m
            bounds = (cx - r, cy - r, cx + r, cy + r)
        else:
            bounds = _bounds(obstacle.points)

        def distance(x: np.ndarray, y: np.ndarray, o: Obstacle = obstacle) -> np.ndarray:
            return signed_distance(o, x, y)

        _clear_near(free, raster, bounds, radius_m, distance)
    if erode_area_edge:
        n = len(world.area)
        for i in range(n):
            (ax, ay), (bx, by) = world.area[i], world.area[(i + 1) % n]

            def edge(x: np.ndarray, y: np.ndarray, e: Any = (ax, ay, bx, by)) -> np.ndarray:
                return _segment_distance(x, y, *e)

            bounds = (min(ax, bx), min(ay, by), max(ax, bx), max(ay, by))
            _clear_near(free, raster, bounds, radius_m, edge)
    return free


def free_space(
    world: World,
    start_xy: tuple[float, float],
    radius_m: float,
    raster: Raster,
    erode_area_edge: bool = True,
) -> np.ndarray:
    """F: cells inside the area, at least ``radius_m`` from every obstacle (and from the area's
    edge if ``erode_area_edge``), and 4-connected to the start's cell (or, if the start's own
    cell is not in F, to the F cell nearest the start)."""
    free = clear_space(world, radius_m, raster, erode_area_edge)
    if not free.any():
        return free
    seed = raster.cell_of(*start_xy)
    if not free[seed]:
        seed = nearest_cell(free, raster, *start_xy)
    return component(free, seed)


def _as_path(path_xy: Sequence[Sequence[float]] | np.ndarray) -> np.ndarray:
    """The path as an (n, 2) float array without consecutive repeats (hovering adds nothing)."""
    path = np.asarray(path_xy, dtype=float).reshape(-1, 2)
    if len(path) > 1:
        keep = np.ones(len(path), dtype=bool)
        keep[1:] = np.any(path[1:] != path[:-1], axis=1)
        path = path[keep]
    return path


def swept_masks(
    path_xy: Sequence[Sequence[float]] | np.ndarray, swath_m: float, raster: Raster
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(swept, larboard, starboard)``: cells within ``swath_m`` of the polyline, and those of
    them left / right of some leg's direction of travel (a cell on a leg's line is both),
    rasterised row by row (:func:`sim.raster.swept_mask`, :func:`sim.raster.side_masks`)."""
    path = _as_path(path_xy)
    return (swept_mask(path, swath_m, raster), *side_masks(path, swath_m, raster))


def coverage(
    world: World,
    path_xy: Sequence[Sequence[float]] | np.ndarray,
    start_xy: tuple[float, float],
    swath_m: float,
    radius_m: float,
    resolution_m: float = DEFAULT_RESOLUTION_M,
    erode_area_edge: bool = True,
) -> Coverage:
    """Coverage of a travelled path (README, "SIL runs and what they leave"): F, swept, and
    |F n swept| / |F|.

    ``path_xy``: the travelled (x, y) polyline, metres; ``start_xy``: where F's flood fill starts;
    ``swath_m``: w; ``radius_m``: the vehicle's radius. Raises ValueError if F is empty.
    """
    raster = raster_for(world.area, resolution_m)
    free = free_space(world, start_xy, radius_m, raster, erode_area_edge)
    free_cells = int(np.count_nonzero(free))
    if free_cells == 0:
        raise ValueError("coverage: no free space to cover (F is empty)")
    path = _as_path(path_xy)
    swept = swept_mask(path, swath_m, raster)
    covered_cells = int(np.count_nonzero(free & swept))
    cell_m2 = resolution_m * resolution_m
    return Coverage(
        raster=raster,
        free=free,
        swept=swept,
        fraction=covered_cells / free_cells,
        free_m2=free_cells * cell_m2,
        covered_m2=covered_cells * cell_m2,
        path=path,
        swath_m=float(swath_m),
    )


def path_length_m(path_xy: Sequence[Sequence[float]] | np.ndarray) -> float:
    """Length of the polyline in metres."""
    path = np.asarray(path_xy, dtype=float).reshape(-1, 2)
    if len(path) < 2:
        return 0.0
    return float(np.hypot(*np.diff(path, axis=0).T).sum())


def trajectory_clearance_m(
    world: World, path_xy: Sequence[Sequence[float]] | np.ndarray, radius_m: float
) -> np.ndarray:
    """Clearance (disk edge to nearest obstacle, metres, negative = overlap) at each point."""
    path = np.asarray(path_xy, dtype=float).reshape(-1, 2)
    return obstacle_distance(world, path[:, 0], path[:, 1]) - radius_m


def contact_episodes(clearance_m: Sequence[float] | np.ndarray) -> int:
    """Separate collisions in a clearance series: runs of samples below 0."""
    contact = np.asarray(clearance_m, dtype=float) < 0.0
    if contact.size == 0:
        return 0
    return int(contact[0]) + int(np.count_nonzero(contact[1:] & ~contact[:-1]))
