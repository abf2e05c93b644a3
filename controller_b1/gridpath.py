"""Paths over the coverage map's cells: the planning masks, A*, line of sight and path smoothing
(issue 13 item 5). Pure and standard library only (it runs on B1). World metres.

**Masks** (0/1 per cell, built for one planning call and then dropped, one byte per cell):

- ``safe``: inside the fence and at least r_rs = r_r + d_s from every confirmed echo, measured
  from the echo's exact position to every point of the cell (:func:`echo_dilation`), so
  any point of a safe cell, and any segment over safe cells, keeps r_rs. For an exact ray,
  revisit routes keep it at the cells' centres instead (``centres``,
  :attr:`controller_b1.revisit.Geometry.centre_routes`): a passage then needs to be only a cell's
  width wider than 2 r_rs, not three, for a chain of cells to pass it, and a segment over
  their cells keeps r_rs less half a cell's diagonal (0.35 m of d_s = 2 m).
- ``body``: the same with a smaller clearance (r_r + d_s / 2, or r_r alone: where the vehicle's
  disk fits without touching an echo). Used only to back out of a pocket it is already in.

**A*** moves between the 8 neighbours of a cell, a diagonal only if both cells beside it are
set too (no corner cutting), so its connectivity is exactly the 4-connectivity that
:class:`gridruns.Components` labels with: a goal in the start's component is always found.
Unknown cells (neither swept nor passed by a ping) are allowed, at ``unknown_cost`` times the
length: every revisit target is unknown space, the sonar sweeps ahead and VFH+ guards every metre
of the way, so forbidding them would forbid the revisits; the small premium prefers the way
the vehicle has already flown when it is about as short. Scratch: 4 bytes (cost) + 1 (parent)
per cell of the grid searched (a window, the 3 x 3 blocks, or the whole grid), for the
duration of one search.

**Smoothing** pulls the cell path straight wherever the segment between two of its points
crosses only set cells (an exact grid traversal, corners included), so a transit over open
water is one straight leg.
"""

from __future__ import annotations

import heapq
import math
from array import array
from collections.abc import Sequence

from controller_b1.covermap import CoverMap
from controller_b1.planar import Point

SQRT2 = math.sqrt(2.0)


def echo_dilation(
    cmap: CoverMap, radius_m: float, min_hits: int, mask: bytearray, centres: bool = False
) -> None:
    """Clear in ``mask`` every cell whose square comes within ``radius_m`` of a confirmed echo
    (``min_hits`` hits or more): its exact positions, or its whole cell if it has too many. Any
    point of a cell left set is then at least ``radius_m`` from every such echo. ``centres``:
    only the cells whose centre does, so that every centre left set keeps ``radius_m`` and any
    point of its cell at least ``radius_m`` less half the cell's diagonal."""
    for index in cmap.echo_cells(min_hits):
        clear_echo(cmap, index, radius_m, mask, centres)


def clear_echo(
    cmap: CoverMap,
    index: int,
    radius_m: float,
    mask: bytearray,
    centres: bool = False,
    point: Point | None = None,
) -> None:
    """Clear in ``mask`` every cell within ``radius_m`` of echo cell ``index`` (the rule of
    :func:`echo_dilation`, one cell of it): of ``point`` alone when given (a position just
    added to the cell), else of each of the cell's exact positions, or of its whole square when
    it keeps none."""
    c = cmap.cell_m
    zeros = bytes(cmap.cols)
    clear = _clear_centres if centres else _clear_box
    points = [point] if point is not None else cmap.echo_points.get(index) or []
    if points:
        boxes = [(px, py, px, py) for px, py in points]
    else:
        cx, cy = cmap.centre_of(index)
        boxes = [(cx - 0.5 * c, cy - 0.5 * c, cx + 0.5 * c, cy + 0.5 * c)]
    for box in boxes:
        clear(cmap, box, radius_m, mask, zeros)


def _clear_box(
    cmap: CoverMap,
    box: tuple[float, float, float, float],
    r: float,
    mask: bytearray,
    zeros: bytes,
) -> None:
    c, x0, y0, cols = cmap.cell_m, cmap.x0_m, cmap.y0_m, cmap.cols
    last_col = cols - 1
    bx0, by0, bx1, by1 = box
    r2 = r * r
    i_lo = max(0, math.floor((by0 - r - y0) / c) - 1)
    i_hi = min(cmap.rows - 1, math.floor((by1 + r - y0) / c))
    for i in range(i_lo, i_hi + 1):
        ylo = y0 + i * c
        if ylo > by1:
            dy = ylo - by1
        elif by0 > ylo + c:
            dy = by0 - ylo - c
        else:
            dy = 0.0
        if dy > r:
            continue
        half = math.sqrt(r2 - dy * dy)
        # Columns whose square [x0 + j c, x0 + (j + 1) c] meets [bx0 - half, bx1 + half].
        j_lo = math.ceil((bx0 - half - x0) / c) - 1
        j_hi = math.floor((bx1 + half - x0) / c)
        if j_lo < 0:
            j_lo = 0
        if j_hi > last_col:
            j_hi = last_col
        if j_hi >= j_lo:
            base = i * cols
            mask[base + j_lo : base + j_hi + 1] = zeros[: j_hi - j_lo + 1]


def _clear_centres(
    cmap: CoverMap,
    box: tuple[float, float, float, float],
    r: float,
    mask: bytearray,
    zeros: bytes,
) -> None:
    c, x0, y0, cols = cmap.cell_m, cmap.x0_m, cmap.y0_m, cmap.cols
    last_col = cols - 1
    bx0, by0, bx1, by1 = box
    r2 = r * r
    # Rows whose centre y0 + (i + 0.5) c lies strictly within r of [by0, by1].
    i_lo = max(0, math.floor((by0 - r - y0) / c - 0.5) + 1)
    i_hi = min(cmap.rows - 1, math.ceil((by1 + r - y0) / c - 0.5) - 1)
    for i in range(i_lo, i_hi + 1):
        yc = y0 + (i + 0.5) * c
        dy = by0 - yc if yc < by0 else (yc - by1 if yc > by1 else 0.0)
        if dy >= r:
            continue
        half = math.sqrt(r2 - dy * dy)
        # Columns whose centre lies strictly inside (bx0 - half, bx1 + half).
        j_lo = max(0, math.floor((bx0 - half - x0) / c - 0.5) + 1)
        j_hi = min(last_col, math.ceil((bx1 + half - x0) / c - 0.5) - 1)
        if j_hi >= j_lo:
            base = i * cols
            mask[base + j_lo : base + j_hi + 1] = zeros[: j_hi - j_lo + 1]


def echo_cell_mask(cmap: CoverMap, min_hits: int, mask: bytearray) -> None:
    """Clear in ``mask`` the cells that hold a confirmed echo (no clearance grown)."""
    for index in cmap.echo_cells(min_hits):
        mask[index] = 0


def clearance_mask(
    cmap: CoverMap,
    clearance_m: float,
    min_hits: int,
    fence_inset_m: float = 0.0,
    whole_cells: bool = False,
    centres: bool = False,
) -> bytearray:
    """0/1: cells inside the fence (drawn ``fence_inset_m`` nearer the area,
    :meth:`CoverMap.fence_runs_within`) whose every point is at least ``clearance_m`` from every
    echo with ``min_hits`` hits or more. ``whole_cells``: only cells wholly inside the fence
    (:meth:`CoverMap.route_fence_runs`), for routes flown through them; what the vehicle can
    reach at all (dead ends) keeps every cell whose centre is inside. ``centres``: the clearance
    is kept at the cells' centres (:func:`echo_dilation`). The grid's border cells are always
    clear, so that a search over the mask needs no bounds checks."""
    if whole_cells:
        runs = cmap.route_fence_runs(fence_inset_m)
    else:
        runs = cmap.fence_runs_within(fence_inset_m)
    mask = cmap.mask_of_runs(runs)
    echo_dilation(cmap, clearance_m, min_hits, mask, centres)
    clear_border(mask, cmap.cols, cmap.rows)
    return mask


def clear_disk(cmap: CoverMap, mask: bytearray, x_m: float, y_m: float, radius_m: float) -> None:
    """Clear in ``mask`` the cells whose centres lie within ``radius_m`` of (x, y)."""
    _clear_centres(cmap, (x_m, y_m, x_m, y_m), radius_m, mask, bytes(cmap.cols))


def clear_border(mask: bytearray, cols: int, rows: int) -> None:
    """Clear the outermost cells of a ``cols`` x ``rows`` mask, so that a search over it needs
    no bounds checks."""
    mask[:cols] = bytes(cols)
    mask[(rows - 1) * cols :] = bytes(cols)
    for i in range(rows):
        mask[i * cols] = 0
        mask[i * cols + cols - 1] = 0


def astar(
    mask: bytearray | bytes,
    cols: int,
    start: int,
    goal: int,
    known: tuple[bytes | bytearray, bytes | bytearray] | None = None,
    unknown_cost: float = 1.0,
    max_expansions: int = 0,
) -> list[int] | None:
    """The cheapest 8-connected path of set cells of ``mask`` (a grid ``cols`` wide) from cell
    ``start`` to cell ``goal`` (both included), or None if there is none. The mask's border
    cells must be clear (as :func:`clearance_mask` leaves them). Costs are in cells: 1 along a
    row or column, sqrt(2) diagonally, times ``unknown_cost`` into a cell that is 0 in both
    masks of ``known`` (the map's ``covered`` and ``free``; all known if None).
    ``max_expansions`` > 0: give up (None) after that many cells expanded. Scratch: 5 bytes
    per cell of the grid (float32 cost, parent move) for the duration of the search."""
    if not (mask[start] and mask[goal]):
        return None
    n = len(mask)
    cost = array("f", [math.inf]) * n
    parent = bytearray(n)  # 1 + the index into the moves of the move that reached the cell
    seen, passed = (mask, mask) if known is None else known
    gi, gj = divmod(goal, cols)
    straight = ((1, 1), (-1, 2), (cols, 3), (-cols, 4))
    diagonal = (
        (cols + 1, 1, cols, 5),
        (cols - 1, -1, cols, 6),
        (1 - cols, 1, -cols, 7),
        (-1 - cols, -1, -cols, 8),
    )
    unknown_diagonal = SQRT2 * unknown_cost
    cost[start] = 0.0
    # Ties broken towards the deeper node (larger g): far fewer expansions over open water.
    heap = [(0.0, 0.0, start)]
    pop, push = heapq.heappop, heapq.heappush
    expansions = 0
    while heap:
        _, neg_g, cell = pop(heap)
        g = -neg_g
        if cell == goal:
            return _walk_back(parent, goal, _moves(cols))
        if g > cost[cell]:
            continue
        expansions += 1
        if expansions == max_expansions:
            return None
        for delta, code in straight:
            nb = cell + delta
            if mask[nb]:
                ng = g + (1.0 if seen[nb] or passed[nb] else unknown_cost)
                if ng < cost[nb]:
                    cost[nb] = ng
                    ng = cost[nb]  # as stored (float32), so that the pop compares alike
                    parent[nb] = code
                    di, dj = divmod(nb, cols)
                    di, dj = abs(gi - di), abs(gj - dj)
                    push(heap, (ng + di + dj + (SQRT2 - 2.0) * min(di, dj), -ng, nb))
        for delta, side_a, side_b, code in diagonal:
            nb = cell + delta
            if mask[nb] and mask[cell + side_a] and mask[cell + side_b]:
                ng = g + (SQRT2 if seen[nb] or passed[nb] else unknown_diagonal)
                if ng < cost[nb]:
                    cost[nb] = ng
                    ng = cost[nb]
                    parent[nb] = code
                    di, dj = divmod(nb, cols)
                    di, dj = abs(gi - di), abs(gj - dj)
                    push(heap, (ng + di + dj + (SQRT2 - 2.0) * min(di, dj), -ng, nb))
    return None


def _moves(cols: int) -> tuple[int, ...]:
    """The index step of each parent code (code 0: the start)."""
    return (0, 1, -1, cols, -cols, cols + 1, cols - 1, 1 - cols, -1 - cols)


def _walk_back(parent: bytearray, goal: int, moves: tuple[int, ...]) -> list[int]:
    path = [goal]
    cell = goal
    while parent[cell]:
        cell -= moves[parent[cell]]
        path.append(cell)
    path.reverse()
    return path


def line_clear(cmap: CoverMap, mask: bytearray | bytes, a: Point, b: Point) -> bool:
    """True if every cell the segment a-b passes through (or touches at a corner) is set in
    ``mask`` and on the grid (an exact traversal, Amanatides and Woo)."""
    c = cmap.cell_m
    fx, fy = (a[0] - cmap.x0_m) / c, (a[1] - cmap.y0_m) / c
    tx, ty = (b[0] - cmap.x0_m) / c, (b[1] - cmap.y0_m) / c
    j, i = math.floor(fx), math.floor(fy)
    j_end, i_end = math.floor(tx), math.floor(ty)
    cols, rows = cmap.cols, cmap.rows

    def ok(ii: int, jj: int) -> bool:
        return 0 <= ii < rows and 0 <= jj < cols and bool(mask[ii * cols + jj])

    if not ok(i, j):
        return False
    dx, dy = tx - fx, ty - fy
    step_j = 1 if dx > 0 else -1
    step_i = 1 if dy > 0 else -1
    t_dx = abs(1.0 / dx) if dx != 0.0 else math.inf
    t_dy = abs(1.0 / dy) if dy != 0.0 else math.inf
    t_x = ((j + 1 - fx) if dx > 0 else (fx - j)) * t_dx if dx != 0.0 else math.inf
    t_y = ((i + 1 - fy) if dy > 0 else (fy - i)) * t_dy if dy != 0.0 else math.inf
    for _ in range(abs(j_end - j) + abs(i_end - i) + 1):
        if i == i_end and j == j_end:
            return True
        if min(t_x, t_y) > 1.0 + 1e-9:
            # Rounding stopped one boundary short of the end cell, which b lies in.
            return ok(i_end, j_end)
        if t_x < t_y:
            j += step_j
            t_x += t_dx
        elif t_y < t_x:
            i += step_i
            t_y += t_dy
        else:
            # Through a corner: both cells beside it are touched.
            if not (ok(i, j + step_j) and ok(i + step_i, j)):
                return False
            j += step_j
            i += step_i
            t_x += t_dx
            t_y += t_dy
        if not ok(i, j):
            return False
    return i == i_end and j == j_end


def pull_straight(
    cmap: CoverMap, mask: bytearray | bytes, start: Point, points: Sequence[Point]
) -> list[Point]:
    """The path from ``start`` through ``points`` (each in sight of the one before, as
    neighbouring cells' centres are) as few straight legs over set cells: the corners kept,
    ``points[-1]`` last."""
    out: list[Point] = []
    anchor = start
    k = -1  # the anchor's index in points (-1: start)
    last = len(points) - 1
    while k < last:
        # Jump as far along the path as the anchor sees, doubling then backing off.
        step, best = 1, k
        while best + step <= last and line_clear(cmap, mask, anchor, points[best + step]):
            best += step
            step *= 2
        while step > 1:
            step //= 2
            if best + step <= last and line_clear(cmap, mask, anchor, points[best + step]):
                best += step
        best = max(best, k + 1)
        out.append(points[best])
        anchor = points[best]
        k = best
    return out


BUDGET_PER_CELL = 4.0
BUDGET_CELLS = 400.0
"""The cell A* of a transit gives up after BUDGET_CELLS + BUDGET_PER_CELL expansions per cell of
straight-line distance, and the block A* takes over: short detours (round a rock) keep the
cells' shortest way, long ones (round a wall) cost milliseconds instead of tens of them. On the
``auh-bench revisit`` survey: 9 % more transit than cell A* alone, in 40 % of its time."""


WINDOW_M = 30.0
"""The budgeted cell A* searches the cells within this of the transit's ends' bounding box: a
detour round a rock fits, and its scratch stays a fraction of the grid's."""


class Router:
    """Transits over one mask (:func:`clearance_mask`): the straight line if it is clear, else
    A* over the cells within a budget and a window (:data:`BUDGET_CELLS`, :data:`WINDOW_M`),
    else A* over blocks of ``block`` x ``block`` cells that are all set (``block`` squared
    times fewer nodes), else A* over all the cells without a budget (a passage too thin for a
    whole block); then pulled straight. ``unknown_cost`` as in :func:`astar` (the blocks count
    as known)."""

    def __init__(
        self, cmap: CoverMap, mask: bytearray, unknown_cost: float = 1.0, block: int = 3
    ) -> None:
        self.cmap, self.mask, self.unknown_cost, self.block = cmap, mask, unknown_cost, block
        self._coarse: bytearray | None = None
        self.budget_per_cell = BUDGET_PER_CELL
        self.budget_cells = BUDGET_CELLS
        self.coarse_cols = cmap.cols // block
        self.coarse_rows = cmap.rows // block

    def route(self, here: Point, there: Point) -> list[Point]:
        """The legs from ``here`` to ``there`` (the last point); just ``[there]`` if they are
        in sight of each other or not connected at all (the caller checks they are)."""
        cmap, mask = self.cmap, self.mask
        if line_clear(cmap, mask, here, there):
            return [there]
        a, b = cmap.cell_of(*here), cmap.cell_of(*there)
        budget = self.budget_per_cell * math.dist(here, there) / cmap.cell_m + self.budget_cells
        cells = self._windowed(a, b, int(budget))
        known = (cmap.covered, cmap.free)
        points = None
        if cells is None:
            points = self._coarse_route(here, there)
        if points is None and cells is None:
            cells = astar(mask, cmap.cols, a, b, known, self.unknown_cost)
            if not cells:
                return [there]
        if cells is not None:
            points = [cmap.centre_of(index) for index in cells[1:-1]]
        assert points is not None
        return pull_straight(cmap, mask, here, [*points, there])

    def _windowed(self, a: int, b: int, budget: int) -> list[int] | None:
        known = (self.cmap.covered, self.cmap.free)
        return windowed_astar(self.cmap, self.mask, a, b, budget, known, self.unknown_cost)

    def _coarse_mask(self) -> bytearray:
        """1 for each block whose cells are all set; the outer blocks clear. Built block row by
        block row: the AND of its ``block`` rows, then of ``block`` neighbouring bytes, as
        integers of one row each."""
        if self._coarse is None:
            cmap, k, mask = self.cmap, self.block, self.mask
            cols = cmap.cols
            cb, rb = self.coarse_cols, self.coarse_rows
            coarse = bytearray(cb * rb)
            for bi in range(1, rb - 1):
                base = bi * k * cols
                rows_and = int.from_bytes(mask[base : base + cols], "little")
                for di in range(1, k):
                    start = base + di * cols
                    rows_and &= int.from_bytes(mask[start : start + cols], "little")
                both = rows_and
                for dj in range(1, k):
                    both &= rows_and >> (8 * dj)
                row = both.to_bytes(cols, "little")
                coarse[bi * cb + 1 : bi * cb + cb - 1] = row[k : (cb - 1) * k : k]
            self._coarse = coarse
        return self._coarse

    def _block_centre(self, index: int) -> Point:
        bi, bj = divmod(index, self.coarse_cols)
        c, k = self.cmap.cell_m, self.block
        return (self.cmap.x0_m + (bj + 0.5) * k * c, self.cmap.y0_m + (bi + 0.5) * k * c)

    def _attach(self, p: Point, coarse: bytearray) -> int:
        """The nearest whole block within two blocks whose centre ``p`` sees, or -1."""
        cmap, k, cb = self.cmap, self.block, self.coarse_cols
        bj = math.floor((p[0] - cmap.x0_m) / (k * cmap.cell_m))
        bi = math.floor((p[1] - cmap.y0_m) / (k * cmap.cell_m))
        near = [
            (i * cb + j)
            for i in range(max(0, bi - 2), min(self.coarse_rows, bi + 3))
            for j in range(max(0, bj - 2), min(cb, bj + 3))
            if coarse[i * cb + j]
        ]
        near.sort(key=lambda b: math.dist(p, self._block_centre(b)))
        for b in near:
            if line_clear(cmap, self.mask, p, self._block_centre(b)):
                return b
        return -1

    def _coarse_route(self, here: Point, there: Point) -> list[Point] | None:
        coarse = self._coarse_mask()
        a, b = self._attach(here, coarse), self._attach(there, coarse)
        if a < 0 or b < 0:
            return None
        blocks = astar(coarse, self.coarse_cols, a, b)
        if blocks is None:
            return None
        return [self._block_centre(index) for index in blocks]


def windowed_astar(
    cmap: CoverMap,
    mask: bytearray,
    a: int,
    b: int,
    budget: int,
    known: tuple[bytearray, bytearray] | None = None,
    unknown_cost: float = 1.0,
) -> list[int] | None:
    """The budgeted cell A* from cell ``a`` to ``b``, run on a copy of the cells within
    :data:`WINDOW_M` of their bounding box (its edge cleared): its scratch is the window's,
    not the whole grid's. ``known`` and ``unknown_cost`` as in :func:`astar`. The path in the
    grid's indices, or None."""
    cols = cmap.cols
    (ai, aj), (bi, bj) = divmod(a, cols), divmod(b, cols)
    grow = math.ceil(WINDOW_M / cmap.cell_m)
    i0, i1 = max(0, min(ai, bi) - grow), min(cmap.rows, max(ai, bi) + grow + 1)
    j0, j1 = max(0, min(aj, bj) - grow), min(cols, max(aj, bj) + grow + 1)
    width = j1 - j0
    sub, seen, passed = bytearray(), bytearray(), bytearray()
    for i in range(i0, i1):
        lo, hi = i * cols + j0, i * cols + j1
        sub += mask[lo:hi]
        if known is not None:
            seen += known[0][lo:hi]
            passed += known[1][lo:hi]
    clear_border(sub, width, i1 - i0)
    start = (ai - i0) * width + aj - j0
    goal = (bi - i0) * width + bj - j0
    window_known = None if known is None else (seen, passed)
    path = astar(sub, width, start, goal, window_known, unknown_cost, budget)
    if path is None:
        return None
    return [(k // width + i0) * cols + k % width + j0 for k in path]


def path_length_m(start: Point, points: Sequence[Point]) -> float:
    """The length of the polyline from ``start`` through ``points``, metres."""
    total = 0.0
    x, y = start
    for px, py in points:
        total += math.hypot(px - x, py - y)
        x, y = px, py
    return total


def nearest_set_cell(
    cmap: CoverMap, mask: bytearray | bytes, x_m: float, y_m: float, within_m: float
) -> int:
    """The set cell of ``mask`` whose centre is nearest (x_m, y_m) within ``within_m``, or -1."""
    c = cmap.cell_m
    reach = math.ceil(within_m / c) + 1
    j0 = math.floor((x_m - cmap.x0_m) / c)
    i0 = math.floor((y_m - cmap.y0_m) / c)
    best, best_d2 = -1, within_m * within_m
    for i in range(max(0, i0 - reach), min(cmap.rows, i0 + reach + 1)):
        yc = cmap.y0_m + (i + 0.5) * c
        base = i * cmap.cols
        for j in range(max(0, j0 - reach), min(cmap.cols, j0 + reach + 1)):
            if mask[base + j]:
                xc = cmap.x0_m + (j + 0.5) * c
                d2 = (xc - x_m) ** 2 + (yc - y_m) ** 2
                if d2 <= best_d2:
                    best, best_d2 = base + j, d2
    return best
