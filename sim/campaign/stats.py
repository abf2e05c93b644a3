"""The campaign's statistics, pure: the collision rate with its Wilson interval, the coverage
percentiles by nearest rank (:func:`controller_b1.stats.nearest_rank`, the one copy), and the
whole ``summary.json`` from the rows of ``campaign.csv``."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from controller_b1.mission import MissionConfig
from controller_b1.stats import nearest_rank

Z_95 = 1.959963984540054
"""The standard normal's 97.5 % quantile: a two-sided 95 % interval."""

OK = "ok"
"""The ``exit_status`` of a mission that flew to its end and was scored."""

BLOCKED_LONG_S = MissionConfig().blocked_attempt_s
"""A blocked hover this long is a long one (the summary counts them): B1's default wait before it
gives up a waypoint towards which B2 answers blocked (``mission.blocked_attempt_s``)."""


def wilson_interval(successes: int, trials: int, z: float = Z_95) -> tuple[float, float]:
    """Wilson's score interval for a binomial proportion (Wilson 1927; Brown, Cai and DasGupta
    2001 recommend it over the normal interval for small n and rates near 0). No trials: the
    whole of [0, 1]."""
    if not 0 <= successes <= trials:
        raise ValueError(f"wilson_interval: need 0 <= successes <= trials: {successes}/{trials}")
    if trials == 0:
        return 0.0, 1.0
    p = successes / trials
    z2 = z * z
    denominator = 1.0 + z2 / trials
    centre = (p + z2 / (2.0 * trials)) / denominator
    half = z * math.sqrt(p * (1.0 - p) / trials + z2 / (4.0 * trials * trials)) / denominator
    # At k = 0 and k = n the bounds are exactly 0 and 1; rounding must not move them.
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == trials else min(1.0, centre + half)
    return low, high


def coverage_percentiles(values: Sequence[float]) -> dict[str, float | None]:
    """``{"min", "p5", "p50"}`` of the coverage fractions by nearest rank; None when empty."""
    ordered = sorted(values)
    if not ordered:
        return {"min": None, "p5": None, "p50": None}
    return {
        "min": ordered[0],
        "p5": nearest_rank(ordered, 0.05),
        "p50": nearest_rank(ordered, 0.50),
    }


def worst_order(rows: Sequence[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    """The flown missions worst first: most collisions, then least coverage, then by id (so the
    order is total and the same on every run)."""
    flown = [r for r in rows if r["exit_status"] == OK]
    return sorted(flown, key=lambda r: (-int(r["collisions"]), float(r["coverage"]), r["mission"]))


def summarize(
    rows: Sequence[Mapping[str, Any]], throughput: Mapping[str, Any] | None = None
) -> dict[str, Any]:
    """``summary.json``: the counts, the rate of missions with at least one collision among the
    flown ones with its 95 % Wilson interval, the coverage percentiles of the flown ones (of F,
    and of the area reachable with the safety margin), what the margin made unreachable, and
    the throughput of this invocation (``missions_per_core_hour``) as measured by the caller."""
    flown = [r for r in rows if r["exit_status"] == OK]
    failed = [r for r in rows if r["exit_status"] != OK]
    collided = sum(1 for r in flown if int(r["collisions"]) > 0)
    low, high = wilson_interval(collided, len(flown))
    statuses: dict[str, int] = {}
    for r in failed:
        statuses[r["exit_status"]] = statuses.get(r["exit_status"], 0) + 1
    return {
        "missions": len(rows),
        "flown": len(flown),
        "failed": len(failed),
        "failed_by_status": dict(sorted(statuses.items())),
        "completed": sum(1 for r in flown if r["completed"]),
        "with_collisions": collided,
        "collisions_total": sum(int(r["collisions"]) for r in flown),
        "collision_rate": collided / len(flown) if flown else None,
        "collision_rate_95": [low, high],
        "coverage": coverage_percentiles([float(r["coverage"]) for r in flown]),
        "coverage_reachable": coverage_percentiles(_present(flown, "coverage_reachable")),
        "margin_unreachable_m2": margin_cost(_present(flown, "margin_unreachable_m2")),
        "blocked": blocked_hovers(_present(flown, "longest_blocked_s")),
        "path_over_ideal": path_shares(flown),
        "throughput": dict(throughput) if throughput is not None else None,
    }


def _present(rows: Sequence[Mapping[str, Any]], key: str) -> list[float]:
    """The rows' values of ``key`` where they have one (older rows may not)."""
    return [float(r[key]) for r in rows if _has(r, key)]


def _has(row: Mapping[str, Any], key: str) -> bool:
    return row.get(key) not in (None, "")


def margin_cost(values: Sequence[float]) -> dict[str, float | int | None]:
    """What the safety margin made unreachable, over the flown missions: how many lost any
    area to it, the largest loss and the median (nearest rank), square metres."""
    ordered = sorted(values)
    return {
        "missions_with_cost": sum(1 for v in ordered if v > 0.0),
        "max": ordered[-1] if ordered else None,
        "p50": nearest_rank(ordered, 0.50) if ordered else None,
    }


def path_shares(rows: Sequence[Mapping[str, Any]]) -> dict[str, float | None]:
    """The medians (nearest rank) over the flown missions of the path, the plan, the path flown
    before the first revisit round (the lanes with their detours and escapes) and the path
    from it on, each over the mission's ideal length (free area / w_t): where the path the goal
    counts goes. Rows without the split (older campaigns) count only in ``path``."""
    ideal = [
        (r, float(r["ideal_length_m"]))
        for r in rows
        if _has(r, "ideal_length_m") and _has(r, "path_length_m") and float(r["ideal_length_m"]) > 0
    ]
    split = [(r, i) for r, i in ideal if _has(r, "revisit_path_m") and _has(r, "planned_length_m")]

    def p50(values: list[float]) -> float | None:
        return nearest_rank(sorted(values), 0.50) if values else None

    return {
        "path": p50([float(r["path_length_m"]) / i for r, i in ideal]),
        "planned": p50([float(r["planned_length_m"]) / i for r, i in split]),
        "lanes": p50(
            [(float(r["path_length_m"]) - float(r["revisit_path_m"])) / i for r, i in split]
        ),
        "revisits": p50([float(r["revisit_path_m"]) / i for r, i in split]),
    }


def blocked_hovers(longest_s: Sequence[float]) -> dict[str, float | int | None]:
    """The longest blocked hover of each flown mission (B2 found no free sector): the longest
    of all, and how many missions had one of ``BLOCKED_LONG_S`` or more, a vehicle held where
    VFH+ saw no way out for as long as B1 waits before it gives a waypoint up."""
    return {
        "longest_s": max(longest_s, default=None),
        "missions_over_long_s": sum(1 for v in longest_s if v >= BLOCKED_LONG_S),
        "long_s": BLOCKED_LONG_S,
    }


def median(values: Sequence[float]) -> float | None:
    """The nearest-rank median (the progress line's running coverage); None when empty."""
    ordered = sorted(values)
    return nearest_rank(ordered, 0.5) if ordered else None
