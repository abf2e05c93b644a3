"""B1's side of a session with B2, as pure rules over wall-clock nanoseconds (B2's liveness is
about real time, not the backend's): when to say HELLO and HEARTBEAT, and what a WELCOME or an
ERROR from B2 means for the pilot and the latest DECIDE."""

from __future__ import annotations

from controller_b1.failsafe import Pending
from controller_b1.pilot import Mode
from protocol import Error

NO_SESSION = "no_session"
"""B2's ERROR code for a peer it holds no session for (it restarted): B1 handshakes again."""

HEARTBEAT_PERIOD_NS = 1_000_000_000
"""While welcomed, B1 sends a HEARTBEAT this often, so that B2 sees it alive between missions'
decisions."""

RESWEEP_MODES = (Mode.HOLD, Mode.SWEEP, Mode.BLOCKED, Mode.AVOID)
"""Pilot modes that need B2's grid: a WELCOME for a new session (an empty grid) in one of them
makes the pilot gather fresh ranges before the next decision."""


def resweep_on_welcome(started: bool, mode: Mode) -> bool:
    """Whether a WELCOME sends the pilot sweeping afresh: it is the welcome of a new session
    (not the first one, which only starts the pilot) and the pilot relies on B2's grid."""
    return started and mode in RESWEEP_MODES


def refuses(error: Error, pending: Pending | None) -> bool:
    """An ERROR that answers the latest DECIDE: refused outright, so no HEADING will come."""
    return pending is not None and error.answers == pending.seq


class SessionSchedule:
    """When to say HELLO (every ``hello_period_ns`` while not welcomed), to log that B1 waits
    for B2 (every ten HELLO periods), and to send a HEARTBEAT (every second while welcomed)."""

    def __init__(self, hello_period_ns: int) -> None:
        self.hello_period_ns = hello_period_ns
        self.last_hello_ns = 0
        self._last_heartbeat_ns = 0
        self._waiting_logged_ns = 0

    def hello_due(self, now_ns: int) -> bool:
        """Whether a HELLO is due (B1 is not welcomed); if so, it counts as sent at ``now_ns``."""
        if now_ns - self.last_hello_ns < self.hello_period_ns:
            return False
        self.last_hello_ns = now_ns
        return True

    def waiting_log_due(self, now_ns: int) -> bool:
        if self._waiting_logged_ns and now_ns - self._waiting_logged_ns < 10 * self.hello_period_ns:
            return False
        self._waiting_logged_ns = now_ns
        return True

    def heartbeat_due(self, now_ns: int) -> bool:
        """Whether a HEARTBEAT is due (B1 is welcomed); if so, it counts as sent at ``now_ns``."""
        if now_ns - self._last_heartbeat_ns < HEARTBEAT_PERIOD_NS:
            return False
        self._last_heartbeat_ns = now_ns
        return True
