"""One load client, the body of ``python -m bench.load client``: B1's real link
(:class:`controller_b1.link.B2Link`), HELLO, then RANGES + DECIDE cycles from a common start
time, paced from each cycle's intended send time."""

from __future__ import annotations

import math
import time

from bench.client import wait_until_ns
from bench.load.world import world
from bench.pacing import open_loop
from bench.payload import (
    MAX_RANGE_M,
    SPEED_MPS,
    TARGET_AHEAD_M,
    hello_params,
)
from controller_b1.link import B2Link
from protocol import Heading

REPLY_TIMEOUT_S = 1.0
"""How long a cycle waits for its HEADING before the next one starts (a late one still counts)."""


def client(endpoint: str, index: int, rate_hz: float, seconds: float, start_at_s: float) -> dict:
    """One load client: HELLO until WELCOME, wait for ``start_at_s`` (``time.monotonic``, the
    same clock in every process), then RANGES + DECIDE at ``rate_hz`` for ``seconds``. Returns
    the counts, the latencies and the heading of every cycle in order."""
    w = world(index)
    link = B2Link(
        endpoint,
        hello_params(f"load-{index}"),
    )
    answers: dict[int, float | None] = {}
    order: list[int] = []

    def take(timeout_s: float, want: int | None) -> bool:
        for message in link.receive(timeout_s):
            if isinstance(message, Heading) and message.answers in answers:
                answers[message.answers] = message.heading_deg
            if isinstance(message, Heading) and message.answers == want:
                return True
        return False

    def cycle() -> bool:
        link.ranges(0.0, 0.0, 0.0, MAX_RANGE_M, w.bearings_deg, w.ranges_m)
        seq, _ = link.decide(0.0, 0.0, 0.0, (0.0, TARGET_AHEAD_M), SPEED_MPS)
        order.append(seq)
        answers[seq] = math.nan
        deadline = time.perf_counter() + REPLY_TIMEOUT_S
        while time.perf_counter() < deadline:
            if take(deadline - time.perf_counter(), seq):
                return True
        return False

    try:
        link.hello()
        deadline = time.monotonic() + 30.0
        while not link.welcomed:
            if time.monotonic() > deadline:
                raise ConnectionError(f"no WELCOME from {endpoint}")
            link.receive(0.5)
        time.sleep(max(0.0, start_at_s - time.monotonic()))
        result = open_loop(
            cycle,
            rate_hz=rate_hz,
            count=max(1, round(rate_hz * seconds)),
            clock_ns=time.perf_counter_ns,
            wait_until_ns=wait_until_ns,
        )
        # Late answers to timed-out cycles still count as received (not lost).
        end = time.perf_counter() + 2.0
        while time.perf_counter() < end and any(math.isnan(answers[s] or 0.0) for s in order):
            take(0.1, None)
    finally:
        link.close()
    headings = [answers[s] for s in order]
    lost = [i for i, h in enumerate(headings) if h is not None and math.isnan(h)]
    return {
        "index": index,
        "decides_sent": len(order),
        "headings_received": len(order) - len(lost),
        "lost_cycles": lost[:20],
        "timeouts": result.timeouts,
        "late_starts": result.late_starts,
        "unsent": link.counters.unsent,
        "errors": link.counters.errors,
        "latencies_ns": result.latencies_ns,
        "headings": [None if h is None or math.isnan(h) else h for h in headings],
    }
