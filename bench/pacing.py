"""Open-loop and closed-loop drivers of a request/reply cycle, with the clock as an argument.

Open loop sends at a fixed rate and takes every latency from the cycle's *intended* send time,
t0 + i / rate. A reply that stalls past the next slot therefore delays the next cycle's start, and
that delay is counted in the next latency instead of disappearing (no coordinated omission).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

Cycle = Callable[[], bool]
"""One request/reply cycle: True when the reply came, False when it timed out."""
Clock = Callable[[], int]
"""A monotonic clock in nanoseconds."""


@dataclass(frozen=True)
class OpenLoopResult:
    """``latencies_ns[i]``: reply time minus intended send time of each answered cycle.
    ``cycles`` = answered + ``timeouts``; ``late_starts``: cycles that began after their slot
    because an earlier one ran long."""

    latencies_ns: list[int]
    cycles: int
    timeouts: int
    late_starts: int


@dataclass(frozen=True)
class ClosedLoopResult:
    """Back-to-back cycles over a window: ``cycles`` run (``timeouts`` of them unanswered) in
    ``elapsed_ns``."""

    cycles: int
    timeouts: int
    elapsed_ns: int

    @property
    def cycles_per_s(self) -> float:
        """Answered cycles per second of wall time."""
        answered = self.cycles - self.timeouts
        return answered * 1e9 / self.elapsed_ns if self.elapsed_ns > 0 else 0.0


def open_loop(
    cycle: Cycle,
    *,
    rate_hz: float,
    count: int,
    clock_ns: Clock,
    wait_until_ns: Callable[[int], None],
) -> OpenLoopResult:
    """Run ``count`` cycles at ``rate_hz``; ``wait_until_ns(t)`` returns once ``clock_ns() >= t``
    (it may return at once when t is past)."""
    if rate_hz <= 0.0:
        raise ValueError(f"rate_hz must be > 0, got {rate_hz}")
    period_ns = round(1e9 / rate_hz)
    latencies: list[int] = []
    timeouts = late = 0
    start_ns = clock_ns()
    for index in range(count):
        intended_ns = start_ns + index * period_ns
        if clock_ns() > intended_ns:
            late += 1
        else:
            wait_until_ns(intended_ns)
        if cycle():
            latencies.append(clock_ns() - intended_ns)
        else:
            timeouts += 1
    return OpenLoopResult(latencies, count, timeouts, late)


def closed_loop(cycle: Cycle, *, window_ns: int, clock_ns: Clock) -> ClosedLoopResult:
    """Run cycles back to back until ``window_ns`` has passed (at least one cycle)."""
    cycles = timeouts = 0
    start_ns = clock_ns()
    while True:
        cycles += 1
        if not cycle():
            timeouts += 1
        now_ns = clock_ns()
        if now_ns - start_ns >= window_ns:
            return ClosedLoopResult(cycles, timeouts, now_ns - start_ns)
