"""The pilot: sensing and avoidance as a state machine (paper section 2.3 and Algorithm 1). Pure:
time, pose, pings and B2's answers are arguments; it returns motion commands.

Modes (:class:`Mode`; their values appear in ``trajectory.csv``):

``cruise``   go to the guidance target at cruise speed, pinging along the heading.
``survey``   an echo inside the detection range: slow down and sweep the fan left and right while
             moving on, streaming every ping (the paper's steps 5-13, information gathered before
             avoidance triggers). A fan with no echo inside the detection range returns to cruise.
``sweep``    an echo inside the danger range: hover and complete the sweep, then ask B2 to DECIDE
             and hover until it answers.
``avoid``    move on B2's desired heading for ``avoid_step_m``, pinging on every step, then sweep
             and decide again. When B2 answers ``free`` (the target bearing itself is safe) and the
             ping along it shows nothing inside the danger range, the target is directly
             reachable: back to cruise. Where the loop reports water no ping has crossed in the
             corridor along the heading (:attr:`Pilot.unseen_ahead`), look first, then go on.
``blocked``  B2 found no free sector: hover, sweep the whole circle, and ask again. Never guess.

Two rules hold across the moving modes:

* **Confirm before acting.** The first echo inside the detection range while cruising or avoiding
  changes nothing by itself: the next ping goes along the same bearing, and only an echo from the
  same place (within ``confirm_radius_m``) starts a survey or a sweep. One spurious echo costs one
  ping (0.1 s, 8 cm at cruise speed), never a hover; a real obstacle inside the danger range is
  acted on one ping later. Avoiding, the confirming ping aims at the echo's point from where the
  vehicle now is, and an echo a survey fan met alone (no neighbour in the fan within
  ``confirm_radius_m``) is held the same way when a guarded answer cuts the fan short: B2's grid
  does not block a sector on one echo, by design, so an echo nothing confirms is an obstacle VFH+
  steers into. A rock met once at a fan's end, 5.1 m out and 10 deg left of the heading B2 then
  chose, was passed 0.12 m inside the hull.
* **Danger is judged along the leg.** An echo inside the danger range that lies beyond the
  current waypoint, at least r_rs from it (the loop tells :meth:`Pilot.observe` so), counts as
  detected, not danger: flying to the waypoint never takes the vehicle nearer to it than VFH+'s
  clearance. A waypoint 3.5 m short of a rock otherwise hovered the vehicle for a sweep after
  every second of its approach, 3 cm at a time, until the leg's budget ran out.
* **Guarded motion.** Near a confirmed obstacle (the loop sets :attr:`Pilot.guarded` from B1's
  echo map) the vehicle asks B2 for a decision on every control step while it moves, as Ulrich and
  Borenstein run VFH+ every cycle, instead of flying blind between two sweeps: cruising or
  surveying, an ``avoiding`` answer turns it onto VFH+'s heading; avoiding, each answer updates
  the heading.
  Without this the vehicle cuts past the corner it has just detoured round, on the straight line
  back to its lane, with the beam looking ahead and the corner beside it.
``hold``     the failsafe (set by the loop): no fresh answer; hover and ask again.
``done``     every waypoint reached or attempted; hover.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from enum import Enum

from controller_b1.drivers import Ping, VehicleState
from controller_b1.geo import bearing_deg, distance_m, signed_diff_deg, wrap_deg
from controller_b1.sounding import echo_point
from controller_b1.sweep import SweepConfig, classify, fan, full_circle, sweep_bearings
from protocol.tomlconf import field

log = logging.getLogger("auh-b1")

CONFIRM_AIM_DEG = 2.0
"""Avoiding, the confirming ping waits until the heading is this near the echo's bearing: at the
5 m danger range, 0.17 m to the side of the point, within the 1 m it must return from."""
LOOK_STOPPED_MPS = 0.05
"""A look starts turning once the surge speed is below this: at 5 cm/s and slowing, the hull
drifts a few centimetres while it turns onto the fan's first bearing."""
LOOK_AGAIN_SLACK_DEG = 15.0
"""Within a metre of the last look, the corridor ahead calls another only when the fan it wants
reaches more than this beyond the last look's: the loop widens a look 15 deg beyond the cells it
must take in, and B2's heading moves a few degrees from one answer to the next."""

DRIFT_BEARING_M = 0.05
"""The least move from ``Pilot._drift_from`` whose bearing a ping is compared with: below it
the bearing is the estimate's noise."""


class Mode(str, Enum):
    """The pilot's modes (see the module docstring). Where a mode becomes text (``trajectory.csv``,
    log lines) write its ``.value``: ``str()`` of a member is ``Mode.CRUISE``, and ``format()``
    of one changed from the value to that in Python 3.12."""

    CRUISE = "cruise"
    SURVEY = "survey"
    SWEEP = "sweep"
    AVOID = "avoid"
    BLOCKED = "blocked"
    HOLD = "hold"
    DONE = "done"


@dataclass(frozen=True)
class MotionConfig:
    cruise_speed_mps: float = field(0.8, min=0.01, max=5.0)
    """Table 1 "velocity"."""
    survey_speed_mps: float = field(0.3, min=0.0, max=5.0)
    """Our choice: the paper says only that the vehicle "slows down" once it detects an obstacle."""
    avoid_speed_mps: float = field(0.4, min=0.01, max=5.0)
    """Our choice: speed on a VFH+ heading between two decisions."""
    avoid_step_m: float = field(2.0, min=0.1, max=50.0)
    """Our choice: distance flown on one VFH+ heading before the next sweep and decision (the
    paper decides once per simulation step, about a metre)."""
    brake_decel_mps2: float = field(0.1, min=0.01, max=10.0)
    """Our choice: planned deceleration into a waypoint, so lanes end where they are planned."""
    turn_in_place_deg: float = field(30.0, min=1.0, max=180.0)
    """Our choice: with a larger heading error the vehicle hovers and turns on the spot first."""
    cruise_weave_deg: float = field(9.0, min=0.0, max=45.0)
    """Our addition to the paper: while cruising the heading weaves up to this far either side
    of the course, one ``cruise_weave_step_deg`` per ping, so the single beam also samples the
    vehicle's own 2 m wide corridor. Pinging straight ahead only (0 here, the paper's rule)
    misses a rock whose edge grazes the vehicle's side: the beam at +-9 deg sees 1 m to the side
    from 6.4 m away, before the danger range. The path lengthens by under 1 %."""
    cruise_weave_step_deg: float = field(3.0, min=0.1, max=45.0)
    """Weave step per ping (3 deg per 0.1 s stays inside a 30 deg/s yaw-rate limit)."""
    cruise_weave_tolerance_deg: float = field(1.5, min=0.0, max=45.0)
    """The weave moves on to its next step only once a ping finds the heading within this of
    the step commanded: a lagging heading hold then weaves as slowly as it can follow, instead
    of averaging a fast weave away. A hold with a 1 s time constant follows +-9 deg at 3 deg
    per ping to +-0.8 deg; with this rule to +-8.2 deg. An exact autopilot lands on every step,
    so it weaves as before. 0: one step per ping whatever the heading."""
    confirm_radius_m: float = field(1.0, min=0.0, max=10.0)
    """An echo is acted on once a second ping puts an echo within this distance of the first
    (0: act on every echo at once, the paper's rule). 1 m: a 3 deg weave step moves the beam by
    0.8 m at the 15 m detection range."""
    guard_radius_m: float = field(7.0, min=0.0, max=100.0)
    """Guarded motion (a decision every ``guard_period_s`` while moving) when a confirmed obstacle
    lies within this distance: r_rs (3 m) plus the 2 m avoid step plus 2 m to spare, so a
    corner the vehicle passes stays inside every decision's reach. 0: off."""
    guard_period_s: float = field(0.3, min=0.0, max=10.0)
    """How often guarded motion decides: 0.3 s is 24 cm at cruise speed and 12 cm at avoid
    speed, small against the 2 m safety distance, at a third of B1's cost of deciding on every
    0.1 s step."""


@dataclass(frozen=True)
class Command:
    """What the pilot wants this step: surge speed and heading, and whether to ping now."""

    speed_mps: float
    heading_deg: float | None
    ping: bool


class Pilot:
    """One instance per mission. Feed it with :meth:`command` (before the step),
    :meth:`observe` (after each ping), and :meth:`on_answer` / :meth:`on_hold` from the loop."""

    def __init__(
        self, motion: MotionConfig, sweep: SweepConfig, beam_width_deg: float = 0.0
    ) -> None:
        self.motion = motion
        self.sweep = sweep
        # The steps each kind of fan is pinged at under this sounder's beam
        # (``SweepConfig.beam_step_fraction``): Table 1's own for an exact ray.
        self._step_deg = sweep.fan_step_deg(sweep.angle_step_deg, beam_width_deg)
        self._look_step_deg = sweep.fan_step_deg(sweep.look_step_deg, beam_width_deg)
        self._blocked_step_deg = sweep.fan_step_deg(sweep.blocked_step_deg, beam_width_deg)
        self.mode: Mode = Mode.HOLD
        self.desired_deg: float | None = None
        self.travel_deg = 0.0
        """The heading to tell B2 in DECIDE: where the vehicle was going before it swept."""
        self.decision_wanted = False
        self.episode = 0
        self.episode_decisions = 0
        self._bearings: tuple[float, ...] = ()
        self._index = 0
        self._fan_saw_echo = False
        self._fan_center = 0.0
        self._weave_index = 0
        self._weave_aim_deg: float | None = None
        self._looking = False
        """The survey under way is a look before setting off (hovering), not an echo's."""
        self._looked_at: tuple[float, float, float, float] | None = None
        """Where the last look was made from, its course and its half width (degrees)."""
        self._look_hold_deg = 0.0
        """The heading a look holds while the vehicle comes to a stop."""
        self._avoid_from: tuple[float, float] = (0.0, 0.0)
        self._answer_free = False
        self._own_step: tuple[float, float] | None = None
        """The avoid step under way is B1's own (:meth:`step_on_own`): its reach (only an echo
        nearer than this is danger to it) and its checked length, metres; None for B2's."""
        self._hold_reason = "waiting for B2"
        self.guarded = False
        """Set by the loop every step: a confirmed obstacle is near (see the module docstring)."""
        self.unseen_ahead = False
        """Set by the loop every cruising step: part of the corridor ahead has never been in the
        beam (``SweepConfig.look_corridor_m``), or holds an echo B2 may have forgotten."""
        self.look_half_width_deg = 0.0
        """Set by the loop with ``unseen_ahead``: how far either side of the course the look
        must reach to take in that echo (0: the look fan's own half width)."""
        self._confirm: tuple[float, float] | None = None
        self._confirm_deg = 0.0
        self._look_then_avoid = False
        """The look under way was made while avoiding: B2's heading is flown after it."""
        self._fan_last_echo: tuple[float, float] | None = None
        """The last echo point of the fan under way (None: its last ping met nothing)."""
        self._guarded_at_s = -math.inf
        self._aim_key: tuple[Mode, int, float] | None = None
        self._aim_started_s = 0.0
        self._lead = 0
        self._approached = False
        self._drift_from: tuple[float, float] | None = None
        """Where the estimate was when a ping last looked the way it has moved since (see
        ``SweepConfig.drift_look_m``)."""
        self._at = (0.0, 0.0)
        """The estimate at the last :meth:`command` or :meth:`observe`."""

    # --- mode changes -----------------------------------------------------------------------

    def start(self) -> None:
        """Leave the initial hold (B2 has welcomed us): cruise."""
        self._set_cruise()

    def _set_cruise(self) -> None:
        self._confirm = None
        self._looking = False
        self._look_then_avoid = False
        self.mode = Mode.CRUISE
        self.desired_deg = None
        self.decision_wanted = False

    def _start_sweep(
        self, mode: Mode, bearings: tuple[float, ...], travel_deg: float | None = None
    ) -> None:
        if travel_deg is not None:
            self.travel_deg = travel_deg
        if self.mode in (Mode.CRUISE, Mode.SURVEY):
            self.episode += 1
            self.episode_decisions = 0
        self.mode = mode
        self._bearings = bearings + self._drift_fan(bearings)
        self._index = 0
        self.decision_wanted = False
        self._looking = False
        # The sweep's own pings, and B2's decision on them, judge what is there now.
        self._confirm = None
        self._look_then_avoid = False

    def _drift_fan(self, bearings: tuple[float, ...]) -> tuple[float, ...]:
        """A sweep's extra fan along the drift: the way the estimate has moved since a ping last
        looked that way, once that is ``drift_look_m`` or more, unless one of the sweep's own
        bearings already looks that way. The danger fan's width: the drift's corridor, as wide
        as the hull, is taken in 1 m aside from 1 m out."""
        start, limit = self._drift_from, self.sweep.drift_look_m
        if start is None or limit <= 0.0:
            return ()
        moved = distance_m(*start, *self._at)
        if moved < limit:
            return ()
        drift = bearing_deg(*start, *self._at)
        tolerance = self.sweep.half_width_deg
        if any(abs(signed_diff_deg(b, drift)) <= tolerance for b in bearings):
            return ()
        log.info(
            "drift look: the estimate moved %.1f m towards %.0f deg since a ping looked that way",
            moved,
            drift,
        )
        return fan(drift, self.sweep.danger_half_width_deg, self._step_deg)

    def _note_drift(self, ping: Ping, state: VehicleState) -> None:
        """After each ping: it looked the way the vehicle has moved since ``_drift_from`` (within
        ``half_width_deg``), or the vehicle has not moved (a bearing needs 5 cm), and the drift
        starts again from here. Nothing to keep with the drift look off."""
        if self.sweep.drift_look_m <= 0.0:
            return
        here = (state.x_m, state.y_m)
        start = self._drift_from
        if start is None or distance_m(*start, *here) < DRIFT_BEARING_M:
            self._drift_from = start or here
            return
        moved = bearing_deg(*start, *here)
        if abs(signed_diff_deg(ping.bearing_deg, moved)) <= self.sweep.half_width_deg:
            self._drift_from = here

    def _sweep_bearings(
        self, heading_deg: float, course_deg: float, echo_deg: float | None = None
    ) -> tuple[float, ...]:
        return sweep_bearings(heading_deg, course_deg, self.sweep, self._step_deg, echo_deg)

    def restart_sweep(self, state: VehicleState, target: tuple[float, float]) -> None:
        """Sweep again before the next decision (e.g. B2 restarted and lost its grid)."""
        course = bearing_deg(state.x_m, state.y_m, *target)
        heading = self._travel_now(state)
        self._start_sweep(Mode.SWEEP, self._sweep_bearings(heading, course), heading)

    def _travel_now(self, state: VehicleState) -> float:
        """The direction the vehicle is travelling in: B2's heading while avoiding, else the
        body heading (a sweep turns the body, so the heading at the end of one is not it)."""
        if self.mode == Mode.AVOID and self.desired_deg is not None:
            return self.desired_deg
        if self.mode == Mode.SURVEY:
            return self._fan_center
        return state.heading_deg

    def on_hold(self, reason: str) -> None:
        """The failsafe fired (no fresh HEADING), or B2 is gone: hover until answered."""
        if self.mode != Mode.DONE:
            self.mode = Mode.HOLD
            self._hold_reason = reason

    def finish(self) -> None:
        self.mode = Mode.DONE
        self.desired_deg = None
        self.decision_wanted = False

    def on_answer(self, heading_deg: float | None, b2_mode: str, state: VehicleState) -> None:
        """B2's fresh answer to the latest DECIDE (``b2_mode``: the HEADING's free, avoiding or
        blocked, not a pilot mode)."""
        self._own_step = None
        self.decision_wanted = False
        self.episode_decisions += 1
        if heading_deg is None:
            self.desired_deg = None
            self._start_sweep(
                Mode.BLOCKED, full_circle(state.heading_deg, self.sweep, self._blocked_step_deg)
            )
            return
        if self.mode in (Mode.CRUISE, Mode.SURVEY):
            # A guarded decision while cruising or surveying: a free target bearing changes
            # nothing.
            if b2_mode == "free" or self._looking:
                return  # (an answer asked for before a look began waits for the look's end)
            self.episode += 1
            self.episode_decisions = 1
            if self._should_look(state, heading_deg):
                # No sweep came before this answer, so the beam may never have been along it:
                # look first, as before setting off on a new course. Turning straight onto a
                # heading 80 deg off, a guarded answer took the vehicle past a wall's end that
                # no ping had reached, 0.18 m from it.
                self._start_look(state, heading_deg)
                return
        elif self.mode == Mode.AVOID:
            # A guarded decision mid-step: steer by it, and finish the step from where it began.
            self.desired_deg = heading_deg
            self._answer_free = b2_mode == "free"
            return
        self.mode = Mode.AVOID
        self.desired_deg = heading_deg
        self._answer_free = b2_mode == "free"
        self._avoid_from = (state.x_m, state.y_m)

    def step_on_own(
        self, heading_deg: float, state: VehicleState, reach_m: float, length_m: float
    ) -> None:
        """B2 answered "blocked" and B1 steps on its own path instead (an escape inside r_rs,
        :meth:`controller_b1.phases.Phases.escape_heading`, which has checked ``length_m`` of
        the step against every confirmed echo): an avoid step of ``length_m`` (not
        ``avoid_step_m``) on ``heading_deg`` in which only an echo within ``reach_m`` is danger.
        The vehicle lies within r_rs of an obstacle by then, so the ping ahead often meets one
        inside the danger range; each such ping restarted a sweep whose decision was "blocked"
        again, and the vehicle moved millimetres a minute towards an escape waypoint 0.85 m off
        (ideal ``mixed`` 68: 1,600 s). Flown for the whole 2 m of an avoid step, a step checked
        for its first 0.5 m passed a corner at 0.71 m (ideal ``corners`` 33)."""
        self.on_answer(heading_deg, "avoiding", state)
        self._own_step = (reach_m, length_m)

    # --- per step ----------------------------------------------------------------------------

    def command(self, state: VehicleState, target: tuple[float, float], near_m: float) -> Command:
        """The command for this step. ``near_m``: distance to the current waypoint (for braking
        into it)."""
        self._at = (state.x_m, state.y_m)
        if self._drift_from is None:
            self._drift_from = self._at
        if self.mode in (Mode.HOLD, Mode.DONE):
            return Command(0.0, None, False)
        if self.mode in (Mode.SWEEP, Mode.BLOCKED, Mode.SURVEY):
            if self.decision_wanted:
                return Command(0.0, None, False)
            aim = self._bearings[self._index]
            speed = 0.0
            if self.mode == Mode.SURVEY:
                speed = 0.0
                course = bearing_deg(state.x_m, state.y_m, *target)
                if not self._looking and self._should_look_unseen(state, course):
                    # Moving on, the corridor along the course holds water no ping has crossed
                    # (the fan spans only +-14 deg of it): look first, as avoiding does.
                    self._start_look(state, course)
                    return self.command(state, target, near_m)
                if not self._looking:
                    # Surveying moves too (at survey speed), often along the obstacle it saw.
                    # A look hovers, and a guarded answer must not cut it short.
                    self._guard(course, state.t_s)
                    if self._on_course(aim, course):
                        speed = self._speed(state, aim, self.motion.survey_speed_mps, near_m)
                elif state.speed_mps > LOOK_STOPPED_MPS:
                    # A look hovers: it turns only once the vehicle has stopped, since turning
                    # a coasting hull sends it sideways, towards what it stopped to look past.
                    return Command(0.0, self._look_hold_deg, False)
                else:
                    # Hovering, a look turns through its fan as a hovering sweep does: with a
                    # lead, pinging each bearing as the heading passes it.
                    return Command(0.0, self._lead_bearing(), self._sweep_aimed(state, aim))
                return Command(speed, aim, self._sweep_aimed(state, aim))
            aimed = self._sweep_aimed(state, aim)
            return Command(0.0, self._lead_bearing(), aimed)
        if self.mode == Mode.AVOID:
            assert self.desired_deg is not None
            travelled = distance_m(*self._avoid_from, state.x_m, state.y_m)
            own = self._own_step
            if travelled >= (self.motion.avoid_step_m if own is None else own[1]):
                self.restart_sweep(state, target)
                return self.command(state, target, near_m)
            if self._should_look_unseen(state, self.desired_deg):
                # The corridor along B2's heading holds water no ping has crossed: look along
                # it, then fly it (the loop widens the look to take that water in).
                self._start_look(state, self.desired_deg)
                self._look_then_avoid = True
                return self.command(state, target, near_m)
            self._guard(self.desired_deg, state.t_s)
            confirm_aim = self._confirm_aim(state)
            if confirm_aim is not None:
                # Ping the unconfirmed echo's point once aimed at it (a ping on the way would
                # refute or replace it with another bearing's return).
                speed = self._speed(state, confirm_aim, self.motion.avoid_speed_mps, math.inf)
                aimed = abs(signed_diff_deg(confirm_aim, state.heading_deg)) <= CONFIRM_AIM_DEG
                return Command(speed, confirm_aim, aimed)
            speed = self._speed(state, self.desired_deg, self.motion.avoid_speed_mps, math.inf)
            # Ping on every step, also while turning onto the heading: each ping reaches B2's
            # grid before the vehicle sets off. Pinging only once aimed (within 0.5 deg) left
            # a lagging autopilot, chasing a guarded heading that moves by tenths of a degree
            # every 0.3 s, pinging on one step in seven, blind along the way it was going.
            return Command(speed, self.desired_deg, True)
        course = bearing_deg(state.x_m, state.y_m, *target)
        if self._confirm is None and (
            self._should_look(state, course) or self._should_look_unseen(state, course)
        ):
            self._start_look(state, course)
            return self.command(state, target, near_m)
        self.desired_deg = course
        self._guard(course, state.t_s)
        if self._confirm is not None:
            aim = self._confirm_deg
        else:
            aim = wrap_deg(course + self._weave_offset())
            self._weave_aim_deg = aim
        speed = self._speed(state, aim, self.motion.cruise_speed_mps, near_m)
        return Command(speed, aim, True)

    def _should_look(self, state: VehicleState, course: float) -> bool:
        """Whether to look before setting off on ``course``: it lies beyond the turn-in-place
        angle, and this course was not just looked along from here (within 1 m)."""
        if self.sweep.look_half_width_deg <= 0.0:
            return False
        turn = self.motion.turn_in_place_deg
        if abs(signed_diff_deg(course, state.heading_deg)) <= turn:
            return False
        last = self._looked_at
        if last is not None and distance_m(last[0], last[1], state.x_m, state.y_m) <= 1.0:
            return abs(signed_diff_deg(course, last[2])) > turn
        return True

    def _should_look_unseen(self, state: VehicleState, course: float) -> bool:
        """Whether to look along ``course`` because the corridor ahead has a cell that needs a
        look (:attr:`unseen_ahead`): not again within 1 m of the last look, so a cell no ping
        can reach (a dropout, a shadow) costs one look a metre at most, unless this look must
        reach beyond the last one's fan. A guarded answer's look (+-40 deg) once stood for the
        wider one the corridor along its heading wanted, and the vehicle set off on it past a
        C's arm 50 deg off the heading, 1.4 m away."""
        if not self.unseen_ahead or self.sweep.look_half_width_deg <= 0.0:
            return False
        last = self._looked_at
        if last is None or distance_m(last[0], last[1], state.x_m, state.y_m) > 1.0:
            return True
        wanted = max(self.sweep.look_half_width_deg, self.look_half_width_deg)
        reach = abs(signed_diff_deg(course, last[2])) + wanted
        return reach > last[3] + LOOK_AGAIN_SLACK_DEG

    def _start_look(self, state: VehicleState, course: float) -> None:
        """Hover and ping the look fan round ``course``, from the end nearer the heading."""
        half_width = max(self.sweep.look_half_width_deg, self.look_half_width_deg)
        bearings = fan(course, half_width, self._look_step_deg)
        if signed_diff_deg(state.heading_deg, course) > 0.0:
            bearings = bearings[::-1]
        self._looked_at = (state.x_m, state.y_m, course, half_width)
        self._look_hold_deg = state.heading_deg
        self.mode = Mode.SURVEY
        self._bearings = bearings
        self._index = 0
        self.decision_wanted = False
        self._fan_saw_echo = False
        self._fan_last_echo = None
        self._fan_center = course
        self._looking = True

    def _guard(self, travel_deg: float, t_s: float) -> None:
        """Guarded motion: ask for a decision when one is due (the loop sends it unless one is
        in flight), telling B2 the direction the vehicle is travelling in."""
        if self.guarded and t_s - self._guarded_at_s >= self.motion.guard_period_s - 1e-9:
            self._guarded_at_s = t_s
            self.travel_deg = travel_deg
            self.decision_wanted = True

    def _confirmed(self, ping: Ping, state: VehicleState, kind: str) -> bool:
        """Whether an echo of ``kind`` may be acted on (see "confirm before acting"). The first
        echo is held as a candidate and the next ping aims along its bearing; an echo within
        ``confirm_radius_m`` of the candidate confirms it, anything else replaces or drops it."""
        radius = self.motion.confirm_radius_m
        if radius <= 0.0:
            return True
        point = echo_point(state.x_m, state.y_m, ping)
        if kind not in ("danger", "detected") or point is None:
            self._confirm = None
            return False
        candidate = self._confirm
        if candidate is not None and distance_m(*candidate, *point) <= radius:
            self._confirm = None
            return True
        self._confirm = point
        self._confirm_deg = ping.bearing_deg
        return False

    def _confirm_aim(self, state: VehicleState) -> float | None:
        """Avoiding: the bearing from here to the echo waiting for confirmation, or None (none
        waits, or it has fallen behind the travel heading or beyond the detection range, where
        going on cannot bring the vehicle onto it before a sweep looks again)."""
        candidate = self._confirm
        if candidate is None or self.desired_deg is None:
            return None
        aim = bearing_deg(state.x_m, state.y_m, *candidate)
        behind = abs(signed_diff_deg(aim, self.desired_deg)) > 90.0
        if behind or distance_m(state.x_m, state.y_m, *candidate) > self.sweep.detection_range_m:
            self._confirm = None
            return None
        return aim

    def _hold_fan_echo(self, ping: Ping, state: VehicleState) -> None:
        """A survey fan's ping: an echo with no neighbour in the fan within ``confirm_radius_m``
        waits for confirmation (see "confirm before acting"); one with a neighbour is confirmed
        by it."""
        point = echo_point(state.x_m, state.y_m, ping)
        last, self._fan_last_echo = self._fan_last_echo, point
        if point is None:
            return
        radius = self.motion.confirm_radius_m
        alone = last is None or distance_m(*last, *point) > radius
        if radius > 0.0 and alone:
            self._confirm, self._confirm_deg = point, ping.bearing_deg
        elif self._confirm is not None and distance_m(*self._confirm, *point) <= radius:
            self._confirm = None

    def _weave_offset(self) -> float:
        """A triangle wave over [-weave, +weave] in weave steps, advanced once per ping."""
        amplitude, step = self.motion.cruise_weave_deg, self.motion.cruise_weave_step_deg
        if amplitude <= 0.0:
            return 0.0
        quarter = max(1, round(amplitude / step))
        phase = self._weave_index % (4 * quarter)
        if phase <= quarter:
            return phase * step
        if phase <= 3 * quarter:
            return (2 * quarter - phase) * step
        return (phase - 4 * quarter) * step

    def _advance_weave(self, state: VehicleState) -> None:
        """After a cruising ping: the next weave step, once the heading has reached this one
        (``cruise_weave_tolerance_deg``)."""
        tolerance = self.motion.cruise_weave_tolerance_deg
        aim = self._weave_aim_deg
        lagging = aim is not None and abs(signed_diff_deg(state.heading_deg, aim)) > tolerance
        if tolerance > 0.0 and lagging:
            return
        self._weave_index += 1

    def observe(
        self,
        ping: Ping | None,
        state: VehicleState,
        target: tuple[float, float],
        beyond_leg: bool = False,
    ) -> None:
        """Update the mode from one ping (None: a dropout, which tells nothing, so a sweep aims
        at the same bearing again). ``beyond_leg``: its echo lies beyond the current waypoint,
        at least r_rs from it (see "danger is judged along the leg")."""
        if ping is None or self.mode in (Mode.HOLD, Mode.DONE):
            return
        self._at = (state.x_m, state.y_m)
        self._note_drift(ping, state)
        kind = classify(ping.range_m, self.sweep)
        own = self._own_step
        if kind == "danger" and self.mode == Mode.AVOID and own is not None:
            assert ping.range_m is not None  # (danger is an echo)
            if ping.range_m >= own[0]:
                kind = "detected"
        if kind == "danger" and beyond_leg and (self.mode != Mode.AVOID or self._answer_free):
            # (Avoiding on B2's own heading, the vehicle is off the straight line to the
            # waypoint, and the echo keeps its meaning.)
            kind = "detected"
        course = bearing_deg(state.x_m, state.y_m, *target)
        if self.mode in (Mode.SWEEP, Mode.BLOCKED):
            self._adapt_lead(state)
            self._next_bearing(state, target)
            return
        if self.mode == Mode.AVOID and self._confirm is None and self._off_travel(ping):
            return
        if self.mode in (Mode.CRUISE, Mode.AVOID) and not self._confirmed(ping, state, kind):
            if self._confirm is None and self.mode == Mode.CRUISE:
                self._advance_weave(state)
            free = self.mode == Mode.AVOID and self._answer_free and kind != "danger"
            if free and self._aimed(state, self.desired_deg or 0.0):
                self._set_cruise()
            return
        if kind == "danger":
            heading = self._travel_now(state)
            bearings = self._sweep_bearings(heading, course, ping.bearing_deg)
            self._start_sweep(Mode.SWEEP, bearings, heading)
            return
        if self.mode == Mode.SURVEY:
            self._fan_saw_echo |= kind == "detected"
            self._hold_fan_echo(ping, state)
            if self._looking:
                self._adapt_lead(state)
            self._next_bearing(state, target)
            return
        if self.mode == Mode.AVOID:
            if self._answer_free and self._aimed(state, self.desired_deg or 0.0):
                self._set_cruise()
            return
        self._advance_weave(state)
        if kind == "detected":  # cruising
            self.mode = Mode.SURVEY
            self.decision_wanted = False
            # The fan must see the obstacle itself: one stray echo costs one fan, no more.
            self._fan_saw_echo = False
            self._fan_last_echo = None
            self._fan_center = course
            self._bearings = fan(course, self.sweep.half_width_deg, self._step_deg)
            self._index = 0

    def _off_travel(self, ping: Ping) -> bool:
        """Whether an avoiding ping looks too far off B2's heading to act on: one taken while
        the vehicle still turns onto it, beyond the turn-in-place angle, where it hovers. Such a
        ping is for B2's grid, which the next decision uses; acting on it would sweep again for
        the obstacle the vehicle is turning away from."""
        desired = self.desired_deg
        if desired is None:
            return False
        return abs(signed_diff_deg(ping.bearing_deg, desired)) > self.motion.turn_in_place_deg

    def _next_bearing(self, state: VehicleState, target: tuple[float, float]) -> None:
        self._index += 1
        if self._index >= len(self._bearings):
            self._bearings_done(state, target)

    def _bearings_done(self, state: VehicleState, target: tuple[float, float]) -> None:
        if self.mode == Mode.SURVEY:
            looked, self._looking = self._looking, False
            if looked and self._look_then_avoid:
                # An avoiding look (see :meth:`command`): back onto B2's heading, whose next
                # guarded answer has the look's pings; a danger echo would have swept instead.
                self._look_then_avoid = False
                self.mode = Mode.AVOID
                return
            if self._fan_saw_echo:
                course = bearing_deg(state.x_m, state.y_m, *target)
                self._fan_saw_echo = False
                self._fan_last_echo = None
                self._fan_center = course
                self._bearings = fan(course, self.sweep.half_width_deg, self._step_deg)
                self._index = 0
            else:
                self._bearings = ()
                self._set_cruise()
            return
        self.decision_wanted = True

    def _turn_sign(self, index: int) -> float:
        """+1 when the sweep turns clockwise from bearing ``index`` to the next, -1 when
        anticlockwise, 0 at a fan's end (the next bearing is not one step on: the angle step,
        or a look's own step)."""
        if index + 1 >= len(self._bearings):
            return 0.0
        step = signed_diff_deg(self._bearings[index + 1], self._bearings[index])
        if abs(abs(step) - self._fan_step()) > 1e-6:
            return 0.0
        return 1.0 if step > 0 else -1.0

    def _fan_step(self) -> float:
        """The step between the bearings of the fan under way: a look's own, else a sweep's."""
        return self._look_step_deg if self._looking else self._step_deg

    def _lead_bearing(self) -> float:
        """The heading commanded during a hovering sweep: ``_lead`` bearings ahead of the one to
        ping, within the same fan, once the heading is turning towards it from the side the fan
        comes from. An autopilot that lags (a second-order heading hold) then turns on steadily
        through the fan instead of creeping up on each 1 deg step, which took 0.5 to 0.7 s a
        bearing and a minute a sweep while the current set the hovering vehicle aside; an exact
        one (the paper's) keeps a lead of 0 and aims at each bearing."""
        index = self._index
        if not self._approached:
            return self._bearings[index]
        for _ in range(self._lead):
            if self._turn_sign(index) == 0.0:
                break
            index += 1
        return self._bearings[index]

    def _adapt_lead(self, state: VehicleState) -> None:
        """After a sweep ping: lengthen the lead when the bearing took longer than
        ``lead_after_s`` to reach, shorten it when the heading has already passed the next
        bearing (the turn outruns the pings)."""
        waited = state.t_s - self._aim_started_s
        sign = self._turn_sign(self._index)
        ahead = sign * signed_diff_deg(state.heading_deg, self._bearings[self._index])
        if sign != 0.0 and ahead > self._fan_step():
            self._lead = max(0, self._lead - 1)
        elif waited > self.sweep.lead_after_s:
            self._lead = min(self.sweep.max_lead_steps, self._lead + 1)

    def _sweep_aimed(self, state: VehicleState, aim_deg: float) -> bool:
        """Whether to ping this sweep bearing now: aimed within the tolerance; or reached by
        turning through it in the fan's direction; or, once ``aim_settle_s`` has passed on it,
        within two angle steps (never stall on jitter)."""
        key = (self.mode, self._index, aim_deg)
        if key != self._aim_key:
            # The next bearing of the same fan is approached already: the heading reached the
            # last one turning this way. Resetting here snapped a leading command back onto a
            # bearing the heading had just overshot, and a lagging hold swung back and forth.
            last = self._aim_key
            self._approached = (
                last is not None
                and last[0] == self.mode
                and last[1] == self._index - 1
                and self._turn_sign(self._index - 1) != 0.0
            )
            self._aim_key, self._aim_started_s = key, state.t_s
        sign = self._turn_sign(self._index)
        passed = sign * signed_diff_deg(state.heading_deg, aim_deg)
        if sign != 0.0 and passed < 0.0:
            self._approached = True
        if self._aimed(state, aim_deg):
            return True
        if (self.mode != Mode.SURVEY or self._looking) and self._approached and passed > 0.0:
            return True
        if state.t_s - self._aim_started_s < self.sweep.aim_settle_s:
            return False
        slack = max(self.sweep.aim_tolerance_deg, 2.0 * self._step_deg)
        return abs(signed_diff_deg(aim_deg, state.heading_deg)) <= slack

    def _aimed(self, state: VehicleState, aim_deg: float) -> bool:
        return abs(signed_diff_deg(aim_deg, state.heading_deg)) <= self.sweep.aim_tolerance_deg

    def _on_course(self, aim_deg: float, course_deg: float) -> bool:
        """Whether a moving survey may move along its fan's bearing ``aim_deg``: only within the
        fan's own half width of the course to the target, the corridor the looks and guarded
        decisions check. A fan keeps the bearings it began with; once its waypoint was reached
        and the next lay 100 deg off, the vehicle went on along the old course for 2.2 m at
        survey speed, towards a wall's corner none of it had looked at, and stopped 0.39 m from
        it. Off the course the fan is pinged hovering, and the next one starts on the course."""
        return abs(signed_diff_deg(aim_deg, course_deg)) <= self.sweep.half_width_deg + 1e-9

    def _speed(self, state: VehicleState, aim_deg: float, limit: float, near_m: float) -> float:
        """Full speed when aligned, slower with the heading error, zero beyond the turn-in-place
        angle; and no faster than lets the vehicle brake into the waypoint."""
        error = abs(signed_diff_deg(aim_deg, state.heading_deg))
        if error > self.motion.turn_in_place_deg:
            return 0.0
        brake = math.sqrt(2.0 * self.motion.brake_decel_mps2 * max(near_m, 0.0))
        return max(0.0, min(limit, brake) * math.cos(math.radians(error)))

    @property
    def looking(self) -> bool:
        """A look is under way (a hovering survey fan, which no corridor report changes)."""
        return self._looking

    @property
    def hold_reason(self) -> str:
        return self._hold_reason
