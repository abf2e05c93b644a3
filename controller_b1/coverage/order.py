"""The order the cells are flown in, and where each is entered.

The cells are visited in the order that makes the whole path shortest: the in-cell routes
(:mod:`.lanes`) plus the shortest moves inside the area between cells (:mod:`.geodesic`). The
search is exact for up to :data:`EXACT_ORDER_MAX_CELLS` cells. Above that, the nearest cell goes
first and the order is then improved by local search.

Pure and standard library only (it runs on B1).
"""

from __future__ import annotations

from collections.abc import Callable
from itertools import pairwise

from controller_b1.coverage.geodesic import Geodesic
from controller_b1.coverage.lanes import Route
from controller_b1.geo import distance_m
from controller_b1.planar import Point

EXACT_ORDER_MAX_CELLS = 8
"""Up to this many cells, the cell order is searched exhaustively (dynamic programming over
subsets, about 2^n (4n)^2 steps). Above it, the nearest unvisited cell comes next, and runs of
cells are then reversed or moved while that shortens the path."""

_Move = Callable[[int, int, int, int], float]


def first_route(routes: list[list[Route]], corner: Point) -> tuple[int, int]:
    """The (cell, entry corner) whose entry lies nearest the start corner; ties go to the lowest
    cell, then the lowest corner."""
    best: tuple[float, int, int] | None = None
    for c, cell_routes in enumerate(routes):
        for route in cell_routes:
            d = distance_m(*route.lanes[0][0], *corner)
            if best is None or d < best[0]:
                best = (d, c, route.entry_corner)
    assert best is not None
    return best[1], best[2]


def order_cells(
    routes: list[list[Route]], geodesic: Geodesic, first: tuple[int, int]
) -> list[tuple[int, int]]:
    """The cells' flying order as (cell, entry corner), starting with ``first``, minimising the
    path length: the in-cell routes plus the shortest moves inside the area between cells.

    Up to EXACT_ORDER_MAX_CELLS cells the search is exhaustive. Above that, the nearest cell
    comes next, and the order is then improved by reversing or moving runs of cells while that
    shortens the path. For each order tried, the best entry corners come from :func:`_entries`."""
    count = len(routes)
    if count == 1:
        return [first]

    def move(c: int, entry: int, c2: int, entry2: int) -> float:
        return geodesic.distance(4 * c + routes[c][entry].exit_corner, 4 * c2 + entry2)

    if count <= EXACT_ORDER_MAX_CELLS:
        return _exact_order(routes, move, first)
    cells = [c for c, _ in _nearest_first_order(routes, move, first)]
    best_cost, best = _entries(routes, move, cells, first[1])
    improved = True
    while improved:
        improved = False
        for i in range(1, count - 1):
            for j in range(i + 1, count):
                reversed_run = cells[:i] + cells[i : j + 1][::-1] + cells[j + 1 :]
                moved = cells[:i] + cells[i + 1 : j + 1] + [cells[i]] + cells[j + 1 :]
                for candidate in (reversed_run, moved):
                    cost, order = _entries(routes, move, candidate, first[1])
                    if cost < best_cost - 1e-9:
                        best_cost, best, cells, improved = cost, order, candidate, True
    return best


def _exact_order(
    routes: list[list[Route]], move: _Move, first: tuple[int, int]
) -> list[tuple[int, int]]:
    """Dynamic programming over (cells visited, last cell, its entry corner)."""
    count = len(routes)
    c0, e0 = first
    State = tuple[int, int, int]
    layer: dict[State, tuple[float, State | None]] = {
        (1 << c0, c0, e0): (routes[c0][e0].length_m, None)
    }
    table = dict(layer)
    for _ in range(count - 1):
        grown: dict[State, tuple[float, State | None]] = {}
        for here in sorted(layer):
            mask, c, e = here
            cost = layer[here][0]
            for c2 in range(count):
                if mask & (1 << c2):
                    continue
                for e2 in range(4):
                    total = cost + move(c, e, c2, e2) + routes[c2][e2].length_m
                    key = (mask | (1 << c2), c2, e2)
                    if key not in grown or total < grown[key][0]:
                        grown[key] = (total, here)
        layer = grown
        table.update(grown)
    state: State | None = min(sorted(layer), key=lambda s: layer[s][0])
    order = []
    while state is not None:
        order.append((state[1], state[2]))
        state = table[state][1]
    return order[::-1]


def _nearest_first_order(
    routes: list[list[Route]], move: _Move, first: tuple[int, int]
) -> list[tuple[int, int]]:
    """From ``first``, the unvisited cell with the shortest move (then the shortest route) next."""
    order = [first]
    left = set(range(len(routes))) - {first[0]}
    while left:
        c, e = order[-1]
        _, _, nxt, entry = min(
            (move(c, e, c2, e2), routes[c2][e2].length_m, c2, e2)
            for c2 in sorted(left)
            for e2 in range(4)
        )
        order.append((nxt, entry))
        left.remove(nxt)
    return order


def _entries(
    routes: list[list[Route]], move: _Move, cells: list[int], first_entry: int
) -> tuple[float, list[tuple[int, int]]]:
    """For cells flown in the order ``cells`` (the first entered at ``first_entry``): the best
    entry corner of each (Viterbi over the four corners) and the path length it gives."""
    costs = {first_entry: routes[cells[0]][first_entry].length_m}
    back: list[dict[int, int]] = []
    for previous, c in pairwise(cells):
        step: dict[int, float] = {}
        choice: dict[int, int] = {}
        for e in range(4):
            cost, k = min((costs[k] + move(previous, k, c, e), k) for k in sorted(costs))
            step[e] = cost + routes[c][e].length_m
            choice[e] = k
        costs = step
        back.append(choice)
    total, e = min((costs[k], k) for k in sorted(costs))
    entries = [e]
    for choice in reversed(back):
        entries.append(choice[entries[-1]])
    return total, list(zip(cells, entries[::-1], strict=True))
