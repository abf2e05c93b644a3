"""controller_b1.loop: the pure helpers of the control loop's shell."""

from __future__ import annotations

import math

import pytest

from controller_b1.drivers import Ping
from controller_b1.sounding import valid_range
from controller_b1.stats import summary as percentiles


@pytest.mark.parametrize(
    ("range_m", "ok"),
    [
        (None, True),
        (0.0, True),
        (15.0, True),
        (7, True),
        (15.01, False),
        (-0.01, False),
        (math.nan, False),
        (math.inf, False),
        (True, False),
        ("5", False),
    ],
)
def test_only_no_echo_or_a_finite_range_within_the_maximum_is_forwarded(
    range_m: object, ok: bool
) -> None:
    assert valid_range(Ping(0.0, 0.0, range_m), 15.0) is ok  # type: ignore[arg-type]


def test_percentiles_are_nearest_rank() -> None:
    values = [float(v) for v in range(1, 101)]
    assert percentiles(values) == {"p50": 50.0, "p99": 99.0, "max": 100.0}
    assert percentiles([]) == {"p50": None, "p99": None, "max": None}
