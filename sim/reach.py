"""What the vehicle can reach with its safety margin, and what it cannot and why: the part of the
coverage report that is fair to the margin (README, "SIL runs and what they leave").

Coverage keeps its definition, F being the free area eroded by the vehicle radius r_r
(:mod:`sim.metrics`). Beside it:

- **The reachable free area** R(d): the vehicle's centre may be anywhere inside the fence (the
  survey area grown by ``fence_margin_m``) and at least r_r + d from every obstacle. Take the
  connected part of those centres that holds the start (or, if the start is not among them, the
  part nearest it), grow it back by r_r + d (the water the vehicle and its margin sweep) and
  clip it to F's free area. So a passage narrower than the safe passing width 2 (r_r + d) cuts
  off what lies beyond it, and a region reachable only round the outside of the fence is cut
  off too. R(d_s), with the safety distance the run flew, is what coverage of the reachable area
  is scored on.
- **What the margin costs:** |R(0)| - |R(d_s)|, the area that only a smaller margin would reach,
  so that neither a large margin nor a small one hides its cost.
- **Unreachable regions**, the free area outside R(d_s), each with its area and the first
  reason that holds: ``narrow_passage`` (inside R(0): the bare vehicle would get there inside
  the fence, so only a passage narrower than the safe passing width leads there; these pieces
  add up to the margin's cost), ``outside_fence`` (reachable only round the outside of the
  fence: inside R(0) with the fence lifted) and ``enclosed`` (no passage at all, even for the
  bare vehicle with no fence).

Exact polygon geometry (shapely; arcs as 32 chords a quarter circle, a few tenths of a millimetre
off), host only. The raster the coverage is counted on gets R through :func:`reachable_mask`.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Point, Polygon, box
from shapely.geometry.base import BaseGeometry

from sim.raster import Raster, polygon_mask
from sim.world import CircleObstacle, World

DEFAULT_FENCE_MARGIN_M = 2.0
"""The fence beyond the survey area when the run's records name none (B1's default)."""
QUAD_SEGS = 32
"""Chords per quarter circle of every buffer: arcs within 0.05 % of their radius."""
MIN_REGION_M2 = 0.5
"""Unreachable pieces smaller than this are counted in the totals but not listed one by one."""
SLIVER_M2 = 1e-6
"""Pieces below this are rounding between two buffers of one boundary, not area."""
REASONS = ("enclosed", "narrow_passage", "outside_fence")


@dataclass(frozen=True)
class Region:
    """One connected unreachable piece of the free area."""

    reason: str
    area_m2: float
    centroid_m: tuple[float, float]
    bounds_m: tuple[float, float, float, float]
    shape: BaseGeometry

    def as_dict(self) -> dict[str, Any]:
        return {
            "reason": self.reason,
            "area_m2": round(self.area_m2, 3),
            "centroid_m": [round(v, 2) for v in self.centroid_m],
            "bounds_m": [round(v, 2) for v in self.bounds_m],
        }


@dataclass(frozen=True)
class Reach:
    """The reachable free area of one run and what lies outside it."""

    radius_m: float
    safety_distance_m: float
    fence_margin_m: float
    fence: BaseGeometry
    free: BaseGeometry
    """F's free area, connected or not: the area eroded by r_r, less the obstacles grown by r_r."""
    reachable: BaseGeometry
    """R(d_s): reachable with the safety distance, inside the fence."""
    reachable_bare: BaseGeometry
    """R(0): reachable by the bare vehicle, inside the fence."""
    regions: tuple[Region, ...]
    """Listed regions (at least :data:`MIN_REGION_M2`), largest first."""
    by_reason_m2: dict[str, float]
    """Every unreachable piece's area, by reason."""

    @property
    def safe_passing_width_m(self) -> float:
        """2 (r_r + d_s): the narrowest passage the vehicle may take with its margin."""
        return 2.0 * (self.radius_m + self.safety_distance_m)

    @property
    def margin_unreachable_m2(self) -> float:
        """|R(0)| - |R(d_s)|: what the margin makes unreachable."""
        return max(0.0, self.reachable_bare.area - self.reachable.area)

    @property
    def unreachable_m2(self) -> float:
        return float(sum(self.by_reason_m2.values()))


def obstacle_shapes(world: World) -> BaseGeometry:
    """The obstacles as one (multi)polygon."""
    shapes = []
    for obstacle in world.obstacles:
        if isinstance(obstacle, CircleObstacle):
            shapes.append(Point(obstacle.center).buffer(obstacle.radius_m, quad_segs=QUAD_SEGS))
        else:
            shapes.append(shapely.make_valid(Polygon(obstacle.points)))
    return shapely.union_all(shapes) if shapes else Polygon()


def _grown(shape: BaseGeometry, distance_m: float) -> BaseGeometry:
    if shape.is_empty or distance_m <= 0.0:
        return shape
    return shape.buffer(distance_m, quad_segs=QUAD_SEGS)


def _part_holding(shape: BaseGeometry, start: Point) -> BaseGeometry:
    """The connected part of ``shape`` that holds ``start``, or the nearest one."""
    parts = list(shapely.get_parts(shape))
    if not parts:
        return Polygon()
    holding = [p for p in parts if p.covers(start)]
    if holding:
        return holding[0]
    return min(parts, key=lambda p: p.distance(start))


def reachable(
    free: BaseGeometry,
    obstacles: BaseGeometry,
    domain: BaseGeometry,
    start: Point,
    clearance_m: float,
) -> BaseGeometry:
    """The part of ``free`` that a disc of radius ``clearance_m`` (r_r + d) sweeps with its
    centre inside ``domain``, never nearer an obstacle than its radius, starting from ``start``:
    the opening of the water by the disc, from the start's side only."""
    centres = domain.difference(_grown(obstacles, clearance_m))
    return _grown(_part_holding(centres, start), clearance_m).intersection(free)


def analyse(
    world: World,
    start_xy: tuple[float, float],
    radius_m: float,
    safety_distance_m: float,
    fence_margin_m: float = DEFAULT_FENCE_MARGIN_M,
) -> Reach:
    """R(d_s), R(0) and the unreachable regions with their reasons (see the module docstring)."""
    for name, value in (
        ("radius_m", radius_m),
        ("safety_distance_m", safety_distance_m),
        ("fence_margin_m", fence_margin_m),
    ):
        if not (np.isfinite(value) and value >= 0.0):
            raise ValueError(f"{name}: must be a finite number >= 0, got {value}")
    area = shapely.make_valid(Polygon(world.area))
    obstacles = obstacle_shapes(world)
    free = area.buffer(-radius_m, quad_segs=QUAD_SEGS).difference(_grown(obstacles, radius_m))
    fence = _grown(area, fence_margin_m)
    # Without a fence: a box so far out that passing round every obstacle outside it is free.
    x0, y0, x1, y1 = shapely.union_all([area, obstacles]).bounds
    reach_out = radius_m + safety_distance_m + fence_margin_m + 1.0
    open_water = box(x0 - reach_out, y0 - reach_out, x1 + reach_out, y1 + reach_out)
    start = Point(start_xy)
    margin = radius_m + safety_distance_m
    fenced = reachable(free, obstacles, fence, start, margin)
    bare = reachable(free, obstacles, fence, start, radius_m)
    lost = free.difference(fenced)
    narrow = lost.intersection(bare)
    beyond = lost.difference(bare)
    unfenced = reachable(free, obstacles, open_water, start, radius_m)
    outside = beyond.intersection(unfenced)
    enclosed = beyond.difference(unfenced)
    regions: list[Region] = []
    by_reason: dict[str, float] = {}
    for reason, shape in zip(REASONS, (enclosed, narrow, outside), strict=True):
        pieces = _pieces(shape)
        by_reason[reason] = float(sum(p.area for p in pieces))
        regions += [_region(reason, p) for p in pieces if p.area >= MIN_REGION_M2]
    regions.sort(key=lambda r: (-r.area_m2, r.reason, r.centroid_m))
    return Reach(
        radius_m=radius_m,
        safety_distance_m=safety_distance_m,
        fence_margin_m=fence_margin_m,
        fence=fence,
        free=free,
        reachable=fenced,
        reachable_bare=bare,
        regions=tuple(regions),
        by_reason_m2=by_reason,
    )


def _pieces(shape: BaseGeometry) -> list[Polygon]:
    """The polygons of ``shape`` with area (no lines or points left by a difference)."""
    return [p for p in shapely.get_parts(shape) if isinstance(p, Polygon) and p.area > SLIVER_M2]


def _region(reason: str, piece: Polygon) -> Region:
    centroid = piece.centroid
    x0, y0, x1, y1 = piece.bounds
    return Region(reason, float(piece.area), (centroid.x, centroid.y), (x0, y0, x1, y1), piece)


def rings(shape: BaseGeometry) -> list[list[tuple[float, float]]]:
    """Every ring (outer and holes) of a (multi)polygon's pieces, for the even-odd fill."""
    out: list[list[tuple[float, float]]] = []
    for piece in _pieces(shape):
        for ring in (piece.exterior, *piece.interiors):
            out.append([(float(x), float(y)) for x, y in ring.coords])
    return out


def reachable_mask(reach: Reach, raster: Raster) -> np.ndarray:
    """The raster cells whose centres lie in R(d_s)."""
    return polygon_mask(raster, rings(reach.reachable))


def counted(found: Reach, free: np.ndarray, swept: np.ndarray, raster: Raster) -> tuple[int, int]:
    """``(cells, covered)``: the cells of R(d_s) that are also in F, and those of them swept;
    the coverage of the reachable area is their ratio, on F's own raster."""
    mask = reachable_mask(found, raster) & free
    return int(np.count_nonzero(mask)), int(np.count_nonzero(mask & swept))


def safety_distance_of(mission: dict[str, Any], default_m: float) -> float:
    """d_s as the run flew it: the VFH+ parameters B2 answered B1's HELLO with (``mission.json``
    ``welcome``, which echo B1's ``vehicle.safety_distance_m``), else ``default_m``."""
    welcome = mission.get("welcome") or {}
    value = welcome.get("safety_distance_m")
    return default_m if value is None else float(value)


def fence_margin_of(mission: dict[str, Any]) -> float:
    """The fence margin as the run flew it: ``mission.json``'s ``fence_margin_m`` (or the
    ``welcome``'s), else :data:`DEFAULT_FENCE_MARGIN_M`."""
    for source in (mission, mission.get("welcome") or {}):
        value = source.get("fence_margin_m")
        if value is not None:
            return float(value)
    return DEFAULT_FENCE_MARGIN_M


def patches_of(shape: BaseGeometry) -> Iterable[Sequence[Sequence[tuple[float, float]]]]:
    """Each piece of ``shape`` as its rings (outer first), for drawing with holes."""
    for piece in _pieces(shape):
        yield [list(piece.exterior.coords), *(list(r.coords) for r in piece.interiors)]
