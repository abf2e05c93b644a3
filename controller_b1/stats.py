"""Nearest-rank percentiles: the one copy that B1's mission summary, the SIL report and the
benchmarks share (stdlib only, so B1 can import it).

The q-quantile of n sorted samples is the sample at rank ceil(q * n) (1-based), so every figure
reported is a value that was actually measured, and ``p50 <= p99 <= max`` always holds.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence


def nearest_rank(ordered: Sequence[float], quantile: float) -> float:
    """The ``quantile`` (in (0, 1]) of ascending ``ordered`` by nearest rank. Needs n >= 1."""
    if not ordered:
        raise ValueError("nearest_rank: no samples")
    if not 0.0 < quantile <= 1.0:
        raise ValueError(f"nearest_rank: quantile must be in (0, 1], got {quantile}")
    rank = max(1, math.ceil(quantile * len(ordered)))
    return float(ordered[rank - 1])


def summary(values: Iterable[float]) -> dict[str, float | None]:
    """``{"p50", "p99", "max"}`` of ``values`` by nearest rank; all None when there are none."""
    ordered = sorted(values)
    if not ordered:
        return {"p50": None, "p99": None, "max": None}
    return {
        "p50": nearest_rank(ordered, 0.50),
        "p99": nearest_rank(ordered, 0.99),
        "max": float(ordered[-1]),
    }
