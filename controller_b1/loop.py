"""B1's control loop: the shell that owns the backend, the link to B2, clocks, telemetry and
systemd notifications, and drives the pure cores (mission, pilot, failsafe) one control step at a
time.

One step: read the pose; advance the mission; let the pilot command the vehicle; let the backend's
time pass one control period; ping if the pilot asks and the sounder is due, stream the ping to
B2; ask B2 to DECIDE when the pilot wants a heading, and act only on a fresh answer to the latest
DECIDE. In lockstep (SIL, not realtime) the loop blocks on B2's answer up to the deadline, so the
simulation runs as fast as B2 answers; otherwise it only polls and hovers meanwhile.
"""

from __future__ import annotations

import logging
import math
import signal
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from types import FrameType
from typing import Any

from controller_b1 import coverage, progress
from controller_b1.config import B1Config
from controller_b1.drivers import Backend, MissionSpec, Ping, VehicleState
from controller_b1.failsafe import Pending, accept, expired
from controller_b1.geo import bearing_deg, distance_m
from controller_b1.link import B2Link
from controller_b1.mission import Mission
from controller_b1.pilot import Mode, Pilot
from controller_b1.stats import summary as rank_summary
from controller_b1.telemetry import Telemetry
from protocol import Error, Heading, Welcome, no_echo_m
from protocol.sdnotify import Notifier

log = logging.getLogger("auh-b1")


@dataclass
class LoopStats:
    steps: int = 0
    decisions: int = 0
    timeouts: int = 0
    holds: int = 0
    sensor_faults: int = 0
    dropouts: int = 0
    stale_replies: int = 0
    rtts_us: list[float] = field(default_factory=list)


def plan_waypoints(spec: MissionSpec, config: B1Config) -> tuple[coverage.Waypoint, ...]:
    """The waypoints of the mission: boustrophedon lanes over the area, or a straight leg."""
    start = (spec.start_x_m, spec.start_y_m)
    if spec.target is not None:
        return coverage.straight_leg(start, spec.target, config.mission.transit_spacing_m)
    plan = coverage.plan_coverage(
        spec.area_points,
        swath_m=spec.swath_m,
        overlap=spec.overlap,
        start=start,
        lane_heading_deg=spec.lane_heading_deg,
    )
    return plan.waypoints


def valid_range(ping: Ping, max_range_m: float) -> bool:
    """A driver reading B1 may forward: no echo, or a finite range in [0, max]."""
    r = ping.range_m
    if r is None:
        return True
    if isinstance(r, bool) or not isinstance(r, (int, float)):
        return False
    return math.isfinite(r) and 0.0 <= r <= max_range_m


class ControlLoop:
    """One mission. :meth:`run` returns the exit status (0 when done or stopped cleanly)."""

    def __init__(
        self,
        config: B1Config,
        backend: Backend,
        link: B2Link,
        telemetry: Telemetry,
        notifier: Notifier | None = None,
        wall_ns: Callable[[], int] = time.monotonic_ns,
        scenario_name: str = "",
        seed: int | None = None,
        progress_path: Path | None = None,
        fresh: bool = False,
    ) -> None:
        self.config = config
        self.backend = backend
        self.link = link
        self.telemetry = telemetry
        self.notifier = notifier or Notifier({})
        self.wall_ns = wall_ns
        self.scenario_name = scenario_name
        self.seed = seed
        spec = backend.mission
        self.spec = spec
        self.plan = plan_waypoints(spec, config)
        self.waypoints = tuple((w.x_m, w.y_m) for w in self.plan)
        self.start_xy = (spec.start_x_m, spec.start_y_m)
        self.mission = Mission(
            self.waypoints,
            self.start_xy,
            config.motion.cruise_speed_mps,
            config.mission,
            backend.now_s(),
            clearance_m=backend.vehicle.radius_m + config.vehicle.safety_distance_m,
            pass_through=tuple(
                w.kind == coverage.TRANSIT and spec.target is not None for w in self.plan
            ),
        )
        self.pilot = Pilot(config.motion, config.sweep)
        self.progress_path = progress_path
        self.mission_id = progress.fingerprint(spec.name, self.waypoints)
        self.resumed_at: int | None = None
        if progress_path is not None:
            self._resume(progress_path, fresh)
        self.stats = LoopStats()
        self.stop = threading.Event()
        self.pending: Pending | None = None
        self._pending_meta: tuple[float, tuple[float, float, float], tuple[float, float]] | None
        self._pending_meta = None
        self._last_decide_ns = 0
        self._last_hello_ns = 0
        self._handshake_logged_ns = 0
        self._handshake_failed_seen = 0
        self._last_heartbeat_ns = 0
        self._last_watchdog_ns = 0
        self._last_progress_s = -math.inf
        self._waiting_logged_ns = 0
        self._mode_logged: Mode | None = None
        self._started = False
        self._next_ping_s = -math.inf

    # --- mission progress ------------------------------------------------------------------------

    def _resume(self, path: Path, fresh: bool) -> None:
        """Pick up a persisted mission (raises ProgressError for a corrupt or foreign record,
        unless ``fresh`` asks to start over)."""
        if fresh:
            path.unlink(missing_ok=True)
            log.info("starting the mission over (--fresh): %s removed", path)
            return
        saved = progress.read(path, self.mission_id, len(self.waypoints))
        if saved is None:
            return
        self.mission.restore(saved.progress)
        resume_at = getattr(self.backend, "resume_at", None)
        if resume_at is not None:
            resume_at(*saved.pose, saved.t_s)
        self.resumed_at = saved.progress.index
        log.info(
            "resuming the mission at waypoint %d/%d from %s",
            saved.progress.index + 1,
            len(self.waypoints),
            path,
        )

    def _save_progress(self, state: VehicleState) -> None:
        if self.progress_path is None:
            return
        saved = progress.Saved(
            self.mission.progress, (state.x_m, state.y_m, state.heading_deg), state.t_s
        )
        progress.write(self.progress_path, saved, self.mission_id)

    # --- B2 messages ----------------------------------------------------------------------------

    def _handle(self, messages: list[Any], state: VehicleState) -> Heading | None:
        """Process what B2 sent; return a HEADING only if it is a fresh answer to our latest
        DECIDE (the failsafe's rule). HEARTBEATs need nothing: any frame shows B2 is there."""
        fresh: Heading | None = None
        now = self.wall_ns()
        for message in messages:
            if isinstance(message, Welcome):
                if message.answers == self.link.hello_seq:
                    self._on_welcome(state)
            elif isinstance(message, Heading):
                if accept(message, self.pending, now, self.config.failsafe.decide_deadline_s):
                    fresh = message
                else:
                    self.stats.stale_replies += 1
                    log.debug(
                        "ignored HEADING answering %d (stale or not the latest)", message.answers
                    )
            elif isinstance(message, Error):
                self.link.counters.errors += 1
                if self.pending is not None and message.answers == self.pending.seq:
                    # Refused outright: no point waiting out the deadline for it.
                    self._give_up("refused", f"B2 refused DECIDE {message.answers}: {message.code}")
                if message.code == "no_session":
                    if self.link.welcomed:
                        log.warning("B2 lost our session (restarted?): handshaking again")
                    self.link.welcome = None
                else:
                    log.warning(
                        "B2 refused %s: %s %s", message.answers, message.code, message.message
                    )
        return fresh

    def _on_welcome(self, state: VehicleState) -> None:
        assert self.link.welcome is not None
        log.info(
            "B2 welcomed us at %s (%s)",
            self.link.endpoint,
            ", ".join(f"{k}={v:g}" for k, v in sorted(self.link.welcome.params.items())),
        )
        if not self._started:
            self._started = True
            self.pilot.start()
        elif self.pilot.mode in (Mode.HOLD, Mode.SWEEP, Mode.BLOCKED, Mode.AVOID):
            # A new session means an empty grid: gather fresh ranges before the next decision.
            self.pending = None
            self.pilot.restart_sweep(state, self._target(state))

    def _keep_session(self, now_ns: int) -> None:
        period_ns = int(self.config.failsafe.hello_period_s * 1e9)
        if not self.link.welcomed and now_ns - self._last_hello_ns >= period_ns:
            self.link.hello()
            self._last_hello_ns = now_ns
            if now_ns - self._waiting_logged_ns >= 10 * period_ns or not self._waiting_logged_ns:
                log.warning("waiting for B2 at %s: holding", self.link.endpoint)
                self._waiting_logged_ns = now_ns
            self._check_handshake(now_ns, period_ns)
        if self.link.welcomed and now_ns - self._last_heartbeat_ns >= 1_000_000_000:
            self.link.heartbeat()
            self._last_heartbeat_ns = now_ns

    def _check_handshake(self, now_ns: int, period_ns: int) -> None:
        """After ``security.handshake_hellos`` unanswered HELLOs on a CURVE link, say why B1
        keeps holding: TCP reaches B2 but the handshake fails (a wrong pinned server key, or B2
        does not allow our key), or B2 is not reachable at all. B1 never falls back to anything
        else; it holds and keeps trying, on a fresh socket after a failed handshake (libzmq
        does not retry a connection whose key B2 refused)."""
        link = self.link
        if link.curve is None or link.unanswered_hellos < self.config.security.handshake_hellos:
            return
        if self._handshake_logged_ns and now_ns - self._handshake_logged_ns < 10 * period_ns:
            return
        self._handshake_logged_ns = now_ns
        seen = link.poll_handshake()
        log.error(
            "CURVE handshake with B2 at %s not completing: %d HELLOs unanswered, %d connections, "
            "%d handshakes failed, %d succeeded; check security.server_key (%s) is B2's public "
            "key and that B2 allows our key %s; refusing to proceed: holding",
            link.endpoint,
            link.unanswered_hellos,
            seen.connected,
            seen.failed,
            seen.succeeded,
            self.config.security.server_key,
            link.curve.public_key.decode(),
        )
        if seen.failed > self._handshake_failed_seen:
            self._handshake_failed_seen = seen.failed
            link.reopen()

    # --- one step ---------------------------------------------------------------------------------

    def _target(self, state: VehicleState) -> tuple[float, float]:
        return self.mission.guidance_target(state.x_m, state.y_m)

    def _advance_mission(self, state: VehicleState) -> None:
        event = self.mission.update(state.t_s, state.x_m, state.y_m)
        if event is not None:
            index = self.mission.progress.index - 1
            self._save_progress(state)  # first: a kill after the log line must find it saved
            log.info("waypoint %d %s at t_s=%.1f", index, event, state.t_s)
            self._progress(state, force=True)
            self._skip_unreachable(state)
        if self.mission.done and self.pilot.mode != Mode.DONE:
            self.pilot.finish()

    def _progress(self, state: VehicleState, force: bool = False) -> None:
        if force or state.t_s - self._last_progress_s >= self.config.progress_period_s:
            self._last_progress_s = state.t_s
            done = min(
                self.mission.progress.index + (0 if self.mission.done else 1), len(self.waypoints)
            )
            log.info(
                "progress waypoint=%d/%d mode=%s t_s=%.1f",
                done,
                len(self.waypoints),
                self.pilot.mode.value,
                state.t_s,
            )

    def _ping(self, state: VehicleState, target: tuple[float, float]) -> None:
        sonar = self.backend.sonar
        if state.t_s + 1e-9 < self._next_ping_s:
            return
        self._next_ping_s = state.t_s + sonar.ping_period_s
        ping = sonar.ping()
        if ping is None:
            self.stats.dropouts += 1
        elif not valid_range(ping, sonar.max_range_m):
            self.stats.sensor_faults += 1
            log.warning(
                "sonar fault refused: range %r at bearing %.1f", ping.range_m, ping.bearing_deg
            )
            ping = None
        elif self.link.welcomed:
            value = no_echo_m(sonar.max_range_m) if ping.range_m is None else ping.range_m
            self.link.ranges(
                state.x_m,
                state.y_m,
                state.heading_deg,
                sonar.max_range_m,
                (ping.bearing_deg,),
                (value,),
            )
        self.pilot.observe(ping, state, target)
        if ping is not None and ping.range_m is not None:
            bearing = math.radians(ping.bearing_deg)
            hit_x = state.x_m + ping.range_m * math.sin(bearing)
            hit_y = state.y_m + ping.range_m * math.cos(bearing)
            if self.mission.note_echo(hit_x, hit_y):
                self._skip_unreachable(state)

    def _skip_unreachable(self, state: VehicleState) -> None:
        """Attempt (and skip) waypoints that lie against a sensed obstacle, one after another."""
        while self.mission.current is not None and self.mission.current_unreachable():
            log.info(
                "waypoint %d lies inside or against an obstacle: attempted",
                self.mission.progress.index,
            )
            self.mission.attempt_current(state.t_s, state.x_m, state.y_m)
            self._save_progress(state)
            self._progress(state, force=True)

    def _decide(self, state: VehicleState, target: tuple[float, float]) -> None:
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
                return
            histograms = self.pilot.episode_decisions < self.config.histogram_decisions
            seq, sent_ns = self.link.decide(
                state.x_m, state.y_m, self.pilot.travel_deg, target, state.speed_mps, histograms
            )
            self.pending = Pending(seq, sent_ns)
            self._pending_meta = (state.t_s, (state.x_m, state.y_m, self.pilot.travel_deg), target)
            self._last_decide_ns = now
        if self.pending is None:
            return
        deadline_s = self.config.failsafe.decide_deadline_s
        while True:
            now = self.wall_ns()
            if expired(self.pending, now, deadline_s):
                self._expire()
                return
            remaining_s = deadline_s - (now - self.pending.sent_ns) / 1e9
            wait_s = 0.0 if self.config.realtime else max(0.0, remaining_s)
            reply = self._handle(self.link.receive(wait_s), state)
            if reply is not None:
                self._answered(reply, state)
                return
            if self.config.realtime or self.stop.is_set() or self.pending is None:
                return

    def _answered(self, reply: Heading, state: VehicleState) -> None:
        assert self.pending is not None and self._pending_meta is not None
        rtt_us = (self.wall_ns() - self.pending.sent_ns) / 1e3
        self.stats.rtts_us.append(rtt_us)
        self.stats.decisions += 1
        t_s, pose, target = self._pending_meta
        self.telemetry.decision(
            reply.answers, t_s, pose, target, reply.heading_deg, reply.mode, rtt_us
        )
        if reply.primary is not None:
            self._record_histograms(reply, t_s, pose, target)
        log.debug(
            "decision seq=%d answer=%s mode=%s rtt_us=%.0f",
            reply.answers,
            "none" if reply.heading_deg is None else f"{reply.heading_deg:.1f}",
            reply.mode,
            rtt_us,
        )
        self.pending = None
        self._pending_meta = None
        self.pilot.on_answer(reply.heading_deg, reply.mode, state)

    def _record_histograms(
        self,
        reply: Heading,
        t_s: float,
        pose: tuple[float, float, float],
        target: tuple[float, float],
    ) -> None:
        params = dict(self.link.welcome.params) if self.link.welcome else {}
        self.telemetry.histograms(
            {
                "decision": self.stats.decisions,
                "episode": self.pilot.episode,
                "t_s": t_s,
                "seq": reply.answers,
                "x_m": pose[0],
                "y_m": pose[1],
                "heading_deg": pose[2],
                "target_deg": bearing_deg(pose[0], pose[1], *target),
                "answer_heading_deg": reply.heading_deg,
                "mode": reply.mode,
                "primary": [round(v, 4) for v in reply.primary or ()],
                "binary": list(reply.binary or b""),
                "masked": list(reply.masked or b""),
                "params": params,
            }
        )

    def _expire(self) -> None:
        assert self.pending is not None
        self.stats.timeouts += 1
        deadline_ms = self.config.failsafe.decide_deadline_s * 1e3
        self._give_up(
            "timeout", f"no fresh HEADING for DECIDE {self.pending.seq} within {deadline_ms:.0f} ms"
        )

    def _give_up(self, mode: str, why: str) -> None:
        """The latest DECIDE will not be answered (timed out, or refused): hold and ask again."""
        assert self.pending is not None and self._pending_meta is not None
        t_s, pose, target = self._pending_meta
        self.telemetry.decision(self.pending.seq, t_s, pose, target, None, mode, None)
        if self.pilot.mode != Mode.HOLD:
            self.stats.holds += 1
            log.warning("%s: holding", why)
        self.pilot.on_hold(why)
        self.pilot.decision_wanted = True
        self.pending = None
        self._pending_meta = None

    def _command(self, state: VehicleState, target: tuple[float, float]) -> bool:
        """Send the pilot's command to the vehicle; returns whether the pilot wants a ping."""
        current = self.mission.current
        near = distance_m(state.x_m, state.y_m, *current) if current else 0.0
        command = self.pilot.command(state, target, near)
        vehicle = self.backend.vehicle
        if command.heading_deg is None:
            vehicle.hold()
        else:
            vehicle.command(command.speed_mps, command.heading_deg)
        return command.ping

    def _log_mode(self, state: VehicleState) -> None:
        if self.pilot.mode != self._mode_logged:
            was = "start" if self._mode_logged is None else self._mode_logged.value
            log.debug("mode %s -> %s t_s=%.2f", was, self.pilot.mode.value, state.t_s)
            self._mode_logged = self.pilot.mode

    def _watchdog(self, now_ns: int) -> None:
        interval = self.notifier.watchdog_s
        if interval and now_ns - self._last_watchdog_ns >= int(interval * 5e8):
            self.notifier.watchdog()
            self._last_watchdog_ns = now_ns

    def step(self) -> None:
        """One control step."""
        period = self.config.control_period_s
        now = self.wall_ns()
        state = self.backend.vehicle.state()
        self._handle(self.link.receive(0.0), state)
        self._keep_session(now)
        self._advance_mission(state)
        target = self._target(state)
        wants_ping = self._command(state, target)
        self.backend.advance(period)
        if self.pilot.mode == Mode.HOLD:
            self.mission.pause(period)
        state = self.backend.vehicle.state()
        if wants_ping and self._started and self.pilot.mode not in (Mode.HOLD, Mode.DONE):
            self._ping(state, target)
        if self.pilot.decision_wanted:
            self._decide(state, target)
        self._log_mode(state)
        desired = (
            self.pilot.desired_deg if self.pilot.mode in (Mode.CRUISE, Mode.SURVEY, Mode.AVOID) else None
        )
        self.telemetry.step(
            state.t_s, state.x_m, state.y_m, state.heading_deg, self.pilot.mode, desired
        )
        self.stats.steps += 1
        self._progress(state)
        self._watchdog(self.wall_ns())

    def run(self) -> int:
        period_ns = int(self.config.control_period_s * 1e9)
        cpu_start = time.process_time()
        wall_start = self.wall_ns()
        self.link.hello()
        self._last_hello_ns = wall_start
        self.notifier.ready("holding until B2 answers")
        log.info(
            "READY mission=%s waypoints=%d connect=%s",
            self.spec.name,
            len(self.waypoints),
            self.link.endpoint,
        )
        tick = wall_start
        try:
            while not self.stop.is_set():
                if self.pilot.mode == Mode.DONE:
                    break
                self.step()
                if self.config.realtime or not self.link.welcomed:
                    # Unpaced holding would spin the simulated clock while B2 is away.
                    tick += period_ns
                    delay = (tick - self.wall_ns()) / 1e9
                    if delay > 0:
                        time.sleep(delay)
                    else:
                        tick = self.wall_ns()
        finally:
            self.backend.vehicle.hold()
            self.notifier.stopping()
        state = self.backend.vehicle.state()
        cpu_s = time.process_time() - cpu_start
        summary = self.summary(state, cpu_s)
        self.telemetry.finish(summary)
        log.info(
            "done completed=%s waypoints=%d attempted=%d decisions=%d holds=%d mission_time_s=%.1f",
            str(summary["completed"]).lower(),
            len(self.waypoints),
            len(self.mission.progress.attempted),
            self.stats.decisions,
            self.stats.holds,
            state.t_s,
        )
        return 0

    def summary(self, state: VehicleState, cpu_s: float) -> dict[str, Any]:
        progress = self.mission.progress
        welcome = self.link.welcome.params if self.link.welcome else {}
        return {
            "scenario": self.scenario_name or self.spec.name,
            "seed": self.seed,
            "completed": self.mission.done,
            "start": list(self.start_xy),
            "waypoints": [list(w) for w in self.waypoints],
            "planned_length_m": coverage.planned_length_m(self.plan, self.start_xy),
            "reached": list(progress.reached),
            "attempted_waypoints": [list(self.waypoints[i]) for i in progress.attempted],
            "attempted_indices": list(progress.attempted),
            "decisions": self.stats.decisions,
            "timeouts": self.stats.timeouts,
            "holds": self.stats.holds,
            "stale_replies": self.stats.stale_replies,
            "sensor_faults": self.stats.sensor_faults,
            "dropouts": self.stats.dropouts,
            "mission_time_s": state.t_s,
            "steps": self.stats.steps,
            "cpu_per_step_us": cpu_s / self.stats.steps * 1e6 if self.stats.steps else None,
            "b2_rtt_us": rank_summary(self.stats.rtts_us),
            "link": {
                "sent": self.link.counters.sent,
                "unsent": self.link.counters.unsent,
                "bad_frames": self.link.counters.bad_frames,
                "errors": self.link.counters.errors,
            },
            "welcome": welcome,
            "resumed_at": self.resumed_at,
        }

    def install_signal_handlers(self) -> None:
        def on_signal(signum: int, frame: FrameType | None) -> None:
            log.info("signal %d: holding and stopping", signum)
            self.stop.set()

        signal.signal(signal.SIGTERM, on_signal)
        signal.signal(signal.SIGINT, on_signal)
