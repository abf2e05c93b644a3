"""What B1 reports of a mission, as pure functions of what its loop counted: the counters, the
status line that ``auh-sil`` draws its bar from, and the summary written to ``mission.json``."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from controller_b1 import coverage
from controller_b1.mission import Mission
from controller_b1.stats import summary as rank_summary

if TYPE_CHECKING:  # the link's counters only as a type: this stage needs no socket library
    from controller_b1.link import LinkCounters


@dataclass
class LoopStats:
    """What the control loop counts over a mission."""

    steps: int = 0
    decisions: int = 0
    timeouts: int = 0
    holds: int = 0
    sensor_faults: int = 0
    dropouts: int = 0
    stale_replies: int = 0
    rtts_us: list[float] = field(default_factory=list)


class StatusLine:
    """When to log the ``progress waypoint=N/TOTAL mode=MODE t_s=T`` line: on every waypoint
    event, and otherwise at least every ``period_s`` of backend time (``progress_period_s``).
    ``auh-sil`` parses the line for its bar (``sim.display.parse_progress``): its text is fixed."""

    TEXT = "progress waypoint=%d/%d mode=%s t_s=%.1f"
    """The line as a logging format (waypoint, total, mode's value, backend seconds)."""

    def __init__(self, period_s: float) -> None:
        self.period_s = period_s
        self._last_s = -math.inf

    def due(self, t_s: float, force: bool = False) -> bool:
        """Whether to log the line at ``t_s``; if so, the period starts again from ``t_s``."""
        if force or t_s - self._last_s >= self.period_s:
            self._last_s = t_s
            return True
        return False


def status_waypoint(mission: Mission) -> int:
    """The waypoint number the status line shows: the one being flown to (1-based), or the
    total once the mission is done."""
    index = mission.progress.index
    return min(index + (0 if mission.done else 1), len(mission.waypoints))


def mission_summary(
    *,
    scenario: str,
    seed: int | None,
    mission: Mission,
    plan: tuple[coverage.Waypoint, ...],
    start_xy: tuple[float, float],
    stats: LoopStats,
    link: LinkCounters,
    welcome: dict[str, Any],
    resumed_at: int | None,
    t_s: float,
    cpu_s: float,
) -> dict[str, Any]:
    """``mission.json``'s outcome: the plan, what was reached and attempted, the counters and
    B2's session parameters. ``t_s``: the backend time at the end; ``cpu_s``: the loop's CPU."""
    progress = mission.progress
    waypoints = mission.waypoints
    return {
        "scenario": scenario,
        "seed": seed,
        "completed": mission.done,
        "start": list(start_xy),
        "waypoints": [list(w) for w in waypoints],
        "planned_length_m": coverage.planned_length_m(plan, start_xy),
        "reached": list(progress.reached),
        "attempted_waypoints": [list(waypoints[i]) for i in progress.attempted],
        "attempted_indices": list(progress.attempted),
        "decisions": stats.decisions,
        "timeouts": stats.timeouts,
        "holds": stats.holds,
        "stale_replies": stats.stale_replies,
        "sensor_faults": stats.sensor_faults,
        "dropouts": stats.dropouts,
        "mission_time_s": t_s,
        "steps": stats.steps,
        "cpu_per_step_us": cpu_s / stats.steps * 1e6 if stats.steps else None,
        "b2_rtt_us": rank_summary(stats.rtts_us),
        "link": {
            "sent": link.sent,
            "unsent": link.unsent,
            "bad_frames": link.bad_frames,
            "errors": link.errors,
        },
        "welcome": welcome,
        "resumed_at": resumed_at,
    }
