"""B1's coverage map: what its swath has covered and where it has met echoes, on its own
navigation estimate (issue 13 item 5). Pure and standard library only (it runs on B1).

**Grid.** A fixed grid of square cells over the survey area's bounding box grown by a margin;
cell (row i, column j) has index ``i * cols + j`` and its centre at
``(x0 + (j + 0.5) c, y0 + (i + 0.5) c)``. World frame: x east, y north, metres.

**Cell size.** 0.5 m by default: a tenth of the paper's one-side swath (5 m), so a swath's edge
is placed within 0.25 m, and a fifth of the vehicle's 2 m diameter, so a 6 m safe passing width
is resolved to a cell. If the grid would exceed ``max_cells`` cells the cell grows until it fits
(rounded up to the centimetre), which bounds the memory for any area.

**Memory.** Two bytes per cell while flying: ``covered`` and ``free`` (one byte each, so the 10 Hz
stamping is a C-speed slice assignment). The area and fence masks are kept as per-row column
runs, the echoes as a dict of the cells that have any. A 300 x 200 m area with the default 5 m
margin is 620 x 420 cells: 0.52 MB. With the default ``max_cells`` (1,000,000) a 1 km x 1 km area
gets 1.01 m cells and stays under 2 MB; planning needs 5 to 8 more bytes per cell while it runs
(see ``RevisitConfig.max_cells``).

**Covered** means a cell's centre lay within the one-side swath w of the track (the same rule as
``sim.metrics``, which scores coverage on the truth): :meth:`CoverMap.mark_swept` stamps the
capsule of radius w around one straight track segment, row by row.

**Echoes** keep their exact positions (up to :data:`POINTS_PER_CELL` distinct ones per cell, the
whole cell beyond that), so the clearance that planning grows around them is exact, not rounded
to the grid.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass

from controller_b1.gridruns import Components, Run, row_runs
from controller_b1.planar import Point

DEFAULT_CELL_M = 0.5
DEFAULT_MARGIN_M = 5.0
"""Grid margin around the area's bounding box: room for the fence (2 m by default) and for the
swath that reaches past the boundary, so echoes met just outside are kept too."""
DEFAULT_MAX_CELLS = 1_000_000
_FLIP = bytes([1, 0]) + bytes(254)
"""``bytes.translate`` table that turns a 0/1 byte into its complement."""
POINTS_PER_CELL = 4
"""Distinct echo positions kept per cell; more than this and the whole cell counts as the echo
(conservative: the clearance is then measured from the cell's square)."""
BLOCK_CELLS = 4
"""The side of the blocks whose unclear cells the map counts, in cells: 2 m at the 0.5 m cell, so
that a corridor of a few metres spans a handful of them."""


@dataclass(frozen=True)
class Region:
    """A 4-connected component of uncovered in-area cells, no echo cell among them.

    ``area_m2``: its area; ``point``: the region's cell nearest its centroid (world metres, a
    cell centre inside the region); ``bbox``: ``(x_min, y_min, x_max, y_max)`` of its cells'
    edges, metres; ``runs``: its cells as row runs (see :data:`Run`), rows ascending;
    ``free_m2``: the part pings have passed through (0 for the inside of an obstacle seen all
    round, which is an uncovered region enclosed by its echoes)."""

    area_m2: float
    point: Point
    bbox: tuple[float, float, float, float]
    runs: tuple[Run, ...]
    cols: int
    free_m2: float = 0.0

    def holds(self, index: int) -> bool:
        """True if cell ``index`` belongs to the region."""
        row, col = divmod(index, self.cols)
        k = bisect.bisect_right(self.runs, (row, col, 1 << 62)) - 1
        return k >= 0 and self.runs[k][0] == row and self.runs[k][1] <= col < self.runs[k][2]

    @property
    def cell_count(self) -> int:
        """How many cells the region has."""
        return sum(c1 - c0 for _, c0, c1 in self.runs)

    def cells(self) -> Iterator[int]:
        """The region's cell indices, row by row."""
        for row, c0, c1 in self.runs:
            base = row * self.cols
            yield from range(base + c0, base + c1)


class CoverMap:
    """The coverage and echo map over one survey area (see the module docstring). Build it with
    :meth:`for_area`. Marking is cheap (it runs every control step); the region and planning
    queries are meant for once per lane or per revisit decision."""

    def __init__(
        self,
        area_points: Sequence[Point],
        x0_m: float,
        y0_m: float,
        cell_m: float,
        cols: int,
        rows: int,
        fence_margin_m: float,
        confirm_blocks: bool = False,
    ) -> None:
        self.area = tuple((float(x), float(y)) for x, y in area_points)
        self.x0_m, self.y0_m, self.cell_m = x0_m, y0_m, cell_m
        self.cols, self.rows = cols, rows
        self.fence_margin_m = fence_margin_m
        self.confirm_blocks = confirm_blocks
        """How an echo cell is confirmed (:meth:`confirmed`): False, by its own hits; True, by
        the hits of a 3 x 3 block, the rule of the mission's echo memory
        (:class:`controller_b1.echoes.EchoMap`)."""
        self._block_steps = tuple(di * cols + dj for di in (-1, 0, 1) for dj in (-1, 0, 1))
        self.covered = bytearray(cols * rows)
        """1 where the swath has covered the cell's centre."""
        self.free = bytearray(cols * rows)
        """1 where a ping has passed through the cell without an echo (known free)."""
        self.echo_hits: dict[int, int] = {}
        """Echoes met per cell, for the cells that have any."""
        self.echo_points: dict[int, list[Point]] = {}
        """Distinct echo positions per cell; an empty list means the whole cell."""
        self.stalls: list[Point] = []
        """Where revisit legs ran out of time short of their ends (:meth:`mark_stall`)."""
        self._bcols = (cols + BLOCK_CELLS - 1) // BLOCK_CELLS
        self._unclear = _block_counts(cols, rows)
        """Per block of ``BLOCK_CELLS`` x ``BLOCK_CELLS`` cells, how many of its cells are not
        clear (not known free, or holding an echo): the corridor queries pass over blocks with
        none at a glance."""
        self.ones_row = b"\x01" * cols
        self._track: Point | None = None
        self.area_runs = _polygon_runs(self.area, x0_m, y0_m, cell_m, cols, rows)
        """Per row, the (first, last + 1) columns whose centres lie inside the area."""
        self.fence_runs = self._fence_runs(fence_margin_m)
        """Per row, the columns within ``fence_margin_m`` of the area (the area included)."""
        self.area_cells = sum(e - s for runs in self.area_runs for s, e in runs)

    @classmethod
    def for_area(
        cls,
        area_points: Sequence[Sequence[float]],
        cell_m: float = DEFAULT_CELL_M,
        margin_m: float = DEFAULT_MARGIN_M,
        fence_margin_m: float = 0.0,
        max_cells: int = DEFAULT_MAX_CELLS,
        confirm_blocks: bool = False,
    ) -> CoverMap:
        """A map over the polygon ``area_points`` (world metres, at least 3 points): cells of
        ``cell_m`` (grown if the grid would exceed ``max_cells``) over its bounding box grown by
        ``margin_m``, the grid's origin on a multiple of the cell unless it grew (so that its
        cells are the echo memory's, which are ``floor(x / cell)``). ``fence_margin_m``
        (<= ``margin_m``): how far past the area's edge planning may go (the geofence's margin,
        or less). ``confirm_blocks``: see :attr:`confirm_blocks`. Raises ValueError naming the
        bad argument."""
        points = [(float(p[0]), float(p[1])) for p in area_points]
        if len(points) < 3 or not all(math.isfinite(v) for p in points for v in p):
            raise ValueError(f"area_points: need at least 3 finite points, got {area_points!r}")
        if not (math.isfinite(cell_m) and cell_m > 0.0):
            raise ValueError(f"cell_m: must be a finite number > 0, got {cell_m!r}")
        if not (math.isfinite(margin_m) and margin_m >= 0.0):
            raise ValueError(f"margin_m: must be a finite number >= 0, got {margin_m!r}")
        if not (0.0 <= fence_margin_m <= margin_m):
            raise ValueError(f"fence_margin_m: must be in [0, margin_m], got {fence_margin_m!r}")
        if max_cells < 1:
            raise ValueError(f"max_cells: must be >= 1, got {max_cells!r}")
        xs, ys = [p[0] for p in points], [p[1] for p in points]
        width = max(xs) - min(xs) + 2.0 * margin_m
        height = max(ys) - min(ys) + 2.0 * margin_m
        grown = width * height / (cell_m * cell_m) > max_cells
        if grown:
            cell_m = math.ceil(100.0 * math.sqrt(width * height / max_cells)) / 100.0

        x_lo, y_lo = min(xs) - margin_m, min(ys) - margin_m

        def grid(cell: float, snap: bool) -> tuple[float, float, int, int]:
            if not snap:
                return x_lo, y_lo, max(1, math.ceil(width / cell)), max(1, math.ceil(height / cell))
            x0, y0 = math.floor(x_lo / cell) * cell, math.floor(y_lo / cell) * cell
            cols = math.ceil((x_lo + width - x0) / cell)
            rows = math.ceil((y_lo + height - y0) / cell)
            return x0, y0, max(1, cols), max(1, rows)

        # A grown cell is not the echo memory's: its grid has nothing to line up with.
        x0, y0, cols, rows = grid(cell_m, snap=not grown)
        while cols * rows > max_cells:
            cell_m += 0.01
            x0, y0, cols, rows = grid(cell_m, snap=False)
        return cls(points, x0, y0, cell_m, cols, rows, fence_margin_m, confirm_blocks)

    # -- cells ---------------------------------------------------------------------------

    def cell_of(self, x_m: float, y_m: float) -> int:
        """The index of the cell holding (x_m, y_m), or -1 off the grid."""
        j = math.floor((x_m - self.x0_m) / self.cell_m)
        i = math.floor((y_m - self.y0_m) / self.cell_m)
        if 0 <= i < self.rows and 0 <= j < self.cols:
            return i * self.cols + j
        return -1

    def centre_of(self, index: int) -> Point:
        """The centre (world metres) of cell ``index``."""
        i, j = divmod(index, self.cols)
        return (self.x0_m + (j + 0.5) * self.cell_m, self.y0_m + (i + 0.5) * self.cell_m)

    def in_area(self, index: int) -> bool:
        """True if the cell's centre lies inside the survey area."""
        i, j = divmod(index, self.cols)
        return any(s <= j < e for s, e in self.area_runs[i])

    def memory_bytes(self) -> int:
        """The bytes held by the per-cell layers (the runs and echo dicts are small)."""
        return len(self.covered) + len(self.free)

    def mask_of_runs(self, runs_per_row: Sequence[Sequence[tuple[int, int]]]) -> bytearray:
        """A 0/1 cell mask with the given per-row column runs set."""
        mask = bytearray(self.cols * self.rows)
        ones = self.ones_row
        for i, runs in enumerate(runs_per_row):
            base = i * self.cols
            for s, e in runs:
                mask[base + s : base + e] = ones[: e - s]
        return mask

    # -- marking (every control step) ----------------------------------------------------

    def mark_swept(self, x0: float, y0: float, x1: float, y1: float, half_width_m: float) -> None:
        """Mark covered every cell whose centre lies within ``half_width_m`` (the one-side swath
        w) of the track segment (x0, y0)-(x1, y1), world metres. Consecutive segments of a track
        overlap at their shared end, so turns are covered as the truth metric counts them."""
        stamp_capsule(self, self.covered, x0, y0, x1, y1, half_width_m)

    def mark_track(self, x_m: float, y_m: float, half_width_m: float) -> bool:
        """Extend the swept track to (x_m, y_m): stamps the segment from the last stamped point
        once the vehicle has moved a cell from it (so a 10 Hz loop at 0.8 m/s stamps every
        seventh step; the track between is taken as the chord, a 0.5 m chord of a 10 m turn
        being 3 mm off it). The first call only remembers the point. Returns True when it
        stamped. :meth:`break_track` starts a new track."""
        last = self._track
        if last is None:
            self._track = (x_m, y_m)
            return False
        if math.hypot(x_m - last[0], y_m - last[1]) < self.cell_m:
            return False
        self.mark_swept(last[0], last[1], x_m, y_m, half_width_m)
        self._track = (x_m, y_m)
        return True

    def break_track(self) -> None:
        """Forget the last tracked point (after a jump of the navigation estimate, say)."""
        self._track = None

    def mark_stall(self, x_m: float, y_m: float) -> None:
        """A leg to (x, y) ran out of time before the vehicle got there: revisit plans route
        no more through it (:class:`controller_b1.revisit.RevisitConfig` ``stall_radius_m``)."""
        self.stalls.append((float(x_m), float(y_m)))

    def mark_echo(self, x_m: float, y_m: float) -> int:
        """Record an echo at (x_m, y_m), world metres; returns the cell's hit count (0 off the
        grid: an echo beyond the margin cannot matter to a plan inside the fence)."""
        index = self.cell_of(x_m, y_m)
        if index < 0:
            return 0
        hits = self.echo_hits.get(index, 0) + 1
        self.echo_hits[index] = hits
        if hits == 1 and self.free[index]:
            self._unclear[self._block_of(index)] += 1
        points = self.echo_points.setdefault(index, [(x_m, y_m)])
        if hits > 1 and points:
            near = 0.25 * self.cell_m
            if all(abs(x_m - px) > near or abs(y_m - py) > near for px, py in points):
                if len(points) < POINTS_PER_CELL:
                    points.append((x_m, y_m))
                else:
                    points.clear()
        return hits

    def _block_of(self, index: int) -> int:
        i, j = divmod(index, self.cols)
        return (i // BLOCK_CELLS) * self._bcols + j // BLOCK_CELLS

    def _forget_echo(self, index: int) -> None:
        """A cell's last echo is gone."""
        del self.echo_hits[index]
        self.echo_points.pop(index, None)
        if self.free[index]:
            self._unclear[self._block_of(index)] -= 1

    def mark_free_ray(self, x0: float, y0: float, x1: float, y1: float) -> set[int]:
        """Mark known free the cells a ping passed through from (x0, y0) to (x1, y1), world
        metres: the echo's own cell (or the end of an open ray) is not marked. Returns the cells
        marked."""
        c = self.cell_m
        length = math.hypot(x1 - x0, y1 - y0)
        steps = int(length / (0.5 * c))
        if steps <= 0:
            return set()
        # Half-cell steps in grid units; the samples are walked inline (this runs every ping).
        fx, fy = (x0 - self.x0_m) / c, (y0 - self.y0_m) / c
        sx, sy = 0.5 * (x1 - x0) / length, 0.5 * (y1 - y0) / length
        end = self.cell_of(x1, y1)
        free, cols, rows = self.free, self.cols, self.rows
        floor = math.floor
        # The samples' cells at C speed; each cell holds about two samples and is set once.
        # fx + k * sx is monotonic in k, so the first and last samples bound them all.
        last = steps - 1
        j0, j1 = floor(fx), floor(fx + last * sx)
        i0, i1 = floor(fy), floor(fy + last * sy)
        if min(j0, j1) >= 0 and max(j0, j1) < cols and min(i0, i1) >= 0 and max(i0, i1) < rows:
            cells = {floor(fy + k * sy) * cols + floor(fx + k * sx) for k in range(steps)}
        else:
            cells = set()
            for k in range(steps):
                j, i = floor(fx + k * sx), floor(fy + k * sy)
                if 0 <= i < rows and 0 <= j < cols:
                    cells.add(i * cols + j)
        cells.discard(end)
        echoes, unclear = self.echo_hits, self._unclear
        for index in cells:
            if not free[index]:
                free[index] = 1
                if index not in echoes:
                    unclear[self._block_of(index)] -= 1
        return cells

    def clear_points(
        self,
        x0: float,
        y0: float,
        ux: float,
        uy: float,
        clear_to_m: float,
        tan_half: float,
        cells: set[int],
    ) -> list[tuple[int, int]]:
        """A cone's axis from (x0, y0) along the unit vector (ux, uy) that met its first return
        farther than ``clear_to_m``: the echo positions in ``cells`` (the cells the axis crossed,
        :meth:`mark_free_ray`) that lie nearer than ``clear_to_m`` along it and within
        ``tan_half`` x that distance of it, and no farther than a quarter cell, are water, and
        are forgotten, with one echo off their cell's count each; a cell left with no position
        is forgotten whole. A cell kept as its whole square (more positions than
        :data:`POINTS_PER_CELL`) is left alone. Returns ``(cell, hits before)`` of each cell
        that lost echoes."""
        echoes, positions = self.echo_hits, self.echo_points
        if clear_to_m <= 0.0 or not echoes:
            return []
        limit = 0.25 * self.cell_m
        changed = []
        for index in cells & echoes.keys():
            points = positions.get(index)
            if not points:
                continue
            kept = []
            for px, py in points:
                dx, dy = px - x0, py - y0
                along = dx * ux + dy * uy
                if 0.0 < along < clear_to_m and abs(dx * uy - dy * ux) <= min(
                    limit, along * tan_half
                ):
                    continue
                kept.append((px, py))
            lost = len(points) - len(kept)
            if not lost:
                continue
            before = echoes[index]
            if kept:
                points[:] = kept
                echoes[index] = max(len(kept), before - lost)
            else:
                self._forget_echo(index)
            changed.append((index, before))
        return changed

    def refute_ray(self, x0: float, y0: float, ux: float, uy: float, reach_m: float) -> list[int]:
        """A ping from (x0, y0) along the unit vector (ux, uy) crossed water up to ``reach_m``
        (:meth:`controller_b1.echoes.EchoMap.refute_ray` says when a ray may): each echo cell
        it crossed loses one echo, and one left with none is forgotten. Returns the cells that
        lost one, so that what keeps a mask of the echoes can follow."""
        echoes = self.echo_hits
        if reach_m <= 0.0 or not echoes:
            return []
        c = self.cell_m
        step = 0.5 * c
        fx, fy = (x0 - self.x0_m) / c, (y0 - self.y0_m) / c
        sx, sy = 0.5 * ux, 0.5 * uy
        cols, rows = self.cols, self.rows
        floor = math.floor
        crossed = set()
        for k in range(int(reach_m / step) + 1):
            j, i = floor(fx + k * sx), floor(fy + k * sy)
            if 0 <= i < rows and 0 <= j < cols:
                crossed.add(i * cols + j)
        changed = [index for index in crossed if index in echoes]
        for index in changed:
            left = echoes[index] - 1
            if left:
                echoes[index] = left
            else:
                self._forget_echo(index)
        return changed

    # -- queries ------------------------------------------------------------------------

    def unseen_ahead(
        self,
        x_m: float,
        y_m: float,
        course_deg: float,
        near_m: float,
        far_m: float,
        half_width_m: float,
        confirmed: Callable[[int], bool] | None = None,
    ) -> float | None:
        """How far ahead the nearest cell of the corridor along ``course_deg`` (from ``near_m``
        to ``far_m`` ahead, ``half_width_m`` either side of the course) lies that needs a look;
        None when no cell of it does, or when a confirmed echo lies in it (an obstacle there is
        the avoidance's, not a question of looking). A cell needs a look when no ping has
        crossed it, or when it holds an echo that ``confirmed`` (given the cell's index) says is
        not confirmed: the avoidance acts on confirmed echoes only (B2 blocks no sector on one
        echo, B1 guards only near confirmed ones), so an echo heard once, beside the course, is
        an obstacle nothing else will look at again. Without ``confirmed`` every echo counts as
        confirmed. Samples the corridor every half cell; cells off the grid are beyond the
        fence and do not count."""
        found = self.unseen_in_corridor(
            x_m, y_m, course_deg, near_m, far_m, half_width_m, confirmed
        )
        return None if found is None else found[0]

    def unseen_in_corridor(
        self,
        x_m: float,
        y_m: float,
        course_deg: float,
        near_m: float,
        far_m: float,
        half_width_m: float,
        confirmed: Callable[[int], bool] | None = None,
    ) -> tuple[float, float] | None:
        """:meth:`unseen_ahead`, with the widest angle off the course (degrees, seen from
        ``(x_m, y_m)``) at which a cell of the corridor that needs a look lies: how wide a look
        must be to take them all in."""
        step = 0.5 * self.cell_m
        ux, uy = math.sin(math.radians(course_deg)), math.cos(math.radians(course_deg))
        lateral = [k * step for k in range(-int(half_width_m / step), int(half_width_m / step) + 1)]
        if self._corridor_clear(x_m, y_m, ux, uy, near_m, far_m, lateral[-1]):
            return None
        free, echoes = self.free, self.echo_hits
        # cell_of, inlined: this runs on every moving step, over some 300 samples.
        c, x0, y0, cols, rows = self.cell_m, self.x0_m, self.y0_m, self.cols, self.rows
        across = [(offset * uy, offset * ux, abs(offset)) for offset in lateral]
        floor = math.floor
        nearest: float | None = None
        widest = 0.0
        d = near_m
        while d <= far_m + 1e-9:
            cx, cy = x_m + d * ux, y_m + d * uy
            for ox, oy, aside in across:
                j = floor((cx + ox - x0) / c)
                i = floor((cy - oy - y0) / c)
                if not (0 <= i < rows and 0 <= j < cols):
                    continue
                index = i * cols + j
                if index in echoes:
                    if confirmed is None or confirmed(index):
                        return None
                elif free[index]:
                    continue
                if nearest is None:
                    nearest = d
                widest = max(widest, math.degrees(math.atan2(aside, d)))
            d += step
        return None if nearest is None else (nearest, widest)

    def _corridor_clear(
        self,
        x_m: float,
        y_m: float,
        ux: float,
        uy: float,
        near_m: float,
        far_m: float,
        side_m: float,
    ) -> bool:
        """Whether every cell of the blocks under the corridor's bounding box is clear (known
        free, no echo): then no sample of :meth:`unseen_in_corridor` needs a look or meets an
        echo, and it need not take them (it runs on every moving step, over some 300)."""
        c, x0, y0, b = self.cell_m, self.x0_m, self.y0_m, BLOCK_CELLS
        xa, xb, ya, yb = x_m + near_m * ux, x_m + far_m * ux, y_m + near_m * uy, y_m + far_m * uy
        # The corners' box, a millimetre out: the samples lie within it, rounding included.
        wx, wy = abs(side_m * uy) + 1e-3, abs(side_m * ux) + 1e-3
        floor = math.floor
        j0 = max(0, floor((min(xa, xb) - wx - x0) / c))
        j1 = min(self.cols - 1, floor((max(xa, xb) + wx - x0) / c))
        i0 = max(0, floor((min(ya, yb) - wy - y0) / c))
        i1 = min(self.rows - 1, floor((max(ya, yb) + wy - y0) / c))
        if j0 > j1 or i0 > i1:
            return True
        unclear, bcols = self._unclear, self._bcols
        bj0, bj1 = j0 // b, j1 // b + 1
        for row in range((i0 // b) * bcols, (i1 // b) * bcols + 1, bcols):
            if unclear[row + bj0 : row + bj1].strip(b"\x00"):
                return False
        return True

    def covered_fraction(self) -> float:
        """The share of the area's cells that are covered (0 for an area with no cell)."""
        if self.area_cells == 0:
            return 0.0
        covered = self.covered
        hit = 0
        for i, runs in enumerate(self.area_runs):
            base = i * self.cols
            for s, e in runs:
                hit += covered.count(1, base + s, base + e)
        return hit / self.area_cells

    def echo_cells(self, min_hits: int = 1) -> list[int]:
        """The echo cells :meth:`confirmed` with ``min_hits``."""
        if not self.confirm_blocks:
            return [index for index, hits in self.echo_hits.items() if hits >= min_hits]
        sums: dict[int, int] = {}
        return [index for index in self.echo_hits if self._block_confirmed(index, min_hits, sums)]

    def confirmed(self, index: int, min_hits: int) -> bool:
        """Whether echo cell ``index`` is confirmed: it holds ``min_hits`` echoes or more; with
        :attr:`confirm_blocks`, it holds one and so does a cell of its 3 x 3 block whose own
        3 x 3 block holds ``min_hits``. That is the echo memory's rule (:meth:`EchoMap.add`,
        its recheck after a refute), so that what planning keeps clear of is what the mission
        gives a waypoint up for: by the cell's own hits, on an unseen `traps` world, revisit
        transits were planned 2 m from a face whose cells the beam had met once each, and the
        mission gave them up as against an obstacle."""
        if not self.confirm_blocks:
            return self.echo_hits.get(index, 0) >= min_hits
        return self._block_confirmed(index, min_hits, {})

    def _block_confirmed(self, index: int, min_hits: int, sums: dict[int, int]) -> bool:
        """:meth:`confirmed` with ``confirm_blocks``; ``sums`` caches the blocks' hits, for a
        caller that asks of many cells at once."""
        hits = self.echo_hits
        own = hits.get(index, 0)
        if own >= min_hits or not own:
            return own >= min_hits
        for other in self._block(index):
            if other not in hits:
                continue
            total = sums.get(other)
            if total is None:
                total = sums[other] = sum(hits.get(k, 0) for k in self._block(other))
            if total >= min_hits:
                return True
        return False

    def _block(self, index: int) -> list[int] | tuple[int, ...]:
        """The cells of the 3 x 3 block round ``index`` that lie on the grid."""
        row, col = divmod(index, self.cols)
        if 0 < row < self.rows - 1 and 0 < col < self.cols - 1:
            return tuple(index + step for step in self._block_steps)
        return self.cells_around(index, 1)

    def cells_around(self, index: int, reach: int) -> list[int]:
        """The cells within ``reach`` rows and columns of cell ``index`` (itself included)
        that lie on the grid, row by row."""
        cols = self.cols
        row, col = divmod(index, cols)
        return [
            i * cols + j
            for i in range(max(0, row - reach), min(self.rows, row + reach + 1))
            for j in range(max(0, col - reach), min(cols, col + reach + 1))
        ]

    def uncovered_mask(self, min_hits: int = 1, covered: bytearray | None = None) -> bytearray:
        """0/1 mask: in-area cells neither covered (in ``covered``, by default the map's own)
        nor holding ``min_hits`` echoes or more. Built row by row, so it needs no more memory
        than itself."""
        cols = self.cols
        mask = bytearray(cols * self.rows)
        covered = self.covered if covered is None else covered
        for i, runs in enumerate(self.area_runs):
            base = i * cols
            for s, e in runs:
                # 1 - covered, over the run: translate maps byte 0 to 1 and 1 to 0.
                mask[base + s : base + e] = covered[base + s : base + e].translate(_FLIP)
        for index in self.echo_cells(min_hits):
            mask[index] = 0
        return mask

    def uncovered_regions(
        self, min_area_m2: float = 0.0, min_hits: int = 1, covered: bytearray | None = None
    ) -> list[Region]:
        """The 4-connected components of uncovered in-area cells that hold no echo confirmed
        by ``min_hits`` hits, at least ``min_area_m2`` each, largest first. ``covered``: a
        coverage layer to use instead of the map's own (a plan's predicted one, say)."""
        comps = Components(self.uncovered_mask(min_hits, covered), self.rows, self.cols)
        cell_area = self.cell_m * self.cell_m
        out = []
        for runs in comps.groups().values():
            count = sum(e - s for _, s, e in runs)
            if count * cell_area >= min_area_m2:
                out.append(self._region(runs, count * cell_area))
        out.sort(key=lambda r: -r.area_m2)
        return out

    def _region(self, runs: list[Run], area_m2: float) -> Region:
        c = self.cell_m
        n = 0
        sx = sy = 0.0
        for row, s, e in runs:
            k = e - s
            n += k
            sx += k * (0.5 * (s + e))
            sy += k * (row + 0.5)
        cx, cy = sx / n, sy / n  # in cell units: columns and rows
        best = min(
            ((row, min(max(cx - 0.5, s), e - 1)) for row, s, e in runs),
            key=lambda rc: (rc[1] + 0.5 - cx) ** 2 + (rc[0] + 0.5 - cy) ** 2,
        )
        point = (self.x0_m + (int(best[1]) + 0.5) * c, self.y0_m + (best[0] + 0.5) * c)
        bbox = (
            self.x0_m + min(s for _, s, _ in runs) * c,
            self.y0_m + runs[0][0] * c,
            self.x0_m + max(e for _, _, e in runs) * c,
            self.y0_m + (runs[-1][0] + 1) * c,
        )
        free = sum(
            self.free.count(1, row * self.cols + s, row * self.cols + e) for row, s, e in runs
        )
        return Region(area_m2, point, bbox, tuple(runs), self.cols, free * c * c)

    def fence_runs_within(self, inset_m: float) -> list[list[tuple[int, int]]]:
        """The fence's runs with its line drawn ``inset_m`` nearer the area (never inside the
        area itself): :attr:`fence_runs` for 0."""
        if inset_m <= 0.0:
            return self.fence_runs
        return self._fence_runs(self.fence_margin_m - inset_m)

    def route_fence_runs(self, inset_m: float) -> list[list[tuple[int, int]]]:
        """The runs of the cells that lie inside the fence drawn ``inset_m`` nearer the area,
        every point of them and not only their centres: routes are planned over cells and
        flown as straight lines through them, and a line through a cell whose centre is on the
        fence line passes up to half the cell's diagonal (0.35 m of a 0.5 m cell) beyond it."""
        return self.fence_runs_within(inset_m + 0.5 * math.sqrt(2.0) * self.cell_m)

    def _fence_runs(self, margin_m: float) -> list[list[tuple[int, int]]]:
        """The area's runs, merged with the capsule of radius ``margin_m`` around each edge."""
        if margin_m <= 0.0:
            return [list(r) for r in self.area_runs]
        mask = self.mask_of_runs(self.area_runs)
        n = len(self.area)
        for k in range(n):
            (ax, ay), (bx, by) = self.area[k], self.area[(k + 1) % n]
            stamp_capsule(self, mask, ax, ay, bx, by, margin_m)
        out = []
        for i in range(self.rows):
            starts, ends = row_runs(mask, i * self.cols, self.cols)
            out.append(list(zip(starts, ends, strict=True)))
        return out


def stamp_capsule(
    cmap: CoverMap, mask: bytearray, x0: float, y0: float, x1: float, y1: float, w: float
) -> None:
    """Set in ``mask`` every cell whose centre lies within ``w`` metres of the segment
    (x0, y0)-(x1, y1): one slice assignment per row, so a 10 Hz step costs a few tens of
    microseconds whatever the swath.

    Each row's span is the hull of the end discs' and the rectangle's spans on the row's centre
    line, exact because the capsule is convex. The rectangle is the points with
    0 <= s <= length along the segment and |t| <= w across it, both linear in x."""
    if not w > 0.0:
        return
    c, gx, gy = cmap.cell_m, cmap.x0_m, cmap.y0_m
    i_lo = max(0, math.ceil((min(y0, y1) - w - gy) / c - 0.5))
    i_hi = min(cmap.rows - 1, math.floor((max(y0, y1) + w - gy) / c - 0.5))
    dx, dy = x1 - x0, y1 - y0
    length = math.hypot(dx, dy)
    ux, uy = (dx / length, dy / length) if length > 0.0 else (0.0, 0.0)
    cols, ones, last = cmap.cols, cmap.ones_row, cmap.cols - 1
    w2, inf = w * w, math.inf
    for i in range(i_lo, i_hi + 1):
        yc = gy + (i + 0.5) * c
        lo, hi = inf, -inf
        d0, d1 = yc - y0, yc - y1
        if -w <= d0 <= w:
            half = math.sqrt(w2 - d0 * d0)
            lo, hi = x0 - half, x0 + half
        if -w <= d1 <= w:
            half = math.sqrt(w2 - d1 * d1)
            lo, hi = min(lo, x1 - half), max(hi, x1 + half)
        if length > 0.0:
            along, across = d0 * uy, d0 * ux
            if ux != 0.0:
                sa, sb = x0 - along / ux, x0 + (length - along) / ux
                if sa > sb:
                    sa, sb = sb, sa
            elif 0.0 <= along <= length:
                sa, sb = -inf, inf
            else:
                sa, sb = inf, -inf
            if uy != 0.0:
                ta, tb = x0 + (w + across) / uy, x0 + (across - w) / uy
                if ta > tb:
                    ta, tb = tb, ta
            elif -w <= across <= w:
                ta, tb = -inf, inf
            else:
                ta, tb = inf, -inf
            a, b = max(sa, ta), min(sb, tb)
            if a <= b:
                lo, hi = min(lo, a), max(hi, b)
        if lo > hi:
            continue
        j_lo = math.ceil((lo - gx) / c - 0.5)
        j_hi = math.floor((hi - gx) / c - 0.5)
        if j_lo < 0:
            j_lo = 0
        if j_hi > last:
            j_hi = last
        if j_hi >= j_lo:
            base = i * cols
            mask[base + j_lo : base + j_hi + 1] = ones[: j_hi - j_lo + 1]


def _block_counts(cols: int, rows: int) -> bytearray:
    """The cells of each ``BLOCK_CELLS`` block of a ``cols`` x ``rows`` grid, row by row of
    blocks (those at the far edges are cut short)."""
    b = BLOCK_CELLS
    return bytearray(
        min(b, rows - bi) * min(b, cols - bj)
        for bi in range(0, rows, b)
        for bj in range(0, cols, b)
    )


def _polygon_runs(
    polygon: Sequence[Point], x0: float, y0: float, c: float, cols: int, rows: int
) -> list[list[tuple[int, int]]]:
    """Per row, the column runs whose centres lie inside ``polygon`` (the crossing rule of
    :func:`controller_b1.planar.point_in_polygon`, one scanline per row)."""
    out: list[list[tuple[int, int]]] = []
    n = len(polygon)
    for i in range(rows):
        y = y0 + (i + 0.5) * c
        xs = []
        px, py = polygon[n - 1]
        for k in range(n):
            qx, qy = polygon[k]
            if (qy > y) != (py > y):
                xs.append((px - qx) * (y - qy) / (py - qy) + qx)
            px, py = qx, qy
        xs.sort()
        runs = []
        for a, b in zip(xs[0::2], xs[1::2], strict=True):
            j0 = max(0, math.ceil((a - x0) / c - 0.5))
            j1 = min(cols, math.ceil((b - x0) / c - 0.5))
            if j1 > j0:
                runs.append((j0, j1))
        out.append(runs)
    return out
