"""Latency statistics from an exact sort, and the floor ratios.

Percentiles use the nearest-rank definition: the q-quantile of n sorted samples is the sample at
rank ceil(q * n) (1-based), so every reported figure is a latency that was actually measured and
``p50 <= p90 <= p99 <= p999 <= max`` always holds.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from controller_b1.stats import nearest_rank

PERCENTILES: tuple[tuple[str, float], ...] = (
    ("p50_us", 0.50),
    ("p90_us", 0.90),
    ("p99_us", 0.99),
    ("p999_us", 0.999),
)
STAT_KEYS: tuple[str, ...] = ("n", *(key for key, _ in PERCENTILES), "max_us")


def latency_stats(latencies_ns: Sequence[int]) -> dict[str, float | int]:
    """``n`` and the p50/p90/p99/p99.9/max latencies in microseconds of ``latencies_ns``.

    With no samples every figure is NaN and ``n`` is 0, so a run that lost every reply still
    reports (and says so) instead of failing.
    """
    ordered = sorted(latencies_ns)
    out: dict[str, float | int] = {"n": len(ordered)}
    for key, quantile in PERCENTILES:
        out[key] = nearest_rank(ordered, quantile) / 1000.0 if ordered else math.nan
    out["max_us"] = ordered[-1] / 1000.0 if ordered else math.nan
    return out


def median(values: Sequence[float]) -> float:
    """The nearest-rank median of ``values`` (a measured value, never an interpolation)."""
    return nearest_rank(sorted(values), 0.5)


def ratio(numerator: float, denominator: float) -> float:
    """``numerator / denominator``, NaN when the denominator is not a positive number."""
    if not denominator > 0.0 or math.isnan(numerator):
        return math.nan
    return numerator / denominator


def floor_ratios(
    decision: dict[str, float | int],
    raw_tcp: dict[str, float | int],
    zmq_echo: dict[str, float | int],
) -> dict[str, float]:
    """How many times the floor the decision costs, at p50 and p99, against each floor."""
    out: dict[str, float] = {}
    for floor_name, floor in (("raw_tcp", raw_tcp), ("zmq_echo", zmq_echo)):
        for key in ("p50_us", "p99_us"):
            name = f"decision/{floor_name}_{key.removesuffix('_us')}"
            out[name] = ratio(float(decision[key]), float(floor[key]))
    return out
