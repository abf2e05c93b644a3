"""The geofence as VFH+ sees it: virtual obstacle cells laid over the certainty grid.

The fence is the survey area grown by ``margin_m``; the vehicle's centre must stay inside it, and
outside every no-go zone. VFH+ keeps the centre ``r_rs`` from every obstacle cell, so the fence
becomes a band of cells of full certainty ``r_rs - slack_m`` outside the fence line (the centre
then stops ``slack_m`` inside it, room for the heading a step takes to change), and a no-go zone
becomes its own outline. Being obstacles, both go through the same four stages as anything the
sounder found: no heading that leads out of the fence ever survives the masked histogram, as
ArduPilot's avoidance treats its fence as an obstacle.

The band is laid over a copy of the grid at decision time, only when the active window reaches
it, and never enters the grid itself: echoes and free beams never touch it, and it cannot be
forgotten.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

Polygon = np.ndarray
"""float64[n, 2]: x east, y north, metres."""


def _as_polygon(flat: Sequence[float]) -> Polygon:
    points = np.asarray(flat, dtype=np.float64).reshape(-1, 2)
    if len(points) < 3:
        raise ValueError(f"a polygon needs at least 3 points, got {len(points)}")
    return points


def _inside(points: np.ndarray, polygon: Polygon) -> np.ndarray:
    """Even-odd point-in-polygon for many points at once (bool[m])."""
    x, y = points[:, 0], points[:, 1]
    inside = np.zeros(len(points), dtype=bool)
    ax, ay = polygon[:, 0], polygon[:, 1]
    bx, by = np.roll(ax, -1), np.roll(ay, -1)
    for k in range(len(polygon)):
        straddles = (ay[k] > y) != (by[k] > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            cross_x = ax[k] + (y - ay[k]) * (bx[k] - ax[k]) / (by[k] - ay[k])
        inside ^= straddles & (x < cross_x)
    return inside


def _boundary_distance(points: np.ndarray, polygon: Polygon) -> np.ndarray:
    """Distance from each point to the polygon's boundary (float64[m])."""
    best = np.full(len(points), np.inf)
    ax, ay = polygon[:, 0], polygon[:, 1]
    bx, by = np.roll(ax, -1), np.roll(ay, -1)
    for k in range(len(polygon)):
        ex, ey = bx[k] - ax[k], by[k] - ay[k]
        length2 = ex * ex + ey * ey
        px, py = points[:, 0] - ax[k], points[:, 1] - ay[k]
        t = np.clip((px * ex + py * ey) / length2, 0.0, 1.0) if length2 > 0 else 0.0
        best = np.minimum(best, np.hypot(px - t * ex, py - t * ey))
    return best


class Fence:
    """The fence of one session: ``area`` and ``nogo`` polygons (flat x, y sequences, world
    metres), ``margin_m``, and the VFH+ clearance ``r_rs_m`` it is enforced with."""

    def __init__(
        self,
        area: Sequence[float],
        nogo: Sequence[Sequence[float]],
        margin_m: float,
        r_rs_m: float,
        cell_m: float,
        slack_m: float = 0.5,
        band_m: float = 1.5,
    ) -> None:
        if not (math.isfinite(margin_m) and margin_m >= 0.0):
            raise ValueError(f"margin_m: must be >= 0, got {margin_m}")
        self.area = _as_polygon(area)
        self.nogo = [_as_polygon(zone) for zone in nogo]
        self.margin_m = float(margin_m)
        self.cell_m = float(cell_m)
        # Where the band starts outside the area's boundary, and how thick it is: thick enough
        # that no beam of cells can be stepped over between two decisions.
        self.band_from_m = max(0.0, self.margin_m + r_rs_m - slack_m)
        self.band_m = max(band_m, 2.0 * cell_m)
        self._cache_key: tuple[int, int, int] | None = None
        self._cache: tuple[np.ndarray, np.ndarray] | None = None

    @classmethod
    def from_wire(
        cls, polygons: Sequence[Sequence[float]], margin_m: float, r_rs_m: float, cell_m: float
    ) -> Fence:
        """The fence of a HELLO's ``fence_m`` (area first, then no-go zones)."""
        return cls(polygons[0], polygons[1:], margin_m, r_rs_m, cell_m)

    def cells(self, i0: int, j0: int, window_cells: int) -> tuple[np.ndarray, np.ndarray]:
        """The world cells (I, J arrays) of the window with lower-left world cell (``i0``,
        ``j0``) that are fence or no-go obstacle cells (cached per window position)."""
        key = (i0, j0, window_cells)
        if key == self._cache_key and self._cache is not None:
            return self._cache
        u = np.arange(window_cells)
        grid_i, grid_j = np.meshgrid(i0 + u, j0 + u, indexing="ij")
        ii, jj = grid_i.ravel(), grid_j.ravel()
        centres = np.column_stack(((ii + 0.5) * self.cell_m, (jj + 0.5) * self.cell_m))
        blocked = np.zeros(len(centres), dtype=bool)
        lo, hi = centres.min(axis=0), centres.max(axis=0)
        middle = (lo + hi)[None, :] / 2.0
        half_diagonal = float(np.hypot(*(hi - lo))) / 2.0 + self.cell_m
        clear_inside = (
            bool(_inside(middle, self.area)[0])
            and float(_boundary_distance(middle, self.area)[0]) > half_diagonal
        )
        if not clear_inside:
            outside = ~_inside(centres, self.area)
            gap = _boundary_distance(centres, self.area)
            blocked |= outside & (gap >= self.band_from_m) & (gap <= self.band_from_m + self.band_m)
        for zone in self.nogo:
            zlo, zhi = zone.min(axis=0), zone.max(axis=0)
            if np.any(hi < zlo - 1.0) or np.any(lo > zhi + 1.0):
                continue
            inside = _inside(centres, zone)
            blocked |= inside & (_boundary_distance(centres, zone) <= self.band_m)
        result = (ii[blocked], jj[blocked])
        self._cache_key, self._cache = key, result
        return result

    def overlay(
        self,
        certainty: np.ndarray,
        i0: int,
        j0: int,
        window_cells: int,
        value: int,
        centre: tuple[float, float],
        reach_m: float,
    ) -> np.ndarray:
        """``certainty`` (the grid's rolling storage) with the window's fence cells within
        ``reach_m`` of ``centre`` at ``value``: a copy when there are any, else ``certainty``
        itself.

        The reach is the target's distance plus r_rs: VFH+ blocks a direction for an obstacle
        however far beyond the target it lies, and a lane end on the area's edge, 2 m from the
        target, must not be refused for the fence 6 m behind it."""
        ii, jj = self.cells(i0, j0, window_cells)
        if len(ii) and np.isfinite(reach_m):
            near = (
                np.hypot((ii + 0.5) * self.cell_m - centre[0], (jj + 0.5) * self.cell_m - centre[1])
                <= reach_m
            )
            ii, jj = ii[near], jj[near]
        if len(ii) == 0:
            return certainty
        n = certainty.shape[0]
        out = certainty.copy()
        out[ii % n, jj % n] = value
        return out

    def outside_m(self, x_m: float, y_m: float) -> float:
        """How far the point lies beyond the fence line (0 inside the fence)."""
        point = np.array([[x_m, y_m]])
        if _inside(point, self.area)[0]:
            return 0.0
        return max(0.0, float(_boundary_distance(point, self.area)[0]) - self.margin_m)
