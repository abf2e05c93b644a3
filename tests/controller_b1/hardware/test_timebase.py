"""B1's clock on the hardware backend follows the autopilot's boot clock, runs on by the wall
clock between its messages, and never goes back."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from controller_b1.hardware.timebase import Timebase


def test_a_four_times_faster_autopilot_makes_the_clock_four_times_faster() -> None:
    """GIVEN messages stamped 0.1 s apart on the autopilot's clock arriving 0.025 s apart
    THEN B1's clock advances 0.1 s per message."""
    clock = Timebase(wall_s=100.0)
    for i in range(11):
        clock.observe(50.0 + 0.1 * i, 100.0 + 0.025 * i)
    assert abs(clock.now(100.25) - 1.0) < 1e-9


def test_a_silent_autopilot_does_not_stop_the_clock() -> None:
    clock = Timebase(wall_s=0.0)
    clock.observe(10.0, 1.0)
    assert abs(clock.now(4.5) - 4.5) < 1e-9


def test_a_rebooted_autopilot_is_taken_up_where_the_clock_stands() -> None:
    clock = Timebase(wall_s=0.0)
    clock.observe(500.0, 1.0)
    clock.observe(501.0, 2.0)
    before = clock.now(2.0)
    clock.observe(0.2, 2.1)  # booted again
    clock.observe(0.3, 2.2)
    assert abs(clock.now(2.2) - (before + 0.2)) < 1e-9


@given(st.lists(st.tuples(st.floats(0, 1e4), st.floats(0, 10)), max_size=40))
def test_the_clock_never_goes_back(messages: list[tuple[float, float]]) -> None:
    clock = Timebase(wall_s=0.0)
    wall, last = 0.0, 0.0
    for boot_s, gap_s in messages:
        wall += gap_s
        clock.observe(boot_s, wall)
        now = clock.now(wall)
        assert now >= last
        last = now
