"""Paths over the coverage map's cells: the planning masks, A*, line of sight and path smoothing
(issue 13 item 5). Pure and standard library only (it runs on B1). World metres.

**Masks** (0/1 per cell, built for one planning call and then dropped, one byte per cell):

- ``safe``: inside the fence and at least r_rs = r_r + d_s from every confirmed echo, measured
  from the echo's exact position to every point of the cell (:func:`echo_dilation`), so
  any point of a safe cell, and any segment over safe cells, keeps r_rs.
- ``body``: the same with r_r alone: where the vehicle's disk fits without touching an echo. Used
  only to back out of a pocket it is already in.

**A*** moves between the 8 neighbours of a cell, a diagonal only if both cells beside it are
set too (no corner cutting), so its connectivity is exactly the 4-connectivity that
:class:`covermap.Components` labels with: a goal in the start's component is always found.
Unknown cells (neither swept nor passed by a ping) are allowed, at ``unknown_cost`` times the
length: every revisit target is unknown space, the sonar sweeps ahead and VFH+ guards every metre
of the way, so forbidding them would forbid the revisits; the small premium prefers the way
the vehicle has already flown when it is about as short. Scratch: 4 bytes (cost) + 1 (parent)
per cell for the duration of one search.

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
_STEPS = ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1))


def echo_dilation(cmap: CoverMap, radius_m: float, min_hits: int, mask: bytearray) -> None:
    """Clear in ``mask`` every cell whose square comes within ``radius_m`` of a confirmed echo
    (``min_hits`` hits or more): its exact positions, or its whole cell if it has too many. Any
    point of a cell left set is then at least ``radius_m`` from every such echo."""
    c = cmap.cell_m
    zeros = bytes(cmap.cols)
    for index in cmap.echo_cells(min_hits):
        points = cmap.echo_points.get(index) or []
        if points:
            boxes = [(px, py, px, py) for px, py in points]
        else:
            cx, cy = cmap.centre_of(index)
            boxes = [(cx - 0.5 * c, cy - 0.5 * c, cx + 0.5 * c, cy + 0.5 * c)]
        for box in boxes:
            _clear_box(cmap, box, radius_m, mask, zeros)


def _clear_box(
    cmap: CoverMap,
    box: tuple[float, float, float, float],
    r: float,
    mask: bytearray,
    zeros: bytes,
) -> None:
    c, x0, y0, cols = cmap.cell_m, cmap.x0_m, cmap.y0_m, cmap.cols
    bx0, by0, bx1, by1 = box
    i_lo = max(0, math.floor((by0 - r - y0) / c) - 1)
    i_hi = min(cmap.rows - 1, math.floor((by1 + r - y0) / c))
    for i in range(i_lo, i_hi + 1):
        ylo = y0 + i * c
        dy = max(0.0, ylo - by1, by0 - ylo - c)
        if dy > r:
            continue
        half = math.sqrt(r * r - dy * dy)
        # Columns whose square [x0 + j c, x0 + (j + 1) c] meets [bx0 - half, bx1 + half].
        j_lo = max(0, math.ceil((bx0 - half - x0) / c) - 1)
        j_hi = min(cols - 1, math.floor((bx1 + half - x0) / c))
        if j_hi >= j_lo:
            base = i * cols
            mask[base + j_lo : base + j_hi + 1] = zeros[: j_hi - j_lo + 1]


def echo_cell_mask(cmap: CoverMap, min_hits: int, mask: bytearray) -> None:
    """Clear in ``mask`` the cells that hold a confirmed echo (no clearance grown)."""
    for index in cmap.echo_cells(min_hits):
        mask[index] = 0


def clearance_mask(cmap: CoverMap, clearance_m: float, min_hits: int) -> bytearray:
    """0/1: cells inside the fence whose every point is at least ``clearance_m`` from every
    echo with ``min_hits`` hits or more."""
    mask = cmap.mask_of_runs(cmap.fence_runs)
    echo_dilation(cmap, clearance_m, min_hits, mask)
    return mask


def astar(
    cmap: CoverMap,
    mask: bytearray | bytes,
    start: int,
    goal: int,
    unknown_cost: float = 1.0,
    max_expansions: int = 0,
) -> list[int] | None:
    """The cheapest 8-connected path of set cells from cell ``start`` to cell ``goal`` (both
    included), or None if there is none (or ``max_expansions`` > 0 runs out)."""
    if not (mask[start] and mask[goal]):
        return None
    cols, rows = cmap.cols, cmap.rows
    n = cols * rows
    cost = array("f", [math.inf]) * n
    parent = bytearray(n)  # 1 + the index into _STEPS of the move that reached the cell
    covered, free = cmap.covered, cmap.free
    gi, gj = divmod(goal, cols)
    cost[start] = 0.0
    heap = [(0.0, 0.0, start)]
    expansions = 0
    while heap:
        _, g, cell = heapq.heappop(heap)
        if cell == goal:
            return _walk_back(parent, goal, cols)
        if g > cost[cell]:
            continue
        expansions += 1
        if max_expansions and expansions > max_expansions:
            return None
        i, j = divmod(cell, cols)
        for k, (dj, di) in enumerate(_STEPS):
            ni, nj = i + di, j + dj
            if not (0 <= ni < rows and 0 <= nj < cols):
                continue
            nb = ni * cols + nj
            if not mask[nb]:
                continue
            if k >= 4:
                if not (mask[i * cols + nj] and mask[ni * cols + j]):
                    continue
                step = SQRT2
            else:
                step = 1.0
            if not (covered[nb] or free[nb]):
                step *= unknown_cost
            ng = g + step
            if ng < cost[nb]:
                cost[nb] = ng
                ng = cost[nb]  # as stored (float32), so that the pop below compares alike
                parent[nb] = k + 1
                ddi, ddj = abs(gi - ni), abs(gj - nj)
                h = (ddi + ddj) + (SQRT2 - 2.0) * min(ddi, ddj)
                heapq.heappush(heap, (ng + 1.0001 * h, ng, nb))
    return None


def _walk_back(parent: bytearray, goal: int, cols: int) -> list[int]:
    path = [goal]
    cell = goal
    while parent[cell]:
        dj, di = _STEPS[parent[cell] - 1]
        cell -= di * cols + dj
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


def smooth(
    cmap: CoverMap, mask: bytearray | bytes, start: Point, cells: Sequence[int]
) -> list[Point]:
    """The cell path ``cells`` from the point ``start`` as few straight legs over set cells:
    the corner points (cell centres) after ``start``, the last one the final cell's centre."""
    if not cells:
        return []
    points = [cmap.centre_of(index) for index in cells]
    out: list[Point] = []
    anchor = start
    k = 0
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
        if best == k:
            best = k + 1  # neighbouring cells: always connected
        out.append(points[best])
        anchor = points[best]
        k = best
    if not out:
        out.append(points[-1])
    return out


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
