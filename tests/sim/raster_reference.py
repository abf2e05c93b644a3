"""The coverage raster as it was computed leg by leg before :mod:`sim.raster`: kept here, in the
tests only, as the independent check of the row-by-row masks (``tests/sim/test_raster.py``).

Every cell is tested directly at its centre: a meshgrid per leg for the swath, the full-grid
distance to every obstacle and edge for F, and a 4-connected flood fill grown one cell per step.
Slow (a 400 x 300 m mission takes about 20 s), and simple enough to check by reading.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np

from sim.metrics import (
    _as_path,
    _segment_distance,
    boundary_distance,
    inside_polygon,
    obstacle_distance,
)
from sim.raster import Raster, raster_for
from sim.world import World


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
    """F by direct tests of every cell, then the flood fill from the start (or nearest) cell."""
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


def swept_masks(
    path_xy: Sequence[Sequence[float]] | np.ndarray, swath_m: float, raster: Raster
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(swept, larboard, starboard)`` by a distance test of every cell in each leg's window."""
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
        cross = dx * (y - a[1]) - dy * (x - a[0])
        larboard[window] |= near & (cross >= 0.0)
        starboard[window] |= near & (cross <= 0.0)
    return swept, larboard, starboard


def coverage_fraction(
    world: World,
    path_xy: Sequence[Sequence[float]] | np.ndarray,
    start_xy: tuple[float, float],
    swath_m: float,
    radius_m: float,
    resolution_m: float = 0.25,
) -> float:
    """|F n swept| / |F| as the raster computed it."""
    raster = raster_for(world.area, resolution_m)
    free = free_space(world, start_xy, radius_m, raster)
    swept, _, _ = swept_masks(path_xy, swath_m, raster)
    return int((free & swept).sum()) / int(free.sum())
