"""Whether B1 may command the vehicle: the operator and the autopilot come first. Pure.

Three verdicts: ``FLY`` (the loop's commands go to the autopilot), ``HOLD`` (B1 sends zero velocity
holding the yaw: the autopilot is B1's but something B1 needs is missing, the sounder or the
autopilot's heartbeat) and ``SILENT`` (B1 sends nothing: the autopilot is not in GUIDED, so it is
the pilot's, or it is disarmed). The rules, in order:

1. no autopilot HEARTBEAT for ``heartbeat_timeout_s``: HOLD (pause, and hold what a half-broken
   link still lets through);
2. not in GUIDED: SILENT. Once B1 has flown in GUIDED and the mode leaves it, the operator has
   taken over: with ``resume_on_guided`` B1 flies again when GUIDED returns, without it B1 stays
   SILENT until it is restarted (the mission progress is persisted, so nothing is lost);
3. not armed: SILENT (waiting for the operator to arm, or disarmed mid-mission: paused);
4. the sounder faulty: HOLD;
5. else FLY.
"""

from __future__ import annotations

from dataclasses import dataclass

FLY = "fly"
HOLD = "hold"
SILENT = "silent"


@dataclass(frozen=True)
class AutopilotStatus:
    """What the autopilot's latest HEARTBEAT said, and when (backend clock, seconds; None: none
    yet). ``mode``: ArduSub's mode name."""

    heartbeat_s: float | None
    mode: str
    armed: bool


@dataclass(frozen=True)
class Verdict:
    action: str
    reason: str


class Guard:
    """The verdict at each command, and the latch of an operator's take-over."""

    def __init__(self, heartbeat_timeout_s: float, resume_on_guided: bool, started_s: float):
        self.heartbeat_timeout_s = heartbeat_timeout_s
        self.resume_on_guided = resume_on_guided
        self.started_s = started_s
        self.flown_guided = False
        self.taken_over = False

    def assess(self, t_s: float, autopilot: AutopilotStatus, sonar_fault: str | None) -> Verdict:
        since = self.started_s if autopilot.heartbeat_s is None else autopilot.heartbeat_s
        if t_s - since > self.heartbeat_timeout_s:
            return Verdict(HOLD, f"autopilot: no HEARTBEAT for {t_s - since:.1f} s")
        if autopilot.mode != "GUIDED":
            if self.flown_guided:
                self.taken_over = True
            return Verdict(SILENT, f"autopilot in {autopilot.mode}, not GUIDED: the pilot's")
        if self.taken_over and not self.resume_on_guided:
            return Verdict(
                SILENT,
                "the operator took over; resume_on_guided = false: restart auh-b1 to go on",
            )
        if not autopilot.armed:
            return Verdict(SILENT, "autopilot disarmed: waiting for the operator to arm")
        self.flown_guided = True
        if sonar_fault is not None:
            return Verdict(HOLD, sonar_fault)
        return Verdict(FLY, "")
