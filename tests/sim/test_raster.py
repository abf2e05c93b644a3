"""sim.raster against the direct per-cell tests it replaces (``tests/sim/raster_reference.py``):
polygons, swaths and their sides, connected regions, and the coverage of whole worlds."""

from __future__ import annotations

import itertools
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from sim import metrics, raster
from sim.worlds import generate
from sim.worlds.base import plan_for

sys.path.insert(0, str(Path(__file__).resolve().parent))
import raster_reference as reference


def star(rng: np.random.Generator, cx: float, cy: float, size: float, n: int) -> np.ndarray:
    angles = np.sort(rng.uniform(0.0, 2.0 * math.pi, n))
    radii = rng.uniform(0.3, 1.0, n) * size
    return np.c_[cx + radii * np.cos(angles), cy + radii * np.sin(angles)]


def test_polygon_masks_are_the_crossing_number_test_at_every_centre() -> None:
    """GIVEN seeded random star polygons (some reaching past the raster), and a ring with a hole
    WHEN rasterised row by row
    THEN every cell is what sim.metrics.inside_polygon says of its centre; with the hole, the
    outer ring's cells minus the hole's."""
    rng = np.random.default_rng(5)
    grid = raster.Raster(-3.0, -2.0, 0.25, (120, 160))
    x, y = grid.centres()
    for _ in range(20):
        points = star(rng, rng.uniform(0, 37), rng.uniform(0, 28), rng.uniform(2, 25), 12)
        ring = [tuple(p) for p in points]
        expected = metrics.inside_polygon(x, y, ring)
        assert np.array_equal(raster.polygon_mask(grid, [ring]), expected)
    outer = [(0.0, 0.0), (30.0, 0.0), (30.0, 20.0), (0.0, 20.0)]
    hole = [(10.0, 5.0), (20.0, 5.0), (15.0, 15.0)]
    expected = metrics.inside_polygon(x, y, outer) & ~metrics.inside_polygon(x, y, hole)
    assert np.array_equal(raster.polygon_mask(grid, [outer, hole]), expected)


def random_path(rng: np.random.Generator, n: int) -> np.ndarray:
    """A walk with short steps, sharp turns, reversals, a repeated point and a leg leaving the
    raster: every piece of the row-by-row swath gets exercised."""
    steps = rng.normal(0.0, 1.0, (n, 2)) * rng.choice([0.05, 0.3, 3.0], (n, 1))
    path = np.cumsum(steps, axis=0) + np.array([20.0, 15.0])
    path[n // 3] = path[n // 3 - 2]  # a reversal onto an earlier point
    path[n // 2 + 1] = path[n // 2]  # a zero-length leg
    path[-1] = (60.0, -10.0)  # outside the raster
    return path


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_swept_cells_and_sides_are_those_of_the_per_leg_raster(seed: int) -> None:
    """GIVEN a random walk of 400 steps over a 40 x 30 m raster
    WHEN the swath w = 5 m and its sides are rasterised row by row
    THEN the swept cells are exactly those within w of the path, and larboard and starboard
    those of the per-leg raster (a centre on a leg's own line may go either way by rounding:
    at most 2 cells in 19 200)."""
    rng = np.random.default_rng(seed)
    path = metrics._as_path(random_path(rng, 400))
    grid = raster.Raster(0.0, 0.0, 0.25, (120, 160))
    swept, larboard, starboard = metrics.swept_masks(path, 5.0, grid)
    old_swept, old_larboard, old_starboard = reference.swept_masks(path, 5.0, grid)
    assert 0 < old_swept.sum() < old_swept.size
    assert np.array_equal(swept, old_swept)
    assert np.count_nonzero(larboard ^ old_larboard) <= 2
    assert np.count_nonzero(starboard ^ old_starboard) <= 2
    single = metrics.swept_masks([(10.0, 10.0)], 2.0, grid)
    assert np.array_equal(single[0], reference.swept_masks([(10.0, 10.0)], 2.0, grid)[0])
    assert not single[1].any() and not single[2].any()


def test_the_connected_region_is_the_flood_fills() -> None:
    """GIVEN random masks of three densities (below, near and above the percolation threshold)
    WHEN the region 4-connected to a seed is taken run by run
    THEN it is the cell-by-cell flood fill's, and a seed outside the mask gives nothing; the
    nearest set cell to a point is the one the full-grid search finds."""
    rng = np.random.default_rng(9)
    grid = raster.Raster(0.0, 0.0, 1.0, (60, 80))
    for density in (0.45, 0.6, 0.8):
        mask = rng.random(grid.shape) < density
        seed = tuple(int(v) for v in np.argwhere(mask)[len(np.argwhere(mask)) // 2])
        assert np.array_equal(raster.component(mask, seed), reference.flood_fill(mask, seed))
        hole = tuple(int(v) for v in np.argwhere(~mask)[0])
        assert not raster.component(mask, hole).any()
        x, y = grid.centres()
        d2 = np.where(mask, (x - 33.3) ** 2 + (y - 21.7) ** 2, np.inf)
        expected = np.unravel_index(int(np.argmin(d2)), d2.shape)
        assert raster.nearest_cell(mask, grid, 33.3, 21.7) == expected


def flown_like(world_seed: int, family: str) -> tuple[metrics.World, np.ndarray, tuple]:
    """A generated world and a path like one B1 flies over it: its plan's lanes sampled every
    0.08 m (a control step at 0.8 m/s) with a weave of a few centimetres, cut off at 70 %."""
    scenario = generate(family, world_seed, width_m=80.0, height_m=50.0)
    start = (scenario.start_x_m, scenario.start_y_m)
    plan = plan_for(scenario.world.area, start, scenario.coverage.lane_heading_deg)
    corners = np.array([start, *((w.x_m, w.y_m) for w in plan.waypoints)])
    pieces = []
    for a, b in itertools.pairwise(corners):
        n = max(1, math.ceil(float(np.hypot(*(b - a))) / 0.08))
        pieces.append(a + (b - a) * (np.arange(n) / n)[:, None])
    path = np.vstack(pieces)
    t = np.arange(len(path))
    path = path + 0.03 * np.c_[np.sin(t / 7.0), np.cos(t / 5.0)]
    return scenario.world, path[: int(0.7 * len(path))], start


@pytest.mark.parametrize(
    ("family", "seed"), [("corners", 1), ("traps", 2), ("walls", 3), ("edges", 4), ("shapes", 5)]
)
def test_coverage_agrees_with_the_per_cell_raster_on_generated_worlds(
    family: str, seed: int
) -> None:
    """GIVEN generated 80 x 50 m worlds of five families and a path flown over 70 % of the plan
    WHEN coverage is scored row by row and by the per-cell raster
    THEN F is the same cells and the fractions agree within 0.001 (in fact exactly)."""
    world, path, start = flown_like(seed, family)
    fast = metrics.coverage(world, path, start, 5.0, 1.0)
    grid = fast.raster
    assert np.array_equal(fast.free, reference.free_space(world, start, 1.0, grid))
    expected = reference.coverage_fraction(world, path, start, 5.0, 1.0)
    assert 0.3 < expected < 0.999
    assert fast.fraction == pytest.approx(expected, abs=0.001)
