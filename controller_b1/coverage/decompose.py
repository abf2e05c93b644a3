"""Boustrophedon cell decomposition of the area in the lane frame (paper section 2.1).

A concave area is split into cells. A sweep line parallel to the lanes moves across the area.
Cells are split where the number of crossings changes, and also where a floor or ceiling jumps
along an edge parallel to the lanes: that is the degenerate form of the same event, common in
rectilinear areas. Inside a cell every slice is one interval between a continuous floor and
ceiling, both runs of the area's boundary. Each cell gets its own lanes (:mod:`.lanes`).

Pure and standard library only (it runs on B1). Lane frame: s along the lanes, t across, metres.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from itertools import pairwise
from typing import NamedTuple

from controller_b1.planar import Point


@dataclass(frozen=True)
class Cell:
    """A decomposition cell in the lane frame (s along the lanes, t across). ``floor`` and
    ``ceiling`` are the boundary runs at the cell's low-s and high-s sides, as vertices in
    ascending t from ``t_lo`` to ``t_hi``."""

    t_lo: float
    t_hi: float
    floor: tuple[Point, ...]
    ceiling: tuple[Point, ...]


class _Trapezoid(NamedTuple):
    """One interval of the slices between t0 and t1: its floor runs from lo0 to lo1 along
    edge ``lo_edge``, its ceiling from hi0 to hi1 along ``hi_edge``."""

    t0: float
    t1: float
    lo0: float
    lo1: float
    hi0: float
    hi1: float
    lo_edge: int
    hi_edge: int


def decompose(local: list[Point]) -> list[Cell]:
    """Boustrophedon cell decomposition (paper section 2.1) of the area in the lane frame.

    The polygon is cut into slabs between consecutive vertex t values. Within a slab no vertex
    lies, so each slice is the same set of intervals, each between one floor and one ceiling
    edge: a trapezoid. A trapezoid joins the cell of the trapezoid below when its bottom interval
    is that one's top interval exactly. Otherwise the crossings changed (split or merge) or a
    floor or ceiling jumped along an edge parallel to the lanes, and a new cell starts. Cells are
    returned in order of (t_lo, floor s at t_lo)."""
    n = len(local)
    edges = [(local[i], local[(i + 1) % n], i) for i in range(n)]
    levels = sorted({p[1] for p in local})
    open_cells: dict[int, list[_Trapezoid]] = {}
    finished: list[list[_Trapezoid]] = []
    previous: list[tuple[_Trapezoid, int]] = []
    for t0, t1 in pairwise(levels):
        mid = 0.5 * (t0 + t1)
        crossing = sorted(
            (_s_at(a, b, mid), _s_at(a, b, t0), _s_at(a, b, t1), index)
            for a, b, index in edges
            if a[1] != b[1] and min(a[1], b[1]) <= t0 and max(a[1], b[1]) >= t1
        )
        current: list[tuple[_Trapezoid, int]] = []
        for lo, hi in zip(crossing[0::2], crossing[1::2], strict=True):
            piece = _Trapezoid(t0, t1, lo[1], lo[2], hi[1], hi[2], lo[3], hi[3])
            bottom = (piece.lo0, piece.hi0)
            cell_id = next((c for below, c in previous if (below.lo1, below.hi1) == bottom), None)
            if cell_id is None:
                cell_id = len(open_cells) + len(finished)
                open_cells[cell_id] = []
            open_cells[cell_id].append(piece)
            current.append((piece, cell_id))
        continuing = {cell_id for _, cell_id in current}
        for _, cell_id in previous:
            if cell_id not in continuing:
                finished.append(open_cells.pop(cell_id))
        previous = current
    finished.extend(open_cells.values())
    cells = [_cell_of(pieces) for pieces in finished]
    return sorted(cells, key=lambda c: (c.t_lo, c.floor[0][0]))


def _s_at(a: Point, b: Point, t: float) -> float:
    """The s of edge ab at across-coordinate t (exact at the edge's own end points)."""
    if t == a[1]:
        return a[0]
    if t == b[1]:
        return b[0]
    return a[0] + (b[0] - a[0]) * (t - a[1]) / (b[1] - a[1])


def _cell_of(pieces: list[_Trapezoid]) -> Cell:
    """A cell from its trapezoids (ascending t): floor and ceiling runs with a vertex only
    where the boundary edge changes."""
    floor: list[Point] = [(pieces[0].lo0, pieces[0].t0)]
    ceiling: list[Point] = [(pieces[0].hi0, pieces[0].t0)]
    for piece, after in zip(pieces, [*pieces[1:], None], strict=True):
        if after is None or after.lo_edge != piece.lo_edge:
            floor.append((piece.lo1, piece.t1))
        if after is None or after.hi_edge != piece.hi_edge:
            ceiling.append((piece.hi1, piece.t1))
    return Cell(pieces[0].t0, pieces[-1].t1, tuple(floor), tuple(ceiling))


def chain_at(chain: Sequence[Point], t: float) -> float:
    """The s of a floor or ceiling run at across-coordinate t (t within the run)."""
    for (s0, t0), (s1, t1) in pairwise(chain):
        if t <= t1 or (s1, t1) == chain[-1]:
            if t1 == t0:
                return s1
            u = min(1.0, max(0.0, (t - t0) / (t1 - t0)))
            return s0 + (s1 - s0) * u
    return chain[-1][0]


def chain_between(chain: Sequence[Point], t_from: float, t_to: float, tol: float) -> list[Point]:
    """The run's vertices strictly between t_from and t_to, in order from t_from to t_to."""
    lo, hi = min(t_from, t_to), max(t_from, t_to)
    inner = [p for p in chain if lo + tol < p[1] < hi - tol]
    return inner if t_to >= t_from else inner[::-1]


def chain_piece(chain: Sequence[Point], t_from: float, t_to: float, tol: float) -> list[Point]:
    """The run from t_from to t_to as a polyline, both ends included."""
    return [
        (chain_at(chain, t_from), t_from),
        *chain_between(chain, t_from, t_to, tol),
        (chain_at(chain, t_to), t_to),
    ]
