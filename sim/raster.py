"""Scanline rasterising for the coverage metric: polygons, swaths and connected regions on a
grid of square cells sampled at their centres, in time that grows with the rows a shape spans,
not with the cells it covers times the legs of a path.

Every mask here answers, cell by cell, the same question as the direct test at the cell's
centre (:func:`sim.metrics.inside_polygon`, a distance to a leg ``<= swath_m``), with the same
floating-point formulas where they decide a cell; only where a centre lies on a boundary to
within rounding can the two differ. ``tests/sim/test_raster.py`` holds the masks against the
direct per-cell tests, and the coverage against the per-leg raster it replaced.

How: each shape meets a row of centres in one interval (a convex shape) or in crossings (a
polygon's edges). The intervals become +1/-1 marks in a difference array per row, whose running
sum counts the shapes covering each cell. numpy only.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

import numpy as np

PAIRS_PER_CHUNK = 1 << 16
"""(leg, row) pairs handled at once: 0.5 MB per temporary array, a few dozen of them alive at
once, whatever the path's length."""
BAND_CELLS = 1 << 19
"""Cells of one band of rows whose difference arrays are held at once (4 MB of counts each)."""


@dataclass(frozen=True)
class Raster:
    """A grid of ``shape = (rows, cols)`` square cells of ``resolution_m``; cell (i, j) has its
    centre at ``(x0_m + (j + 0.5) res, y0_m + (i + 0.5) res)`` (row 0 is the southern edge)."""

    x0_m: float
    y0_m: float
    resolution_m: float
    shape: tuple[int, int]

    def xs(self) -> np.ndarray:
        """The columns' centre x, metres (increasing)."""
        return self.x0_m + (np.arange(self.shape[1]) + 0.5) * self.resolution_m

    def ys(self) -> np.ndarray:
        """The rows' centre y, metres (increasing)."""
        return self.y0_m + (np.arange(self.shape[0]) + 0.5) * self.resolution_m

    def centres(self) -> tuple[np.ndarray, np.ndarray]:
        """Cell-centre coordinates ``(x, y)``, each of ``shape``."""
        return np.meshgrid(self.xs(), self.ys())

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

    def window(self, x_lo: float, x_hi: float, y_lo: float, y_hi: float) -> tuple[slice, slice]:
        """The rows and columns whose centres lie in [x_lo, x_hi] x [y_lo, y_hi] (may be empty)."""
        xs, ys = self.xs(), self.ys()
        cols = slice(
            int(np.searchsorted(xs, x_lo, "left")), int(np.searchsorted(xs, x_hi, "right"))
        )
        rows = slice(
            int(np.searchsorted(ys, y_lo, "left")), int(np.searchsorted(ys, y_hi, "right"))
        )
        return rows, cols


def raster_for(area: Sequence[tuple[float, float]], resolution_m: float) -> Raster:
    """The raster over the area's bounding box, its origin on the box's south-west corner."""
    if not resolution_m > 0.0:
        raise ValueError(f"resolution_m: must be > 0, got {resolution_m}")
    xs = [p[0] for p in area]
    ys = [p[1] for p in area]
    cols = max(1, math.ceil((max(xs) - min(xs)) / resolution_m - 1e-9))
    rows = max(1, math.ceil((max(ys) - min(ys)) / resolution_m - 1e-9))
    return Raster(min(xs), min(ys), resolution_m, (rows, cols))


def window_bands(
    raster: Raster, rows: slice, cols: slice, max_cells: int = BAND_CELLS
) -> Iterator[tuple[slice, slice, np.ndarray, np.ndarray]]:
    """A window of the raster in bands of rows of at most ``max_cells`` cells, each with its
    cell centres ``(x, y)``: a window as large as the raster never needs its whole meshgrid."""
    xs, ys = raster.xs()[cols], raster.ys()
    step = max(1, max_cells // max(1, len(xs)))
    for start in range(rows.start, rows.stop, step):
        band = slice(start, min(rows.stop, start + step))
        x, y = np.meshgrid(xs, ys[band])
        yield band, cols, x, y


# --- polygons -----------------------------------------------------------------------------------


def polygon_mask(raster: Raster, rings: Sequence[Sequence[tuple[float, float]]]) -> np.ndarray:
    """Cells whose centre is inside the rings by the crossing-number (even-odd) rule: one ring is
    a simple polygon, an outer ring and its holes a polygon with holes, several outer rings a
    multipolygon. Per cell the same test and formula as :func:`sim.metrics.inside_polygon`."""
    rows, cols = raster.shape
    xs, ys = raster.xs(), raster.ys()
    crossing_rows, crossing_cols = [], []
    for ring in rings:
        points = np.asarray(ring, dtype=np.float64).reshape(-1, 2)
        if len(points) < 3:
            continue
        x1, y1 = points[:, 0], points[:, 1]
        x0, y0 = np.roll(x1, 1), np.roll(y1, 1)
        keep = y0 != y1
        x0, y0, x1, y1 = x0[keep], y0[keep], x1[keep], y1[keep]
        # (y1 > y) != (y0 > y) holds exactly for min(y0, y1) <= y < max(y0, y1).
        first = np.searchsorted(ys, np.minimum(y0, y1), "left")
        stop = np.searchsorted(ys, np.maximum(y0, y1), "left")
        edge, row = _expand(first, stop)
        y = ys[row]
        x_cross = (x0[edge] - x1[edge]) * (y - y1[edge]) / (y0[edge] - y1[edge]) + x1[edge]
        # The crossing toggles every cell with x < x_cross: the first k of the row.
        crossing_rows.append(row)
        crossing_cols.append(np.searchsorted(xs, x_cross, "left"))
    mask = np.zeros(raster.shape, dtype=bool)
    if not crossing_rows:
        return mask
    row, k = np.concatenate(crossing_rows), np.concatenate(crossing_cols)
    band_rows = max(1, BAND_CELLS // (cols + 1))
    for r0 in range(0, rows, band_rows):
        r1 = min(rows, r0 + band_rows)
        inside = (row >= r0) & (row < r1)
        size = (r1 - r0) * (cols + 1)
        base = (row[inside] - r0) * (cols + 1)
        counts = np.bincount(base, minlength=size) - np.bincount(base + k[inside], minlength=size)
        grid = counts.reshape(r1 - r0, cols + 1)[:, :cols]
        mask[r0:r1] = (np.cumsum(grid, axis=1) & 1).astype(bool)
    return mask


def _expand(first: np.ndarray, stop: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For items with row ranges [first, stop): (item, row) for every row of every item."""
    counts = np.maximum(stop - first, 0)
    item = np.repeat(np.arange(len(counts)), counts)
    offsets = np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)
    return item, first[item] + offsets


# --- swaths -------------------------------------------------------------------------------------


def swept_mask(points: np.ndarray, swath_m: float, raster: Raster) -> np.ndarray:
    """Cells within ``swath_m`` of the polyline through ``points`` ((n, 2), no consecutive
    repeats), as the union of pieces that each meet a row in one interval and span few rows:

    - a band along every leg (the points whose foot on the leg's line falls on the leg, within
      ``swath_m``): one or two rows for a leg shorter than a cell;
    - a disc about each end of the path;
    - about every interior vertex, the sector of its disc between the two legs' normals on the
      outside of the turn: empty on a straight, a quarter disc at a right-angle turn.

    The union is exact: a point's nearest point on the polyline is inside a leg (the band), an
    end (the disc), or an interior vertex, where it lies ahead of the leg before and behind the
    leg after (the sector)."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    mask = np.zeros(raster.shape, dtype=bool)
    if len(points) == 0:
        return mask
    n = len(points)
    ends = points[[0, -1]] if n > 1 else points

    def end(i: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return ends[i], ends[i]

    def leg(i: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return points[i], points[i + 1]

    def vertex(i: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        at = points[i + 1]
        return at, np.hstack([at - points[i], points[i + 2] - at])

    def sector_rows(at: np.ndarray, legs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return _sector_rows(at, legs[:, :2], legs[:, 2:], swath_m, raster)

    shapes = (
        (end, _spans(end, len(ends), lambda a, _b: _disc_rows(a, swath_m, raster))),
        (leg, _spans(leg, n - 1, lambda a, b: _band_rows(a, b, swath_m, raster))),
        (vertex, _spans(vertex, max(0, n - 2), sector_rows)),
    )
    _paint(mask, raster, shapes, swath_m, _mark_pieces)
    return mask


Coords = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
Rows = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]
SPAN_CHUNK = 1 << 18
"""Items whose row spans are worked out at once (a long path's temporaries stay small)."""


def _spans(coords: Coords, count: int, rows: Rows) -> tuple[np.ndarray, np.ndarray]:
    """The rows [first, stop) each of ``count`` items spans, ``SPAN_CHUNK`` items at a time."""
    first = np.empty(count, dtype=np.int64)
    stop = np.empty(count, dtype=np.int64)
    for start in range(0, count, SPAN_CHUNK):
        part = slice(start, min(count, start + SPAN_CHUNK))
        first[part], stop[part] = rows(*coords(np.arange(part.start, part.stop)))
    return first, stop


def _sector_rows(
    at: np.ndarray, e_in: np.ndarray, e_out: np.ndarray, r: float, raster: Raster
) -> tuple[np.ndarray, np.ndarray]:
    """The rows each vertex's outer sector spans (the legs into and out of it are ``e_in`` and
    ``e_out``): from the centre to the arc's ends, and to the disc's top (bottom) where the arc
    passes due north (south); none on a straight."""
    ys = raster.ys()
    u = _unit(e_in)
    v = _unit(e_out)
    turn = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]
    # The outer normals' y: the right normals (y = -u_x) on a left turn, the left ones on a right.
    sign = np.where(turn > 0.0, -1.0, 1.0)
    ny = np.stack([sign * u[:, 0], sign * v[:, 0]])
    top = np.where((u[:, 1] >= 0.0) & (v[:, 1] <= 0.0), 1.0, np.maximum(ny.max(axis=0), 0.0))
    bottom = np.where((u[:, 1] <= 0.0) & (v[:, 1] >= 0.0), -1.0, np.minimum(ny.min(axis=0), 0.0))
    straight = (turn == 0.0) & (np.sum(u * v, axis=1) > 0.0)
    slack = 1e-9
    low = np.where(straight, np.inf, at[:, 1] + r * bottom - slack)
    high = np.where(straight, -np.inf, at[:, 1] + r * top + slack)
    return np.searchsorted(ys, low, "left"), np.searchsorted(ys, high, "right")


def _unit(e: np.ndarray) -> np.ndarray:
    length = np.hypot(e[:, 0], e[:, 1])
    return e / np.where(length > 0.0, length, 1.0)[:, None]


def side_masks(points: np.ndarray, swath_m: float, raster: Raster) -> tuple[np.ndarray, np.ndarray]:
    """``(larboard, starboard)``: the cells within ``swath_m`` of some leg of the polyline and
    left / right of its direction of travel (cross product >= 0 / <= 0, so a cell on a leg's line
    is both); each leg's whole capsule, halved by its own line, in every row it spans."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    masks = [np.zeros(raster.shape, dtype=bool) for _ in range(2)]
    if len(points) < 2:
        return masks[0], masks[1]

    def leg(i: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return points[i], points[i + 1]

    rows = _spans(leg, len(points) - 1, lambda a, b: _capsule_rows(a, b, swath_m, raster))
    for side, mask in enumerate(masks):
        mark = _mark_larboard if side == 0 else _mark_starboard
        _paint(mask, raster, ((leg, rows),), swath_m, mark)
    return masks[0], masks[1]


def _disc_rows(c: np.ndarray, r: float, raster: Raster) -> tuple[np.ndarray, np.ndarray]:
    ys = raster.ys()
    return np.searchsorted(ys, c[:, 1] - r, "left"), np.searchsorted(ys, c[:, 1] + r, "right")


def _capsule_rows(
    a: np.ndarray, b: np.ndarray, r: float, raster: Raster
) -> tuple[np.ndarray, np.ndarray]:
    ys = raster.ys()
    low = np.minimum(a[:, 1], b[:, 1]) - r
    high = np.maximum(a[:, 1], b[:, 1]) + r
    return np.searchsorted(ys, low, "left"), np.searchsorted(ys, high, "right")


def _band_rows(
    a: np.ndarray, b: np.ndarray, r: float, raster: Raster
) -> tuple[np.ndarray, np.ndarray]:
    """The rows the band along each leg spans: its y-extent is the leg's own grown by
    r |e_x| / |e| (the band's half-width seen along y)."""
    ys = raster.ys()
    ex, ey = b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]
    length = np.hypot(ex, ey)
    with np.errstate(invalid="ignore", divide="ignore"):
        grow = np.where(length > 0.0, r * np.abs(ex) / length, -np.inf)
    low = np.minimum(a[:, 1], b[:, 1]) - grow
    high = np.maximum(a[:, 1], b[:, 1]) + grow
    return np.searchsorted(ys, low, "left"), np.searchsorted(ys, high, "right")


Shapes = tuple[tuple[Coords, tuple[np.ndarray, np.ndarray]], ...]
Marker = Callable[[np.ndarray, np.ndarray, np.ndarray, float, int], tuple[np.ndarray, np.ndarray]]


def _paint(mask: np.ndarray, raster: Raster, shapes: Shapes, swath_m: float, mark: Marker) -> None:
    """Paint into ``mask`` the union of the row intervals that ``mark`` gives for every (shape,
    row) pair, band of rows by band of rows through a difference array."""
    rows, cols = raster.shape
    xs, ys = raster.xs(), raster.ys()
    band_rows = max(1, BAND_CELLS // (cols + 1))
    for r0 in range(0, rows, band_rows):
        r1 = min(rows, r0 + band_rows)
        size = (r1 - r0) * (cols + 1)
        counts = np.zeros(size, dtype=np.int64)
        for kind, (coords, (first, stop)) in enumerate(shapes):
            inside = np.flatnonzero((first < r1) & (stop > r0))
            lo, hi = np.maximum(first[inside], r0), np.minimum(stop[inside], r1)
            for part in _chunks(hi - lo):
                item, row = _expand(lo[part], hi[part])
                a, b = coords(inside[part][item])
                x_lo, x_hi = mark(a, b, ys[row], swath_m, kind)
                j_lo = np.searchsorted(xs, x_lo, "left")
                j_hi = np.searchsorted(xs, x_hi, "right")
                keep = j_lo < j_hi
                base = (row[keep] - r0) * (cols + 1)
                counts += np.bincount(base + j_lo[keep], minlength=size)
                counts -= np.bincount(base + j_hi[keep], minlength=size)
        grid = counts.reshape(r1 - r0, cols + 1)[:, :cols]
        mask[r0:r1] = np.cumsum(grid, axis=1) > 0


def _chunks(pairs: np.ndarray) -> Iterator[slice]:
    """Consecutive slices of items holding about :data:`PAIRS_PER_CHUNK` pairs each."""
    ends = np.cumsum(pairs)
    start = 0
    while start < len(pairs):
        base = ends[start - 1] if start else 0
        stop = int(np.searchsorted(ends, base + PAIRS_PER_CHUNK, "right"))
        stop = max(stop, start + 1)
        yield slice(start, stop)
        start = stop


def _mark_pieces(
    a: np.ndarray, b: np.ndarray, y: np.ndarray, r: float, kind: int
) -> tuple[np.ndarray, np.ndarray]:
    """The x-interval on the row ``y`` of piece ``kind`` of :func:`swept_mask`: 0, the disc of
    radius ``r`` about ``a``; 1, the band along the leg a -> b; 2, the outer sector about the
    vertex ``a`` whose legs in and out are ``b[:, :2]`` and ``b[:, 2:]``. Empty intervals come
    back as (+inf, -inf)."""
    ax = a[:, 0]
    if kind == 1:
        lo, hi = _band(a, b, y, r)
        return lo + ax, hi + ax
    qy = y - a[:, 1]
    lo, hi = _disc(qy, r * r)
    if kind == 2:
        # Ahead of the leg in (d.e_in >= 0), behind the leg out (d.e_out <= 0); a hair of slack
        # so that a centre on the ray shared with a band is never lost to rounding in both.
        e_in, e_out = b[:, :2], b[:, 2:]
        slack_in = 1e-9 * np.hypot(e_in[:, 0], e_in[:, 1])
        slack_out = 1e-9 * np.hypot(e_out[:, 0], e_out[:, 1])
        with np.errstate(invalid="ignore", divide="ignore"):
            in_lo, in_hi = _slab(e_in[:, 0], qy * e_in[:, 1], -slack_in, np.inf)
            out_lo, out_hi = _slab(e_out[:, 0], qy * e_out[:, 1], -np.inf, slack_out)
        lo = np.maximum(lo, np.maximum(in_lo, out_lo))
        hi = np.minimum(hi, np.minimum(in_hi, out_hi))
    return lo + ax, hi + ax


def _band(a: np.ndarray, b: np.ndarray, y: np.ndarray, r: float) -> tuple[np.ndarray, np.ndarray]:
    """The band's interval in X = x - a_x: 0 <= q.e <= |e|^2 and |q x e| <= r |e|, with
    q = (X, y - a_y) and e = b - a."""
    ex, ey = b[:, 0] - a[:, 0], b[:, 1] - a[:, 1]
    qy = y - a[:, 1]
    length2 = ex * ex + ey * ey
    reach = r * np.sqrt(length2)
    with np.errstate(invalid="ignore", divide="ignore"):
        along_lo, along_hi = _slab(ex, qy * ey, 0.0, length2)
        across_lo, across_hi = _slab(ey, -qy * ex, -reach, reach)
    lo, hi = np.maximum(along_lo, across_lo), np.minimum(along_hi, across_hi)
    # Empty as (+inf, -inf), so that a union taken as (min lo, max hi) ignores it.
    empty = (length2 == 0.0) | (lo > hi)
    return np.where(empty, np.inf, lo), np.where(empty, -np.inf, hi)


def _capsule_side(
    a: np.ndarray, b: np.ndarray, y: np.ndarray, r: float, upper: bool
) -> tuple[np.ndarray, np.ndarray]:
    """The leg's capsule (its band and both end discs) on the row ``y``, cut to the larboard
    (``upper``: e_x q_y - e_y X >= 0) or starboard (<= 0) side of its line."""
    ax, bx = a[:, 0], b[:, 0]
    lo, hi = _disc(y - a[:, 1], r * r)
    lo_b, hi_b = _disc(y - b[:, 1], r * r)
    band_lo, band_hi = _band(a, b, y, r)
    ex, ey = bx - ax, b[:, 1] - a[:, 1]
    lo = np.minimum(np.minimum(lo, lo_b + ex), band_lo)
    hi = np.maximum(np.maximum(hi, hi_b + ex), band_hi)
    with np.errstate(invalid="ignore", divide="ignore"):
        side_lo, side_hi = _half_line(ey, ex * (y - a[:, 1]), upper)
    return np.maximum(lo, side_lo) + ax, np.minimum(hi, side_hi) + ax


def _mark_larboard(
    a: np.ndarray, b: np.ndarray, y: np.ndarray, r: float, kind: int
) -> tuple[np.ndarray, np.ndarray]:
    return _capsule_side(a, b, y, r, upper=True)


def _mark_starboard(
    a: np.ndarray, b: np.ndarray, y: np.ndarray, r: float, kind: int
) -> tuple[np.ndarray, np.ndarray]:
    return _capsule_side(a, b, y, r, upper=False)


def _disc(dy: np.ndarray, r2: float) -> tuple[np.ndarray, np.ndarray]:
    """The x-interval [-h, h] of a disc of radius^2 ``r2`` on a line ``dy`` from its centre;
    empty (+inf, -inf) where the line misses it."""
    h2 = r2 - dy * dy
    h = np.sqrt(np.maximum(h2, 0.0))
    miss = h2 < 0.0
    return np.where(miss, np.inf, -h), np.where(miss, -np.inf, h)


def _slab(
    slope: np.ndarray, offset: np.ndarray, low: float | np.ndarray, high: float | np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The X with low <= slope X + offset <= high: an interval, the whole line, or empty."""
    flat = slope == 0.0
    a = (low - offset) / slope
    b = (high - offset) / slope
    lo = np.where(flat, -np.inf, np.minimum(a, b))
    hi = np.where(flat, np.inf, np.maximum(a, b))
    empty = flat & ((offset < low) | (offset > high))
    return np.where(empty, np.inf, lo), np.where(empty, -np.inf, hi)


def _half_line(slope: np.ndarray, bound: np.ndarray, upper: bool) -> tuple[np.ndarray, np.ndarray]:
    """The X with slope X <= bound (``upper``) or slope X >= bound."""
    flat = slope == 0.0
    edge = bound / slope
    below = (slope > 0.0) == upper  # X <= edge
    lo = np.where(below, -np.inf, edge)
    hi = np.where(below, edge, np.inf)
    holds = (bound >= 0.0) if upper else (bound <= 0.0)
    lo = np.where(flat, np.where(holds, -np.inf, np.inf), lo)
    hi = np.where(flat, np.where(holds, np.inf, -np.inf), hi)
    return lo, hi


# --- connected regions --------------------------------------------------------------------------


def row_runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The mask's runs of set cells along each row: ``(row, start, stop)``, in row-major order,
    each run covering columns [start, stop)."""
    rows, cols = mask.shape
    padded = np.zeros((rows, cols + 2), dtype=np.int8)
    padded[:, 1:-1] = mask
    edges = np.diff(padded, axis=1)
    row, start = np.nonzero(edges == 1)
    _, stop = np.nonzero(edges == -1)
    return row, start, stop


def component(mask: np.ndarray, seed: tuple[int, int]) -> np.ndarray:
    """The cells of ``mask`` 4-connected to ``seed`` (empty if the seed is not in the mask):
    a breadth-first search over the mask's row runs (two runs in adjacent rows touch when their
    column ranges overlap), so its cost grows with the runs, not with the cells."""
    reached = np.zeros_like(mask, dtype=bool)
    if not mask[seed]:
        return reached
    row, start, stop = row_runs(mask)
    offsets = np.searchsorted(row, np.arange(mask.shape[0] + 1), "left")
    seed_run = int(np.flatnonzero((row == seed[0]) & (start <= seed[1]) & (stop > seed[1]))[0])
    seen = np.zeros(len(row), dtype=bool)
    seen[seed_run] = True
    queue = deque([seed_run])
    while queue:
        k = queue.popleft()
        i, a, b = int(row[k]), int(start[k]), int(stop[k])
        reached[i, a:b] = True
        for j in (i - 1, i + 1):
            if not 0 <= j < mask.shape[0]:
                continue
            lo, hi = offsets[j], offsets[j + 1]
            # Runs of row j overlapping [a, b): those ending after a and starting before b.
            first = lo + int(np.searchsorted(stop[lo:hi], a, "right"))
            last = lo + int(np.searchsorted(start[lo:hi], b, "left"))
            for m in range(first, last):
                if not seen[m]:
                    seen[m] = True
                    queue.append(m)
    return reached


def nearest_cell(mask: np.ndarray, raster: Raster, x_m: float, y_m: float) -> tuple[int, int]:
    """The set cell of ``mask`` whose centre is nearest the point (the first in row-major order
    on a tie), found run by run. The mask must not be empty."""
    row, start, stop = row_runs(mask)
    xs, ys = raster.xs(), raster.ys()
    # In each run the nearest centre is the one nearest x_m, clipped into the run.
    col = np.clip(np.searchsorted(xs, x_m, "left"), start, stop - 1)
    left = np.clip(col - 1, start, stop - 1)
    col = np.where(np.abs(xs[left] - x_m) <= np.abs(xs[col] - x_m), left, col)
    d2 = (xs[col] - x_m) ** 2 + (ys[row] - y_m) ** 2
    best = int(np.argmin(d2))
    return int(row[best]), int(col[best])
