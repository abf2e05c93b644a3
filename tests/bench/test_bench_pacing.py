"""bench.pacing: open loop from the intended send time, closed loop counts."""

from __future__ import annotations

import pytest

from bench import pacing

MS = 1_000_000


class FakeTime:
    """A clock that only moves when a cycle runs (service_ns[i] for cycle i) or a wait asks."""

    def __init__(self, service_ns: list[int]) -> None:
        self.now_ns = 0
        self.service_ns = service_ns
        self.calls = 0

    def clock(self) -> int:
        return self.now_ns

    def wait_until(self, target_ns: int) -> None:
        self.now_ns = max(self.now_ns, target_ns)

    def cycle(self) -> bool:
        self.now_ns += self.service_ns[self.calls]
        self.calls += 1
        return True


def test_a_stall_is_charged_to_the_cycles_it_delays() -> None:
    """GIVEN 100 Hz (10 ms slots), cycles of 1 ms except cycle 3 which takes 35 ms
    WHEN run open loop
    THEN cycle 3 reads 35 ms and cycles 4, 5, 6, which should have started at 40, 50, 60 ms but
    started at 65, 66, 67 ms, read 26, 17 and 8 ms; cycle 7 is back on time at 1 ms."""
    fake = FakeTime([MS, MS, MS, 35 * MS, MS, MS, MS, MS])
    result = pacing.open_loop(
        fake.cycle, rate_hz=100.0, count=8, clock_ns=fake.clock, wait_until_ns=fake.wait_until
    )
    assert [lat // MS for lat in result.latencies_ns] == [1, 1, 1, 35, 26, 17, 8, 1]
    assert result.late_starts == 3
    assert result.cycles == 8 and result.timeouts == 0


def test_timed_out_cycles_are_counted_not_sampled() -> None:
    """GIVEN a cycle that fails every third call
    WHEN 9 cycles run open loop
    THEN 6 latencies and 3 timeouts, adding up to the 9 cycles."""
    fake = FakeTime([MS] * 9)

    def flaky() -> bool:
        fake.cycle()
        return fake.calls % 3 != 0

    result = pacing.open_loop(
        flaky, rate_hz=50.0, count=9, clock_ns=fake.clock, wait_until_ns=fake.wait_until
    )
    assert len(result.latencies_ns) == 6
    assert result.timeouts == 3
    assert len(result.latencies_ns) + result.timeouts == result.cycles == 9


def test_open_loop_refuses_a_rate_that_is_not_positive() -> None:
    """GIVEN a zero rate WHEN run THEN a ValueError names it."""
    fake = FakeTime([])
    with pytest.raises(ValueError, match=r"rate_hz must be > 0, got 0\.0"):
        pacing.open_loop(
            fake.cycle, rate_hz=0.0, count=1, clock_ns=fake.clock, wait_until_ns=fake.wait_until
        )


def test_closed_loop_runs_back_to_back_until_the_window_is_full() -> None:
    """GIVEN 2 ms cycles and a 10 ms window
    WHEN run closed loop
    THEN 5 cycles in 10 ms: 500 cycles per second."""
    fake = FakeTime([2 * MS] * 10)
    result = pacing.closed_loop(fake.cycle, window_ns=10 * MS, clock_ns=fake.clock)
    assert (result.cycles, result.timeouts, result.elapsed_ns) == (5, 0, 10 * MS)
    assert result.cycles_per_s == 500.0
