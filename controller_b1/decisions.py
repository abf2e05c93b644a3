"""B1's side of the DECIDE exchange: ask B2 for a heading, and record how each request ended
(answered, timed out, refused), as ArduPilot's AP_OAPathPlanner posts a request and takes a
result only if it answers that request and is fresh (the rule is :mod:`controller_b1.failsafe`'s).

The shell piece between the loop and the link: it sends DECIDE, keeps the request in flight and
what it asked, tells the pilot the outcome and writes ``decisions.csv`` and ``histograms.jsonl``.
Waiting for the answer stays with the loop, which handles every message B2 sends meanwhile.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from controller_b1.config import B1Config
from controller_b1.drivers import VehicleState
from controller_b1.failsafe import Deadline, Pending, accept, expired
from controller_b1.geo import bearing_deg
from controller_b1.link import Link
from controller_b1.pilot import Mode, Pilot
from controller_b1.summary import LoopStats
from controller_b1.telemetry import Telemetry
from protocol import Heading

log = logging.getLogger("auh-b1")

TIMEOUT = "timeout"
"""``decisions.csv`` mode of a DECIDE that went unanswered past the deadline."""
REFUSED = "refused"
"""``decisions.csv`` mode of a DECIDE that B2 answered with ERROR."""


@dataclass(frozen=True)
class Asked:
    """What the latest DECIDE asked (for its ``decisions.csv`` row): the backend time, the pose
    told to B2 (x, y and the travel heading) and the guidance target."""

    t_s: float
    pose: tuple[float, float, float]
    target: tuple[float, float]


def histogram_record(
    decision: int,
    episode: int,
    asked: Asked,
    reply: Heading,
    params: dict[str, Any],
) -> dict[str, Any]:
    """One ``histograms.jsonl`` record: B2's VFH+ stage outputs in ``reply`` to the DECIDE that
    ``asked``, with the session's ``params``. ``decision`` counts the mission's answered
    decisions, ``episode`` its avoidances."""
    x_m, y_m, heading_deg = asked.pose
    return {
        "decision": decision,
        "episode": episode,
        "t_s": asked.t_s,
        "seq": reply.answers,
        "x_m": x_m,
        "y_m": y_m,
        "heading_deg": heading_deg,
        "target_deg": bearing_deg(x_m, y_m, *asked.target),
        "answer_heading_deg": reply.heading_deg,
        "mode": reply.mode,
        "primary": [round(v, 4) for v in reply.primary or ()],
        "binary": list(reply.binary or b""),
        "masked": list(reply.masked or b""),
        "params": params,
    }


class Decisions:
    """The latest DECIDE in flight (``pending``) and what becomes of it. ``wall_ns``: the wall
    clock (monotonic nanoseconds); ``backend_s``: the backend's clock (seconds), which the
    deadline runs on in lockstep (``config.lockstep``; :class:`controller_b1.failsafe.Deadline`)."""

    def __init__(
        self,
        config: B1Config,
        link: Link,
        pilot: Pilot,
        stats: LoopStats,
        telemetry: Telemetry,
        wall_ns: Callable[[], int],
        backend_s: Callable[[], float],
    ) -> None:
        self.config = config
        self.link = link
        self.pilot = pilot
        self.stats = stats
        self.telemetry = telemetry
        self.wall_ns = wall_ns
        self.backend_s = backend_s
        failsafe = config.failsafe
        stall_s = failsafe.lockstep_stall_s if config.lockstep else None
        self.deadline = Deadline(failsafe.decide_deadline_s, stall_s)
        self.pending: Pending | None = None
        self._asked: Asked | None = None
        self._last_decide_ns = 0

    def ask(
        self,
        state: VehicleState,
        target: tuple[float, float],
        safety_distance_m: Callable[[], float | None] = lambda: None,
    ) -> bool:
        """Send a DECIDE unless one is in flight (while holding, no more often than the retry
        period); without a session, hold instead. ``safety_distance_m``: d_s for this decision
        (a leg that threads a passage), None for the session's; asked only for a DECIDE that
        goes out, since it looks along the whole leg. Returns whether a DECIDE is in flight."""
        now = self.wall_ns()
        retry_ns = int(self.config.failsafe.retry_period_s * 1e9)
        if self.pending is None and (
            self.pilot.mode != Mode.HOLD or now - self._last_decide_ns >= retry_ns
        ):
            if not self.link.welcomed:
                if self.pilot.mode != Mode.HOLD:
                    self.stats.holds += 1
                    log.warning("no session with B2 for a decision: holding")
                    self.pilot.on_hold("no session with B2")
                return False
            histograms = self.pilot.episode_decisions < self.config.histogram_decisions
            safety = safety_distance_m()
            seq, sent_ns = self.link.decide(
                state.x_m,
                state.y_m,
                self.pilot.travel_deg,
                target,
                state.speed_mps,
                histograms,
                safety,
            )
            if safety is not None:
                log.debug("decision seq=%d asked at d_s=%.2f m (a passage)", seq, safety)
            self.pending = Pending(seq, sent_ns, self.backend_s())
            self._asked = Asked(state.t_s, (state.x_m, state.y_m, self.pilot.travel_deg), target)
            self._last_decide_ns = now
        return self.pending is not None

    def accept(self, reply: Heading, now_ns: int) -> bool:
        """The failsafe's rule: a HEADING that answers the DECIDE in flight, within the deadline."""
        return accept(reply, self.pending, now_ns, self.backend_s(), self.deadline)

    def expired(self, now_ns: int) -> bool:
        return expired(self.pending, now_ns, self.backend_s(), self.deadline)

    def remaining_s(self, now_ns: int) -> float:
        """How much wall time the DECIDE in flight may still be answered in (never negative)."""
        assert self.pending is not None
        remaining_s = self.deadline.wall_limit_s - (now_ns - self.pending.sent_ns) / 1e9
        return max(0.0, remaining_s)

    def forget(self) -> None:
        """Drop the DECIDE in flight without an outcome (a new session: B2 forgot it)."""
        self.pending = None

    def answered(self, reply: Heading, state: VehicleState) -> None:
        """A fresh answer: record it and hand it to the pilot."""
        assert self.pending is not None and self._asked is not None
        rtt_us = (self.wall_ns() - self.pending.sent_ns) / 1e3
        self.stats.rtts_us.append(rtt_us)
        self.stats.decisions += 1
        asked = self._asked
        self.telemetry.decision(
            reply.answers,
            asked.t_s,
            asked.pose,
            asked.target,
            reply.heading_deg,
            reply.mode,
            rtt_us,
        )
        if reply.primary is not None:
            params = dict(self.link.welcome.params) if self.link.welcome else {}
            self.telemetry.histograms(
                histogram_record(self.stats.decisions, self.pilot.episode, asked, reply, params)
            )
        log.debug(
            "decision seq=%d answer=%s mode=%s rtt_us=%.0f",
            reply.answers,
            "none" if reply.heading_deg is None else f"{reply.heading_deg:.1f}",
            reply.mode,
            rtt_us,
        )
        self.pending = None
        self._asked = None
        self.pilot.on_answer(reply.heading_deg, reply.mode, state)

    def expire(self, now_ns: int) -> None:
        """The deadline (in lockstep: or the stall limit) passed with no fresh HEADING."""
        assert self.pending is not None
        seq = self.pending.seq
        deadline = self.deadline
        if deadline.stall_s is not None and deadline.stalled(self.pending, now_ns):
            why = (
                f"no HEADING for DECIDE {seq} in {deadline.stall_s:g} s of wall time while the "
                "simulation waited (failsafe.lockstep_stall_s): B2 stopped or hung"
            )
        else:
            clock = " of simulated time" if deadline.lockstep else ""
            why = f"no fresh HEADING for DECIDE {seq} within {deadline.deadline_s * 1e3:.0f} ms"
            why += clock
        self.stats.timeouts += 1
        self.give_up(TIMEOUT, why)

    def lost(self) -> None:
        """The connection to B2 dropped while the DECIDE was in flight (lockstep): the frame or
        its answer went with it, so the DECIDE is given up at once, as one that timed out."""
        assert self.pending is not None
        self.stats.timeouts += 1
        self.give_up(
            TIMEOUT, f"the connection to B2 dropped: DECIDE {self.pending.seq} lost (B2 died?)"
        )

    def give_up(self, outcome: str, why: str) -> None:
        """The DECIDE in flight will not be answered (``outcome``: :data:`TIMEOUT` or
        :data:`REFUSED`): hold and ask again."""
        assert self.pending is not None and self._asked is not None
        asked = self._asked
        self.telemetry.decision(
            self.pending.seq, asked.t_s, asked.pose, asked.target, None, outcome, None
        )
        if self.pilot.mode != Mode.HOLD:
            self.stats.holds += 1
            log.warning("%s: holding", why)
        self.pilot.on_hold(why)
        self.pilot.decision_wanted = True
        self.pending = None
        self._asked = None
