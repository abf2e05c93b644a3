"""The order of revisits: which segment (a region's chain of passes, entry to exit) to fly next
and which way round, so that the transit between them stays short (issue 13 item 5).

Pure and standard library only (it runs on B1). Straight-line distances, world metres: the
transits are routed afterwards, and these orderings are cheap enough to run on every plan.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from controller_b1.planar import Point

TWO_OPT_BUDGET = 100_000
"""Move evaluations 2-opt may spend: a full sweep of up to about 450 segments, several sweeps
of the tens a survey usually leaves (a 300 x 200 m survey's plan: well under 0.1 s)."""


def order_segments(start: Point, segments: Sequence[tuple[Point, Point]]) -> list[tuple[int, bool]]:
    """Stage 4: the order (index, flown backwards) that keeps the straight-line transit from
    ``start`` through the segments (entry, exit) short: nearest-next then 2-opt (within
    :data:`TWO_OPT_BUDGET`); the index order if that were shorter, so it never is longer."""
    if not segments:
        return []
    tour = _two_opt(start, segments, _nearest_next(start, segments))
    plain = [(k, False) for k in range(len(segments))]
    if transit_length(start, segments, plain) < transit_length(start, segments, tour):
        return plain
    return tour


def transit_length(
    start: Point, segments: Sequence[tuple[Point, Point]], order: Sequence[tuple[int, bool]]
) -> float:
    """The straight-line transit of ``order`` from ``start``, metres."""
    total = 0.0
    here = start
    for index, flipped in order:
        entry, exit_ = segments[index][::-1] if flipped else segments[index]
        total += math.dist(here, entry)
        here = exit_
    return total


def _nearest_next(start: Point, segments: Sequence[tuple[Point, Point]]) -> list[tuple[int, bool]]:
    left = set(range(len(segments)))
    here = start
    out = []
    while left:
        index, flipped = min(
            ((k, f) for k in left for f in (False, True)),
            key=lambda kf: (math.dist(here, segments[kf[0]][1 if kf[1] else 0]), kf),
        )
        out.append((index, flipped))
        here = segments[index][0 if flipped else 1]
        left.remove(index)
    return out


def _two_opt(
    start: Point, segments: Sequence[tuple[Point, Point]], order: list[tuple[int, bool]]
) -> list[tuple[int, bool]]:
    """Reverse runs of the order (each segment in it flown backwards) while that shortens it;
    a run of one flips a single segment. Stops when a sweep finds nothing or the budget is
    spent."""
    entry = {(k, f): (b if f else a) for k, (a, b) in enumerate(segments) for f in (False, True)}
    leave = {(k, f): (a if f else b) for k, (a, b) in enumerate(segments) for f in (False, True)}
    dist = math.dist
    order = list(order)
    n = len(order)
    budget = TWO_OPT_BUDGET
    while budget > 0:
        improved = False
        for i in range(n):
            if budget <= 0:
                break
            budget -= n - i
            before = start if i == 0 else leave[order[i - 1]]
            for j in range(i, n):
                first_in, last_out = entry[order[i]], leave[order[j]]
                old = dist(before, first_in)
                new = dist(before, last_out)
                if j + 1 < n:
                    after = entry[order[j + 1]]
                    old += dist(last_out, after)
                    new += dist(first_in, after)
                if new < old - 1e-9:
                    order[i : j + 1] = [(k, not f) for k, f in reversed(order[i : j + 1])]
                    improved = True
        if not improved:
            break
    return order
