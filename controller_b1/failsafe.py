"""The failsafe: B1 acts on a HEADING only if it answers the latest DECIDE and is fresh. Pure.

As ArduPilot's AP_OAPathPlanner does with its avoidance results, every decision request has one of
three outcomes at any moment: a fresh answer (use it), still waiting (hover), or expired (hold:
hover and ask again). Nothing here reads a clock: times are arguments (wall-clock nanoseconds
from ``time.monotonic_ns()``, since the deadline is about B2's liveness, not simulated time).
"""

from __future__ import annotations

from dataclasses import dataclass

from protocol import Heading
from protocol.tomlconf import field


@dataclass(frozen=True)
class FailsafeConfig:
    decide_deadline_s: float = field(0.5, min=0.01, max=60.0)
    """A HEADING older than this (from its DECIDE) is never used, and waiting longer holds the
    vehicle. 500 ms, as ArduPilot's and PX4's proximity timeouts."""
    retry_period_s: float = field(0.5, min=0.01, max=60.0)
    """While holding, ask again this often (a new DECIDE, with a new seq)."""
    hello_period_s: float = field(1.0, min=0.05, max=60.0)
    """While B2 has not welcomed us, send HELLO this often."""


@dataclass(frozen=True)
class Pending:
    """The latest DECIDE in flight: its seq and when it was sent (monotonic ns)."""

    seq: int
    sent_ns: int


def accept(reply: Heading, pending: Pending | None, now_ns: int, deadline_s: float) -> bool:
    """True only for a HEADING that answers the latest DECIDE and arrives within the deadline."""
    if pending is None or reply.answers != pending.seq:
        return False
    return now_ns - pending.sent_ns <= int(deadline_s * 1e9)


def expired(pending: Pending | None, now_ns: int, deadline_s: float) -> bool:
    """True when the latest DECIDE has gone unanswered for longer than the deadline."""
    return pending is not None and now_ns - pending.sent_ns > int(deadline_s * 1e9)
