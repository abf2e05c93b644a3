"""controller_b1.sounding: which pings B1 uses, when the sounder is due, where an echo lies."""

from __future__ import annotations

import math

import pytest

from controller_b1.drivers import Ping
from controller_b1.sounding import PingSchedule, echo_point, valid_range, wire_range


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


def test_no_echo_travels_as_its_own_value_and_a_range_as_itself() -> None:
    assert wire_range(Ping(0.0, 10.0, None), 15.0) == 16.0
    assert wire_range(Ping(0.0, 10.0, 0.0), 15.0) == 0.0


def test_an_echo_lies_along_its_bearing_clockwise_from_north() -> None:
    assert echo_point(1.0, 2.0, Ping(0.0, 90.0, 3.0)) == pytest.approx((4.0, 2.0))
    assert echo_point(1.0, 2.0, Ping(0.0, 180.0, 3.0)) == pytest.approx((1.0, -1.0))
    assert echo_point(1.0, 2.0, Ping(0.0, 180.0, None)) is None


def test_the_sounder_pings_once_per_period_of_backend_time() -> None:
    """GIVEN a 0.1 s ping period WHEN asked every 0.05 s THEN every other request pings; a
    request a hair (float noise) before the due time still counts as due."""
    schedule = PingSchedule()
    taken = [schedule.take(k * 0.05, 0.1) for k in range(6)]
    assert taken == [True, False, True, False, True, False]
    assert schedule.take(0.3 - 1e-10, 0.1)
