"""The numba kernels against the plain numpy reference, on seeded random windows and sweeps."""

from __future__ import annotations

import math

import numpy as np
import pytest

from avoider_b2 import reference
from avoider_b2.grid import CertaintyGrid
from avoider_b2.params import VfhParams
from avoider_b2.vfh.pipeline import Workspace, decide_window
from protocol import UNKNOWN_RANGE_M

DIVISORS = [d for d in range(1, 361) if 360 % d == 0]
SEED = 20240617


def _random_case(rng: np.random.Generator) -> dict[str, object]:
    sectors = int(rng.choice([360, 360, 180, 120, 72, 36, 8, 5, 1, int(rng.choice(DIVISORS))]))
    window = int(rng.choice([3, 7, 15, 31, 61]))
    tau_low = float(rng.uniform(0.0, 3000.0))
    params = VfhParams(
        sectors=sectors,
        window_cells=window,
        grid_cells=max(window, 16),
        robot_radius_m=float(rng.uniform(0.1, 2.0)),
        safety_distance_m=float(rng.uniform(0.0, 5.0)),
        s_max=int(rng.integers(1, 40)),
        mask_certainty=int(rng.integers(1, 16)),
        tau_low=tau_low,
        tau_high=tau_low + float(rng.uniform(0.0, 20000.0)),
        magnitude_a=float(rng.uniform(1.0, 20.0)),
        cell_m=float(rng.uniform(0.2, 1.0)),
    )
    density = rng.uniform(0.0, 0.4)
    cells = np.where(
        rng.random((window, window)) < density, rng.integers(1, 16, (window, window)), 0
    )
    half = window // 2
    previous = math.nan if rng.random() < 0.2 else float(rng.uniform(0.0, 360.0))
    return {
        "window": cells.astype(np.uint8),
        "px": half + float(rng.random()),
        "py": half + float(rng.random()),
        "params": params,
        "heading_deg": float(rng.uniform(0.0, 360.0)),
        "target_deg": float(rng.uniform(0.0, 360.0)),
        "previous_deg": previous,
        "turning_radius_m": 0.0 if rng.random() < 0.3 else float(rng.uniform(0.1, 6.0)),
        "previous_binary": (rng.random(sectors) < 0.5).astype(np.uint8),
    }


def test_stages_match_the_reference_on_1000_random_windows() -> None:
    """GIVEN 1000 seeded random windows (density 0-40 %, certainty 1-15), vehicle offsets,
    sector counts (divisors of 360), radii, thresholds, weights, turning radii and previous
    states
    WHEN the numba stages and the numpy reference decide
    THEN H^P, H^B and H^M agree sector for sector, the candidates candidate for candidate and
    the chosen direction exactly; the turning limits agree to 1e-9 deg."""
    rng = np.random.default_rng(SEED)
    work: Workspace | None = None
    blocked_seen = free_seen = masked_seen = 0
    for index in range(1000):
        case = _random_case(rng)
        params = case["params"]
        assert isinstance(params, VfhParams)
        if (
            work is None
            or work.window_cells != params.window_cells
            or work.sectors != params.sectors
        ):
            work = Workspace(params.window_cells, params.sectors)
        got = decide_window(**case, work=work)  # type: ignore[arg-type]
        want = reference.decide_window(**case)  # type: ignore[arg-type]
        where = f"case {index} (seed {SEED})"
        assert np.array_equal(got.primary, want.primary), where
        assert np.array_equal(got.binary, want.binary), where
        assert np.array_equal(got.masked, want.masked), where
        assert np.array_equal(got.candidates_deg, want.candidates_deg), where
        assert got.heading_deg == want.heading_deg, where
        assert got.right_deg == pytest.approx(want.right_deg, abs=1e-9), where
        assert got.left_deg == pytest.approx(want.left_deg, abs=1e-9), where
        blocked_seen += got.heading_deg is None
        free_seen += got.heading_deg is not None
        masked_seen += bool((got.masked != got.binary).any())
    assert blocked_seen > 100 and free_seen > 500 and masked_seen > 100


def test_grid_fusion_matches_the_reference_on_random_sweeps() -> None:
    """GIVEN 300 seeded random grids (cell 0.2-1 m, 16-96 cells, 20 % occupied) and sweeps of
    1-360 pings at random bearings: echoes, no-echoes, unknowns, some beyond the grid
    WHEN the numba kernel and the numpy reference fuse them
    THEN the grids agree cell for cell."""
    rng = np.random.default_rng(SEED + 1)
    for index in range(300):
        grid = CertaintyGrid(
            cell_m=float(rng.uniform(0.2, 1.0)),
            cells=int(rng.integers(16, 97)),
            echo_increment=int(rng.integers(1, 6)),
            free_decrement=int(rng.integers(0, 3)),
            certainty_max=int(rng.integers(5, 30)),
        )
        x, y = (float(v) for v in rng.uniform(-500.0, 500.0, 2))
        grid.recentre(x, y)
        occupied = rng.random(grid.certainty.shape) < 0.2
        grid.certainty[:] = np.where(occupied, rng.integers(0, grid.certainty_max + 1), 0)
        before = grid.region()
        pings = int(rng.choice([1, 5, 40, 360]))
        max_range_m = float(rng.uniform(2.0, 40.0))
        bearings = rng.uniform(0.0, 360.0, pings).astype(np.float32)
        if rng.random() < 0.3:
            bearings = np.round(bearings).astype(np.float32) % 360
        ranges = rng.uniform(0.0, max_range_m, pings).astype(np.float32)
        kind = rng.random(pings)
        ranges[kind < 0.2] = np.float32(max_range_m + 1.0)
        ranges[kind > 0.9] = UNKNOWN_RANGE_M
        assert grid.ox is not None and grid.oy is not None
        ux, uy = x / grid.cell_m - grid.ox, y / grid.cell_m - grid.oy
        grid.fuse(x, y, bearings, ranges, max_range_m)
        want = reference.fuse_pings(
            before,
            ux,
            uy,
            grid.cell_m,
            bearings,
            ranges,
            max_range_m,
            grid.echo_increment,
            grid.free_decrement,
            grid.certainty_max,
        )
        assert np.array_equal(grid.region(), want), f"sweep {index} (seed {SEED + 1})"
