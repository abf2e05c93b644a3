"""The mission: the waypoint sequencer, attempted waypoints and the guidance target. Pure.

The vehicle follows the planned polyline leg by leg (start -> waypoint 0 -> waypoint 1 ...). Its
guidance target is a look-ahead point on the current leg (pure pursuit), not the leg's end, so
that after a detour round an obstacle it rejoins its lane instead of cutting across the area:
what rejoins the lane is what keeps the swath coverage complete.

A waypoint is *reached* inside the capture radius; a pass-through waypoint (the intermediate
points of a point-to-point leg) also once the vehicle is beyond the line through it square to its
leg, as ArduPilot's waypoint navigation does, so that a detour round an obstacle never has to come
back for a point on the straight line. It is *attempted* (marked and skipped, the
triangles of the paper's Figure 12) when
* a *confirmed* obstacle point the sounder found (:mod:`controller_b1.echoes`: echoes repeated
  from the same place, so one spurious echo never counts) lies within the VFH+ clearance
  r_rs = r_r + d_s of it: it lies inside or against an obstacle, where VFH+ will never let the
  vehicle go. Its leg then ends short, at the last point r_rs clear
  (:meth:`Mission.shorten_current`), and the waypoint is attempted when that is reached (or
  at once, when no such point lies ahead). The next leg then starts at the waypoint, so the
  vehicle rejoins that leg's line past the obstacle; or
* its leg has taken longer than a budget that scales with the leg's length; or
* B2 has answered blocked for ``blocked_attempt_s`` without a break.
The mission is done when every waypoint is reached or attempted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from controller_b1.echoes import EchoMap
from controller_b1.geo import distance_m
from protocol.tomlconf import field

LANE_STEP_M = 0.5
"""How finely B1 walks along a leg to find where it is clear of confirmed obstacles (rejoin,
a move past an obstacle, a shortened leg end): the echo memory's cell."""


@dataclass(frozen=True)
class MissionConfig:
    """Waypoint sequencing. None of these come from the paper: each is our documented choice."""

    capture_radius_m: float = field(0.5, min=0.05, max=20.0)
    """A waypoint counts as reached inside this distance (small, so lanes end where planned)."""
    lookahead_m: float = field(4.0, min=0.1, max=100.0)
    """Pure-pursuit look-ahead along the current leg."""
    leg_time_factor: float = field(4.0, min=1.0)
    """A leg may take this many times its length at cruise speed..."""
    leg_time_slack_s: float = field(240.0, min=0.0)
    """...plus this much (sweeps and detours cost time), before its waypoint is attempted."""
    blocked_attempt_s: float = field(600.0, min=0.0)
    """A waypoint towards which B2 has answered blocked for this long without a break (the
    vehicle hovering, sweeping the whole circle and asking again) is attempted: sweeps from the
    same place that have not changed the answer will not. 600 s is two whole-circle sweeps of
    the realistic sounder (236 s each on a `gaps` world, the heading hold settling on every
    bearing), ten of the ideal one. Without it a realistic mission hovered blocked for 3,400 s
    at each of several revisit waypoints, under budgets sized for their transits. 0: off (wait
    for the leg's budget)."""
    transit_spacing_m: float = field(10.0, min=1.0)
    """Point-to-point legs get an intermediate waypoint every this many metres (paper 3.2)."""
    echo_memory: int = field(200_000, min=0, max=10_000_000)
    """Echo cells (0.5 m) remembered for the unreachable-waypoint rule and guarded motion
    (bounded, so memory does not grow without limit with the survey: 200,000 cells are about
    10 MB at most and far more obstacle face than a survey meets)."""
    lane_integral_gain: float = field(1.0, min=0.0, max=10.0)
    """sigma of integral line-of-sight guidance (ILOS, Fossen): the look-ahead target moves
    across the leg by sigma times the integrated cross-track error, so a steady cross current
    is cancelled instead of leaving the vehicle beside its lane (pure pursuit alone settles at
    lookahead x tan(drift angle): 0.5 m in a 0.1 m/s current at 0.8 m/s). 0: pure pursuit."""
    lane_integral_limit_m: float = field(2.0, min=0.0, max=50.0)
    """The integral's offset is held within this (anti-windup: a detour's large cross-track
    error, which ILOS is not integrating, must not leave a bias behind)."""
    fence_margin_m: float = field(2.0, min=0.0, max=1000.0)
    """The geofence: the survey area grown by this much is a hard limit for the vehicle's centre
    (0: the area itself). B2 blocks every direction that leads out of it (protocol v2 HELLO
    ``fence_m``), so no detour leaves it. 2 m: a detour round an obstacle on the boundary may
    bulge past the edge by less than the vehicle's diameter, no further."""
    echo_confirm_hits: int = field(2, min=1, max=100)
    """Echoes within one 3 x 3 block of 0.5 m cells that confirm an obstacle there. 2: a real
    obstacle answers ping after ping, a spurious echo comes once."""
    echo_refute_range_m: float = field(2.0, min=0.0, max=100.0)
    """How far from the vehicle a ping that met an echo beyond takes echoes off the cells its
    beam crossed (:mod:`controller_b1.echoes`); 0: never. 2 m, r_r + d_s / 2, the clearance an
    escape from a dead end keeps: a vehicle hovering blocked for hours sweeps the same circle
    thousands of times, its spurious echoes (0.5 %, at any range, densest near the vehicle)
    fall together in the water beside it, and confirmed there for good they left no step of
    an escape clear (README, "Echoes refuted"). 6 m, tried first, cost clearance: a beam
    grazing a face farther out crosses cells that hold part of it."""
    echo_refute_margin_m: float = field(1.0, min=0.0, max=10.0)
    """How far short of its own echo a ping stops refuting: twice a 0.5 m cell, far beyond the
    realistic 5 cm range noise."""


@dataclass(frozen=True)
class Progress:
    """The mission's progress, where it stands: ``index`` is the waypoint being flown to
    (:mod:`controller_b1.progress` persists it with the vehicle's pose)."""

    index: int
    reached: tuple[int, ...]
    attempted: tuple[int, ...]
    leg_started_s: float
    leg_from: tuple[float, float]

    @property
    def done_count(self) -> int:
        return len(self.reached) + len(self.attempted)


class Mission:
    """The waypoint sequencer. Call :meth:`update` every control step with the time and pose."""

    def __init__(
        self,
        waypoints: tuple[tuple[float, float], ...],
        start: tuple[float, float],
        cruise_speed_mps: float,
        config: MissionConfig,
        t_s: float = 0.0,
        clearance_m: float = 0.0,
        pass_through: tuple[bool, ...] = (),
    ) -> None:
        if not waypoints:
            raise ValueError("waypoints: the mission needs at least one")
        self.clearance_m = clearance_m
        self.pass_through = pass_through or (False,) * len(waypoints)
        if len(self.pass_through) != len(waypoints):
            raise ValueError("pass_through: one flag per waypoint")
        self.echoes = EchoMap(0.5, config.echo_confirm_hits, config.echo_memory)
        self.waypoints = waypoints
        self.config = config
        self.cruise_speed_mps = cruise_speed_mps
        self.progress = Progress(0, (), (), t_s, start)
        self.lane_offset_m = 0.0
        """sigma * the ILOS integral: the target's offset to the left of the leg, metres."""
        self._tracked_s: float | None = None
        self._blocked_since_s: float | None = None
        """When B2's answers towards the current waypoint began to be blocked without a break."""
        self._short_end: tuple[float, float] | None = None
        """Where the current leg ends instead of its waypoint, which lies against an obstacle
        (:meth:`shorten_current`)."""
        self.stalled_at: tuple[float, float] | None = None
        """Where the last leg was to end, if its waypoint was attempted because the leg ran
        out of time (its budget, or ``blocked_attempt_s``) rather than for an obstacle found
        there: a place the vehicle could not get to."""
        self._past_m = 0.0
        """How far along the current leg the guidance target lies at least: beyond an obstacle
        on the leg that B2 found no way past (:meth:`pass_obstacle`)."""

    @property
    def done(self) -> bool:
        return self.progress.index >= len(self.waypoints)

    @property
    def current(self) -> tuple[float, float] | None:
        if self.done:
            return None
        return self._short_end or self.waypoints[self.progress.index]

    def leg_budget_s(self) -> float:
        """How long the current leg may take before its waypoint is attempted."""
        current = self.current
        if current is None:
            return 0.0
        return self._budget_s(distance_m(*self.progress.leg_from, *current))

    def _budget_s(self, length_m: float) -> float:
        return self.config.leg_time_factor * length_m / self.cruise_speed_mps + (
            self.config.leg_time_slack_s
        )

    def update(self, t_s: float, x_m: float, y_m: float) -> str | None:
        """Advance past the current waypoint if it is reached or over budget.

        Returns "reached", "attempted" or None.
        """
        current = self.current
        if current is None:
            return None
        if distance_m(x_m, y_m, *current) <= self.config.capture_radius_m or (
            self.pass_through[self.progress.index] and self._passed(x_m, y_m)
        ):
            if self._short_end is not None:
                # The leg is flown, but its waypoint, inside or against an obstacle, is not.
                self._advance(t_s, reached=False, position=self.waypoints[self.progress.index])
                return "attempted"
            self._advance(t_s, reached=True)
            return "reached"
        if t_s - self.progress.leg_started_s > self.leg_budget_s() or self._blocked_out(t_s):
            self._advance(t_s, reached=False, position=(x_m, y_m))
            self.stalled_at = current
            return "attempted"
        return None

    def note_blocked(self, t_s: float, blocked: bool) -> None:
        """Whether the vehicle is blocked at ``t_s`` (B2 found no free sector and it hovers,
        sweeping): the time it has been so without a break counts towards
        ``blocked_attempt_s``."""
        if not blocked:
            self._blocked_since_s = None
        elif self._blocked_since_s is None:
            self._blocked_since_s = t_s

    def _blocked_out(self, t_s: float) -> bool:
        limit = self.config.blocked_attempt_s
        since = self._blocked_since_s
        return limit > 0.0 and since is not None and t_s - since > limit

    def _passed(self, x_m: float, y_m: float) -> bool:
        """True once the vehicle is beyond the line through the waypoint square to its leg."""
        ax, ay = self.progress.leg_from
        bx, by = self.current or self.progress.leg_from
        return (x_m - bx) * (bx - ax) + (y_m - by) * (by - ay) >= 0.0

    def pause(self, dt_s: float) -> None:
        """Stop the leg's clock for ``dt_s`` (the vehicle is holding: waiting for B2 must not
        use up a waypoint's time budget)."""
        old = self.progress
        self.progress = Progress(
            old.index, old.reached, old.attempted, old.leg_started_s + dt_s, old.leg_from
        )

    def attempt_current(self, t_s: float, x_m: float, y_m: float, rejoin: bool = False) -> None:
        """Mark the current waypoint attempted (it lies inside or right behind an obstacle).
        The next leg starts where the vehicle is, or with ``rejoin`` at the waypoint itself:
        then the guidance target runs along the next leg's own line (a lane whose start is
        blocked, say) from the first point clear of the obstacle, and the vehicle rejoins that
        line instead of flying a diagonal from where it gave up to the leg's far end."""
        if not self.done:
            self._advance(
                t_s,
                reached=False,
                position=self.waypoints[self.progress.index] if rejoin else (x_m, y_m),
            )

    def _advance(
        self, t_s: float, reached: bool, position: tuple[float, float] | None = None
    ) -> None:
        old = self.progress
        index = old.index
        self._blocked_since_s = None
        self._short_end = None
        self._past_m = 0.0
        self.stalled_at = None
        # After an attempted waypoint the next leg starts from where the vehicle is, so the
        # vehicle does not first fly back towards the waypoint it could not reach.
        leg_from = self.waypoints[index] if reached or position is None else position
        # A new leg has its own direction (boustrophedon lanes alternate), so the integral
        # starts again from zero rather than with the last leg's sense of "left".
        self.lane_offset_m = 0.0
        self.progress = Progress(
            index + 1,
            old.reached + ((index,) if reached else ()),
            old.attempted + (() if reached else (index,)),
            t_s,
            leg_from,
        )

    def restore(self, progress: Progress) -> None:
        """Resume from a persisted progress record."""
        if not 0 <= progress.index <= len(self.waypoints):
            raise ValueError(f"progress.index: {progress.index} outside 0..{len(self.waypoints)}")
        self.progress = progress
        self._past_m = 0.0

    def _leg(self) -> tuple[float, float, float, float, float] | None:
        """The current leg as its start, its vector to the current target and its length
        (``ax, ay, dx, dy, length``); None when no leg is left or it has no length."""
        current = self.current
        if current is None:
            return None
        ax, ay = self.progress.leg_from
        dx, dy = current[0] - ax, current[1] - ay
        length = math.hypot(dx, dy)
        if length < 1e-9:
            return None
        return ax, ay, dx, dy, length

    def cross_track_m(self, x_m: float, y_m: float) -> float:
        """The signed distance from the current leg's line, positive to its left (metres)."""
        leg = self._leg()
        if leg is None:
            return 0.0
        ax, ay, dx, dy, length = leg
        return (dx * (y_m - ay) - dy * (x_m - ax)) / length

    def track(self, t_s: float, x_m: float, y_m: float, on_lane: bool) -> None:
        """Integrate the cross-track error for ILOS (Fossen's integral law, with the look-ahead
        distance as Delta). ``on_lane``: the vehicle is cruising along the leg; while it avoids
        or sweeps the integral holds, since the error then is the detour, not the current."""
        last, self._tracked_s = self._tracked_s, t_s
        gain = self.config.lane_integral_gain
        if gain <= 0.0 or last is None or not on_lane:
            return
        error = self.cross_track_m(x_m, y_m)
        if abs(error) > self.config.lane_integral_limit_m:
            return
        delta = self.config.lookahead_m
        dt = max(0.0, t_s - last)
        rate = delta * error / (delta * delta + (error + self.lane_offset_m) ** 2)
        limit = self.config.lane_integral_limit_m
        self.lane_offset_m = max(-limit, min(limit, self.lane_offset_m + gain * rate * dt))

    def guidance_target(self, x_m: float, y_m: float, steer: bool = True) -> tuple[float, float]:
        """The pure-pursuit point: ``lookahead_m`` beyond the vehicle's projection on the leg,
        clipped to the leg's end (the waypoint itself). ``steer``: offset by ILOS's integral;
        without it, the point on the leg itself (where the leg goes on, for an escape)."""
        current = self.current
        if current is None:
            return (x_m, y_m)
        ax, ay = self.progress.leg_from
        bx, by = current
        dx, dy = bx - ax, by - ay
        length = math.hypot(dx, dy)
        if length < 1e-9:
            return current
        along = ((x_m - ax) * dx + (y_m - ay) * dy) / length
        ahead = max(min(length, max(0.0, along) + self.config.lookahead_m), self._past_m)
        ahead = self._first_clear(ax, ay, dx / length, dy / length, ahead, length)
        if ahead >= length:
            return current
        # ILOS: aim to the right of the leg by the integral's offset when it has pushed the
        # vehicle left (and vice versa), which cancels the steady set of the current.
        nx, ny = -dy / length, dx / length
        offset = -self.lane_offset_m if steer else 0.0
        return (ax + dx * ahead / length + nx * offset, ay + dy * ahead / length + ny * offset)

    def _first_clear(
        self, ax: float, ay: float, ux: float, uy: float, ahead: float, length: float
    ) -> float:
        """Rejoin: the first distance along the leg from ``ahead`` whose point lies clear of
        every confirmed obstacle by ``clearance_m``. Where an obstacle sits on the lane, the
        target jumps past it to where the lane can be flown again, instead of staying on the
        obstacle's face, where VFH+ can never take the vehicle and would wander round it for
        a way in (or cut across the lanes to one)."""
        clearance = self.clearance_m
        while ahead < length and self.echoes.confirmed_within(
            ax + ux * ahead, ay + uy * ahead, clearance
        ):
            ahead += LANE_STEP_M
        return min(ahead, length)

    def pass_obstacle(self, t_s: float, x_m: float, y_m: float) -> float | None:
        """B2 has found no way towards the guidance target. Where a confirmed obstacle sits on
        the leg within reach ahead (its clearance ring within ``lookahead_m`` + ``clearance_m``
        of the vehicle's projection) and the leg is clear again beyond it, the target jumps
        there for the rest of the leg; returns how far along the leg, metres, else None.

        Rejoin (:meth:`_first_clear`) jumps only once the look-ahead point itself is within
        the clearance of an echo. A lane that runs into a cup (an obstacle open towards the
        vehicle) keeps its look-ahead point clear inside the cup, where VFH+ rightly finds
        every direction blocked (each leads into the ring r_rs inside the cup's wall) but
        answers the point itself while the line to it is clear. The vehicle then shuttled
        between the two answers without a break, so neither ``blocked_attempt_s`` nor the
        planned detour's stall ever fired: 600 s lost per waypoint, on both lanes that ran into
        it. Jumping past the cup makes the target one that the detour plans round.

        The way round is the leg's detour, not time it wasted in the cup: the leg's clock is
        set back so that at least the budget of the rest of it, from the vehicle, is left
        (once per obstacle, since the jump only ever moves on along the leg)."""
        current, leg = self.current, self._leg()
        if current is None or leg is None:
            return None
        ax, ay, dx, dy, length = leg
        ux, uy = dx / length, dy / length
        projection = max(0.0, (x_m - ax) * ux + (y_m - ay) * uy)
        # Reach counts from the vehicle, never from an earlier jump: a second blocked answer
        # must not jump past the next obstacle too, tens of metres on.
        reach = min(length, projection + self.config.lookahead_m + self.clearance_m)
        along = max(projection, self._past_m)
        while not self.echoes.confirmed_within(ax + ux * along, ay + uy * along, self.clearance_m):
            along += LANE_STEP_M
            if along > reach:
                return None
        past = self._first_clear(ax, ay, ux, uy, along, length)
        if past >= length:
            return None  # against the waypoint itself: shorten_current's case
        self._past_m = past
        rest_s = self._budget_s(distance_m(x_m, y_m, *current))
        left_s = self.leg_budget_s() - (t_s - self.progress.leg_started_s)
        if left_s < rest_s:
            self.pause(rest_s - left_s)
        return past

    def note_echo(self, x_m: float, y_m: float) -> bool:
        """Remember an obstacle point the sounder found (world metres). True when it confirms
        an obstacle within ``clearance_m`` of the current waypoint, where VFH+'s enlarged
        obstacles never let the vehicle go."""
        if not self.echoes.add(x_m, y_m):
            return False
        current = self.current
        near = current is not None and distance_m(x_m, y_m, *current) < self.clearance_m + 1.0
        return near and self.current_unreachable()

    def note_clear(self, x_m: float, y_m: float, ux: float, uy: float, reach_m: float) -> None:
        """A ping from (``x_m``, ``y_m``) along (``ux``, ``uy``) found water up to ``reach_m``
        (:func:`controller_b1.echoes.refute_reach_m`): the echoes it crossed are refuted."""
        self.echoes.refute_ray(x_m, y_m, ux, uy, reach_m)

    def beyond_leg_end(self, x_m: float, y_m: float, point: tuple[float, float]) -> bool:
        """Whether an obstacle point lies beyond the current waypoint, seen from the vehicle at
        (x_m, y_m): the straight line to the waypoint comes nearest to it at the waypoint
        itself, and that is at least ``clearance_m`` from it. Flying this leg never takes the
        vehicle nearer to such a point than VFH+'s clearance; the next leg is judged afresh.
        Never for a pass-through waypoint: the vehicle does not stop there but flies on, along
        the next leg, towards what lies beyond it (a point-to-point leg's obstacle, say)."""
        current = self.current
        if current is None or self.pass_through[self.progress.index]:
            return False
        wx, wy = current
        ex, ey = wx - x_m, wy - y_m
        if (point[0] - x_m) * ex + (point[1] - y_m) * ey < ex * ex + ey * ey:
            return False
        return distance_m(*point, wx, wy) >= self.clearance_m

    def shorten_current(self, x_m: float, y_m: float) -> float | None:
        """The current waypoint lies inside or against an obstacle: end its leg instead at the
        last point before it that is ``clearance_m`` clear of every confirmed obstacle, so
        that a lane whose end is blocked is still flown up to the obstacle, rather than the
        vehicle turning for the next waypoint on a diagonal across the lane's unswept rest.
        Returns how far short of the waypoint the leg now ends, metres, or None when no such
        point lies ahead of the vehicle (at least a capture radius beyond its projection on
        the leg): then the waypoint is to be attempted."""
        current = self.current
        if current is None:
            return None
        ax, ay = self.progress.leg_from
        bx, by = self.waypoints[self.progress.index]
        dx, dy = bx - ax, by - ay
        length = math.hypot(dx, dy)
        if length < 1e-9:
            return None
        ux, uy = dx / length, dy / length
        here = (x_m - ax) * ux + (y_m - ay) * uy + self.config.capture_radius_m
        along = ((current[0] - ax) * ux + (current[1] - ay) * uy) - LANE_STEP_M
        while along > here:
            px, py = ax + ux * along, ay + uy * along
            if not self.echoes.confirmed_within(px, py, self.clearance_m):
                self._short_end = (px, py)
                return length - along
            along -= LANE_STEP_M
        return None

    def current_unreachable(self) -> bool:
        """True when a confirmed obstacle lies within ``clearance_m`` of the current waypoint."""
        current = self.current
        if current is None:
            return False
        return self.echoes.confirmed_within(*current, self.clearance_m)
