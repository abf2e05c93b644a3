"""The order of revisits: which segment (a region's chain of passes, entry to exit) to fly next
and which way round, so that the transit between them stays short (issue 13 item 5).

Pure and standard library only (it runs on B1). Straight-line distances, world metres: the
transits are routed afterwards, and these orderings are cheap enough to run on every plan.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from controller_b1.planar import Point


def order_segments(start: Point, segments: Sequence[tuple[Point, Point]]) -> list[tuple[int, bool]]:
    """Stage 4: the order (index, flown backwards) that keeps the straight-line transit from
    ``start`` through the segments (entry, exit) short: nearest-next then 2-opt, and 2-opt from
    the index order; the shorter of the two."""
    if not segments:
        return []
    greedy = _nearest_next(start, segments)
    plain = [(k, False) for k in range(len(segments))]
    best = min(
        (_two_opt(start, segments, greedy), _two_opt(start, segments, plain)),
        key=lambda order: transit_length(start, segments, order),
    )
    return best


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
    a run of one flips a single segment. At most 50 sweeps."""
    entry = {(k, f): (b if f else a) for k, (a, b) in enumerate(segments) for f in (False, True)}
    leave = {(k, f): (a if f else b) for k, (a, b) in enumerate(segments) for f in (False, True)}
    dist = math.dist
    order = list(order)
    n = len(order)
    for _ in range(50):
        improved = False
        for i in range(n):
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
