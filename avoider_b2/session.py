"""B2's per-client bookkeeping, without sockets or clocks: who has a session, and how refusals
are logged.

:class:`SessionTable` keeps one :class:`Session` (an :class:`~avoider_b2.avoider.Avoider` and when
its client was last heard from) per ZeroMQ routing id, bounded in count and idle time, so memory
stays flat whatever the clients do. :class:`RefusalLog` keeps a flood of bad frames from flooding
the journal. Time comes in as an argument (monotonic seconds).
"""

from __future__ import annotations

import logging
from collections import OrderedDict
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from avoider_b2.avoider import Avoider

LOG = logging.getLogger("auh-b2")


@dataclass
class Session:
    """One client's state: its avoider and when it was last heard from (monotonic seconds)."""

    avoider: Avoider
    client: str
    last_seen_s: float


class SessionTable:
    """Sessions by routing id, least recently heard first; bounded in count and idle time."""

    def __init__(self, max_sessions: int, idle_s: float) -> None:
        self.max_sessions = max_sessions
        self.idle_s = idle_s
        self._sessions: OrderedDict[bytes, Session] = OrderedDict()

    def __len__(self) -> int:
        return len(self._sessions)

    def get(self, routing_id: bytes, now_s: float) -> Session | None:
        """The session of ``routing_id`` (marked as just heard from), or None."""
        session = self._sessions.get(routing_id)
        if session is not None:
            session.last_seen_s = now_s
            self._sessions.move_to_end(routing_id)
        return session

    def put(self, routing_id: bytes, session: Session) -> list[bytes]:
        """Store ``session``; returns the ids evicted to stay within ``max_sessions``."""
        self._sessions.pop(routing_id, None)
        evicted = []
        while len(self._sessions) >= self.max_sessions:
            old, _ = self._sessions.popitem(last=False)
            evicted.append(old)
        self._sessions[routing_id] = session
        return evicted

    def expire(self, now_s: float) -> list[bytes]:
        """Drop the sessions idle for longer than ``idle_s``; returns their ids."""
        gone = []
        while self._sessions:
            routing_id, session = next(iter(self._sessions.items()))
            if now_s - session.last_seen_s <= self.idle_s:
                break
            del self._sessions[routing_id]
            gone.append(routing_id)
        return gone


class RefusalLog:
    """Logs refused frames without letting a flood of them flood the journal: at most
    ``per_window`` lines per window of ``window_s`` (all clients together), then one line saying
    how many were left out. Every refused frame is still answered with an ERROR."""

    def __init__(self, per_window: int = 20, window_s: float = 1.0) -> None:
        self.per_window = per_window
        self.window_s = window_s
        self._window_start_s = -float("inf")
        self._logged = 0
        self.suppressed = 0

    def warning(self, now_s: float, text: str, *args: object) -> None:
        if now_s - self._window_start_s >= self.window_s:
            if self.suppressed:
                LOG.warning(
                    "%d more refused frames not logged in the last %.0f s",
                    self.suppressed,
                    self.window_s,
                )
            self._window_start_s, self._logged, self.suppressed = now_s, 0, 0
        if self._logged < self.per_window:
            self._logged += 1
            LOG.warning(text, *args)
        else:
            self.suppressed += 1
