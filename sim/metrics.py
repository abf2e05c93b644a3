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

Plus the path length and the clearance along a trajectory. numpy only.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from sim.world import CircleObstacle, World

DEFAULT_RESOLUTION_M = 0.25
"""Raster cell size for coverage (see the module docstring)."""


@dataclass(frozen=True)
class Raster:
    """A grid of ``shape = (rows, cols)`` square cells of ``resolution_m``; cell (i, j) has its
    centre at ``(x0_m + (j + 0.5) res, y0_m + (i + 0.5) res)`` (row 0 is the southern edge)."""

    x0_m: float
    y0_m: float
    resolution_m: float
    shape: tuple[int, int]

    def centres(self) -> tuple[np.ndarray, np.ndarray]:
        """Cell-centre coordinates ``(x, y)``, each of ``shape``."""
        rows, cols = self.shape
        xs = self.x0_m + (np.arange(cols) + 0.5) * self.resolution_m
        ys = self.y0_m + (np.arange(rows) + 0.5) * self.resolution_m
        return np.meshgrid(xs, ys)

    def extent(self) -> tuple[float, float, float, float]:
        """``(left, right, bottom, top)`` in metres, as matplotlib's ``imshow(extent=...)``."""
        rows, cols = self.shape
        res = self.resolution_m
        return self.x0_m, self.x0_m + cols * res, self.y0_m, self.y0_m + rows * res

    def cell_of(self, x_m: float, y_m: float) -> tuple[int, int]:
        """The (row, col) holding a point, clipped to the grid."""
        rows, cols = self.shape
        j = math.floor((x_m - self.x0_m) / self.resolution_m)
        i = math.floor((y_m - self.y0_m) / self.resolution_m)
        return min(max(i, 0), rows - 1), min(max(j, 0), cols - 1)


@dataclass(frozen=True)
class Coverage:
    """The coverage of one path: the masks (all of ``raster.shape``) and their measures."""

    raster: Raster
    free: np.ndarray
    """F: free, eroded and reachable cells."""
    swept: np.ndarray
    """Cells within w of the path."""
    larboard: np.ndarray
    """Swept cells on the left of the direction of travel (of some leg)."""
    starboard: np.ndarray
    """Swept cells on the right of the direction of travel (of some leg)."""
    fraction: float
    """|F n swept| / |F|."""
    free_m2: float
    covered_m2: float
    """|F n swept| in square metres."""


def raster_for(area: Sequence[tuple[float, float]], resolution_m: float) -> Raster:
    """The raster over the area's bounding box, its origin on the box's south-west corner."""
    if not resolution_m > 0.0:
        raise ValueError(f"resolution_m: must be > 0, got {resolution_m}")
    xs = [p[0] for p in area]
    ys = [p[1] for p in area]
    cols = max(1, math.ceil((max(xs) - min(xs)) / resolution_m - 1e-9))
    rows = max(1, math.ceil((max(ys) - min(ys)) / resolution_m - 1e-9))
    return Raster(min(xs), min(ys), resolution_m, (rows, cols))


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
        if isinstance(obstacle, CircleObstacle):
            cx, cy = obstacle.center
            d = np.hypot(x - cx, y - cy) - obstacle.radius_m
        else:
            d = boundary_distance(x, y, obstacle.points)
            d = np.where(inside_polygon(x, y, obstacle.points), -d, d)
        np.minimum(best, d, out=best)
    return best


def flood_fill(mask: np.ndarray, seed: tuple[int, int]) -> np.ndarray:
    """The cells of ``mask`` 4-connected to ``seed`` (empty if the seed is not in the mask)."""
    reached = np.zeros_like(mask, dtype=bool)
    if not mask[seed]:
        return reached
    reached[seed] = True
    while True:
        grown = reached.copy()
        grown[1:, :] |= reached[:-1, :]
        grown[:-1, :] |= reached[1:, :]
        grown[:, 1:] |= reached[:, :-1]
        grown[:, :-1] |= reached[:, 1:]
        grown &= mask
        if np.array_equal(grown, reached):
            return reached
        reached = grown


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
    x, y = raster.centres()
    free = inside_polygon(x, y, world.area) & (obstacle_distance(world, x, y) >= radius_m)
    if erode_area_edge:
        free &= boundary_distance(x, y, world.area) >= radius_m
    if not free.any():
        return free
    seed = raster.cell_of(*start_xy)
    if not free[seed]:
        d2 = np.where(free, (x - start_xy[0]) ** 2 + (y - start_xy[1]) ** 2, np.inf)
        seed = np.unravel_index(int(np.argmin(d2)), d2.shape)
    return flood_fill(free, (int(seed[0]), int(seed[1])))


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
    them left / right of some leg's direction of travel (a cell on a leg's line is both)."""
    rows, cols = raster.shape
    swept = np.zeros(raster.shape, dtype=bool)
    larboard = np.zeros(raster.shape, dtype=bool)
    starboard = np.zeros(raster.shape, dtype=bool)
    path = _as_path(path_xy)
    if len(path) == 0:
        return swept, larboard, starboard
    res, x0, y0 = raster.resolution_m, raster.x0_m, raster.y0_m
    legs = [(path[0], path[0])] if len(path) == 1 else list(itertools.pairwise(path))
    for a, b in legs:
        j_lo = max(0, math.floor((min(a[0], b[0]) - swath_m - x0) / res))
        j_hi = min(cols, math.ceil((max(a[0], b[0]) + swath_m - x0) / res) + 1)
        i_lo = max(0, math.floor((min(a[1], b[1]) - swath_m - y0) / res))
        i_hi = min(rows, math.ceil((max(a[1], b[1]) + swath_m - y0) / res) + 1)
        if j_lo >= j_hi or i_lo >= i_hi:
            continue
        xs = x0 + (np.arange(j_lo, j_hi) + 0.5) * res
        ys = y0 + (np.arange(i_lo, i_hi) + 0.5) * res
        x, y = np.meshgrid(xs, ys)
        near = _segment_distance(x, y, a[0], a[1], b[0], b[1]) <= swath_m
        window = (slice(i_lo, i_hi), slice(j_lo, j_hi))
        swept[window] |= near
        dx, dy = b[0] - a[0], b[1] - a[1]
        if dx == 0.0 and dy == 0.0:
            continue
        # x east, y north: a positive cross product lies anticlockwise, to the left of travel.
        cross = dx * (y - a[1]) - dy * (x - a[0])
        larboard[window] |= near & (cross >= 0.0)
        starboard[window] |= near & (cross <= 0.0)
    return swept, larboard, starboard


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
    free_cells = int(free.sum())
    if free_cells == 0:
        raise ValueError("coverage: no free space to cover (F is empty)")
    swept, larboard, starboard = swept_masks(path_xy, swath_m, raster)
    covered_cells = int((free & swept).sum())
    cell_m2 = resolution_m * resolution_m
    return Coverage(
        raster=raster,
        free=free,
        swept=swept,
        larboard=larboard,
        starboard=starboard,
        fraction=covered_cells / free_cells,
        free_m2=free_cells * cell_m2,
        covered_m2=covered_cells * cell_m2,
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
