"""The failsafe: B1 acts on a HEADING only if it answers the latest DECIDE and is fresh. Pure.

As ArduPilot's AP_OAPathPlanner does with its avoidance results, every decision request has one of
three outcomes at any moment: a fresh answer (use it), still waiting (hover), or expired (hold:
hover and ask again). Nothing here reads a clock: times are arguments.

Which clock the deadline runs on depends on what B2's slowness costs. In real time (``--realtime``
SIL, and hardware) the world moves on while B1 waits, so the deadline is wall-clock time from
``time.monotonic_ns()``: it is about B2's liveness. In lockstep SIL the simulation stands still
while B1 waits, so an answer is as fresh as the backend's clock says: the deadline runs on that
clock, and a live B2 that is slow (a loaded host) never makes B1 hold, so a mission's outcome
does not depend on the machine's load. A B2 that is dead, stopped or hung is still met there, by
a much longer wall-clock stall limit (``lockstep_stall_s``).
"""

from __future__ import annotations

from dataclasses import dataclass

from protocol import Heading
from protocol.tomlconf import field


@dataclass(frozen=True)
class FailsafeConfig:
    decide_deadline_s: float = field(0.5, min=0.01, max=60.0)
    """A HEADING older than this (from its DECIDE) is never used, and waiting longer holds the
    vehicle. 500 ms, as ArduPilot's and PX4's proximity timeouts. Wall-clock time in real time
    and on hardware; the backend's (simulated) time in lockstep SIL."""
    lockstep_stall_s: float = field(5.0, min=0.05, max=600.0)
    """Lockstep SIL only: wall seconds without an answer after which B2 counts as dead, stopped
    or hung and B1 holds (the simulation stands still meanwhile). Our choice: 5 s, ten times the
    real-time deadline and thousands of times a decision (about 0.3 to 1.5 ms), so that a B2
    kept waiting by a loaded host (several missions per core: scheduler delays of tens to
    hundreds of ms) never reaches it, while a fault test still meets it in seconds. A B2 that
    died or stopped is usually met sooner, when its connection drops (ZMTP heartbeats time out
    after 1.5 s)."""
    retry_period_s: float = field(0.5, min=0.01, max=60.0)
    """While holding, ask again this often (a new DECIDE, with a new seq)."""
    hello_period_s: float = field(1.0, min=0.05, max=60.0)
    """While B2 has not welcomed us, send HELLO this often."""


@dataclass(frozen=True)
class Pending:
    """The latest DECIDE in flight: its seq, when it was sent on the wall clock (monotonic ns)
    and on the backend's clock (seconds)."""

    seq: int
    sent_ns: int
    sent_t_s: float = 0.0


@dataclass(frozen=True)
class Deadline:
    """How long the DECIDE in flight may go unanswered: ``deadline_s`` on the wall clock when
    ``stall_s`` is None (real time, hardware); in lockstep ``deadline_s`` on the backend's clock
    and ``stall_s`` on the wall clock, whichever passes first."""

    deadline_s: float
    stall_s: float | None = None

    @property
    def lockstep(self) -> bool:
        return self.stall_s is not None

    @property
    def wall_limit_s(self) -> float:
        """The most wall time an answer may take."""
        return self.deadline_s if self.stall_s is None else self.stall_s

    def stalled(self, pending: Pending, now_ns: int) -> bool:
        """Past the wall-clock limit (the deadline in real time, the stall limit in lockstep)."""
        return now_ns - pending.sent_ns > int(self.wall_limit_s * 1e9)

    def too_old(self, pending: Pending, now_ns: int, now_t_s: float) -> bool:
        """Past the deadline on its clock, or (lockstep) past the stall limit."""
        if self.stalled(pending, now_ns):
            return True
        return self.lockstep and now_t_s - pending.sent_t_s > self.deadline_s


def accept(
    reply: Heading, pending: Pending | None, now_ns: int, now_t_s: float, deadline: Deadline
) -> bool:
    """True only for a HEADING that answers the latest DECIDE and arrives within the deadline."""
    if pending is None or reply.answers != pending.seq:
        return False
    return not deadline.too_old(pending, now_ns, now_t_s)


def expired(pending: Pending | None, now_ns: int, now_t_s: float, deadline: Deadline) -> bool:
    """True when the latest DECIDE has gone unanswered for longer than the deadline."""
    return pending is not None and deadline.too_old(pending, now_ns, now_t_s)
