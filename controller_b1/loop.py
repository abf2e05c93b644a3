"""B1's control loop: the shell that owns the backend, the link to B2, clocks, telemetry and
systemd notifications, and drives the pure cores (mission, pilot, failsafe, the session rules)
one control step at a time.

One step: read the pose; advance the mission; let the pilot command the vehicle; let the backend's
time pass one control period; ping if the pilot asks and the sounder is due, stream the ping to
B2; ask B2 to DECIDE when the pilot wants a heading, and act only on a fresh answer to the latest
DECIDE. Unless paced in real time the loop blocks on B2's answer, so the simulation runs as fast as
B2 answers; in real time it only polls and hovers meanwhile.

In lockstep (SIL, not realtime: ``B1Config.lockstep``) the simulation waits for B2 wherever B2's
speed could change the mission, so that a mission's outcome does not depend on the host's load:
the first step waits for the session (no step is flown or recorded before B2's WELCOME), and a
DECIDE's deadline runs on the simulated clock, which stands still while B1 waits. A dead,
stopped or hung B2 is met by a wall-clock stall limit, or at once when its connection drops.
"""

from __future__ import annotations

import logging
import signal
import threading
import time
from collections.abc import Callable
from pathlib import Path
from types import FrameType
from typing import Any

from controller_b1 import coverage, progress
from controller_b1.arcecho import ArcPlacer, FanPing
from controller_b1.b2window import B2Window
from controller_b1.config import B1Config
from controller_b1.decisions import REFUSED, Decisions
from controller_b1.detour import Detour
from controller_b1.drivers import Backend, VehicleState, beam_width_deg
from controller_b1.echoes import refute_reach_m
from controller_b1.geo import bearing_deg, bearing_vector, distance_m
from controller_b1.link import Link
from controller_b1.mission import Mission
from controller_b1.phases import Phases, Revisits, plan_waypoints
from controller_b1.pilot import Mode, Pilot
from controller_b1.session import NO_SESSION, SessionSchedule, refuses, resweep_on_welcome
from controller_b1.sounding import PingSchedule, echo_point, valid_range, wire_range
from controller_b1.summary import LoopStats, StatusLine, mission_summary, status_waypoint
from controller_b1.sweep import LOOK_CORRIDOR_NEAR_M, corridor_far_m
from controller_b1.telemetry import Telemetry
from protocol import Error, Heading, Message, Welcome
from protocol.sdnotify import Notifier

log = logging.getLogger("auh-b1")


FORGOTTEN_MAX_OFF_DEG = 90.0
"""How far off the course a confirmed echo B2 may have forgotten is still looked at: the front
half, all the vehicle can steer into."""
FORGOTTEN_LOOK_MARGIN_DEG = 15.0
"""How much wider than that echo's bearing the look reaches: the vehicle stops about half a
metre on, and an echo 1.7 m away moves some 15 deg further off the course meanwhile."""


class ControlLoop:
    """One mission. :meth:`run` returns the exit status (0 when done or stopped cleanly).

    ``wall_ns`` is the clock of B2's deadlines and the session (monotonic nanoseconds); the
    backend keeps the mission's own time. ``record_path``: where the mission progress is
    persisted and resumed from (None: not persisted); ``fresh`` discards a record there."""

    def __init__(
        self,
        config: B1Config,
        backend: Backend,
        link: Link,
        telemetry: Telemetry,
        notifier: Notifier | None = None,
        wall_ns: Callable[[], int] = time.monotonic_ns,
        scenario_name: str = "",
        seed: int | None = None,
        record_path: Path | None = None,
        fresh: bool = False,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        self.config = config
        self.backend = backend
        self.link = link
        self.telemetry = telemetry
        self.notifier = notifier or Notifier({})
        self.wall_ns = wall_ns
        self.sleep = sleep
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
        self.main_mission = self.mission
        beam = beam_width_deg(backend.sonar)
        self.revisits = Revisits.for_mission(spec, config, backend.vehicle.radius_m, beam)
        self._corridor_confirmed: Callable[[int], bool] | None = (
            self._echo_confirmed
            if self.revisits is not None and self.revisits.geometry.centre_routes
            else None
        )
        """For an exact ray, the rule the corridor checks ask of an echo cell
        (:meth:`_echo_confirmed`); under a beam of some width None, where every echo cell is
        the avoidance's."""
        self._look_passed = config.sweep.look_passed_echoes and beam == 0.0
        """Whether a confirmed echo the course passes calls a look (``look_passed_echoes``):
        for an exact ray only, where B1 and B2 place an echo at the same point. Under a cone B2
        holds the cells its echoes were placed in, B1 its own arcs' placements, and looking at
        each confirmed cell the course passed cost a contact and 6 % more mission time on the
        30 realistic `mixed` worlds (README)."""
        self.phases = Phases(self.mission, self.revisits)
        self.pilot = Pilot(config.motion, config.sweep, beam)
        self._placer = ArcPlacer(beam)
        """Where in its beam each echo came from, for the echo memory and the coverage map."""
        self.record_path = record_path
        self.mission_id = progress.fingerprint(spec.name, self.waypoints)
        self.resumed_at: int | None = None
        if record_path is not None:
            self._resume(record_path, fresh)
        self.stats = LoopStats()
        self.stop = threading.Event()
        self.lockstep = config.lockstep
        self.decisions = Decisions(
            config, link, self.pilot, self.stats, telemetry, wall_ns, backend.now_s
        )
        self.session = SessionSchedule(int(config.failsafe.hello_period_s * 1e9))
        self.status_line = StatusLine(config.progress_period_s)
        self.pings = PingSchedule()
        self._last_watchdog_ns = 0
        self._mode_logged: Mode | None = None
        self._started = False
        self._enclosed_checked_s = -float("inf")
        self._given_up: list[tuple[Mission, int]] = []
        """Waypoints given up since the last step's check, with their missions."""
        self.b2_window: B2Window | None = None
        """B2's grid window as B2 moves it (:mod:`controller_b1.b2window`), for the session
        ``_b2_welcome`` opened: which remembered obstacles B2 has dropped."""
        self._b2_welcome: object | None = None

    # --- the persisted progress record ---------------------------------------------------------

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

    def _save_record(self, state: VehicleState) -> None:
        # Only the lanes are persisted: a resumed mission plans its revisits afresh.
        if self.record_path is None or self.mission is not self.main_mission:
            return
        saved = progress.Saved(
            self.mission.progress, (state.x_m, state.y_m, state.heading_deg), state.t_s
        )
        progress.write(self.record_path, saved, self.mission_id)

    # --- B2 messages ----------------------------------------------------------------------------

    def _handle(self, messages: list[Message], state: VehicleState) -> Heading | None:
        """Process what B2 sent; return a HEADING only if it is a fresh answer to our latest
        DECIDE (the failsafe's rule). HEARTBEATs need nothing: any frame shows B2 is there."""
        fresh: Heading | None = None
        now = self.wall_ns()
        for message in messages:
            if isinstance(message, Welcome):
                if message.answers == self.link.hello_seq:
                    self._on_welcome(state)
            elif isinstance(message, Heading):
                if self.decisions.accept(message, now):
                    fresh = message
                else:
                    self.stats.stale_replies += 1
                    log.debug(
                        "ignored HEADING answering %d (stale or not the latest)", message.answers
                    )
            elif isinstance(message, Error):
                self._on_error(message)
        return fresh

    def _on_error(self, error: Error) -> None:
        self.link.counters.errors += 1
        if refuses(error, self.decisions.pending):
            # Refused outright: no point waiting out the deadline for it.
            self.decisions.give_up(REFUSED, f"B2 refused DECIDE {error.answers}: {error.code}")
        if error.code == NO_SESSION:
            if self.link.welcomed:
                log.warning("B2 lost our session (restarted?): handshaking again")
            self.link.welcome = None
        else:
            log.warning("B2 refused %s: %s %s", error.answers, error.code, error.message)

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
        elif resweep_on_welcome(self._started, self.pilot.mode):
            # A new session means an empty grid: gather fresh ranges before the next decision.
            self.decisions.forget()
            self.pilot.restart_sweep(state, self._target(state))

    def _keep_session(self, now_ns: int) -> None:
        if not self.link.welcomed and self.session.hello_due(now_ns):
            self.link.hello()
            if self.session.waiting_log_due(now_ns):
                log.warning("waiting for B2 at %s: holding", self.link.endpoint)
            self.link.check_handshake(
                now_ns,
                self.config.security.handshake_hellos,
                10 * self.session.hello_period_ns,
                self.config.security.server_key,
            )
        if self.link.welcomed and self.session.heartbeat_due(now_ns):
            self.link.heartbeat()

    # --- one step ---------------------------------------------------------------------------------

    def _target(self, state: VehicleState) -> tuple[float, float]:
        """The lane's (or revisit's) guidance target, or a planned detour's next corner when
        VFH+ has led the vehicle away from it (:mod:`controller_b1.detour`)."""
        goal = self.mission.guidance_target(state.x_m, state.y_m)
        detour = self._detour
        if detour is None or self.phases.escaping:
            return goal
        return detour.target(state.t_s, (state.x_m, state.y_m), goal)

    @property
    def _detour(self) -> Detour | None:
        """The planned detours of an area mission with revisits, else None."""
        return None if self.revisits is None else self.revisits.detour

    def _advance_mission(self, state: VehicleState) -> None:
        self.mission.note_blocked(state.t_s, self.pilot.mode == Mode.BLOCKED)
        event = self.mission.update(state.t_s, state.x_m, state.y_m)
        self.mission.track(state.t_s, state.x_m, state.y_m, self.pilot.mode == Mode.CRUISE)
        if event is not None:
            index = self.mission.progress.index - 1
            self._save_record(state)  # first: a kill after the log line must find it saved
            log.info("%swaypoint %d %s at t_s=%.1f", self.phases.prefix, index, event, state.t_s)
            self._log_status(state, force=True)
            self._skip_unreachable(state)
        self._skip_enclosed(state)
        stalled = self.mission.stalled_at if event == "attempted" else None
        if stalled is not None:
            self._given_up.append((self.mission, self.mission.progress.index - 1))
        if self._given_up:
            # After the skips above (one obstacle can take several waypoints at once), so the
            # round is planned again once, on everything they found.
            given_up = [i for m, i in self._given_up if m is self.mission]
            self._given_up = []
            if given_up and self.phases.on_given_up(
                state.x_m, state.y_m, state.t_s, given_up, stalled
            ):
                self.mission = self.phases.active
                self._log_status(state, force=True)
        if self.mission.done and self.pilot.mode != Mode.DONE:
            if self.phases.on_done(state.x_m, state.y_m, state.t_s):
                self.mission = self.phases.active
                self._log_status(state, force=True)
            else:
                self.pilot.finish()

    def _log_status(self, state: VehicleState, force: bool = False) -> None:
        if self.status_line.due(state.t_s, force):
            log.info(
                StatusLine.TEXT,
                status_waypoint(self.main_mission),
                len(self.waypoints),
                self.pilot.mode.value,
                state.t_s,
            )

    def _ping(self, state: VehicleState, target: tuple[float, float]) -> None:
        sonar = self.backend.sonar
        if not self.pings.take(state.t_s, sonar.ping_period_s):
            return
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
            self.link.ranges(
                state.x_m,
                state.y_m,
                state.heading_deg,
                sonar.max_range_m,
                (ping.bearing_deg,),
                (wire_range(ping, sonar.max_range_m),),
            )
            self._b2_moved(state)
        # How far the water this ping crossed refutes the echoes remembered there
        # (:mod:`controller_b1.echoes`), in the echo memory and the coverage map alike.
        config = self.config.mission
        refute_m = refute_reach_m(
            None if ping is None else ping.range_m,
            config.echo_refute_margin_m,
            config.echo_refute_range_m,
        )
        if ping is not None and self.revisits:
            self.revisits.ping(state.x_m, state.y_m, ping, sonar.max_range_m, refute_m)
        hit = None if ping is None else echo_point(state.x_m, state.y_m, ping)
        beyond = hit is not None and self._beyond_leg(state, hit)
        self.pilot.observe(ping, state, target, beyond)
        if ping is None:
            return
        if refute_m > 0.0:
            ux, uy = bearing_vector(ping.bearing_deg)
            self.mission.note_clear(state.x_m, state.y_m, ux, uy, refute_m)
        # A ping without an echo goes in too: it shows its neighbours where theirs did not
        # come from.
        placed = self._placer.push(
            FanPing(ping.t_s, state.x_m, state.y_m, ping.bearing_deg, ping.range_m)
        )
        for point in placed:
            if self.revisits:
                self.revisits.echo(*point)
            if self.mission.note_echo(*point):
                self._skip_unreachable(state)

    def _beyond_leg(self, state: VehicleState, hit: tuple[float, float]) -> bool:
        """Whether an echo lies beyond the current waypoint (:meth:`Mission.beyond_leg_end`),
        while the vehicle is bound for that waypoint's leg and not for a planned detour's
        corner, which leaves the straight line."""
        detour = self._detour
        if detour is not None and detour.engaged:
            return False
        return self.mission.beyond_leg_end(state.x_m, state.y_m, hit)

    def _skip_enclosed(self, state: VehicleState) -> None:
        """While a planned detour is engaged (VFH+ has led the vehicle away from its target),
        once per replan period: attempt the current waypoint if it lies in a pocket echoes
        close off (:meth:`Detour.enclosed`)."""
        detour = self._detour
        current = self.mission.current
        if detour is None or current is None or not detour.engaged or self.phases.escaping:
            return
        if state.t_s - self._enclosed_checked_s < detour.config.replan_s:
            return
        self._enclosed_checked_s = state.t_s
        if detour.enclosed((state.x_m, state.y_m), current):
            self._attempt_current(state, "lies in a pocket obstacles close off")

    def _skip_unreachable(self, state: VehicleState) -> None:
        """Attempt (and skip) waypoints that lie against a sensed obstacle, one after another."""
        while self.mission.current is not None and self.mission.current_unreachable():
            short_m = self.mission.shorten_current(state.x_m, state.y_m)
            if short_m is not None:
                log.info(
                    "%swaypoint %d lies inside or against an obstacle: its leg ends %.1f m "
                    "short of it",
                    self.phases.prefix,
                    self.mission.progress.index,
                    short_m,
                )
                return
            self._attempt_current(state, "lies inside or against an obstacle")

    def _attempt_current(self, state: VehicleState, why: str) -> None:
        """Attempt the current waypoint for an obstacle (``why``: what the log says of it), the
        next leg rejoining its own line (:meth:`Mission.attempt_current`)."""
        log.info(
            "%swaypoint %d %s: attempted", self.phases.prefix, self.mission.progress.index, why
        )
        self._given_up.append((self.mission, self.mission.progress.index))
        self.mission.attempt_current(state.t_s, state.x_m, state.y_m, rejoin=True)
        self._save_record(state)
        self._log_status(state, force=True)

    def _decide(self, state: VehicleState, target: tuple[float, float]) -> None:
        """Ask B2 if due, then take what B2 sent: unless in real time, wait for the answer up to
        the deadline (in lockstep: the stall limit, or until the connection drops); in real time,
        only what is already here (the vehicle hovers meanwhile)."""
        decisions = self.decisions
        if not decisions.ask(state, target, lambda: self.phases.leg_safety_m(state.x_m, state.y_m)):
            return
        self._b2_moved(state)
        disconnects = self.link.counters.disconnects
        while True:
            now = self.wall_ns()
            if decisions.expired(now):
                decisions.expire(now)
                return
            if self.lockstep and self.link.counters.disconnects != disconnects:
                decisions.lost()
                return
            wait_s = 0.0
            if not self.config.realtime:
                wait_s = decisions.remaining_s(now)
                if self.lockstep:
                    # In slices: the stall limit is seconds long, and SIGTERM and the watchdog
                    # must not wait for it.
                    wait_s = min(wait_s, self.config.control_period_s)
            reply = self._handle(self.link.receive(wait_s), state)
            if reply is not None:
                decisions.answered(reply, state)
                self._escape_blocked(reply, state)
                self._pass_blocked(reply, state)
                return
            if self.config.realtime or self.stop.is_set() or decisions.pending is None:
                return
            self._watchdog(self.wall_ns())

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

    def _escape_blocked(self, reply: Heading, state: VehicleState) -> None:
        """Dead ends (:class:`controller_b1.phases.Phases`): escaping inside r_rs, where B2 can
        only say "blocked", B1 steps along its own path."""
        self.phases.note_answer(reply.heading_deg is None, state.x_m, state.y_m, state.t_s)
        self.mission = self.phases.active
        if reply.heading_deg is None and self.phases.escaping:
            step = self.phases.escape_heading(state.x_m, state.y_m)
            if step is not None:
                self.pilot.step_on_own(step.heading_deg, state, step.reach_m, step.length_m)

    def _pass_blocked(self, reply: Heading, state: VehicleState) -> None:
        """B2 found no way towards the leg's own target: where an obstacle sits on the leg
        just ahead, the target jumps past it (:meth:`Mission.pass_obstacle`), and the planned
        detour leads round it."""
        if reply.heading_deg is not None or self.phases.escaping:
            return
        detour = self._detour
        if detour is not None and detour.routing:
            return  # the target is a route's corner, not a point on the leg
        past = self.mission.pass_obstacle(state.t_s, state.x_m, state.y_m)
        if past is not None:
            log.info(
                "%sno way along the leg at t_s=%.1f: its target jumps past the obstacle on it, "
                "%.1f m along",
                self.phases.prefix,
                state.t_s,
                past,
            )

    def _near_obstacle(self, state: VehicleState) -> bool:
        """Guarded motion (:mod:`controller_b1.pilot`): moving within ``guard_radius_m``."""
        radius = self.config.motion.guard_radius_m
        if radius <= 0.0 or self.pilot.mode not in (Mode.CRUISE, Mode.SURVEY, Mode.AVOID):
            return False
        return self.mission.echoes.confirmed_within(state.x_m, state.y_m, radius)

    def _unseen_ahead(self, state: VehicleState, target: tuple[float, float]) -> bool:
        """Cruising, avoiding or surveying on an area mission: whether the corridor ahead has a
        cell no ping has crossed (``SweepConfig.look_corridor_m``, on the coverage map)."""
        sweep = self.config.sweep
        if self.revisits is None or sweep.look_corridor_m <= 0.0:
            return False
        if self.pilot.mode == Mode.AVOID:
            return self._unseen_beside(state, self.pilot.desired_deg)
        if self.pilot.mode == Mode.SURVEY:
            # A moving survey; a look under way reads no report, so it costs no scan.
            if self.pilot.looking:
                return False
            return self._unseen_beside(state, bearing_deg(state.x_m, state.y_m, *target))
        if self.pilot.mode != Mode.CRUISE:
            return False
        course = bearing_deg(state.x_m, state.y_m, *target)
        far = corridor_far_m(distance_m(state.x_m, state.y_m, *target), sweep.look_corridor_m)
        if far < LOOK_CORRIDOR_NEAR_M:
            return False
        half_width = self.backend.vehicle.radius_m + sweep.look_corridor_side_m
        unseen = self.revisits.map.unseen_ahead(
            state.x_m,
            state.y_m,
            course,
            LOOK_CORRIDOR_NEAR_M,
            far,
            half_width,
            self._corridor_confirmed,
        )
        return unseen is not None or self._forgotten_ahead(state, course, far, half_width)

    def _echo_confirmed(self, index: int) -> bool:
        """Whether an echo cell of the coverage map holds an echo the mission's echo map has
        confirmed (:class:`controller_b1.echoes.EchoMap`, the guard's and the waypoints' rule).
        One that is not needs a look: on an unseen `traps` world the corridor checks let two
        echoes heard once each, 1500 s apart, off a C's thin arm stand for the arm, and the
        avoidance, which acts on confirmed echoes only, passed it 0.08 m away and then touched
        it, on a heading whose look (+-40 deg) had not reached it 1.4 m to the side. An exact
        ray meets a thin arm rarely; a cone hears it ping after ping, while its single echoes
        are mostly spurious returns and arcs placed beside a face: under the realistic cone,
        looking at each of them cost 39 % more mission time over 30 worlds, and the changed
        tracks came 0.21 m from an obstacle (1.24 m without)."""
        assert self.revisits is not None
        cmap = self.revisits.map
        points = cmap.echo_points.get(index) or [cmap.centre_of(index)]
        confirmed = self.mission.echoes.confirmed
        return any(confirmed(x, y) for x, y in points)

    def _unseen_beside(self, state: VehicleState, desired: float | None) -> bool:
        """Avoiding (along B2's heading) or surveying on (along the course) on an area mission:
        whether the corridor along ``desired``, from the hull's edge on, has a cell no ping has
        crossed. A look is then made wide enough to take it in. VFH+ counts water no ping has
        crossed as free, and each guarded answer may turn the vehicle a little further towards
        its target. In one case the turns took the vehicle onto a heading no sweep had spanned,
        past a wall's end that lay 50-60 deg off the heading, 1.2-2 m away, and so beyond the
        3 m at which the cruising corridor begins. It passed the wall's end 0.17 m away. A
        moving survey's +-14 deg fan passed a corner 27 deg off its curving course 0.18 m away.

        A confirmed echo there that B2's grid has dropped calls the look too
        (:meth:`_forgotten_ahead`): the corridor checks leave confirmed echoes to the
        avoidance, and VFH+ cannot avoid what its grid no longer holds. On an unseen `corners`
        world the vehicle hovered 1.6 m from a triangle's apex it had confirmed 2,400 s
        before, out of B2's window since; B2 answered a heading 18 deg off it, and the vehicle
        touched it."""
        if desired is None or self.revisits is None:
            return False
        sweep = self.config.sweep
        radius = self.backend.vehicle.radius_m
        side = radius + sweep.look_corridor_side_m
        found = self.revisits.map.unseen_in_corridor(
            state.x_m,
            state.y_m,
            desired,
            radius,
            sweep.look_corridor_m,
            side,
            self._corridor_confirmed,
        )
        if found is None:
            return self._forgotten_ahead(state, desired, sweep.look_corridor_m, side)
        widest = found[1] + FORGOTTEN_LOOK_MARGIN_DEG
        self.pilot.look_half_width_deg = min(widest, FORGOTTEN_MAX_OFF_DEG)
        return True

    def _forgotten_ahead(
        self, state: VehicleState, course: float, far_m: float, half_width_m: float
    ) -> bool:
        """Whether the corridor ahead holds a confirmed echo B2's grid has dropped: B2's window
        (:mod:`controller_b1.b2window`) left it behind since its last echo, or, with
        ``SweepConfig.look_passed_echoes``, the course passes it closer than r_rs, which VFH+
        never answers past a cell its grid holds (:meth:`EchoMap.forgotten_ahead` with
        ``passed``). It is looked at once (the look's fan widens to take it in), then counts
        as seen until its next echo, so water where a drifted estimate put an obstacle costs
        one look, not one a metre."""
        echoes = self.mission.echoes
        # Escaping, B1 steps along its own path within r_rs, where B2 can only say "blocked";
        # a corridor as wide as r_rs may hold cells VFH+ passes by design.
        passed = (
            self._look_passed
            and not self.phases.escaping
            and half_width_m < self.mission.clearance_m
        )
        forgotten = echoes.forgotten_ahead(
            state.x_m, state.y_m, course, far_m, half_width_m, FORGOTTEN_MAX_OFF_DEG, passed
        )
        if not forgotten:
            return False
        echoes.mark_seen([cell for cell, _ in forgotten])
        # The look must take them in from where the vehicle comes to a stop, a little nearer.
        widest = max(off for _, off in forgotten) + FORGOTTEN_LOOK_MARGIN_DEG
        self.pilot.look_half_width_deg = min(widest, FORGOTTEN_MAX_OFF_DEG)
        log.debug(
            "look +-%.0f deg: %d confirmed echo cells in the corridor ahead are gone from "
            "B2's grid or were not looked at since their last echo",
            self.pilot.look_half_width_deg,
            len(forgotten),
        )
        return True

    def _b2_moved(self, state: VehicleState) -> None:
        """B2 re-centres its grid on this pose (a RANGES or a DECIDE went out from it): follow
        its window, and forget the confirmed echoes of the strips that left it. A new session
        (a WELCOME not seen before) starts B2's grid empty."""
        welcome = self.link.welcome
        if welcome is None:
            return
        if welcome is not self._b2_welcome:
            self._b2_welcome = welcome
            cell_m = welcome.params.get("cell_m", 0.0)
            cells = int(welcome.params.get("grid_cells", 0))
            self.b2_window = B2Window(cell_m, cells) if cell_m > 0.0 and cells > 0 else None
            self.mission.echoes.forget_all()
        if self.b2_window is not None:
            for rect in self.b2_window.move(state.x_m, state.y_m):
                self.mission.echoes.forget_within(*rect)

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
        # In real time an answer usually lands between steps: it is flown from here. In lockstep
        # the DECIDE was settled within its own step, so nothing fresh can be waiting.
        reply = self._handle(self.link.receive(0.0), state)
        if reply is not None:
            self.decisions.answered(reply, state)
        self._keep_session(now)
        self._advance_mission(state)
        target = self._target(state)
        self.pilot.guarded = self._near_obstacle(state)
        self.pilot.look_half_width_deg = 0.0
        self.pilot.unseen_ahead = self._unseen_ahead(state, target)
        wants_ping = self._command(state, target)
        self.backend.advance(period)
        if self.pilot.mode == Mode.HOLD:
            self.mission.pause(period)
        state = self.backend.vehicle.state()
        if self.revisits and self._started:
            self.revisits.track(state.x_m, state.y_m)
        if wants_ping and self._started and self.pilot.mode not in (Mode.HOLD, Mode.DONE):
            self._ping(state, target)
        if self.pilot.decision_wanted:
            self._decide(state, target)
        self._log_mode(state)
        steered = self.pilot.mode in (Mode.CRUISE, Mode.SURVEY, Mode.AVOID)
        desired = self.pilot.desired_deg if steered else None
        self.telemetry.step(
            state.t_s, state.x_m, state.y_m, state.heading_deg, self.pilot.mode.value, desired
        )
        self.stats.steps += 1
        self._log_status(state)
        self._watchdog(self.wall_ns())

    def _await_session(self) -> None:
        """Lockstep: the first step waits for the session. Until B2's WELCOME the backend is not
        stepped and nothing is recorded, so a mission starts from the same state however long
        B2 takes to answer; meanwhile B1 says HELLO every ``hello_period_s``, diagnoses a CURVE
        handshake that does not complete, keeps the watchdog fed and honours the stop flag."""
        self.backend.vehicle.hold()
        state = self.backend.vehicle.state()
        while not self._started and not self.stop.is_set():
            self._keep_session(self.wall_ns())
            self._handle(self.link.receive(self.config.control_period_s), state)
            self._watchdog(self.wall_ns())
        if not self._started:
            log.warning(
                "stopped while waiting for B2 at %s: no WELCOME came, so the mission never "
                "started (no step flown)",
                self.link.endpoint,
            )

    def _paced(self) -> bool:
        """Whether this step waits out its control period on the wall clock: in real time, and
        whenever B1 waits for B2 (no session, or, in lockstep, holding for want of an answer),
        since unpaced holding would spin the simulated clock while B2 is away."""
        if self.config.realtime or not self.link.welcomed:
            return True
        return self.lockstep and self.pilot.mode == Mode.HOLD

    def run(self) -> int:
        period_ns = int(self.config.control_period_s * 1e9)
        cpu_start = time.process_time()
        wall_start = self.wall_ns()
        self.link.hello()
        self.session.last_hello_ns = wall_start
        # READY at once, before B2 answers (see the README: a B1 held back from "ready" would be
        # killed at TimeoutStartSec= while it is the process keeping the vehicle hovering).
        self.notifier.ready("holding until B2 answers")
        log.info(
            "READY mission=%s waypoints=%d connect=%s",
            self.spec.name,
            len(self.waypoints),
            self.link.endpoint,
        )
        try:
            if self.lockstep:
                self._await_session()
            tick = self.wall_ns()
            while not self.stop.is_set():
                if self.pilot.mode == Mode.DONE:
                    break
                self.step()
                if self._paced():
                    tick += period_ns
                    delay = (tick - self.wall_ns()) / 1e9
                    if delay > 0:
                        self.sleep(delay)
                    else:
                        tick = self.wall_ns()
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
        summary = mission_summary(
            scenario=self.scenario_name or self.spec.name,
            seed=self.seed,
            mission=self.main_mission,
            plan=self.plan,
            start_xy=self.start_xy,
            stats=self.stats,
            link=self.link.counters,
            welcome=self.link.welcome.params if self.link.welcome else {},
            resumed_at=self.resumed_at,
            t_s=state.t_s,
            cpu_s=cpu_s,
        )
        summary["fence_margin_m"] = self.config.mission.fence_margin_m
        revisits = self.phases.summary()
        if revisits is not None:
            summary["revisits"] = revisits
            summary["completed"] = summary["completed"] and self.mission.done
        return summary

    def install_signal_handlers(self) -> None:
        def on_signal(signum: int, frame: FrameType | None) -> None:
            log.info("signal %d: holding and stopping", signum)
            self.stop.set()

        signal.signal(signal.SIGTERM, on_signal)
        signal.signal(signal.SIGINT, on_signal)
